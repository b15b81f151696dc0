/* texprop: the repose of the canonical mesh per frame, motions, and export to every format
 * read back. A tiny model whose PINs keep their initial weights: both are then the identity
 * (SPEC 2, C.1), so the repose is LBS of the canonical point, which the tests can predict. */
#include "ins_test.h"

#include "exr_rgba.h"
#include "export_fixture.h"
#include "ins_texprop.h"

#include <jansson.h>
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
static ins_status export_walk_with(const char *path, const ins_texprop_canonical *c, int frames,
                                   const ins_texprop_export_options *eo, ins_texprop_export_report *rep)
{
    ins_texprop_motion *mo;
    ins_texprop_motion_options mopt = {.num_frames = frames};
    ck_assert_int_eq(ins_texprop_motion_open(&mo, fx.model, "walk", &mopt), INS_OK);
    ins_status s = ins_texprop_export(path, fx.model, c, mo, eo, rep);
    ins_texprop_motion_free(mo);
    return s;
}

static ins_status export_walk(const char *path, ins_texprop_format format, int draco, int frames,
                              ins_texprop_export_report *rep)
{
    ins_texprop_canonical c = canonical(format != INS_TEXPROP_FORMAT_PLY);
    ins_texprop_export_options eo = {.format = format, .draco = draco, .fps = 24};
    return export_walk_with(path, &c, frames, &eo, rep);
}

static long file_bytes(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long)st.st_size : -1;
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
        ck_assert_int_eq(ins_test_count_entries(out), 5); /* 3 frames, texture.png, sequence.json */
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

/* Frame f's positions as the repose pass gives them, [V, 3] malloc'd. */
static float *reposed(const ins_texprop_canonical *c, int frames, int f)
{
    ins_texprop_motion *mo;
    ins_texprop_motion_options mopt = {.num_frames = frames};
    ck_assert_int_eq(ins_texprop_motion_open(&mo, fx.model, "walk", &mopt), INS_OK);
    ins_texprop *t;
    ck_assert_int_eq(ins_texprop_create(&t, fx.model, c->positions, c->num_vertices, c->faces, c->num_faces), INS_OK);
    float *p = malloc(sizeof(float) * 3 * c->num_vertices), b[INS_MAX_BONES * 12];
    ck_assert_int_eq(ins_texprop_motion_bones(mo, f, b), INS_OK);
    ck_assert_int_eq(ins_texprop_frame(t, b, p, NULL, NULL), INS_OK);
    ins_texprop_free(t);
    ins_texprop_motion_free(mo);
    return p;
}

/* The texel of vertex i in frame f of a VAT image (pixels [height, width, channels]). */
static const float *vat_texel(const float *pixels, int channels, int width, int rows_per_frame, int f, size_t i)
{
    size_t row = (size_t)f * rows_per_frame + i / (size_t)width;
    return pixels + channels * (row * (size_t)width + i % (size_t)width);
}

