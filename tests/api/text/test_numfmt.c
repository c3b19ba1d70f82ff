/* api_fmt_double: shortest round-trip digits in the JavaScript Number::toString layout.
 *
 * The reference for "shortest" and "closest" is the C library, used independently of the
 * code under test: glibc's strtod and printf("%.*e") are correctly rounded, so a string is
 * the shortest round-trip form when it reads back as x and no "%.{p-1}e" with p smaller
 * than its digit count does; it is the closest when its digits are those of "%.{n-1}e".
 * The layout rules come from ECMA-262 Number::toString, and a fixture of CPython repr
 * strings (tests/fixtures/gen/gen_numfmt.py) gives a second, independent implementation of
 * the same digits. The oracle below builds the whole expected string from the C library's
 * digits and the ECMA-262 layout steps, written separately from api/text/numfmt.c, and is
 * compared byte for byte over random bit patterns and over the values the service prints
 * most (Bode magnitudes, dB and phases, lsim noise and responses, time grids, integers,
 * short decimals), which take numfmt.c's shortcuts. api/text/numfmt.c is also compiled here a
 * second time with its portable digit code (the one used without SSE2) and compared with
 * the library's. */
#include <check.h>
#include <complex.h>
#include <ctype.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* api/text/numfmt.c again, with the portable digit code (used where SSE2 is missing), under
 * other names; the library's own functions are declared after it. */
#define LTI_NUMFMT_PORTABLE 1
#define api_fmt_double portable_fmt_double
#define api_fmt_doubles portable_fmt_doubles
#include "api/text/numfmt.c"
#undef api_fmt_double
#undef api_fmt_doubles
size_t api_fmt_double(double x, char *out);
size_t api_fmt_doubles(const double *x, size_t n, size_t stride, char *out);

#include "tests/fixture.h"
#include "tests/api/util_api.h"


typedef struct decimal {
    char digits[40]; /* significant digits, no leading or trailing zeros ("0" for zero) */
    int n;
    int point;       /* value = 0.digits x 10^point */
    int negative;
} decimal;

/* Reads any plain or exponent decimal ("-1.5e+300", "0.001", "100.0", "1e-05"). */
static int parse_decimal(const char *s, decimal *d)
{
    int seen_point = 0, before = 0, exp10 = 0;
    memset(d, 0, sizeof *d);
    if (*s == '-') {
        d->negative = 1;
        s++;
    }
    int lead = 1;
    for (; *s != '\0' && *s != 'e' && *s != 'E'; s++) {
        if (*s == '.') {
            if (seen_point)
                return -1;
            seen_point = 1;
            continue;
        }
        if (!isdigit((unsigned char)*s))
            return -1;
        if (lead && *s == '0') {
            if (seen_point)
                before--;
            continue;
        }
        lead = 0;
        if (d->n >= (int)sizeof d->digits - 1)
            return -1;
        d->digits[d->n++] = *s;
        if (!seen_point)
            before++;
    }
    if (*s == 'e' || *s == 'E')
        exp10 = atoi(s + 1);
    while (d->n > 0 && d->digits[d->n - 1] == '0')
        d->n--;
    if (d->n == 0) {
        d->digits[0] = '0';
        d->n = 1;
        d->point = 1;
        return 0;
    }
    d->digits[d->n] = '\0';
    d->point = before + exp10;
    return 0;
}

