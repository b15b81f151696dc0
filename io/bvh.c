/* Reading Biovision hierarchy (BVH) motion capture: HIERARCHY by recursive descent
 * over whitespace-separated tokens, MOTION line by line (one frame per line), with
 * every error naming the file and line. */
#include "skeleton_impl.h"

#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define BVH_MAX_FRAMES 10000000

/* Channel kinds: positions, then rotations (kind - CH_XROT is the axis). */
enum { CH_XPOS, CH_YPOS, CH_ZPOS, CH_XROT, CH_YROT, CH_ZROT };

static const char *const channel_names[6] = {"Xposition", "Yposition", "Zposition",
                                             "Xrotation", "Yrotation", "Zrotation"};

typedef struct bvh_joint {
    double offset[3];     /* in file units */
    int num_channels;     /* 3 or 6 */
    int channels[6];      /* CH_* in file order */
    int first_value;      /* index of this joint's first value in a frame line */
} bvh_joint;

typedef struct bvh_parser {
    const char *path;
    const char *p, *end;
    int line;             /* line of p */
    /* The token just read. */
    const char *tok;
    size_t tok_len;
    int tok_line;
    /* What the hierarchy holds. */
    int num_joints;
    bvh_joint joints[INS_IO_BVH_MAX_JOINTS];
    int parents[INS_IO_BVH_MAX_JOINTS];
    const char *names[INS_IO_BVH_MAX_JOINTS];
    size_t name_lens[INS_IO_BVH_MAX_JOINTS];
    int num_values;       /* values per frame line */
    /* Y extent of joints and End Sites in the rest pose, file units. */
    double min_y, max_y;
    int ignore_extra_frames;
} bvh_parser;

static ins_io_status bvh_error(const bvh_parser *ps, int line, const char *format, ...)
    __attribute__((format(printf, 3, 4)));

static ins_io_status bvh_error(const bvh_parser *ps, int line, const char *format, ...)
{
    char what[320];
    va_list args;
    va_start(args, format);
    vsnprintf(what, sizeof what, format, args);
    va_end(args);
    return ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s:%d: %s", ps->path, line, what);
}

/* Reads the next token into ps->tok; returns 0 at the end of the text. Braces are
 * tokens of their own even when written against a word. */
static int next_token(bvh_parser *ps)
{
    while (ps->p < ps->end && isspace((unsigned char)*ps->p)) {
        if (*ps->p == '\n') {
            ps->line++;
        }
        ps->p++;
    }
    if (ps->p >= ps->end) {
        /* tok_line stays the last token's: "the file ends" is reported there. */
        ps->tok = ps->end;
        ps->tok_len = 0;
        return 0;
    }
    ps->tok = ps->p;
    ps->tok_line = ps->line;
    if (*ps->p == '{' || *ps->p == '}') {
        ps->p++;
    } else {
        while (ps->p < ps->end && !isspace((unsigned char)*ps->p) && *ps->p != '{' &&
               *ps->p != '}') {
            ps->p++;
        }
    }
    ps->tok_len = (size_t)(ps->p - ps->tok);
    return 1;
}

static int tok_is(const bvh_parser *ps, const char *word)
{
    size_t n = strlen(word);
    return ps->tok_len == n && memcmp(ps->tok, word, n) == 0;
}

/* The current token for a message, shortened and with a placeholder at the end. */
static const char *tok_text(const bvh_parser *ps, char *buf, size_t size)
{
    if (ps->tok_len == 0) {
        snprintf(buf, size, "end of file");
    } else {
        int n = ps->tok_len > 40 ? 40 : (int)ps->tok_len;
        snprintf(buf, size, "'%.*s%s'", n, ps->tok, ps->tok_len > 40 ? "..." : "");
    }
    return buf;
}

static ins_io_status expect(bvh_parser *ps, const char *word, const char *context)
{
    char buf[64];
    if (!next_token(ps) || !tok_is(ps, word)) {
        return bvh_error(ps, ps->tok_line, "expected '%s' %s, found %s", word, context,
                         tok_text(ps, buf, sizeof buf));
    }
    return INS_IO_STATUS_OK;
}

