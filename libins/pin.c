/* Pose-conditioned invertible network: a chain of rotation/translation coupling layers
 * (SPEC 2). Each layer changes some coordinates by a rigid 2-D motion, or a 1-D shift,
 * that depends only on the coordinates it leaves alone, so its inverse is closed-form and
 * its Jacobian determinant is exactly 1. */
#include "ins_impl.h"

#include <string.h>

static void axes(const ins_coupling *c, int *a, int *b)
{
    *a = (c->axis + 1) % 3;
    *b = (c->axis + 2) % 3;
}

/* The coordinates a layer is conditioned on, gathered as [n, 1] or [n, 2]. */
static ins_real *gather_cond(ins_arena *ar, const ins_coupling *c, const ins_real *x, int n)
{
    int a, b;
    axes(c, &a, &b);
    int d = c->kind == INS_COUPLING_2D ? 1 : 2;
    ins_real *cond = ins_arena_alloc(ar, (size_t)n * d);
    for (int r = 0; r < n; r++) {
        if (d == 1) cond[r] = x[r * 3 + c->axis];
        else {
            cond[r * 2] = x[r * 3 + a];
            cond[r * 2 + 1] = x[r * 3 + b];
        }
    }
    return cond;
}

/* Angle and translation of a layer at its conditioning input: gamma [n] (2D), t [n,2|1]. */
static void layer_params(const ins_real **gamma, const ins_real **t, ins_mlp_acts *ea,
                         ins_mlp_acts *ra, ins_mlp_acts *ta, ins_arena *ar, const ins_real *P,
                         const ins_coupling *c, const ins_real *z, const ins_real *cond, int n)
{
    const ins_real *e = ins_mlp_forward(ea, ar, P, &c->embed, cond, NULL, n);
    *gamma = c->kind == INS_COUPLING_2D ? ins_mlp_forward(ra, ar, P, &c->map_r, e, z, n) : NULL;
    *t = ins_mlp_forward(ta, ar, P, &c->map_t, e, z, n);
}

static void coupling_apply(ins_real *y, ins_arena *ar, const ins_coupling *c, const ins_real *gamma,
                           const ins_real *t, const ins_real *x, int n, int inverse)
{
    int a, b;
    axes(c, &a, &b);
    ins_real *cosg = NULL, *sing = NULL;
    if (c->kind == INS_COUPLING_2D) {
        cosg = ins_arena_alloc(ar, (size_t)n);
        sing = ins_arena_alloc(ar, (size_t)n);
        ins_sincos(cosg, sing, gamma, (size_t)n);
    }
    for (int r = 0; r < n; r++) {
        const ins_real *xr = x + r * 3;
        ins_real *yr = y + r * 3;
        if (c->kind == INS_COUPLING_2D) {
            ins_real cs = cosg[r], sn = sing[r];
            ins_real xa = xr[a], xb = xr[b];
            if (!inverse) {
                yr[a] = cs * xa - sn * xb + t[r * 2];
                yr[b] = sn * xa + cs * xb + t[r * 2 + 1];
            } else {
                xa -= t[r * 2];
                xb -= t[r * 2 + 1];
                yr[a] = cs * xa + sn * xb;
                yr[b] = -sn * xa + cs * xb;
            }
            yr[c->axis] = xr[c->axis];
        } else {
            yr[a] = xr[a];
            yr[b] = xr[b];
            yr[c->axis] = inverse ? xr[c->axis] - t[r] : xr[c->axis] + t[r];
        }
    }
}

void ins_pin_forward(ins_real *y, ins_pin_acts *acts, ins_arena *ar, const ins_real *P,
                     const ins_pin *pin, const ins_real *z, const ins_real *x, int n)
{
    if (y != x) memcpy(y, x, sizeof(ins_real) * 3 * (size_t)n);
    ins_mlp_acts ea, ra, ta;
    ins_arena_mark mk = ins_arena_save(ar);
    for (int l = 0; l < pin->n_layers; l++) {
        const ins_coupling *c = &pin->layer[l];
        if (!acts) ins_arena_restore(ar, mk); /* nothing kept: reuse the scratch per layer */
        if (acts) {
            acts->x[l] = ins_arena_alloc(ar, (size_t)n * 3);
            memcpy(acts->x[l], y, sizeof(ins_real) * 3 * (size_t)n);
        }
        ins_real *cond = gather_cond(ar, c, y, n);
        const ins_real *gamma, *t;
        layer_params(&gamma, &t, acts ? &acts->embed[l] : &ea, acts ? &acts->map_r[l] : &ra,
                     acts ? &acts->map_t[l] : &ta, ar, P, c, z, cond, n);
        if (acts) acts->cond[l] = cond;
        coupling_apply(y, ar, c, gamma, t, y, n, 0);
    }
}

