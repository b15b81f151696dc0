/* ins_dist_gather.h on libins's exchange: one allgather per call. */
#include "ins_dist_gather.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* An exchange buffer could not be had: the others wait in the exchange, so the job ends. */
static void no_memory(void)
{
    fprintf(stderr, "ins: out of memory for an exchange between ranks\n");
    abort();
}

void ins_dist_gather_round_robin(void *items, size_t size, int n)
{
    const ins_comm *c = ins_get_comm();
    if (c->size < 2 || n <= 0 || size == 0) return;
    size_t P = (size_t)c->size, me = (size_t)c->rank, N = (size_t)n;
    size_t *counts = malloc(sizeof(size_t) * P), *offsets = malloc(sizeof(size_t) * P);
    unsigned char *packed = malloc(size * N), *it = items;
    if (!counts || !offsets || !packed) no_memory();
    /* rank r's items r, r + P, ... lie together in the exchange, rank after rank */
    size_t at = 0;
    for (size_t r = 0; r < P; r++) {
        size_t k = r < N ? (N - 1 - r) / P + 1 : 0;
        counts[r] = k * size, offsets[r] = at, at += k * size;
    }
    for (size_t i = me, j = 0; i < N; i += P, j++) memcpy(packed + offsets[me] + j * size, it + i * size, size);
    c->allgather(c->ctx, packed, counts, offsets);
    for (size_t r = 0; r < P; r++)
        for (size_t i = r, j = 0; r != me && i < N; i += P, j++) memcpy(it + i * size, packed + offsets[r] + j * size, size);
    free(counts), free(offsets), free(packed);
}

/* What a rank tells the others of its outcome. */
typedef struct {
    int32_t status;
    char message[508];
} outcome;

ins_status ins_dist_agree(ins_status mine)
{
    const ins_comm *c = ins_get_comm();
    if (c->size < 2) return mine;
    size_t P = (size_t)c->size;
    outcome *all = calloc(P, sizeof *all);
    if (!all) no_memory();
    all[c->rank].status = (int32_t)mine;
    if (mine) snprintf(all[c->rank].message, sizeof all->message, "%s", ins_last_error());
    ins_dist_gather_round_robin(all, sizeof *all, (int)P); /* outcome r is rank r's */
    ins_status s = INS_OK;
    for (size_t r = 0; r < P && !s; r++)
        if (all[r].status) s = (int)r == c->rank ? mine : ins_fail((ins_status)all[r].status, "%s", all[r].message);
    free(all);
    return s;
}