START_TEST(vat_images_have_a_row_per_frame)
{
    char *tmp = ins_test_temp_dir_make(), *out = ins_test_path_join(tmp, "vat");
    ins_texprop_export_report rep;
    ck_assert_int_eq(export_walk(out, INS_TEXPROP_FORMAT_VAT, 0, 5, &rep), INS_OK);
    ck_assert_int_eq(ins_test_count_entries(out), 3);
    static const char *const rgb[3] = {"R", "G", "B"};
    char *pos = ins_test_path_join(out, "positions.exr"), *nrm = ins_test_path_join(out, "normals.exr");
    char *glb = ins_test_path_join(out, "vat.glb");
    ins_io_image ip, in;
    ck_assert_int_eq(ins_io_exr_read(pos, rgb, 3, &ip), INS_IO_STATUS_OK);
    ck_assert_int_eq(ins_io_exr_read(nrm, rgb, 3, &in), INS_IO_STATUS_OK);
    size_t V = fx.mesh.num_vertices;
    ck_assert_uint_lt(V, INS_IO_VAT_MAX_WIDTH); /* one row per frame */
    ck_assert_int_eq(ip.width, (int)V);
    ck_assert_int_eq(ip.height, 5);
    ck_assert_int_eq(in.width, ip.width);
    ck_assert_int_eq(in.height, 5);
    /* row f is frame f: the same as reposing with that frame's bones */
    ins_texprop_canonical c = canonical(1);
    float *p = reposed(&c, 5, 3);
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
    ins_io_image_free(&ip), ins_io_image_free(&in);
    free(pos), free(nrm), free(glb), free(out);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

/* Blender and three.js's EXRLoader see an EXR as a colour image through its R, G, B (A)
 * channels: OpenEXR's RGBA interface must find exactly R, G, B (not one grey channel, as
 * X, Y, Z gave) holding the positions, to half precision (what that interface reads). */
START_TEST(vat_exr_reads_as_rgb_through_openexr_rgba)
{
    char *tmp = ins_test_temp_dir_make(), *out = ins_test_path_join(tmp, "vat");
    ins_texprop_export_report rep;
    ck_assert_int_eq(export_walk(out, INS_TEXPROP_FORMAT_VAT, 0, 4, &rep), INS_OK);
    char *pos = ins_test_path_join(out, "positions.exr");
    exr_rgba img;
    char error[512];
    ck_assert_msg(exr_rgba_read(pos, &img, error, sizeof error) == 0, "%s", error);
    ck_assert(img.has_r && img.has_g && img.has_b);
    ck_assert(!img.has_a && !img.has_y);
    size_t V = fx.mesh.num_vertices;
    ck_assert_int_eq(img.width, (int)V);
    ck_assert_int_eq(img.height, 4);
    ins_texprop_canonical c = canonical(1);
    for (int f = 0; f < 4; f++) {
        float *p = reposed(&c, 4, f);
        double worst = 0;
        for (size_t i = 0; i < V; i++) {
            const float *t = vat_texel(img.pixels, 4, img.width, 1, f, i);
            for (int k = 0; k < 3; k++) {
                /* half: 11 significant bits, so within 2^-11 of the value (and 2^-14 absolute near 0) */
                double tol = fmax(fabs(p[3 * i + k]) / 2048.0, 1.0 / 16384);
                worst = fmax(worst, fabs(t[k] - p[3 * i + k]) / tol);
            }
            ck_assert_float_eq(t[3], 1.0f); /* no A channel: the interface gives 1 */
        }
        ck_assert_double_le(worst, 1.0);
        free(p);
    }
    exr_rgba_free(&img);
    free(pos), free(out);
    ins_test_temp_dir_remove(tmp);
}
END_TEST

/* A mesh past INS_IO_VAT_MAX_WIDTH vertices wraps into rows: 60,000 vertices are 4096 wide
 * and 15 rows a frame, the layout is in vat.glb's extras, and texel (i mod 4096,
 * f * 15 + i div 4096) is vertex i of frame f. */
START_TEST(vat_of_60k_vertices_wraps_under_the_width_limit)
{
    /* The fixture mesh repeated (each copy shifted a little) to 60,000 or more vertices. */
    size_t V0 = fx.mesh.num_vertices, F0 = fx.mesh.num_faces, copies = (60000 + V0 - 1) / V0;
    size_t V = V0 * copies, F = F0 * copies;
    float *pos = malloc(sizeof(float) * 3 * V), *uv = malloc(sizeof(float) * 2 * V);
    uint32_t *faces = malloc(sizeof(uint32_t) * 3 * F);
    for (size_t k = 0; k < copies; k++) {
        for (size_t i = 0; i < V0; i++) {
            for (int c = 0; c < 3; c++) pos[3 * (k * V0 + i) + c] = fx.mesh.positions[3 * i + c] + (c == 0 ? 1e-3f * k : 0);
            memcpy(uv + 2 * (k * V0 + i), fx.mesh.uvs + 2 * i, sizeof(float) * 2);
        }
        for (size_t j = 0; j < 3 * F0; j++) faces[k * 3 * F0 + j] = fx.mesh.faces[j] + (uint32_t)(k * V0);
    }
    ck_assert_uint_ge(V, 60000);
    ins_texprop_canonical c = {pos, uv, faces, V, F, fx.png.data, fx.png.size};
    ins_io_vat_layout layout;
    ck_assert_int_eq(ins_io_vat_layout_make(&layout, V, 2), INS_IO_STATUS_OK);
    ck_assert_int_eq(layout.width, INS_IO_VAT_MAX_WIDTH);
    ck_assert_int_eq(layout.rows_per_frame, (int)((V + 4095) / 4096));
    ck_assert_int_eq(layout.height, 2 * layout.rows_per_frame);

    char *tmp = ins_test_temp_dir_make(), *out = ins_test_path_join(tmp, "vat");
    ins_texprop_export_options eo = {.format = INS_TEXPROP_FORMAT_VAT, .fps = 24};
    ins_texprop_export_report rep;
    ck_assert_int_eq(export_walk_with(out, &c, 2, &eo, &rep), INS_OK);
    static const char *const rgb[3] = {"R", "G", "B"};
    char *exr = ins_test_path_join(out, "positions.exr"), *glb = ins_test_path_join(out, "vat.glb");
    ins_io_image img;
    ck_assert_int_eq(ins_io_exr_read(exr, rgb, 3, &img), INS_IO_STATUS_OK);
    ck_assert_int_le(img.width, INS_IO_VAT_MAX_WIDTH);
    ck_assert_int_eq(img.width, layout.width);
    ck_assert_int_eq(img.height, layout.height);
    float *p = reposed(&c, 2, 1);
    double d = 0;
    for (size_t i = 0; i < V; i++)
        for (int k = 0; k < 3; k++) d = fmax(d, fabs(vat_texel(img.pixels, 3, img.width, layout.rows_per_frame, 1, i)[k] - p[3 * i + k]));
    ck_assert_double_lt(d, 1e-6);
    /* the layout in the glb's extras */
    json_error_t je;
    ins_io_buffer b = {0};
    ck_assert_int_eq(ins_io_file_read(&b, glb), INS_IO_STATUS_OK);
    uint32_t json_len;
    memcpy(&json_len, b.data + 12, 4);
    json_t *root = json_loadb((const char *)b.data + 20, json_len, 0, &je);
    ck_assert_ptr_nonnull(root);
    json_t *vat = json_object_get(json_object_get(json_array_get(json_object_get(root, "meshes"), 0), "extras"), "ins_vat");
    ck_assert_int_eq(json_integer_value(json_object_get(vat, "width")), layout.width);
    ck_assert_int_eq(json_integer_value(json_object_get(vat, "rows_per_frame")), layout.rows_per_frame);
    ck_assert_int_eq(json_integer_value(json_object_get(vat, "height")), layout.height);
    ck_assert_int_eq(json_integer_value(json_object_get(vat, "frames")), 2);
    json_decref(root);
    ins_io_buffer_free(&b);
    /* Too many frames for 16384 rows: refused before any frame, nothing written. */
    int too_many = INS_IO_VAT_MAX_HEIGHT / layout.rows_per_frame + 1;
    ck_assert_int_eq(ins_io_vat_layout_make(&layout, V, too_many), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "export at most"));
    free(p);
    ins_io_image_free(&img);
    free(exr), free(glb), free(out);
    ins_test_temp_dir_remove(tmp);
    free(pos), free(uv), free(faces);
}
END_TEST

