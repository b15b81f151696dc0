/* texprop: the repose of the canonical mesh per frame, motions, and export to every format
 * read back. A tiny model whose PINs keep their initial weights: both are then the identity
 * (SPEC 2, C.1), so the repose is LBS of the canonical point, which the tests can predict. */
#include "ins_test.h"

#include "export_fixture.h"
#include "ins_texprop.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define FIXTURE_CELLS 28

static export_fixture fx;

static void setup(void) { ck_assert_int_eq(export_fixture_make(&fx, FIXTURE_CELLS), 0); }
static void teardown(void) { export_fixture_free(&fx); }

static ins_texprop_canonical canonical(int textured)
{
    ins_texprop_canonical c = {fx.mesh.positions, textured ? fx.mesh.uvs : NULL, fx.mesh.faces, fx.mesh.num_vertices,
                               fx.mesh.num_faces, textured ? fx.png.data : NULL, textured ? fx.png.size : 0};
    return c;
}

static int J(void) { return ins_model_config(fx.model)->n_bones; }

static void identity_bones(float *b, const float t[3])
{
    for (int j = 0; j < J(); j++) {
        memset(b + 12 * j, 0, sizeof(float) * 12);
        b[12 * j] = b[12 * j + 5] = b[12 * j + 10] = 1;
        b[12 * j + 3] = t[0], b[12 * j + 7] = t[1], b[12 * j + 11] = t[2];
    }
}

static double max_abs_diff(const float *a, const float *b, size_t n)
{
    double d = 0;
    for (size_t i = 0; i < n; i++) d = fmax(d, fabs((double)a[i] - b[i]));
    return d;
}

START_TEST(rest_pose_gives_the_canonical_mesh)
{
    size_t V = fx.mesh.num_vertices;
    ins_texprop *t;
    ck_assert_int_eq(ins_texprop_create(&t, fx.model, fx.mesh.positions, V, fx.mesh.faces, fx.mesh.num_faces), INS_OK);
    ck_assert_uint_eq(ins_texprop_num_vertices(t), V);
    float *p = malloc(sizeof(float) * 3 * V), *n = malloc(sizeof(float) * 3 * V), b[INS_MAX_BONES * 12];
    float zero[3] = {0, 0, 0}, shift[3] = {0.25f, -0.5f, 1.0f};
    size_t failed = 99;
    identity_bones(b, zero);
    ck_assert_int_eq(ins_texprop_frame(t, b, p, n, &failed), INS_OK);
    ck_assert_uint_eq(failed, 0);
    ck_assert_double_lt(max_abs_diff(p, fx.mesh.positions, 3 * V), 1e-5);
    /* Every bone moved by the same translation: skin weights sum to 1, so the mesh moves by it. */
    identity_bones(b, shift);
    ck_assert_int_eq(ins_texprop_frame(t, b, p, NULL, NULL), INS_OK);
    double err = 0;
    for (size_t v = 0; v < V; v++)
        for (int a = 0; a < 3; a++) err = fmax(err, fabs(p[3 * v + a] - fx.mesh.positions[3 * v + a] - shift[a]));
    ck_assert_double_lt(err, 1e-5);
    free(p), free(n);
    ins_texprop_free(t);
}
END_TEST

/* Frames of a real motion: every vertex finite, normals unit and equal to io's
 * area-weighted normals of the same positions, and the mesh actually moves. */