void ins_pin_inverse(ins_real *x, ins_arena *ar, const ins_real *P, const ins_pin *pin,
                     const ins_real *z, const ins_real *y, int n)
{
    if (x != y) memcpy(x, y, sizeof(ins_real) * 3 * (size_t)n);
    ins_mlp_acts ea, ra, ta;
    ins_arena_mark mk = ins_arena_save(ar);
    for (int l = pin->n_layers - 1; l >= 0; l--) {
        const ins_coupling *c = &pin->layer[l];
        ins_arena_restore(ar, mk);
        /* the conditioning coordinates are untouched by the layer: read them off its output */
        ins_real *cond = gather_cond(ar, c, x, n);
        const ins_real *gamma, *t;
        layer_params(&gamma, &t, &ea, &ra, &ta, ar, P, c, z, cond, n);
        coupling_apply(x, ar, c, gamma, t, x, n, 1);
    }
}

void ins_pin_backward(ins_real *dx, ins_real *G, ins_real *dz, const ins_real *dy,
                      const ins_pin_acts *acts, ins_arena *ar, const ins_real *P,
                      const ins_pin *pin, const ins_real *z, int n)
{
    if (dx != dy) memcpy(dx, dy, sizeof(ins_real) * 3 * (size_t)n);
    for (int l = pin->n_layers - 1; l >= 0; l--) {
        const ins_coupling *c = &pin->layer[l];
        int a, b;
        axes(c, &a, &b);
        const ins_real *x = acts->x[l];
        const ins_mlp_acts *ta = &acts->map_t[l];
        int E = ins_mlp_out(&c->embed);
        const ins_real *e = acts->embed[l].post[c->embed.n_layers - 1];
        ins_real *de = ins_arena_zalloc(ar, (size_t)n * E);
        int dc = c->kind == INS_COUPLING_2D ? 1 : 2;
        ins_real *dcond = ins_arena_zalloc(ar, (size_t)n * dc);
        if (c->kind == INS_COUPLING_2D) {
            const ins_mlp_acts *ra = &acts->map_r[l];
            const ins_real *gamma = ra->post[c->map_r.n_layers - 1];
            ins_real *dg = ins_arena_alloc(ar, (size_t)n);
            ins_real *dt = ins_arena_alloc(ar, (size_t)n * 2);
            ins_real *cosg = ins_arena_alloc(ar, (size_t)n), *sing = ins_arena_alloc(ar, (size_t)n);
            ins_sincos(cosg, sing, gamma, (size_t)n);
            for (int r = 0; r < n; r++) {
                ins_real cs = cosg[r], sn = sing[r];
                ins_real xa = x[r * 3 + a], xb = x[r * 3 + b];
                ins_real ga = dx[r * 3 + a], gb = dx[r * 3 + b];
                dg[r] = ga * (-sn * xa - cs * xb) + gb * (cs * xa - sn * xb);
                dt[r * 2] = ga;
                dt[r * 2 + 1] = gb;
                dx[r * 3 + a] = cs * ga + sn * gb;
                dx[r * 3 + b] = -sn * ga + cs * gb;
            }
            ins_mlp_backward(de, G, dz, dg, ra, ar, P, &c->map_r, e, z, n);
            ins_mlp_backward(de, G, dz, dt, ta, ar, P, &c->map_t, e, z, n);
        } else {
            ins_real *dt = ins_arena_alloc(ar, (size_t)n);
            for (int r = 0; r < n; r++) dt[r] = dx[r * 3 + c->axis];
            ins_mlp_backward(de, G, dz, dt, ta, ar, P, &c->map_t, e, z, n);
        }
        ins_mlp_backward(dcond, G, NULL, de, &acts->embed[l], ar, P, &c->embed, acts->cond[l],
                         NULL, n);
        for (int r = 0; r < n; r++) {
            if (dc == 1) dx[r * 3 + c->axis] += dcond[r];
            else {
                dx[r * 3 + a] += dcond[r * 2];
                dx[r * 3 + b] += dcond[r * 2 + 1];
            }
        }
    }
}
