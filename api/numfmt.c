/* Shortest round-trip double -> decimal, after Giulietti's Schubfach ("The Schubfach way to
 * render doubles", 2020), written from the paper's argument:
 *
 * A double v = c 2^q is what every real in its rounding interval R = [v - l, v + r] reads
 * back as (l = r = 2^(q-1), except l = 2^(q-2) at a power of two; the ends belong to R when
 * c is even, round-half-even). Choose k = floor(log10 |R|). Then R holds at most one multiple
 * of 10^(k+1) and at least one of 10^k. If there is a multiple of 10^(k+1) it is the unique
 * shortest (its trailing zeros removed); otherwise the shortest are the multiples of 10^k in
 * R, and of those we take the one closest to v (ties to an even last digit).
 *
 * All of this is decided on 4 v 10^-k and its bounds, scaled to integers. They are computed
 * with a 128-bit approximation g >= 10^-k 2^-e (api/gen_numfmt_pow10.py) and "rounded to
 * odd": floor(x) when x is an integer, floor(x) | 1 otherwise. An odd stand-in compares with
 * even integers exactly as x does, and all comparisons below are against even integers. The
 * approximation error is below 2^-69, so the fraction tells floor(x) and integrality except
 * within 2^-69 of an integer; there integrality is decided exactly (divisibility by 2 and 5)
 * and the one undecidable case (x not an integer yet that close to one, which the paper
 * shows does not happen for binary64) falls back to a slow exact search with snprintf.
 *
 * Two shortcuts come before that search, each exact:
 * - An integer below 2^53 is its own shortest form: R is at most one wide and holds no other
 *   integer, and a shorter decimal would be a multiple of 10 in R, so it is the integer.
 * - A short decimal (at most 8 significant digits, 9 when the first is 1, such as the time
 *   grids t_k = k / 100): for 2^-49 <= v < 2^27 scale v by an exact 10^J (J in 0..22) so
 *   that p = v 10^J lies in [10^7, 2 10^8), round p to the integer y, and keep y 10^-J only
 *   when y / 10^J == v in double arithmetic. y and 10^J are exact doubles and the division
 *   is correctly rounded, so then the decimal y 10^-J reads back as v. It is the shortest
 *   and the closest: y < 2^28, so 10^-J > v 2^-28 exceeds |R| <= ulp(v) <= v 2^-52 and
 *   y 10^-J is the only multiple of 10^-J in R. Any decimal in R with no more digits is such
 *   a multiple: it shares the leading digit position with y 10^-J (unless a power of ten is
 *   in R, and then y 10^-J is that power, one digit), so its last digit is no finer than
 *   10^-J. A value that is not such a decimal fails the division test and takes the search.
 *
 * Digits are made eight at a time with multiplications on packed lanes (digit_block, and
 * with SSE2 sixteen at a time in write_16_digits). The caller's buffer is
 * API_FMT_DOUBLE_MAX (32) bytes, so the layout writes with stores of fixed sizes (no
 * library calls for variable lengths) and then sets the length and the NUL; each store's
 * end is noted below, all within the 32 bytes, and the bytes past the NUL are unspecified. */
#include "api/numfmt.h"

#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__SSE2__) && !defined(LTI_NUMFMT_PORTABLE)
#include <emmintrin.h>
#define NUMFMT_SSE2 1
#endif

#include "api/numfmt_pow10.inc"

__extension__ typedef unsigned __int128 u128;

/* floor(log10(2^q)), floor(log10(3/4 2^q)) for |q| <= 1100 and floor(log2(10^j)) for
 * |j| <= 330: the generator checks the constants exactly over these ranges. The bias keeps
 * the shifted number nonnegative so the shift is a plain floor division. */
static int floor_log10_pow2(int q)
{
    return (int)((((int64_t)q * 1262611) + ((int64_t)1 << 40)) >> 22) - (1 << 18);
}

static int floor_log10_three_quarters_pow2(int q)
{
    return (int)((((int64_t)q * 1262611 - 524031) + ((int64_t)1 << 40)) >> 22) - (1 << 18);
}

