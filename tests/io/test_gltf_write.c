/* Binary glTF writers (io/gltf_write.c): each kind written and read back with TinyGLTF
 * (and the Draco bitstream with libdraco), and failed writes leaving old files alone. */
#include "gltf_write_fixture.h"
#include "gltf_write_readback.h"
#include "ins_io.h"
#include "ins_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

enum { GL_UNSIGNED_SHORT = 5123, GL_UNSIGNED_INT = 5125, GL_REPEAT = 10497, GL_LINEAR = 9729 };

static void make(gltf_fixture *f, int n, int flat)
{
    ck_assert_msg(gltf_fixture_make(f, n, flat) == 0, "fixture: %s", ins_io_last_error());
}

static void read_back(const char *path, gltf_readback *rb)
{
    char error[512];
    ck_assert_msg(gltf_readback_load(path, rb, error, sizeof error) == 0, "%s", error);
}

static float max_error(const float *a, const float *b, size_t n)
{
    float worst = 0;
    for (size_t i = 0; i < n; i++) {
        worst = fmaxf(worst, fabsf(a[i] - b[i]));
    }
    return worst;
}

/* Largest | |n| - 1 | over V normals [V,3]. */
static double unit_error(const float *n, size_t nv)
{
    double worst = 0;
    for (size_t v = 0; v < nv; v++) {
        const float *p = n + 3 * v;
        worst = fmax(worst, fabs(sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]) - 1));
    }
    return worst;
}

static void read_file_text(const char *path, char *out, size_t size)
{
    FILE *f = fopen(path, "rb");
    ck_assert_ptr_nonnull(f);
    size_t n = fread(out, 1, size - 1, f);
    out[n] = '\0';
    fclose(f);
}

