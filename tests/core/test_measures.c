/* Tests of core/measures.c (damp, dcgain, bandwidth, margins, is_stable) against
 * closed forms, MATLAB's published examples and the numbers of DOMAIN.md. */
#include <check.h>
#include <complex.h>
#include <math.h>
#include <stdlib.h>

#include "core/measures.h"
#include "core/model.h"
#include "tests/core/util_ccf.h"

#define TF(sys, NUM, DEN)                                                                     \
    util_ccf_ss((double[])NUM, (int)(sizeof((double[])NUM) / sizeof(double)), (double[])DEN,      \
          (int)(sizeof((double[])DEN) / sizeof(double)), (sys))
#define P(...) {__VA_ARGS__}

/* Expected (MATLAB documentation of damp, example sys = tf([2,5,1],[1,0,2,-3]); confirmed with
 * numpy.roots): poles 1 and -0.5 +- 1.6583i; wn 1, 1.7321, 1.7321; zeta -1, 0.2887, 0.2887;
 * time constants -1, 2, 2. Here -0.5 - 1.6583i comes first (ties by imaginary part). */
START_TEST(test_damp_matlab_example)
{
    core_ss sys;
    TF(&sys, P(2.0, 5.0, 1.0), P(1.0, 0.0, 2.0, -3.0));
    core_damp_entry e[3];
    ck_assert_int_eq(core_damp(&sys, e), CORE_OK);
    ck_assert_double_eq_tol(creal(e[0].pole), 1.0, 1e-12);
    ck_assert_double_eq_tol(e[0].wn, 1.0, 1e-12);
    ck_assert_double_eq_tol(e[0].zeta, -1.0, 1e-12);
    ck_assert_double_eq_tol(e[0].tau, -1.0, 1e-12);
    for (int k = 1; k < 3; k++) {
        ck_assert_double_eq_tol(creal(e[k].pole), -0.5, 1e-12);
        ck_assert_double_eq_tol(e[k].wn, sqrt(3.0), 1e-12);
        ck_assert_double_eq_tol(e[k].zeta, 0.5 / sqrt(3.0), 1e-12);
        ck_assert_double_eq_tol(e[k].wd, sqrt(2.75), 1e-12);
        ck_assert_double_eq_tol(e[k].tau, 2.0, 1e-12);
    }
    ck_assert_double_eq_tol(cimag(e[1].pole), -sqrt(2.75), 1e-12);
    ck_assert_double_eq_tol(cimag(e[2].pole), sqrt(2.75), 1e-12);
    core_ss_free(&sys);
}
END_TEST

/* Expected (DOMAIN.md, Boeing 747 short period): s^2 + 0.9335 s + 1.7742, wn = 1.332,
 * zeta = 0.350, wd = 1.248, tau = 2.14. A pole at 0 (1/s) has zeta -1 and tau INFINITY. */
START_TEST(test_damp_short_period)
{
    const double u0 = 871.0, za = -343.65, ma = -1.618, mad = -0.143, mq = -0.396;
    core_ss sys;
    ck_assert_int_eq(core_ss_init(&sys, 2, 1, 1), CORE_OK);
    sys.A[0] = za / u0;
    sys.A[1] = 1.0;
    sys.A[2] = ma + mad * za / u0;
    sys.A[3] = mq + mad;
    core_damp_entry e[2];
    ck_assert_int_eq(core_damp(&sys, e), CORE_OK);
    for (int k = 0; k < 2; k++) {
        ck_assert_double_eq_tol(e[k].wn, 1.332, 5e-4);
        ck_assert_double_eq_tol(e[k].zeta, 0.350, 5e-4);
        ck_assert_double_eq_tol(e[k].wd, 1.248, 5e-4);
        ck_assert_double_eq_tol(e[k].tau, 2.14, 5e-3);
    }
    ck_assert_double_eq_tol(e[0].wn * e[0].wn, 1.7742, 5e-4);
    core_ss_free(&sys);

    TF(&sys, P(1.0), P(1.0, 0.0));
    ck_assert_int_eq(core_damp(&sys, e), CORE_OK);
    ck_assert_double_eq(e[0].wn, 0.0);
    ck_assert_double_eq(e[0].zeta, -1.0);
    ck_assert(isinf(e[0].tau));
    core_ss_free(&sys);
}
END_TEST