static uint64_t splitmix64(uint64_t *state)
{
    uint64_t z = (*state += UINT64_C(0x9e3779b97f4a7c15));
    z = (z ^ (z >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94d049bb133111eb);
    return z ^ (z >> 31);
}

/* |b - a| in units of the last digit of a, where a is printf's "d.ddde[+-]N" (its digit
 * count kept, trailing zeros included) and b a parsed decimal; -1 if b is off that grid or
 * too far. */
static long grid_distance(const char *a, const decimal *b)
{
    long long va = 0;
    int na = 0;
    const char *s = a;
    for (; *s != 'e'; s++) {
        if (*s >= '0' && *s <= '9') {
            va = va * 10 + (*s - '0');
            na++;
        }
    }
    int ea = atoi(s + 1) - (na - 1), eb = b->point - b->n;
    if (eb < ea || na > 17 || b->n + (eb - ea) > 18)
        return -1;
    long long vb = atoll(b->digits);
    for (int i = 0; i < eb - ea; i++)
        vb *= 10;
    return (long)llabs(vb - va);
}

static long asymmetric_cases; /* closest %.*e did not round-trip, a neighbour was taken */

/* Checks one finite x against the C library (see the file comment) and the layout rules.
 * Returns 0 when all hold, else prints why and returns -1. */
static int check_one(double x)
{
    char out[API_FMT_DOUBLE_MAX + 8], ref[64];
    decimal d, r;
    memset(out, 'X', sizeof out);
    size_t len = api_fmt_double(x, out);
    if (len != strlen(out) || len >= API_FMT_DOUBLE_MAX)
        goto fail;
    /* Round trip, bit for bit (so -0 stays -0). */
    if (api_test_to_bits(strtod(out, NULL)) != api_test_to_bits(x))
        goto fail;
    if (parse_decimal(out, &d) != 0)
        goto fail;
    if (x == 0)
        return strcmp(out, signbit(x) ? "-0" : "0") == 0 ? 0 : (printf("zero %s\n", out), -1);
    /* Shortest: no fewer digits read back as x. */
    for (int p = 1; p < d.n; p++) {
        snprintf(ref, sizeof ref, "%.*e", p - 1, x);
        if (strtod(ref, NULL) == x)
            goto fail;
    }
    /* Closest: the correctly rounded n digits, whenever those read back. */
    snprintf(ref, sizeof ref, "%.*e", d.n - 1, x);
    if (strtod(ref, NULL) == x) {
        if (parse_decimal(ref, &r) != 0 || strcmp(r.digits, d.digits) != 0 ||
            r.point != d.point)
            goto fail;
    } else {
        /* Only at a power of two, where R reaches less far below x than above: the closest
         * n digits fall outside R, and the answer must be the next n-digit decimal up. */
        if (grid_distance(ref, &d) != 1)
            goto fail;
        asymmetric_cases++;
    }
    /* Layout (ECMA-262 Number::toString): plain when the decimal point position n of
     * 0.ddd x 10^n has -6 < n <= 21, i.e. 1e-6 <= |x| < 1e21, else d.ddde[+-]N;
     * no exponent, no trailing ".0", no leading zeros but the one before the point. */
    double ax = fabs(x);
    int plain = ax >= 1e-6 && ax < 1e21;
    const char *e = strchr(out, 'e');
    if (plain != (e == NULL))
        goto fail;
    if (e != NULL && e[1] != '+' && e[1] != '-')
        goto fail;
    if (e != NULL && (e - out) - (x < 0) != (d.n == 1 ? 1 : d.n + 1))
        goto fail;
    if (plain && d.point >= d.n && strchr(out, '.') != NULL)
        goto fail;
    if (plain && d.point > 0 && out[x < 0] == '0')
        goto fail;
    return 0;
fail:
    printf("x = %.17g (bits %016llx): got \"%s\"\n", x,
           (unsigned long long)api_test_to_bits(x), out);
    return -1;
}

/* Values whose JavaScript form is known (ECMA-262 Number::toString as browsers print
 * them, e.g. MDN "Number.prototype.toString()" and the spec's layout steps). */
START_TEST(test_known_strings)
{
    static const struct {
        double x;
        const char *s;
    } cases[] = {
        {0.0, "0"},
        {-0.0, "-0"},
        {0.1, "0.1"},
        {0.3, "0.3"},
        {0.1 + 0.2, "0.30000000000000004"},
        {100.0, "100"},
        {123.456, "123.456"},
        {-1.5, "-1.5"},
        {1e21, "1e+21"},
        {1e20, "100000000000000000000"},
        {1e-7, "1e-7"},
        {1e-6, "0.000001"},
        {123e-20, "1.23e-18"},
        {1.5e300, "1.5e+300"},
        {5e-324, "5e-324"},
        {1.7976931348623157e308, "1.7976931348623157e+308"},
        {2.2250738585072014e-308, "2.2250738585072014e-308"},
        {9007199254740992.0, "9007199254740992"},
        {1e23, "1e+23"},
    };
    char out[API_FMT_DOUBLE_MAX];
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        size_t len = api_fmt_double(cases[i].x, out);
        ck_assert_str_eq(out, cases[i].s);
        ck_assert_uint_eq(len, strlen(cases[i].s));
    }
    /* Non-finite values are JSON null (the contract's choice). */
    ck_assert_uint_eq(api_fmt_double(NAN, out), 4);
    ck_assert_str_eq(out, "null");
    ck_assert_uint_eq(api_fmt_double(-INFINITY, out), 4);
    ck_assert_str_eq(out, "null");
}
END_TEST

/* 10^6 uniform random bit patterns (fixed seed), every exponent alike. */
START_TEST(test_random_bits)
{
    uint64_t state = 20261213;
    long bad = 0, n = 0;
    while (n < 1000000) {
        double x = api_test_from_bits(splitmix64(&state));
        if (!isfinite(x))
            continue;
        n++;
        if (check_one(x) != 0 && ++bad > 10)
            break;
    }
    ck_assert_int_eq(bad, 0);
}
END_TEST

/* Random doubles of everyday size (10^-12 .. 10^12), where the plain layout is used. */
START_TEST(test_random_everyday)
{
    uint64_t state = 7;
    long bad = 0;
    for (int i = 0; i < 200000; i++) {
        double u = (double)(splitmix64(&state) >> 11) * 0x1p-53;
        int e = (int)(splitmix64(&state) % 25) - 12;
        double x = (u - 0.5) * pow(10.0, e);
        if (check_one(x) != 0 && ++bad > 10)
            break;
    }
    ck_assert_int_eq(bad, 0);
}
END_TEST

/* Subnormals (both ends), powers of two and ten and their neighbours, integers up to
 * 2^53, and the boundaries of the layout. */
START_TEST(test_special_ranges)
{
    long bad = 0;
    uint64_t state = 99;
    for (uint64_t m = 1; m <= 20000; m++) {
        bad += check_one(api_test_from_bits(m)) != 0;
        bad += check_one(api_test_from_bits(UINT64_C(0x0010000000000000) - m)) != 0;
        bad += check_one(-api_test_from_bits(UINT64_C(0x0010000000000000) + m)) != 0;
    }
    for (int i = 0; i < 20000; i++) {
        uint64_t frac = splitmix64(&state) & UINT64_C(0x000fffffffffffff);
        bad += check_one(api_test_from_bits(frac)) != 0;
    }
    for (int e = -1074; e <= 1023; e++) {
        double p = ldexp(1.0, e);
        bad += check_one(p) != 0;
        bad += check_one(nextafter(p, 0.0)) != 0;
        bad += check_one(nextafter(p, INFINITY)) != 0;
    }
    for (int e = -323; e <= 308; e++) {
        char s[16];
        snprintf(s, sizeof s, "1e%d", e);
        double p = strtod(s, NULL);
        bad += check_one(p) != 0;
        bad += check_one(nextafter(p, 0.0)) != 0;
        bad += check_one(nextafter(p, INFINITY)) != 0;
    }
    for (int64_t i = 0; i <= 100000; i++)
        bad += check_one((double)i) != 0;
    for (int i = 0; i < 100000; i++)
        bad += check_one((double)(splitmix64(&state) >> 11)) != 0;
    const double named[] = {5e-324, 1.7976931348623157e308, 0.1, 0.3, 1e21, 1e-7,
                            9007199254740992.0, 9007199254740991.0, 9007199254740994.0,
                            nextafter(1e21, 0.0), nextafter(1e-6, 0.0), 1e-6,
                            nextafter(1e-7, 0.0), 2.2250738585072014e-308};
    for (size_t i = 0; i < sizeof named / sizeof named[0]; i++) {
        bad += check_one(named[i]) != 0;
        bad += check_one(-named[i]) != 0;
    }
    printf("numfmt: %ld values where the correctly rounded digits do not read back\n",
           asymmetric_cases);
    ck_assert_int_eq(bad, 0);
}
END_TEST

