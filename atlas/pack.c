/* Packing charts into one square atlas: each chart turned to its principal axes with the
 * long side horizontal, then bottom-left skyline packing (tallest first; each box
 * upright or turned, wherever its top lands lowest) of texel rectangles at one common
 * scale, the largest that fits (bisection). Every chart keeps `padding` texels to its neighbours and padding / 2 to
 * the border, so dilation has room and bilinear or mip-mapped lookups do not bleed. */
#include "atlas_impl.h"

#include <stdint.h>
#include <string.h>

typedef struct box {
    double w, h;     /* extent in 3D units after the turn */
    size_t chart;
    int x, y;        /* placed texel corner */
    int turned;      /* placed turned by 90 degrees */
} box;

static int by_height(const void *a, const void *b)
{
    const box *x = a, *y = b;
    if (x->h != y->h) {
        return x->h > y->h ? -1 : 1;
    }
    return x->chart < y->chart ? -1 : (x->chart > y->chart);
}

/* Turns chart uv to principal axes, long side along u, and moves its corner to 0. */
static void normalise_chart(atlas_param *p, double *w, double *h)
{
    size_t n = p->num_verts;
    double mx = 0, my = 0, cxx = 0, cxy = 0, cyy = 0;
    for (size_t i = 0; i < n; i++) {
        mx += p->uv[2 * i] / n, my += p->uv[2 * i + 1] / n;
    }
    for (size_t i = 0; i < n; i++) {
        double dx = p->uv[2 * i] - mx, dy = p->uv[2 * i + 1] - my;
        cxx += dx * dx, cxy += dx * dy, cyy += dy * dy;
    }
    double ang = 0.5 * atan2(2 * cxy, cxx - cyy), c = cos(ang), s = sin(ang);
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (size_t i = 0; i < n; i++) {
        double dx = p->uv[2 * i] - mx, dy = p->uv[2 * i + 1] - my;
        /* A rotation (no mirror) keeps faces counter-clockwise. */
        p->uv[2 * i] = c * dx + s * dy;
        p->uv[2 * i + 1] = -s * dx + c * dy;
        for (int k = 0; k < 2; k++) {
            lo[k] = fmin(lo[k], p->uv[2 * i + k]);
            hi[k] = fmax(hi[k], p->uv[2 * i + k]);
        }
    }
    int turn = hi[1] - lo[1] > hi[0] - lo[0];
    for (size_t i = 0; i < n; i++) {
        double u = p->uv[2 * i] - lo[0], v = p->uv[2 * i + 1] - lo[1];
        if (turn) { /* +90 degrees: (u, v) -> (H - v, u) */
            p->uv[2 * i] = (hi[1] - lo[1]) - v;
            p->uv[2 * i + 1] = u;
        } else {
            p->uv[2 * i] = u;
            p->uv[2 * i + 1] = v;
        }
    }
    *w = turn ? hi[1] - lo[1] : hi[0] - lo[0];
    *h = turn ? hi[0] - lo[0] : hi[1] - lo[1];
}

static int footprint(double extent, double scale)
{
    return (int)ceil(extent * scale) + 1;
}

typedef struct segment {
    int x, w, y; /* the skyline is at height y over [x, x + w) */
} segment;

/* Bottom-left skyline packing of the boxes (tallest first) at `scale`, each box upright
 * or turned, whichever lands lower; 1 when all fit. `sky` holds 4 n + 4 segments. */
