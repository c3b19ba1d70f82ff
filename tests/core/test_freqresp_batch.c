/* Tests of the batch path of core_freqresp (core/freqresp_batch.h): for single-input models it
 * evaluates 2 (SSE2) or 4 (AVX2) frequencies at once, one per vector lane. The expected value
 * of every test here is the scalar elimination's: core_freqresp_eval called frequency by
 * frequency on a plan of the same model. The batch path is a re-arrangement of the same
 * floating-point operations (the same operands, the same order, per lane), so its output must
 * be equal bit for bit, NaN payloads and signed zeros included (compared with memcmp), with
 * the same count of frequencies that hit a pole; anything else is a defect. Each available
 * width (1, 2, 4) is forced through core/freqresp_internal.h. Accuracy against independent
 * references is tested in test_freqresp.c and test_freqresp_small.c. */
#include <check.h>
#include <complex.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/freqresp.h"
#include "core/freqresp_internal.h"
#include "core/model.h"
#include "tests/core/util_rng.h"

/* Uniform doubles in [-1, 1) from a fixed seed (tests/core/util_rng.h). */
static uint64_t rng_state = 0x7A5F3C1D2E4B6987ULL;
static double rng_uniform(void)
{
    return util_rng_uniform(&rng_state);
}

/* The widths this build and CPU offer, from core_freqresp_force_width itself (1 always). */
static int widths(int *out)
{
    int count = 0;
    for (int w = 1; w <= 4; w++)
        if (core_freqresp_force_width(w) == CORE_OK)
            out[count++] = w;
    ck_assert_int_eq(core_freqresp_force_width(0), CORE_OK);
    return count;
}

/* The expected response: core_freqresp_eval per frequency on its own plan, channel-major
 * H[c * nw + k] as core_freqresp lays it out; returns the number of singular frequencies. */
static size_t scalar_reference(const core_ss *sys, const double *w, size_t nw,
                               double complex *H)
{
    core_freqresp_plan *plan = NULL;
    size_t pm = (size_t)sys->p * (size_t)sys->m, bad = 0;
    double complex *point = malloc(pm * sizeof *point);
    ck_assert_ptr_nonnull(point);
    ck_assert_int_eq(core_freqresp_plan_new(sys, &plan), CORE_OK);
    for (size_t k = 0; k < nw; k++) {
        if (core_freqresp_eval(plan, CMPLX(0.0, w[k]), point) != CORE_OK)
            bad++;
        for (size_t c = 0; c < pm; c++)
            H[c * nw + k] = point[c];
    }
    core_freqresp_plan_free(plan);
    free(point);
    return bad;
}

/* core_freqresp at every available width against scalar_reference, bit for bit; returns the
 * reference's count of singular frequencies (for tests that need some). */
static size_t check_all_widths(const core_ss *sys, const double *w, size_t nw, const char *what)
{
    size_t pm = (size_t)sys->p * (size_t)sys->m;
    size_t count = pm * (nw > 0 ? nw : 1);
    double complex *ref = malloc(count * sizeof *ref), *got = malloc(count * sizeof *got);
    ck_assert(ref != NULL && got != NULL);
    memset(ref, 0xA5, count * sizeof *ref);
    size_t ref_bad = scalar_reference(sys, w, nw, ref);
    int ws[4], nws = widths(ws);
    for (int i = 0; i < nws; i++) {
        ck_assert_int_eq(core_freqresp_force_width(ws[i]), CORE_OK);
        memset(got, 0x5A, count * sizeof *got);
        size_t bad = 12345;
        ck_assert_int_eq(core_freqresp(sys, w, nw, got, &bad, NULL), CORE_OK);
        ck_assert_msg(bad == ref_bad, "%s width %d: %zu singular, scalar %zu", what, ws[i],
                      bad, ref_bad);
        for (size_t c = 0; c < pm * nw; c++)
            ck_assert_msg(memcmp(&got[c], &ref[c], sizeof got[c]) == 0,
                          "%s width %d: channel %zu frequency %zu (w = %a): %a%+aj, scalar "
                          "%a%+aj", what, ws[i], c / nw, c % nw, w[c % nw], creal(got[c]),
                          cimag(got[c]), creal(ref[c]), cimag(ref[c]));
    }
    ck_assert_int_eq(core_freqresp_force_width(0), CORE_OK);
    free(ref);
    free(got);
    return ref_bad;
}

/* A random single-input model: A = 3 R - shift I with R uniform in [-1, 1) (stable by
 * Gershgorin when shift exceeds the largest row sum; shift = 0 leaves poles on both sides),
 * B, C, D uniform, then A, B, C scaled by as, bs, cs. */