/* CPython's repr of a few thousand doubles (fixture): same digits and decimal exponent. */
START_TEST(test_python_repr)
{
    size_t len;
    char *text = fixture_read("numfmt_repr.txt", &len);
    long count = 0, bad = 0;
    char *next = NULL;
    for (char *line = text; line != NULL && *line != '\0'; line = next) {
        char *nl = strchr(line, '\n');
        next = NULL;
        if (nl != NULL) {
            *nl = '\0';
            next = nl + 1;
        }
        if (line[0] == '#' || line[0] == '\0')
            continue;
        char *end;
        uint64_t b = strtoull(line, &end, 16);
        ck_assert_ptr_ne(end, line);
        while (*end == ' ')
            end++;
        double x = api_test_from_bits(b);
        char out[API_FMT_DOUBLE_MAX];
        decimal got, want;
        api_fmt_double(x, out);
        ck_assert_int_eq(parse_decimal(out, &got), 0);
        ck_assert_int_eq(parse_decimal(end, &want), 0);
        if (strcmp(got.digits, want.digits) != 0 || got.point != want.point ||
            got.negative != want.negative) {
            printf("bits %016llx: repr %s, got %s\n", (unsigned long long)b, end, out);
            bad++;
        }
        count++;
    }
    free(text);
    ck_assert_int_ge(count, 3000);
    ck_assert_int_eq(bad, 0);
}
END_TEST

/* The oracle: the shortest round-trip decimal of x from the C library alone, in the layout
 * of ECMA-262 Number::toString. For p = 1..17 the candidate is "%.{p-1}e" (glibc rounds
 * correctly, ties to even as R does), or when that does not read back the p-digit decimal
 * one unit on the other side of x (at a power of two R reaches twice as far above x as
 * below); the first p with a candidate that reads back gives the digits. */
static void oracle(double x, char *out, size_t size)
{
    char buf[64], digits[32];
    double ax = fabs(x);
    uint64_t m = 0;
    int e = 0, found = 0;
    if (!isfinite(x)) {
        snprintf(out, size, "null");
        return;
    }
    if (x == 0) {
        snprintf(out, size, "%s", signbit(x) ? "-0" : "0");
        return;
    }
    for (int p = 1; p <= 17 && !found; p++) {
        snprintf(buf, sizeof buf, "%.*e", p - 1, ax);
        const char *c = buf;
        m = 0;
        for (; *c != 'e'; c++)
            if (isdigit((unsigned char)*c))
                m = m * 10 + (uint64_t)(*c - '0');
        e = atoi(c + 1) - (p - 1); /* the candidate is m 10^e */
        double back = strtod(buf, NULL);
        if (back == ax) {
            found = 1;
            break;
        }
        uint64_t other = back < ax ? m + 1 : m - 1;
        snprintf(buf, sizeof buf, "%llue%d", (unsigned long long)other, e);
        if (strtod(buf, NULL) == ax) {
            m = other;
            found = 1;
        }
    }
    ck_assert(found);
    while (m % 10 == 0) {
        m /= 10;
        e++;
    }
    snprintf(digits, sizeof digits, "%llu", (unsigned long long)m);
    int n = (int)strlen(digits), point = n + e; /* x = 0.digits 10^point */
    char body[64];
    size_t w = 0;
    if (n <= point && point <= 21) {
        /* ECMA-262 Number::toString step 7: the digits, then point - n zeros */
        for (int i = 0; i < point; i++)
            body[w++] = i < n ? digits[i] : '0';
    } else if (0 < point && point <= 21) {
        /* step 8: the first point digits, ".", the rest */
        for (int i = 0; i < n; i++) {
            if (i == point)
                body[w++] = '.';
            body[w++] = digits[i];
        }
    } else if (-6 < point && point <= 0) {
        /* step 9: "0.", -point zeros, the digits */
        body[w++] = '0';
        body[w++] = '.';
        for (int i = 0; i < -point; i++)
            body[w++] = '0';
        for (int i = 0; i < n; i++)
            body[w++] = digits[i];
    } else {
        /* steps 10-11: d[.ddd]e+N or e-N */
        body[w++] = digits[0];
        if (n > 1)
            body[w++] = '.';
        for (int i = 1; i < n; i++)
            body[w++] = digits[i];
        w += (size_t)snprintf(body + w, sizeof body - w, "e%+d", point - 1);
    }
    body[w] = '\0';
    snprintf(out, size, "%s%s", signbit(x) ? "-" : "", body);
}

static long oracle_bad;

/* x through api_fmt_double against the oracle, byte for byte, with nothing written past
 * API_FMT_DOUBLE_MAX bytes; the portable build must agree too. */
static void check_oracle(double x)
{
    char out[API_FMT_DOUBLE_MAX + 16], port[API_FMT_DOUBLE_MAX + 16], want[64];
    memset(out, 'X', sizeof out);
    size_t len = api_fmt_double(x, out);
    portable_fmt_double(x, port);
    oracle(x, want, sizeof want);
    int ok = len == strlen(want) && strcmp(out, want) == 0 && strcmp(port, want) == 0;
    for (size_t i = API_FMT_DOUBLE_MAX; i < sizeof out; i++)
        ok = ok && out[i] == 'X';
    if (!ok && oracle_bad++ < 10)
        printf("x = %.17g (bits %016llx): got \"%s\", portable \"%s\", oracle \"%s\"\n", x,
               (unsigned long long)api_test_to_bits(x), out, port, want);
}

