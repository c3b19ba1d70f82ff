/* Decimal -> double, correctly rounded, in three tiers:
 *
 * 1. Exact (Clinger 1990): a mantissa w <= 2^53 and |q| <= 22 in w 10^q are both exact
 *    doubles, so one IEEE multiplication or division rounds the exact product once.
 * 2. Eisel-Lemire (Lemire, "Number parsing at a gigabyte per second", 2021), written from the
 *    paper's argument: for a mantissa of at most 19 digits, w 10^q = w 5^q 2^q. With w shifted
 *    to 64 significant bits and t(q), the truncated 128-bit significand of 5^q
 *    (api/text/gen_numparse_pow5.py), the top 64 bits of the 192-bit product w t(q) hold the
 *    53-bit significand, a rounding bit and 9 or 10 more bits. Truncating t(q) makes the
 *    computed product at most w units (of its last 64-bit word) below the true one, so it can
 *    only be wrong when a carry could ripple into the kept bits (the bits below the rounding
 *    bit all ones), or at an apparent exact tie that could really lie above. Both cases are
 *    detected and handed to tier 3; so are results outside the normal range (subnormals,
 *    overflow).
 * 3. strtod on a copy of the text (glibc's is exact, slow).
 *
 * Mantissas of more than 19 significant digits go straight to tier 3. */
#include "api/text/numparse.h"

#include <locale.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "api/text/numparse_pow5.inc"

__extension__ typedef unsigned __int128 u128;

static const double exact_pow10[23] = {
    1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
};

static double from_bits(uint64_t bits)
{
    double d;
    memcpy(&d, &bits, sizeof d);
    return d;
}

/* Tier 2. Returns 1 with *out set, 0 when it cannot decide. w < 10^19, w > 0. */
static int eisel_lemire(uint64_t w, int q, int neg, double *out)
{
    const uint64_t *t;
    uint64_t hi, lo, mant, sign = neg ? (uint64_t)1 << 63 : 0;
    int lz, upper;
    int64_t biased;
    u128 p;

    if (q < POW5_MIN) {
        /* w 10^q < 10^19 10^-343 = 1e-324, below half the smallest subnormal */
        *out = from_bits(sign);
        return 1;
    }
    if (q > POW5_MAX)
        return 0;
    t = POW5_T[q - POW5_MIN];
    lz = __builtin_clzll(w);
    w <<= lz;
    p = (u128)w * t[0];
    hi = (uint64_t)(p >> 64);
    lo = (uint64_t)p;
    if ((hi & 0x1FF) == 0x1FF && lo + w < lo) {
        /* the missing w t_low could carry into hi: add its high word */
        u128 p2 = (u128)w * t[1];
        uint64_t hi2 = (uint64_t)(p2 >> 64), lo2 = (uint64_t)p2;
        uint64_t sum = lo + hi2;
        if (sum < lo)
            hi++;
        lo = sum;
        /* still within w of a carry into the kept bits: undecided */
        if ((hi & 0x1FF) == 0x1FF && lo == UINT64_MAX && lo2 + w < lo2)
            return 0;
    }
    upper = (int)(hi >> 63);
    mant = hi >> (upper + 9);  /* 54 bits: significand and rounding bit */
    /* the computed value sits exactly on a tie with an even significand: the true value may
     * be just above it (round up) or on it (round down) */
    if (lo == 0 && (hi & 0x1FF) == 0 && (mant & 3) == 1)
        return 0;
    mant += mant & 1;
    mant >>= 1;
    /* value = hi 2^(1 - lz + floor(q log2 10)); its binary exponent: */
    biased = (int64_t)((q * 217706) >> 16) + 63 + upper - lz + 1023;
    if (mant >= (uint64_t)1 << 53) {
        mant >>= 1;
        biased++;
    }
    if (biased < 1 || biased > 2046)
        return 0;
    mant &= ((uint64_t)1 << 52) - 1;
    *out = from_bits(sign | ((uint64_t)biased << 52) | mant);
    return 1;
}

/* Tier 3: strtod on a NUL-terminated copy of s[0..len), with the locale's decimal point.
 * Returns 0, or -1 when out of memory. */
static int slow_parse(const char *s, size_t len, double *out)
{
    char small[128];
    char *buf = small;
    const char *dp = localeconv()->decimal_point;

    if (len + 1 > sizeof small) {
        buf = malloc(len + 1);
        if (buf == NULL)
            return -1;
    }
    memcpy(buf, s, len);
    buf[len] = '\0';
    if (dp != NULL && dp[0] != '.' && dp[0] != '\0' && dp[1] == '\0') {
        char *dot = memchr(buf, '.', len);
        if (dot != NULL)
            *dot = dp[0];
    }
    *out = strtod(buf, NULL);
    if (buf != small)
        free(buf);
    return 0;
}

