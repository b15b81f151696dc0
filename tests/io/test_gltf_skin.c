/* Skinned glTF characters (io/gltf_skin.cpp): the Khronos sample characters in
 * ../shared/data (skipped when absent), and a small .glb built here whose skeleton,
 * weld and sampled animation have answers worked out by hand. */
#include "ins_io.h"
#include "ins_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------- helpers */

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}

/* Writes a .glb of `json` and an optional binary chunk to `path`. */
static void write_glb(const char *path, const char *json, const void *bin, size_t bin_size)
{
    size_t n = strlen(json), jpad = (n + 3) & ~(size_t)3, bpad = (bin_size + 3) & ~(size_t)3;
    size_t total = 12 + 8 + jpad + (bin ? 8 + bpad : 0);
    uint8_t *glb = calloc(1, total);
    ck_assert_ptr_nonnull(glb);
    memcpy(glb, "glTF", 4);
    put_u32(glb + 4, 2);
    put_u32(glb + 8, (uint32_t)total);
    put_u32(glb + 12, (uint32_t)jpad);
    memcpy(glb + 16, "JSON", 4);
    memset(glb + 20, ' ', jpad);
    memcpy(glb + 20, json, n);
    if (bin) {
        uint8_t *c = glb + 20 + jpad;
        put_u32(c, (uint32_t)bpad);
        memcpy(c + 4, "BIN\0", 4);
        memcpy(c + 8, bin, bin_size);
    }
    ins_test_write_file(path, glb, total);
    free(glb);
}

/* Every undirected edge of `faces` used by exactly two faces, and every directed edge
 * once (a closed, consistently oriented surface). Returns the number of bad edges. */
static int count_open_edges(const uint32_t *faces, size_t num_faces)
{
    size_t n = 3 * num_faces;
    uint64_t *directed = malloc(n * sizeof(uint64_t));
    ck_assert_ptr_nonnull(directed);
    for (size_t f = 0; f < num_faces; f++) {
        for (int k = 0; k < 3; k++) {
            uint64_t a = faces[3 * f + (size_t)k], b = faces[3 * f + (size_t)(k + 1) % 3];
            directed[3 * f + (size_t)k] = a << 32 | b;
        }
    }
    int bad = 0;
    for (size_t i = 0; i < n; i++) {
        uint64_t e = directed[i], reverse = (e << 32) | (e >> 32);
        int same = 0, opposite = 0;
        for (size_t k = 0; k < n; k++) {
            same += directed[k] == e;
            opposite += directed[k] == reverse;
        }
        bad += same != 1 || opposite != 1;
    }
    free(directed);
    return bad;
}

/* Sorts edges to count them in O(n log n): used for the big mesh. */
static int compare_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

/* As count_open_edges, for large meshes. */
static int count_open_edges_sorted(const uint32_t *faces, size_t num_faces)
{
    size_t n = 3 * num_faces;
    uint64_t *directed = malloc(n * sizeof(uint64_t)), *undirected = malloc(n * sizeof(uint64_t));
    ck_assert_ptr_nonnull(directed);
    ck_assert_ptr_nonnull(undirected);
    for (size_t f = 0; f < num_faces; f++) {
        for (int k = 0; k < 3; k++) {
            uint64_t a = faces[3 * f + (size_t)k], b = faces[3 * f + (size_t)(k + 1) % 3];
            directed[3 * f + (size_t)k] = a << 32 | b;
            undirected[3 * f + (size_t)k] = a < b ? a << 32 | b : b << 32 | a;
        }
    }
    qsort(directed, n, sizeof(uint64_t), compare_u64);
    qsort(undirected, n, sizeof(uint64_t), compare_u64);
    int bad = 0;
    for (size_t i = 0; i + 1 < n; i++) {
        bad += directed[i] == directed[i + 1]; /* a directed edge twice: flipped face */
    }
    for (size_t i = 0; i < n;) {
        size_t k = i;
        while (k < n && undirected[k] == undirected[i]) {
            k++;
        }
        bad += k - i != 2;
        i = k;
    }
    free(directed);
    free(undirected);
    return bad;
}


/* The skin weights: each vertex's 4 sum to 1, sorted largest first, joints in range. */
static void check_weights(const uint16_t *joints, const float *weights, size_t n, int num_joints)
{
    for (size_t v = 0; v < n; v++) {
        double sum = 0.0;
        for (int k = 0; k < 4; k++) {
            ck_assert_float_ge(weights[4 * v + k], 0.0f);
            if (k) {
                ck_assert_float_le(weights[4 * v + k], weights[4 * v + k - 1]);
            }
            if (weights[4 * v + k] > 0) {
                ck_assert_int_lt(joints[4 * v + k], num_joints);
            }
            sum += weights[4 * v + k];
        }
        ck_assert_double_eq_tol(sum, 1.0, 1e-6);
    }
}

