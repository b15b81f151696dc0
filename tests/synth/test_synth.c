/* ins_synth: the procedural character, skinning, motions and the dataset writer. */
#include "ins_test.h"

#include "ins_mesher.h"
#include "ins_synth.h"
#include "ins_train.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static ins_synth_character character;

static void build(void)
{
    ck_assert_msg(ins_synth_character_procedural(&character, NULL) == INS_OK, "%s", ins_last_error());
}

static void release(void) { ins_synth_character_free(&character); }

/* The CMU clip, or NULL (and a message) when this machine lacks it. */
static const char *cmu_bvh(void)
{
    if (access(INS_TEST_CMU_BVH, R_OK) != 0) {
        printf("skipped: %s is absent (Debian package assimp-testmodels)\n", INS_TEST_CMU_BVH);
        return NULL;
    }
    return INS_TEST_CMU_BVH;
}

static void assert_watertight_one_piece(const float *v, size_t nv, const uint32_t *f, size_t nf)
{
    ins_mc_edge_report rep;
    int64_t comps = 0;
    (void)v;
    ck_assert_int_eq(ins_mc_check_watertight(&rep, f, nf, nv), INS_MC_OK);
    ck_assert_msg(rep.watertight, "boundary %lld, non-manifold %lld, misoriented %lld",
                  (long long)rep.n_boundary_edges, (long long)rep.n_nonmanifold_edges,
                  (long long)rep.n_misoriented_edges);
    ck_assert_int_eq(ins_mc_count_components(&comps, f, nf, nv), INS_MC_OK);
    ck_assert_int_eq(comps, 1);
}

START_TEST(rest_mesh_is_one_watertight_piece)
{
    const ins_io_mesh *m = &character.mesh;
    assert_watertight_one_piece(m->positions, m->num_vertices, m->faces, m->num_faces);
    ck_assert_int_eq(character.skeleton.num_joints, INS_SYNTH_PROCEDURAL_JOINTS);
    ck_assert_msg(m->num_vertices > 5000 && m->num_vertices < 40000, "%zu vertices", m->num_vertices);
    ck_assert_msg(character.height > 1.6 && character.height < 1.8, "height %g", character.height);
    double vol = ins_mc_enclosed_volume(m->positions, m->num_vertices, m->faces, m->num_faces);
    ck_assert_msg(vol > 0.03 && vol < 0.12, "volume %g m^3", vol); /* a person: about 0.07 */
    /* Feet on the ground. */
    float lo = INFINITY;
    for (size_t v = 0; v < m->num_vertices; v++) lo = fminf(lo, m->positions[3 * v + 1]);
    ck_assert_msg(fabsf(lo) < 0.01f, "lowest point at y = %g", lo);
}
END_TEST

START_TEST(skeleton_matches_cmu_bvh)
{
    const char *path = cmu_bvh();
    if (!path) return;
    ins_io_skeleton sk = {0};
    ins_io_motion mo = {0};
    ck_assert_int_eq(ins_io_bvh_read(path, NULL, &sk, &mo), INS_IO_STATUS_OK);
    ck_assert_int_eq(sk.num_joints, character.skeleton.num_joints);
    for (int j = 0; j < sk.num_joints; j++) {
        ck_assert_str_eq(sk.names[j], character.skeleton.names[j]);
        ck_assert_int_eq(sk.parents[j], character.skeleton.parents[j]);
        /* The zero pose points every bone the same way as the clip's. */
        const float *a = sk.rest_local + 12 * j, *b = character.skeleton.rest_local + 12 * j;
        double na = 0, nb = 0, dot = 0;
        for (int i = 0; i < 3; i++) {
            na += a[4 * i + 3] * a[4 * i + 3];
            nb += b[4 * i + 3] * b[4 * i + 3];
            dot += a[4 * i + 3] * b[4 * i + 3];
        }
        if (j > 0 && na > 1e-8 && nb > 1e-8) ck_assert_msg(dot / sqrt(na * nb) > 0.99, "joint %s", sk.names[j]);
    }
    ins_io_skeleton_free(&sk);
    ins_io_motion_free(&mo);
}
END_TEST