static void random_model(core_ss *sys, int n, int p, int stable, double as, double bs,
                         double cs)
{
    ck_assert_int_eq(core_ss_init(sys, n, 1, p), CORE_OK);
    double shift = 0.0;
    for (int i = 0; i < n; i++) {
        double row = 0.0;
        for (int j = 0; j < n; j++) {
            sys->A[i * n + j] = 3.0 * rng_uniform();
            row += fabs(sys->A[i * n + j]);
        }
        shift = fmax(shift, row);
    }
    for (int i = 0; i < n; i++)
        sys->A[i * n + i] -= stable ? shift + 0.1 : 0.0;
    for (int k = 0; k < n * n; k++)
        sys->A[k] *= as;
    for (int k = 0; k < n; k++)
        sys->B[k] = bs * rng_uniform();
    for (int k = 0; k < p * n; k++)
        sys->C[k] = cs * rng_uniform();
    for (int k = 0; k < p; k++)
        sys->D[k] = rng_uniform();
}

/* nw frequencies around magnitude scale: log-uniform over 10^-3..10^3 times scale with random
 * signs (neighbouring lanes far apart, so that their pivots differ), every seventh point on a
 * sorted log grid (neighbours close, so that they agree), zero (both signs) at a few places. */
static void random_grid(double *w, size_t nw, double scale)
{
    for (size_t k = 0; k < nw; k++) {
        double e = 3.0 * rng_uniform();
        w[k] = scale * pow(10.0, e) * (rng_uniform() < 0.0 ? -1.0 : 1.0);
        if (k % 7 == 3)
            w[k] = scale * pow(10.0, -3.0 + 6.0 * (double)k / (double)nw);
    }
    if (nw > 0)
        w[0] = 0.0;
    if (nw > 5)
        w[5] = -0.0;
    if (nw > 100)
        w[nw - 2] = 0.0;
}

/* Random models of every order asked for (1, 2 (the written-out order-2 path), 3, 5, 8, 17,
 * 40, 100), one and three outputs, stable and not, on grids whose lengths are not multiples
 * of the widths (the tail goes through the scalar loop). Expected: the scalar elimination's
 * bits (see the file comment). */
START_TEST(test_random_models_bitwise)
{
    static const int orders[] = {1, 2, 3, 5, 8, 17, 40, 100};
    static const size_t lengths[] = {1, 2, 3, 5, 199, 200, 1001};
    double *w = malloc(1001 * sizeof *w);
    ck_assert_ptr_nonnull(w);
    for (size_t o = 0; o < sizeof orders / sizeof orders[0]; o++) {
        for (int p = 1; p <= 3; p += 2) {
            for (int stable = 0; stable < 2; stable++) {
                int n = orders[o];
                core_ss sys;
                random_model(&sys, n, p, stable, 1.0, 1.0, 1.0);
                for (size_t l = 0; l < sizeof lengths / sizeof lengths[0]; l++) {
                    char what[64];
                    snprintf(what, sizeof what, "n=%d p=%d stable=%d nw=%zu", n, p, stable,
                             lengths[l]);
                    random_grid(w, lengths[l], 3.0 * n);
                    check_all_widths(&sys, w, lengths[l], what);
                }
                core_ss_free(&sys);
            }
        }
    }
    free(w);
}
END_TEST

/* Entries of A, B, C near 1e150 and 1e-150 (and 1e160 / 1e-160, where the squared moduli of
 * the pivots overflow or underflow and the outputs include infinities, zeros and NaNs), with
 * frequencies at the scale of A. Expected: the scalar elimination's bits. */
START_TEST(test_extreme_scales_bitwise)
{
    static const double scales[] = {1e150, 1e-150, 1e160, 1e-160};
    static const int orders[] = {1, 2, 3, 8, 40};
    double w[203];
    for (size_t s = 0; s < sizeof scales / sizeof scales[0]; s++) {
        for (size_t o = 0; o < sizeof orders / sizeof orders[0]; o++) {
            for (int p = 1; p <= 3; p += 2) {
                double sc = scales[s];
                int n = orders[o];
                char what[80];
                core_ss sys;
                /* A scaled (poles at sc), and separately B and C scaled (outputs at sc^2) */
                random_model(&sys, n, p, 1, sc, 1.0, 1.0);
                random_grid(w, 203, sc * 3.0 * n);
                snprintf(what, sizeof what, "A*%g n=%d p=%d", sc, n, p);
                check_all_widths(&sys, w, 203, what);
                core_ss_free(&sys);
                random_model(&sys, n, p, 0, 1.0, sc, sc);
                random_grid(w, 203, 3.0 * n);
                snprintf(what, sizeof what, "B,C*%g n=%d p=%d", sc, n, p);
                check_all_widths(&sys, w, 203, what);
                core_ss_free(&sys);
            }
        }
    }
}
END_TEST

