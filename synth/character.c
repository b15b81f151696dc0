/* The procedural character: the CMU skeleton with rest offsets for a ~1.7 m body, a body
 * made of round cones and ellipsoids joined by a smooth minimum, meshed with marching
 * cubes, and skin weights from the distances to each joint's body part. */
#include "synth_impl.h"

#include "ins_mesher.h"

#include <float.h>
#include <math.h>
#include <string.h>

const char *const synth_cmu_names[J_COUNT] = {
    "Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase",
    "RHipJoint", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase",
    "LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head",
    "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase", "LFingers", "LThumb",
    "RightShoulder", "RightArm", "RightForeArm", "RightHand", "RightFingerBase", "RFingers",
    "RThumb",
};

/* Parents and offsets (CMU ASF units; right side mirrored from the left, spine on x = 0),
 * the directions of 01_01.bvh's zero pose: a T-pose with the legs spread 20 degrees. */
static const int cmu_parents[J_COUNT] = {
    -1, 0, 1, 2, 3, 4, 0, 6, 7, 8, 9, 0, 11, 12, 13, 14, 15,
    13, 17, 18, 19, 20, 21, 20, 13, 24, 25, 26, 27, 28, 27,
};
static const double cmu_offsets[J_COUNT][3] = {
    {0, 0, 0}, {0, 0, 0}, {1.36306, -1.79463, 0.83929}, {2.44811, -6.72613, 0},
    {2.56220, -7.03959, 0}, {0.15764, -0.43311, 2.32255},
    {0, 0, 0}, {-1.36306, -1.79463, 0.83929}, {-2.44811, -6.72613, 0},
    {-2.56220, -7.03959, 0}, {-0.15764, -0.43311, 2.32255},
    {0, 0, 0}, {0, 2.03559, -0.19338}, {0, 2.04885, -0.04275}, {0, 0, 0},
    {0, 1.74624, 0.17202}, {0, 1.76136, -0.12397},
    {0, 0, 0}, {3.36241, 1.20089, -0.31121}, {4.98300, 0, 0}, {3.48356, 0, 0}, {0, 0, 0},
    {0.71526, 0, 0}, {0, 0, 0},
    {0, 0, 0}, {-3.36241, 1.20089, -0.31121}, {-4.98300, 0, 0}, {-3.48356, 0, 0}, {0, 0, 0},
    {-0.71526, 0, 0}, {0, 0, 0},
};
/* End Sites of the leaf joints (same units); zero for joints that are not leaves. */
static const double cmu_ends[J_COUNT][3] = {
    [J_LEFTTOEBASE] = {0, 0, 1.18966}, [J_RIGHTTOEBASE] = {0, 0, 1.18966},
    [J_HEAD] = {0, 1.77044, -0.06241},
    [J_LFINGERS] = {0.57666, 0, 0}, [J_RFINGERS] = {-0.57666, 0, 0},
    [J_LTHUMB] = {0.58547, 0, 0.58547}, [J_RTHUMB] = {-0.58547, 0, 0.58547},
};
#define CMU_TO_METRES 0.062 /* about 1.7 m from the soles to the top of the head */

/* ---------------------------------------------------------------- matrices */

void synth_mat_from_float(double m[12], const float *f)
{
    for (int i = 0; i < 12; i++) m[i] = f[i];
}

void synth_mat_mul(double out[12], const double a[12], const double b[12])
{
    double r[12];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 4; j++) {
            double s = j == 3 ? a[4 * i + 3] : 0;
            for (int k = 0; k < 3; k++) s += a[4 * i + k] * b[4 * k + j];
            r[4 * i + j] = s;
        }
    }
    memcpy(out, r, sizeof r);
}

void synth_mat_inverse_rigid(double out[12], const double m[12])
{
    double r[12];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) r[4 * i + j] = m[4 * j + i];
        r[4 * i + 3] = -(m[i] * m[3] + m[4 + i] * m[7] + m[8 + i] * m[11]);
    }
    memcpy(out, r, sizeof r);
}

void synth_mat_euler(double out[12], double x_deg, double y_deg, double z_deg)
{
    const double d = M_PI / 180;
    double cx = cos(x_deg * d), sx = sin(x_deg * d), cy = cos(y_deg * d), sy = sin(y_deg * d);
    double cz = cos(z_deg * d), sz = sin(z_deg * d);
    double rx[12] = {1, 0, 0, 0, 0, cx, -sx, 0, 0, sx, cx, 0};
    double ry[12] = {cy, 0, sy, 0, 0, 1, 0, 0, -sy, 0, cy, 0};
    double rz[12] = {cz, -sz, 0, 0, sz, cz, 0, 0, 0, 0, 1, 0};
    synth_mat_mul(out, rz, ry);
    synth_mat_mul(out, out, rx);
}