/* The welded mesh is the original one with coincident vertices merged: each vertex
 * lies at its welded vertex, faces map through weld_map, no two welded vertices
 * coincide. */
static void check_weld(const ins_io_gltf_character *c)
{
    const ins_io_mesh *m = &c->mesh, *w = &c->welded;
    for (size_t v = 0; v < m->num_vertices; v++) {
        ck_assert_uint_lt(c->weld_map[v], w->num_vertices);
        for (int i = 0; i < 3; i++) {
            ck_assert_float_eq_tol(m->positions[3 * v + (size_t)i],
                                   w->positions[3 * c->weld_map[v] + (size_t)i], 1e-5f);
        }
    }
    ck_assert_uint_eq(w->num_faces, m->num_faces); /* no face collapsed in these files */
    for (size_t i = 0; i < 3 * m->num_faces; i++) {
        ck_assert_uint_eq(w->faces[i], c->weld_map[m->faces[i]]);
    }
    uint32_t *again = malloc(w->num_vertices * sizeof(uint32_t));
    ck_assert_ptr_nonnull(again);
    ck_assert_uint_eq(ins_io_weld_positions(again, w->positions, w->num_vertices, 1e-7),
                      w->num_vertices);
    free(again);
}

/* Skins the mesh with `bones` and returns the largest distance to its vertices. */
static double skinning_error(const ins_io_gltf_character *c, const float *bones)
{
    size_t n = c->mesh.num_vertices;
    float *out = malloc(3 * n * sizeof(float));
    ck_assert_ptr_nonnull(out);
    ins_io_skin_positions(out, c->mesh.positions, c->joints, c->weights, n, bones,
                          c->skeleton.num_joints);
    double worst = 0.0;
    for (size_t i = 0; i < 3 * n; i++) {
        worst = fmax(worst, fabs(out[i] - c->mesh.positions[i]));
    }
    free(out);
    return worst;
}

/* ------------------------------------------------------ CesiumMan.glb */

