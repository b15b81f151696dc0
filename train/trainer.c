/* The training loop: batches drawn as a function of (seed, step) only, Adam, atomic
 * checkpoints with the CSV log and loss plot beside them, and a progress bar. */
#include "ins_train.h"

#include <glob.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "ins_io.h"
#include "loss_plot.h"

#define CHECKPOINT_EVERY 100

typedef struct {
    long step;
    double loss, grad_norm, points_per_s, no_root, seconds, bootstrap, capped;
} log_row;

typedef struct {
    long step;
    double seconds, iou_bbox, iou_surface;
} eval_row;

typedef struct {
    log_row *rows;
    int n, cap;
} train_log;

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* A stream of random numbers for one (seed, step, purpose): SplitMix64 of a hashed key. */
typedef struct {
    uint64_t s;
} stream;

static uint64_t next(stream *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static stream stream_for(uint64_t seed, long step, uint64_t purpose)
{
    stream r = {seed * 0xD1B54A32D192ED03ull ^ (uint64_t)step * 0x8CB92BA72F3D8DD7ull ^ purpose};
    next(&r);
    return r;
}

static uint64_t below(stream *r, uint64_t n)
{
    return next(r) % n; /* n is far below 2^64: the bias is negligible */
}

int ins_train_init_bones(const ins_model *m, int *init)
{
    const ins_config *c = ins_model_config(m);
    const float *j = ins_model_rest_joints(m);
    int S, root = -1;
    const int *skin = ins_model_skin_joints(m, &S), *skin_parent = ins_model_skin_parents(m);
    int K = c->train_init_bones < S ? c->train_init_bones : S;
    double reach[INS_MAX_BONES];
    for (int b = 0; b < S; b++) {
        double cen[3] = {0, 0, 0};
        int nc = 0;
        for (int k = 0; k < S; k++)
            if (skin_parent[k] == b) {
                for (int a = 0; a < 3; a++) cen[a] += j[3 * skin[k] + a];
                nc++;
            }
        double d2 = 0;
        for (int a = 0; nc && a < 3; a++) d2 += pow(cen[a] / nc - j[3 * skin[b] + a], 2);
        reach[b] = sqrt(d2);
        if (skin_parent[b] < 0) root = b;
    }
    int used[INS_MAX_BONES] = {0};
    init[0] = skin[root];
    used[root] = 1;
    for (int k = 1; k < K; k++) {
        int best = -1;
        for (int b = 0; b < S; b++)
            if (!used[b] && (best < 0 || reach[b] > reach[best])) best = b;
        init[k] = skin[best];
        used[best] = 1;
    }
    return K;
}

static char *with_ext(const char *path, const char *ext)
{
    size_t n = strlen(path);
    const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
    if (dot && (!slash || dot > slash)) n = (size_t)(dot - path);
    char *s = malloc(n + strlen(ext) + 1);
    if (s) {
        memcpy(s, path, n);
        strcpy(s + n, ext);
    }
    return s;
}

/* A growable array of `size`-byte rows with room for one more (both logs use it): the
 * array, moved if it had to grow, or NULL (the old one intact) when memory ran out. */
static void *room_for_one(void *rows, int n, int *cap, size_t size)
{
    if (n < *cap) return rows;
    int c = *cap ? 2 * *cap : 64;
    void *p = realloc(rows, size * c);
    if (p) *cap = c;
    return p;
}

static int log_push(train_log *l, log_row r)
{
    void *p = room_for_one(l->rows, l->n, &l->cap, sizeof r);
    if (!p) return 0;
    l->rows = p;
    l->rows[l->n++] = r;
    return 1;
}

/* Rows of an earlier run up to the checkpoint's step (later ones died with the run). */
static void log_load(train_log *l, const char *path, long upto)
{
    FILE *f = fopen(path, "r");
    if (!f) return;
    char line[512];
    while (fgets(line, sizeof line, f)) {
        log_row r = {0};
        if (sscanf(line, "%ld,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &r.step, &r.loss, &r.grad_norm, &r.points_per_s,
                   &r.no_root, &r.seconds, &r.bootstrap, &r.capped) >= 6 && r.step <= upto)
            log_push(l, r);
    }
    fclose(f);
}

static ins_status log_write(const train_log *l, const char *path)
{
    ins_io_atomic_file f;
    if (ins_io_atomic_open(&f, path)) return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    fprintf(f.stream, "step,loss,grad_norm,points_per_s,no_root_fraction,seconds,bootstrap_loss,capped_fraction\n");
    for (int i = 0; i < l->n; i++)
        fprintf(f.stream, "%ld,%.9g,%.9g,%.6g,%.6g,%.6g,%.6g,%.6g\n", l->rows[i].step, l->rows[i].loss,
                l->rows[i].grad_norm, l->rows[i].points_per_s, l->rows[i].no_root, l->rows[i].seconds,
                l->rows[i].bootstrap, l->rows[i].capped);
    if (ferror(f.stream)) {
        ins_io_atomic_abort(&f);
        return ins_fail(INS_ERR_IO, "cannot write the training log %s", path);
    }
    if (ins_io_atomic_commit(&f)) return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    return INS_OK;
}

typedef struct {
    eval_row *rows;
    int n, cap;
} eval_log;

static int eval_push(eval_log *l, eval_row r)
{
    void *p = room_for_one(l->rows, l->n, &l->cap, sizeof r);
    if (!p) return 0;
    l->rows = p;
    l->rows[l->n++] = r;
    return 1;
}

static void eval_load(eval_log *l, const char *path, long upto)
{
    FILE *f = fopen(path, "r");
    if (!f) return;
    char line[512];
    while (fgets(line, sizeof line, f)) {
        eval_row r;
        if (sscanf(line, "%ld,%lf,%lf,%lf", &r.step, &r.seconds, &r.iou_bbox, &r.iou_surface) == 4 &&
            r.step <= upto)
            eval_push(l, r);
    }
    fclose(f);
}

/* The learning curve's data (ins curves reads it by its header's names). */
static ins_status eval_write(const eval_log *l, const char *path)
{
    ins_io_atomic_file f;
    if (ins_io_atomic_open(&f, path)) return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    fprintf(f.stream, "step,seconds,iou_bbox,iou_surface\n");
    for (int i = 0; i < l->n; i++)
        fprintf(f.stream, "%ld,%.6g,%.6g,%.6g\n", l->rows[i].step, l->rows[i].seconds,
                l->rows[i].iou_bbox, l->rows[i].iou_surface);
    if (ferror(f.stream)) {
        ins_io_atomic_abort(&f);
        return ins_fail(INS_ERR_IO, "cannot write the learning-curve log %s", path);
    }
    if (ins_io_atomic_commit(&f)) return ins_fail(INS_ERR_IO, "%s", ins_io_last_error());
    return INS_OK;
}

/* Temporary files a killed run left beside an output ("OUT.tmp.XXXXXX"). */
static void remove_stale_temps(const char *path)
{
    if (!path || !*path) return;
    size_t n = strlen(path) + 16;
    char *pattern = malloc(n);
    if (!pattern) return;
    snprintf(pattern, n, "%s.tmp.??????", path);
    glob_t g;
    if (glob(pattern, 0, NULL, &g) == 0) {
        for (size_t i = 0; i < g.gl_pathc; i++) unlink(g.gl_pathv[i]);
        globfree(&g);
    }
    free(pattern);
}

static void progress(long step, long total, long first, double loss, double pps, double t0)
{
    int width = 30, done = (int)(width * (double)step / total);
    double elapsed = now() - t0, eta = step > first ? elapsed * (total - step) / (step - first) : 0;
    fprintf(stderr, "\r  step %ld/%ld [", step, total);
    for (int i = 0; i < width; i++) fputc(i < done ? '=' : (i == done ? '>' : ' '), stderr);
    fprintf(stderr, "] loss %.4f  %.0f pts/s  ETA %dm%02ds ", loss, pps, (int)(eta / 60), (int)eta % 60);
    if (step == total) fputc('\n', stderr);
    fflush(stderr);
}

/* A test's stand-in for a rank killed mid-run: INS_TEST_KILL_RANK="RANK:STEP" kills that
 * rank with SIGKILL once it has taken that step (tests/mpi). */
static void test_kill_point(int rank, long step)
{
    const char *e = getenv("INS_TEST_KILL_RANK");
    int r;
    long at;
    if (e && sscanf(e, "%d:%ld", &r, &at) == 2 && r == rank && at == step) raise(SIGKILL);
}

/* Everything written at a checkpoint; the checkpoint last, so the log never runs behind it
 * when both are there... and a resumed run drops log rows past the checkpoint's step. */
static ins_status save_all(const ins_model *m, const train_log *l, const char *out,
                           const char *csv, const char *png)
{
    ins_status s = INS_OK;
    if (csv && *csv) s = log_write(l, csv);
    if (!s && png && *png) {
        long *st = malloc(sizeof(long) * (l->n + 1));
        double *lo = malloc(sizeof(double) * (l->n + 1));
        if (st && lo) {
            for (int i = 0; i < l->n; i++) st[i] = l->rows[i].step, lo[i] = l->rows[i].loss;
            if (!loss_plot_write(png, st, lo, l->n)) s = ins_fail(INS_ERR_IO, "cannot write the loss plot %s", png);
        }
        free(st);
        free(lo);
    }
    if (!s) s = ins_checkpoint_save(m, out);
    return s;
}

/* Points of one frame for a batch: surface_fraction of them near the surface, the rest
 * from the box (SNARF: 2000 + 250 a frame), each drawn with replacement. */
static void draw_points(ins_real *pts, ins_real *lab, int per, const float *P, const float *L,
                        int n, int n_surface, double surface_fraction, stream *r)
{
    int split = n_surface > 0 && n_surface < n;
    int ns = split ? (int)lround(per * surface_fraction) : per;
    for (int i = 0; i < per; i++) {
        int k = !split ? (int)below(r, (uint64_t)n)
                : i < ns ? (int)below(r, (uint64_t)n_surface)
                         : n_surface + (int)below(r, (uint64_t)(n - n_surface));
        for (int a = 0; a < 3; a++) pts[3 * i + a] = P[3 * k + a];
        lab[i] = L[k];
    }
}

/* Seconds of training on rank 0's clock (only a time limit needs every rank to agree). */
static double agreed_seconds(double seconds, double time_limit)
{
    if (time_limit > 0) ins_comm_from_root(&seconds, sizeof seconds);
    return seconds;
}

ins_status ins_train_run(ins_model *m, const ins_dataset *d, ins_samples_fn samples, void *ctx,
                         const ins_train_opts *o, ins_train_report *report)
{
    const ins_config *c = ins_model_config(m);
    int J = c->n_bones;
    /* Several ranks take the same steps (ins_loss_backward splits each); rank 0 alone
     * writes the checkpoint, logs and progress, and its clock decides a time limit. */
    const ins_comm *comm = ins_get_comm();
    int root = comm->rank == 0;
    if (!o->out) return ins_fail(INS_ERR_INVALID, "no output checkpoint given");
    if (ins_dataset_num_bones(d) != J)
        return ins_fail(INS_ERR_MISMATCH, "the model has %d bones, the dataset %d", J, ins_dataset_num_bones(d));
    int n_frames = o->frames ? o->n_frames : ins_dataset_num_frames(d);
    int *frames = malloc(sizeof(int) * n_frames), *pick = malloc(sizeof(int) * n_frames);
    int B = c->batch_frames < n_frames ? c->batch_frames : n_frames;
    int per = c->points_per_batch / B > 0 ? c->points_per_batch / B : 1;
    ins_real *bones = malloc(sizeof(ins_real) * B * J * 12);
    ins_real *pts = malloc(sizeof(ins_real) * 3 * (size_t)B * per), *lab = malloc(sizeof(ins_real) * (size_t)B * per);
    char *csv = o->log_csv ? NULL : with_ext(o->out, ".csv"), *png = o->loss_png ? NULL : with_ext(o->out, ".png");
    char *ecsv = o->eval_csv ? NULL : with_ext(o->out, ".eval.csv");
    const char *csv_path = o->log_csv ? o->log_csv : csv, *png_path = o->loss_png ? o->loss_png : png;
    const char *eval_path = o->eval_csv ? o->eval_csv : ecsv;
    train_log log = {0};
    eval_log elog = {0};
    ins_status s = frames && pick && bones && pts && lab && (o->log_csv || csv) && (o->loss_png || png) &&
                           (o->eval_csv || ecsv)
                       ? INS_OK : ins_fail(INS_ERR_NOMEM, "out of memory");
    for (int i = 0; !s && i < n_frames; i++) {
        frames[i] = o->frames ? o->frames[i] : i;
        if (frames[i] < 0 || frames[i] >= ins_dataset_num_frames(d))
            s = ins_fail(INS_ERR_INVALID, "frame %d is not in the dataset", frames[i]);
    }
    int init[INS_MAX_BONES];
    int n_init = ins_train_init_bones(m, init);
    ins_query_opts qo = {.init_bones = init, .n_init = n_init, .combine = INS_COMBINE_BLEND};
    long first = ins_model_step(m), every = o->checkpoint_every > 0 ? o->checkpoint_every : CHECKPOINT_EVERY;
    long boot_steps = o->bootstrap < 0 ? 0 : c->bootstrap_steps;
    ins_eval_fn eval = root ? o->eval : NULL;
    if (!s && root && first > 0 && csv_path && *csv_path) log_load(&log, csv_path, first);
    if (!s && first > 0 && eval && eval_path && *eval_path) eval_load(&elog, eval_path, first);
    if (root) {
        remove_stale_temps(o->out);
        remove_stale_temps(csv_path);
        remove_stale_temps(png_path);
        if (eval) remove_stale_temps(eval_path);
    }
    /* training seconds continue a resumed run's count; evaluations are not counted */
    double t0 = now(), spent0 = log.n ? log.rows[log.n - 1].seconds : 0, eval_time = 0;
    double loss = NAN, no_root = 0;
    ins_comm_from_root(&spent0, sizeof spent0);
    /* rank 0's clock, so that every rank stops at the same step and decays alike */
#define TRAIN_SECONDS() (spent0 + agreed_seconds(now() - t0 - eval_time, o->time_limit))
    long last_step = first;
    while (!s && ins_model_step(m) < o->steps && !(o->time_limit > 0 && spent0 >= o->time_limit)) {
        long step = ins_model_step(m) + 1;
        double ts = now();
        /* the frames of this batch: a partial shuffle of the training frames */
        stream r = stream_for(o->seed, step, 1);
        memcpy(pick, frames, sizeof(int) * n_frames);
        for (int b = 0; b < B; b++) {
            int k = b + (int)below(&r, (uint64_t)(n_frames - b)), t = pick[b];
            pick[b] = pick[k];
            pick[k] = t;
        }
        for (int b = 0; !s && b < B; b++) {
            const float *P, *L;
            int n, n_surface = 0;
            if ((s = samples(ctx, pick[b], &P, &L, &n, &n_surface))) break;
            if (n < 1) {
                s = ins_fail(INS_ERR_INVALID, "frame %d has no sample points", pick[b]);
                break;
            }
            const float *bb = ins_dataset_bones(d, pick[b]);
            for (int i = 0; i < J * 12; i++) bones[b * J * 12 + i] = bb[i];
            stream rp = stream_for(o->seed, step, 2 + (uint64_t)b);
            draw_points(pts + 3 * (size_t)b * per, lab + (size_t)b * per, per, P, L, n, n_surface,
                        c->surface_fraction, &rp);
        }
        if (s) break;
        ins_model_zero_grad(m);
        ins_query_stats st = {0};
        double gn, boot_occ = 0, boot_w = 0;
        if ((s = ins_loss_backward(m, B, bones, pts, lab, per, &qo, &loss, &st))) break;
        if (step <= boot_steps) {
            stream rb = stream_for(o->seed, step, 0xB0075);
            if ((s = ins_bootstrap_backward(m, B, bones, next(&rb), &boot_occ, &boot_w))) break;
        }
        double by_steps = (double)step / (double)o->steps,
               by_time = o->time_limit > 0 ? TRAIN_SECONDS() / o->time_limit : 0;
        ins_model_set_progress(m, by_steps > by_time ? by_steps : by_time);
        if ((s = ins_adam_step(m, &gn))) {
            s = ins_fail(s, "training stopped at step %ld: %s; the last checkpoint is intact", step, ins_last_error());
            break;
        }
        double dt = now() - ts;
        no_root = st.points ? (double)st.no_root / st.points : 0;
        double trained = TRAIN_SECONDS();
        log_row row = {step, loss, gn, (double)B * per / dt, no_root, trained,
                       INS_BOOTSTRAP_OCC_WEIGHT * boot_occ + INS_BOOTSTRAP_SKIN_WEIGHT * boot_w,
                       st.distinct ? (double)st.capped / st.distinct : 0};
        if (!log_push(&log, row)) s = ins_fail(INS_ERR_NOMEM, "out of memory");
        test_kill_point(comm->rank, step);
        if (o->progress && root) progress(step, o->steps, first, loss, row.points_per_s, t0);
        int out_of_time = o->time_limit > 0 && trained >= o->time_limit;
        int last = step == o->steps || out_of_time;
        if (!s && eval && (step == 1 || step % (o->eval_every > 0 ? o->eval_every : every) == 0 || last)) {
            double te = now(), ib = 0, is = 0;
            if (!(s = eval(o->eval_ctx, m, &ib, &is))) {
                eval_row er = {step, row.seconds, ib, is};
                if (!eval_push(&elog, er)) s = ins_fail(INS_ERR_NOMEM, "out of memory");
            }
            eval_time += now() - te;
        }
        if (!s && root && (step % every == 0 || last)) {
            s = save_all(m, &log, o->out, csv_path, png_path);
            if (!s && eval) s = eval_write(&elog, eval_path);
        }
        last_step = step;
        if (out_of_time) break;
    }
    if (!s && root && ins_model_step(m) == first) s = save_all(m, &log, o->out, csv_path, png_path); /* nothing to do: still a checkpoint */
    if (report) {
        report->steps_done = ins_model_step(m) - first;
        report->last_loss = loss;
        report->seconds = now() - t0;
        /* this rank's clock: no exchange here, a rank may have stopped on an error */
        report->train_seconds = last_step > first ? spent0 + now() - t0 - eval_time : spent0;
        report->no_root_fraction = no_root;
    }
#undef TRAIN_SECONDS
    free(frames), free(pick), free(bones), free(pts), free(lab), free(csv), free(png), free(ecsv);
    free(log.rows), free(elog.rows);
    return s;
}
