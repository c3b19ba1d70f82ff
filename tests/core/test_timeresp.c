/* core_lsim, core_step, core_impulse and core_time_auto against scipy.signal fixtures
 * (gen_timeresp.py) and closed forms. */
#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/timeresp.h"
#include "tests/core/util_ccf.h"
#include "tests/fixture.h"

/* A fixture model: n m p; A; B; C; D; x0; nt dt; then the series (layouts in
 * gen_timeresp.py). *pos is left at the first series value. */
typedef struct fixture_model {
    core_ss sys;
    double x0[8];
    size_t nt;
    double dt;
} fixture_model;

static void read_model(const double *v, size_t *pos, fixture_model *f)
{
    size_t q = *pos;
    int n = (int)v[q], m = (int)v[q + 1], p = (int)v[q + 2];
    q += 3;
    ck_assert_int_le(n, 8);
    ck_assert_int_eq(core_ss_init(&f->sys, n, m, p), CORE_OK);
    size_t nz = (size_t)n, mz = (size_t)m, pz = (size_t)p;
    memcpy(f->sys.A, v + q, nz * nz * sizeof(double));
    q += nz * nz;
    memcpy(f->sys.B, v + q, nz * mz * sizeof(double));
    q += nz * mz;
    memcpy(f->sys.C, v + q, pz * nz * sizeof(double));
    q += pz * nz;
    memcpy(f->sys.D, v + q, pz * mz * sizeof(double));
    q += pz * mz;
    memcpy(f->x0, v + q, nz * sizeof(double));
    q += nz;
    f->nt = (size_t)v[q];
    f->dt = v[q + 1];
    *pos = q + 2;
}

/* max |a - b| <= tol * max |b| */
static void assert_close(const double *a, const double *b, size_t count, double tol,
                         const char *what)
{
    double err = 0.0, scale = 0.0;
    for (size_t k = 0; k < count; k++) {
        err = fmax(err, fabs(a[k] - b[k]));
        scale = fmax(scale, fabs(b[k]));
    }
    ck_assert_msg(err <= tol * scale, "%s: max error %g, max |y| %g", what, err, scale);
}

/* Expected: scipy.signal.lsim(interp=True) and (interp=False) of the stored model, x0 and
 * input (sum of sines and a ramp), within 1e-9 of max |y|. */
static void check_lsim_fixture(const char *name)
{
    size_t count, pos = 0;
    double *v = fixture_numbers(name, &count);
    fixture_model f;
    read_model(v, &pos, &f);
    size_t m = (size_t)f.sys.m, p = (size_t)f.sys.p, nt = f.nt;
    ck_assert_uint_eq(count, pos + (m + 2 * p) * nt);
    const double *u = v + pos, *yfoh = u + m * nt, *yzoh = yfoh + p * nt;
    double *y = malloc(p * nt * sizeof *y);
    ck_assert_int_eq(core_lsim(&f.sys, u, nt, f.dt, f.x0, CORE_HOLD_FOH, y, NULL, NULL),
                     CORE_OK);
    assert_close(y, yfoh, p * nt, 1e-9, "FOH");
    ck_assert_int_eq(core_lsim(&f.sys, u, nt, f.dt, f.x0, CORE_HOLD_ZOH, y, NULL, NULL),
                     CORE_OK);
    assert_close(y, yzoh, p * nt, 1e-9, "ZOH");
    /* FOH and ZOH differ on this input by far more than the tolerance (the check above
     * discriminates between the holds). */
    double diff = 0.0;
    for (size_t k = 0; k < p * nt; k++)
        diff = fmax(diff, fabs(yfoh[k] - yzoh[k]));
    ck_assert_double_gt(diff, 1e-3);
    free(y);
    core_ss_free(&f.sys);
    free(v);
}

START_TEST(test_lsim_siso_scipy) { check_lsim_fixture("lsim_siso.txt"); }
END_TEST

