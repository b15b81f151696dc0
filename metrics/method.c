/* Methods as the measures see them: an inside probability at any point of a frame, and a
 * mesh per frame with a canonical coordinate at every vertex. One place decides what a
 * checkpoint is (INS or per-frame) so eval and compare measure it alike. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ins_baseline.h"
#include "ins_dist_gather.h"
#include "ins_io.h"
#include "ins_sample.h"
#include "metrics_impl.h"

double ins_metrics_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

ins_status ins_metrics_pose(ins_pose *pose, const ins_model *m, const ins_dataset *d, int frame)
{
    ins_real b[INS_MAX_BONES * 12];
    const float *src = ins_dataset_bones(d, frame);
    for (int i = 0; i < 12 * ins_dataset_num_bones(d); i++) b[i] = src[i];
    return ins_pose_prepare(pose, m, b);
}

void ins_metrics_lbs_pose(float *out, const float *p, const float *w, size_t V, const float *bones, int J)
{
    for (size_t i = 0; i < V; i++) {
        double acc[3] = {0, 0, 0};
        for (int j = 0; j < J; j++) {
            double wj = w[i * (size_t)J + j];
            if (wj == 0) continue;
            const float *B = bones + 12 * j;
            for (int a = 0; a < 3; a++)
                acc[a] += wj * (B[4 * a] * p[3 * i] + B[4 * a + 1] * p[3 * i + 1] + B[4 * a + 2] * p[3 * i + 2] + B[4 * a + 3]);
        }
        for (int a = 0; a < 3; a++) out[3 * i + a] = (float)acc[a];
    }
}

static ins_status read_rest_mesh(ins_io_mesh *mesh, const ins_dataset *d)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/rest/mesh.ply", ins_dataset_dir(d));
    if (ins_io_mesh_read(path, mesh)) return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    return INS_OK;
}

/* The canonical box: the rest mesh's (as ins extract --data) where the dataset has one. */
static void canonical_box(ins_metrics_method *me, const ins_dataset *d)
{
    ins_io_mesh rest = {0};
    if (!read_rest_mesh(&rest, d) && rest.num_vertices)
        ins_baseline_rest_box(rest.positions, (int)rest.num_vertices, me->clo, me->chi);
    else
        ins_baseline_skeleton_box(me->m, me->clo, me->chi);
    ins_io_mesh_free(&rest);
}

/* INS's canonical mesh, once; the largest component, as ins extract keeps it. */
static ins_status extract_canonical(ins_metrics_method *me)
{
    ins_mc_mesh mesh = {0};
    double t0 = ins_metrics_now();
    ins_status s = ins_baseline_extract_canonical(&mesh, NULL, NULL, me->m, me->clo, me->chi, me->res);
    if (s || mesh.n_triangles == 0) {
        ins_mc_mesh_free(&mesh);
        return s;
    }
    ins_io_mesh im = {mesh.vertices, NULL, mesh.triangles, mesh.n_vertices, mesh.n_triangles};
    if (ins_io_mesh_clean(&im, NULL, NULL)) {
        ins_mc_mesh_free(&mesh);
        return ins_fail(INS_ERR_NUMERIC, "canonical mesh: %s", ins_io_last_error());
    }
    me->extract_seconds = ins_metrics_now() - t0;
    me->cpos = im.positions, me->cfaces = im.faces, me->cv = im.num_vertices, me->cf = im.num_faces;
    free(im.uvs);
    return INS_OK;
}

static ins_metrics_method_kind model_kind(const ins_model *m)
{
    ins_variant v = ins_model_config(m)->variant;
    return v == INS_VARIANT_SNARF || v == INS_VARIANT_SNARF_NC ? INS_METRICS_METHOD_PER_FRAME : INS_METRICS_METHOD_INS;
}

/* A model's method without its canonical mesh yet. */
static ins_status method_model_new(ins_metrics_method **out, const ins_model *m, const ins_dataset *d, int res)
{
    *out = NULL;
    if (ins_model_config(m)->n_bones != ins_dataset_num_bones(d))
        return ins_fail(INS_ERR_MISMATCH, "the model has %d bones, the dataset %d", ins_model_config(m)->n_bones,
                        ins_dataset_num_bones(d));
    ins_metrics_method *me = calloc(1, sizeof *me);
    if (!me) return ins_fail(INS_ERR_NOMEM, "out of memory");
    me->kind = model_kind(m);
    me->m = m, me->res = res, me->J = ins_dataset_num_bones(d);
    canonical_box(me, d);
    *out = me;
    return INS_OK;
}

ins_status ins_metrics_method_model(ins_metrics_method **out, const ins_model *m,
                                    const ins_dataset *d, int res)
{
    ins_status s = method_model_new(out, m, d, res);
    if (!s && (*out)->kind == INS_METRICS_METHOD_INS && res > 0) s = extract_canonical(*out);
    if (s) {
        ins_metrics_method_free(*out);
        *out = NULL;
    }
    return s;
}

