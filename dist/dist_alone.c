/* ins_dist without MPI: always one process. */
#include "ins_dist.h"

int ins_dist_start(int *argc, char ***argv)
{
    (void)argc, (void)argv;
    return 0;
}

int ins_dist_finish(int rc)
{
    return rc;
}

const char *ins_dist_describe(void)
{
    return "MPI: not built in";
}