ins_status synth_io_fail(ins_io_status s)
{
    ins_status r = s == INS_IO_STATUS_NO_MEMORY ? INS_ERR_NOMEM
                   : s == INS_IO_STATUS_IO_ERROR ? INS_ERR_IO
                   : s == INS_IO_STATUS_BAD_FILE ? INS_ERR_FORMAT
                                                 : INS_ERR_INVALID;
    return ins_fail(r, "%s", ins_io_last_error());
}

/* ---------------------------------------------------------------- skeleton */

ins_status synth_skeleton_make(ins_io_skeleton *sk, int J, const char *const *names, const int *parents,
                               const double (*offsets)[3])
{
    memset(sk, 0, sizeof *sk);
    sk->num_joints = J;
    sk->names = calloc(J, sizeof *sk->names);
    sk->parents = malloc(J * sizeof *sk->parents);
    sk->rest_local = calloc(12 * J, sizeof(float));
    sk->rest_global = calloc(12 * J, sizeof(float));
    sk->rest_joints = calloc(3 * J, sizeof(float));
    if (!sk->names || !sk->parents || !sk->rest_local || !sk->rest_global || !sk->rest_joints)
        goto nomem;
    for (int j = 0; j < J; j++) {
        if (!(sk->names[j] = strdup(names[j]))) goto nomem;
        sk->parents[j] = parents[j];
        float *L = sk->rest_local + 12 * j;
        L[0] = L[5] = L[10] = 1;
        for (int i = 0; i < 3; i++) L[4 * i + 3] = (float)offsets[j][i];
    }
    if (ins_io_skeleton_globals(sk, sk->rest_local, sk->rest_global)) goto nomem;
    for (int j = 0; j < J; j++)
        for (int i = 0; i < 3; i++) sk->rest_joints[3 * j + i] = sk->rest_global[12 * j + 4 * i + 3];
    return INS_OK;
nomem:
    ins_io_skeleton_free(sk);
    return ins_fail(INS_ERR_NOMEM, "out of memory");
}

/* The CMU skeleton in metres, its root at height root_y. */
static ins_status skeleton_make(ins_io_skeleton *sk, double root_y)
{
    double off[J_COUNT][3];
    for (int j = 0; j < J_COUNT; j++)
        for (int i = 0; i < 3; i++) off[j][i] = cmu_offsets[j][i] * CMU_TO_METRES;
    off[J_HIPS][1] = root_y;
    return synth_skeleton_make(sk, J_COUNT, synth_cmu_names, cmu_parents, (const double (*)[3])off);
}

/* ---------------------------------------------------------------- body */


/* The skirt (--cloth skirt), relative to the rest Hips joint: a solid elliptic frustum,
 * vertical axis, from the waist down to just above the knees, its edges rounded. */
#define SKIRT_TOP 0.09      /* waist above the Hips joint */
#define SKIRT_HEM 0.45      /* hem below the Hips joint (the knees are 0.53 below) */
#define SKIRT_DZ 0.005      /* axis in front of the Hips joint */
#define SKIRT_ROUND 0.015   /* edge rounding */
static const double skirt_top_r[2] = {0.14, 0.10}, skirt_hem_r[2] = {0.31, 0.18};


/* The skirt's x/z radii at height y (clamped to the skirt). */
static void skirt_radii(const synth_prim *q, double y, double r[2])
{
    double s = (q->a[1] - y) / (q->a[1] - q->y_hem);
    s = s < 0 ? 0 : s > 1 ? 1 : s;
    for (int i = 0; i < 2; i++) r[i] = q->top[i] + s * (q->hem[i] - q->top[i]);
}

static double prim_sdf(const synth_prim *q, const double x[3])
{
    if (q->kind == SYNTH_PRIM_SKIRT) {
        /* Elliptic frustum with rounded edges: the ellipse's first-order distance estimate
         * across, the flat waist and hem planes along, combined as for a box. */
        double r[2];
        skirt_radii(q, x[1], r);
        double u = (x[0] - q->a[0]) / (r[0] - SKIRT_ROUND), w = (x[2] - q->a[2]) / (r[1] - SKIRT_ROUND);
        double k0 = sqrt(u * u + w * w);
        double k1 = sqrt(u * u / ((r[0] - SKIRT_ROUND) * (r[0] - SKIRT_ROUND)) +
                         w * w / ((r[1] - SKIRT_ROUND) * (r[1] - SKIRT_ROUND)));
        double across = k1 > 1e-12 ? k0 * (k0 - 1) / k1 : -(fmin(r[0], r[1]) - SKIRT_ROUND);
        double along = fmax(x[1] - (q->a[1] - SKIRT_ROUND), (q->y_hem + SKIRT_ROUND) - x[1]);
        double out = hypot(fmax(across, 0), fmax(along, 0));
        return out + fmin(fmax(across, along), 0) - SKIRT_ROUND;
    }
    if (q->kind == SYNTH_PRIM_CONE) {
        double ba[3], pa[3], bb = 0, pb = 0;
        for (int i = 0; i < 3; i++) {
            ba[i] = q->b[i] - q->a[i];
            pa[i] = x[i] - q->a[i];
            bb += ba[i] * ba[i];
            pb += pa[i] * ba[i];
        }
        double h = bb > 0 ? pb / bb : 0;
        h = h < 0 ? 0 : h > 1 ? 1 : h;
        double d2 = 0;
        for (int i = 0; i < 3; i++) {
            double e = pa[i] - h * ba[i];
            d2 += e * e;
        }
        return sqrt(d2) - (q->ra + h * (q->rb - q->ra));
    }
    /* Ellipsoid: the usual first-order distance estimate k0 (k0 - 1) / k1. */
    double k0 = 0, k1 = 0;
    for (int i = 0; i < 3; i++) {
        double u = (x[i] - q->a[i]) / q->r[i];
        k0 += u * u;
        k1 += u * u / (q->r[i] * q->r[i]);
    }
    k0 = sqrt(k0);
    k1 = sqrt(k1);
    if (k1 < 1e-12) return -fmin(q->r[0], fmin(q->r[1], q->r[2]));
    return k0 * (k0 - 1) / k1;
}

