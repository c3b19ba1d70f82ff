/* Tests of core/freqresp.c: the Hessenberg frequency response against an independent dense
 * complex solve, closed forms of low-order systems, flagged poles on the jw axis, Bode phase
 * branches, and the frequency grids. */
#include <check.h>
#include <complex.h>
#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/freqresp.h"
#include "core/lowfreq.h"
#include "core/model.h"
#include "tests/core/util_ccf.h"
#include "tests/core/util_rng.h"

/* Uniform doubles in [-1, 1) from a fixed seed (tests/core/util_rng.h). */
static uint64_t rng_state = 0x2545F4914F6CDD1DULL;
static double rng_uniform(void)
{
    return util_rng_uniform(&rng_state);
}

/* A random model with A = R - (max row sum of |R| + 0.1) I (stable by Gershgorin), entries of
 * R, B, C, D uniform in [-1, 1); R scaled by 3 so that the poles spread. */
static void random_stable(int n, int m, int p, core_ss *sys)
{
    ck_assert_int_eq(core_ss_init(sys, n, m, p), CORE_OK);
    double shift = 0.0;
    for (int i = 0; i < n; i++) {
        double row = 0.0;
        for (int j = 0; j < n; j++) {
            sys->A[(size_t)i * n + j] = 3.0 * rng_uniform();
            row += fabs(sys->A[(size_t)i * n + j]);
        }
        if (row > shift)
            shift = row;
    }
    for (int i = 0; i < n; i++)
        sys->A[(size_t)i * n + i] -= shift + 0.1;
    for (int k = 0; k < n * m; k++)
        sys->B[k] = rng_uniform();
    for (int k = 0; k < p * n; k++)
        sys->C[k] = rng_uniform();
    for (int k = 0; k < p * m; k++)
        sys->D[k] = rng_uniform();
}

/* Independent reference: C (jwI - A)^-1 B + D by a dense complex LU (LAPACKE_zgesv). */
static void dense_reference(const core_ss *sys, double w, double complex *H)
{
    int n = sys->n, m = sys->m, p = sys->p;
    lapack_complex_double *M = malloc((size_t)n * n * sizeof *M);
    lapack_complex_double *X = malloc((size_t)n * m * sizeof *X);
    lapack_int *piv = malloc((size_t)n * sizeof *piv);
    ck_assert(M != NULL && X != NULL && piv != NULL);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++)
            M[(size_t)i * n + j] = (i == j ? I * w : 0.0) - sys->A[(size_t)i * n + j];
    for (int k = 0; k < n * m; k++)
        X[k] = sys->B[k];
    ck_assert_int_eq(LAPACKE_zgesv(LAPACK_ROW_MAJOR, n, m, M, n, piv, X, m), 0);
    for (int i = 0; i < p; i++)
        for (int j = 0; j < m; j++) {
            double complex s = sys->D[(size_t)i * m + j];
            for (int k = 0; k < n; k++)
                s += sys->C[(size_t)i * n + k] * X[(size_t)k * m + j];
            H[(size_t)i * m + j] = s;
        }
    free(M);
    free(X);
    free(piv);
}

/* Expected: agreement with the dense zgesv solve to 1e-9 relative (both are backward stable
 * solves of the same well-conditioned systems), for orders 1..60, 2 inputs, 3 outputs. */
