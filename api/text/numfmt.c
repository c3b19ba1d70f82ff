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
 * with a 128-bit approximation g >= 10^-k 2^-e (api/text/gen_numfmt_pow10.py) and "rounded to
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
 * The search runs inline for the common double, a normal one that is not a power of two,
 * with one 128x64-bit product: the bounds' products differ from the value's by g times
 * the neighbour distance, a power of two, so they come from g's high word (shortest).
 * When none of the three scaled values is an integer (their fractions tell) the rules
 * about R's ends cannot matter, and the choice is a comparison and a conditional move
 * (choose_fast). Subnormals, powers of two and products whose fraction is too small to
 * tell go to shortest_general, out of line, which keeps every case above.
 *
 * Digits: the significand s is first scaled to 17 digits, m = s 10^(17 - len), so that the
 * digits start at a fixed place and the digits past the significant ones are '0'. Its
 * first digit is one byte and the other 16 are made together (with SSE2 in 16-bit and byte
 * lanes, make_digits16; portably as two digit_block words in a 128-bit integer), along with
 * the count of significant digits. Each layout then writes them with stores only, at
 * offsets fixed by the point position: a point inside the digits is a copy of the 16 with
 * the bytes from the point on moved up one (open_gap). The caller's buffer is
 * API_FMT_DOUBLE_MAX (32) bytes, and every store's end is noted below (the farthest ends
 * by out + 27); the length and the terminating byte (the NUL, or api_fmt_doubles' comma)
 * come last, and the bytes past it are unspecified.
 *
 * api_fmt_doubles makes each number's decimal before it lays out the text of the number
 * ahead (independent work that the processor overlaps: each text's place depends on the
 * lengths before it, a decimal on nothing). Where the processor has AVX2 (asked at run time)
 * it goes two numbers at a time and makes the digits of both in one 256-bit register
 * (make_digits16x2: the SSE2 steps in each half), ~1 ns less a number on Bode values.
 *
 * Where it has AVX-512 (F, DQ, BW, VL, CD and VBMI), arrays of 8 or more go eight numbers at
 * a time (fmt_doubles_avx512): the common double's decimal, its digits and its whole text
 * are made in 64-bit lanes, by the same steps as the scalar code, and each text is then a
 * 32-byte copy; the lanes it leaves (integers, zeros, powers of two, subnormals, non-finite
 * values, near-integer products) and the chunks that follow a chunk with many of them are
 * written by the scalar code. A 600-number Bode reply takes ~11 ns a number instead of
 * ~14 (bench/numfmt_bench.c). */
#include "api/text/numfmt.h"

#include <assert.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__SSE2__) && !defined(LTI_NUMFMT_PORTABLE)
#include <emmintrin.h>
#define NUMFMT_SSE2 1
#endif

#include "api/text/numfmt_pow10.inc"

__extension__ typedef unsigned __int128 u128;

/* floor(log10(2^q)), floor(log10(3/4 2^q)) for |q| <= 1100 and floor(log2(10^j)) for
 * |j| <= 330: the generator checks the constants exactly over these ranges. The right
 * shift of a negative number is a floor division by the power of two: C11 leaves it to
 * the implementation, and GCC and Clang (which this file needs for __int128) document it
 * as the arithmetic shift. */
static int floor_log10_pow2(int q)
{
    return (int)(((int64_t)q * 1262611) >> 22);
}

static int floor_log10_three_quarters_pow2(int q)
{
    return (int)(((int64_t)q * 1262611 - 524031) >> 22);
}

static int floor_log2_pow10(int j)
{
    return (int)(((int64_t)j * 1741647) >> 19);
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

static const uint64_t POW10_U64[18] = {
    UINT64_C(1), UINT64_C(10), UINT64_C(100), UINT64_C(1000), UINT64_C(10000),
    UINT64_C(100000), UINT64_C(1000000), UINT64_C(10000000), UINT64_C(100000000),
    UINT64_C(1000000000), UINT64_C(10000000000), UINT64_C(100000000000),
    UINT64_C(1000000000000), UINT64_C(10000000000000), UINT64_C(100000000000000),
    UINT64_C(1000000000000000), UINT64_C(10000000000000000),
    UINT64_C(100000000000000000),
};

/* Number of decimal digits of 1 <= s < 10^17. */
static inline __attribute__((always_inline)) int decimal_length(uint64_t s)
{
    assert(s >= 1 && s < POW10_U64[17]);
    /* s has bits bits, so floor(log10 s) is t - 1 or t for t = floor(bits log10 2), which
     * bits 1233 >> 12 is for bits <= 64 (1233 / 4096 is just below log10 2) */
    int bits = 64 - __builtin_clzll(s);
    int t = (bits * 1233) >> 12;
    return t + (s >= POW10_U64[t]);
}

/* dec10: a decimal s 10^k, returned by value so that it stays in registers. */
typedef struct dec10 {
    uint64_t s;
    int k;
} dec10;

/* Schubfach's choice among the candidates, given the round-to-odd scaled bounds and value
 * vbl, vb, vbr (see the file comment). */
static inline __attribute__((always_inline)) dec10 choose(uint64_t vbl, uint64_t vb,
                                                            uint64_t vbr, int even, int k)
{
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
     * to even); as arithmetic, for the same reason */
    uint64_t s4 = 4 * s;
    int u_in = lower <= s4, w_in = s4 + 4 <= upper;
    uint64_t mid = s4 + 2;
    int up = (vb > mid) | ((vb == mid) & (int)(s & 1));
    int one_in = u_in ^ w_in;
    uint64_t r0 = s + (uint64_t)((one_in & w_in) | ((one_in ^ 1) & up));
    uint64_t pick = (uint64_t)0 - (uint64_t)use_p; /* a mask: GCC would branch on use_p */
    dec10 d = {((sp + (uint64_t)wp_in) & pick) | (r0 & ~pick), k + use_p};
    return d;
}

/* The choice for shortest's normal doubles, from the integer parts nl, nb, nr of the
 * scaled bounds and value, none of which is an integer. Then whether an end belongs to R
 * does not matter (no candidate is an end), and comparing a multiple of 4 with a bound is
 * comparing it with the bound's integer part. R is under 40 wide, so the only multiple of
 * 10^(k+1) that can be in R is the largest one below the upper bound, 40 (nr / 40), which
 * is in R when above the lower one. Else the answer is the closer of s = nb / 4 and s + 1:
 * it is always in R, being within 1/2 of v 10^-k (never exactly: vb is no integer) while
 * the half width 2^(q-1) 10^-k exceeds 1/2 (it is 1/2 only at q = k = 0, an integer,
 * which its shortcut takes). It is s + 1 when nb mod 4 >= 2.
 * The multiple of 10^(k+1) is returned as 10 sp 10^k, so that both answers share k and
 * lie in [10^15, 10^17): v 10^-k is in [2^52, 10 2^53) (10^k <= 2^q < 10^(k+1),
 * 2^52 <= c < 2^53), and so is each answer but for less than one unit. */
static inline __attribute__((always_inline)) dec10 choose_fast(uint64_t nl, uint64_t nb,
                                                               uint64_t nr, int k)
{
    uint64_t sp10 = nr / 40 * 10;
    int use_p = 4 * sp10 > nl;
    uint64_t r0 = (nb + 2) >> 2;
    dec10 d = {use_p ? sp10 : r0, k};
    return d;
}

/* Shortest decimal of the positive finite double v = c 2^q, the general way: both
 * neighbour distances (lower_closer at a power of two), round_to_odd with its exact
 * near-integer test, and the slow search when that cannot decide. Out of line: to_decimal
 * and shortest hand it only subnormals, powers of two and products with a tiny fraction. */
static dec10 shortest_general_digits(uint64_t c, int q, int lower_closer, double v)
{
    int k = lower_closer ? floor_log10_three_quarters_pow2(q) : floor_log10_pow2(q);
    int h = q + floor_log2_pow10(-k) + 1;
    assert(1 <= h && h <= 4);
    assert(-k >= POW10_MIN && -k <= POW10_MAX);
    const uint64_t *g = POW10_G[-k - POW10_MIN];
    int undecided = 0;
    uint64_t vbl = round_to_odd(g, 4 * c - 2 + (uint64_t)lower_closer, h, q, k, &undecided);
    uint64_t vb = round_to_odd(g, 4 * c, h, q, k, &undecided);
    uint64_t vbr = round_to_odd(g, 4 * c + 2, h, q, k, &undecided);
    if (undecided) {
        dec10 d;
        slow_shortest(v, &d.s, &d.k);
        return d;
    }
    return choose(vbl, vb, vbr, (c & 1) == 0, k);
}

/* shortest_general_digits as s 10^k with 17 digits, 10^16 <= s < 10^17 (the same value):
 * the form shortest returns. */
static __attribute__((noinline)) dec10 shortest_general(uint64_t c, int q, int lower_closer,
                                                         double v)
{
    dec10 d = shortest_general_digits(c, q, lower_closer, v);
    int pad = 17 - decimal_length(d.s);
    d.s *= POW10_U64[pad];
    d.k -= pad;
    return d;
}

/* Shortest decimal of the positive normal double v = c 2^q when v is not a power of two
 * (equal neighbour distances), with one product. round_to_odd would multiply g by
 * cb -+ d (cb = 4c 2^h, d = 2^(h+1)), and g (cb -+ d) / 2^128 = P -+ W exactly, with
 * P = g cb / 2^128 and W = g d / 2^128. Here P is kept to 128 bits (under 2^-64 low) and
 * W is taken as W0 = g[0] d / 2^64, one 64x64 product and exact, below W by
 * g[1] d / 2^128 < 2^(h+1-64) <= 32 e (e = 2^-64). So the computed bounds are
 * L = P - W0 in (vbl' - e, vbl' + 32 e) and U = P + W0 in (vbr' - 33 e, vbr'], where
 * vbl' and vbr' are g's own products, at most e / 32 above the true bounds (the file
 * comment). The true lower bound then lies in (L - 32 e - e / 32, L + e) and the upper in
 * (U - e / 32, U + 33 e). With fraction words fl and fr, the true bounds are strictly
 * between their computed integer part and the next integer (known floor, no integer) when
 * fl >= 33 and 1 <= fr <= 2^64 - 33, and the value when its fraction word is nonzero; the
 * rest (bounds or value on or very near the decimal grid) goes to shortest_general. The
 * result s 10^k has 10^15 <= s < 10^17 (choose_fast, shortest_general). */
static inline __attribute__((always_inline)) dec10 shortest(uint64_t c, int q, double v)
{
    /* floor_log10_pow2 and floor_log2_pow10 in 64 bits, so that the index needs no
     * sign extension */
    int64_t k = ((int64_t)q * 1262611) >> 22;
    int h = q + (int)((k * -1741647) >> 19) + 1;
    assert(1 <= h && h <= 4); /* so c << (h + 2) < 2^59 */
    const uint64_t *g = POW10_G[-k - POW10_MIN];
    uint64_t d = (uint64_t)2 << h;
    /* P = nb + fb 2^-64: the top 128 bits of the 192-bit g cb, cb = 4c 2^h (the low word
     * of g[1] cb dropped), the carry by hand (a 128-bit sum makes GCC spill to memory) */
    uint64_t cb = c * 2 * d;
    u128 p0 = (u128)g[0] * cb;
    uint64_t p1 = (uint64_t)(((u128)g[1] * cb) >> 64);
    uint64_t fb = (uint64_t)p0 + p1;
    uint64_t nb = (uint64_t)(p0 >> 64) + (uint64_t)(fb < p1);
    /* the half width g[0] d / 2^64 in 64.64 fixed point, exact */
    u128 w = (u128)g[0] * d;
    uint64_t dn = (uint64_t)(w >> 64), df = (uint64_t)w;
    uint64_t fl = fb - df, fr = fb + df;
    uint64_t nl = nb - dn - (uint64_t)(fb < df);
    uint64_t nr = nb + dn + (uint64_t)(fr < fb);
    if (__builtin_expect(fb == 0 || fl < 33 || fr + 32 < 33, 0))
        return shortest_general(c, q, 0, v);
    return choose_fast(nl, nb, nr, (int)k);
}

/* The exact powers of ten as doubles (10^22 is the last one). */
static const double EXACT_POW10[23] = {
    1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
};

/* The short-decimal shortcut of the file comment for v > 0 with biased exponent bexp:
 * v = s 10^k (s < 2 10^8, trailing zeros not yet removed), or s = 0 when v is not such a
 * decimal. */
static inline __attribute__((always_inline)) dec10 short_decimal(double v, int bexp)
{
    dec10 none = {0, 0};
    int e2 = bexp - 1023; /* 2^e2 <= v < 2^(e2+1) */
    /* J = 7 - floor(log10 2^e2) must be in 0..22 */
    if (e2 < -49 || e2 > 26)
        return none;
    int j = 7 - floor_log10_pow2(e2);
    assert(j >= 0 && j <= 22);
    double scale = EXACT_POW10[j];
    double p = v * scale; /* in [10^7, 2 10^8) up to rounding */
    int64_t y = (int64_t)(p + 0.5);
    if ((double)y / scale != v)
        return none;
    dec10 d = {(uint64_t)y, -j};
    return d;
}

#define ASCII_ZEROS UINT64_C(0x3030303030303030)

/* Stores the eight characters of w (the first in the lowest byte) at dst. */
static inline __attribute__((always_inline)) void store8(char *dst, uint64_t w)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    w = __builtin_bswap64(w);
#endif
    memcpy(dst, &w, 8);
}