/* Parses one number from [s, s + n): finite and within +-limit. */
static ins_io_status parse_number_within(const bvh_parser *ps, int line, const char *s, size_t n,
                                         const char *what, double limit, double *out)
{
    char buf[64];
    if (n == 0 || n >= sizeof buf) {
        return bvh_error(ps, line, "bad number '%.*s' in %s", n > 40 ? 40 : (int)n, s, what);
    }
    memcpy(buf, s, n);
    buf[n] = '\0';
    char *stop;
    double v = strtod(buf, &stop);
    if (stop != buf + n || stop == buf) {
        return bvh_error(ps, line, "bad number '%s' in %s", buf, what);
    }
    if (!isfinite(v)) {
        return bvh_error(ps, line, "%s holds '%s', not a finite number", what, buf);
    }
    if (fabs(v) > limit) {
        return bvh_error(ps, line, "%s holds %s, beyond the plausible range +-%g", what, buf,
                         limit);
    }
    *out = v;
    return INS_IO_STATUS_OK;
}

static ins_io_status parse_number(const bvh_parser *ps, int line, const char *s, size_t n,
                                  const char *what, double *out)
{
    return parse_number_within(ps, line, s, n, what, INS_IO_BVH_MAX_VALUE, out);
}

static ins_io_status read_offset(bvh_parser *ps, double offset[3], const char *context)
{
    ins_io_status st = expect(ps, "OFFSET", context);
    for (int i = 0; i < 3 && st == INS_IO_STATUS_OK; i++) {
        if (!next_token(ps)) {
            return bvh_error(ps, ps->tok_line, "file ends inside OFFSET");
        }
        st = parse_number(ps, ps->tok_line, ps->tok, ps->tok_len, "OFFSET", &offset[i]);
    }
    return st;
}

static int channel_kind(const bvh_parser *ps)
{
    for (int c = 0; c < 6; c++) {
        if (tok_is(ps, channel_names[c])) {
            return c;
        }
    }
    return -1;
}

static ins_io_status read_channels(bvh_parser *ps, bvh_joint *joint)
{
    char buf[64];
    ins_io_status st = expect(ps, "CHANNELS", "after OFFSET");
    if (st != INS_IO_STATUS_OK) {
        return st;
    }
    int line = ps->tok_line;
    if (!next_token(ps)) {
        return bvh_error(ps, line, "file ends inside CHANNELS");
    }
    double count;
    st = parse_number(ps, ps->tok_line, ps->tok, ps->tok_len, "the CHANNELS count", &count);
    if (st != INS_IO_STATUS_OK) {
        return st;
    }
    if (count != 3 && count != 6) {
        return bvh_error(ps, line,
                         "CHANNELS %g: a joint needs 3 channels (rotations) or 6 "
                         "(positions and rotations)",
                         count);
    }
    joint->num_channels = (int)count;
    int seen = 0;
    for (int c = 0; c < joint->num_channels; c++) {
        next_token(ps);
        int kind = channel_kind(ps);
        if (kind < 0) {
            return bvh_error(ps, ps->tok_line,
                             "CHANNELS %d lists %d channel names (found %s instead of a "
                             "channel name)",
                             joint->num_channels, c, tok_text(ps, buf, sizeof buf));
        }
        if (seen & (1 << kind)) {
            return bvh_error(ps, ps->tok_line, "CHANNELS lists %s twice", channel_names[kind]);
        }
        seen |= 1 << kind;
        joint->channels[c] = kind;
    }
    int rotations = (1 << CH_XROT) | (1 << CH_YROT) | (1 << CH_ZROT);
    if (joint->num_channels == 3 && seen != rotations) {
        return bvh_error(ps, line, "3 channels must be Xrotation, Yrotation and Zrotation");
    }
    joint->first_value = ps->num_values;
    ps->num_values += joint->num_channels;
    return INS_IO_STATUS_OK;
}

static void note_height(bvh_parser *ps, double y)
{
    ps->min_y = fmin(ps->min_y, y);
    ps->max_y = fmax(ps->max_y, y);
}

/* A joint's name: the rest of its line, trimmed (names may hold spaces); a '{' at
 * the end of the line is left for the caller. */