static int floor_log2_pow10(int j)
{
    return (int)((((int64_t)j * 1741647) + ((int64_t)1 << 40)) >> 19) - (1 << 21);
}

static int count_trailing_zeros(uint64_t x)
{
    assert(x != 0);
    return __builtin_ctzll(x);
}

/* Is x = cx 2^q 10^-k an integer? Exact. */
static int scaled_is_integer(uint64_t cx, int q, int k)
{
    if (count_trailing_zeros(cx) + q - k < 0)
        return 0;
    if (k <= 0)
        return 1;
    if (k > 27) /* cx < 2^60 < 5^26 */
        return 0;
    uint64_t p5 = 1;
    for (int i = 0; i < k; i++)
        p5 *= 5;
    return cx % p5 == 0;
}

/* The rare end of round_to_odd: the product's fraction is below 2^-64. */
static __attribute__((noinline, cold)) uint64_t round_to_odd_near(uint64_t n, uint64_t a0,
                                                                  uint64_t cx, int h, int q,
                                                                  int k, int *undecided)
{
    /* The product overshoots the true value by less than cp / 2^128: a fraction of at least
     * cp / 2^128 means a true fraction above zero. */
    if (a0 >= (cx << h))
        return n | 1;
    if (scaled_is_integer(cx, q, k))
        return n;
    *undecided = 1;
    return n | 1;
}

/* Round to odd of cx 2^q 10^-k, computed as g (cx << h) / 2^128. Sets *undecided when the
 * product cannot tell (see the file comment). */
static inline uint64_t round_to_odd(const uint64_t g[2], uint64_t cx, int h, int q, int k,
                                    int *undecided)
{
    uint64_t cp = cx << h;
    u128 lo = (u128)g[1] * cp;
    u128 hi = (u128)g[0] * cp;
    uint64_t z = (uint64_t)hi + (uint64_t)(lo >> 64);
    uint64_t n = (uint64_t)(hi >> 64) + (z < (uint64_t)hi);
    /* a fraction of at least 2^-64 > cp / 2^128 */
    if (__builtin_expect(z != 0, 1))
        return n | 1;
    return round_to_odd_near(n, (uint64_t)lo, cx, h, q, k, undecided);
}

/* The slow exact search: the fewest digits p for which some p-digit decimal near v reads
 * back as v, preferring the correctly rounded one (closest) and else its neighbours. Stores
 * the digits as the integer *s (at most 17 digits) with v = *s 10^*k. */
static void slow_shortest(double v, uint64_t *s, int *k)
{
    char buf[40];
    for (int p = 1; p <= 17; p++) {
        snprintf(buf, sizeof buf, "%.*e", p - 1, v);
        if (strtod(buf, NULL) != v)
            continue;
        uint64_t digits = 0;
        int n = 0;
        const char *e = buf;
        for (; *e != 'e'; e++) {
            if (*e >= '0' && *e <= '9') {
                digits = digits * 10 + (uint64_t)(*e - '0');
                n++;
            }
        }
        *s = digits;
        *k = atoi(e + 1) - (n - 1);
        return;
    }
    /* 17 digits always round-trip. */
    abort();
}

/* Shortest decimal s 10^k of the positive finite double with significand c and unit
 * exponent q (value c 2^q). Returns 0, or -1 when the fast path could not decide. */