/* Expected (closed forms, H(0) = ratio of the constant coefficients): (s+2)/(s^2+3s+4) -> 0.5;
 * (s^2+1)/(s^2+s+2) -> 0.5; s/(s+1) -> 0; 1/(s(s+1)) -> +INFINITY; -1/s -> -INFINITY;
 * (s+1)/(s(s+2)) with a negative sign, -(s+1)/(s^2+2s) -> -INFINITY. */
START_TEST(test_dcgain_siso)
{
    struct {
        core_ss sys;
        double expect;
    } c[6];
    TF(&c[0].sys, P(1.0, 2.0), P(1.0, 3.0, 4.0));
    c[0].expect = 0.5;
    TF(&c[1].sys, P(1.0, 0.0, 1.0), P(1.0, 1.0, 2.0));
    c[1].expect = 0.5;
    TF(&c[2].sys, P(1.0, 0.0), P(1.0, 1.0));
    c[2].expect = 0.0;
    TF(&c[3].sys, P(1.0), P(1.0, 1.0, 0.0));
    c[3].expect = INFINITY;
    TF(&c[4].sys, P(-1.0), P(1.0, 0.0));
    c[4].expect = -INFINITY;
    TF(&c[5].sys, P(-1.0, -1.0), P(1.0, 2.0, 0.0));
    c[5].expect = -INFINITY;
    for (int k = 0; k < 6; k++) {
        double g = NAN;
        ck_assert_int_eq(core_dcgain(&c[k].sys, &g), CORE_OK);
        if (isinf(c[k].expect))
            ck_assert_msg(g == c[k].expect, "case %d: %g", k, g);
        else
            ck_assert_msg(fabs(g - c[k].expect) <= 1e-14, "case %d: %g", k, g);
        core_ss_free(&c[k].sys);
    }
}
END_TEST

/* The 2x2 MIMO model of the dcgain and bandwidth tests: A = diag(-1, -2), B = I,
 * C = [[1, 2], [3, 4]], D = [[0, 1], [0, 0]]. core_ss_free releases it. */
static void mimo_2x2(core_ss *sys)
{
    ck_assert_int_eq(core_ss_init(sys, 2, 2, 2), CORE_OK);
    sys->A[0] = -1.0;
    sys->A[3] = -2.0;
    sys->B[0] = 1.0;
    sys->B[3] = 1.0;
    sys->C[0] = 1.0;
    sys->C[1] = 2.0;
    sys->C[2] = 3.0;
    sys->C[3] = 4.0;
    sys->D[1] = 1.0;
}

/* Expected (closed forms). MIMO: A = diag(-1, -2), B = I, C = [[1, 2], [3, 4]],
 * D = [[0, 1], [0, 0]]: G = D + C diag(1, 1/2) = [[1, 2], [3, 2]].
 * An uncontrollable integrator: A = diag(0, -1), B = [0; 1], C = [1, 1] is 1/(s+1), whose DC
 * gain is 1 although A is singular. */
START_TEST(test_dcgain_mimo_and_hidden_integrator)
{
    core_ss sys;
    mimo_2x2(&sys);
    double G[4];
    ck_assert_int_eq(core_dcgain(&sys, G), CORE_OK);
    const double expect[4] = {1.0, 2.0, 3.0, 2.0};
    for (int k = 0; k < 4; k++)
        ck_assert_double_eq_tol(G[k], expect[k], 1e-14);
    core_ss_free(&sys);

    ck_assert_int_eq(core_ss_init(&sys, 2, 1, 1), CORE_OK);
    sys.A[3] = -1.0;
    sys.B[1] = 1.0;
    sys.C[0] = 1.0;
    sys.C[1] = 1.0;
    ck_assert_int_eq(core_dcgain(&sys, G), CORE_OK);
    ck_assert_double_eq_tol(G[0], 1.0, 1e-10);
    core_ss_free(&sys);
}
END_TEST

