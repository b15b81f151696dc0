/* Analytic fields and mesh checks shared by the mesher's Check suites. */
#include "mc_test_util.h"

#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static double sphere_sdf(const mct_shape *s, const double q[3])
{
    return s->radius - sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
}

static double gyroid(const mct_shape *s, const double q[3])
{
    double w = 2 * M_PI / s->period, x = w * q[0], y = w * q[1], z = w * q[2];
    return sin(x) * cos(y) + sin(y) * cos(z) + sin(z) * cos(x);
}

double mct_value(const mct_shape *s, const double p[3])
{
    double q[3] = {p[0] - s->center[0], p[1] - s->center[1], p[2] - s->center[2]};
    if (s->nan_above_x && p[0] > 0.5)
        return NAN;
    switch (s->kind) {
    case MCT_SPHERE:
        return sphere_sdf(s, q);
    case MCT_TORUS: {
        double rho = sqrt(q[0] * q[0] + q[1] * q[1]) - s->major;
        return s->radius - sqrt(rho * rho + q[2] * q[2]);
    }
    case MCT_GYROID_BALL: { /* the ball's term scaled to about the gyroid's slope */
        double g = gyroid(s, q), b = 2 * M_PI / s->period * sphere_sdf(s, q);
        return g < b ? g : b;
    }
    case MCT_SIGMOID_SPHERE:
        return 1.0 / (1.0 + exp(-s->steepness * sphere_sdf(s, q)));
    }
    return NAN;
}

double mct_distance(const mct_shape *s, const double p[3])
{
    double q[3] = {p[0] - s->center[0], p[1] - s->center[1], p[2] - s->center[2]};
    switch (s->kind) {
    case MCT_SPHERE:
    case MCT_SIGMOID_SPHERE:
        return fabs(sphere_sdf(s, q));
    case MCT_TORUS: {
        double rho = sqrt(q[0] * q[0] + q[1] * q[1]) - s->major;
        return fabs(s->radius - sqrt(rho * rho + q[2] * q[2]));
    }
    case MCT_GYROID_BALL:
        return NAN;
    }
    return NAN;
}

double mct_volume(const mct_shape *s)
{
    switch (s->kind) {
    case MCT_SPHERE:
    case MCT_SIGMOID_SPHERE:
        return 4.0 / 3.0 * M_PI * pow(s->radius, 3);
    case MCT_TORUS:
        return 2 * M_PI * M_PI * s->major * s->radius * s->radius;
    case MCT_GYROID_BALL:
        return 2.0 / 3.0 * M_PI * pow(s->radius, 3);
    }
    return NAN;
}

int mct_eval(void *ctx, const float *points, int n, float *values)
{
    const mct_shape *s = ctx;
    if (s->fail)
        return s->fail;
    for (int i = 0; i < n; i++) {
        double p[3] = {points[3 * i], points[3 * i + 1], points[3 * i + 2]};
        values[i] = (float)mct_value(s, p);
    }
    return 0;
}

ins_mc_grid mct_cube_grid(int n, float half)
{
    ins_mc_grid g;
    for (int a = 0; a < 3; a++) {
        g.dims[a] = n;
        g.origin[a] = -half;
        g.spacing[a] = 2 * half / (float)(n - 1);
    }
    return g;
}

static float grid_coord(const ins_mc_grid *g, int a, int i)
{
    return g->origin[a] + g->spacing[a] * (float)i;
}

float *mct_sample(const mct_shape *s, const ins_mc_grid *g)
{
    size_t n = (size_t)g->dims[0] * g->dims[1] * g->dims[2];
    float *v = malloc(sizeof(float) * n);
    ck_assert_ptr_nonnull(v);
    for (int k = 0; k < g->dims[2]; k++)
        for (int j = 0; j < g->dims[1]; j++)
            for (int i = 0; i < g->dims[0]; i++) {
                float pf[3] = {grid_coord(g, 0, i), grid_coord(g, 1, j), grid_coord(g, 2, k)};
                double p[3] = {pf[0], pf[1], pf[2]};
                v[((size_t)k * g->dims[1] + j) * g->dims[0] + i] = (float)mct_value(s, p);
            }
    return v;
}

static const float *sort_vertices;

static int cmp_vertex(const void *a, const void *b)
{
    const float *p = sort_vertices + 3 * (size_t)*(const uint32_t *)a;
    const float *q = sort_vertices + 3 * (size_t)*(const uint32_t *)b;
    for (int k = 0; k < 3; k++)
        if (p[k] != q[k])
            return p[k] < q[k] ? -1 : 1;
    return 0;
}