static int shortest(uint64_t c, int q, int lower_closer, uint64_t *out_s, int *out_k)
{
    int even = (c & 1) == 0;
    uint64_t cbl = 4 * c - 2 + (uint64_t)lower_closer;
    uint64_t cb = 4 * c;
    uint64_t cbr = 4 * c + 2;
    int k = lower_closer ? floor_log10_three_quarters_pow2(q) : floor_log10_pow2(q);
    int h = q + floor_log2_pow10(-k) + 1;
    assert(1 <= h && h <= 4);
    assert(-k >= POW10_MIN && -k <= POW10_MAX);
    const uint64_t *g = POW10_G[-k - POW10_MIN];
    int undecided = 0;
    uint64_t vbl = round_to_odd(g, cbl, h, q, k, &undecided);
    uint64_t vb = round_to_odd(g, cb, h, q, k, &undecided);
    uint64_t vbr = round_to_odd(g, cbr, h, q, k, &undecided);
    if (undecided)
        return -1;
    uint64_t lower = vbl + (uint64_t)!even;
    uint64_t upper = vbr - (uint64_t)!even;

    /* Both candidates are computed and one is picked without branches: which one applies
     * is close to random for data such as noise, and a mispredicted branch costs more. */
    uint64_t s = vb >> 2;
    /* the multiples 10 sp and 10 (sp + 1) of 10^(k+1) on either side of v: one in R is the
     * answer */
    uint64_t sp = s / 10;
    uint64_t sp40 = 40 * sp;
    int up_in = lower <= sp40, wp_in = sp40 + 40 <= upper;
    int use_p = (s >= 10) & (up_in != wp_in);
    /* else the multiples s and s + 1 of 10^k: the only one in R, or the closer to v (ties
     * to even) */
    uint64_t s4 = 4 * s;
    int u_in = lower <= s4, w_in = s4 + 4 <= upper;
    uint64_t mid = s4 + 2;
    int up = (vb > mid) | ((vb == mid) & (int)(s & 1));
    uint64_t r0 = s + (uint64_t)(u_in != w_in ? w_in : up);
    *out_s = use_p ? sp + (uint64_t)wp_in : r0;
    *out_k = k + use_p;
    return 0;
}

/* The exact powers of ten as doubles (10^22 is the last one). */
static const double EXACT_POW10[23] = {
    1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
};

/* The short-decimal shortcut of the file comment for v > 0 with biased exponent bexp.
 * Returns 1 with v = *s 10^*k (*s < 2 10^8, trailing zeros not yet removed), or 0 when v is
 * not such a decimal. */
static int short_decimal(double v, int bexp, uint64_t *s, int *k)
{
    int e2 = bexp - 1023; /* 2^e2 <= v < 2^(e2+1) */
    /* J = 7 - floor(log10 2^e2) must be in 0..22 */
    if (e2 < -49 || e2 > 26)
        return 0;
    int j = 7 - floor_log10_pow2(e2);
    assert(j >= 0 && j <= 22);
    double scale = EXACT_POW10[j];
    double p = v * scale; /* in [10^7, 2 10^8) up to rounding */
    int64_t y = (int64_t)(p + 0.5);
    if ((double)y / scale != v)
        return 0;
    *s = (uint64_t)y;
    *k = -j;
    return 1;
}

static const char DIGIT_PAIRS[201] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

#define ASCII_ZEROS UINT64_C(0x3030303030303030)

/* Stores the eight characters of w (the first in the lowest byte) at dst. */
static void store8(char *dst, uint64_t w)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    w = __builtin_bswap64(w);
#endif
    memcpy(dst, &w, 8);
}

static const uint64_t POW10_U64[18] = {
    UINT64_C(1), UINT64_C(10), UINT64_C(100), UINT64_C(1000), UINT64_C(10000),
    UINT64_C(100000), UINT64_C(1000000), UINT64_C(10000000), UINT64_C(100000000),
    UINT64_C(1000000000), UINT64_C(10000000000), UINT64_C(100000000000),
    UINT64_C(1000000000000), UINT64_C(10000000000000), UINT64_C(100000000000000),
    UINT64_C(1000000000000000), UINT64_C(10000000000000000),
    UINT64_C(100000000000000000),
};

/* The eight decimal digits of x < 10^8, leading zeros included, as values 0..9 one per
 * byte, the first digit in the lowest byte. Each step splits every lane in two at once:
 * x / 10^4 and x % 10^4 into 32-bit lanes, then / 100 into 16-bit lanes and / 10 into
 * bytes; the quotients come from multiply-shift (10486 / 2^20 is exact for / 100 below
 * 43699, 103 / 2^10 for / 10 below 179) and no lane carries into its neighbour
 * (9999 * 10486 < 2^27, 99 * 103 < 2^14). */