START_TEST(test_random_vs_dense)
{
    const int orders[] = {1, 2, 3, 5, 8, 13, 21, 34, 60};
    const size_t nw = 40;
    double w[40];
    core_grid_log(-2.0, 3.0, nw, w);
    for (size_t t = 0; t < sizeof orders / sizeof orders[0]; t++) {
        core_ss sys;
        random_stable(orders[t], 2, 3, &sys);
        double complex *H = malloc(6 * nw * sizeof *H);
        ck_assert_ptr_nonnull(H);
        size_t bad = 99;
        ck_assert_int_eq(core_freqresp(&sys, w, nw, H, &bad, NULL), CORE_OK);
        ck_assert_uint_eq(bad, 0);
        for (size_t k = 0; k < nw; k++) {
            double complex ref[6];
            dense_reference(&sys, w[k], ref);
            double scale = 0.0;
            for (int c = 0; c < 6; c++)
                scale = fmax(scale, cabs(ref[c]));
            for (int c = 0; c < 6; c++) {
                double err = cabs(H[(size_t)c * nw + k] - ref[c]);
                ck_assert_msg(err <= 1e-9 * fmax(cabs(ref[c]), 1e-3 * scale),
                              "n=%d w=%g channel %d: error %g of %g", orders[t], w[k], c, err,
                              cabs(ref[c]));
            }
        }
        free(H);
        core_ss_free(&sys);
    }
}
END_TEST

/* Expected (closed forms): 1/(s+1): |H| = 1/sqrt(1+w^2), phase -atan(w).
 * wn^2/(s^2 + 2 zeta wn s + wn^2), wn = 3, zeta = 0.2: |H| = wn^2/sqrt((wn^2-w^2)^2 +
 * (2 zeta wn w)^2), phase = -atan2(2 zeta wn w, wn^2 - w^2). */
START_TEST(test_closed_forms)
{
    const size_t nw = 61;
    double w[61], mag[61], db[61], ph[61];
    double complex H[61];
    core_grid_log(-2.0, 2.0, nw, w);

    core_ss first;
    util_ccf_ss((double[]){1.0}, 1, (double[]){1.0, 1.0}, 2, &first);
    ck_assert_int_eq(core_freqresp(&first, w, nw, H, NULL, NULL), CORE_OK);
    ck_assert_int_eq(core_bode(&first, w, nw, H, mag, db, ph), CORE_OK);
    for (size_t k = 0; k < nw; k++) {
        double m = 1.0 / sqrt(1.0 + w[k] * w[k]);
        ck_assert_double_eq_tol(mag[k], m, 1e-14);
        ck_assert_double_eq_tol(db[k], 20.0 * log10(m), 1e-12);
        ck_assert_double_eq_tol(ph[k], -atan(w[k]) * 180.0 / M_PI, 1e-11);
    }
    core_ss_free(&first);

    const double wn = 3.0, zeta = 0.2;
    core_ss second;
    util_ccf_ss((double[]){wn * wn}, 1, (double[]){1.0, 2.0 * zeta * wn, wn * wn}, 3, &second);
    ck_assert_int_eq(core_freqresp(&second, w, nw, H, NULL, NULL), CORE_OK);
    ck_assert_int_eq(core_bode(&second, w, nw, H, mag, NULL, ph), CORE_OK);
    for (size_t k = 0; k < nw; k++) {
        double re = wn * wn - w[k] * w[k], im = 2.0 * zeta * wn * w[k];
        double m = wn * wn / hypot(re, im);
        ck_assert_double_eq_tol(mag[k] / m, 1.0, 1e-13);
        ck_assert_double_eq_tol(ph[k], -atan2(im, re) * 180.0 / M_PI, 1e-10);
    }
    core_ss_free(&second);
}
END_TEST

/* Expected: 1/(s^2+1) has poles at +-j; at w = 1 the value is flagged (CORE_ESINGULAR from
 * eval, INFINITY in H, one non-finite point); elsewhere H = 1/(1 - w^2) exactly. */