/* The eight decimal digits of x < 10^8, leading zeros included, as values 0..9 one per
 * byte, the first digit in the lowest byte. Each step splits every lane in two at once:
 * x / 10^4 and x % 10^4 into 32-bit lanes, then / 100 into 16-bit lanes and / 10 into
 * bytes; the quotients come from multiply-shift (10486 / 2^20 is exact for / 100 below
 * 43699, 103 / 2^10 for / 10 below 179) and no lane carries into its neighbour
 * (9999 * 10486 < 2^27, 99 * 103 < 2^14). */
static inline __attribute__((always_inline)) uint64_t digit_block(uint32_t x)
{
    assert(x < 100000000u);
    uint64_t v = (uint64_t)(x / 10000) | ((uint64_t)(x % 10000) << 32);
    uint64_t q = ((v * 10486) >> 20) & UINT64_C(0x0000007f0000007f);
    v = q | ((v - q * 100) << 16);
    q = ((v * 103) >> 10) & UINT64_C(0x000f000f000f000f);
    v = q | ((v - q * 10) << 8);
    return v;
}

#ifdef NUMFMT_SSE2
/* Sixteen digit characters, the first in the lowest byte: an SSE2 register (SSE2 is part
 * of every x86-64, so this is what runs there), or with LTI_NUMFMT_PORTABLE a 128-bit
 * integer. */
typedef __m128i digits16;

/* The eight digits of a and then the eight of b (a, b < 10^8, leading zeros included) as
 * characters; *n1 is one more than the index of the last nonzero digit, plus one (1 when
 * all are zero): with a leading digit before them, the significant digit count. Each step
 * splits every lane in two at once, as digit_block does: x / 10^4 and x % 10^4 into 32-bit
 * lanes, then / 100 into 16-bit lanes and / 10 into bytes, the quotients by multiply-high
 * (x 0xd1b71759 / 2^45 is x / 10^4 below 2^32, x 5243 / 2^19 is x / 100 below 43699,
 * x 6554 / 2^16 is x / 10 below 16389; the test suite compares this code with the
 * portable one over every class of value). */