static double smin(double a, double b, double k)
{
    double h = fmax(k - fabs(a - b), 0) / k;
    return fmin(a, b) - h * h * k * 0.25;
}

static double body_sdf(const synth_body *bd, const double x[3])
{
    double d = prim_sdf(&bd->p[0], x);
    for (int i = 1; i < bd->n; i++) d = smin(d, prim_sdf(&bd->p[i], x), bd->blend);
    return d;
}

void synth_body_cone(synth_body *bd, int joint, const float *a, const float *b, double ra, double rb)
{
    SYNTH_ASSERT(bd->n < SYNTH_MAX_PRIMS);
    synth_prim *q = &bd->p[bd->n++];
    memset(q, 0, sizeof *q);
    q->kind = SYNTH_PRIM_CONE;
    q->joint = joint;
    for (int i = 0; i < 3; i++) {
        q->a[i] = a[i];
        q->b[i] = b[i];
    }
    q->ra = ra;
    q->rb = rb;
}

void synth_body_ellipsoid(synth_body *bd, int joint, const double c[3], double rx, double ry, double rz)
{
    SYNTH_ASSERT(bd->n < SYNTH_MAX_PRIMS);
    synth_prim *q = &bd->p[bd->n++];
    memset(q, 0, sizeof *q);
    q->kind = SYNTH_PRIM_ELLIPSOID;
    q->joint = joint;
    for (int i = 0; i < 3; i++) q->a[i] = c[i];
    q->r[0] = rx;
    q->r[1] = ry;
    q->r[2] = rz;
}

/* Point between joint positions: a + s (b - a). */
static void lerp3(double out[3], const float *a, const float *b, double s)
{
    for (int i = 0; i < 3; i++) out[i] = a[i] + s * (b[i] - a[i]);
}

static void add_skirt(synth_body *bd, const float *hips)
{
    SYNTH_ASSERT(bd->n < SYNTH_MAX_PRIMS);
    synth_prim *q = &bd->p[bd->n++];
    memset(q, 0, sizeof *q);
    q->kind = SYNTH_PRIM_SKIRT;
    q->joint = J_HIPS;
    q->a[0] = hips[0];
    q->a[1] = hips[1] + SKIRT_TOP;
    q->a[2] = hips[2] + SKIRT_DZ;
    q->y_hem = hips[1] - SKIRT_HEM;
    for (int i = 0; i < 2; i++) {
        q->top[i] = skirt_top_r[i];
        q->hem[i] = skirt_hem_r[i];
    }
}

/* The body parts, from the rest joint positions P [J, 3] and End Sites E [J, 3]; the
 * skirt, when asked for, is the last part. */
