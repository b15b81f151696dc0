/* ins dataset --meshes GLOB_OR_DIR --motion FILE.bvh|FILE.glb|POSES.json [--units m|cm|mm]
 *             [--up y|z] [--frames LIST] --out DIR [--json]
 * A dataset (docs/DATASET.md) from the user's per-frame meshes and the motion that poses
 * them: this file finds the meshes, reads the motion and matches the two; the dataset is
 * written by ins_synth_dataset_from_meshes. */
#define _GNU_SOURCE /* strverscmp */
#include "cli.h"

#include "ins_io_poses.h"
#include "ins_synth.h"
#include "ins_train.h"

#include <ctype.h>
#include <dirent.h>
#include <getopt.h>
#include <glob.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *help =
    "usage: ins dataset --meshes GLOB_OR_DIR --motion FILE.bvh|FILE.glb|POSES.json [--units m|cm|mm]\n"
    "                   [--up y|z] [--frames LIST] --out DIR [--json]\n"
    "Build a dataset (docs/DATASET.md) from your own per-frame meshes and the motion that\n"
    "poses them; the skeleton comes from the motion file.\n"
    "  --meshes M      a directory (its .ply, .obj, .glb and .gltf files) or a glob pattern\n"
    "                  (quote it); meshes are ordered by name, numbers by value (f2 before\n"
    "                  f10); they may be open (a warning counts the open ones)\n"
    "  --motion FILE   a .bvh clip, a .glb/.gltf with a skinned character and an animation,\n"
    "                  or a POSES.json of per-frame joint rotations (docs/DATASET.md)\n"
    "  --animation A   the glTF animation, a name or a 0-based index (default 0)\n"
    "  --match M       index (default): the i-th mesh is the i-th motion frame (of --frames\n"
    "                  when given); name: a mesh is the motion frame its file name says, the\n"
    "                  frame's \"name\" in POSES.json, else the last number in the name\n"
    "  --frames LIST   the motion frames the meshes are (0-99,120; index matching), or the\n"
    "                  frames to keep (name matching)\n"
    "  --units U       m (default), cm or mm: the meshes' unit, and the motion's unless\n"
    "                  --motion-units says otherwise or the file states its own (glTF is in\n"
    "                  metres; POSES.json may have \"units\")\n"
    "  --motion-units U  the motion's unit (m, cm or mm)\n"
    "  --up A          y (default) or z: the inputs' up axis; the dataset is +Y up\n"
    "  --motion-up A   the motion's up axis when it is not the meshes' (default: --up)\n"
    "  --rest MESH     the character in its rest pose, written as rest/mesh.ply; with it,\n"
    "                  frames with its vertex count and faces are marked in correspondence\n"
    "  --fps F         the meshes' frame rate: the dataset's, and the rate a glTF animation\n"
    "                  is sampled at (default: the motion's; 30 for glTF)\n"
    "  --no-check      skip the check that each mesh lies on its posed skeleton\n"
    "  --out DIR       a new or empty directory; it appears only when everything is written\n"
    "  --json          print {\"frames\", \"joints\", \"vertices_per_frame\", \"open_frames\", ...}\n"
    "  --progress      progress on standard error even when it is not a terminal\n"
    "Each mesh must be readable, under the hole bound, and near its posed skeleton (the\n"
    "first one that is not is named, exit 2, and no DIR is made).\n";

static int is_mesh_file(const char *path)
{
    return cli_has_ext(path, ".ply") || cli_has_ext(path, ".obj") || cli_has_ext(path, ".glb") ||
           cli_has_ext(path, ".gltf");
}

static int by_version(const void *a, const void *b)
{
    return strverscmp(*(char *const *)a, *(char *const *)b);
}

typedef struct {
    char **paths;
    int n;
} path_list;

static void path_list_free(path_list *l)
{
    for (int i = 0; i < l->n; i++) free(l->paths[i]);
    free(l->paths);
    memset(l, 0, sizeof *l);
}

static ins_status path_list_add(path_list *l, const char *p)
{
    char **grown = realloc(l->paths, (size_t)(l->n + 1) * sizeof *grown);
    if (!grown) return ins_fail(INS_ERR_NOMEM, "out of memory");
    l->paths = grown;
    if (!(l->paths[l->n] = strdup(p))) return ins_fail(INS_ERR_NOMEM, "out of memory");
    l->n++;
    return INS_OK;
}

