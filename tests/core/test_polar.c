/* Tests of core/polar.c (|z|, 20 log10 |z| and arg z in degrees for arrays). References:
 * mpmath at 60 digits (fixture polar.txt from tests/fixtures/gen/gen_polar.py), long double
 * (hypotl, log10l, atan2l: 11 more bits than double) on random points, the C library for the
 * special values polar.h routes to it, and the portable path for the vector one (the same
 * bits are promised). For comparison, the C library's route (hypot, then 20 log10 of the
 * rounded magnitude, then atan2 times 180 / pi) was up to 0.55, 5.1 and 1.7 units in the
 * last place off on 10^6 random points of the same kind (a scratch measurement, not run
 * here). */
#include <check.h>
#include <complex.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/polar.h"
#include "tests/core/util_rng.h"
#include "tests/fixture.h"

/* Largest errors allowed, in units of the last place of the exact value. This suite prints
 * the measured ones: 0.500, 0.523, 0.509 on the fixture and 0.500, 0.590, 0.565 on its
 * random points (0.500, 0.604, 0.625 on 10^6 points of a scratch run); the analysis in
 * core/polar.c puts the magnitude within half a unit plus ~2^-50 of one, and the other two
 * within half a unit plus the rounding of their small terms (about a tenth of one). */
#define MAG_ULPS 0.501
#define DB_ULPS 0.65
#define DEG_ULPS 0.65

static uint64_t rng_state = 0x243F6A8885A308D3ULL;

/* |got - (hi + lo)| in units of the last place of hi (hi != 0, a normal double). */
static double ulps_off(double got, double hi, double lo)
{
    int e;
    frexp(hi, &e);
    double unit = ldexp(1.0, e - 53);
    return fabs((got - hi) - lo) / unit;
}

/* The same against a long double reference. */
static double ulps_off_l(double got, long double ref)
{
    int e;
    frexpl(ref, &e);
    long double unit = ldexpl(1.0L, e - 53);
    return (double)(fabsl((long double)got - ref) / unit);
}