START_TEST(skin_weights_are_normalised)
{
    size_t V = character.mesh.num_vertices;
    int J = character.skeleton.num_joints;
    float *dense = malloc(V * J * sizeof *dense);
    ins_synth_weights_dense(dense, &character);
    int used[64] = {0};
    for (size_t v = 0; v < V; v++) {
        double s = 0;
        for (int j = 0; j < J; j++) {
            ck_assert(dense[v * J + j] >= 0);
            s += dense[v * J + j];
            if (dense[v * J + j] > 0.5) used[j] = 1;
        }
        ck_assert_msg(fabs(s - 1) < 1e-5, "vertex %zu: weights sum to %g", v, s);
    }
    /* The limbs' big joints each dominate some vertices. */
    static const char *major[] = {"LeftUpLeg", "RightLeg", "LeftArm", "RightForeArm", "Head", "Spine1"};
    for (size_t k = 0; k < sizeof major / sizeof *major; k++)
        for (int j = 0; j < J; j++)
            if (!strcmp(character.skeleton.names[j], major[k])) ck_assert_msg(used[j], "%s has no vertices", major[k]);
    free(dense);
}
END_TEST

static float *identity_bones(int J)
{
    float *b = calloc(12 * (size_t)J, sizeof *b);
    for (int j = 0; j < J; j++) b[12 * j] = b[12 * j + 5] = b[12 * j + 10] = 1;
    return b;
}

START_TEST(identity_bones_reproduce_rest)
{
    size_t V = character.mesh.num_vertices;
    int J = character.skeleton.num_joints;
    float *bones = identity_bones(J), *out = malloc(3 * V * sizeof *out);
    for (int d = 0; d < 2; d++) {
        ins_synth_skin(out, character.mesh.positions, character.joints, character.weights, V, bones, J,
                       (ins_synth_deform)d);
        for (size_t i = 0; i < 3 * V; i++) ck_assert_float_eq_tol(out[i], character.mesh.positions[i], 1e-6);
    }
    free(bones);
    free(out);
}
END_TEST

START_TEST(dqs_equals_lbs_for_a_rigid_motion)
{
    size_t V = character.mesh.num_vertices;
    int J = character.skeleton.num_joints;
    /* Every bone the same rotation (70 degrees about an oblique axis) and translation. */
    double ax[3] = {0.3, 0.8, -0.52}, n = sqrt(0.09 + 0.64 + 0.2704), a = 70 * M_PI / 180;
    for (int i = 0; i < 3; i++) ax[i] /= n;
    double c = cos(a), s = sin(a), R[9];
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) R[3 * i + k] = (i == k ? c : 0) + (1 - c) * ax[i] * ax[k];
    R[1] -= s * ax[2]; R[2] += s * ax[1]; R[3] += s * ax[2]; R[5] -= s * ax[0]; R[6] -= s * ax[1]; R[7] += s * ax[0];
    float *bones = calloc(12 * (size_t)J, sizeof *bones);
    for (int j = 0; j < J; j++)
        for (int i = 0; i < 3; i++) {
            for (int k = 0; k < 3; k++) bones[12 * j + 4 * i + k] = (float)R[3 * i + k];
            bones[12 * j + 4 * i + 3] = (float)(0.4 * i - 0.3);
        }
    float *lbs = malloc(3 * V * sizeof *lbs), *dqs = malloc(3 * V * sizeof *dqs);
    ins_synth_skin(lbs, character.mesh.positions, character.joints, character.weights, V, bones, J, INS_SYNTH_DEFORM_LBS);
    ins_synth_skin(dqs, character.mesh.positions, character.joints, character.weights, V, bones, J, INS_SYNTH_DEFORM_DQS);
    for (size_t v = 0; v < V; v++)
        for (int i = 0; i < 3; i++) {
            const float *p = character.mesh.positions + 3 * v;
            double want = R[3 * i] * p[0] + R[3 * i + 1] * p[1] + R[3 * i + 2] * p[2] + (0.4 * i - 0.3);
            ck_assert_float_eq_tol(lbs[3 * v + i], want, 1e-5);
            ck_assert_float_eq_tol(dqs[3 * v + i], want, 1e-5);
        }
    free(bones);
    free(lbs);
    free(dqs);
}
END_TEST

