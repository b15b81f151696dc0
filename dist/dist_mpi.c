/* ins_dist on MPI: the ranks of MPI_COMM_WORLD, libins's exchange by MPI_Allgatherv. */
#include "ins_dist.h"

#include <limits.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "ins.h"

static int started;

/* Launchers that start MPI programs set one of these in every rank's environment. */
static int under_launcher(void)
{
    static const char *const vars[] = {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"};
    for (size_t i = 0; i < sizeof vars / sizeof *vars; i++)
        if (getenv(vars[i])) return 1;
    return 0;
}

static int mpi_allgather(void *ctx, void *buf, const size_t *counts, const size_t *offsets)
{
    (void)ctx;
    int size, rank;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    int *c = malloc(sizeof(int) * (size_t)size), *d = malloc(sizeof(int) * (size_t)size);
    if (!c || !d) {
        fprintf(stderr, "ins: rank %d: out of memory for an exchange between ranks\n", rank);
        MPI_Abort(MPI_COMM_WORLD, 1);
    }
    for (int r = 0; r < size; r++) {
        if (counts[r] > INT_MAX || offsets[r] > INT_MAX) { /* MPI counts are int */
            fprintf(stderr, "ins: rank %d: an exchange of %zu bytes is too large for MPI\n", rank,
                    offsets[r] + counts[r]);
            MPI_Abort(MPI_COMM_WORLD, 1);
        }
        c[r] = (int)counts[r];
        d[r] = (int)offsets[r];
    }
    /* MPI_ERRORS_ARE_FATAL (the default): a failed exchange ends the job with MPI's message */
    MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, buf, c, d, MPI_BYTE, MPI_COMM_WORLD);
    free(c);
    free(d);
    return 0;
}

int ins_dist_start(int *argc, char ***argv)
{
    if (!under_launcher()) return 0;
    int provided;
    /* only the main thread talks to MPI; OpenMP threads never do */
    if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
        fprintf(stderr, "ins: MPI would not start\n");
        return 1;
    }
    started = 1;
    ins_comm c = {0, 1, mpi_allgather, NULL};
    MPI_Comm_rank(MPI_COMM_WORLD, &c.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &c.size);
    ins_set_comm(&c);
    return 0;
}

int ins_dist_finish(int rc)
{
    if (!started) return rc;
    int size;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    fflush(stdout);
    fflush(stderr);
    if (rc && size > 1) {
        /* An error every rank meets (a bad argument) would have all of them abort at once,
         * and their messages collide in mpirun: rank 0 goes first, the others a second later
         * (rank 0's abort ends them before that when it failed too). */
        int rank;
        MPI_Comm_rank(MPI_COMM_WORLD, &rank);
        if (rank != 0) sleep(1);
        MPI_Abort(MPI_COMM_WORLD, rc);
    }
    MPI_Finalize();
    started = 0;
    ins_set_comm(NULL);
    return rc;
}

const char *ins_dist_describe(void)
{
    static char text[MPI_MAX_LIBRARY_VERSION_STRING + 32];
    char lib[MPI_MAX_LIBRARY_VERSION_STRING] = "";
    int n = 0;
    MPI_Get_library_version(lib, &n);
    for (int i = 0; lib[i]; i++) /* its first line: the name and version */
        if (lib[i] == '\n' || lib[i] == ',') {
            lib[i] = '\0';
            break;
        }
    snprintf(text, sizeof text, "MPI: built in (%s)", lib);
    return text;
}

int ins_dist_built_in(void)
{
    return 1;
}
