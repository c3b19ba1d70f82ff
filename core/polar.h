/* Magnitude, magnitude in dB and angle in degrees of complex values, for whole arrays. */
#ifndef CORE_POLAR_H
#define CORE_POLAR_H

#include <complex.h>
#include <stddef.h>

/* For k < n: mag[k] = |z[k]|, db[k] = 20 log10 |z[k]|, deg[k] = arg z[k] in degrees, in
 * (-180, 180] with the sign of the imaginary part's zero (so -180 for -1 - 0i), as atan2.
 * Any output may be NULL (not computed or stored). |z| is within half a unit in
 * the last place of the exact value, the other two within about 0.6 (core/polar.c says
 * why; tests/core/test_polar.c measures it), and the results are the same bits on every
 * machine: the vector path and the portable one round identically.
 * Special values: a z with an infinite or NaN part has mag = db = +inf and deg = NaN; z = 0
 * has mag = 0, db = -inf, deg = NaN; and a z whose larger part is subnormal or at least
 * 2^1023 goes through the C library (hypot, log10, atan2), within its accuracy. */
void core_polar(const double complex *z, size_t n, double *mag, double *db, double *deg);

/* core_polar by the portable path only, whatever the processor: for the tests that compare
 * the two paths. */
void core_polar_portable(const double complex *z, size_t n, double *mag, double *db,
                         double *deg);

/* 1 when core_polar takes the vector path on this processor (AVX2 with FMA), else 0. */
int core_polar_vectorized(void);

#endif
