/* Axis ticks at round numbers and their labels (ins_draw.h): pure arithmetic, no drawing. */
#include "ins_draw.h"

#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* k * m * 10^e, dividing by 10^-e for e < 0 so that decimal ticks come out as the nearest
 * doubles (3 * 1 / 10 is 0.3; 3 * 0.1 is not). */
static double tick_value(long k, int m, int e)
{
    return e >= 0 ? (double)k * m * pow(10, e) : (double)k * m / pow(10, -e);
}

static void ticks_fallback(ins_draw_ticks *t, double lo, double hi, int log)
{
    t->count = 2;
    t->values[0] = t->lo = lo;
    t->values[1] = t->hi = hi;
    t->step = log ? hi / lo : hi - lo;
    t->log = log;
}

void ins_draw_ticks_linear(ins_draw_ticks *t, double lo, double hi, int max_intervals)
{
    assert(t);
    memset(t, 0, sizeof *t);
    if (!isfinite(lo) || !isfinite(hi)) {
        ticks_fallback(t, 0, 1, 0);
        return;
    }
    if (lo > hi) {
        double swap = lo;
        lo = hi, hi = swap;
    }
    if (lo == hi) {
        double pad = lo == 0 ? 0.5 : 0.1 * fabs(lo);
        lo -= pad, hi += pad;
    }
    if (max_intervals < 1)
        max_intervals = 1;
    if (max_intervals > INS_DRAW_MAX_TICKS - 1)
        max_intervals = INS_DRAW_MAX_TICKS - 1;
    double span = hi - lo;
    if (!isfinite(span) || span < 1e-300) {
        ticks_fallback(t, lo, hi, 0);
        return;
    }
    static const int mantissa[3] = {1, 2, 5};
    for (int e = (int)floor(log10(span / max_intervals)) - 1; e < 310; e++)
        for (int i = 0; i < 3; i++) {
            double step = tick_value(1, mantissa[i], e);
            double a = floor(lo / step + 1e-9), b = ceil(hi / step - 1e-9);
            if (b - a > max_intervals)
                continue;
            t->count = (int)(b - a) + 1;
            for (int k = 0; k < t->count; k++)
                t->values[k] = tick_value((long)a + k, mantissa[i], e);
            t->lo = t->values[0];
            t->hi = t->values[t->count - 1];
            t->step = step;
            return;
        }
    ticks_fallback(t, lo, hi, 0); /* not reached for finite spans */
}

/* The 1-2-5 values around [lo, hi]: the largest <= lo to the smallest >= hi. Returns the
 * count, or 0 when more than INS_DRAW_MAX_TICKS would be needed. */
static int ticks_125(double *values, double lo, double hi)
{
    static const int mantissa[3] = {1, 2, 5};
    int n = 0;
    for (int e = (int)floor(log10(lo) + 1e-9) - 1;; e++)
        for (int i = 0; i < 3; i++) {
            double v = tick_value(1, mantissa[i], e); /* starts a decade below lo */
            double next = i < 2 ? tick_value(1, mantissa[i + 1], e) : tick_value(1, 1, e + 1);
            if (next <= lo * (1 + 1e-9))
                continue; /* a later value still is <= lo */
            if (n == INS_DRAW_MAX_TICKS)
                return 0;
            values[n++] = v;
            if (v >= hi * (1 - 1e-9))
                return n;
        }
}

void ins_draw_ticks_log(ins_draw_ticks *t, double lo, double hi, int max_intervals)
{
    assert(t);
    int lo_ok = lo > 0 && isfinite(lo), hi_ok = hi > 0 && isfinite(hi);
    if (!lo_ok && !hi_ok)
        lo = 1, hi = 10;
    else if (!lo_ok)
        lo = hi / 10;
    else if (!hi_ok)
        hi = lo * 10;
    if (lo > hi) {
        double swap = lo;
        lo = hi, hi = swap;
    }
    if (lo == hi)
        lo /= 2, hi *= 2;
    if (max_intervals < 1)
        max_intervals = 1;
    if (max_intervals > INS_DRAW_MAX_TICKS - 1)
        max_intervals = INS_DRAW_MAX_TICKS - 1;
    memset(t, 0, sizeof *t);
    t->log = 1;
    int n = ticks_125(t->values, lo, hi);
    if (n >= 3 && n - 1 <= max_intervals) {
        t->count = n;
    } else {
        double a = floor(log10(lo) + 1e-9), b = ceil(log10(hi) - 1e-9);
        if (b - a < 2) { /* within one decade: linear nice ticks if they stay positive */
            ins_draw_ticks_linear(t, lo, hi, max_intervals);
            t->log = 1;
            if (t->lo > 0) {
                t->step = 0;
                return;
            }
        }
        long k = 1;
        for (int i = 0; ceil(b / k) - floor(a / k) > max_intervals; i++)
            k = (long)tick_value(1, (int[]){2, 5, 10}[i % 3], i / 3);
        double aa = floor(a / k) * k, bb = ceil(b / k) * k;
        t->count = (int)((bb - aa) / k) + 1;
        for (int i = 0; i < t->count; i++)
            t->values[i] = pow(10, aa + (double)i * k);
        t->step = pow(10, k);
        t->lo = t->values[0];
        t->hi = t->values[t->count - 1];
        return;
    }
    t->lo = t->values[0];
    t->hi = t->values[t->count - 1];
    t->step = 0;
}

/* "%.3g" without the exponent's '+' and leading zeros: 1e-05 -> 1e-5, 2.5e+06 -> 2.5e6. */
static void short_exponent(char *buf, size_t size, double v)
{
    char raw[32];
    snprintf(raw, sizeof raw, "%.3g", v);
    char *e = strchr(raw, 'e');
    if (e) {
        char *d = e + 1, *w = e + 1;
        if (*d == '+')
            d++;
        else if (*d == '-')
            *w++ = *d++;
        while (*d == '0' && d[1])
            d++;
        memmove(w, d, strlen(d) + 1);
    }
    snprintf(buf, size, "%s", raw);
}

void ins_draw_tick_label(char *buf, size_t size, const ins_draw_ticks *t, double v)
{
    assert(buf && size > 0 && t);
    double a = fabs(v);
    if (t->log) {
        if (a >= 1e-4 && a < 1e5)
            snprintf(buf, size, "%g", v);
        else
            short_exponent(buf, size, v);
        return;
    }
    if (fabs(v) < 1e-9 * t->step)
        v = 0;
    if (t->step < 1e-4 || fmax(fabs(t->lo), fabs(t->hi)) >= 1e6) {
        short_exponent(buf, size, v);
        return;
    }
    int decimals = t->step >= 1 ? 0 : (int)ceil(-log10(t->step) - 1e-9);
    snprintf(buf, size, "%.*f", decimals, v);
    if (buf[0] == '-' && strspn(buf + 1, "0.") == strlen(buf + 1))
        memmove(buf, buf + 1, strlen(buf)); /* "-0.0" -> "0.0" */
}

