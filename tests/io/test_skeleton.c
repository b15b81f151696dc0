/* Skeletons, forward kinematics, bone transforms and skinning (io/skeleton.c), and
 * vertex welding (io/weld.c), on small hand-made cases with known answers. */
#include "ins_io.h"
#include "ins_test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* [R | t] with R a rotation of `degrees` about z. */
static void rot_z(float m[12], double degrees, float tx, float ty, float tz)
{
    double a = degrees * M_PI / 180.0;
    float c = (float)cos(a), s = (float)sin(a);
    float v[12] = {c, -s, 0, tx, s, c, 0, ty, 0, 0, 1, tz};
    memcpy(m, v, sizeof v);
}

static void apply(const float m[12], const float p[3], float out[3])
{
    for (int i = 0; i < 3; i++) {
        out[i] = m[4 * i] * p[0] + m[4 * i + 1] * p[1] + m[4 * i + 2] * p[2] + m[4 * i + 3];
    }
}

/* A chain root -> a -> b along +x, each 1 long, with rest rotations of 30 degrees at a
 * so the rest globals are not trivial. Not allocated by the library: fields point at
 * the caller's arrays. */
typedef struct chain {
    char *names[3];
    int parents[3];
    float rest_local[36], rest_global[36], rest_joints[9];
    ins_io_skeleton skeleton;
} chain;

static void make_chain(chain *c)
{
    static char n0[] = "root", n1[] = "a", n2[] = "b";
    c->names[0] = n0, c->names[1] = n1, c->names[2] = n2;
    c->parents[0] = -1, c->parents[1] = 0, c->parents[2] = 1;
    rot_z(c->rest_local, 0, 0.5f, 0, 0);
    rot_z(c->rest_local + 12, 30, 1, 0, 0);
    rot_z(c->rest_local + 24, 0, 1, 0, 0);
    c->skeleton.num_joints = 3;
    c->skeleton.names = c->names;
    c->skeleton.parents = c->parents;
    c->skeleton.rest_local = c->rest_local;
    c->skeleton.rest_global = c->rest_global;
    c->skeleton.rest_joints = c->rest_joints;
    ck_assert_int_eq(ins_io_skeleton_globals(&c->skeleton, c->rest_local, c->rest_global),
                     INS_IO_STATUS_OK);
    for (int j = 0; j < 3; j++) {
        for (int i = 0; i < 3; i++) {
            c->rest_joints[3 * j + i] = c->rest_global[12 * j + 4 * i + 3];
        }
    }
}

START_TEST(forward_kinematics_composes_parent_first)
{
    chain c;
    make_chain(&c);
    /* b sits 1 along a's rotated x axis: (0.5 + 1 + cos 30, sin 30, 0). */
    ck_assert_float_eq_tol(c.rest_joints[3], 1.5f, 1e-6f);
    ck_assert_float_eq_tol(c.rest_joints[6], 1.5f + (float)cos(M_PI / 6), 1e-6f);
    ck_assert_float_eq_tol(c.rest_joints[7], 0.5f, 1e-6f);
    ck_assert_float_eq_tol(c.rest_global[24 + 1], -0.5f, 1e-6f); /* b inherits a's rotation */
}
END_TEST

START_TEST(rest_frame_gives_identity_bones)
{
    chain c;
    make_chain(&c);
    ins_io_motion m = {.num_frames = 1, .num_joints = 3, .fps = 30, .local = c.rest_local};
    float bones[36];
    ck_assert_int_eq(ins_io_motion_bones(&c.skeleton, &m, 0, bones), INS_IO_STATUS_OK);
    for (int j = 0; j < 3; j++) {
        for (int i = 0; i < 12; i++) {
            float want = (i == 0 || i == 5 || i == 10) ? 1.0f : 0.0f;
            ck_assert_float_eq_tol(bones[12 * j + i], want, 1e-6f);
        }
    }
}
END_TEST

START_TEST(bones_map_rest_points_to_the_frame)
{
    chain c;
    make_chain(&c);
    /* Frame: root moved by (0, 2, 0), a bent by a further 60 degrees. */
    float local[36];
    memcpy(local, c.rest_local, sizeof local);
    local[7] += 2.0f;
    rot_z(local + 12, 90, 1, 0, 0);
    ins_io_motion m = {.num_frames = 1, .num_joints = 3, .fps = 30, .local = local};
    float bones[36], global[36];
    ck_assert_int_eq(ins_io_motion_bones(&c.skeleton, &m, 0, bones), INS_IO_STATUS_OK);
    ck_assert_int_eq(ins_io_skeleton_globals(&c.skeleton, local, global), INS_IO_STATUS_OK);
    /* B_j moves rest joint j to its posed place, and a point 0.5 beyond b (in b's rest
     * frame) to the same point of b's posed frame. */
    for (int j = 0; j < 3; j++) {
        float out[3];
        apply(bones + 12 * j, c.rest_joints + 3 * j, out);
        for (int i = 0; i < 3; i++) {
            ck_assert_float_eq_tol(out[i], global[12 * j + 4 * i + 3], 1e-5f);
        }
    }
    float beyond[3] = {0.5f, 0, 0}, rest_p[3], posed_p[3], moved[3];
    apply(c.rest_global + 24, beyond, rest_p);
    apply(global + 24, beyond, posed_p);
    apply(bones + 24, rest_p, moved);
    for (int i = 0; i < 3; i++) {
        ck_assert_float_eq_tol(moved[i], posed_p[i], 1e-5f);
    }
    /* b is now at (0.5 + 1 + 0, 2 + 1, 0): a's x axis points along +y. */
    ck_assert_float_eq_tol(global[24 + 3], 1.5f, 1e-5f);
    ck_assert_float_eq_tol(global[24 + 7], 3.0f, 1e-5f);
    /* The root's bone is a pure translation. */
    ck_assert_float_eq_tol(bones[7], 2.0f, 1e-6f);
    ck_assert_float_eq_tol(bones[0], 1.0f, 1e-6f);
}
END_TEST