START_TEST(motion_frames_have_unit_normals_and_move)
{
    size_t V = fx.mesh.num_vertices;
    ins_texprop_motion *mo;
    ins_texprop_motion_options mopt = {.num_frames = 5};
    ck_assert_int_eq(ins_texprop_motion_open(&mo, fx.model, "walk", &mopt), INS_OK);
    ck_assert_int_eq(ins_texprop_motion_num_frames(mo), 5);
    ck_assert_int_eq(ins_texprop_motion_num_bones(mo), J());
    ins_texprop *t;
    ck_assert_int_eq(ins_texprop_create(&t, fx.model, fx.mesh.positions, V, fx.mesh.faces, fx.mesh.num_faces), INS_OK);
    float *p = malloc(sizeof(float) * 3 * V), *n = malloc(sizeof(float) * 3 * V), *ref = malloc(sizeof(float) * 3 * V);
    float *first = malloc(sizeof(float) * 3 * V), b[INS_MAX_BONES * 12];
    double moved = 0;
    for (int f = 0; f < 5; f++) {
        size_t failed = 1;
        ck_assert_int_eq(ins_texprop_motion_bones(mo, f, b), INS_OK);
        ck_assert_int_eq(ins_texprop_frame(t, b, p, n, &failed), INS_OK);
        ck_assert_uint_eq(failed, 0);
        for (size_t v = 0; v < V; v++) {
            double len = sqrt(n[3 * v] * n[3 * v] + n[3 * v + 1] * n[3 * v + 1] + n[3 * v + 2] * n[3 * v + 2]);
            ck_assert_double_lt(fabs(len - 1), 1e-5);
            ck_assert(isfinite(p[3 * v]) && isfinite(p[3 * v + 1]) && isfinite(p[3 * v + 2]));
        }
        ins_io_mesh m = {p, NULL, fx.mesh.faces, V, fx.mesh.num_faces};
        ck_assert_int_eq(ins_io_mesh_normals(ref, &m), INS_IO_STATUS_OK);
        ck_assert_double_lt(max_abs_diff(n, ref, 3 * V), 1e-4);
        if (f == 0) memcpy(first, p, sizeof(float) * 3 * V);
        else moved = fmax(moved, max_abs_diff(p, first, 3 * V));
    }
    ck_assert_double_gt(moved, 0.05); /* a walk moves the limbs by decimetres */
    free(p), free(n), free(ref), free(first);
    ins_texprop_free(t);
    ins_texprop_motion_free(mo);
}
END_TEST

START_TEST(nan_pose_is_refused)
{
    ins_texprop *t;
    ck_assert_int_eq(ins_texprop_create(&t, fx.model, fx.mesh.positions, fx.mesh.num_vertices, fx.mesh.faces,
                                        fx.mesh.num_faces), INS_OK);
    float *p = malloc(sizeof(float) * 3 * fx.mesh.num_vertices), b[INS_MAX_BONES * 12], zero[3] = {0, 0, 0};
    identity_bones(b, zero);
    b[12 * 3 + 7] = NAN;
    ck_assert_int_eq(ins_texprop_frame(t, b, p, NULL, NULL), INS_ERR_INVALID);
    free(p);
    ins_texprop_free(t);
    /* and a bad canonical mesh */
    float bad[9] = {0, 0, 0, 1, 0, 0, 0, NAN, 0};
    uint32_t tri[3] = {0, 1, 2}, out_of_range[3] = {0, 1, 3};
    ck_assert_int_eq(ins_texprop_create(&t, fx.model, bad, 3, tri, 1), INS_ERR_INVALID);
    bad[7] = 1;
    ck_assert_int_eq(ins_texprop_create(&t, fx.model, bad, 3, out_of_range, 1), INS_ERR_INVALID);
}
END_TEST

START_TEST(unknown_motions_and_formats_are_refused)
{
    ins_texprop_motion *mo;
    ck_assert_int_eq(ins_texprop_motion_open(&mo, fx.model, "moonwalk", NULL), INS_ERR_INVALID);
    ck_assert_int_eq(ins_texprop_motion_open(&mo, fx.model, "data", NULL), INS_ERR_INVALID);
    ck_assert_int_eq(ins_texprop_motion_open(&mo, fx.model, "anim:0", NULL), INS_ERR_INVALID);
    ck_assert_ptr_null(mo);
    ins_texprop_format f;
    ck_assert_int_eq(ins_texprop_format_parse("fbx", &f), INS_ERR_INVALID);
    ck_assert_int_eq(ins_texprop_format_parse("glb-seq", &f), INS_OK);
    ck_assert_int_eq(f, INS_TEXPROP_FORMAT_GLB_SEQ);
    ck_assert_str_eq(ins_texprop_format_name(INS_TEXPROP_FORMAT_VAT), "vat");
}
END_TEST

