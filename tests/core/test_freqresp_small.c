/* Tests of the small-model paths of core/freqresp.c: the in-place balancing (n <= 16), the
 * plan without a Hessenberg reduction (n <= 2), the single-input elimination and the
 * written-out order-2 one. References independent of that code: closed forms evaluated in
 * long double, exact rational evaluations of known transfer functions (fixture
 * freqresp_small.txt from tests/fixtures/gen/gen_freqresp_small.py), dense complex LU solves
 * (LAPACKE_zgesv), and realizations scaled so badly that the response is lost without
 * balancing. */
#include <check.h>
#include <complex.h>
#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "core/freqresp.h"
#include "core/model.h"
#include "tests/core/util_rng.h"
#include "tests/fixture.h"

/* Uniform doubles in [-1, 1) from a fixed seed (tests/core/util_rng.h). */
static uint64_t rng_state = 0x9E3779B97F4A7C15ULL;
static double rng_uniform(void)
{
    return util_rng_uniform(&rng_state);
}

static double rel_err(double complex got, long double complex ref)
{
    return (double)(cabsl((long double complex)got - ref) / cabsl(ref));
}

/* Horner's rule in long double complex, c in descending powers. */
static long double complex horner_l(const double *c, int nc, long double complex s)
{
    long double complex v = 0.0L;
    for (int k = 0; k < nc; k++)
        v = v * s + c[k];
    return v;
}

/* The realization T^-1 A T, T^-1 B, C T of sys with T = diag(2^e[i]) (exact in binary: the
 * transfer function is unchanged to the last bit), in place. */
static void scale_by_powers_of_two(core_ss *sys, const int *e)
{
    int n = sys->n;
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            sys->A[i * n + j] = ldexp(sys->A[i * n + j], e[j] - e[i]);
        for (int j = 0; j < sys->m; j++)
            sys->B[i * sys->m + j] = ldexp(sys->B[i * sys->m + j], -e[i]);
        for (int k = 0; k < sys->p; k++)
            sys->C[k * n + i] = ldexp(sys->C[k * n + i], e[i]);
    }
}

/* The request of the homework, {"tf": {"num": [4], "den": [1, 0.7, 4]}} on 200 log-spaced
 * points of [0.1, 10] rad/s, through core_tf_to_ss as the service does. Expected (closed form,
 * evaluated in long double): H(jw) = 4 / (4 - w^2 + 0.7 jw) to 4 eps relative (a 2 x 2 solve
 * of a well-conditioned system: a few roundings); |H| = 4 / |4 - w^2 + 0.7 jw| and the phase
 * -atan2(0.7 w, 4 - w^2), which stays in (-180, 0) and needs no unwrapping, to 1e-12 degrees.
 * Off the axis, H(s) = 4 / (s^2 + 0.7 s + 4) at s = -0.35 + jw and at s = 1 + 2j. */
