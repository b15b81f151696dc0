/* Shared by the libFuzzer harnesses (fuzz/README in docs/RELIABILITY.md): readers that take
 * a path get the fuzz input through one temporary file per process, rewritten each run. */
#ifndef INS_FUZZ_COMMON_H
#define INS_FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>

/* A private directory for this process (made once under $TMPDIR or /tmp, removed at exit);
 * never NULL (aborts when it cannot be made: the harness cannot run). */
const char *fuzz_dir(void);

/* Writes `size` bytes to fuzz_dir()/name (truncated first) and returns that path, which
 * stays valid until the next call with the same name. Aborts on an I/O error. */
const char *fuzz_write_file(const char *name, const uint8_t *data, size_t size);

/* Splits data at the first occurrence of the 8-byte separator "\n--ins--\n" (without the
 * newlines counted twice): part 0 before it, part 1 after; no separator: everything in
 * part 0, part 1 empty. */
void fuzz_split(const uint8_t *data, size_t size, const uint8_t **p0, size_t *n0,
                const uint8_t **p1, size_t *n1);

#define FUZZ_SEPARATOR "\n--ins--\n"

#endif
