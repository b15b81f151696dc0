/* The per-frame sample cache (sample/cache.c). */
#include "ins_sample.h"
#include "ins_test.h"
#include "sample_meshes.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const ins_sample_options small = {.num_points = 6000, .seed = 5};

/* A "mesh file": any bytes will do for the hash; the mesh itself is passed in memory. */
static void write_mesh_file(const char *path, const test_mesh *m)
{
    ins_test_write_file(path, m->vertices, 3 * m->num_vertices * sizeof(float));
}

static void assert_same_set(const ins_sample_set *a, const ins_sample_set *b)
{
    ck_assert_uint_eq(a->num_points, b->num_points);
    ck_assert_uint_eq(a->num_surface, b->num_surface);
    ck_assert_mem_eq(a->points, b->points, 3 * a->num_points * sizeof(float));
    ck_assert_mem_eq(a->labels, b->labels, a->num_points);
    ck_assert_mem_eq(a->kinds, b->kinds, a->num_points);
    ck_assert_float_eq(a->sigma, b->sigma);
    ck_assert_mem_eq(a->box_min, b->box_min, sizeof a->box_min);
    ck_assert_mem_eq(a->box_max, b->box_max, sizeof a->box_max);
}

static long file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

START_TEST(write_then_read_gives_the_same_bits)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "f.samples");
    test_mesh m = test_mesh_icosphere(2, 1.0f);
    ins_sample_set a, b;
    ck_assert_int_eq(ins_sample_frame(&a, m.vertices, m.num_vertices, m.faces, m.num_faces, &small),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(ins_sample_cache_write(path, &a, 123, 456, &small), INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(file_size(path), 128 + 14 * 6000);
    ck_assert_int_eq(ins_test_count_entries(dir), 1); /* no temporary file left */
    ck_assert_int_eq(ins_sample_cache_read(&b, path, 123, 456, &small), INS_SAMPLE_STATUS_OK);
    assert_same_set(&a, &b);
    ins_sample_set_free(&b);
    /* Thread count is not part of the key; defaults spelled out match zeros. */
    ins_sample_options same = small;
    same.num_threads = 1;
    same.box_scale = 1.1;
    same.candidate_ratio = INS_SAMPLE_DEFAULT_CANDIDATE_RATIO;
    ck_assert_int_eq(ins_sample_cache_read(&b, path, 123, 456, &same), INS_SAMPLE_STATUS_OK);
    ins_sample_set_free(&b);
    ins_sample_set_free(&a);
    test_mesh_free(&m);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(read_reports_stale_and_corrupt_files)
{
    char *dir = ins_test_temp_dir_make();
    char *path = ins_test_path_join(dir, "f.samples");
    test_mesh m = test_mesh_icosphere(2, 1.0f);
    ins_sample_set a, b;
    ck_assert_int_eq(ins_sample_cache_read(&b, path, 1, 2, &small), INS_SAMPLE_STATUS_STALE);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "no cache file"));
    ck_assert_int_eq(ins_sample_frame(&a, m.vertices, m.num_vertices, m.faces, m.num_faces, &small),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(ins_sample_cache_write(path, &a, 1, 2, &small), INS_SAMPLE_STATUS_OK);

    ck_assert_int_eq(ins_sample_cache_read(&b, path, 9, 2, &small), INS_SAMPLE_STATUS_STALE);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "another mesh file"));
    ck_assert_int_eq(ins_sample_cache_read(&b, path, 1, 3, &small), INS_SAMPLE_STATUS_STALE);
    ins_sample_options other = small;
    other.seed = 6;
    ck_assert_int_eq(ins_sample_cache_read(&b, path, 1, 2, &other), INS_SAMPLE_STATUS_STALE);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "seed"));
    other = small;
    other.sigma = 0.02;
    ck_assert_int_eq(ins_sample_cache_read(&b, path, 1, 2, &other), INS_SAMPLE_STATUS_STALE);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "sigma"));
    ck_assert_ptr_null(b.points);

    /* One flipped data byte, then a truncation, then another format. */
    FILE *f = fopen(path, "r+b");
    ck_assert_ptr_nonnull(f);
    fseek(f, 128 + 1000, SEEK_SET);
    int c = fgetc(f);
    fseek(f, 128 + 1000, SEEK_SET);
    fputc(c ^ 0x10, f);
    fclose(f);
    ck_assert_int_eq(ins_sample_cache_read(&b, path, 1, 2, &small), INS_SAMPLE_STATUS_BAD_FILE);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "corrupt"));
    ck_assert_int_eq(truncate(path, 128 + 14 * 6000 - 7), 0);
    ck_assert_int_eq(ins_sample_cache_read(&b, path, 1, 2, &small), INS_SAMPLE_STATUS_BAD_FILE);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "truncated"));
    ins_test_write_file(path, "ply\nformat binary_little_endian 1.0\n", 36);
    ck_assert_int_eq(ins_sample_cache_read(&b, path, 1, 2, &small), INS_SAMPLE_STATUS_BAD_FILE);
    ins_sample_set_free(&a);
    test_mesh_free(&m);
    free(path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(cache_frame_makes_reuses_and_remakes)
{
    char *dir = ins_test_temp_dir_make();
    char *mesh_path = ins_test_path_join(dir, "000003.ply");
    char cache_path[4096];
    ck_assert_int_eq(ins_sample_cache_path(cache_path, sizeof cache_path, dir, 1, 3),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_ptr_nonnull(strstr(cache_path, "/cache/000003-s1.samples"));

    test_mesh m = test_mesh_icosphere(2, 1.0f);
    write_mesh_file(mesh_path, &m);
    ins_sample_set a, b;
    int made = -1;
    ck_assert_int_eq(ins_sample_cache_frame(&a, cache_path, mesh_path, m.vertices, m.num_vertices,
                                            m.faces, m.num_faces, &small, &made, NULL),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(made, 1);
    char *cache_dir = ins_test_path_join(dir, "cache");
    ck_assert_int_eq(ins_test_count_entries(cache_dir), 1);

    /* Unchanged mesh file and options: read back, the same bits. */
    ck_assert_int_eq(ins_sample_cache_frame(&b, cache_path, mesh_path, m.vertices, m.num_vertices,
                                            m.faces, m.num_faces, &small, &made, NULL),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(made, 0);
    assert_same_set(&a, &b);
    ins_sample_set_free(&b);

    /* The mesh changes (its file with it): remade, and the points follow the new mesh. */
    test_mesh bigger = test_mesh_icosphere(2, 2.0f);
    write_mesh_file(mesh_path, &bigger);
    ck_assert_int_eq(ins_sample_cache_frame(&b, cache_path, mesh_path, bigger.vertices,
                                            bigger.num_vertices, bigger.faces, bigger.num_faces,
                                            &small, &made, NULL),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(made, 1);
    ck_assert_float_gt(b.box_max[0], 2.1f);
    ins_sample_set_free(&b);
    ck_assert_int_eq(ins_sample_cache_frame(&b, cache_path, mesh_path, bigger.vertices,
                                            bigger.num_vertices, bigger.faces, bigger.num_faces,
                                            &small, &made, NULL),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(made, 0);
    ins_sample_set_free(&b);

    /* Other options: remade. */
    ins_sample_options other = small;
    other.seed = 99;
    ck_assert_int_eq(ins_sample_cache_frame(&b, cache_path, mesh_path, bigger.vertices,
                                            bigger.num_vertices, bigger.faces, bigger.num_faces,
                                            &other, &made, NULL),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(made, 1);
    ins_sample_set_free(&b);

    /* A corrupt cache file is remade, not reported. */
    ins_test_write_file(cache_path, "garbage", 7);
    ck_assert_int_eq(ins_sample_cache_frame(&b, cache_path, mesh_path, bigger.vertices,
                                            bigger.num_vertices, bigger.faces, bigger.num_faces,
                                            &other, &made, NULL),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(made, 1);
    ck_assert_int_eq(ins_test_count_entries(cache_dir), 1);
    ins_sample_set_free(&b);

    /* A small hole is accepted, and the report counts its edges. */
    test_mesh_remove_face(&bigger, 0);
    ins_test_write_file(mesh_path, "changed", 7);
    ins_sample_mesh_report rep;
    ck_assert_int_eq(ins_sample_cache_frame(&b, cache_path, mesh_path, bigger.vertices,
                                            bigger.num_vertices, bigger.faces, bigger.num_faces,
                                            &other, &made, &rep),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(made, 1);
    ck_assert_uint_eq(rep.boundary_edges, 3);
    ck_assert_int_eq(rep.watertight, 0);
    ins_sample_set_free(&b);
    /* The cache of it is read back, and the mesh is still checked: the report again. */
    memset(&rep, 0, sizeof rep);
    ck_assert_int_eq(ins_sample_cache_frame(&b, cache_path, mesh_path, bigger.vertices,
                                            bigger.num_vertices, bigger.faces, bigger.num_faces,
                                            &other, &made, &rep),
                     INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(made, 0);
    ck_assert_uint_eq(rep.boundary_edges, 3);
    ins_sample_set_free(&b);

    /* Holes too large are refused, and no cache is written for them. */
    const float up[3] = {0, 0, 1};
    ck_assert_uint_gt(test_mesh_cut(&bigger, up, 1.0f), 0); /* the cap z > r / 2: 1/4 of it */
    ins_test_write_file(mesh_path, "changed again", 13);
    ck_assert_int_eq(ins_sample_cache_frame(&b, cache_path, mesh_path, bigger.vertices,
                                            bigger.num_vertices, bigger.faces, bigger.num_faces,
                                            &other, &made, NULL),
                     INS_SAMPLE_STATUS_TOO_OPEN);
    ck_assert_int_eq(made, 0);
    ck_assert_ptr_null(b.points);

    ins_sample_set_free(&a);
    test_mesh_free(&m);
    test_mesh_free(&bigger);
    free(cache_dir);
    free(mesh_path);
    ins_test_temp_dir_remove(dir);
}
END_TEST

START_TEST(file_hash_and_paths)
{
    char *dir = ins_test_temp_dir_make();
    char *a = ins_test_path_join(dir, "a"), *b = ins_test_path_join(dir, "b");
    ins_test_write_file(a, "0123456789abcdefXYZ", 19);
    ins_test_write_file(b, "0123456789abcdefXYz", 19);
    uint64_t ha, hb, ha2, size;
    ck_assert_int_eq(ins_sample_file_hash(a, &ha, &size), INS_SAMPLE_STATUS_OK);
    ck_assert_uint_eq(size, 19);
    ck_assert_int_eq(ins_sample_file_hash(b, &hb, NULL), INS_SAMPLE_STATUS_OK);
    ck_assert_int_eq(ins_sample_file_hash(a, &ha2, NULL), INS_SAMPLE_STATUS_OK);
    ck_assert_uint_ne(ha, hb);
    ck_assert_uint_eq(ha, ha2);
    /* A trailing zero byte changes the hash too. */
    ins_test_write_file(b, "0123456789abcdefXYZ\0", 20);
    ck_assert_int_eq(ins_sample_file_hash(b, &hb, NULL), INS_SAMPLE_STATUS_OK);
    ck_assert_uint_ne(ha, hb);
    char *missing = ins_test_path_join(dir, "missing");
    ck_assert_int_eq(ins_sample_file_hash(missing, &ha, NULL), INS_SAMPLE_STATUS_IO_ERROR);

    char small_buf[16];
    ck_assert_int_eq(ins_sample_cache_path(small_buf, sizeof small_buf, "/some/dataset", 1, 12),
                     INS_SAMPLE_STATUS_INVALID);
    char buf[64];
    ck_assert_int_eq(ins_sample_cache_path(buf, sizeof buf, "data", 2, 12), INS_SAMPLE_STATUS_OK);
    ck_assert_str_eq(buf, "data/cache/000012-s2.samples");

    /* Writing where the directory is missing fails and names the path. */
    test_mesh m = test_mesh_icosphere(1, 1.0f);
    ins_sample_set s;
    ck_assert_int_eq(ins_sample_frame(&s, m.vertices, m.num_vertices, m.faces, m.num_faces, &small),
                     INS_SAMPLE_STATUS_OK);
    char *nowhere = ins_test_path_join(dir, "no/such/dir.samples");
    ck_assert_int_eq(ins_sample_cache_write(nowhere, &s, 1, 1, &small), INS_SAMPLE_STATUS_IO_ERROR);
    ck_assert_ptr_nonnull(strstr(ins_sample_last_error(), "dir.samples"));
    ins_sample_set_free(&s);
    test_mesh_free(&m);
    free(nowhere);
    free(missing);
    free(a);
    free(b);
    ins_test_temp_dir_remove(dir);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("sample_cache");
    TCase *tc = tcase_create("cache");
    tcase_add_test(tc, write_then_read_gives_the_same_bits);
    tcase_add_test(tc, read_reports_stale_and_corrupt_files);
    tcase_add_test(tc, cache_frame_makes_reuses_and_remakes);
    tcase_add_test(tc, file_hash_and_paths);
    suite_add_tcase(s, tc);
    return ins_test_run_suite(s);
}