START_TEST(cesium_man_loads_and_welds_watertight)
{
    const char *glb = ins_test_data_path("CesiumMan.glb");
    if (!glb) {
        return;
    }
    ins_io_gltf_character c;
    ck_assert_msg(ins_io_gltf_character_read(glb, NULL, &c) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_int_eq(c.skeleton.num_joints, 19);
    ck_assert_uint_eq(c.mesh.num_vertices, 3273);
    ck_assert_uint_eq(c.mesh.num_faces, 14016 / 3);
    ck_assert_uint_eq(c.welded.num_vertices, 2338);
    ck_assert_ptr_nonnull(c.mesh.uvs);
    ck_assert_ptr_nonnull(c.normals);
    ck_assert_ptr_null(c.welded.uvs);
    ck_assert_int_eq(count_open_edges_sorted(c.welded.faces, c.welded.num_faces), 0);
    /* As split, it is not closed: the seams are open. */
    ck_assert_int_gt(count_open_edges_sorted(c.mesh.faces, c.mesh.num_faces), 0);
    check_weld(&c);
    check_weights(c.joints, c.weights, c.mesh.num_vertices, 19);
    check_weights(c.welded_joints, c.welded_weights, c.welded.num_vertices, 19);

    ck_assert_str_eq(c.skeleton.names[0], "Skeleton_torso_joint_1");
    ck_assert_int_eq(c.skeleton.parents[0], -1);
    ck_assert_int_eq(c.joint_nodes[0], 3);
    for (int j = 1; j < 19; j++) {
        ck_assert_int_ge(c.skeleton.parents[j], 0);
        ck_assert_int_lt(c.skeleton.parents[j], j);
    }
    /* The file's vertices are Z-up; its Z_UP node turns them, so in scene space the
     * character stands along +Y: the root joint at the hips, 0.68 m up, and the mesh
     * from the soles (y = 0) to the top of the head (1.51). */
    ck_assert_float_eq_tol(c.skeleton.rest_joints[1], 0.679f, 2e-3f);
    ck_assert_float_eq_tol(c.bind_to_scene[4 * 1 + 2], 1.0f, 1e-6f); /* file z -> scene y */
    float lo = INFINITY, hi = -INFINITY;
    for (size_t v = 0; v < c.mesh.num_vertices; v++) {
        lo = fminf(lo, c.mesh.positions[3 * v + 1]);
        hi = fmaxf(hi, c.mesh.positions[3 * v + 1]);
    }
    ck_assert_float_eq_tol(lo, 0.0f, 0.02f);
    ck_assert_float_eq_tol(hi, 1.51f, 0.02f);

    ck_assert_int_eq(c.num_animations, 1);
    ck_assert_int_eq(c.animation, 0);
    ck_assert_int_eq(c.motion.num_frames, 61); /* keys up to 2 s at 30 fps */
    ck_assert_double_eq(c.motion.fps, 30.0);

    ck_assert_int_eq(c.texture.width, 1024);
    ck_assert_int_eq(c.texture.height, 1024);
    ck_assert_ptr_nonnull(c.texture.pixels);
    size_t distinct = 0;
    for (size_t p = 1; p < 1024 * 1024; p++) {
        ck_assert_uint_eq(c.texture.pixels[4 * p + 3], 255); /* JPEG: opaque */
        distinct += memcmp(c.texture.pixels + 4 * p, c.texture.pixels, 3) != 0;
    }
    ck_assert_uint_gt(distinct, 1000); /* an image, not a blank */
    ins_io_gltf_character_free(&c);
    ck_assert_ptr_null(c.mesh.positions);
    ck_assert_ptr_null(c.skeleton.names);
}
END_TEST

START_TEST(cesium_man_bind_pose_reproduces_the_mesh)
{
    const char *glb = ins_test_data_path("CesiumMan.glb");
    if (!glb) {
        return;
    }
    ins_io_gltf_options opt = {.skip_texture = 1};
    ins_io_gltf_character c;
    ck_assert_msg(ins_io_gltf_character_read(glb, &opt, &c) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_ptr_null(c.texture.pixels);
    int nj = c.skeleton.num_joints;
    float bones[19 * 12];
    /* The nodes' own transforms are the bind configuration: every joint's G_joint IBM is
     * the same M, so the scene-space bones are identities and skinning gives back the mesh. */
    ck_assert_int_eq(c.node_pose.num_frames, 1);
    ck_assert_int_eq(ins_io_motion_bones(&c.skeleton, &c.node_pose, 0, bones), INS_IO_STATUS_OK);
    double err = skinning_error(&c, bones);
    ck_assert_msg(err < 1e-5, "bind pose moves vertices by %g", err);
    /* The same through the inverse bind matrices directly: B = G IBM. */
    float global[19 * 12];
    ck_assert_int_eq(ins_io_skeleton_globals(&c.skeleton, c.node_pose.local, global),
                     INS_IO_STATUS_OK);
    for (int j = 0; j < nj; j++) {
        const float *g = global + 12 * j, *m = c.inverse_bind + 12 * j;
        for (int r = 0; r < 3; r++) {
            for (int k = 0; k < 4; k++) {
                double v = (k == 3 ? g[4 * r + 3] : 0.0);
                for (int i = 0; i < 3; i++) {
                    v += (double)g[4 * r + i] * m[4 * i + k];
                }
                ck_assert_double_eq_tol(v, bones[12 * j + 4 * r + k], 1e-5);
            }
        }
    }
    /* Every animation frame: rigid, finite bones, and a posed mesh that moved. */
    double worst = 0.0, moved = 0.0;
    for (int f = 0; f < c.motion.num_frames; f++) {
        ck_assert_int_eq(ins_io_motion_bones(&c.skeleton, &c.motion, f, bones), INS_IO_STATUS_OK);
        worst = fmax(worst, ins_test_rigidity_error(bones, nj));
        moved = fmax(moved, skinning_error(&c, bones));
    }
    ck_assert_msg(worst < 1e-4, "bones deviate from rigid by %g", worst);
    ck_assert_double_gt(moved, 0.05); /* walking moves the feet by more than 5 cm */
    ck_assert_double_lt(moved, 2.0);
    ins_io_gltf_character_free(&c);
}
END_TEST

START_TEST(animation_is_selected_by_name_or_index)
{
    const char *glb = ins_test_data_path("CesiumMan.glb");
    if (!glb) {
        return;
    }
    ins_io_gltf_character c;
    ins_io_gltf_options opt = {.skip_texture = 1, .fps = 60};
    ck_assert_int_eq(ins_io_gltf_character_read(glb, &opt, &c), INS_IO_STATUS_OK);
    ck_assert_int_eq(c.motion.num_frames, 121);
    ck_assert_str_eq(c.animation_names[0], ""); /* unnamed in the file */
    ins_io_gltf_character_free(&c);

    opt.animation_name = "";
    ck_assert_int_eq(ins_io_gltf_character_read(glb, &opt, &c), INS_IO_STATUS_OK);
    ck_assert_int_eq(c.animation, 0);
    ins_io_gltf_character_free(&c);

    opt.animation_name = "Dance";
    ck_assert_int_eq(ins_io_gltf_character_read(glb, &opt, &c), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "no animation named 'Dance'"));
    ck_assert_ptr_null(c.mesh.positions);
    opt.animation_name = NULL;
    opt.animation_index = 1;
    ck_assert_int_eq(ins_io_gltf_character_read(glb, &opt, &c), INS_IO_STATUS_BAD_INPUT);
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), "no animation 1 (the file has 1)"));
}
END_TEST