/* Rank 0's canonical mesh to every other rank, in two exchanges: its size, then (once
 * every rank has room for it) the mesh. me may be NULL where s failed. */
static ins_status share_canonical(ins_metrics_method *me, ins_status s)
{
    int root = ins_get_comm()->rank == 0;
    struct {
        uint64_t cv, cf;
        double seconds;
    } head = {0};
    if (root && !s) head.cv = me->cv, head.cf = me->cf, head.seconds = me->extract_seconds;
    if ((s = ins_dist_agree(s))) return s;
    ins_comm_from_root(&head, sizeof head);
    if (!root && head.cv) {
        me->cpos = malloc(sizeof(float) * 3 * head.cv), me->cfaces = malloc(sizeof(uint32_t) * 3 * head.cf);
        if (!me->cpos || !me->cfaces) s = ins_fail(INS_ERR_NOMEM, "out of memory for the canonical mesh");
        me->cv = head.cv, me->cf = head.cf;
    }
    me->extract_seconds = head.seconds;
    if ((s = ins_dist_agree(s)) || !head.cv) return s;
    ins_comm_from_root(me->cpos, sizeof(float) * 3 * head.cv);
    ins_comm_from_root(me->cfaces, sizeof(uint32_t) * 3 * head.cf);
    return INS_OK;
}

ins_status ins_metrics_method_model_shared(ins_metrics_method **out, const ins_model *m,
                                           const ins_dataset *d, int res)
{
    if (ins_get_comm()->size < 2) return ins_metrics_method_model(out, m, d, res);
    ins_status s = method_model_new(out, m, d, res);
    /* every rank has the same checkpoint: all of them share, or none (whatever failed) */
    int extracts = model_kind(m) == INS_METRICS_METHOD_INS && res > 0;
    if (!s && extracts && ins_get_comm()->rank == 0) s = extract_canonical(*out);
    if (extracts) s = share_canonical(*out, s);
    else s = ins_dist_agree(s);
    if (s) {
        ins_metrics_method_free(*out);
        *out = NULL;
    }
    return s;
}

ins_status ins_metrics_method_lbs(ins_metrics_method **out, const ins_dataset *d)
{
    *out = NULL;
    ins_metrics_method *me = calloc(1, sizeof *me);
    if (!me) return ins_fail(INS_ERR_NOMEM, "out of memory");
    me->kind = INS_METRICS_METHOD_LBS, me->J = ins_dataset_num_bones(d), me->res = 1;
    float *rest = NULL;
    int n = 0;
    ins_io_mesh mesh = {0};
    ins_status s = ins_dataset_rest_skin(d, &rest, &me->weights, &n);
    if (!s) s = read_rest_mesh(&mesh, d);
    if (!s && mesh.num_vertices != (size_t)n)
        s = ins_fail(INS_ERR_MISMATCH, "the rest mesh has %zu vertices, its skin weights %d", mesh.num_vertices, n);
    if (!s) {
        me->cpos = mesh.positions, me->cfaces = mesh.faces, me->cv = mesh.num_vertices, me->cf = mesh.num_faces;
        mesh.positions = NULL, mesh.faces = NULL;
        ins_baseline_rest_box(me->cpos, (int)me->cv, me->clo, me->chi);
    }
    ins_io_mesh_free(&mesh);
    free(rest);
    if (s) ins_metrics_method_free(me);
    else *out = me;
    return s;
}

void ins_metrics_method_free(ins_metrics_method *me)
{
    if (!me) return;
    free(me->cpos), free(me->cfaces), free(me->weights);
    free(me);
}

ins_metrics_method_info ins_metrics_method_get_info(const ins_metrics_method *me)
{
    ins_metrics_method_info i = {me->kind, me->res > 0, me->kind == INS_METRICS_METHOD_PER_FRAME ? 0 : me->cv,
                                 me->extract_seconds};
    return i;
}

static ins_status lbs_inside(const ins_metrics_method *me, const ins_dataset *d, int frame, const float *points,
                             size_t n, float *prob)
{
    float *posed = malloc(sizeof(float) * 3 * me->cv);
    uint8_t *in = malloc(n ? n : 1);
    ins_status s = posed && in ? INS_OK : ins_fail(INS_ERR_NOMEM, "out of memory");
    ins_sample_tree *tree = NULL;
    if (!s) {
        ins_metrics_lbs_pose(posed, me->cpos, me->weights, me->cv, ins_dataset_bones(d, frame), me->J);
        if (ins_sample_tree_build(&tree, posed, me->cv, me->cfaces, me->cf) || ins_sample_tree_label(tree, in, points, n, NULL))
            s = ins_fail(INS_ERR_NUMERIC, "lbs: %s", ins_sample_last_error());
    }
    for (size_t i = 0; !s && i < n; i++) prob[i] = in[i] ? 1.0f : 0.0f;
    ins_sample_tree_free(tree);
    free(posed), free(in);
    return s;
}