static inline __attribute__((always_inline)) digits16 make_digits16(uint32_t a, uint32_t b,
                                                                    int *n1)
{
    __m128i v = _mm_set_epi64x((long long)b, (long long)a);
    __m128i q = _mm_srli_epi64(_mm_mul_epu32(v, _mm_set1_epi64x(0xd1b71759)), 45);
    __m128i r = _mm_sub_epi64(v, _mm_mul_epu32(q, _mm_set1_epi64x(10000)));
    __m128i x = _mm_or_si128(q, _mm_slli_epi64(r, 32)); /* 32-bit lanes below 10^4 */
    q = _mm_srli_epi16(_mm_mulhi_epu16(x, _mm_set1_epi32(5243)), 3);
    r = _mm_sub_epi16(x, _mm_mullo_epi16(q, _mm_set1_epi32(100)));
    x = _mm_or_si128(q, _mm_slli_epi32(r, 16)); /* 16-bit lanes below 100 */
    q = _mm_mulhi_epu16(x, _mm_set1_epi16(6554));
    r = _mm_sub_epi16(x, _mm_mullo_epi16(q, _mm_set1_epi16(10)));
    x = _mm_or_si128(q, _mm_slli_epi16(r, 8)); /* the digits, one a byte */
    unsigned zero = (unsigned)_mm_movemask_epi8(_mm_cmpeq_epi8(x, _mm_setzero_si128()));
    /* the nonzero digits' mask, shifted up one over a marker bit */
    *n1 = 1 + (31 ^ __builtin_clz(((zero ^ 0xffffu) << 1) | 1u)); /* 31 ^ clz is bsr */
    return _mm_add_epi8(x, _mm_set1_epi8('0'));
}

/* Stores the 16 characters of d at dst. */
static inline __attribute__((always_inline)) void store_digits16(char *dst, digits16 d)
{
    _mm_storeu_si128((__m128i *)(void *)dst, d);
}

#if defined(__GNUC__) || defined(__clang__)
#include <immintrin.h>
#define NUMFMT_AVX2 1
#define AVX2_TARGET __attribute__((target("avx2")))
#define NUMFMT_AVX512 1
#define AVX512_TARGET \
    __attribute__((target("avx512f,avx512dq,avx512bw,avx512vl,avx512cd,avx512vbmi")))

/* make_digits16 for two numbers at once, one in each 128-bit half of an AVX2 register: the
 * same steps lane for lane (the halves never mix), so the same digits and counts. */
static inline __attribute__((always_inline)) AVX2_TARGET void
make_digits16x2(uint32_t a0, uint32_t b0, uint32_t a1, uint32_t b1, digits16 *d0, int *n0,
                digits16 *d1, int *n1)
{
    __m256i v = _mm256_set_epi64x((long long)b1, (long long)a1, (long long)b0, (long long)a0);
    __m256i q = _mm256_srli_epi64(_mm256_mul_epu32(v, _mm256_set1_epi64x(0xd1b71759)), 45);
    __m256i r = _mm256_sub_epi64(v, _mm256_mul_epu32(q, _mm256_set1_epi64x(10000)));
    __m256i x = _mm256_or_si256(q, _mm256_slli_epi64(r, 32));
    q = _mm256_srli_epi16(_mm256_mulhi_epu16(x, _mm256_set1_epi32(5243)), 3);
    r = _mm256_sub_epi16(x, _mm256_mullo_epi16(q, _mm256_set1_epi32(100)));
    x = _mm256_or_si256(q, _mm256_slli_epi32(r, 16));
    q = _mm256_mulhi_epu16(x, _mm256_set1_epi16(6554));
    r = _mm256_sub_epi16(x, _mm256_mullo_epi16(q, _mm256_set1_epi16(10)));
    x = _mm256_or_si256(q, _mm256_slli_epi16(r, 8));
    unsigned zero = (unsigned)_mm256_movemask_epi8(_mm256_cmpeq_epi8(x, _mm256_setzero_si256()));
    unsigned nz0 = (zero & 0xffffu) ^ 0xffffu, nz1 = (zero >> 16) ^ 0xffffu;
    *n0 = 1 + (31 ^ __builtin_clz((nz0 << 1) | 1u));
    *n1 = 1 + (31 ^ __builtin_clz((nz1 << 1) | 1u));
    x = _mm256_add_epi8(x, _mm256_set1_epi8('0'));
    *d0 = _mm256_castsi256_si128(x);
    *d1 = _mm256_extracti128_si256(x, 1);
}
#endif

/* GAP_KEEP[i]: bytes 0..i-1 set. */
static const union {
    uint8_t b[16][16];
    __m128i v[16];
} GAP_KEEP = {{
    {0}, {255}, {255, 255}, {255, 255, 255}, {255, 255, 255, 255},
    {255, 255, 255, 255, 255}, {255, 255, 255, 255, 255, 255},
    {255, 255, 255, 255, 255, 255, 255}, {255, 255, 255, 255, 255, 255, 255, 255},
    {255, 255, 255, 255, 255, 255, 255, 255, 255},
    {255, 255, 255, 255, 255, 255, 255, 255, 255, 255},
    {255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255},
    {255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255},
    {255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255},
    {255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255},
    {255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255},
}};

/* d with its bytes from i on (0 <= i <= 15) moved up one place, the last one dropped:
 * room for a character at byte i (which holds d[i - 1], or a zero byte when i is 0). */
static inline __attribute__((always_inline)) digits16 open_gap(digits16 d, int i)
{
    assert(i >= 0 && i <= 15);
    __m128i keep = GAP_KEEP.v[i];
    return _mm_or_si128(_mm_and_si128(keep, d), _mm_andnot_si128(keep, _mm_slli_si128(d, 1)));
}
#else
typedef u128 digits16;

static inline digits16 make_digits16(uint32_t a, uint32_t b, int *n1)
{
    uint64_t da = digit_block(a), db = digit_block(b);
    /* a block's last digit is its high byte */
    *n1 = db != 0 ? 17 - __builtin_clzll(db) / 8 : da != 0 ? 9 - __builtin_clzll(da) / 8 : 1;
    return (u128)(da | ASCII_ZEROS) | (u128)(db | ASCII_ZEROS) << 64;
}

static inline void store_digits16(char *dst, digits16 d)
{
    store8(dst, (uint64_t)d);
    store8(dst + 8, (uint64_t)(d >> 64));
}

static inline digits16 open_gap(digits16 d, int i)
{
    assert(i >= 0 && i <= 15);
    u128 keep = ((u128)1 << (8 * i)) - 1;
    return (d & keep) | ((d << 8) & ~keep);
}
#endif

/* "e+N" / "e-N" for |N| = ae <= 999 as characters, the first in the lowest byte, and its
 * length in *len (3 to 5). */
static inline __attribute__((always_inline)) uint64_t exponent_text(int e, int *len)
{
    unsigned ae = (unsigned)(e < 0 ? -e : e);
    assert(ae <= 999);
    unsigned h = ae / 100, t = ae / 10 % 10, u = ae % 10;
    int nd = 1 + (ae >= 10) + (ae >= 100);
    /* the three digits h t u, then the leading zeros shifted out */
    uint64_t dig = ((uint64_t)h | (uint64_t)t << 8 | (uint64_t)u << 16) + UINT64_C(0x303030);
    dig >>= 8 * (3 - nd);
    *len = 2 + nd;
    return (uint64_t)'e' | (uint64_t)(e < 0 ? '-' : '+') << 8 | dig << 16;
}

/* m = first 10^16 + a 10^8 + b (10^16 <= m < 10^17), the two divisions side by side. */
static inline __attribute__((always_inline)) uint32_t split_m(uint64_t m, uint32_t *a,
                                                              uint32_t *b)
{
    assert(m >= POW10_U64[16] && m < POW10_U64[17]);
    uint64_t hi = m / 100000000;
    *b = (uint32_t)(m - hi * 100000000);
    uint32_t first = (uint32_t)hi / 100000000;
    *a = (uint32_t)hi - first * 100000000;
    return first;
}

/* format_m's layouts, from the digits made: the first digit c0, the 16 others d and the
 * count n of significant ones (make_digits16). */
