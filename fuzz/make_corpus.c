/* Seed corpora for the fuzzers, made by the project's own writers (so the seeds are the
 * files ins really reads): make_corpus OUT_DIR writes OUT_DIR/<fuzzer>/<seed> for bvh,
 * safetensors, dataset, gltf, mesh, png, jpeg and exr. Nothing here is committed; bench/fuzz.sh
 * runs it into build-fuzz/corpus. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fuzz_common.h"
#include "ins.h"
#include "ins_io.h"

static const char *out_dir;

static void die(const char *what, const char *why)
{
    fprintf(stderr, "make_corpus: %s: %s\n", what, why);
    exit(1);
}

static const char *seed_path(const char *fuzzer, const char *name)
{
    static char path[1024];
    snprintf(path, sizeof path, "%s/%s", out_dir, fuzzer);
    mkdir(path, 0777);
    snprintf(path, sizeof path, "%s/%s/%s", out_dir, fuzzer, name);
    return path;
}

static void write_bytes(const char *fuzzer, const char *name, const void *a, size_t na,
                        const void *b, size_t nb)
{
    FILE *f = fopen(seed_path(fuzzer, name), "wb");
    if (!f || fwrite(a, 1, na, f) != na || (nb && fwrite(b, 1, nb, f) != nb) || fclose(f))
        die(name, "cannot write");
}

/* Reads a file the project wrote, prefixed by `prefix` (the mesh fuzzer's format byte). */
static void copy_seed(const char *fuzzer, const char *name, const char *from, const char *prefix)
{
    ins_io_buffer b;
    if (ins_io_file_read(&b, from) != INS_IO_STATUS_OK) die(from, ins_io_last_error());
    write_bytes(fuzzer, name, prefix, strlen(prefix), b.data, b.size);
    ins_io_buffer_free(&b);
}

