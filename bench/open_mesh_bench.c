/* How far winding-number labels of an open mesh agree with the closed mesh's: the
 * measurement behind INS_SAMPLE_MAX_HOLE_FRACTION (sample/README.md, "Open meshes").
 *
 * For each closed mesh (the procedural character, and a glTF character's welded mesh when
 * one is given), SPEC 4's 200K points are drawn and labelled once on the closed mesh. Then
 * holes are cut: K seed faces (random ones, or the faces at the mesh's extremities: hand
 * tips, head, feet, where the surface curves most), each grown over shared edges, nearest
 * faces to its seed first, until the faces removed make up a given share of the area. The
 * same points are labelled on the open mesh and compared. Printed per trial: the area
 * removed, what ins_sample_mesh_inspect estimates from the holes' borders alone
 * (hole_fraction, boundary edges and length relative to the height), the agreement over
 * all points and per half, the labelling time, and a check of the far-field expansion on
 * the open mesh: the largest |w_tree - w_exact| over the points nearest a wrong decision.
 *
 * Usage: open_mesh_bench [--gltf FILE.glb] [--trials N] [--points N] [--threads N]
 * (threads default 1: this is a measurement, not a speed test). */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ins_sample.h"
#include "ins_synth.h"

typedef struct mesh {
    const char *name;
    const float *v;
    const uint32_t *f;
    size_t nv, nf;
} mesh;

static void *must(void *p)
{
    if (!p) {
        fprintf(stderr, "open_mesh_bench: out of memory\n");
        exit(1);
    }
    return p;
}

static double face_area(const mesh *m, size_t f, double centroid[3])
{
    const float *a = m->v + 3 * (size_t)m->f[3 * f], *b = m->v + 3 * (size_t)m->f[3 * f + 1],
                *c = m->v + 3 * (size_t)m->f[3 * f + 2];
    double e1[3], e2[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = (double)b[k] - a[k];
        e2[k] = (double)c[k] - a[k];
        if (centroid) centroid[k] = ((double)a[k] + b[k] + c[k]) / 3;
    }
    double x = e1[1] * e2[2] - e1[2] * e2[1], y = e1[2] * e2[0] - e1[0] * e2[2],
           z = e1[0] * e2[1] - e1[1] * e2[0];
    return 0.5 * sqrt(x * x + y * y + z * z);
}

/* Face adjacency over shared edges: adj[3 f + k] is the face across edge k of f, or
 * UINT32_MAX. Edges are matched by sorting (lo, hi, face, k). */
typedef struct half {
    uint64_t key;
    uint32_t face, k;
} half;

static int half_cmp(const void *pa, const void *pb)
{
    const half *a = pa, *b = pb;
    if (a->key != b->key) return a->key < b->key ? -1 : 1;
    return a->face < b->face ? -1 : (a->face > b->face);
}

static uint32_t *adjacency(const mesh *m)
{
    size_t n = 3 * m->nf;
    half *h = must(malloc(n * sizeof *h));
    uint32_t *adj = must(malloc(n * sizeof *adj));
    for (size_t f = 0; f < m->nf; f++) {
        for (uint32_t k = 0; k < 3; k++) {
            uint32_t a = m->f[3 * f + k], b = m->f[3 * f + (k + 1) % 3];
            uint64_t lo = a < b ? a : b, hi = a < b ? b : a;
            h[3 * f + k] = (half){lo << 32 | hi, (uint32_t)f, k};
            adj[3 * f + k] = UINT32_MAX;
        }
    }
    qsort(h, n, sizeof *h, half_cmp);
    for (size_t i = 0; i + 1 < n; i++) {
        if (h[i].key == h[i + 1].key) { /* a closed manifold mesh: pairs */
            adj[3 * (size_t)h[i].face + h[i].k] = h[i + 1].face;
            adj[3 * (size_t)h[i + 1].face + h[i + 1].k] = h[i].face;
            i++;
        }
    }
    free(h);
    return adj;
}

/* A binary min-heap of (distance, face). */
typedef struct heap {
    double *d;
    uint32_t *f;
    size_t n;
} heap;