START_TEST(test_pole_on_axis)
{
    core_ss sys;
    util_ccf_ss((double[]){1.0}, 1, (double[]){1.0, 0.0, 1.0}, 3, &sys);
    double w[3] = {0.5, 1.0, 2.0};
    double complex H[3];
    size_t bad = 0;
    ck_assert_int_eq(core_freqresp(&sys, w, 3, H, &bad, NULL), CORE_OK);
    ck_assert_uint_eq(bad, 1);
    ck_assert(isinf(creal(H[1])));
    ck_assert_double_eq_tol(creal(H[0]), 1.0 / 0.75, 1e-14);
    ck_assert_double_eq_tol(creal(H[2]), -1.0 / 3.0, 1e-14);
    double mag[3], ph[3];
    ck_assert_int_eq(core_bode(&sys, w, 3, H, mag, NULL, ph), CORE_OK);
    ck_assert(isinf(mag[1]));
    ck_assert(isnan(ph[1]));
    core_freqresp_plan *plan = NULL;
    ck_assert_int_eq(core_freqresp_plan_new(&sys, &plan), CORE_OK);
    double complex h;
    ck_assert_int_eq(core_freqresp_eval(plan, I * 1.0, &h), CORE_ESINGULAR);
    ck_assert(isinf(creal(h)));
    /* Off the axis the plan evaluates H(s) = 1/(s^2+1) at complex s: s = 1 + j gives
     * 1/(1 + 2j) = (1 - 2j)/5. */
    ck_assert_int_eq(core_freqresp_eval(plan, 1.0 + I * 1.0, &h), CORE_OK);
    ck_assert_double_eq_tol(creal(h), 0.2, 1e-15);
    ck_assert_double_eq_tol(cimag(h), -0.4, 1e-15);
    core_freqresp_plan_free(plan);
    core_ss_free(&sys);
}
END_TEST

static double phase_cube(double w)
{
    (void)w;
    return -270.0;
}

static double phase_neg_lag(double w)
{
    return 180.0 - atan(w) * 180.0 / M_PI;
}

static double phase_deriv_lag(double w)
{
    return 90.0 - atan(w) * 180.0 / M_PI;
}

/* Bode phase of num/den on 21 log-spaced points of [0.1, 10] rad/s within tol of want(w). */
static void assert_phase(const double *num, int nnum, const double *den, int nden,
                         double (*want)(double), double tol)
{
    const size_t nw = 21;
    double w[21], ph[21];
    double complex H[21];
    core_ss sys;
    core_grid_log(-1.0, 1.0, nw, w);
    util_ccf_ss(num, nnum, den, nden, &sys);
    ck_assert_int_eq(core_freqresp(&sys, w, nw, H, NULL, NULL), CORE_OK);
    ck_assert_int_eq(core_bode(&sys, w, nw, H, NULL, NULL, ph), CORE_OK);
    for (size_t k = 0; k < nw; k++)
        ck_assert_double_eq_tol(ph[k], want(w[k]), tol);
    core_ss_free(&sys);
}

static double phase_unstable_double(double w)
{
    return -360.0 + 2.0 * atan(w) * 180.0 / M_PI;
}

static double phase_allpass(double w)
{
    return 180.0 - 2.0 * atan(w) * 180.0 / M_PI;
}

static double phase_quartic(double w)
{
    (void)w;
    return -360.0;
}

/* Expected (MATLAB's branch, API.md "bode": the sum of the principal angles of the zpk
 * factors at the first frequency, a factor at +-180 counting +180 for a zero and -180 for a
 * pole, then within 180 of the point before; closed forms): 1/s^3 has phase -270 deg at
 * every w; -1/(s+1) has 180 - atan(w) deg (starts at 180); s/(s+1) has 90 - atan(w); and
 * API.md's own examples: 1/s^4 at -360, 1/(s-1)^2 at -360 + 2 atan(w) (each 1/(jw - 1) is
 * at -180 + atan(w); before issue 19's fix it started at 0, the branch of K = 1), (s-1)/(s+1)
 * at 180 - 2 atan(w). */
START_TEST(test_phase_branches)
{
    assert_phase((double[]){1.0}, 1, (double[]){1.0, 0.0, 0.0, 0.0}, 4, phase_cube, 1e-9);
    assert_phase((double[]){-1.0}, 1, (double[]){1.0, 1.0}, 2, phase_neg_lag, 1e-10);
    assert_phase((double[]){1.0, 0.0}, 2, (double[]){1.0, 1.0}, 2, phase_deriv_lag, 1e-10);
    assert_phase((double[]){1.0}, 1, (double[]){1.0, 0.0, 0.0, 0.0, 0.0}, 5, phase_quartic,
                 1e-9);
    assert_phase((double[]){1.0}, 1, (double[]){1.0, -2.0, 1.0}, 3, phase_unstable_double,
                 1e-9);
    assert_phase((double[]){1.0, -1.0}, 2, (double[]){1.0, 1.0}, 2, phase_allpass, 1e-10);
}
END_TEST