static ins_io_status read_name(bvh_parser *ps, const char *keyword, int j)
{
    const char *s = ps->p;
    while (s < ps->end && (*s == ' ' || *s == '\t')) {
        s++;
    }
    const char *e = s;
    while (e < ps->end && *e != '\n' && *e != '\r' && *e != '{') {
        e++;
    }
    ps->p = e;
    while (e > s && (e[-1] == ' ' || e[-1] == '\t')) {
        e--;
    }
    if (e == s) {
        return bvh_error(ps, ps->tok_line, "%s without a name", keyword);
    }
    ps->names[j] = s;
    ps->name_lens[j] = (size_t)(e - s);
    return INS_IO_STATUS_OK;
}

/* After ROOT or JOINT (the current token): the name, '{', OFFSET, CHANNELS, then
 * JOINTs and End Sites up to the matching '}'. parent_y is the parent's rest Y. */
static ins_io_status parse_joint(bvh_parser *ps, int parent, double parent_y)
{
    char buf[64];
    const char *keyword = parent < 0 ? "ROOT" : "JOINT";
    int open_line = ps->tok_line;
    if (ps->num_joints >= INS_IO_BVH_MAX_JOINTS) {
        return bvh_error(ps, open_line, "more than %d joints", INS_IO_BVH_MAX_JOINTS);
    }
    int j = ps->num_joints++;
    bvh_joint *joint = &ps->joints[j];
    memset(joint, 0, sizeof *joint);
    ps->parents[j] = parent;
    ins_io_status st = read_name(ps, keyword, j);
    if (st != INS_IO_STATUS_OK) {
        return st;
    }
    int name_len = ps->name_lens[j] > 40 ? 40 : (int)ps->name_lens[j];
    if ((st = expect(ps, "{", "after the joint name")) != INS_IO_STATUS_OK ||
        (st = read_offset(ps, joint->offset, "after '{'")) != INS_IO_STATUS_OK ||
        (st = read_channels(ps, joint)) != INS_IO_STATUS_OK) {
        return st;
    }
    double y = parent_y + joint->offset[1];
    note_height(ps, y);
    for (;;) {
        if (!next_token(ps)) {
            return bvh_error(ps, ps->tok_line,
                             "missing '}': the file ends inside %s %.*s (opened at line %d)",
                             keyword, name_len, ps->names[j], open_line);
        }
        if (tok_is(ps, "}")) {
            return INS_IO_STATUS_OK;
        } else if (tok_is(ps, "JOINT")) {
            st = parse_joint(ps, j, y);
        } else if (tok_is(ps, "End")) {
            double end_offset[3];
            int end_line = ps->tok_line;
            if ((st = expect(ps, "Site", "after End")) != INS_IO_STATUS_OK ||
                (st = expect(ps, "{", "after End Site")) != INS_IO_STATUS_OK ||
                (st = read_offset(ps, end_offset, "in End Site")) != INS_IO_STATUS_OK) {
                return st;
            }
            note_height(ps, y + end_offset[1]);
            if (!next_token(ps) || !tok_is(ps, "}")) {
                return bvh_error(ps, ps->tok_line,
                                 "missing '}' closing the End Site of line %d (found %s)",
                                 end_line, tok_text(ps, buf, sizeof buf));
            }
        } else if (tok_is(ps, "MOTION") || tok_is(ps, "ROOT")) {
            return bvh_error(ps, ps->tok_line,
                             "missing '}': %s %.*s (opened at line %d) is not closed before %s",
                             keyword, name_len, ps->names[j], open_line,
                             tok_text(ps, buf, sizeof buf));
        } else if (tok_is(ps, "OFFSET") || tok_is(ps, "CHANNELS")) {
            return bvh_error(ps, ps->tok_line, "a second %s in %s %.*s",
                             tok_is(ps, "OFFSET") ? "OFFSET" : "CHANNELS", keyword, name_len,
                             ps->names[j]);
        } else {
            return bvh_error(ps, ps->tok_line,
                             "unknown keyword %s in %s %.*s (expected JOINT, End Site or '}')",
                             tok_text(ps, buf, sizeof buf), keyword, name_len, ps->names[j]);
        }
        if (st != INS_IO_STATUS_OK) {
            return st;
        }
    }
}

