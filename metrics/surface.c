/* Values carried by a mesh, read at the closest points of other points: the one lookup
 * behind correspondence (canonical -> posed) and jitter (posed -> canonical). */
#include <stdlib.h>

#include "ins_atlas.h"
#include "ins_metrics.h"

ins_status ins_metrics_closest_values(float *out, const float *positions, const float *values,
                                      size_t V, const uint32_t *faces, size_t F,
                                      const float *points, size_t n)
{
    ins_atlas_surface *surf;
    ins_status s = ins_atlas_surface_build(&surf, positions, V, faces, F);
    if (s) return s;
    uint32_t *face = malloc(sizeof(uint32_t) * (n ? n : 1));
    float *bary = malloc(sizeof(float) * 3 * (n ? n : 1));
    if (!face || !bary) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    if (!s) ins_atlas_surface_closest(surf, points, n, face, bary, NULL);
    for (size_t i = 0; !s && i < n; i++) {
        const uint32_t *f = faces + 3 * (size_t)face[i];
        for (int a = 0; a < 3; a++)
            out[3 * i + a] = bary[3 * i] * values[3 * (size_t)f[0] + a] + bary[3 * i + 1] * values[3 * (size_t)f[1] + a] +
                             bary[3 * i + 2] * values[3 * (size_t)f[2] + a];
    }
    free(face), free(bary);
    ins_atlas_surface_free(surf);
    return s;
}