static void body_build(synth_body *bd, const float *P, const float *E, double blend, int skirt)
{
    memset(bd, 0, sizeof *bd);
    bd->blend = blend;
#define JP(j) (P + 3 * (j))
#define JE(j) (E + 3 * (j))
    double c[3];
    lerp3(c, JP(J_HIPS), JP(J_HIPS), 0);
    c[2] -= 0.01;
    synth_body_ellipsoid(bd, J_HIPS, c, 0.14, 0.10, 0.10);
    lerp3(c, JP(J_HIPS), JP(J_SPINE), 0.5);
    synth_body_ellipsoid(bd, J_LOWERBACK, c, 0.135, 0.10, 0.095);
    lerp3(c, JP(J_SPINE), JP(J_SPINE1), 0.5);
    synth_body_ellipsoid(bd, J_SPINE, c, 0.145, 0.11, 0.10);
    lerp3(c, JP(J_SPINE1), JP(J_SPINE1), 0);
    c[1] += 0.02;
    synth_body_ellipsoid(bd, J_SPINE1, c, 0.16, 0.12, 0.105);
    synth_body_cone(bd, J_NECK, JP(J_SPINE1), JP(J_NECK1), 0.05, 0.045);
    synth_body_cone(bd, J_NECK1, JP(J_NECK1), JP(J_HEAD), 0.045, 0.045);
    lerp3(c, JP(J_HEAD), JE(J_HEAD), 0.55);
    synth_body_ellipsoid(bd, J_HEAD, c, 0.08, 0.11, 0.095);
    for (int side = 0; side < 2; side++) {
        int o = side ? J_RHIPJOINT - J_LHIPJOINT : 0;    /* leg joints */
        int a = side ? J_RIGHTSHOULDER - J_LEFTSHOULDER : 0; /* arm joints */
        synth_body_cone(bd, J_LHIPJOINT + o, JP(J_HIPS), JP(J_LEFTUPLEG + o), 0.09, 0.085);
        synth_body_cone(bd, J_LEFTUPLEG + o, JP(J_LEFTUPLEG + o), JP(J_LEFTLEG + o), 0.08, 0.05);
        synth_body_cone(bd, J_LEFTLEG + o, JP(J_LEFTLEG + o), JP(J_LEFTFOOT + o), 0.05, 0.038);
        synth_body_cone(bd, J_LEFTFOOT + o, JP(J_LEFTFOOT + o), JP(J_LEFTTOEBASE + o), 0.038, 0.033);
        synth_body_cone(bd, J_LEFTTOEBASE + o, JP(J_LEFTTOEBASE + o), JE(J_LEFTTOEBASE + o), 0.033, 0.026);
        float sh[3] = {JP(J_SPINE1)[0], JP(J_SPINE1)[1] + 0.06f, JP(J_SPINE1)[2]};
        synth_body_cone(bd, J_LEFTSHOULDER + a, sh, JP(J_LEFTARM + a), 0.06, 0.05);
        synth_body_cone(bd, J_LEFTARM + a, JP(J_LEFTARM + a), JP(J_LEFTFOREARM + a), 0.045, 0.036);
        synth_body_cone(bd, J_LEFTFOREARM + a, JP(J_LEFTFOREARM + a), JP(J_LEFTHAND + a), 0.035, 0.027);
        lerp3(c, JP(J_LEFTHAND + a), JP(J_LFINGERS + a), 0.6);
        synth_body_ellipsoid(bd, J_LEFTHAND + a, c, 0.045, 0.02, 0.038);
        synth_body_cone(bd, J_LFINGERS + a, JP(J_LFINGERS + a), JE(J_LFINGERS + a), 0.021, 0.017);
    }
    if (skirt) add_skirt(bd, JP(J_HIPS));
#undef JP
#undef JE
}

/* Lowest point of the body (the soles), over the cone ends. */
static double body_bottom(const synth_body *bd)
{
    double lo = DBL_MAX;
    for (int i = 0; i < bd->n; i++) {
        const synth_prim *q = &bd->p[i];
        if (q->kind == SYNTH_PRIM_CONE)
            lo = fmin(lo, fmin(q->a[1] - q->ra, q->b[1] - q->rb));
        else if (q->kind == SYNTH_PRIM_SKIRT)
            lo = fmin(lo, q->y_hem);
        else
            lo = fmin(lo, q->a[1] - q->r[1]);
    }
    return lo;
}

static void body_bounds(const synth_body *bd, double lo[3], double hi[3])
{
    for (int i = 0; i < 3; i++) {
        lo[i] = DBL_MAX;
        hi[i] = -DBL_MAX;
    }
    for (int k = 0; k < bd->n; k++) {
        const synth_prim *q = &bd->p[k];
        if (q->kind == SYNTH_PRIM_SKIRT) {
            for (int i = 0; i < 3; i += 2) {
                lo[i] = fmin(lo[i], q->a[i] - q->hem[i / 2]);
                hi[i] = fmax(hi[i], q->a[i] + q->hem[i / 2]);
            }
            lo[1] = fmin(lo[1], q->y_hem);
            hi[1] = fmax(hi[1], q->a[1]);
            continue;
        }
        for (int i = 0; i < 3; i++) {
            double r = q->kind == SYNTH_PRIM_CONE ? fmax(q->ra, q->rb) : q->r[i];
            double a = q->a[i], b = q->kind == SYNTH_PRIM_CONE ? q->b[i] : q->a[i];
            lo[i] = fmin(lo[i], fmin(a, b) - r);
            hi[i] = fmax(hi[i], fmax(a, b) + r);
        }
    }
}

static int body_eval(void *ctx, const float *points, int n, float *values)
{
    const synth_body *bd = ctx;
    for (int i = 0; i < n; i++) {
        double x[3] = {points[3 * i], points[3 * i + 1], points[3 * i + 2]};
        values[i] = (float)-body_sdf(bd, x); /* inside = positive */
    }
    return 0;
}

/* End Site (or first child) of each joint, the far end of its bone: E [J, 3]. */
static void joint_ends(float *E, const ins_io_skeleton *sk)
{
    for (int j = 0; j < J_COUNT; j++) {
        const float *G = sk->rest_global + 12 * j;
        for (int i = 0; i < 3; i++) {
            double s = G[4 * i + 3];
            for (int k = 0; k < 3; k++) s += G[4 * i + k] * cmu_ends[j][k] * CMU_TO_METRES;
            E[3 * j + i] = (float)s;
        }
    }
}

