/* Charts: per-face geometry and edge adjacency, segmentation into charts of bounded
 * normal deviation (region growing, then Lloyd iterations), the disc test and the split
 * of a chart that is not a disc (or that flattens badly). */
#include "atlas_impl.h"

#include <string.h>
#include "union_find.h"

/* ---------------------------------------------------------------- geometry */

typedef struct edge_rec {
    uint64_t key;    /* min vertex << 32 | max vertex */
    uint64_t corner; /* 3 * face + k */
} edge_rec;

static int by_key(const void *a, const void *b)
{
    const edge_rec *x = a, *y = b;
    if (x->key != y->key) {
        return x->key < y->key ? -1 : 1;
    }
    return x->corner < y->corner ? -1 : (x->corner > y->corner);
}

int atlas_geom_init(atlas_geom *g, const float *positions, size_t nv, const uint32_t *faces,
                    size_t nf)
{
    memset(g, 0, sizeof *g);
    g->positions = positions;
    g->faces = faces;
    g->nv = nv;
    g->nf = nf;
    g->normal = malloc(nf * 3 * sizeof *g->normal);
    g->area = malloc(nf * sizeof *g->area);
    g->centroid = malloc(nf * 3 * sizeof *g->centroid);
    g->adj = malloc(nf * 3 * sizeof *g->adj);
    edge_rec *edges = malloc(nf * 3 * sizeof *edges);
    if (!g->normal || !g->area || !g->centroid || !g->adj || !edges) {
        free(edges);
        atlas_geom_free(g);
        return 0;
    }
    for (size_t f = 0; f < nf; f++) {
        const uint32_t *t = faces + 3 * f;
        const float *a = positions + 3 * (size_t)t[0], *b = positions + 3 * (size_t)t[1];
        const float *c = positions + 3 * (size_t)t[2];
        double n[3];
        atlas_face_normal2(n, a, b, c);
        double len = sqrt(atlas_dot3(n, n));
        g->area[f] = 0.5 * len;
        g->total_area += g->area[f];
        for (int k = 0; k < 3; k++) {
            g->normal[3 * f + k] = len > 0 ? n[k] / len : 0;
            g->centroid[3 * f + k] = ((double)a[k] + b[k] + c[k]) / 3;
            uint32_t u = t[k], v = t[(k + 1) % 3];
            edges[3 * f + k].key = (uint64_t)(u < v ? u : v) << 32 | (u < v ? v : u);
            edges[3 * f + k].corner = 3 * f + (uint64_t)k;
            g->adj[3 * f + k] = -1;
        }
    }
    qsort(edges, nf * 3, sizeof *edges, by_key);
    for (size_t i = 0; i < 3 * nf;) {
        size_t j = i;
        while (j < 3 * nf && edges[j].key == edges[i].key) {
            j++;
        }
        if (j - i == 2) { /* manifold edge: link the two faces */
            g->adj[edges[i].corner] = (int64_t)(edges[i + 1].corner / 3);
            g->adj[edges[i + 1].corner] = (int64_t)(edges[i].corner / 3);
        }
        i = j;
    }
    free(edges);
    return 1;
}

void atlas_geom_free(atlas_geom *g)
{
    free(g->normal);
    free(g->area);
    free(g->centroid);
    free(g->adj);
    memset(g, 0, sizeof *g);
}

/* ---------------------------------------------------------------- chart list */

int atlas_chart_list_push(atlas_chart_list *list, uint32_t *faces, size_t n, const double *axis)
{
    if (list->count == list->capacity) {
        size_t cap = list->capacity ? 2 * list->capacity : 64;
        atlas_chart *grown = realloc(list->charts, cap * sizeof *grown);
        if (!grown) {
            free(faces);
            return 0;
        }
        list->charts = grown;
        list->capacity = cap;
    }
    atlas_chart *c = &list->charts[list->count++];
    c->faces = faces;
    c->num_faces = n;
    memcpy(c->axis, axis, sizeof c->axis);
    return 1;
}

void atlas_chart_list_free(atlas_chart_list *list)
{
    for (size_t i = 0; i < list->count; i++) {
        free(list->charts[i].faces);
    }
    free(list->charts);
    memset(list, 0, sizeof *list);
}

/* ---------------------------------------------------------------- a min-heap */

typedef struct heap_item {
    double cost;
    uint32_t face, chart;
} heap_item;

typedef struct heap {
    heap_item *items;
    size_t count, capacity;
} heap;