START_TEST(dqs_keeps_more_volume_in_a_twist)
{
    const ins_io_skeleton *sk = &character.skeleton;
    size_t V = character.mesh.num_vertices;
    int J = sk->num_joints, knee = -1;
    for (int j = 0; j < J; j++)
        if (!strcmp(sk->names[j], "LeftLeg")) knee = j;
    ck_assert_int_ge(knee, 0);
    /* Twist the shin 90 degrees about its own axis (knee to ankle). */
    float *local = malloc(12 * (size_t)J * sizeof *local), *bones = malloc(12 * (size_t)J * sizeof *bones);
    memcpy(local, sk->rest_local, 12 * (size_t)J * sizeof *local);
    const float *o = sk->rest_local + 12 * (knee + 1); /* LeftFoot's offset: the shin's direction */
    double ax[3] = {o[3], o[7], o[11]}, n = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    for (int i = 0; i < 3; i++) ax[i] /= n;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) {
            double e = ax[i] * ax[k];
            if (i != k) e += (((i + 1) % 3 == k) ? -1 : 1) * ax[3 - i - k];
            local[12 * knee + 4 * i + k] = (float)e; /* R = a a^T + [a]x, 90 degrees */
        }
    ck_assert_int_eq(ins_synth_bones_from_local(bones, sk, local), INS_OK);
    const ins_io_mesh *m = &character.mesh;
    float *out = malloc(3 * V * sizeof *out);
    double rest = ins_mc_enclosed_volume(m->positions, V, m->faces, m->num_faces), vol[2];
    for (int d = 0; d < 2; d++) {
        ins_synth_skin(out, m->positions, character.joints, character.weights, V, bones, J, (ins_synth_deform)d);
        vol[d] = ins_mc_enclosed_volume(out, V, m->faces, m->num_faces);
    }
    printf("twist: rest %.6f, lbs %.6f, dqs %.6f m^3\n", rest, vol[0], vol[1]);
    ck_assert_msg(vol[0] < rest - 1e-5, "LBS should lose volume in a twist");
    ck_assert_msg(fabs(vol[1] - rest) < 0.5 * fabs(vol[0] - rest), "DQS should keep more volume than LBS");
    free(local);
    free(bones);
    free(out);
}
END_TEST