ins_status ins_metrics_method_inside(const ins_metrics_method *me, const ins_dataset *d, int frame,
                                     const float *points, size_t n, float *prob, long *no_root)
{
    if (no_root) *no_root = 0;
    if (me->kind == INS_METRICS_METHOD_LBS) return lbs_inside(me, d, frame, points, n, prob);
    ins_pose pose;
    ins_status s = ins_metrics_pose(&pose, me->m, d, frame);
    if (s) return s;
    ins_real *x = malloc(sizeof(ins_real) * 3 * (n ? n : 1)), *logit = malloc(sizeof(ins_real) * (n ? n : 1));
    ins_query_stats st = {0};
    ins_query_out o = {.logit = logit};
    if (!x || !logit) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    for (size_t i = 0; !s && i < 3 * n; i++) x[i] = points[i];
    if (!s) s = ins_query(me->m, &pose, x, (int)n, NULL, &o, &st);
    for (size_t i = 0; !s && i < n; i++) prob[i] = (float)(1.0 / (1.0 + exp(-(double)logit[i])));
    if (!s && no_root) *no_root = st.no_root;
    free(x), free(logit);
    ins_pose_free(&pose);
    return s;
}

/* What a frame mesh owns: posed positions alone (INS, LBS) or a whole baseline frame. */
typedef struct {
    float *posed;
    ins_baseline_frame snarf;
} frame_owned;

ins_status ins_metrics_method_frame(ins_metrics_frame_mesh *out, const ins_metrics_method *me,
                                    const ins_dataset *d, int frame)
{
    memset(out, 0, sizeof *out);
    if (me->res <= 0) return ins_fail(INS_ERR_INVALID, "the method was made without meshes (res 0)");
    frame_owned *own = calloc(1, sizeof *own);
    if (!own) return ins_fail(INS_ERR_NOMEM, "out of memory");
    out->owned_ = own;
    ins_status s = INS_OK;
    if (me->kind != INS_METRICS_METHOD_PER_FRAME) {
        own->posed = malloc(sizeof(float) * 3 * (me->cv ? me->cv : 1));
        if (!own->posed) s = ins_fail(INS_ERR_NOMEM, "out of memory");
        out->posed = own->posed, out->canonical = me->cpos, out->faces = me->cfaces;
        out->num_vertices = me->cv, out->num_faces = me->cf;
    }
    if (!s && me->kind == INS_METRICS_METHOD_LBS) {
        ins_metrics_lbs_pose(own->posed, me->cpos, me->weights, me->cv, ins_dataset_bones(d, frame), me->J);
    } else if (!s) {
        ins_pose pose;
        if ((s = ins_metrics_pose(&pose, me->m, d, frame))) goto done;
        if (me->kind == INS_METRICS_METHOD_INS) {
            ins_real *xc = malloc(sizeof(ins_real) * 3 * (me->cv ? me->cv : 1));
            ins_real *xd = malloc(sizeof(ins_real) * 3 * (me->cv ? me->cv : 1));
            if (!xc || !xd) s = ins_fail(INS_ERR_NOMEM, "out of memory");
            for (size_t i = 0; !s && i < 3 * me->cv; i++) xc[i] = me->cpos[i];
            if (!s && me->cv) s = ins_repose(me->m, &pose, xc, (int)me->cv, xd);
            for (size_t i = 0; !s && i < 3 * me->cv; i++) own->posed[i] = (float)xd[i];
            free(xc), free(xd);
        } else {
            float lo[3], hi[3];
            ins_baseline_posed_box(me->m, &pose, me->clo, me->chi, lo, hi);
            s = ins_baseline_extract_frame(&own->snarf, me->m, &pose, lo, hi, me->res, NULL);
            out->posed = own->snarf.positions, out->canonical = own->snarf.canonical, out->faces = own->snarf.faces;
            out->num_vertices = own->snarf.num_vertices, out->num_faces = own->snarf.num_faces;
            out->no_root_vertices = own->snarf.no_root_vertices;
        }
        ins_pose_free(&pose);
    }
done:
    if (s) ins_metrics_frame_free(out);
    return s;
}

void ins_metrics_frame_free(ins_metrics_frame_mesh *fm)
{
    frame_owned *own = fm->owned_;
    if (own) {
        free(own->posed);
        ins_baseline_frame_free(&own->snarf);
        free(own);
    }
    memset(fm, 0, sizeof *fm);
}