/* Skin weights: each joint's distance d_j to its parts, w_j = exp(-(d_j - min d) / falloff),
 * the 4 largest kept and normalised. */
static void skin_weights(uint16_t *joints, float *weights, const synth_body *bd, int J,
                         const float *verts, size_t V, double falloff)
{
    SYNTH_ASSERT(J <= INS_MAX_BONES);
    for (size_t v = 0; v < V; v++) {
        double x[3] = {verts[3 * v], verts[3 * v + 1], verts[3 * v + 2]};
        double d[INS_MAX_BONES];
        for (int j = 0; j < J; j++) d[j] = DBL_MAX;
        double dmin = DBL_MAX;
        for (int k = 0; k < bd->n; k++) {
            double s = prim_sdf(&bd->p[k], x);
            int j = bd->p[k].joint;
            if (s < d[j]) d[j] = s;
            if (s < dmin) dmin = s;
        }
        int best[INS_SYNTH_MAX_INFLUENCES];
        double w[INS_SYNTH_MAX_INFLUENCES];
        for (int k = 0; k < INS_SYNTH_MAX_INFLUENCES; k++) {
            best[k] = 0;
            w[k] = -1;
        }
        for (int j = 0; j < J; j++) {
            if (d[j] == DBL_MAX) continue;
            double wj = exp(-(d[j] - dmin) / falloff);
            int k = INS_SYNTH_MAX_INFLUENCES;
            while (k > 0 && wj > w[k - 1]) k--;
            if (k == INS_SYNTH_MAX_INFLUENCES) continue;
            for (int m = INS_SYNTH_MAX_INFLUENCES - 1; m > k; m--) {
                w[m] = w[m - 1];
                best[m] = best[m - 1];
            }
            w[k] = wj;
            best[k] = j;
        }
        double sum = 0;
        for (int k = 0; k < INS_SYNTH_MAX_INFLUENCES; k++) {
            if (w[k] < 1e-4 * w[0]) w[k] = 0; /* negligible influences dropped */
            sum += w[k];
        }
        for (int k = 0; k < INS_SYNTH_MAX_INFLUENCES; k++) {
            joints[4 * v + k] = (uint16_t)(w[k] > 0 ? best[k] : best[0]);
            weights[4 * v + k] = (float)(w[k] / sum);
        }
    }
}

/* ---------------------------------------------------------------- skirt */

#define CLOTH_MEMBER 0.03 /* a vertex this much nearer another part than the skirt: c = 0 */
#define CLOTH_RAMP 0.6    /* c rises from the waist over this fraction of the skirt's length */
#define CLOTH_FOLLOW 0.6  /* how far the hem's follow point goes toward the thighs' motion */
#define CLOTH_GRAVITY 0.5 /* how far the hanging direction turns from the followed one to -Y */
#define CLOTH_NEAR 0.06   /* within this of a thigh's surface, cloth goes with the thigh */

/* The skirt's per-vertex data (README.md "Skirt"): cloth weight, waist anchor, follow
 * amounts toward each thigh, and the thighs' rest capsules for the push-out. */
