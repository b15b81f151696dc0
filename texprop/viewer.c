/* The browser viewer beside an export: viewer.html (tools/viewer/viewer.html, built in)
 * and the few three.js modules it imports, copied into three/. */
#include "texprop_impl.h"

#include "ins_io.h"

#include <errno.h>
#include <string.h>
#include <sys/stat.h>

#include "viewer_template.h" /* viewer_template[]: tools/viewer/viewer.html, NUL-terminated */

/* What the page imports, relative to the three package: the loaders (glTF, its Draco
 * decoder in WebAssembly, OpenEXR for vertex-animation textures), the orbit controls,
 * and the licences (Draco's is in its README). */
static const char *const three_files[] = {"build/three.module.js",
                                          "examples/jsm/loaders/GLTFLoader.js",
                                          "examples/jsm/loaders/DRACOLoader.js",
                                          "examples/jsm/loaders/EXRLoader.js",
                                          "examples/jsm/libs/fflate.module.js",
                                          "examples/jsm/libs/draco/README.md",
                                          "examples/jsm/libs/draco/gltf/draco_wasm_wrapper.js",
                                          "examples/jsm/libs/draco/gltf/draco_decoder.wasm",
                                          "examples/jsm/controls/OrbitControls.js",
                                          "examples/jsm/utils/BufferGeometryUtils.js",
                                          "LICENSE"};
static const char *const three_dirs[] = {"three",
                                         "three/build",
                                         "three/examples",
                                         "three/examples/jsm",
                                         "three/examples/jsm/loaders",
                                         "three/examples/jsm/libs",
                                         "three/examples/jsm/libs/draco",
                                         "three/examples/jsm/libs/draco/gltf",
                                         "three/examples/jsm/controls",
                                         "three/examples/jsm/utils"};

const char *ins_texprop_viewer_three_dir(void)
{
    const char *e = getenv("INS_THREE_DIR");
    if (e && *e) return e;
#ifdef INS_THREE_DEFAULT_DIR
    return INS_THREE_DEFAULT_DIR;
#else
    return NULL;
#endif
}

static ins_status io_fail(ins_io_status s)
{
    return ins_fail(s == INS_IO_STATUS_NO_MEMORY ? INS_ERR_NOMEM : INS_ERR_IO, "%s", ins_io_last_error());
}

ins_status ins_texprop_viewer_three_write(const char *dir, const char *three_dir, uint64_t *bytes)
{
    TEXPROP_ASSERT(dir && three_dir);
    char path[4400];
    uint64_t total = 0;
    ins_status s = INS_OK;
    for (size_t i = 0; !s && i < sizeof three_dirs / sizeof *three_dirs; i++) {
        snprintf(path, sizeof path, "%s/%s", dir, three_dirs[i]);
        if (mkdir(path, 0777) != 0 && errno != EEXIST)
            s = ins_fail(INS_ERR_IO, "cannot create %s: %s", path, strerror(errno));
    }
    for (size_t i = 0; !s && i < sizeof three_files / sizeof *three_files; i++) {
        ins_io_buffer b = {0};
        snprintf(path, sizeof path, "%s/%s", three_dir, three_files[i]);
        ins_io_status is = ins_io_file_read(&b, path);
        if (is) {
            s = ins_fail(INS_ERR_IO, "three.js is incomplete (%s): run 'npm ci --prefix tools/viewer' or set INS_THREE_DIR",
                         ins_io_last_error());
            break;
        }
        snprintf(path, sizeof path, "%s/three/%s", dir, three_files[i]);
        is = ins_io_atomic_write(path, b.data, b.size);
        total += b.size;
        ins_io_buffer_free(&b);
        if (is) s = io_fail(is);
    }
    if (!s && bytes) *bytes += total;
    return s;
}

ins_status ins_texprop_viewer_write(const char *glb_path, const char *three_dir, uint64_t *bytes)
{
    TEXPROP_ASSERT(glb_path && three_dir);
    char dir[4096], path[4400];
    snprintf(dir, sizeof dir, "%s", glb_path);
    char *slash = strrchr(dir, '/');
    const char *name = slash ? glb_path + (slash - dir) + 1 : glb_path;
    if (slash) slash[slash == dir ? 1 : 0] = '\0';
    else snprintf(dir, sizeof dir, ".");
    /* the file name, percent-encoded: safe in the page's JavaScript string and as a URL */
    char enc[3 * 1024 + 1];
    size_t n = 0;
    for (const unsigned char *p = (const unsigned char *)name; *p; p++) {
        if (n + 4 > sizeof enc) return ins_fail(INS_ERR_INVALID, "%s: the file name is too long for the viewer", glb_path);
        int plain = (*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
                    strchr("-_.~", *p);
        if (plain) enc[n++] = (char)*p;
        else n += (size_t)snprintf(enc + n, 4, "%%%02X", *p);
    }
    enc[n] = '\0';
    const char *tpl = (const char *)viewer_template, *mark = strstr(tpl, "@INS_GLB@");
    TEXPROP_ASSERT(mark);
    size_t len = strlen(tpl) - strlen("@INS_GLB@") + n;
    char *html = malloc(len + 1);
    if (!html) return ins_fail(INS_ERR_NOMEM, "out of memory");
    snprintf(html, len + 1, "%.*s%s%s", (int)(mark - tpl), tpl, enc, mark + strlen("@INS_GLB@"));
    uint64_t total = 0;
    ins_status s = ins_texprop_viewer_three_write(dir, three_dir, &total);
    if (!s) {
        snprintf(path, sizeof path, "%s/viewer.html", dir);
        ins_io_status is = ins_io_atomic_write(path, html, len);
        if (is) s = io_fail(is);
        total += len;
    }
    free(html);
    if (!s && bytes) *bytes += total;
    return s;
}
