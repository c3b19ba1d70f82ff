/* SHA-256 as specified in FIPS 180-4, section 6.2. */
#include "api/sha256.h"

#include <assert.h>
#include <stdatomic.h>
#include <string.h>

#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__)
#define HAVE_SHANI_CODE 1
#include <cpuid.h>
#include <immintrin.h>
#else
#define HAVE_SHANI_CODE 0
#endif

/* FIPS 180-4 section 4.2.2: the first 32 bits of the fractional parts of the cube roots of
 * the first 64 primes. */
static const uint32_t K[64] = {
    0x428a2f98u, 0x71374491u, 0xb5c0fbcfu, 0xe9b5dba5u, 0x3956c25bu, 0x59f111f1u,
    0x923f82a4u, 0xab1c5ed5u, 0xd807aa98u, 0x12835b01u, 0x243185beu, 0x550c7dc3u,
    0x72be5d74u, 0x80deb1feu, 0x9bdc06a7u, 0xc19bf174u, 0xe49b69c1u, 0xefbe4786u,
    0x0fc19dc6u, 0x240ca1ccu, 0x2de92c6fu, 0x4a7484aau, 0x5cb0a9dcu, 0x76f988dau,
    0x983e5152u, 0xa831c66du, 0xb00327c8u, 0xbf597fc7u, 0xc6e00bf3u, 0xd5a79147u,
    0x06ca6351u, 0x14292967u, 0x27b70a85u, 0x2e1b2138u, 0x4d2c6dfcu, 0x53380d13u,
    0x650a7354u, 0x766a0abbu, 0x81c2c92eu, 0x92722c85u, 0xa2bfe8a1u, 0xa81a664bu,
    0xc24b8b70u, 0xc76c51a3u, 0xd192e819u, 0xd6990624u, 0xf40e3585u, 0x106aa070u,
    0x19a4c116u, 0x1e376c08u, 0x2748774cu, 0x34b0bcb5u, 0x391c0cb3u, 0x4ed8aa4au,
    0x5b9cca4fu, 0x682e6ff3u, 0x748f82eeu, 0x78a5636fu, 0x84c87814u, 0x8cc70208u,
    0x90befffau, 0xa4506cebu, 0xbef9a3f7u, 0xc67178f2u,
};

static uint32_t rotr(uint32_t x, unsigned n)
{
    return (x >> n) | (x << (32u - n));
}

static uint32_t load_be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) |
           (uint32_t)p[3];
}

static void store_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

/* One 512-bit block into the hash state (FIPS 180-4 6.2.2), in portable C. */
static void compress_block(uint32_t h[8], const uint8_t block[64])
{
    uint32_t w[64];
    for (int t = 0; t < 16; t++)
        w[t] = load_be32(block + 4 * t);
    for (int t = 16; t < 64; t++) {
        uint32_t s0 = rotr(w[t - 15], 7) ^ rotr(w[t - 15], 18) ^ (w[t - 15] >> 3);
        uint32_t s1 = rotr(w[t - 2], 17) ^ rotr(w[t - 2], 19) ^ (w[t - 2] >> 10);
        w[t] = w[t - 16] + s0 + w[t - 7] + s1;
    }
    uint32_t a = h[0], b = h[1], c = h[2], d = h[3];
    uint32_t e = h[4], f = h[5], g = h[6], hh = h[7];
    for (int t = 0; t < 64; t++) {
        uint32_t S1 = rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25);
        uint32_t ch = (e & f) ^ (~e & g);
        uint32_t t1 = hh + S1 + ch + K[t] + w[t];
        uint32_t S0 = rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22);
        uint32_t maj = (a & b) ^ (a & c) ^ (b & c);
        uint32_t t2 = S0 + maj;
        hh = g;
        g = f;
        f = e;
        e = d + t1;
        d = c;
        c = b;
        b = a;
        a = t1 + t2;
    }
    h[0] += a;
    h[1] += b;
    h[2] += c;
    h[3] += d;
    h[4] += e;
    h[5] += f;
    h[6] += g;
    h[7] += hh;
}

/* nblocks consecutive 64-byte blocks into h, portable C. */
static void compress_portable(uint32_t h[8], const uint8_t *blocks, size_t nblocks)
{
    for (size_t i = 0; i < nblocks; i++)
        compress_block(h, blocks + 64 * i);
}