static inline __attribute__((always_inline)) size_t layout_digits(char c0, digits16 d, int n,
                                                                  int point, int negative,
                                                                  char end, char *out);

/* Lays out the decimal 0.D 10^point, D the 17 digits of m (10^16 <= m < 10^17), as
 * Number::toString (ECMA-262 6.1.6.1.20) does, with a minus sign when negative, then the
 * byte end (the NUL, or api_fmt_doubles' comma), and returns the length before end. m's
 * first digit and 16 more are made, those past the significant ones being '0', so the
 * layouts below take them from registers at fixed offsets and only store. Every store
 * ends by out + 27. */
static inline __attribute__((always_inline)) size_t format_m(uint64_t m, int point,
                                                             int negative, char end, char *out)
{
    uint32_t a, b;
    uint32_t first = split_m(m, &a, &b);
    int n; /* significant digits: the first and d[0..n - 1) */
    digits16 d = make_digits16(a, b, &n);
    return layout_digits((char)('0' + first), d, n, point, negative, end, out);
}

static inline __attribute__((always_inline)) size_t layout_digits(char c0, digits16 d, int n,
                                                                  int point, int negative,
                                                                  char end, char *out)
{
    char *p = out + negative;
    size_t total;
    out[0] = '-'; /* overwritten by the digits when not negative */
    /* each test one unsigned comparison; given 1 <= n <= 17 the four ranges of point are
     * disjoint and cover every int */
    if ((unsigned)(point - n) <= (unsigned)(21 - n)) {
        /* n <= point <= 21: the 17 digits, then zeros to the point */
        p[0] = c0;
        store_digits16(p + 1, d);
        store8(p + 17, ASCII_ZEROS); /* ends by out + 26 */
        total = (size_t)point;
    } else if ((unsigned)(point - 1) < 21u) {
        /* 0 < point < n (not the case above): the first point digits "." the rest:
         * d[0..point - 1), the point, then d[point - 1..16); the gap drops d[15], stored
         * first one place further */
        p[0] = c0;
        store_digits16(p + 2, d); /* ends by out + 19 */
        store_digits16(p + 1, open_gap(d, point - 1));
        p[point] = '.';
        total = (size_t)n + 1;
    } else if ((unsigned)(point + 5) <= 5u) {
        /* -6 < point <= 0: "0.", -point zeros, the digits */
        memcpy(p, "0.000000", 8);
        p[2 - point] = c0;
        store_digits16(p + 3 - point, d); /* ends by out + 1 + 3 + 5 + 16 */
        total = (size_t)(2 - point + n);
    } else {
        /* the first digit ["." the rest] "e" sign exponent: at most 1 + 17 + 5 bytes */
        int elen;
        uint64_t et = exponent_text(point - 1, &elen);
        p[0] = c0;
        p[1] = '.';
        store_digits16(p + 2, d); /* ends by out + 19 */
        int body = n > 1 ? n + 1 : 1;
        store8(p + body, et); /* ends by out + 1 + 18 + 8 */
        total = (size_t)(body + elen);
    }
    total += (size_t)negative;
    assert(total < API_FMT_DOUBLE_MAX);
    out[total] = end;
    return total;
}

/* format_m for s 10^k with 1 <= s < 10^17: m = s 10^(17 - len) for the len digits of s. */
static inline __attribute__((always_inline)) size_t format_decimal(uint64_t s, int k,
                                                                   int negative, char end,
                                                                   char *out)
{
    int len = decimal_length(s);
    return format_m(s * POW10_U64[17 - len], len + k, negative, end, out);
}

/* format_decimal out of line, for format_small's rare exponent layout. */
static __attribute__((noinline)) size_t format_exponent(uint64_t s, int k, int negative,
                                                        char end, char *out)
{
    return format_decimal(s, k, negative, end, out);
}

/* format_decimal for s < 10^8 (integers, short decimals): the digits stay in one register
 * word, so every store comes straight from registers. */
static inline __attribute__((always_inline)) size_t format_small(uint64_t s, int k,
                                                                 int negative, char end,
                                                                 char *out)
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
         * characters; what the shift brings in lies past the end byte) */
        store8(p, d);
        p[point] = '.';
        store8(p + point + 1, d >> (8 * point));
        total = (size_t)n + 1; /* ends by out + 17 */
    } else if (-6 < point && point <= 0) {
        memcpy(p, "0.000000", 8);
        store8(p + 2 - point, d); /* ends by out + 16 */
        total = (size_t)(2 - point + n);
    } else {
        return format_exponent(s, k, negative, end, out);
    }
    total += (size_t)negative;
    out[total] = end;
    return total;
}

/* What to_decimal makes of a double: s 10^k with its sign, or for s = 0 zero (k = 0) or a
 * non-finite value (k = 1). A Schubfach result comes with 17 digits, 10^16 <= s < 10^17,
 * and the shortcuts' with fewer (s < 2^53 < 10^16), so that layout tells the common case
 * by one comparison. */
typedef struct number {
    uint64_t s;
    int k;
    int negative;
} number;

/* The factor that takes 10^15 <= s < 10^17 to 17 digits, by whether s >= 10^16. */
static const uint64_t WIDEN17[2] = {10, 1};

/* The decimal of x: the integer and (when try_short is set) short-decimal shortcuts of
 * the file comment, then the Schubfach search. *hits counts the short-decimal hits. The
 * result does not depend on try_short. */
static inline __attribute__((always_inline)) number to_decimal(double x, int try_short,
                                                               unsigned *hits)
{
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    number r = {0, 0, (int)(bits >> 63)};
    uint64_t frac = bits & ((UINT64_C(1) << 52) - 1);
    int bexp = (int)((bits >> 52) & 0x7ff);
    uint64_t c = frac;
    int q = -1074;
    if (bexp == 0x7ff) {
        r.k = 1;
        return r;
    }
    if (bexp != 0) {
        c = (UINT64_C(1) << 52) | frac;
        q = bexp - 1075;
    } else if (frac == 0) {
        return r;
    }
    if (q <= 0 && q > -53 && (c & ((UINT64_C(1) << -q) - 1)) == 0) {
        /* an integer below 2^53 (file comment) */
        r.s = c >> -q;
        return r;
    }
    dec10 d;
    if (try_short) {
        d = short_decimal(fabs(x), bexp);
        if (d.s != 0) {
            ++*hits;
            r.s = d.s;
            r.k = d.k;
            return r;
        }
    }
    if (__builtin_expect(frac == 0 || bexp == 0, 0))
        d = shortest_general(c, q, frac == 0 && bexp > 1, fabs(x)); /* a power of two */
    else
        d = shortest(c, q, fabs(x));
    /* 10^15 <= d.s < 10^17 (shortest): 17 digits by one factor of ten at most, by a
     * multiply rather than a branch (which one is close to random for noise) */
    int ge17 = d.s >= POW10_U64[16];
    r.s = d.s * WIDEN17[ge17];
    r.k = d.k - 1 + ge17;
    return r;
}

/* Writes the text of r (to_decimal) at out followed by the byte end (the NUL, or the comma
 * of api_fmt_doubles), within API_FMT_DOUBLE_MAX bytes (each layout's stores are noted
 * there), and returns the length before end. */
static inline __attribute__((always_inline)) size_t layout(number r, char end, char *out)
{
    if (__builtin_expect(r.s >= POW10_U64[16], 1))
        return format_m(r.s, r.k + 17, r.negative, end, out);
    if (__builtin_expect(r.s == 0, 0)) {
        if (r.k != 0) {
            memcpy(out, "null", 4);
            out[4] = end;
            return 4;
        }
        out[0] = '-';
        out[r.negative] = '0';
        out[r.negative + 1] = end;
        return 1 + (size_t)r.negative;
    }
    if (r.s < 100000000)
        return format_small(r.s, r.k, r.negative, end, out);
    return format_decimal(r.s, r.k, r.negative, end, out);
}

