/* Central finite differences for the gradient tests (double-precision build). */
#ifndef INS_GRADCHECK_H
#define INS_GRADCHECK_H

#include "ins_impl.h"

/* Returns ||fd - analytic|| / max(||fd||, ||analytic||) over entries idx[0..n) of x
 * (all of them if idx is NULL), perturbing x[i] by +-h and calling f(ctx). */
static inline double gradcheck(ins_real *x, size_t n, const size_t *idx, const ins_real *analytic,
                               double (*f)(void *), void *ctx, double h)
{
    double num = 0, na = 0, nf = 0;
    for (size_t k = 0; k < n; k++) {
        size_t i = idx ? idx[k] : k;
        ins_real x0 = x[i];
        x[i] = x0 + h;
        double fp = f(ctx);
        x[i] = x0 - h;
        double fm = f(ctx);
        x[i] = x0;
        double fd = (fp - fm) / (2 * h), an = analytic[i];
        num += (fd - an) * (fd - an);
        na += an * an;
        nf += fd * fd;
    }
    double den = sqrt(na > nf ? na : nf);
    return den > 0 ? sqrt(num) / den : sqrt(num);
}

/* As gradcheck, for a loss that is smooth almost everywhere (a root may appear or vanish
 * under a perturbation): an entry whose differences at h and h/2 disagree straddles a jump
 * and is left out; *skipped counts those. The error is relative to at least `floor`: the
 * differences carry the root finder's residual (about 1e-11 here), so for a sample of
 * entries whose gradients are all near zero (1e-7, or 1e-20 against an exact 0) a relative
 * error says nothing. */
static inline double gradcheck_piecewise(ins_real *x, size_t n, const size_t *idx,
                                         const ins_real *analytic, double (*f)(void *), void *ctx,
                                         double h, double floor, int *skipped)
{
    double num = 0, na = 0, nf = 0;
    for (size_t k = 0; k < n; k++) {
        size_t i = idx ? idx[k] : k;
        ins_real x0 = x[i];
        double fd[2];
        for (int s = 0; s < 2; s++) {
            double hs = s ? h / 2 : h;
            x[i] = x0 + hs;
            double fp = f(ctx);
            x[i] = x0 - hs;
            double fm = f(ctx);
            fd[s] = (fp - fm) / (2 * hs);
        }
        x[i] = x0;
        if (fabs(fd[0] - fd[1]) > 1e-3 * fmax(fabs(fd[0]), fabs(fd[1])) + 1e-9) {
            (*skipped)++;
            continue;
        }
        double an = analytic[i];
        num += (fd[1] - an) * (fd[1] - an);
        na += an * an;
        nf += fd[1] * fd[1];
    }
    double den = fmax(sqrt(na > nf ? na : nf), floor);
    return sqrt(num) / den;
}

static inline void fill_uniform(ins_real *x, size_t n, double lo, double hi, ins_rng *r)
{
    for (size_t i = 0; i < n; i++) x[i] = lo + (hi - lo) * ins_rng_uniform(r);
}

#endif