START_TEST(test_homework_second_order)
{
    double num[1] = {4.0}, den[3] = {1.0, 0.7, 4.0};
    core_tf tf = {.nnum = 1, .nden = 3, .num = num, .den = den};
    core_ss sys;
    ck_assert_int_eq(core_tf_to_ss(&tf, &sys), CORE_OK);
    enum { NW = 200 };
    double w[NW], mag[NW], db[NW], ph[NW];
    double complex H[NW];
    size_t bad = 99;
    core_grid_log(log10(0.1), log10(10.0), NW, w);
    ck_assert_int_eq(core_freqresp(&sys, w, NW, H, &bad, NULL), CORE_OK);
    ck_assert_uint_eq(bad, 0);
    ck_assert_int_eq(core_bode(&sys, w, NW, H, mag, db, ph), CORE_OK);
    for (int k = 0; k < NW; k++) {
        long double wk = w[k];
        long double complex d = 4.0L - wk * wk + 0.7L * wk * I;
        long double complex ref = 4.0L / d;
        ck_assert_msg(rel_err(H[k], ref) <= 4 * DBL_EPSILON, "w=%g: error %g", w[k],
                      rel_err(H[k], ref));
        double m_ref = (double)(4.0L / cabsl(d));
        ck_assert_double_eq_tol(mag[k] / m_ref, 1.0, 8 * DBL_EPSILON);
        ck_assert_double_eq_tol(db[k], 20.0 * log10(m_ref), 1e-13);
        double ph_ref = (double)(-atan2l(0.7L * wk, 4.0L - wk * wk) * 180.0L / M_PI);
        ck_assert_double_eq_tol(ph[k], ph_ref, 1e-12);
    }
    core_freqresp_plan *plan = NULL;
    ck_assert_int_eq(core_freqresp_plan_new(&sys, &plan), CORE_OK);
    for (int k = 0; k < NW; k += 7) {
        double complex s = -0.35 + I * w[k], h;
        ck_assert_int_eq(core_freqresp_eval(plan, s, &h), CORE_OK);
        long double complex sl = s;
        long double complex ref = 4.0L / (sl * sl + 0.7L * sl + 4.0L);
        ck_assert_msg(rel_err(h, ref) <= 8 * DBL_EPSILON, "s=%g%+gj", creal(s), cimag(s));
    }
    double complex h;
    ck_assert_int_eq(core_freqresp_eval(plan, 1.0 + 2.0 * I, &h), CORE_OK);
    /* 4 / ((1 + 2j)^2 + 0.7 (1 + 2j) + 4) = 4 / (1.7 + 5.4j) */
    ck_assert(rel_err(h, 4.0L / (1.7L + 5.4L * I)) <= 8 * DBL_EPSILON);
    core_freqresp_plan_free(plan);
    core_ss_free(&sys);
}
END_TEST

/* Dense 2 x 2 single-input models (not companion forms, D != 0), stable by Gershgorin (A = R -
 * (max row sum of |R| + 0.1) I, so sI - A is well conditioned on the axis), some under a
 * diagonal similarity by powers of two up to 2^+-40. Expected (closed form, the adjugate in
 * long double): H(s) = d + c x with x = adj(sI - A) b / det(sI - A), to 1e-13 relative to
 * |d| + |c_0 x_0| + |c_1 x_1| (where the terms cancel, the rounding of each is what a backward
 * stable solve bounds), at 30 frequencies and at 10 points off the axis. */
START_TEST(test_order2_dense_vs_adjugate)
{
    double w[30];
    core_grid_log(-2.0, 3.0, 30, w);
    for (int t = 0; t < 200; t++) {
        core_ss sys;
        ck_assert_int_eq(core_ss_init(&sys, 2, 1, 1), CORE_OK);
        double shift = 0.0;
        for (int i = 0; i < 2; i++) {
            double row = 0.0;
            for (int j = 0; j < 2; j++) {
                sys.A[i * 2 + j] = 3.0 * rng_uniform();
                row += fabs(sys.A[i * 2 + j]);
            }
            shift = fmax(shift, row);
        }
        sys.A[0] -= shift + 0.1;
        sys.A[3] -= shift + 0.1;
        sys.B[0] = rng_uniform();
        sys.B[1] = rng_uniform();
        sys.C[0] = rng_uniform();
        sys.C[1] = rng_uniform();
        sys.D[0] = t % 2 ? rng_uniform() : 0.0;
        /* the adjugate of the unscaled model: the scaled one has the same response */
        const long double a00 = sys.A[0], a01 = sys.A[1], a10 = sys.A[2], a11 = sys.A[3];
        const long double b0 = sys.B[0], b1 = sys.B[1], c0 = sys.C[0], c1 = sys.C[1];
        const long double d = sys.D[0];
        if (t % 4 >= 2) {
            int e[2] = {(int)(40.0 * rng_uniform()), (int)(40.0 * rng_uniform())};
            scale_by_powers_of_two(&sys, e);
        }
        double complex H[30];
        size_t bad = 99;
        ck_assert_int_eq(core_freqresp(&sys, w, 30, H, &bad, NULL), CORE_OK);
        ck_assert_uint_eq(bad, 0);
        core_freqresp_plan *plan = NULL;
        ck_assert_int_eq(core_freqresp_plan_new(&sys, &plan), CORE_OK);
        for (int k = 0; k < 40; k++) {
            double complex s = k < 30 ? I * w[k] : 2.0 * rng_uniform() + 5.0 * I * rng_uniform();
            double complex got = H[k < 30 ? k : 0];
            if (k >= 30)
                ck_assert_int_eq(core_freqresp_eval(plan, s, &got), CORE_OK);
            long double complex sl = s;
            long double complex det = (sl - a00) * (sl - a11) - a01 * a10;
            long double complex x0 = (sl - a11) * b0 + a01 * b1;
            long double complex x1 = a10 * b0 + (sl - a00) * b1;
            long double complex part = (c0 * x0 + c1 * x1) / det, ref = d + part;
            double err = (double)cabsl((long double complex)got - ref);
            double scale =
                (double)(fabsl(d) + (fabsl(c0) * cabsl(x0) + fabsl(c1) * cabsl(x1)) / cabsl(det));
            ck_assert_msg(err <= 1e-13 * scale, "t=%d s=%g%+gj: error %g of %g", t, creal(s),
                          cimag(s), err, scale);
        }
        core_freqresp_plan_free(plan);
        core_ss_free(&sys);
    }
}
END_TEST