START_TEST(test_lsim_mimo_scipy) { check_lsim_fixture("lsim_mimo.txt"); }
END_TEST

/* Expected: scipy.signal.step and scipy.signal.impulse of every channel of the stored model,
 * channel-major, within 1e-9 of max |y|. */
static void check_step_impulse_fixture(const char *name)
{
    size_t count, pos = 0;
    double *v = fixture_numbers(name, &count);
    fixture_model f;
    read_model(v, &pos, &f);
    size_t len = (size_t)f.sys.m * (size_t)f.sys.p * f.nt;
    ck_assert_uint_eq(count, pos + 2 * len);
    double *y = malloc(len * sizeof *y);
    ck_assert_int_eq(core_step(&f.sys, f.nt, f.dt, y, NULL), CORE_OK);
    assert_close(y, v + pos, len, 1e-9, "step");
    ck_assert_int_eq(core_impulse(&f.sys, f.nt, f.dt, y, NULL), CORE_OK);
    assert_close(y, v + pos + len, len, 1e-9, "impulse");
    free(y);
    core_ss_free(&f.sys);
    free(v);
}

START_TEST(test_step_impulse_siso_scipy) { check_step_impulse_fixture("step_impulse_siso.txt"); }
END_TEST

START_TEST(test_step_impulse_mimo_scipy) { check_step_impulse_fixture("step_impulse_mimo.txt"); }
END_TEST

/* Expected (closed forms) for 1/(tau s + 1), tau = 0.5: step 1 - exp(-t/tau), impulse
 * exp(-t/tau)/tau, free response from x0 = 2: 2 exp(-t/tau); to 1e-12. */
START_TEST(test_first_order_closed_form)
{
    const double tau = 0.5, dt = 0.01, num[] = {1.0}, den[] = {tau, 1.0};
    enum { NT = 400 };
    core_ss sys;
    util_ccf_ss(num, 1, den, 2, &sys);
    double y[NT];
    ck_assert_int_eq(core_step(&sys, NT, dt, y, NULL), CORE_OK);
    for (int k = 0; k < NT; k++)
        ck_assert_double_eq_tol(y[k], 1.0 - exp(-k * dt / tau), 1e-12);
    ck_assert_int_eq(core_impulse(&sys, NT, dt, y, NULL), CORE_OK);
    for (int k = 0; k < NT; k++)
        ck_assert_double_eq_tol(y[k], exp(-k * dt / tau) / tau, 1e-12);
    /* CCF: x' = -x/tau + u, y = x/tau, so y(0) = 2 needs x0 = 2 tau. */
    double x0 = 2.0 * tau, xf;
    ck_assert_int_eq(core_lsim(&sys, NULL, NT, dt, &x0, CORE_HOLD_FOH, y, &xf, NULL), CORE_OK);
    for (int k = 0; k < NT; k++)
        ck_assert_double_eq_tol(y[k], 2.0 * exp(-k * dt / tau), 1e-12);
    ck_assert_double_eq_tol(xf, 2.0 * tau * exp(-(NT - 1) * dt / tau), 1e-12);
    core_ss_free(&sys);
}
END_TEST

/* Expected (closed form) step of wn^2 / (s^2 + 2 zeta wn s + wn^2), wn = 2, zeta = 0.3:
 * 1 - exp(-zeta wn t) (cos wd t + zeta / sqrt(1 - zeta^2) sin wd t), wd = wn sqrt(1-zeta^2);
 * with a ramp input u = t (FOH is exact for it) the response is
 * t - 2 zeta / wn + exp(-zeta wn t) (2 zeta / wn cos wd t + (2 zeta^2 - 1) / wd sin wd t). */