START_TEST(truncated_or_corrupt_cesium_man_gives_error)
{
    const char *glb = ins_test_data_path("CesiumMan.glb");
    if (!glb) {
        return;
    }
    ins_io_buffer b;
    ck_assert_int_eq(ins_io_file_read(&b, glb), INS_IO_STATUS_OK);
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "cut.glb");
    size_t cuts[] = {3, 11, 100, 3000, b.size / 2, b.size - 1};
    ins_io_gltf_options opt = {.skip_texture = 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        ins_test_write_file(path, b.data, cuts[i]);
        ins_io_gltf_character c;
        ins_io_status st = ins_io_gltf_character_read(path, &opt, &c);
        ck_assert_msg(st == INS_IO_STATUS_BAD_FILE, "cut at %zu bytes gave status %d", cuts[i],
                      (int)st);
        ck_assert_ptr_nonnull(strstr(ins_io_last_error(), path));
        ck_assert_ptr_null(c.mesh.positions);
    }
    /* Flip the JSON's first accessor's count to something its buffer view cannot hold. */
    char *json = (char *)b.data + 20;
    char *count = strstr(json, "\"count\":14016");
    ck_assert_ptr_nonnull(count);
    memcpy(count, "\"count\":94016", 13);
    ins_test_write_file(path, b.data, b.size);
    ins_io_gltf_character c;
    ck_assert_int_eq(ins_io_gltf_character_read(path, &opt, &c), INS_IO_STATUS_BAD_FILE);
    ck_assert_msg(strstr(ins_io_last_error(), "overruns") != NULL, "%s", ins_io_last_error());
    ins_io_buffer_free(&b);

    ck_assert_int_eq(ins_io_gltf_character_read("/nonexistent/x.glb", NULL, &c),
                     INS_IO_STATUS_IO_ERROR);
    ins_test_write_file(path, "", 0);
    ck_assert_int_eq(ins_io_gltf_character_read(path, NULL, &c), INS_IO_STATUS_BAD_FILE);
    ins_test_write_file(path, "not glTF", 8);
    ck_assert_int_eq(ins_io_gltf_character_read(path, NULL, &c), INS_IO_STATUS_BAD_FILE);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

/* ---------------------------------------------------- RiggedSimple.glb */