/* "Frames:" or "Frames :" (likewise "Time:"). */
static ins_io_status expect_label(bvh_parser *ps, const char *word, const char *context)
{
    char buf[64], with_colon[32];
    snprintf(with_colon, sizeof with_colon, "%s:", word);
    if (!next_token(ps)) {
        return bvh_error(ps, ps->tok_line, "truncated MOTION: the file ends before '%s'",
                         with_colon);
    }
    if (tok_is(ps, with_colon)) {
        return INS_IO_STATUS_OK;
    }
    if (tok_is(ps, word) && next_token(ps) && tok_is(ps, ":")) {
        return INS_IO_STATUS_OK;
    }
    return bvh_error(ps, ps->tok_line, "expected '%s' %s, found %s", with_colon, context,
                     tok_text(ps, buf, sizeof buf));
}

static ins_io_status parse_hierarchy(bvh_parser *ps)
{
    char buf[64];
    ins_io_status st = expect(ps, "HIERARCHY", "at the start of a BVH file");
    if (st != INS_IO_STATUS_OK) {
        return st;
    }
    for (;;) {
        if (!next_token(ps)) {
            return bvh_error(ps, ps->tok_line, "the file ends before MOTION");
        }
        if (tok_is(ps, "ROOT")) {
            if ((st = parse_joint(ps, -1, 0.0)) != INS_IO_STATUS_OK) {
                return st;
            }
        } else if (tok_is(ps, "MOTION")) {
            break;
        } else if (tok_is(ps, "}")) {
            return bvh_error(ps, ps->tok_line, "unbalanced braces: '}' closes nothing");
        } else {
            return bvh_error(ps, ps->tok_line, "unknown keyword %s (expected ROOT or MOTION)",
                             tok_text(ps, buf, sizeof buf));
        }
    }
    if (ps->num_joints == 0) {
        return bvh_error(ps, ps->tok_line, "HIERARCHY has no ROOT");
    }
    return INS_IO_STATUS_OK;
}

/* Axis rotation by `degrees` about axis a (0 x, 1 y, 2 z) as a 3x3 matrix. */
static void axis_rotation(double r[9], int a, double degrees)
{
    double rad = degrees * (M_PI / 180.0), c = cos(rad), s = sin(rad);
    int u = (a + 1) % 3, v = (a + 2) % 3;
    memset(r, 0, 9 * sizeof r[0]);
    r[4 * a] = 1.0;
    r[3 * u + u] = c;
    r[3 * u + v] = -s;
    r[3 * v + u] = s;
    r[3 * v + v] = c;
}

/* Joint j's local transform from its values of one frame (NULL: the rest pose). */
static void joint_local(float out[12], const bvh_joint *joint, const double *values,
                        double scale)
{
    double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, t[3];
    for (int i = 0; i < 3; i++) {
        t[i] = joint->offset[i];
    }
    for (int c = 0; values && c < joint->num_channels; c++) {
        int kind = joint->channels[c];
        double v = values[joint->first_value + c];
        if (kind <= CH_ZPOS) {
            t[kind] = v;
        } else {
            double a[9], m[9];
            axis_rotation(a, kind - CH_XROT, v);
            for (int i = 0; i < 3; i++) {
                for (int k = 0; k < 3; k++) {
                    m[3 * i + k] = r[3 * i] * a[k] + r[3 * i + 1] * a[3 + k] + r[3 * i + 2] * a[6 + k];
                }
            }
            memcpy(r, m, sizeof m);
        }
    }
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++) {
            out[4 * i + k] = (float)r[3 * i + k];
        }
        out[4 * i + 3] = (float)(t[i] * scale);
    }
}

/* MOTION after "Frame Time: x": one line per frame, into motion->local, which
 * grows as lines are read (so a "Frames:" larger than the file allocates nothing). */