#if HAVE_SHANI_CODE
/* nblocks consecutive 64-byte blocks into h with the SHA extensions (Intel SDM vol. 2:
 * SHA256RNDS2, SHA256MSG1, SHA256MSG2).
 *
 * SHA256RNDS2 does two rounds of FIPS 180-4 6.2.2 step 3. Its state operands are packed in
 * 32-bit lanes, highest lane first: one register holds A, B, E, F, the other C, D, G, H; the
 * low two lanes of the implicit third operand hold W_t + K_t for the two rounds (the lower
 * lane first). It returns the new A, B, E, F; the new C, D, G, H is the old A, B, E, F, so
 * two registers that swap roles every call carry the whole state.
 *
 * The schedule W_16..W_63 goes four words at a time, lanes ascending with t. SHA256MSG1(X, Y)
 * gives W_t + sigma0(W_t+1) for the four words of X (Y supplies W_t+4); adding W_t+9..W_t+12
 * and SHA256MSG2 with W_t+14, W_t+15 (the top lanes of its second operand) gives
 * W_t+16..W_t+19, sigma1 of the first two new words feeding the last two. */
__attribute__((target("sha,sse4.1,ssse3"))) static void
compress_shani(uint32_t h[8], const uint8_t *blocks, size_t nblocks)
{
    /* in each 32-bit lane, bytes in reverse order: big-endian words to native */
    const __m128i bswap = _mm_set_epi8(12, 13, 14, 15, 8, 9, 10, 11, 4, 5, 6, 7, 0, 1, 2, 3);
    __m128i abef = _mm_set_epi32((int)h[0], (int)h[1], (int)h[4], (int)h[5]);
    __m128i cdgh = _mm_set_epi32((int)h[2], (int)h[3], (int)h[6], (int)h[7]);

    for (size_t blk = 0; blk < nblocks; blk++) {
        const uint8_t *p = blocks + 64 * blk;
        __m128i x[4]; /* x[g % 4]: W_4g .. W_4g+3 */
        __m128i abef0 = abef, cdgh0 = cdgh;

        for (int i = 0; i < 4; i++)
            x[i] = _mm_shuffle_epi8(_mm_loadu_si128((const __m128i *)(const void *)(p + 16 * i)),
                                    bswap);
#pragma GCC unroll 16
        for (int g = 0; g < 16; g++) {
            if (g >= 4) {
                /* x[g % 4] holds W_4g-16..; the others W_4g-12.., W_4g-8.., W_4g-4.. */
                __m128i w16 = x[g & 3], w12 = x[(g + 1) & 3], w8 = x[(g + 2) & 3],
                        w4 = x[(g + 3) & 3];
                __m128i t = _mm_sha256msg1_epu32(w16, w12);
                t = _mm_add_epi32(t, _mm_alignr_epi8(w4, w8, 4));
                x[g & 3] = _mm_sha256msg2_epu32(t, w4);
            }
            __m128i wk = _mm_add_epi32(x[g & 3],
                                       _mm_loadu_si128((const __m128i *)(const void *)(K + 4 * g)));
            cdgh = _mm_sha256rnds2_epu32(cdgh, abef, wk);
            /* cdgh now holds the new A, B, E, F; the old abef is the new C, D, G, H */
            abef = _mm_sha256rnds2_epu32(abef, cdgh, _mm_shuffle_epi32(wk, 0x0e));
        }
        abef = _mm_add_epi32(abef, abef0);
        cdgh = _mm_add_epi32(cdgh, cdgh0);
    }
    uint32_t lo[4], hi[4];
    _mm_storeu_si128((__m128i *)(void *)lo, abef); /* lanes F, E, B, A */
    _mm_storeu_si128((__m128i *)(void *)hi, cdgh); /* lanes H, G, D, C */
    h[0] = lo[3];
    h[1] = lo[2];
    h[2] = hi[3];
    h[3] = hi[2];
    h[4] = lo[1];
    h[5] = lo[0];
    h[6] = hi[1];
    h[7] = hi[0];
}

/* 1 when this CPU has SHA (CPUID leaf 7, EBX bit 29), SSE4.1 and SSSE3 (leaf 1, ECX bits
 * 19 and 9), else 0. */
static int cpu_has_shani(void)
{
    unsigned a, b, c, d;
    if (__get_cpuid(1, &a, &b, &c, &d) == 0)
        return 0;
    if ((c & (1u << 19)) == 0 || (c & (1u << 9)) == 0)
        return 0;
    if (__get_cpuid_max(0, NULL) < 7)
        return 0;
    __cpuid_count(7, 0, a, b, c, d);
    return (b & (1u << 29)) != 0;
}
#endif

