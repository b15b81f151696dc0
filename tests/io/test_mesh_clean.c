/* Canonical-mesh clean-up and vertex normals (io/mesh_clean.cpp), on marching-cubes
 * spheres from the mesher. */
#include "ins_io.h"
#include "ins_mesher.h"
#include "ins_test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct sphere {
    float c[3], r;
} sphere;

/* Marching cubes of the union of `n` spheres on an N^3 grid over [-1.5, 1.5]^3 + shift. */
static ins_io_mesh mesh_spheres(const sphere *s, int n, int N)
{
    ins_mc_grid grid = {.dims = {N, N, N}, .origin = {-1.5f, -1.5f, -1.5f}};
    for (int a = 0; a < 3; a++) {
        grid.spacing[a] = 3.0f / (float)(N - 1);
    }
    float *values = malloc(sizeof(float) * (size_t)N * N * N);
    ck_assert_ptr_nonnull(values);
    for (int k = 0; k < N; k++) {
        for (int j = 0; j < N; j++) {
            for (int i = 0; i < N; i++) {
                float p[3] = {grid.origin[0] + grid.spacing[0] * i, grid.origin[1] + grid.spacing[1] * j,
                              grid.origin[2] + grid.spacing[2] * k};
                float best = -INFINITY;
                for (int q = 0; q < n; q++) {
                    float dx = p[0] - s[q].c[0], dy = p[1] - s[q].c[1], dz = p[2] - s[q].c[2];
                    best = fmaxf(best, s[q].r - sqrtf(dx * dx + dy * dy + dz * dz));
                }
                values[((size_t)k * N + j) * N + i] = best;
            }
        }
    }
    ins_mc_mesh mc;
    ck_assert_int_eq(ins_mc_mesh_grid(&mc, values, &grid, NULL, NULL), INS_MC_OK);
    free(values);
    ins_io_mesh m = {.positions = mc.vertices, .faces = mc.triangles, .num_vertices = mc.n_vertices,
                     .num_faces = mc.n_triangles};
    return m;
}

static ins_mc_edge_report edges_of(const ins_io_mesh *m)
{
    ins_mc_edge_report r;
    ck_assert_int_eq(ins_mc_check_watertight(&r, m->faces, m->num_faces, m->num_vertices), INS_MC_OK);
    return r;
}

static int64_t components_of(const ins_io_mesh *m)
{
    int64_t n;
    ck_assert_int_eq(ins_mc_count_components(&n, m->faces, m->num_faces, m->num_vertices), INS_MC_OK);
    return n;
}

static double volume_of(const ins_io_mesh *m)
{
    return ins_mc_enclosed_volume(m->positions, m->num_vertices, m->faces, m->num_faces);
}

