/* mc_gen_tables: derives the marching cubes tables (mc_tables.h) from the cube alone.
 *
 *   mc_gen_tables                 prints the table file
 *   mc_gen_tables --write FILE    writes it to FILE
 *   mc_gen_tables --check FILE    exits 1 (saying so) unless FILE holds exactly that text
 *
 * For each of the 256 inside/outside cases and each way of deciding its ambiguous faces:
 *   1. On each face, taken counter-clockwise as seen from outside the cube, an edge whose
 *      sign changes is "out->in" or "in->out". A face with two such edges gets one segment,
 *      from its out->in edge to its in->out edge: the inside corners are then on its right
 *      seen from outside, which makes the surface's normals point from inside to outside.
 *      A face with four (inside corners on one diagonal) is ambiguous; its decision says
 *      whether its two inside corners are connected (two segments cutting off the outside
 *      corners) or not (two segments cutting off the inside corners).
 *   2. Every crossing edge starts one segment (on the face where it is out->in) and ends
 *      one (the other face), so the segments form closed directed polygons.
 *   3. Each polygon is triangulated keeping its direction, by the triangulation with the
 *      least total diagonal length (edge midpoints standing for the vertices), never using
 *      a diagonal between two vertices of one ambiguous face: the cube on the other side of
 *      that face could pick the same pair, and the edge would then have four triangles.
 *      Where no such triangulation exists, a diagonal may join the two edges around an
 *      uncut corner of an ambiguous face, each of the two cubes sharing the face getting
 *      its own corner of the two (see diagonal_allowed).
 * Both cubes that share a face see the same four samples and so the same decision, and
 * their segments on it are the same, in opposite directions: the surface is closed. */
#include "mc_impl.h"

#include <math.h>
#include <stdarg.h>
#include <string.h>

#define CAP_TRI 16
#define CAP_ENTRIES 4096

typedef struct {
    int n_tri;
    int tri[3 * CAP_TRI];
} entry;

static entry entries[CAP_ENTRIES];
static int n_entries;
static int case_first[256], case_ambiguous[256];

static int inside(int cs, int c) { return (cs >> c) & 1; }

/* Face f's corners, counter-clockwise seen from outside: axes (u, v, a) are right-handed,
 * so (0,0) (1,0) (1,1) (0,1) in (u, v) turns around +a; the low face runs it backwards. */
static void face_corners(int f, int q[4])
{
    static const int uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    int a = f >> 1, side = f & 1, u = (a + 1) % 3, v = (a + 2) % 3;
    for (int k = 0; k < 4; k++) {
        int idx = side ? k : (4 - k) % 4;
        q[k] = (side << a) | (uv[idx][0] << u) | (uv[idx][1] << v);
    }
}

/* The edge between corners c1 and c2 (which differ in one bit). */
static int edge_between(int c1, int c2)
{
    int d = c1 ^ c2, a = (d == 1) ? 0 : (d == 2) ? 1 : 2;
    INS_MC_ASSERT(d == 1 || d == 2 || d == 4);
    return mc_edge_of(c1, a);
}

static int face_crossings(int cs, int f)
{
    int q[4], n = 0;
    face_corners(f, q);
    for (int k = 0; k < 4; k++)
        n += inside(cs, q[k]) != inside(cs, q[(k + 1) % 4]);
    return n;
}

/* Faces that edge e lies on (two). */
static void edge_faces(int e, int faces[2])
{
    int a = mc_edge_axis(e), c = mc_edge_corner0(e), n = 0;
    for (int b = 0; b < 3; b++)
        if (b != a)
            faces[n++] = 2 * b + ((c >> b) & 1);
}

/* The corner that edges e1 and e2 share, or -1. */
static int shared_corner(int e1, int e2)
{
    int a1 = mc_edge_axis(e1), a2 = mc_edge_axis(e2);
    int c1[2] = {mc_edge_corner0(e1), mc_edge_corner0(e1) | (1 << a1)};
    int c2[2] = {mc_edge_corner0(e2), mc_edge_corner0(e2) | (1 << a2)};
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            if (c1[i] == c2[j])
                return c1[i];
    return -1;
}

