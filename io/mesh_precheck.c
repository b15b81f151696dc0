/* Syntax checks run before OpenMesh reads a PLY or OBJ file.
 *
 * OpenMesh's readers trust their input: a damaged PLY header makes them loop forever
 * or crash, and an OBJ face whose indices outrun the vertices written so far makes
 * them write past an array. These checks accept exactly the grammar OpenMesh can
 * read safely, so a corrupt file becomes a clear error instead.
 */
#include "ins_io_impl.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

enum { MAX_HEADER_LINES = 100000 };

/* Splits `line` in place into at most `max` whitespace-separated words. */
static int split_words(char *line, char **words, int max)
{
    int n = 0;
    for (char *save = NULL, *w = strtok_r(line, " \t\r\n", &save); w && n < max;
         w = strtok_r(NULL, " \t\r\n", &save)) {
        words[n++] = w;
    }
    return n;
}

/* The first byte of line[0..len) that is a control byte (below 0x20 but tab, CR and LF; DEL),
 * or, with ascii_only, also 0x80 and up; -1 when there is none. OpenMesh's parsers read
 * lines and words differently from ours around such bytes (fuzz_mesh found three ways). */
static int control_byte(const char *line, ssize_t len, int ascii_only)
{
    for (ssize_t i = 0; i < len; i++) {
        unsigned char c = (unsigned char)line[i];
        if ((c < 0x20 && c != '\t' && c != '\r' && c != '\n') || c == 0x7f || (ascii_only && c > 0x7f)) {
            return c;
        }
    }
    return -1;
}

static int is_ply_type(const char *t)
{
    static const char *const types[] = {"char",   "uchar",  "short",   "ushort",  "int",
                                        "uint",   "float",  "double",  "int8",    "uint8",
                                        "int16",  "uint16", "int32",   "uint32",  "float32",
                                        "float64"};
    for (size_t i = 0; i < sizeof types / sizeof types[0]; i++) {
        if (strcmp(t, types[i]) == 0) {
            return 1;
        }
    }
    return 0;
}

/* Bytes of one value of a PLY type in a binary file (is_ply_type must hold). */
static int ply_type_size(const char *t)
{
    if (strstr(t, "64") || strcmp(t, "double") == 0) {
        return 8;
    }
    if (strstr(t, "32") || strcmp(t, "int") == 0 || strcmp(t, "uint") == 0 || strcmp(t, "float") == 0) {
        return 4;
    }
    if (strstr(t, "16") || strcmp(t, "short") == 0 || strcmp(t, "ushort") == 0) {
        return 2;
    }
    return 1;
}

enum { PLY_MAX_ELEMENTS = 16, PLY_MAX_PROPS = 32 };

typedef struct ply_prop {
    int size;      /* a scalar's bytes, or a list's count field's */
    int item_size; /* a list's item bytes; 0 for a scalar */
} ply_prop;

/* The elements and properties of a PLY header, for walking a binary body. */
typedef struct ply_layout {
    int num_elements;
    long long count[PLY_MAX_ELEMENTS];
    int num_props[PLY_MAX_ELEMENTS];
    ply_prop props[PLY_MAX_ELEMENTS][PLY_MAX_PROPS];
    int too_complex; /* more elements or properties than the arrays hold: not walked */
} ply_layout;

/* Bytes a binary body with this layout spans from the current position: records with
 * fixed-size properties are skipped whole, lists by their counts. Stops (returning more
 * than `have`) as soon as the body would run past `have` bytes. */
static double walk_binary(FILE *f, const ply_layout *layout, int big_endian, double have)
{
    double at = 0;
    for (int e = 0; e < layout->num_elements; e++) {
        int fixed = 1, record = 0;
        for (int p = 0; p < layout->num_props[e]; p++) {
            fixed = fixed && layout->props[e][p].item_size == 0;
            record += layout->props[e][p].size;
        }
        if (fixed) {
            at += (double)layout->count[e] * record;
            if (at > have || fseek(f, (long)((double)layout->count[e] * record), SEEK_CUR) != 0) {
                return have + 1;
            }
            continue;
        }
        for (long long r = 0; r < layout->count[e]; r++) {
            for (int p = 0; p < layout->num_props[e]; p++) {
                const ply_prop *pr = &layout->props[e][p];
                uint8_t b[8];
                if (at + pr->size > have || fread(b, 1, (size_t)pr->size, f) != (size_t)pr->size) {
                    return have + 1;
                }
                at += pr->size;
                if (pr->item_size == 0) {
                    continue;
                }
                /* The count field: an unsigned reading is an upper bound of any signed one. */
                uint64_t n = 0;
                for (int i = 0; i < pr->size; i++) {
                    n = (n << 8) | b[big_endian ? i : pr->size - 1 - i];
                }
                double skip = (double)n * pr->item_size;
                if (at + skip > have || fseek(f, (long)skip, SEEK_CUR) != 0) {
                    return have + 1;
                }
                at += skip;
            }
        }
    }
    return at;
}