static uint64_t digit_block(uint32_t x)
{
    assert(x < 100000000u);
    uint64_t v = (uint64_t)(x / 10000) | ((uint64_t)(x % 10000) << 32);
    uint64_t q = ((v * 10486) >> 20) & UINT64_C(0x0000007f0000007f);
    v = q | ((v - q * 100) << 16);
    q = ((v * 103) >> 10) & UINT64_C(0x000f000f000f000f);
    v = q | ((v - q * 10) << 8);
    return v;
}

/* Number of decimal digits of 1 <= s < 10^17. */
static int decimal_length(uint64_t s)
{
    assert(s >= 1 && s < POW10_U64[17]);
    /* s has bits bits, so floor(log10 s) is t - 1 or t for t = floor(bits log10 2), which
     * bits 1233 >> 12 is for bits <= 64 (1233 / 4096 is just below log10 2) */
    int bits = 64 - __builtin_clzll(s);
    int t = (bits * 1233) >> 12;
    return t + (s >= POW10_U64[t]);
}

#ifdef NUMFMT_SSE2
/* Writes the eight digits of a and then the eight of b (a, b < 10^8, leading zeros
 * included) as 16 characters at out; returns how many of them are trailing zeros (16 when
 * all are). SSE2 is part of every x86-64, so this is what runs there. The four 4-digit
 * halves x go into 16-bit lanes four times each; lanes then hold x / 1000, x / 100, x / 10
 * and x, each as two multiply-high steps on 4x (< 2^16): 4x 8389 / 2^16 / 2^9,
 * 4x 5243 / 2^16 / 2^5, 4x 52429 / 2^16 / 2^5 and 4x 32768 / 2^16 / 2^1 (exact for
 * x <= 9999; the test suite compares this code with the portable one). Each digit is its
 * lane less ten times the lane before. */
static int write_16_digits(uint32_t a, uint32_t b, char *out)
{
    __m128i v = _mm_set_epi64x((long long)b, (long long)a);
    /* x / 10^4 and x % 10^4 of both: [a_hi, a_lo, b_hi, b_lo] in 32-bit lanes */
    __m128i hi = _mm_srli_epi64(_mm_mul_epu32(v, _mm_set1_epi64x(0xd1b71759)), 45);
    __m128i lo = _mm_sub_epi64(v, _mm_mul_epu32(hi, _mm_set1_epi64x(10000)));
    __m128i halves = _mm_or_si128(hi, _mm_slli_epi64(lo, 32));
    __m128i h16 = _mm_packs_epi32(halves, halves);
    __m128i pairs = _mm_unpacklo_epi16(h16, h16);
    __m128i xa = _mm_slli_epi16(_mm_unpacklo_epi32(pairs, pairs), 2);
    __m128i xb = _mm_slli_epi16(_mm_unpackhi_epi32(pairs, pairs), 2);
    const __m128i mul = _mm_setr_epi16(8389, 5243, (short)52429, (short)32768, 8389, 5243,
                                       (short)52429, (short)32768);
    const __m128i shift = _mm_setr_epi16(128, 2048, 2048, (short)32768, 128, 2048, 2048,
                                         (short)32768);
    __m128i qa = _mm_mulhi_epu16(_mm_mulhi_epu16(xa, mul), shift);
    __m128i qb = _mm_mulhi_epu16(_mm_mulhi_epu16(xb, mul), shift);
    const __m128i ten = _mm_set1_epi16(10);
    __m128i da = _mm_sub_epi16(qa, _mm_mullo_epi16(_mm_slli_epi64(qa, 16), ten));
    __m128i db = _mm_sub_epi16(qb, _mm_mullo_epi16(_mm_slli_epi64(qb, 16), ten));
    __m128i digits = _mm_packus_epi16(da, db);
    _mm_storeu_si128((__m128i *)(void *)out, _mm_add_epi8(digits, _mm_set1_epi8('0')));
    unsigned zero = (unsigned)_mm_movemask_epi8(_mm_cmpeq_epi8(digits, _mm_setzero_si128()));
    /* the leading zeros of the nonzero digits' mask, shifted to the top; 16 when none */
    return __builtin_clz(((~zero & 0xffffu) << 16) | 0x8000u);
}
#else
/* Writes the eight digits of a and then the eight of b (a, b < 10^8, leading zeros
 * included) as 16 characters at out; returns how many of them are trailing zeros (16 when
 * all are). */
