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