/* An ASCII body, one record a line as the PLY format has it: every scalar a number, every
 * list count an integer that the rest of the line holds, nothing left over, no control
 * bytes. OpenMesh reads list counts as given and pushes that many indices: a count of 10^60
 * grew a vector to gigabytes (fuzz_mesh). Returns the 1-based body line that fails, or 0. */
static long long walk_ascii(FILE *f, const ply_layout *layout)
{
    enum { MAX_WORDS = 260 }; /* a uchar count of 255 plus a few scalars */
    char *line = NULL, *w[MAX_WORDS];
    size_t cap = 0;
    long long lineno = 0, bad = 0;
    for (int e = 0; e < layout->num_elements && !bad; e++) {
        for (long long r = 0; r < layout->count[e] && !bad; r++) {
            ssize_t len = getline(&line, &cap, f);
            lineno++;
            bad = lineno;
            if (len <= 0) break;
            if (control_byte(line, len, 0) >= 0) goto done;
            int k = split_words(line, w, MAX_WORDS), at = 0;
            for (int p = 0; p < layout->num_props[e]; p++) {
                char *end;
                if (at >= k) goto done;
                if (layout->props[e][p].item_size == 0) {
                    double v = strtod(w[at++], &end);
                    if (*end != '\0' || !isfinite(v)) goto done;
                    continue;
                }
                long n = strtol(w[at++], &end, 10);
                if (*end != '\0' || n < 0 || n > k - at) goto done;
                at += (int)n;
            }
            if (at == k) bad = 0;
        }
    }
done:
    free(line);
    return bad;
}

static int is_count(const char *s)
{
    char *end;
    errno = 0;
    long long v = strtoll(s, &end, 10);
    return *s && *end == '\0' && errno == 0 && v >= 0 && v <= 0x7fffffff;
}

