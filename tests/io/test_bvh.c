/* Reading BVH motion capture (io/bvh.c): a real CMU clip (Debian's assimp-testmodels,
 * found through $INS_BVH_DIR; skipped when absent), small files with known answers,
 * and malformed files whose errors must name the problem and the line. */
#include "ins_io.h"
#include "ins_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Path of `name` in $INS_BVH_DIR, or NULL (with a SKIP line) when it is not there. */
static const char *bvh_clip(const char *name)
{
    static char path[4096];
    char why[4300];
    const char *dir = getenv("INS_BVH_DIR");
    if (!dir || !dir[0]) {
        snprintf(why, sizeof why, "%s: INS_BVH_DIR is not set", name);
        ins_test_skip(why);
        return NULL;
    }
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (access(path, R_OK) != 0) {
        snprintf(why, sizeof why, "%s not found (install Debian's assimp-testmodels: scripts/install-deps.sh)", path);
        ins_test_skip(why);
        return NULL;
    }
    return path;
}

/* Writes `text` to a new temporary file; *dir receives its directory (to remove). */
static char *write_temp(char **dir, const char *text)
{
    *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(*dir, "clip.bvh");
    ins_test_write_file(path, text, strlen(text));
    return path;
}


static double identity_error(const float *bones, int num_joints)
{
    double worst = 0.0;
    for (int j = 0; j < num_joints; j++) {
        for (int i = 0; i < 12; i++) {
            double want = (i == 0 || i == 5 || i == 10) ? 1.0 : 0.0;
            worst = fmax(worst, fabs(bones[12 * j + i] - want));
        }
    }
    return worst;
}

