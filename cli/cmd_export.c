/* ins export --model MODEL.safetensors --mesh CANONICAL.glb --motion SPEC [--data DIR]
 *            [--frames N] [--fps F] --format anim-glb|glb-seq|vat|ply [--draco] [--embed-texture]
 *            --out PATH [--viewer] [--json]
 * The canonical mesh reposed into every frame of a motion and written frame by frame. */
#include "cli.h"

#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>
#include <unistd.h>

#include "ins_io.h"
#include "ins_texprop.h"

static const char *help =
    "usage: ins export --model MODEL.safetensors --mesh CANONICAL.glb|.ply|.obj --motion SPEC\n"
    "                  [--data DIR] [--frames N] [--fps F] --format anim-glb|glb-seq|vat|ply|rig-glb\n"
    "                  [--draco] [--embed-texture] --out PATH [--viewer] [--seed S] [--linear]\n"
    "                  [--progress] [--json]\n"
    "Repose the canonical mesh (from `ins extract`) into every frame of a motion with the\n"
    "model's closed-form repose pass, recompute its normals, and stream the frames to PATH.\n"
    "Every frame has the canonical mesh's vertices, faces and UVs, so its texture follows.\n"
    "  --mesh M       a .glb (its first mesh, UVs and PNG base-colour texture) or an untextured\n"
    "                 .ply/.obj, in canonical space\n"
    "  --motion SPEC  where each frame's pose comes from, on the model's skeleton (the one its\n"
    "                 checkpoint stores):\n"
    "                   data          the poses of --data DIR (poses.safetensors), its first N\n"
    "                                 frames (all by default), at its fps\n"
    "                   walk, squat, arms, twist, kick, random\n"
    "                                 procedural motions of the CMU skeleton (120 frames by\n"
    "                                 default); FILE.bvh retargets a clip by joint name (its own\n"
    "                                 frame count by default). Joint names come from --data DIR\n"
    "                                 when given (the glTF character its dataset.json names, if\n"
    "                                 any), else the model must be of the built-in character\n"
    "                   anim:NAME_OR_INDEX\n"
    "                                 an animation of the glTF character that --data DIR was\n"
    "                                 made from (dataset.json source.character); needs --data\n"
    "                 Giving --data never changes where the poses come from: only 'data' reads them.\n"
    "  --frames N     frames to export (default: as above)\n"
    "  --fps F        playback rate written to the files (default: the motion's, else 30)\n"
    "  --format F     anim-glb: one .glb, a morph target per frame (frame_NNNNNN), weights\n"
    "                           animation lasting frames / fps, frame 0 the default pose\n"
    "                 glb-seq:  folder of frame_000000.glb ... sharing texture.png beside them,\n"
    "                           and sequence.json (frames, fps, file names)\n"
    "                 vat:      folder of positions.exr, normals.exr (channels R,G,B = x,y,z;\n"
    "                           vertex i of frame f at texel (i mod W, f*R + i div W), W =\n"
    "                           min(vertices, 4096), R = ceil(vertices / W), at most 16384\n"
    "                           rows) and vat.glb (layout in its extras) that plays them\n"
    "                 ply:      folder of frame_000000.ply ...\n"
    "                 rig-glb:  one .glb: the canonical mesh as a glTF skin on the model's rest\n"
    "                           skeleton (JOINTS_0/WEIGHTS_0: of the LBS network's 8 largest weights\n"
    "                           at the rest pose's code, the 4 whose skinning, refitted, best\n"
    "                           reproduces its full skinning over the motion's, the --data and\n"
    "                           random poses), any motion as joint rotations (and the root's\n"
    "                           translation), and the PINs' pose correctives as morph targets\n"
    "                           with per-frame weights. --motion is optional here (without it:\n"
    "                           no animation; correctives, if any, at weight 0)\n"
    "  --correctives N  rig-glb: at most N corrective morph targets (default 16, 0: none),\n"
    "                 fitted on the motion's frames, the --data poses and random poses\n"
    "  --corrective-bound MM  rig-glb: the fewest targets whose RMS bind-pose residual over the\n"
    "                 fit poses is at most MM millimetres (model units / 1000; default 0.5)\n"
    "  --draco        glb-seq only: KHR_draco_mesh_compression, sequential (vertex order kept),\n"
    "                 14 position bits, UV bits for half a texel of the texture (>= 12), 10 normal bits\n"
    "  --embed-texture  glb-seq only: the texture in every frame (self-contained files) instead\n"
    "                 of once in texture.png\n"
    "  --out PATH     the file (anim-glb) or folder; folders are built in PATH.tmp-XXXXXX and\n"
    "                 renamed at the end, replacing an earlier export (never other files)\n"
    "  --viewer       glb formats: also write viewer.html and three/ beside the .glb (anim-glb) or\n"
    "                 in the folder (glb-seq, vat): a three.js page that plays it, with orbit\n"
    "                 controls, play/pause and a time slider (URL hash #t=0.5 shows that fraction\n"
    "                 of the animation, paused; the title turns 'ins viewer: ready' when drawn).\n"
    "                 three.js is copied from $INS_THREE_DIR when set, else from the source tree's\n"
    "                 tools/viewer/node_modules/three (npm ci --prefix tools/viewer)\n"
    "  --seed S       seed of the random motion (default 1)\n"
    "  --linear       anim-glb: interpolate linearly between frames (default: step)\n"
    "  --progress     progress (frames, fps, ETA) on standard error even when not a terminal\n"
    "  --json         one JSON object on standard output: frames, vertices, seconds,\n"
    "                 seconds_per_frame, bytes (the export's), failed_vertices, viewer_bytes\n"
    "                 (the viewer and its copy of three.js, 0 without --viewer); rig-glb adds\n"
    "                 joints, targets, fit_poses, rig_error_mm (mean and max of the file as an\n"
    "                 engine plays it, correctives in, on the motion; without one on the\n"
    "                 unseen poses) and error_mm: the rig's vertex distance to the\n"
    "                 INS repose (mean, max, per frame; with and without correctives) on the\n"
    "                 motion and on 60 unseen random poses (model units x 1000: mm for metres)\n"
    "Vertices whose repose comes out non-finite keep their last good position; they are\n"
    "counted (failed_vertices) and reported on standard error.\n"
    "Under `mpirun -np N` (a build with MPI) the frames are split over the N ranks; the files\n"
    "are the same bytes as one process writes (docs/SCALING.md).\n";

