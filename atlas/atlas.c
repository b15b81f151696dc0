/* ins_atlas_build: segmentation, the chart work queue (split what is not a disc or
 * flattens badly), packing, the seam-split output mesh and its statistics. */
#include "atlas_impl.h"

#include <string.h>
#include <time.h>

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void ins_atlas_free(ins_atlas *atlas)
{
    ATLAS_ASSERT(atlas);
    free(atlas->positions);
    free(atlas->uvs);
    free(atlas->faces);
    free(atlas->source_vertex);
    free(atlas->face_chart);
    memset(atlas, 0, sizeof *atlas);
}

static ins_status check_input(const float *positions, size_t nv, const uint32_t *faces,
                              size_t nf, const ins_atlas_options *o)
{
    if (nf == 0 || nv == 0) {
        return ins_fail(INS_ERR_INVALID, "atlas: mesh has %zu vertices and %zu faces", nv, nf);
    }
    if (nv >= UINT32_MAX / 4 || nf >= UINT32_MAX / 4) {
        return ins_fail(INS_ERR_INVALID, "atlas: mesh of %zu faces is too large", nf);
    }
    for (size_t i = 0; i < 3 * nf; i++) {
        if (faces[i] >= nv) {
            return ins_fail(INS_ERR_INVALID, "atlas: face %zu uses vertex %u of %zu", i / 3,
                            (unsigned)faces[i], nv);
        }
    }
    for (size_t i = 0; i < 3 * nv; i++) {
        if (!isfinite(positions[i])) {
            return ins_fail(INS_ERR_INVALID, "atlas: vertex %zu is not finite", i / 3);
        }
    }
    if (o->texture_size < 16 || o->texture_size > 65536) {
        return ins_fail(INS_ERR_INVALID, "atlas: texture size %d (want 16 to 65536)",
                        o->texture_size);
    }
    if (o->padding < 0 || o->padding > o->texture_size / 8) {
        return ins_fail(INS_ERR_INVALID, "atlas: padding %d for a %d texture", o->padding,
                        o->texture_size);
    }
    if (!(o->max_normal_degrees > 0 && o->max_normal_degrees < 90)) {
        return ins_fail(INS_ERR_INVALID, "atlas: max normal angle %g (want 0 to 90 degrees)",
                        (double)o->max_normal_degrees);
    }
    if (!(o->max_stretch >= 1)) {
        return ins_fail(INS_ERR_INVALID, "atlas: max stretch %g (want >= 1)",
                        (double)o->max_stretch);
    }
    return INS_OK;
}

/* Runs the work queue: accepted charts go to params (their charts to `done`). */
static int flatten_all(const atlas_geom *g, atlas_chart_list *queue, float max_stretch,
                       atlas_chart_list *done, atlas_param **params_out, int *splits)
{
    atlas_param *params = NULL;
    size_t capacity = 0;
    for (size_t i = 0; i < queue->count; i++) {
        atlas_chart c = queue->charts[i]; /* the list may grow below */
        int split = 0;
        atlas_param p;
        int disc = atlas_chart_is_disc(g, &c);
        if (disc < 0) {
            goto oom;
        }
        if (!disc && c.num_faces >= 2) {
            split = 1;
        } else {
            if (!atlas_parameterize(g, &c, &p)) {
                goto oom;
            }
            if ((p.flipped > 0 || p.stretch > max_stretch) && c.num_faces >= 2) {
                atlas_param_free(&p);
                split = 1;
            }
        }
        if (split) {
            if (!atlas_chart_split(g, &c, queue)) {
                goto oom;
            }
            (*splits)++;
            continue;
        }
        if (done->count == capacity) {
            capacity = capacity ? 2 * capacity : 64;
            atlas_param *grown = realloc(params, capacity * sizeof *grown);
            if (!grown) {
                atlas_param_free(&p);
                goto oom;
            }
            params = grown;
        }
        params[done->count] = p;
        /* `done` shares the face arrays; the queue keeps ownership. */
        if (done->count == done->capacity) {
            size_t cap = done->capacity ? 2 * done->capacity : 64;
            atlas_chart *grown = realloc(done->charts, cap * sizeof *grown);
            if (!grown) {
                atlas_param_free(&p);
                goto oom;
            }
            done->charts = grown;
            done->capacity = cap;
        }
        done->charts[done->count++] = c;
    }
    *params_out = params;
    return 1;
oom:
    for (size_t i = 0; i < done->count; i++) {
        atlas_param_free(&params[i]);
    }
    free(params);
    return 0;
}

static void compute_stats(ins_atlas *a, const atlas_geom *g)
{
    ins_atlas_stats *st = &a->stats;
    double auv = 0;
    for (size_t f = 0; f < a->num_faces; f++) {
        const float *p = a->uvs + 2 * (size_t)a->faces[3 * f], *q = a->uvs + 2 * (size_t)a->faces[3 * f + 1];
        const float *r = a->uvs + 2 * (size_t)a->faces[3 * f + 2];
        auv += 0.5 * fabs(((double)q[0] - p[0]) * ((double)r[1] - p[1]) -
                          ((double)r[0] - p[0]) * ((double)q[1] - p[1]));
    }
    st->used_fraction = auv;
    double k = g->total_area > 0 ? sqrt(auv / g->total_area) : 1; /* uv per 3D unit */
    double sum = 0, conf = 0, area = 0;
    st->stretch_l2_max = 0;
    st->conformal_max = 0;
    st->flipped_faces = 0;
    for (size_t f = 0; f < a->num_faces; f++) {
        if (!(g->area[f] > 0)) {
            continue;
        }
        const uint32_t *t = a->faces + 3 * f;
        double uv[3][2];
        for (int j = 0; j < 3; j++) {
            uv[j][0] = a->uvs[2 * (size_t)t[j]] / k;
            uv[j][1] = a->uvs[2 * (size_t)t[j] + 1] / k;
        }
        double s1, s2;
        double a2 = atlas_triangle_sigmas(a->positions + 3 * (size_t)t[0], a->positions + 3 * (size_t)t[1],
                                          a->positions + 3 * (size_t)t[2], uv[0], uv[1], uv[2], &s1, &s2);
        if (!(a2 > 0) || !(s2 > 0)) {
            st->flipped_faces++;
            continue;
        }
        double l2 = sqrt((1 / (s1 * s1) + 1 / (s2 * s2)) / 2);
        sum += l2 * l2 * g->area[f];
        conf += s1 / s2 * g->area[f];
        area += g->area[f];
        st->stretch_l2_max = fmax(st->stretch_l2_max, l2);
        st->conformal_max = fmax(st->conformal_max, s1 / s2);
    }
    st->stretch_l2 = area > 0 ? sqrt(sum / area) : 1;
    st->conformal_mean = area > 0 ? conf / area : 1;
}

