/* Flattening one chart: least-squares conformal maps (Levy et al. 2002).
 *
 * On each triangle, in a 2D frame of its own plane, a map (u, v) is conformal when
 * grad v is grad u turned by +90 degrees. LSCM minimises the area-weighted squared
 * residual of that condition, sum_T A_T |grad v - R90 grad u|^2, a linear least-squares
 * problem in the chart's vertex uvs (two rows per triangle), with two vertices pinned to
 * fix translation, rotation and scale. We solve its normal equations matrix-free by
 * Jacobi-preconditioned conjugate gradients, started from the projection of the chart
 * along its axis (which is already flip-free: every face normal lies within 90 degrees of
 * that axis), with the pins at their projected places. The map preserves orientation, so
 * counter-clockwise faces stay counter-clockwise in uv. */
#include "atlas_impl.h"

#include <string.h>

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : (x > y);
}

/* An orthonormal basis (t1, t2) of the plane perpendicular to unit n, t1 x t2 = n. */
static void plane_basis(const double *n, double *t1, double *t2)
{
    double a[3] = {1, 0, 0};
    if (fabs(n[0]) > 0.6) {
        a[0] = 0, a[1] = 1;
    }
    atlas_cross3(t1, a, n); /* a x n, perpendicular to n */
    double len = sqrt(atlas_dot3(t1, t1));
    for (int k = 0; k < 3; k++) {
        t1[k] /= len;
    }
    atlas_cross3(t2, n, t1);
}

/* The triangle (a, b, c) in a 2D frame of its plane: q0 = (0, 0), q1 = (x1, 0),
 * q2 = (x2, y2), counter-clockwise (y2 > 0). Returns 0 for a zero-area triangle. */
static int local_frame(const float *a, const float *b, const float *c, double *x1, double *x2,
                       double *y2)
{
    double e1[3], e2[3], n[3];
    atlas_sub3(e1, b, a);
    atlas_sub3(e2, c, a);
    atlas_cross3(n, e1, e2);
    double l1 = sqrt(atlas_dot3(e1, e1)), ln = sqrt(atlas_dot3(n, n));
    if (!(l1 > 0) || !(ln > 0)) {
        return 0;
    }
    double xh[3], yh[3], nh[3];
    for (int k = 0; k < 3; k++) {
        xh[k] = e1[k] / l1;
        nh[k] = n[k] / ln;
    }
    atlas_cross3(yh, nh, xh);
    *x1 = l1;
    *x2 = atlas_dot3(e2, xh);
    *y2 = atlas_dot3(e2, yh);
    return *y2 > 0;
}

double atlas_triangle_sigmas(const float *a, const float *b, const float *c, const double *ua,
                             const double *ub, const double *uc, double *s1, double *s2)
{
    double du1 = ub[0] - ua[0], dv1 = ub[1] - ua[1], du2 = uc[0] - ua[0], dv2 = uc[1] - ua[1];
    double area2 = du1 * dv2 - du2 * dv1;
    double x1, x2, y2;
    if (!local_frame(a, b, c, &x1, &x2, &y2)) {
        *s1 = *s2 = 0;
        return area2;
    }
    /* J = [du1 du2; dv1 dv2] * inverse([x1 x2; 0 y2]). */
    double i00 = 1 / x1, i01 = -x2 / (x1 * y2), i11 = 1 / y2;
    double j00 = du1 * i00, j01 = du1 * i01 + du2 * i11;
    double j10 = dv1 * i00, j11 = dv1 * i01 + dv2 * i11;
    double e = (j00 + j11) / 2, f = (j00 - j11) / 2, g = (j10 + j01) / 2, h = (j10 - j01) / 2;
    double q = sqrt(e * e + h * h), r = sqrt(f * f + g * g);
    *s1 = q + r;
    *s2 = fabs(q - r);
    return area2;
}

/* Area-weighted L2 stretch norm (Sander et al. 2001) of the chart's faces with uv,
 * after scaling uv so that its area matches the 3D area; also counts flipped faces. */