/* glb-seq: the texture once, texture.png beside the frames (each frame's image is that
 * URI), and sequence.json with the frame rate and files; --embed-texture keeps the old
 * self-contained frames. */
START_TEST(glb_sequence_shares_one_texture_and_has_an_index)
{
    char *tmp = ins_test_temp_dir_make(), *out = ins_test_path_join(tmp, "seq"), *fat = ins_test_path_join(tmp, "fat");
    ins_texprop_canonical c = canonical(1);
    ins_texprop_export_options eo = {.format = INS_TEXPROP_FORMAT_GLB_SEQ, .fps = 24};
    ins_texprop_export_report rep, rep_fat;
    ck_assert_int_eq(export_walk_with(out, &c, 3, &eo, &rep), INS_OK);
    eo.embed_texture = 1;
    ck_assert_int_eq(export_walk_with(fat, &c, 3, &eo, &rep_fat), INS_OK);
    ck_assert_int_eq(ins_test_count_entries(out), 5); /* 3 frames, texture.png, sequence.json */
    ck_assert_int_eq(ins_test_count_entries(fat), 4); /* 3 frames, sequence.json */
    char *png = ins_test_path_join(out, "texture.png"), *index = ins_test_path_join(out, "sequence.json");
    ck_assert_int_eq(file_bytes(png), (long)fx.png.size);
    /* each shared frame is smaller by about the texture */
    char *f0 = frame_path(out, 0, "glb"), *g0 = frame_path(fat, 0, "glb");
    ck_assert_int_le(file_bytes(f0) + (long)fx.png.size, file_bytes(g0));
    ck_assert_uint_lt(rep.bytes + 2 * fx.png.size, rep_fat.bytes + 16);
    /* the frame still reads back textured (the URI resolved beside it) */
    ins_io_glb_mesh_data g;
    ck_assert_int_eq(ins_io_glb_mesh_read(f0, &g), INS_IO_STATUS_OK);
    ck_assert_uint_eq(g.texture_size, fx.png.size);
    ck_assert_int_eq(memcmp(g.texture, fx.png.data, fx.png.size), 0);
    ins_io_glb_mesh_data_free(&g);
    json_error_t je;
    json_t *o = json_load_file(index, 0, &je);
    ck_assert_msg(o != NULL, "%s", je.text);
    ck_assert_str_eq(json_string_value(json_object_get(o, "format")), "glb-seq");
    ck_assert_int_eq(json_integer_value(json_object_get(o, "frames")), 3);
    ck_assert_double_eq(json_number_value(json_object_get(o, "fps")), 24.0);
    ck_assert_str_eq(json_string_value(json_object_get(o, "texture")), "texture.png");
    ck_assert_uint_eq(json_array_size(json_object_get(o, "files")), 3);
    ck_assert_str_eq(json_string_value(json_array_get(json_object_get(o, "files"), 2)), "frame_000002.glb");
    json_decref(o);
    /* an export over it is allowed (its files are the export's) */
    eo.embed_texture = 0;
    ck_assert_int_eq(export_walk_with(out, &c, 2, &eo, &rep), INS_OK);
    ck_assert_int_eq(ins_test_count_entries(out), 4);
    /* embedding is for glb-seq only */
    eo.format = INS_TEXPROP_FORMAT_VAT, eo.embed_texture = 1;
    ck_assert_int_eq(export_walk_with(out, &c, 2, &eo, &rep), INS_ERR_INVALID);
    free(f0), free(g0), free(png), free(index), free(out), free(fat);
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
    tcase_add_test(t, glb_sequence_shares_one_texture_and_has_an_index);
    tcase_add_test(t, vat_images_have_a_row_per_frame);
    tcase_add_test(t, vat_exr_reads_as_rgb_through_openexr_rgba);
    tcase_add_test(t, vat_of_60k_vertices_wraps_under_the_width_limit);
    tcase_add_test(t, wrong_targets_are_refused);
    suite_add_tcase(s, t);
    return s;
}

int main(void) { return ins_test_run_suite(suite()); }