/* Writes the shortest round-trip decimal of x in the JavaScript layout; "null" for a
 * non-finite x. Returns the length. Cannot fail; thread-safe (no state). */
size_t api_fmt_double(double x, char *out)
{
    unsigned hits = 0;
    return layout(to_decimal(x, 1, &hits), '\0', out);
}

/* layout out of line, for api_fmt_doubles' last call. */
static __attribute__((noinline)) size_t layout_call(number r, char end, char *out)
{
    return layout(r, end, out);
}

/* Numbers per block of api_fmt_doubles. */
#define FMT_BLOCK 16

#ifdef NUMFMT_AVX2
/* layout of a then b (each followed by a comma) at out, returning the length of both with
 * their commas: when both are 17-digit decimals, their digits are made together. */
static inline __attribute__((always_inline)) AVX2_TARGET size_t layout_pair(number a,
                                                                            number b,
                                                                            char *out)
{
    if (__builtin_expect(a.s >= POW10_U64[16] && b.s >= POW10_U64[16], 1)) {
        uint32_t a0, b0, a1, b1;
        uint32_t f0 = split_m(a.s, &a0, &b0), f1 = split_m(b.s, &a1, &b1);
        digits16 d0, d1;
        int n0, n1;
        make_digits16x2(a0, b0, a1, b1, &d0, &n0, &d1, &n1);
        size_t len = layout_digits((char)('0' + f0), d0, n0, a.k + 17, a.negative, ',', out) + 1;
        return len + layout_digits((char)('0' + f1), d1, n1, b.k + 17, b.negative, ',',
                                   out + len) + 1;
    }
    size_t len = layout(a, ',', out) + 1;
    return len + layout(b, ',', out + len) + 1;
}

/* api_fmt_doubles with AVX2, two numbers at a time: the same decimals, the same short-decimal
 * blocks (FMT_BLOCK is even, so a block starts at the first of a pair) and the same text;
 * the decimals of the next pair are made before the current pair is laid out. */
static AVX2_TARGET size_t fmt_doubles_avx2(const double *x, size_t n, size_t stride,
                                           char *out)
{
    char *p = out;
    unsigned hits = 0, block_hits = 1;
    assert(n >= 2);
    number a = to_decimal(x[0], 1, &hits), b = to_decimal(x[stride], 1, &hits);
    size_t i = 2;
    for (; i + 1 < n; i += 2) {
        if (i % FMT_BLOCK == 0) {
            block_hits = hits;
            hits = 0;
        }
        int try_short = i % FMT_BLOCK == 0 || block_hits != 0;
        number c = to_decimal(x[i * stride], try_short, &hits);
        number d = to_decimal(x[(i + 1) * stride], block_hits != 0, &hits);
        p += layout_pair(a, b, p);
        a = c;
        b = d;
    }
    if (i < n) {
        /* n odd: the last number alone */
        if (i % FMT_BLOCK == 0) {
            block_hits = hits;
            hits = 0;
        }
        number c = to_decimal(x[i * stride], i % FMT_BLOCK == 0 || block_hits != 0, &hits);
        p += layout_pair(a, b, p);
        p += layout_call(c, ',', p);
    } else {
        p += layout(a, ',', p) + 1;
        p += layout_call(b, ',', p);
    }
    return (size_t)(p - out);
}
#endif

#ifdef NUMFMT_AVX512
/* The AVX-512 writer, eight numbers at a time in 64-bit lanes. For the common double
 * (normal, not a power of two, not an integer below 2^53, and shortest's fraction test
 * passed) the lanes take the scalar code's steps: to_decimal, shortest and choose_fast
 * give s 10^k, split_m its first digit and two blocks of 8, digit_block their digits, and
 * the portable make_digits16's rule the count of significant digits. From those, a byte
 * permute lays out each text as layout_digits would, from a row of byte indices chosen by
 * the sign and the point (LAYOUT_ROWS), and the length is layout_digits' length. A lane
 * that is not such a double is written by the scalar code. So every text is the scalar
 * code's; the test suite compares the two over every class of value. Where the scalar
 * code multiplies 64 by 64 bits, the lanes do it in 32-bit pieces (mul_hi64x8); where it
 * divides by a constant, they multiply by its reciprocal, each one checked below. */

/* The high 64 bits of each lane's 128-bit product a b, and the low 64 bits in *lo. */
static inline __attribute__((always_inline)) AVX512_TARGET __m512i mul_hi64x8(__m512i a,
                                                                            __m512i b,
                                                                            __m512i *lo)
{
    const __m512i m32 = _mm512_set1_epi64(0xffffffff);
    __m512i ah = _mm512_srli_epi64(a, 32), bh = _mm512_srli_epi64(b, 32);
    __m512i ll = _mm512_mul_epu32(a, b), lh = _mm512_mul_epu32(a, bh);
    __m512i hl = _mm512_mul_epu32(ah, b), hh = _mm512_mul_epu32(ah, bh);
    /* the middle 64 bits of the sum of the cross products, below 3 2^32 */
    __m512i mid = _mm512_add_epi64(_mm512_srli_epi64(ll, 32),
                                   _mm512_add_epi64(_mm512_and_si512(lh, m32),
                                                    _mm512_and_si512(hl, m32)));
    *lo = _mm512_or_si512(_mm512_slli_epi64(mid, 32), _mm512_and_si512(ll, m32));
    return _mm512_add_epi64(_mm512_add_epi64(hh, _mm512_srli_epi64(mid, 32)),
                            _mm512_add_epi64(_mm512_srli_epi64(lh, 32), _mm512_srli_epi64(hl, 32)));
}

/* Eight numbers' texts, made by decimals_x8: text[j] holds number j's text from its first
 * byte (what follows, up to 32 bytes, is unspecified) and len[j] its length. */
typedef struct decimals8 {
    _Alignas(64) char text[8][32];
    int64_t len[8];
    unsigned short_lanes; /* a bit for each lane of at most 8 significant digits */
} decimals8;

/* Rows of byte indices for _mm512_permutexvar_epi8: output byte i of a number's text is
 * byte row[i] of its source, which holds the first digit at byte 0, '0' at 1, '.' at 2, '-'
 * at 3, the other 16 digits at bytes 8 to 23 and exponent_text's bytes from 24. Row
 * neg 27 + point + 5 for -5 <= point <= 21 (the layouts without an exponent), and
 * LAYOUT_EXP + neg 17 + n - 1 for the exponent layout of n significant digits.
 * LAYOUT_ROWS[1] is LAYOUT_ROWS[0] with 32 added, for the second number of a register (its
 * source is the upper 32 bytes). */
enum { LAYOUT_POINTS = 27, LAYOUT_EXP = 2 * LAYOUT_POINTS, LAYOUT_ROWS_N = LAYOUT_EXP + 2 * 17 };
static uint8_t LAYOUT_ROWS[2][LAYOUT_ROWS_N][32];
static pthread_once_t layout_rows_once = PTHREAD_ONCE_INIT;

/* The source byte of output byte i of a number's text, unsigned, with point (format_m's
 * layouts: the digits and zeros, a point inside the digits, or "0." and zeros first). Past
 * the 17th digit comes '0'. In the first layout (n <= point) the point lands at byte point,
 * which is where the comma goes, and the digits past n are zeros. */
static uint8_t layout_source(int i, int point)
{
    enum { FIRST = 0, ZERO = 1, POINT = 2 };
    int digit; /* 0 for the first, j for the j-th after it */
    if (point >= 1) {
        if (i == point)
            return POINT;
        digit = i < point ? i : i - 1;
    } else {
        if (i == 1)
            return POINT;
        if (i < 2 - point)
            return ZERO;
        digit = i - (2 - point);
    }
    return digit == 0 ? FIRST : digit <= 16 ? (uint8_t)(7 + digit) : ZERO;
}

/* The source byte of output byte i of the exponent layout of n digits: the first digit,
 * then "." and the other n - 1 when n > 1, then the exponent. */
