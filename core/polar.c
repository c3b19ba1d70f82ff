/* Polar form of complex arrays: |z|, 20 log10 |z| and arg z in degrees, as a bode curve
 * needs them at every frequency. The C library's hypot, log10 and atan2 cost ~25 ns a point
 * together; here one pass does the three with shared steps, four points at a time where the
 * processor has AVX2 and FMA, with a portable path that makes the same bits everywhere else.
 *
 * Every step is an IEEE operation (add, multiply, divide, square root, fused multiply-add,
 * comparison and selection, integer work on the bit patterns), written in the same order in
 * both paths, so that the two round identically: a test compares them bit for bit. (On a
 * processor without FMA the portable path's fma() is the C library's exact software one:
 * the same bits, slowly.)
 *
 * Scaling. Let M and m be the larger and smaller of |re| and |im|, and 2^E <= M < 2^(E+1).
 * Multiplying both by 2^-E (exact) gives X in [1, 2) and Y = m 2^-E <= X; |z| = 2^E
 * sqrt(X^2 + Y^2) and the angle depends only on Y / X. Valid lanes have a normal M below
 * 2^1023, so 2^-E and 2^E are normal doubles; the others are special (see polar.h).
 *
 * Squared magnitude as two doubles. p + pe = X^2 and q + qe = Y^2 exactly (pe, qe by FMA);
 * s = p + q with its rounding error q - (s - p) (exact, as p >= q); lo gathers the three
 * errors, so s + lo = X^2 + Y^2 within about 2^-105 s. s is in [1, 8).
 *
 * Magnitude. r = sqrt(s) rounded; s - r^2 is computed exactly by one FMA, and with lo gives
 * d = s + lo - r^2; then r + d / (2r) is within a few units of 2^-104 r of sqrt(s + lo) (the
 * next term of the expansion, -d^2 / (8 r^3), is below 2^-106 r), rounded once: the
 * magnitude is within half a unit of the last place (plus that tiny amount). d / (2r) is
 * formed as d r (0.5 / s), a correction of at most 2^-52 r whose own relative error of a few
 * units of 2^-53 does not matter.
 *
 * Decibels. 20 log10 |z| = 10 log10 (s + lo) + 20 E log10 2. Write s = 2^k w with w in
 * [sqrt(1/2), 2 sqrt(1/2)) (k from the bit pattern of s, exact) and f = w - 1 (exact, by
 * Sterbenz's lemma). Then ln w = ln(1 + f) = 2 atanh(u) with u = f / (2 + f), |u| <= 0.1716,
 * and this identity (from f = 2u / (1 - u)):
 *     ln(1 + f) = f - f^2/2 + u (f^2/2 + z G(z)),   z = u^2,
 * G being the series 2 (1/3 + z/5 + z^2/7 + ...) fitted by a polynomial of degree 7
 * (core/gen_polar_coeffs.py: error of z G below 2^-59). f - f^2/2 is kept as two doubles
 * (f^2/2 split by FMA, the subtraction's error recovered exactly since f^2/2 <= |f| / 4), and
 * the small term u (...) is at most 0.046 of the total: its relative error, a few units of
 * 2^-53 (the division and 2 + f, the sum and the product), is up to about 2^-56.5 of the
 * result. ln(1 + lo / s) = lo / s to far below 2^-104. So ln(s + lo) = k ln 2 + L with L
 * known to about 2^-56.5 of itself (that small term), and
 *     dB = K A + L B,   K = k + 2E, A = 10 log10 2, B = 10 / ln 10,
 * A and B as two doubles each, the products split by FMA, summed so that only the last
 * addition rounds: within half a unit of the last place plus about a tenth of one (from the
 * small term).
 * Near 0 dB (|z| near 1, K = 0) every term is relative to f, so the error stays relative.
 *
 * Degrees. With t = Y / X in [0, 1], the angle of X + iY is atan(t); for t above tan(pi/8),
 * atan(t) = 45 deg + atan(t'), t' = (Y - X) / (Y + X) in [-0.4143, 0]. Both the quotient's
 * numerator and denominator are formed with their rounding errors (exact two-sums), and the
 * quotient's own remainder nu - t de is exact by FMA, so t + tl is the ratio to about 2^-104.
 * atan(t + tl) = t + t z H(z) + tl / (1 + z), z = t^2, with H of degree 11 (error of z H
 * below 2^-57: within 1/16 of the last place). Converted to degrees by 180 / pi as two
 * doubles, the angle is
 *     N + sigma D,   N in {0, 45, 90, 135, 180} (exact), sigma = +-1, |D| <= 22.5 deg,
 * from which of |re| and |im| is larger (90 - angle), the sign of re (180 - angle) and the
 * reduction (45 + angle), and the sign of im is put on last, as atan2 does (including
 * arg(-1 - 0i) = -180). The sum N + D is split exactly (|N| >= |D| or N = 0) and rounds
 * once: within half a unit of the last place plus about a tenth of one (the roundings of the
 * polynomial's terms and of D's low part).
 *
 * tests/core/test_polar.c measures all three against mpmath at 60 digits
 * (tests/fixtures/polar.txt) and against long double on random points: at most 0.500, 0.59
 * and 0.57 units in the last place (0.500, 0.604, 0.625 on 10^6 points), where the C
 * library's route (hypot, 20 log10 of the rounded magnitude, atan2 times 180 / pi) is up to
 * 0.55, 5.1 and 1.7 off. */