/* The mesh files of a directory or a glob pattern, in version order. */
static ins_status find_meshes(path_list *out, const char *spec)
{
    struct stat st;
    ins_status s = INS_OK;
    memset(out, 0, sizeof *out);
    if (stat(spec, &st) == 0 && S_ISDIR(st.st_mode)) {
        DIR *d = opendir(spec);
        if (!d) return ins_fail(INS_ERR_IO, "cannot read the directory %s", spec);
        struct dirent *e;
        char p[4096];
        size_t n = strlen(spec);
        while (!s && (e = readdir(d)))
            if (e->d_name[0] != '.' && is_mesh_file(e->d_name)) {
                snprintf(p, sizeof p, "%s%s%s", spec, n && spec[n - 1] == '/' ? "" : "/", e->d_name);
                s = path_list_add(out, p);
            }
        closedir(d);
    } else {
        glob_t g;
        int rc = glob(spec, 0, NULL, &g);
        if (rc == GLOB_NOSPACE) return ins_fail(INS_ERR_NOMEM, "out of memory");
        if (rc == 0)
            for (size_t i = 0; !s && i < g.gl_pathc; i++)
                if (is_mesh_file(g.gl_pathv[i])) s = path_list_add(out, g.gl_pathv[i]);
        globfree(&g);
    }
    if (!s && out->n == 0)
        s = ins_fail(INS_ERR_INVALID, "--meshes %s: no .ply, .obj, .glb or .gltf files there", spec);
    if (s) path_list_free(out);
    else qsort(out->paths, (size_t)out->n, sizeof *out->paths, by_version);
    return s;
}

/* A skeleton and its sampled motion from any of the three kinds of motion file. */
typedef struct {
    ins_io_skeleton skeleton;
    ins_io_motion motion;
    ins_io_poses poses; /* POSES.json only: its frame names (skeleton and motion moved out) */
    double scale;       /* the file's own unit in metres, 0 when it states none */
    unsigned char weightless[INS_MAX_BONES]; /* glTF: joints no vertex of the skin weights */
    int has_weightless;
} motion_file;

static void motion_file_free(motion_file *m)
{
    ins_io_skeleton_free(&m->skeleton);
    ins_io_motion_free(&m->motion);
    ins_io_poses_free(&m->poses);
}

static ins_status unit_scale(const char *name, double *out)
{
    if (!strcmp(name, "m")) *out = 1;
    else if (!strcmp(name, "cm")) *out = 0.01;
    else if (!strcmp(name, "mm")) *out = 0.001;
    else return ins_fail(INS_ERR_INVALID, "unknown unit '%s' (m, cm or mm)", name);
    return INS_OK;
}

