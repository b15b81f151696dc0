/* Several processes for the command line: MPI when the build has it and the program was
 * started by an MPI launcher (mpirun, mpiexec, srun); one process otherwise. It installs
 * the exchange libins uses (ins_set_comm). Prefix ins_dist_. */
#ifndef INS_DIST_H
#define INS_DIST_H

/* Starts MPI when launched by an MPI launcher and the build has MPI (a plain launch does
 * not start it: it is one process); then ins_get_comm() has the ranks. Returns 0, or
 * non-zero after a one-line message when MPI would not start, or when a build without MPI
 * was launched as one of several ranks (each would write the same outputs). */
int ins_dist_start(int *argc, char ***argv);
/* Ends the job's share of this process: rc 0 finishes MPI normally; otherwise, with
 * several ranks, the whole job is ended with rc (the others may be waiting in an
 * exchange this rank will never join). Returns rc. */
int ins_dist_finish(int rc);
/* "MPI: built in (Open MPI v4.1.4 ...)" or "MPI: not built in". */
const char *ins_dist_describe(void);
/* 1 when the build has MPI. */
int ins_dist_built_in(void);

#endif