static uint8_t exponent_source(int i, int n)
{
    int body = n > 1 ? n + 1 : 1;
    if (i >= body)
        return (uint8_t)(24 + (i - body < 8 ? i - body : 7));
    return i == 0 ? 0 : i == 1 ? 2 : (uint8_t)(7 + i - 1);
}

static void make_layout_rows(void)
{
    for (int neg = 0; neg < 2; neg++)
        for (int i = 0; i < 32; i++) {
            for (int pt = 0; pt < LAYOUT_POINTS; pt++) {
                uint8_t src = neg && i == 0 ? 3 : layout_source(i - neg, pt - 5);
                LAYOUT_ROWS[0][neg * LAYOUT_POINTS + pt][i] = src;
                LAYOUT_ROWS[1][neg * LAYOUT_POINTS + pt][i] = (uint8_t)(src + 32);
            }
            for (int n = 1; n <= 17; n++) {
                uint8_t src = neg && i == 0 ? 3 : exponent_source(i - neg, n);
                LAYOUT_ROWS[0][LAYOUT_EXP + neg * 17 + n - 1][i] = src;
                LAYOUT_ROWS[1][LAYOUT_EXP + neg * 17 + n - 1][i] = (uint8_t)(src + 32);
            }
        }
}

/* 1 when the processor has what fmt_doubles_avx512 uses (asked once). */
static int numfmt_avx512(void)
{
    static int known; /* 0: not asked yet, 1: no, 2: yes (a race only asks twice) */
    int k = __atomic_load_n(&known, __ATOMIC_ACQUIRE);
    if (k == 0) {
        k = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                    __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
                    __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512vbmi")
                ? 2
                : 1;
        if (k == 2)
            pthread_once(&layout_rows_once, make_layout_rows);
        __atomic_store_n(&known, k, __ATOMIC_RELEASE); /* after the rows */
    }
    return k == 2;
}

/* Fills *d for the lanes of v (eight doubles as bits) whose bit is set in the result; the
 * other lanes' fields are unspecified. */