/* The oracle's own layout on values whose JavaScript strings are known (MDN
 * "Number.prototype.toString()", ECMA-262's layout steps). */
START_TEST(test_oracle_layout)
{
    static const struct {
        double x;
        const char *s;
    } cases[] = {
        {100.0, "100"}, {0.001, "0.001"}, {123.456, "123.456"}, {1e21, "1e+21"},
        {1e-7, "1e-7"}, {1.5e-7, "1.5e-7"}, {-0.0, "-0"}, {1e-6, "0.000001"},
        {123e-20, "1.23e-18"}, {0.5, "0.5"}, {1.0, "1"}, {1e20, "100000000000000000000"},
        {-1.2345678901234567e-6, "-0.0000012345678901234567"},
    };
    char out[64];
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        oracle(cases[i].x, out, sizeof out);
        ck_assert_str_eq(out, cases[i].s);
    }
}
END_TEST

/* 300000 random bit patterns, every exponent alike. */
START_TEST(test_oracle_random_bits)
{
    uint64_t state = 314159;
    oracle_bad = 0;
    for (int n = 0; n < 300000;) {
        double x = api_test_from_bits(splitmix64(&state));
        if (!isfinite(x))
            continue;
        check_oracle(x);
        n++;
    }
    ck_assert_int_eq(oracle_bad, 0);
}
END_TEST

/* What the service prints most: the magnitude, dB and phase of H(s) = 4 / (s^2 + 1.2 s + 4)
 * (the bench/run lsim model) and of a first-order lag on log grids, Box-Muller noise and
 * its low-pass response (15 to 17 digits), time grids k / fs and k dt, and integers. */
START_TEST(test_oracle_service_values)
{
    uint64_t state = 2718;
    oracle_bad = 0;
    for (int i = 0; i < 20000; i++) {
        double w = pow(10.0, -3.0 + 7.0 * i / 19999.0);
        double complex h = 4.0 / ((I * w) * (I * w) + 1.2 * I * w + 4.0);
        double complex lag = 1.0 / (I * w / 10.0 + 1.0);
        check_oracle(w);
        check_oracle(cabs(h));
        check_oracle(20.0 * log10(cabs(h)));
        check_oracle(carg(h) * (180.0 / M_PI));
        check_oracle(cabs(lag));
        check_oracle(carg(lag) * (180.0 / M_PI) - 360.0);
    }
    double y = 0.0;
    for (int i = 0; i < 40000; i++) {
        double u1 = 1.0 - (double)(splitmix64(&state) >> 11) * 0x1p-53;
        double u2 = (double)(splitmix64(&state) >> 11) * 0x1p-53;
        double g = sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
        y = 0.99 * y + 0.04 * g;
        check_oracle(g);
        check_oracle(y);
        check_oracle(3e-4 * g);
    }
    static const double fs[] = {1, 2, 8, 10, 64, 100, 1000, 3, 7, 1e6};
    for (size_t f = 0; f < sizeof fs / sizeof fs[0]; f++)
        for (int k = 0; k < 20000; k++)
            check_oracle((double)k / fs[f] + (f == 9 ? 1e4 : 0.0));
    for (int k = 0; k < 20000; k++) {
        check_oracle(k * 0.01);  /* 0.07 = 7.000000000000001e-2 and the like */
        check_oracle(k * 0.001 - 5.0);
        check_oracle((double)(k - 10000));
        check_oracle((double)(splitmix64(&state) >> 11));  /* integers up to 2^53 */
        check_oracle((double)(splitmix64(&state) >> 1)); /* and beyond, spaced by 2^10 */
    }
    ck_assert_int_eq(oracle_bad, 0);
}
END_TEST

/* Short decimals m 10^e with 1 to 11 significant digits over e = -25..25, the shortcut's
 * range 2^-49 <= |x| < 2^27 and beyond, and their neighbours (which are not short). The
 * shortcut takes 8 digits, and 9 when the first is 1; the rest go the long way. */
START_TEST(test_oracle_short_decimals)
{
    uint64_t state = 1618;
    oracle_bad = 0;
    for (int digits = 1; digits <= 11; digits++) {
        uint64_t lo = 1, span;
        for (int i = 1; i < digits; i++)
            lo *= 10;
        span = lo * 9;
        for (int e = -25; e <= 25; e++) {
            for (int r = 0; r < 60; r++) {
                char buf[48];
                uint64_t m = lo + splitmix64(&state) % span;
                snprintf(buf, sizeof buf, "%llue%d", (unsigned long long)m, e - digits + 1);
                double x = strtod(buf, NULL);
                check_oracle(x);
                check_oracle(-x);
                check_oracle(nextafter(x, 0.0));
                check_oracle(nextafter(x, INFINITY));
            }
        }
    }
    /* the ends of the shortcut's range and of its scale 10^J */
    for (int e2 = -52; e2 <= 30; e2++) {
        for (int r = -3; r <= 3; r++) {
            double p = ldexp(1.0, e2);
            check_oracle(p + r * ldexp(1.0, e2 - 52));
            check_oracle(nextafter(p, 0.0));
        }
    }
    static const double named[] = {1e8, 2e8, 199999999.0, 1.99999999, 0.199999999, 1e-15,
                                   1.7e-15, 1.8e-15, 134217727.5, 134217728.5, 99999999.5,
                                   0.1, 0.2, 0.3, 0.7, 1.1, 2.675, 1e-7, 1.5e-7, 9.5e-7};
    for (size_t i = 0; i < sizeof named / sizeof named[0]; i++) {
        check_oracle(named[i]);
        check_oracle(-named[i]);
    }
    ck_assert_int_eq(oracle_bad, 0);
}
END_TEST

