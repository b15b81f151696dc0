/* exp, sin and cos as inline arithmetic the compiler vectorises, for libins's elementwise
 * loops. libmvec's vector expf and sinf are fast on their own, but a call in a loop body
 * spills every live vector around it and serialises the iterations: the Softplus forward
 * took 1.6-1.8 ns an element through libmvec against about 0.5 inline (docs/PERFORMANCE.md).
 * Private to libins. The double build (INS_DOUBLE, the gradient checks' reference) keeps
 * libm. */
#ifndef INS_VECTOR_MATH_H
#define INS_VECTOR_MATH_H

#include <math.h>

#ifdef INS_DOUBLE
#define VM_EXP_MIN (-708)
static inline double vm_exp(double x) { return exp(x); }
static inline void vm_exp_reduce(double x, double *r, double *s) { *r = x, *s = 1; }
static inline double vm_exp_finish(double r, double s) { return exp(r) * s; }
static inline double vm_sin(double x) { return sin(x); }
static inline double vm_cos(double x) { return cos(x); }
/* libm reduces any argument itself */
#define VM_TRIG_MAX INFINITY
static inline int vm_trig_wide(double x) { return !(fabs(x) <= VM_TRIG_MAX); }
#else
#include <stdint.h>
#include <string.h>

static inline float vm_from_bits(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static inline uint32_t vm_to_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

/* 1.5 * 2^23: x + VM_ROUNDER - VM_ROUNDER is x rounded to an integer for |x| < 2^22, and
 * the low bits of x + VM_ROUNDER are that integer. */
#define VM_ROUNDER 12582912.0f
#define VM_ROUNDED_INT(t) ((int32_t)(vm_to_bits(t) - vm_to_bits(VM_ROUNDER)))

/* exp's smallest argument here: 2^n stays a normal float. Callers clamp to it. */
#define VM_EXP_MIN (-87)

/* exp(x) for x in [-87, 88], within 1 ulp (test_kernels): x = n ln2 + r with |r| <= ln2/2
 * (ln2 in two parts, so n ln2 is exact) and s = 2^n built in the exponent bits (reduce),
 * then e^r by Cephes' degree-7 polynomial, times s (finish). */
static inline void vm_exp_reduce(float x, float *r, float *s)
{
    float t = x * 1.44269504088896341f + VM_ROUNDER;
    float n = t - VM_ROUNDER;
    int32_t k = VM_ROUNDED_INT(t);
    float q = x - n * 0.693359375f;
    *r = q - n * -2.12194440e-4f;
    *s = vm_from_bits((uint32_t)(k + 127) << 23);
}

static inline float vm_exp_finish(float r, float s)
{
    float p = 1.9875691500e-4f;
    p = p * r + 1.3981999507e-3f;
    p = p * r + 8.3334519073e-3f;
    p = p * r + 4.1665795894e-2f;
    p = p * r + 1.6666665459e-1f;
    p = p * r + 5.0000001201e-1f;
    float e = (p * r * r + r) + 1.0f;
    return e * s;
}

/* The two halves are separate so that a loop can run them as passes of their own: a
 * chain this long (and longer, with what follows it) overlaps badly across iterations. */
static inline float vm_exp(float x)
{
    float r, s;
    vm_exp_reduce(x, &r, &s);
    return vm_exp_finish(r, s);
}

/* sin(r) for |r| <= pi/2: r + r^3 q(r^2), q of degree 3 fitted to sin's relative error
 * (within 2 ulp). */
static inline float vm_sin_reduced(float r)
{
    float r2 = r * r;
    float q = 2.6057807645e-06f;
    q = q * r2 + -1.9809602236e-04f;
    q = q * r2 + 8.3330664784e-03f;
    q = q * r2 + -1.6666659713e-01f;
    return r + r * r2 * q;
}

/* The trigonometric functions reduce by multiples n of pi in three parts, the first two
 * with few enough bits that n times them is exact for |x| <= VM_TRIG_MAX with or without
 * fused multiply-adds: within 2.1 ulp of the result, 1.3e-7 absolute (test_kernels). Larger
 * arguments (far beyond what a trained SIREN layer produces) are the caller's to redo with
 * libm. */
#define VM_TRIG_MAX 8192.0f

/* Whether x is past what the vector reduction takes (or NaN): the caller's to redo. */
static inline int vm_trig_wide(float x)
{
    return !(fabsf(x) <= VM_TRIG_MAX);
}
#define VM_PI_1 3.140625f
#define VM_PI_2 9.67502593994140625e-4f
#define VM_PI_3 1.509957990978376432e-7f

/* sin(x) = (-1)^n sin(x - n pi). */
static inline float vm_sin(float x)
{
    float t = x * 0.318309886183790672f + VM_ROUNDER;
    float n = t - VM_ROUNDER;
    uint32_t odd = (uint32_t)VM_ROUNDED_INT(t) << 31;
    float r = x - n * VM_PI_1;
    r = r - n * VM_PI_2;
    r = r - n * VM_PI_3;
    return vm_from_bits(vm_to_bits(vm_sin_reduced(r)) ^ odd);
}

/* cos(x) = (-1)^(n+1) sin(x - (n + 1/2) pi), n = round(x / pi - 1/2). */
static inline float vm_cos(float x)
{
    float t = (x * 0.318309886183790672f - 0.5f) + VM_ROUNDER;
    float h = (t - VM_ROUNDER) + 0.5f;
    uint32_t even = ((uint32_t)VM_ROUNDED_INT(t) + 1) << 31;
    float r = x - h * VM_PI_1;
    r = r - h * VM_PI_2;
    r = r - h * VM_PI_3;
    return vm_from_bits(vm_to_bits(vm_sin_reduced(r)) ^ even);
}
#endif

#endif