/* A closed octahedron-subdivided sphere with UVs: V vertices, F faces. */
static void sphere(ins_io_mesh *m, float *uv_store, float *pos_store, uint32_t *face_store)
{
    static const float v[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    static const uint32_t f[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                     {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    memcpy(pos_store, v, sizeof v);
    memcpy(face_store, f, sizeof f);
    for (int i = 0; i < 6; i++) {
        uv_store[2 * i] = 0.5f + 0.5f * v[i][0];
        uv_store[2 * i + 1] = 0.5f - 0.5f * v[i][1];
    }
    *m = (ins_io_mesh){pos_store, uv_store, face_store, 6, 8};
}

static void bvh_seeds(void)
{
    const char *text =
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 1 0\n  CHANNELS 6 Xposition Yposition Zposition "
        "Zrotation Xrotation Yrotation\n  JOINT Spine\n  {\n    OFFSET 0 0.5 0\n    CHANNELS 3 "
        "Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 0.3 0\n    }\n  }\n"
        "  JOINT Leg\n  {\n    OFFSET 0.2 -0.5 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
        "    End Site\n    {\n      OFFSET 0 -0.5 0\n    }\n  }\n}\nMOTION\nFrames: 3\n"
        "Frame Time: 0.033333\n0 1 0 0 0 0 10 0 0 -5 0 0\n0.1 1 0 5 0 0 20 0 0 -10 0 0\n"
        "0.2 1 0 10 0 0 30 5 0 -15 0 2\n";
    write_bytes("bvh", "three_joints.bvh", text, strlen(text), NULL, 0);
    const char *zero = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n"
                       "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n";
    write_bytes("bvh", "no_frames.bvh", zero, strlen(zero), NULL, 0);
}

static void safetensors_seeds(void)
{
    ins_config cfg;
    int parents[3] = {-1, 0, 0};
    float joints[9] = {0, 0, 0, 0, 0.5f, 0, 0.2f, -0.5f, 0};
    if (ins_config_preset(&cfg, INS_PRESET_TINY, INS_VARIANT_INS, 3)) die("config", ins_last_error());
    ins_model *m;
    if (ins_model_create(&m, &cfg, 1, joints, parents)) die("model", ins_last_error());
    if (ins_checkpoint_save(m, seed_path("safetensors", "tiny_ins.safetensors"))) die("checkpoint", ins_last_error());
    ins_model_free(m);
    float bones[2 * 12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0.1f, 0, 1, 0, 0, 0, 0, 1, 0};
    int32_t idx[3] = {-1, 0, 1};
    ins_st_entry e[2] = {{"bones", "F32", 4, {1, 2, 3, 4}, bones, sizeof bones},
                         {"skeleton.parents", "I32", 1, {3}, idx, sizeof idx}};
    const char *meta[] = {"format", "ins-dataset-1"};
    if (ins_st_write(seed_path("safetensors", "poses.safetensors"), e, 2, meta, 1)) die("poses", ins_last_error());
}

static void dataset_seeds(void)
{
    const char *json =
        "{\"format\": \"ins-dataset-1\", \"units\": \"m\", \"frames\": 2, \"fps\": 30,\n"
        " \"skeleton\": {\"joints\": [\"root\", \"top\"], \"parents\": [-1, 0],\n"
        "              \"rest\": [[0, -0.2, 0], [0, 0.2, 0]]},\n"
        " \"correspondence\": true, \"source\": {\"character\": \"fuzz\"}}";
    float bones[2 * 2 * 12];
    for (int i = 0; i < 4; i++) {
        float b[12] = {1, 0, 0, 0.01f * i, 0, 1, 0, 0, 0, 0, 1, 0};
        memcpy(bones + 12 * i, b, sizeof b);
    }
    ins_st_entry e = {"bones", "F32", 4, {2, 2, 3, 4}, bones, sizeof bones};
    char tmp[1024];
    snprintf(tmp, sizeof tmp, "%s/dataset-poses.safetensors.tmp", out_dir);
    if (ins_st_write(tmp, &e, 1, NULL, 0)) die("poses", ins_last_error());
    ins_io_buffer b;
    if (ins_io_file_read(&b, tmp) != INS_IO_STATUS_OK) die(tmp, ins_io_last_error());
    remove(tmp);
    size_t n = strlen(json) + strlen(FUZZ_SEPARATOR);
    char *head = malloc(n + 1);
    snprintf(head, n + 1, "%s%s", json, FUZZ_SEPARATOR);
    write_bytes("dataset", "two_frames", head, n, b.data, b.size);
    free(head);
    ins_io_buffer_free(&b);
}

static void image_seeds(const char *tmpdir)
{
    uint8_t px[4 * 4 * 4];
    for (int i = 0; i < 64; i++) px[i] = (uint8_t)(i * 37);
    for (int c = 1; c <= 4; c++) {
        if (c == 2) continue;
        ins_io_image8 im = {px, 4, 4, c};
        ins_io_buffer b;
        if (ins_io_png_encode(&b, &im)) die("png", ins_io_last_error());
        char name[32];
        snprintf(name, sizeof name, "rgb%d.png", c);
        write_bytes("png", name, b.data, b.size, NULL, 0);
        ins_io_buffer_free(&b);
    }
    /* JPEG: grey and RGB, 12 x 10 (partial 8 x 8 blocks), two qualities */
    uint8_t jpx[12 * 10 * 3];
    for (int i = 0; i < 360; i++) jpx[i] = (uint8_t)(i * 7 + (i / 36) * 20);
    for (int c = 1; c <= 3; c += 2)
        for (int q = 50; q <= 95; q += 45) {
            ins_io_image8 im = {jpx, 12, 10, c};
            ins_io_buffer b;
            if (ins_io_jpeg_encode(&b, &im, q)) die("jpeg", ins_io_last_error());
            char name[32];
            snprintf(name, sizeof name, "c%d_q%d.jpg", c, q);
            write_bytes("jpeg", name, b.data, b.size, NULL, 0);
            ins_io_buffer_free(&b);
        }
    float fpx[3 * 4 * 5];
    for (int i = 0; i < 60; i++) fpx[i] = sinf((float)i);
    ins_io_image im = {fpx, 5, 4, 3};
    const char *const xyz[] = {"X", "Y", "Z"};
    char path[1024];
    snprintf(path, sizeof path, "%s/positions.exr", tmpdir);
    if (ins_io_exr_write(path, &im, xyz)) die("exr", ins_io_last_error());
    copy_seed("exr", "xyz.exr", path, "\001");
    float rgba[4 * 3 * 2];
    for (int i = 0; i < 24; i++) rgba[i] = 0.1f * i;
    ins_io_image im4 = {rgba, 3, 2, 4};
    const char *const names[] = {"R", "G", "B", "A"};
    if (ins_io_exr_write(path, &im4, names)) die("exr", ins_io_last_error());
    copy_seed("exr", "rgba.exr", path, "\000");
    remove(path);
}

static void mesh_seeds(const char *tmpdir, ins_io_mesh *m)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/sphere.ply", tmpdir);
    if (ins_io_mesh_write(path, m)) die("ply", ins_io_last_error());
    copy_seed("mesh", "sphere_binary.ply", path, "\000");
    remove(path);
    snprintf(path, sizeof path, "%s/sphere.obj", tmpdir);
    if (ins_io_mesh_write(path, m)) die("obj", ins_io_last_error());
    copy_seed("mesh", "sphere.obj", path, "\001");
    remove(path);
    const char *ascii = "\000ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
                        "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    write_bytes("mesh", "tetra_ascii.ply", ascii, 1 + strlen(ascii + 1), NULL, 0);
}

/* A minimal skinned glTF: the sphere bound to two joints, with a rotation animation. */
static void skinned_glb(const char *name, const ins_io_mesh *m)
{
    enum { V = 6 };
    uint8_t bin[1024];
    size_t o = 0;
#define PUT(p, n) (memcpy(bin + o, (p), (n)), o += (n))
    size_t pos_off = o;
    PUT(m->positions, sizeof(float) * 3 * V);
    size_t idx_off = o;
    uint16_t idx[24];
    for (int i = 0; i < 24; i++) idx[i] = (uint16_t)m->faces[i];
    PUT(idx, sizeof idx);
    size_t j_off = o;
    uint8_t jo[4 * V] = {0};
    for (int v = 0; v < V; v++) jo[4 * v] = m->positions[3 * v + 1] > 0 ? 1 : 0;
    PUT(jo, sizeof jo);
    size_t w_off = o;
    float w[4 * V] = {0};
    for (int v = 0; v < V; v++) w[4 * v] = 1;
    PUT(w, sizeof w);
    size_t ibm_off = o;
    float ibm[32] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.5f, 0, 1};
    PUT(ibm, sizeof ibm);
    size_t t_off = o;
    float times[2] = {0, 1};
    PUT(times, sizeof times);
    size_t r_off = o;
    float rot[8] = {0, 0, 0, 1, 0, 0, 0.3826834f, 0.9238795f};
    PUT(rot, sizeof rot);
    size_t len = o;
#undef PUT
    char json[4096];
    int n = snprintf(json, sizeof json,
        "{\"asset\":{\"version\":\"2.0\",\"generator\":\"ins make_corpus\"},\"scene\":0,"
        "\"scenes\":[{\"nodes\":[0,1]}],"
        "\"nodes\":[{\"name\":\"body\",\"mesh\":0,\"skin\":0},{\"name\":\"root\",\"children\":[2]},"
        "{\"name\":\"top\",\"translation\":[0,0.5,0]}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"JOINTS_0\":2,\"WEIGHTS_0\":3},\"indices\":1}]}],"
        "\"skins\":[{\"joints\":[1,2],\"inverseBindMatrices\":4}],"
        "\"animations\":[{\"name\":\"bend\",\"channels\":[{\"sampler\":0,\"target\":{\"node\":2,\"path\":\"rotation\"}}],"
        "\"samplers\":[{\"input\":5,\"output\":6,\"interpolation\":\"LINEAR\"}]}],"
        "\"buffers\":[{\"byteLength\":%zu}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},"
        "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},"
        "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},"
        "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":6,\"type\":\"VEC3\",\"min\":[-1,-1,-1],\"max\":[1,1,1]},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":24,\"type\":\"SCALAR\"},"
        "{\"bufferView\":2,\"componentType\":5121,\"count\":6,\"type\":\"VEC4\"},"
        "{\"bufferView\":3,\"componentType\":5126,\"count\":6,\"type\":\"VEC4\"},"
        "{\"bufferView\":4,\"componentType\":5126,\"count\":2,\"type\":\"MAT4\"},"
        "{\"bufferView\":5,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"min\":[0],\"max\":[1]},"
        "{\"bufferView\":6,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"}]}",
        len, pos_off, idx_off - pos_off, idx_off, j_off - idx_off, j_off, w_off - j_off, w_off,
        ibm_off - w_off, ibm_off, t_off - ibm_off, t_off, r_off - t_off, r_off, len - r_off);
    while (n % 4) json[n++] = ' ';
    size_t blen = (len + 3) & ~(size_t)3;
    uint32_t total = (uint32_t)(12 + 8 + n + 8 + blen);
    uint8_t *glb = calloc(1, total);
    uint32_t hdr[5] = {0x46546C67, 2, total, (uint32_t)n, 0x4E4F534A};
    memcpy(glb, hdr, 20);
    memcpy(glb + 20, json, (size_t)n);
    uint32_t bhdr[2] = {(uint32_t)blen, 0x004E4942};
    memcpy(glb + 20 + n, bhdr, 8);
    memcpy(glb + 28 + n, bin, len);
    write_bytes("gltf", name, glb, total, NULL, 0);
    free(glb);
}