START_TEST(decimated_sphere_stays_closed_and_keeps_its_volume)
{
    sphere s = {{0.05f, -0.02f, 0.03f}, 1.0f};
    ins_io_mesh m = mesh_spheres(&s, 1, 70);
    ck_assert_msg(m.num_vertices > 9000 && m.num_vertices < 12000, "%zu vertices", m.num_vertices);
    ck_assert(edges_of(&m).watertight);
    double v0 = volume_of(&m);
    ins_io_clean_options opt = {.target_vertices = 2000};
    ins_io_clean_report rep;
    ck_assert_msg(ins_io_mesh_clean(&m, &opt, &rep) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_msg(m.num_vertices >= 1900 && m.num_vertices <= 2000, "%zu vertices", m.num_vertices);
    ck_assert_uint_eq(rep.vertices, m.num_vertices);
    ck_assert_uint_eq(rep.faces, m.num_faces);
    ck_assert_uint_eq(rep.components, 1);
    ins_mc_edge_report e = edges_of(&m);
    ck_assert_msg(e.watertight, "%lld boundary, %lld non-manifold, %lld misoriented edges",
                  (long long)e.n_boundary_edges, (long long)e.n_nonmanifold_edges,
                  (long long)e.n_misoriented_edges);
    ck_assert_int_eq(components_of(&m), 1);
    int64_t chi;
    ck_assert_int_eq(ins_mc_euler_characteristic(&chi, m.faces, m.num_faces, m.num_vertices), INS_MC_OK);
    ck_assert_int_eq(chi, 2);
    double v1 = volume_of(&m);
    ck_assert_msg(fabs(v1 - v0) < 0.02 * v0, "volume %g -> %g", v0, v1);
    /* Every vertex still on the sphere (to within a small fraction of its radius). */
    for (size_t i = 0; i < m.num_vertices; i++) {
        const float *p = m.positions + 3 * i;
        float dx = p[0] - s.c[0], dy = p[1] - s.c[1], dz = p[2] - s.c[2];
        ck_assert(fabsf(sqrtf(dx * dx + dy * dy + dz * dz) - 1) < 0.02f);
    }
    ins_io_mesh_free(&m);
}
END_TEST

START_TEST(two_components_keep_the_larger)
{
    sphere s[2] = {{{-0.6f, 0, 0}, 0.7f}, {{0.9f, 0.2f, 0}, 0.4f}};
    ins_io_mesh both = mesh_spheres(s, 2, 40);
    ins_io_mesh big = mesh_spheres(s, 1, 40);
    ck_assert_int_eq(components_of(&both), 2);
    size_t nf = both.num_faces;
    ins_io_clean_report rep;
    ck_assert_int_eq(ins_io_mesh_clean(&both, NULL, &rep), INS_IO_STATUS_OK);
    ck_assert_uint_eq(rep.components, 2);
    ck_assert_int_eq(components_of(&both), 1);
    ck_assert_uint_eq(both.num_faces, big.num_faces);
    ck_assert_uint_eq(both.num_vertices, big.num_vertices);
    ck_assert_uint_eq(rep.component_faces_dropped, nf - big.num_faces);
    ck_assert(rep.unused_vertices_dropped > 0);
    /* Vertex order is kept: the big sphere's vertices come out exactly as meshed alone. */
    ck_assert_mem_eq(both.positions, big.positions, big.num_vertices * 3 * sizeof(float));
    ck_assert(edges_of(&both).watertight);
    ins_io_mesh_free(&both);

    /* keep_all_components keeps both. */
    both = mesh_spheres(s, 2, 40);
    ins_io_clean_options all = {.keep_all_components = 1};
    ck_assert_int_eq(ins_io_mesh_clean(&both, &all, NULL), INS_IO_STATUS_OK);
    ck_assert_int_eq(components_of(&both), 2);
    ck_assert_uint_eq(both.num_faces, nf);
    ins_io_mesh_free(&both);
    ins_io_mesh_free(&big);
}
END_TEST

START_TEST(degenerate_faces_are_removed)
{
    sphere s = {{0, 0, 0}, 1.0f};
    ins_io_mesh m = mesh_spheres(&s, 1, 24);
    size_t nv = m.num_vertices, nf = m.num_faces;
    /* Split face 0's edge (a, b) at its midpoint m on that side only, closing the T with a
     * zero-area face (a, b, m); then add a face that repeats a vertex. */
    m.positions = realloc(m.positions, (nv + 1) * 3 * sizeof(float));
    m.faces = realloc(m.faces, (nf + 3) * 3 * sizeof(uint32_t));
    uint32_t a = m.faces[0], b = m.faces[1], c = m.faces[2], mid = (uint32_t)nv;
    for (int k = 0; k < 3; k++) {
        m.positions[3 * mid + k] = 0.5f * (m.positions[3 * a + k] + m.positions[3 * b + k]);
    }
    uint32_t extra[9] = {mid, b, c, a, b, mid, 5, 5, 7};
    m.faces[0] = a, m.faces[1] = mid, m.faces[2] = c;
    memcpy(m.faces + 3 * nf, extra, sizeof extra);
    m.num_vertices = nv + 1;
    m.num_faces = nf + 3;
    ck_assert(!edges_of(&m).watertight); /* the repeated-vertex face */
    ins_io_clean_report rep;
    ck_assert_msg(ins_io_mesh_clean(&m, NULL, &rep) == INS_IO_STATUS_OK, "%s", ins_io_last_error());
    ck_assert_uint_eq(rep.degenerate_faces, 2);
    ck_assert(edges_of(&m).watertight);
    ck_assert_int_eq(components_of(&m), 1);
    for (size_t f = 0; f < m.num_faces; f++) {
        const uint32_t *t = m.faces + 3 * f;
        const float *p = m.positions + 3 * t[0], *q = m.positions + 3 * t[1], *r = m.positions + 3 * t[2];
        double e1[3], e2[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = q[k] - p[k], e2[k] = r[k] - p[k];
        }
        double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2];
        double cz = e1[0] * e2[1] - e1[1] * e2[0];
        ck_assert(sqrt(cx * cx + cy * cy + cz * cz) > 1e-9);
    }
    /* The cap (a, b, mid) has no short edge: flipping (a, b) makes it two real faces, so
     * the split face 0 and the cap stay (nf + 2 faces) and so does the midpoint. */
    ck_assert_uint_eq(m.num_faces, nf + 2);
    ck_assert_uint_eq(m.num_vertices, nv + 1);
    ins_io_mesh_free(&m);

    /* A needle: one vertex moved onto its neighbour makes the two faces on their edge
     * zero-area; collapsing that edge removes both and the vertex. */
    m = mesh_spheres(&s, 1, 24);
    memcpy(m.positions + 3 * m.faces[0], m.positions + 3 * m.faces[1], 3 * sizeof(float));
    ck_assert_int_eq(ins_io_mesh_clean(&m, NULL, &rep), INS_IO_STATUS_OK);
    ck_assert_uint_eq(rep.degenerate_faces, 2);
    ck_assert_uint_eq(m.num_faces, nf - 2);
    ck_assert_uint_eq(m.num_vertices, nv - 1);
    ck_assert(edges_of(&m).watertight);
    ins_io_mesh_free(&m);
}
END_TEST

