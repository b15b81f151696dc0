/* ins synth --character procedural|limb|FILE.glb --motion SPEC --frames N [--seed S]
 *           [--deform lbs|dqs] [--cloth none|skirt] --out DIR */
#include "cli.h"

#include "ins_synth.h"

#include <getopt.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

static const char *help =
    "usage: ins synth --character procedural|limb|FILE.glb --motion SPEC --frames N [--seed S]\n"
    "                 [--deform lbs|dqs] [--cloth none|skirt] [--cells C] --out DIR\n"
    "Write a dataset (docs/DATASET.md): skeleton, bone transforms, posed meshes, rest mesh\n"
    "with skin weights (and UVs and rest/texture.png: the built-in characters' labelled\n"
    "per-part texture, or a glTF character's own).\n"
    "  --character C  procedural (the built-in humanoid on the CMU skeleton; default), limb\n"
    "                 (three bones Root, Middle, Tip in a 1 m chain along +Y, about 2000\n"
    "                 vertices) or a skinned FILE.glb; its welded mesh may have small holes\n"
    "                 (a warning counts them; labels by winding number), not large ones\n"
    "  --motion SPEC  walk, squat, arms, twist, kick (CMU skeleton only), random (seeded\n"
    "                 random poses, any skeleton), bend[:MIN:MAX] (limb only: the middle\n"
    "                 joint about Z and the tip joint about X, each frame's two angles\n"
    "                 spread over [MIN, MAX] degrees, default 0:90, placed by --seed; e.g.\n"
    "                 train on bend:0:60 and test on bend:60:90 or on another seed), a .bvh\n"
    "                 file with the character's joint names, or anim:NAME_OR_INDEX (glTF);\n"
    "                 several joined by '+' (walk+squat+arms, bend:0:45+random,\n"
    "                 anim:0+random) play one after the other\n"
    "  --frames N     number of frames, per motion when several are joined (a BVH clip is\n"
    "                 sampled at N evenly spaced frames)\n"
    "  --seed S       seed of the random and bend motions (default 1)\n"
    "  --progress     progress on standard error even when it is not a terminal\n"
    "  --deform D     lbs (linear blend skinning, default) or dqs (dual quaternions)\n"
    "  --cloth C      none (default) or skirt (procedural character only): a flared skirt\n"
    "                 from the waist to the knees, posed as hanging cloth, not by skinning\n"
    "  --cells C      marching-cubes cells over the character's height (default 112 for\n"
    "                 procedural, 56 for limb)\n"
    "  --out DIR      a new or empty directory\n";

int cmd_synth(int argc, char **argv)
{
    static const struct option opts[] = {{"character", required_argument, 0, 'c'},
                                         {"motion", required_argument, 0, 'm'},
                                         {"frames", required_argument, 0, 'f'},
                                         {"seed", required_argument, 0, 's'},
                                         {"deform", required_argument, 0, 'd'},
                                         {"cloth", required_argument, 0, 'l'},
                                         {"cells", required_argument, 0, 'g'},
                                         {"out", required_argument, 0, 'o'},
                                         {"progress", no_argument, 0, 'P'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *character = "procedural", *motion = NULL, *deform_name = "lbs", *cloth = "none";
    const char *out = NULL;
    long frames = 0, seed = 1, cells = 0; /* 0: the character's default */
    int have_frames = 0, c;
    int force_progress = 0;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'c': character = optarg; break;
        case 'm': motion = optarg; break;
        case 'f':
            if (!cli_parse_int(optarg, 1, 1000000, &frames))
                return cli_usage_error("synth", "--frames must be an integer from 1 to 1000000, not '%s'", optarg);
            have_frames = 1;
            break;
        case 's':
            if (!cli_parse_int(optarg, 0, 2147483647L, &seed))
                return cli_usage_error("synth", "--seed must be a non-negative integer, not '%s'", optarg);
            break;
        case 'd': deform_name = optarg; break;
        case 'l': cloth = optarg; break;
        case 'g':
            if (!cli_parse_int(optarg, 16, 512, &cells))
                return cli_usage_error("synth", "--cells must be an integer from 16 to 512, not '%s'", optarg);
            break;
        case 'o': out = optarg; break;
        case 'P': force_progress = 1; break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("synth", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("synth", "unexpected argument '%s'", argv[optind]);
    if (!motion) return cli_usage_error("synth", "--motion is required (walk, squat, arms, twist, kick, random, bend or FILE.bvh)");
    if (!have_frames) return cli_usage_error("synth", "--frames is required");
    if (!out) return cli_usage_error("synth", "--out DIR is required");
    ins_synth_deform deform;
    ins_status s = ins_synth_deform_parse(deform_name, &deform);
    if (s) return cli_status_error("synth", s);
    ins_synth_cloth cloth_kind;
    if ((s = ins_synth_cloth_parse(cloth, &cloth_kind))) return cli_status_error("synth", s);
    int procedural = !strcmp(character, "procedural"), limb = !strcmp(character, "limb");
    /* one glTF animation alone comes with the character; joined ones ("anim:0+random") part by part */
    int anim = !strncmp(motion, "anim:", 5) && !strchr(motion, '+'), any_anim = strstr(motion, "anim:") != NULL;
    if (!procedural && cloth_kind != INS_SYNTH_CLOTH_NONE)
        return cli_usage_error("synth", "--cloth %s needs --character procedural (%s)", cloth,
                               limb ? "the limb has no clothes" : "a glTF character keeps its own mesh");
    if ((procedural || limb) && any_anim)
        return cli_usage_error("synth", "--motion %s needs a glTF --character (the %s one has no animations)", motion,
                               character);

    int progress = force_progress || isatty(2);
    if (progress) fprintf(stderr, "synth: loading the character\n");
    ins_synth_character ch;
    ins_io_motion m;
    ins_synth_procedural_options po = {.cells = (int)cells, .cloth = cloth_kind};
    if (procedural) s = ins_synth_character_procedural(&ch, &po);
    else if (limb) s = ins_synth_character_limb(&ch, &po);
    else s = ins_synth_character_gltf(&ch, anim ? &m : NULL, character, anim ? motion + 5 : NULL, (int)frames);
    if (s) return cli_status_error("synth", s);
    if (ch.mesh_open) {
        char what[4200];
        snprintf(what, sizeof what, "%s: the welded mesh", character);
        cli_warn_open_mesh("synth", what, &ch.mesh_report, NULL);
    }
    if (!anim && (s = ins_synth_motion_gltf(&m, &ch.skeleton, motion, (int)frames, (uint64_t)seed,
                                            procedural || limb ? NULL : character))) {
        ins_synth_character_free(&ch);
        return cli_status_error("synth", s);
    }
    ins_synth_dataset_options dopt = {.deform = deform, .character_name = character, .motion_name = motion,
                                      .cloth_name = cloth, .seed = (uint64_t)seed, .progress = progress};
    s = ins_synth_dataset_write(out, &ch, &m, &dopt);
    if (!s && progress)
        fprintf(stderr, "synth: %d frames of %zu vertices, %zu faces in %s\n", m.num_frames,
                ch.mesh.num_vertices, ch.mesh.num_faces, out);
    ins_io_motion_free(&m);
    ins_synth_character_free(&ch);
    return s ? cli_status_error("synth", s) : CLI_EXIT_OK;
}