START_TEST(test_second_order_closed_form)
{
    const double wn = 2.0, zeta = 0.3, dt = 0.02;
    const double num[] = {wn * wn}, den[] = {1.0, 2.0 * zeta * wn, wn * wn};
    const double wd = wn * sqrt(1.0 - zeta * zeta);
    enum { NT = 600 };
    core_ss sys;
    util_ccf_ss(num, 1, den, 3, &sys);
    double y[NT], u[NT];
    ck_assert_int_eq(core_step(&sys, NT, dt, y, NULL), CORE_OK);
    for (int k = 0; k < NT; k++) {
        double t = k * dt;
        double e = 1.0 - exp(-zeta * wn * t)
                             * (cos(wd * t) + zeta / sqrt(1.0 - zeta * zeta) * sin(wd * t));
        ck_assert_double_eq_tol(y[k], e, 1e-12);
    }
    for (int k = 0; k < NT; k++)
        u[k] = k * dt;
    ck_assert_int_eq(core_lsim(&sys, u, NT, dt, NULL, CORE_HOLD_FOH, y, NULL, NULL), CORE_OK);
    for (int k = 0; k < NT; k++) {
        double t = k * dt;
        double e = t - 2.0 * zeta / wn
                   + exp(-zeta * wn * t) * (2.0 * zeta / wn * cos(wd * t)
                                            + (2.0 * zeta * zeta - 1.0) / wd * sin(wd * t));
        ck_assert_double_eq_tol(y[k], e, 1e-11);
    }
    core_ss_free(&sys);
}
END_TEST

/* Expected: splitting a simulation at sample k0 and restarting from x_final with the input
 * from k0 on reproduces the single run (the recurrence depends only on the state and the
 * input samples); to 1e-12. */
START_TEST(test_lsim_restart_from_x_final)
{
    const double num[] = {1.0, 3.0}, den[] = {1.0, 0.4, 9.0}, dt = 0.03;
    enum { NT = 500, K0 = 200 };
    core_ss sys;
    util_ccf_ss(num, 2, den, 3, &sys);
    double u[NT], y[NT], y1[K0 + 1], y2[NT - K0], x0[2] = {0.3, -0.2}, xm[2];
    for (int k = 0; k < NT; k++)
        u[k] = sin(0.7 * k * dt) + (k % 50 < 25 ? 1.0 : -1.0);
    for (int h = 0; h < 2; h++) {
        core_hold hold = h == 0 ? CORE_HOLD_FOH : CORE_HOLD_ZOH;
        ck_assert_int_eq(core_lsim(&sys, u, NT, dt, x0, hold, y, NULL, NULL), CORE_OK);
        ck_assert_int_eq(core_lsim(&sys, u, K0 + 1, dt, x0, hold, y1, xm, NULL), CORE_OK);
        ck_assert_int_eq(core_lsim(&sys, u + K0, NT - K0, dt, xm, hold, y2, NULL, NULL),
                         CORE_OK);
        for (int k = 0; k <= K0; k++)
            ck_assert_double_eq_tol(y1[k], y[k], 1e-12);
        for (int k = K0; k < NT; k++)
            ck_assert_double_eq_tol(y2[k - K0], y[k], 1e-12);
    }
    core_ss_free(&sys);
}
END_TEST

/* Expected: the SISO loops specialized for n = 1..4 give the same samples and final state
 * as the general MIMO loop, which runs when the same model gets a second (copied) output
 * row; for n = 1..5, to 1e-13 relative (the arithmetic differs only in summation order). */
