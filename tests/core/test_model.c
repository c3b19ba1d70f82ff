/* Tests of the model conversions (core/convert.c) and interconnections
 * (core/interconnect.c). References: scipy.signal tf2ss / ss2tf / zpk2tf / tf2zpk and
 * numpy.poly stored as fixtures by tests/fixtures/gen/gen_model.py; closed-form transfer
 * functions; and frequency responses computed here independently of core, by a dense complex
 * solve of (sI - A) X = B (LAPACKE_zgesv) and, for MIMO interconnections, by the matrix
 * algebra of the transfer matrices at each s. */
#include <check.h>
#include <complex.h>
#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/model.h"
#include "core/poly.h"
#include "tests/fixture.h"

/* Frequency points away from every pole and zero used below. */
static const double complex test_points[] = {0.01, 0.3 * I, 1.0 + 2.0 * I, -0.7 + 0.1 * I,
                                             5.0 * I, 40.0 - 3.0 * I};
#define NPOINTS ((int)(sizeof test_points / sizeof test_points[0]))

/* ---- helpers independent of the code under test ------------------------------------------ */

/* G = C (sI - A)^-1 B + D (p x m, row-major) by a dense complex LU solve. */
static void ss_response(const core_ss *ss, double complex s, double complex *G)
{
    int n = ss->n, m = ss->m, p = ss->p;
    for (int k = 0; k < p * m; k++)
        G[k] = ss->D[k];
    if (n == 0)
        return;
    double complex *M = malloc((size_t)(n * n) * sizeof *M);
    double complex *X = malloc((size_t)(n * m) * sizeof *X);
    lapack_int *ipiv = malloc((size_t)n * sizeof *ipiv);
    ck_assert(M != NULL && X != NULL && ipiv != NULL);
    for (int r = 0; r < n; r++)
        for (int c = 0; c < n; c++)
            M[r * n + c] = (r == c ? s : 0.0) - ss->A[r * n + c];
    for (int k = 0; k < n * m; k++)
        X[k] = ss->B[k];
    lapack_int info = LAPACKE_zgesv(LAPACK_ROW_MAJOR, n, m, M, n, ipiv, X, m);
    ck_assert_int_eq(info, 0);
    for (int i = 0; i < p; i++)
        for (int j = 0; j < m; j++)
            for (int k = 0; k < n; k++)
                G[i * m + j] += ss->C[i * n + k] * X[k * m + j];
    free(M);
    free(X);
    free(ipiv);
}

/* |got - want| <= rel * max(1, |want|) for every entry. */
static void assert_close_c(const double complex *got, const double complex *want, int count,
                           double rel, const char *what)
{
    for (int k = 0; k < count; k++)
        ck_assert_msg(cabs(got[k] - want[k]) <= rel * fmax(1.0, cabs(want[k])),
                      "%s[%d]: got %.17g%+.17gi want %.17g%+.17gi", what, k, creal(got[k]),
                      cimag(got[k]), creal(want[k]), cimag(want[k]));
}

/* SISO response of ss at s against a closed-form value. */
static void assert_siso_response(const core_ss *ss, double complex s, double complex want,
                                 double rel)
{
    ck_assert_int_eq(ss->m, 1);
    ck_assert_int_eq(ss->p, 1);
    double complex g;
    ss_response(ss, s, &g);
    assert_close_c(&g, &want, 1, rel, "G(s)");
}

/* Reads a fixture that starts with its record count: returns its numbers (caller frees) with
 * *count of them, *records the record count (failing the test unless it is at least min)
 * and *at the index just past it. */
static double *read_records(const char *name, int min, size_t *count, size_t *at, int *records)
{
    double *v = fixture_numbers(name, count);
    ck_assert_uint_ge(*count, 1);
    *records = (int)v[0];
    *at = 1;
    ck_assert_int_ge(*records, min);
    return v;
}

/* The real vector at v[*at], stored as its length then its entries: returns it with the
 * length in *len and moves *at past it. */
static const double *take_vector(const double *v, size_t *at, int *len)
{
    const double *x = v + *at + 1;
    *len = (int)v[*at];
    *at += 1 + (size_t)*len;
    return x;
}

/* The complex vector at v[*at], stored as its length then (re, im) pairs, copied into out
 * (room for max). Returns the length and moves *at past it. */
static int take_complex(const double *v, size_t *at, double complex *out, int max)
{
    int len = (int)v[(*at)++];
    ck_assert_int_le(len, max);
    for (int k = 0; k < len; k++, *at += 2)
        out[k] = CMPLX(v[*at], v[*at + 1]);
    return len;
}

static core_tf make_tf(const double *num, int nnum, const double *den, int nden)
{
    core_tf tf = {.nnum = nnum, .nden = nden, .num = (double *)num, .den = (double *)den};
    return tf;
}

/* A state-space model from row-major arrays (n may be 0: A, B, C ignored). */
static void make_ss(core_ss *ss, int n, int m, int p, const double *A, const double *B,
                    const double *C, const double *D)
{
    ck_assert_int_eq(core_ss_init(ss, n, m, p), CORE_OK);
    if (n > 0) {
        memcpy(ss->A, A, (size_t)(n * n) * sizeof *A);
        memcpy(ss->B, B, (size_t)(n * m) * sizeof *B);
        memcpy(ss->C, C, (size_t)(p * n) * sizeof *C);
    }
    memcpy(ss->D, D, (size_t)(p * m) * sizeof *D);
}

static void tf_ss(const double *num, int nnum, const double *den, int nden, core_ss *out)
{
    core_tf tf = make_tf(num, nnum, den, nden);
    ck_assert_int_eq(core_tf_to_ss(&tf, out), CORE_OK);
}

static double max_abs(const double *v, int n)
{
    double s = 0.0;
    for (int k = 0; k < n; k++)
        s = fmax(s, fabs(v[k]));
    return s;
}

