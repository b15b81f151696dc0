/* Posing a character: skinning, then the skirt's hanging-cloth rule (README.md "Skirt"). */
#include "synth_impl.h"

#include <math.h>
#include <string.h>

#define CLOTH_MARGIN 0.012 /* clearance kept around the thighs (metres) */

ins_status ins_synth_cloth_parse(const char *name, ins_synth_cloth *out)
{
    SYNTH_ASSERT(name && out);
    if (!strcmp(name, "none")) *out = INS_SYNTH_CLOTH_NONE;
    else if (!strcmp(name, "skirt")) *out = INS_SYNTH_CLOTH_SKIRT;
    else return ins_fail(INS_ERR_INVALID, "unknown cloth '%s' (none or skirt)", name);
    return INS_OK;
}

static void apply(double out[3], const float *b, const double p[3])
{
    for (int i = 0; i < 3; i++)
        out[i] = (double)b[4 * i] * p[0] + (double)b[4 * i + 1] * p[1] + (double)b[4 * i + 2] * p[2] + b[4 * i + 3];
}

static double normalise(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (n > 0)
        for (int i = 0; i < 3; i++) v[i] /= n;
    return n;
}

/* Closest point of segment a-b to p: parameter t in [0, 1], the point, the distance. */
static double segment_closest(const double a[3], const double b[3], const double p[3], double *t, double q[3])
{
    double ab[3], ap[3], abab = 0, apab = 0;
    for (int i = 0; i < 3; i++) {
        ab[i] = b[i] - a[i];
        ap[i] = p[i] - a[i];
        abab += ab[i] * ab[i];
        apab += ap[i] * ab[i];
    }
    double s = abab > 0 ? apab / abab : 0;
    s = s < 0 ? 0 : s > 1 ? 1 : s;
    double d2 = 0;
    for (int i = 0; i < 3; i++) {
        q[i] = a[i] + s * ab[i];
        d2 += (p[i] - q[i]) * (p[i] - q[i]);
    }
    *t = s;
    return sqrt(d2);
}

/* The cloth position of rest vertex p (index v). */
static void skirt_vertex(double out[3], const ins_synth_skirt *sk, size_t v, const float *pf,
                         const float *bones)
{
    const float *bh = bones + 12 * sk->pelvis;
    const float *bt[2] = {bones + 12 * sk->thigh[0], bones + 12 * sk->thigh[1]};
    double p[3] = {pf[0], pf[1], pf[2]}, a[3], ph[3], pt[2][3], f[3], ap[3];
    for (int i = 0; i < 3; i++) a[i] = sk->anchor[3 * v + i];
    apply(ph, bh, p);
    apply(pt[0], bt[0], p);
    apply(pt[1], bt[1], p);
    apply(ap, bh, a);
    /* Follow point: pelvis-rigid, pulled toward where each thigh would carry the point. */
    double sl = sk->follow[3 * v], sr = sk->follow[3 * v + 1], g = sk->follow[3 * v + 2];
    for (int i = 0; i < 3; i++) f[i] = (1 - sl - sr) * ph[i] + sl * pt[0][i] + sr * pt[1][i];
    double d0[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    double len = normalise(d0);
    if (len < 1e-9) {
        memcpy(out, f, sizeof f);
        return;
    }
    /* The vertex hangs from its anchor at its rest distance: the follow direction turned
     * toward the hanging one (the pelvis's heading for the flare, the rest drop along -Y). */
    double df[3] = {f[0] - ap[0], f[1] - ap[1], f[2] - ap[2]}, rd[3], dg[3], dir[3];
    for (int i = 0; i < 3; i++) rd[i] = (double)bh[4 * i] * d0[0] + (double)bh[4 * i + 1] * d0[1] + (double)bh[4 * i + 2] * d0[2];
    if (normalise(df) < 1e-12) memcpy(df, rd, sizeof df);
    /* Hanging: the rest flare (horizontal part of d0) turned to the pelvis's heading, the
     * rest drop straight down (-Y). */
    double hr = sqrt(d0[0] * d0[0] + d0[2] * d0[2]), h[3];
    for (int i = 0; i < 3; i++) h[i] = (double)bh[4 * i] * d0[0] + (double)bh[4 * i + 2] * d0[2];
    double hn = sqrt(h[0] * h[0] + h[2] * h[2]);
    dg[0] = hn > 1e-12 ? h[0] * hr / hn : 0;
    dg[1] = d0[1];
    dg[2] = hn > 1e-12 ? h[2] * hr / hn : 0;
    normalise(dg);
    for (int i = 0; i < 3; i++) dir[i] = (1 - g) * df[i] + g * dg[i];
    if (normalise(dir) < 1e-12) memcpy(dir, df, sizeof dir);
    for (int i = 0; i < 3; i++) out[i] = ap[i] + len * dir[i];
    /* Pushed out of each posed thigh to the clearance it had at rest (at most the thigh's
     * radius plus a margin), along the thigh's normal. */
    for (int k = 0; k < 2; k++) {
        const float *L = sk->leg[k];
        double ra[3] = {L[0], L[1], L[2]}, rb[3] = {L[3], L[4], L[5]}, qa[3], qb[3], c[3], t;
        double rest = segment_closest(ra, rb, p, &t, c);
        apply(qa, bt[k], ra);
        apply(qb, bt[k], rb);
        double d = segment_closest(qa, qb, out, &t, c);
        double want = fmin(rest, L[6] + t * (L[7] - L[6]) + CLOTH_MARGIN);
        if (d < want && d > 1e-9)
            for (int i = 0; i < 3; i++) out[i] = c[i] + (out[i] - c[i]) * want / d;
    }
}

void ins_synth_pose(float *out, const ins_synth_character *c, const float *bones,
                    ins_synth_deform deform)
{
    SYNTH_ASSERT(out && c && bones);
    size_t V = c->mesh.num_vertices;
    ins_synth_skin(out, c->mesh.positions, c->joints, c->weights, V, bones, c->skeleton.num_joints, deform);
    const ins_synth_skirt *sk = &c->skirt;
    if (!sk->weight) return;
    for (size_t v = 0; v < V; v++) {
        double w = sk->weight[v], q[3];
        if (w <= 0) continue;
        skirt_vertex(q, sk, v, c->mesh.positions + 3 * v, bones);
        for (int i = 0; i < 3; i++) out[3 * v + i] = (float)((1 - w) * out[3 * v + i] + w * q[i]);
    }
}