static ins_status read_motion(motion_file *out, const char *path, const char *animation, double fps)
{
    memset(out, 0, sizeof *out);
    ins_io_status is;
    if (cli_has_ext(path, ".bvh")) {
        if ((is = ins_io_bvh_read(path, NULL, &out->skeleton, &out->motion)))
            return ins_fail(INS_ERR_INVALID, "%s", ins_io_last_error());
    } else if (cli_has_ext(path, ".glb") || cli_has_ext(path, ".gltf")) {
        ins_io_gltf_options o = {.fps = fps, .skip_texture = 1};
        long index = 0;
        if (animation && !cli_parse_int(animation, 0, 1000000, &index)) o.animation_name = animation;
        o.animation_index = (int)index;
        ins_io_gltf_character c;
        if ((is = ins_io_gltf_character_read(path, &o, &c)))
            return ins_fail(INS_ERR_INVALID, "%s", ins_io_last_error());
        int frames = c.motion.num_frames;
        if (frames > 0) {
            /* the skin says which joints carry no weight (helpers, end joints) */
            int J = c.skeleton.num_joints;
            if (J > INS_MAX_BONES) {
                ins_io_gltf_character_free(&c);
                return ins_fail(INS_ERR_INVALID, "%s: its skin has %d joints; at most %d are supported", path, J,
                                INS_MAX_BONES);
            }
            memset(out->weightless, 1, (size_t)J);
            for (size_t k = 0; k < 4 * c.mesh.num_vertices; k++)
                if (c.weights[k] > 0 && c.joints[k] < J) out->weightless[c.joints[k]] = 0;
            out->has_weightless = 1;
            out->skeleton = c.skeleton, out->motion = c.motion;
            memset(&c.skeleton, 0, sizeof c.skeleton);
            memset(&c.motion, 0, sizeof c.motion);
        }
        ins_io_gltf_character_free(&c);
        if (frames == 0) return ins_fail(INS_ERR_INVALID, "%s has no animation to pose the meshes", path);
        out->scale = 1; /* glTF is in metres */
    } else if (cli_has_ext(path, ".json")) {
        if ((is = ins_io_poses_read(path, &out->poses))) return ins_fail(INS_ERR_INVALID, "%s", ins_io_last_error());
        out->skeleton = out->poses.skeleton, out->motion = out->poses.motion;
        memset(&out->poses.skeleton, 0, sizeof out->poses.skeleton);
        out->poses.motion.local = NULL; /* moved; num_frames stays for the names */
        if (out->poses.units[0] && unit_scale(out->poses.units, &out->scale)) {
            ins_status s = ins_fail(INS_ERR_INVALID, "%s: unknown units '%s' (m, cm or mm)", path, out->poses.units);
            motion_file_free(out);
            return s;
        }
    } else {
        return ins_fail(INS_ERR_INVALID, "--motion %s: not a .bvh, .glb, .gltf or .json file", path);
    }
    if (out->motion.num_frames < 1) {
        motion_file_free(out);
        return ins_fail(INS_ERR_INVALID, "%s has no frames", path);
    }
    return INS_OK;
}

/* The file name without directory and extension. */
static void stem(char *out, size_t cap, const char *path)
{
    const char *b = strrchr(path, '/');
    snprintf(out, cap, "%s", b ? b + 1 : path);
    char *dot = strrchr(out, '.');
    if (dot && dot != out) *dot = 0;
}

/* The motion frame a mesh's name gives: the POSES.json frame of that name, else the last
 * number in it; -1 when there is none. */
static long frame_by_name(const motion_file *m, const char *path, int named)
{
    char s[1024];
    stem(s, sizeof s, path);
    if (named) {
        for (int f = 0; f < m->poses.motion.num_frames; f++)
            if (!strcmp(m->poses.frame_names[f], s)) return f;
        return -1;
    }
    char *end = s + strlen(s);
    while (end > s && !isdigit((unsigned char)end[-1])) end--;
    char *begin = end;
    while (begin > s && isdigit((unsigned char)begin[-1])) begin--;
    if (begin == end || end - begin > 9) return -1;
    *end = 0;
    return strtol(begin, NULL, 10);
}

/* For each mesh the motion frame it is (*frame_of, malloc'd); meshes that --frames
 * leaves out (name matching) are removed from `meshes`. */
static ins_status match_frames(path_list *meshes, int **frame_of, const motion_file *m, int by_name,
                               const char *list)
{
    int F = m->motion.num_frames, *sel = NULL, nsel = 0;
    ins_status s = INS_OK;
    *frame_of = malloc((size_t)meshes->n * sizeof **frame_of);
    if (!*frame_of) return ins_fail(INS_ERR_NOMEM, "out of memory");
    if (list && (s = ins_frames_parse(list, F, &sel, &nsel))) return s;
    if (!by_name) {
        int n = list ? nsel : F;
        if (meshes->n > n)
            s = ins_fail(INS_ERR_MISMATCH,
                         "frame %d (%s) has no motion frame: %d meshes, but the motion has %d frames%s", n,
                         meshes->paths[n], meshes->n, n,
                         list ? " in --frames" : " (--frames says which motion frames the meshes are)");
        else if (meshes->n < n)
            s = ins_fail(INS_ERR_MISMATCH,
                         "motion frame %d has no mesh: %d meshes, but the motion has %d frames%s",
                         list ? sel[meshes->n] : meshes->n, meshes->n, n,
                         list ? " in --frames" : " (--frames says which motion frames the meshes are)");
        for (int i = 0; !s && i < meshes->n; i++) (*frame_of)[i] = list ? sel[i] : i;
        free(sel);
        return s;
    }
    int named = 0;
    for (int f = 0; f < m->poses.motion.num_frames && m->poses.frame_names; f++) named |= !!m->poses.frame_names[f][0];
    int kept = 0;
    for (int i = 0; i < meshes->n; i++) {
        long f = frame_by_name(m, meshes->paths[i], named);
        if (f < 0 || f >= F) {
            s = f < 0 ? ins_fail(INS_ERR_MISMATCH, "%s: its name %s", meshes->paths[i],
                                 named ? "is no frame's \"name\" in the motion" : "has no frame number")
                      : ins_fail(INS_ERR_MISMATCH, "%s is frame %ld by its name, but the motion has %d frames",
                                 meshes->paths[i], f, F);
            break;
        }
        int keep = !list;
        for (int k = 0; k < nsel && !keep; k++) keep = sel[k] == f;
        if (keep) {
            char *p = meshes->paths[i];
            meshes->paths[i] = meshes->paths[kept];
            meshes->paths[kept] = p;
            (*frame_of)[kept++] = (int)f;
        }
    }
    free(sel);
    if (!s && kept == 0) s = ins_fail(INS_ERR_MISMATCH, "no mesh is one of the --frames %s", list);
    for (int i = kept; !s && i < meshes->n; i++) free(meshes->paths[i]);
    if (!s) meshes->n = kept;
    return s;
}

