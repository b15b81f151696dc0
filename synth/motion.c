/* Motions for the CMU skeleton: procedural cycles, seeded random poses, and BVH clips
 * mapped onto the skeleton by joint name. See README.md for the definitions. */
#include "synth_impl.h"

#include <math.h>
#include <string.h>
#include <unistd.h>

typedef enum { MOTION_WALK, MOTION_SQUAT, MOTION_ARMS, MOTION_TWIST, MOTION_KICK, MOTION_RANDOM } motion_kind;

static const struct {
    const char *name;
    motion_kind kind;
} motion_names[] = {
    {"walk", MOTION_WALK}, {"squat", MOTION_SQUAT}, {"arms", MOTION_ARMS},
    {"twist", MOTION_TWIST}, {"kick", MOTION_KICK}, {"random", MOTION_RANDOM},
};

/* Euler angles in degrees per CMU joint; a joint's rotation is Rx(x) Ry(y) Rz(z). */
typedef double pose_angles[J_COUNT][3];

static void rot_xyz(double out[12], const double a[3])
{
    double rx[12], ry[12], rz[12];
    synth_mat_euler(rx, a[0], 0, 0);
    synth_mat_euler(ry, 0, a[1], 0);
    synth_mat_euler(rz, 0, 0, a[2]);
    synth_mat_mul(out, rx, ry);
    synth_mat_mul(out, out, rz);
}

/* Local transform L [3, 4] turned by Rx Ry Rz of `a` (degrees) after its own rotation:
 * R_rest R, the offset kept. */
static void turn_local(float *L, const double a[3])
{
    double R[12], rest[12];
    rot_xyz(R, a);
    synth_mat_from_float(rest, L);
    synth_mat_mul(R, rest, R);
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) L[4 * i + k] = (float)R[4 * i + k];
}

/* Arms hang `down` degrees below the T-pose, swing forward by `fwd` (left, right), elbows
 * bend by `elbow` (both). */
static void arms_pose(pose_angles a, double down, double fwd_l, double fwd_r, double elbow)
{
    a[J_LEFTARM][2] = -down;
    a[J_RIGHTARM][2] = down;
    a[J_LEFTARM][0] = -fwd_l;
    a[J_RIGHTARM][0] = -fwd_r;
    a[J_LEFTFOREARM][1] = -elbow;
    a[J_RIGHTFOREARM][1] = elbow;
}

static void cycle_pose(pose_angles a, motion_kind kind, double phi)
{
    memset(a, 0, sizeof(pose_angles));
    double s = sin(phi), c = cos(phi), u = (1 - c) / 2; /* u: 0 -> 1 -> 0 */
    switch (kind) {
    case MOTION_WALK:
        a[J_LEFTUPLEG][0] = -25 * s;
        a[J_RIGHTUPLEG][0] = 25 * s;
        a[J_LEFTLEG][0] = 5 + 22 * (1 + cos(phi - 0.6));
        a[J_RIGHTLEG][0] = 5 + 22 * (1 - cos(phi - 0.6));
        a[J_LEFTFOOT][0] = -8 * s;
        a[J_RIGHTFOOT][0] = 8 * s;
        arms_pose(a, 75, -20 * s, 20 * s, 15);
        a[J_SPINE][1] = 6 * s;
        a[J_HIPS][1] = -6 * s;
        break;
    case MOTION_SQUAT:
        a[J_LEFTUPLEG][0] = a[J_RIGHTUPLEG][0] = -95 * u;
        a[J_LEFTLEG][0] = a[J_RIGHTLEG][0] = 115 * u;
        a[J_LEFTFOOT][0] = a[J_RIGHTFOOT][0] = -20 * u;
        a[J_LOWERBACK][0] = 20 * u;
        a[J_SPINE][0] = 10 * u;
        arms_pose(a, 70 - 10 * u, 80 * u, 80 * u, 10);
        break;
    case MOTION_ARMS:
        arms_pose(a, 70 - 110 * u, 30 * s, -30 * s, 45 * (1 - cos(2 * phi)) / 2);
        a[J_LEFTHAND][2] = -20 * s;
        a[J_RIGHTHAND][2] = 20 * s;
        break;
    case MOTION_TWIST:
        a[J_LOWERBACK][1] = 15 * s;
        a[J_SPINE][1] = 15 * s;
        a[J_SPINE1][1] = 10 * s;
        a[J_NECK1][1] = 10 * s;
        a[J_HEAD][1] = 10 * s;
        arms_pose(a, 45, 10 * s, -10 * s, 30);
        break;
    case MOTION_KICK:
        a[J_RIGHTUPLEG][0] = -75 * u;
        a[J_RIGHTLEG][0] = 240 * u * (1 - u) * (1 - u) + 5;
        a[J_RIGHTFOOT][0] = -15 * u;
        a[J_LEFTLEG][0] = 8 * u;
        a[J_LOWERBACK][0] = -10 * u;
        arms_pose(a, 60, -25 * u, 25 * u, 20);
        break;
    case MOTION_RANDOM:
        break;
    }
}

