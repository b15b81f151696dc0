/* SplitMix64: small, fast, and the same sequence on every platform, so a seed names one
 * initialisation everywhere. */
#include "ins_impl.h"

uint64_t ins_rng_next(ins_rng *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

double ins_rng_uniform(ins_rng *r)
{
    return (double)(ins_rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

double ins_rng_normal(ins_rng *r)
{
    double u = 1 - ins_rng_uniform(r), v = ins_rng_uniform(r); /* Box-Muller; u in (0,1] */
    return sqrt(-2 * log(u)) * cos(2 * M_PI * v);
}