static ins_io_status check_ply(const char *path, FILE *f)
{
    char *line = NULL;
    size_t cap = 0;
    ins_io_status status = INS_IO_STATUS_OK;
    int have_format = 0, have_element = 0, done = 0, binary = 0, format_big_endian = 0;
    /* The least the body can hold: per element, count x (its fixed-size properties plus
     * the count field of each list, lists being possibly empty) in a binary file, and
     * count x properties (one character each) in an ASCII one. A header announcing more
     * than the file has is truncated or corrupt, and OpenMesh would allocate for it. */
    double need = 0, count = 0, record = 0;
    long long element_line = 0;
    ply_layout layout = {0};
    for (int n = 0; status == INS_IO_STATUS_OK && !done && n < MAX_HEADER_LINES; n++) {
        ssize_t len = getline(&line, &cap, f);
        if (len < 0) {
            break;
        }
        /* A header is plain text. OpenMesh's header parser, given anything it does not
         * expect, never finds end_header and loops at the end of the file growing a string
         * to gigabytes (fuzz_mesh, twice): a NUL, which ends the C string early here
         * ("end_header\0..." reads as end_header), and bytes its stream reader splits on
         * and ours does not (a vertical tab inside an element name). Refuse every byte but
         * printable ASCII, tab and CR, and a last header line without its newline. */
        int c = control_byte(line, len, 1);
        if (c >= 0) {
            status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: PLY header line %d holds a "
                                 "non-text byte 0x%02x", path, n + 1, c);
            break;
        }
        if (line[len - 1] != '\n') {
            status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: PLY header ends without a newline (line %d)",
                                 path, n + 1);
            break;
        }
        char *w[6];
        int k = split_words(line, w, 6);
        if (n == 0) {
            if (k != 1 || strcmp(w[0], "ply") != 0) {
                status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: not a PLY file", path);
            }
        } else if (k == 0) {
            status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: blank line %d in PLY header", path,
                                 n + 1);
        } else if (strcmp(w[0], "comment") == 0 || strcmp(w[0], "obj_info") == 0) {
            /* free text */
        } else if (strcmp(w[0], "format") == 0) {
            have_format = k == 3 && strcmp(w[2], "1.0") == 0 &&
                          (strcmp(w[1], "ascii") == 0 || strcmp(w[1], "binary_little_endian") == 0 ||
                           strcmp(w[1], "binary_big_endian") == 0);
            binary = have_format && strcmp(w[1], "ascii") != 0;
            format_big_endian = have_format && strcmp(w[1], "binary_big_endian") == 0;
            if (!have_format) {
                status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: bad PLY format line", path);
            }
        } else if (strcmp(w[0], "element") == 0) {
            need += count * record;
            have_element = k == 3 && is_count(w[2]);
            count = have_element ? strtod(w[2], NULL) : 0;
            record = 0;
            element_line = n + 1;
            if (layout.num_elements < PLY_MAX_ELEMENTS) {
                layout.count[layout.num_elements++] = (long long)count;
            } else {
                layout.too_complex = 1;
            }
            if (!have_element) {
                status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: bad PLY element line %d", path,
                                     n + 1);
            }
        } else if (strcmp(w[0], "property") == 0) {
            int ok = have_element && ((k == 3 && is_ply_type(w[1])) ||
                                      (k == 5 && strcmp(w[1], "list") == 0 && is_ply_type(w[2]) &&
                                       is_ply_type(w[3])));
            if (!ok) {
                status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: bad PLY property line %d", path,
                                     n + 1);
            } else {
                record += binary ? ply_type_size(k == 3 ? w[1] : w[2]) : 1;
                int e = layout.num_elements - 1;
                if (e >= 0 && layout.num_props[e] < PLY_MAX_PROPS) {
                    ply_prop *pr = &layout.props[e][layout.num_props[e]++];
                    pr->size = ply_type_size(k == 3 ? w[1] : w[2]);
                    pr->item_size = k == 5 ? ply_type_size(w[3]) : 0;
                } else {
                    layout.too_complex = 1;
                }
            }
        } else if (strcmp(w[0], "end_header") == 0 && k == 1) {
            done = 1;
        } else {
            status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: unknown PLY header line %d", path,
                                 n + 1);
        }
    }
    free(line);
    if (status == INS_IO_STATUS_OK && (!done || !have_format)) {
        status = ins_io_fail(INS_IO_STATUS_BAD_FILE,
                             "%s: PLY header has no %s (truncated or not PLY)", path,
                             have_format ? "end_header" : "format line");
    }
    need += count * record;
    long body_start = ftell(f);
    if (status == INS_IO_STATUS_OK && body_start >= 0 && fseek(f, 0, SEEK_END) == 0) {
        long size = ftell(f);
        double have = size >= body_start ? (double)(size - body_start) : 0;
        if (need <= have && binary && !layout.too_complex && fseek(f, body_start, SEEK_SET) == 0) {
            /* Walk every record, lists included: the exact size a body must have. */
            /* Bytes beyond the elements are left alone, as OpenMesh ignores them. */
            if (walk_binary(f, &layout, format_big_endian, have) > have) {
                status = ins_io_fail(INS_IO_STATUS_BAD_FILE,
                                     "%s: binary PLY body is truncated: the header's elements "
                                     "need more than the %.0f bytes after it",
                                     path, have);
            }
        }
        if (need <= have && !binary && !layout.too_complex && fseek(f, body_start, SEEK_SET) == 0) {
            long long bad = walk_ascii(f, &layout);
            if (bad) {
                status = ins_io_fail(INS_IO_STATUS_BAD_FILE,
                                     "%s: ASCII PLY body line %lld does not match the header "
                                     "(a list count beyond its line, a value that is not a "
                                     "number, or a missing or extra value)", path, bad);
            }
        }
        if (need > have) {
            status = ins_io_fail(INS_IO_STATUS_BAD_FILE,
                                 "%s: PLY header announces elements of at least %.0f bytes "
                                 "(last: line %lld) but the file has %.0f after the header "
                                 "(truncated, or counts that are wrong)",
                                 path, need, element_line, have);
        }
    }
    return status;
}