/* The 747 short period (DOMAIN.md item 3): the gust column of B is -A[:,0]/u0, so
 * A^-1 b = -e1/u0 exactly and the DC gains of the w_g column are alpha 1/u0 = 1/871 and
 * q exactly 0 (a pitch rate cannot persist under a constant gust). Rounding gives ~1e-20
 * for q, which must be reported as 0 so that stepinfo sees a zero final value. */
START_TEST(test_dcgain_exact_zero)
{
    core_ss sys;
    const double u0 = 871.0, Za = -343.65, Ma = -1.618, Mad = -0.143, Mq = -0.396;
    ck_assert_int_eq(core_ss_init(&sys, 2, 1, 2), CORE_OK);
    sys.A[0] = Za / u0;
    sys.A[1] = 1.0;
    sys.A[2] = Ma + Mad * Za / u0;
    sys.A[3] = Mq + Mad;
    sys.B[0] = -sys.A[0] / u0;
    sys.B[1] = -sys.A[2] / u0;
    sys.C[0] = 1.0;
    sys.C[3] = 1.0;
    double G[2];
    ck_assert_int_eq(core_dcgain(&sys, G), CORE_OK);
    ck_assert_double_eq_tol(G[0], 1.0 / u0, 1e-15);
    ck_assert(G[1] == 0.0);
    core_ss_free(&sys);
}
END_TEST

/* Expected (MATLAB documentation of bandwidth, which takes the -3 dB point as 10^(-3/20) of
 * the DC gain): m/(s^2+s+m), m = 1..5 -> 1.2712, 1.9991, 2.5298, 2.9678, 3.3493 (4 decimals).
 * Closed form for 1/(s+1): sqrt(10^0.3 - 1) = 0.997628345..., and wB times that for
 * 1/(s/wB + 1) with wB = 10 (DOMAIN.md homework filter). */
START_TEST(test_bandwidth_published)
{
    const double matlab[5] = {1.2712, 1.9991, 2.5298, 2.9678, 3.3493};
    for (int m = 1; m <= 5; m++) {
        core_ss sys;
        TF(&sys, P((double)m), P(1.0, 1.0, (double)m));
        double bw = NAN;
        ck_assert_int_eq(core_bandwidth(&sys, 0, 0, &bw), CORE_OK);
        ck_assert_msg(fabs(bw - matlab[m - 1]) <= 5e-5, "m=%d: %.6f", m, bw);
        core_ss_free(&sys);
    }
    core_ss sys;
    TF(&sys, P(1.0), P(1.0, 1.0));
    double bw = NAN;
    ck_assert_int_eq(core_bandwidth(&sys, 0, 0, &bw), CORE_OK);
    ck_assert_double_eq_tol(bw, sqrt(pow(10.0, 0.3) - 1.0), 1e-13);
    ck_assert_double_eq_tol(bw, 0.9976, 5e-5);
    core_ss_free(&sys);
    TF(&sys, P(1.0), P(0.1, 1.0));
    ck_assert_int_eq(core_bandwidth(&sys, 0, 0, &bw), CORE_OK);
    ck_assert_double_eq_tol(bw, 10.0 * sqrt(pow(10.0, 0.3) - 1.0), 1e-12);
    core_ss_free(&sys);
}
END_TEST

/* Expected: (s+1)/(s+2) rises from 0.5 to 1, never 3 dB below: INFINITY. 1/s (infinite DC
 * gain) and s/(s+1) (zero DC gain): NAN. MIMO channel (0, 1) of A = diag(-1, -2), B = I,
 * C = [[1, 2], [3, 4]], D = [[0, 1], [0, 0]] is 1 + 2/(s+2) = (s+4)/(s+2): with
 * L = 4 * 10^-0.3, |H|^2 = (w^2+16)/(w^2+4) = L gives w = sqrt((16 - 4L)/(L - 1));
 * channel (1, 0) is 3/(s+1): sqrt(10^0.3 - 1). */