static double chart_stretch(const atlas_geom *g, const atlas_chart *c, const uint32_t *corner,
                            const double *uv, int *flipped)
{
    double sum = 0, area = 0;
    *flipped = 0;
    for (size_t i = 0; i < c->num_faces; i++) {
        const uint32_t *t = g->faces + 3 * (size_t)c->faces[i];
        if (!(g->area[c->faces[i]] > 0)) {
            continue;
        }
        double s1, s2;
        double a2 = atlas_triangle_sigmas(g->positions + 3 * (size_t)t[0],
                                          g->positions + 3 * (size_t)t[1],
                                          g->positions + 3 * (size_t)t[2], uv + 2 * corner[3 * i],
                                          uv + 2 * corner[3 * i + 1], uv + 2 * corner[3 * i + 2],
                                          &s1, &s2);
        if (!(a2 > 0) || !(s2 > 0)) {
            (*flipped)++;
            continue;
        }
        double l2 = (1 / (s1 * s1) + 1 / (s2 * s2)) / 2;
        sum += l2 * g->area[c->faces[i]];
        area += g->area[c->faces[i]];
    }
    return area > 0 ? sqrt(sum / area) : 1;
}

/* Scales uv (about the origin) so that its total area equals the chart's 3D area. */
static void match_area(const atlas_geom *g, const atlas_chart *c, const uint32_t *corner,
                       double *uv, size_t nv)
{
    double a3 = 0, auv = 0;
    for (size_t i = 0; i < c->num_faces; i++) {
        const double *p = uv + 2 * corner[3 * i], *q = uv + 2 * corner[3 * i + 1];
        const double *r = uv + 2 * corner[3 * i + 2];
        auv += 0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (r[0] - p[0]) * (q[1] - p[1]));
        a3 += g->area[c->faces[i]];
    }
    double s = auv > 0 && a3 > 0 ? sqrt(a3 / auv) : 1;
    for (size_t i = 0; i < 2 * nv; i++) {
        uv[i] *= s;
    }
}

typedef struct lscm_rows {
    uint32_t *vert;  /* [m, 3] chart vertices of each triangle */
    double *coef;    /* [m, 2 rows, 6]: (u0 v0 u1 v1 u2 v2) per row */
    size_t m;
} lscm_rows;

/* y = A x, z = A^T y (restricted to free entries: pinned entries of z are zero). */
static void apply_normal(const lscm_rows *r, const unsigned char *pinned, const double *x,
                         double *z, size_t n)
{
    memset(z, 0, n * sizeof *z);
    for (size_t t = 0; t < r->m; t++) {
        const uint32_t *v = r->vert + 3 * t;
        for (int row = 0; row < 2; row++) {
            const double *c = r->coef + 12 * t + 6 * row;
            double y = 0;
            for (int j = 0; j < 3; j++) {
                y += c[2 * j] * x[2 * v[j]] + c[2 * j + 1] * x[2 * v[j] + 1];
            }
            for (int j = 0; j < 3; j++) {
                z[2 * v[j]] += c[2 * j] * y;
                z[2 * v[j] + 1] += c[2 * j + 1] * y;
            }
        }
    }
    for (size_t i = 0; i < n; i++) {
        if (pinned[i]) {
            z[i] = 0;
        }
    }
}

/* Solves LSCM into uv (in: the projection, also the start; pins keep their values).
 * 0 on out of memory. */