START_TEST(rigged_simple_has_two_joints_and_96_welded_vertices)
{
    const char *glb = ins_test_data_path("RiggedSimple.glb");
    if (!glb) {
        return;
    }
    ins_io_gltf_character c;
    ck_assert_msg(ins_io_gltf_character_read(glb, NULL, &c) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    ck_assert_int_eq(c.skeleton.num_joints, 2);
    ck_assert_uint_eq(c.welded.num_vertices, 96);
    ck_assert_int_eq(c.num_animations, 1);
    ck_assert_int_eq(c.motion.num_frames, 63); /* 2.083 s at 30 fps */
    ck_assert_ptr_null(c.texture.pixels);      /* a plain colour, no texture */
    ck_assert_ptr_null(c.mesh.uvs);
    ck_assert_int_eq(c.skeleton.parents[1], 0);
    ck_assert_int_eq(count_open_edges(c.welded.faces, c.welded.num_faces), 0);
    check_weld(&c);
    check_weights(c.joints, c.weights, c.mesh.num_vertices, 2);
    /* Its bind pose is the node pose turned a quarter about the cylinder's own axis
     * (as exported): skinned at the node pose, the vertices land on the mesh's own
     * vertex set, not each on itself. */
    float bones[24];
    ck_assert_int_eq(ins_io_motion_bones(&c.skeleton, &c.node_pose, 0, bones), INS_IO_STATUS_OK);
    size_t n = c.mesh.num_vertices;
    float *out = malloc(3 * n * sizeof(float));
    ck_assert_ptr_nonnull(out);
    ins_io_skin_positions(out, c.mesh.positions, c.joints, c.weights, n, bones, 2);
    for (size_t v = 0; v < n; v++) {
        double best = INFINITY;
        for (size_t u = 0; u < n; u++) {
            double d = 0.0;
            for (int i = 0; i < 3; i++) {
                double e = out[3 * v + (size_t)i] - c.mesh.positions[3 * u + (size_t)i];
                d += e * e;
            }
            best = fmin(best, d);
        }
        ck_assert_msg(sqrt(best) < 1e-4, "vertex %zu lands %g from any vertex", v, sqrt(best));
    }
    free(out);
    for (int f = 0; f < c.motion.num_frames; f++) {
        ck_assert_int_eq(ins_io_motion_bones(&c.skeleton, &c.motion, f, bones), INS_IO_STATUS_OK);
        ck_assert_double_lt(ins_test_rigidity_error(bones, 2), 1e-4);
    }
    ins_io_gltf_character_free(&c);
}
END_TEST

/* ------------------------------------------------------- a built .glb */

/* Nodes: 0 "root" (not a joint, animated by a CUBICSPLINE translation), children 1 and
 * 3; 1 "hip" (joint, STEP translation), child 2; 2 "mid" (not a joint), child 4;
 * 3 "body" (the skinned mesh, at z = 5); 4 "tip" (joint, LINEAR rotation). The skin
 * lists tip before hip. A tetrahedron whose vertex 4 duplicates vertex 0 (a seam). */
static const char *const skinned_json_fmt =
    "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
    "\"nodes\":[{\"name\":\"root\",\"translation\":[1,0,0],\"children\":[1,3]},"
    "{\"name\":\"hip\",\"translation\":[0,1,0],\"children\":[2]},"
    "{\"name\":\"mid\",\"translation\":[0,1,0],\"children\":[4]},"
    "{\"name\":\"body\",\"mesh\":0%s,\"translation\":[0,0,5]},"
    "{\"name\":\"tip\",\"translation\":[0,1,0]}],"
    "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1,"
    "\"JOINTS_0\":2,\"WEIGHTS_0\":3},\"indices\":4}]}],"
    "%s"
    "\"animations\":[{\"name\":\"wave\",\"samplers\":["
    "{\"input\":6,\"output\":7,\"interpolation\":\"CUBICSPLINE\"},"
    "{\"input\":6,\"output\":8,\"interpolation\":\"STEP\"},"
    "{\"input\":6,\"output\":9}],"
    "\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"translation\"}},"
    "{\"sampler\":1,\"target\":{\"node\":1,\"path\":\"translation\"}},"
    "{\"sampler\":2,\"target\":{\"node\":4,\"path\":\"rotation\"}}]}],"
    "\"buffers\":[{\"byteLength\":488}],"
    "\"bufferViews\":["
    "{\"buffer\":0,\"byteOffset\":0,\"byteLength\":60},"
    "{\"buffer\":0,\"byteOffset\":60,\"byteLength\":40},"
    "{\"buffer\":0,\"byteOffset\":100,\"byteLength\":20},"
    "{\"buffer\":0,\"byteOffset\":120,\"byteLength\":80},"
    "{\"buffer\":0,\"byteOffset\":200,\"byteLength\":24},"
    "{\"buffer\":0,\"byteOffset\":224,\"byteLength\":128},"
    "{\"buffer\":0,\"byteOffset\":352,\"byteLength\":8},"
    "{\"buffer\":0,\"byteOffset\":360,\"byteLength\":72},"
    "{\"buffer\":0,\"byteOffset\":432,\"byteLength\":24},"
    "{\"buffer\":0,\"byteOffset\":456,\"byteLength\":32}],"
    "\"accessors\":["
    "{\"bufferView\":0,\"componentType\":5126,\"count\":5,\"type\":\"VEC3\","
    "\"min\":[0,0,0],\"max\":[1,1,1]},"
    "{\"bufferView\":1,\"componentType\":5126,\"count\":5,\"type\":\"VEC2\"},"
    "{\"bufferView\":2,\"componentType\":5121,\"count\":5,\"type\":\"VEC4\"},"
    "{\"bufferView\":3,\"componentType\":5126,\"count\":5,\"type\":\"VEC4\"},"
    "{\"bufferView\":4,\"componentType\":5123,\"count\":12,\"type\":\"SCALAR\"},"
    "{\"bufferView\":5,\"componentType\":5126,\"count\":2,\"type\":\"MAT4\"},"
    "{\"bufferView\":6,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\","
    "\"min\":[0],\"max\":[1]},"
    "{\"bufferView\":7,\"componentType\":5126,\"count\":6,\"type\":\"VEC3\"},"
    "{\"bufferView\":8,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"},"
    "{\"bufferView\":9,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"}]}";

