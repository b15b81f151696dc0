/* Colours of canonical points from a canonical textured mesh. */
#include "ins_baseline.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ins_atlas.h"
#include "ins_draw.h"

struct ins_baseline_texture {
    ins_atlas_surface *surface;
    float *positions; /* [V, 3] */
    float *uvs;       /* [V, 2] or NULL */
    uint32_t *faces;  /* [F, 3] */
    ins_io_image8 image; /* pixels NULL: none */
    float lo[3], hi[3];
};

#define BASELINE_COLOR_LO 0.15f
#define BASELINE_COLOR_HI 0.95f

void ins_baseline_texture_free(ins_baseline_texture *t)
{
    if (!t)
        return;
    ins_atlas_surface_free(t->surface);
    free(t->positions);
    free(t->uvs);
    free(t->faces);
    free(t->image.pixels);
    free(t);
}

ins_status ins_baseline_texture_create(ins_baseline_texture **out, const ins_io_mesh *mesh,
                                       const ins_io_image8 *texture)
{
    assert(out && mesh);
    *out = NULL;
    if (mesh->num_vertices == 0 || mesh->num_faces == 0)
        return ins_fail(INS_ERR_INVALID, "the canonical mesh is empty");
    ins_baseline_texture *t = calloc(1, sizeof *t);
    if (!t)
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    size_t V = mesh->num_vertices, F = mesh->num_faces;
    int textured = texture && texture->pixels && mesh->uvs && texture->width > 0 &&
                   texture->height > 0 && texture->num_channels >= 3;
    t->positions = malloc(sizeof(float) * 3 * V);
    t->faces = malloc(sizeof(uint32_t) * 3 * F);
    if (textured) {
        size_t bytes = (size_t)texture->width * texture->height * texture->num_channels;
        t->uvs = malloc(sizeof(float) * 2 * V);
        t->image = *texture;
        t->image.pixels = malloc(bytes);
        if (t->uvs && t->image.pixels) {
            memcpy(t->uvs, mesh->uvs, sizeof(float) * 2 * V);
            memcpy(t->image.pixels, texture->pixels, bytes);
        }
    }
    if (!t->positions || !t->faces || (textured && (!t->uvs || !t->image.pixels))) {
        ins_baseline_texture_free(t);
        return ins_fail(INS_ERR_NOMEM, "out of memory");
    }
    memcpy(t->positions, mesh->positions, sizeof(float) * 3 * V);
    memcpy(t->faces, mesh->faces, sizeof(uint32_t) * 3 * F);
    for (size_t i = 0; i < V; i++)
        for (int a = 0; a < 3; a++) {
            float v = t->positions[3 * i + a];
            t->lo[a] = i ? fminf(t->lo[a], v) : v;
            t->hi[a] = i ? fmaxf(t->hi[a], v) : v;
        }
    ins_status s = ins_atlas_surface_build(&t->surface, t->positions, V, t->faces, F);
    if (s) {
        ins_baseline_texture_free(t);
        return s;
    }
    *out = t;
    return INS_OK;
}

int ins_baseline_texture_has_image(const ins_baseline_texture *t)
{
    assert(t);
    return t->image.pixels != NULL;
}

void ins_baseline_position_colors(const float *p, size_t n, const float lo[3], const float hi[3],
                                  float *colors)
{
    assert((p && colors) || n == 0);
    for (size_t i = 0; i < n; i++)
        for (int a = 0; a < 3; a++) {
            float e = hi[a] - lo[a], u = e > 0 ? (p[3 * i + a] - lo[a]) / e : 0.5f;
            u = fminf(1, fmaxf(0, u));
            colors[3 * i + a] = BASELINE_COLOR_LO + (BASELINE_COLOR_HI - BASELINE_COLOR_LO) * u;
        }
}

void ins_baseline_texture_colors(const ins_baseline_texture *t, const float *canonical, size_t n,
                                 float *colors)
{
    assert(t && ((canonical && colors) || n == 0));
    if (n == 0)
        return;
    uint32_t *face = malloc(sizeof(uint32_t) * n);
    float *bary = malloc(sizeof(float) * 3 * n);
    if (!face || !bary) { /* no memory for the query: colour by position instead */
        free(face), free(bary);
        ins_baseline_position_colors(canonical, n, t->lo, t->hi, colors);
        return;
    }
    ins_atlas_surface_closest(t->surface, canonical, n, face, bary, NULL);
    for (size_t i = 0; i < n; i++) {
        const uint32_t *f = t->faces + 3 * (size_t)face[i];
        const float *b = bary + 3 * i;
        if (t->image.pixels) {
            float u = 0, v = 0;
            for (int k = 0; k < 3; k++)
                u += b[k] * t->uvs[2 * (size_t)f[k]], v += b[k] * t->uvs[2 * (size_t)f[k] + 1];
            ins_draw_texture_sample(&t->image, u, v, colors + 3 * i);
        } else {
            float q[3] = {0, 0, 0};
            for (int k = 0; k < 3; k++)
                for (int a = 0; a < 3; a++)
                    q[a] += b[k] * t->positions[3 * (size_t)f[k] + a];
            ins_baseline_position_colors(q, 1, t->lo, t->hi, colors + 3 * i);
        }
    }
    free(face);
    free(bary);
}