START_TEST(singular_rest_or_nan_pose_is_refused)
{
    chain c;
    make_chain(&c);
    ins_io_motion m = {.num_frames = 1, .num_joints = 3, .fps = 30, .local = c.rest_local};
    float bones[36], local[36];
    memcpy(local, c.rest_local, sizeof local);
    local[12 + 3] = NAN;
    m.local = local;
    ck_assert_int_eq(ins_io_motion_bones(&c.skeleton, &m, 0, bones), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "not finite"));
    m.local = c.rest_local;
    memset(c.rest_global + 12, 0, 9 * sizeof(float)); /* joint a's rest has no rotation part */
    ck_assert_int_eq(ins_io_motion_bones(&c.skeleton, &m, 0, bones), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "singular"));
}
END_TEST

START_TEST(skinning_blends_bones_by_weight)
{
    float bones[24];
    rot_z(bones, 0, 1, 0, 0);     /* bone 0: +x */
    rot_z(bones + 12, 90, 0, 0, 0); /* bone 1: quarter turn */
    float p[6] = {1, 0, 0, 2, 3, 4};
    uint16_t j[8] = {0, 1, 0, 0, 1, 0, 0, 0};
    float w[8] = {0.25f, 0.75f, 0, 0, 1, 0, 0, 0};
    float out[6];
    ins_io_skin_positions(out, p, j, w, 2, bones, 2);
    /* 0.25 (2, 0, 0) + 0.75 (0, 1, 0) */
    ck_assert_float_eq_tol(out[0], 0.5f, 1e-6f);
    ck_assert_float_eq_tol(out[1], 0.75f, 1e-6f);
    ck_assert_float_eq_tol(out[2], 0.0f, 1e-6f);
    ck_assert_float_eq_tol(out[3], -3.0f, 1e-6f);
    ck_assert_float_eq_tol(out[4], 2.0f, 1e-6f);
    ck_assert_float_eq_tol(out[5], 4.0f, 1e-6f);
}
END_TEST

START_TEST(weld_merges_within_tolerance_only)
{
    /* 0 and 3 coincide; 1 and 4 are 1e-4 apart; 2 and 5 are 1e-2 apart; 6 chains to 1. */
    float p[] = {0, 0, 0,  1, 1, 1,  2, 2, 2,  0, 0, 0,  1, 1, 1.0001f,  2, 2, 2.01f,
                 1, 1, 1.0002f};
    uint32_t map[7];
    ck_assert_uint_eq(ins_io_weld_positions(map, p, 7, 1.5e-4), 4);
    uint32_t want[7] = {0, 1, 2, 0, 1, 3, 1};
    ck_assert_mem_eq(map, want, sizeof want);
    /* Tolerance 0: only exact duplicates. */
    ck_assert_uint_eq(ins_io_weld_positions(map, p, 7, 0.0), 6);
    ck_assert_uint_eq(map[3], 0);
    ck_assert_uint_eq(map[4], 3);
}
END_TEST

START_TEST(weld_handles_cell_boundaries_and_flat_meshes)
{
    /* A 300 x 300 grid in the plane x = 0 (every vertex in one x column), each point
     * given twice: the copy nudged by 0.4 tol along y, z or both, across cell
     * borders. Welding must give back exactly the grid, with no two welded vertices
     * within the tolerance. */
    enum { N = 300 };
    double tol = 1e-3;
    float *p = malloc(2 * N * N * 3 * sizeof(float));
    uint32_t *map = malloc(2 * N * N * sizeof(uint32_t));
    ck_assert_ptr_nonnull(p);
    ck_assert_ptr_nonnull(map);
    for (int i = 0; i < N * N; i++) {
        float y = (float)(i / N) * 0.01f, z = (float)(i % N) * 0.01f;
        float *a = p + 3 * i, *b = p + 3 * (N * N + i);
        a[0] = b[0] = 0.0f;
        a[1] = y, a[2] = z;
        b[1] = y + ((i & 1) ? 0.4f : -0.4f) * (float)tol;
        b[2] = z + ((i & 2) ? 0.4f : 0.0f) * (float)tol;
    }
    ck_assert_uint_eq(ins_io_weld_positions(map, p, 2 * N * N, tol), N * N);
    for (int i = 0; i < N * N; i++) {
        ck_assert_uint_eq(map[i], (uint32_t)i);
        ck_assert_uint_eq(map[N * N + i], (uint32_t)i);
    }
    free(p);
    free(map);
}
END_TEST

static Suite *skeleton_suite(void)
{
    Suite *s = suite_create("io_skeleton");
    TCase *tc = tcase_create("kinematics");
    tcase_add_test(tc, forward_kinematics_composes_parent_first);
    tcase_add_test(tc, rest_frame_gives_identity_bones);
    tcase_add_test(tc, bones_map_rest_points_to_the_frame);
    tcase_add_test(tc, singular_rest_or_nan_pose_is_refused);
    tcase_add_test(tc, skinning_blends_bones_by_weight);
    suite_add_tcase(s, tc);
    TCase *weld = tcase_create("weld");
    tcase_add_test(weld, weld_merges_within_tolerance_only);
    tcase_add_test(weld, weld_handles_cell_boundaries_and_flat_meshes);
    suite_add_tcase(s, weld);
    return s;
}

int main(void)
{
    return ins_test_run_suite(skeleton_suite());
}