/* Matches computed roots to reference roots as multisets (nearest unused). */
static void assert_same_roots(const double complex *got, const double complex *want, int n,
                              double rel)
{
    int used[32] = {0};
    ck_assert_int_le(n, 32);
    for (int i = 0; i < n; i++) {
        int best = -1;
        double dist = INFINITY;
        for (int j = 0; j < n; j++)
            if (!used[j] && cabs(got[j] - want[i]) < dist) {
                dist = cabs(got[j] - want[i]);
                best = j;
            }
        ck_assert_int_ge(best, 0);
        ck_assert_double_le(dist, rel * fmax(1.0, cabs(want[i])));
        used[best] = 1;
    }
}

/* ---- tf -> ss ------------------------------------------------------------------------------ */

/* Expected: A, B, C, D of scipy.signal.tf2ss for each stored tf (model_tf2ss.txt). The
 * algorithm is the same sequence of divisions and products, so the match is to rounding. */
START_TEST(tf_to_ss_matches_scipy)
{
    size_t count, at;
    int records;
    double *v = read_records("model_tf2ss.txt", 5, &count, &at, &records);
    for (int r = 0; r < records; r++) {
        int nnum, nden;
        const double *num = take_vector(v, &at, &nnum);
        const double *den = take_vector(v, &at, &nden);
        int n = (int)v[at++];
        const double *A = v + at, *B = A + n * n, *C = B + n, *D = C + n;
        at += (size_t)(n * n + 2 * n + 1);
        core_ss ss;
        tf_ss(num, nnum, den, nden, &ss);
        ck_assert_int_eq(ss.n, n);
        ck_assert_int_eq(ss.m, 1);
        ck_assert_int_eq(ss.p, 1);
        double tol = 4 * DBL_EPSILON;
        for (int k = 0; k < n * n; k++)
            ck_assert_double_eq_tol(ss.A[k], A[k], tol * fmax(1.0, fabs(A[k])));
        for (int k = 0; k < n; k++) {
            ck_assert_double_eq_tol(ss.B[k], B[k], tol);
            ck_assert_double_eq_tol(ss.C[k], C[k], tol * fmax(1.0, fabs(C[k])));
        }
        ck_assert_double_eq_tol(ss.D[0], D[0], tol * fmax(1.0, fabs(D[0])));
        ck_assert_ptr_null(ss.input_names);
        ck_assert_ptr_null(ss.state_names);
        core_ss_free(&ss);
    }
    ck_assert_uint_eq(at, count);
    free(v);
}
END_TEST

/* Closed forms. 0 s^2 + 0 s + 1 over 0 s^2 + s + 1 is 1/(s+1): one state, A = -1, B = 1,
 * C = 1, D = 0. The constants 3/2 and (0 s + 2)/(0 s + 4) are static gains 1.5 and 0.5 with
 * no state. 0/(s+1) has one state and C = 0. */
START_TEST(tf_to_ss_closed_form)
{
    core_ss ss;
    const double num1[] = {0.0, 0.0, 1.0}, den1[] = {0.0, 1.0, 1.0};
    tf_ss(num1, 3, den1, 3, &ss);
    ck_assert_int_eq(ss.n, 1);
    ck_assert_double_eq(ss.A[0], -1.0);
    ck_assert_double_eq(ss.B[0], 1.0);
    ck_assert_double_eq(ss.C[0], 1.0);
    ck_assert_double_eq(ss.D[0], 0.0);
    core_ss_free(&ss);

    const double num2[] = {3.0}, den2[] = {2.0};
    tf_ss(num2, 1, den2, 1, &ss);
    ck_assert_int_eq(ss.n, 0);
    ck_assert_ptr_null(ss.A);
    ck_assert_double_eq(ss.D[0], 1.5);
    core_ss_free(&ss);

    const double num3[] = {0.0, 2.0}, den3[] = {0.0, 4.0};
    tf_ss(num3, 2, den3, 2, &ss);
    ck_assert_int_eq(ss.n, 0);
    ck_assert_double_eq(ss.D[0], 0.5);
    core_ss_free(&ss);

    const double num4[] = {0.0}, den4[] = {1.0, 1.0};
    tf_ss(num4, 1, den4, 2, &ss);
    ck_assert_int_eq(ss.n, 1);
    ck_assert_double_eq(ss.C[0], 0.0);
    ck_assert_double_eq(ss.D[0], 0.0);
    core_ss_free(&ss);
}
END_TEST

/* The realization reproduces the tf: (2 s^2 + 3 s + 1) / (2 s^3 + 8 s^2 + 10 s + 4) and
 * (s^2 - 1) / (0.5 s^2 + s + 3), evaluated directly, at every test point. */
START_TEST(tf_to_ss_frequency_response)
{
    core_ss ss;
    const double num[] = {2.0, 3.0, 1.0}, den[] = {2.0, 8.0, 10.0, 4.0};
    tf_ss(num, 3, den, 4, &ss);
    for (int k = 0; k < NPOINTS; k++) {
        double complex s = test_points[k];
        double complex want = (2 * s * s + 3 * s + 1) / (2 * s * s * s + 8 * s * s + 10 * s + 4);
        assert_siso_response(&ss, s, want, 1e-13);
    }
    core_ss_free(&ss);

    const double num2[] = {1.0, 0.0, -1.0}, den2[] = {0.5, 1.0, 3.0};
    tf_ss(num2, 3, den2, 3, &ss);
    for (int k = 0; k < NPOINTS; k++) {
        double complex s = test_points[k];
        assert_siso_response(&ss, s, (s * s - 1) / (0.5 * s * s + s + 3), 1e-13);
    }
    core_ss_free(&ss);
}
END_TEST

/* Errors: s^2 / (s + 1) is improper (CORE_EIMPROPER) even with leading zeros on den; an
 * all-zero or empty den and a NaN coefficient are CORE_EINVAL. Leading zeros are stripped
 * before the degree test, so (0 s^3 + 0 s^2 + s + 1) / (s + 2) is proper. */
