/* rig-glb: the learned character as a skinned glTF rig, read back through the project's
 * glTF reader (io/gltf_skin.cpp) and skinned the way an engine does. The fixture's PINs are
 * the identity and its LBS network is fitted to the character's skin, so the INS repose is
 * pure LBS and the rig must match it; with PINs made non-identity, the correctives must
 * take away most of what the rig's skinning misses. */
#include "ins_test.h"

#include "export_fixture.h"
#include "ins_texprop.h"
#include "texprop_impl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FIXTURE_CELLS 28

static export_fixture fx;

static void setup(void) { ck_assert_int_eq(export_fixture_make(&fx, FIXTURE_CELLS), 0); }
static void teardown(void) { export_fixture_free(&fx); }

static ins_texprop_canonical canonical(void)
{
    ins_texprop_canonical c = {fx.mesh.positions, fx.mesh.uvs, fx.mesh.faces, fx.mesh.num_vertices,
                               fx.mesh.num_faces, fx.png.data, fx.png.size};
    return c;
}

static ins_texprop_motion *open_motion(const char *spec, int frames, uint64_t seed)
{
    ins_texprop_motion *mo;
    ins_texprop_motion_options o = {.num_frames = frames, .seed = seed};
    ck_assert_msg(ins_texprop_motion_open(&mo, fx.model, spec, &o) == INS_OK, "%s", ins_last_error());
    return mo;
}

static double max_distance(const float *a, const float *b, size_t V)
{
    double m = 0;
    for (size_t v = 0; v < V; v++) {
        double d = 0;
        for (int k = 0; k < 3; k++) d += ((double)a[3 * v + k] - b[3 * v + k]) * ((double)a[3 * v + k] - b[3 * v + k]);
        m = fmax(m, sqrt(d));
    }
    return m;
}

/* The file's own skinning of frame f of its animation (f = -1: the node pose), into out. */
static void skin_from_file(const ins_io_gltf_character *ch, int f, float *out)
{
    float bones[INS_MAX_BONES * 12];
    const ins_io_motion *mo = f < 0 ? &ch->node_pose : &ch->motion;
    ck_assert_int_eq(ins_io_motion_bones(&ch->skeleton, mo, f < 0 ? 0 : f, bones), INS_IO_STATUS_OK);
    ins_io_skin_positions(out, ch->mesh.positions, ch->joints, ch->weights, ch->mesh.num_vertices, bones,
                          ch->skeleton.num_joints);
}