static void gltf_seeds(const char *tmpdir, const ins_io_mesh *m)
{
    skinned_glb("skinned_two_joints.glb", m);
    uint8_t px[2 * 2 * 3] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
    ins_io_image8 im = {px, 2, 2, 3};
    ins_io_buffer png;
    if (ins_io_png_encode(&png, &im)) die("png", ins_io_last_error());
    ins_io_glb_mesh g = {.positions = m->positions, .uvs = m->uvs, .faces = m->faces,
                         .num_vertices = m->num_vertices, .num_faces = m->num_faces,
                         .texture_png = png.data, .texture_png_size = png.size};
    char path[1024];
    snprintf(path, sizeof path, "%s/static.glb", tmpdir);
    if (ins_io_glb_write(path, &g)) die("glb", ins_io_last_error());
    copy_seed("gltf", "static_textured.glb", path, "");
    if (ins_io_glb_draco_write(path, &g, NULL)) die("draco glb", ins_io_last_error());
    copy_seed("gltf", "static_draco.glb", path, "");
    remove(path);
    ins_io_buffer_free(&png);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: make_corpus OUT_DIR\n");
        return 2;
    }
    out_dir = argv[1];
    mkdir(out_dir, 0777);
    char tmpdir[1024];
    snprintf(tmpdir, sizeof tmpdir, "%s/.work", out_dir);
    mkdir(tmpdir, 0777);
    float pos[18], uv[12];
    uint32_t faces[24];
    ins_io_mesh m;
    sphere(&m, uv, pos, faces);
    bvh_seeds();
    safetensors_seeds();
    dataset_seeds();
    image_seeds(tmpdir);
    mesh_seeds(tmpdir, &m);
    gltf_seeds(tmpdir, &m);
    remove(tmpdir);
    printf("make_corpus: seeds in %s\n", out_dir);
    return 0;
}