static int same_bits(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

/* A point with its larger part of binary exponent in [-emax, emax) and the ratio of the
 * parts 10^-20..1, with random signs. */
static double complex random_point(int emax)
{
    double big = ldexp(1.0 + 0.5 * (util_rng_uniform(&rng_state) + 1.0),
                       (int)(util_rng_uniform(&rng_state) * emax));
    double ratio = pow(10.0, -10.0 * (util_rng_uniform(&rng_state) + 1.0));
    double small = big * ratio;
    double re = big, im = small;
    if (util_rng_uniform(&rng_state) < 0.0) {
        re = small;
        im = big;
    }
    if (util_rng_uniform(&rng_state) < 0.0)
        re = -re;
    if (util_rng_uniform(&rng_state) < 0.0)
        im = -im;
    return CMPLX(re, im);
}

START_TEST(test_fixture_accuracy)
{
    size_t count;
    double *v = fixture_numbers("polar.txt", &count);
    size_t n = (size_t)v[0];
    ck_assert_uint_eq(count, 1 + 8 * n);
    ck_assert_uint_ge(n, 600);
    double complex *z = malloc(n * sizeof *z);
    double *mag = malloc(n * sizeof *mag), *db = malloc(n * sizeof *db),
           *deg = malloc(n * sizeof *deg);
    ck_assert(z && mag && db && deg);
    for (size_t k = 0; k < n; k++)
        z[k] = CMPLX(v[1 + 8 * k], v[2 + 8 * k]);
    core_polar(z, n, mag, db, deg);
    double worst[3] = {0, 0, 0};
    for (size_t k = 0; k < n; k++) {
        const double *r = v + 1 + 8 * k + 2;
        double e[3] = {ulps_off(mag[k], r[0], r[1]), ulps_off(db[k], r[2], r[3]),
                       ulps_off(deg[k], r[4], r[5])};
        for (int i = 0; i < 3; i++)
            if (e[i] > worst[i])
                worst[i] = e[i];
        if (e[0] > MAG_ULPS || e[1] > DB_ULPS || e[2] > DEG_ULPS)
            ck_abort_msg("case %zu (%a, %a): %.3f %.3f %.3f units off", k, creal(z[k]),
                         cimag(z[k]), e[0], e[1], e[2]);
    }
    printf("polar fixture (%zu cases): at most %.3f, %.3f, %.3f units in the last place\n", n,
           worst[0], worst[1], worst[2]);
    free(z);
    free(mag);
    free(db);
    free(deg);
    free(v);
}
END_TEST

/* Closed forms, exactly: 3 + 4i has |z| = 5; 1 - i is at -45 degrees and 0.5 - 0.5i at
 * 10 log10(1/2) dB, the double nearest -3.01029995663981195...; the axes. */
START_TEST(test_closed_forms)
{
    double complex z[6] = {CMPLX(3.0, 4.0), CMPLX(1.0, -1.0), CMPLX(0.5, -0.5),
                           CMPLX(0.0, 2.0), CMPLX(-4.0, 0.0), CMPLX(1.0, 0.0)};
    double mag[6], db[6], deg[6];
    core_polar(z, 6, mag, db, deg);
    ck_assert(mag[0] == 5.0);
    ck_assert(deg[1] == -45.0);
    ck_assert(db[2] == -0x1.8151824c7587fp+1);
    ck_assert(deg[2] == -45.0);
    ck_assert(mag[3] == 2.0 && deg[3] == 90.0);
    ck_assert(mag[4] == 4.0 && deg[4] == 180.0);
    ck_assert(mag[5] == 1.0 && db[5] == 0.0 && deg[5] == 0.0);
    ck_assert(!signbit(db[5]) && !signbit(deg[5]));
}
END_TEST

START_TEST(test_random_vs_long_double)
{
    enum { N = 200000 };
    double complex *z = malloc(N * sizeof *z);
    double *mag = malloc(N * sizeof *mag), *db = malloc(N * sizeof *db),
           *deg = malloc(N * sizeof *deg);
    ck_assert(z && mag && db && deg);
    for (size_t k = 0; k < N; k++)
        z[k] = random_point(60);
    core_polar(z, N, mag, db, deg);
    double worst[3] = {0, 0, 0};
    size_t ndb = 0;
    for (size_t k = 0; k < N; k++) {
        long double re = creal(z[k]), im = cimag(z[k]);
        long double sq = re * re + im * im;
        double e0 = ulps_off_l(mag[k], sqrtl(sq));
        double e2 = ulps_off_l(deg[k], atan2l(im, re) * (180.0L / 3.141592653589793238462643L));
        /* the reference's own error in dB is about 2^-64 / ln 10 absolute (sq is rounded
         * to 64 bits): compared only where |dB| >= 1, where it is below 2^-10 units */
        long double rdb = 10.0L * log10l(sq);
        double e1 = 0.0;
        if (fabsl(rdb) >= 1.0L) {
            e1 = ulps_off_l(db[k], rdb);
            ndb++;
        }
        if (e0 > worst[0])
            worst[0] = e0;
        if (e1 > worst[1])
            worst[1] = e1;
        if (e2 > worst[2])
            worst[2] = e2;
        if (e0 > MAG_ULPS || e1 > DB_ULPS || e2 > DEG_ULPS)
            ck_abort_msg("(%a, %a): %.3f %.3f %.3f units off", creal(z[k]), cimag(z[k]), e0,
                         e1, e2);
    }
    ck_assert_uint_gt(ndb, N / 2);
    printf("polar random (%d points): at most %.3f, %.3f, %.3f units in the last place\n", N,
           worst[0], worst[1], worst[2]);
    free(z);
    free(mag);
    free(db);
    free(deg);
}
END_TEST

/* The vector path (when this processor has AVX2 and FMA) and the portable one give the same
 * bits, on the fixture's points and on random ones of every scale (100003 points, so the
 * last three go through the padded block). */
START_TEST(test_paths_agree)
{
    enum { N = 100003 };
    double complex *z = malloc(N * sizeof *z);
    double *out = malloc(6 * (size_t)N * sizeof *out);
    ck_assert(z && out);
    size_t count;
    double *v = fixture_numbers("polar.txt", &count);
    size_t nf = (size_t)v[0];
    for (size_t k = 0; k < N; k++)
        z[k] = k < nf ? CMPLX(v[1 + 8 * k], v[2 + 8 * k]) : random_point(1022);
    free(v);
    if (!core_polar_vectorized())
        printf("polar: no AVX2 with FMA here, both calls take the portable path\n");
    double *m1 = out, *d1 = out + N, *g1 = out + 2 * N;
    double *m2 = out + 3 * N, *d2 = out + 4 * N, *g2 = out + 5 * N;
    core_polar(z, N, m1, d1, g1);
    core_polar_portable(z, N, m2, d2, g2);
    for (size_t k = 0; k < N; k++)
        if (!same_bits(m1[k], m2[k]) || !same_bits(d1[k], d2[k]) || !same_bits(g1[k], g2[k]))
            ck_abort_msg("point %zu (%a, %a): %a %a %a vs portable %a %a %a", k, creal(z[k]),
                         cimag(z[k]), m1[k], d1[k], g1[k], m2[k], d2[k], g2[k]);
    free(z);
    free(out);
}
END_TEST

/* polar.h's special values, each also in a group of four with ordinary points (the vector
 * path handles a block with a special lane by patching that lane). */
START_TEST(test_special_values)
{
    double tiny = 0x1p-1060, huge = 0x1.8p1023;
    double complex z[] = {
        CMPLX(0.0, 0.0),       CMPLX(-0.0, -0.0),   CMPLX(INFINITY, 1.0), CMPLX(1.0, -INFINITY),
        CMPLX(NAN, 0.0),       CMPLX(2.0, NAN),     CMPLX(-1.0, 0.0),     CMPLX(-1.0, -0.0),
        CMPLX(1.0, -0.0),      CMPLX(0.0, -1.0),    CMPLX(-0.0, 1.0),     CMPLX(tiny, -tiny),
        CMPLX(-tiny, 3 * tiny), CMPLX(huge, 1.0),   CMPLX(-huge, -huge),  CMPLX(DBL_MAX, 1.0),
        CMPLX(3.0, 4.0),
    };
    size_t n = sizeof z / sizeof z[0];
    double mag[sizeof z / sizeof z[0]], db[sizeof z / sizeof z[0]], deg[sizeof z / sizeof z[0]];
    core_polar(z, n, mag, db, deg);
    ck_assert(mag[0] == 0.0 && db[0] == -INFINITY && isnan(deg[0]));
    ck_assert(mag[1] == 0.0 && db[1] == -INFINITY && isnan(deg[1]));
    for (int k = 2; k <= 5; k++)
        ck_assert(mag[k] == INFINITY && db[k] == INFINITY && isnan(deg[k]));
    /* atan2's signs: the sign of the imaginary part's zero picks +180 or -180 */
    ck_assert(deg[6] == 180.0 && deg[7] == -180.0);
    ck_assert(deg[8] == 0.0 && signbit(deg[8]));
    ck_assert(deg[9] == -90.0 && deg[10] == 90.0);
    ck_assert(mag[6] == 1.0 && db[6] == 0.0);
    /* subnormal larger part, at least 2^1023: the C library's values, to the bit */
    for (size_t k = 11; k <= 15; k++) {
        double re = creal(z[k]), im = cimag(z[k]);
        double a = hypot(re, im);
        ck_assert(same_bits(mag[k], a));
        ck_assert(same_bits(db[k], 20.0 * log10(a)));
        ck_assert(same_bits(deg[k], atan2(im, re) * (180.0 / M_PI)));
    }
    ck_assert(mag[14] == INFINITY); /* |z| beyond DBL_MAX */
    ck_assert(mag[16] == 5.0);
    /* the same points one by one (a block of one: padded) */
    for (size_t k = 0; k < n; k++) {
        double m, d, g;
        core_polar(&z[k], 1, &m, &d, &g);
        ck_assert(same_bits(m, mag[k]) && same_bits(d, db[k]));
        ck_assert((isnan(g) && isnan(deg[k])) || same_bits(g, deg[k]));
    }
}
END_TEST

/* Every length from 0 to 11 and one past the scratch chunk, with each output left out in
 * turn: the outputs asked for are the same bits as with all three. */
START_TEST(test_lengths_and_null_outputs)
{
    enum { N = 700 };
    double complex z[N];
    double mag[N], db[N], deg[N], m[N], d[N], g[N];
    for (size_t k = 0; k < N; k++)
        z[k] = random_point(200);
    z[5] = CMPLX(0.0, 0.0);
    z[400] = CMPLX(INFINITY, 0.0);
    size_t lengths[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, N};
    core_polar(z, N, mag, db, deg);
    for (size_t li = 0; li < sizeof lengths / sizeof lengths[0]; li++) {
        size_t n = lengths[li];
        for (int mask = 0; mask < 8; mask++) {
            for (size_t k = 0; k < N; k++)
                m[k] = d[k] = g[k] = -1234.5;
            core_polar(z, n, (mask & 1) ? m : NULL, (mask & 2) ? d : NULL,
                       (mask & 4) ? g : NULL);
            for (size_t k = 0; k < N; k++) {
                int in = k < n;
                ck_assert(same_bits(m[k], in && (mask & 1) ? mag[k] : -1234.5));
                ck_assert(same_bits(d[k], in && (mask & 2) ? db[k] : -1234.5));
                if (in && (mask & 4))
                    ck_assert((isnan(g[k]) && isnan(deg[k])) || same_bits(g[k], deg[k]));
                else
                    ck_assert(same_bits(g[k], -1234.5));
            }
        }
    }
}
END_TEST

static Suite *polar_suite(void)
{
    Suite *s = suite_create("polar");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_fixture_accuracy);
    tcase_add_test(tc, test_closed_forms);
    tcase_add_test(tc, test_random_vs_long_double);
    tcase_add_test(tc, test_paths_agree);
    tcase_add_test(tc, test_special_values);
    tcase_add_test(tc, test_lengths_and_null_outputs);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(polar_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
