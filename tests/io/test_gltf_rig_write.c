/* ins_io_rig_glb_write: a two-joint rig read back through ins_io_gltf_character_read (the
 * skin, the bind pose, the animation skinning the mesh as the writer's caller meant), and
 * every input check refusing without leaving a file. */
#include "ins_test.h"

#include "ins_io.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A strip of 3 x 2 vertices along +Y, bound to joint 0 (at the origin) and joint 1 (at
 * y = 1, its child): weights blend from joint 0 at the bottom to joint 1 at the top. */
static float positions[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0, 2, 0, 1, 2, 0};
static float uvs[] = {0, 1, 1, 1, 0, 0.5f, 1, 0.5f, 0, 0, 1, 0};
static uint32_t faces[] = {0, 1, 3, 0, 3, 2, 2, 3, 5, 2, 5, 4};
static uint8_t joints[] = {0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
static float weights[] = {1, 0, 0, 0, 1, 0, 0, 0, 0.5f, 0.5f, 0, 0, 0.5f, 0.5f, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
static int parents[] = {-1, 0};
static float rest[] = {0, 0, 0, 0, 1, 0};
static const char *names[] = {"root", "tip"};
/* Two frames: the rest pose, then joint 1 turned 90 degrees about Z and the root moved. */
static float rotations[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0.70710678f, 0.70710678f};
static float translations[] = {0, 0, 0, 0, 1, 0, 0.5f, 0, 0, 0, 1, 0};
static uint8_t animate[] = {1, 0};
static float target[18] = {0, 0, 0.25f, 0, 0, 0.25f};
static float target_weights[] = {0, 1};

static ins_io_rig_glb rig(void)
{
    ins_io_rig_glb r = {.mesh = {.positions = positions, .uvs = uvs, .faces = faces, .num_vertices = 6, .num_faces = 4},
                        .joints = joints, .weights = weights, .num_joints = 2, .parents = parents,
                        .rest_joints = rest, .joint_names = names, .num_targets = 1, .target_positions = target,
                        .num_frames = 2, .fps = 10, .rotations = rotations, .translations = translations,
                        .animate_translation = animate, .target_weights = target_weights};
    return r;
}

START_TEST(rig_reads_back_skinned)
{
    char *tmp = ins_test_temp_dir_make(), *path = ins_test_path_join(tmp, "rig.glb");
    ins_io_rig_glb r = rig();
    ck_assert_msg(ins_io_rig_glb_write(path, &r) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ins_io_gltf_options o = {.fps = 10, .skip_texture = 1};
    ins_io_gltf_character ch;
    ck_assert_msg(ins_io_gltf_character_read(path, &o, &ch) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_int_eq(ch.skeleton.num_joints, 2);
    ck_assert_str_eq(ch.skeleton.names[1], "tip");
    ck_assert_int_eq(ch.skeleton.parents[1], 0);
    ck_assert_float_eq_tol(ch.skeleton.rest_joints[4], 1, 1e-6);
    ck_assert_int_eq(ch.motion.num_frames, 3); /* 2 keys and the closing one, at 0.2 s */
    float bones[24], out[18];
    /* frame 1: the root moved by (0.5, 0, 0); the tip turned about its joint at y = 1 */
    ck_assert_int_eq(ins_io_motion_bones(&ch.skeleton, &ch.motion, 1, bones), INS_IO_STATUS_OK);
    ins_io_skin_positions(out, ch.mesh.positions, ch.joints, ch.weights, 6, bones, 2);
    /* vertex 5 (1, 2, 0), all on the tip: (-1, 1, 0) from its joint (0.5, 1, 0) */
    ck_assert_float_eq_tol(out[15], -0.5f, 1e-5);
    ck_assert_float_eq_tol(out[16], 2.0f, 1e-5);
    /* vertex 0, all on the root: moved only */
    ck_assert_float_eq_tol(out[0], 0.5f, 1e-6);
    ck_assert_float_eq_tol(out[1], 0.0f, 1e-6);
    /* the node pose is the bind pose: the mesh as given */
    ck_assert_int_eq(ins_io_motion_bones(&ch.skeleton, &ch.node_pose, 0, bones), INS_IO_STATUS_OK);
    ins_io_skin_positions(out, ch.mesh.positions, ch.joints, ch.weights, 6, bones, 2);
    for (int i = 0; i < 18; i++) ck_assert_float_eq_tol(out[i], positions[i], 1e-6);
    ins_io_gltf_character_free(&ch);
    ins_io_gltf_counts c;
    ck_assert_int_eq(ins_io_gltf_probe(path, &c), INS_IO_STATUS_OK);
    ck_assert_uint_eq(c.animations, 1);
    free(path);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

START_TEST(bad_rigs_are_refused)
{
    char *tmp = ins_test_temp_dir_make(), *path = ins_test_path_join(tmp, "rig.glb");
    ins_io_rig_glb r;
    float w2[24], q2[16], t2[12];
    uint8_t j2[24];
    int p2[2] = {-1, 1};
    for (int bad = 0; bad < 7; bad++) {
        r = rig();
        memcpy(w2, weights, sizeof w2), memcpy(q2, rotations, sizeof q2), memcpy(t2, translations, sizeof t2);
        memcpy(j2, joints, sizeof j2);
        r.weights = w2, r.rotations = q2, r.translations = t2, r.joints = j2;
        switch (bad) {
        case 0: w2[0] = 0.5f; break;          /* weights sum to 0.5 */
        case 1: w2[1] = -0.1f, w2[0] = 1.1f; break; /* a negative weight */
        case 2: j2[1] = 2; break;             /* a joint index past J */
        case 3: r.parents = p2; break;        /* a joint its own parent */
        case 4: q2[3] = 2; break;             /* not a unit quaternion */
        case 5: t2[0] = NAN; break;           /* a non-finite translation */
        case 6: r.num_joints = 0; break;
        }
        ck_assert_msg(ins_io_rig_glb_write(path, &r) == INS_IO_STATUS_BAD_INPUT, "case %d accepted", bad);
        ck_assert_int_eq(ins_test_count_entries(tmp), 0);
    }
    r = rig();
    r.extras_json = "[1]";
    ck_assert_int_eq(ins_io_rig_glb_write(path, &r), INS_IO_STATUS_BAD_INPUT);
    ck_assert_int_eq(ins_test_count_entries(tmp), 0);
    free(path);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("gltf_rig_write");
    TCase *t = tcase_create("rig");
    tcase_add_test(t, rig_reads_back_skinned);
    tcase_add_test(t, bad_rigs_are_refused);
    suite_add_tcase(s, t);
    return ins_test_run_suite(s);
}