/* Expected: 1/(s+1)^3 has phase -3 atan(w) (closed form), which passes -180 at w = sqrt(3)
 * and reaches about -262 at w = 100, so unwrapping is needed. Non-finite points placed in H
 * by hand (a NAN and an INFINITY) give NAN phase there and leave every other point exactly on
 * the closed form. */
START_TEST(test_unwrap_across_nonfinite)
{
    const size_t nw = 41;
    double w[41], ph[41];
    double complex H[41];
    core_grid_log(-1.0, 2.0, nw, w);
    core_ss sys;
    util_ccf_ss((double[]){1.0}, 1, (double[]){1.0, 3.0, 3.0, 1.0}, 4, &sys);
    ck_assert_int_eq(core_freqresp(&sys, w, nw, H, NULL, NULL), CORE_OK);
    H[20] = CMPLX(NAN, 0.0);
    H[21] = CMPLX(INFINITY, 0.0);
    H[0] = CMPLX(INFINITY, 0.0);
    ck_assert_int_eq(core_bode(&sys, w, nw, H, NULL, NULL, ph), CORE_OK);
    for (size_t k = 0; k < nw; k++) {
        if (k == 0 || k == 20 || k == 21) {
            ck_assert(isnan(ph[k]));
            continue;
        }
        ck_assert_double_eq_tol(ph[k], -3.0 * atan(w[k]) * 180.0 / M_PI, 1e-9);
    }
    core_ss_free(&sys);
}
END_TEST

/* Expected: logspace semantics (MATLAB logspace(lo, hi, n)) and linspace semantics, endpoints
 * exact. Range: poles of 1/((s+1)(s+100)) have magnitudes 1 and 100 -> [10^-1, 10^3]; a zero
 * at -0.01 in (s+0.01)/((s+1)(s+100)) moves the bottom to 10^-3; a static gain has none ->
 * [10^-1, 10^1] (the header's documented default). */
START_TEST(test_grids_and_range)
{
    double w[5];
    core_grid_log(-1.0, 3.0, 5, w);
    const double expect[5] = {0.1, 1.0, 10.0, 100.0, 1000.0};
    for (int k = 0; k < 5; k++)
        ck_assert_double_eq_tol(w[k] / expect[k], 1.0, 1e-14);
    core_grid_log(2.0, 5.0, 1, w);
    ck_assert_double_eq(w[0], 100.0);
    core_grid_linear(0.0, 2.0, 5, w);
    for (int k = 0; k < 5; k++)
        ck_assert_double_eq_tol(w[k], 0.5 * k, 1e-15);

    double lo = 0.0, hi = 0.0;
    core_ss sys;
    util_ccf_ss((double[]){1.0}, 1, (double[]){1.0, 101.0, 100.0}, 3, &sys);
    ck_assert_int_eq(core_freq_range_auto(&sys, &lo, &hi), CORE_OK);
    ck_assert_double_eq_tol(lo, -1.0, 1e-9);
    ck_assert_double_eq_tol(hi, 3.0, 1e-9);
    core_ss_free(&sys);
    util_ccf_ss((double[]){1.0, 0.01}, 2, (double[]){1.0, 101.0, 100.0}, 3, &sys);
    ck_assert_int_eq(core_freq_range_auto(&sys, &lo, &hi), CORE_OK);
    ck_assert_double_eq_tol(lo, -3.0, 1e-9);
    ck_assert_double_eq_tol(hi, 3.0, 1e-9);
    core_ss_free(&sys);
    double k = 2.0;
    ck_assert_int_eq(core_ss_from_gain(&sys, &k, 1, 1), CORE_OK);
    ck_assert_int_eq(core_freq_range_auto(&sys, &lo, &hi), CORE_OK);
    ck_assert_double_eq(lo, -1.0);
    ck_assert_double_eq(hi, 1.0);
    double complex H[5];
    core_grid_log(-1.0, 1.0, 5, w);
    ck_assert_int_eq(core_freqresp(&sys, w, 5, H, NULL, NULL), CORE_OK);
    for (int j = 0; j < 5; j++)
        ck_assert(H[j] == 2.0);
    core_ss_free(&sys);
}
END_TEST

