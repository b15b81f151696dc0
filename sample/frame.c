/* SPEC 4's point set for one frame, and SPEC 5's IoU. */
#include "ins_sample_impl.h"

#include <string.h>

void ins_sample_set_free(ins_sample_set *set)
{
    if (!set) return;
    free(set->points);
    free(set->labels);
    free(set->kinds);
    memset(set, 0, sizeof *set);
}

/* Adds N(0, sigma^2) to each coordinate of points [n, 3], one stream per chunk. */
static void add_noise(float *points, size_t n, double sigma, uint64_t seed, int threads)
{
    long chunks = (long)sample_chunk_count(n);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long c = 0; c < chunks; c++) {
        sample_rng rng = sample_rng_stream(seed, SAMPLE_STREAM_NOISE, (uint64_t)c);
        size_t end = sample_chunk_end(c, n);
        for (size_t i = (size_t)c * INS_SAMPLE_CHUNK; i < end; i++) {
            double g[4];
            sample_rng_gauss2(&rng, &g[0], &g[1]);
            sample_rng_gauss2(&rng, &g[2], &g[3]); /* g[3] unused: 4 draws per point, fixed */
            for (int k = 0; k < 3; k++)
                points[3 * i + k] = (float)(points[3 * i + k] + sigma * g[k]);
        }
    }
}

/* Uniform in [lo, hi]^3, one stream per chunk. */
static void fill_uniform(float *points, size_t n, const float lo[3], const float hi[3],
                         uint64_t seed, int threads)
{
    long chunks = (long)sample_chunk_count(n);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long c = 0; c < chunks; c++) {
        sample_rng rng = sample_rng_stream(seed, SAMPLE_STREAM_UNIFORM, (uint64_t)c);
        size_t end = sample_chunk_end(c, n);
        for (size_t i = (size_t)c * INS_SAMPLE_CHUNK; i < end; i++) {
            for (int k = 0; k < 3; k++) {
                float v = (float)(lo[k] + sample_rng_uniform(&rng) * ((double)hi[k] - lo[k]));
                points[3 * i + k] = fminf(fmaxf(v, lo[k]), hi[k]); /* rounding stays inside */
            }
        }
    }
}

ins_sample_status ins_sample_frame(ins_sample_set *out, const float *vertices, size_t num_vertices,
                                   const uint32_t *faces, size_t num_faces,
                                   const ins_sample_options *options)
{
    INS_SAMPLE_ASSERT(out);
    memset(out, 0, sizeof *out);
    sample_params p;
    ins_sample_status s = sample_params_resolve(&p, options);
    if (s != INS_SAMPLE_STATUS_OK) return s;
    s = ins_sample_mesh_check(NULL, vertices, num_vertices, faces, num_faces);
    if (s != INS_SAMPLE_STATUS_OK) return s;

    ins_sample_tree *tree = NULL;
    s = ins_sample_tree_build(&tree, vertices, num_vertices, faces, num_faces);
    if (s != INS_SAMPLE_STATUS_OK) return s;
    float lo[3], hi[3];
    ins_sample_tree_info(tree, NULL, lo, hi);

    size_t n = p.num_points, ns = n / 2;
    out->num_points = n;
    out->num_surface = ns;
    double height = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    out->sigma = (float)(p.sigma > 0 ? p.sigma : INS_SAMPLE_DEFAULT_SIGMA_PER_HEIGHT * height);
    for (int k = 0; k < 3; k++) {
        double mid = 0.5 * ((double)lo[k] + hi[k]),
               half = 0.5 * ((double)hi[k] - lo[k]) * p.box_scale;
        out->box_min[k] = (float)(mid - half);
        out->box_max[k] = (float)(mid + half);
    }
    out->points = malloc(3 * n * sizeof *out->points);
    out->labels = malloc(n);
    out->kinds = malloc(n);
    if (!out->points || !out->labels || !out->kinds) {
        s = ins_sample_fail(INS_SAMPLE_STATUS_NO_MEMORY, "sampling: out of memory (%zu points)", n);
        goto fail;
    }
    ins_sample_options resolved = {.num_points = n,
                                   .seed = p.seed,
                                   .sigma = p.sigma,
                                   .box_scale = p.box_scale,
                                   .candidate_ratio = p.candidate_ratio,
                                   .winding_beta = p.winding_beta,
                                   .num_threads = p.num_threads};
    s = ins_sample_poisson_surface(out->points, ns, NULL, vertices, num_vertices, faces, num_faces,
                                   &resolved);
    if (s != INS_SAMPLE_STATUS_OK) goto fail;
    add_noise(out->points, ns, out->sigma, p.seed, p.num_threads);
    fill_uniform(out->points + 3 * ns, n - ns, out->box_min, out->box_max, p.seed, p.num_threads);
    memset(out->kinds, INS_SAMPLE_KIND_SURFACE, ns);
    memset(out->kinds + ns, INS_SAMPLE_KIND_UNIFORM, n - ns);
    s = ins_sample_tree_label(tree, out->labels, out->points, n, &resolved);
    if (s != INS_SAMPLE_STATUS_OK) goto fail;
    ins_sample_tree_free(tree);
    return INS_SAMPLE_STATUS_OK;

fail:
    ins_sample_tree_free(tree);
    ins_sample_set_free(out);
    return s;
}

double ins_sample_iou(const uint8_t *labels, const float *probs, const uint8_t *kinds, size_t n,
                      ins_sample_kind kind)
{
    INS_SAMPLE_ASSERT((labels && probs) || n == 0);
    INS_SAMPLE_ASSERT(kinds || kind == INS_SAMPLE_KIND_ALL || n == 0);
    size_t both = 0, either = 0;
    for (size_t i = 0; i < n; i++) {
        if (kind != INS_SAMPLE_KIND_ALL && kinds[i] != (uint8_t)kind) continue;
        int g = labels[i] != 0, h = probs[i] > 0.5f; /* NaN > 0.5 is false: outside */
        both += g && h;
        either += g || h;
    }
    return either ? (double)both / (double)either : 1.0;
}
