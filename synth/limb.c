/* The limb character: three bones in a straight chain along +Y (Root, Middle, Tip), a body
 * of round cones and one bulge joined by the same smooth minimum as the procedural
 * character, meshed and skinned by the same code (README.md "The limb"). */
#include "synth_impl.h"

#include <math.h>
#include <string.h>

static const char *const limb_names[INS_SYNTH_LIMB_JOINTS] = {"Root", "Middle", "Tip"};
static const int limb_parents[INS_SYNTH_LIMB_JOINTS] = {-1, 0, 1};
/* Offsets from the parent (metres): the root at the origin, 0.35 m segments, then the tip's
 * 0.3 m bone to its end: 1 m of bones. */
static const double limb_offsets[INS_SYNTH_LIMB_JOINTS][3] = {{0, 0, 0}, {0, 0.35, 0}, {0, 0.35, 0}};
#define LIMB_TIP_LENGTH 0.30
static const char *const limb_labels[INS_SYNTH_LIMB_JOINTS] = {"ROOT", "MIDDLE", "TIP"};

/* Radii (metres): each segment a little thinner than the one before it, the middle one
 * with a bulge half-way along, the tip tapering, so every part has its own shape. */
#define ROOT_R0 0.100
#define ROOT_R1 0.092
#define MIDDLE_R 0.084
#define BULGE_R 0.108 /* across; BULGE_H along the bone */
#define BULGE_H 0.090
#define TIP_R0 0.078
#define TIP_R1 0.060

/* Skin weights blend neighbouring bones over LIMB_ZONE on either side of each joint's
 * plane (across the chain, rest pose): the weight of the bone beyond the joint rises as a
 * smoothstep of the height, from 0 at LIMB_ZONE below the joint to 1 at LIMB_ZONE above.
 * Everywhere else a vertex is its segment's alone (weight exactly 1). */
#define LIMB_ZONE 0.05

static void limb_weights(ins_synth_character *c)
{
    const float *P = c->skeleton.rest_joints;
    double y_mid = P[4], y_tip = P[7];
    for (size_t v = 0; v < c->mesh.num_vertices; v++) {
        double y = c->mesh.positions[3 * v + 1];
        /* The zones do not overlap: below half-way between the joints only Root and Middle
         * share vertices, above it only Middle and Tip. */
        int lo = y < 0.5 * (y_mid + y_tip) ? 0 : 1;
        double joint_y = lo ? y_tip : y_mid;
        double t = synth_smoothstep01((y - (joint_y - LIMB_ZONE)) / (2 * LIMB_ZONE)); /* bone lo + 1's */
        int a = t > 0.5 ? lo + 1 : lo, b = a == lo ? lo + 1 : lo; /* the heavier first */
        double wa = fmax(t, 1 - t), wb = 1 - wa;
        uint16_t *J = c->joints + 4 * v;
        float *W = c->weights + 4 * v;
        J[0] = J[1] = J[2] = J[3] = (uint16_t)a;
        W[0] = (float)wa;
        W[1] = W[2] = W[3] = 0;
        if (wb > 0) {
            J[1] = (uint16_t)b;
            W[1] = (float)wb;
        }
    }
}

ins_status ins_synth_character_limb(ins_synth_character *out, const ins_synth_procedural_options *opt)
{
    SYNTH_ASSERT(out);
    memset(out, 0, sizeof *out);
    ins_synth_procedural_options o;
    ins_status s = synth_options_resolve(&o, opt, 56, "limb character");
    if (s) return s;
    if (o.cloth != INS_SYNTH_CLOTH_NONE)
        return ins_fail(INS_ERR_INVALID, "limb character: no cloth (the skirt is the procedural character's)");

    s = synth_skeleton_make(&out->skeleton, INS_SYNTH_LIMB_JOINTS, limb_names, limb_parents,
                                       limb_offsets);
    if (s) return s;
    const float *P = out->skeleton.rest_joints;
    float end[3] = {P[6], P[7] + (float)LIMB_TIP_LENGTH, P[8]};
    double bulge[3] = {0.5 * (P[3] + P[6]), 0.5 * (P[4] + P[7]), 0.5 * (P[5] + P[8])};
    synth_body bd;
    memset(&bd, 0, sizeof bd);
    bd.blend = o.blend;
    synth_body_cone(&bd, 0, P, P + 3, ROOT_R0, ROOT_R1);
    synth_body_cone(&bd, 1, P + 3, P + 6, MIDDLE_R, MIDDLE_R);
    synth_body_ellipsoid(&bd, 1, bulge, BULGE_R, BULGE_H, BULGE_R);
    synth_body_cone(&bd, 2, P + 6, end, TIP_R0, TIP_R1);
    synth_body_options bo = {.what = "limb character", .cells = o.cells, .falloff = o.falloff,
                             .n_threads = o.n_threads, .part_labels = limb_labels,
                             .tile_cols = 2, .tile_rows = 2};
    if ((s = synth_character_from_body(out, &bd, &bo))) return s;
    limb_weights(out); /* instead of the distance-based ones */
    return INS_OK;
}