START_TEST(test_siso_fast_path_matches_general)
{
    const double den[6] = {1.0, 2.2, 4.1, 3.3, 2.0, 0.6}, num[6] = {0.2, 1.0, 0.5, 2.0, 1.0,
                                                                    1.5};
    enum { NT = 300 };
    double u[NT], y1[NT], y2[2 * NT], xf1[5], xf2[5], x0[5] = {0.4, -0.3, 0.2, 0.1, -0.5};
    for (int k = 0; k < NT; k++)
        u[k] = cos(0.05 * k) + 0.01 * k;
    for (int n = 1; n <= 5; n++) {
        core_ss sys, two;
        util_ccf_ss(num + 5 - n, n + 1, den, n + 1, &sys);
        ck_assert_int_eq(core_ss_init(&two, n, 1, 2), CORE_OK);
        memcpy(two.A, sys.A, (size_t)(n * n) * sizeof(double));
        memcpy(two.B, sys.B, (size_t)n * sizeof(double));
        memcpy(two.C, sys.C, (size_t)n * sizeof(double));
        memcpy(two.C + n, sys.C, (size_t)n * sizeof(double));
        two.D[0] = two.D[1] = sys.D[0];
        for (int h = 0; h < 2; h++) {
            core_hold hold = h == 0 ? CORE_HOLD_FOH : CORE_HOLD_ZOH;
            ck_assert_int_eq(core_lsim(&sys, u, NT, 0.07, x0, hold, y1, xf1, NULL), CORE_OK);
            ck_assert_int_eq(core_lsim(&two, u, NT, 0.07, x0, hold, y2, xf2, NULL), CORE_OK);
            assert_close(y1, y2, NT, 1e-13, "first output");
            assert_close(y1, y2 + NT, NT, 1e-13, "second output");
            assert_close(xf1, xf2, (size_t)n, 1e-13, "final state");
        }
        core_ss_free(&sys);
        core_ss_free(&two);
    }
}
END_TEST

/* Expected: a static gain (n == 0) gives y = D u for lsim, y = D for step and 0 for the
 * impulse (the Dirac of D is left out), exactly. */
START_TEST(test_static_gain)
{
    const double K[6] = {1.0, -2.0, 0.5, 3.0, 0.0, 4.0}; /* 3 outputs x 2 inputs */
    core_ss sys;
    ck_assert_int_eq(core_ss_from_gain(&sys, K, 3, 2), CORE_OK);
    enum { NT = 7 };
    double u[2 * NT], y[6 * NT];
    for (int k = 0; k < NT; k++) {
        u[k] = k;
        u[NT + k] = 1.0 - 0.5 * k;
    }
    ck_assert_int_eq(core_lsim(&sys, u, NT, 0.1, NULL, CORE_HOLD_FOH, y, NULL, NULL), CORE_OK);
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < NT; k++)
            ck_assert_double_eq(y[i * NT + k], K[2 * i] * u[k] + K[2 * i + 1] * u[NT + k]);
    ck_assert_int_eq(core_step(&sys, NT, 0.1, y, NULL), CORE_OK);
    for (int c = 0; c < 6; c++)
        for (int k = 0; k < NT; k++)
            ck_assert_double_eq(y[c * NT + k], K[c]);
    ck_assert_int_eq(core_impulse(&sys, NT, 0.1, y, NULL), CORE_OK);
    for (int q = 0; q < 6 * NT; q++)
        ck_assert_double_eq(y[q], 0.0);
    core_ss_free(&sys);
}
END_TEST

/* Expected: CORE_EINVAL for dt <= 0 or non-finite, nt == 0, non-finite input, state or
 * model entries (timeresp.h contract). */