START_TEST(tf_to_ss_errors)
{
    core_ss ss;
    const double imp_num[] = {1.0, 0.0, 0.0}, imp_den[] = {0.0, 1.0, 1.0};
    core_tf tf = make_tf(imp_num, 3, imp_den, 3);
    ck_assert_int_eq(core_tf_to_ss(&tf, &ss), CORE_EIMPROPER);
    const double zero_den[] = {0.0, 0.0};
    tf = make_tf(imp_num, 1, zero_den, 2);
    ck_assert_int_eq(core_tf_to_ss(&tf, &ss), CORE_EINVAL);
    tf = make_tf(imp_num, 1, zero_den, 0);
    ck_assert_int_eq(core_tf_to_ss(&tf, &ss), CORE_EINVAL);
    const double nan_den[] = {1.0, NAN};
    tf = make_tf(imp_num, 1, nan_den, 2);
    ck_assert_int_eq(core_tf_to_ss(&tf, &ss), CORE_EINVAL);
    const double lz_num[] = {0.0, 0.0, 1.0, 1.0}, lz_den[] = {1.0, 2.0};
    tf = make_tf(lz_num, 4, lz_den, 2);
    ck_assert_int_eq(core_tf_to_ss(&tf, &ss), CORE_OK);
    ck_assert_int_eq(ss.n, 1);
    for (int k = 0; k < NPOINTS; k++) /* (s + 1) / (s + 2) */
        assert_siso_response(&ss, test_points[k], (test_points[k] + 1) / (test_points[k] + 2),
                             1e-14);
    core_ss_free(&ss);
}
END_TEST

/* ---- ss -> tf ------------------------------------------------------------------------------ */

/* Expected: scipy.signal.ss2tf num and den of every channel of six random MIMO systems
 * (n = 1..6, up to 3 inputs and outputs) and numpy.poly(A) (model_ss2tf.txt), each
 * coefficient within 1e-9 of the largest reference coefficient of its polynomial. Also
 * checks, independently of scipy, that num(s)/den(s) equals the dense-solve response. */
START_TEST(ss_to_tf_matches_scipy)
{
    size_t count, at;
    int records;
    double *v = read_records("model_ss2tf.txt", 6, &count, &at, &records);
    int max_n = 0;
    for (int r = 0; r < records; r++) {
        int n = (int)v[at], m = (int)v[at + 1], p = (int)v[at + 2];
        at += 3;
        const double *A = v + at, *B = A + n * n, *C = B + n * m, *D = C + p * n;
        at += (size_t)(n * n + n * m + p * n + p * m);
        core_ss ss;
        make_ss(&ss, n, m, p, A, B, C, D);
        max_n = n > max_n ? n : max_n;

        double cp[8];
        ck_assert_int_le(n, 7);
        ck_assert_int_eq(core_ss_charpoly(&ss, cp), CORE_OK);
        double scale = max_abs(v + at, n + 1);
        for (int k = 0; k <= n; k++)
            ck_assert_double_eq_tol(cp[k], v[at + (size_t)k], 1e-9 * scale);
        at += (size_t)n + 1;

        double complex G[9 * NPOINTS];
        for (int q = 0; q < NPOINTS; q++)
            ss_response(&ss, test_points[q], G + q * p * m);
        for (int i = 0; i < p; i++)
            for (int j = 0; j < m; j++) {
                const double *num = v + at, *den = num + n + 1;
                at += (size_t)(2 * (n + 1));
                core_tf tf;
                ck_assert_int_eq(core_ss_to_tf(&ss, i, j, &tf), CORE_OK);
                ck_assert_int_eq(tf.nnum, n + 1);
                ck_assert_int_eq(tf.nden, n + 1);
                double ns = max_abs(num, n + 1), ds = max_abs(den, n + 1);
                for (int k = 0; k <= n; k++) {
                    ck_assert_double_eq_tol(tf.num[k], num[k], 1e-9 * ns);
                    ck_assert_double_eq_tol(tf.den[k], den[k], 1e-9 * ds);
                }
                for (int q = 0; q < NPOINTS; q++) {
                    double complex s = test_points[q];
                    double complex g = core_poly_eval(tf.num, tf.nnum, s)
                                       / core_poly_eval(tf.den, tf.nden, s);
                    assert_close_c(&g, &G[q * p * m + i * m + j], 1, 1e-8, "ss2tf");
                }
                core_tf_free(&tf);
            }
        core_ss_free(&ss);
    }
    ck_assert_int_eq(max_n, 6);
    ck_assert_uint_eq(at, count);
    free(v);
}
END_TEST

/* A static gain [[1, 2], [3, 4]] (n = 0): channel (1, 0) is num = [3], den = [1]; indices out
 * of range are CORE_EINVAL. */
START_TEST(ss_to_tf_static_and_errors)
{
    const double K[] = {1.0, 2.0, 3.0, 4.0};
    core_ss ss;
    ck_assert_int_eq(core_ss_from_gain(&ss, K, 2, 2), CORE_OK);
    core_tf tf;
    ck_assert_int_eq(core_ss_to_tf(&ss, 1, 0, &tf), CORE_OK);
    ck_assert_int_eq(tf.nnum, 1);
    ck_assert_int_eq(tf.nden, 1);
    ck_assert_double_eq(tf.num[0], 3.0);
    ck_assert_double_eq(tf.den[0], 1.0);
    core_tf_free(&tf);
    ck_assert_int_eq(core_ss_to_tf(&ss, 2, 0, &tf), CORE_EINVAL);
    ck_assert_int_eq(core_ss_to_tf(&ss, 0, -1, &tf), CORE_EINVAL);
    double cp[1];
    ck_assert_int_eq(core_ss_charpoly(&ss, cp), CORE_OK);
    ck_assert_double_eq(cp[0], 1.0); /* det of a 0 x 0 matrix */
    core_ss_free(&ss);
}
END_TEST

/* Round trip tf -> ss -> tf on (s + 3) / (2 s^2 + 2 s + 4): normalized by den[0] that is
 * (0.5 s + 1.5) / (s^2 + s + 2), i.e. num = [0, 0.5, 1.5], den = [1, 1, 2]. */