/* May a diagonal join edges e1 and e2 (not joined by a segment)? On tier 0 never across
 * an ambiguous face. On tier 1 a diagonal across ambiguous face f may join the two edges
 * around one corner that no segment cuts off; of the two such corners (one diagonal of
 * the face) the cube below the face (f is its high face) may use the one with v = 0 and
 * the cube above the one with v = 1, (u, v) = axes (a + 1, a + 2) % 3 of face axis a. The
 * two cubes never use the same pair; pairs of opposite edges are never used. */
static int diagonal_allowed(int amb, int e1, int e2, int tier)
{
    int f1[2], f2[2];
    edge_faces(e1, f1);
    edge_faces(e2, f2);
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            int f = f1[i];
            if (f != f2[j] || !((amb >> f) & 1))
                continue;
            if (tier == 0)
                return 0;
            int c = shared_corner(e1, e2);
            if (c < 0)
                return 0;
            int v = (f / 2 + 2) % 3, cv = (c >> v) & 1;
            if ((f & 1) ? cv != 0 : cv != 1)
                return 0;
        }
    return 1;
}

/* Twice the midpoint of edge e. */
static void edge_mid2(int e, int m[3])
{
    int a = mc_edge_axis(e), c = mc_edge_corner0(e);
    for (int b = 0; b < 3; b++)
        m[b] = (b == a) ? 1 : 2 * ((c >> b) & 1);
}

static double edge_dist(int e1, int e2)
{
    int m1[3], m2[3], s = 0;
    edge_mid2(e1, m1);
    edge_mid2(e2, m2);
    for (int b = 0; b < 3; b++)
        s += (m1[b] - m2[b]) * (m1[b] - m2[b]);
    return sqrt((double)s);
}

/* Minimum-length triangulation of polygon p[n] (dynamic programming over intervals). */
static double cost[12][12];
static int split[12][12];

static int triangulate(const int *p, int n, int amb, int tier)
{
    for (int len = 1; len < n; len++)
        for (int i = 0; i + len < n; i++) {
            int j = i + len;
            split[i][j] = -1;
            if (len == 1) {
                cost[i][j] = 0;
                continue;
            }
            /* (i, j) is a diagonal unless it closes the polygon. */
            int is_side = (i == 0 && j == n - 1);
            if (!is_side && !diagonal_allowed(amb, p[i], p[j], tier)) {
                cost[i][j] = INFINITY;
                continue;
            }
            double best = INFINITY;
            for (int k = i + 1; k < j; k++) {
                double c = cost[i][k] + cost[k][j];
                if (c < best) {
                    best = c;
                    split[i][j] = k;
                }
            }
            cost[i][j] = best + (is_side ? 0 : edge_dist(p[i], p[j]));
        }
    return isfinite(cost[0][n - 1]);
}

static void emit_triangles(entry *en, const int *p, int i, int j)
{
    if (j - i < 2)
        return;
    int k = split[i][j];
    INS_MC_ASSERT(k > i && k < j && en->n_tri < CAP_TRI);
    int *t = en->tri + 3 * en->n_tri++;
    t[0] = p[i];
    t[1] = p[k];
    t[2] = p[j];
    emit_triangles(en, p, i, k);
    emit_triangles(en, p, k, j);
}

/* Builds the entry of case cs with ambiguous faces amb decided by `decisions` (bit i: the
 * i-th ambiguous face, in increasing face order, connects its inside corners). */