START_TEST(test_errors)
{
    const double num[] = {1.0}, den[] = {1.0, 1.0};
    core_ss sys;
    util_ccf_ss(num, 1, den, 2, &sys);
    double u[4] = {1.0, 2.0, 3.0, 4.0}, y[4], x0 = 0.0;
    ck_assert_int_eq(core_lsim(&sys, u, 4, 0.0, NULL, CORE_HOLD_FOH, y, NULL, NULL),
                     CORE_EINVAL);
    ck_assert_int_eq(core_lsim(&sys, u, 4, -0.1, NULL, CORE_HOLD_ZOH, y, NULL, NULL),
                     CORE_EINVAL);
    ck_assert_int_eq(core_lsim(&sys, u, 4, NAN, NULL, CORE_HOLD_FOH, y, NULL, NULL),
                     CORE_EINVAL);
    ck_assert_int_eq(core_lsim(&sys, u, 0, 0.1, NULL, CORE_HOLD_FOH, y, NULL, NULL),
                     CORE_EINVAL);
    ck_assert_int_eq(core_step(&sys, 0, 0.1, y, NULL), CORE_EINVAL);
    ck_assert_int_eq(core_impulse(&sys, 4, 0.0, y, NULL), CORE_EINVAL);
    ck_assert_int_eq(core_step(&sys, 4, INFINITY, y, NULL), CORE_EINVAL);
    u[2] = NAN;
    ck_assert_int_eq(core_lsim(&sys, u, 4, 0.1, NULL, CORE_HOLD_FOH, y, NULL, NULL),
                     CORE_EINVAL);
    u[2] = 3.0;
    x0 = INFINITY;
    ck_assert_int_eq(core_lsim(&sys, u, 4, 0.1, &x0, CORE_HOLD_FOH, y, NULL, NULL),
                     CORE_EINVAL);
    sys.A[0] = NAN;
    ck_assert_int_eq(core_lsim(&sys, u, 4, 0.1, NULL, CORE_HOLD_FOH, y, NULL, NULL),
                     CORE_EINVAL);
    ck_assert_int_eq(core_step(&sys, 4, 0.1, y, NULL), CORE_EINVAL);
    double st, h;
    ck_assert_int_eq(core_time_auto(&sys, 100, &st, &h), CORE_EINVAL);
    core_ss_free(&sys);
}
END_TEST

static int cancel_after(void *user, double progress)
{
    int *calls = user;
    ck_assert(progress > 0.0 && progress < 1.0);
    return ++*calls >= 2;
}

/* Expected: a callback that cancels on its second call stops lsim and step with
 * CORE_ECANCELED; it was called exactly twice (polls every few thousand steps). */
START_TEST(test_cancel)
{
    const double num[] = {1.0}, den[] = {1.0, 1.0};
    enum { NT = 100000 };
    core_ss sys;
    util_ccf_ss(num, 1, den, 2, &sys);
    double *u = calloc(NT, sizeof *u), *y = malloc(NT * sizeof *y);
    int calls = 0;
    core_ctl ctl = {cancel_after, &calls};
    ck_assert_int_eq(core_lsim(&sys, u, NT, 1e-3, NULL, CORE_HOLD_FOH, y, NULL, &ctl),
                     CORE_ECANCELED);
    ck_assert_int_eq(calls, 2);
    calls = 0;
    ck_assert_int_eq(core_step(&sys, NT, 1e-3, y, &ctl), CORE_ECANCELED);
    ck_assert_int_eq(calls, 2);
    free(u);
    free(y);
    core_ss_free(&sys);
}
END_TEST

static void auto_grid(const double *num, int nnum, const double *den, int nden,
                      size_t max_points, double *stop, double *dt)
{
    core_ss sys;
    util_ccf_ss(num, nnum, den, nden, &sys);
    ck_assert_int_eq(core_time_auto(&sys, max_points, stop, dt), CORE_OK);
    core_ss_free(&sys);
}

/* Expected: the rule written above core_time_auto, by hand:
 *  1/(s+1): stop = ln 1000 = 6.907755, dt = min(1/20, stop/500) = stop/500;
 *  1/(s^2+s+1) (zeta 0.5, wn 1, wd = sqrt(3)/2): 5 periods 10 pi/wd = 36.27599 exceed the
 *  decay ln 1000/0.5, dt = min(1/(20*0.5), period/25, stop/500) = stop/500;
 *  1/((s+1)(s+1000)): stop = ln 1000, dt = 1/20000, nt = ceil(138155.1) + 1 = 138157 within
 *  2e5 points; capped at 1000 points: dt = stop/999;
 *  1/s: only an integrator: stop 10, dt 0.01; 1/(s(s+1)): stop = 2 ln 1000, dt = stop/500;
 *  4/(s^2+4): 5 periods = 5 pi, dt = min(pi/25, stop/500) = stop/500. */