/* Not an assertion on time: prints the cost of a 100-state SISO model at 10^4 frequencies,
 * and checks a few of those points against the dense reference (1e-9 relative). */
START_TEST(test_timing_100_states)
{
    const size_t nw = 10000;
    core_ss sys;
    random_stable(100, 1, 1, &sys);
    double *w = malloc(nw * sizeof *w);
    double complex *H = malloc(nw * sizeof *H);
    ck_assert(w != NULL && H != NULL);
    core_grid_log(-2.0, 3.0, nw, w);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    ck_assert_int_eq(core_freqresp(&sys, w, nw, H, NULL, NULL), CORE_OK);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    printf("freqresp: n=100, %zu frequencies: %.3f s\n", nw, secs);
    for (size_t k = 0; k < nw; k += 997) {
        double complex ref;
        dense_reference(&sys, w[k], &ref);
        ck_assert(cabs(H[k] - ref) <= 1e-9 * cabs(ref));
    }
    free(w);
    free(H);
    core_ss_free(&sys);
}
END_TEST

/* 1/s^3 realized as (T J T^-1, T e_3, e_1^T T^-1) with J the 3x3 nilpotent shift and
 * T = [[1, 2, 0], [0, 1, 3], [1, 0, 1]] (T^-1 = [[1, -2, 6], [3, 1, -3], [-1, 2, 1]] / 7): the
 * triple pole at 0 comes out of dgeev spread over a circle of radius ~1e-6, not exactly 0.
 * Expected: still the branch of 1/s^3, -270 deg at every w (closed form). Also closed forms
 * when the grid starts above the poles: 1/(s+1)^5 from w = 10 has phase -5 atan(w), -420 deg
 * at w = 10 (not the -60 of the branch nearest 0), and -1/(s+1)^3 has 180 - 3 atan(w). */