START_TEST(tf_ss_tf_round_trip)
{
    const double num[] = {1.0, 3.0}, den[] = {2.0, 2.0, 4.0};
    core_ss ss;
    tf_ss(num, 2, den, 3, &ss);
    core_tf tf;
    ck_assert_int_eq(core_ss_to_tf(&ss, 0, 0, &tf), CORE_OK);
    const double want_num[] = {0.0, 0.5, 1.5}, want_den[] = {1.0, 1.0, 2.0};
    ck_assert_int_eq(tf.nnum, 3);
    for (int k = 0; k < 3; k++) {
        ck_assert_double_eq_tol(tf.num[k], want_num[k], 1e-14);
        ck_assert_double_eq_tol(tf.den[k], want_den[k], 1e-14);
    }
    core_tf_free(&tf);
    core_ss_free(&ss);
}
END_TEST

/* ---- zpk <-> tf ---------------------------------------------------------------------------- */

/* Expected: scipy.signal.zpk2tf of each stored zpk (model_zpk2tf.txt), to 1e-13 relative to the
 * largest coefficient. */
START_TEST(zpk_to_tf_matches_scipy)
{
    size_t count, at;
    int records;
    double *v = read_records("model_zpk2tf.txt", 4, &count, &at, &records);
    for (int r = 0; r < records; r++) {
        double complex z[8], p[8];
        core_zpk zpk = {.z = z, .p = p};
        zpk.nz = take_complex(v, &at, z, 8);
        zpk.np = take_complex(v, &at, p, 8);
        zpk.k = v[at++];
        core_tf tf;
        ck_assert_int_eq(core_zpk_to_tf(&zpk, &tf), CORE_OK);
        ck_assert_int_eq(tf.nnum, zpk.nz + 1);
        ck_assert_int_eq(tf.nden, zpk.np + 1);
        double ns = max_abs(v + at, tf.nnum);
        for (int k = 0; k < tf.nnum; k++)
            ck_assert_double_eq_tol(tf.num[k], v[at + (size_t)k], 1e-13 * ns);
        at += (size_t)tf.nnum;
        double ds = max_abs(v + at, tf.nden);
        for (int k = 0; k < tf.nden; k++)
            ck_assert_double_eq_tol(tf.den[k], v[at + (size_t)k], 1e-13 * ds);
        at += (size_t)tf.nden;
        core_tf_free(&tf);
    }
    ck_assert_uint_eq(at, count);
    free(v);
}
END_TEST

/* Errors: zeros 1+i and 1-0.5i are not conjugates, nor is a lone pole -1+2i (CORE_EINVAL);
 * two zeros over one pole is improper (CORE_EIMPROPER). A pair off by 1e-13 (rounding in a
 * client) is accepted and gives the real polynomial s^2 + 2s + 5 to 1e-12 (closed form of
 * (s + 1 - 2i)(s + 1 + 2i)). */
START_TEST(zpk_to_tf_errors)
{
    core_tf tf;
    double complex z[] = {CMPLX(1.0, 1.0), CMPLX(1.0, -0.5)};
    double complex p[] = {-1.0, -2.0, -3.0};
    core_zpk zpk = {.nz = 2, .np = 3, .z = z, .p = p, .k = 1.0};
    ck_assert_int_eq(core_zpk_to_tf(&zpk, &tf), CORE_EINVAL);

    double complex lone[] = {CMPLX(-1.0, 2.0)};
    core_zpk zpk2 = {.nz = 0, .np = 1, .z = NULL, .p = lone, .k = 1.0};
    ck_assert_int_eq(core_zpk_to_tf(&zpk2, &tf), CORE_EINVAL);

    double complex two[] = {-1.0, -2.0}, one[] = {-3.0};
    core_zpk zpk3 = {.nz = 2, .np = 1, .z = two, .p = one, .k = 1.0};
    ck_assert_int_eq(core_zpk_to_tf(&zpk3, &tf), CORE_EIMPROPER);

    double complex near[] = {CMPLX(-1.0, 2.0), CMPLX(-1.0 + 1e-13, -2.0)};
    core_zpk zpk4 = {.nz = 0, .np = 2, .z = NULL, .p = near, .k = 4.0};
    ck_assert_int_eq(core_zpk_to_tf(&zpk4, &tf), CORE_OK);
    ck_assert_int_eq(tf.nnum, 1);
    ck_assert_double_eq(tf.num[0], 4.0);
    ck_assert_double_eq_tol(tf.den[0], 1.0, 1e-12);
    ck_assert_double_eq_tol(tf.den[1], 2.0, 1e-12);
    ck_assert_double_eq_tol(tf.den[2], 5.0, 1e-12);
    core_tf_free(&tf);

    /* Off by 1e-3 in the imaginary part is not a pair; an imaginary part of 1e-14 on a lone
     * pole is rounding of a real pole -3: den = s + 3. */
    double complex off[] = {CMPLX(-1.0, 2.0), CMPLX(-1.0, -2.001)};
    core_zpk zpk5 = {.nz = 0, .np = 2, .z = NULL, .p = off, .k = 1.0};
    ck_assert_int_eq(core_zpk_to_tf(&zpk5, &tf), CORE_EINVAL);
    double complex almost_real[] = {CMPLX(-3.0, 1e-14)};
    core_zpk zpk6 = {.nz = 0, .np = 1, .z = NULL, .p = almost_real, .k = 1.0};
    ck_assert_int_eq(core_zpk_to_tf(&zpk6, &tf), CORE_OK);
    ck_assert_double_eq(tf.den[0], 1.0);
    ck_assert_double_eq(tf.den[1], 3.0);
    core_tf_free(&tf);
}
END_TEST

/* Expected: scipy.signal.tf2zpk of each stored tf (model_tf2zpk.txt): roots as multisets to
 * 1e-10, gains to 1e-14. */
START_TEST(tf_to_zpk_matches_scipy)
{
    size_t count, at;
    int records;
    double *v = read_records("model_tf2zpk.txt", 3, &count, &at, &records);
    for (int r = 0; r < records; r++) {
        int nnum, nden;
        const double *num = take_vector(v, &at, &nnum);
        const double *den = take_vector(v, &at, &nden);
        double complex z[8], p[8];
        int nz = take_complex(v, &at, z, 8);
        int np = take_complex(v, &at, p, 8);
        double k_want = v[at++];
        core_tf tf = make_tf(num, nnum, den, nden);
        core_zpk zpk;
        ck_assert_int_eq(core_tf_to_zpk(&tf, &zpk), CORE_OK);
        ck_assert_int_eq(zpk.nz, nz);
        ck_assert_int_eq(zpk.np, np);
        assert_same_roots(zpk.z, z, nz, 1e-10);
        assert_same_roots(zpk.p, p, np, 1e-10);
        ck_assert_double_eq_tol(zpk.k, k_want, 1e-14 * fabs(k_want));
        core_zpk_free(&zpk);
    }
    ck_assert_uint_eq(at, count);
    free(v);
}
END_TEST