static ins_status skirt_setup(ins_synth_skirt *sk, const synth_body *bd, const float *verts, size_t V)
{
    const synth_prim *q = &bd->p[bd->n - 1];
    SYNTH_ASSERT(q->kind == SYNTH_PRIM_SKIRT);
    sk->weight = malloc(V * sizeof *sk->weight);
    sk->anchor = malloc(3 * V * sizeof *sk->anchor);
    sk->follow = malloc(3 * V * sizeof *sk->follow);
    if (!sk->weight || !sk->anchor || !sk->follow) return ins_fail(INS_ERR_NOMEM, "out of memory");
    sk->pelvis = J_HIPS;
    sk->thigh[0] = J_LEFTUPLEG;
    sk->thigh[1] = J_RIGHTUPLEG;
    for (int k = 0; k < bd->n; k++) {
        const synth_prim *t = &bd->p[k];
        int side = t->joint == J_LEFTUPLEG ? 0 : t->joint == J_RIGHTUPLEG ? 1 : -1;
        if (side < 0) continue;
        for (int i = 0; i < 3; i++) {
            sk->leg[side][i] = (float)t->a[i];
            sk->leg[side][3 + i] = (float)t->b[i];
        }
        sk->leg[side][6] = (float)t->ra;
        sk->leg[side][7] = (float)t->rb;
    }
    double len = q->a[1] - q->y_hem;
    for (size_t v = 0; v < V; v++) {
        double x[3] = {verts[3 * v], verts[3 * v + 1], verts[3 * v + 2]};
        double ds = prim_sdf(q, x), dmin = ds;
        for (int k = 0; k < bd->n - 1; k++) dmin = fmin(dmin, prim_sdf(&bd->p[k], x));
        double member = 1 - synth_smoothstep01((ds - dmin) / CLOTH_MEMBER);
        double down = synth_smoothstep01((q->a[1] - x[1]) / (CLOTH_RAMP * len));
        sk->weight[v] = (float)(member * down);
        /* Anchor: the point straight up on the waist ellipse's scaled copy. */
        double r[2], y = fmin(fmax(x[1], q->y_hem), q->a[1]);
        skirt_radii(q, y, r);
        double dx = x[0] - q->a[0], dz = x[2] - q->a[2];
        sk->anchor[3 * v] = (float)(q->a[0] + dx * q->top[0] / r[0]);
        sk->anchor[3 * v + 1] = (float)q->a[1];
        sk->anchor[3 * v + 2] = (float)(q->a[2] + dz * q->top[1] / r[1]);
        double left = synth_smoothstep01(0.5 + dx / q->hem[0]); /* +X is the character's left */
        double s = CLOTH_FOLLOW * synth_smoothstep01((q->a[1] - x[1]) / len), g = CLOTH_GRAVITY, f[2];
        f[0] = s * left;
        f[1] = s * (1 - left);
        /* Near a thigh (where the legs leave the hem) the cloth goes with that thigh. */
        for (int k = 0; k < bd->n - 1; k++) {
            int side = bd->p[k].joint == J_LEFTUPLEG ? 0 : bd->p[k].joint == J_RIGHTUPLEG ? 1 : -1;
            if (side < 0) continue;
            double near = 1 - synth_smoothstep01(prim_sdf(&bd->p[k], x) / CLOTH_NEAR);
            f[side] += near * (1 - f[side]);
            f[1 - side] *= 1 - near;
            g *= 1 - near;
        }
        sk->follow[3 * v] = (float)f[0];
        sk->follow[3 * v + 1] = (float)f[1];
        sk->follow[3 * v + 2] = (float)g;
    }
    return INS_OK;
}

/* ---------------------------------------------------------------- UVs */

/* Short labels of the parts' tiles, by owning joint (the skirt's is "SKIRT"). */
static const char *const part_labels[J_COUNT] = {
    [J_HIPS] = "PELVIS", [J_LOWERBACK] = "BELLY", [J_SPINE] = "WAIST", [J_SPINE1] = "CHEST",
    [J_NECK] = "NECK", [J_NECK1] = "NECK1", [J_HEAD] = "HEAD",
    [J_LHIPJOINT] = "LHIP", [J_LEFTUPLEG] = "LTHIGH", [J_LEFTLEG] = "LSHIN", [J_LEFTFOOT] = "LFOOT",
    [J_LEFTTOEBASE] = "LTOES", [J_LEFTSHOULDER] = "LSHOULD", [J_LEFTARM] = "LUPARM",
    [J_LEFTFOREARM] = "LFOREARM", [J_LEFTHAND] = "LHAND", [J_LFINGERS] = "LFINGERS",
    [J_RHIPJOINT] = "RHIP", [J_RIGHTUPLEG] = "RTHIGH", [J_RIGHTLEG] = "RSHIN", [J_RIGHTFOOT] = "RFOOT",
    [J_RIGHTTOEBASE] = "RTOES", [J_RIGHTSHOULDER] = "RSHOULD", [J_RIGHTARM] = "RUPARM",
    [J_RIGHTFOREARM] = "RFOREARM", [J_RIGHTHAND] = "RHAND", [J_RFINGERS] = "RFINGERS",
};

#define TILE_COLS 7 /* the procedural character's texture: 7 x 4 tiles */
#define TILE_ROWS 4
#define TILE_PX 160
#define TILE_INSET 0.06 /* margin of each tile left out of its part's projection */

/* (u, v) in [0, 1]^2 of point x on part q: spherical about the centre for ellipsoids,
 * cylindrical about the axis for cones (v along it, caps included) and the skirt. */
