/* ins demo [--out DIR] [--quick]: the whole pipeline on the built-in character.
 *
 * Each stage is the same `ins` executable run as a child process with the documented
 * command line, so the demo exercises exactly what a user would type, each stage keeps its
 * own progress display and error message, and a failing stage stops the demo with its exit
 * status. The JSON each stage prints goes to a file in DIR/logs. */
#include "cli.h"

#include <errno.h>
#include <getopt.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <time.h>
#include <unistd.h>

static const char *help =
    "usage: ins demo [--out DIR] [--quick] [--progress]\n"
    "Run the main job end to end on the built-in procedural character (skirt, dual-quaternion\n"
    "skinning): synthesise a training set (walk) and an unseen motion (kick), train an INS model\n"
    "and a SNARF baseline (small preset), extract the canonical mesh once with a labelled\n"
    "checker texture, export the unseen motion as an animated glb and a Draco glb sequence,\n"
    "and compare INS with the SNARF-style per-frame extraction.\n"
    "  --out DIR   where everything goes (default demo-out; must be new or empty)\n"
    "  --quick     fewer frames and steps and a coarser grid: a few minutes on two cores\n"
    "  --progress  progress of every stage on standard error even when it is not a terminal\n";

/* What the two modes do; the full one is what docs/RESULTS.md measures at larger scale. */
typedef struct {
    int train_frames; /* frames per training motion */
    int test_frames;
    int steps;
    int res;          /* extraction and comparison grid */
    int texture_size;
    int eval_points;  /* per frame */
} demo_plan;

static const demo_plan plan_full = {12, 8, 1500, 256, 1024, 100000};
static const demo_plan plan_quick = {4, 4, 60, 96, 512, 20000};

static int progress_flag;

/* Runs `ins ARGS...` (NULL-terminated), stdout to `json_path` when not NULL. Returns the
 * child's exit status (or 1 when it could not be run or was killed). */
static int run_stage(const char *label, const char *json_path, ...)
{
    char *argv[48];
    int n = 0;
    argv[n++] = "ins";
    va_list ap;
    va_start(ap, json_path);
    for (char *a; (a = va_arg(ap, char *)) && n < 46;) argv[n++] = a;
    va_end(ap);
    if (progress_flag) argv[n++] = "--progress";
    argv[n] = NULL;

    fprintf(stderr, "ins demo: %s\n", label);
    time_t t0 = time(NULL);
    pid_t pid = fork();
    if (pid < 0) {
        fprintf(stderr, "ins demo: cannot start '%s': %s\n", label, strerror(errno));
        return CLI_EXIT_INTERNAL;
    }
    if (pid == 0) {
        if (json_path) {
            int fd = open(json_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
            if (fd < 0 || dup2(fd, STDOUT_FILENO) < 0) _exit(CLI_EXIT_INTERNAL);
            close(fd);
        }
        execv("/proc/self/exe", argv);
        fprintf(stderr, "ins demo: cannot run ins: %s\n", strerror(errno));
        _exit(CLI_EXIT_INTERNAL);
    }
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) return CLI_EXIT_INTERNAL;
    if (!WIFEXITED(st)) {
        fprintf(stderr, "ins demo: stage '%s' was killed\n", label);
        return CLI_EXIT_INTERNAL;
    }
    if (WEXITSTATUS(st)) {
        fprintf(stderr, "ins demo: stage '%s' failed (exit %d)\n", label, WEXITSTATUS(st));
        return WEXITSTATUS(st);
    }
    fprintf(stderr, "ins demo:   done in %ld s\n", (long)(time(NULL) - t0));
    return 0;
}

/* DIR must be new or empty: the demo never mixes its files with older ones. */
static int prepare_out(const char *dir)
{
    struct stat sb;
    if (stat(dir, &sb) == 0) {
        if (!S_ISDIR(sb.st_mode)) return cli_usage_error("demo", "%s exists and is not a directory", dir);
        if (rmdir(dir) != 0 && errno != ENOENT)
            return cli_usage_error("demo", "%s is not empty: choose another --out", dir);
    }
    if (mkdir(dir, 0777) != 0) return cli_usage_error("demo", "cannot create %s: %s", dir, strerror(errno));
    return 0;
}

static char *join(const char *dir, const char *name)
{
    size_t n = strlen(dir) + strlen(name) + 2;
    char *s = malloc(n);
    if (!s) {
        fprintf(stderr, "ins demo: out of memory\n");
        exit(CLI_EXIT_INTERNAL);
    }
    snprintf(s, n, "%s/%s", dir, name);
    return s;
}