static void print_json(const char *out, const ins_synth_meshes_report *r, int frames, int joints)
{
    json_t *o = json_pack("{sIsIsIsIsbss}", "frames", (json_int_t)frames, "joints", (json_int_t)joints,
                          "vertices_per_frame", (json_int_t)(r->vertices_mean + 0.5), "open_frames",
                          (json_int_t)r->open_frames, "correspondence", r->correspondence, "out", out);
    if (r->vertices_min != r->vertices_max) {
        json_object_set_new(o, "vertices_min", json_integer((json_int_t)r->vertices_min));
        json_object_set_new(o, "vertices_max", json_integer((json_int_t)r->vertices_max));
    }
    char *text = json_dumps(o, JSON_PRESERVE_ORDER);
    if (text) puts(text);
    free(text);
    json_decref(o);
}

int cmd_dataset(int argc, char **argv)
{
    static const struct option opts[] = {{"meshes", required_argument, 0, 'M'},
                                         {"motion", required_argument, 0, 'm'},
                                         {"animation", required_argument, 0, 'a'},
                                         {"match", required_argument, 0, 'x'},
                                         {"frames", required_argument, 0, 'f'},
                                         {"units", required_argument, 0, 'u'},
                                         {"motion-units", required_argument, 0, 'U'},
                                         {"up", required_argument, 0, 'y'},
                                         {"motion-up", required_argument, 0, 'Y'},
                                         {"rest", required_argument, 0, 'r'},
                                         {"fps", required_argument, 0, 'F'},
                                         {"no-check", no_argument, 0, 'n'},
                                         {"out", required_argument, 0, 'o'},
                                         {"json", no_argument, 0, 'j'},
                                         {"progress", no_argument, 0, 'P'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *meshes_spec = NULL, *motion_path = NULL, *animation = NULL, *match = "index", *list = NULL;
    const char *units = "m", *motion_units = NULL, *up = "y", *motion_up = NULL, *rest = NULL, *out = NULL;
    double fps = 0;
    int no_check = 0, json = 0, force_progress = 0, c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'M': meshes_spec = optarg; break;
        case 'm': motion_path = optarg; break;
        case 'a': animation = optarg; break;
        case 'x': match = optarg; break;
        case 'f': list = optarg; break;
        case 'u': units = optarg; break;
        case 'U': motion_units = optarg; break;
        case 'y': up = optarg; break;
        case 'Y': motion_up = optarg; break;
        case 'r': rest = optarg; break;
        case 'F':
            if (!cli_parse_double(optarg, 1e-3, 1e6, &fps))
                return cli_usage_error("dataset", "--fps must be a positive number, not '%s'", optarg);
            break;
        case 'n': no_check = 1; break;
        case 'o': out = optarg; break;
        case 'j': json = 1; break;
        case 'P': force_progress = 1; break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("dataset", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("dataset", "unexpected argument '%s'", argv[optind]);
    if (!meshes_spec) return cli_usage_error("dataset", "--meshes GLOB_OR_DIR is required");
    if (!motion_path) return cli_usage_error("dataset", "--motion FILE.bvh|FILE.glb|POSES.json is required");
    if (!out) return cli_usage_error("dataset", "--out DIR is required");
    if (strcmp(match, "index") && strcmp(match, "name"))
        return cli_usage_error("dataset", "--match must be index or name, not '%s'", match);
    if (strcmp(up, "y") && strcmp(up, "z")) return cli_usage_error("dataset", "--up must be y or z, not '%s'", up);
    if (!motion_up) motion_up = up;
    if (strcmp(motion_up, "y") && strcmp(motion_up, "z"))
        return cli_usage_error("dataset", "--motion-up must be y or z, not '%s'", motion_up);
    double mesh_scale, motion_scale = 0;
    ins_status s = unit_scale(units, &mesh_scale);
    if (!s && motion_units) s = unit_scale(motion_units, &motion_scale);
    if (s) return cli_status_error("dataset", s);
    if (animation && !cli_has_ext(motion_path, ".glb") && !cli_has_ext(motion_path, ".gltf"))
        return cli_usage_error("dataset", "--animation needs a glTF --motion");
    int progress = force_progress || isatty(2);

    path_list meshes;
    motion_file m;
    if ((s = find_meshes(&meshes, meshes_spec))) return cli_status_error("dataset", s);
    if ((s = read_motion(&m, motion_path, animation, fps))) {
        path_list_free(&meshes);
        return cli_status_error("dataset", s);
    }
    if (!motion_scale) motion_scale = m.scale > 0 ? m.scale : mesh_scale;
    int *frame_of = NULL, J = m.skeleton.num_joints;
    float *bones = NULL;
    ins_synth_meshes_report report;
    s = match_frames(&meshes, &frame_of, &m, !strcmp(match, "name"), list);
    if (!s && !(bones = malloc((size_t)meshes.n * J * 12 * sizeof *bones))) s = ins_fail(INS_ERR_NOMEM, "out of memory");
    for (int i = 0; !s && i < meshes.n; i++)
        if (ins_io_motion_bones(&m.skeleton, &m.motion, frame_of[i], bones + (size_t)i * J * 12))
            s = ins_fail(INS_ERR_INVALID, "motion frame %d: %s", frame_of[i], ins_io_last_error());
    if (!s) {
        if (progress) fprintf(stderr, "dataset: %d meshes, %d joints\n", meshes.n, J);
        ins_synth_meshes_input in = {.num_frames = meshes.n,
                                     .mesh_paths = (const char *const *)meshes.paths,
                                     .skeleton = &m.skeleton,
                                     .bones = bones,
                                     .weightless = m.has_weightless ? m.weightless : NULL,
                                     .mesh_scale = mesh_scale,
                                     .motion_scale = motion_scale,
                                     .z_up = !strcmp(up, "z"),
                                     .motion_z_up = !strcmp(motion_up, "z"),
                                     .rest_mesh = rest,
                                     .fps = fps > 0 ? fps : m.motion.fps,
                                     .no_check = no_check,
                                     .progress = progress,
                                     .source_meshes = meshes_spec,
                                     .source_motion = motion_path};
        s = ins_synth_dataset_from_meshes(out, &in, &report);
    }
    int rc = s ? cli_status_error("dataset", s) : CLI_EXIT_OK;
    if (!s && report.open_frames > 0)
        cli_warn_open_frame_path("dataset", report.first_open, meshes.paths[report.first_open], report.open_frames,
                                 &report.first_open_report);
    /* Units that agree but are wrong give a consistent dataset of a giant or a dwarf. */
    if (!s && (report.size > 5 || report.size < 0.05))
        fprintf(stderr, "ins dataset: warning: frame 0 is %.3g m across (its bounding box's diagonal): are --units "
                        "right?\n", report.size);
    if (!s && json) print_json(out, &report, meshes.n, J);
    else if (!s && progress)
        fprintf(stderr, "dataset: %d frames of %d joints in %s%s\n", meshes.n, J, out,
                report.correspondence ? " (in correspondence)" : "");
    free(bones);
    free(frame_of);
    motion_file_free(&m);
    path_list_free(&meshes);
    return rc;
}
