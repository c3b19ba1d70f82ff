/* api_parse_number: correctly rounded decimal -> double.
 *
 * The reference is glibc's strtod, which is correctly rounded (round half to even) and is
 * used here independently of the code under test: every generated string must give the
 * very same bits. The strings cover what the fast tiers decide and where they must hand
 * over: shortest forms of random doubles (api_fmt_double, and "%.17g"), random 17-19 digit
 * mantissas with any exponent, mantissas longer than 19 digits, exponents near both ends of
 * the range, subnormals and exact ties between two doubles. */
#include <check.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/text/numfmt.h"
#include "api/text/numparse.h"
#include "tests/api/util_api.h"

static uint64_t rng_state = 0x9e3779b97f4a7c15u;

/* xorshift64*: a fixed sequence, so a failure reproduces */
static uint64_t rnd(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 0x2545f4914f6cdd1du;
}

static long mismatches;

/* Parses s both ways; counts (and reports the first few) differences. */
static void check_one(const char *s)
{
    double want = strtod(s, NULL), got = 0.0;
    long n = api_parse_number(s, s + strlen(s), &got);
    if (n != (long)strlen(s) || api_test_to_bits(got) != api_test_to_bits(want)) {
        if (mismatches < 10)
            fprintf(stderr, "mismatch: %s: got %.17g (len %ld), strtod %.17g\n", s, got, n,
                    want);
        mismatches++;
    }
}

/* n random digits into out (first digit nonzero), NUL-terminated */
static void random_digits(char *out, int n)
{
    for (int i = 0; i < n; i++)
        out[i] = (char)('0' + (int)(rnd() % 10));
    if (out[0] == '0')
        out[0] = '1';
    out[n] = '\0';
}

/* a random JSON number of n significant digits: "[-]I[.F]e<e>" with the digits split at a
 * random point, or "0.D" */
static void random_decimal(char *out, size_t outsz, int n, int e)
{
    char d[64];
    int point = (int)(rnd() % (uint64_t)(n + 1)); /* digits before the point; 0: "0.D" */
    const char *sign = (rnd() & 1) ? "-" : "";
    random_digits(d, n);
    if (point == 0)
        snprintf(out, outsz, "%s0.%se%d", sign, d, e);
    else if (point == n)
        snprintf(out, outsz, "%s%se%d", sign, d, e);
    else
        snprintf(out, outsz, "%s%.*s.%se%d", sign, point, d, d + point, e);
}

START_TEST(shortest_forms_of_random_doubles)
{
    /* 400,000 random finite bit patterns (all exponents, subnormals included), written in
     * their shortest form and as "%.17g": strtod gives the same bits (here: the double
     * itself, since both forms round-trip). */
    char buf[64];
    mismatches = 0;
    for (int i = 0; i < 200000; i++) {
        double x = api_test_from_bits(rnd());
        if (!isfinite(x))
            continue;
        api_fmt_double(x, buf);
        check_one(buf);
        snprintf(buf, sizeof buf, "%.17g", x);
        check_one(buf);
    }
    ck_assert_int_eq(mismatches, 0);
}
END_TEST

START_TEST(random_17_to_19_digits)
{
    /* 300,000 mantissas of 17, 18 or 19 random digits, any point position, exponents over
     * the whole range -360 .. 330 (so also zero, subnormal and infinite results): same bits as
     * strtod. */
    char buf[128];
    mismatches = 0;
    for (int i = 0; i < 300000; i++) {
        int n = 17 + (int)(rnd() % 3);
        int e = (int)(rnd() % 691) - 360;
        random_decimal(buf, sizeof buf, n, e);
        check_one(buf);
    }
    ck_assert_int_eq(mismatches, 0);
}
END_TEST

START_TEST(short_and_long_mantissas)
{
    /* 200,000 mantissas of 1 to 16 digits (the exact tier and Eisel-Lemire) and 50,000 of 20
     * to 60 digits (strtod), exponents -340 .. 320: same bits as strtod. */
    char buf[160];
    mismatches = 0;
    for (int i = 0; i < 200000; i++) {
        int n = 1 + (int)(rnd() % 16);
        int e = (int)(rnd() % 661) - 340;
        if (i % 2 == 0)
            e = (int)(rnd() % 61) - 30;
        random_decimal(buf, sizeof buf, n, e);
        check_one(buf);
    }
    for (int i = 0; i < 50000; i++) {
        int n = 20 + (int)(rnd() % 41);
        int e = (int)(rnd() % 661) - 340;
        random_decimal(buf, sizeof buf, n, e);
        check_one(buf);
    }
    ck_assert_int_eq(mismatches, 0);
}
END_TEST