/* Expected (closed form): 1/(s^2 + 2 zeta s + 1) with zeta = 1e-6 has H(j) = 1/(2e-6 j) =
 * -500000j; near w = 1 the system is close to singular (condition ~ 1/zeta), so the bound is
 * 1e-9 relative, and no point is flagged as a pole. A = [[0, 2], [-2, 0]] (not a companion
 * form; poles +-2j, H = c adj(sI - A) b / (s^2 + 4)) is singular at s = 2j: CORE_ESINGULAR and
 * INFINITY from the plan, one non-finite point of a grid through w = 2, and elsewhere its
 * closed form: b = (1, 0), c = (0, 1) gives H(s) = -2 / (s^2 + 4). */
START_TEST(test_order2_resonance_and_pole)
{
    double num[1] = {1.0}, den[3] = {1.0, 2e-6, 1.0};
    core_tf tf = {.nnum = 1, .nden = 3, .num = num, .den = den};
    core_ss sys;
    ck_assert_int_eq(core_tf_to_ss(&tf, &sys), CORE_OK);
    double w[5] = {0.999, 0.999999, 1.0, 1.000001, 1.001};
    double complex H[5];
    size_t bad = 99;
    ck_assert_int_eq(core_freqresp(&sys, w, 5, H, &bad, NULL), CORE_OK);
    ck_assert_uint_eq(bad, 0);
    for (int k = 0; k < 5; k++) {
        long double wk = w[k];
        long double complex ref = 1.0L / (1.0L - wk * wk + 2e-6L * wk * I);
        ck_assert_msg(rel_err(H[k], ref) <= 1e-9, "w=%.9g: error %g", w[k],
                      rel_err(H[k], ref));
    }
    ck_assert_double_eq_tol(cimag(H[2]), -5e5, 5e5 * 1e-9);
    core_ss_free(&sys);

    ck_assert_int_eq(core_ss_init(&sys, 2, 1, 1), CORE_OK);
    sys.A[1] = 2.0;
    sys.A[2] = -2.0;
    sys.B[0] = 1.0;
    sys.C[1] = 1.0;
    core_freqresp_plan *plan = NULL;
    ck_assert_int_eq(core_freqresp_plan_new(&sys, &plan), CORE_OK);
    double complex h = 0.0;
    ck_assert_int_eq(core_freqresp_eval(plan, 2.0 * I, &h), CORE_ESINGULAR);
    ck_assert(isinf(creal(h)));
    core_freqresp_plan_free(plan);
    double w2[3] = {1.0, 2.0, 3.0};
    ck_assert_int_eq(core_freqresp(&sys, w2, 3, H, &bad, NULL), CORE_OK);
    ck_assert_uint_eq(bad, 1);
    ck_assert(isinf(creal(H[1])));
    ck_assert_double_eq_tol(creal(H[0]), -2.0 / 3.0, 1e-15);
    ck_assert_double_eq_tol(creal(H[2]), 2.0 / 5.0, 1e-15);
    core_ss_free(&sys);
}
END_TEST