long mct_duplicate_vertices(const ins_mc_mesh *m)
{
    uint32_t *idx = malloc(sizeof(uint32_t) * (m->n_vertices + 1));
    ck_assert_ptr_nonnull(idx);
    for (size_t i = 0; i < m->n_vertices; i++)
        idx[i] = (uint32_t)i;
    sort_vertices = m->vertices;
    qsort(idx, m->n_vertices, sizeof(uint32_t), cmp_vertex);
    long dup = 0;
    for (size_t i = 1; i < m->n_vertices; i++)
        dup += cmp_vertex(&idx[i - 1], &idx[i]) == 0;
    free(idx);
    return dup;
}

static void gyroid_grad(const mct_shape *s, const double q[3], double gr[3])
{
    double w = 2 * M_PI / s->period, x = w * q[0], y = w * q[1], z = w * q[2];
    gr[0] = w * (cos(x) * cos(y) - sin(z) * sin(x));
    gr[1] = w * (cos(y) * cos(z) - sin(x) * sin(y));
    gr[2] = w * (cos(z) * cos(x) - sin(y) * sin(z));
}

/* For the gyroid ball: an upper bound on the distance from p to the boundary of
 * {g > 0} and the ball, from two points on it: p projected radially onto the sphere (if
 * g >= 0 there) and p moved onto g = 0 by Newton steps (if inside the ball). */
static double gyroid_ball_distance_bound(const mct_shape *s, const double p[3])
{
    double q[3] = {p[0] - s->center[0], p[1] - s->center[1], p[2] - s->center[2]};
    double best = INFINITY, r = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    if (r > 0) {
        double qs[3] = {q[0] * s->radius / r, q[1] * s->radius / r, q[2] * s->radius / r};
        if (gyroid(s, qs) >= 0)
            best = fabs(r - s->radius);
    }
    double x[3] = {q[0], q[1], q[2]};
    for (int it = 0; it < 20; it++) {
        double g = gyroid(s, x), gr[3];
        gyroid_grad(s, x, gr);
        double n2 = gr[0] * gr[0] + gr[1] * gr[1] + gr[2] * gr[2];
        if (n2 == 0)
            return best;
        for (int a = 0; a < 3; a++)
            x[a] -= g * gr[a] / n2;
    }
    double rx = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    if (fabs(gyroid(s, x)) < 1e-12 && rx <= s->radius) {
        double d = sqrt((x[0] - q[0]) * (x[0] - q[0]) + (x[1] - q[1]) * (x[1] - q[1]) +
                        (x[2] - q[2]) * (x[2] - q[2]));
        best = d < best ? d : best;
    }
    return best;
}

double mct_max_edge_crossing_distance(const mct_shape *s, const ins_mc_grid *g,
                                      const ins_mc_mesh *m)
{
    double worst = 0;
    for (size_t v = 0; v < m->n_vertices; v++) {
        const float *x = m->vertices + 3 * v;
        double u[3], frac[3];
        int axis = 0;
        for (int a = 0; a < 3; a++) {
            u[a] = ((double)x[a] - g->origin[a]) / g->spacing[a];
            frac[a] = fabs(u[a] - floor(u[a] + 0.5));
            if (frac[a] > frac[axis])
                axis = a;
        }
        /* The edge's ends, as the library places samples. */
        double p0[3], p1[3];
        for (int a = 0; a < 3; a++) {
            int i = (a == axis) ? (int)floor(u[a]) : (int)floor(u[a] + 0.5);
            p0[a] = grid_coord(g, a, i);
            p1[a] = grid_coord(g, a, a == axis ? i + 1 : i);
        }
        double f0 = mct_value(s, p0), f1 = mct_value(s, p1);
        if ((f0 > 0) == (f1 > 0))
            ck_abort_msg("vertex %zu is not on a crossing edge", v);
        double lo = 0, hi = 1;
        for (int it = 0; it < 60; it++) {
            double t = 0.5 * (lo + hi), p[3];
            for (int a = 0; a < 3; a++)
                p[a] = p0[a] + t * (p1[a] - p0[a]);
            if ((mct_value(s, p) > 0) == (f0 > 0))
                lo = t;
            else
                hi = t;
        }
        double d = 0;
        for (int a = 0; a < 3; a++) {
            double c = p0[a] + 0.5 * (lo + hi) * (p1[a] - p0[a]) - x[a];
            d += c * c;
        }
        d = sqrt(d);
        if (s->kind == MCT_GYROID_BALL) {
            double xd[3] = {x[0], x[1], x[2]}, b = gyroid_ball_distance_bound(s, xd);
            d = b < d ? b : d;
        }
        if (d > worst)
            worst = d;
    }
    return worst;
}

