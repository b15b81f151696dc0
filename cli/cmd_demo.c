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
    "usage: ins demo [--out DIR] [--quick] [--steps N] [--until STAGE] [--resume] [--progress]\n"
    "Run the main job end to end on the built-in procedural character (skirt, dual-quaternion\n"
    "skinning): synthesise a training set (walk) and an unseen motion (kick), train an INS model\n"
    "and a SNARF baseline (small preset), extract the canonical mesh once with a labelled\n"
    "checker texture, export the unseen motion as an animated glb and a Draco glb sequence,\n"
    "and compare INS with the SNARF-style per-frame extraction.\n"
    "  --out DIR     where everything goes (default demo-out; must be new or empty)\n"
    "  --quick       fewer frames and steps and a coarser grid: a few minutes on two cores;\n"
    "                the full size takes hours on two cores (docs/RESULTS.md)\n"
    "  --steps N     training steps of each model (default 1500, 60 with --quick)\n"
    "  --until STAGE stop after a stage: synth, train, eval, extract, export or compare\n"
    "  --resume      continue a demo in DIR that was stopped (killed, or --until): stages with\n"
    "                their log in DIR/logs are kept, a training with a checkpoint and no log\n"
    "                goes on from it (bit for bit as if never stopped); the same --quick and\n"
    "                --steps as the first run\n"
    "  --progress    progress of every stage on standard error even when it is not a terminal\n";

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

/* The stages in order, for --until. */
enum { STAGE_SYNTH, STAGE_TRAIN, STAGE_EVAL, STAGE_EXTRACT, STAGE_EXPORT, STAGE_COMPARE, STAGE_COUNT };
static const char *const stage_names[STAGE_COUNT] = {"synth", "train", "eval", "extract", "export", "compare"};

/* What a run of the demo is: its folder, whether it continues an earlier one. */
typedef struct {
    const char *logs;
    int resume;
} demo_run;

static int file_exists(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0;
}

/* Runs `ins ARGS...` (NULL-terminated) as one stage. Its standard output is the stage's log,
 * DIR/logs/LOG: written beside it and renamed there only when the stage succeeds, so a log
 * that exists marks a finished stage. With --resume a finished stage is skipped; a training
 * (`trains`) whose model exists without its log was stopped after a checkpoint and is given
 * --resume; any other stage whose output exists without its log stopped between the two
 * renames and is left to the user, never deleted. Returns the child's exit status (or 1
 * when it could not be run or was killed). */
static int run_stage(const demo_run *run, const char *label, const char *log, const char *output, int trains,
                     ...)
{
    char log_path[4096], part_path[4110];
    snprintf(log_path, sizeof log_path, "%s/%s", run->logs, log);
    snprintf(part_path, sizeof part_path, "%s.part", log_path);
    if (run->resume && file_exists(log_path)) {
        fprintf(stderr, "ins demo: %s: done before, kept\n", label);
        return 0;
    }
    int resume_training = 0;
    if (run->resume && file_exists(output)) {
        if (!trains) {
            fprintf(stderr, "ins demo: %s was written but its stage '%s' has no log: remove it and run --resume again\n",
                    output, label);
            return CLI_EXIT_USAGE;
        }
        resume_training = 1;
    }

    char *argv[48];
    int n = 0;
    argv[n++] = "ins";
    va_list ap;
    va_start(ap, trains);
    for (char *a; (a = va_arg(ap, char *)) && n < 45;) argv[n++] = a;
    va_end(ap);
    if (resume_training) argv[n++] = "--resume";
    if (progress_flag) argv[n++] = "--progress";
    argv[n] = NULL;

    fprintf(stderr, "ins demo: %s%s\n", label, resume_training ? " (going on from its checkpoint)" : "");
    time_t t0 = time(NULL);
    pid_t pid = fork();
    if (pid < 0) {
        fprintf(stderr, "ins demo: cannot start '%s': %s\n", label, strerror(errno));
        return CLI_EXIT_INTERNAL;
    }
    if (pid == 0) {
        int fd = open(part_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd < 0 || dup2(fd, STDOUT_FILENO) < 0) _exit(CLI_EXIT_INTERNAL);
        close(fd);
        execv("/proc/self/exe", argv);
        fprintf(stderr, "ins demo: cannot run ins: %s\n", strerror(errno));
        _exit(CLI_EXIT_INTERNAL);
    }
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) return CLI_EXIT_INTERNAL;
    if (!WIFEXITED(st)) {
        unlink(part_path);
        fprintf(stderr, "ins demo: stage '%s' was killed\n", label);
        return CLI_EXIT_INTERNAL;
    }
    if (WEXITSTATUS(st)) {
        unlink(part_path);
        fprintf(stderr, "ins demo: stage '%s' failed (exit %d)\n", label, WEXITSTATUS(st));
        return WEXITSTATUS(st);
    }
    if (rename(part_path, log_path) != 0) {
        fprintf(stderr, "ins demo: cannot write %s: %s\n", log_path, strerror(errno));
        return CLI_EXIT_INTERNAL;
    }
    fprintf(stderr, "ins demo:   done in %ld s\n", (long)(time(NULL) - t0));
    return 0;
}