START_TEST(test_phase_branch_robust)
{
    const double T[9] = {1, 2, 0, 0, 1, 3, 1, 0, 1};
    const double Ti[9] = {1.0 / 7, -2.0 / 7, 6.0 / 7, 3.0 / 7, 1.0 / 7, -3.0 / 7,
                          -1.0 / 7, 2.0 / 7, 1.0 / 7};
    core_ss sys;
    ck_assert_int_eq(core_ss_init(&sys, 3, 1, 1), CORE_OK);
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            double s = 0.0; /* (T J)(i, k) = T(i, k-1) for k >= 1 */
            for (int k = 1; k < 3; k++)
                s += T[i * 3 + k - 1] * Ti[k * 3 + j];
            sys.A[i * 3 + j] = s;
        }
        sys.B[i] = T[i * 3 + 2];
        sys.C[i] = Ti[i];
    }
    const size_t nw = 21;
    double w[21], ph[21];
    double complex H[21];
    core_grid_log(-1.0, 1.0, nw, w);
    ck_assert_int_eq(core_freqresp(&sys, w, nw, H, NULL, NULL), CORE_OK);
    ck_assert_int_eq(core_bode(&sys, w, nw, H, NULL, NULL, ph), CORE_OK);
    for (size_t k = 0; k < nw; k++) {
        ck_assert_double_eq_tol(ph[k], -270.0, 1e-6);
        ck_assert_double_eq_tol(cabs(H[k]) * pow(w[k], 3.0), 1.0, 1e-8);
    }
    core_ss_free(&sys);

    /* The same through core_tf_to_ss (the realization the service uses for tf input). */
    double num[1] = {1.0}, den[4] = {1.0, 0.0, 0.0, 0.0};
    core_tf tf = {.nnum = 1, .nden = 4, .num = num, .den = den};
    ck_assert_int_eq(core_tf_to_ss(&tf, &sys), CORE_OK);
    ck_assert_int_eq(core_freqresp(&sys, w, nw, H, NULL, NULL), CORE_OK);
    ck_assert_int_eq(core_bode(&sys, w, nw, H, NULL, NULL, ph), CORE_OK);
    for (size_t k = 0; k < nw; k++)
        ck_assert_double_eq_tol(ph[k], -270.0, 1e-9);
    core_ss_free(&sys);

    core_grid_log(1.0, 2.0, nw, w);
    util_ccf_ss((double[]){1.0}, 1, (double[]){1.0, 5.0, 10.0, 10.0, 5.0, 1.0}, 6, &sys);
    ck_assert_int_eq(core_freqresp(&sys, w, nw, H, NULL, NULL), CORE_OK);
    ck_assert_int_eq(core_bode(&sys, w, nw, H, NULL, NULL, ph), CORE_OK);
    for (size_t k = 0; k < nw; k++)
        ck_assert_double_eq_tol(ph[k], -5.0 * atan(w[k]) * 180.0 / M_PI, 1e-9);
    core_ss_free(&sys);
    util_ccf_ss((double[]){-1.0}, 1, (double[]){1.0, 3.0, 3.0, 1.0}, 4, &sys);
    ck_assert_int_eq(core_freqresp(&sys, w, nw, H, NULL, NULL), CORE_OK);
    ck_assert_int_eq(core_bode(&sys, w, nw, H, NULL, NULL, ph), CORE_OK);
    for (size_t k = 0; k < nw; k++)
        ck_assert_double_eq_tol(ph[k], 180.0 - 3.0 * atan(w[k]) * 180.0 / M_PI, 1e-9);
    core_ss_free(&sys);
}
END_TEST

static double complex horner(const double *c, int nc, double complex s)
{
    double complex v = 0.0;
    for (int k = 0; k < nc; k++)
        v = v * s + c[k];
    return v;
}

/* The Boeing 747 short-period model of DOMAIN.md (x = [alpha, q]; inputs w_g, q_g, delta_e;
 * outputs alpha, q). Expected: every channel of the Hessenberg response equals num(jw)/den(jw)
 * of the same channel converted by core_ss_to_tf (an independent path: characteristic
 * polynomial and numerator coefficients, evaluated by Horner's rule), to 1e-10 relative. */
START_TEST(test_short_period_vs_transfer_functions)
{
    const double u0 = 871.0, za = -343.65, ma = -1.618, mad = -0.143, mq = -0.396;
    const double zde = -18.6, mde = -1.22;
    core_ss sys;
    ck_assert_int_eq(core_ss_init(&sys, 2, 3, 2), CORE_OK);
    sys.A[0] = za / u0;
    sys.A[1] = 1.0;
    sys.A[2] = ma + mad * za / u0;
    sys.A[3] = mq + mad;
    sys.B[0 * 3 + 0] = -sys.A[0] / u0;
    sys.B[1 * 3 + 0] = -sys.A[2] / u0;
    sys.B[1 * 3 + 1] = -mq;
    sys.B[0 * 3 + 2] = zde / u0;
    sys.B[1 * 3 + 2] = mde + mad * zde / u0;
    sys.C[0] = 1.0;
    sys.C[3] = 1.0;
    const size_t nw = 50;
    double w[50];
    double complex H[6 * 50];
    core_grid_log(-2.0, 2.0, nw, w);
    ck_assert_int_eq(core_freqresp(&sys, w, nw, H, NULL, NULL), CORE_OK);
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 3; j++) {
            core_tf tf;
            ck_assert_int_eq(core_ss_to_tf(&sys, i, j, &tf), CORE_OK);
            for (size_t k = 0; k < nw; k++) {
                double complex s = I * w[k];
                double complex ref = horner(tf.num, tf.nnum, s) / horner(tf.den, tf.nden, s);
                double complex got = H[(size_t)(i * 3 + j) * nw + k];
                ck_assert_msg(cabs(got - ref) <= 1e-10 * cabs(ref), "channel (%d,%d) w=%g", i,
                              j, w[k]);
            }
            core_tf_free(&tf);
        }
    core_ss_free(&sys);
}
END_TEST