static int lscm_solve(const atlas_geom *g, const atlas_chart *c, const uint32_t *corner,
                      size_t nv, double *uv)
{
    size_t n = 2 * nv;
    lscm_rows r = {.vert = malloc(c->num_faces * 3 * sizeof *r.vert),
                   .coef = malloc(c->num_faces * 12 * sizeof *r.coef)};
    unsigned char *pinned = calloc(n, 1);
    double *work = malloc(5 * n * sizeof *work);
    if (!r.vert || !r.coef || !pinned || !work) {
        free(r.vert), free(r.coef), free(pinned), free(work);
        return 0;
    }
    for (size_t i = 0; i < c->num_faces; i++) {
        const uint32_t *t = g->faces + 3 * (size_t)c->faces[i];
        double x1, x2, y2;
        if (!local_frame(g->positions + 3 * (size_t)t[0], g->positions + 3 * (size_t)t[1],
                         g->positions + 3 * (size_t)t[2], &x1, &x2, &y2)) {
            continue;
        }
        double q[3][2] = {{0, 0}, {x1, 0}, {x2, y2}};
        double area2 = x1 * y2, s = sqrt(area2 / 2);
        double *cf = r.coef + 12 * r.m;
        for (int j = 0; j < 3; j++) {
            /* g_j = perp(q_{j+2} - q_{j+1}) / (2A), perp(x, y) = (-y, x). */
            double ex = q[(j + 2) % 3][0] - q[(j + 1) % 3][0];
            double ey = q[(j + 2) % 3][1] - q[(j + 1) % 3][1];
            double gx = -ey / area2, gy = ex / area2;
            cf[2 * j] = gy * s, cf[2 * j + 1] = gx * s;          /* grad v.x + grad u.y */
            cf[6 + 2 * j] = -gx * s, cf[6 + 2 * j + 1] = gy * s; /* grad v.y - grad u.x */
            r.vert[3 * r.m + j] = corner[3 * i + j];
        }
        r.m++;
    }
    /* Pins: the two chart vertices farthest apart along the uv's principal axis. */
    double mean[2] = {0, 0}, cxx = 0, cxy = 0, cyy = 0;
    for (size_t i = 0; i < nv; i++) {
        mean[0] += uv[2 * i] / nv, mean[1] += uv[2 * i + 1] / nv;
    }
    for (size_t i = 0; i < nv; i++) {
        double dx = uv[2 * i] - mean[0], dy = uv[2 * i + 1] - mean[1];
        cxx += dx * dx, cxy += dx * dy, cyy += dy * dy;
    }
    double ang = 0.5 * atan2(2 * cxy, cxx - cyy), ax = cos(ang), ay = sin(ang);
    size_t lo = 0, hi = 0;
    for (size_t i = 0; i < nv; i++) {
        double t = uv[2 * i] * ax + uv[2 * i + 1] * ay;
        if (t < uv[2 * lo] * ax + uv[2 * lo + 1] * ay) {
            lo = i;
        }
        if (t > uv[2 * hi] * ax + uv[2 * hi + 1] * ay) {
            hi = i;
        }
    }
    pinned[2 * lo] = pinned[2 * lo + 1] = pinned[2 * hi] = pinned[2 * hi + 1] = 1;

    double *res = work, *dir = work + n, *q = work + 2 * n, *z = work + 3 * n, *diag = work + 4 * n;
    memset(diag, 0, n * sizeof *diag);
    for (size_t t = 0; t < r.m; t++) {
        for (int row = 0; row < 2; row++) {
            for (int j = 0; j < 3; j++) {
                const double *cf = r.coef + 12 * t + 6 * row;
                diag[2 * r.vert[3 * t + j]] += cf[2 * j] * cf[2 * j];
                diag[2 * r.vert[3 * t + j] + 1] += cf[2 * j + 1] * cf[2 * j + 1];
            }
        }
    }
    /* CG on (A^T A)_ff d = -(A^T A x)_f, applied to x directly. */
    apply_normal(&r, pinned, uv, res, n);
    double rz = 0, r0 = 0;
    for (size_t i = 0; i < n; i++) {
        res[i] = -res[i];
        z[i] = diag[i] > 0 ? res[i] / diag[i] : 0;
        dir[i] = z[i];
        rz += res[i] * z[i];
        r0 += res[i] * res[i];
    }
    size_t max_iter = 4 * n + 100 < 4000 ? 4 * n + 100 : 4000;
    for (size_t it = 0; it < max_iter && rz > 0; it++) {
        apply_normal(&r, pinned, dir, q, n);
        double dq = 0;
        for (size_t i = 0; i < n; i++) {
            dq += dir[i] * q[i];
        }
        if (!(dq > 0)) {
            break;
        }
        double alpha = rz / dq, rr = 0, rz_new = 0;
        for (size_t i = 0; i < n; i++) {
            uv[i] += alpha * dir[i];
            res[i] -= alpha * q[i];
            rr += res[i] * res[i];
        }
        if (rr <= 1e-20 * r0) {
            break;
        }
        for (size_t i = 0; i < n; i++) {
            z[i] = diag[i] > 0 ? res[i] / diag[i] : 0;
            rz_new += res[i] * z[i];
        }
        double beta = rz_new / rz;
        rz = rz_new;
        for (size_t i = 0; i < n; i++) {
            dir[i] = z[i] + beta * dir[i];
        }
    }
    free(r.vert), free(r.coef), free(pinned), free(work);
    return 1;
}