START_TEST(test_bandwidth_edge_cases)
{
    core_ss sys;
    double bw = 0.0;
    TF(&sys, P(1.0, 1.0), P(1.0, 2.0));
    ck_assert_int_eq(core_bandwidth(&sys, 0, 0, &bw), CORE_OK);
    ck_assert(isinf(bw) && bw > 0.0);
    core_ss_free(&sys);
    TF(&sys, P(1.0), P(1.0, 0.0));
    ck_assert_int_eq(core_bandwidth(&sys, 0, 0, &bw), CORE_OK);
    ck_assert(isnan(bw));
    core_ss_free(&sys);
    TF(&sys, P(1.0, 0.0), P(1.0, 1.0));
    ck_assert_int_eq(core_bandwidth(&sys, 0, 0, &bw), CORE_OK);
    ck_assert(isnan(bw));
    core_ss_free(&sys);

    mimo_2x2(&sys);
    double L = 4.0 * pow(10.0, -0.3);
    ck_assert_int_eq(core_bandwidth(&sys, 0, 1, &bw), CORE_OK);
    ck_assert_double_eq_tol(bw, sqrt((16.0 - 4.0 * L) / (L - 1.0)), 1e-12);
    ck_assert_int_eq(core_bandwidth(&sys, 1, 0, &bw), CORE_OK);
    ck_assert_double_eq_tol(bw, sqrt(pow(10.0, 0.3) - 1.0), 1e-13);
    ck_assert_int_eq(core_bandwidth(&sys, 2, 0, &bw), CORE_EINVAL);
    core_ss_free(&sys);
}
END_TEST

/* Expected (closed forms) for L = 2/(s+1)^3: phase -3 atan(w) = -180 at w = sqrt(3), where
 * |L| = 2/8, so the gain margin is 4 (12.0412 dB); |L| = 1 where (1+w^2)^(3/2) = 2, i.e.
 * w = sqrt(2^(2/3) - 1) = 0.7664, phase margin 180 - 3 atan(0.7664) = 67.6 deg. */
START_TEST(test_margins_third_order)
{
    core_ss sys;
    TF(&sys, P(2.0), P(1.0, 3.0, 3.0, 1.0));
    core_margins mg;
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    double wgc = sqrt(pow(2.0, 2.0 / 3.0) - 1.0);
    ck_assert_double_eq_tol(mg.w_phase_crossover, sqrt(3.0), 1e-10);
    ck_assert_double_eq_tol(mg.gain_margin, 4.0, 1e-9);
    ck_assert_double_eq_tol(mg.gain_margin_db, 20.0 * log10(4.0), 1e-8);
    ck_assert_double_eq_tol(mg.w_gain_crossover, wgc, 1e-10);
    ck_assert_double_eq_tol(mg.phase_margin_deg, 180.0 - 3.0 * atan(wgc) * 180.0 / M_PI, 1e-8);
    core_ss_free(&sys);

    /* 0.5/(s+1)^3 never reaches |L| = 1: phase margin INFINITY, no gain crossover; the phase
     * crossover is still at sqrt(3), where |L| = 1/16: gain margin 16. */
    TF(&sys, P(0.5), P(1.0, 3.0, 3.0, 1.0));
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    ck_assert(isinf(mg.phase_margin_deg));
    ck_assert(isnan(mg.w_gain_crossover));
    ck_assert_double_eq_tol(mg.gain_margin, 16.0, 1e-8);
    ck_assert_double_eq_tol(mg.w_phase_crossover, sqrt(3.0), 1e-10);
    core_ss_free(&sys);
}
END_TEST

/* Expected (closed form) for L = 1/(s(s+1)): |L| = 1 where w^4 + w^2 - 1 = 0, i.e.
 * w = sqrt((sqrt(5) - 1)/2) = 0.78615, phase margin 90 - atan(w) = 51.83 deg; the phase
 * -90 - atan(w) never reaches -180: gain margin INFINITY, no phase crossover. A loop with a
 * gain of 16/(s+1)^3 is unstable in closed loop: phase crossover sqrt(3) where |L| = 16/8,
 * gain margin 1/2 (-6.02 dB); |L| = 1 at sqrt(16^(2/3) - 1), phase margin
 * 180 - 3 atan(that) < 0. */