static void heap_push(heap *h, double d, uint32_t f)
{
    size_t i = h->n++;
    while (i > 0 && h->d[(i - 1) / 2] > d) {
        h->d[i] = h->d[(i - 1) / 2];
        h->f[i] = h->f[(i - 1) / 2];
        i = (i - 1) / 2;
    }
    h->d[i] = d;
    h->f[i] = f;
}

static uint32_t heap_pop(heap *h)
{
    uint32_t top = h->f[0];
    double d = h->d[--h->n];
    uint32_t f = h->f[h->n];
    size_t i = 0;
    for (;;) {
        size_t c = 2 * i + 1;
        if (c >= h->n) break;
        if (c + 1 < h->n && h->d[c + 1] < h->d[c]) c++;
        if (h->d[c] >= d) break;
        h->d[i] = h->d[c];
        h->f[i] = h->f[c];
        i = c;
    }
    if (h->n) {
        h->d[i] = d;
        h->f[i] = f;
    }
    return top;
}

/* Marks removed[] faces: from each seed, faces reachable over shared edges, nearest (by
 * centroid) to the seed's centroid first, until that hole has `each` of area. */
static void grow_holes(unsigned char *removed, const mesh *m, const uint32_t *adj,
                       const uint32_t *seeds, int k, double each)
{
    heap h = {must(malloc(3 * m->nf * sizeof(double))), must(malloc(3 * m->nf * sizeof(uint32_t))), 0};
    unsigned char *queued = must(calloc(m->nf, 1));
    for (int s = 0; s < k; s++) {
        memset(queued, 0, m->nf);
        double c0[3], got = 0;
        face_area(m, seeds[s], c0);
        h.n = 0;
        heap_push(&h, 0, seeds[s]);
        queued[seeds[s]] = 1;
        while (h.n > 0 && got < each) {
            uint32_t f = heap_pop(&h);
            double c[3];
            double a = face_area(m, f, c);
            if (!removed[f]) {
                removed[f] = 1;
                got += a;
            }
            for (int e = 0; e < 3; e++) {
                uint32_t g = adj[3 * (size_t)f + e];
                if (g == UINT32_MAX || queued[g]) continue;
                queued[g] = 1;
                double cg[3];
                face_area(m, g, cg);
                double d2 = 0;
                for (int i = 0; i < 3; i++) d2 += (cg[i] - c0[i]) * (cg[i] - c0[i]);
                heap_push(&h, d2, g);
            }
        }
    }
    free(h.d);
    free(h.f);
    free(queued);
}

static uint64_t rng_state;
static uint64_t rng_next(void)
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* A face drawn with probability proportional to its area. */
static uint32_t random_face(const double *cumulative, size_t nf)
{
    double u = (double)(rng_next() >> 11) / 9007199254740992.0 * cumulative[nf - 1];
    size_t lo = 0, hi = nf - 1;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (cumulative[mid] < u) lo = mid + 1;
        else hi = mid;
    }
    return (uint32_t)lo;
}

/* The faces whose centroids are farthest along -x, +x, +y, -y, +z, -z (up to k of them). */
static int extreme_faces(uint32_t *out, const mesh *m, int k)
{
    static const int axis[6] = {0, 0, 1, 1, 2, 2};
    static const double sign[6] = {-1, 1, 1, -1, 1, -1};
    int n = 0;
    for (int e = 0; e < 6 && n < k; e++) {
        double best = -INFINITY;
        uint32_t arg = 0;
        for (size_t f = 0; f < m->nf; f++) {
            double c[3];
            face_area(m, f, c);
            if (sign[e] * c[axis[e]] > best) best = sign[e] * c[axis[e]], arg = (uint32_t)f;
        }
        out[n++] = arg;
    }
    return n;
}

typedef struct closed_set {
    ins_sample_set set;
    double area, height;
} closed_set;

