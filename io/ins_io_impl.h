/* Private to io/: error reporting, contract checks and the C++ exception guard. */
#ifndef INS_IO_IMPL_H
#define INS_IO_IMPL_H

#include "ins_io.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Records a one-line message for ins_io_last_error() and returns `status`, so a
 * failure path reads `return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: ...", path);`. */
ins_io_status ins_io_fail(ins_io_status status, const char *format, ...)
    __attribute__((format(printf, 2, 3)));

/* Contract violations (programming errors) abort, naming the file and line. */
__attribute__((noreturn)) void ins_io_assert_fail(const char *expr, const char *file, int line);
#define INS_IO_ASSERT(cond) ((cond) ? (void)0 : ins_io_assert_fail(#cond, __FILE__, __LINE__))

/* Allocates the arrays of `mesh` for the given sizes (uvs only when with_uvs),
 * zeroing `mesh` first. Returns INS_IO_STATUS_NO_MEMORY (with a message) on failure. */
ins_io_status ins_io_mesh_alloc(ins_io_mesh *mesh, size_t num_vertices, size_t num_faces,
                                int with_uvs);

/* Checks what a writer is given: at least one face, and every index < num_vertices. */
ins_io_status ins_io_mesh_check(const ins_io_mesh *mesh, const char *what);

/* Rejects a PLY (is_ply) or OBJ file whose syntax would crash or hang OpenMesh's
 * readers (mesh_precheck.c); also reports a file that cannot be opened. */
ins_io_status ins_io_mesh_precheck(const char *path, int is_ply);

#ifdef __cplusplus
}

#include <exception>
#include <new>

/* Runs `body` (returning ins_io_status) and turns any C++ exception into a status,
 * so none crosses the extern "C" boundary. `what` names the file or operation. */
template <class Body>
ins_io_status ins_io_guard(const char *what, Body &&body) noexcept
{
    try {
        return body();
    } catch (const std::bad_alloc &) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", what);
    } catch (const std::exception &e) {
        return ins_io_fail(INS_IO_STATUS_INTERNAL, "%s: %s", what, e.what());
    } catch (...) {
        return ins_io_fail(INS_IO_STATUS_INTERNAL, "%s: unknown C++ exception", what);
    }
}
#endif

#endif /* INS_IO_IMPL_H */