START_TEST(test_margins_integrator_and_unstable)
{
    core_ss sys;
    TF(&sys, P(1.0), P(1.0, 1.0, 0.0));
    core_margins mg;
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    double wgc = sqrt((sqrt(5.0) - 1.0) / 2.0);
    ck_assert_double_eq_tol(mg.w_gain_crossover, wgc, 1e-10);
    ck_assert_double_eq_tol(mg.phase_margin_deg, 90.0 - atan(wgc) * 180.0 / M_PI, 1e-8);
    ck_assert(isinf(mg.gain_margin) && isinf(mg.gain_margin_db));
    ck_assert(isnan(mg.w_phase_crossover));
    core_ss_free(&sys);

    TF(&sys, P(16.0), P(1.0, 3.0, 3.0, 1.0));
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    ck_assert_double_eq_tol(mg.gain_margin, 0.5, 1e-10);
    ck_assert_double_eq_tol(mg.gain_margin_db, -20.0 * log10(2.0), 1e-8);
    ck_assert_double_eq_tol(mg.w_phase_crossover, sqrt(3.0), 1e-10);
    wgc = sqrt(pow(16.0, 2.0 / 3.0) - 1.0);
    ck_assert_double_eq_tol(mg.w_gain_crossover, wgc, 1e-10);
    ck_assert_double_eq_tol(mg.phase_margin_deg, 180.0 - 3.0 * atan(wgc) * 180.0 / M_PI, 1e-8);
    ck_assert(mg.phase_margin_deg < 0.0);
    core_ss_free(&sys);
}
END_TEST

/* Expected (MATLAB Answers 748412, MathWorks Support: margin of (10s+1)/(s^3+10s^2) returns
 * Gm = 0 (-Inf dB) at w = 0, the phase of the 1/s^2 asymptote being -180 there).
 * -2/(s+1) (closed form): phase 180 at w = 0 with |L(0)| = 2, gain margin 1/2 at w = 0;
 * |L| = 1 at w = sqrt(3), phase 180 - 60 = 120, phase margin 180 + 120 = 300 = -60 deg. */
START_TEST(test_margins_at_zero_frequency)
{
    core_ss sys;
    TF(&sys, P(10.0, 1.0), P(1.0, 10.0, 0.0, 0.0));
    core_margins mg;
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    ck_assert_double_eq(mg.gain_margin, 0.0);
    ck_assert(isinf(mg.gain_margin_db) && mg.gain_margin_db < 0.0);
    ck_assert_double_eq(mg.w_phase_crossover, 0.0);
    core_ss_free(&sys);

    TF(&sys, P(-2.0), P(1.0, 1.0));
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    ck_assert_double_eq_tol(mg.gain_margin, 0.5, 1e-14);
    ck_assert_double_eq(mg.w_phase_crossover, 0.0);
    ck_assert_double_eq_tol(mg.w_gain_crossover, sqrt(3.0), 1e-10);
    ck_assert_double_eq_tol(mg.phase_margin_deg, -60.0, 1e-8);
    core_ss_free(&sys);
}
END_TEST

/* Regression (issue 19: Gm 2.0467 at 1.0116 rad/s was reported): MATLAB's margin example,
 * L = 1/(s^3 + 2s^2 + s) = 1/(s(s+1)^2). In general for K/(s(s+a)^2),
 *   L(jw) = K / (jw (a^2 - w^2 + 2ajw)) = K / (-2a w^2 + j w (a^2 - w^2)),
 * so Im L = 0 (with Re L < 0) exactly at w = a, where L = -K/(2a^3): Gm = 2a^3/K. For a = 1,
 * K = 1: Gm = 2 (6.0206 dB) at w = 1, MATLAB's documented answer. The gain crossover solves
 * w^2 (a^2 + w^2)^2 = K^2; for a = K = 1 that is w^3 + w - 1 = 0, whose real root is
 * (Cardano) cbrt(1/2 + sqrt(31/108)) + cbrt(1/2 - sqrt(31/108)) = 0.6823, and the phase there
 * is -90 - 2 atan(w): PM = 90 - 2 atan(w) = 21.39 deg. w = a lies on the frequency grid for
 * a = 1, 10, 0.01 (the crossing the old refinement missed) and between points for a = 2, 3.
 * All are located to rounding: relative 1e-14. */
