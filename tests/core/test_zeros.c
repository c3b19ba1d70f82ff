/* Tests of core/zeros.c (relative degree and transmission zeros of one channel) against
 * closed forms: the roots and leading coefficients of the numerators written below. */
#include <check.h>
#include <complex.h>
#include <math.h>
#include <stdlib.h>

#include "core/model.h"
#include "core/zeros.h"
#include "tests/core/util_ccf.h"

#define TF(sys, NUM, DEN)                                                                     \
    util_ccf_ss((double[])NUM, (int)(sizeof((double[])NUM) / sizeof(double)), (double[])DEN,      \
          (int)(sizeof((double[])DEN) / sizeof(double)), (sys))
#define P(...) {__VA_ARGS__}

/* Expected (the numerator over the monic denominator, in closed form): (s^2+5s+6)/(s+1)^3 has
 * r = 1 and lead 1; 1/(s+1)^3 r = 3, lead 1; 5 (s+0.5)/(s+1)^4 r = 3, lead 5; (s^2+1)/(s^2+s+1)
 * has d = 1: r = 0, lead 1. In controllable canonical form every Markov parameter of these is
 * computed exactly (small integers), so the leads compare exactly. */
START_TEST(test_reldeg_siso)
{
    static const struct {
        double num[3], den[5];
        int nnum, nden, r;
        double lead;
    } cases[] = {
        {{1.0, 5.0, 6.0}, {1.0, 3.0, 3.0, 1.0}, 3, 4, 1, 1.0},
        {{1.0}, {1.0, 3.0, 3.0, 1.0}, 1, 4, 3, 1.0},
        {{5.0, 2.5}, {1.0, 4.0, 6.0, 4.0, 1.0}, 2, 5, 3, 5.0},
        {{1.0, 0.0, 1.0}, {1.0, 1.0, 1.0}, 3, 3, 0, 1.0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        core_ss sys;
        int r = -2;
        double lead = NAN;
        util_ccf_ss(cases[i].num, cases[i].nnum, cases[i].den, cases[i].nden, &sys);
        ck_assert_int_eq(core_zeros_reldeg(&sys, 0, 0, &r, &lead), CORE_OK);
        ck_assert_msg(r == cases[i].r && lead == cases[i].lead, "case %zu: r %d, lead %.17g",
                      i, r, lead);
        core_ss_free(&sys);
    }
}
END_TEST

/* Expected: A = diag(-1, -2), b = [0.1 + 0.2; 0.3], c = [1, -1] is 0.3/(s+1) - 0.3/(s+2) =
 * 0.3/((s+1)(s+2)) in exact arithmetic: r = 2, lead 0.3. In doubles h_1 = c b is 2^-54
 * (0.1 + 0.2 rounds up), far below the rounding bound 1e3 * 3 eps |c| |b| = 8e-13, and must
 * count as zero (else r = 1, and a spurious zero of modulus about 5e15). An identically zero
 * channel (c = 0) gives r = -1, lead 0, and no zeros. */
START_TEST(test_reldeg_rounding_and_zero_channel)
{
    core_ss sys;
    ck_assert_int_eq(core_ss_init(&sys, 2, 1, 1), CORE_OK);
    sys.A[0] = -1.0;
    sys.A[3] = -2.0;
    sys.B[0] = 0.1 + 0.2;
    sys.B[1] = 0.3;
    sys.C[0] = 1.0;
    sys.C[1] = -1.0;
    int r = -2;
    double lead = NAN;
    ck_assert_int_eq(core_zeros_reldeg(&sys, 0, 0, &r, &lead), CORE_OK);
    ck_assert_int_eq(r, 2);
    ck_assert_double_eq_tol(lead, 0.3, 1e-15);
    double complex z[2];
    int nz = -1;
    ck_assert_int_eq(core_zeros(&sys, 0, 0, z, &nz), CORE_OK);
    ck_assert_int_eq(nz, 0);

    sys.C[0] = 0.0;
    sys.C[1] = 0.0;
    ck_assert_int_eq(core_zeros_reldeg(&sys, 0, 0, &r, &lead), CORE_OK);
    ck_assert_int_eq(r, -1);
    ck_assert(lead == 0.0);
    nz = -1;
    ck_assert_int_eq(core_zeros(&sys, 0, 0, z, &nz), CORE_OK);
    ck_assert_int_eq(nz, 0);
    ck_assert_int_eq(core_zeros(&sys, 1, 0, z, &nz), CORE_EINVAL);
    ck_assert_int_eq(core_zeros(&sys, 0, -1, z, &nz), CORE_EINVAL);
    core_ss_free(&sys);
}
END_TEST

static int compare_re(const void *pa, const void *pb)
{
    double a = creal(*(const double complex *)pa), b = creal(*(const double complex *)pb);
    return (a > b) - (a < b);
}

/* Expected (roots of the numerators): (s^2+5s+6)/(s+1)^3 -> -3, -2; 1/(s+1)^3 -> none
 * (relative degree 3, where dggev's infinite eigenvalues are least accurate);
 * (s-1)/(s^2+2s+2) -> +1; (s^2+1)/(s^2+s+1) -> +-j; 5 (s+0.5)/(s+1)^4 -> -0.5. */
START_TEST(test_zeros_siso)
{
    double complex z[8];
    int nz = -1;
    core_ss sys;
    TF(&sys, P(1.0, 5.0, 6.0), P(1.0, 3.0, 3.0, 1.0));
    ck_assert_int_eq(core_zeros(&sys, 0, 0, z, &nz), CORE_OK);
    ck_assert_int_eq(nz, 2);
    qsort(z, 2, sizeof z[0], compare_re);
    ck_assert(cabs(z[0] + 3.0) < 1e-10 && cabs(z[1] + 2.0) < 1e-10);
    core_ss_free(&sys);

    TF(&sys, P(1.0), P(1.0, 3.0, 3.0, 1.0));
    ck_assert_int_eq(core_zeros(&sys, 0, 0, z, &nz), CORE_OK);
    ck_assert_int_eq(nz, 0);
    core_ss_free(&sys);

    TF(&sys, P(1.0, -1.0), P(1.0, 2.0, 2.0));
    ck_assert_int_eq(core_zeros(&sys, 0, 0, z, &nz), CORE_OK);
    ck_assert_int_eq(nz, 1);
    ck_assert(cabs(z[0] - 1.0) < 1e-12);
    core_ss_free(&sys);

    TF(&sys, P(1.0, 0.0, 1.0), P(1.0, 1.0, 1.0));
    ck_assert_int_eq(core_zeros(&sys, 0, 0, z, &nz), CORE_OK);
    ck_assert_int_eq(nz, 2);
    ck_assert(fabs(creal(z[0])) < 1e-12 && fabs(fabs(cimag(z[0])) - 1.0) < 1e-12);
    ck_assert(cabs(z[1] - conj(z[0])) < 1e-12);
    core_ss_free(&sys);

    TF(&sys, P(5.0, 2.5), P(1.0, 4.0, 6.0, 4.0, 1.0));
    ck_assert_int_eq(core_zeros(&sys, 0, 0, z, &nz), CORE_OK);
    ck_assert_int_eq(nz, 1);
    ck_assert(cabs(z[0] + 0.5) < 1e-9);
    core_ss_free(&sys);
}
END_TEST

/* Expected: A = diag(-1, -2, -3, -4), input 0 drives states 0 and 1, output 0 sums all four:
 * the channel is 1/(s+1) + 1/(s+2) = (2s+3)/((s+1)(s+2)), and the uncontrollable modes -3, -4
 * are input-decoupling zeros of the pencil: zeros {-4, -3, -1.5}. Channel (1, 1) (input 1
 * drives state 3, output 1 reads state 3, d = 1) is 1 + 1/(s+4) = (s+5)/(s+4) with the three
 * other modes decoupled: zeros {-5, -3, -2, -1}. */
START_TEST(test_zeros_mimo_nonminimal)
{
    core_ss sys;
    ck_assert_int_eq(core_ss_init(&sys, 4, 2, 2), CORE_OK);
    for (int k = 0; k < 4; k++) {
        sys.A[k * 4 + k] = -(k + 1.0);
        sys.C[k] = 1.0;
    }
    sys.B[0 * 2 + 0] = 1.0;
    sys.B[1 * 2 + 0] = 1.0;
    sys.B[3 * 2 + 1] = 1.0;
    sys.C[4 + 3] = 1.0;
    sys.D[3] = 1.0;
    double complex z[4];
    int nz = 0;
    ck_assert_int_eq(core_zeros(&sys, 0, 0, z, &nz), CORE_OK);
    ck_assert_int_eq(nz, 3);
    qsort(z, 3, sizeof z[0], compare_re);
    ck_assert(cabs(z[0] + 4.0) < 1e-10 && cabs(z[1] + 3.0) < 1e-10 && cabs(z[2] + 1.5) < 1e-10);
    ck_assert_int_eq(core_zeros(&sys, 1, 1, z, &nz), CORE_OK);
    ck_assert_int_eq(nz, 4);
    qsort(z, 4, sizeof z[0], compare_re);
    for (int k = 0; k < 4; k++)
        ck_assert_msg(cabs(z[k] - (k == 0 ? -5.0 : k - 4.0)) < 1e-10, "zero %d: %g%+gi", k,
                      creal(z[k]), cimag(z[k]));
    core_ss_free(&sys);
}
END_TEST

static Suite *zeros_suite(void)
{
    Suite *s = suite_create("zeros");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_reldeg_siso);
    tcase_add_test(tc, test_reldeg_rounding_and_zero_channel);
    tcase_add_test(tc, test_zeros_siso);
    tcase_add_test(tc, test_zeros_mimo_nonminimal);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(zeros_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