/* An undamped mode: A has the eigenvalues +-2j (the oscillator x1' = x2, x2' = -4 x1), alone
 * and with a stable upper triangular block feeding it (A stays upper Hessenberg, so the
 * reduction changes nothing and the balancing only scales by powers of two), one and three
 * outputs. At w = +-2 the elimination meets an exact zero pivot (closed form: sI - A =
 * [[s, -c], [4/c, s]] for a power of two c at s = 2j leaves -c - (2j c/4) 2j = 0 with one
 * pivot, 2j - ((4/c) / 2j) (-c) = 0 with the other), so those frequencies are singular:
 * INFINITY in every channel, counted in nonfinite. The grid
 * puts +-2 in every lane position of a group, next to regular points. Expected: the scalar
 * elimination's bits and count, and at least one singular frequency (the closed form). */
START_TEST(test_pole_on_axis_bitwise)
{
    for (int n = 2; n <= 5; n += 3) {
        for (int p = 1; p <= 3; p += 2) {
            core_ss sys;
            ck_assert_int_eq(core_ss_init(&sys, n, 1, p), CORE_OK);
            memset(sys.A, 0, (size_t)n * n * sizeof *sys.A);
            sys.A[0 * n + 1] = 1.0;
            sys.A[1 * n + 0] = -4.0;
            for (int i = 2; i < n; i++) { /* stable states feeding the oscillator */
                sys.A[i * n + i] = -1.0 - i;
                sys.A[0 * n + i] = 0.5;
                sys.A[1 * n + i] = -0.75;
                if (i > 2)
                    sys.A[(i - 1) * n + i] = 0.25;
            }
            for (int i = 0; i < n; i++)
                sys.B[i] = 1.0 + i;
            for (int k = 0; k < p * n; k++)
                sys.C[k] = 1.0 + (k % 3);
            for (int k = 0; k < p; k++)
                sys.D[k] = 0.5 * k;
            double w[23];
            for (int k = 0; k < 23; k++)
                w[k] = k % 3 == 0 ? 2.0 : k % 3 == 1 ? 1.0 + 0.1 * k : -2.0;
            char what[40];
            snprintf(what, sizeof what, "oscillator n=%d p=%d", n, p);
            size_t bad = check_all_widths(&sys, w, 23, what);
            ck_assert_msg(bad > 0, "%s: no singular frequency", what);
            core_ss_free(&sys);
        }
    }
}
END_TEST

/* Non-finite frequencies (inf, -inf, NaN) among finite ones, alone and next to each other in
 * a group. Expected: the scalar elimination's bits (whatever NaN or infinity it gives) and
 * count. */
START_TEST(test_nonfinite_frequencies_bitwise)
{
    static const int orders[] = {1, 2, 3, 17};
    double w[37];
    for (size_t o = 0; o < sizeof orders / sizeof orders[0]; o++) {
        for (int p = 1; p <= 3; p += 2) {
            core_ss sys;
            random_model(&sys, orders[o], p, 1, 1.0, 1.0, 1.0);
            random_grid(w, 37, 3.0 * orders[o]);
            w[4] = INFINITY;
            w[9] = -INFINITY;
            w[10] = NAN;
            w[11] = INFINITY;
            w[20] = NAN;
            w[21] = NAN;
            w[22] = -NAN;
            w[23] = NAN;
            char what[40];
            snprintf(what, sizeof what, "nonfinite n=%d p=%d", orders[o], p);
            check_all_widths(&sys, w, 37, what);
            core_ss_free(&sys);
        }
    }
}
END_TEST

/* A value from {0, -0, 1, -1, 0.5, -2}, half of the draws a zero of either sign. */
static double sparse_value(void)
{
    static const double values[] = {0.0, -0.0, 0.0, -0.0, 0.0, -0.0, 1.0, -1.0, 0.5, -2.0};
    double u = 0.5 * (rng_uniform() + 1.0);
    return values[(int)(u * 10.0) % 10];
}

/* Models whose entries are mostly exact zeros of both signs (and small powers of two), on
 * grids with zero frequencies: the products with the zero imaginary parts of H's entries, and
 * the signs of zero results, are where a re-arranged elimination would first differ.
 * Expected: the scalar elimination's bits and count. */