/* 0 / (s + 1) has gain 0 and no zeros; (0 s^2 + 2 s + 2) / (0 s + 4 s + 8)'s leading zeros are
 * stripped: k = 2/4, z = {-1}, p = {-2}; s^2 / (s + 1) is CORE_EIMPROPER. */
START_TEST(tf_to_zpk_closed_form)
{
    core_zpk zpk;
    const double zero[] = {0.0}, den[] = {1.0, 1.0};
    core_tf tf = make_tf(zero, 1, den, 2);
    ck_assert_int_eq(core_tf_to_zpk(&tf, &zpk), CORE_OK);
    ck_assert_int_eq(zpk.nz, 0);
    ck_assert_int_eq(zpk.np, 1);
    ck_assert_double_eq(zpk.k, 0.0);
    ck_assert(zpk.p[0] == -1.0);
    core_zpk_free(&zpk);

    const double num2[] = {0.0, 2.0, 2.0}, den2[] = {0.0, 4.0, 8.0};
    tf = make_tf(num2, 3, den2, 3);
    ck_assert_int_eq(core_tf_to_zpk(&tf, &zpk), CORE_OK);
    ck_assert_int_eq(zpk.nz, 1);
    ck_assert_int_eq(zpk.np, 1);
    ck_assert_double_eq(zpk.k, 0.5);
    ck_assert_double_eq_tol(creal(zpk.z[0]), -1.0, 1e-15);
    ck_assert_double_eq_tol(creal(zpk.p[0]), -2.0, 1e-15);
    core_zpk_free(&zpk);

    const double imp[] = {1.0, 0.0, 0.0};
    tf = make_tf(imp, 3, den, 2);
    ck_assert_int_eq(core_tf_to_zpk(&tf, &zpk), CORE_EIMPROPER);
}
END_TEST

/* ---- interconnections, SISO closed forms --------------------------------------------------- */

/* 1/(s+1) then 2/(s+3) is 2 / ((s+1)(s+3)). */
START_TEST(series_siso)
{
    core_ss a, b, out;
    const double one[] = {1.0}, two[] = {2.0}, d1[] = {1.0, 1.0}, d3[] = {1.0, 3.0};
    tf_ss(one, 1, d1, 2, &a);
    tf_ss(two, 1, d3, 2, &b);
    ck_assert_int_eq(core_ss_series(&a, &b, &out), CORE_OK);
    ck_assert_int_eq(out.n, 2);
    for (int k = 0; k < NPOINTS; k++) {
        double complex s = test_points[k];
        assert_siso_response(&out, s, 2.0 / ((s + 1) * (s + 3)), 1e-13);
    }
    core_ss_free(&out);
    core_ss_free(&a);
    core_ss_free(&b);
}
END_TEST

/* 1/(s+1) + (s+5)/(s+2) is (s^2 + 7 s + 7) / ((s+1)(s+2)): (s+2) + (s+5)(s+1). */
START_TEST(parallel_siso)
{
    core_ss a, b, out;
    const double n1[] = {1.0}, d1[] = {1.0, 1.0}, n2[] = {1.0, 5.0}, d2[] = {1.0, 2.0};
    tf_ss(n1, 1, d1, 2, &a);
    tf_ss(n2, 2, d2, 2, &b);
    ck_assert_int_eq(core_ss_parallel(&a, &b, &out), CORE_OK);
    ck_assert_int_eq(out.n, 2);
    for (int k = 0; k < NPOINTS; k++) {
        double complex s = test_points[k];
        assert_siso_response(&out, s, (s * s + 7 * s + 7) / ((s + 1) * (s + 2)), 1e-13);
    }
    core_ss_free(&out);
    core_ss_free(&a);
    core_ss_free(&b);
}
END_TEST

/* S1 / (1 - sign S2 S1):
 *  - 1/(s+1) with static gain 2 in the loop, sign -1: 1/(s+3);
 *  - 1/(s+1) with gain 0.5, sign +1: 1/(s+0.5);
 *  - (s+2)/(s+1) with (s+3)/(s+4) back, both with direct feedthrough, sign -1:
 *    (s+2)(s+4) / ((s+1)(s+4) + (s+3)(s+2)) = (s^2 + 6 s + 8) / (2 s^2 + 10 s + 10);
 *  - static gain 2 with static gain 3 in the loop, sign -1: 2 / (1 + 6) = 2/7, no state. */
