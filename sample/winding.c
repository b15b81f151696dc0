/* Inside/outside by generalized winding numbers.
 *
 * Why winding numbers and not ray parity: parity counts crossings, and a ray through an
 * edge or a vertex, or along a face, is counted once, twice or not at all depending on
 * rounding; several random directions with a vote make such a ray unlikely, not
 * impossible, and cost several traversals per point. The winding number is a sum of solid
 * angles, a continuous function of the point away from the surface, with no special
 * cases: a point next to an edge or a vertex sees the solid angles of the faces around it
 * add up to the same integer whichever face it is nearest. For a watertight mesh the sum
 * is 1 inside and 0 outside exactly, so thresholding at 1/2 leaves a margin of 1/2 for
 * rounding and for the far-field expansion; only points within rounding error of the
 * surface can come out either way, and they come out the same way every time (the sum is
 * evaluated in a fixed order, independent of threads). For an open mesh it degrades
 * gracefully (a fractional value) rather than flipping whole lines of points: the 1/2 level
 * closes each hole by about its flattest patch, so labels stay right away from the holes
 * and near small ones. ins_sample_mesh_check refuses meshes whose holes are too large for
 * that (sample/README.md, "Open meshes").
 *
 * Cost: the tree's clusters that are far (distance > beta * radius) count as one dipole
 * each (after Barill et al. 2018), the rest exactly: O(log F) per point far from the
 * surface, a few leaves more near it.
 */
#include "ins_sample_impl.h"

#include <omp.h>

#define STACK_DEPTH 128
#define INV_FOUR_PI 0.07957747154594767

/* Signed solid angle of triangle t [3, 3] seen from p (Van Oosterom and Strackee 1983):
 * tan(omega / 2) = a . (b x c) / (|a||b||c| + (a.b)|c| + (a.c)|b| + (b.c)|a|), with a, b, c
 * the corners relative to p; positive when p is behind the counter-clockwise face. atan2
 * keeps the full range (-2 pi, 2 pi) and is finite even at a corner (0 there). */
static double solid_angle(const float *t, const double p[3])
{
    double a[3], b[3], c[3];
    for (int k = 0; k < 3; k++) {
        a[k] = t[k] - p[k];
        b[k] = t[3 + k] - p[k];
        c[k] = t[6 + k] - p[k];
    }
    double la = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    double lb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    double lc = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                 a[2] * (b[0] * c[1] - b[1] * c[0]);
    double ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    double ac = a[0] * c[0] + a[1] * c[1] + a[2] * c[2];
    double bc = b[0] * c[0] + b[1] * c[1] + b[2] * c[2];
    double den = la * lb * lc + ab * lc + ac * lb + bc * la;
    return 2.0 * atan2(det, den);
}

/* The far field of a cluster: its triangles' area vectors summed (N) and placed at their
 * area-weighted centroid c, a dipole: w ~ (c - p) . N / (4 pi |c - p|^3). Expanding about
 * the area centroid makes the first-order term vanish for a flat cluster; adding the
 * first-order moment for curved ones (Barill et al.) was measured to be less accurate at
 * beta 2 .. 4 on a sphere (max error 0.073 vs 0.058 at beta 2), so it is left out. */
static double cluster_dipole(const sample_node *nd, const double y[3], double d)
{
    return INV_FOUR_PI * (y[0] * nd->normal[0] + y[1] * nd->normal[1] + y[2] * nd->normal[2]) /
           (d * d * d);
}

static double winding_one(const ins_sample_tree *t, const double p[3], double beta)
{
    uint32_t stack[STACK_DEPTH];
    int top = 0;
    stack[top++] = 0;
    double w = 0;
    while (top > 0) {
        const sample_node *nd = &t->nodes[stack[--top]];
        double y[3] = {nd->centre[0] - p[0], nd->centre[1] - p[1], nd->centre[2] - p[2]};
        double d = sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
        if (d > beta * nd->radius) { /* false for beta = INFINITY: the exact sum */
            w += cluster_dipole(nd, y, d);
        } else if (nd->count > 0) {
            double omega = 0;
            for (uint32_t f = nd->first; f < nd->first + nd->count; f++) {
                omega += solid_angle(t->triangles + 9 * (size_t)f, p);
            }
            w += INV_FOUR_PI * omega;
        } else {
            INS_SAMPLE_ASSERT(top + 2 <= STACK_DEPTH);
            stack[top++] = nd->first + 1;
            stack[top++] = nd->first;
        }
    }
    return w;
}

void ins_sample_tree_winding(const ins_sample_tree *tree, double *out, const float *points,
                             size_t n, double beta, int num_threads)
{
    INS_SAMPLE_ASSERT(tree && out && (points || n == 0));
    if (beta == 0) beta = INS_SAMPLE_DEFAULT_WINDING_BETA;
    INS_SAMPLE_ASSERT(beta >= 1);
    int threads = num_threads > 0 ? num_threads : omp_get_max_threads();
    long chunks = (long)sample_chunk_count(n);
#pragma omp parallel for schedule(dynamic) num_threads(threads)
    for (long c = 0; c < chunks; c++) {
        size_t end = sample_chunk_end(c, n);
        for (size_t i = (size_t)c * INS_SAMPLE_CHUNK; i < end; i++) {
            double p[3] = {points[3 * i], points[3 * i + 1], points[3 * i + 2]};
            out[i] = winding_one(tree, p, beta);
        }
    }
}

/* A hierarchical value this far from an integer is re-done exactly (see the header). */
#define AMBIGUOUS 0.2

ins_sample_status ins_sample_tree_label(const ins_sample_tree *tree, uint8_t *labels,
                                        const float *points, size_t n,
                                        const ins_sample_options *options)
{
    INS_SAMPLE_ASSERT(tree && labels && (points || n == 0));
    sample_params p;
    ins_sample_options o = options ? *options : (ins_sample_options){0};
    o.num_points = 0; /* n, not the option, is the count here */
    ins_sample_status s = sample_params_resolve(&p, &o);
    if (s != INS_SAMPLE_STATUS_OK) {
        return s;
    }
    long chunks = (long)sample_chunk_count(n);
#pragma omp parallel for schedule(dynamic) num_threads(p.num_threads)
    for (long c = 0; c < chunks; c++) {
        size_t end = sample_chunk_end(c, n);
        for (size_t i = (size_t)c * INS_SAMPLE_CHUNK; i < end; i++) {
            double q[3] = {points[3 * i], points[3 * i + 1], points[3 * i + 2]};
            double w = fabs(winding_one(tree, q, p.winding_beta));
            if (fabs(w - nearbyint(w)) > AMBIGUOUS && isfinite(p.winding_beta)) {
                w = fabs(winding_one(tree, q, INFINITY));
            }
            labels[i] = w > 0.5;
        }
    }
    return INS_SAMPLE_STATUS_OK;
}