/* The implementation in use: 0 not chosen yet, else an api_sha256_impl value. */
static atomic_int chosen;

static int detect(void)
{
#if HAVE_SHANI_CODE
    if (cpu_has_shani())
        return API_SHA256_SHANI;
#endif
    return API_SHA256_PORTABLE;
}

int api_sha256_select(int impl)
{
    if (impl == API_SHA256_AUTO) {
        atomic_store_explicit(&chosen, detect(), memory_order_relaxed);
        return 0;
    }
    if (impl == API_SHA256_PORTABLE ||
        (impl == API_SHA256_SHANI && detect() == API_SHA256_SHANI)) {
        atomic_store_explicit(&chosen, impl, memory_order_relaxed);
        return 0;
    }
    return -1;
}

int api_sha256_impl(void)
{
    int impl = atomic_load_explicit(&chosen, memory_order_relaxed);
    if (impl == 0) {
        impl = detect();
        atomic_store_explicit(&chosen, impl, memory_order_relaxed);
    }
    return impl;
}

/* nblocks 64-byte blocks into h, by the chosen implementation. */
static void compress(uint32_t h[8], const uint8_t *blocks, size_t nblocks)
{
#if HAVE_SHANI_CODE
    if (api_sha256_impl() == API_SHA256_SHANI) {
        compress_shani(h, blocks, nblocks);
        return;
    }
#endif
    compress_portable(h, blocks, nblocks);
}

/* Starts a digest (FIPS 180-4 5.3.3 initial hash value). Cannot fail. */
void api_sha256_init(api_sha256 *ctx)
{
    static const uint32_t H0[8] = {
        0x6a09e667u, 0xbb67ae85u, 0x3c6ef372u, 0xa54ff53au,
        0x510e527fu, 0x9b05688cu, 0x1f83d9abu, 0x5be0cd19u,
    };
    memcpy(ctx->h, H0, sizeof H0);
    ctx->bytes = 0;
    ctx->fill = 0;
}

/* Feeds len bytes of data (may be NULL when len is 0). Cannot fail. */
void api_sha256_update(api_sha256 *ctx, const void *data, size_t len)
{
    const uint8_t *p = data;
    assert(ctx->fill < 64);
    ctx->bytes += len;
    if (ctx->fill > 0) {
        size_t take = 64 - ctx->fill;
        if (take > len)
            take = len;
        memcpy(ctx->block + ctx->fill, p, take);
        ctx->fill += take;
        p += take;
        len -= take;
        if (ctx->fill < 64)
            return;
        compress(ctx->h, ctx->block, 1);
        ctx->fill = 0;
    }
    if (len >= 64) {
        size_t nblocks = len / 64;
        compress(ctx->h, p, nblocks);
        p += 64 * nblocks;
        len -= 64 * nblocks;
    }
    if (len > 0) {
        memcpy(ctx->block, p, len);
        ctx->fill = len;
    }
}

/* Pads (FIPS 180-4 5.1.1), writes the 32-byte digest and leaves ctx spent (re-init to
 * reuse). Cannot fail. */
void api_sha256_final(api_sha256 *ctx, uint8_t digest[32])
{
    uint64_t bits = ctx->bytes * 8u;
    assert(ctx->fill < 64);
    ctx->block[ctx->fill++] = 0x80;
    if (ctx->fill > 56) {
        memset(ctx->block + ctx->fill, 0, 64 - ctx->fill);
        compress(ctx->h, ctx->block, 1);
        ctx->fill = 0;
    }
    memset(ctx->block + ctx->fill, 0, 56 - ctx->fill);
    store_be32(ctx->block + 56, (uint32_t)(bits >> 32));
    store_be32(ctx->block + 60, (uint32_t)bits);
    compress(ctx->h, ctx->block, 1);
    for (int i = 0; i < 8; i++)
        store_be32(digest + 4 * i, ctx->h[i]);
    memset(ctx, 0, sizeof *ctx);
}

/* One-shot digest of data as 64 lowercase hex characters and a NUL. Cannot fail. */
void api_sha256_hex(const void *data, size_t len, char hex[65])
{
    static const char digits[] = "0123456789abcdef";
    api_sha256 ctx;
    uint8_t d[32];
    api_sha256_init(&ctx);
    api_sha256_update(&ctx, data, len);
    api_sha256_final(&ctx, d);
    for (int i = 0; i < 32; i++) {
        hex[2 * i] = digits[d[i] >> 4];
        hex[2 * i + 1] = digits[d[i] & 15];
    }
    hex[64] = '\0';
}