START_TEST(feedback_siso)
{
    core_ss f, g, out;
    const double one[] = {1.0}, d1[] = {1.0, 1.0};
    tf_ss(one, 1, d1, 2, &f);
    const double k2[] = {2.0}, k05[] = {0.5};
    ck_assert_int_eq(core_ss_from_gain(&g, k2, 1, 1), CORE_OK);
    ck_assert_int_eq(core_ss_feedback(&f, &g, -1.0, &out), CORE_OK);
    ck_assert_int_eq(out.n, 1);
    for (int k = 0; k < NPOINTS; k++)
        assert_siso_response(&out, test_points[k], 1.0 / (test_points[k] + 3), 1e-14);
    core_ss_free(&out);
    core_ss_free(&g);

    ck_assert_int_eq(core_ss_from_gain(&g, k05, 1, 1), CORE_OK);
    ck_assert_int_eq(core_ss_feedback(&f, &g, 1.0, &out), CORE_OK);
    for (int k = 0; k < NPOINTS; k++)
        assert_siso_response(&out, test_points[k], 1.0 / (test_points[k] + 0.5), 1e-14);
    core_ss_free(&out);
    core_ss_free(&g);
    core_ss_free(&f);

    const double nf[] = {1.0, 2.0}, df[] = {1.0, 1.0}, nb[] = {1.0, 3.0}, db[] = {1.0, 4.0};
    tf_ss(nf, 2, df, 2, &f);
    tf_ss(nb, 2, db, 2, &g);
    ck_assert_int_eq(core_ss_feedback(&f, &g, -1.0, &out), CORE_OK);
    ck_assert_int_eq(out.n, 2);
    for (int k = 0; k < NPOINTS; k++) {
        double complex s = test_points[k];
        assert_siso_response(&out, s, (s * s + 6 * s + 8) / (2 * s * s + 10 * s + 10), 1e-13);
    }
    core_ss_free(&out);
    core_ss_free(&g);
    core_ss_free(&f);

    const double k3[] = {3.0};
    ck_assert_int_eq(core_ss_from_gain(&f, k2, 1, 1), CORE_OK);
    ck_assert_int_eq(core_ss_from_gain(&g, k3, 1, 1), CORE_OK);
    ck_assert_int_eq(core_ss_feedback(&f, &g, -1.0, &out), CORE_OK);
    ck_assert_int_eq(out.n, 0);
    ck_assert_double_eq_tol(out.D[0], 2.0 / 7.0, 1e-16);
    core_ss_free(&out);
    core_ss_free(&g);
    core_ss_free(&f);
}
END_TEST

/* ---- interconnections, MIMO against transfer-matrix algebra -------------------------------- */

/* Two fixed non-square systems with direct feedthrough: F has 3 states, 2 inputs, 3 outputs;
 * H has 2 states, 3 inputs, 2 outputs (numbers chosen by hand, poles in the left half plane). */
static void mimo_pair(core_ss *F, core_ss *H)
{
    const double Af[] = {-1.0, 0.5, 0.0, -0.3, -2.0, 1.0, 0.2, 0.0, -0.7};
    const double Bf[] = {1.0, 0.0, 0.5, -1.0, 0.0, 2.0};
    const double Cf[] = {1.0, 0.0, -1.0, 0.3, 2.0, 0.0, 0.0, -0.5, 1.0};
    const double Df[] = {0.1, 0.0, 0.0, -0.2, 0.3, 0.05};
    const double Ah[] = {-3.0, 1.0, -1.0, -0.5};
    const double Bh[] = {0.4, 0.0, -1.0, 1.0, 0.6, 0.2};
    const double Ch[] = {1.0, 1.0, 0.0, -2.0};
    const double Dh[] = {0.2, -0.1, 0.0, 0.0, 0.3, 0.1};
    make_ss(F, 3, 2, 3, Af, Bf, Cf, Df);
    make_ss(H, 2, 3, 2, Ah, Bh, Ch, Dh);
}

/* out (r x c) = X (r x k) Y (k x c), complex. */
static void cmatmul(const double complex *X, const double complex *Y, int r, int k, int c,
                    double complex *out)
{
    for (int i = 0; i < r; i++)
        for (int j = 0; j < c; j++) {
            double complex acc = 0.0;
            for (int l = 0; l < k; l++)
                acc += X[i * k + l] * Y[l * c + j];
            out[i * c + j] = acc;
        }
}

/* Series F then H must respond as H(s) F(s) (2 x 2). Parallel of F with a different 2 -> 3
 * model (F closed around H, 5 states) must respond as the sum of the two responses. */
START_TEST(series_parallel_mimo)
{
    core_ss F, H, out;
    mimo_pair(&F, &H);
    ck_assert_int_eq(core_ss_series(&F, &H, &out), CORE_OK);
    ck_assert_int_eq(out.n, 5);
    ck_assert_int_eq(out.m, 2);
    ck_assert_int_eq(out.p, 2);
    for (int q = 0; q < NPOINTS; q++) {
        double complex Gf[6], Gh[6], want[4], got[4];
        ss_response(&F, test_points[q], Gf);
        ss_response(&H, test_points[q], Gh);
        cmatmul(Gh, Gf, 2, 3, 2, want);
        ss_response(&out, test_points[q], got);
        assert_close_c(got, want, 4, 1e-12, "series");
    }
    core_ss_free(&out);

    core_ss loop;
    ck_assert_int_eq(core_ss_feedback(&F, &H, -1.0, &loop), CORE_OK);
    ck_assert_int_eq(core_ss_parallel(&F, &loop, &out), CORE_OK);
    ck_assert_int_eq(out.n, 8);
    ck_assert_int_eq(out.m, 2);
    ck_assert_int_eq(out.p, 3);
    for (int q = 0; q < NPOINTS; q++) {
        double complex g1[6], g2[6], want[6], got[6];
        ss_response(&F, test_points[q], g1);
        ss_response(&loop, test_points[q], g2);
        for (int k = 0; k < 6; k++)
            want[k] = g1[k] + g2[k];
        ss_response(&out, test_points[q], got);
        assert_close_c(got, want, 6, 1e-12, "parallel");
    }
    core_ss_free(&out);
    core_ss_free(&loop);
    core_ss_free(&F);
    core_ss_free(&H);
}
END_TEST

/* Feedback of F (2 -> 3) with H (3 -> 2) in the loop, both signs: the closed loop must be
 * F(s) (I - sign H(s) F(s))^-1, computed here at each s with zgesv on the 2 x 2 matrix. */
START_TEST(feedback_mimo)
{
    core_ss F, H, out;
    mimo_pair(&F, &H);
    const double signs[] = {-1.0, 1.0};
    for (int t = 0; t < 2; t++) {
        ck_assert_int_eq(core_ss_feedback(&F, &H, signs[t], &out), CORE_OK);
        ck_assert_int_eq(out.n, 5);
        ck_assert_int_eq(out.m, 2);
        ck_assert_int_eq(out.p, 3);
        for (int q = 0; q < NPOINTS; q++) {
            double complex Gf[6], Gh[6], L[4], X[4], want[6], got[6];
            ss_response(&F, test_points[q], Gf);
            ss_response(&H, test_points[q], Gh);
            cmatmul(Gh, Gf, 2, 3, 2, L);
            for (int k = 0; k < 4; k++)
                L[k] = (k % 3 == 0 ? 1.0 : 0.0) - signs[t] * L[k];
            for (int k = 0; k < 4; k++)
                X[k] = k % 3 == 0 ? 1.0 : 0.0;
            lapack_int ipiv[2];
            ck_assert_int_eq(LAPACKE_zgesv(LAPACK_ROW_MAJOR, 2, 2, L, 2, ipiv, X, 2), 0);
            cmatmul(Gf, X, 3, 2, 2, want);
            ss_response(&out, test_points[q], got);
            assert_close_c(got, want, 6, 1e-12, "feedback");
        }
        core_ss_free(&out);
    }
    core_ss_free(&F);
    core_ss_free(&H);
}
END_TEST

