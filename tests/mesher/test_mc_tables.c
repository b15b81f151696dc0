/* The case table, checked exhaustively: within each entry the triangles close up except
 * along cube faces, and any two cubes that share a face (same four samples, same
 * decision) put the same segments on it in opposite directions and never the same
 * diagonal, so meshes are closed and edge-manifold whatever the field. */
#include "ins_test.h"
#include "mc_impl.h"
#include "mc_tables.h"

#include <string.h>

typedef struct {
    int n_seg;
    int seg[12][2];   /* directed triangle edges used once (on cube faces) */
    int n_int;
    int in[40][2];    /* undirected pairs used twice (inside the cube) */
} entry_edges;

static entry_edges edges_of[MC_N_ENTRIES];
static int case_of[MC_N_ENTRIES];

static int on_face(int e, int f)
{
    int a = f >> 1, side = f & 1;
    return mc_edge_axis(e) != a && ((mc_edge_corner0(e) >> a) & 1) == side;
}

/* Decision of face f in entry `entry` of case cs (0 if not ambiguous). */
static int decision(int cs, int entry, int f)
{
    int amb = mc_case_ambiguous[cs];
    if (!((amb >> f) & 1))
        return 0;
    int rank = __builtin_popcount(amb & ((1 << f) - 1));
    return ((entry - mc_case_first[cs]) >> rank) & 1;
}

static void build(void)
{
    for (int cs = 0; cs < 256; cs++) {
        int count = 1 << __builtin_popcount(mc_case_ambiguous[cs]);
        int end = cs == 255 ? MC_N_ENTRIES : mc_case_first[cs + 1];
        ck_assert_int_eq(end - mc_case_first[cs], count);
        for (int e = mc_case_first[cs]; e < end; e++)
            case_of[e] = cs;
    }
    for (int en = 0; en < MC_N_ENTRIES; en++) {
        int cs = case_of[en], nt = mc_entry_n_triangles[en];
        const uint8_t *t = mc_entry_triangles[en];
        entry_edges *x = &edges_of[en];
        memset(x, 0, sizeof *x);
        int used[12] = {0};
        for (int k = 0; k < 3 * nt; k++) {
            ck_assert_int_lt(t[k], 12);
            used[t[k]] = 1;
        }
        for (int e = 0; e < 12; e++) { /* exactly the crossing edges carry vertices */
            int c0 = mc_edge_corner0(e), c1 = c0 | (1 << mc_edge_axis(e));
            ck_assert_int_eq(used[e], ((cs >> c0) & 1) != ((cs >> c1) & 1));
        }
        for (int i = 0; i < nt; i++)
            for (int k = 0; k < 3; k++) {
                int a = t[3 * i + k], b = t[3 * i + (k + 1) % 3], fwd = 0, back = 0;
                ck_assert_int_ne(a, b);
                for (int j = 0; j < nt; j++)
                    for (int q = 0; q < 3; q++) {
                        int c = t[3 * j + q], d = t[3 * j + (q + 1) % 3];
                        fwd += c == a && d == b;
                        back += c == b && d == a;
                    }
                ck_assert_msg(fwd == 1 && back <= 1, "entry %d: edge %d-%d used %d+%d times", en,
                              a, b, fwd, back);
                if (back == 0) {
                    int common = 0;
                    for (int f = 0; f < 6; f++)
                        common += on_face(a, f) && on_face(b, f);
                    ck_assert_msg(common == 1, "entry %d: open edge %d-%d not on a face", en, a, b);
                    x->seg[x->n_seg][0] = a;
                    x->seg[x->n_seg++][1] = b;
                } else if (a < b) {
                    x->in[x->n_int][0] = a;
                    x->in[x->n_int++][1] = b;
                }
            }
    }
}

START_TEST(entries_close_up_inside_the_cube) { build(); }
END_TEST

/* The edge of the cube above (across the high face of axis a) that is edge e of this one. */
static int across(int e, int a)
{
    return mc_edge_of(mc_edge_corner0(e) ^ (1 << a), mc_edge_axis(e));
}

START_TEST(neighbouring_cubes_agree_on_every_shared_face)
{
    build();
    long pairs = 0;
    for (int a = 0; a < 3; a++) {
        int hi = 2 * a + 1, lo = 2 * a;
        for (int ea = 0; ea < MC_N_ENTRIES; ea++) {
            int ca = case_of[ea];
            for (int eb = 0; eb < MC_N_ENTRIES; eb++) {
                int cb = case_of[eb], match = 1;
                for (int c = 0; c < 8 && match; c++)
                    if ((c >> a) & 1)
                        match = ((ca >> c) & 1) == ((cb >> (c ^ (1 << a))) & 1);
                if (!match || decision(ca, ea, hi) != decision(cb, eb, lo))
                    continue;
                pairs++;
                const entry_edges *A = &edges_of[ea], *B = &edges_of[eb];
                /* A's segments on its high face = B's on its low face, reversed. */
                int na = 0, nb = 0;
                for (int s = 0; s < A->n_seg; s++) {
                    if (!on_face(A->seg[s][0], hi) || !on_face(A->seg[s][1], hi))
                        continue;
                    na++;
                    int found = 0;
                    for (int r = 0; r < B->n_seg; r++)
                        found += B->seg[r][0] == across(A->seg[s][1], a) &&
                                 B->seg[r][1] == across(A->seg[s][0], a);
                    ck_assert_msg(found == 1, "entries %d | %d (axis %d): segment unmatched", ea,
                                  eb, a);
                }
                for (int r = 0; r < B->n_seg; r++)
                    nb += on_face(B->seg[r][0], lo) && on_face(B->seg[r][1], lo);
                ck_assert_int_eq(na, nb);
                /* No pair of face points joined inside both cubes. */
                for (int s = 0; s < A->n_int; s++) {
                    int p = A->in[s][0], q = A->in[s][1];
                    if (!on_face(p, hi) || !on_face(q, hi))
                        continue;
                    for (int r = 0; r < B->n_int; r++) {
                        int u = B->in[r][0], v = B->in[r][1];
                        int same = (u == across(p, a) && v == across(q, a)) ||
                                   (u == across(q, a) && v == across(p, a));
                        ck_assert_msg(!same, "entries %d | %d (axis %d): diagonal %d-%d in both",
                                      ea, eb, a, p, q);
                    }
                }
            }
        }
    }
    ck_assert_int_gt(pairs, 3 * 256 * 16);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("mesher_tables");
    TCase *tc = tcase_create("tables");
    tcase_add_test(tc, entries_close_up_inside_the_cube);
    tcase_add_test(tc, neighbouring_cubes_agree_on_every_shared_face);
    suite_add_tcase(s, tc);
    return s;
}

int main(void) { return ins_test_run_suite(suite()); }
