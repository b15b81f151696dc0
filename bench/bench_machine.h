/* What the benches measure of the machine itself. */
#ifndef BENCH_MACHINE_H
#define BENCH_MACHINE_H

/* Seconds on the monotonic clock. */
double bench_now(void);

/* OpenBLAS sgemm on 1024^3 with `threads` threads (left set), after one warm-up call: the
 * best GFLOP/s of at least min_calls timed calls, going on until `seconds` have passed. */
double bench_sgemm_rate(int threads, int min_calls, double seconds);

#endif