static void part_uv(const synth_prim *q, const double x[3], double uv[2])
{
    if (q->kind == SYNTH_PRIM_ELLIPSOID) {
        double d[3], n = 0;
        for (int i = 0; i < 3; i++) {
            d[i] = (x[i] - q->a[i]) / q->r[i];
            n += d[i] * d[i];
        }
        n = sqrt(n);
        uv[0] = atan2(d[0], d[2]) / (2 * M_PI) + 0.5;
        uv[1] = n > 1e-12 ? acos(fmax(-1, fmin(1, d[1] / n))) / M_PI : 0.5;
        return;
    }
    if (q->kind == SYNTH_PRIM_SKIRT) {
        uv[0] = atan2(x[0] - q->a[0], x[2] - q->a[2]) / (2 * M_PI) + 0.5;
        uv[1] = (q->a[1] - x[1]) / (q->a[1] - q->y_hem);
        return;
    }
    double e[3], len = 0;
    for (int i = 0; i < 3; i++) {
        e[i] = q->b[i] - q->a[i];
        len += e[i] * e[i];
    }
    len = sqrt(len);
    for (int i = 0; i < 3; i++) e[i] /= len;
    double ref[3] = {0, 0, 1};
    if (fabs(e[2]) > 0.9) {
        ref[1] = 1;
        ref[2] = 0;
    }
    double re = ref[0] * e[0] + ref[1] * e[1] + ref[2] * e[2], e1[3], e2[3], n1 = 0;
    for (int i = 0; i < 3; i++) {
        e1[i] = ref[i] - re * e[i];
        n1 += e1[i] * e1[i];
    }
    n1 = sqrt(n1);
    for (int i = 0; i < 3; i++) e1[i] /= n1;
    e2[0] = e[1] * e1[2] - e[2] * e1[1];
    e2[1] = e[2] * e1[0] - e[0] * e1[2];
    e2[2] = e[0] * e1[1] - e[1] * e1[0];
    double p[3] = {x[0] - q->a[0], x[1] - q->a[1], x[2] - q->a[2]};
    double t = p[0] * e[0] + p[1] * e[1] + p[2] * e[2];
    double c1 = p[0] * e1[0] + p[1] * e1[1] + p[2] * e1[2];
    double c2 = p[0] * e2[0] + p[1] * e2[1] + p[2] * e2[2];
    uv[0] = atan2(c2, c1) / (2 * M_PI) + 0.5;
    uv[1] = (t + q->ra) / (len + q->ra + q->rb);
}

/* Each vertex's UV in the tile of its nearest part; the labelled texture. */
static ins_status body_uvs(ins_synth_character *c, const synth_body *bd, const synth_body_options *o)
{
    int cols = o->tile_cols, rows = o->tile_rows;
    SYNTH_ASSERT(bd->n <= cols * rows && bd->n <= SYNTH_MAX_PRIMS);
    size_t V = c->mesh.num_vertices;
    if (!(c->mesh.uvs = malloc(2 * V * sizeof *c->mesh.uvs))) return ins_fail(INS_ERR_NOMEM, "out of memory");
    for (size_t v = 0; v < V; v++) {
        const float *p = c->mesh.positions + 3 * v;
        double x[3] = {p[0], p[1], p[2]}, best = DBL_MAX, uv[2];
        int part = 0;
        for (int k = 0; k < bd->n; k++) {
            double d = prim_sdf(&bd->p[k], x);
            if (d < best) {
                best = d;
                part = k;
            }
        }
        part_uv(&bd->p[part], x, uv);
        for (int i = 0; i < 2; i++) {
            double t = fmin(fmax(uv[i], 0), 1);
            int cell = i == 0 ? part % cols : part / cols, n = i == 0 ? cols : rows;
            c->mesh.uvs[2 * v + i] = (float)((cell + TILE_INSET + (1 - 2 * TILE_INSET) * t) / n);
        }
    }
    const char *labels[SYNTH_MAX_PRIMS];
    for (int k = 0; k < bd->n; k++)
        labels[k] = bd->p[k].kind == SYNTH_PRIM_SKIRT ? "SKIRT" : o->part_labels[bd->p[k].joint];
    return synth_texture_paint(&c->texture, cols, rows, TILE_PX, labels, bd->n);
}

void ins_synth_character_free(ins_synth_character *c)
{
    SYNTH_ASSERT(c);
    ins_io_skeleton_free(&c->skeleton);
    ins_io_mesh_free(&c->mesh);
    free(c->joints);
    free(c->weights);
    free(c->skirt.weight);
    free(c->skirt.anchor);
    free(c->skirt.follow);
    ins_io_image8_free(&c->texture);
    memset(c, 0, sizeof *c);
}

void ins_synth_weights_dense(float *out, const ins_synth_character *c)
{
    SYNTH_ASSERT(out && c);
    int J = c->skeleton.num_joints;
    memset(out, 0, c->mesh.num_vertices * J * sizeof *out);
    for (size_t v = 0; v < c->mesh.num_vertices; v++)
        for (int k = 0; k < INS_SYNTH_MAX_INFLUENCES; k++)
            out[v * J + c->joints[4 * v + k]] += c->weights[4 * v + k];
}

ins_status synth_options_resolve(ins_synth_procedural_options *o, const ins_synth_procedural_options *opt,
                                 int default_cells, const char *what)
{
    memset(o, 0, sizeof *o);
    if (opt) *o = *opt;
    if (o->cells == 0) o->cells = default_cells;
    if (o->blend == 0) o->blend = 0.03f;
    if (o->falloff == 0) o->falloff = 0.015f;
    if (o->cells < 16 || o->cells > 512)
        return ins_fail(INS_ERR_INVALID, "%s: cells must be 16 to 512, not %d", what, o->cells);
    if (!(o->blend > 0 && o->blend < 0.2f) || !(o->falloff > 0 && o->falloff < 1))
        return ins_fail(INS_ERR_INVALID, "%s: blend must be in (0, 0.2) m and falloff in (0, 1) m", what);
    return INS_OK;
}