static inline __attribute__((always_inline)) AVX512_TARGET unsigned
decimals_x8(__m512i v, decimals8 *d)
{
    const __m512i zero = _mm512_setzero_si512(), one = _mm512_set1_epi64(1);
    __m512i bexp = _mm512_and_si512(_mm512_srli_epi64(v, 52), _mm512_set1_epi64(0x7ff));
    __m512i frac = _mm512_and_si512(v, _mm512_set1_epi64((INT64_C(1) << 52) - 1));
    /* to_decimal's other cases: zero, subnormal, not finite, a power of two */
    __mmask8 other = _mm512_cmpeq_epi64_mask(bexp, zero) |
                     _mm512_cmpeq_epi64_mask(bexp, _mm512_set1_epi64(0x7ff)) |
                     _mm512_cmpeq_epi64_mask(frac, zero);
    __m512i c = _mm512_or_si512(frac, _mm512_set1_epi64(INT64_C(1) << 52));
    __m512i q = _mm512_sub_epi64(bexp, _mm512_set1_epi64(1075));
    /* an integer below 2^53: 0 <= -q < 53 and no bit of c below 2^-q */
    __m512i nq = _mm512_sub_epi64(zero, q);
    __mmask8 small_q = _mm512_cmpge_epi64_mask(nq, zero) &
                       _mm512_cmplt_epi64_mask(nq, _mm512_set1_epi64(53));
    __m512i below = _mm512_sub_epi64(_mm512_sllv_epi64(one, nq), one);
    other |= small_q & _mm512_testn_epi64_mask(c, below);
    /* those lanes go on as 1.5 (any common double would do), so that the table index and
     * the shifts stay in range */
    c = _mm512_mask_mov_epi64(c, other, _mm512_set1_epi64(INT64_C(3) << 51));
    q = _mm512_mask_mov_epi64(q, other, _mm512_set1_epi64(-52));

    /* shortest: k = floor_log10_pow2(q), h = q + floor_log2_pow10(-k) + 1 (q and k fit
     * in 32 bits, as the signed 32-bit multiply needs) */
    __m512i k = _mm512_srai_epi64(_mm512_mul_epi32(q, _mm512_set1_epi64(1262611)), 22);
    __m512i h = _mm512_add_epi64(
        _mm512_add_epi64(q, _mm512_srai_epi64(_mm512_mul_epi32(k, _mm512_set1_epi64(-1741647)),
                                              19)),
        one);
    __m512i idx = _mm512_sub_epi64(_mm512_set1_epi64(-POW10_MIN), k); /* the row */
    /* each lane's two words of POW10_G: when the lanes' rows lie within 8 of each other
     * (neighbours in an array have close magnitudes), by two permutes of the 8 rows from
     * the lowest (16 words in two registers; a gather is slower), else loaded one by one */
    __m512i g0, g1;
    const uint64_t *table = &POW10_G[0][0];
    const long long g_rows = (long long)(sizeof POW10_G / sizeof POW10_G[0]);
    long long low = _mm512_reduce_min_epi64(idx);
    low = low < g_rows - 8 ? low : g_rows - 8;
    __m512i rel = _mm512_slli_epi64(_mm512_sub_epi64(idx, _mm512_set1_epi64(low)), 1);
    if (__builtin_expect(_mm512_cmpgt_epu64_mask(rel, _mm512_set1_epi64(14)) == 0, 1)) {
        __m512i t0 = _mm512_loadu_si512(table + 2 * low);
        __m512i t1 = _mm512_loadu_si512(table + 2 * low + 8);
        g0 = _mm512_permutex2var_epi64(t0, rel, t1);
        g1 = _mm512_permutex2var_epi64(t0, _mm512_add_epi64(rel, one), t1);
    } else {
        uint64_t ix[8];
        _mm512_storeu_si512(ix, _mm512_slli_epi64(idx, 1));
        g0 = _mm512_set_epi64((long long)table[ix[7]], (long long)table[ix[6]],
                              (long long)table[ix[5]], (long long)table[ix[4]],
                              (long long)table[ix[3]], (long long)table[ix[2]],
                              (long long)table[ix[1]], (long long)table[ix[0]]);
        g1 = _mm512_set_epi64((long long)table[ix[7] + 1], (long long)table[ix[6] + 1],
                              (long long)table[ix[5] + 1], (long long)table[ix[4] + 1],
                              (long long)table[ix[3] + 1], (long long)table[ix[2] + 1],
                              (long long)table[ix[1] + 1], (long long)table[ix[0] + 1]);
    }
    __m512i cb = _mm512_sllv_epi64(c, _mm512_add_epi64(h, _mm512_set1_epi64(2)));
    __m512i p0lo, unused;
    __m512i p0hi = mul_hi64x8(g0, cb, &p0lo);
    __m512i p1 = mul_hi64x8(g1, cb, &unused);
    __m512i fb = _mm512_add_epi64(p0lo, p1);
    __m512i nb = _mm512_mask_add_epi64(p0hi, _mm512_cmplt_epu64_mask(fb, p1), p0hi, one);
    /* the half width g[0] 2^(h+1) / 2^64: its integer and fraction words */
    __m512i dn = _mm512_srlv_epi64(g0, _mm512_sub_epi64(_mm512_set1_epi64(63), h));
    __m512i df = _mm512_sllv_epi64(g0, _mm512_add_epi64(h, one));
    __m512i fl = _mm512_sub_epi64(fb, df), fr = _mm512_add_epi64(fb, df);
    __m512i nl = _mm512_mask_sub_epi64(_mm512_sub_epi64(nb, dn), _mm512_cmplt_epu64_mask(fb, df),
                                       _mm512_sub_epi64(nb, dn), one);
    __m512i nr = _mm512_mask_add_epi64(_mm512_add_epi64(nb, dn), _mm512_cmplt_epu64_mask(fr, fb),
                                       _mm512_add_epi64(nb, dn), one);
    const __m512i c33 = _mm512_set1_epi64(33);
    other |= _mm512_cmpeq_epi64_mask(fb, zero) | _mm512_cmplt_epu64_mask(fl, c33) |
             _mm512_cmplt_epu64_mask(_mm512_add_epi64(fr, _mm512_set1_epi64(32)), c33);

    /* choose_fast: nr / 40 = (nr / 8) / 5, by 0xcccccccccccccccd / 2^66 (exact for every
     * 64-bit number, as for the compiler's division by 5) */
    __m512i q5 = _mm512_srli_epi64(
        mul_hi64x8(_mm512_srli_epi64(nr, 3), _mm512_set1_epi64((long long)0xcccccccccccccccdull),
                   &unused),
        2);
    __m512i sp10 = _mm512_add_epi64(_mm512_slli_epi64(q5, 3), _mm512_slli_epi64(q5, 1));
    __mmask8 use_p = _mm512_cmpgt_epu64_mask(_mm512_slli_epi64(sp10, 2), nl);
    __m512i r0 = _mm512_srli_epi64(_mm512_add_epi64(nb, _mm512_set1_epi64(2)), 2);
    __m512i s = _mm512_mask_blend_epi64(use_p, r0, sp10);
    /* to 17 digits: one factor of ten when s < 10^16 */
    __mmask8 ge17 = _mm512_cmpge_epu64_mask(s, _mm512_set1_epi64((long long)POW10_U64[16]));
    s = _mm512_mask_add_epi64(_mm512_add_epi64(_mm512_slli_epi64(s, 3), _mm512_slli_epi64(s, 1)),
                              ge17, s, zero);
    __m512i point = _mm512_mask_add_epi64(_mm512_add_epi64(k, _mm512_set1_epi64(16)), ge17,
                                          _mm512_add_epi64(k, _mm512_set1_epi64(16)), one);

    /* split_m: m / 10^8 in double arithmetic, off by at most one (m < 2^57: a relative
     * error of a few 2^-53 is below 10^-6 of the quotient below 10^9), then set right by
     * the remainder */
    const __m512i e8 = _mm512_set1_epi64(100000000);
    __m512i hi = _mm512_cvttpd_epu64(
        _mm512_mul_pd(_mm512_cvtepu64_pd(s), _mm512_set1_pd(1e-8)));
    __m512i b = _mm512_sub_epi64(s, _mm512_mul_epu32(hi, e8));
    __mmask8 under = _mm512_cmplt_epi64_mask(b, zero);
    hi = _mm512_mask_sub_epi64(hi, under, hi, one);
    b = _mm512_mask_add_epi64(b, under, b, e8);
    __mmask8 over = _mm512_cmpge_epi64_mask(b, e8);
    hi = _mm512_mask_add_epi64(hi, over, hi, one);
    b = _mm512_mask_sub_epi64(b, over, b, e8);
    /* hi in [10^8, 10^9): hi / 10^8 = hi 1441151881 / 2^57 (checked for every hi < 10^9) */
    __m512i first = _mm512_srli_epi64(_mm512_mul_epu32(hi, _mm512_set1_epi64(1441151881)), 57);
    __m512i a = _mm512_sub_epi64(hi, _mm512_mul_epu32(first, e8));

    /* digit_block of a and of b, lane for lane (the steps of make_digits16) */
    __m512i dg[2];
    for (int part = 0; part < 2; part++) {
        __m512i x = part == 0 ? a : b;
        __m512i t = _mm512_srli_epi64(_mm512_mul_epu32(x, _mm512_set1_epi64(0xd1b71759)), 45);
        __m512i r = _mm512_sub_epi64(x, _mm512_mul_epu32(t, _mm512_set1_epi64(10000)));
        x = _mm512_or_si512(t, _mm512_slli_epi64(r, 32));
        t = _mm512_srli_epi16(_mm512_mulhi_epu16(x, _mm512_set1_epi32(5243)), 3);
        r = _mm512_sub_epi16(x, _mm512_mullo_epi16(t, _mm512_set1_epi32(100)));
        x = _mm512_or_si512(t, _mm512_slli_epi32(r, 16));
        t = _mm512_mulhi_epu16(x, _mm512_set1_epi16(6554));
        r = _mm512_sub_epi16(x, _mm512_mullo_epi16(t, _mm512_set1_epi16(10)));
        dg[part] = _mm512_or_si512(t, _mm512_slli_epi16(r, 8));
    }
    /* the significant digits n, as the portable make_digits16 counts them: a block's last
     * digit is its high byte, so its leading zero bytes are trailing zero digits */
    __m512i n = _mm512_mask_blend_epi64(
        _mm512_test_epi64_mask(dg[0], dg[0]), one,
        _mm512_sub_epi64(_mm512_set1_epi64(9), _mm512_srli_epi64(_mm512_lzcnt_epi64(dg[0]), 3)));
    n = _mm512_mask_blend_epi64(
        _mm512_test_epi64_mask(dg[1], dg[1]), n,
        _mm512_sub_epi64(_mm512_set1_epi64(17), _mm512_srli_epi64(_mm512_lzcnt_epi64(dg[1]), 3)));
    d->short_lanes = _mm512_cmple_epi64_mask(n, _mm512_set1_epi64(8));
    /* layout_digits' layout and length: by point when -5 <= point <= 21, else the exponent
     * form, whose text exponent_text makes (e = point - 1, |e| <= 324: / 10 is 205 / 2^11
     * and / 100 is 41 / 2^12 below 1000) */
    __mmask8 negative = _mm512_movepi64_mask(v);
    __mmask8 plain = _mm512_cmpge_epi64_mask(point, _mm512_set1_epi64(-5)) &
                     _mm512_cmple_epi64_mask(point, _mm512_set1_epi64(21));
    __m512i len = _mm512_sub_epi64(_mm512_add_epi64(n, _mm512_set1_epi64(2)), point);
    len = _mm512_mask_add_epi64(len, _mm512_cmpgt_epi64_mask(point, zero), n, one);
    len = _mm512_mask_mov_epi64(len, _mm512_cmpge_epi64_mask(point, n), point);
    __m512i rows = _mm512_add_epi64(point, _mm512_set1_epi64(5));
    rows = _mm512_mask_add_epi64(rows, negative, rows, _mm512_set1_epi64(LAYOUT_POINTS));
    __m512i etext = zero;
    if (__builtin_expect((plain | other) != 0xff, 0)) {
        __mmask8 expo = (__mmask8)~plain;
        __m512i e = _mm512_sub_epi64(point, one);
        __m512i ae = _mm512_abs_epi64(e);
        __m512i tens = _mm512_srli_epi64(_mm512_mul_epu32(ae, _mm512_set1_epi64(205)), 11);
        __m512i hundreds = _mm512_srli_epi64(_mm512_mul_epu32(ae, _mm512_set1_epi64(41)), 12);
        __m512i units = _mm512_sub_epi64(ae, _mm512_mul_epu32(tens, _mm512_set1_epi64(10)));
        tens = _mm512_sub_epi64(tens, _mm512_mul_epu32(hundreds, _mm512_set1_epi64(10)));
        __m512i nd = _mm512_mask_add_epi64(
            one, _mm512_cmpge_epi64_mask(ae, _mm512_set1_epi64(10)), one, one);
        nd = _mm512_mask_add_epi64(nd, _mm512_cmpge_epi64_mask(ae, _mm512_set1_epi64(100)), nd,
                                   one);
        __m512i edig = _mm512_add_epi64(
            _mm512_or_si512(hundreds, _mm512_or_si512(_mm512_slli_epi64(tens, 8),
                                                      _mm512_slli_epi64(units, 16))),
            _mm512_set1_epi64(0x303030));
        edig = _mm512_srlv_epi64(
            edig, _mm512_slli_epi64(_mm512_sub_epi64(_mm512_set1_epi64(3), nd), 3));
        __m512i esign = _mm512_mask_mov_epi64(_mm512_set1_epi64('+' << 8),
                                              _mm512_cmplt_epi64_mask(e, zero),
                                              _mm512_set1_epi64('-' << 8));
        etext = _mm512_or_si512(_mm512_or_si512(_mm512_set1_epi64('e'), esign),
                                _mm512_slli_epi64(edig, 16));
        __m512i body = _mm512_mask_add_epi64(one, _mm512_cmpgt_epi64_mask(n, one), n, one);
        len = _mm512_mask_add_epi64(len, expo, body, _mm512_add_epi64(nd, _mm512_set1_epi64(2)));
        __m512i erow = _mm512_add_epi64(n, _mm512_set1_epi64(LAYOUT_EXP - 1));
        erow = _mm512_mask_add_epi64(erow, negative, erow, _mm512_set1_epi64(17));
        rows = _mm512_mask_mov_epi64(rows, expo, erow);
    }
    len = _mm512_mask_add_epi64(len, negative, len, one);
    _mm512_storeu_si512(d->len, len);
    rows = _mm512_mask_mov_epi64(rows, other, zero); /* any row: the text is not used */
    int64_t row[8];
    _mm512_storeu_si512(row, rows);

    dg[0] = _mm512_add_epi8(dg[0], _mm512_set1_epi8('0'));
    dg[1] = _mm512_add_epi8(dg[1], _mm512_set1_epi8('0'));
    /* the sources, two numbers a register: 8 bytes of first digit and characters, then
     * the digits of a and of b, then the exponent text */
    __m512i chars = _mm512_or_si512(_mm512_add_epi64(first, _mm512_set1_epi64('0')),
                                    _mm512_set1_epi64('0' << 8 | '.' << 16 | '-' << 24));
    for (int pair = 0; pair < 4; pair++) {
        long long j0 = 2 * pair, j1 = 2 * pair + 1;
        __m512i src = _mm512_permutex2var_epi64(
            chars, _mm512_set_epi64(0, 0, 8 + j1, j1, 0, 0, 8 + j0, j0), dg[0]);
        src = _mm512_permutex2var_epi64(src, _mm512_set_epi64(7, 8 + j1, 5, 4, 3, 8 + j0, 1, 0),
                                        dg[1]);
        src = _mm512_permutex2var_epi64(src, _mm512_set_epi64(8 + j1, 6, 5, 4, 8 + j0, 2, 1, 0),
                                        etext);
        __m512i ctrl = _mm512_inserti64x4(
            _mm512_castsi256_si512(
                _mm256_loadu_si256((const __m256i *)(const void *)LAYOUT_ROWS[0][row[j0]])),
            _mm256_loadu_si256((const __m256i *)(const void *)LAYOUT_ROWS[1][row[j1]]), 1);
        _mm512_store_si512(d->text[j0], _mm512_permutexvar_epi8(ctrl, src));
    }
    return (unsigned)(uint8_t)~other;
}