START_TEST(rig_at_rest_is_the_canonical_mesh)
{
    char *tmp = ins_test_temp_dir_make(), *out = ins_test_path_join(tmp, "rig.glb");
    ins_texprop_canonical c = canonical();
    ins_texprop_rig_report rep;
    ck_assert_msg(ins_texprop_rig_export(out, fx.model, &c, NULL, NULL, &rep) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(rep.frames, 0);
    ck_assert_int_eq(rep.joints, ins_model_config(fx.model)->n_bones);
    ins_io_gltf_character ch;
    ck_assert_msg(ins_io_gltf_character_read(out, NULL, &ch) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    size_t V = fx.mesh.num_vertices;
    ck_assert_uint_eq(ch.mesh.num_vertices, V);
    ck_assert_int_eq(ch.skeleton.num_joints, rep.joints);
    ck_assert_ptr_nonnull(ch.texture.pixels); /* the texture travels with the rig */
    ck_assert_ptr_nonnull(ch.mesh.uvs);
    float *p = malloc(sizeof(float) * 3 * V);
    skin_from_file(&ch, -1, p);
    double d = max_distance(p, fx.mesh.positions, V);
    ck_assert_msg(d < 1e-5, "the rig at rest is %g from the canonical mesh", d);
    for (int j = 0; j < rep.joints; j++) /* the bind pose is the model's rest skeleton */
        for (int a = 0; a < 3; a++)
            ck_assert_float_eq_tol(ch.skeleton.rest_joints[3 * j + a], ins_model_rest_joints(fx.model)[3 * j + a], 1e-6);
    free(p);
    ins_io_gltf_character_free(&ch);
    ins_texprop_rig_report_free(&rep);
    free(out);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

START_TEST(weights_are_the_four_largest_renormalised)
{
    size_t V = fx.mesh.num_vertices;
    int J = ins_model_config(fx.model)->n_bones;
    uint8_t *jo = malloc(4 * V);
    float *w = malloc(sizeof(float) * 4 * V);
    ins_real *xc = malloc(sizeof(ins_real) * 3 * V), *full = malloc(sizeof(ins_real) * J * V);
    for (size_t i = 0; i < 3 * V; i++) xc[i] = fx.mesh.positions[i];
    ck_assert_int_eq(ins_texprop_rig_weights(fx.model, fx.mesh.positions, V, jo, w), INS_OK);
    ck_assert_int_eq(ins_skin_weights(fx.model, NULL, xc, (int)V, full), INS_OK);
    for (size_t v = 0; v < V; v++) {
        double sum = 0, top = 0;
        for (int k = 0; k < 4; k++) {
            sum += w[4 * v + k];
            top += full[J * v + jo[4 * v + k]];
            if (k) ck_assert(w[4 * v + k] <= w[4 * v + k - 1]);
            for (int i = 0; i < k; i++) ck_assert_int_ne(jo[4 * v + k], jo[4 * v + i]);
        }
        ck_assert_double_eq_tol(sum, 1, 1e-6);
        for (int j = 0; j < J; j++) { /* no joint left out weighs more than one kept */
            int kept = 0;
            for (int k = 0; k < 4; k++) kept |= jo[4 * v + k] == j;
            if (!kept) ck_assert(full[J * v + j] <= full[J * v + jo[4 * v + 3]] + 1e-7);
        }
        ck_assert_double_eq_tol(w[4 * v], full[J * v + jo[4 * v]] / top, 1e-5);
    }
    free(jo), free(w), free(xc), free(full);
}
END_TEST

/* Squared error over the P poses of vertex v's 4-joint skinning against its full one. */
static double vertex_error(const float *x, const ins_real *full, int J, const uint8_t *jo, const float *w,
                           const float *bones, int P)
{
    double e = 0;
    for (int p = 0; p < P; p++) {
        double d[3] = {0, 0, 0};
        for (int j = 0; j < J; j++) {
            const float *B = bones + 12 * ((size_t)J * p + j);
            double c = full[j];
            for (int k = 0; k < 4; k++) c -= jo[k] == j ? w[k] : 0;
            for (int a = 0; a < 3; a++) d[a] += c * (B[4 * a] * x[0] + B[4 * a + 1] * x[1] + B[4 * a + 2] * x[2] + B[4 * a + 3]);
        }
        e += d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    }
    return e;
}

/* The fixture's soft network (a few percent of weight past 4 joints at some vertices): the
 * fitted influences are valid slots (distinct joints, weights >= 0 summing to 1, largest
 * first), never worse than the 4 largest renormalised at any vertex, and much better at the
 * worst one. */
START_TEST(fitted_influences_beat_the_four_largest)
{
    size_t V = fx.mesh.num_vertices;
    int J = ins_model_config(fx.model)->n_bones, P = 40;
    ins_texprop_motion *kick = open_motion("kick", 20, 1), *rnd = open_motion("random", 20, 5);
    float *bones = malloc(sizeof(float) * 12 * J * P);
    for (int p = 0; p < P; p++)
        ck_assert_int_eq(ins_texprop_motion_bones(p < 20 ? kick : rnd, p % 20, bones + (size_t)12 * J * p), INS_OK);
    uint8_t *jo4 = malloc(4 * V), *jo = malloc(4 * V);
    float *w4 = malloc(sizeof(float) * 4 * V), *w = malloc(sizeof(float) * 4 * V);
    ins_real *xc = malloc(sizeof(ins_real) * 3 * V), *full = malloc(sizeof(ins_real) * J * V);
    for (size_t i = 0; i < 3 * V; i++) xc[i] = fx.mesh.positions[i];
    ck_assert_int_eq(ins_skin_weights(fx.model, NULL, xc, (int)V, full), INS_OK);
    ck_assert_int_eq(ins_texprop_rig_weights(fx.model, fx.mesh.positions, V, jo4, w4), INS_OK);
    memcpy(jo, jo4, 4 * V), memcpy(w, w4, sizeof(float) * 4 * V);
    ck_assert_int_eq(ins_texprop_rig_fit_weights(fx.mesh.positions, V, full, J, bones, P, jo, w), INS_OK);
    double worst4 = 0, worst = 0;
    size_t changed = 0;
    for (size_t v = 0; v < V; v++) {
        double sum = 0;
        for (int k = 0; k < 4; k++) {
            ck_assert(w[4 * v + k] >= 0);
            ck_assert_int_lt(jo[4 * v + k], J);
            if (k) ck_assert(w[4 * v + k] <= w[4 * v + k - 1]);
            for (int i = 0; i < k; i++) ck_assert_int_ne(jo[4 * v + k], jo[4 * v + i]);
            sum += w[4 * v + k];
        }
        ck_assert_double_eq_tol(sum, 1, 1e-6);
        const float *x = fx.mesh.positions + 3 * v;
        double e4 = vertex_error(x, full + (size_t)J * v, J, jo4 + 4 * v, w4 + 4 * v, bones, P);
        double e = vertex_error(x, full + (size_t)J * v, J, jo + 4 * v, w + 4 * v, bones, P);
        /* within float rounding of the weights: a few micrometres RMS */
        ck_assert_msg(e <= e4 * (1 + 1e-6) + 1e-11 * P, "vertex %zu: fitted %g, the 4 largest %g", v, e, e4);
        worst4 = fmax(worst4, e4), worst = fmax(worst, e);
        changed += memcmp(jo + 4 * v, jo4 + 4 * v, 4) != 0;
    }
    fprintf(stderr, "fitted influences: other joints at %zu of %zu vertices; worst RMS over the poses %.4f -> %.4f mm\n",
            changed, V, 1000 * sqrt(worst4 / P), 1000 * sqrt(worst / P));
    ck_assert_msg(worst4 > 1e-6 * P, "the 4 largest already fit (%g): the test proves nothing", worst4);
    ck_assert_msg(worst < 0.25 * worst4, "the worst vertex: %g -> %g", worst4, worst);
    ck_assert_uint_gt(changed, 0);
    free(bones), free(jo4), free(jo), free(w4), free(w), free(xc), free(full);
    ins_texprop_motion_free(kick), ins_texprop_motion_free(rnd);
}
END_TEST

/* Data that is pure 4-bone LBS: the LBS network refitted to its own 4 largest weights,
 * renormalised (the fixture's short fit leaves it soft, a few tenths of a percent of
 * weight on far bones, which the rig's 4 slots cannot carry). */
static void sharpen_lbs(int steps)
{
    size_t V = fx.mesh.num_vertices;
    int J = ins_model_config(fx.model)->n_bones;
    uint8_t *jo = malloc(4 * V);
    float *w4 = malloc(sizeof(float) * 4 * V);
    ins_real *xc = malloc(sizeof(ins_real) * 3 * V), *dense = calloc((size_t)J * V, sizeof(ins_real));
    for (size_t i = 0; i < 3 * V; i++) xc[i] = fx.mesh.positions[i];
    ck_assert_int_eq(ins_texprop_rig_weights(fx.model, fx.mesh.positions, V, jo, w4), INS_OK);
    for (size_t v = 0; v < V; v++)
        for (int k = 0; k < 4; k++) dense[(size_t)J * v + jo[4 * v + k]] += w4[4 * v + k];
    double ce;
    ck_assert_int_eq(ins_lbs_fit(fx.model, xc, dense, (int)V, steps, (ins_real)1e-2, &ce), INS_OK);
    free(jo), free(w4), free(xc), free(dense);
}

/* Exports `model`'s rig of the kick (24 frames at 24 fps), reads it back and skins every
 * frame as an engine does: *worst and *worst_mean (over frames) of the vertex distance to
 * the INS repose, checked against the report's own numbers. */
static void kick_through_the_file(ins_model *model, double *worst, double *worst_mean)
{
    char *tmp = ins_test_temp_dir_make(), *out = ins_test_path_join(tmp, "kick.glb");
    ins_texprop_canonical c = canonical();
    ins_texprop_motion *mo;
    ins_texprop_motion_options mopt = {.num_frames = 24, .seed = 1};
    ck_assert_msg(ins_texprop_motion_open(&mo, model, "kick", &mopt) == INS_OK, "%s", ins_last_error());
    ins_texprop_rig_options o = {.fps = 24};
    ins_texprop_rig_report rep;
    ck_assert_msg(ins_texprop_rig_export(out, model, &c, mo, &o, &rep) == INS_OK, "%s", ins_last_error());
    ck_assert_int_eq(rep.frames, 24);
    ck_assert_int_eq(rep.targets, 0);
    ck_assert_ptr_null(rep.motion.mean_corr);
    ins_io_gltf_options go = {.fps = 24};
    ins_io_gltf_character ch;
    ck_assert_msg(ins_io_gltf_character_read(out, &go, &ch) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_int_eq(ch.motion.num_frames, 25); /* 24 keys and the closing one */
    size_t V = fx.mesh.num_vertices;
    float *file = malloc(sizeof(float) * 3 * V), *ins = malloc(sizeof(float) * 3 * V), bones[INS_MAX_BONES * 12];
    ins_texprop *tp;
    ck_assert_int_eq(ins_texprop_create(&tp, model, fx.mesh.positions, V, fx.mesh.faces, fx.mesh.num_faces), INS_OK);
    double moved = 0;
    *worst = *worst_mean = 0;
    for (int f = 0; f < 24; f++) {
        ck_assert_int_eq(ins_texprop_motion_bones(mo, f, bones), INS_OK);
        ck_assert_int_eq(ins_texprop_frame(tp, bones, ins, NULL, NULL), INS_OK);
        skin_from_file(&ch, f, file);
        double d = max_distance(file, ins, V);
        /* the file plays what the report measured (quaternions and floats: micrometres) */
        ck_assert_msg(fabs(d - rep.motion.max[f]) < 1e-5, "frame %d: file %g, report %g", f, d, rep.motion.max[f]);
        *worst = fmax(*worst, d), *worst_mean = fmax(*worst_mean, rep.motion.mean[f]);
        moved = fmax(moved, max_distance(ins, fx.mesh.positions, V));
    }
    ck_assert_msg(moved > 0.05, "the kick moved the mesh only %g", moved); /* the test can fail */
    ins_texprop_free(tp);
    free(file), free(ins);
    ins_io_gltf_character_free(&ch);
    ins_texprop_rig_report_free(&rep);
    ins_texprop_motion_free(mo);
    free(out);
    ins_test_temp_dir_remove(tmp);
}

/* Pure LBS the rig can carry exactly: identity PINs and one-hot skinning (no-lbsnet, the
 * nearest bone of the rest skeleton). */
START_TEST(one_hot_lbs_rig_matches_the_repose_every_frame)
{
    ins_config cfg;
    ins_model *m;
    int J = ins_model_config(fx.model)->n_bones;
    ck_assert_int_eq(ins_config_preset(&cfg, INS_PRESET_TINY, INS_VARIANT_NO_LBSNET, J), INS_OK);
    ck_assert_int_eq(ins_model_create(&m, &cfg, 3, ins_model_rest_joints(fx.model), ins_model_parents(fx.model)), INS_OK);
    double worst, worst_mean;
    kick_through_the_file(m, &worst, &worst_mean);
    fprintf(stderr, "one-hot LBS rig: worst vertex %.5f mm from the INS repose over the kick\n", 1000 * worst);
    ck_assert_msg(worst < 1e-4, "the rig is %g from the INS repose", worst);
    ins_model_free(m);
}
END_TEST

/* The fixture: identity PINs, an LBS network fitted to the character's (4-bone) skin, so
 * its data is pure LBS; the network still leaks a little weight past 4 joints, which the
 * rig's 4 slots drop. */
START_TEST(pure_lbs_rig_matches_the_repose_every_frame)
{
    sharpen_lbs(600);
    double worst, worst_mean;
    kick_through_the_file(fx.model, &worst, &worst_mean);
    fprintf(stderr, "pure LBS rig: worst frame mean %.4f mm, worst vertex %.4f mm from the INS repose over the kick\n",
            1000 * worst_mean, 1000 * worst);
    ck_assert_msg(worst_mean < 1.5e-4, "a frame's mean distance is %g", worst_mean);
    ck_assert_msg(worst < 1e-3, "a vertex is %g from the INS repose (1 mm at most)", worst);
}
END_TEST

/* The PINs moved off the identity by `scale` (uniform noise on their weights). */
static void perturb_pins(ins_model *m, double scale, uint64_t seed)
{
    ins_real *w = ins_model_params(m);
    for (int i = 0; i < ins_model_num_tensors(m); i++) {
        const ins_tensor_info *t = ins_model_tensor(m, i);
        if (t->part != INS_PART_PIN_C && t->part != INS_PART_PIN_D) continue;
        for (size_t k = 0; k < t->size; k++) {
            seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
            w[t->offset + k] += (ins_real)(scale * ((double)(seed >> 11) / 9007199254740992.0 * 2 - 1));
        }
    }
}

START_TEST(correctives_take_away_what_the_pins_add)
{
    perturb_pins(fx.model, 0.05, 7);
    char *tmp = ins_test_temp_dir_make(), *out = ins_test_path_join(tmp, "walk.glb");
    ins_texprop_canonical c = canonical();
    ins_texprop_motion *mo = open_motion("walk", 30, 1), *fit = open_motion("random", 60, 2), *unseen = open_motion("random", 20, 3);
    const ins_texprop_motion *fits[1] = {fit};
    ins_texprop_rig_options o = {.max_targets = 12, .target_bound = 1e-4, .fit = fits, .num_fit = 1, .unseen = unseen};
    ins_texprop_rig_report rep;
    ck_assert_msg(ins_texprop_rig_export(out, fx.model, &c, mo, &o, &rep) == INS_OK, "%s", ins_last_error());
    ck_assert_int_gt(rep.targets, 0);
    ck_assert_int_le(rep.targets, 12);
    ck_assert_int_eq(rep.fit_poses, 90);
    double plain = 0, corr = 0, uplain = 0, ucorr = 0;
    for (int f = 0; f < rep.motion.frames; f++) plain += rep.motion.mean[f], corr += rep.motion.mean_corr[f];
    for (int f = 0; f < rep.unseen.frames; f++) uplain += rep.unseen.mean[f], ucorr += rep.unseen.mean_corr[f];
    plain /= rep.motion.frames, corr /= rep.motion.frames, uplain /= rep.unseen.frames, ucorr /= rep.unseen.frames;
    fprintf(stderr, "correctives: %d targets over %d poses; mean error on the motion %.3f -> %.3f mm, unseen %.3f -> %.3f mm\n",
            rep.targets, rep.fit_poses, 1000 * plain, 1000 * corr, 1000 * uplain, 1000 * ucorr);
    ck_assert_msg(plain > 1e-3, "the perturbed PINs add only %g to LBS", plain); /* else the test proves nothing */
    ck_assert_msg(corr < 0.5 * plain, "correctives: mean %g -> %g", plain, corr);
    ck_assert_msg(ucorr < uplain, "unseen poses: mean %g -> %g", uplain, ucorr);
    ins_io_gltf_counts counts;
    ck_assert_int_eq(ins_io_gltf_probe(out, &counts), INS_IO_STATUS_OK);
    ck_assert_uint_eq(counts.animations, 1);
    ins_texprop_rig_report_free(&rep);
    ins_texprop_motion_free(mo), ins_texprop_motion_free(fit), ins_texprop_motion_free(unseen);
    free(out);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

START_TEST(bad_rig_requests_are_refused)
{
    char *tmp = ins_test_temp_dir_make(), *out = ins_test_path_join(tmp, "rig.glb");
    ins_texprop_canonical c = canonical();
    ins_texprop_rig_options o = {.max_targets = -1};
    ck_assert_int_eq(ins_texprop_rig_export(out, fx.model, &c, NULL, &o, NULL), INS_ERR_INVALID);
    ck_assert_int_eq(ins_texprop_rig_export("", fx.model, &c, NULL, NULL, NULL), INS_ERR_INVALID);
    char *dir = ins_test_path_join(tmp, "no/such/dir/rig.glb");
    ck_assert_int_eq(ins_texprop_rig_export(dir, fx.model, &c, NULL, NULL, NULL), INS_ERR_IO);
    ck_assert_int_eq(ins_test_count_entries(tmp), 0); /* nothing half-written */
    free(dir), free(out);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("rig");
    TCase *t = tcase_create("rig");
    tcase_add_checked_fixture(t, setup, teardown);
    tcase_set_timeout(t, 300);
    tcase_add_test(t, rig_at_rest_is_the_canonical_mesh);
    tcase_add_test(t, weights_are_the_four_largest_renormalised);
    tcase_add_test(t, fitted_influences_beat_the_four_largest);
    tcase_add_test(t, one_hot_lbs_rig_matches_the_repose_every_frame);
    tcase_add_test(t, pure_lbs_rig_matches_the_repose_every_frame);
    tcase_add_test(t, correctives_take_away_what_the_pins_add);
    tcase_add_test(t, bad_rig_requests_are_refused);
    suite_add_tcase(s, t);
    return ins_test_run_suite(s);
}