/* splitmix64, for the random motion. */
static uint64_t rng_next(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double rng_uniform(uint64_t *state, double lo, double hi)
{
    return lo + (hi - lo) * ((rng_next(state) >> 11) * (1.0 / 9007199254740992.0));
}

/* Rough joint limits (degrees): {x lo, x hi, y lo, y hi, z lo, z hi}, for the left side
 * and the spine; the right side mirrors y and z. */
static const double joint_limits[J_COUNT][6] = {
    [J_HIPS] = {-15, 15, -30, 30, -8, 8},
    [J_LEFTUPLEG] = {-70, 20, -20, 20, -10, 30},
    [J_LEFTLEG] = {0, 90, 0, 0, 0, 0},
    [J_LEFTFOOT] = {-20, 20, -10, 10, 0, 0},
    [J_LEFTTOEBASE] = {-15, 15, 0, 0, 0, 0},
    [J_LOWERBACK] = {-10, 20, -15, 15, -10, 10},
    [J_SPINE] = {-10, 20, -15, 15, -10, 10},
    [J_SPINE1] = {-5, 10, -10, 10, -5, 5},
    [J_NECK] = {-10, 10, -15, 15, -5, 5},
    [J_NECK1] = {-10, 15, -20, 20, -5, 5},
    [J_HEAD] = {-15, 15, -20, 20, -10, 10},
    [J_LEFTSHOULDER] = {0, 0, -10, 10, -10, 10},
    [J_LEFTARM] = {-60, 60, -30, 30, -80, 40},
    [J_LEFTFOREARM] = {0, 0, -100, 0, 0, 0},
    [J_LEFTHAND] = {-20, 20, 0, 0, -30, 30},
    [J_LFINGERS] = {0, 0, 0, 0, -30, 0},
};

static int mirror_of(int j)
{
    if (j >= J_RHIPJOINT && j <= J_RIGHTTOEBASE) return j - (J_RHIPJOINT - J_LHIPJOINT);
    if (j >= J_RIGHTSHOULDER && j <= J_RTHUMB) return j - (J_RIGHTSHOULDER - J_LEFTSHOULDER);
    return -1;
}

static void random_pose(pose_angles a, uint64_t *state)
{
    for (int j = 0; j < J_COUNT; j++) {
        int m = mirror_of(j);
        const double *lim = joint_limits[m >= 0 ? m : j];
        for (int i = 0; i < 3; i++) {
            double lo = lim[2 * i], hi = lim[2 * i + 1];
            if (m >= 0 && i > 0) {
                double t = lo;
                lo = -hi;
                hi = -t;
            }
            a[j][i] = lo == hi ? lo : rng_uniform(state, lo, hi);
        }
    }
}

/* Index of each CMU joint in `sk`, or a failure naming the first that is missing. */
static ins_status map_cmu(int map[J_COUNT], const ins_io_skeleton *sk, const char *what)
{
    for (int j = 0; j < J_COUNT; j++) {
        map[j] = -1;
        for (int k = 0; k < sk->num_joints; k++)
            if (!strcmp(sk->names[k], synth_cmu_names[j])) map[j] = k;
        if (map[j] < 0)
            return ins_fail(INS_ERR_INVALID, "%s needs the CMU skeleton, but joint '%s' is missing",
                            what, synth_cmu_names[j]);
    }
    return INS_OK;
}

/* Writes one frame's local transforms: rotations from `a`, the skeleton's rest offsets. */
static void frame_local(float *local, const ins_io_skeleton *sk, const int map[J_COUNT],
                        pose_angles a)
{
    memcpy(local, sk->rest_local, 12 * sk->num_joints * sizeof *local);
    /* The rest rotation (identity for the procedural skeleton) is kept: R_rest R. */
    for (int j = 0; j < J_COUNT; j++) turn_local(local + 12 * map[j], a[j]);
}

/* Moves the root so the feet keep their rest height (lowest foot joint) and, when
 * `anchor` >= 0 (a foot joint), so that joint keeps its rest x and z. */
static ins_status ground_feet(float *local, const ins_io_skeleton *sk, const int map[J_COUNT],
                              int anchor, float *scratch)
{
    static const int feet[] = {J_LEFTFOOT, J_LEFTTOEBASE, J_RIGHTFOOT, J_RIGHTTOEBASE};
    if (ins_io_skeleton_globals(sk, local, scratch)) return ins_fail(INS_ERR_NOMEM, "out of memory");
    double lo = INFINITY, rest_lo = INFINITY;
    for (int i = 0; i < 4; i++) {
        lo = fmin(lo, scratch[12 * map[feet[i]] + 7]);
        rest_lo = fmin(rest_lo, sk->rest_joints[3 * map[feet[i]] + 1]);
    }
    int root = map[J_HIPS];
    local[12 * root + 7] += (float)(rest_lo - lo);
    if (anchor >= 0) {
        int f = map[anchor];
        local[12 * root + 3] += sk->rest_joints[3 * f] - scratch[12 * f + 3];
        local[12 * root + 11] += sk->rest_joints[3 * f + 2] - scratch[12 * f + 11];
    }
    return INS_OK;
}

static ins_status motion_alloc(ins_io_motion *out, int F, int J, double fps)
{
    memset(out, 0, sizeof *out);
    out->local = malloc((size_t)F * J * 12 * sizeof *out->local);
    if (!out->local) return ins_fail(INS_ERR_NOMEM, "out of memory");
    out->num_frames = F;
    out->num_joints = J;
    out->fps = fps;
    return INS_OK;
}

static ins_status motion_procedural(ins_io_motion *out, const ins_io_skeleton *sk,
                                    motion_kind kind, int F, uint64_t seed)
{
    int map[J_COUNT];
    ins_status s = map_cmu(map, sk, "a procedural motion");
    if (s) return s;
    int J = sk->num_joints;
    /* Whole cycles of 1 s, about one per 30 frames; random poses: keys every 8 frames. */
    int cycles = (int)lround(F / 30.0);
    if (cycles < 1) cycles = 1;
    double fps = kind == MOTION_RANDOM ? 30 : F / (double)cycles;
    if ((s = motion_alloc(out, F, J, fps))) return s;
    float *scratch = malloc(12 * (size_t)J * sizeof *scratch);
    pose_angles key0, key1, a;
    int nkeys = kind == MOTION_RANDOM ? F / 8 + 2 : 0;
    uint64_t state = seed ^ 0x5eed5eed5eedull;
    if (!scratch) {
        ins_io_motion_free(out);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    if (kind == MOTION_RANDOM) {
        random_pose(key0, &state);
        random_pose(key1, &state);
    }
    int key = 0;
    for (int f = 0; f < F; f++) {
        if (kind == MOTION_RANDOM) {
            while (f >= 8 * (key + 1) && key + 2 < nkeys) {
                memcpy(key0, key1, sizeof key0);
                random_pose(key1, &state);
                key++;
            }
            double t = (f - 8 * key) / 8.0;
            t = t * t * (3 - 2 * t);
            for (int j = 0; j < J_COUNT; j++)
                for (int i = 0; i < 3; i++) a[j][i] = key0[j][i] + t * (key1[j][i] - key0[j][i]);
        } else {
            cycle_pose(a, kind, 2 * M_PI * cycles * f / F);
        }
        float *local = out->local + (size_t)f * J * 12;
        frame_local(local, sk, map, a);
        int anchor = kind == MOTION_SQUAT ? J_LEFTFOOT : kind == MOTION_KICK ? J_LEFTFOOT : -1;
        if ((s = ground_feet(local, sk, map, anchor, scratch))) break;
        if (kind == MOTION_SQUAT) { /* both feet: anchor the mean of the two ankles */
            int root = map[J_HIPS];
            local[12 * root + 3] -= local[12 * root + 3] - sk->rest_local[12 * root + 3];
        }
    }
    free(scratch);
    if (s) ins_io_motion_free(out);
    return s;
}

/* Random poses for any skeleton: keys every 8 frames, each non-root joint's rotation its
 * rest rotation times Rx Ry Rz of angles uniform in +-GENERIC_RANDOM_DEG, interpolated
 * with smoothstep; the root keeps its rest transform. */
#define GENERIC_RANDOM_DEG 35.0

static void generic_key(double *angles, int J, uint64_t *state)
{
    for (int j = 0; j < 3 * J; j++) angles[j] = rng_uniform(state, -GENERIC_RANDOM_DEG, GENERIC_RANDOM_DEG);
}

static ins_status motion_random_generic(ins_io_motion *out, const ins_io_skeleton *sk, int F, uint64_t seed)
{
    int J = sk->num_joints;
    ins_status s = motion_alloc(out, F, J, 30);
    if (s) return s;
    double *key0 = malloc(3 * (size_t)J * sizeof *key0), *key1 = malloc(3 * (size_t)J * sizeof *key1);
    if (!key0 || !key1) {
        free(key0);
        free(key1);
        ins_io_motion_free(out);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    uint64_t state = seed ^ 0x5eed5eed5eedull;
    int nkeys = F / 8 + 2, key = 0;
    generic_key(key0, J, &state);
    generic_key(key1, J, &state);
    for (int f = 0; f < F; f++) {
        while (f >= 8 * (key + 1) && key + 2 < nkeys) {
            memcpy(key0, key1, 3 * (size_t)J * sizeof *key0);
            generic_key(key1, J, &state);
            key++;
        }
        double t = (f - 8 * key) / 8.0;
        t = t * t * (3 - 2 * t);
        float *local = out->local + (size_t)f * J * 12;
        memcpy(local, sk->rest_local, 12 * (size_t)J * sizeof *local);
        for (int j = 0; j < J; j++) {
            if (sk->parents[j] < 0) continue;
            double a[3];
            for (int i = 0; i < 3; i++) a[i] = key0[3 * j + i] + t * (key1[3 * j + i] - key0[3 * j + i]);
            turn_local(local + 12 * j, a);
        }
    }
    free(key0);
    free(key1);
    return INS_OK;
}

/* Whether `sk` has every CMU joint (by name). */
static int has_cmu(const ins_io_skeleton *sk)
{
    for (int j = 0; j < J_COUNT; j++) {
        int found = 0;
        for (int k = 0; k < sk->num_joints && !found; k++) found = !strcmp(sk->names[k], synth_cmu_names[j]);
        if (!found) return 0;
    }
    return 1;
}

/* Y extent from the root down to the lowest joint, in the rest pose. */
static double leg_height(const ins_io_skeleton *sk, int root)
{
    double lo = INFINITY;
    for (int j = 0; j < sk->num_joints; j++) lo = fmin(lo, sk->rest_joints[3 * j + 1]);
    return sk->rest_joints[3 * root + 1] - lo;
}

static ins_status motion_bvh(ins_io_motion *out, const ins_io_skeleton *sk, const char *path, int F)
{
    ins_io_skeleton bsk = {0};
    ins_io_motion bm = {0};
    ins_io_status is = ins_io_bvh_read(path, NULL, &bsk, &bm);
    if (is) return synth_io_fail(is);
    ins_status s = INS_OK;
    int J = sk->num_joints, map[INS_MAX_BONES];
    if (bsk.num_joints != J)
        s = ins_fail(INS_ERR_MISMATCH, "%s has %d joints, the character has %d (%s, ...): the skeletons must match",
                     path, bsk.num_joints, J, sk->names[0]);
    for (int j = 0; !s && j < J; j++) {
        map[j] = -1;
        for (int k = 0; k < bsk.num_joints; k++)
            if (!strcmp(bsk.names[k], sk->names[j])) map[j] = k;
        if (map[j] < 0) {
            s = ins_fail(INS_ERR_MISMATCH, "%s has no joint '%s' that the character has: the skeletons must match",
                         path, sk->names[j]);
            break;
        }
        int p = sk->parents[j], bp = bsk.parents[map[j]];
        const char *want = p < 0 ? "(none)" : sk->names[p], *got = bp < 0 ? "(none)" : bsk.names[bp];
        if (strcmp(want, got))
            s = ins_fail(INS_ERR_MISMATCH, "%s: joint '%s' has parent '%s', the character's has '%s'", path,
                         sk->names[j], got, want);
    }
    int M = bm.num_frames;
    if (!s && M < 1) s = ins_fail(INS_ERR_FORMAT, "%s has no frames", path);
    if (!s && F > M) s = ins_fail(INS_ERR_INVALID, "%s has %d frames; --frames must be at most that", path, M);
    double fps = M > 1 && F > 1 ? bm.fps * (F - 1) / (M - 1) : bm.fps;
    if (!s) s = motion_alloc(out, F, J, fps);
    if (!s) {
        int root = 0;
        while (sk->parents[root] >= 0) root++;
        double bh = leg_height(&bsk, map[root]), ch = leg_height(sk, root);
        double ratio = bh > 0 ? ch / bh : 1;
        double x0 = 0, z0 = 0;
        for (int f = 0; f < F; f++) {
            int src = F > 1 ? (int)lround((double)f * (M - 1) / (F - 1)) : 0;
            const float *bl = bm.local + (size_t)src * bsk.num_joints * 12;
            float *L = out->local + (size_t)f * J * 12;
            for (int j = 0; j < J; j++) {
                const float *b = bl + 12 * map[j];
                float *l = L + 12 * j;
                memcpy(l, sk->rest_local + 12 * j, 12 * sizeof *l);
                for (int i = 0; i < 3; i++)
                    for (int k = 0; k < 3; k++) l[4 * i + k] = b[4 * i + k];
                if (sk->parents[j] < 0) { /* the root follows the clip, rescaled */
                    if (f == 0) {
                        x0 = b[3] * ratio;
                        z0 = b[11] * ratio;
                    }
                    l[3] = (float)(b[3] * ratio - x0 + sk->rest_local[12 * j + 3]);
                    l[7] = (float)(b[7] * ratio);
                    l[11] = (float)(b[11] * ratio - z0 + sk->rest_local[12 * j + 11]);
                }
            }
        }
    }
    ins_io_skeleton_free(&bsk);
    ins_io_motion_free(&bm);
    return s;
}

/* "bend" or "bend:MIN:MAX" (degrees): the limb's Middle joint turns about Z and its Tip
 * joint about X, each by an angle in [MIN, MAX] (default 0 to 90). Frame f of F: the
 * middle angle lies in the f-th of F equal strata of the range (rising over the frames),
 * the tip angle in stratum perm(f) of a seeded permutation, each at a seeded uniform
 * place within its stratum: both joints cover the range, not in lockstep, and another seed
 * gives other angles in the same range. Every other joint keeps its rest transform. */
#define BEND_DEFAULT_MAX 90.0
#define BEND_LIMIT 180.0

static ins_status bend_range(const char *spec, double *lo, double *hi)
{
    *lo = 0;
    *hi = BEND_DEFAULT_MAX;
    if (!strcmp(spec, "bend")) return INS_OK;
    const char *p = spec + 5; /* after "bend:" */
    char *end;
    *lo = strtod(p, &end);
    if (end == p || *end != ':') goto bad;
    p = end + 1;
    *hi = strtod(p, &end);
    if (end == p || *end) goto bad;
    if (!(*lo >= -BEND_LIMIT && *lo <= *hi && *hi <= BEND_LIMIT)) goto bad;
    return INS_OK;
bad:
    return ins_fail(INS_ERR_INVALID, "motion '%s': expected bend or bend:MIN:MAX in degrees, "
                    "-180 <= MIN <= MAX <= 180 (bend:0:60)", spec);
}

static int joint_named(const ins_io_skeleton *sk, const char *name)
{
    for (int k = 0; k < sk->num_joints; k++)
        if (!strcmp(sk->names[k], name)) return k;
    return -1;
}

static ins_status motion_bend(ins_io_motion *out, const ins_io_skeleton *sk, const char *spec, int F,
                              uint64_t seed)
{
    double lo, hi;
    ins_status s = bend_range(spec, &lo, &hi);
    if (s) return s;
    int mid = joint_named(sk, "Middle"), tip = joint_named(sk, "Tip"), J = sk->num_joints;
    if (mid < 0 || tip < 0)
        return ins_fail(INS_ERR_INVALID, "motion '%s' needs the limb character (--character limb): "
                        "the skeleton has no joint '%s'", spec, mid < 0 ? "Middle" : "Tip");
    int *perm = malloc((size_t)F * sizeof *perm);
    if (!perm) return ins_fail(INS_ERR_NOMEM, "out of memory");
    if ((s = motion_alloc(out, F, J, 30))) {
        free(perm);
        return s;
    }
    uint64_t state = seed ^ 0xbe4dbe4dbe4dull;
    for (int f = 0; f < F; f++) perm[f] = f;
    for (int f = F - 1; f > 0; f--) { /* Fisher-Yates */
        int k = (int)(rng_next(&state) % (uint64_t)(f + 1)), t = perm[f];
        perm[f] = perm[k];
        perm[k] = t;
    }
    for (int f = 0; f < F; f++) {
        double a = lo + (hi - lo) * (f + rng_uniform(&state, 0, 1)) / F;
        double b = lo + (hi - lo) * (perm[f] + rng_uniform(&state, 0, 1)) / F;
        float *local = out->local + (size_t)f * J * 12;
        memcpy(local, sk->rest_local, 12 * (size_t)J * sizeof *local);
        const double turn_mid[3] = {0, 0, a}, turn_tip[3] = {b, 0, 0};
        turn_local(local + 12 * mid, turn_mid);
        turn_local(local + 12 * tip, turn_tip);
    }
    free(perm);
    return INS_OK;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    if (n < m) return 0;
    for (size_t i = 0; i < m; i++) {
        char c = s[n - m + i];
        if (c >= 'A' && c <= 'Z') c = (char)(c - 'A' + 'a');
        if (c != suffix[i]) return 0;
    }
    return 1;
}

static ins_status motion_one(ins_io_motion *out, const ins_io_skeleton *skeleton,
                             const char *spec, int num_frames, uint64_t seed)
{
    memset(out, 0, sizeof *out);
    if (ends_with(spec, ".bvh")) return motion_bvh(out, skeleton, spec, num_frames);
    if (!strcmp(spec, "bend") || !strncmp(spec, "bend:", 5)) return motion_bend(out, skeleton, spec, num_frames, seed);
    if (!strcmp(spec, "random") && !has_cmu(skeleton)) return motion_random_generic(out, skeleton, num_frames, seed);
    for (size_t i = 0; i < sizeof motion_names / sizeof *motion_names; i++)
        if (!strcmp(spec, motion_names[i].name))
            return motion_procedural(out, skeleton, motion_names[i].kind, num_frames, seed);
    return ins_fail(INS_ERR_INVALID,
                    "unknown motion '%s' (walk, squat, arms, twist, kick, random, bend[:MIN:MAX], or a .bvh file)", spec);
}

/* "walk+squat": each part's frames one after the other, num_frames each. A training set of
 * several motions is then one dataset; "+" never occurs in the motion names and a BVH path
 * containing one is taken whole when it exists as a single file. */
/* One part: a glTF animation, or what motion_one knows. */
static ins_status motion_part(ins_io_motion *out, const ins_io_skeleton *skeleton, const char *spec,
                              int num_frames, uint64_t seed, const char *gltf_path)
{
    if (strncmp(spec, "anim:", 5)) return motion_one(out, skeleton, spec, num_frames, seed);
    if (!gltf_path) return ins_fail(INS_ERR_INVALID, "motion '%s' needs a glTF character (anim:NAME is its animation)", spec);
    ins_synth_character ch;
    ins_status s = ins_synth_character_gltf(&ch, out, gltf_path, spec + 5, num_frames);
    if (!s) ins_synth_character_free(&ch);
    return s;
}

ins_status ins_synth_motion(ins_io_motion *out, const ins_io_skeleton *skeleton,
                            const char *spec, int num_frames, uint64_t seed)
{
    return ins_synth_motion_gltf(out, skeleton, spec, num_frames, seed, NULL);
}

ins_status ins_synth_motion_gltf(ins_io_motion *out, const ins_io_skeleton *skeleton, const char *spec,
                                 int num_frames, uint64_t seed, const char *gltf_path)
{
    SYNTH_ASSERT(out && skeleton && spec);
    memset(out, 0, sizeof *out);
    if (num_frames < 1) return ins_fail(INS_ERR_INVALID, "the number of frames must be at least 1, not %d", num_frames);
    if (!strchr(spec, '+') || access(spec, F_OK) == 0)
        return motion_part(out, skeleton, spec, num_frames, seed, gltf_path);

    size_t J = (size_t)skeleton->num_joints, per = J * 12;
    char *copy = strdup(spec);
    if (!copy) return ins_fail(INS_ERR_NOMEM, "out of memory");
    ins_status s = INS_OK;
    char *save = NULL;
    for (char *part = strtok_r(copy, "+", &save); part && !s; part = strtok_r(NULL, "+", &save)) {
        ins_io_motion m;
        if ((s = motion_part(&m, skeleton, part, num_frames, seed, gltf_path))) break;
        float *grown = realloc(out->local, sizeof(float) * per * (size_t)(out->num_frames + m.num_frames));
        if (!grown) {
            s = ins_fail(INS_ERR_NOMEM, "out of memory");
        } else {
            out->local = grown;
            memcpy(out->local + per * (size_t)out->num_frames, m.local, sizeof(float) * per * (size_t)m.num_frames);
            out->num_frames += m.num_frames;
            out->num_joints = m.num_joints;
            out->fps = m.fps;
        }
        ins_io_motion_free(&m);
    }
    free(copy);
    if (!s && out->num_frames == 0) s = ins_fail(INS_ERR_INVALID, "motion '%s' names no motion", spec);
    if (s) ins_io_motion_free(out);
    return s;
}