typedef struct {
    double t0;
    int shown;
} progress_state;

static double now_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void show_progress(void *p, int done, int total)
{
    progress_state *st = p;
    double el = now_seconds() - st->t0, fps = el > 0 ? done / el : 0;
    double eta = fps > 0 ? (total - done) / fps : 0;
    fprintf(stderr, "\r  export: frame %d of %d, %.1f frames/s, ETA %.0f s   ", done, total, fps, eta);
    if (done == total) fputc('\n', stderr);
    st->shown = 1;
}


/* The canonical mesh: a .glb (with UVs and PNG texture) or an untextured .ply/.obj. */
typedef struct {
    ins_io_glb_mesh_data glb;
    ins_io_mesh plain;
    ins_texprop_canonical c;
} canonical_mesh;

static int load_mesh(canonical_mesh *cm, const char *path)
{
    memset(cm, 0, sizeof *cm);
    ins_io_status is;
    if (cli_has_ext(path, ".glb") || cli_has_ext(path, ".gltf")) {
        if ((is = ins_io_glb_mesh_read(path, &cm->glb))) goto fail;
        ins_io_glb_mesh_data *g = &cm->glb;
        cm->c = (ins_texprop_canonical){g->mesh.positions, g->mesh.uvs, g->mesh.faces, g->mesh.num_vertices,
                                        g->mesh.num_faces, NULL, 0};
        if (g->texture && !strcmp(g->texture_mime, "image/png") && g->mesh.uvs) {
            cm->c.texture_png = g->texture;
            cm->c.texture_png_size = g->texture_size;
        } else if (g->texture) {
            fprintf(stderr, "ins export: warning: %s: its texture (%s%s) is not carried; only PNG textures with UVs are\n",
                    path, g->texture_mime[0] ? g->texture_mime : "unknown type", g->mesh.uvs ? "" : ", no UVs");
        }
        return 0;
    }
    if (!cli_has_ext(path, ".ply") && !cli_has_ext(path, ".obj"))
        return cli_usage_error("export", "--mesh must end in .glb, .gltf, .ply or .obj: %s", path);
    if ((is = ins_io_mesh_read(path, &cm->plain))) goto fail;
    cm->c = (ins_texprop_canonical){cm->plain.positions, NULL, cm->plain.faces, cm->plain.num_vertices,
                                    cm->plain.num_faces, NULL, 0};
    return 0;
fail:
    fprintf(stderr, "ins export: %s\n", ins_io_last_error());
    return is == INS_IO_STATUS_NO_MEMORY || is == INS_IO_STATUS_INTERNAL ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
}

