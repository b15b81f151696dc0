/* The job's processes (ins.h, "several processes"): one by default; dist/ sets MPI's. */
#include "ins_impl.h"

#include <stdlib.h>
#include <string.h>

static int alone_allgather(void *ctx, void *buf, const size_t *counts, const size_t *offsets)
{
    (void)ctx, (void)buf, (void)counts, (void)offsets; /* one rank: its part is all there is */
    return 0;
}

static ins_comm current = {0, 1, alone_allgather, NULL};

void ins_set_comm(const ins_comm *c)
{
    static const ins_comm alone = {0, 1, alone_allgather, NULL};
    current = c ? *c : alone;
}

const ins_comm *ins_get_comm(void)
{
    return &current;
}

void ins_comm_from_root(void *buf, size_t bytes)
{
    ins_comm_from(0, buf, bytes);
}

void ins_comm_from(int rank, void *buf, size_t bytes)
{
    if (current.size < 2) return;
    INS_ASSERT(rank >= 0 && rank < current.size);
    size_t *counts = calloc((size_t)current.size, sizeof *counts);
    size_t *offsets = calloc((size_t)current.size, sizeof *offsets);
    INS_ASSERT(counts && offsets);
    counts[rank] = bytes; /* every other part is empty */
    current.allgather(current.ctx, buf, counts, offsets);
    free(counts);
    free(offsets);
}

void ins_comm_barrier(void)
{
    if (current.size < 2) return;
    /* a byte from every rank: no rank can return before every rank has sent */
    size_t n = (size_t)current.size;
    size_t *counts = malloc(n * sizeof *counts), *offsets = malloc(n * sizeof *offsets);
    char *bytes = calloc(n, 1);
    INS_ASSERT(counts && offsets && bytes);
    for (size_t r = 0; r < n; r++) counts[r] = 1, offsets[r] = r;
    current.allgather(current.ctx, bytes, counts, offsets);
    free(counts);
    free(offsets);
    free(bytes);
}