/* ---- interconnection errors and names ------------------------------------------------------ */

/* Mismatched sizes are CORE_EINVAL: F (2 -> 3) then F needs 3 inputs; F + H differ in m and
 * p; F with F in the loop needs a 3 -> 2 back path; a sign other than +-1 is rejected. */
START_TEST(interconnect_dimension_errors)
{
    core_ss F, H, out;
    mimo_pair(&F, &H);
    ck_assert_int_eq(core_ss_series(&F, &F, &out), CORE_EINVAL);
    ck_assert_int_eq(core_ss_parallel(&F, &H, &out), CORE_EINVAL);
    ck_assert_int_eq(core_ss_feedback(&F, &F, -1.0, &out), CORE_EINVAL);
    ck_assert_int_eq(core_ss_feedback(&F, &H, 0.5, &out), CORE_EINVAL);
    ck_assert_int_eq(core_ss_select(&F, 3, 0, &out), CORE_EINVAL);
    ck_assert_int_eq(core_ss_select(&F, 0, 2, &out), CORE_EINVAL);
    ck_assert_int_eq(out.n, 0);
    ck_assert_ptr_null(out.D);
    core_ss_free(&F);
    core_ss_free(&H);
}
END_TEST

/* Algebraic loops with no solution. SISO: a unit gain fed back positively on (s+1)/(s+1)'s
 * feedthrough 1 gives 1 - 1*1 = 0. MIMO: Df = I, Db = diag(1, 0), sign +1 gives
 * I - Db Df = diag(0, 1), singular. Both CORE_ESINGULAR. */
START_TEST(feedback_singular_loop)
{
    core_ss f, g, out;
    const double n1[] = {1.0, 2.0}, d1[] = {1.0, 1.0}, one[] = {1.0};
    tf_ss(n1, 2, d1, 2, &f); /* (s+2)/(s+1): D = 1 */
    ck_assert_int_eq(core_ss_from_gain(&g, one, 1, 1), CORE_OK);
    ck_assert_int_eq(core_ss_feedback(&f, &g, 1.0, &out), CORE_ESINGULAR);
    ck_assert_ptr_null(out.A);
    ck_assert_int_eq(core_ss_feedback(&f, &g, -1.0, &out), CORE_OK); /* 1 + 1 is fine */
    core_ss_free(&out);
    core_ss_free(&f);
    core_ss_free(&g);

    const double I2[] = {1.0, 0.0, 0.0, 1.0}, Db[] = {1.0, 0.0, 0.0, 0.0};
    const double A[] = {-1.0, 0.0, 0.0, -2.0};
    make_ss(&f, 2, 2, 2, A, I2, I2, I2);
    make_ss(&g, 0, 2, 2, NULL, NULL, NULL, Db);
    ck_assert_int_eq(core_ss_feedback(&f, &g, 1.0, &out), CORE_ESINGULAR);
    ck_assert_int_eq(core_ss_feedback(&f, &g, -1.0, &out), CORE_OK);
    core_ss_free(&out);
    core_ss_free(&f);
    core_ss_free(&g);
}
END_TEST

/* Names as model.h states: series keeps first's inputs and second's outputs; parallel and
 * feedback those of the first operand; state names are concatenated when both operands name
 * their states (a model without states counts as naming all of them), else NULL. */
START_TEST(interconnect_names)
{
    core_ss a, b, k, out;
    const double one[] = {1.0}, d1[] = {1.0, 1.0}, d2[] = {1.0, 2.0};
    tf_ss(one, 1, d1, 2, &a);
    tf_ss(one, 1, d2, 2, &b);
    ck_assert_int_eq(core_ss_from_gain(&k, one, 1, 1), CORE_OK);
    const char *ai[] = {"elevator"}, *ao[] = {"q"}, *as[] = {"xa"};
    const char *bi[] = {"cmd"}, *bo[] = {"theta"}, *bs[] = {"xb"};
    ck_assert_int_eq(core_ss_set_input_names(&a, ai), CORE_OK);
    ck_assert_int_eq(core_ss_set_output_names(&a, ao), CORE_OK);
    ck_assert_int_eq(core_ss_set_state_names(&a, as), CORE_OK);
    ck_assert_int_eq(core_ss_set_input_names(&b, bi), CORE_OK);
    ck_assert_int_eq(core_ss_set_output_names(&b, bo), CORE_OK);

    char buf[16];
    /* b has no state names: series keeps a's input, b's output, states unnamed. */
    ck_assert_int_eq(core_ss_series(&a, &b, &out), CORE_OK);
    ck_assert_str_eq(core_ss_input_name(&out, 0, buf, sizeof buf), "elevator");
    ck_assert_str_eq(core_ss_output_name(&out, 0, buf, sizeof buf), "theta");
    ck_assert_ptr_null(out.state_names);
    core_ss_free(&out);

    ck_assert_int_eq(core_ss_set_state_names(&b, bs), CORE_OK);
    ck_assert_int_eq(core_ss_parallel(&b, &a, &out), CORE_OK);
    ck_assert_str_eq(core_ss_input_name(&out, 0, buf, sizeof buf), "cmd");
    ck_assert_str_eq(core_ss_output_name(&out, 0, buf, sizeof buf), "theta");
    ck_assert_ptr_nonnull(out.state_names);
    ck_assert_str_eq(out.state_names[0], "xb");
    ck_assert_str_eq(out.state_names[1], "xa");
    core_ss_free(&out);

    /* Feedback with a static gain: a's names, states just a's. */
    ck_assert_int_eq(core_ss_feedback(&a, &k, -1.0, &out), CORE_OK);
    ck_assert_str_eq(core_ss_input_name(&out, 0, buf, sizeof buf), "elevator");
    ck_assert_str_eq(core_ss_output_name(&out, 0, buf, sizeof buf), "q");
    ck_assert_int_eq(out.n, 1);
    ck_assert_ptr_nonnull(out.state_names);
    ck_assert_str_eq(out.state_names[0], "xa");
    core_ss_free(&out);

    /* Unnamed first operand: defaults stay defaults (NULL arrays). */
    ck_assert_int_eq(core_ss_feedback(&k, &a, -1.0, &out), CORE_OK);
    ck_assert_ptr_null(out.input_names);
    ck_assert_ptr_null(out.output_names);
    ck_assert_str_eq(out.state_names[0], "xa");
    core_ss_free(&out);
    core_ss_free(&a);
    core_ss_free(&b);
    core_ss_free(&k);
}
END_TEST

