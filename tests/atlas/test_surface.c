/* Closest points on a triangle mesh (atlas/surface.c), against brute force. */
#include "ins_atlas.h"
#include "ins_test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static uint32_t rng_state = 1;
static float frand(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return (float)(rng_state >> 8) / 16777216.0f;
}

/* A UV sphere of radius 1 (rings x segments), plus a few random triangles: lots of
 * near-ties and some sliver and degenerate faces. */
static void make_mesh(float **pos, size_t *nv, uint32_t **faces, size_t *nf)
{
    const int rings = 12, segs = 20, extra = 40;
    size_t v = (size_t)(rings + 1) * segs + 3 * extra + 3;
    *pos = malloc(v * 3 * sizeof(float));
    *faces = malloc(((size_t)2 * rings * segs + extra + 1) * 3 * sizeof(uint32_t));
    size_t k = 0, f = 0;
    for (int r = 0; r <= rings; r++) {
        for (int s = 0; s < segs; s++) {
            double th = M_PI * r / rings, ph = 2 * M_PI * s / segs;
            (*pos)[3 * k] = (float)(sin(th) * cos(ph));
            (*pos)[3 * k + 1] = (float)(sin(th) * sin(ph));
            (*pos)[3 * k + 2] = (float)cos(th);
            k++;
        }
    }
    for (int r = 0; r < rings; r++) {
        for (int s = 0; s < segs; s++) {
            uint32_t a = r * segs + s, b = r * segs + (s + 1) % segs;
            uint32_t c = a + segs, d = b + segs;
            uint32_t *t = *faces + 3 * f;
            t[0] = a, t[1] = c, t[2] = b, t[3] = b, t[4] = c, t[5] = d;
            f += 2;
        }
    }
    for (int e = 0; e < extra; e++) {
        for (int j = 0; j < 3; j++) {
            for (int a = 0; a < 3; a++) {
                (*pos)[3 * k + a] = 3 * frand() - 1.5f;
            }
            (*faces)[3 * f + j] = (uint32_t)k++;
        }
        f++;
    }
    /* A fully degenerate face (three equal points). */
    for (int j = 0; j < 3; j++) {
        (*pos)[3 * k] = 2, (*pos)[3 * k + 1] = 2, (*pos)[3 * k + 2] = 2;
        (*faces)[3 * f + j] = (uint32_t)k++;
    }
    f++;
    *nv = k;
    *nf = f;
}

/* Squared distance from p to triangle by dense sampling of the triangle (a slow but
 * independent reference; an upper bound close to the true value). */
static double brute_dist(const float *p, const float *a, const float *b, const float *c)
{
    double best = INFINITY;
    const int n = 60;
    for (int i = 0; i <= n; i++) {
        for (int j = 0; i + j <= n; j++) {
            double u = (double)i / n, v = (double)j / n, w = 1 - u - v, d = 0;
            for (int k = 0; k < 3; k++) {
                double q = u * a[k] + v * b[k] + w * c[k] - p[k];
                d += q * q;
            }
            best = fmin(best, d);
        }
    }
    return sqrt(best);
}

START_TEST(closest_points_match_brute_force)
{
    float *pos;
    uint32_t *faces;
    size_t nv, nf;
    make_mesh(&pos, &nv, &faces, &nf);
    ins_atlas_surface *s;
    ck_assert_int_eq(ins_atlas_surface_build(&s, pos, nv, faces, nf), INS_OK);
    ck_assert_uint_eq(ins_atlas_surface_num_faces(s), nf);
    const size_t n = 300;
    float *q = malloc(n * 3 * sizeof(float)), *bary = malloc(n * 3 * sizeof(float));
    float *dist = malloc(n * sizeof(float));
    uint32_t *face = malloc(n * sizeof(uint32_t));
    for (size_t i = 0; i < 3 * n; i++) {
        q[i] = 4 * frand() - 2;
    }
    ins_atlas_surface_closest(s, q, n, face, bary, dist);
    for (size_t i = 0; i < n; i++) {
        ck_assert_uint_lt(face[i], nf);
        const uint32_t *t = faces + 3 * face[i];
        double sum = 0, d = 0;
        for (int k = 0; k < 3; k++) {
            ck_assert(bary[3 * i + k] >= -1e-6f);
            sum += bary[3 * i + k];
        }
        ck_assert(fabs(sum - 1) < 1e-5);
        for (int a = 0; a < 3; a++) {
            double x = 0;
            for (int k = 0; k < 3; k++) {
                x += bary[3 * i + k] * pos[3 * t[k] + a];
            }
            d += (x - q[3 * i + a]) * (x - q[3 * i + a]);
        }
        ck_assert_msg(fabs(sqrt(d) - dist[i]) < 1e-5, "bary point %g vs dist %g", sqrt(d),
                      (double)dist[i]);
        /* No face is closer than the one returned (the reference samples each face). */
        double ref = INFINITY;
        for (size_t f = 0; f < nf; f++) {
            const uint32_t *g = faces + 3 * f;
            ref = fmin(ref, brute_dist(q + 3 * i, pos + 3 * g[0], pos + 3 * g[1],
                                       pos + 3 * g[2]));
        }
        ck_assert_msg(dist[i] <= ref + 1e-6, "point %zu: %g but a face is %g away", i,
                      (double)dist[i], ref);
        ck_assert_msg(dist[i] >= ref - 0.03, "point %zu: %g below the sampled %g", i,
                      (double)dist[i], ref);
    }
    /* Points on the surface: distance ~0 and the face they lie on (or an equally close one);
     * faces past the first ring (whose faces at the pole repeat a point). */
    for (size_t f = 40; f < 90; f++) {
        const uint32_t *t = faces + 3 * f;
        float p[3];
        for (int a = 0; a < 3; a++) {
            p[a] = 0.2f * pos[3 * t[0] + a] + 0.3f * pos[3 * t[1] + a] + 0.5f * pos[3 * t[2] + a];
        }
        uint32_t fo;
        float b[3], d;
        ins_atlas_surface_closest(s, p, 1, &fo, b, &d);
        ck_assert(d < 1e-6f);
        if (fo == f) {
            ck_assert(fabsf(b[0] - 0.2f) < 1e-4f && fabsf(b[2] - 0.5f) < 1e-4f);
        }
    }
    ins_atlas_surface_free(s);
    free(q), free(bary), free(dist), free(face), free(pos), free(faces);
}
END_TEST

START_TEST(bad_meshes_are_refused)
{
    float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    uint32_t faces[3] = {0, 1, 3};
    ins_atlas_surface *s = (ins_atlas_surface *)1;
    ck_assert_int_eq(ins_atlas_surface_build(&s, pos, 3, faces, 1), INS_ERR_INVALID);
    ck_assert_ptr_null(s);
    ck_assert_int_eq(ins_atlas_surface_build(&s, pos, 3, faces, 0), INS_ERR_INVALID);
    faces[2] = 2;
    pos[4] = NAN;
    ck_assert_int_eq(ins_atlas_surface_build(&s, pos, 3, faces, 1), INS_ERR_INVALID);
    ck_assert(strstr(ins_last_error(), "not finite") != NULL);
    ins_atlas_surface_free(NULL);
}
END_TEST

static Suite *surface_suite(void)
{
    Suite *s = suite_create("atlas_surface");
    TCase *tc = tcase_create("surface");
    tcase_add_test(tc, closest_points_match_brute_force);
    tcase_add_test(tc, bad_meshes_are_refused);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ins_test_run_suite(surface_suite());
}