/* 1/((s+1)(s+100)) in companion form under T = diag(2^60, 1): A = [[-101, -100 2^-60],
 * [2^60, 0]]. Unbalanced, the largest row sum of A is 2^60, so the pivot threshold
 * eps (|s| + ||A||) is about 256, while the second pivot of the elimination is
 * den(jw) / 2^60 < 1e-10: every frequency would be flagged as a pole (the test checks this
 * premise). Balanced, the model is the original one. Expected (closed form, long double):
 * 1/(100 - w^2 + 101 jw) to 4 eps relative, no point flagged, w from 0.01 to 10^4. */
START_TEST(test_order2_badly_scaled)
{
    double num[1] = {1.0}, den[3] = {1.0, 101.0, 100.0};
    core_tf tf = {.nnum = 1, .nden = 3, .num = num, .den = den};
    core_ss sys;
    ck_assert_int_eq(core_tf_to_ss(&tf, &sys), CORE_OK);
    const int e[2] = {60, 0};
    scale_by_powers_of_two(&sys, e);
    enum { NW = 61 };
    double w[NW];
    double complex H[NW];
    size_t bad = 99;
    core_grid_log(-2.0, 4.0, NW, w);
    double rows = fmax(fabs(sys.A[0]) + fabs(sys.A[1]), fabs(sys.A[2]) + fabs(sys.A[3]));
    ck_assert_int_eq(core_freqresp(&sys, w, NW, H, &bad, NULL), CORE_OK);
    ck_assert_uint_eq(bad, 0);
    for (int k = 0; k < NW; k++) {
        long double wk = w[k];
        long double complex d = 100.0L - wk * wk + 101.0L * wk * I;
        ck_assert(DBL_EPSILON * (w[k] + rows) > 1e3 * (double)(cabsl(d) / 0x1p60L));
        ck_assert_msg(rel_err(H[k], 1.0L / d) <= 4 * DBL_EPSILON, "w=%g: error %g", w[k],
                      rel_err(H[k], 1.0L / d));
    }
    core_ss_free(&sys);
}
END_TEST

/* What the Hessenberg path gives without balancing: dgehrd/dormhr on A as it is, then a dense
 * LU solve of (jwI - H) x = Q^T b (SISO). */
static double complex unbalanced_response(const core_ss *sys, double w)
{
    enum { NMAX = 8 };
    int n = sys->n;
    double a[NMAX * NMAX], b[NMAX], c[NMAX], tau[NMAX];
    lapack_complex_double M[NMAX * NMAX], x[NMAX];
    lapack_int piv[NMAX];
    ck_assert(n <= NMAX);
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            a[j * n + i] = sys->A[i * n + j];
        b[i] = sys->B[i];
        c[i] = sys->C[i];
    }
    ck_assert_int_eq(LAPACKE_dgehrd(LAPACK_COL_MAJOR, n, 1, n, a, n, tau), 0);
    ck_assert_int_eq(LAPACKE_dormhr(LAPACK_COL_MAJOR, 'L', 'T', n, 1, 1, n, a, n, tau, b, n), 0);
    ck_assert_int_eq(LAPACKE_dormhr(LAPACK_COL_MAJOR, 'R', 'N', 1, n, 1, n, a, n, tau, c, 1), 0);
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            M[j * n + i] = (i == j ? I * w : 0.0) - (j >= i - 1 ? a[j * n + i] : 0.0);
        x[i] = b[i];
    }
    ck_assert_int_eq(LAPACKE_zgesv(LAPACK_COL_MAJOR, n, 1, M, n, piv, x, n), 0);
    double complex h = sys->D[0];
    for (int i = 0; i < n; i++)
        h += c[i] * x[i];
    return h;
}