static int heap_less(const heap_item *a, const heap_item *b)
{
    if (a->cost != b->cost) {
        return a->cost < b->cost;
    }
    return a->face != b->face ? a->face < b->face : a->chart < b->chart; /* deterministic */
}

static int heap_push(heap *h, heap_item it)
{
    if (h->count == h->capacity) {
        size_t cap = h->capacity ? 2 * h->capacity : 1024;
        heap_item *grown = realloc(h->items, cap * sizeof *grown);
        if (!grown) {
            return 0;
        }
        h->items = grown;
        h->capacity = cap;
    }
    size_t i = h->count++;
    while (i > 0 && heap_less(&it, &h->items[(i - 1) / 2])) {
        h->items[i] = h->items[(i - 1) / 2];
        i = (i - 1) / 2;
    }
    h->items[i] = it;
    return 1;
}

static heap_item heap_pop(heap *h)
{
    heap_item top = h->items[0], last = h->items[--h->count];
    size_t i = 0;
    for (;;) {
        size_t l = 2 * i + 1, m = i;
        const heap_item *best = &last;
        if (l < h->count && heap_less(&h->items[l], best)) {
            m = l, best = &h->items[l];
        }
        if (l + 1 < h->count && heap_less(&h->items[l + 1], best)) {
            m = l + 1;
        }
        if (m == i) {
            break;
        }
        h->items[i] = h->items[m];
        i = m;
    }
    if (h->count > 0) {
        h->items[i] = last;
    }
    return top;
}

/* ---------------------------------------------------------------- segmentation */

typedef struct seg_state {
    const atlas_geom *g;
    double cos_max;
    int32_t *chart_of;   /* [nf], -1 unassigned */
    double *axis;        /* [capacity, 3] */
    double *center;      /* [capacity, 3] */
    double *radius2;     /* [capacity] */
    size_t num_charts, capacity;
    heap h;
} seg_state;

static int accepts(const seg_state *s, uint32_t f, uint32_t c)
{
    const double *n = s->g->normal + 3 * (size_t)f;
    if (s->g->area[f] <= 0) {
        return 1; /* a zero-area face has no normal to deviate */
    }
    return atlas_dot3(n, s->axis + 3 * (size_t)c) >= s->cos_max;
}

static double cost_of(const seg_state *s, uint32_t f, uint32_t c)
{
    const double *n = s->g->normal + 3 * (size_t)f, *x = s->g->centroid + 3 * (size_t)f;
    const double *ctr = s->center + 3 * (size_t)c;
    double d2 = 0;
    for (int k = 0; k < 3; k++) {
        d2 += (x[k] - ctr[k]) * (x[k] - ctr[k]);
    }
    return 4 * (1 - atlas_dot3(n, s->axis + 3 * (size_t)c)) + d2 / s->radius2[c];
}

static int new_chart(seg_state *s, const double *axis, const double *center, double radius2)
{
    if (s->num_charts == s->capacity) {
        size_t cap = s->capacity ? 2 * s->capacity : 64;
        double *a = realloc(s->axis, cap * 3 * sizeof *a);
        if (a) {
            s->axis = a;
        }
        double *c = realloc(s->center, cap * 3 * sizeof *c);
        if (c) {
            s->center = c;
        }
        double *r = realloc(s->radius2, cap * sizeof *r);
        if (r) {
            s->radius2 = r;
        }
        if (!a || !c || !r) {
            return -1;
        }
        s->capacity = cap;
    }
    size_t i = s->num_charts++;
    memcpy(s->axis + 3 * i, axis, 3 * sizeof *axis);
    memcpy(s->center + 3 * i, center, 3 * sizeof *center);
    s->radius2[i] = radius2 > 0 ? radius2 : 1;
    return (int)i;
}

/* Pops the heap, assigning faces to charts and pushing their acceptable neighbours. */
static int grow(seg_state *s)
{
    const atlas_geom *g = s->g;
    while (s->h.count > 0) {
        heap_item it = heap_pop(&s->h);
        if (s->chart_of[it.face] >= 0) {
            continue;
        }
        s->chart_of[it.face] = (int32_t)it.chart;
        for (int k = 0; k < 3; k++) {
            int64_t nb = g->adj[3 * (size_t)it.face + k];
            if (nb >= 0 && s->chart_of[nb] < 0 && accepts(s, (uint32_t)nb, it.chart)) {
                heap_item next = {cost_of(s, (uint32_t)nb, it.chart), (uint32_t)nb, it.chart};
                if (!heap_push(&s->h, next)) {
                    return 0;
                }
            }
        }
    }
    return 1;
}