/* Writes the first m (at most 8) numbers at x (stride apart), each with a comma after it,
 * from d and ok (decimals_x8), and returns the length written. A text is copied as its 32
 * bytes, and what lies past its length is overwritten by the comma and the next number:
 * every text with its comma takes at most 26 bytes, so the k-th number of an array starts
 * by 26 k and its 32 bytes end within API_FMT_DOUBLES_MAX(n) = 26 n + 32. */
static inline __attribute__((always_inline)) AVX512_TARGET size_t
layout_x8(const double *x, size_t stride, const decimals8 *d, unsigned ok, size_t m, char *out)
{
    char *p = out;
    for (size_t j = 0; j < m; j++) {
        if (__builtin_expect(ok >> j & 1, 1)) {
            _mm256_storeu_si256((__m256i *)(void *)p,
                                _mm256_load_si256((const __m256i *)(const void *)d->text[j]));
            p[d->len[j]] = ',';
            p += d->len[j] + 1;
        } else {
            unsigned hits = 0;
            p += layout_call(to_decimal(x[j * stride], 1, &hits), ',', p) + 1;
        }
    }
    return (size_t)(p - out);
}

/* Chunks of 8 that fmt_doubles_avx512 hands to the scalar code (in one call) after a chunk
 * with more than 2 lanes the vector code left to it (integers, zeros, powers of two,
 * subnormals) or with more than 5 short decimals (time grids, which the scalar code's
 * shortcut writes faster), before it tries the vector code again: arrays tend to be all of
 * a kind. */
#define SCALAR_CHUNKS 64

/* api_fmt_doubles with AVX-512 (n >= 8): eight numbers at a time, the last ones padded. */
static AVX512_TARGET size_t fmt_doubles_avx512(const double *x, size_t n, size_t stride,
                                               char *out)
{
    char *p = out;
    decimals8 d;
    size_t i = 0;
    while (i + 8 <= n) {
        const double *xi = x + i * stride;
        __m512i v = stride == 1 ? _mm512_loadu_si512(xi)
                                : _mm512_i64gather_epi64(
                                      _mm512_mullo_epi64(_mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0),
                                                         _mm512_set1_epi64((long long)stride)),
                                      xi, 8);
        unsigned ok = decimals_x8(v, &d);
        p += layout_x8(xi, stride, &d, ok, 8, p);
        i += 8;
        if (__builtin_popcount(ok) < 6 || __builtin_popcount(ok & d.short_lanes) > 5) {
            size_t m = n - i < 8 * SCALAR_CHUNKS ? n - i : 8 * SCALAR_CHUNKS;
            if (m >= 2) {
                p += fmt_doubles_avx2(x + i * stride, m, stride, p) + 1;
                i += m;
            }
        }
    }
    if (i < n) {
        /* the last n - i, with 1.5 after them */
        double rest[8];
        for (size_t j = 0; j < 8; j++)
            rest[j] = i + j < n ? x[(i + j) * stride] : 1.5;
        p += layout_x8(rest, 1, &d, decimals_x8(_mm512_loadu_si512(rest), &d), n - i, p);
    }
    return (size_t)(p - out) - 1; /* the last comma is past the length */
}
#endif

/* Writes x[0], x[stride], ... (n values) as api_fmt_double does, with commas between, into
 * out (room for API_FMT_DOUBLES_MAX(n) bytes). Returns the length, not NUL-terminated.
 * Cannot fail; thread-safe. The decimal of each number is made before the text of the
 * number ahead of it is laid out, so that in the instruction stream the two, which are
 * independent (the place of a text depends on the lengths before it, the decimal on
 * nothing), are adjacent and overlap in the processor; the decimal waits in registers.
 * Arrays tend to be all short decimals (time grids) or all long ones (responses), so the
 * short-decimal shortcut is tried on a whole block of FMT_BLOCK numbers after a block
 * with a hit, and else only on a block's first number. */
size_t api_fmt_doubles(const double *x, size_t n, size_t stride, char *out)
{
    char *p = out;
    unsigned hits = 0, block_hits = 1;
    assert(stride >= 1);
    if (n == 0)
        return 0;
#ifdef NUMFMT_AVX512
    if (n >= 8 && numfmt_avx512())
        return fmt_doubles_avx512(x, n, stride, out);
#endif
#ifdef NUMFMT_AVX2
    if (n >= 2 && __builtin_cpu_supports("avx2"))
        return fmt_doubles_avx2(x, n, stride, out);
#endif
    number r = to_decimal(x[0], 1, &hits); /* the decimal not yet laid out */
    for (size_t i = 1; i < n; i++) {
        int try_short = block_hits != 0;
        if (i % FMT_BLOCK == 0) {
            block_hits = hits;
            hits = 0;
            try_short = 1;
        }
        number next = to_decimal(x[i * stride], try_short, &hits);
        /* each number with its comma in place of layout's NUL: each number's text and
         * comma end by its start + API_FMT_DOUBLE_MAX, which for the last one is within
         * API_FMT_DOUBLES_MAX(n) */
        p += layout(r, ',', p) + 1;
        r = next;
    }
    /* the last number, its comma past the length */
    p += layout_call(r, ',', p);
    return (size_t)(p - out);
}
