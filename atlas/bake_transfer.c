/* The transfer bake: each texel's 3D point to the closest point of a textured source
 * surface, whose texture is sampled there. */
#include "atlas_impl.h"

#include "ins_draw.h"

#include <string.h>

static ins_status check_source(const ins_atlas_source *s)
{
    if (!s->positions || !s->faces || !s->uvs || s->num_faces == 0 || s->num_vertices == 0) {
        return ins_fail(INS_ERR_INVALID, "transfer bake: the source needs positions, faces and uvs");
    }
    if (!s->texture || !s->texture->pixels || s->texture->width < 1 || s->texture->height < 1 ||
        s->texture->num_channels < 3) {
        return ins_fail(INS_ERR_INVALID, "transfer bake: the source has no RGB texture");
    }
    for (size_t i = 0; i < 2 * s->num_vertices; i++) {
        if (!isfinite(s->uvs[i])) {
            return ins_fail(INS_ERR_INVALID, "transfer bake: source uv %zu is not finite", i / 2);
        }
    }
    return INS_OK;
}

ins_status ins_atlas_bake_transfer(ins_io_image8 *out, uint8_t *coverage, const ins_atlas *atlas,
                                   const ins_atlas_source *source,
                                   const ins_atlas_bake_options *options)
{
    ATLAS_ASSERT(out && atlas && source);
    memset(out, 0, sizeof *out);
    ins_status st = check_source(source);
    ins_atlas_surface *surface = NULL;
    if (st == INS_OK) {
        st = ins_atlas_surface_build(&surface, source->positions, source->num_vertices,
                                     source->faces, source->num_faces);
    }
    if (st != INS_OK) {
        return st;
    }
    atlas_bake b;
    st = atlas_bake_begin(&b, out, atlas, options);
    if (st != INS_OK) {
        ins_atlas_surface_free(surface);
        return st;
    }
    size_t n = (size_t)b.size * b.size, m = 0;
    for (size_t t = 0; t < n; t++) {
        m += b.face[t] >= 0;
    }
    size_t *texel = malloc((m ? m : 1) * sizeof *texel);
    float *points = malloc((m ? m : 1) * 3 * sizeof *points);
    float *bary = malloc((m ? m : 1) * 3 * sizeof *bary);
    uint32_t *face = malloc((m ? m : 1) * sizeof *face);
    if (!texel || !points || !bary || !face) {
        free(texel), free(points), free(bary), free(face);
        ins_atlas_surface_free(surface);
        atlas_bake_end(&b);
        ins_io_image8_free(out);
        return ins_fail(INS_ERR_NOMEM, "transfer bake: out of memory for %zu texels", m);
    }
    m = 0;
    for (size_t t = 0; t < n; t++) {
        if (b.face[t] >= 0) {
            texel[m] = t;
            atlas_texel_point(atlas, &b, t, points + 3 * m);
            m++;
        }
    }
    ins_atlas_surface_closest(surface, points, m, face, bary, NULL);
    #pragma omp parallel for schedule(static)
    for (size_t i = 0; i < m; i++) {
        const uint32_t *tri = source->faces + 3 * (size_t)face[i];
        float uv[2] = {0, 0}, rgb[3];
        for (int k = 0; k < 3; k++) {
            uv[0] += bary[3 * i + k] * source->uvs[2 * (size_t)tri[k]];
            uv[1] += bary[3 * i + k] * source->uvs[2 * (size_t)tri[k] + 1];
        }
        ins_draw_texture_sample(source->texture, uv[0], uv[1], rgb);
        for (int c = 0; c < 3; c++) {
            out->pixels[3 * texel[i] + c] = ins_draw_linear_to_srgb8(rgb[c]);
        }
    }
    free(texel), free(points), free(bary), free(face);
    ins_atlas_surface_free(surface);
    atlas_bake_finish(&b, out, coverage);
    return INS_OK;
}
