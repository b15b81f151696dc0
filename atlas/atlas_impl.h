/* Private to atlas/: contract checks and small geometry helpers shared by its files. */
#ifndef INS_ATLAS_IMPL_H
#define INS_ATLAS_IMPL_H

#include "ins_atlas.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define ATLAS_ASSERT(c)                                                                  \
    do {                                                                                 \
        if (!(c)) {                                                                      \
            fprintf(stderr, "%s:%d: ins_atlas: contract violated: %s\n", __FILE__,       \
                    __LINE__, #c);                                                       \
            abort();                                                                     \
        }                                                                                \
    } while (0)

static inline void atlas_sub3(double *out, const float *a, const float *b)
{
    out[0] = (double)a[0] - b[0];
    out[1] = (double)a[1] - b[1];
    out[2] = (double)a[2] - b[2];
}

static inline void atlas_cross3(double *out, const double *a, const double *b)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static inline double atlas_dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Twice the area vector of triangle (a, b, c): (b - a) x (c - a). */
static inline void atlas_face_normal2(double *out, const float *a, const float *b,
                                      const float *c)
{
    double e1[3], e2[3];
    atlas_sub3(e1, b, a);
    atlas_sub3(e2, c, a);
    atlas_cross3(out, e1, e2);
}

/* ---- per-face geometry and edge adjacency (charts.c) */

typedef struct atlas_geom {
    const float *positions; /* [nv, 3] (the caller's) */
    const uint32_t *faces;  /* [nf, 3] (the caller's) */
    size_t nv, nf;
    double *normal;   /* [nf, 3] unit (0 for a zero-area face) */
    double *area;     /* [nf] */
    double *centroid; /* [nf, 3] */
    int64_t *adj;     /* [nf, 3]: face across edge (k, k+1), or -1 (boundary, non-manifold) */
    double total_area;
} atlas_geom;

/* 0 on out of memory. */
int atlas_geom_init(atlas_geom *g, const float *positions, size_t nv, const uint32_t *faces,
                    size_t nf);
void atlas_geom_free(atlas_geom *g);

/* A chart while it is built: its faces and the direction all their normals are within
 * the cone of (dot >= cos_max > 0), so projecting along it never flips a face. */
typedef struct atlas_chart {
    uint32_t *faces;
    size_t num_faces;
    double axis[3];
} atlas_chart;

typedef struct atlas_chart_list {
    atlas_chart *charts;
    size_t count, capacity;
} atlas_chart_list;

/* Appends a chart (taking `faces`, malloc'd); 0 on out of memory (faces then freed). */
int atlas_chart_list_push(atlas_chart_list *list, uint32_t *faces, size_t n, const double *axis);
void atlas_chart_list_free(atlas_chart_list *list);

/* Segments every face into edge-connected charts whose normals lie within cos_max of
 * the chart's axis (region growing, then `iterations` Lloyd steps re-seeding at each
 * chart's most central face). 0 on out of memory. */
int atlas_segment(const atlas_geom *g, double cos_max, int iterations, atlas_chart_list *out);

/* 1 when the chart is a topological disc: edge-connected, one boundary loop, Euler
 * characteristic 1; -1 on out of memory. */
int atlas_chart_is_disc(const atlas_geom *g, const atlas_chart *c);

/* Splits chart c in two across the median of its face centroids along their principal
 * axis, each half then cut into edge-connected pieces; appends the pieces to `out`
 * (axis inherited). 0 on out of memory. */
int atlas_chart_split(const atlas_geom *g, const atlas_chart *c, atlas_chart_list *out);

/* ---- flattening one chart (lscm.c) */

typedef struct atlas_param {
    uint32_t *verts;   /* [num_verts] input vertex of each chart vertex */
    double *uv;        /* [num_verts, 2], in units of the 3D surface (area-matched) */
    uint32_t *corner;  /* [num_faces, 3] chart vertex of each face corner */
    size_t num_verts;
    int flipped;       /* faces with uv area <= 0 */
    double stretch;    /* Sander's L2 stretch norm of the chart (1 = isometric) */
    int used_lscm;     /* 0: the planar projection along the chart axis was kept */
} atlas_param;

/* Flattens chart c by LSCM (least-squares conformal map, two pinned vertices, conjugate
 * gradients on the normal equations, started from the projection along c->axis); keeps
 * the projection when LSCM flips a face or stretches more. Scales the result so its uv
 * area equals its 3D area. 0 on out of memory. */
int atlas_parameterize(const atlas_geom *g, const atlas_chart *c, atlas_param *out);
void atlas_param_free(atlas_param *p);

/* Per-triangle singular values s1 >= s2 of the map from the 3D triangle (a, b, c) to its
 * uv triangle (uv-units per 3D unit); returns twice the signed uv area. */
double atlas_triangle_sigmas(const float *a, const float *b, const float *c, const double *ua,
                             const double *ub, const double *uc, double *s1, double *s2);

/* ---- packing (pack.c) */

/* Places charts (uv in 3D units, in place) into the unit square for a size x size
 * texture with `padding` texels between charts and at the border: each chart is
 * rotated to its principal axes (long side horizontal), then skyline-packed by height at
 * the largest common scale that fits (bisection). Returns that scale (texels per 3D
 * unit), or 0 when nothing fits, -1 on out of memory. */
double atlas_pack(atlas_param *params, size_t count, int size, int padding);

/* ---- bakes (bake.c) */

typedef struct atlas_bake {
    int size, passes;
    int32_t *face;     /* [size * size] face of each texel centre, or -1 */
    float *bary;       /* [size * size, 3] */
    uint8_t *coverage; /* [size * size] INS_ATLAS_TEXEL_* */
} atlas_bake;

/* Reads the options, allocates *out (RGB, black) and the raster of the atlas. */
ins_status atlas_bake_begin(atlas_bake *b, ins_io_image8 *out, const ins_atlas *atlas,
                            const ins_atlas_bake_options *options);
/* The 3D point p [3] of covered texel t. */
void atlas_texel_point(const ins_atlas *atlas, const atlas_bake *b, size_t t, float *p);
/* Dilates, copies the coverage out (when not NULL) and releases b. */
void atlas_bake_finish(atlas_bake *b, ins_io_image8 *out, uint8_t *coverage);
/* Releases b without output. */
void atlas_bake_end(atlas_bake *b);

#endif /* INS_ATLAS_IMPL_H */