static void free_mesh(canonical_mesh *cm)
{
    ins_io_glb_mesh_data_free(&cm->glb);
    ins_io_mesh_free(&cm->plain);
}

/* ---- rig-glb: its own branch (one file, an optional motion, errors in the JSON) ---------- */

static json_t *mm_array(const double *v, int n)
{
    json_t *a = json_array();
    for (int i = 0; v && i < n; i++) json_array_append_new(a, json_real(1000 * v[i]));
    return a;
}

static double mean_of(const double *v, int n)
{
    double s = 0;
    for (int i = 0; i < n; i++) s += v[i];
    return n ? s / n : 0;
}

static double max_of(const double *v, int n)
{
    double m = 0;
    for (int i = 0; i < n; i++) m = v[i] > m ? v[i] : m;
    return m;
}

/* {mean, max, mean_corrected, max_corrected, frames: {...}} in millimetres (model units x 1000). */
static json_t *errors_json(const ins_texprop_rig_errors *e)
{
    int n = e->frames;
    json_t *o = json_pack("{s:i,s:f,s:f}", "frames", n, "mean", 1000 * mean_of(e->mean, n), "max", 1000 * max_of(e->max, n));
    if (e->mean_corr) {
        json_object_set_new(o, "mean_corrected", json_real(1000 * mean_of(e->mean_corr, n)));
        json_object_set_new(o, "max_corrected", json_real(1000 * max_of(e->max_corr, n)));
    }
    json_t *pf = json_pack("{s:o,s:o}", "mean", mm_array(e->mean, n), "max", mm_array(e->max, n));
    if (e->mean_corr) {
        json_object_set_new(pf, "mean_corrected", mm_array(e->mean_corr, n));
        json_object_set_new(pf, "max_corrected", mm_array(e->max_corr, n));
    }
    json_object_set_new(o, "per_frame", pf);
    return o;
}

typedef struct {
    const char *model, *mesh, *motion, *data, *out, *three;
    long frames, seed, correctives;
    double fps, bound_mm;
    int progress, json;
} rig_args;