START_TEST(test_margins_integrator_double_pole)
{
    const double cases[][2] = {{1.0, 1.0}, {2.0, 8.0}, {3.0, 5.0}, {10.0, 7.0}, {0.01, 1e-6}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        double a = cases[c][0], K = cases[c][1];
        core_ss sys;
        util_ccf_ss((double[]){K}, 1, (double[]){1.0, 2.0 * a, a * a, 0.0}, 4, &sys);
        core_margins mg;
        ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
        double gm = 2.0 * a * a * a / K;
        ck_assert_double_eq_tol(mg.w_phase_crossover, a, 1e-14 * a);
        ck_assert_double_eq_tol(mg.gain_margin, gm, 1e-14 * gm);
        ck_assert_double_eq_tol(mg.gain_margin_db, 20.0 * log10(gm), 1e-13);
        core_ss_free(&sys);
    }
    core_ss sys;
    TF(&sys, P(1.0), P(1.0, 2.0, 1.0, 0.0));
    core_margins mg;
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    ck_assert_double_eq_tol(mg.gain_margin, 2.0, 1e-15);
    ck_assert_double_eq_tol(mg.w_phase_crossover, 1.0, 1e-15);
    double r = sqrt(31.0 / 108.0), wgc = cbrt(0.5 + r) + cbrt(0.5 - r);
    ck_assert_double_eq_tol(wgc * wgc * wgc + wgc, 1.0, 1e-15);
    ck_assert_double_eq_tol(mg.w_gain_crossover, wgc, 1e-15);
    ck_assert_double_eq_tol(mg.phase_margin_deg, 90.0 - 2.0 * atan(wgc) * 180.0 / M_PI, 1e-12);
    core_ss_free(&sys);
}
END_TEST

/* Expected (closed form) for L = 1/(s(s+1)), to rounding: |L| = 1 where w^2 (w^2 + 1) = 1,
 * w^2 = (sqrt(5) - 1)/2, w = 0.786151377757423; PM = 180 - 90 - atan(w) = 51.8273 deg. */
START_TEST(test_margins_phase_margin_to_rounding)
{
    core_ss sys;
    TF(&sys, P(1.0), P(1.0, 1.0, 0.0));
    core_margins mg;
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    double wgc = sqrt((sqrt(5.0) - 1.0) / 2.0);
    ck_assert_double_eq_tol(mg.w_gain_crossover, wgc, 2e-16);
    ck_assert_double_eq_tol(mg.phase_margin_deg, 90.0 - atan(wgc) * 180.0 / M_PI, 1e-13);
    core_ss_free(&sys);
}
END_TEST

/* Closed forms on the real axis and near it. L = 1/(s^2 + 1): L(jw) = 1/(1 - w^2) is real
 * for every w (the phase jumps from 0 to -180 at the pole w = 1 and stays there, its sine
 * being rounding noise), so nothing crosses the negative real axis: Gm INFINITY, no phase
 * crossover; |L| = 1 at w^2 = 2, phase -180, PM = 0. L = 10/(s(s^2 + 0.02 s + 1)), lightly
 * damped: L(jw) = 10/(-0.02 w^2 + j w (1 - w^2)), Im L = 0 at w = 1 where L = -500:
 * Gm = 0.002 (before issue 19's fix: 0.00312 at 1.0116, the grid point after it). */