/* Subnormals, powers of two, the layout's 1e21 and 1e-6 boundaries, the extremes. */
START_TEST(test_oracle_edges)
{
    oracle_bad = 0;
    for (uint64_t m = 1; m <= 3000; m++) {
        check_oracle(api_test_from_bits(m));
        check_oracle(api_test_from_bits(UINT64_C(0x0010000000000000) - m));
    }
    for (int e = -1074; e <= 1023; e++) {
        double p = ldexp(1.0, e);
        check_oracle(p);
        check_oracle(-nextafter(p, 0.0));
        check_oracle(nextafter(p, INFINITY));
    }
    const double named[] = {5e-324, DBL_MAX, DBL_MIN, 1e21, nextafter(1e21, 0.0), 1e-6,
                            nextafter(1e-6, 0.0), nextafter(1e-6, 1.0), 999999999999999999999.0,
                            0.000001234, 0.0000009999, 9007199254740992.0,
                            9007199254740993.0, 0.0, -0.0};
    for (size_t i = 0; i < sizeof named / sizeof named[0]; i++) {
        check_oracle(named[i]);
        check_oracle(-named[i]);
    }
    ck_assert_int_eq(oracle_bad, 0);
}
END_TEST

/* x[0], x[stride], ... (n values) as api_fmt_double writes each, joined by commas, into out;
 * returns the length. */
static size_t joined_singles(const double *x, size_t n, size_t stride, char *out)
{
    size_t w = 0;
    for (size_t i = 0; i < n; i++) {
        char one[API_FMT_DOUBLE_MAX];
        size_t len = api_fmt_double(x[i * stride], one);
        if (i > 0)
            out[w++] = ',';
        memcpy(out + w, one, len);
        w += len;
    }
    return w;
}

/* The same with the oracle's text for each value. */
static size_t joined_oracle(const double *x, size_t n, size_t stride, char *out)
{
    size_t w = 0;
    for (size_t i = 0; i < n; i++) {
        char one[64];
        oracle(x[i * stride], one, sizeof one);
        if (i > 0)
            out[w++] = ',';
        memcpy(out + w, one, strlen(one));
        w += strlen(one);
    }
    return w;
}

/* api_fmt_doubles is api_fmt_double joined with commas, within API_FMT_DOUBLES_MAX(n)
 * bytes, whatever mix of short and long values comes (it stops trying the short-decimal
 * shortcut after misses and probes it again), with strides, and for n = 0. */
START_TEST(test_fmt_doubles)
{
    enum { N = 5000 };
    static double x[2 * N];
    static char got[API_FMT_DOUBLES_MAX(2 * N) + 16], want[API_FMT_DOUBLES_MAX(2 * N)];
    uint64_t state = 42;
    for (int i = 0; i < 2 * N; i++) {
        int run = (i / 37) % 4; /* runs of 37: long values, time grid, integers, mixed */
        double u = (double)(splitmix64(&state) >> 11) * 0x1p-53;
        x[i] = run == 0   ? u - 0.5
               : run == 1 ? i / 100.0
               : run == 2 ? (double)(i - N)
                          : (i % 3 == 0 ? i / 8.0 : (i % 3 == 1 ? u * 1e30 : NAN));
    }
    for (size_t stride = 1; stride <= 2; stride++) {
        size_t n = (2 * N) / stride, w = joined_singles(x, n, stride, want);
        memset(got, 'X', sizeof got);
        size_t len = api_fmt_doubles(x, n, stride, got);
        ck_assert_uint_eq(len, w);
        ck_assert_int_eq(memcmp(got, want, w), 0);
        for (size_t i = API_FMT_DOUBLES_MAX(n); i < sizeof got; i++)
            ck_assert_int_eq(got[i], 'X');
        /* the portable build writes the same */
        ck_assert_uint_eq(portable_fmt_doubles(x, n, stride, got), w);
        ck_assert_int_eq(memcmp(got, want, w), 0);
    }
    ck_assert_uint_eq(api_fmt_doubles(x, 0, 1, got), 0);
}
END_TEST

/* Every combination of significant digit count n = 1..17 and decimal point position
 * point = -25..25 (x = 0.d1..dn 10^point), both signs: each ECMA-262 layout (digits and
 * zeros, a point inside the digits at every offset, "0.000..." and the exponent form) with
 * every length, which numfmt.c lays out from fixed-offset stores. The inputs are random
 * n-digit decimals read by strtod; the oracle gives the expected text, and the grid of
 * (n, point) actually printed must be complete (17-digit outputs come from 17-digit inputs
 * whose doubles need them all). */
START_TEST(test_oracle_digit_point_grid)
{
    enum { PMIN = -25, PMAX = 25 };
    static int seen[18][PMAX - PMIN + 1];
    uint64_t state = 1729;
    oracle_bad = 0;
    memset(seen, 0, sizeof seen);
    for (int n = 1; n <= 17; n++) {
        for (int point = PMIN; point <= PMAX; point++) {
            for (int r = 0; r < 40; r++) {
                char buf[64];
                size_t w = 0;
                buf[w++] = '0';
                buf[w++] = '.';
                for (int i = 0; i < n; i++) {
                    int digit = (int)(splitmix64(&state) % 10);
                    if (i == 0 && digit == 0)
                        digit = 1;
                    if (i == n - 1 && digit == 0)
                        digit = 7;
                    buf[w++] = (char)('0' + digit);
                }
                snprintf(buf + w, sizeof buf - w, "e%d", point);
                double x = strtod(buf, NULL);
                check_oracle(x);
                check_oracle(-x);
                char out[API_FMT_DOUBLE_MAX];
                decimal d;
                api_fmt_double(x, out);
                if (parse_decimal(out, &d) == 0 && d.point >= PMIN && d.point <= PMAX)
                    seen[d.n][d.point - PMIN]++;
            }
        }
    }
    ck_assert_int_eq(oracle_bad, 0);
    for (int n = 1; n <= 17; n++)
        for (int point = PMIN; point <= PMAX; point++)
            ck_assert_msg(seen[n][point - PMIN] > 0, "no output with %d digits, point %d", n,
                          point);
}
END_TEST

