/* Presets and variants (CLI.md `ins model-info`). The paper preset follows appendix Table 1;
 * small and tiny are this project's CPU sizes, explained in docs/DESIGN.md. */
#include "ins_impl.h"

#include <string.h>

static const char *preset_names[INS_PRESET_COUNT] = {"tiny", "small", "paper"};
static const char *variant_names[INS_VARIANT_COUNT] = {"ins",       "snarf",       "snarf-nc",
                                                       "no-siren",  "no-lbsnet",   "no-pins"};

const char *ins_preset_name(ins_preset p)
{
    return p >= 0 && p < INS_PRESET_COUNT ? preset_names[p] : "?";
}

const char *ins_variant_name(ins_variant v)
{
    return v >= 0 && v < INS_VARIANT_COUNT ? variant_names[v] : "?";
}

ins_status ins_preset_parse(const char *name, ins_preset *out)
{
    for (int i = 0; i < INS_PRESET_COUNT; i++)
        if (name && strcmp(name, preset_names[i]) == 0) {
            *out = (ins_preset)i;
            return INS_OK;
        }
    return ins_fail(INS_ERR_INVALID, "unknown preset '%s' (expected tiny, small or paper)",
                    name ? name : "");
}

ins_status ins_variant_parse(const char *name, ins_variant *out)
{
    for (int i = 0; i < INS_VARIANT_COUNT; i++)
        if (name && strcmp(name, variant_names[i]) == 0) {
            *out = (ins_variant)i;
            return INS_OK;
        }
    return ins_fail(INS_ERR_INVALID,
                    "unknown variant '%s' (expected ins, snarf, snarf-nc, no-siren, no-lbsnet "
                    "or no-pins)",
                    name ? name : "");
}

ins_status ins_config_preset(ins_config *c, ins_preset p, ins_variant v, int n_bones)
{
    if (p < 0 || p >= INS_PRESET_COUNT) return ins_fail(INS_ERR_INVALID, "unknown preset");
    if (v < 0 || v >= INS_VARIANT_COUNT) return ins_fail(INS_ERR_INVALID, "unknown variant");
    if (n_bones < 1 || n_bones > INS_MAX_BONES)
        return ins_fail(INS_ERR_INVALID, "%d bones: a skeleton needs 1 to %d", n_bones,
                        INS_MAX_BONES);
    memset(c, 0, sizeof *c);
    c->preset = p;
    c->variant = v;
    c->n_bones = n_bones;
    c->occ_siren = 1;
    c->embed_omega = 5;
    c->occ_omega = 30;
    c->lbs_softmax_scale = 20;
    c->lr_pin = 1e-4f;
    c->lr_rest = 1e-3f;
    c->warmup_factor = 0.2f;
    c->clip_norm = 4;
    c->lbs_weight_norm = 1;
    c->surface_fraction = 0.5f; /* SNARF: 8/9 (2000 near-surface + 250 box points a frame);
                                   measured in docs/RESULTS.md */
    switch (p) {
    case INS_PRESET_PAPER:
        c->pose_dim = 120;
        c->bone_hidden = 256, c->bone_layers = 3, c->bone_feat = 128;
        c->pin_layers = 18, c->embed_dim = 120, c->map_hidden = 50, c->map_layers = 2;
        c->lbs_hidden = 128, c->lbs_layers = 4;
        c->occ_hidden = 256, c->occ_layers = 8;
        c->warmup_steps = 2400, c->batch_frames = 8, c->points_per_batch = 60000;
        c->train_init_bones = 9;
        c->bootstrap_steps = 1000;
        break;
    case INS_PRESET_SMALL:
        c->pose_dim = 32;
        c->bone_hidden = 64, c->bone_layers = 2, c->bone_feat = 16;
        c->pin_layers = 6, c->embed_dim = 32, c->map_hidden = 32, c->map_layers = 1;
        c->lbs_hidden = 64, c->lbs_layers = 3;
        c->occ_hidden = 128, c->occ_layers = 4;
        c->warmup_steps = 200, c->batch_frames = 4, c->points_per_batch = 8192;
        c->train_init_bones = 6;
        c->bootstrap_steps = 200;
        break;
    default: /* tiny */
        c->pose_dim = 8;
        c->bone_hidden = 16, c->bone_layers = 2, c->bone_feat = 4;
        c->pin_layers = 4, c->embed_dim = 8, c->map_hidden = 8, c->map_layers = 1;
        c->lbs_hidden = 16, c->lbs_layers = 2;
        c->occ_hidden = 32, c->occ_layers = 2;
        c->warmup_steps = 20, c->batch_frames = 2, c->points_per_batch = 2048;
        c->train_init_bones = 4;
        c->bootstrap_steps = 500;
        break;
    }
    switch (v) {
    case INS_VARIANT_SNARF:
        c->pin_layers = 0, c->occ_pose_cond = 1, c->occ_siren = 0;
        /* SNARF's pose condition: the fixed pose feature through one linear map to 8 */
        c->pose_dim = 8, c->bone_layers = 0;
        break;
    case INS_VARIANT_SNARF_NC:
        c->pin_layers = 0, c->occ_siren = 0;
        break;
    case INS_VARIANT_NO_SIREN: c->occ_siren = 0; break;
    case INS_VARIANT_NO_LBSNET: c->lbs_hidden = 0, c->lbs_layers = 0; break;
    case INS_VARIANT_NO_PINS: c->pin_layers = 0; break;
    default: break;
    }
    if (!c->occ_siren) { /* SNARF's occupancy network, scaled to the preset's depth */
        c->occ_skip_layer = c->occ_cond_layer = c->occ_layers / 2;
        c->occ_weight_norm = c->occ_geometric = 1;
    }
    if (v == INS_VARIANT_SNARF || v == INS_VARIANT_SNARF_NC) {
        /* SNARF's optimiser (config/config.yaml): Adam 1e-3, no warm-up, clip 0.1 */
        c->warmup_factor = 1, c->clip_norm = 0.1f;
    } else {
        /* the nearest-bone weights in the bootstrap: measured in docs/RESULTS.md; the two
           SNARFs keep their authors' bootstrap */
        c->bootstrap_nearest = 1;
    }
    if (c->train_init_bones > n_bones) c->train_init_bones = n_bones;
    return INS_OK;
}