START_TEST(test_margins_real_axis_and_resonance)
{
    core_ss sys;
    TF(&sys, P(1.0), P(1.0, 0.0, 1.0));
    core_margins mg;
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    ck_assert(isinf(mg.gain_margin) && isnan(mg.w_phase_crossover));
    ck_assert_double_eq_tol(mg.w_gain_crossover, sqrt(2.0), 1e-15);
    ck_assert_double_eq_tol(mg.phase_margin_deg, 0.0, 1e-12);
    core_ss_free(&sys);

    TF(&sys, P(10.0), P(1.0, 0.02, 1.0, 0.0));
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    ck_assert_double_eq_tol(mg.w_phase_crossover, 1.0, 1e-15);
    ck_assert_double_eq_tol(mg.gain_margin, 0.002, 1e-16);
    core_ss_free(&sys);
}
END_TEST

/* Gain crossovers on the asymptotes, beyond the grid of the poles (closed forms; both were
 * missed, PM reported INFINITY): 1e6/(s + 1) has |L| = 1 at w = sqrt(1e12 - 1), PM =
 * 180 - atan(w) = 90.0000573 deg; 1e-5/(s(s + 1)) at w^2 (w^2 + 1) = 1e-10, w = 1e-5 (1 -
 * 5e-11), PM = 90 - atan(w) = 89.99943 deg. */
START_TEST(test_margins_crossover_on_asymptote)
{
    core_ss sys;
    TF(&sys, P(1e6), P(1.0, 1.0));
    core_margins mg;
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    double wgc = sqrt(1e12 - 1.0);
    ck_assert_double_eq_tol(mg.w_gain_crossover, wgc, 1e-14 * wgc);
    ck_assert_double_eq_tol(mg.phase_margin_deg, 180.0 - atan(wgc) * 180.0 / M_PI, 1e-9);
    core_ss_free(&sys);

    TF(&sys, P(1e-5), P(1.0, 1.0, 0.0));
    ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
    /* w^2 = (sqrt(1 + 4e-10) - 1)/2 = 2e-10 / (sqrt(1 + 4e-10) + 1) */
    wgc = 1e-5 * sqrt(2.0 / (sqrt(1.0 + 4e-10) + 1.0));
    ck_assert_double_eq_tol(mg.w_gain_crossover, wgc, 1e-14 * wgc);
    ck_assert_double_eq_tol(mg.phase_margin_deg, 90.0 - atan(wgc) * 180.0 / M_PI, 1e-9);
    core_ss_free(&sys);
}
END_TEST

/* Descending coefficients of gain * prod (s - r_k) into c (nr + 1 entries). */
static void poly_from_real_roots(const double *r, int nr, double gain, double *c)
{
    c[0] = gain;
    for (int k = 0; k < nr; k++) {
        c[k + 1] = 0.0;
        for (int i = k + 1; i > 0; i--)
            c[i] -= r[k] * c[i - 1];
    }
}

/* Regression (issue 19: Gm 179.41 at 0.0243 rad/s was reported). python-control's
 * control/tests/margin_test.py, test_zmore_margin, system "example21" (Bavafi-Toosi, "A note
 * on the gain and phase margin concepts", J. Control Syst. Eng. 3(1), 2015):
 *   L = 0.002 (s+0.02)(s+0.05)(s+5)(s+10) / ((s-0.0005)(s+0.0001)(s+0.01)(s+0.2)(s+1)(s+100)^2)
 * Its DC gain is 0.002 (0.02 0.05 5 10) / ((-0.0005)(0.0001)(0.01)(0.2)(1)(100^2)) = -100:
 * phase 180 at w = 0, and MATLAB's rule (the margin nearest 0 dB over allmargin's list
 * 0.01, 179.3, 2.28e4, ...) reports Gm = 0.01 at w = 0. The table there (rounded to 1e-4):
 *   K = 1:    (Gm, PM, wpc, wgc) = (0.0100, -14.5640, 0,      0.0022)
 *   K = 1000:                      (0.1793,  22.5215, 0.0243, 0.0630)
 *   K = 5000:                      (4.5596,  21.2101, 0.4385, 0.1868)
 * python-control's own Gm for K = 1000 is 0.1793 with atol 1e-2 (its allmargin gives 179.2931
 * for K = 1); the root of Im L at 0.024341827853406862, found with scipy.optimize.brentq on
 * the factored L (xtol 1e-16), has 1/|L| = 179.406126646324, so Gm = 0.179406 is used here. */
