/* stepinfo of a sampled step response, with MATLAB's documented definitions (DOMAIN.md).
 * With the initial value yinit (0 for the step response of a model at rest, as MATLAB and
 * python-control take it, whatever y[0] is), dy = yfinal - yinit and s = sign(dy), the
 * response is read in the normalized form e_k = s (y_k - yinit) / |dy| (0 at the initial
 * value, 1 at the final value):
 *  - rise time: from the last 10% crossing before the first sample at or above 90% to that
 *    90% crossing, both times linearly interpolated between the neighbouring samples; 0 when
 *    the first sample is already at or above 90% (a static gain);
 *  - settling time: the time where |y - yfinal| falls for the last time to 2% of |dy|,
 *    interpolated between the last sample outside the band and the next one; 0 when no
 *    sample is outside;
 *  - settling min/max: over the samples from the first one at or above 90% on;
 *  - overshoot 100 max(0, max e - 1), undershoot 100 max(0, -min e), in percent;
 *  - peak: max |y| over the samples and the time of its first occurrence; INFINITY for both
 *    when there is no final value (MATLAB's Inf for an unstable model). */
#include "core/measures.h"

#include <math.h>

/* Time where the linear interpolant between samples k and k+1 of v reaches level. */
static double cross_time(const double *v, size_t k, double dt, double level, double scale,
                         double offset)
{
    double a = (v[k] - offset) * scale, b = (v[k + 1] - offset) * scale;
    double frac = b != a ? (level - a) / (b - a) : 0.0;
    if (frac < 0.0)
        frac = 0.0;
    if (frac > 1.0)
        frac = 1.0;
    return ((double)k + frac) * dt;
}

int core_stepinfo_compute(const double *y, size_t n, double dt, double yinit, double yfinal,
                          core_stepinfo *out)
{
    if (y == NULL || out == NULL || n < 2 || !isfinite(dt) || dt <= 0.0 || !isfinite(yinit))
        return CORE_EINVAL;
    for (size_t k = 0; k < n; k++)
        if (!isfinite(y[k]))
            return CORE_EINVAL;

    out->rise_time = NAN;
    out->settling_time = NAN;
    out->settling_min = NAN;
    out->settling_max = NAN;
    out->overshoot = NAN;
    out->undershoot = NAN;
    out->steady_state = yfinal;

    size_t ipeak = 0;
    for (size_t k = 1; k < n; k++)
        if (fabs(y[k]) > fabs(y[ipeak]))
            ipeak = k;
    out->peak = fabs(y[ipeak]);
    out->peak_time = (double)ipeak * dt;

    if (!isfinite(yfinal)) {
        out->peak = INFINITY;
        out->peak_time = INFINITY;
        return CORE_OK;
    }
    double y0 = yinit, dy = yfinal - y0;
    if (dy == 0.0)
        return CORE_OK;
    double s = dy > 0.0 ? 1.0 : -1.0, span = fabs(dy);

    /* Overshoot and undershoot over the normalized response. */
    double emax = -INFINITY, emin = INFINITY;
    for (size_t k = 0; k < n; k++) {
        double e = s * (y[k] - y0) / span;
        emax = fmax(emax, e);
        emin = fmin(emin, e);
    }
    out->overshoot = 100.0 * fmax(0.0, emax - 1.0);
    out->undershoot = 100.0 * fmax(0.0, -emin);

    /* Rise: first sample at or above 90%, then the last one below 10% before it. */
    size_t ihigh = n;
    for (size_t k = 0; k < n; k++)
        if (s * (y[k] - y0) / span >= 0.9) {
            ihigh = k;
            break;
        }
    if (ihigh == 0) {
        out->rise_time = 0.0;
    } else if (ihigh < n) {
        size_t ilow = 0;
        for (size_t k = ihigh; k-- > 0;)
            if (s * (y[k] - y0) / span < 0.1) {
                ilow = k;
                break;
            }
        double t10 = cross_time(y, ilow, dt, 0.1, s / span, y0);
        double t90 = cross_time(y, ihigh - 1, dt, 0.9, s / span, y0);
        out->rise_time = t90 - t10;
    }
    if (ihigh < n) {
        double lo = INFINITY, hi = -INFINITY;
        for (size_t k = ihigh; k < n; k++) {
            lo = fmin(lo, y[k]);
            hi = fmax(hi, y[k]);
        }
        out->settling_min = lo;
        out->settling_max = hi;
    }

    /* Settling: the last sample outside the 2% band; undefined if it is the last sample. */
    double band = 0.02 * span;
    size_t iout = n;
    for (size_t k = n; k-- > 0;)
        if (fabs(y[k] - yfinal) > band) {
            iout = k;
            break;
        }
    if (iout == n) {
        out->settling_time = 0.0;
    } else if (iout + 1 < n) {
        double a = fabs(y[iout] - yfinal), b = fabs(y[iout + 1] - yfinal);
        double frac = a != b ? (a - band) / (a - b) : 0.0;
        out->settling_time = ((double)iout + fmin(1.0, fmax(0.0, frac))) * dt;
    }
    return CORE_OK;
}