/* 1/((s+1)(s+10)(s+100)) = 1/(s^3 + 111 s^2 + 1110 s + 1000) in observer form (A's first
 * column -111, -1110, -1000, ones above the diagonal, b = e_3, c = e_1) under
 * T = diag(2^30, 1, 2^-30), on 50 frequencies from 0.01 to 10^4. Expected: without balancing
 * (unbalanced_response) the Householder reduction mixes entries of sizes 2^+-60 and the
 * response is wrong in its fourth digit (the test requires an error above 1e-6, which shows the
 * case is one where balancing matters); core_freqresp matches the closed form 1/den(jw)
 * (long double Horner) to 1e-12 relative, the bound of this suite for small models. */
START_TEST(test_order3_needs_balancing)
{
    core_ss sys;
    ck_assert_int_eq(core_ss_init(&sys, 3, 1, 1), CORE_OK);
    const double den[4] = {1.0, 111.0, 1110.0, 1000.0};
    for (int i = 0; i < 3; i++)
        sys.A[i * 3] = -den[i + 1];
    sys.A[1] = 1.0;
    sys.A[5] = 1.0;
    sys.B[2] = 1.0;
    sys.C[0] = 1.0;
    const int e[3] = {30, 0, -30};
    scale_by_powers_of_two(&sys, e);
    enum { NW = 50 };
    double w[NW];
    double complex H[NW];
    size_t bad = 99;
    core_grid_log(-2.0, 4.0, NW, w);
    ck_assert_int_eq(core_freqresp(&sys, w, NW, H, &bad, NULL), CORE_OK);
    ck_assert_uint_eq(bad, 0);
    double worst_unbalanced = 0.0;
    for (int k = 0; k < NW; k++) {
        long double complex ref = 1.0L / horner_l(den, 4, (long double)w[k] * I);
        worst_unbalanced = fmax(worst_unbalanced, rel_err(unbalanced_response(&sys, w[k]), ref));
        ck_assert_msg(rel_err(H[k], ref) <= 1e-12, "w=%g: error %g", w[k], rel_err(H[k], ref));
    }
    ck_assert_msg(worst_unbalanced > 1e-6, "unbalanced error only %g", worst_unbalanced);
    core_ss_free(&sys);
}
END_TEST

/* Expected (fixture freqresp_small.txt: exact rational evaluation, rounded to double, of the
 * known responses of companion and observer realizations of orders 1..8, some under
 * similarities by powers of two up to 2^+-60; see gen_freqresp_small.py): agreement to 1e-12
 * relative to |D| + |H - D| (D and the strictly proper part cancel near a zero close to the
 * axis), with a floor of 1e-6 max |H| of the model (far down a roll-off the absolute error of
 * a backward stable solve is what is bounded), and no point flagged. */
START_TEST(test_small_models_vs_exact)
{
    size_t count = 0, pos = 0;
    double *v = fixture_numbers("freqresp_small.txt", &count);
    int models = (int)v[pos++];
    ck_assert_int_ge(models, 30);
    for (int t = 0; t < models; t++) {
        core_ss sys;
        int n = (int)v[pos++];
        ck_assert_int_eq(core_ss_init(&sys, n, 1, 1), CORE_OK);
        for (int k = 0; k < n * n; k++)
            sys.A[k] = v[pos++];
        for (int k = 0; k < n; k++)
            sys.B[k] = v[pos++];
        for (int k = 0; k < n; k++)
            sys.C[k] = v[pos++];
        sys.D[0] = v[pos++];
        size_t nw = (size_t)v[pos++];
        const double *w = v + pos;
        pos += nw;
        const double *ref = v + pos;
        pos += 2 * nw;
        ck_assert(pos <= count);
        double complex *H = malloc(nw * sizeof *H);
        ck_assert_ptr_nonnull(H);
        size_t bad = 99;
        ck_assert_int_eq(core_freqresp(&sys, w, nw, H, &bad, NULL), CORE_OK);
        ck_assert_uint_eq(bad, 0);
        double top = 0.0;
        for (size_t k = 0; k < nw; k++)
            top = fmax(top, hypot(ref[2 * k], ref[2 * k + 1]));
        for (size_t k = 0; k < nw; k++) {
            double complex r = CMPLX(ref[2 * k], ref[2 * k + 1]);
            double err = cabs(H[k] - r);
            double scale = fabs(sys.D[0]) + cabs(r - sys.D[0]);
            ck_assert_msg(err <= 1e-12 * fmax(scale, 1e-6 * top),
                          "model %d (n=%d) w=%g: error %g of %g", t, n, w[k], err, cabs(r));
        }
        free(H);
        core_ss_free(&sys);
    }
    ck_assert_uint_eq(pos, count);
    free(v);
}
END_TEST