/* A new demo needs DIR new or empty: the demo never mixes its files with older ones. */
static int prepare_out(const char *dir)
{
    struct stat sb;
    if (stat(dir, &sb) == 0) {
        if (!S_ISDIR(sb.st_mode)) return cli_usage_error("demo", "%s exists and is not a directory", dir);
        if (rmdir(dir) != 0 && errno != ENOENT)
            return cli_usage_error("demo", "%s is not empty: choose another --out (or --resume a demo there)", dir);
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

/* DIR/logs/plan.txt says which demo DIR holds, so --resume goes on with the same one. */
static int check_plan(const char *out, const char *logs, const char *plan, int resume)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/plan.txt", logs);
    if (!resume) {
        FILE *f = fopen(path, "w");
        if (!f || fprintf(f, "%s\n", plan) < 0 || fclose(f) != 0)
            return cli_usage_error("demo", "cannot write %s: %s", path, strerror(errno));
        return 0;
    }
    char had[128] = "";
    FILE *f = fopen(path, "r");
    if (!f) return cli_usage_error("demo", "--resume: %s is not from ins demo (no logs/plan.txt)", out);
    if (!fgets(had, sizeof had, f)) had[0] = 0;
    fclose(f);
    had[strcspn(had, "\n")] = 0;
    if (strcmp(had, plan))
        return cli_usage_error("demo", "--resume: the demo there is '%s', not '%s': give the first run's --quick and --steps",
                               had, plan);
    return 0;
}

int cmd_demo(int argc, char **argv)
{
    static const struct option opts[] = {{"out", required_argument, 0, 'o'},
                                         {"quick", no_argument, 0, 'q'},
                                         {"steps", required_argument, 0, 's'},
                                         {"until", required_argument, 0, 'u'},
                                         {"resume", no_argument, 0, 'r'},
                                         {"progress", no_argument, 0, 'P'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *out = "demo-out";
    int quick = 0, resume = 0, until = STAGE_COUNT - 1;
    long steps_asked = 0;
    optind = 1;
    opterr = 0;
    for (int c; (c = getopt_long(argc, argv, ":", opts, NULL)) != -1;) {
        switch (c) {
        case 'o': out = optarg; break;
        case 'q': quick = 1; break;
        case 's':
            if (!cli_parse_int(optarg, 1, 10000000, &steps_asked))
                return cli_usage_error("demo", "--steps must be a positive integer, not '%s'", optarg);
            break;
        case 'u':
            for (until = 0; until < STAGE_COUNT && strcmp(optarg, stage_names[until]); until++) {}
            if (until == STAGE_COUNT)
                return cli_usage_error("demo", "--until %s: not a stage (synth, train, eval, extract, export, compare)",
                                       optarg);
            break;
        case 'r': resume = 1; break;
        case 'P': progress_flag = 1; break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        case ':': return cli_usage_error("demo", "%s needs a value", argv[optind - 1]);
        default: return cli_usage_error("demo", "unknown option %s (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("demo", "unexpected argument '%s'", argv[optind]);
    demo_plan p = quick ? plan_quick : plan_full;
    if (steps_asked) p.steps = (int)steps_asked;
    int rc = 0;
    if (resume) {
        struct stat sb;
        if (stat(out, &sb) != 0 || !S_ISDIR(sb.st_mode))
            return cli_usage_error("demo", "--resume: %s is not a demo directory", out);
    } else if ((rc = prepare_out(out))) {
        return rc;
    }

    char tf[16], vf[16], steps[16], res[16], tsize[16], points[16], plan[64];
    snprintf(tf, sizeof tf, "%d", p.train_frames);
    snprintf(vf, sizeof vf, "%d", p.test_frames);
    snprintf(steps, sizeof steps, "%d", p.steps);
    snprintf(res, sizeof res, "%d", p.res);
    snprintf(tsize, sizeof tsize, "%d", p.texture_size);
    snprintf(points, sizeof points, "%d", p.eval_points);
    snprintf(plan, sizeof plan, "%s, %d steps", quick ? "quick" : "full", p.steps);

    char *logs = join(out, "logs"), *train = join(out, "train"), *test = join(out, "test-kick");
    char *ins_model = join(out, "ins.safetensors"), *snarf_model = join(out, "snarf.safetensors");
    char *canon = join(out, "canonical.glb"), *anim = join(out, "kick-anim.glb");
    char *seq = join(out, "kick-draco"), *report = join(out, "report");
    char *models = NULL;
    if (!resume && mkdir(logs, 0777) != 0) {
        rc = cli_usage_error("demo", "cannot create %s: %s", logs, strerror(errno));
        goto done;
    }
    if ((rc = check_plan(out, logs, plan, resume))) goto done;
    const demo_run run = {.logs = logs, .resume = resume};

    /* Trained on a walk (the skirt swinging) and random poses, from the posed meshes and
     * bone transforms alone (no skin weights); the kick is never seen. */
    rc = run_stage(&run, "synthesising the training motions (walk and random poses, skirt, dqs)", "synth-train.txt",
                   train, 0, "synth", "--character", "procedural", "--motion", "walk+random", "--frames", tf,
                   "--deform", "dqs", "--cloth", "skirt", "--out", train, (char *)NULL);
    if (!rc)
        rc = run_stage(&run, "synthesising the unseen motion (kick)", "synth-kick.txt", test, 0, "synth",
                       "--character", "procedural", "--motion", "kick", "--frames", vf, "--deform", "dqs",
                       "--cloth", "skirt", "--out", test, (char *)NULL);
    if (!rc && until >= STAGE_TRAIN)
        rc = run_stage(&run, "training INS (small preset)", "train-ins.json", ins_model, 1, "train", "--data",
                       train, "--preset", "small", "--steps", steps, "--out", ins_model, "--json", (char *)NULL);
    if (!rc && until >= STAGE_TRAIN)
        rc = run_stage(&run, "training the SNARF baseline (small preset)", "train-snarf.json", snarf_model, 1,
                       "train", "--data", train, "--preset", "small", "--variant", "snarf", "--steps", steps,
                       "--out", snarf_model, "--json", (char *)NULL);
    if (!rc && until >= STAGE_EVAL)
        rc = run_stage(&run, "evaluating INS on the unseen kick", "eval-kick.json", "", 0, "eval", "--model",
                       ins_model, "--data", test, "--points", points, "--json", (char *)NULL);
    if (!rc && until >= STAGE_EXTRACT)
        rc = run_stage(&run, "extracting the canonical mesh once, textured", "extract.json", canon, 0, "extract",
                       "--model", ins_model, "--res", res, "--texture", "checker", "--texture-size", tsize, "--out",
                       canon, "--json", (char *)NULL);
    if (!rc && until >= STAGE_EXPORT)
        rc = run_stage(&run, "exporting the kick as an animated glb", "export-anim.json", anim, 0, "export",
                       "--model", ins_model, "--mesh", canon, "--motion", "kick", "--frames", vf, "--format",
                       "anim-glb", "--out", anim, "--json", (char *)NULL);
    if (!rc && until >= STAGE_EXPORT)
        rc = run_stage(&run, "exporting the kick as a Draco glb sequence", "export-draco.json", seq, 0, "export",
                       "--model", ins_model, "--mesh", canon, "--motion", "kick", "--frames", vf, "--format",
                       "glb-seq", "--draco", "--out", seq, "--json", (char *)NULL);
    if (!rc && until >= STAGE_COMPARE) {
        size_t n = strlen(ins_model) + strlen(snarf_model) + 16;
        models = malloc(n);
        if (!models) {
            rc = CLI_EXIT_INTERNAL;
        } else {
            snprintf(models, n, "ins=%s,snarf=%s", ins_model, snarf_model);
            rc = run_stage(&run, "comparing INS with SNARF-style per-frame extraction", "compare.json", report, 0,
                           "compare", "--data", test, "--models", models, "--res", res, "--points", points,
                           "--out", report, "--json", (char *)NULL);
        }
    }
    if (!rc && until < STAGE_COMPARE) {
        char again[32] = "";
        if (steps_asked) snprintf(again, sizeof again, " --steps %ld", steps_asked);
        printf("ins demo: stopped after '%s'; ins demo --resume --out %s%s%s goes on\n", stage_names[until], out,
               quick ? " --quick" : "", again);
    } else if (!rc) {
        printf("ins demo: done\n");
        printf("  training set        %s (walk with a skirt, %s frames)\n", train, tf);
        printf("  unseen motion       %s (kick, %s frames)\n", test, vf);
        printf("  INS model           %s (loss curve beside it)\n", ins_model);
        printf("  SNARF model         %s\n", snarf_model);
        printf("  canonical mesh      %s\n", canon);
        printf("  animated glb        %s\n", anim);
        printf("  Draco sequence      %s/\n", seq);
        printf("  comparison report   %s/report.md (contact_sheet.png, plots)\n", report);
        printf("  stage logs          %s/\n", logs);
    }
done:
    free(logs), free(train), free(test), free(ins_model), free(snarf_model), free(canon);
    free(anim), free(seq), free(report), free(models);
    return rc;
}