START_TEST(test_time_auto_rule)
{
    double stop, dt;
    const double one[] = {1.0}, ln1000 = log(1000.0);
    const double d1[] = {1.0, 1.0};
    auto_grid(one, 1, d1, 2, 100000, &stop, &dt);
    ck_assert_double_eq_tol(stop, ln1000, 1e-12);
    ck_assert_double_eq_tol(dt, ln1000 / 500.0, 1e-14);

    const double d2[] = {1.0, 1.0, 1.0};
    auto_grid(one, 1, d2, 3, 100000, &stop, &dt);
    ck_assert_double_eq_tol(stop, 10.0 * M_PI / (sqrt(3.0) / 2.0), 1e-9);
    ck_assert_double_eq_tol(dt, 10.0 * M_PI / (sqrt(3.0) / 2.0) / 500.0, 1e-11);

    const double d3[] = {1.0, 1001.0, 1000.0};
    auto_grid(one, 1, d3, 3, 200000, &stop, &dt);
    ck_assert_double_eq_tol(dt, 1.0 / 20000.0, 1e-15);
    ck_assert_double_eq_tol(stop / dt, 138156.0, 1e-6);
    ck_assert_double_eq_tol(stop, ln1000, 1e-4);
    auto_grid(one, 1, d3, 3, 1000, &stop, &dt);
    ck_assert_double_eq_tol(stop, ln1000, 1e-9);
    ck_assert_double_eq_tol(dt, ln1000 / 999.0, 1e-12);

    const double d4[] = {1.0, 0.0};
    auto_grid(one, 1, d4, 2, 100000, &stop, &dt);
    ck_assert_double_eq_tol(stop, 10.0, 1e-12);
    ck_assert_double_eq_tol(dt, 0.01, 1e-15);

    const double d5[] = {1.0, 1.0, 0.0};
    auto_grid(one, 1, d5, 3, 100000, &stop, &dt);
    ck_assert_double_eq_tol(stop, 2.0 * ln1000, 1e-9);
    ck_assert_double_eq_tol(dt, 2.0 * ln1000 / 500.0, 1e-12);

    const double four[] = {4.0}, d6[] = {1.0, 0.0, 4.0};
    auto_grid(four, 1, d6, 3, 100000, &stop, &dt);
    ck_assert_double_eq_tol(stop, 5.0 * M_PI, 1e-9);
    ck_assert_double_eq_tol(dt, 5.0 * M_PI / 500.0, 1e-12);

    core_ss gain;
    const double K = 2.0;
    ck_assert_int_eq(core_ss_from_gain(&gain, &K, 1, 1), CORE_OK);
    ck_assert_int_eq(core_time_auto(&gain, 5000, &stop, &dt), CORE_OK);
    ck_assert_double_eq_tol(stop, 10.0, 1e-12);
    ck_assert_double_eq_tol(dt, 0.01, 1e-15);
    ck_assert_int_eq(core_time_auto(&gain, 1, &stop, &dt), CORE_EINVAL);
    core_ss_free(&gain);
}
END_TEST