int atlas_parameterize(const atlas_geom *g, const atlas_chart *c, atlas_param *out)
{
    memset(out, 0, sizeof *out);
    size_t n = c->num_faces;
    uint32_t *verts = malloc(3 * n * sizeof *verts);
    uint32_t *corner = malloc(3 * n * sizeof *corner);
    if (!verts || !corner) {
        free(verts), free(corner);
        return 0;
    }
    for (size_t i = 0; i < n; i++) {
        memcpy(verts + 3 * i, g->faces + 3 * (size_t)c->faces[i], 3 * sizeof *verts);
    }
    qsort(verts, 3 * n, sizeof *verts, cmp_u32);
    size_t nv = 0;
    for (size_t i = 0; i < 3 * n; i++) {
        if (nv == 0 || verts[nv - 1] != verts[i]) {
            verts[nv++] = verts[i];
        }
    }
    for (size_t i = 0; i < 3 * n; i++) {
        uint32_t v = g->faces[3 * (size_t)c->faces[i / 3] + i % 3];
        corner[i] = (uint32_t)((uint32_t *)bsearch(&v, verts, nv, sizeof v, cmp_u32) - verts);
    }
    double *proj = malloc(2 * nv * sizeof *proj), *uv = malloc(2 * nv * sizeof *uv);
    if (!proj || !uv) {
        free(verts), free(corner), free(proj), free(uv);
        return 0;
    }
    double t1[3], t2[3];
    plane_basis(c->axis, t1, t2);
    for (size_t i = 0; i < nv; i++) {
        const float *p = g->positions + 3 * (size_t)verts[i];
        double d[3] = {p[0], p[1], p[2]};
        proj[2 * i] = atlas_dot3(d, t1);
        proj[2 * i + 1] = atlas_dot3(d, t2);
    }
    memcpy(uv, proj, 2 * nv * sizeof *uv);
    int ok = lscm_solve(g, c, corner, nv, uv);
    if (!ok) {
        free(verts), free(corner), free(proj), free(uv);
        return 0;
    }
    match_area(g, c, corner, proj, nv);
    match_area(g, c, corner, uv, nv);
    int flip_proj, flip_lscm;
    double s_proj = chart_stretch(g, c, corner, proj, &flip_proj);
    double s_lscm = chart_stretch(g, c, corner, uv, &flip_lscm);
    int use_lscm = flip_lscm <= flip_proj && (flip_lscm < flip_proj || s_lscm <= s_proj);
    for (size_t i = 0; use_lscm && i < 2 * nv; i++) {
        use_lscm = isfinite(uv[i]);
    }
    if (use_lscm) {
        free(proj);
    } else {
        free(uv);
        uv = proj;
    }
    out->verts = verts;
    out->uv = uv;
    out->corner = corner;
    out->num_verts = nv;
    out->flipped = use_lscm ? flip_lscm : flip_proj;
    out->stretch = use_lscm ? s_lscm : s_proj;
    out->used_lscm = use_lscm;
    return 1;
}

void atlas_param_free(atlas_param *p)
{
    free(p->verts);
    free(p->uv);
    free(p->corner);
    memset(p, 0, sizeof *p);
}