/* A whole word that reads as a finite float. OpenMesh reads OBJ numbers with
 * `stream >> float`, which fails on nan, inf and anything beyond FLT_MAX, and then
 * skips the vertex, which shifts every later index. */
static int is_number(const char *s)
{
    char *end;
    errno = 0;
    float v = strtof(s, &end);
    int overflow = errno == ERANGE && fabsf(v) > 1.0f;
    return end != s && *end == '\0' && isfinite(v) && !overflow;
}

/* One index of an OBJ face corner: non-zero, and within the `count` defined so far
 * (negative indices count back from the latest). */
static int is_index(const char *s, size_t len, long long count)
{
    if (len == 0 || len > 18) {
        return 0;
    }
    char buf[20];
    memcpy(buf, s, len);
    buf[len] = '\0';
    char *end;
    long long v = strtoll(buf, &end, 10);
    return *end == '\0' && v != 0 && (v > 0 ? v <= count : -v <= count);
}

/* "v", "v/t", "v//n" or "v/t/n". */
static int is_corner(const char *corner, long long nv, long long nt, long long nn)
{
    const char *s1 = strchr(corner, '/');
    if (!s1) {
        return is_index(corner, strlen(corner), nv);
    }
    const char *s2 = strchr(s1 + 1, '/');
    const char *t_end = s2 ? s2 : s1 + 1 + strlen(s1 + 1);
    int ok = is_index(corner, (size_t)(s1 - corner), nv);
    if (t_end > s1 + 1) {
        ok = ok && is_index(s1 + 1, (size_t)(t_end - s1 - 1), nt);
    } else {
        ok = ok && s2; /* "v/" alone is not a corner */
    }
    if (s2) {
        ok = ok && is_index(s2 + 1, strlen(s2 + 1), nn);
    }
    return ok;
}

static ins_io_status check_obj(const char *path, FILE *f)
{
    char *line = NULL;
    size_t cap = 0;
    long long nv = 0, nt = 0, nn = 0, lineno = 0;
    ins_io_status status = INS_IO_STATUS_OK;
    ssize_t len;
    while (status == INS_IO_STATUS_OK && (len = getline(&line, &cap, f)) >= 0) {
        lineno++;
        /* Control bytes: a NUL ends the C string here but not OpenMesh's line, which then
         * read "/2" past one as vertex 0 - 1 and set a texture coordinate out of bounds
         * (fuzz_mesh); other control bytes split words differently for the two parsers.
         * Bytes of 0x80 and up stay allowed (UTF-8 in comments and material names). */
        int c = control_byte(line, len, 0);
        if (c >= 0) {
            status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: OBJ line %lld holds a control "
                                 "byte 0x%02x", path, lineno, c);
            break;
        }
        char *w[32];
        int k = split_words(line, w, 32);
        if (k == 0 || w[0][0] == '#') {
            continue;
        }
        int ok = 1;
        if (strcmp(w[0], "v") == 0 || strcmp(w[0], "vt") == 0 || strcmp(w[0], "vn") == 0) {
            int lo = w[0][1] == 't' ? 1 : 3, hi = w[0][1] == '\0' ? 7 : 3;
            ok = k - 1 >= lo && k - 1 <= hi;
            for (int i = 1; ok && i < k; i++) {
                ok = is_number(w[i]);
            }
            long long *count = w[0][1] == '\0' ? &nv : w[0][1] == 't' ? &nt : &nn;
            ++*count;
        } else if (strcmp(w[0], "f") == 0) {
            ok = k >= 4 && k < 32; /* polygons of up to 30 corners */
            for (int i = 1; ok && i < k; i++) {
                ok = is_corner(w[i], nv, nt, nn);
            }
        }
        if (!ok) {
            status = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s:%lld: malformed \"%s\" line", path,
                                 lineno, w[0]);
        }
    }
    free(line);
    return status;
}

ins_io_status ins_io_mesh_precheck(const char *path, int is_ply)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        return ins_io_fail(INS_IO_STATUS_IO_ERROR, "%s: %s", path, strerror(errno));
    }
    ins_io_status status = is_ply ? check_ply(path, f) : check_obj(path, f);
    fclose(f);
    return status;
}