START_TEST(test_signed_zeros_bitwise)
{
    static const int orders[] = {1, 2, 3, 5, 8};
    double w[41];
    for (int rep = 0; rep < 400; rep++) {
        for (size_t o = 0; o < sizeof orders / sizeof orders[0]; o++) {
            int n = orders[o], p = rep % 2 == 0 ? 1 : 3;
            core_ss sys;
            ck_assert_int_eq(core_ss_init(&sys, n, 1, p), CORE_OK);
            for (int k = 0; k < n * n; k++)
                sys.A[k] = sparse_value();
            for (int k = 0; k < n; k++)
                sys.B[k] = sparse_value();
            for (int k = 0; k < p * n; k++)
                sys.C[k] = sparse_value();
            for (int k = 0; k < p; k++)
                sys.D[k] = sparse_value();
            for (int k = 0; k < 41; k++)
                w[k] = k % 3 == 0 ? (k % 2 ? -0.0 : 0.0) : sparse_value() * (1 + k % 4);
            char what[40];
            snprintf(what, sizeof what, "sparse rep=%d n=%d p=%d", rep, n, p);
            check_all_widths(&sys, w, 41, what);
            core_ss_free(&sys);
        }
    }
}
END_TEST

struct poll_log {
    int calls, cancel_at;
    double progress[8];
};

static int record_poll(void *user, double progress)
{
    struct poll_log *log = user;
    if (log->calls < 8)
        log->progress[log->calls] = progress;
    log->calls++;
    return log->calls == log->cancel_at;
}

/* The cancellation poll at every width: over 5000 frequencies core_freqresp polls before
 * frequencies 1023, 2047, 3071 and 4095 with progress k / 5000 (the scalar loop's schedule,
 * exact quotients), and stops with CORE_ECANCELED at the poll that asks (the third here);
 * without cancellation it polls four times and returns CORE_OK. */
START_TEST(test_poll_schedule)
{
    enum { NW = 5000 };
    double *w = malloc(NW * sizeof *w);
    double complex *H = malloc(NW * sizeof *H);
    ck_assert(w != NULL && H != NULL);
    core_ss sys;
    random_model(&sys, 5, 1, 1, 1.0, 1.0, 1.0);
    core_grid_log(-2.0, 2.0, NW, w);
    int ws[4], nws = widths(ws);
    for (int i = 0; i < nws; i++) {
        ck_assert_int_eq(core_freqresp_force_width(ws[i]), CORE_OK);
        struct poll_log log = {.calls = 0, .cancel_at = 3};
        core_ctl ctl = {.poll = record_poll, .user = &log};
        ck_assert_int_eq(core_freqresp(&sys, w, NW, H, NULL, &ctl), CORE_ECANCELED);
        ck_assert_int_eq(log.calls, 3);
        log = (struct poll_log){.calls = 0, .cancel_at = 0};
        ck_assert_int_eq(core_freqresp(&sys, w, NW, H, NULL, &ctl), CORE_OK);
        ck_assert_int_eq(log.calls, 4);
        for (int c = 0; c < 4; c++)
            ck_assert_double_eq(log.progress[c], (double)(1024 * c + 1023) / (double)NW);
    }
    ck_assert_int_eq(core_freqresp_force_width(0), CORE_OK);
    core_ss_free(&sys);
    free(w);
    free(H);
}
END_TEST

/* The width hook refuses what it cannot give: 3 is no width; 2 and 4 exist only on x86-64
 * (4 only where the CPU has AVX2, as __builtin_cpu_supports reports); 0 and 1 always. */
START_TEST(test_force_width_contract)
{
    ck_assert_int_eq(core_freqresp_force_width(3), CORE_EINVAL);
    ck_assert_int_eq(core_freqresp_force_width(8), CORE_EINVAL);
    ck_assert_int_eq(core_freqresp_force_width(-1), CORE_EINVAL);
    ck_assert_int_eq(core_freqresp_force_width(1), CORE_OK);
#if defined(__x86_64__) && defined(__GNUC__)
    ck_assert_int_eq(core_freqresp_force_width(2), CORE_OK);
    __builtin_cpu_init();
    ck_assert_int_eq(core_freqresp_force_width(4),
                     __builtin_cpu_supports("avx2") ? CORE_OK : CORE_EINVAL);
    if (!__builtin_cpu_supports("avx2"))
        fprintf(stderr, "freqresp_batch: no AVX2 on this CPU, width 4 not tested\n");
#else
    ck_assert_int_eq(core_freqresp_force_width(2), CORE_EINVAL);
#endif
    ck_assert_int_eq(core_freqresp_force_width(0), CORE_OK);
}
END_TEST

static Suite *freqresp_batch_suite(void)
{
    Suite *s = suite_create("freqresp_batch");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_random_models_bitwise);
    tcase_add_test(tc, test_extreme_scales_bitwise);
    tcase_add_test(tc, test_pole_on_axis_bitwise);
    tcase_add_test(tc, test_nonfinite_frequencies_bitwise);
    tcase_add_test(tc, test_signed_zeros_bitwise);
    tcase_add_test(tc, test_poll_schedule);
    tcase_add_test(tc, test_force_width_contract);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(freqresp_batch_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