/* Exports `frames` frames of walk to dir/name in `format`. */
static ins_status export_walk(const char *path, ins_texprop_format format, int draco, int frames,
                              ins_texprop_export_report *rep)
{
    ins_texprop_motion *mo;
    ins_texprop_motion_options mopt = {.num_frames = frames};
    ck_assert_int_eq(ins_texprop_motion_open(&mo, fx.model, "walk", &mopt), INS_OK);
    ins_texprop_canonical c = canonical(format != INS_TEXPROP_FORMAT_PLY);
    ins_texprop_export_options eo = {.format = format, .draco = draco, .fps = 24};
    ins_status s = ins_texprop_export(path, fx.model, &c, mo, &eo, rep);
    ins_texprop_motion_free(mo);
    return s;
}

static char *frame_path(const char *dir, int f, const char *ext)
{
    char name[64];
    snprintf(name, sizeof name, "frame_%06d.%s", f, ext);
    return ins_test_path_join(dir, name);
}

START_TEST(ply_export_reads_back)
{
    char *tmp = ins_test_temp_dir_make(), *out = ins_test_path_join(tmp, "ply");
    ins_texprop_export_report rep;
    ck_assert_int_eq(export_walk(out, INS_TEXPROP_FORMAT_PLY, 0, 4, &rep), INS_OK);
    ck_assert_int_eq(rep.frames, 4);
    ck_assert_uint_eq(rep.vertices, fx.mesh.num_vertices);
    ck_assert_uint_eq(rep.failed_vertices, 0);
    ck_assert_int_eq(ins_test_count_entries(out), 4);
    ck_assert_int_eq(ins_test_count_entries(tmp), 1); /* no temporary folder left */
    uint64_t bytes = 0;
    for (int f = 0; f < 4; f++) {
        char *p = frame_path(out, f, "ply");
        ins_io_mesh m;
        ck_assert_int_eq(ins_io_mesh_read(p, &m), INS_IO_STATUS_OK);
        ck_assert_uint_eq(m.num_vertices, fx.mesh.num_vertices);
        ck_assert_uint_eq(m.num_faces, fx.mesh.num_faces);
        ck_assert_int_eq(memcmp(m.faces, fx.mesh.faces, sizeof(uint32_t) * 3 * m.num_faces), 0);
        struct stat st;
        ck_assert_int_eq(stat(p, &st), 0);
        bytes += (uint64_t)st.st_size;
        ins_io_mesh_free(&m);
        free(p);
    }
    ck_assert_uint_eq(rep.bytes, bytes);
    /* An earlier export is replaced whole: 2 frames now, not 2 of 4. */
    ck_assert_int_eq(export_walk(out, INS_TEXPROP_FORMAT_PLY, 0, 2, &rep), INS_OK);
    ck_assert_int_eq(ins_test_count_entries(out), 2);
    ck_assert_int_eq(ins_test_count_entries(tmp), 1);
    /* A folder with anything else in it is refused, and left alone. */
    char *mine = ins_test_path_join(out, "notes.txt");
    ins_test_write_file(mine, "x", 1);
    ck_assert_int_eq(export_walk(out, INS_TEXPROP_FORMAT_PLY, 0, 2, &rep), INS_ERR_INVALID);
    ck_assert_int_eq(ins_test_count_entries(out), 3);
    ck_assert_int_eq(ins_test_count_entries(tmp), 1);
    free(mine), free(out);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

START_TEST(anim_glb_has_a_morph_target_per_frame)
{
    char *tmp = ins_test_temp_dir_make(), *out = ins_test_path_join(tmp, "walk.glb");
    ins_texprop_export_report rep;
    ck_assert_int_eq(export_walk(out, INS_TEXPROP_FORMAT_ANIM_GLB, 0, 6, &rep), INS_OK);
    ck_assert_int_eq(rep.frames, 6);
    ins_io_glb_mesh_data g;
    ck_assert_int_eq(ins_io_glb_mesh_read(out, &g), INS_IO_STATUS_OK);
    ck_assert_uint_eq(g.num_morph_targets, 6);
    ck_assert_uint_eq(g.num_animations, 1);
    ck_assert_uint_eq(g.mesh.num_vertices, fx.mesh.num_vertices);
    ck_assert_ptr_nonnull(g.mesh.uvs);
    ck_assert_double_lt(max_abs_diff(g.mesh.uvs, fx.mesh.uvs, 2 * fx.mesh.num_vertices), 1e-6);
    ck_assert_str_eq(g.texture_mime, "image/png");
    ck_assert_uint_eq(g.texture_size, fx.png.size);
    ck_assert_int_eq(memcmp(g.texture, fx.png.data, fx.png.size), 0);
    struct stat st;
    ck_assert_int_eq(stat(out, &st), 0);
    ck_assert_uint_eq(rep.bytes, (uint64_t)st.st_size);
    ins_io_glb_mesh_data_free(&g);
    free(out);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

START_TEST(glb_sequence_reads_back_with_and_without_draco)
{
    char *tmp = ins_test_temp_dir_make();
    for (int draco = 0; draco < 2; draco++) {
        char *out = ins_test_path_join(tmp, draco ? "draco" : "plain");
        ins_texprop_export_report rep;
        ck_assert_int_eq(export_walk(out, INS_TEXPROP_FORMAT_GLB_SEQ, draco, 3, &rep), INS_OK);
        ck_assert_int_eq(ins_test_count_entries(out), 3);
        float *first = NULL;
        for (int f = 0; f < 3; f++) {
            char *p = frame_path(out, f, "glb");
            ins_io_glb_mesh_data g;
            ck_assert_int_eq(ins_io_glb_mesh_read(p, &g), INS_IO_STATUS_OK);
            ck_assert_int_eq(g.draco, draco);
            ck_assert_uint_eq(g.mesh.num_vertices, fx.mesh.num_vertices);
            ck_assert_uint_eq(g.mesh.num_faces, fx.mesh.num_faces);
            ck_assert_ptr_nonnull(g.mesh.uvs);
            /* sequential Draco keeps vertex order: UVs match the canonical ones to the quantum */
            ck_assert_double_lt(max_abs_diff(g.mesh.uvs, fx.mesh.uvs, 2 * fx.mesh.num_vertices), draco ? 1e-3 : 1e-6);
            ck_assert_str_eq(g.texture_mime, "image/png");
            if (f == 0) {
                first = malloc(sizeof(float) * 3 * fx.mesh.num_vertices);
                memcpy(first, g.mesh.positions, sizeof(float) * 3 * fx.mesh.num_vertices);
            } else {
                ck_assert_double_gt(max_abs_diff(g.mesh.positions, first, 3 * fx.mesh.num_vertices), 1e-3);
            }
            ins_io_glb_mesh_data_free(&g);
            free(p);
        }
        free(first);
        free(out);
    }
    ins_test_temp_dir_remove(tmp);
}
END_TEST

START_TEST(vat_images_have_a_row_per_frame)
{
    char *tmp = ins_test_temp_dir_make(), *out = ins_test_path_join(tmp, "vat");
    ins_texprop_export_report rep;
    ck_assert_int_eq(export_walk(out, INS_TEXPROP_FORMAT_VAT, 0, 5, &rep), INS_OK);
    ck_assert_int_eq(ins_test_count_entries(out), 3);
    static const char *const xyz[3] = {"X", "Y", "Z"};
    char *pos = ins_test_path_join(out, "positions.exr"), *nrm = ins_test_path_join(out, "normals.exr");
    char *glb = ins_test_path_join(out, "vat.glb");
    ins_io_image ip, in;
    ck_assert_int_eq(ins_io_exr_read(pos, xyz, 3, &ip), INS_IO_STATUS_OK);
    ck_assert_int_eq(ins_io_exr_read(nrm, xyz, 3, &in), INS_IO_STATUS_OK);
    ck_assert_int_eq(ip.width, (int)fx.mesh.num_vertices);
    ck_assert_int_eq(ip.height, 5);
    ck_assert_int_eq(in.width, ip.width);
    ck_assert_int_eq(in.height, 5);
    /* row f is frame f: the same as reposing with that frame's bones */
    ins_texprop_motion *mo;
    ins_texprop_motion_options mopt = {.num_frames = 5};
    ck_assert_int_eq(ins_texprop_motion_open(&mo, fx.model, "walk", &mopt), INS_OK);
    ins_texprop *t;
    size_t V = fx.mesh.num_vertices;
    ck_assert_int_eq(ins_texprop_create(&t, fx.model, fx.mesh.positions, V, fx.mesh.faces, fx.mesh.num_faces), INS_OK);
    float *p = malloc(sizeof(float) * 3 * V), b[INS_MAX_BONES * 12];
    ck_assert_int_eq(ins_texprop_motion_bones(mo, 3, b), INS_OK);
    ck_assert_int_eq(ins_texprop_frame(t, b, p, NULL, NULL), INS_OK);
    ck_assert_double_lt(max_abs_diff(ip.pixels + 3 * 3 * V, p, 3 * V), 1e-6);
    for (size_t i = 0; i < V * 5; i++) {
        const float *n = in.pixels + 3 * i;
        ck_assert_double_lt(fabs(sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) - 1), 1e-5);
    }
    ins_io_glb_mesh_data g;
    ck_assert_int_eq(ins_io_glb_mesh_read(glb, &g), INS_IO_STATUS_OK);
    ck_assert_uint_eq(g.mesh.num_vertices, V);
    ins_io_glb_mesh_data_free(&g);
    free(p);
    ins_texprop_free(t);
    ins_texprop_motion_free(mo);
    ins_io_image_free(&ip), ins_io_image_free(&in);
    free(pos), free(nrm), free(glb), free(out);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

START_TEST(wrong_targets_are_refused)
{
    char *tmp = ins_test_temp_dir_make(), *file = ins_test_path_join(tmp, "file.glb");
    ins_texprop_export_report rep;
    ins_test_write_file(file, "x", 1);
    ck_assert_int_eq(export_walk(file, INS_TEXPROP_FORMAT_PLY, 0, 2, &rep), INS_ERR_INVALID); /* a file, not a folder */
    ck_assert_int_eq(export_walk(tmp, INS_TEXPROP_FORMAT_ANIM_GLB, 0, 2, &rep), INS_ERR_INVALID); /* a folder */
    ck_assert_int_eq(export_walk(file, INS_TEXPROP_FORMAT_PLY, 1, 2, &rep), INS_ERR_INVALID);  /* draco for ply */
    ck_assert_int_eq(ins_test_count_entries(tmp), 1);
    free(file);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("texprop");
    TCase *t = tcase_create("texprop");
    tcase_add_checked_fixture(t, setup, teardown); /* per case: OpenMP does not survive fork */
    tcase_add_test(t, rest_pose_gives_the_canonical_mesh);
    tcase_add_test(t, motion_frames_have_unit_normals_and_move);
    tcase_add_test(t, nan_pose_is_refused);
    tcase_add_test(t, unknown_motions_and_formats_are_refused);
    tcase_add_test(t, ply_export_reads_back);
    tcase_add_test(t, anim_glb_has_a_morph_target_per_frame);
    tcase_add_test(t, glb_sequence_reads_back_with_and_without_draco);
    tcase_add_test(t, vat_images_have_a_row_per_frame);
    tcase_add_test(t, wrong_targets_are_refused);
    suite_add_tcase(s, t);
    return s;
}

int main(void) { return ins_test_run_suite(suite()); }