START_TEST(static_textured_round_trip)
{
    gltf_fixture f;
    make(&f, 12, 0);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "mesh.glb");
    ck_assert_msg(ins_io_glb_write(path, &f.mesh) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_int_eq(ins_test_count_entries(dir), 1); /* no temporary left */

    gltf_readback rb;
    read_back(path, &rb);
    size_t nv = f.mesh.num_vertices;
    ck_assert_str_eq(rb.generator, "ins");
    ck_assert_uint_eq(rb.num_meshes, 1);
    ck_assert_uint_eq(rb.num_nodes, 1);
    ck_assert_uint_eq(rb.num_scenes, 1);
    ck_assert_int_eq(rb.node_mesh, 0);
    ck_assert_uint_eq(rb.num_vertices, nv);
    ck_assert_float_eq(max_error(rb.positions, f.positions, 3 * nv), 0);
    ck_assert_float_eq(max_error(rb.uvs0, f.uvs, 2 * nv), 0);
    ck_assert_float_eq(max_error(rb.colors, f.colors, 3 * nv), 0);
    ck_assert_ptr_null(rb.uvs1);
    ck_assert_int_eq(rb.index_component_type, GL_UNSIGNED_SHORT);
    ck_assert_uint_eq(rb.num_indices, 3 * f.mesh.num_faces);
    for (size_t i = 0; i < rb.num_indices; i++) {
        ck_assert_uint_eq(rb.indices[i], f.faces[i]);
    }
    /* min/max are the data's. */
    ck_assert(rb.has_position_bounds);
    for (int c = 0; c < 3; c++) {
        float lo = INFINITY, hi = -INFINITY;
        for (size_t v = 0; v < nv; v++) {
            lo = fminf(lo, f.positions[3 * v + c]), hi = fmaxf(hi, f.positions[3 * v + c]);
        }
        ck_assert_float_eq(rb.position_min[c], lo);
        ck_assert_float_eq(rb.position_max[c], hi);
    }
    /* Computed normals: unit and facing +z like the counter-clockwise faces. */
    ck_assert_ptr_nonnull(rb.normals);
    ck_assert_double_lt(unit_error(rb.normals, nv), 1e-6);
    for (size_t v = 0; v < nv; v++) {
        ck_assert_float_gt(rb.normals[3 * v + 2], 0.3f);
    }
    /* The texture: embedded PNG, decoded by TinyGLTF, linear/repeat sampler. */
    ck_assert_int_eq(rb.base_color_texture, 0);
    ck_assert_str_eq(rb.image_mime, "image/png");
    ck_assert_int_eq(rb.image_width, 8);
    ck_assert_int_eq(rb.image_height, 8);
    ck_assert_int_eq(rb.sampler_wrap_s, GL_REPEAT);
    ck_assert_int_eq(rb.sampler_mag_filter, GL_LINEAR);
    ck_assert_int_eq(rb.num_targets, 0);
    ck_assert_int_eq(rb.num_animations, 0);
    gltf_readback_free(&rb);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

START_TEST(area_weighted_normals_and_given_normals)
{
    /* A flat grid: every computed normal is exactly +z. */
    gltf_fixture f;
    make(&f, 6, 1);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "flat.glb");
    ins_io_glb_mesh plain = f.mesh;
    plain.uvs = NULL, plain.colors = NULL, plain.texture_png = NULL, plain.texture_png_size = 0;
    ck_assert_msg(ins_io_glb_write(path, &plain) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    gltf_readback rb;
    read_back(path, &rb);
    size_t nv = plain.num_vertices;
    for (size_t v = 0; v < nv; v++) {
        ck_assert_float_eq(rb.normals[3 * v + 0], 0);
        ck_assert_float_eq(rb.normals[3 * v + 1], 0);
        ck_assert_float_eq(rb.normals[3 * v + 2], 1);
    }
    ck_assert_ptr_null(rb.uvs0);
    ck_assert_ptr_null(rb.colors);
    ck_assert_int_eq(rb.base_color_texture, -1);
    ck_assert_int_eq(rb.num_materials, 1);
    gltf_readback_free(&rb);

    /* Area weighting: a vertex shared by a big face in z = 0 and a small one in x = 0
     * leans to the big face's normal (a plain average would give 45 degrees). */
    const float positions[] = {0, 0, 0, 4, 0, 0, 0, 4, 0, 0, 0, 1, 0, -1, 0};
    const uint32_t faces[] = {0, 1, 2, 0, 3, 4};
    ins_io_glb_mesh two = {.positions = positions, .faces = faces, .num_vertices = 5, .num_faces = 2};
    ck_assert_msg(ins_io_glb_write(path, &two) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    read_back(path, &rb);
    /* Face 0: e1 x e2 = (4,0,0) x (0,4,0) = (0,0,16), twice its area 8; face 1 (0, 3, 4):
     * (0,0,1) x (0,-1,0) = (1,0,0), twice its area 0.5. Vertex 0 gets (1, 0, 16). */
    double len = sqrt(1.0 + 256.0);
    ck_assert_double_eq_tol(rb.normals[0], 1 / len, 1e-6);
    ck_assert_double_eq_tol(rb.normals[1], 0, 1e-6);
    ck_assert_double_eq_tol(rb.normals[2], 16 / len, 1e-6);
    gltf_readback_free(&rb);

    /* Given normals are renormalised (here scaled by 3). */
    float *normals = malloc(nv * 3 * sizeof(float));
    for (size_t v = 0; v < nv; v++) {
        normals[3 * v + 0] = 0, normals[3 * v + 1] = 3 * 0.6f, normals[3 * v + 2] = 3 * 0.8f;
    }
    plain.normals = normals;
    ck_assert_msg(ins_io_glb_write(path, &plain) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    read_back(path, &rb);
    ck_assert_double_lt(unit_error(rb.normals, nv), 1e-6);
    ck_assert_double_eq_tol(rb.normals[1], 0.6, 1e-6);
    ck_assert_float_eq(normals[1], 3 * 0.6f); /* the caller's array is unchanged */
    gltf_readback_free(&rb);
    free(normals);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

START_TEST(large_meshes_use_32_bit_indices)
{
    gltf_fixture f;
    make(&f, 257, 0); /* 66049 vertices: 65535 would be the restart value */
    f.mesh.texture_png = NULL, f.mesh.texture_png_size = 0;
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "big.glb");
    ck_assert_msg(ins_io_glb_write(path, &f.mesh) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    gltf_readback rb;
    read_back(path, &rb);
    ck_assert_int_eq(rb.index_component_type, GL_UNSIGNED_INT);
    ck_assert_uint_eq(rb.num_indices, 3 * f.mesh.num_faces);
    ck_assert_int_eq(memcmp(rb.indices, f.faces, rb.num_indices * sizeof(uint32_t)), 0);
    gltf_readback_free(&rb);

    /* 65535 vertices still fit 16 bits (the largest index is 65534). */
    f.mesh.num_vertices = 65535;
    size_t kept = 0;
    for (size_t t = 0; t < f.mesh.num_faces; t++) {
        const uint32_t *q = f.faces + 3 * t;
        if (q[0] < 65535 && q[1] < 65535 && q[2] < 65535) {
            memmove(f.faces + 3 * kept++, q, 3 * sizeof(uint32_t));
        }
    }
    f.mesh.num_faces = kept;
    ck_assert_msg(ins_io_glb_write(path, &f.mesh) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    read_back(path, &rb);
    ck_assert_int_eq(rb.index_component_type, GL_UNSIGNED_SHORT);
    ck_assert_int_eq(memcmp(rb.indices, f.faces, rb.num_indices * sizeof(uint32_t)), 0);
    gltf_readback_free(&rb);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

START_TEST(draco_keeps_vertex_order_within_quantisation_step)
{
    gltf_fixture f;
    make(&f, 20, 0);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "draco.glb");
    ins_io_draco_options opt = {.position_bits = 12, .uv_bits = 11};
    ck_assert_msg(ins_io_glb_draco_write(path, &f.mesh, &opt) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    gltf_readback rb;
    read_back(path, &rb);
    size_t nv = f.mesh.num_vertices, nf = f.mesh.num_faces;
    ck_assert(rb.draco);
    ck_assert(rb.draco_required);
    ck_assert(!rb.attribute_has_view); /* the decoder fills the accessors */
    ck_assert_ptr_null(rb.indices);
    ck_assert_uint_eq(rb.num_vertices, nv);
    ck_assert_uint_eq(rb.num_indices, 3 * nf);
    ck_assert(rb.has_position_bounds);
    for (int k = 0; k < 4; k++) {
        ck_assert_int_ge(rb.draco_ids[k], 0); /* all four attributes, by unique id */
    }
    ck_assert_uint_eq(rb.draco_num_points, nv);
    ck_assert_uint_eq(rb.draco_num_faces, nf);
    ck_assert_int_eq(memcmp(rb.draco_faces, f.faces, nf * 3 * sizeof(uint32_t)), 0);
    /* Vertex i is vertex i: within a quantisation step (extent / 2^bits) of the
     * input, per coordinate. The grid spans 2 in x and y. */
    float step = 2.0f / (1 << 12);
    ck_assert_float_le(max_error(rb.draco_positions, f.positions, 3 * nv), step);
    ck_assert_float_le(max_error(rb.draco_uvs, f.uvs, 2 * nv), 1.0f / (1 << 11));
    ck_assert_float_le(max_error(rb.draco_colors, f.colors, 3 * nv), 1.0f / (1 << 10));
    /* Normals: the plain writer's (computed the same way), octahedral 10 bits. */
    char *plain_path = ins_test_path_join(dir, "plain.glb");
    ck_assert(ins_io_glb_write(plain_path, &f.mesh) == INS_IO_STATUS_OK);
    gltf_readback plain;
    read_back(plain_path, &plain);
    ck_assert_float_le(max_error(rb.draco_normals, plain.normals, 3 * nv), 0.01f);
    ck_assert_str_eq(rb.image_mime, "image/png");
    gltf_readback_free(&plain);
    gltf_readback_free(&rb);

    /* Without uvs and colours the map has only POSITION and NORMAL. */
    ins_io_glb_mesh bare = f.mesh;
    bare.uvs = NULL, bare.colors = NULL, bare.texture_png = NULL, bare.texture_png_size = 0;
    ck_assert(ins_io_glb_draco_write(path, &bare, NULL) == INS_IO_STATUS_OK);
    read_back(path, &rb);
    ck_assert_int_ge(rb.draco_ids[0], 0);
    ck_assert_int_ge(rb.draco_ids[1], 0);
    ck_assert_int_eq(rb.draco_ids[2], -1);
    ck_assert_int_eq(rb.draco_ids[3], -1);
    ck_assert_float_le(max_error(rb.draco_positions, f.positions, 3 * nv), 2.0f / (1 << 14));
    gltf_readback_free(&rb);
    free(plain_path);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

/* Writes `frames` frames of the fixture's wave; checks the directory holds nothing
 * but finished files while it streams. */
static void write_anim(const char *dir, const char *path, const gltf_fixture *f, int frames,
                       const ins_io_anim_glb_options *opt, int entries_before)
{
    ins_io_anim_glb *w;
    ck_assert_msg(ins_io_anim_glb_open(&w, path, &f->mesh, frames, opt) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    float *frame = malloc(f->mesh.num_vertices * 3 * sizeof(float));
    for (int k = 0; k < frames; k++) {
        gltf_fixture_frame(f, k, frame);
        ck_assert_msg(ins_io_anim_glb_add_frame(w, frame, NULL) == INS_IO_STATUS_OK, "%s",
                      ins_io_last_error());
        /* The frames' temporary file is unlinked: nothing new is visible. */
        ck_assert_int_eq(ins_test_count_entries(dir), entries_before);
    }
    free(frame);
    ck_assert_msg(ins_io_anim_glb_commit(w) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
}

START_TEST(anim_has_one_target_per_frame)
{
    gltf_fixture f;
    make(&f, 10, 0);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "anim.glb");
    const int frames = 7;
    ins_io_anim_glb_options opt = {.fps = 24};
    write_anim(dir, path, &f, frames, &opt, 0);
    ck_assert_int_eq(ins_test_count_entries(dir), 1);

    gltf_readback rb;
    read_back(path, &rb);
    size_t nv = f.mesh.num_vertices;
    ck_assert_uint_eq(rb.num_vertices, nv);
    ck_assert_float_eq(max_error(rb.positions, f.positions, 3 * nv), 0);
    ck_assert_int_eq(rb.num_targets, frames);
    /* The default pose (no animation playing) is frame 0; targets are named. */
    ck_assert_uint_eq(rb.num_mesh_weights, frames);
    for (int k = 0; k < frames; k++) {
        ck_assert_float_eq(rb.mesh_weights[k], k == 0 ? 1.0f : 0.0f);
    }
    ck_assert_int_eq(rb.num_target_names, frames);
    ck_assert_str_eq(rb.target_name0, "frame_000000");
    ck_assert_str_eq(rb.target_name_last, "frame_000006");
    float *frame = malloc(nv * 3 * sizeof(float));
    float *posed = malloc(nv * 3 * sizeof(float));
    float *normal = malloc(nv * 3 * sizeof(float));
    for (int k = 0; k < frames; k++) {
        gltf_fixture_frame(&f, k, frame);
        const float *d = rb.target_positions + (size_t)k * nv * 3;
        const float *dn = rb.target_normals + (size_t)k * nv * 3;
        for (size_t i = 0; i < 3 * nv; i++) {
            posed[i] = rb.positions[i] + d[i];
            normal[i] = rb.normals[i] + dn[i];
        }
        ck_assert_float_le(max_error(posed, frame, 3 * nv), 1e-6f);
        /* Frame normals are unit; they differ from the canonical ones (it moved). */
        ck_assert_double_lt(unit_error(normal, nv), 1e-5);
        if (k > 0) {
            ck_assert_float_gt(max_error(normal, rb.normals, 3 * nv), 1e-3f);
        }
        /* Each target's min/max are its deltas'. */
        for (int c = 0; c < 3; c++) {
            float lo = INFINITY, hi = -INFINITY;
            for (size_t v = 0; v < nv; v++) {
                lo = fminf(lo, d[3 * v + c]), hi = fmaxf(hi, d[3 * v + c]);
            }
            ck_assert_float_eq(rb.target_min[3 * k + c], lo);
            ck_assert_float_eq(rb.target_max[3 * k + c], hi);
        }
    }
    /* The animation: times k / fps, one-hot weights, STEP, on node 0's weights, and a
     * closing key at frames / fps that holds the last frame. */
    ck_assert_int_eq(rb.num_animations, 1);
    ck_assert_str_eq(rb.interpolation, "STEP");
    ck_assert_str_eq(rb.channel_path, "weights");
    ck_assert_int_eq(rb.channel_node, 0);
    ck_assert_uint_eq(rb.num_times, frames + 1);
    ck_assert(rb.times_have_bounds);
    for (int k = 0; k <= frames; k++) {
        ck_assert_float_eq_tol(rb.times[k], k / 24.0f, 1e-6f);
    }
    ck_assert_uint_eq(rb.num_outputs, (size_t)(frames + 1) * frames);
    for (int k = 0; k <= frames; k++) {
        for (int t = 0; t < frames; t++) {
            int hot = k < frames ? k : frames - 1;
            ck_assert_float_eq(rb.outputs[k * frames + t], t == hot ? 1.0f : 0.0f);
        }
    }
    gltf_readback_free(&rb);

    /* LINEAR, default fps (30). */
    opt = (ins_io_anim_glb_options){.linear = 1};
    write_anim(dir, path, &f, 3, &opt, 1);
    read_back(path, &rb);
    ck_assert_str_eq(rb.interpolation, "LINEAR");
    ck_assert_int_eq(rb.num_targets, 3);
    ck_assert_float_eq_tol(rb.times[2], 2 / 30.0f, 1e-6f);
    ck_assert_float_eq_tol(rb.times[3], 3 / 30.0f, 1e-6f);
    gltf_readback_free(&rb);
    free(frame);
    free(posed);
    free(normal);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

/* A looping player's clip lasts until its last key: that must be frames / fps (a 4 s
 * kick, 120 frames at 30 fps, lasts 4 s, not 3.967 s), and the weights a player shows
 * at any time t in [0, frames / fps) are frame floor(t fps)'s. */
START_TEST(anim_loop_lasts_frames_over_fps)
{
    gltf_fixture f;
    make(&f, 6, 0);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "kick.glb");
    const int frames = 120;
    ins_io_anim_glb_options opt = {.fps = 30};
    write_anim(dir, path, &f, frames, &opt, 0);
    gltf_readback rb;
    read_back(path, &rb);
    ck_assert_uint_eq(rb.num_times, frames + 1);
    ck_assert_float_eq(rb.times[0], 0.0f);
    ck_assert_float_eq_tol(rb.times[rb.num_times - 1], 4.0f, 1e-6f);
    /* STEP sampling at the middle of each frame's interval picks that frame. */
    for (int k = 0; k < frames; k++) {
        float t = (k + 0.5f) / 30.0f;
        size_t key = 0;
        while (key + 1 < rb.num_times && rb.times[key + 1] <= t) {
            key++;
        }
        ck_assert_float_eq(rb.outputs[key * frames + k], 1.0f);
    }
    /* The default pose is frame 0. */
    ck_assert_float_eq(rb.mesh_weights[0], 1.0f);
    ck_assert_float_eq(rb.mesh_weights[1], 0.0f);
    gltf_readback_free(&rb);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

START_TEST(anim_given_normals_and_sixty_targets)
{
    gltf_fixture f;
    make(&f, 6, 1);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "anim.glb");
    size_t nv = f.mesh.num_vertices;
    const int frames = 60;
    ins_io_anim_glb *w;
    ck_assert(ins_io_anim_glb_open(&w, path, &f.mesh, frames, NULL) == INS_IO_STATUS_OK);
    float *frame = malloc(nv * 3 * sizeof(float)), *normals = malloc(nv * 3 * sizeof(float));
    for (int k = 0; k < frames; k++) {
        for (size_t v = 0; v < nv; v++) {
            frame[3 * v + 0] = f.positions[3 * v + 0];
            frame[3 * v + 1] = f.positions[3 * v + 1];
            frame[3 * v + 2] = 0.01f * k; /* rises, stays flat */
            normals[3 * v + 0] = 0, normals[3 * v + 1] = 0, normals[3 * v + 2] = 2; /* scaled */
        }
        ck_assert(ins_io_anim_glb_add_frame(w, frame, normals) == INS_IO_STATUS_OK);
    }
    ck_assert(ins_io_anim_glb_commit(w) == INS_IO_STATUS_OK);
    gltf_readback rb;
    read_back(path, &rb);
    ck_assert_int_eq(rb.num_targets, frames);
    const float *last = rb.target_positions + (size_t)(frames - 1) * nv * 3;
    const float *last_n = rb.target_normals + (size_t)(frames - 1) * nv * 3;
    ck_assert_float_eq_tol(last[2], 0.59f, 1e-6f);
    ck_assert_float_eq(last_n[2], 0); /* +z both: renormalised, delta 0 */
    ck_assert_float_eq_tol(rb.target_min[3 * (frames - 1) + 2], 0.59f, 1e-6f);
    gltf_readback_free(&rb);
    free(frame);
    free(normals);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

START_TEST(anim_failures_leave_no_file)
{
    gltf_fixture f;
    make(&f, 5, 0);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "anim.glb");
    ins_test_write_file(path, "old", 3);
    size_t nv = f.mesh.num_vertices;
    float *frame = malloc(nv * 3 * sizeof(float));
    gltf_fixture_frame(&f, 1, frame);
    ins_io_anim_glb *w;

    /* Fewer frames than announced. */
    ck_assert(ins_io_anim_glb_open(&w, path, &f.mesh, 3, NULL) == INS_IO_STATUS_OK);
    ck_assert(ins_io_anim_glb_add_frame(w, frame, NULL) == INS_IO_STATUS_OK);
    ck_assert_int_eq(ins_io_anim_glb_commit(w), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "1 of the 3"));

    /* A NaN frame: refused, and sticky, so the commit refuses too. */
    ck_assert(ins_io_anim_glb_open(&w, path, &f.mesh, 2, NULL) == INS_IO_STATUS_OK);
    frame[7] = NAN;
    ck_assert_int_eq(ins_io_anim_glb_add_frame(w, frame, NULL), INS_IO_STATUS_BAD_INPUT);
    frame[7] = 0;
    ck_assert_int_eq(ins_io_anim_glb_add_frame(w, frame, NULL), INS_IO_STATUS_BAD_INPUT);
    ck_assert_int_eq(ins_io_anim_glb_add_frame(w, frame, NULL), INS_IO_STATUS_BAD_INPUT);
    ck_assert_int_eq(ins_io_anim_glb_commit(w), INS_IO_STATUS_BAD_INPUT);

    /* One frame too many. */
    ck_assert(ins_io_anim_glb_open(&w, path, &f.mesh, 1, NULL) == INS_IO_STATUS_OK);
    ck_assert(ins_io_anim_glb_add_frame(w, frame, NULL) == INS_IO_STATUS_OK);
    ck_assert_int_eq(ins_io_anim_glb_add_frame(w, frame, NULL), INS_IO_STATUS_BAD_INPUT);
    ck_assert_int_eq(ins_io_anim_glb_commit(w), INS_IO_STATUS_BAD_INPUT);

    /* Abort; a bad canonical mesh; bad frame counts and fps. */
    ck_assert(ins_io_anim_glb_open(&w, path, &f.mesh, 2, NULL) == INS_IO_STATUS_OK);
    ck_assert(ins_io_anim_glb_add_frame(w, frame, NULL) == INS_IO_STATUS_OK);
    ins_io_anim_glb_abort(w);
    ins_io_anim_glb_abort(NULL);
    ins_io_glb_mesh bad = f.mesh;
    bad.positions = frame;
    frame[0] = INFINITY;
    ck_assert_int_eq(ins_io_anim_glb_open(&w, path, &bad, 2, NULL), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_null(w);
    ck_assert_int_eq(ins_io_anim_glb_open(&w, path, &f.mesh, 0, NULL), INS_IO_STATUS_BAD_INPUT);
    ins_io_anim_glb_options opt = {.fps = -1};
    ck_assert_int_eq(ins_io_anim_glb_open(&w, path, &f.mesh, 2, &opt), INS_IO_STATUS_BAD_INPUT);

    char text[16];
    read_file_text(path, text, sizeof text);
    ck_assert_str_eq(text, "old");
    ck_assert_int_eq(ins_test_count_entries(dir), 1);

    /* A directory that does not exist: an I/O error at open. */
    char *missing = ins_test_path_join(dir, "no/such/anim.glb");
    ck_assert_int_eq(ins_io_anim_glb_open(&w, missing, &f.mesh, 2, NULL), INS_IO_STATUS_IO_ERROR);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "no/such/anim.glb"));
    free(missing);
    free(frame);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

START_TEST(vat_mesh_has_texel_uvs_and_extras)
{
    gltf_fixture f;
    make(&f, 9, 0);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "vat.glb");
    ck_assert_msg(ins_io_vat_glb_write(path, &f.mesh, 48, 24.0f, "walk_positions.exr",
                                       "walk_normals.exr") == INS_IO_STATUS_OK,
                  "%s", ins_io_last_error());
    gltf_readback rb;
    read_back(path, &rb);
    size_t nv = f.mesh.num_vertices;
    ck_assert_ptr_nonnull(rb.uvs1);
    /* Under INS_IO_VAT_MAX_WIDTH vertices: one row per frame, frame 0's row first. */
    for (size_t v = 0; v < nv; v++) {
        ck_assert_float_eq_tol(rb.uvs1[2 * v], (v + 0.5) / nv, 1e-7);
        ck_assert_float_eq_tol(rb.uvs1[2 * v + 1], 0.5 / 48, 1e-7);
    }
    ck_assert_int_eq(rb.vat_width, (int)nv);
    ck_assert_int_eq(rb.vat_rows_per_frame, 1);
    ck_assert_int_eq(rb.vat_height, 48);
    ck_assert_float_eq(max_error(rb.uvs0, f.uvs, 2 * nv), 0);
    ck_assert(rb.has_vat);
    ck_assert_str_eq(rb.vat_positions, "walk_positions.exr");
    ck_assert_str_eq(rb.vat_normals, "walk_normals.exr");
    ck_assert_int_eq(rb.vat_frames, 48);
    ck_assert_double_eq(rb.vat_fps, 24.0);
    gltf_readback_free(&rb);

    ck_assert_int_eq(ins_io_vat_glb_write(path, &f.mesh, 0, 24.0f, "p.exr", "n.exr"),
                     INS_IO_STATUS_BAD_INPUT);
    ck_assert_int_eq(ins_io_vat_glb_write(path, &f.mesh, 4, NAN, "p.exr", "n.exr"),
                     INS_IO_STATUS_BAD_INPUT);
    ck_assert_int_eq(ins_io_vat_glb_write(path, &f.mesh, 4, 24.0f, "", "n.exr"),
                     INS_IO_STATUS_BAD_INPUT);
    ck_assert_int_eq(ins_io_vat_glb_write(path, &f.mesh, 4, 24.0f, "p.exr", "\xff\xfe.exr"),
                     INS_IO_STATUS_BAD_INPUT);
    read_back(path, &rb); /* the first file is still there */
    ck_assert_int_eq(rb.vat_frames, 48);
    gltf_readback_free(&rb);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

/* 260 x 260 = 67,600 vertices wrap into rows of 4096: 17 rows a frame; TEXCOORD_1 is the
 * centre of vertex i's texel (i mod 4096, i div 4096) in frame 0. */
START_TEST(vat_wide_mesh_wraps_into_rows)
{
    gltf_fixture f;
    make(&f, 260, 0);
    size_t nv = f.mesh.num_vertices;
    ins_io_vat_layout layout;
    ck_assert_int_eq(ins_io_vat_layout_make(&layout, nv, 6), INS_IO_STATUS_OK);
    ck_assert_int_eq(layout.width, 4096);
    ck_assert_int_eq(layout.rows_per_frame, 17);
    ck_assert_int_eq(layout.height, 6 * 17);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "vat.glb");
    ck_assert_msg(ins_io_vat_glb_write(path, &f.mesh, 6, 30.0f, "p.exr", "n.exr") == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    gltf_readback rb;
    read_back(path, &rb);
    ck_assert_int_eq(rb.vat_width, 4096);
    ck_assert_int_eq(rb.vat_rows_per_frame, 17);
    ck_assert_int_eq(rb.vat_height, 102);
    for (size_t v = 0; v < nv; v += 997) {
        ck_assert_int_eq((int)floor(rb.uvs1[2 * v] * 4096), (int)(v % 4096));
        ck_assert_int_eq((int)floor(rb.uvs1[2 * v + 1] * 102), (int)(v / 4096));
    }
    gltf_readback_free(&rb);
    /* 16384 rows at most: 963 frames of 17 rows fit, 964 do not, and nothing is written. */
    ck_assert_int_eq(ins_io_vat_layout_make(&layout, nv, 963), INS_IO_STATUS_OK);
    ck_assert_int_eq(ins_io_vat_layout_make(&layout, nv, 964), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "at most 963 frames"));
    char *other = ins_test_path_join(dir, "long.glb");
    ck_assert_int_eq(ins_io_vat_glb_write(other, &f.mesh, 964, 30.0f, "p.exr", "n.exr"), INS_IO_STATUS_BAD_INPUT);
    ck_assert_int_eq(ins_test_count_entries(dir), 1);
    free(other);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

/* texture_uri: the image is a URI beside the file, not embedded; the PNG given is ignored. */
START_TEST(texture_uri_is_referenced_not_embedded)
{
    gltf_fixture f;
    make(&f, 6, 0);
    char *dir = ins_test_temp_dir_make();
    char *png = ins_test_path_join(dir, "texture.png");
    ins_test_write_file(png, f.png.data, f.png.size);
    char *embedded = ins_test_path_join(dir, "embedded.glb"), *shared = ins_test_path_join(dir, "shared.glb");
    ck_assert(ins_io_glb_write(embedded, &f.mesh) == INS_IO_STATUS_OK);
    ins_io_glb_mesh m = f.mesh;
    m.texture_uri = "texture.png";
    ck_assert_msg(ins_io_glb_write(shared, &m) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    gltf_readback rb;
    read_back(shared, &rb);
    ck_assert_str_eq(rb.image_uri, "texture.png");
    ck_assert_int_eq(rb.image_width, 8); /* TinyGLTF found and decoded it beside the file */
    gltf_readback_free(&rb);
    struct stat a, b;
    ck_assert_int_eq(stat(embedded, &a), 0);
    ck_assert_int_eq(stat(shared, &b), 0);
    ck_assert_int_ge(a.st_size - b.st_size, (off_t)f.png.size);
    /* Draco frames too */
    char *draco = ins_test_path_join(dir, "draco.glb");
    ck_assert(ins_io_glb_draco_write(draco, &m, NULL) == INS_IO_STATUS_OK);
    read_back(draco, &rb);
    ck_assert_str_eq(rb.image_uri, "texture.png");
    gltf_readback_free(&rb);
    /* a URI needs uvs, and must be non-empty UTF-8 */
    m.uvs = NULL;
    ck_assert_int_eq(ins_io_glb_write(shared, &m), INS_IO_STATUS_BAD_INPUT);
    m.uvs = f.mesh.uvs;
    m.texture_uri = "";
    ck_assert_int_eq(ins_io_glb_write(shared, &m), INS_IO_STATUS_BAD_INPUT);
    m.texture_uri = "\xff.png";
    ck_assert_int_eq(ins_io_glb_write(shared, &m), INS_IO_STATUS_BAD_INPUT);
    free(draco), free(png), free(embedded), free(shared);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

typedef ins_io_status (*writer)(const char *path, const ins_io_glb_mesh *mesh);

static ins_io_status write_draco(const char *path, const ins_io_glb_mesh *mesh)
{
    return ins_io_glb_draco_write(path, mesh, NULL);
}

static ins_io_status write_vat(const char *path, const ins_io_glb_mesh *mesh)
{
    return ins_io_vat_glb_write(path, mesh, 2, 30, "p.exr", "n.exr");
}

START_TEST(bad_input_leaves_the_old_file)
{
    writer writers[] = {ins_io_glb_write, write_draco, write_vat};
    gltf_fixture f;
    make(&f, 5, 0);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "out.glb");
    size_t nv = f.mesh.num_vertices;
    float *copy = malloc(nv * 3 * sizeof(float));
    float *normals = calloc(nv * 3, sizeof(float));
    uint32_t *faces = malloc(f.mesh.num_faces * 3 * sizeof(uint32_t));
    for (size_t i = 0; i < sizeof writers / sizeof writers[0]; i++) {
        ins_test_write_file(path, "old", 3);
        ins_io_glb_mesh m = f.mesh;

        memcpy(copy, f.positions, nv * 3 * sizeof(float));
        copy[3 * 4 + 1] = NAN;
        m.positions = copy;
        ck_assert_int_eq(writers[i](path, &m), INS_IO_STATUS_BAD_INPUT);
        ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "vertex 4"));
        m = f.mesh;

        memcpy(faces, f.faces, f.mesh.num_faces * 3 * sizeof(uint32_t));
        faces[5] = (uint32_t)nv;
        m.faces = faces;
        ck_assert_int_eq(writers[i](path, &m), INS_IO_STATUS_BAD_INPUT);
        ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "face 1"));
        m = f.mesh;

        m.normals = normals; /* all zero */
        ck_assert_int_eq(writers[i](path, &m), INS_IO_STATUS_BAD_INPUT);
        m = f.mesh;

        m.uvs = NULL; /* a texture without uvs */
        ck_assert_int_eq(writers[i](path, &m), INS_IO_STATUS_BAD_INPUT);
        m = f.mesh;

        static const uint8_t jpeg[8] = {0xff, 0xd8, 0xff, 0xe0, 0, 0x10, 'J', 'F'};
        m.texture_png = jpeg, m.texture_png_size = sizeof jpeg;
        ck_assert_int_eq(writers[i](path, &m), INS_IO_STATUS_BAD_INPUT);
        m = f.mesh;

        m.num_faces = 0;
        ck_assert_int_eq(writers[i](path, &m), INS_IO_STATUS_BAD_INPUT);

        char text[16];
        read_file_text(path, text, sizeof text);
        ck_assert_str_eq(text, "old");
        ck_assert_int_eq(ins_test_count_entries(dir), 1);
    }
    /* Bad Draco options are bad input too. */
    ins_io_draco_options opt = {.normal_bits = 31};
    ck_assert_int_eq(ins_io_glb_draco_write(path, &f.mesh, &opt), INS_IO_STATUS_BAD_INPUT);
    ck_assert_int_eq(ins_test_count_entries(dir), 1);
    /* An unwritable place is an I/O error naming the file. */
    char *missing = ins_test_path_join(dir, "no/such/out.glb");
    ck_assert_int_eq(ins_io_glb_write(missing, &f.mesh), INS_IO_STATUS_IO_ERROR);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "no/such/out.glb"));
    free(missing);
    free(copy);
    free(normals);
    free(faces);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

START_TEST(colours_are_clamped_and_the_input_kept)
{
    gltf_fixture f;
    make(&f, 4, 0);
    f.colors[0] = 1.5f, f.colors[1] = -0.25f;
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "c.glb");
    ck_assert(ins_io_glb_write(path, &f.mesh) == INS_IO_STATUS_OK);
    gltf_readback rb;
    read_back(path, &rb);
    ck_assert_float_eq(rb.colors[0], 1.0f);
    ck_assert_float_eq(rb.colors[1], 0.0f);
    ck_assert_float_eq(rb.colors[2], f.colors[2]);
    ck_assert_float_eq(f.colors[0], 1.5f);
    gltf_readback_free(&rb);
    free(path);
    ins_test_temp_dir_remove(dir);
    gltf_fixture_free(&f);
}
END_TEST

static Suite *gltf_write_suite(void)
{
    Suite *s = suite_create("io_gltf_write");
    TCase *tc = tcase_create("gltf_write");
    tcase_add_test(tc, static_textured_round_trip);
    tcase_add_test(tc, area_weighted_normals_and_given_normals);
    tcase_add_test(tc, large_meshes_use_32_bit_indices);
    tcase_add_test(tc, draco_keeps_vertex_order_within_quantisation_step);
    tcase_add_test(tc, anim_has_one_target_per_frame);
    tcase_add_test(tc, anim_loop_lasts_frames_over_fps);
    tcase_add_test(tc, anim_given_normals_and_sixty_targets);
    tcase_add_test(tc, anim_failures_leave_no_file);
    tcase_add_test(tc, vat_mesh_has_texel_uvs_and_extras);
    tcase_add_test(tc, vat_wide_mesh_wraps_into_rows);
    tcase_add_test(tc, texture_uri_is_referenced_not_embedded);
    tcase_add_test(tc, bad_input_leaves_the_old_file);
    tcase_add_test(tc, colours_are_clamped_and_the_input_kept);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(gltf_write_suite());
}
