/* The rig's 4 influences per vertex, chosen and weighted by how well they reproduce the
 * full network's skinning over a set of poses (DESIGN.md "rig-glb"). */
#include "texprop_impl.h"

#include <math.h>
#include <string.h>

/* Joints tried per vertex: the network's 8 largest weights; every 4 of them (70 sets). */
#define CANDIDATES 8
/* The pull towards the network's own weights, relative to the mean squared joint motion:
 * joints that barely move over the poses leave the plain fit undetermined. */
#define RIDGE 1e-8

/* Solves the n x n system A x = b in place (Gaussian elimination, partial pivoting); 0 when
 * singular. */
static int solve(double *A, double *b, int n)
{
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int r = c + 1; r < n; r++)
            if (fabs(A[r * n + c]) > fabs(A[p * n + c])) p = r;
        if (!(fabs(A[p * n + c]) > 1e-14)) return 0;
        if (p != c) {
            for (int k = 0; k < n; k++) {
                double t = A[c * n + k];
                A[c * n + k] = A[p * n + k], A[p * n + k] = t;
            }
            double t = b[c];
            b[c] = b[p], b[p] = t;
        }
        for (int r = c + 1; r < n; r++) {
            double f = A[r * n + c] / A[c * n + c];
            for (int k = c; k < n; k++) A[r * n + k] -= f * A[c * n + k];
            b[r] -= f * b[c];
        }
    }
    for (int c = n - 1; c >= 0; c--) {
        for (int k = c + 1; k < n; k++) b[c] -= A[c * n + k] * b[k];
        b[c] /= A[c * n + c];
    }
    return 1;
}

/* One vertex's fit, over its candidates: M [C, C] = sum_p Y_p^T Y_p and b [C] = sum_p
 * Y_p^T t_p, Y_p's columns the candidates' bones applied to the vertex, t_p the full
 * network's skinning of it; tt = sum_p |t_p|^2. */
typedef struct {
    int n, joint[CANDIDATES];
    double w[CANDIDATES]; /* the network's weights of the candidates */
    double M[CANDIDATES * CANDIDATES], b[CANDIDATES], tt;
} vertex_fit;

/* sum_p |Y_p x - t_p|^2 for weights x over the candidates set[0..k). */
static double cost(const vertex_fit *f, const int *set, const double *x, int k)
{
    double c = f->tt;
    for (int i = 0; i < k; i++) {
        c -= 2 * x[i] * f->b[set[i]];
        for (int l = 0; l < k; l++) c += x[i] * f->M[set[i] * CANDIDATES + set[l]] * x[l];
    }
    return c;
}

/* The least-squares weights x [4] of the candidates set[0..4), >= 0 and summing to 1 (a
 * Lagrange multiplier; a weight that comes out negative is fixed at 0 and the rest solved
 * again); 0 when there is no such solution. */
static int fit_set(const vertex_fit *f, const int set[4], double x[4])
{
    double A0[25] = {0}, b0[5], trace = 0, net = 0;
    for (int i = 0; i < 4; i++) trace += f->M[set[i] * (CANDIDATES + 1)], net += f->w[set[i]];
    double ridge = RIDGE * trace / 4;
    for (int i = 0; i < 4; i++) {
        for (int l = 0; l < 4; l++) A0[5 * i + l] = f->M[set[i] * CANDIDATES + set[l]];
        A0[5 * i + i] += ridge;
        A0[5 * i + 4] = A0[20 + i] = 1;
        b0[i] = f->b[set[i]] + ridge * (net > 0 ? f->w[set[i]] / net : 0.25);
    }
    b0[4] = 1;
    int fixed[4] = {0, 0, 0, 0};
    for (int round = 0; round < 4; round++) {
        double A[25], b[5];
        memcpy(A, A0, sizeof A), memcpy(b, b0, sizeof b);
        for (int i = 0; i < 4; i++)
            if (fixed[i]) {
                for (int l = 0; l < 5; l++) A[5 * i + l] = A[5 * l + i] = 0;
                A[5 * i + i] = 1, b[i] = 0;
            }
        if (!solve(A, b, 5)) return 0;
        int worst = -1;
        for (int i = 0; i < 4; i++)
            if (!fixed[i] && (b[i] < 0 || !isfinite(b[i])) && (worst < 0 || b[i] < b[worst])) worst = i;
        if (worst < 0) {
            memcpy(x, b, sizeof(double) * 4);
            return 1;
        }
        fixed[worst] = 1;
    }
    return 0;
}