START_TEST(cmu_clip_has_31_joints_2752_frames_at_120_fps)
{
    const char *path = bvh_clip("01_01.bvh");
    if (!path) {
        return;
    }
    ins_io_skeleton s;
    ins_io_motion m;
    ck_assert_msg(ins_io_bvh_read(path, NULL, &s, &m) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_int_eq(s.num_joints, 31);
    ck_assert_int_eq(m.num_joints, 31);
    ck_assert_int_eq(m.num_frames, 2752);
    ck_assert_double_eq_tol(1.0 / m.fps, 0.0083333, 1e-12);
    ck_assert_double_eq_tol(m.fps, 120.0, 1e-3);
    ck_assert_str_eq(s.names[0], "Hips");
    ck_assert_str_eq(s.names[1], "LHipJoint");
    ck_assert_str_eq(s.names[30], "RThumb");
    ck_assert_int_eq(s.parents[0], -1);
    for (int j = 1; j < s.num_joints; j++) {
        ck_assert_int_ge(s.parents[j], 0);
        ck_assert_int_lt(s.parents[j], j);
    }
    ck_assert_int_eq(s.parents[2], 1);  /* LeftUpLeg under LHipJoint */
    ck_assert_int_eq(s.parents[17], 13); /* LeftShoulder under Spine1 */
    /* LeftLeg's rest position: the OFFSETs of LHipJoint, LeftUpLeg, LeftLeg summed. */
    ck_assert_float_eq_tol(s.rest_joints[3 * 3 + 0], 1.36306f + 2.44811f, 1e-5f);
    ck_assert_float_eq_tol(s.rest_joints[3 * 3 + 1], -1.79463f - 6.72613f, 1e-5f);
    /* Frame 0's root translation is its position channels. */
    ck_assert_float_eq_tol(m.local[3], 9.3722f, 1e-5f);
    ck_assert_float_eq_tol(m.local[7], 17.8693f, 1e-5f);
    ck_assert_float_eq_tol(m.local[11], -17.3198f, 1e-5f);

    float bones[31 * 12];
    double worst = 0.0;
    for (int f = 0; f < m.num_frames; f++) {
        ck_assert_int_eq(ins_io_motion_bones(&s, &m, f, bones), INS_IO_STATUS_OK);
        worst = fmax(worst, ins_test_rigidity_error(bones, 31));
    }
    ck_assert_msg(worst < 1e-5, "bones deviate from rigid by %g", worst);
    ins_io_skeleton_free(&s);
    ins_io_motion_free(&m);
    ck_assert_ptr_null(s.names);
    ck_assert_ptr_null(m.local);
}
END_TEST

START_TEST(cmu_skeleton_with_zero_rotations_gives_identity_bones)
{
    const char *clip = bvh_clip("01_01.bvh");
    if (!clip) {
        return;
    }
    /* The clip's own HIERARCHY, then one frame of zeros (its root OFFSET is 0 too). */
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_file_read(&b, clip), INS_IO_STATUS_OK);
    const char *motion = strstr((const char *)b.data, "MOTION");
    ck_assert_ptr_nonnull(motion);
    size_t head = (size_t)(motion - (const char *)b.data);
    char *text = malloc(head + 4096);
    ck_assert_ptr_nonnull(text);
    memcpy(text, b.data, head);
    size_t n = head + (size_t)sprintf(text + head, "MOTION\nFrames: 2\nFrame Time: 0.01\n");
    for (int frame = 0; frame < 2; frame++) {
        for (int v = 0; v < 6 + 30 * 3; v++) {
            /* Frame 1 turns the root 90 degrees about y (its 5th channel). */
            n += (size_t)sprintf(text + n, "%s ", frame == 1 && v == 4 ? "90" : "0");
        }
        text[n++] = '\n';
    }
    text[n] = '\0';
    ins_io_buffer_free(&b);

    char *dir;
    char *path = write_temp(&dir, text);
    ins_io_skeleton s;
    ins_io_motion m;
    ck_assert_msg(ins_io_bvh_read(path, NULL, &s, &m) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_int_eq(m.num_frames, 2);
    float bones[31 * 12];
    ck_assert_int_eq(ins_io_motion_bones(&s, &m, 0, bones), INS_IO_STATUS_OK);
    ck_assert_msg(identity_error(bones, 31) < 1e-6, "zero frame: bones differ from identity by %g",
                  identity_error(bones, 31));
    /* Frame 1: every bone is the same quarter turn about y (x -> -z) about the
     * origin, where the root is: no translation, whatever the joint's rest place. */
    ck_assert_int_eq(ins_io_motion_bones(&s, &m, 1, bones), INS_IO_STATUS_OK);
    for (int j = 0; j < 31; j++) {
        ck_assert_float_eq_tol(bones[12 * j + 8], -1.0f, 1e-6f);
        ck_assert_float_eq_tol(bones[12 * j + 2], 1.0f, 1e-6f);
        ck_assert_float_eq_tol(bones[12 * j + 5], 1.0f, 1e-6f);
        for (int i = 3; i < 12; i += 4) {
            ck_assert_float_eq_tol(bones[12 * j + i], 0.0f, 1e-5f);
        }
    }
    ins_io_skeleton_free(&s);
    ins_io_motion_free(&m);
    free(text);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

/* Two roots; channel orders that differ per joint; an End Site. */
static const char small_bvh[] =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 1 2 3\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Left Leg\n"
    "  {\n"
    "    OFFSET 0 -20 0\n"
    "    CHANNELS 3 Xrotation Zrotation Yrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 -5 0\n"
    "    }\n"
    "  }\n"
    "  JOINT Head\n"
    "  {\n"
    "    OFFSET 0 10 0\n"
    "    CHANNELS 3 Zrotation Yrotation Xrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 5 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "ROOT Prop\n"
    "{\n"
    "  OFFSET 7 0 0\n"
    "  CHANNELS 3 Yrotation Xrotation Zrotation\n"
    "}\n"
    "MOTION\n"
    "Frames:\t2\n"
    "Frame Time: 0.04\n"
    "10 20 30 0 0 0  90 90 0  0 0 0  0 0 0\n"
    "\r\n"
    "1 2 3 0 0 0  0 0 0  90 90 0  0 0 0\r\n";

START_TEST(channels_apply_in_listed_order_and_positions_replace_offsets)
{
    char *dir;
    char *path = write_temp(&dir, small_bvh);
    ins_io_skeleton s;
    ins_io_motion m;
    ck_assert_msg(ins_io_bvh_read(path, NULL, &s, &m) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_int_eq(s.num_joints, 4); /* End Sites are not joints */
    ck_assert_str_eq(s.names[1], "Left Leg");
    int parents[4] = {-1, 0, 0, -1};
    ck_assert_mem_eq(s.parents, parents, sizeof parents);
    ck_assert_double_eq_tol(m.fps, 25.0, 1e-9);
    ck_assert_int_eq(m.num_frames, 2);
    ck_assert_float_eq_tol(s.rest_joints[3 * 2 + 1], 12.0f, 1e-6f); /* Head: 2 + 10 */
    ck_assert_float_eq_tol(s.rest_joints[3 * 3 + 0], 7.0f, 1e-6f);

    const float *f0 = m.local, *f1 = m.local + 4 * 12;
    /* Root: position channels replace its OFFSET. */
    ck_assert_float_eq(f0[3], 10.0f);
    ck_assert_float_eq(f0[7], 20.0f);
    ck_assert_float_eq(f0[11], 30.0f);
    /* Left Leg, frame 0: Xrotation 90 then Zrotation 90: R = Rx(90) Rz(90), whose
     * columns are R e_x = (0, 0, 1) and R e_y = (-1, 0, 0). (Rz Rx would send e_x to
     * (0, 1, 0).) The translation stays the OFFSET. */
    const float *leg = f0 + 12;
    ck_assert_float_eq_tol(leg[0], 0.0f, 1e-6f);
    ck_assert_float_eq_tol(leg[4], 0.0f, 1e-6f);
    ck_assert_float_eq_tol(leg[8], 1.0f, 1e-6f);
    ck_assert_float_eq_tol(leg[1], -1.0f, 1e-6f);
    ck_assert_float_eq(leg[7], -20.0f);
    /* Head, frame 1: Zrotation 90 then Yrotation 90: Rz(90) Ry(90) e_x = Rz (0,0,-1)
     * = (0, 0, -1) and e_z -> Rz (1, 0, 0) = (0, 1, 0). */
    const float *head = f1 + 24;
    ck_assert_float_eq_tol(head[8], -1.0f, 1e-6f);
    ck_assert_float_eq_tol(head[6], 1.0f, 1e-6f);
    ins_io_skeleton_free(&s);
    ins_io_motion_free(&m);

    /* Scale to a height: the Y extent of joints and End Sites is 2+10+5 - (2-20-5) = 40. */
    ins_io_bvh_options opt = {.height = 1.6};
    ck_assert_int_eq(ins_io_bvh_read(path, &opt, &s, &m), INS_IO_STATUS_OK);
    ck_assert_float_eq_tol(s.rest_joints[3 * 2 + 1], 12.0f * 0.04f, 1e-6f);
    ck_assert_float_eq_tol(m.local[3], 10.0f * 0.04f, 1e-6f);
    ck_assert_float_eq_tol(m.local[12 + 7], -20.0f * 0.04f, 1e-6f);
    ins_io_skeleton_free(&s);
    ins_io_motion_free(&m);
    opt = (ins_io_bvh_options){.scale = 0.01};
    ck_assert_int_eq(ins_io_bvh_read(path, &opt, &s, &m), INS_IO_STATUS_OK);
    ck_assert_float_eq_tol(s.rest_joints[3 * 2 + 1], 0.12f, 1e-7f);
    ins_io_skeleton_free(&s);
    ins_io_motion_free(&m);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

/* Reads `text` as a BVH file, expects INS_IO_STATUS_BAD_FILE with a message that holds
 * the path, `line_tag` (":N:", or NULL) and `phrase`, and zeroed outputs. */
static void expect_error(const char *text, const char *line_tag, const char *phrase)
{
    char *dir;
    char *path = write_temp(&dir, text);
    ins_io_skeleton s;
    ins_io_motion m;
    ins_io_status st = ins_io_bvh_read(path, NULL, &s, &m);
    const char *msg = ins_io_last_error();
    ck_assert_msg(st == INS_IO_STATUS_BAD_FILE, "status %d for a file that should give '%s'",
                  (int)st, phrase);
    ck_assert_msg(strstr(msg, path) != NULL, "message lacks the path: %s", msg);
    ck_assert_msg(strstr(msg, phrase) != NULL, "message lacks '%s': %s", phrase, msg);
    if (line_tag) {
        ck_assert_msg(strstr(msg, line_tag) != NULL, "message lacks line '%s': %s", line_tag,
                      msg);
    }
    ck_assert_msg(strchr(msg, '\n') == NULL, "message is not one line: %s", msg);
    ck_assert_ptr_null(s.names);
    ck_assert_ptr_null(m.local);
    ck_assert_int_eq(m.num_frames, 0);
    free(path);
    ins_test_temp_dir_remove(dir);
}

#define HEAD "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n"
#define CH6 "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
#define ONE_JOINT HEAD CH6 "}\n"

START_TEST(malformed_hierarchy_is_named)
{
    expect_error(HEAD "  CHANNELS 4 Xposition Yposition Zposition Zrotation\n}\n"
                      "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0\n",
                 ":5:", "CHANNELS 4");
    expect_error(HEAD "  CHANNELS 6 Xposition Yposition Zposition\n}\n"
                      "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n",
                 ":6:", "lists 3 channel names");
    expect_error(HEAD "  CHANNELS 3 Xposition Yposition Zposition\n}\n", ":5:",
                 "3 channels must be");
    expect_error(HEAD "  CHANNELS 3 Xrotation Xrotation Zrotation\n}\n", ":5:", "twice");
    /* Unbalanced braces: a joint never closed, and one '}' too many. */
    expect_error(HEAD CH6 "  JOINT Spine\n  {\n    OFFSET 0 1 0\n"
                          "    CHANNELS 3 Zrotation Yrotation Xrotation\n"
                          "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n",
                 ":11:", "missing '}'");
    expect_error(ONE_JOINT "}\nMOTION\n", ":7:", "unbalanced braces");
    expect_error(HEAD CH6 "  JOINT Spine\n    OFFSET 0 1 0\n", ":7:", "expected '{'");
    expect_error(HEAD CH6 "  BONE Spine\n", ":6:", "unknown keyword 'BONE'");
    expect_error("HIERARCHY\nROOT Hips\n{\n  OFFSET nan 0 0\n", ":4:", "not a finite number");
    expect_error("HIERARCHY\nROOT Hips\n{\n  OFFSET 1e9 0 0\n", ":4:", "plausible range");
    expect_error("HIERARCHY\nROOT Hips\n{\n  OFFSET 1x 0 0\n", ":4:", "bad number '1x'");
    expect_error("HIERARCHY\nROOT\n{\n", ":2:", "ROOT without a name");
    expect_error("MOTION\nFrames: 0\n", ":1:", "expected 'HIERARCHY'");
    expect_error(HEAD CH6, ":5:", "the file ends inside ROOT Hips");
    expect_error("", NULL, "empty file");
}
END_TEST

START_TEST(more_than_max_joints_is_refused)
{
    /* A chain of one joint more than the limit. */
    const int M = INS_IO_BVH_MAX_JOINTS;
    char line[32], msg[64], cutname[32];
    size_t cap = (size_t)(M + 1) * 160 + 256, n = 0;
    char *text = malloc(cap);
    ck_assert_ptr_nonnull(text);
    n += (size_t)snprintf(text + n, cap - n, "HIERARCHY\n");
    for (int j = 0; j <= M; j++) {
        n += (size_t)snprintf(text + n, cap - n,
                              "%s J%d\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n",
                              j ? "JOINT" : "ROOT", j);
    }
    for (int j = 0; j <= M; j++) {
        n += (size_t)snprintf(text + n, cap - n, "}\n");
    }
    snprintf(text + n, cap - n, "MOTION\nFrames: 0\nFrame Time: 0.1\n");
    /* Joint M (the one too many) is declared on line 2 + M * 4. */
    snprintf(line, sizeof line, ":%d:", 2 + M * 4);
    snprintf(msg, sizeof msg, "more than %d joints", M);
    expect_error(text, line, msg);
    /* M are fine. */
    snprintf(cutname, sizeof cutname, "JOINT J%d", M);
    char *cut = strstr(text, cutname);
    ck_assert_ptr_nonnull(cut);
    n = (size_t)(cut - text);
    for (int j = 0; j < M; j++) {
        n += (size_t)snprintf(text + n, cap - n, "}\n");
    }
    snprintf(text + n, cap - n, "MOTION\nFrames: 0\nFrame Time: 0.1\n");
    char *dir;
    char *path = write_temp(&dir, text);
    ins_io_skeleton s;
    ins_io_motion m;
    ck_assert_msg(ins_io_bvh_read(path, NULL, &s, &m) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_int_eq(s.num_joints, M);
    ck_assert_int_eq(m.num_frames, 0);
    ins_io_skeleton_free(&s);
    ins_io_motion_free(&m);
    free(path);
    ins_test_temp_dir_remove(dir);
    free(text);
}
END_TEST

START_TEST(malformed_motion_is_named)
{
    /* ONE_JOINT is lines 1-6; MOTION is line 7, frames start at line 10. */
    expect_error(ONE_JOINT "MOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0 0 0 0\n0 0 0 0 0\n",
                 ":11:", "frame 1 has 5 values, but the channels need 6");
    expect_error(ONE_JOINT "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0 0 0 0\n", ":10:",
                 "frame 0 has 7 values");
    expect_error(ONE_JOINT "MOTION\nFrames: 3\nFrame Time: 0.1\n0 0 0 0 0 0\n0 0 0 0 0 0\n",
                 ":11:", "truncated MOTION: 'Frames: 3' but the file ends after 2 frames");
    expect_error(ONE_JOINT "MOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0 0 0 0\n0 0 0",
                 ":11:", "truncated MOTION: frame 1 has 3 of its 6 values");
    expect_error(ONE_JOINT "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0 0 0\n0 0 0 0 0 0\n",
                 ":11:", "frame count mismatch");
    expect_error(ONE_JOINT "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 NaN 0 0\n", ":10:",
                 "not a finite number");
    expect_error(ONE_JOINT "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 inf 0 0\n", ":10:",
                 "not a finite number");
    expect_error(ONE_JOINT "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 4e7 0 0\n", ":10:",
                 "plausible range");
    expect_error(ONE_JOINT "MOTION\nFrames: 1\nFrame Time: 0\n0 0 0 0 0 0\n", ":9:",
                 "not positive");
    expect_error(ONE_JOINT "MOTION\nFrames: 1.5\nFrame Time: 0.1\n", ":8:",
                 "not a frame count");
    expect_error(ONE_JOINT "MOTION\nFrames: 1\n", ":8:", "expected 'Frame'");
    expect_error(ONE_JOINT "MOTION\n", ":7:", "truncated MOTION");
    /* A huge frame count in a short file: refused as truncated, not as out of memory. */
    expect_error(ONE_JOINT "MOTION\nFrames: 9000000\nFrame Time: 0.1\n0 0 0 0 0 0\n", ":10:",
                 "ends after 1 frames");
}
END_TEST

START_TEST(truncated_cmu_clip_gives_errors)
{
    const char *clip = bvh_clip("01_01.bvh");
    if (!clip) {
        return;
    }
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_file_read(&b, clip), INS_IO_STATUS_OK);
    char *text = malloc(b.size + 1);
    ck_assert_ptr_nonnull(text);
    struct {
        size_t at;
        const char *phrase;
    } cuts[] = {
        {b.size / 2, "truncated MOTION: frame"},      /* mid line */
        {0, "the file ends inside JOINT LeftLeg"},   /* in HIERARCHY, set below */
        {0, "truncated MOTION: 'Frames: 2752'"},      /* at a line end, set below */
    };
    /* The end of line 1000, inside MOTION. */
    size_t at = 0;
    for (int line = 1; line <= 1000; line++) {
        at = (size_t)((char *)memchr(b.data + at, '\n', b.size - at) - (char *)b.data) + 1;
    }
    cuts[2].at = at;
    const char *foot = strstr((const char *)b.data, "JOINT LeftFoot");
    ck_assert_ptr_nonnull(foot);
    cuts[1].at = (size_t)(foot - (const char *)b.data);
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        memcpy(text, b.data, cuts[i].at);
        text[cuts[i].at] = '\0';
        expect_error(text, NULL, cuts[i].phrase);
    }
    ins_io_buffer_free(&b);
    free(text);
}
END_TEST

START_TEST(extra_frame_lines_can_be_ignored)
{
    const char *clip = bvh_clip("Boxing_Toes.bvh"); /* says 3069 frames, has 3070 lines */
    if (!clip) {
        return;
    }
    ins_io_skeleton s;
    ins_io_motion m;
    ck_assert_int_eq(ins_io_bvh_read(clip, NULL, &s, &m), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "frame count mismatch"));
    ins_io_bvh_options opt = {.ignore_extra_frames = 1};
    ck_assert_msg(ins_io_bvh_read(clip, &opt, &s, &m) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_int_eq(m.num_frames, 3069);
    ck_assert_double_eq_tol(m.fps, 100.0, 1e-9);
    ins_io_skeleton_free(&s);
    ins_io_motion_free(&m);
}
END_TEST

START_TEST(missing_file_is_an_io_error)
{
    ins_io_skeleton s;
    ins_io_motion m;
    ck_assert_int_eq(ins_io_bvh_read("/nonexistent/clip.bvh", NULL, &s, &m),
                     INS_IO_STATUS_IO_ERROR);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "/nonexistent/clip.bvh"));
    ins_io_bvh_options bad = {.scale = -1};
    ck_assert_int_eq(ins_io_bvh_read("/nonexistent/clip.bvh", &bad, &s, &m),
                     INS_IO_STATUS_BAD_INPUT);
}
END_TEST

static Suite *bvh_suite(void)
{
    Suite *s = suite_create("io_bvh");
    TCase *real = tcase_create("cmu");
    tcase_add_test(real, cmu_clip_has_31_joints_2752_frames_at_120_fps);
    tcase_add_test(real, cmu_skeleton_with_zero_rotations_gives_identity_bones);
    tcase_add_test(real, truncated_cmu_clip_gives_errors);
    tcase_add_test(real, extra_frame_lines_can_be_ignored);
    suite_add_tcase(s, real);
    TCase *small = tcase_create("small");
    tcase_add_test(small, channels_apply_in_listed_order_and_positions_replace_offsets);
    tcase_add_test(small, malformed_hierarchy_is_named);
    tcase_add_test(small, more_than_max_joints_is_refused);
    tcase_add_test(small, malformed_motion_is_named);
    tcase_add_test(small, missing_file_is_an_io_error);
    suite_add_tcase(s, small);
    return s;
}

int main(void)
{
    return ins_test_run_suite(bvh_suite());
}