int cmd_demo(int argc, char **argv)
{
    static const struct option opts[] = {{"out", required_argument, 0, 'o'},
                                         {"quick", no_argument, 0, 'q'},
                                         {"progress", no_argument, 0, 'P'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *out = "demo-out";
    int quick = 0;
    optind = 1;
    opterr = 0;
    for (int c; (c = getopt_long(argc, argv, ":", opts, NULL)) != -1;) {
        switch (c) {
        case 'o': out = optarg; break;
        case 'q': quick = 1; break;
        case 'P': progress_flag = 1; break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        case ':': return cli_usage_error("demo", "%s needs a value", argv[optind - 1]);
        default: return cli_usage_error("demo", "unknown option %s (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("demo", "unexpected argument '%s'", argv[optind]);
    const demo_plan *p = quick ? &plan_quick : &plan_full;
    int rc = prepare_out(out);
    if (rc) return rc;

    char tf[16], vf[16], steps[16], res[16], tsize[16], points[16];
    snprintf(tf, sizeof tf, "%d", p->train_frames);
    snprintf(vf, sizeof vf, "%d", p->test_frames);
    snprintf(steps, sizeof steps, "%d", p->steps);
    snprintf(res, sizeof res, "%d", p->res);
    snprintf(tsize, sizeof tsize, "%d", p->texture_size);
    snprintf(points, sizeof points, "%d", p->eval_points);

    char *logs = join(out, "logs"), *train = join(out, "train"), *test = join(out, "test-kick");
    char *ins_model = join(out, "ins.safetensors"), *snarf_model = join(out, "snarf.safetensors");
    char *canon = join(out, "canonical.glb"), *anim = join(out, "kick-anim.glb");
    char *seq = join(out, "kick-draco"), *report = join(out, "report");
    char *models = NULL;
    if (mkdir(logs, 0777) != 0) {
        rc = cli_usage_error("demo", "cannot create %s: %s", logs, strerror(errno));
        goto done;
    }
    char *j_train = join(logs, "train-ins.json"), *j_snarf = join(logs, "train-snarf.json");
    char *j_extract = join(logs, "extract.json"), *j_anim = join(logs, "export-anim.json");
    char *j_seq = join(logs, "export-draco.json"), *j_cmp = join(logs, "compare.json");
    char *j_eval = join(logs, "eval-kick.json");

    /* Trained on a walk (the skirt swinging) and random poses, from the posed meshes and
     * bone transforms alone (no skin weights); the kick is never seen. */
    rc = run_stage("synthesising the training motions (walk and random poses, skirt, dqs)", NULL, "synth",
                   "--character", "procedural", "--motion", "walk+random", "--frames", tf, "--deform",
                   "dqs", "--cloth", "skirt", "--out", train, (char *)NULL);
    if (!rc)
        rc = run_stage("synthesising the unseen motion (kick)", NULL, "synth", "--character",
                       "procedural", "--motion", "kick", "--frames", vf, "--deform", "dqs",
                       "--cloth", "skirt", "--out", test, (char *)NULL);
    if (!rc)
        rc = run_stage("training INS (small preset)", j_train, "train", "--data", train, "--preset",
                       "small", "--steps", steps, "--out", ins_model,
                       "--json", (char *)NULL);
    if (!rc)
        rc = run_stage("training the SNARF baseline (small preset)", j_snarf, "train", "--data",
                       train, "--preset", "small", "--variant", "snarf", "--steps", steps,
                       "--out", snarf_model, "--json", (char *)NULL);
    if (!rc)
        rc = run_stage("evaluating INS on the unseen kick", j_eval, "eval", "--model", ins_model,
                       "--data", test, "--points", points, "--json", (char *)NULL);
    if (!rc)
        rc = run_stage("extracting the canonical mesh once, textured", j_extract, "extract",
                       "--model", ins_model, "--res", res, "--texture", "checker",
                       "--texture-size", tsize, "--out", canon, "--json", (char *)NULL);
    if (!rc)
        rc = run_stage("exporting the kick as an animated glb", j_anim, "export", "--model",
                       ins_model, "--mesh", canon, "--motion", "kick", "--frames", vf,
                       "--format", "anim-glb", "--out", anim, "--json", (char *)NULL);
    if (!rc)
        rc = run_stage("exporting the kick as a Draco glb sequence", j_seq, "export", "--model",
                       ins_model, "--mesh", canon, "--motion", "kick", "--frames", vf,
                       "--format", "glb-seq", "--draco", "--out", seq, "--json", (char *)NULL);
    if (!rc) {
        size_t n = strlen(ins_model) + strlen(snarf_model) + 16;
        models = malloc(n);
        if (!models) {
            rc = CLI_EXIT_INTERNAL;
        } else {
            snprintf(models, n, "ins=%s,snarf=%s", ins_model, snarf_model);
            rc = run_stage("comparing INS with SNARF-style per-frame extraction", j_cmp, "compare",
                           "--data", test, "--models", models, "--res", res, "--points", points,
                           "--out", report, "--json", (char *)NULL);
        }
    }
    if (!rc) {
        printf("ins demo: done\n");
        printf("  training set        %s (walk with a skirt, %s frames)\n", train, tf);
        printf("  unseen motion       %s (kick, %s frames)\n", test, vf);
        printf("  INS model           %s (loss curve beside it)\n", ins_model);
        printf("  SNARF model         %s\n", snarf_model);
        printf("  canonical mesh      %s\n", canon);
        printf("  animated glb        %s\n", anim);
        printf("  Draco sequence      %s/\n", seq);
        printf("  comparison report   %s/report.md (contact_sheet.png, plots)\n", report);
        printf("  stage JSON          %s/\n", logs);
    }
    free(j_train), free(j_snarf), free(j_extract), free(j_anim), free(j_seq), free(j_cmp), free(j_eval);
done:
    free(logs), free(train), free(test), free(ins_model), free(snarf_model), free(canon);
    free(anim), free(seq), free(report), free(models);
    return rc;
}