#include "core/polar.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "core/polar_coeffs.inc"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define POLAR_AVX2 1
#endif

/* The portable path's sums and products must round one at a time, as the vector path's
 * do: no contraction into fused multiply-adds other than the fma() calls written. (GCC in
 * ISO C mode, which the build uses, does not contract; the pragma tells other compilers.) */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

#define ABS_MASK UINT64_C(0x7fffffffffffffff)
#define SIGN_MASK UINT64_C(0x8000000000000000)
/* biased exponents of the larger part that a lane handles: normal, below 2^1023 */
#define EXP_LAST_VALID 2045
/* 2^52 + 2^51: adding a small integer to its bit pattern gives that double plus it */
#define INT_TO_DOUBLE_MAGIC UINT64_C(0x4338000000000000)
#define INT_TO_DOUBLE_BIAS 0x1.8p52

#define LOG_TERMS (sizeof POLAR_LOG_G / sizeof POLAR_LOG_G[0])
#define ATAN_TERMS (sizeof POLAR_ATAN_H / sizeof POLAR_ATAN_H[0])

static uint64_t bits_of(double x)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static double double_of(uint64_t b)
{
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

/* Whether core_polar's main path takes re + i im: the larger part is a normal double below
 * 2^1023, by its biased exponent (see polar.h). */
static int lane_is_valid(double re, double im)
{
    uint64_t ai = bits_of(re) & ABS_MASK, bi = bits_of(im) & ABS_MASK;
    uint64_t e = (ai > bi ? ai : bi) >> 52;
    return e >= 1 && e <= EXP_LAST_VALID;
}

/* A special lane, through the C library (see polar.h). */
static void lane_special(double re, double im, double *mag, double *db, double *deg)
{
    if (!isfinite(re) || !isfinite(im)) {
        *mag = INFINITY;
        *db = INFINITY;
        *deg = NAN;
        return;
    }
    double a = hypot(re, im);
    *mag = a;
    *db = 20.0 * log10(a);
    *deg = re == 0.0 && im == 0.0 ? NAN : atan2(im, re) * (180.0 / M_PI);
}

/* A valid lane, the portable way: each line is one of the vector path's steps. */
static void lane_portable(double re, double im, double *mag, double *db, double *deg)
{
    uint64_t ai = bits_of(re) & ABS_MASK, bi = bits_of(im) & ABS_MASK;
    int swap = bi > ai;
    uint64_t mxb = swap ? bi : ai, mnb = swap ? ai : bi;
    uint64_t e = mxb >> 52;
    double down = double_of((UINT64_C(2046) - e) << 52); /* 2^-E */
    double X = double_of(mxb) * down, Y = double_of(mnb) * down;

    /* s + lo = X^2 + Y^2 */
    double p = X * X, pe = fma(X, X, -p);
    double q = Y * Y, qe = fma(Y, Y, -q);
    double s = p + q;
    double lo = (q - (s - p)) + (pe + qe);
    double inv = 1.0 / s;

    double r = sqrt(s);
    double d = fma(-r, r, s) + lo;
    *mag = (r + (d * r) * (0.5 * inv)) * double_of(e << 52);

    /* s = 2^k w, f = w - 1 */
    uint64_t sb = bits_of(s);
    uint64_t k = (sb - bits_of(POLAR_SQRT_HALF)) >> 52;
    double f = double_of(sb - (k << 52)) - 1.0;
    double u = f / (2.0 + f);
    double z = u * u;
    double g = POLAR_LOG_G[0];
    for (size_t i = 1; i < LOG_TERMS; i++)
        g = fma(g, z, POLAR_LOG_G[i]);
    double hf = 0.5 * f, hh = hf * f, hl = fma(hf, f, -hh);
    double t_log = u * (hh + z * g);
    double lh = f - hh;
    double ll = ((((f - lh) - hh) - hl) + t_log) + lo * inv;
    double kk = (double)((int64_t)k + 2 * (int64_t)e - 2046);
    double kh = kk * POLAR_DB_PER_OCTAVE_HI;
    double klo = fma(kk, POLAR_DB_PER_OCTAVE_LO, fma(kk, POLAR_DB_PER_OCTAVE_HI, -kh));
    double ph = lh * POLAR_DB_PER_NEPER_HI;
    double plo = fma(lh, POLAR_DB_PER_NEPER_HI, -ph) +
                 fma(lh, POLAR_DB_PER_NEPER_LO, ll * POLAR_DB_PER_NEPER_HI);
    double sh = kh + ph;
    *db = sh + ((ph - (sh - kh)) + (klo + plo));

    /* the angle of X + iY */
    int big = Y > X * POLAR_TAN_PI_8;
    double nu_r = Y - X, de_r = Y + X;
    double nu = big ? nu_r : Y, de = big ? de_r : X;
    double nl = big ? Y - (nu_r + X) : 0.0, dl = big ? Y - (de_r - X) : 0.0;
    double t = nu / de;
    double tl = ((fma(-t, de, nu) + nl) - t * dl) / de;
    double z2 = t * t;
    double h = POLAR_ATAN_H[0];
    for (size_t i = 1; i < ATAN_TERMS; i++)
        h = fma(h, z2, POLAR_ATAN_H[i]);
    double tl2 = tl - tl * z2;
    double th = t * POLAR_DEG_PER_RAD_HI;
    double dlo = fma(t, POLAR_DEG_PER_RAD_HI, -th) +
                 (fma(t, POLAR_DEG_PER_RAD_LO, tl2 * POLAR_DEG_PER_RAD_HI) +
                  (t * (z2 * h)) * POLAR_DEG_PER_RAD_HI);
    int neg = (bits_of(re) & SIGN_MASK) != 0;
    if (swap != neg) {
        th = -th;
        dlo = -dlo;
    }
    double b45 = big ? 45.0 : 0.0;
    double n = swap ? (neg ? 90.0 + b45 : 90.0 - b45) : (neg ? 180.0 - b45 : b45);
    double sum = n + th;
    double res = sum + ((th - (sum - n)) + dlo);
    *deg = double_of(bits_of(res) | (bits_of(im) & SIGN_MASK));
}

/* Writes the values of z[0..n) to the outputs (none NULL), the portable way. */
static void run_portable(const double complex *z, size_t n, double *mag, double *db,
                         double *deg)
{
    for (size_t k = 0; k < n; k++) {
        double re = creal(z[k]), im = cimag(z[k]);
        if (lane_is_valid(re, im))
            lane_portable(re, im, &mag[k], &db[k], &deg[k]);
        else
            lane_special(re, im, &mag[k], &db[k], &deg[k]);
    }
}

#ifdef POLAR_AVX2
#define AVX2_FMA __attribute__((target("avx2,fma")))

typedef __m256d v4d;
typedef __m256i v4i;

static inline AVX2_FMA v4d as_d(v4i x)
{
    return _mm256_castsi256_pd(x);
}

static inline AVX2_FMA v4i as_i(v4d x)
{
    return _mm256_castpd_si256(x);
}

static inline AVX2_FMA v4d dset(double x)
{
    return _mm256_set1_pd(x);
}

static inline AVX2_FMA v4i iset(uint64_t x)
{
    return _mm256_set1_epi64x((long long)x);
}

/* mask ? b : a, lanewise (mask lanes all ones or all zeros) */
static inline AVX2_FMA v4d dsel(v4d mask, v4d b, v4d a)
{
    return _mm256_blendv_pd(a, b, mask);
}

/* Four points from z (eight doubles, re and im alternating) into m, d, g: lane_portable
 * step for step. Returns the mask (bit i for point i) of the points that are not valid;
 * their outputs are unspecified (computed from 1 + 0i). */
static inline AVX2_FMA int block_avx2(const double *z, double *m, double *d, double *g)
{
    v4d lo2 = _mm256_loadu_pd(z), hi2 = _mm256_loadu_pd(z + 4);
    /* (r0 i0 r1 i1), (r2 i2 r3 i3) -> (r0 r2 r1 r3), (i0 i2 i1 i3) -> in order */
    v4d re = _mm256_permute4x64_pd(_mm256_unpacklo_pd(lo2, hi2), 0xd8);
    v4d im = _mm256_permute4x64_pd(_mm256_unpackhi_pd(lo2, hi2), 0xd8);
    v4i ai = _mm256_and_si256(as_i(re), iset(ABS_MASK));
    v4i bi = _mm256_and_si256(as_i(im), iset(ABS_MASK));
    v4i swap = _mm256_cmpgt_epi64(bi, ai);
    v4i mxb = _mm256_blendv_epi8(ai, bi, swap), mnb = _mm256_blendv_epi8(bi, ai, swap);
    v4i e = _mm256_srli_epi64(mxb, 52);
    v4i valid = _mm256_and_si256(_mm256_cmpgt_epi64(e, _mm256_setzero_si256()),
                                 _mm256_cmpgt_epi64(iset(EXP_LAST_VALID + 1), e));
    int invalid = ~_mm256_movemask_pd(as_d(valid)) & 0xf;
    if (invalid != 0) {
        /* computed as 1 + 0i, overwritten by the caller */
        mxb = _mm256_blendv_epi8(iset(bits_of(1.0)), mxb, valid);
        mnb = _mm256_and_si256(mnb, valid);
        e = _mm256_srli_epi64(mxb, 52);
    }
    v4d down = as_d(_mm256_slli_epi64(_mm256_sub_epi64(iset(2046), e), 52));
    v4d X = _mm256_mul_pd(as_d(mxb), down), Y = _mm256_mul_pd(as_d(mnb), down);

    v4d p = _mm256_mul_pd(X, X), pe = _mm256_fmsub_pd(X, X, p);
    v4d q = _mm256_mul_pd(Y, Y), qe = _mm256_fmsub_pd(Y, Y, q);
    v4d s = _mm256_add_pd(p, q);
    v4d lo = _mm256_add_pd(_mm256_sub_pd(q, _mm256_sub_pd(s, p)), _mm256_add_pd(pe, qe));
    v4d inv = _mm256_div_pd(dset(1.0), s);

    v4d r = _mm256_sqrt_pd(s);
    v4d dd = _mm256_add_pd(_mm256_fnmadd_pd(r, r, s), lo);
    v4d mag = _mm256_mul_pd(
        _mm256_add_pd(r, _mm256_mul_pd(_mm256_mul_pd(dd, r), _mm256_mul_pd(dset(0.5), inv))),
        as_d(_mm256_slli_epi64(e, 52)));
    _mm256_storeu_pd(m, mag);

    v4i sb = as_i(s);
    v4i k = _mm256_srli_epi64(_mm256_sub_epi64(sb, iset(bits_of(POLAR_SQRT_HALF))), 52);
    v4d f = _mm256_sub_pd(as_d(_mm256_sub_epi64(sb, _mm256_slli_epi64(k, 52))), dset(1.0));
    v4d u = _mm256_div_pd(f, _mm256_add_pd(dset(2.0), f));
    v4d zz = _mm256_mul_pd(u, u);
    v4d gg = dset(POLAR_LOG_G[0]);
    for (size_t i = 1; i < LOG_TERMS; i++)
        gg = _mm256_fmadd_pd(gg, zz, dset(POLAR_LOG_G[i]));
    v4d hf = _mm256_mul_pd(dset(0.5), f);
    v4d hh = _mm256_mul_pd(hf, f), hl = _mm256_fmsub_pd(hf, f, hh);
    v4d t_log = _mm256_mul_pd(u, _mm256_add_pd(hh, _mm256_mul_pd(zz, gg)));
    v4d lh = _mm256_sub_pd(f, hh);
    v4d ll = _mm256_add_pd(
        _mm256_add_pd(_mm256_sub_pd(_mm256_sub_pd(_mm256_sub_pd(f, lh), hh), hl), t_log),
        _mm256_mul_pd(lo, inv));
    v4i ki = _mm256_add_epi64(k, _mm256_sub_epi64(_mm256_add_epi64(e, e), iset(2046)));
    v4d kk = _mm256_sub_pd(as_d(_mm256_add_epi64(ki, iset(INT_TO_DOUBLE_MAGIC))),
                           dset(INT_TO_DOUBLE_BIAS));
    v4d kh = _mm256_mul_pd(kk, dset(POLAR_DB_PER_OCTAVE_HI));
    v4d klo = _mm256_fmadd_pd(kk, dset(POLAR_DB_PER_OCTAVE_LO),
                              _mm256_fmsub_pd(kk, dset(POLAR_DB_PER_OCTAVE_HI), kh));
    v4d ph = _mm256_mul_pd(lh, dset(POLAR_DB_PER_NEPER_HI));
    v4d plo = _mm256_add_pd(_mm256_fmsub_pd(lh, dset(POLAR_DB_PER_NEPER_HI), ph),
                            _mm256_fmadd_pd(lh, dset(POLAR_DB_PER_NEPER_LO),
                                            _mm256_mul_pd(ll, dset(POLAR_DB_PER_NEPER_HI))));
    v4d sh = _mm256_add_pd(kh, ph);
    v4d db = _mm256_add_pd(sh, _mm256_add_pd(_mm256_sub_pd(ph, _mm256_sub_pd(sh, kh)),
                                             _mm256_add_pd(klo, plo)));
    _mm256_storeu_pd(d, db);

    v4d big = _mm256_cmp_pd(Y, _mm256_mul_pd(X, dset(POLAR_TAN_PI_8)), _CMP_GT_OQ);
    v4d nu_r = _mm256_sub_pd(Y, X), de_r = _mm256_add_pd(Y, X);
    v4d nu = dsel(big, nu_r, Y), de = dsel(big, de_r, X);
    v4d nl = _mm256_and_pd(big, _mm256_sub_pd(Y, _mm256_add_pd(nu_r, X)));
    v4d dl = _mm256_and_pd(big, _mm256_sub_pd(Y, _mm256_sub_pd(de_r, X)));
    v4d t = _mm256_div_pd(nu, de);
    v4d tl = _mm256_div_pd(
        _mm256_sub_pd(_mm256_add_pd(_mm256_fnmadd_pd(t, de, nu), nl), _mm256_mul_pd(t, dl)),
        de);
    v4d z2 = _mm256_mul_pd(t, t);
    v4d h = dset(POLAR_ATAN_H[0]);
    for (size_t i = 1; i < ATAN_TERMS; i++)
        h = _mm256_fmadd_pd(h, z2, dset(POLAR_ATAN_H[i]));
    v4d tl2 = _mm256_sub_pd(tl, _mm256_mul_pd(tl, z2));
    v4d th = _mm256_mul_pd(t, dset(POLAR_DEG_PER_RAD_HI));
    v4d dlo = _mm256_add_pd(
        _mm256_fmsub_pd(t, dset(POLAR_DEG_PER_RAD_HI), th),
        _mm256_add_pd(_mm256_fmadd_pd(t, dset(POLAR_DEG_PER_RAD_LO),
                                      _mm256_mul_pd(tl2, dset(POLAR_DEG_PER_RAD_HI))),
                      _mm256_mul_pd(_mm256_mul_pd(t, _mm256_mul_pd(z2, h)),
                                    dset(POLAR_DEG_PER_RAD_HI))));
    v4i neg = _mm256_cmpgt_epi64(_mm256_setzero_si256(), as_i(re));
    v4d flip = as_d(_mm256_and_si256(_mm256_xor_si256(swap, neg), iset(SIGN_MASK)));
    th = _mm256_xor_pd(th, flip);
    dlo = _mm256_xor_pd(dlo, flip);
    v4d b45 = _mm256_and_pd(big, dset(45.0));
    v4d n_swap = dsel(as_d(neg), _mm256_add_pd(dset(90.0), b45), _mm256_sub_pd(dset(90.0), b45));
    v4d n_keep = dsel(as_d(neg), _mm256_sub_pd(dset(180.0), b45), b45);
    v4d n = dsel(as_d(swap), n_swap, n_keep);
    v4d sum = _mm256_add_pd(n, th);
    v4d res = _mm256_add_pd(sum, _mm256_add_pd(_mm256_sub_pd(th, _mm256_sub_pd(sum, n)), dlo));
    _mm256_storeu_pd(g, _mm256_or_pd(res, _mm256_and_pd(im, as_d(iset(SIGN_MASK)))));
    return invalid;
}

/* run_portable's work with block_avx2 for each four points. */
static AVX2_FMA void run_avx2(const double complex *z, size_t n, double *mag, double *db,
                              double *deg)
{
    size_t k = 0;
    for (; k + 4 <= n; k += 4) {
        int invalid = block_avx2((const double *)(z + k), mag + k, db + k, deg + k);
        for (int i = 0; invalid != 0; i++, invalid >>= 1)
            if (invalid & 1)
                lane_special(creal(z[k + i]), cimag(z[k + i]), &mag[k + i], &db[k + i],
                             &deg[k + i]);
    }
    if (k < n) {
        /* the last one to three points, padded with ones */
        double pad[8] = {1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0};
        double m4[4], d4[4], g4[4];
        size_t left = n - k;
        memcpy(pad, z + k, left * sizeof *z);
        block_avx2(pad, m4, d4, g4);
        for (size_t i = 0; i < left; i++) {
            double re = pad[2 * i], im = pad[2 * i + 1];
            if (lane_is_valid(re, im)) {
                mag[k + i] = m4[i];
                db[k + i] = d4[i];
                deg[k + i] = g4[i];
            } else {
                lane_special(re, im, &mag[k + i], &db[k + i], &deg[k + i]);
            }
        }
    }
}
#endif

int core_polar_vectorized(void)
{
#ifdef POLAR_AVX2
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
    return 0;
#endif
}

typedef void (*polar_run)(const double complex *, size_t, double *, double *, double *);

/* run over z[0..n) with NULL outputs written to scratch, CHUNK points at a time. */
#define CHUNK 256

static void polar_with(polar_run run, const double complex *z, size_t n, double *mag,
                       double *db, double *deg)
{
    if (mag != NULL && db != NULL && deg != NULL) {
        run(z, n, mag, db, deg);
        return;
    }
    double scratch[3][CHUNK];
    for (size_t k = 0; k < n; k += CHUNK) {
        size_t len = n - k < CHUNK ? n - k : CHUNK;
        run(z + k, len, mag ? mag + k : scratch[0], db ? db + k : scratch[1],
            deg ? deg + k : scratch[2]);
    }
}

void core_polar_portable(const double complex *z, size_t n, double *mag, double *db,
                         double *deg)
{
    polar_with(run_portable, z, n, mag, db, deg);
}

void core_polar(const double complex *z, size_t n, double *mag, double *db, double *deg)
{
#ifdef POLAR_AVX2
    if (core_polar_vectorized()) {
        polar_with(run_avx2, z, n, mag, db, deg);
        return;
    }
#endif
    polar_with(run_portable, z, n, mag, db, deg);
}