/* Doubles c 2^q with q in -64..0 and c odd: for small |q| the scaled products are exact
 * integers (k <= 0, so 10^-k and its table entry are exact), which numfmt.c sends to its
 * exact general path rather than the inline one; powers of two (the asymmetric interval)
 * with their neighbours; subnormals with 1 to 52 significant bits. */
START_TEST(test_oracle_exact_products)
{
    uint64_t state = 5040;
    oracle_bad = 0;
    for (int q = -64; q <= 0; q++) {
        for (int r = 0; r < 400; r++) {
            uint64_t c = (UINT64_C(1) << 52) | (splitmix64(&state) & UINT64_C(0xfffffffffffff)) | 1;
            double x = ldexp((double)c, q);
            check_oracle(x);
            check_oracle(-x);
        }
    }
    for (int e = -1074; e <= 1023; e++) {
        double p = ldexp(1.0, e);
        check_oracle(-p);
        check_oracle(nextafter(p, 0.0) * (e % 2 == 0 ? 1.0 : -1.0));
    }
    for (int bitsn = 1; bitsn <= 52; bitsn++) {
        for (int r = 0; r < 200; r++) {
            uint64_t m = (splitmix64(&state) >> (64 - bitsn)) | (UINT64_C(1) << (bitsn - 1));
            check_oracle(api_test_from_bits(m));
            check_oracle(-api_test_from_bits(m));
        }
    }
    ck_assert_int_eq(oracle_bad, 0);
}
END_TEST

/* Doubles v = c 2^q above 2^53 whose lower or upper rounding bound (c -+ 1/2) 2^q is an
 * exact multiple of 10^k, k = floor(log10 2^q): an end of the interval on the decimal grid
 * of the search, where whether the end belongs to the interval (c even) decides, while v
 * itself is off that grid. numfmt.c's one-product search must see that the bound's
 * fraction is too close to an integer to tell and hand these to its exact path. For each
 * q in 1..76 (5^k < 2^52) the c with 2c -+ 1 = 0 mod 5^k are taken both odd and even,
 * with their neighbours c -+ 1; the expected text is the oracle's (C library digits). The
 * exact integer test of numfmt.c (scaled_is_integer) confirms each case is on the grid. */
START_TEST(test_oracle_bound_on_decimal)
{
    uint64_t state = 4181;
    long on_grid = 0;
    oracle_bad = 0;
    for (int q = 1; q <= 76; q++) {
        int k = floor_log10_pow2(q);
        uint64_t p5 = 1;
        for (int i = 0; i < k; i++)
            p5 *= 5;
        for (int side = -1; side <= 1; side += 2) {
            for (int r = 0; r < 24; r++) {
                /* 2c + side = t p5 with t odd (p5 is odd): c = (t p5 - side) / 2 */
                uint64_t lo = UINT64_C(1) << 52, span = 2 * lo / p5; /* 2c in [2 lo, 4 lo) */
                uint64_t t = span + 1 + splitmix64(&state) % (span > 3 ? span - 2 : 1);
                t |= 1;
                if (r % 2 == 1)
                    t += 2; /* the next odd t: c changes parity every other step */
                uint64_t c = (t * p5 - (uint64_t)(int64_t)side) / 2;
                if (c < lo || c >= 2 * lo)
                    continue;
                on_grid += scaled_is_integer(2 * c + (uint64_t)(int64_t)side, q - 1, k);
                for (int dc = -1; dc <= 1; dc++) {
                    check_oracle(ldexp((double)(c + (uint64_t)(int64_t)dc), q));
                    check_oracle(-ldexp((double)(c + (uint64_t)(int64_t)dc), q));
                }
            }
        }
    }
    ck_assert_int_eq(oracle_bad, 0);
    /* every q's cases are on the grid: 76 q, two sides, up to 24 each */
    ck_assert_int_gt(on_grid, 76 * 2 * 20);
}
END_TEST

/* Shortest forms that are a multiple of 10^(k+1) (fewer digits than the search's 10^k
 * grid), in the fast search's range outside the short-decimal shortcut: random n-digit
 * decimals, n = 1..16, at every decimal exponent from -307 to 308, read by strtod, and their
 * two neighbouring doubles (mostly 16 or 17 digits, the closer of the two grid candidates
 * on either side of v). Expected: the oracle's text. The inline search (shortest) must also
 * agree with numfmt.c's exact general path (shortest_general) on every normal double here
 * that is not a power of two. */
START_TEST(test_oracle_decimal_multiples)
{
    uint64_t state = 6765;
    long fast = 0;
    oracle_bad = 0;
    for (int e = -307; e <= 308; e++) {
        for (int n = 1; n <= 16; n++) {
            char buf[64];
            size_t w = 0;
            for (int i = 0; i < n; i++) {
                int digit = (int)(splitmix64(&state) % 10);
                if (i == 0 && digit == 0)
                    digit = 3;
                buf[w++] = (char)('0' + digit);
                if (i == 0)
                    buf[w++] = '.';
            }
            snprintf(buf + w, sizeof buf - w, "e%d", e);
            double x = strtod(buf, NULL);
            double y[3] = {x, nextafter(x, 0.0), nextafter(x, INFINITY)};
            for (int j = 0; j < 3; j++) {
                if (!isfinite(y[j]))
                    continue;
                check_oracle(y[j]);
                uint64_t bits = api_test_to_bits(y[j]);
                uint64_t frac = bits & ((UINT64_C(1) << 52) - 1);
                int bexp = (int)((bits >> 52) & 0x7ff);
                if (bexp == 0 || frac == 0)
                    continue;
                uint64_t c = frac | (UINT64_C(1) << 52);
                int q = bexp - 1075;
                if (q <= 0 && q > -53 && (c & ((UINT64_C(1) << -q) - 1)) == 0)
                    continue; /* an integer below 2^53: its own shortcut */
                dec10 a = shortest(c, q, y[j]), b = shortest_general(c, q, 0, y[j]);
                /* the same decimal, compared with 17 digits (the two may write it with
                 * a trailing zero or not) */
                for (; a.s < UINT64_C(10000000000000000); a.k--)
                    a.s *= 10;
                for (; b.s < UINT64_C(10000000000000000); b.k--)
                    b.s *= 10;
                ck_assert_msg(a.s == b.s && a.k == b.k, "%.17g: inline %llu e%d, exact %llu e%d",
                              y[j], (unsigned long long)a.s, a.k, (unsigned long long)b.s,
                              b.k);
                fast++;
            }
        }
    }
    ck_assert_int_eq(oracle_bad, 0);
    ck_assert_int_gt(fast, 616 * 16 * 2);
}
END_TEST