static void build_entry(entry *en, int cs, int amb, int decisions)
{
    int next[12], in_degree[12] = {0};
    for (int e = 0; e < 12; e++)
        next[e] = -1;
    int bit = 0;
    for (int f = 0; f < 6; f++) {
        int q[4], n = face_crossings(cs, f);
        face_corners(f, q);
        if (n == 0)
            continue;
        if (n == 2) {
            int o2i = -1, i2o = -1;
            for (int k = 0; k < 4; k++) {
                int a = q[k], b = q[(k + 1) % 4];
                if (!inside(cs, a) && inside(cs, b))
                    o2i = edge_between(a, b);
                if (inside(cs, a) && !inside(cs, b))
                    i2o = edge_between(a, b);
            }
            INS_MC_ASSERT(o2i >= 0 && i2o >= 0 && next[o2i] < 0);
            next[o2i] = i2o;
            continue;
        }
        INS_MC_ASSERT(n == 4 && ((amb >> f) & 1));
        int r = inside(cs, q[0]) ? 0 : 1, E[4];
        for (int k = 0; k < 4; k++)
            E[k] = edge_between(q[(r + k) % 4], q[(r + k + 1) % 4]);
        /* E0, E2 are in->out; E1, E3 out->in. */
        int connected = (decisions >> bit++) & 1;
        int from[2] = {E[1], E[3]};
        int to[2] = {connected ? E[0] : E[2], connected ? E[2] : E[0]};
        for (int s = 0; s < 2; s++) {
            INS_MC_ASSERT(next[from[s]] < 0);
            next[from[s]] = to[s];
        }
    }
    for (int e = 0; e < 12; e++)
        if (next[e] >= 0)
            in_degree[next[e]]++;
    for (int e = 0; e < 12; e++) {
        int c0 = mc_edge_corner0(e), c1 = c0 | (1 << mc_edge_axis(e));
        int crossing = inside(cs, c0) != inside(cs, c1);
        INS_MC_ASSERT(crossing == (next[e] >= 0) && in_degree[e] == crossing);
    }

    en->n_tri = 0;
    int visited[12] = {0};
    for (int e0 = 0; e0 < 12; e0++) {
        if (next[e0] < 0 || visited[e0])
            continue;
        int p[12], n = 0;
        for (int e = e0; !visited[e]; e = next[e]) {
            visited[e] = 1;
            p[n++] = e;
        }
        INS_MC_ASSERT(n >= 3);
        int ok = triangulate(p, n, amb, 0) || triangulate(p, n, amb, 1);
        INS_MC_ASSERT(ok);
        emit_triangles(en, p, 0, n - 1);
    }
}

static void build_all(void)
{
    n_entries = 0;
    for (int cs = 0; cs < 256; cs++) {
        int amb = 0, k = 0;
        for (int f = 0; f < 6; f++)
            if (face_crossings(cs, f) == 4) {
                amb |= 1 << f;
                k++;
            }
        case_ambiguous[cs] = amb;
        case_first[cs] = n_entries;
        for (int d = 0; d < (1 << k); d++) {
            INS_MC_ASSERT(n_entries < CAP_ENTRIES);
            build_entry(&entries[n_entries++], cs, amb, d);
        }
    }
}

/* A growable string. */
typedef struct {
    char *s;
    size_t n, cap;
} text;

static void put(text *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void put(text *t, const char *fmt, ...)
{
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int m = vsnprintf(t->s + t->n, t->cap - t->n, fmt, ap);
        va_end(ap);
        INS_MC_ASSERT(m >= 0);
        if (t->n + (size_t)m < t->cap) {
            t->n += (size_t)m;
            return;
        }
        t->cap = 2 * t->cap + (size_t)m + 1024;
        t->s = realloc(t->s, t->cap);
        INS_MC_ASSERT(t->s);
    }
}

static void put_array(text *t, const char *decl, const int *v, int n, int per_line)
{
    put(t, "%s = {", decl);
    for (int i = 0; i < n; i++)
        put(t, "%s%d%s", i % per_line == 0 ? "\n    " : " ", v[i], i + 1 < n ? "," : "\n");
    put(t, "};\n\n");
}