static int write_16_digits(uint32_t a, uint32_t b, char *out)
{
    uint64_t da = digit_block(a), db = digit_block(b);
    store8(out, da | ASCII_ZEROS);
    store8(out + 8, db | ASCII_ZEROS);
    /* a block's last digit is its high byte */
    return db != 0 ? __builtin_clzll(db) / 8 : da != 0 ? 8 + __builtin_clzll(da) / 8 : 16;
}
#endif

/* Lays out s 10^k (1 <= s < 10^17) as Number::toString (ECMA-262 6.1.6.1.20) does, with a
 * minus sign when negative. Writes at most 32 bytes into out; returns the length of the
 * NUL-terminated text. */
static size_t format_decimal(uint64_t s, int k, int negative, char *out)
{
    /* f: the 17 digits of s with leading zeros, then '0' up to 48 bytes */
    char f[48];
    memset(f, '0', sizeof f);
    uint64_t hi = s / 100000000;
    uint32_t top = (uint32_t)(hi / 100000000);
    assert(top <= 9);
    f[0] = (char)('0' + top);
    int tz = write_16_digits((uint32_t)(hi - (uint64_t)top * 100000000),
                             (uint32_t)(s - hi * 100000000), f + 1);
    int len = decimal_length(s);
    assert(tz < len);
    int n = len - tz;             /* significant digits d[0..n) */
    int point = len + k;          /* the value is 0.d 10^point */
    const char *d = f + 17 - len; /* then '0' to f + 48, at least 31 bytes past d + n */

    char *p = out + negative;
    size_t total;
    out[0] = '-'; /* overwritten by the digits when not negative */
    if (n <= point && point <= 21) {
        /* the digits, then zeros to the point */
        memcpy(p, d, 24); /* ends by out + 25 */
        total = (size_t)point;
    } else if (0 < point && point <= 21) {
        /* d[0..point) "." d[point..n), where point < n <= 17 */
        memcpy(p, d, 16);
        p[point] = '.';
        if (point <= 8)
            memcpy(p + point + 1, d + point, 16); /* ends by out + 26 */
        else
            memcpy(p + point + 1, d + point, 8); /* n - point <= 8; ends by out + 26 */
        total = (size_t)n + 1;
    } else if (-6 < point && point <= 0) {
        /* "0.", -point zeros, the digits */
        memcpy(p, "0.000000", 8);
        memcpy(p + 2 - point, d, 24); /* ends by out + 1 + 7 + 24 */
        total = (size_t)(2 - point + n);
    } else {
        /* d[0] ["." d[1..n)] "e" sign exponent: at most 1 + 18 + 2 + 3 bytes */
        int e = point - 1;
        unsigned ae = (unsigned)(e < 0 ? -e : e);
        char *q = p + 1;
        p[0] = d[0];
        if (n > 1) {
            p[1] = '.';
            memcpy(p + 2, d + 1, 16); /* ends by out + 19 */
            q = p + n + 1;
        }
        q[0] = 'e';
        q[1] = e < 0 ? '-' : '+';
        assert(ae <= 324);
        if (ae >= 100) {
            q[2] = (char)('0' + ae / 100);
            memcpy(q + 3, DIGIT_PAIRS + 2 * (ae % 100), 2);
            q += 5;
        } else if (ae >= 10) {
            memcpy(q + 2, DIGIT_PAIRS + 2 * ae, 2);
            q += 4;
        } else {
            q[2] = (char)('0' + ae);
            q += 3;
        }
        total = (size_t)(q - p);
    }
    total += (size_t)negative;
    assert(total < API_FMT_DOUBLE_MAX);
    out[total] = '\0';
    return total;
}

/* format_decimal for s < 10^8 (integers, short decimals): the digits stay in one register
 * word, so every store comes straight from registers. */