/* If p[0..8) are eight ASCII digits, stores their value in *v and returns 1; else 0. Works
 * on the eight bytes as one little-endian word: every byte must be 0x30..0x3F (high nibble 3)
 * with a low nibble of at most 9 (adding 6 leaves the high nibble alone); then digit pairs,
 * quadruples and the two halves are combined by multiplications that never carry across the
 * lanes they work in (99 < 2^8, 9999 < 2^16). */
static int eight_digits(const char *p, uint64_t *v)
{
    const uint64_t hi = 0xF0F0F0F0F0F0F0F0u, threes = 0x3030303030303030u;
    uint64_t x;

    memcpy(&x, p, 8);
    if ((x & hi) != threes || ((x + 0x0606060606060606u) & hi) != threes)
        return 0;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    x = __builtin_bswap64(x);
#endif
    x -= threes;                                      /* byte i: digit i (first lowest) */
    x = ((x * 10) + (x >> 8)) & 0x00FF00FF00FF00FFu;  /* 16-bit lane j: digits 2j, 2j+1 */
    x = ((x * 100) + (x >> 16)) & 0x0000FFFF0000FFFFu; /* 32-bit lane j: 4 digits */
    *v = (x & 0xFFFFFFFFu) * 10000 + (x >> 32);
    return 1;
}

long api_parse_number(const char *s, const char *end, double *out)
{
    const char *p = s;
    uint64_t w = 0;
    int ndig = 0;       /* significant digits taken into w (leading zeros not counted) */
    int many = 0;       /* more than 19 significant digits */
    long dexp = 0;      /* decimal exponent adjustment from the fraction */
    long e = 0;
    int neg = 0;

    if (p < end && *p == '-') {
        neg = 1;
        p++;
    }
    if (p >= end || *p < '0' || *p > '9')
        return 0;
    if (*p == '0') {
        p++;
    } else {
        for (;;) {
            uint64_t v;
            if (ndig <= 11 && end - p >= 8 && eight_digits(p, &v)) {
                w = w * 100000000u + v;
                ndig += 8;
                p += 8;
                continue;
            }
            if (p >= end || *p < '0' || *p > '9')
                break;
            if (ndig < 19) {
                w = w * 10 + (uint64_t)(*p - '0');
                ndig++;
            } else {
                many = 1;
            }
            p++;
        }
        /* digits beyond 19 were dropped: they scale by 10 each (only when not many, since
         * then the slow path reads the text) */
    }
    if (p < end && *p == '.') {
        const char *f0;
        p++;
        f0 = p;
        for (;;) {
            uint64_t v;
            if (w != 0 && ndig <= 11 && end - p >= 8 && eight_digits(p, &v)) {
                w = w * 100000000u + v;
                ndig += 8;
                dexp -= 8;
                p += 8;
                continue;
            }
            if (p >= end || *p < '0' || *p > '9')
                break;
            if (w == 0 && *p == '0') {
                dexp--;
            } else if (ndig < 19) {
                w = w * 10 + (uint64_t)(*p - '0');
                ndig++;
                dexp--;
            } else {
                many = 1;
            }
            p++;
        }
        if (p == f0)
            return 0;
    }
    if (p < end && (*p == 'e' || *p == 'E')) {
        int eneg = 0;
        const char *e0;
        p++;
        if (p < end && (*p == '+' || *p == '-')) {
            eneg = *p == '-';
            p++;
        }
        e0 = p;
        while (p < end && *p >= '0' && *p <= '9') {
            if (e < 100000000L)
                e = e * 10 + (*p - '0');
            p++;
        }
        if (p == e0)
            return 0;
        if (eneg)
            e = -e;
    }
    if (!many) {
        long q = dexp + e;
        if (w == 0) {
            *out = neg ? -0.0 : 0.0;
            return (long)(p - s);
        }
        if (q >= -22 && q <= 22 && w <= ((uint64_t)1 << 53)) {
            double d = (double)w;
            d = q < 0 ? d / exact_pow10[-q] : d * exact_pow10[q];
            *out = neg ? -d : d;
            return (long)(p - s);
        }
        if (q >= -100000 && q <= 100000 && eisel_lemire(w, (int)q, neg, out))
            return (long)(p - s);
    }
    if (slow_parse(s, (size_t)(p - s), out) != 0)
        return -1;
    return (long)(p - s);
}