static int cancel_at_half(void *user, double progress)
{
    *(double *)user = progress;
    return progress >= 0.5;
}

/* Expected (the contract in freqresp.h): a poll callback that asks to stop makes
 * core_freqresp return CORE_ECANCELED after progress 0.5 was reported; core_bode rejects a
 * decreasing grid with CORE_EINVAL. */
START_TEST(test_cancel_and_invalid_grid)
{
    core_ss sys;
    util_ccf_ss((double[]){1.0}, 1, (double[]){1.0, 1.0}, 2, &sys);
    const size_t nw = 8192;
    double *w = malloc(nw * sizeof *w);
    double complex *H = malloc(nw * sizeof *H);
    ck_assert(w != NULL && H != NULL);
    core_grid_log(-1.0, 1.0, nw, w);
    double seen = 0.0;
    core_ctl ctl = {.poll = cancel_at_half, .user = &seen};
    ck_assert_int_eq(core_freqresp(&sys, w, nw, H, NULL, &ctl), CORE_ECANCELED);
    ck_assert(seen >= 0.5 && seen < 1.0);
    double rev[2] = {2.0, 1.0}, ph[2];
    double complex h2[2] = {1.0, 1.0};
    ck_assert_int_eq(core_bode(&sys, rev, 2, h2, NULL, NULL, ph), CORE_EINVAL);
    free(w);
    free(H);
    core_ss_free(&sys);
}
END_TEST

/* Orders pole pairs by real part, then imaginary part (for comparing two solvers). */
static void sort_pair(double complex *r)
{
    if (creal(r[1]) < creal(r[0]) || (creal(r[1]) == creal(r[0]) && cimag(r[1]) < cimag(r[0]))) {
        double complex t = r[0];
        r[0] = r[1];
        r[1] = t;
    }
}

/* core_lowfreq_poles_small (the closed form core_lowfreq_phase_at uses for n <= 2) against
 * closed forms, against LAPACK's dgeev (core_ss_poles) over 200,000 random 2x2 matrices of
 * every scale and shape, and through core_bode's phase branches. Expected: the roots of
 * s^2 + 0.7 s + 4 are -0.35 +- j sqrt(3.8775); dgeev agrees to a first-order perturbation
 * bound, 64 eps |A| (1 + |A| / separation); a double integrator, an integrator with a
 * lag, and s^2 - 1 take the phases -180, -90 - atan(w) and -180 (API.md's MATLAB branch:
 * 1/((s-1)(s+1)) is -1/(1 + w^2) at s = jw; its factor 1/(jw - 1) is at -180 + atan(w) and
 * 1/(jw + 1) at -atan(w), -180 in all; before issue 19's fix it was +180, the branch of its
 * negative K). */