START_TEST(open_meshes_are_not_decimated)
{
    sphere s = {{0, 0, 0}, 1.0f};
    ins_io_mesh m = mesh_spheres(&s, 1, 24);
    m.num_faces -= 1; /* a hole */
    size_t nf = m.num_faces;
    ins_io_clean_options opt = {.target_vertices = 100};
    ck_assert_int_eq(ins_io_mesh_clean(&m, &opt, NULL), INS_IO_STATUS_BAD_INPUT);
    ck_assert(strstr(ins_io_last_error(), "open mesh") != NULL);
    ck_assert_uint_eq(m.num_faces, nf); /* unchanged */
    m.faces[0] = (uint32_t)m.num_vertices;
    ck_assert_int_eq(ins_io_mesh_clean(&m, NULL, NULL), INS_IO_STATUS_BAD_INPUT);
    ins_io_mesh_free(&m);
}
END_TEST

START_TEST(normals_point_out_of_a_sphere)
{
    sphere s = {{0, 0, 0}, 1.0f};
    ins_io_mesh m = mesh_spheres(&s, 1, 30);
    float *n = malloc(m.num_vertices * 3 * sizeof(float));
    ck_assert_int_eq(ins_io_mesh_normals(n, &m), INS_IO_STATUS_OK);
    for (size_t i = 0; i < m.num_vertices; i++) {
        const float *p = m.positions + 3 * i, *q = n + 3 * i;
        float len = sqrtf(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
        float pl = sqrtf(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        ck_assert(fabsf(len - 1) < 1e-5f);
        ck_assert_msg((p[0] * q[0] + p[1] * q[1] + p[2] * q[2]) / pl > 0.98f, "vertex %zu", i);
    }
    free(n);
    ins_io_mesh_free(&m);
}
END_TEST

static Suite *clean_suite(void)
{
    Suite *s = suite_create("io_mesh_clean");
    TCase *tc = tcase_create("clean");
    tcase_add_test(tc, decimated_sphere_stays_closed_and_keeps_its_volume);
    tcase_add_test(tc, two_components_keep_the_larger);
    tcase_add_test(tc, degenerate_faces_are_removed);
    tcase_add_test(tc, open_meshes_are_not_decimated);
    tcase_add_test(tc, normals_point_out_of_a_sphere);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(clean_suite());
}