/* The binary chunk (488 bytes) of the built file. */
static void make_skinned_bin(uint8_t bin[488])
{
    memset(bin, 0, 488);
    const float positions[15] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    const float uvs[10] = {0, 0, 1, 0, 0, 1, 1, 1, 0.5f, 0.5f};
    /* Skin order: 0 = tip, 1 = hip. */
    const uint8_t joints[20] = {1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0};
    const float weights[20] = {1, 0, 0, 0, 0.75f, 0.25f, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0,
                               1, 0, 0, 0};
    const uint16_t indices[12] = {0, 2, 1, 0, 1, 3, 4, 3, 2, 1, 2, 3};
    /* Bind = the node pose, in the mesh node's space (the mesh node is root's child,
     * at z = 5): hip at (0, 1, -5), tip at (0, 3, -5); IBMs (column-major) translate
     * back. Skin order: tip, hip. */
    const float ibm[32] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -3, 5, 1,
                           1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 5, 1};
    const float times[2] = {0, 1};
    /* Cubic spline: (in-tangent, value, out-tangent) per key; key 0 leaves along +z. */
    const float root_t[18] = {0, 0, 0, 1, 0, 0, 0, 0, 4, 0, 0, 0, 1, 0, 2, 0, 0, 0};
    const float hip_t[6] = {0, 1, 0, 0, 3, 0};
    const float s = 0.70710678f;
    const float tip_r[8] = {0, 0, 0, 1, 0, 0, s, s}; /* identity, then 90 degrees about z */
    memcpy(bin + 0, positions, sizeof positions);
    memcpy(bin + 60, uvs, sizeof uvs);
    memcpy(bin + 100, joints, sizeof joints);
    memcpy(bin + 120, weights, sizeof weights);
    memcpy(bin + 200, indices, sizeof indices);
    memcpy(bin + 224, ibm, sizeof ibm);
    memcpy(bin + 352, times, sizeof times);
    memcpy(bin + 360, root_t, sizeof root_t);
    memcpy(bin + 432, hip_t, sizeof hip_t);
    memcpy(bin + 456, tip_r, sizeof tip_r);
}

/* Writes the built character (with_skin 0: the same file without its skin). */
static void write_built(const char *path, int with_skin)
{
    char json[8192];
    snprintf(json, sizeof json, skinned_json_fmt, with_skin ? ",\"skin\":0" : "",
             with_skin ? "\"skins\":[{\"joints\":[4,1],\"inverseBindMatrices\":5}]," : "");
    uint8_t bin[488];
    make_skinned_bin(bin);
    write_glb(path, json, bin, sizeof bin);
}

static void check_bone(const float *b, const float want[12])
{
    for (int i = 0; i < 12; i++) {
        ck_assert_msg(fabsf(b[i] - want[i]) < 1e-5f, "entry %d: %g, expected %g", i, b[i],
                      want[i]);
    }
}