static int export_rig(const rig_args *a)
{
    ins_model *m;
    ins_status s;
    if ((s = ins_checkpoint_load(&m, a->model))) return cli_status_error("export", s);
    canonical_mesh cm;
    int rc = load_mesh(&cm, a->mesh);
    ins_texprop_motion *mo = NULL, *fit[2] = {NULL, NULL}, *unseen = NULL;
    int nfit = 0;
    ins_texprop_motion_options mopt = {.data_dir = a->data, .num_frames = (int)a->frames, .seed = (uint64_t)a->seed};
    if (!rc && a->motion && (s = ins_texprop_motion_open(&mo, m, a->motion, &mopt))) rc = cli_status_error("export", s);
    if (!rc) {
        /* the poses the skin weights and correctives are fitted on besides the motion's: the
         * training poses (--data) and random ones; and random ones they are not fitted on,
         * to measure */
        ins_texprop_motion_options fo = {.data_dir = a->data, .num_frames = 120, .seed = (uint64_t)a->seed + 1};
        if (a->data && !ins_texprop_motion_open(&fit[nfit], m, "data", &(ins_texprop_motion_options){.data_dir = a->data}))
            nfit++;
        if (!ins_texprop_motion_open(&fit[nfit], m, "random", &fo)) nfit++;
        else fprintf(stderr, "ins export: note: no random poses to fit the skin weights and correctives on (%s)\n", ins_last_error());
    }
    if (!rc) {
        ins_texprop_motion_options uo = {.data_dir = a->data, .num_frames = 60, .seed = (uint64_t)a->seed + 1000};
        if (ins_texprop_motion_open(&unseen, m, "random", &uo)) unseen = NULL;
    }
    ins_texprop_rig_report rep = {0};
    progress_state ps = {now_seconds(), 0};
    if (!rc) {
        ins_texprop_rig_options ro = {.fps = (float)a->fps, .max_targets = (int)a->correctives,
                                      .target_bound = a->bound_mm / 1000, .fit = (const ins_texprop_motion *const *)fit,
                                      .num_fit = nfit, .unseen = unseen, .viewer_three_dir = a->three,
                                      .progress = a->progress ? show_progress : NULL, .progress_ctx = &ps};
        s = ins_texprop_rig_export(a->out, m, &cm.c, mo, &ro, &rep);
        if (s && ps.shown) fputc('\n', stderr);
        if (s) rc = cli_status_error("export", s);
    }
    if (!rc && a->json) {
        json_t *err = json_pack("{s:o}", "motion", errors_json(&rep.motion));
        if (rep.unseen.frames) json_object_set_new(err, "unseen", errors_json(&rep.unseen));
        /* CLI.md's summary: the file as an engine plays it (correctives in where it has
         * them) against the INS repose, on the exported motion, or on the unseen poses
         * when there is none. */
        const ins_texprop_rig_errors *played = rep.motion.frames ? &rep.motion : &rep.unseen;
        int pn = played->frames;
        const double *pm = played->mean_corr ? played->mean_corr : played->mean;
        const double *px = played->max_corr ? played->max_corr : played->max;
        json_t *summary = pn ? json_pack("{s:f,s:f}", "mean", 1000 * mean_of(pm, pn), "max", 1000 * max_of(px, pn))
                             : json_null();
        json_t *o = json_pack("{s:s,s:I,s:I,s:i,s:i,s:i,s:f,s:f,s:f,s:f,s:I,s:I,s:o,s:o}", "format", "rig-glb",
                              "frames", (json_int_t)rep.frames, "vertices", (json_int_t)rep.vertices, "joints",
                              rep.joints, "targets", rep.targets, "fit_poses", rep.fit_poses, "fit_rms_mm",
                              1000 * rep.fit_rms, "fit_rms_corrected_mm", 1000 * rep.fit_rms_corr, "seconds",
                              rep.seconds, "seconds_per_frame", rep.frames ? rep.seconds / rep.frames : 0.0, "bytes",
                              (json_int_t)rep.bytes, "viewer_bytes", (json_int_t)rep.viewer_bytes, "rig_error_mm",
                              summary, "error_mm", err);
        char *t = o ? json_dumps(o, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(6)) : NULL;
        if (t) puts(t);
        else rc = cli_status_error("export", ins_fail(INS_ERR_NOMEM, "out of memory"));
        free(t);
        json_decref(o);
    } else if (!rc && a->progress) {
        fprintf(stderr, "ins export: %s: rig of %zu vertices, %d joints, %d frames, %d correctives, %.2f s, %llu bytes\n",
                a->out, rep.vertices, rep.joints, rep.frames, rep.targets, rep.seconds, (unsigned long long)rep.bytes);
    }
    ins_texprop_rig_report_free(&rep);
    ins_texprop_motion_free(mo);
    for (int i = 0; i < nfit; i++) ins_texprop_motion_free(fit[i]);
    ins_texprop_motion_free(unseen);
    free_mesh(&cm);
    ins_model_free(m);
    return rc;
}