/* Regression (issue 19; python-control gh-440, fixed there in gh-454 by weighing the modes
 * by their residues): H = (1.067e5 s + 5.791e4)/(10.67 s^2 + 1.067e5 s + 5.791e4) has poles
 * p1 = -0.542766 and p2 = -9999.457 and a zero at -0.542737 that nearly cancels p1. The step
 * amplitudes R/p of the modes (R = lim (s - p) H(s), H = 1e4 (s - z)/((s - p1)(s - p2))):
 * 1e4 (p1 - z)/((p1 - p2) p1) = 5.4e-5 for p1 and ~1 for p2; the impulse residues 2.9e-5
 * and ~1e4. The slow mode is below 0.1 % of the fast one in both, so it does not set the
 * span: stop = ln 1000/|p2| = 6.9081e-4 s and dt = stop/500 (the rule above by hand, with
 * p2 only). Before: stop = ln 1000/|p1| = 12.73 s, 20001 samples 6.4e-4 s apart, coarser
 * than the rise time ln 9/|p2| = 2.2e-4 s. Modes that matter are kept: a pole-zero pair
 * that does not nearly cancel, 100 (s + 0.5)/((s + 1)(s + 100)), keeps its slow pole, whose
 * step amplitude 100 (0.5 / 99) / 1 = 0.505 is half the response: stop = ln 1000 (rounded
 * up to whole steps). */
START_TEST(test_time_auto_ignores_cancelled_mode)
{
    double stop, dt;
    const double num[] = {1.067e5, 5.791e4}, den[] = {10.67, 1.067e5, 5.791e4};
    auto_grid(num, 2, den, 3, 20001, &stop, &dt);
    double b = 1.067e5 / 10.67, c = 5.791e4 / 10.67;
    double p2 = -(b + sqrt(b * b - 4.0 * c)) / 2.0; /* the fast root, no cancellation */
    ck_assert_double_eq_tol(stop, log(1000.0) / -p2, 1e-12);
    ck_assert_double_eq_tol(dt, log(1000.0) / -p2 / 500.0, 1e-15);

    /* Fast modes that cancel do not make a slow one negligible: H = 1/(s+100) - 1/(s+101) +
     * 1e-8/(s+0.01) has step amplitudes 1/100 and -1/101 for the fast poles but a step of
     * only 1/10100 + 1e-6 = 1.0e-4 in all (dcgain), of which the slow pole's 1e-8/0.01 =
     * 1e-6 is 1 %: it sets the span, ln 1000 / 0.01 = 690.8 s (capped at 1e5 samples). As
     * one fraction: (1e-8 s^2 + (1 + 2.01e-6) s + 0.01 + 1.01e-4) / ((s+100)(s+101)(s+0.01)). */
    const double num3[] = {1e-8, 1.0 + 2.01e-6, 0.01 + 1.01e-4};
    const double den3[] = {1.0, 201.01, 10102.01, 101.0};
    auto_grid(num3, 3, den3, 4, 100000, &stop, &dt);
    ck_assert_double_eq_tol(stop, log(1000.0) / 0.01, 1e-9);

    const double num2[] = {100.0, 50.0}, den2[] = {1.0, 101.0, 100.0};
    auto_grid(num2, 2, den2, 3, 200000, &stop, &dt);
    ck_assert_double_eq_tol(dt, 1.0 / 2000.0, 1e-15); /* 1/(20 r) of the pole at -100 */
    ck_assert_double_eq_tol(stop, ceil(log(1000.0) / dt) * dt, 1e-12);
}
END_TEST

static Suite *timeresp_suite(void)
{
    Suite *s = suite_create("timeresp");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_lsim_siso_scipy);
    tcase_add_test(tc, test_lsim_mimo_scipy);
    tcase_add_test(tc, test_step_impulse_siso_scipy);
    tcase_add_test(tc, test_step_impulse_mimo_scipy);
    tcase_add_test(tc, test_first_order_closed_form);
    tcase_add_test(tc, test_second_order_closed_form);
    tcase_add_test(tc, test_lsim_restart_from_x_final);
    tcase_add_test(tc, test_siso_fast_path_matches_general);
    tcase_add_test(tc, test_static_gain);
    tcase_add_test(tc, test_errors);
    tcase_add_test(tc, test_cancel);
    tcase_add_test(tc, test_time_auto_rule);
    tcase_add_test(tc, test_time_auto_ignores_cancelled_mode);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(timeresp_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
