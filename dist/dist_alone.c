/* ins_dist without MPI: always one process. */
#include "ins_dist.h"

#include <stdio.h>
#include <stdlib.h>

/* Launched by mpirun or srun as one of several ranks: the number of them, else 1. */
static long launched_ranks(void)
{
    static const char *const vars[] = {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"};
    for (size_t i = 0; i < sizeof vars / sizeof *vars; i++) {
        const char *v = getenv(vars[i]);
        if (v && atol(v) > 1) return atol(v);
    }
    return 1;
}

int ins_dist_start(int *argc, char ***argv)
{
    (void)argc, (void)argv;
    long n = launched_ranks();
    if (n > 1) {
        fprintf(stderr, "ins: launched as one of %ld ranks, but this ins is built without MPI: run it as one "
                        "process, or rebuild with libopenmpi-dev installed\n", n);
        return 1;
    }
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

int ins_dist_built_in(void)
{
    return 0;
}