double mct_max_surface_distance(const mct_shape *s, const ins_mc_mesh *m)
{
    double worst = 0;
    for (size_t v = 0; v < m->n_vertices; v++) {
        double p[3] = {m->vertices[3 * v], m->vertices[3 * v + 1], m->vertices[3 * v + 2]};
        double d = mct_distance(s, p);
        worst = d > worst ? d : worst;
    }
    for (size_t t = 0; t < m->n_triangles; t++) {
        double p[3] = {0, 0, 0};
        for (int k = 0; k < 3; k++)
            for (int a = 0; a < 3; a++)
                p[a] += m->vertices[3 * (size_t)m->triangles[3 * t + k] + a] / 3.0;
        double d = mct_distance(s, p);
        worst = d > worst ? d : worst;
    }
    return worst;
}

void mct_assert_watertight(const ins_mc_mesh *m)
{
    ins_mc_edge_report r;
    ck_assert_int_eq(ins_mc_check_watertight(&r, m->triangles, m->n_triangles, m->n_vertices),
                     INS_MC_OK);
    ck_assert_msg(r.watertight,
                  "not watertight: %lld boundary, %lld non-manifold, %lld misoriented edges, "
                  "%lld degenerate triangles (of %zu)",
                  (long long)r.n_boundary_edges, (long long)r.n_nonmanifold_edges,
                  (long long)r.n_misoriented_edges, (long long)r.n_degenerate_triangles,
                  m->n_triangles);
    ck_assert_int_gt(m->n_triangles, 0);
    long bad = mct_nonmanifold_vertices(m);
    ck_assert_msg(bad == 0, "%ld vertices whose triangles are not one fan", bad);
}

long mct_nonmanifold_vertices(const ins_mc_mesh *m)
{
    size_t nv = m->n_vertices, nt = m->n_triangles;
    size_t *start = calloc(nv + 1, sizeof(size_t));
    uint32_t *link = malloc(sizeof(uint32_t) * 2 * 3 * (nt + 1));
    size_t *fill = calloc(nv + 1, sizeof(size_t));
    ck_assert(start && link && fill);
    for (size_t t = 0; t < 3 * nt; t++)
        start[m->triangles[t] + 1]++;
    for (size_t v = 0; v < nv; v++)
        start[v + 1] += start[v];
    /* Link of v: for each triangle (v, a, b) in its own order, the directed edge a -> b. */
    for (size_t t = 0; t < nt; t++)
        for (int k = 0; k < 3; k++) {
            uint32_t v = m->triangles[3 * t + k];
            size_t at = start[v] + fill[v]++;
            link[2 * at] = m->triangles[3 * t + (k + 1) % 3];
            link[2 * at + 1] = m->triangles[3 * t + (k + 2) % 3];
        }
    long bad = 0;
    for (size_t v = 0; v < nv; v++) {
        size_t n = start[v + 1] - start[v];
        const uint32_t *l = link + 2 * start[v];
        if (n == 0)
            continue;
        /* Follow the link from its first edge: one cycle must use every edge. */
        size_t steps = 0;
        uint32_t at = l[1];
        while (at != l[0] && steps <= n) {
            size_t next = n;
            for (size_t q = 0; q < n; q++)
                if (l[2 * q] == at) {
                    next = q;
                    break;
                }
            if (next == n)
                break;
            at = l[2 * next + 1];
            steps++;
        }
        bad += !(at == l[0] && steps + 1 == n);
    }
    free(start);
    free(link);
    free(fill);
    return bad;
}

int64_t mct_euler(const ins_mc_mesh *m)
{
    int64_t chi = 0;
    ck_assert_int_eq(ins_mc_euler_characteristic(&chi, m->triangles, m->n_triangles, m->n_vertices),
                     INS_MC_OK);
    return chi;
}

int64_t mct_components(const ins_mc_mesh *m)
{
    int64_t n = 0;
    ck_assert_int_eq(ins_mc_count_components(&n, m->triangles, m->n_triangles, m->n_vertices),
                     INS_MC_OK);
    return n;
}

int mct_same_mesh(const ins_mc_mesh *a, const ins_mc_mesh *b)
{
    return a->n_vertices == b->n_vertices && a->n_triangles == b->n_triangles &&
           memcmp(a->vertices, b->vertices, sizeof(float) * 3 * a->n_vertices) == 0 &&
           memcmp(a->triangles, b->triangles, sizeof(uint32_t) * 3 * a->n_triangles) == 0;
}