/* The longest texts each layout makes (25 characters: "-0.0000012345678901234567";
 * 24 in exponent form, "-1.2345678901234567e-300"), written into buffers of exactly
 * API_FMT_DOUBLE_MAX and API_FMT_DOUBLES_MAX(n) bytes from malloc, so that a store past
 * the documented bounds is a heap overflow under AddressSanitizer; the array, n = 0..70
 * (across the writer's blocks of 16), is the oracle's strings joined by commas. */
START_TEST(test_exact_buffers)
{
    static const double longest[] = {
        -1.2345678901234567e-6, -9.8765432109876543e-6, -1.2345678901234567e-300,
        -1.7976931348623157e308, -123456789012345.67, -1.2345678901234567,
        -0.1234567890123456, -1e20, -2.2250738585072014e-308, -5e-324, -0.0, NAN,
    };
    const size_t nl = sizeof longest / sizeof longest[0];
    char want[64];
    for (size_t i = 0; i < nl; i++) {
        char *out = malloc(API_FMT_DOUBLE_MAX);
        ck_assert_ptr_nonnull(out);
        size_t len = api_fmt_double(longest[i], out);
        oracle(longest[i], want, sizeof want);
        ck_assert_str_eq(out, want);
        ck_assert_uint_eq(len, strlen(want));
        free(out);
    }
    oracle(longest[0], want, sizeof want);
    ck_assert_uint_eq(strlen(want), 25); /* the longest any double prints */
    static double x[70];
    static char expect[API_FMT_DOUBLES_MAX(70)];
    for (size_t n = 0; n <= 70; n++) {
        /* mostly the longest, with a time-grid run in the middle (short decimals) */
        for (size_t i = 0; i < n; i++)
            x[i] = i >= 20 && i < 36 ? (double)i / 100.0 : longest[(i * 7 + n) % nl];
        size_t w = joined_oracle(x, n, 1, expect);
        char *out = malloc(API_FMT_DOUBLES_MAX(n));
        ck_assert_ptr_nonnull(out);
        size_t len = api_fmt_doubles(x, n, 1, out);
        ck_assert_uint_eq(len, w);
        ck_assert_int_eq(memcmp(out, expect, w), 0);
        free(out);
    }
}
END_TEST

/* Every length from 1 to 70 (odd and even: with AVX2 the numbers go two at a time, an odd
 * last one alone) and each start within a block, on 17-digit values mixed with short ones,
 * integers, zeros and non-finite values: the same text as api_fmt_double joined by commas. */
START_TEST(test_fmt_doubles_every_length)
{
    enum { N = 200 };
    static double x[N];
    static char got[API_FMT_DOUBLES_MAX(N)], want[API_FMT_DOUBLES_MAX(N)];
    uint64_t state = 77;
    for (int i = 0; i < N; i++) {
        double u = (double)(splitmix64(&state) >> 11) * 0x1p-53;
        int kind = (int)(splitmix64(&state) % 8);
        x[i] = kind < 4 ? (u - 0.5) * 1e3 : kind == 4 ? i / 100.0 : kind == 5 ? (double)i
               : kind == 6 ? (i % 2 ? 0.0 : -0.0) : (i % 2 ? INFINITY : NAN);
    }
    for (size_t start = 0; start < 20; start++) {
        for (size_t n = 1; n <= 70; n++) {
            size_t w = joined_singles(x + start, n, 1, want);
            size_t len = api_fmt_doubles(x + start, n, 1, got);
            ck_assert_uint_eq(len, w);
            ck_assert_int_eq(memcmp(got, want, w), 0);
        }
    }
}
END_TEST

/* api_fmt_doubles against the oracle joined by commas, with strides 1..3, on the service's
 * values in long runs (Bode magnitude, dB and phase, noise) broken by runs of time-grid
 * values and integers of every length, so the writer switches its short-decimal probing
 * on and off inside and across its blocks. */
START_TEST(test_fmt_doubles_oracle)
{
    enum { N = 6000 };
    static double x[N];
    static char got[API_FMT_DOUBLES_MAX(N)], expect[API_FMT_DOUBLES_MAX(N)];
    uint64_t state = 8128;
    for (int i = 0; i < N; i++) {
        double w = pow(10.0, -3.0 + 6.0 * i / (N - 1));
        double complex h = 4.0 / ((I * w) * (I * w) + 1.2 * I * w + 4.0);
        int run = (i / 53) % 5;
        double u = (double)(splitmix64(&state) >> 11) * 0x1p-53;
        x[i] = run == 0   ? cabs(h)
               : run == 1 ? 20.0 * log10(cabs(h))
               : run == 2 ? i / 100.0
               : run == 3 ? carg(h) * (180.0 / M_PI)
                          : (i % 2 ? (double)(splitmix64(&state) >> (11 + i % 53)) : u - 0.5);
    }
    for (size_t stride = 1; stride <= 3; stride++) {
        size_t n = N / stride, w = joined_oracle(x, n, stride, expect);
        size_t len = api_fmt_doubles(x, n, stride, got);
        ck_assert_uint_eq(len, w);
        ck_assert_int_eq(memcmp(got, expect, w), 0);
    }
}
END_TEST

/* A pool of every class of value for api_fmt_doubles' lanes: random bit patterns, the
 * service's values, both layouts' edges (points -5/-6 and 21/22), the ends of the
 * exponent range, subnormals, powers of two and their neighbours, powers of ten and
 * theirs, integers either side of 2^53, short decimals, zeros, infinities and NaN, each
 * of either sign. */