/* Independent reference: C (jwI - A)^-1 B + D by a dense complex LU (LAPACKE_zgesv), SISO. */
static double complex dense_siso(const core_ss *sys, double w)
{
    int n = sys->n;
    lapack_complex_double *M = malloc((size_t)n * n * sizeof *M);
    lapack_complex_double *x = malloc((size_t)n * sizeof *x);
    lapack_int *piv = malloc((size_t)n * sizeof *piv);
    ck_assert(M != NULL && x != NULL && piv != NULL);
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            M[i * n + j] = (i == j ? I * w : 0.0) - sys->A[i * n + j];
        x[i] = sys->B[i];
    }
    ck_assert_int_eq(LAPACKE_zgesv(LAPACK_ROW_MAJOR, n, 1, M, n, piv, x, 1), 0);
    double complex h = sys->D[0];
    for (int i = 0; i < n; i++)
        h += sys->C[i] * x[i];
    free(M);
    free(x);
    free(piv);
    return h;
}

/* Random stable single-input models of orders 1..34 (the in-place balancing up to 16, LAPACK's
 * reduction called directly up to 32, through LAPACKE above), half of them under similarities
 * by powers of two up to 2^+-20. Expected: agreement with a dense zgesv solve of the unscaled
 * model (the same transfer function) to 1e-9 relative, the bound of test_freqresp.c's
 * random_vs_dense (both backward stable solves of well-conditioned systems). */
START_TEST(test_siso_orders_vs_dense)
{
    double w[25];
    core_grid_log(-2.0, 3.0, 25, w);
    for (int n = 1; n <= 34; n++) {
        for (int scaled = 0; scaled < 2; scaled++) {
            core_ss sys, orig;
            ck_assert_int_eq(core_ss_init(&sys, n, 1, 1), CORE_OK);
            double shift = 0.0;
            for (int i = 0; i < n; i++) {
                double row = 0.0;
                for (int j = 0; j < n; j++) {
                    sys.A[i * n + j] = 3.0 * rng_uniform();
                    row += fabs(sys.A[i * n + j]);
                }
                shift = fmax(shift, row);
            }
            for (int i = 0; i < n; i++) {
                sys.A[i * n + i] -= shift + 0.1;
                sys.B[i] = rng_uniform();
                sys.C[i] = rng_uniform();
            }
            sys.D[0] = rng_uniform();
            ck_assert_int_eq(core_ss_copy(&orig, &sys), CORE_OK);
            if (scaled) {
                int e[34];
                for (int i = 0; i < n; i++)
                    e[i] = (int)(20.0 * rng_uniform());
                scale_by_powers_of_two(&sys, e);
            }
            double complex H[25];
            size_t bad = 99;
            ck_assert_int_eq(core_freqresp(&sys, w, 25, H, &bad, NULL), CORE_OK);
            ck_assert_uint_eq(bad, 0);
            for (int k = 0; k < 25; k++) {
                double complex ref = dense_siso(&orig, w[k]);
                ck_assert_msg(cabs(H[k] - ref) <= 1e-9 * cabs(ref), "n=%d scaled=%d w=%g", n,
                              scaled, w[k]);
            }
            core_ss_free(&orig);
            core_ss_free(&sys);
        }
    }
}
END_TEST

static Suite *freqresp_small_suite(void)
{
    Suite *s = suite_create("freqresp_small");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_homework_second_order);
    tcase_add_test(tc, test_order2_dense_vs_adjugate);
    tcase_add_test(tc, test_order2_resonance_and_pole);
    tcase_add_test(tc, test_order2_badly_scaled);
    tcase_add_test(tc, test_order3_needs_balancing);
    tcase_add_test(tc, test_small_models_vs_exact);
    tcase_add_test(tc, test_siso_orders_vs_dense);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(freqresp_small_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
