/* Results of work split over the ranks of a job (ins_get_comm(): MPI's under mpirun, else
 * one process), brought together on every rank. Collectives: every rank calls each with the
 * same arguments and in the same order; with one rank they do nothing. Only libins's
 * exchange (ins_comm), so a library can use them without linking MPI. Prefix ins_dist_. */
#ifndef INS_DIST_GATHER_H
#define INS_DIST_GATHER_H

#include <stddef.h>

#include "ins.h"

/* items [n] of `size` bytes each, item i made on rank i % ranks (work dealt round-robin,
 * as frames are): on return every rank has all n items in place. The other ranks' items
 * are overwritten; a rank's own are left as they are. */
void ins_dist_gather_round_robin(void *items, size_t size, int n);

/* Every rank's status: the first failing one in rank order becomes every rank's, with its
 * message (ins_last_error), so that all ranks stop together and say the same. Returns
 * INS_OK when no rank failed. */
ins_status ins_dist_agree(ins_status mine);

#endif
