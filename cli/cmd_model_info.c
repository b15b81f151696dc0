/* ins model-info --preset NAME [--variant V] [--bones J] [--json]
 * ins model-info --model MODEL.safetensors [--json] */
#include "cli.h"

#include <getopt.h>
#include <jansson.h>
#include <stdio.h>
#include <string.h>

#define DEFAULT_BONES 24 /* SMPL's skeleton, which the paper's counts are for */

static const char *help =
    "usage: ins model-info --preset tiny|small|paper [--variant V] [--bones J] [--json]\n"
    "       ins model-info --model MODEL.safetensors [--json]\n"
    "Print the parameter count of every part of a model.\n"
    "  --model FILE    a trained model: its preset, variant, joints, skinning joints (the\n"
    "                  joints its LBS network gives weight to) and parameter counts\n"
    "  --preset NAME   paper (appendix Table 1), small (CPU default), tiny (tests)\n"
    "  --variant V     ins (default), snarf, snarf-nc, no-siren, no-lbsnet, no-pins\n"
    "  --bones J       skeleton size (default 24, SMPL's, as in the paper)\n"
    "  --json          one JSON object on standard output\n";

int cmd_model_info(int argc, char **argv)
{
    static const struct option opts[] = {{"preset", required_argument, 0, 'p'},
                                         {"variant", required_argument, 0, 'v'},
                                         {"bones", required_argument, 0, 'b'},
                                         {"model", required_argument, 0, 'm'},
                                         {"json", no_argument, 0, 'j'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *preset = NULL, *variant = NULL, *model = NULL;
    long bones = DEFAULT_BONES;
    int json = 0, c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'p': preset = optarg; break;
        case 'v': variant = optarg; break;
        case 'm': model = optarg; break;
        case 'b':
            if (!cli_parse_int(optarg, 1, INS_MAX_BONES, &bones))
                return cli_usage_error("model-info", "--bones must be an integer from 1 to %d", INS_MAX_BONES);
            break;
        case 'j': json = 1; break;
        case 'h': fputs(help, stdout); return CLI_EXIT_OK;
        default: return cli_usage_error("model-info", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
        }
    }
    if (optind < argc) return cli_usage_error("model-info", "unexpected argument '%s'", argv[optind]);
    if (model && (preset || variant))
        return cli_usage_error("model-info", "--model reads the preset and variant from the file: give one or the other");
    if (!preset && !model) return cli_usage_error("model-info", "--preset is required (tiny, small or paper)");
    ins_status s;
    ins_model *m;
    if (model) {
        if ((s = ins_checkpoint_load(&m, model))) return cli_status_error("model-info", s);
        preset = ins_preset_name(ins_model_config(m)->preset);
        variant = ins_variant_name(ins_model_config(m)->variant);
        bones = ins_model_config(m)->n_bones;
    } else {
        ins_preset p;
        ins_variant v;
        ins_config cfg;
        if (!variant) variant = "ins";
        if ((s = ins_preset_parse(preset, &p)) || (s = ins_variant_parse(variant, &v)) ||
            (s = ins_config_preset(&cfg, p, v, (int)bones)))
            return cli_status_error("model-info", s);
        if ((s = ins_model_create(&m, &cfg, 0, NULL, NULL))) return cli_status_error("model-info", s);
    }
    int n_skin;
    const int *skin = ins_model_skin_joints(m, &n_skin);
    static const char *part_key[INS_PART_COUNT] = {"bone_encoder", "pin_c", "pin_d", "lbs", "occupancy"};
    if (json) {
        json_t *params = json_object();
        json_object_set_new(params, "total", json_integer((json_int_t)ins_model_num_params(m)));
        for (int i = 0; i < INS_PART_COUNT; i++)
            json_object_set_new(params, part_key[i], json_integer((json_int_t)ins_model_part_params(m, i)));
        json_t *left_out = json_array();
        for (int j = 0, k = 0; j < bones; j++)
            if (k < n_skin && skin[k] == j) k++;
            else json_array_append_new(left_out, json_integer(j));
        json_t *o = json_pack("{sssssIsIsoso}", "preset", preset, "variant", variant, "bones",
                              (json_int_t)bones, "skin_joints", (json_int_t)n_skin, "left_out_joints",
                              left_out, "params", params);
        char *text = json_dumps(o, JSON_PRESERVE_ORDER);
        puts(text);
        free(text);
        json_decref(o);
    } else {
        printf("preset %s, variant %s, %ld bones, %d skinning joints\n", preset, variant, bones, n_skin);
        for (int i = 0; i < INS_PART_COUNT; i++)
            printf("  %-13s %10zu\n", part_key[i], ins_model_part_params(m, i));
        printf("  %-13s %10zu\n", "total", ins_model_num_params(m));
    }
    ins_model_free(m);
    return CLI_EXIT_OK;
}