START_TEST(test_lowfreq_poles_small)
{
    core_ss sys;
    double complex r[2], want[2];
    ck_assert_int_eq(core_ss_init(&sys, 2, 1, 1), CORE_OK);
    const double companion[4] = {0.0, 1.0, -4.0, -0.7};
    memcpy(sys.A, companion, sizeof companion);
    ck_assert_int_eq(core_lowfreq_poles_small(&sys, r), CORE_OK);
    sort_pair(r);
    ck_assert_double_eq_tol(creal(r[0]), -0.35, 1e-15);
    ck_assert_double_eq_tol(cimag(r[1]), sqrt(3.8775), 4e-16);
    ck_assert_double_eq_tol(cimag(r[0]), -sqrt(3.8775), 4e-16);

    uint64_t state = 4242;
    long compared = 0;
    for (int it = 0; it < 200000; it++) {
        /* util_rng_uniform is uniform on [-1, 1) */
        double scale = pow(10.0, 150.0 * util_rng_uniform(&state));
        for (int k = 0; k < 4; k++) {
            double u = util_rng_uniform(&state);
            int shape = (int)(4.0 * (util_rng_uniform(&state) + 1.0));
            sys.A[k] = shape == 0 ? 0.0 : shape == 1 ? 1.0 : u * scale;
        }
        if (it % 5 == 0)
            sys.A[2] = 0.0; /* triangular */
        if (it % 7 == 0)
            sys.A[3] = sys.A[0]; /* equal diagonal */
        ck_assert_int_eq(core_lowfreq_poles_small(&sys, r), CORE_OK);
        ck_assert_int_eq(core_ss_poles(&sys, want), CORE_OK);
        sort_pair(r);
        sort_pair(want);
        double norm = 0.0;
        for (int k = 0; k < 4; k++)
            norm = fmax(norm, fabs(sys.A[k]));
        double sep = cabs(want[0] - want[1]);
        if (!(sep > 1e-6 * norm))
            continue; /* near a double root either solver is only sqrt(eps) accurate */
        double tol = 64.0 * DBL_EPSILON * norm * (1.0 + norm / sep);
        for (int k = 0; k < 2; k++)
            ck_assert_msg(cabs(r[k] - want[k]) <= tol,
                          "A = [%g %g; %g %g]: %g%+gi, dgeev %g%+gi", sys.A[0], sys.A[1],
                          sys.A[2], sys.A[3], creal(r[k]), cimag(r[k]), creal(want[k]),
                          cimag(want[k]));
        compared++;
    }
    ck_assert_int_gt(compared, 150000);
    sys.A[1] = NAN;
    ck_assert_int_eq(core_lowfreq_poles_small(&sys, r), CORE_ENUMERIC);
    core_ss_free(&sys);
    ck_assert_int_eq(core_ss_init(&sys, 3, 1, 1), CORE_OK);
    ck_assert_int_eq(core_lowfreq_poles_small(&sys, r), CORE_EINVAL);
    core_ss_free(&sys);

    /* the phase branches they choose */
    const size_t nw = 9;
    double w[9], ph[9];
    double complex H[9];
    core_grid_log(-2.0, 2.0, nw, w);
    const double dens[3][3] = {{1.0, 0.0, 0.0}, {1.0, 1.0, 0.0}, {1.0, 0.0, -1.0}};
    for (int c = 0; c < 3; c++) {
        util_ccf_ss((double[]){1.0}, 1, (double *)dens[c], 3, &sys);
        ck_assert_int_eq(core_freqresp(&sys, w, nw, H, NULL, NULL), CORE_OK);
        ck_assert_int_eq(core_bode(&sys, w, nw, H, NULL, NULL, ph), CORE_OK);
        for (size_t k = 0; k < nw; k++) {
            double expect = c == 1 ? -90.0 - atan(w[k]) * 180.0 / M_PI : -180.0;
            ck_assert_double_eq_tol(ph[k], expect, 1e-9);
        }
        core_ss_free(&sys);
    }
}
END_TEST

static Suite *freqresp_suite(void)
{
    Suite *s = suite_create("freqresp");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_random_vs_dense);
    tcase_add_test(tc, test_closed_forms);
    tcase_add_test(tc, test_short_period_vs_transfer_functions);
    tcase_add_test(tc, test_pole_on_axis);
    tcase_add_test(tc, test_phase_branches);
    tcase_add_test(tc, test_phase_branch_robust);
    tcase_add_test(tc, test_lowfreq_poles_small);
    tcase_add_test(tc, test_unwrap_across_nonfinite);
    tcase_add_test(tc, test_grids_and_range);
    tcase_add_test(tc, test_cancel_and_invalid_grid);
    tcase_add_test(tc, test_timing_100_states);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(freqresp_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