ins_status synth_character_from_body(ins_synth_character *out, const synth_body *bd,
                                     const synth_body_options *o)
{
    SYNTH_ASSERT(out && bd && o && out->skeleton.num_joints > 0);
    double lo[3], hi[3];
    body_bounds(bd, lo, hi);
    double h = (hi[1] - lo[1]) / o->cells;
    ins_mc_grid grid;
    for (int i = 0; i < 3; i++) {
        grid.origin[i] = (float)(lo[i] - 2.5 * h);
        grid.spacing[i] = (float)h;
        grid.dims[i] = (int)ceil((hi[i] - lo[i]) / h) + 6;
    }
    ins_mc_options mo = {0};
    mo.n_threads = o->n_threads;
    mo.refine_steps = 4;
    ins_mc_mesh mesh = {0};
    ins_mc_status ms = ins_mc_mesh_field(&mesh, body_eval, (void *)bd, &grid, &mo, NULL);
    if (ms) {
        ins_synth_character_free(out);
        return ins_fail(ms == INS_MC_ERR_NOMEM ? INS_ERR_NOMEM : INS_ERR_NUMERIC,
                        "%s: meshing failed: %s", o->what, ins_mc_last_error());
    }
    ins_mc_edge_report rep;
    int64_t comps = 0;
    if (ins_mc_check_watertight(&rep, mesh.triangles, mesh.n_triangles, mesh.n_vertices) ||
        ins_mc_count_components(&comps, mesh.triangles, mesh.n_triangles, mesh.n_vertices) ||
        !rep.watertight || comps != 1) {
        ins_mc_mesh_free(&mesh);
        ins_synth_character_free(out);
        return ins_fail(INS_ERR_NUMERIC, "%s: the body mesh is not one watertight piece "
                        "(%lld components); try another --cells", o->what, (long long)comps);
    }
    /* Move the mesher's arrays into the io mesh (both malloc'd). */
    out->mesh.positions = mesh.vertices;
    out->mesh.faces = mesh.triangles;
    out->mesh.num_vertices = mesh.n_vertices;
    out->mesh.num_faces = mesh.n_triangles;
    size_t V = mesh.n_vertices;
    out->joints = malloc(V * 4 * sizeof *out->joints);
    out->weights = malloc(V * 4 * sizeof *out->weights);
    if (!out->joints || !out->weights) {
        ins_synth_character_free(out);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    skin_weights(out->joints, out->weights, bd, out->skeleton.num_joints, out->mesh.positions, V, o->falloff);
    ins_status s = body_uvs(out, bd, o);
    if (s) {
        ins_synth_character_free(out);
        return s;
    }
    float ylo = FLT_MAX, yhi = -FLT_MAX;
    for (size_t v = 0; v < V; v++) {
        ylo = fminf(ylo, out->mesh.positions[3 * v + 1]);
        yhi = fmaxf(yhi, out->mesh.positions[3 * v + 1]);
    }
    out->height = yhi - ylo;
    return INS_OK;
}

ins_status ins_synth_character_procedural(ins_synth_character *out,
                                          const ins_synth_procedural_options *opt)
{
    SYNTH_ASSERT(out);
    memset(out, 0, sizeof *out);
    ins_synth_procedural_options o;
    ins_status s = synth_options_resolve(&o, opt, 112, "procedural character");
    if (s) return s;
    if (o.cloth != INS_SYNTH_CLOTH_NONE && o.cloth != INS_SYNTH_CLOTH_SKIRT)
        return ins_fail(INS_ERR_INVALID, "procedural character: unknown cloth %d", (int)o.cloth);

    /* Build with the root at 0, then lift it so that the soles touch y = 0. */
    s = skeleton_make(&out->skeleton, 0);
    if (s) return s;
    float E[3 * J_COUNT];
    synth_body bd;
    joint_ends(E, &out->skeleton);
    body_build(&bd, out->skeleton.rest_joints, E, o.blend, 0);
    double lift = -body_bottom(&bd);
    ins_io_skeleton_free(&out->skeleton);
    if ((s = skeleton_make(&out->skeleton, lift))) return s;
    joint_ends(E, &out->skeleton);
    body_build(&bd, out->skeleton.rest_joints, E, o.blend, o.cloth == INS_SYNTH_CLOTH_SKIRT);

    synth_body_options bo = {.what = "procedural character", .cells = o.cells, .falloff = o.falloff,
                             .n_threads = o.n_threads, .part_labels = part_labels,
                             .tile_cols = TILE_COLS, .tile_rows = TILE_ROWS};
    if ((s = synth_character_from_body(out, &bd, &bo))) return s;
    if (o.cloth == INS_SYNTH_CLOTH_SKIRT &&
        (s = skirt_setup(&out->skirt, &bd, out->mesh.positions, out->mesh.num_vertices))) {
        ins_synth_character_free(out);
        return s;
    }
    return INS_OK;
}