START_TEST(limits_subnormals_and_ties)
{
    /* Near the ends of the range and exact ties: the largest double and just past it, the
     * smallest normal and subnormal, half the smallest subnormal (a tie that rounds to even,
     * zero), 2^53 + 1 (a tie between 2^53 and 2^53 + 2, rounds to even 2^53), 100,000
     * midpoints between random neighbouring doubles written with 40 significant digits (within
     * 1e-39 relative of the tie, where a truncated power of five is most likely to mislead),
     * and subnormals: same bits as strtod. */
    static const char *const fixed[] = {
        "1.7976931348623157e308", "1.7976931348623158e308", "1.7976931348623159e308",
        "2.2250738585072014e-308", "2.2250738585072011e-308", "4.9406564584124654e-324",
        "5e-324", "2.4703282292062327e-324", "2.4703282292062328e-324", "1e-400", "1e400",
        "-1e400", "9007199254740993", "9007199254740995", "0", "-0", "0.0", "-0e10", "1e0",
        "123456789012345678", "1e22", "1e23", "8.589973e9", "0.1", "0.3", "1.5e-320",
    };
    char buf[900];
    mismatches = 0;
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++)
        check_one(fixed[i]);
    for (int i = 0; i < 100000; i++) {
        /* a random positive double in [1e-300, 1e300] or so, and its upper midpoint */
        uint64_t b = (rnd() % ((uint64_t)2000 << 52)) + ((uint64_t)47 << 52);
        double x = api_test_from_bits(b), y = api_test_from_bits(b + 1);
        long double mid = ((long double)x + (long double)y) / 2;
        /* long double has a 64-bit significand: the midpoint is exact before printing */
        snprintf(buf, sizeof buf, "%.39Le", mid);
        check_one(buf);
    }
    for (int i = 0; i < 20000; i++) {
        /* subnormals: exponent field 0 */
        double x = api_test_from_bits(rnd() & (((uint64_t)1 << 52) - 1));
        api_fmt_double(x, buf);
        check_one(buf);
        snprintf(buf, sizeof buf, "%.25e", x);
        check_one(buf);
    }
    ck_assert_int_eq(mismatches, 0);
}
END_TEST

START_TEST(exact_ties_of_integers)
{
    /* Integers m 2^k + 2^(k-1) with m odd or even and 53-bit m: exactly halfway between two
     * doubles, written in full (up to 19 digits, so the fast tiers see them): strtod rounds
     * them to even, and so must the parser. */
    char buf[64];
    mismatches = 0;
    for (int i = 0; i < 50000; i++) {
        uint64_t m = ((uint64_t)1 << 52) | (rnd() & (((uint64_t)1 << 52) - 1));
        int k = 1 + (int)(rnd() % 11);
        uint64_t v = (m << k) | ((uint64_t)1 << (k - 1));
        snprintf(buf, sizeof buf, "%llu", (unsigned long long)v);
        check_one(buf);
    }
    ck_assert_int_eq(mismatches, 0);
}
END_TEST

START_TEST(grammar)
{
    /* RFC 8259 numbers only: the length of the number, or 0 when the text is not one. "01"
     * is the number 0 followed by a 1 (the caller rejects the missing delimiter). */
    static const struct { const char *s; long len; double x; } cases[] = {
        {"1", 1, 1.0}, {"-2.5e+3,", 7, -2500.0}, {"0.125]", 5, 0.125}, {"01", 1, 0.0},
        {"1E2 ", 3, 100.0}, {"-0.0", 4, -0.0},
        {"-", 0, 0}, {"+1", 0, 0}, {".5", 0, 0}, {"1.", 0, 0}, {"1e", 0, 0}, {"1e+", 0, 0},
        {"-a", 0, 0}, {"", 0, 0}, {"1.e5", 0, 0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const char *s = cases[i].s;
        double x = 42.0;
        long n = api_parse_number(s, s + strlen(s), &x);
        ck_assert_msg(n == cases[i].len, "%s: length %ld, expected %ld", s, n, cases[i].len);
        if (n > 0)
            ck_assert_uint_eq(api_test_to_bits(x), api_test_to_bits(cases[i].x));
        else
            ck_assert(x == 42.0);
    }
    /* end bounds the text: "12" of "123" */
    {
        double x = 0;
        ck_assert_int_eq(api_parse_number("123", "123" + 2, &x), 2);
        ck_assert(x == 12.0);
    }
}
END_TEST

static Suite *numparse_suite(void)
{
    Suite *s = suite_create("numparse");
    TCase *tc = tcase_create("core");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, shortest_forms_of_random_doubles);
    tcase_add_test(tc, random_17_to_19_digits);
    tcase_add_test(tc, short_and_long_mantissas);
    tcase_add_test(tc, limits_subnormals_and_ties);
    tcase_add_test(tc, exact_ties_of_integers);
    tcase_add_test(tc, grammar);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(numparse_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
