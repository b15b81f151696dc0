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

/* R = Rx(deg), t = 0. */
static void synth_test_rx(double R[12], double deg)
{
    double c = cos(deg * M_PI / 180), s = sin(deg * M_PI / 180);
    double r[12] = {1, 0, 0, 0, 0, c, -s, 0, 0, s, c, 0};
    memcpy(R, r, sizeof r);
}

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

/* ------------------------------------------------------------ skirt */

static void skirt_build(ins_synth_character *c)
{
    ins_synth_procedural_options o = {.cloth = INS_SYNTH_CLOTH_SKIRT};
    ck_assert_msg(ins_synth_character_procedural(c, &o) == INS_OK, "%s", ins_last_error());
}

START_TEST(skirt_mesh_is_one_watertight_piece)
{
    ins_synth_character c;
    skirt_build(&c);
    const ins_io_mesh *m = &c.mesh;
    assert_watertight_one_piece(m->positions, m->num_vertices, m->faces, m->num_faces);
    ck_assert_ptr_nonnull(c.skirt.weight);
    ck_assert_msg(m->num_vertices > character.mesh.num_vertices, "the skirt adds surface");
    /* The skirt encloses the thighs: more volume than the plain body. */
    double vol = ins_mc_enclosed_volume(m->positions, m->num_vertices, m->faces, m->num_faces);
    double plain = ins_mc_enclosed_volume(character.mesh.positions, character.mesh.num_vertices,
                                          character.mesh.faces, character.mesh.num_faces);
    ck_assert_msg(vol > plain + 0.02, "volume %g, without skirt %g", vol, plain);
    size_t hem = 0, zero = 0;
    for (size_t v = 0; v < m->num_vertices; v++) {
        float w = c.skirt.weight[v], y = m->positions[3 * v + 1];
        ck_assert(w >= 0 && w <= 1);
        hem += w > 0.9f;
        zero += w == 0;
        if (y > 1.2f) ck_assert_msg(w == 0, "vertex at y = %g has cloth weight %g", y, w); /* above the waist */
        if (y < 0.3f) ck_assert_msg(w == 0, "vertex at y = %g has cloth weight %g", y, w); /* shins, feet */
    }
    printf("skirt: %zu vertices, %zu faces, %zu hem (c > 0.9), %zu not cloth\n", m->num_vertices,
           m->num_faces, hem, zero);
    ck_assert_msg(hem > 300, "%zu hem vertices", hem);
    ck_assert_msg(zero > m->num_vertices / 2, "%zu vertices without cloth", zero);
    ins_synth_character_free(&c);
}
END_TEST