static void check_dataset(const char *dir, int frames)
{
    ins_dataset *d;
    ck_assert_msg(ins_dataset_open(&d, dir) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(ins_dataset_num_frames(d), frames);
    ck_assert_int_eq(ins_dataset_num_bones(d), INS_SYNTH_PROCEDURAL_JOINTS);
    ck_assert(ins_dataset_has_correspondence(d));
    ck_assert_str_eq(ins_dataset_joint_name(d, 0), "Hips");
    for (int f = 0; f < frames; f++) {
        char path[4096];
        ins_dataset_frame_path(d, f, path, sizeof path);
        ins_io_mesh m = {0};
        ck_assert_msg(ins_io_mesh_read(path, &m) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
        ck_assert_uint_eq(m.num_vertices, character.mesh.num_vertices);
        ck_assert_uint_eq(m.num_faces, character.mesh.num_faces);
        assert_watertight_one_piece(m.positions, m.num_vertices, m.faces, m.num_faces);
        /* The bones are rigid. */
        const float *b = ins_dataset_bones(d, f);
        for (int j = 0; j < INS_SYNTH_PROCEDURAL_JOINTS; j++) {
            const float *r = b + 12 * j;
            for (int i = 0; i < 3; i++)
                for (int k = 0; k < 3; k++) {
                    double dot = r[4 * i] * r[4 * k] + r[4 * i + 1] * r[4 * k + 1] + r[4 * i + 2] * r[4 * k + 2];
                    ck_assert_float_eq_tol(dot, i == k, 1e-4);
                }
        }
        ins_io_mesh_free(&m);
    }
    ins_dataset_free(d);
    char *rest = ins_test_path_join(dir, "rest/skin.safetensors");
    ins_st_file *st;
    ins_st_tensor t;
    ck_assert_int_eq(ins_st_read(&st, rest), INS_OK);
    ck_assert(ins_st_get(st, "weights", &t));
    ck_assert_int_eq(t.shape[0], (int64_t)character.mesh.num_vertices);
    ck_assert_int_eq(t.shape[1], INS_SYNTH_PROCEDURAL_JOINTS);
    ins_st_free(st);
    free(rest);
}

static void synth_to(const char *dir, const char *spec, int frames, ins_synth_deform deform)
{
    ins_io_motion m;
    ck_assert_msg(ins_synth_motion(&m, &character.skeleton, spec, frames, 7) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(m.num_frames, frames);
    ins_synth_dataset_options o = {.deform = deform, .motion_name = spec};
    ck_assert_msg(ins_synth_dataset_write(dir, &character, &m, &o) == INS_OK, "%s", ins_last_error());
    ins_io_motion_free(&m);
}

START_TEST(walk_dataset_opens)
{
    char *tmp = ins_test_temp_dir_make();
    char *dir = ins_test_path_join(tmp, "walk");
    synth_to(dir, "walk", 4, INS_SYNTH_DEFORM_LBS);
    check_dataset(dir, 4);
    /* A second write into the now non-empty directory is refused. */
    ins_io_motion m;
    ck_assert_int_eq(ins_synth_motion(&m, &character.skeleton, "walk", 2, 0), INS_OK);
    ck_assert_int_eq(ins_synth_dataset_write(dir, &character, &m, NULL), INS_ERR_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_last_error(), "not empty"));
    ins_io_motion_free(&m);
    free(dir);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

START_TEST(every_procedural_motion_poses_the_body)
{
    static const char *specs[] = {"walk", "squat", "arms", "twist", "kick", "random"};
    const ins_io_skeleton *sk = &character.skeleton;
    int J = sk->num_joints;
    float *bones = malloc(12 * (size_t)J * sizeof *bones);
    for (size_t k = 0; k < sizeof specs / sizeof *specs; k++) {
        ins_io_motion m;
        ck_assert_msg(ins_synth_motion(&m, sk, specs[k], 20, 3) == INS_OK, "%s", ins_last_error());
        double moved = 0;
        for (int f = 0; f < m.num_frames; f++) {
            ck_assert_int_eq(ins_io_motion_bones(sk, &m, f, bones), INS_IO_STATUS_OK);
            for (int j = 0; j < J; j++) {
                const float *b = bones + 12 * j;
                moved = fmax(moved, fabs(b[0] - 1) + fabs(b[5] - 1) + fabs(b[10] - 1));
            }
        }
        ck_assert_msg(moved > 0.1, "%s barely moves", specs[k]);
        ins_io_motion_free(&m);
    }
    /* Seeded: the same seed gives the same random motion, another seed another. */
    ins_io_motion a, b, c;
    ck_assert_int_eq(ins_synth_motion(&a, sk, "random", 10, 5), INS_OK);
    ck_assert_int_eq(ins_synth_motion(&b, sk, "random", 10, 5), INS_OK);
    ck_assert_int_eq(ins_synth_motion(&c, sk, "random", 10, 6), INS_OK);
    ck_assert(!memcmp(a.local, b.local, 10 * 12 * (size_t)J * sizeof(float)));
    ck_assert(memcmp(a.local, c.local, 10 * 12 * (size_t)J * sizeof(float)));
    ins_io_motion_free(&a);
    ins_io_motion_free(&b);
    ins_io_motion_free(&c);
    ck_assert_int_eq(ins_synth_motion(&a, sk, "moonwalk", 4, 0), INS_ERR_INVALID);
    ck_assert_int_eq(ins_synth_motion(&a, sk, "walk", 0, 0), INS_ERR_INVALID);
    free(bones);
}
END_TEST

START_TEST(bvh_dataset_dqs)
{
    const char *path = cmu_bvh();
    if (!path) return;
    char *tmp = ins_test_temp_dir_make();
    char *dir = ins_test_path_join(tmp, "bvh");
    synth_to(dir, path, 3, INS_SYNTH_DEFORM_DQS);
    check_dataset(dir, 3);
    free(dir);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

START_TEST(bvh_with_other_joints_is_refused)
{
    const char *path = cmu_bvh();
    if (!path) return;
    /* The clip's skeleton with one joint renamed. */
    ins_io_buffer buf = {0};
    ck_assert_int_eq(ins_io_file_read(&buf, path), INS_IO_STATUS_OK);
    char *text = malloc(buf.size + 1);
    memcpy(text, buf.data, buf.size);
    text[buf.size] = 0;
    char *p = strstr(text, "JOINT Neck1");
    ck_assert_ptr_nonnull(p);
    memcpy(p + 6, "Nock1", 5);
    char *tmp = ins_test_temp_dir_make();
    char *bvh = ins_test_path_join(tmp, "renamed.bvh");
    ins_test_write_file(bvh, text, buf.size);
    ins_io_motion m;
    ck_assert_int_eq(ins_synth_motion(&m, &character.skeleton, bvh, 3, 0), INS_ERR_MISMATCH);
    ck_assert_ptr_nonnull(strstr(ins_last_error(), "Neck1"));
    free(bvh);
    free(text);
    ins_io_buffer_free(&buf);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

START_TEST(gltf_character_dataset)
{
    const char *glb = ins_test_data_path("CesiumMan.glb");
    if (!glb) return;
    ins_synth_character g;
    ins_io_motion m;
    ck_assert_msg(ins_synth_character_gltf(&g, &m, glb, "0", 3) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(m.num_frames, 3);
    ck_assert_int_eq(m.num_joints, g.skeleton.num_joints);
    char *tmp = ins_test_temp_dir_make();
    ck_assert_msg(ins_synth_dataset_write(tmp, &g, &m, NULL) == INS_OK, "%s", ins_last_error());
    ins_dataset *d;
    ck_assert_msg(ins_dataset_open(&d, tmp) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(ins_dataset_num_frames(d), 3);
    ck_assert_int_eq(ins_dataset_num_bones(d), g.skeleton.num_joints);
    ins_dataset_free(d);
    ins_io_motion_free(&m);
    ins_synth_character_free(&g);
    ck_assert_int_eq(ins_synth_character_gltf(&g, &m, glb, "no-such-animation", 3), INS_ERR_INVALID);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

static Suite *synth_suite(void)
{
    Suite *s = suite_create("synth");
    TCase *tc = tcase_create("synth");
    tcase_add_checked_fixture(tc, build, release);
    tcase_add_test(tc, rest_mesh_is_one_watertight_piece);
    tcase_add_test(tc, skeleton_matches_cmu_bvh);
    tcase_add_test(tc, skin_weights_are_normalised);
    tcase_add_test(tc, identity_bones_reproduce_rest);
    tcase_add_test(tc, dqs_equals_lbs_for_a_rigid_motion);
    tcase_add_test(tc, dqs_keeps_more_volume_in_a_twist);
    tcase_add_test(tc, walk_dataset_opens);
    tcase_add_test(tc, every_procedural_motion_poses_the_body);
    tcase_add_test(tc, bvh_dataset_dqs);
    tcase_add_test(tc, bvh_with_other_joints_is_refused);
    tcase_add_test(tc, gltf_character_dataset);
    suite_add_tcase(s, tc);
    return s;
}

int main(void) { return ins_test_run_suite(synth_suite()); }