static void run_mesh(const mesh *m, int trials, size_t points, int threads)
{
    ins_sample_options o = {.num_points = points, .seed = 1, .num_threads = threads};
    closed_set cs;
    ins_sample_mesh_report rep;
    if (ins_sample_mesh_check(&rep, m->v, m->nv, m->f, m->nf) != INS_SAMPLE_STATUS_OK || !rep.watertight) {
        fprintf(stderr, "open_mesh_bench: %s is not closed: %s\n", m->name, ins_sample_last_error());
        exit(1);
    }
    if (ins_sample_frame(&cs.set, m->v, m->nv, m->f, m->nf, &o) != INS_SAMPLE_STATUS_OK) {
        fprintf(stderr, "open_mesh_bench: %s: %s\n", m->name, ins_sample_last_error());
        exit(1);
    }
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < m->nv; i++) {
        for (int k = 0; k < 3; k++) {
            lo[k] = fminf(lo[k], m->v[3 * i + k]);
            hi[k] = fmaxf(hi[k], m->v[3 * i + k]);
        }
    }
    cs.height = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    cs.area = rep.area;
    size_t n = cs.set.num_points, ns = cs.set.num_surface;
    printf("\n%s: %zu vertices, %zu faces, area %.4g, largest side H %.4g; %zu points (%zu surface)\n",
           m->name, m->nv, m->nf, cs.area, cs.height, n, ns);
    printf("%-8s %3s %9s | %9s %6s %7s | %8s %8s %8s | %6s %9s\n", "holes", "K", "removed%", "estimate%",
           "edges", "len/H", "agree%", "surf%", "unif%", "lab s", "max|dw|");

    uint32_t *adj = adjacency(m);
    double *cum = must(malloc(m->nf * sizeof *cum));
    for (size_t f = 0; f < m->nf; f++) cum[f] = (f ? cum[f - 1] : 0) + face_area(m, f, NULL);
    unsigned char *removed = must(malloc(m->nf));
    uint32_t *faces = must(malloc(3 * m->nf * sizeof *faces));
    uint8_t *labels = must(malloc(n));
    double *w = must(malloc(n * sizeof *w));
    const double shares[] = {0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.03, 0.05, 0.08};
    const int counts[] = {1, 4, 16};
    const int num_shares = (int)(sizeof shares / sizeof *shares);
    for (int mode = -1; mode < 2; mode++) { /* -1: nothing cut; 0: random seeds; 1: extremities */
        for (int ci = 0; ci < 3; ci++) {
            int k = counts[ci];
            if ((mode == 1 && k > 6) || (mode == -1 && ci > 0)) continue;
            int reps = mode == 0 ? trials : 1;
            for (int si = 0; si < (mode == -1 ? 1 : num_shares); si++) {
                for (int t = 0; t < reps; t++) {
                    rng_state = 1000003u * (uint64_t)(si + 1) + 7919u * (uint64_t)k + (uint64_t)t;
                    uint32_t seeds[16];
                    int ks = k;
                    if (mode == 0) {
                        for (int s = 0; s < k; s++) seeds[s] = random_face(cum, m->nf);
                    } else {
                        ks = extreme_faces(seeds, m, k);
                    }
                    memset(removed, 0, m->nf);
                    if (mode == -1) ks = 0;
                    else grow_holes(removed, m, adj, seeds, ks, shares[si] * cs.area / ks);
                    size_t kept = 0;
                    double gone = 0;
                    for (size_t f = 0; f < m->nf; f++) {
                        if (removed[f]) {
                            gone += face_area(m, f, NULL);
                            continue;
                        }
                        memcpy(faces + 3 * kept++, m->f + 3 * f, 3 * sizeof *faces);
                    }
                    ins_sample_mesh_report r;
                    if (ins_sample_mesh_inspect(&r, m->v, m->nv, faces, kept) != INS_SAMPLE_STATUS_OK) {
                        fprintf(stderr, "open_mesh_bench: %s\n", ins_sample_last_error());
                        exit(1);
                    }
                    ins_sample_tree *tree = NULL;
                    if (ins_sample_tree_build(&tree, m->v, m->nv, faces, kept) != INS_SAMPLE_STATUS_OK) {
                        fprintf(stderr, "open_mesh_bench: %s\n", ins_sample_last_error());
                        exit(1);
                    }
                    double t0 = omp_get_wtime();
                    ins_sample_tree_label(tree, labels, cs.set.points, n, &o);
                    double secs = omp_get_wtime() - t0;
                    size_t same = 0, same_s = 0;
                    for (size_t i = 0; i < n; i++) {
                        int eq = labels[i] == cs.set.labels[i];
                        same += eq;
                        if (i < ns) same_s += eq;
                    }
                    /* The expansion against the exact sum, where it matters most: the
                     * points whose tree value is nearest the 0.2 band that is trusted
                     * (0.1 .. 0.2 from an integer), up to 400, and 100 others. */
                    ins_sample_tree_winding(tree, w, cs.set.points, n, 0, threads);
                    float pick[3 * 500];
                    size_t np = 0;
                    for (size_t i = 0; i < n && np < 400; i++) {
                        double d = fabs(fabs(w[i]) - nearbyint(fabs(w[i])));
                        if (d > 0.1 && d <= 0.2) memcpy(pick + 3 * np++, cs.set.points + 3 * i, 12);
                    }
                    size_t near_band = np;
                    for (size_t i = 0; np < near_band + 100; i += n / 100) memcpy(pick + 3 * np++, cs.set.points + 3 * i, 12);
                    double tw[500], ew[500], err = 0;
                    ins_sample_tree_winding(tree, tw, pick, np, 0, threads);
                    ins_sample_tree_winding(tree, ew, pick, np, INFINITY, threads);
                    for (size_t i = 0; i < np; i++) err = fmax(err, fabs(tw[i] - ew[i]));
                    ins_sample_tree_free(tree);
                    printf("%-8s %3d %9.3f | %9.3f %6zu %7.3f | %8.3f %8.3f %8.3f | %6.2f %9.4f\n",
                           mode == -1 ? "none" : mode == 0 ? "random" : "extreme", ks, 100 * gone / cs.area, 100 * r.hole_fraction,
                           r.boundary_edges, r.boundary_length / cs.height, 100.0 * same / n,
                           100.0 * same_s / ns, 100.0 * (same - same_s) / (n - ns), secs, err);
                    fflush(stdout);
                }
            }
        }
    }
    free(adj);
    free(cum);
    free(removed);
    free(faces);
    free(labels);
    free(w);
    ins_sample_set_free(&cs.set);
}