static text render(void)
{
    text t = {0};
    int max_tri = 0;
    for (int i = 0; i < n_entries; i++)
        if (entries[i].n_tri > max_tri)
            max_tri = entries[i].n_tri;
    put(&t, "/* Marching cubes tables. Generated by mesher/mc_gen_tables.c: do not edit;\n"
            " * regenerate with `cmake --build build --target mc_tables_regen`.\n"
            " * Conventions (corners, edges, faces): mesher/mc_impl.h. */\n"
            "#ifndef INS_MC_TABLES_H\n#define INS_MC_TABLES_H\n\n#include <stdint.h>\n\n");
    put(&t, "#define MC_N_ENTRIES %d\n#define MC_MAX_TRIANGLES %d\n\n", n_entries, max_tri);
    put(&t, "/* Per case: bit f set when face f is ambiguous (decided from the samples). */\n");
    put_array(&t, "static const uint8_t mc_case_ambiguous[256]", case_ambiguous, 256, 16);
    put(&t, "/* Per case: its first entry; add bit i when the i-th ambiguous face (in increasing\n"
            " * face order) connects its two inside corners. */\n");
    put_array(&t, "static const uint16_t mc_case_first[256]", case_first, 256, 16);
    int *nt = malloc(sizeof(int) * (size_t)n_entries);
    INS_MC_ASSERT(nt);
    for (int i = 0; i < n_entries; i++)
        nt[i] = entries[i].n_tri;
    put(&t, "/* Per entry: number of triangles. */\n");
    put_array(&t, "static const uint8_t mc_entry_n_triangles[MC_N_ENTRIES]", nt, n_entries, 32);
    free(nt);
    put(&t, "/* Per entry: triangles as edge triples, normals from inside to outside. */\n");
    put(&t, "static const uint8_t mc_entry_triangles[MC_N_ENTRIES][3 * MC_MAX_TRIANGLES] = {\n");
    for (int i = 0; i < n_entries; i++) {
        put(&t, "    {");
        for (int k = 0; k < 3 * entries[i].n_tri; k++)
            put(&t, "%s%d", k ? ", " : "", entries[i].tri[k]);
        put(&t, "},\n");
    }
    put(&t, "};\n\n#endif /* INS_MC_TABLES_H */\n");
    return t;
}

int main(int argc, char **argv)
{
    build_all();
    text t = render();
    if (argc == 1) {
        fwrite(t.s, 1, t.n, stdout);
        free(t.s);
        return 0;
    }
    if (argc == 3 && strcmp(argv[1], "--write") == 0) {
        FILE *f = fopen(argv[2], "wb");
        if (!f || fwrite(t.s, 1, t.n, f) != t.n || fclose(f) != 0) {
            fprintf(stderr, "mc_gen_tables: cannot write %s\n", argv[2]);
            return 1;
        }
        free(t.s);
        return 0;
    }
    if (argc == 3 && strcmp(argv[1], "--check") == 0) {
        FILE *f = fopen(argv[2], "rb");
        if (!f) {
            fprintf(stderr, "mc_gen_tables: cannot read %s\n", argv[2]);
            return 1;
        }
        char *buf = malloc(t.n + 2);
        INS_MC_ASSERT(buf);
        size_t got = fread(buf, 1, t.n + 1, f);
        fclose(f);
        int same = got == t.n && memcmp(buf, t.s, t.n) == 0;
        free(buf);
        free(t.s);
        if (!same) {
            fprintf(stderr, "mc_gen_tables: %s differs from the generated tables "
                            "(cmake --build build --target mc_tables_regen)\n", argv[2]);
            return 1;
        }
        printf("mc_gen_tables: %s is current (%d entries)\n", argv[2], n_entries);
        return 0;
    }
    fprintf(stderr, "usage: mc_gen_tables [--write FILE | --check FILE]\n");
    return 2;
}