/* One chart per run of unassigned faces, each grown alone from its lowest face around
 * that face's normal. */
static int grow_leftovers(seg_state *s)
{
    const atlas_geom *g = s->g;
    /* Compactness scale: the radius of a disc of 1/32 of the area. */
    double r2 = g->total_area / (32 * M_PI);
    for (size_t f = 0; f < g->nf; f++) {
        if (s->chart_of[f] >= 0) {
            continue;
        }
        double up[3] = {0, 0, 1};
        const double *axis = g->area[f] > 0 ? g->normal + 3 * f : up;
        int c = new_chart(s, axis, g->centroid + 3 * f, r2);
        if (c < 0) {
            return 0;
        }
        heap_item it = {0, (uint32_t)f, (uint32_t)c};
        if (!heap_push(&s->h, it) || !grow(s)) {
            return 0;
        }
    }
    return 1;
}

/* Re-seeds every chart at its most central face (cost against its mean normal and
 * centroid) and regrows all of them at once. */
static int lloyd_step(seg_state *s)
{
    const atlas_geom *g = s->g;
    size_t nc = s->num_charts;
    double *acc = calloc(nc * 8, sizeof *acc); /* normal sum[3], centroid sum[3], area, spare */
    uint32_t *seed = malloc(nc * sizeof *seed);
    double *best = malloc(nc * sizeof *best);
    if (!acc || !seed || !best) {
        free(acc), free(seed), free(best);
        return 0;
    }
    for (size_t f = 0; f < g->nf; f++) {
        double *a = acc + 8 * (size_t)s->chart_of[f];
        for (int k = 0; k < 3; k++) {
            a[k] += g->area[f] * g->normal[3 * f + k];
            a[3 + k] += g->area[f] * g->centroid[3 * f + k];
        }
        a[6] += g->area[f];
    }
    for (size_t c = 0; c < nc; c++) {
        double *a = acc + 8 * c;
        double len = sqrt(atlas_dot3(a, a));
        if (len > 0 && a[6] > 0) {
            for (int k = 0; k < 3; k++) {
                s->axis[3 * c + k] = a[k] / len;
                s->center[3 * c + k] = a[3 + k] / a[6];
            }
            s->radius2[c] = a[6] / M_PI;
        }
        best[c] = INFINITY;
        seed[c] = UINT32_MAX;
    }
    for (size_t f = 0; f < g->nf; f++) {
        uint32_t c = (uint32_t)s->chart_of[f];
        double cost = cost_of(s, (uint32_t)f, c);
        if (accepts(s, (uint32_t)f, c) && cost < best[c]) {
            best[c] = cost, seed[c] = (uint32_t)f;
        }
    }
    free(acc);
    free(best);
    for (size_t f = 0; f < g->nf; f++) {
        s->chart_of[f] = -1;
    }
    int ok = 1;
    for (size_t c = 0; ok && c < nc; c++) {
        if (seed[c] != UINT32_MAX) {
            heap_item it = {0, seed[c], (uint32_t)c};
            ok = heap_push(&s->h, it);
        }
    }
    free(seed);
    return ok && grow(s) && grow_leftovers(s);
}

int atlas_segment(const atlas_geom *g, double cos_max, int iterations, atlas_chart_list *out)
{
    memset(out, 0, sizeof *out);
    seg_state s = {.g = g, .cos_max = cos_max};
    s.chart_of = malloc(g->nf * sizeof *s.chart_of);
    int ok = s.chart_of != NULL;
    for (size_t f = 0; ok && f < g->nf; f++) {
        s.chart_of[f] = -1;
    }
    ok = ok && grow_leftovers(&s);
    for (int it = 0; ok && it < iterations; it++) {
        ok = lloyd_step(&s);
    }
    /* Gather faces per chart (counting sort keeps face order), dropping empty charts. */
    size_t *count = ok ? calloc(s.num_charts + 1, sizeof *count) : NULL;
    ok = ok && count;
    for (size_t f = 0; ok && f < g->nf; f++) {
        count[s.chart_of[f]]++;
    }
    for (size_t c = 0; ok && c < s.num_charts; c++) {
        if (count[c] == 0) {
            continue;
        }
        uint32_t *faces = malloc(count[c] * sizeof *faces);
        ok = faces && atlas_chart_list_push(out, faces, 0, s.axis + 3 * c);
        count[c] = ok ? out->count : 0; /* 1 + index in out */
    }
    for (size_t f = 0; ok && f < g->nf; f++) {
        atlas_chart *c = &out->charts[count[s.chart_of[f]] - 1];
        c->faces[c->num_faces++] = (uint32_t)f;
    }
    free(count);
    free(s.chart_of);
    free(s.axis);
    free(s.center);
    free(s.radius2);
    free(s.h.items);
    if (!ok) {
        atlas_chart_list_free(out);
    }
    return ok;
}