int main(int argc, char **argv)
{
    const char *gltf = NULL;
    int trials = 2, threads = 1;
    size_t points = INS_SAMPLE_DEFAULT_POINTS;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--gltf") && i + 1 < argc) gltf = argv[++i];
        else if (!strcmp(argv[i], "--trials") && i + 1 < argc) trials = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--points") && i + 1 < argc) points = (size_t)atol(argv[++i]);
        else if (!strcmp(argv[i], "--threads") && i + 1 < argc) threads = atoi(argv[++i]);
        else {
            fprintf(stderr, "usage: open_mesh_bench [--gltf FILE.glb] [--trials N] [--points N] [--threads N]\n");
            return 2;
        }
    }
    printf("open_mesh_bench: labels of the closed mesh's points on the mesh with holes cut in it\n"
           "removed%%: area cut away; estimate%%: ins_sample_mesh_inspect's hole_fraction (refused above %g%%);\n"
           "agree%%: same label as on the closed mesh (all points, surface half, uniform half);\n"
           "max|dw|: largest |tree - exact| winding number near the trusted band (labels differ only past 0.3)\n",
           100 * INS_SAMPLE_MAX_HOLE_FRACTION);
    ins_synth_character ch;
    if (ins_synth_character_procedural(&ch, &(ins_synth_procedural_options){.n_threads = threads})) {
        fprintf(stderr, "open_mesh_bench: %s\n", ins_last_error());
        return 1;
    }
    mesh m = {"procedural character", ch.mesh.positions, ch.mesh.faces, ch.mesh.num_vertices, ch.mesh.num_faces};
    run_mesh(&m, trials, points, threads);
    ins_synth_character_free(&ch);
    if (gltf) {
        if (ins_synth_character_gltf(&ch, NULL, gltf, NULL, 0)) {
            fprintf(stderr, "open_mesh_bench: %s\n", ins_last_error());
            return 1;
        }
        mesh g = {gltf, ch.mesh.positions, ch.mesh.faces, ch.mesh.num_vertices, ch.mesh.num_faces};
        const char *slash = strrchr(gltf, '/');
        if (slash) g.name = slash + 1;
        run_mesh(&g, trials, points, threads);
        ins_synth_character_free(&ch);
    }
    return 0;
}