ins_status ins_atlas_build(ins_atlas *out, const float *positions, size_t num_vertices,
                           const uint32_t *faces, size_t num_faces,
                           const ins_atlas_options *options)
{
    ATLAS_ASSERT(out);
    memset(out, 0, sizeof *out);
    double t0 = now_seconds();
    ins_atlas_options o = {0};
    if (options) {
        o = *options;
    }
    o.texture_size = o.texture_size ? o.texture_size : 1024;
    o.padding = o.padding ? o.padding : 4;
    o.max_normal_degrees = o.max_normal_degrees != 0 ? o.max_normal_degrees : 60;
    o.max_stretch = o.max_stretch != 0 ? o.max_stretch : 1.2f;
    int iterations = o.lloyd_iterations == 0 ? 4 : (o.lloyd_iterations < 0 ? 0 : o.lloyd_iterations);
    if (num_faces > 0) {
        ATLAS_ASSERT(positions && faces);
    }
    ins_status st = check_input(positions, num_vertices, faces, num_faces, &o);
    if (st != INS_OK) {
        return st;
    }

    atlas_geom g;
    atlas_chart_list queue = {0}, done = {0};
    atlas_param *params = NULL;
    int splits = 0;
    if (!atlas_geom_init(&g, positions, num_vertices, faces, num_faces)) {
        return ins_fail(INS_ERR_NOMEM, "atlas: out of memory for %zu faces", num_faces);
    }
    int ok = atlas_segment(&g, cos(o.max_normal_degrees * M_PI / 180), iterations, &queue) &&
             flatten_all(&g, &queue, o.max_stretch, &done, &params, &splits);
    if (!ok) {
        atlas_chart_list_free(&queue);
        free(done.charts);
        atlas_geom_free(&g);
        return ins_fail(INS_ERR_NOMEM, "atlas: out of memory for %zu faces", num_faces);
    }
    size_t nc = done.count;
    double scale = atlas_pack(params, nc, o.texture_size, o.padding);
    if (scale > 0) {
        size_t nv = 0;
        for (size_t c = 0; c < nc; c++) {
            nv += params[c].num_verts;
        }
        out->positions = malloc(nv * 3 * sizeof *out->positions);
        out->uvs = malloc(nv * 2 * sizeof *out->uvs);
        out->source_vertex = malloc(nv * sizeof *out->source_vertex);
        out->faces = malloc(num_faces * 3 * sizeof *out->faces);
        out->face_chart = malloc(num_faces * sizeof *out->face_chart);
        ok = out->positions && out->uvs && out->source_vertex && out->faces && out->face_chart;
        size_t base = 0;
        for (size_t c = 0; ok && c < nc; c++) {
            const atlas_param *p = &params[c];
            for (size_t v = 0; v < p->num_verts; v++) {
                out->source_vertex[base + v] = p->verts[v];
                memcpy(out->positions + 3 * (base + v), positions + 3 * (size_t)p->verts[v],
                       3 * sizeof *positions);
                for (int k = 0; k < 2; k++) {
                    double x = p->uv[2 * v + k];
                    out->uvs[2 * (base + v) + k] = (float)(x < 0 ? 0 : (x > 1 ? 1 : x));
                }
            }
            const atlas_chart *ch = &done.charts[c];
            for (size_t i = 0; i < ch->num_faces; i++) {
                size_t f = ch->faces[i];
                out->face_chart[f] = (uint32_t)c;
                for (int k = 0; k < 3; k++) {
                    out->faces[3 * f + k] = (uint32_t)(base + p->corner[3 * i + k]);
                }
            }
            base += p->num_verts;
        }
        out->num_vertices = nv;
        out->num_faces = num_faces;
        out->texture_size = o.texture_size;
        out->padding = o.padding;
        if (ok) {
            out->stats.num_charts = (int)nc;
            out->stats.num_splits = splits;
            out->stats.texels_per_unit = scale;
            compute_stats(out, &g);
        }
    }
    for (size_t c = 0; c < nc; c++) {
        atlas_param_free(&params[c]);
    }
    free(params);
    free(done.charts);
    atlas_chart_list_free(&queue);
    atlas_geom_free(&g);
    if (scale < 0 || !ok) {
        ins_atlas_free(out);
        return ins_fail(INS_ERR_NOMEM, "atlas: out of memory for %zu faces", num_faces);
    }
    if (scale == 0) {
        ins_atlas_free(out);
        return ins_fail(INS_ERR_INVALID, "atlas: %zu charts do not fit a %d x %d texture with "
                        "%d texels of padding", nc, o.texture_size, o.texture_size, o.padding);
    }
    out->stats.seconds = now_seconds() - t0;
    return INS_OK;
}