/* ---------------------------------------------------------------- topology */

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : (x > y);
}

static size_t index_of(const uint32_t *sorted, size_t n, uint32_t v)
{
    const uint32_t *p = bsearch(&v, sorted, n, sizeof v, cmp_u32);
    return p ? (size_t)(p - sorted) : SIZE_MAX;
}

int atlas_chart_is_disc(const atlas_geom *g, const atlas_chart *c)
{
    size_t n = c->num_faces;
    uint32_t *verts = malloc(3 * n * sizeof *verts);
    edge_rec *edges = malloc(3 * n * sizeof *edges);
    uint32_t *parent = malloc(3 * n * sizeof *parent);
    uint32_t *fparent = malloc(n * sizeof *fparent);
    if (!verts || !edges || !parent || !fparent) {
        free(verts), free(edges), free(parent), free(fparent);
        return -1;
    }
    for (size_t i = 0; i < n; i++) {
        const uint32_t *t = g->faces + 3 * (size_t)c->faces[i];
        fparent[i] = (uint32_t)i;
        for (int k = 0; k < 3; k++) {
            uint32_t u = t[k], v = t[(k + 1) % 3];
            verts[3 * i + k] = u;
            edges[3 * i + k].key = (uint64_t)(u < v ? u : v) << 32 | (u < v ? v : u);
            edges[3 * i + k].corner = 3 * i + (uint64_t)k; /* chart-local face */
        }
    }
    qsort(verts, 3 * n, sizeof *verts, cmp_u32);
    size_t nv = 0;
    for (size_t i = 0; i < 3 * n; i++) {
        if (nv == 0 || verts[nv - 1] != verts[i]) {
            verts[nv++] = verts[i];
        }
    }
    for (size_t i = 0; i < nv; i++) {
        parent[i] = (uint32_t)i;
    }
    qsort(edges, 3 * n, sizeof *edges, by_key);
    size_t ne = 0, boundary = 0, bad = 0;
    for (size_t i = 0; i < 3 * n;) {
        size_t j = i;
        while (j < 3 * n && edges[j].key == edges[i].key) {
            j++;
        }
        ne++;
        if (j - i == 1) {
            boundary++;
            ins_uf_union(parent, (uint32_t)index_of(verts, nv, (uint32_t)(edges[i].key >> 32)),
                         (uint32_t)index_of(verts, nv, (uint32_t)edges[i].key));
        } else if (j - i == 2) {
            ins_uf_union(fparent, (uint32_t)(edges[i].corner / 3), (uint32_t)(edges[i + 1].corner / 3));
        } else {
            bad++;
        }
        i = j;
    }
    /* Boundary loops: components of the boundary-edge graph; face components by edges. */
    size_t loops = 0, pieces = 0;
    for (size_t i = 0; i < 3 * n; i++) {
        edges[i].corner = 0; /* reuse as a "vertex is on the boundary" mark below */
    }
    unsigned char *on_boundary = calloc(nv ? nv : 1, 1);
    if (!on_boundary) {
        free(verts), free(edges), free(parent), free(fparent);
        return -1;
    }
    for (size_t i = 0; i < 3 * n;) {
        size_t j = i;
        while (j < 3 * n && edges[j].key == edges[i].key) {
            j++;
        }
        if (j - i == 1) {
            on_boundary[index_of(verts, nv, (uint32_t)(edges[i].key >> 32))] = 1;
        }
        i = j;
    }
    for (size_t i = 0; i < nv; i++) {
        loops += on_boundary[i] && ins_uf_find(parent, (uint32_t)i) == i;
    }
    for (size_t i = 0; i < n; i++) {
        pieces += ins_uf_find(fparent, (uint32_t)i) == i;
    }
    long long chi = (long long)nv - (long long)ne + (long long)n;
    free(verts), free(edges), free(parent), free(fparent), free(on_boundary);
    return bad == 0 && boundary > 0 && loops == 1 && pieces == 1 && chi == 1;
}

/* ---------------------------------------------------------------- splitting */

typedef struct proj_rec {
    double t;
    uint32_t face;
} proj_rec;