START_TEST(test_margins_negative_dc_gain_example21)
{
    const double zeros[] = {-0.02, -0.05, -5.0, -10.0};
    const double poles[] = {0.0005, -0.0001, -0.01, -0.2, -1.0, -100.0, -100.0};
    const double expect[][5] = {{1.0, 0.0100, -14.5640, 0.0, 0.0022},
                                {1000.0, 0.179406, 22.5215, 0.0243, 0.0630},
                                {5000.0, 4.5596, 21.2101, 0.4385, 0.1868}};
    for (int c = 0; c < 3; c++) {
        double num[5], den[8];
        poly_from_real_roots(zeros, 4, 0.002 * expect[c][0], num);
        poly_from_real_roots(poles, 7, 1.0, den);
        core_ss sys;
        util_ccf_ss(num, 5, den, 8, &sys);
        core_margins mg;
        ck_assert_int_eq(core_margins_compute(&sys, 0, 0, &mg), CORE_OK);
        ck_assert_double_eq_tol(mg.gain_margin, expect[c][1], 1e-4);
        ck_assert_double_eq_tol(mg.phase_margin_deg, expect[c][2], 1e-4);
        ck_assert_double_eq_tol(mg.w_phase_crossover, expect[c][3], 1e-4);
        ck_assert_double_eq_tol(mg.w_gain_crossover, expect[c][4], 1e-4);
        if (c == 0) {
            ck_assert_double_eq(mg.w_phase_crossover, 0.0);
            ck_assert_double_eq_tol(mg.gain_margin, 0.01, 1e-15);
        }
        core_ss_free(&sys);
    }
}
END_TEST

/* Expected: poles -1 -> stable; +1, 0 and +-j -> not; a static gain (n = 0) -> stable. */
START_TEST(test_is_stable)
{
    core_ss sys;
    TF(&sys, P(1.0), P(1.0, 1.0));
    ck_assert_int_eq(core_is_stable(&sys), 1);
    core_ss_free(&sys);
    TF(&sys, P(1.0), P(1.0, -1.0));
    ck_assert_int_eq(core_is_stable(&sys), 0);
    core_ss_free(&sys);
    TF(&sys, P(1.0), P(1.0, 1.0, 0.0));
    ck_assert_int_eq(core_is_stable(&sys), 0);
    core_ss_free(&sys);
    TF(&sys, P(1.0), P(1.0, 0.0, 1.0));
    ck_assert_int_eq(core_is_stable(&sys), 0);
    core_ss_free(&sys);
    double k = 3.0;
    ck_assert_int_eq(core_ss_from_gain(&sys, &k, 1, 1), CORE_OK);
    ck_assert_int_eq(core_is_stable(&sys), 1);
    core_ss_free(&sys);
}
END_TEST

static Suite *measures_suite(void)
{
    Suite *s = suite_create("measures");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_damp_matlab_example);
    tcase_add_test(tc, test_damp_short_period);
    tcase_add_test(tc, test_dcgain_siso);
    tcase_add_test(tc, test_dcgain_mimo_and_hidden_integrator);
    tcase_add_test(tc, test_dcgain_exact_zero);
    tcase_add_test(tc, test_bandwidth_published);
    tcase_add_test(tc, test_bandwidth_edge_cases);
    tcase_add_test(tc, test_margins_third_order);
    tcase_add_test(tc, test_margins_integrator_and_unstable);
    tcase_add_test(tc, test_margins_at_zero_frequency);
    tcase_add_test(tc, test_margins_integrator_double_pole);
    tcase_add_test(tc, test_margins_phase_margin_to_rounding);
    tcase_add_test(tc, test_margins_real_axis_and_resonance);
    tcase_add_test(tc, test_margins_crossover_on_asymptote);
    tcase_add_test(tc, test_margins_negative_dc_gain_example21);
    tcase_add_test(tc, test_is_stable);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(measures_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