/* select(F, 2, 1): A unchanged, B its column 1, C its row 2, D(2, 1) (read from the arrays in
 * mimo_pair), names those of F's channel: default names "u1" / "y2" or the stored ones. */
START_TEST(select_channel)
{
    core_ss F, H, out;
    mimo_pair(&F, &H);
    ck_assert_int_eq(core_ss_select(&F, 2, 1, &out), CORE_OK);
    ck_assert_int_eq(out.n, 3);
    ck_assert_int_eq(out.m, 1);
    ck_assert_int_eq(out.p, 1);
    for (int k = 0; k < 9; k++)
        ck_assert_double_eq(out.A[k], F.A[k]);
    const double B1[] = {0.0, -1.0, 2.0}, C2[] = {0.0, -0.5, 1.0};
    for (int k = 0; k < 3; k++) {
        ck_assert_double_eq(out.B[k], B1[k]);
        ck_assert_double_eq(out.C[k], C2[k]);
    }
    ck_assert_double_eq(out.D[0], 0.05);
    char buf[16];
    ck_assert_str_eq(core_ss_input_name(&out, 0, buf, sizeof buf), "u1");
    ck_assert_str_eq(core_ss_output_name(&out, 0, buf, sizeof buf), "y2");
    /* and its response is entry (2, 1) of F's */
    for (int q = 0; q < NPOINTS; q++) {
        double complex G[6], g;
        ss_response(&F, test_points[q], G);
        ss_response(&out, test_points[q], &g);
        assert_close_c(&g, &G[2 * 2 + 1], 1, 1e-14, "select");
    }
    core_ss_free(&out);

    const char *in[] = {"aileron", "rudder"}, *st[] = {"p", "r", "phi"};
    ck_assert_int_eq(core_ss_set_input_names(&F, in), CORE_OK);
    ck_assert_int_eq(core_ss_set_state_names(&F, st), CORE_OK);
    ck_assert_int_eq(core_ss_select(&F, 0, 1, &out), CORE_OK);
    ck_assert_str_eq(core_ss_input_name(&out, 0, buf, sizeof buf), "rudder");
    ck_assert_str_eq(core_ss_output_name(&out, 0, buf, sizeof buf), "y0");
    ck_assert_str_eq(out.state_names[2], "phi");
    core_ss_free(&out);
    core_ss_free(&F);
    core_ss_free(&H);
}
END_TEST

/* Unnamed channels are called u<j> and y<i> (core/model.h: "u0.., y0.."), the index in
 * decimal with no padding; a short buffer gets the name truncated and terminated, as
 * snprintf would give it. Expected strings written out by hand from that convention. */
START_TEST(default_channel_names)
{
    core_ss ss;
    char buf[32], tiny[3];
    ck_assert_int_eq(core_ss_init(&ss, 1, 12, 1), CORE_OK);
    ck_assert_str_eq(core_ss_input_name(&ss, 0, buf, sizeof buf), "u0");
    ck_assert_str_eq(core_ss_input_name(&ss, 9, buf, sizeof buf), "u9");
    ck_assert_str_eq(core_ss_input_name(&ss, 10, buf, sizeof buf), "u10");
    ck_assert_str_eq(core_ss_input_name(&ss, 11, buf, sizeof buf), "u11");
    ck_assert_str_eq(core_ss_output_name(&ss, 0, buf, sizeof buf), "y0");
    ck_assert_str_eq(core_ss_input_name(&ss, 11, tiny, sizeof tiny), "u1");
    ck_assert_str_eq(core_ss_output_name(&ss, 0, tiny, 1), "");
    core_ss_free(&ss);
}
END_TEST

static Suite *model_suite(void)
{
    Suite *s = suite_create("model");
    TCase *conv = tcase_create("convert");
    tcase_add_test(conv, tf_to_ss_matches_scipy);
    tcase_add_test(conv, tf_to_ss_closed_form);
    tcase_add_test(conv, tf_to_ss_frequency_response);
    tcase_add_test(conv, tf_to_ss_errors);
    tcase_add_test(conv, ss_to_tf_matches_scipy);
    tcase_add_test(conv, ss_to_tf_static_and_errors);
    tcase_add_test(conv, tf_ss_tf_round_trip);
    tcase_add_test(conv, zpk_to_tf_matches_scipy);
    tcase_add_test(conv, zpk_to_tf_errors);
    tcase_add_test(conv, tf_to_zpk_matches_scipy);
    tcase_add_test(conv, tf_to_zpk_closed_form);
    suite_add_tcase(s, conv);
    TCase *ic = tcase_create("interconnect");
    tcase_add_test(ic, series_siso);
    tcase_add_test(ic, parallel_siso);
    tcase_add_test(ic, feedback_siso);
    tcase_add_test(ic, series_parallel_mimo);
    tcase_add_test(ic, feedback_mimo);
    tcase_add_test(ic, interconnect_dimension_errors);
    tcase_add_test(ic, feedback_singular_loop);
    tcase_add_test(ic, interconnect_names);
    tcase_add_test(ic, select_channel);
    tcase_add_test(ic, default_channel_names);
    suite_add_tcase(s, ic);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(model_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