static int by_t(const void *a, const void *b)
{
    const proj_rec *x = a, *y = b;
    if (x->t != y->t) {
        return x->t < y->t ? -1 : 1;
    }
    return x->face < y->face ? -1 : (x->face > y->face);
}

/* Principal axis of the face centroids (power iteration on the covariance). */
static void principal_axis(const atlas_geom *g, const atlas_chart *c, double *mean, double *axis)
{
    double cov[9] = {0}, w = 0;
    mean[0] = mean[1] = mean[2] = 0;
    for (size_t i = 0; i < c->num_faces; i++) {
        const double *x = g->centroid + 3 * (size_t)c->faces[i];
        for (int k = 0; k < 3; k++) {
            mean[k] += x[k];
        }
        w += 1;
    }
    for (int k = 0; k < 3; k++) {
        mean[k] /= w;
    }
    for (size_t i = 0; i < c->num_faces; i++) {
        const double *x = g->centroid + 3 * (size_t)c->faces[i];
        for (int a = 0; a < 3; a++) {
            for (int b = 0; b < 3; b++) {
                cov[3 * a + b] += (x[a] - mean[a]) * (x[b] - mean[b]);
            }
        }
    }
    double v[3] = {0.577, 0.578, 0.579};
    for (int it = 0; it < 60; it++) {
        double nv[3];
        for (int a = 0; a < 3; a++) {
            nv[a] = cov[3 * a] * v[0] + cov[3 * a + 1] * v[1] + cov[3 * a + 2] * v[2];
        }
        double len = sqrt(atlas_dot3(nv, nv));
        if (!(len > 0)) {
            break;
        }
        for (int a = 0; a < 3; a++) {
            v[a] = nv[a] / len;
        }
    }
    memcpy(axis, v, sizeof v);
}

int atlas_chart_split(const atlas_geom *g, const atlas_chart *c, atlas_chart_list *out)
{
    size_t n = c->num_faces;
    ATLAS_ASSERT(n >= 2);
    proj_rec *rec = malloc(n * sizeof *rec);
    uint32_t *sorted = malloc(n * sizeof *sorted);  /* chart faces, ascending */
    unsigned char *side = malloc(n);                 /* by position in `sorted` */
    uint32_t *parent = malloc(n * sizeof *parent);
    size_t *slot = malloc(n * sizeof *slot);
    if (!rec || !sorted || !side || !parent || !slot) {
        free(rec), free(sorted), free(side), free(parent), free(slot);
        return 0;
    }
    double mean[3], axis[3];
    principal_axis(g, c, mean, axis);
    for (size_t i = 0; i < n; i++) {
        const double *x = g->centroid + 3 * (size_t)c->faces[i];
        double d[3] = {x[0] - mean[0], x[1] - mean[1], x[2] - mean[2]};
        rec[i].t = atlas_dot3(d, axis);
        rec[i].face = c->faces[i];
        sorted[i] = c->faces[i];
    }
    qsort(rec, n, sizeof *rec, by_t);
    qsort(sorted, n, sizeof *sorted, cmp_u32);
    for (size_t i = 0; i < n; i++) {
        side[index_of(sorted, n, rec[i].face)] = i >= n / 2;
        parent[i] = (uint32_t)i;
    }
    for (size_t i = 0; i < n; i++) {
        for (int k = 0; k < 3; k++) {
            int64_t nb = g->adj[3 * (size_t)sorted[i] + k];
            size_t j = nb >= 0 ? index_of(sorted, n, (uint32_t)nb) : SIZE_MAX;
            if (j != SIZE_MAX && side[j] == side[i]) {
                ins_uf_union(parent, (uint32_t)i, (uint32_t)j);
            }
        }
    }
    /* One new chart per component, faces in ascending order. */
    size_t first = out->count;
    int ok = 1;
    for (size_t i = 0; ok && i < n; i++) {
        if (ins_uf_find(parent, (uint32_t)i) == i) {
            size_t size = 0;
            for (size_t j = i; j < n; j++) {
                size += ins_uf_find(parent, (uint32_t)j) == i;
            }
            uint32_t *faces = malloc(size * sizeof *faces);
            ok = faces && atlas_chart_list_push(out, faces, 0, c->axis);
            slot[i] = out->count - 1;
        }
    }
    for (size_t i = 0; ok && i < n; i++) {
        atlas_chart *piece = &out->charts[slot[ins_uf_find(parent, (uint32_t)i)]];
        piece->faces[piece->num_faces++] = sorted[i];
    }
    (void)first;
    free(rec), free(sorted), free(side), free(parent), free(slot);
    return ok;
}