static int skyline_pack(box *boxes, size_t n, double scale, int size, int padding, segment *sky)
{
    const int lo = padding / 2, limit = size - padding / 2;
    size_t ns = 1;
    /* The trailing padding of a box may run past the border by `padding`. */
    sky[0] = (segment){lo, limit - lo + padding, lo};
    for (size_t i = 0; i < n; i++) {
        int best_top = INT32_MAX, best_x = 0, best_y = 0, best_turn = 0, best_w = 0, best_h = 0;
        for (int turn = 0; turn < 2; turn++) {
            int w = footprint(turn ? boxes[i].h : boxes[i].w, scale) + padding;
            int h = footprint(turn ? boxes[i].w : boxes[i].h, scale);
            for (size_t s = 0; s < ns; s++) {
                int x = sky[s].x, y = 0;
                if (x + w > limit + padding) {
                    break;
                }
                for (size_t t = s; t < ns && sky[t].x < x + w; t++) {
                    y = sky[t].y > y ? sky[t].y : y;
                }
                if (y + h <= limit && (y + h < best_top || (y + h == best_top && x < best_x))) {
                    best_top = y + h, best_x = x, best_y = y, best_turn = turn;
                    best_w = w, best_h = h;
                }
            }
        }
        if (best_top == INT32_MAX) {
            return 0;
        }
        boxes[i].x = best_x;
        boxes[i].y = best_y;
        boxes[i].turned = best_turn;
        /* New skyline: segments left of the box, the box's top (plus padding), the rest. */
        segment *next = sky + (2 * n + 2);
        size_t nn = 0;
        int x1 = best_x + best_w, inserted = 0;
        const segment top = {best_x, best_w, best_y + best_h + padding};
        for (size_t s = 0; s < ns; s++) {
            int sx0 = sky[s].x, sx1 = sky[s].x + sky[s].w;
            if (sx1 <= best_x) {
                next[nn++] = sky[s];
                continue;
            }
            if (sx0 >= x1) {
                if (!inserted) {
                    next[nn++] = top, inserted = 1;
                }
                next[nn++] = sky[s];
                continue;
            }
            if (sx0 < best_x) {
                next[nn++] = (segment){sx0, best_x - sx0, sky[s].y};
            }
            if (!inserted) {
                next[nn++] = top, inserted = 1;
            }
            if (sx1 > x1) {
                next[nn++] = (segment){x1, sx1 - x1, sky[s].y};
            }
        }
        if (!inserted) {
            next[nn++] = top;
        }
        /* Merge neighbours of equal height. */
        ns = 0;
        for (size_t s = 0; s < nn; s++) {
            if (ns > 0 && sky[ns - 1].y == next[s].y) {
                sky[ns - 1].w += next[s].w;
            } else {
                sky[ns++] = next[s];
            }
        }
    }
    return 1;
}

double atlas_pack(atlas_param *params, size_t count, int size, int padding)
{
    box *boxes = malloc((count ? count : 1) * sizeof *boxes);
    if (!boxes) {
        return -1;
    }
    double area = 0;
    for (size_t i = 0; i < count; i++) {
        normalise_chart(&params[i], &boxes[i].w, &boxes[i].h);
        boxes[i].chart = i;
        area += boxes[i].w * boxes[i].h;
    }
    qsort(boxes, count, sizeof *boxes, by_height);
    segment *sky = malloc((4 * count + 4) * sizeof *sky);
    if (!sky) {
        free(boxes);
        return -1;
    }
    double lo = 0, hi = area > 0 ? size / sqrt(area) : 1;
    if (!skyline_pack(boxes, count, 0, size, padding, sky)) {
        free(boxes);
        free(sky);
        return 0;
    }
    for (int it = 0; it < 40; it++) {
        double mid = 0.5 * (lo + hi);
        if (skyline_pack(boxes, count, mid, size, padding, sky)) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    if (!(lo > 0)) {
        free(boxes);
        free(sky);
        return 0;
    }
    skyline_pack(boxes, count, lo, size, padding, sky);
    free(sky);
    for (size_t i = 0; i < count; i++) {
        atlas_param *p = &params[boxes[i].chart];
        double w = boxes[i].w, h = boxes[i].h;
        if (boxes[i].turned) { /* +90 degrees: (u, v) -> (h - v, u), no mirror */
            for (size_t v = 0; v < p->num_verts; v++) {
                double u = p->uv[2 * v];
                p->uv[2 * v] = h - p->uv[2 * v + 1];
                p->uv[2 * v + 1] = u;
            }
            w = boxes[i].h, h = boxes[i].w;
        }
        /* Centre the chart in its footprint, then to [0, 1]. */
        double ox = boxes[i].x + 0.5 * (footprint(w, lo) - w * lo);
        double oy = boxes[i].y + 0.5 * (footprint(h, lo) - h * lo);
        for (size_t v = 0; v < p->num_verts; v++) {
            p->uv[2 * v] = (ox + p->uv[2 * v] * lo) / size;
            p->uv[2 * v + 1] = (oy + p->uv[2 * v + 1] * lo) / size;
        }
    }
    free(boxes);
    return lo;
}