static ins_io_status parse_frames(bvh_parser *ps, long frames, double scale,
                                  ins_io_motion *motion)
{
    /* Nothing but blanks may follow the frame time on its line. */
    while (ps->p < ps->end && *ps->p != '\n' && isspace((unsigned char)*ps->p)) {
        ps->p++;
    }
    if (ps->p < ps->end && *ps->p != '\n') {
        return bvh_error(ps, ps->line, "unexpected text after the frame time");
    }
    int nv = ps->num_values;
    size_t frame_floats = (size_t)ps->num_joints * 12;
    double *values = malloc((size_t)nv * sizeof(double));
    if (!values) {
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", ps->path);
    }
    ins_io_status st = INS_IO_STATUS_OK;
    long f = 0, capacity = 0;
    int last_line = ps->line;
    while (ps->p < ps->end) {
        if (*ps->p == '\n') {
            ps->p++;
            ps->line++;
        }
        const char *q = ps->p, *e = q;
        while (e < ps->end && *e != '\n') {
            e++;
        }
        ps->p = e;
        int line = ps->line, n = 0;
        while (q < e) {
            while (q < e && isspace((unsigned char)*q)) {
                q++;
            }
            if (q == e) {
                break;
            }
            const char *w = q;
            while (q < e && !isspace((unsigned char)*q)) {
                q++;
            }
            if (f < frames && n < nv) {
                st = parse_number(ps, line, w, (size_t)(q - w), "a frame value", &values[n]);
                if (st != INS_IO_STATUS_OK) {
                    goto done;
                }
            }
            n++;
        }
        if (n == 0) {
            continue; /* blank line */
        }
        last_line = line;
        if (f >= frames) {
            if (ps->ignore_extra_frames) {
                break;
            }
            st = bvh_error(ps, line,
                           "frame count mismatch: 'Frames: %ld' but more frame lines follow",
                           frames);
            goto done;
        }
        if (n != nv) {
            if (e == ps->end && n < nv) {
                st = bvh_error(ps, line,
                               "truncated MOTION: frame %ld has %d of its %d values at the end "
                               "of the file",
                               f, n, nv);
            } else {
                st = bvh_error(ps, line, "frame %ld has %d values, but the channels need %d", f,
                               n, nv);
            }
            goto done;
        }
        if (f == capacity) {
            long grown = capacity ? 2 * capacity : 256;
            grown = grown < frames ? grown : frames;
            float *bigger = realloc(motion->local, (size_t)grown * frame_floats * sizeof(float));
            if (!bigger) {
                st = ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory for %ld frames",
                                 ps->path, grown);
                goto done;
            }
            motion->local = bigger;
            capacity = grown;
        }
        float *local = motion->local + (size_t)f * frame_floats;
        for (int j = 0; j < ps->num_joints; j++) {
            joint_local(local + 12 * j, &ps->joints[j], values, scale);
        }
        f++;
    }
    if (f < frames) {
        st = bvh_error(ps, last_line,
                       "truncated MOTION: 'Frames: %ld' but the file ends after %ld frames",
                       frames, f);
    }
done:
    free(values);
    motion->num_frames = (int)f;
    return st;
}

static ins_io_status parse_motion(bvh_parser *ps, double scale, ins_io_motion *motion)
{
    ins_io_status st = expect_label(ps, "Frames", "after MOTION");
    if (st != INS_IO_STATUS_OK) {
        return st;
    }
    double frames, frame_time;
    if (!next_token(ps)) {
        return bvh_error(ps, ps->tok_line, "truncated MOTION: the file ends before the frame count");
    }
    if ((st = parse_number_within(ps, ps->tok_line, ps->tok, ps->tok_len, "Frames", 1e300,
                                  &frames)) != INS_IO_STATUS_OK) {
        return st;
    }
    if (frames < 0 || frames != floor(frames) || frames > BVH_MAX_FRAMES) {
        return bvh_error(ps, ps->tok_line, "Frames: %g is not a frame count (0 .. %d)", frames,
                         BVH_MAX_FRAMES);
    }
    if ((st = expect(ps, "Frame", "after the frame count")) != INS_IO_STATUS_OK ||
        (st = expect_label(ps, "Time", "after 'Frame'")) != INS_IO_STATUS_OK) {
        return st;
    }
    if (!next_token(ps)) {
        return bvh_error(ps, ps->tok_line, "truncated MOTION: the file ends before the frame time");
    }
    if ((st = parse_number(ps, ps->tok_line, ps->tok, ps->tok_len, "Frame Time", &frame_time)) !=
        INS_IO_STATUS_OK) {
        return st;
    }
    if (!(frame_time > 0.0)) {
        return bvh_error(ps, ps->tok_line, "Frame Time %g is not positive", frame_time);
    }
    motion->num_joints = ps->num_joints;
    motion->fps = 1.0 / frame_time;
    return parse_frames(ps, (long)frames, scale, motion);
}