static size_t lane_pool(double *pool, size_t max)
{
    size_t n = 0;
    uint64_t state = 2718;
#define PUT(v) do { if (n < max) pool[n++] = (v); } while (0)
    for (int i = 0; i < 4000; i++) {
        PUT(api_test_from_bits(splitmix64(&state)));
        double u = (double)(splitmix64(&state) >> 11) * 0x1p-53;
        PUT((u - 0.5) * pow(10.0, (double)((int)(splitmix64(&state) % 60) - 30)));
        double w = pow(10.0, -3.0 + 6.0 * u);
        double complex h = 4.0 / ((I * w) * (I * w) + 0.7 * I * w + 4.0);
        PUT(cabs(h));
        PUT(20.0 * log10(cabs(h)));
        PUT(carg(h) * (180.0 / M_PI));
        PUT((double)(i % 500) / 100.0);
        PUT((double)(splitmix64(&state) >> (11 + i % 53)));
    }
    for (int e = -1074; e <= 1023; e += 3) {
        double p = ldexp(1.0, e);
        PUT(p);
        PUT(nextafter(p, 0.0));
        PUT(nextafter(p, INFINITY));
    }
    for (int e = -323; e <= 308; e++) {
        char t[16];
        snprintf(t, sizeof t, "1e%d", e);
        double p = strtod(t, NULL);
        PUT(p);
        PUT(nextafter(p, 0.0));
        PUT(nextafter(p, INFINITY));
        PUT(p * 1.2345678901234567);
    }
    const double named[] = {0.0, INFINITY, NAN, 5e-324, 2.2250738585072014e-308,
                            1.7976931348623157e308, 1e-6, 1.2345678901234567e-6,
                            9.999999999999999e-7, 1e-7, 1e21, 9.999999999999999e20,
                            123456789012345680000.0, 1.2345678901234567e21, 9007199254740991.0,
                            9007199254740993.0, 0.1, 0.3, 1.5, 2.5e-5};
    for (size_t i = 0; i < sizeof named / sizeof named[0]; i++)
        PUT(named[i]);
#undef PUT
    size_t m = n;
    for (size_t i = 0; i < m && n < max; i++)
        pool[n++] = -pool[i];
    return n;
}

/* api_fmt_doubles (eight lanes at a time where the processor has AVX-512, the scalar code
 * for the lanes it leaves, and for whole chunks after such lanes) writes what
 * api_fmt_double writes, joined by commas: over the pool in random order, in runs of one
 * class, at strides 1 to 3 and every length up to 40 from random starts; and against the
 * oracle over a random mix. */
START_TEST(test_fmt_doubles_lanes)
{
    enum { MAX = 48000, LEN = 40 };
    static double pool[MAX], x[3 * LEN];
    static char got[API_FMT_DOUBLES_MAX(LEN)], want[API_FMT_DOUBLES_MAX(LEN)];
    size_t n = lane_pool(pool, MAX);
    ck_assert_uint_gt(n, 40000);
    uint64_t state = 1618;
    int vector = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                 __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
                 __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512vbmi");
    printf("numfmt: api_fmt_doubles' AVX-512 lanes %s on this processor\n",
           vector ? "tested" : "not present (the scalar code tested)");
    long checked = 0;
    for (int round = 0; round < 40000; round++) {
        size_t len = 1 + (size_t)(splitmix64(&state) % LEN);
        size_t stride = 1 + (size_t)(splitmix64(&state) % 3);
        /* random values, or a run of neighbours in the pool (one class) */
        int run = round % 2;
        size_t at = (size_t)(splitmix64(&state) % (n - 3 * LEN));
        for (size_t i = 0; i < len * stride; i++)
            x[i] = run ? pool[at + i] : pool[splitmix64(&state) % n];
        size_t w = joined_singles(x, len, stride, want);
        size_t l = api_fmt_doubles(x, len, stride, got);
        ck_assert_uint_eq(l, w);
        ck_assert_int_eq(memcmp(got, want, w), 0);
        checked += (long)len;
    }
    ck_assert_int_gt(checked, 40000 * 10);
    /* the oracle, 24 random values at a time */
    for (int round = 0; round < 2000; round++) {
        for (size_t i = 0; i < 24; i++)
            x[i] = pool[splitmix64(&state) % n];
        size_t w = joined_oracle(x, 24, 1, want);
        size_t l = api_fmt_doubles(x, 24, 1, got);
        ck_assert_uint_eq(l, w);
        ck_assert_int_eq(memcmp(got, want, w), 0);
    }
}
END_TEST

static Suite *numfmt_suite(void)
{
    Suite *s = suite_create("numfmt");
    TCase *tc = tcase_create("shortest");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_known_strings);
    tcase_add_test(tc, test_random_bits);
    tcase_add_test(tc, test_random_everyday);
    tcase_add_test(tc, test_special_ranges);
    tcase_add_test(tc, test_python_repr);
    tcase_add_test(tc, test_oracle_layout);
    tcase_add_test(tc, test_oracle_random_bits);
    tcase_add_test(tc, test_oracle_service_values);
    tcase_add_test(tc, test_oracle_short_decimals);
    tcase_add_test(tc, test_oracle_edges);
    tcase_add_test(tc, test_fmt_doubles);
    tcase_add_test(tc, test_fmt_doubles_every_length);
    tcase_add_test(tc, test_fmt_doubles_lanes);
    tcase_add_test(tc, test_oracle_digit_point_grid);
    tcase_add_test(tc, test_oracle_exact_products);
    tcase_add_test(tc, test_oracle_bound_on_decimal);
    tcase_add_test(tc, test_oracle_decimal_multiples);
    tcase_add_test(tc, test_exact_buffers);
    tcase_add_test(tc, test_fmt_doubles_oracle);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(numfmt_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