int cmd_export(int argc, char **argv)
{
    static const struct option opts[] = {{"model", required_argument, 0, 'm'},
                                         {"mesh", required_argument, 0, 'M'},
                                         {"motion", required_argument, 0, 'n'},
                                         {"data", required_argument, 0, 'd'},
                                         {"frames", required_argument, 0, 'f'},
                                         {"fps", required_argument, 0, 'r'},
                                         {"format", required_argument, 0, 'F'},
                                         {"draco", no_argument, 0, 'D'},
                                         {"embed-texture", no_argument, 0, 'E'},
                                         {"out", required_argument, 0, 'o'},
                                         {"viewer", no_argument, 0, 'v'},
                                         {"seed", required_argument, 0, 's'},
                                         {"linear", no_argument, 0, 'l'},
                                         {"progress", no_argument, 0, 'P'},
                                         {"json", no_argument, 0, 'j'},
                                         {"correctives", required_argument, 0, 'C'},
                                         {"corrective-bound", required_argument, 0, 'B'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *model = NULL, *mesh = NULL, *motion = NULL, *data = NULL, *format = NULL, *out = NULL;
    long frames = 0, seed = 1, correctives = -1;
    double fps = 0, bound_mm = -1;
    int draco = 0, embed = 0, viewer = 0, linear = 0, progress = isatty(2), json = 0, c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'm': model = optarg; break;
        case 'M': mesh = optarg; break;
        case 'n': motion = optarg; break;
        case 'd': data = optarg; break;
        case 'F': format = optarg; break;
        case 'o': out = optarg; break;
        case 'D': draco = 1; break;
        case 'E': embed = 1; break;
        case 'v': viewer = 1; break;
        case 'l': linear = 1; break;
        case 'P': progress = 1; break;
        case 'j': json = 1; break;
        case 'f':
            if (!cli_parse_int(optarg, 1, 1000000, &frames))
                return cli_usage_error("export", "--frames must be an integer from 1 to 1000000, not '%s'", optarg);
            break;
        case 's':
            if (!cli_parse_int(optarg, 0, 2147483647L, &seed))
                return cli_usage_error("export", "--seed must be a non-negative integer, not '%s'", optarg);
            break;
        case 'r': {
            char *end;
            fps = strtod(optarg, &end);
            if (*end || end == optarg || !isfinite(fps) || fps <= 0 || fps > 1000)
                return cli_usage_error("export", "--fps must be a number above 0 and at most 1000, not '%s'", optarg);
            break;
        }
        case 'C':
            if (!cli_parse_int(optarg, 0, 256, &correctives))
                return cli_usage_error("export", "--correctives must be an integer from 0 to 256, not '%s'", optarg);
            break;
        case 'B': {
            char *end;
            bound_mm = strtod(optarg, &end);
            if (*end || end == optarg || !isfinite(bound_mm) || bound_mm <= 0)
                return cli_usage_error("export", "--corrective-bound must be a positive number of millimetres, not '%s'", optarg);
            break;
        }
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("export", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("export", "unexpected argument '%s'", argv[optind]);
    int root = ins_get_comm()->rank == 0; /* rank 0 alone reports */
    if (!root) progress = 0;
    if (format && !strcmp(format, "rig-glb")) { /* a separate branch: one file, --motion optional */
        if (!model || !mesh || !out) return cli_usage_error("export", "--model, --mesh, --format and --out are required");
        if (ins_get_comm()->size > 1)
            return cli_usage_error("export", "--format rig-glb runs as one process, not %d MPI ranks", ins_get_comm()->size);
        if (!cli_has_ext(out, ".glb")) return cli_usage_error("export", "--format rig-glb writes one file: --out must end in .glb");
        if (draco || embed || linear) return cli_usage_error("export", "--draco, --embed-texture and --linear are not for rig-glb");
        const char *three = viewer ? ins_texprop_viewer_three_dir() : NULL;
        if (viewer && (!three || access(three, R_OK) != 0))
            return cli_usage_error("export", "--viewer needs three.js: run 'npm ci --prefix tools/viewer' or set INS_THREE_DIR (%s)",
                                   three ? three : "no default");
        rig_args ra = {model, mesh, motion, data, out, three, frames, seed, correctives < 0 ? 16 : correctives,
                       fps, bound_mm < 0 ? 0.5 : bound_mm, progress, json};
        return export_rig(&ra);
    }
    if (correctives >= 0 || bound_mm >= 0) return cli_usage_error("export", "--correctives and --corrective-bound are for rig-glb");
    if (!model || !mesh || !motion || !format || !out)
        return cli_usage_error("export", "--model, --mesh, --motion, --format and --out are required");
    ins_texprop_format fmt;
    ins_status s;
    if ((s = ins_texprop_format_parse(format, &fmt))) return cli_status_error("export", s);
    if (draco && fmt != INS_TEXPROP_FORMAT_GLB_SEQ) return cli_usage_error("export", "--draco is for --format glb-seq only");
    if (embed && fmt != INS_TEXPROP_FORMAT_GLB_SEQ) return cli_usage_error("export", "--embed-texture is for --format glb-seq only");
    if (viewer && fmt == INS_TEXPROP_FORMAT_PLY) return cli_usage_error("export", "--viewer plays the glb formats, not ply");
    if (fmt == INS_TEXPROP_FORMAT_ANIM_GLB && !cli_has_ext(out, ".glb"))
        return cli_usage_error("export", "--format anim-glb writes one file: --out must end in .glb");
    const char *three = viewer ? ins_texprop_viewer_three_dir() : NULL;
    if (viewer && (!three || access(three, R_OK) != 0))
        return cli_usage_error("export", "--viewer needs three.js: run 'npm ci --prefix tools/viewer' or set INS_THREE_DIR (%s)",
                               three ? three : "no default");
    ins_model *m;
    if ((s = ins_checkpoint_load(&m, model))) return cli_status_error("export", s);
    canonical_mesh cm;
    int rc = load_mesh(&cm, mesh);
    ins_texprop_motion *mo = NULL;
    ins_texprop_motion_options mopt = {.data_dir = data, .num_frames = (int)frames, .seed = (uint64_t)seed};
    if (!rc && (s = ins_texprop_motion_open(&mo, m, motion, &mopt))) rc = cli_status_error("export", s);
    ins_texprop_export_report rep = {0};
    progress_state ps = {now_seconds(), 0};
    if (!rc) {
        ins_texprop_export_options eo = {.format = fmt, .draco = draco, .fps = (float)fps, .linear = linear,
                                         .embed_texture = embed, .viewer_three_dir = three,
                                         .progress = progress ? show_progress : NULL, .progress_ctx = &ps};
        s = ins_texprop_export(out, m, &cm.c, mo, &eo, &rep);
        if (s && ps.shown) fputc('\n', stderr);
        if (s) rc = cli_status_error("export", s);
    }
    if (!rc && root && rep.failed_vertices)
        fprintf(stderr, "ins export: warning: %zu vertex positions in %d of %d frames came out non-finite and kept "
                "their last good position\n", rep.failed_vertices, rep.failed_frames, rep.frames);
    if (!rc && root) {
        double spf = rep.frames ? rep.seconds / rep.frames : 0;
        if (json) {
            json_t *o = json_pack("{sIsIsfsfsIsIsI}", "frames", (json_int_t)rep.frames, "vertices", (json_int_t)rep.vertices,
                                  "seconds", rep.seconds, "seconds_per_frame", spf, "bytes", (json_int_t)rep.bytes,
                                  "failed_vertices", (json_int_t)rep.failed_vertices, "viewer_bytes",
                                  (json_int_t)rep.viewer_bytes);
            char *t = json_dumps(o, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(6));
            puts(t);
            free(t);
            json_decref(o);
        } else if (progress) {
            fprintf(stderr, "ins export: %s: %d frames of %zu vertices, %.2f s (%.4f s per frame), %llu bytes\n", out,
                    rep.frames, rep.vertices, rep.seconds, spf, (unsigned long long)rep.bytes);
        }
    }
    ins_texprop_motion_free(mo);
    free_mesh(&cm);
    ins_model_free(m);
    return rc;
}