/* Builds the skeleton from the parsed hierarchy. */
static ins_io_status make_skeleton(const bvh_parser *ps, double scale, ins_io_skeleton *out)
{
    ins_io_status st = ins_io_skeleton_alloc(out, ps->num_joints);
    for (int j = 0; j < ps->num_joints && st == INS_IO_STATUS_OK; j++) {
        out->parents[j] = ps->parents[j];
        joint_local(out->rest_local + 12 * j, &ps->joints[j], NULL, scale);
        st = ins_io_skeleton_set_name(out, j, ps->names[j], ps->name_lens[j]);
    }
    if (st == INS_IO_STATUS_OK) {
        st = ins_io_skeleton_finish_rest(out);
    }
    return st;
}

ins_io_status ins_io_bvh_read(const char *path, const ins_io_bvh_options *options,
                              ins_io_skeleton *skeleton, ins_io_motion *motion)
{
    INS_IO_ASSERT(path && skeleton && motion);
    memset(skeleton, 0, sizeof *skeleton);
    memset(motion, 0, sizeof *motion);
    ins_io_bvh_options opt = {0};
    if (options) {
        opt = *options;
    }
    if (!(opt.scale >= 0.0) || !isfinite(opt.scale) || !(opt.height >= 0.0) ||
        !isfinite(opt.height)) {
        return ins_io_fail(INS_IO_STATUS_BAD_INPUT, "%s: BVH scale %g and height %g must be "
                           "finite and not negative", path, opt.scale, opt.height);
    }
    ins_io_buffer file;
    ins_io_status st = ins_io_file_read(&file, path);
    if (st != INS_IO_STATUS_OK) {
        return st;
    }
    bvh_parser *ps = calloc(1, sizeof *ps);
    if (!ps) {
        ins_io_buffer_free(&file);
        return ins_io_fail(INS_IO_STATUS_NO_MEMORY, "%s: out of memory", path);
    }
    ps->path = path;
    ps->p = (const char *)file.data;
    ps->end = ps->p + file.size;
    ps->line = ps->tok_line = 1;
    ps->min_y = INFINITY;
    ps->max_y = -INFINITY;
    ps->ignore_extra_frames = opt.ignore_extra_frames;
    if (file.size == 0) {
        st = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: empty file, not BVH", path);
    } else if (memchr(file.data, '\0', file.size)) {
        st = ins_io_fail(INS_IO_STATUS_BAD_FILE, "%s: binary data (a NUL byte), not BVH", path);
    } else {
        st = parse_hierarchy(ps);
    }
    double scale = opt.scale > 0.0 ? opt.scale : 1.0;
    if (st == INS_IO_STATUS_OK && opt.height > 0.0) {
        double extent = ps->max_y - ps->min_y;
        if (!(extent > 0.0)) {
            st = ins_io_fail(INS_IO_STATUS_BAD_INPUT,
                             "%s: the rest skeleton has no height to scale to %g", path,
                             opt.height);
        }
        scale = opt.height / extent;
    }
    if (st == INS_IO_STATUS_OK) {
        st = parse_motion(ps, scale, motion);
    }
    if (st == INS_IO_STATUS_OK) {
        st = make_skeleton(ps, scale, skeleton);
    }
    free(ps);
    ins_io_buffer_free(&file);
    if (st != INS_IO_STATUS_OK) {
        ins_io_skeleton_free(skeleton);
        ins_io_motion_free(motion);
    }
    return st;
}