START_TEST(built_character_has_the_worked_answers)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "built.glb");
    write_built(path, 1);
    ins_io_gltf_character c;
    ins_io_gltf_options opt = {.fps = 2};
    ck_assert_msg(ins_io_gltf_character_read(path, &opt, &c) == INS_IO_STATUS_OK, "%s",
                  ins_io_last_error());
    /* Skeleton: reordered parent first, the non-joint "mid" skipped. */
    ck_assert_int_eq(c.skeleton.num_joints, 2);
    ck_assert_str_eq(c.skeleton.names[0], "hip");
    ck_assert_str_eq(c.skeleton.names[1], "tip");
    ck_assert_int_eq(c.skeleton.parents[0], -1);
    ck_assert_int_eq(c.skeleton.parents[1], 0);
    ck_assert_int_eq(c.joint_nodes[0], 1);
    ck_assert_int_eq(c.joint_nodes[1], 4);
    /* Scene space: M = G_hip IBM_hip moves the file's vertices by (1, 0, 5), where the
     * mesh node is; the joints stand where the node pose puts them. */
    float rest[6] = {1, 1, 0, 1, 3, 0};
    for (int i = 0; i < 6; i++) {
        ck_assert_float_eq_tol(c.skeleton.rest_joints[i], rest[i], 1e-6f);
    }
    ck_assert_float_eq(c.bind_to_scene[11], 5.0f);
    ck_assert_float_eq(c.bind_to_scene[3], 1.0f);
    ck_assert_float_eq(c.mesh.positions[3 * 1 + 0], 2.0f); /* file vertex (1, 0, 0) */
    ck_assert_float_eq(c.mesh.positions[3 * 1 + 2], 5.0f);
    /* Joints remapped to skeleton order: vertex 0 is the hip's (file index 1). */
    ck_assert_uint_eq(c.joints[0], 0);
    ck_assert_uint_eq(c.joints[4 * 1], 0);
    ck_assert_float_eq(c.weights[4 * 1], 0.75f);
    ck_assert_uint_eq(c.joints[4 * 1 + 1], 1);
    ck_assert_uint_eq(c.joints[4 * 2], 1);
    /* Weld: vertex 4 joins vertex 0; their weights (hip 1, tip 1) average. */
    ck_assert_uint_eq(c.welded.num_vertices, 4);
    ck_assert_uint_eq(c.weld_map[4], 0);
    ck_assert_int_eq(count_open_edges(c.welded.faces, c.welded.num_faces), 0);
    ck_assert_int_gt(count_open_edges(c.mesh.faces, c.mesh.num_faces), 0);
    ck_assert_uint_eq(c.welded_joints[0], 0);
    ck_assert_uint_eq(c.welded_joints[1], 1);
    ck_assert_float_eq(c.welded_weights[0], 0.5f);
    ck_assert_float_eq(c.welded_weights[1], 0.5f);
    ck_assert_float_eq(c.mesh.uvs[2 * 4], 0.5f); /* UVs stay per original vertex */
    ck_assert_ptr_null(c.texture.pixels);

    /* The node pose is the bind pose. */
    float bones[24];
    const float id[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    ck_assert_int_eq(ins_io_motion_bones(&c.skeleton, &c.node_pose, 0, bones), INS_IO_STATUS_OK);
    check_bone(bones, id);
    check_bone(bones + 12, id);

    /* 1 s at 2 fps: frames at t = 0, 0.5, 1. */
    ck_assert_str_eq(c.animation_names[0], "wave");
    ck_assert_int_eq(c.motion.num_frames, 3);
    /* t = 0.5: root at (1, 0, 1.5) (Hermite: the midpoint plus (u^3 - 2u^2 + u) = 1/8
     * of the out-tangent (0, 0, 4)), hip still (0, 1, 0) (STEP), tip turned 45
     * degrees (slerp). In scene space G_hip = T(1, 0, 1.5) T(0, 1, 0) = T(1, 1, 1.5),
     * so B_hip = G_hip T(1, 1, 0)^-1 = T(0, 0, 1.5); G_tip = [Rz45 | (1, 3, 1.5)], B_tip =
     * [Rz45 | Rz45 (-1, -3, 0) + (1, 3, 1.5)]. */
    const float c45 = 0.70710678f;
    const float hip_half[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1.5f};
    const float tip_half[12] = {c45, -c45, 0, 1 + 2 * c45, c45, c45, 0, 3 - 4 * c45, 0, 0, 1, 1.5f};
    ck_assert_int_eq(ins_io_motion_bones(&c.skeleton, &c.motion, 1, bones), INS_IO_STATUS_OK);
    check_bone(bones, hip_half);
    check_bone(bones + 12, tip_half);
    /* t = 1: root (1, 0, 2), hip (0, 3, 0), tip 90 degrees: B_hip = T(0, 2, 2),
     * G_tip = [Rz90 | (1, 5, 2)], B_tip = [Rz90 | Rz90 (-1, -3, 0) + (1, 5, 2)]. */
    const float hip_end[12] = {1, 0, 0, 0, 0, 1, 0, 2, 0, 0, 1, 2};
    const float tip_end[12] = {0, -1, 0, 4, 1, 0, 0, 4, 0, 0, 1, 2};
    ck_assert_int_eq(ins_io_motion_bones(&c.skeleton, &c.motion, 2, bones), INS_IO_STATUS_OK);
    check_bone(bones, hip_end);
    check_bone(bones + 12, tip_end);
    ins_io_gltf_character_free(&c);

    /* At 4 fps, frame 1 (t = 0.25) is a quarter of the way: slerp turns the tip by
     * 22.5 degrees (a normalised lerp would give 21.6). Its local transform is
     * mid's translation then its own: [Rz22.5 | (0, 2, 0)]. */
    opt.fps = 4;
    ck_assert_int_eq(ins_io_gltf_character_read(path, &opt, &c), INS_IO_STATUS_OK);
    ck_assert_int_eq(c.motion.num_frames, 5);
    const float *tip = c.motion.local + 12 * (2 * 1 + 1);
    ck_assert_float_eq_tol(tip[0], (float)cos(M_PI / 8), 1e-6f);
    ck_assert_float_eq_tol(tip[4], (float)sin(M_PI / 8), 1e-6f);
    ck_assert_float_eq_tol(tip[7], 2.0f, 1e-6f);
    ins_io_gltf_character_free(&c);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(weld_tolerance_is_relative_to_the_bounding_box)
{
    /* The tetrahedron's bounding box has diagonal sqrt(3), so vertex 4 (vertex 0's
     * seam copy) still welds 1e-6 away (< 1.7e-6) but not 3e-6 away. */
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "seam.glb");
    char json[8192];
    snprintf(json, sizeof json, skinned_json_fmt, ",\"skin\":0",
             "\"skins\":[{\"joints\":[4,1],\"inverseBindMatrices\":5}],");
    uint8_t bin[488];
    ins_io_gltf_character c;
    const float offsets[2] = {1e-6f, 3e-6f};
    const size_t welded[2] = {4, 5};
    for (int i = 0; i < 2; i++) {
        make_skinned_bin(bin);
        memcpy(bin + 12 * 4, &offsets[i], 4); /* vertex 4's x */
        write_glb(path, json, bin, sizeof bin);
        ck_assert_msg(ins_io_gltf_character_read(path, NULL, &c) == INS_IO_STATUS_OK, "%s",
                      ins_io_last_error());
        ck_assert_uint_eq(c.welded.num_vertices, welded[i]);
        ins_io_gltf_character_free(&c);
    }
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(glb_without_skin_gives_error)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "unskinned.glb");
    write_built(path, 0);
    ins_io_gltf_character c;
    ck_assert_int_eq(ins_io_gltf_character_read(path, NULL, &c), INS_IO_STATUS_BAD_FILE);
    ck_assert_msg(strstr(ins_io_last_error(), "no skinned mesh") != NULL, "%s",
                  ins_io_last_error());
    ck_assert_ptr_nonnull(strstr(ins_io_last_error(), path));
    ck_assert_ptr_null(c.mesh.positions);
    /* The probe still reads it: it is valid glTF, just not a character. */
    ins_io_gltf_counts counts;
    ck_assert_int_eq(ins_io_gltf_probe(path, &counts), INS_IO_STATUS_OK);
    ck_assert_uint_eq(counts.skins, 0);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(built_character_with_bad_data_gives_errors)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "bad.glb");
    char json[8192];
    snprintf(json, sizeof json, skinned_json_fmt, ",\"skin\":0",
             "\"skins\":[{\"joints\":[4,1],\"inverseBindMatrices\":5}],");
    uint8_t bin[488];
    ins_io_gltf_character c;

    /* A joint index beyond the skin's two joints. */
    make_skinned_bin(bin);
    bin[100 + 4] = 7;
    write_glb(path, json, bin, sizeof bin);
    ck_assert_int_eq(ins_io_gltf_character_read(path, NULL, &c), INS_IO_STATUS_BAD_FILE);
    ck_assert_msg(strstr(ins_io_last_error(), "uses joint 7") != NULL, "%s", ins_io_last_error());

    /* A vertex whose weights are all zero. */
    make_skinned_bin(bin);
    memset(bin + 120 + 16 * 2, 0, 16);
    write_glb(path, json, bin, sizeof bin);
    ck_assert_int_eq(ins_io_gltf_character_read(path, NULL, &c), INS_IO_STATUS_BAD_FILE);
    ck_assert_msg(strstr(ins_io_last_error(), "vertex 2 has no skin weight") != NULL, "%s",
                  ins_io_last_error());

    /* A NaN position. */
    make_skinned_bin(bin);
    const float nan = NAN;
    memcpy(bin + 4, &nan, 4);
    write_glb(path, json, bin, sizeof bin);
    ck_assert_int_eq(ins_io_gltf_character_read(path, NULL, &c), INS_IO_STATUS_BAD_FILE);
    ck_assert_msg(strstr(ins_io_last_error(), "non-finite") != NULL, "%s", ins_io_last_error());

    /* An index beyond the vertices. */
    make_skinned_bin(bin);
    bin[200] = 9;
    write_glb(path, json, bin, sizeof bin);
    ck_assert_int_eq(ins_io_gltf_character_read(path, NULL, &c), INS_IO_STATUS_BAD_FILE);
    ck_assert_msg(strstr(ins_io_last_error(), "index 9") != NULL, "%s", ins_io_last_error());

    /* A binary chunk shorter than the buffer views need. */
    make_skinned_bin(bin);
    write_glb(path, json, bin, 200);
    ck_assert_int_eq(ins_io_gltf_character_read(path, NULL, &c), INS_IO_STATUS_BAD_FILE);
    ck_assert_ptr_null(c.skeleton.names);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

static Suite *gltf_skin_suite(void)
{
    Suite *s = suite_create("io_gltf_skin");
    TCase *real = tcase_create("samples");
    tcase_add_test(real, cesium_man_loads_and_welds_watertight);
    tcase_add_test(real, cesium_man_bind_pose_reproduces_the_mesh);
    tcase_add_test(real, animation_is_selected_by_name_or_index);
    tcase_add_test(real, truncated_or_corrupt_cesium_man_gives_error);
    tcase_add_test(real, rigged_simple_has_two_joints_and_96_welded_vertices);
    suite_add_tcase(s, real);
    TCase *built = tcase_create("built");
    tcase_add_test(built, built_character_has_the_worked_answers);
    tcase_add_test(built, weld_tolerance_is_relative_to_the_bounding_box);
    tcase_add_test(built, glb_without_skin_gives_error);
    tcase_add_test(built, built_character_with_bad_data_gives_errors);
    suite_add_tcase(s, built);
    return s;
}

int main(void)
{
    return ins_test_run_suite(gltf_skin_suite());
}