START_TEST(skirt_rule_is_not_skinning)
{
    ins_synth_character c;
    skirt_build(&c);
    const ins_io_skeleton *sk = &c.skeleton;
    size_t V = c.mesh.num_vertices;
    int J = sk->num_joints;
    float *bones = malloc(12 * (size_t)J * sizeof *bones), *posed = malloc(3 * V * sizeof *posed);
    float *skinned = malloc(3 * V * sizeof *skinned), *lbs = malloc(3 * V * sizeof *lbs);
    /* Identity bones: the rest mesh. */
    float *id = identity_bones(J);
    ins_synth_pose(posed, &c, id, INS_SYNTH_DEFORM_DQS);
    for (size_t i = 0; i < 3 * V; i++) ck_assert_float_eq_tol(posed[i], c.mesh.positions[i], 1e-6);
    free(id);
    /* Two poses: the kick's peak (right thigh up 75 degrees), and the whole body pitched
     * forward 30 degrees about the hips (the hem should keep hanging down). */
    ins_io_motion m;
    ck_assert_int_eq(ins_synth_motion(&m, sk, "kick", 20, 0), INS_OK);
    float *pitch = malloc(12 * (size_t)J * sizeof *pitch);
    memcpy(pitch, sk->rest_local, 12 * (size_t)J * sizeof *pitch);
    double R[12];
    synth_test_rx(R, 30);
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) pitch[4 * i + k] = (float)R[4 * i + k];
    for (int pose = 0; pose < 2; pose++) {
        if (pose == 0) ck_assert_int_eq(ins_io_motion_bones(sk, &m, 10, bones), INS_IO_STATUS_OK);
        else ck_assert_int_eq(ins_synth_bones_from_local(bones, sk, pitch), INS_OK);
        for (int d = 0; d < 2; d++) {
            ins_synth_pose(posed, &c, bones, (ins_synth_deform)d);
            ins_synth_skin(skinned, c.mesh.positions, c.joints, c.weights, V, bones, J, (ins_synth_deform)d);
            for (size_t v = 0; v < V; v++)
                if (c.skirt.weight[v] == 0)
                    for (int i = 0; i < 3; i++) ck_assert_msg(posed[3 * v + i] == skinned[3 * v + i], "vertex %zu", v);
        }
        /* Hem vertices against LBS with their own weights. */
        ins_synth_pose(posed, &c, bones, INS_SYNTH_DEFORM_LBS);
        ins_synth_skin(lbs, c.mesh.positions, c.joints, c.weights, V, bones, J, INS_SYNTH_DEFORM_LBS);
        size_t hem = 0, far = 0;
        double sum = 0, worst = 0;
        for (size_t v = 0; v < V; v++) {
            if (c.skirt.weight[v] <= 0.9f) continue;
            double d2 = 0;
            for (int i = 0; i < 3; i++) d2 += (posed[3 * v + i] - lbs[3 * v + i]) * (posed[3 * v + i] - lbs[3 * v + i]);
            double d = sqrt(d2);
            hem++;
            far += d > 0.01;
            sum += d;
            worst = fmax(worst, d);
        }
        printf("skirt %s: %zu of %zu hem vertices > 1 cm from LBS, mean %.3f m, max %.3f m\n",
               pose ? "pitch" : "kick", far, hem, sum / hem, worst);
        if (pose == 0) {
            ck_assert_msg(far > hem / 3, "%zu of %zu", far, hem);
            ck_assert_msg(sum / hem > 0.02 && worst > 0.08, "mean %g, max %g", sum / hem, worst);
        } else {
            /* All but the hem next to the legs, which goes with the thighs. */
            ck_assert_msg(far > 3 * hem / 4 && sum / hem > 0.05, "%zu of %zu, mean %g", far, hem, sum / hem);
            /* Hanging: the hem's mean lies below the pelvis-rigid hem's mean height... */
            double ylbs = 0, ycloth = 0;
            for (size_t v = 0; v < V; v++)
                if (c.skirt.weight[v] > 0.9f) {
                    ylbs += lbs[3 * v + 1];
                    ycloth += posed[3 * v + 1];
                }
            ck_assert_msg(ycloth < ylbs - 0.01 * hem, "cloth hem %g, LBS hem %g", ycloth / hem, ylbs / hem);
        }
        /* No tearing: no posed edge much longer than LBS's longest (the kicked thigh stretches
         * the hem's underside under both), and edges in the waist band barely stretch. */
        double longest[2] = {0, 0}, waist[2] = {0, 0};
        for (size_t f = 0; f < c.mesh.num_faces; f++)
            for (int e = 0; e < 3; e++) {
                uint32_t a = c.mesh.faces[3 * f + e], b = c.mesh.faces[3 * f + (e + 1) % 3];
                double l[2] = {0, 0}, r = 0;
                for (int i = 0; i < 3; i++) {
                    double q = posed[3 * a + i] - posed[3 * b + i], w = lbs[3 * a + i] - lbs[3 * b + i];
                    double o = c.mesh.positions[3 * a + i] - c.mesh.positions[3 * b + i];
                    l[0] += q * q;
                    l[1] += w * w;
                    r += o * o;
                }
                for (int k = 0; k < 2; k++) longest[k] = fmax(longest[k], sqrt(l[k]));
                float ca = c.skirt.weight[a], cb = c.skirt.weight[b];
                if (ca < 0.3f && cb < 0.3f && (ca > 0 || cb > 0) && c.mesh.positions[3 * a + 1] > 1.0f)
                    for (int k = 0; k < 2; k++) waist[k] = fmax(waist[k], sqrt(l[k] / r));
            }
        printf("skirt %s: longest edge %.4f m (LBS %.4f m), waist band stretch at most %.3f (LBS %.3f)\n",
               pose ? "pitch" : "kick", longest[0], longest[1], waist[0], waist[1]);
        /* (On the pitch the hem's underside behind the legs, where the hanging cloth crosses
         * the thighs, stretches to about 14 cm edges: README "Skirt", limits.) */
        if (pose == 0)
            ck_assert_msg(longest[0] < 1.25 * longest[1], "longest edge %g m, LBS %g m", longest[0], longest[1]);
        else
            ck_assert_msg(longest[0] < 0.2, "longest edge %g m", longest[0]);
        ck_assert_msg(waist[0] > 0 && waist[0] < waist[1] + 0.25, "waist band stretch %g, LBS %g", waist[0], waist[1]);
    }
    ins_io_motion_free(&m);
    free(pitch);
    free(bones);
    free(posed);
    free(skinned);
    free(lbs);
    ins_synth_character_free(&c);
}
END_TEST