/* Vertex v's candidates and normal equations over the P poses. */
static void gather(vertex_fit *f, const float *x, const ins_real *full, int J, const float *bones, int P)
{
    memset(f, 0, sizeof *f);
    for (int j = 0; j < J; j++) { /* insertion into the CANDIDATES largest */
        double w = isfinite(full[j]) && full[j] > 0 ? full[j] : 0;
        int k = f->n < CANDIDATES ? f->n++ : CANDIDATES;
        if (k == CANDIDATES && !(w > f->w[CANDIDATES - 1])) continue;
        if (k == CANDIDATES) k--;
        while (k > 0 && w > f->w[k - 1]) f->w[k] = f->w[k - 1], f->joint[k] = f->joint[k - 1], k--;
        f->w[k] = w, f->joint[k] = j;
    }
    for (int p = 0; p < P; p++) {
        const float *Bp = bones + (size_t)12 * J * p;
        double y[CANDIDATES][3], t[3] = {0, 0, 0};
        for (int j = 0; j < J; j++) {
            double w = full[j];
            if (!(w != 0) || !isfinite(w)) continue;
            const float *B = Bp + 12 * j;
            for (int a = 0; a < 3; a++) t[a] += w * (B[4 * a] * x[0] + B[4 * a + 1] * x[1] + B[4 * a + 2] * x[2] + B[4 * a + 3]);
        }
        for (int i = 0; i < f->n; i++) {
            const float *B = Bp + 12 * f->joint[i];
            for (int a = 0; a < 3; a++) y[i][a] = B[4 * a] * x[0] + B[4 * a + 1] * x[1] + B[4 * a + 2] * x[2] + B[4 * a + 3];
        }
        for (int i = 0; i < f->n; i++) {
            for (int l = i; l < f->n; l++) {
                double d = y[i][0] * y[l][0] + y[i][1] * y[l][1] + y[i][2] * y[l][2];
                f->M[i * CANDIDATES + l] += d;
                if (l != i) f->M[l * CANDIDATES + i] += d;
            }
            f->b[i] += y[i][0] * t[0] + y[i][1] * t[1] + y[i][2] * t[2];
        }
        f->tt += t[0] * t[0] + t[1] * t[1] + t[2] * t[2];
    }
}

ins_status ins_texprop_rig_fit_weights(const float *positions, size_t V, const ins_real *full, int J,
                                       const float *bones, int P, uint8_t *joints, float *weights)
{
    TEXPROP_ASSERT(positions && full && bones && joints && weights && J > 0 && P > 0);
    if (J < 4) return INS_OK; /* every joint is already in the 4 slots */
#pragma omp parallel for schedule(dynamic, 64)
    for (long v = 0; v < (long)V; v++) {
        vertex_fit f;
        gather(&f, positions + 3 * v, full + (size_t)J * v, J, bones, P);
        /* the slots as they came (the 4 largest, renormalised) are the bar to beat */
        int given[4], best_set[4];
        double given_x[4], best_x[4];
        for (int k = 0; k < 4; k++) {
            given[k] = -1, given_x[k] = weights[4 * v + k];
            for (int i = 0; i < f.n; i++)
                if (f.joint[i] == joints[4 * v + k]) given[k] = i;
        }
        int known = given[0] >= 0 && given[1] >= 0 && given[2] >= 0 && given[3] >= 0;
        double best = known ? cost(&f, given, given_x, 4) : INFINITY;
        int found = 0;
        int s[4];
        for (s[0] = 0; s[0] < f.n; s[0]++) /* every 4 of the candidates */
            for (s[1] = s[0] + 1; s[1] < f.n; s[1]++)
                for (s[2] = s[1] + 1; s[2] < f.n; s[2]++)
                    for (s[3] = s[2] + 1; s[3] < f.n; s[3]++) {
                        double x[4];
                        if (!fit_set(&f, s, x)) continue;
                        double c = cost(&f, s, x, 4);
                        if (!(c < best)) continue;
                        best = c, found = 1;
                        memcpy(best_set, s, sizeof s), memcpy(best_x, x, sizeof x);
                    }
        if (!found) continue;
        for (int i = 0; i < 4; i++) /* largest first, as the slots were */
            for (int k = i + 1; k < 4; k++)
                if (best_x[k] > best_x[i]) {
                    double t = best_x[i];
                    int u = best_set[i];
                    best_x[i] = best_x[k], best_set[i] = best_set[k], best_x[k] = t, best_set[k] = u;
                }
        float w4[4], sum = 0;
        for (int k = 0; k < 4; k++) w4[k] = (float)best_x[k], sum += w4[k];
        w4[0] += 1.0f - sum; /* the float sum exactly 1 where rounding allows */
        if (w4[0] < 0) continue;
        for (int k = 0; k < 4; k++) joints[4 * v + k] = (uint8_t)f.joint[best_set[k]], weights[4 * v + k] = w4[k];
    }
    return INS_OK;
}
