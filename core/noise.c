/* Seeded Gaussian noise reproducing numpy.random.RandomState: MT19937 (Matsumoto and
 * Nishimura, 1998) with the init_genrand seeding, 53-bit doubles, and the polar method of
 * Marsaglia that numpy's legacy generator uses, second value cached. */
#include "core/noise.h"

#include <assert.h>
#include <math.h>

enum { MT_N = 624, MT_M = 397 };

#define MT_MATRIX_A 0x9908b0dfU
#define MT_UPPER 0x80000000U
#define MT_LOWER 0x7fffffffU

void core_rng_seed(core_rng *rng, uint32_t seed)
{
    rng->mt[0] = seed;
    for (int i = 1; i < MT_N; i++) {
        uint32_t prev = rng->mt[i - 1];
        rng->mt[i] = 1812433253U * (prev ^ (prev >> 30)) + (uint32_t)i;
    }
    rng->index = MT_N; /* the first draw regenerates the whole state */
    rng->has_gauss = 0;
    rng->gauss = 0.0;
}

/* One step of the recurrence: the upper bit of a and the lower 31 of b, twisted, xored into
 * c. */
static uint32_t twist_word(uint32_t a, uint32_t b, uint32_t c)
{
    uint32_t y = (a & MT_UPPER) | (b & MT_LOWER);
    return c ^ (y >> 1) ^ ((0U - (y & 1U)) & MT_MATRIX_A);
}

/* Regenerates the 624 words of state (the "twist"), in place and in order, so words past
 * i + M - N are already the new ones, as in the reference code; the index arithmetic
 * modulo N is split into three loops. */
static void twist(core_rng *rng)
{
    uint32_t *mt = rng->mt;
    int i = 0;
    for (; i < MT_N - MT_M; i++)
        mt[i] = twist_word(mt[i], mt[i + 1], mt[i + MT_M]);
    for (; i < MT_N - 1; i++)
        mt[i] = twist_word(mt[i], mt[i + 1], mt[i + MT_M - MT_N]);
    mt[MT_N - 1] = twist_word(mt[MT_N - 1], mt[0], mt[MT_M - 1]);
    rng->index = 0;
}

static inline uint32_t next_u32(core_rng *rng)
{
    assert(rng->index >= 0 && rng->index <= MT_N);
    if (rng->index >= MT_N)
        twist(rng);
    uint32_t y = rng->mt[rng->index++];
    y ^= y >> 11;
    y ^= (y << 7) & 0x9d2c5680U;
    y ^= (y << 15) & 0xefc60000U;
    y ^= y >> 18;
    return y;
}

static inline double next_double(core_rng *rng)
{
    /* 27 high bits of the first draw and 26 of the second: a 53-bit integer over 2^53. */
    uint32_t a = next_u32(rng) >> 5;
    uint32_t b = next_u32(rng) >> 6;
    return ((double)a * 67108864.0 + (double)b) * 0x1p-53;
}

static inline double next_gauss(core_rng *rng)
{
    if (rng->has_gauss) {
        double cached = rng->gauss;
        rng->has_gauss = 0;
        rng->gauss = 0.0;
        return cached;
    }
    double x1, x2, r2;
    do {
        x1 = 2.0 * next_double(rng) - 1.0;
        x2 = 2.0 * next_double(rng) - 1.0;
        r2 = x1 * x1 + x2 * x2;
    } while (r2 >= 1.0 || r2 == 0.0);
    double f = sqrt(-2.0 * log(r2) / r2);
    rng->gauss = f * x1;
    rng->has_gauss = 1;
    return f * x2;
}

uint32_t core_rng_u32(core_rng *rng)
{
    return next_u32(rng);
}

double core_rng_double(core_rng *rng)
{
    return next_double(rng);
}

double core_rng_gauss(core_rng *rng)
{
    return next_gauss(rng);
}

void core_noise_normal(core_rng *rng, double mean, double std, double *x, size_t n)
{
    for (size_t k = 0; k < n; k++) {
        double g = next_gauss(rng);
        x[k] = mean + std * g;
    }
}

double core_noise_std_from_psd(double psd, double dt)
{
    return sqrt(psd * M_PI / dt);
}