/* ------------------------------------------------------------ texture and UVs */

START_TEST(texture_and_uvs)
{
    const ins_io_mesh *m = &character.mesh;
    size_t V = m->num_vertices;
    ck_assert_ptr_nonnull(m->uvs);
    ck_assert_ptr_nonnull(character.texture.pixels);
    ck_assert_int_eq(character.texture.width, 1120);
    ck_assert_int_eq(character.texture.height, 640);
    /* Every part's tile gets vertices (27 parts in 7 x 4 tiles); the crown is in HEAD's (6). */
    int tiles[28] = {0};
    size_t top = 0;
    for (size_t v = 0; v < V; v++) {
        float u = m->uvs[2 * v], w = m->uvs[2 * v + 1];
        ck_assert_msg(u >= 0 && u <= 1 && w >= 0 && w <= 1, "vertex %zu: uv (%g, %g)", v, u, w);
        tiles[(int)(w * 4) * 7 + (int)(u * 7)]++;
        if (m->positions[3 * v + 1] > m->positions[3 * top + 1]) top = v;
    }
    /* (NECK's cone, tile 4, lies inside the chest and Neck1 and owns no surface.) */
    for (int k = 0; k < 27; k++)
        if (k != 4) ck_assert_msg(tiles[k] > 0, "tile %d has no vertices", k);
    ck_assert_int_eq(tiles[27], 0);
    ck_assert_int_eq((int)(m->uvs[2 * top + 1] * 4) * 7 + (int)(m->uvs[2 * top] * 7), 6);
    /* Written with the dataset: the PNG and "uv". */
    char *tmp = ins_test_temp_dir_make();
    char *dir = ins_test_path_join(tmp, "tex");
    synth_to(dir, "walk", 1, INS_SYNTH_DEFORM_LBS);
    char *png = ins_test_path_join(dir, "rest/texture.png"), *skin = ins_test_path_join(dir, "rest/skin.safetensors");
    ins_io_image8 im = {0};
    ck_assert_msg(ins_io_png_read(png, &im) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_int_eq(im.width, 1120);
    ck_assert_int_eq(im.height, 640);
    ck_assert(!memcmp(im.pixels, character.texture.pixels, (size_t)im.width * im.height * 3));
    /* Neighbouring tiles have different colours. */
    const uint8_t *a = im.pixels + 3 * (20 * 1120 + 20), *b = im.pixels + 3 * (20 * 1120 + 180);
    ck_assert(memcmp(a, b, 3));
    ins_st_file *st;
    ins_st_tensor t;
    ck_assert_int_eq(ins_st_read(&st, skin), INS_OK);
    ck_assert(ins_st_get(st, "uv", &t));
    ck_assert_int_eq(t.shape[0], (int64_t)V);
    ck_assert_int_eq(t.shape[1], 2);
    ins_st_free(st);
    ins_io_image8_free(&im);
    free(png);
    free(skin);
    free(dir);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

/* ------------------------------------------------------------ random motion on any skeleton */

START_TEST(random_motion_on_gltf_skeleton)
{
    const char *glb = ins_test_data_path("CesiumMan.glb");
    if (!glb) return;
    ins_synth_character g;
    ck_assert_msg(ins_synth_character_gltf(&g, NULL, glb, NULL, 0) == INS_OK, "%s", ins_last_error());
    const ins_io_skeleton *sk = &g.skeleton;
    int J = sk->num_joints, F = 20;
    ins_io_motion a, b, c;
    ck_assert_msg(ins_synth_motion(&a, sk, "random", F, 3) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(ins_synth_motion(&b, sk, "random", F, 3), INS_OK);
    ck_assert_int_eq(ins_synth_motion(&c, sk, "random", F, 4), INS_OK);
    ck_assert_int_eq(a.num_frames, F);
    ck_assert_int_eq(a.num_joints, J);
    ck_assert(!memcmp(a.local, b.local, (size_t)F * J * 12 * sizeof(float)));
    ck_assert(memcmp(a.local, c.local, (size_t)F * J * 12 * sizeof(float)));
    /* "anim:0+random": the character's own animation, then these random poses */
    ins_io_motion joined, anim;
    ins_synth_character g2;
    ck_assert_msg(ins_synth_motion_gltf(&joined, sk, "anim:0+random", F, 3, glb) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(ins_synth_character_gltf(&g2, &anim, glb, "0", F), INS_OK);
    ck_assert_int_eq(joined.num_frames, anim.num_frames + F);
    size_t per = (size_t)J * 12;
    ck_assert(!memcmp(joined.local, anim.local, (size_t)anim.num_frames * per * sizeof(float)));
    ck_assert(!memcmp(joined.local + (size_t)anim.num_frames * per, a.local, (size_t)F * per * sizeof(float)));
    ins_io_motion_free(&joined);
    ck_assert_int_eq(ins_synth_motion(&joined, sk, "anim:0+random", F, 3), INS_ERR_INVALID); /* no glTF given */
    ins_io_motion_free(&anim);
    ins_synth_character_free(&g2);
    /* Rigid bones; the root stays; the rest moves, by at most 35 degrees per axis per joint. */
    float *bones = malloc(12 * (size_t)J * sizeof *bones);
    double moved = 0;
    for (int f = 0; f < F; f++) {
        ck_assert_int_eq(ins_io_motion_bones(sk, &a, f, bones), INS_IO_STATUS_OK);
        for (int j = 0; j < J; j++) {
            const float *r = bones + 12 * j;
            for (int i = 0; i < 3; i++)
                for (int k = 0; k < 3; k++) {
                    double dot = r[4 * i] * r[4 * k] + r[4 * i + 1] * r[4 * k + 1] + r[4 * i + 2] * r[4 * k + 2];
                    ck_assert_msg(fabs(dot - (i == k)) < 1e-4, "frame %d joint %d not rigid", f, j);
                }
            double tr = r[0] + r[5] + r[10];
            if (sk->parents[j] < 0) ck_assert_msg(tr > 3 - 1e-5, "the root turns");
            moved = fmax(moved, acos(fmax(-1, fmin(1, (tr - 1) / 2))) * 180 / M_PI);
        }
        const float *L = a.local + (size_t)f * J * 12;
        for (int j = 0; j < J; j++)
            for (int i = 0; i < 3; i++) /* offsets kept */
                ck_assert_float_eq_tol(L[12 * j + 4 * i + 3], sk->rest_local[12 * j + 4 * i + 3], 1e-6);
    }
    ck_assert_msg(moved > 20, "largest bone rotation %g degrees", moved);
    /* A dataset from it, with CesiumMan's own texture and UVs. */
    char *tmp = ins_test_temp_dir_make();
    ins_synth_dataset_options o = {.motion_name = "random"};
    ck_assert_msg(ins_synth_dataset_write(tmp, &g, &a, &o) == INS_OK, "%s", ins_last_error());
    char *png = ins_test_path_join(tmp, "rest/texture.png");
    ins_io_image8 im = {0};
    ck_assert_msg(ins_io_png_read(png, &im) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_int_eq(im.width, g.texture.width);
    ck_assert_ptr_nonnull(g.mesh.uvs);
    ins_io_image8_free(&im);
    free(png);
    ins_test_temp_dir_remove(tmp);
    free(bones);
    ins_io_motion_free(&a);
    ins_io_motion_free(&b);
    ins_io_motion_free(&c);
    ins_synth_character_free(&g);
}
END_TEST

/* ------------------------------------------------------------------- the limb */

static ins_synth_character limb;

static void limb_build(void)
{
    ck_assert_msg(ins_synth_character_limb(&limb, NULL) == INS_OK, "%s", ins_last_error());
}

static void limb_release(void) { ins_synth_character_free(&limb); }

/* Rest-pose segments along +Y: the Middle joint at 0.35 m, Tip at 0.70 m. Vertices more
 * than LIMB_CLEAR from both ends of a segment are its own (the blend zones are 5 cm). */
#define LIMB_MIDDLE_Y 0.35f
#define LIMB_TIP_Y 0.70f
#define LIMB_CLEAR 0.06f

START_TEST(limb_mesh_is_one_watertight_piece)
{
    const ins_io_mesh *m = &limb.mesh;
    assert_watertight_one_piece(m->positions, m->num_vertices, m->faces, m->num_faces);
    ck_assert_msg(m->num_vertices > 500 && m->num_vertices < 5000, "%zu vertices", m->num_vertices);
    /* Outward-facing triangles: a positive volume, about a 9 cm-radius rod 1.1 m long. */
    double vol = ins_mc_enclosed_volume(m->positions, m->num_vertices, m->faces, m->num_faces);
    ck_assert_msg(vol > 0.015 && vol < 0.04, "volume %g m^3", vol);
    ck_assert_msg(limb.height > 1.0 && limb.height < 1.3, "length %g", limb.height);
    const ins_io_skeleton *sk = &limb.skeleton;
    ck_assert_int_eq(sk->num_joints, INS_SYNTH_LIMB_JOINTS);
    ck_assert_str_eq(sk->names[1], "Middle");
    ck_assert_int_eq(sk->parents[0], -1);
    ck_assert_int_eq(sk->parents[2], 1);
    ck_assert_float_eq_tol(sk->rest_joints[7], LIMB_TIP_Y, 1e-6);
    /* The segments differ in thickness: the widest point of each, root > middle's bulge
     * > tip. */
    double widest[3] = {0, 0, 0};
    for (size_t v = 0; v < m->num_vertices; v++) {
        const float *p = m->positions + 3 * v;
        int seg = p[1] < LIMB_MIDDLE_Y ? 0 : p[1] < LIMB_TIP_Y ? 1 : 2;
        widest[seg] = fmax(widest[seg], hypot(p[0], p[2]));
    }
    ck_assert_msg(widest[1] > widest[0] + 0.004 && widest[0] > widest[2] + 0.01, "radii %g %g %g", widest[0],
                  widest[1], widest[2]);
    ck_assert_ptr_nonnull(m->uvs);
    ck_assert_ptr_nonnull(limb.texture.pixels);
}
END_TEST

START_TEST(limb_weights_follow_the_segments)
{
    const ins_io_mesh *m = &limb.mesh;
    size_t V = m->num_vertices, counted[3] = {0, 0, 0}, blended = 0;
    float *dense = malloc(V * INS_SYNTH_LIMB_JOINTS * sizeof *dense);
    ins_synth_weights_dense(dense, &limb);
    for (size_t v = 0; v < V; v++) {
        float y = m->positions[3 * v + 1];
        const float *w = dense + INS_SYNTH_LIMB_JOINTS * v;
        ck_assert_float_eq_tol(w[0] + w[1] + w[2], 1, 1e-5);
        int seg = y < LIMB_MIDDLE_Y - LIMB_CLEAR                                 ? 0
                  : y > LIMB_MIDDLE_Y + LIMB_CLEAR && y < LIMB_TIP_Y - LIMB_CLEAR ? 1
                  : y > LIMB_TIP_Y + LIMB_CLEAR                                  ? 2
                                                                                 : -1;
        if (seg >= 0) {
            ck_assert_msg(w[seg] == 1.0f, "vertex %zu at y = %g: weights %g %g %g", v, y, w[0], w[1], w[2]);
            counted[seg]++;
        }
        /* Smooth: near a joint both bones share the vertex. */
        if (w[0] > 0.2f && w[1] > 0.2f) blended++;
    }
    for (int s = 0; s < 3; s++) ck_assert_msg(counted[s] > V / 10, "segment %d: %zu vertices", s, counted[s]);
    ck_assert_msg(blended > 20, "%zu vertices blend the root and middle bones", blended);
    free(dense);
}
END_TEST

/* The local rotation angle (degrees) of `joint` in frame f about axis 2 (Z) or 0 (X). */
static double local_angle(const ins_io_motion *m, int f, int joint, int axis)
{
    const float *L = m->local + ((size_t)f * m->num_joints + joint) * 12;
    return (axis == 2 ? atan2(L[4], L[0]) : atan2(L[9], L[10])) * 180 / M_PI;
}

/* Every frame's two bend angles within [lo, hi] degrees; 1 when they are the same in every
 * frame (lockstep). */
static int assert_bend_angles(const ins_io_motion *m, double lo, double hi)
{
    int lockstep = 1;
    for (int f = 0; f < m->num_frames; f++) {
        double a = local_angle(m, f, 1, 2), b = local_angle(m, f, 2, 0);
        ck_assert_msg(a >= lo - 1e-3 && a <= hi + 1e-3 && b >= lo - 1e-3 && b <= hi + 1e-3, "frame %d: %g %g", f,
                      a, b);
        if (fabs(a - b) > 1) lockstep = 0;
    }
    return lockstep;
}

START_TEST(limb_bend_moves_middle_and_tip_not_root)
{
    const ins_io_skeleton *sk = &limb.skeleton;
    const ins_io_mesh *rest = &limb.mesh;
    int F = 6, J = sk->num_joints;
    size_t V = rest->num_vertices;
    ins_io_motion m;
    ck_assert_msg(ins_synth_motion(&m, sk, "bend:30:60", F, 1) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(m.num_frames, F);
    float *bones = malloc(12 * (size_t)J * sizeof *bones), *posed = malloc(3 * V * sizeof *posed);
    ck_assert_msg(!assert_bend_angles(&m, 30, 60), "the two joints bend in lockstep");
    for (int f = 0; f < F; f++) {
        ck_assert_int_eq(ins_io_motion_bones(sk, &m, f, bones), INS_IO_STATUS_OK);
        for (int k = 0; k < 12; k++) ck_assert_float_eq_tol(bones[k], k % 5 == 0, 1e-6); /* root: identity */
        for (int d = 0; d < 2; d++) {
            ins_synth_pose(posed, &limb, bones, d ? INS_SYNTH_DEFORM_DQS : INS_SYNTH_DEFORM_LBS);
            double root_moved = 0, mid_moved = INFINITY, tip_moved = INFINITY;
            for (size_t v = 0; v < V; v++) {
                const float *p = rest->positions + 3 * v, *q = posed + 3 * v;
                double dist = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                   (p[2] - q[2]) * (p[2] - q[2]));
                if (p[1] < LIMB_MIDDLE_Y - LIMB_CLEAR) root_moved = fmax(root_moved, dist);
                else if (p[1] > LIMB_MIDDLE_Y + 1.5 * LIMB_CLEAR && p[1] < LIMB_TIP_Y - LIMB_CLEAR)
                    mid_moved = fmin(mid_moved, dist);
                else if (p[1] > LIMB_TIP_Y + LIMB_CLEAR) tip_moved = fmin(tip_moved, dist);
            }
            /* The root segment stays; each vertex past the middle joint moves (a 30 degree turn
             * 12 cm from the joint moves a vertex at least 6 cm, less its radius' share). */
            ck_assert_msg(root_moved < 1e-6, "frame %d: the root segment moved %g m", f, root_moved);
            ck_assert_msg(mid_moved > 0.02, "frame %d: a middle vertex moved only %g m", f, mid_moved);
            ck_assert_msg(tip_moved > 0.1, "frame %d: a tip vertex moved only %g m", f, tip_moved);
        }
    }
    /* Another seed: other angles in the same range; another range: angles in it. */
    ins_io_motion m2, m3;
    ck_assert_int_eq(ins_synth_motion(&m2, sk, "bend:30:60", F, 2), INS_OK);
    ck_assert(memcmp(m.local, m2.local, (size_t)F * J * 12 * sizeof(float)));
    ck_assert_int_eq(ins_synth_motion(&m3, sk, "bend:60:90", F, 1), INS_OK);
    assert_bend_angles(&m3, 60, 90);
    ins_io_motion_free(&m2);
    ins_io_motion_free(&m3);
    free(bones);
    free(posed);
    ins_io_motion_free(&m);
}
END_TEST

START_TEST(limb_motion_specs)
{
    const ins_io_skeleton *sk = &limb.skeleton;
    int J = sk->num_joints;
    size_t per = (size_t)J * 12;
    ins_io_motion a, b, c;
    /* Joined: bend's frames, then random's (the generic random poses, root at rest). */
    ck_assert_msg(ins_synth_motion(&a, sk, "bend:0:45+random", 4, 3) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(a.num_frames, 8);
    ck_assert_int_eq(ins_synth_motion(&b, sk, "bend:0:45", 4, 3), INS_OK);
    ck_assert_int_eq(ins_synth_motion(&c, sk, "random", 4, 3), INS_OK);
    ck_assert(!memcmp(a.local, b.local, 4 * per * sizeof(float)));
    ck_assert(!memcmp(a.local + 4 * per, c.local, 4 * per * sizeof(float)));
    ins_io_motion_free(&a);
    ins_io_motion_free(&b);
    ins_io_motion_free(&c);
    /* Plain "bend" is 0 to 90 degrees. */
    ck_assert_int_eq(ins_synth_motion(&a, sk, "bend", 5, 1), INS_OK);
    for (int f = 0; f < 5; f++) {
        double ang = local_angle(&a, f, 1, 2);
        ck_assert_msg(ang >= -1e-3 && ang <= 90 + 1e-3 && ang >= 18 * f - 1e-3, "frame %d: %g", f, ang);
    }
    ins_io_motion_free(&a);
    static const char *bad[] = {"bend:60:30", "bend:", "bend:10", "bend:0:30:5", "bend:x:30", "bend:0:200",
                                "bend:0:nan", "bends", "walk"};
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++)
        ck_assert_msg(ins_synth_motion(&a, sk, bad[k], 4, 1) == INS_ERR_INVALID, "%s accepted", bad[k]);
    /* bend needs the limb's joints. */
    ins_synth_character body;
    ck_assert_int_eq(ins_synth_character_procedural(&body, &(ins_synth_procedural_options){.cells = 40}), INS_OK);
    ck_assert_int_eq(ins_synth_motion(&a, &body.skeleton, "bend", 4, 1), INS_ERR_INVALID);
    ck_assert_ptr_nonnull(strstr(ins_last_error(), "limb"));
    ins_synth_character_free(&body);
    /* No cloth on the limb. */
    ck_assert_int_eq(ins_synth_character_limb(&body, &(ins_synth_procedural_options){.cloth = INS_SYNTH_CLOTH_SKIRT}),
                     INS_ERR_INVALID);
}
END_TEST

START_TEST(limb_dataset_opens)
{
    char *tmp = ins_test_temp_dir_make();
    ins_io_motion m;
    ck_assert_int_eq(ins_synth_motion(&m, &limb.skeleton, "bend:0:60", 3, 1), INS_OK);
    ins_synth_dataset_options o = {.deform = INS_SYNTH_DEFORM_DQS, .character_name = "limb", .motion_name = "bend:0:60"};
    ck_assert_msg(ins_synth_dataset_write(tmp, &limb, &m, &o) == INS_OK, "%s", ins_last_error());
    ins_dataset *d;
    ck_assert_msg(ins_dataset_open(&d, tmp) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(ins_dataset_num_frames(d), 3);
    ck_assert_int_eq(ins_dataset_num_bones(d), INS_SYNTH_LIMB_JOINTS);
    ck_assert_str_eq(ins_dataset_joint_name(d, 2), "Tip");
    for (int f = 0; f < 3; f++) {
        char path[4096];
        ins_dataset_frame_path(d, f, path, sizeof path);
        ins_io_mesh fm = {0};
        ck_assert_msg(ins_io_mesh_read(path, &fm) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
        ck_assert_uint_eq(fm.num_vertices, limb.mesh.num_vertices);
        assert_watertight_one_piece(fm.positions, fm.num_vertices, fm.faces, fm.num_faces);
        ins_io_mesh_free(&fm);
    }
    ins_dataset_free(d);
    char *skin = ins_test_path_join(tmp, "rest/skin.safetensors");
    ins_st_file *st;
    ins_st_tensor t;
    ck_assert_int_eq(ins_st_read(&st, skin), INS_OK);
    ck_assert(ins_st_get(st, "weights", &t));
    ck_assert_int_eq(t.shape[1], INS_SYNTH_LIMB_JOINTS);
    ck_assert(ins_st_get(st, "uv", &t));
    ins_st_free(st);
    free(skin);
    char *png = ins_test_path_join(tmp, "rest/texture.png");
    ins_io_image8 im = {0};
    ck_assert_msg(ins_io_png_read(png, &im) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_int_eq(im.width, 320);
    ins_io_image8_free(&im);
    free(png);
    ins_io_motion_free(&m);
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
    tcase_add_test(tc, skirt_mesh_is_one_watertight_piece);
    tcase_add_test(tc, skirt_rule_is_not_skinning);
    tcase_add_test(tc, texture_and_uvs);
    tcase_add_test(tc, random_motion_on_gltf_skeleton);
    suite_add_tcase(s, tc);
    TCase *tl = tcase_create("limb");
    tcase_add_checked_fixture(tl, limb_build, limb_release);
    tcase_add_test(tl, limb_mesh_is_one_watertight_piece);
    tcase_add_test(tl, limb_weights_follow_the_segments);
    tcase_add_test(tl, limb_bend_moves_middle_and_tip_not_root);
    tcase_add_test(tl, limb_motion_specs);
    tcase_add_test(tl, limb_dataset_opens);
    suite_add_tcase(s, tl);
    return s;
}

int main(void) { return ins_test_run_suite(synth_suite()); }