static size_t format_small(uint64_t s, int k, int negative, char *out)
{
    assert(s >= 1 && s < 100000000);
    int len = decimal_length(s);
    /* the len digits in the low bytes, zero bytes above */
    uint64_t dv = digit_block((uint32_t)s) >> (8 * (8 - len));
    int n = len - (__builtin_clzll(dv) / 8 - (8 - len)); /* less the trailing zero digits */
    int point = len + k;
    uint64_t d = dv + ASCII_ZEROS; /* the digits as characters, then '0' */
    char *p = out + negative;
    size_t total;
    out[0] = '-';
    if (n <= point && point <= 21) {
        store8(p, d);
        store8(p + 8, ASCII_ZEROS);
        store8(p + 16, ASCII_ZEROS); /* ends by out + 25 */
        total = (size_t)point;
    } else if (0 < point && point <= 21) {
        /* point < n <= 8: the fraction is d shifted by point bytes (its n - point
         * characters; what the shift brings in lies past the NUL) */
        store8(p, d);
        p[point] = '.';
        store8(p + point + 1, d >> (8 * point));
        total = (size_t)n + 1; /* ends by out + 17 */
    } else if (-6 < point && point <= 0) {
        memcpy(p, "0.000000", 8);
        store8(p + 2 - point, d); /* ends by out + 16 */
        total = (size_t)(2 - point + n);
    } else {
        return format_decimal(s, k, negative, out);
    }
    total += (size_t)negative;
    out[total] = '\0';
    return total;
}

/* api_fmt_double, with the short-decimal shortcut tried only when try_short is set (the
 * result is the same either way). */
static inline __attribute__((always_inline)) size_t fmt_double(double x, char *out,
                                                               int try_short, int *was_short)
{
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    int negative = (int)(bits >> 63);
    uint64_t frac = bits & ((UINT64_C(1) << 52) - 1);
    int bexp = (int)((bits >> 52) & 0x7ff);
    if (bexp == 0x7ff) {
        memcpy(out, "null", 5);
        return 4;
    }
    if (bexp == 0 && frac == 0) {
        if (negative) {
            memcpy(out, "-0", 3);
            return 2;
        }
        memcpy(out, "0", 2);
        return 1;
    }

    uint64_t c, s;
    int q, k;
    int lower_closer = 0;
    if (bexp != 0) {
        c = (UINT64_C(1) << 52) | frac;
        q = bexp - 1075;
        lower_closer = frac == 0 && bexp > 1;
    } else {
        c = frac;
        q = -1074;
    }

    if (q <= 0 && q > -53 && (c & ((UINT64_C(1) << -q) - 1)) == 0) {
        /* an integer below 2^53 (file comment) */
        s = c >> -q;
        k = 0;
    } else if (try_short && short_decimal(fabs(x), bexp, &s, &k)) {
        *was_short = 1;
    } else if (shortest(c, q, lower_closer, &s, &k) != 0) {
        slow_shortest(fabs(x), &s, &k);
    }
    if (s < 100000000)
        return format_small(s, k, negative, out);
    return format_decimal(s, k, negative, out);
}

/* Writes the shortest round-trip decimal of x in the JavaScript layout; "null" for a
 * non-finite x. Returns the length. Cannot fail; thread-safe (no state). */
size_t api_fmt_double(double x, char *out)
{
    int was_short = 0;
    return fmt_double(x, out, 1, &was_short);
}

/* Writes x[0], x[stride], ... (n values) as api_fmt_double does, with commas between, into
 * out (room for API_FMT_DOUBLES_MAX(n) bytes). Returns the length, not NUL-terminated.
 * Cannot fail; thread-safe. Arrays tend to be all short decimals (time grids) or all long
 * ones (responses), so after a run of misses the shortcut is only probed, at every 16th
 * number. */
size_t api_fmt_doubles(const double *x, size_t n, size_t stride, char *out)
{
    char *p = out;
    unsigned misses = 0;
    assert(stride >= 1);
    for (size_t i = 0; i < n; i++) {
        int was_short = 0;
        int try_short = misses < 4 || (i & 15) == 0;
        if (i > 0)
            *p++ = ',';
        p += fmt_double(x[i * stride], p, try_short, &was_short);
        misses = was_short ? 0 : misses + (unsigned)try_short;
    }
    return (size_t)(p - out);
}
