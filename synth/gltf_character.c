/* A skinned glTF character as a synth character: the welded mesh, its skin and skeleton,
 * and optionally one of its animations resampled to N frames. */
#include "synth_impl.h"

#include "ins_sample.h"

#include <math.h>
#include <string.h>

static int all_digits(const char *s)
{
    if (!*s) return 0;
    for (; *s; s++)
        if (*s < '0' || *s > '9') return 0;
    return 1;
}

ins_status ins_synth_character_gltf(ins_synth_character *out, ins_io_motion *motion,
                                    const char *path, const char *animation, int num_frames)
{
    SYNTH_ASSERT(out && path);
    memset(out, 0, sizeof *out);
    if (motion) memset(motion, 0, sizeof *motion);
    if (motion && num_frames < 1)
        return ins_fail(INS_ERR_INVALID, "the number of frames must be at least 1, not %d", num_frames);
    ins_io_gltf_options go = {0};
    if (animation && all_digits(animation)) go.animation_index = atoi(animation);
    else if (animation) go.animation_name = animation;
    ins_io_gltf_character g;
    ins_io_status is = ins_io_gltf_character_read(path, &go, &g);
    if (is) return synth_io_fail(is);
    ins_status s = INS_OK;
    ins_sample_mesh_report rep;
    ins_sample_status ss;
    if (g.skeleton.num_joints > INS_MAX_BONES)
        s = ins_fail(INS_ERR_INVALID, "%s: %d joints, at most %d supported", path, g.skeleton.num_joints, INS_MAX_BONES);
    else if ((ss = ins_sample_mesh_check(&rep, g.welded.positions, g.welded.num_vertices, g.welded.faces,
                                         g.welded.num_faces)))
        /* holes too large for labels by winding number, or an empty welded mesh */
        s = ins_fail(ss == INS_SAMPLE_STATUS_NO_MEMORY ? INS_ERR_NOMEM : INS_ERR_INVALID,
                     ss == INS_SAMPLE_STATUS_TOO_OPEN ? "%s: the welded %s" : "%s: the welded mesh: %s", path,
                     ins_sample_last_error());
    if (!s && motion && animation && g.motion.num_frames < 1)
        s = ins_fail(INS_ERR_INVALID, "%s has no animation '%s'", path, animation);
    if (!s && motion) {
        int M = g.motion.num_frames, J = g.skeleton.num_joints, F = num_frames;
        if (!animation) s = ins_fail(INS_ERR_INVALID, "no animation selected");
        else if (F > M) s = ins_fail(INS_ERR_INVALID, "%s: animation '%s' has %d frames at %g fps; --frames must be at most that",
                                     path, animation, M, g.motion.fps);
        else if (!(motion->local = malloc((size_t)F * J * 12 * sizeof(float))))
            s = ins_fail(INS_ERR_NOMEM, "out of memory");
        else {
            motion->num_frames = F;
            motion->num_joints = J;
            motion->fps = M > 1 && F > 1 ? g.motion.fps * (F - 1) / (M - 1) : g.motion.fps;
            for (int f = 0; f < F; f++) {
                int src = F > 1 ? (int)lround((double)f * (M - 1) / (F - 1)) : 0;
                memcpy(motion->local + (size_t)f * J * 12, g.motion.local + (size_t)src * J * 12,
                       (size_t)J * 12 * sizeof(float));
            }
        }
    }
    if (!s) { /* take the welded mesh, its skin and the skeleton */
        out->skeleton = g.skeleton;
        memset(&g.skeleton, 0, sizeof g.skeleton);
        out->mesh = g.welded;
        memset(&g.welded, 0, sizeof g.welded);
        out->mesh_open = !rep.watertight;
        out->mesh_report = rep;
        out->joints = g.welded_joints;
        out->weights = g.welded_weights;
        g.welded_joints = NULL;
        g.welded_weights = NULL;
        /* UVs: each welded vertex takes its lowest original vertex's (seams smear); the
         * base-colour texture as it is. */
        size_t W = out->mesh.num_vertices;
        if (g.mesh.uvs && g.texture.pixels && (out->mesh.uvs = malloc(2 * W * sizeof(float)))) {
            unsigned char *seen = calloc(W, 1);
            if (!seen) {
                free(out->mesh.uvs);
                out->mesh.uvs = NULL;
            }
            for (size_t i = 0; seen && i < g.mesh.num_vertices; i++) {
                uint32_t w = g.weld_map[i];
                if (seen[w]) continue;
                seen[w] = 1;
                for (int k = 0; k < 2; k++) {
                    float t = g.mesh.uvs[2 * i + k];
                    out->mesh.uvs[2 * w + k] = t;
                }
            }
            free(seen);
        }
        if (out->mesh.uvs) {
            out->texture = (ins_io_image8){g.texture.pixels, g.texture.width, g.texture.height, 4};
            memset(&g.texture, 0, sizeof g.texture);
        }
        float lo = INFINITY, hi = -INFINITY;
        for (size_t v = 0; v < out->mesh.num_vertices; v++) {
            lo = fminf(lo, out->mesh.positions[3 * v + 1]);
            hi = fmaxf(hi, out->mesh.positions[3 * v + 1]);
        }
        out->height = hi - lo;
    }
    if (s && motion) ins_io_motion_free(motion);
    ins_io_gltf_character_free(&g);
    return s;
}
