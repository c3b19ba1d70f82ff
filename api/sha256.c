/* SHA-256 of api/sha256.h through OpenSSL 3's EVP digest interface.
 *
 * The algorithm is fetched once (EVP_MD_fetch) and shared by every digest: with
 * EVP_sha256() libcrypto looks it up again, under its locks, at every EVP_DigestInit_ex2,
 * which took 400 ns instead of 216 for a 224-byte digest here, nearly a second hash.
 * libcrypto picks its SHA-NI code itself.
 *
 * Slower than the hand-written SHA-NI code it replaced on the request path's small texts, by
 * about 60 ns a hash: a cache key over a 200-byte canonical request takes 248 ns instead of
 * 186, over 1 KiB 718 instead of 657; at 64 KiB both take 37 us (bench/sha256_bench.c, ns
 * of CPU time, medians). The difference is the EVP context allocated for each digest and the
 * provider's dispatch; it is 0.3 % of the CPU a small bode request costs in all.
 */
#include "api/sha256.h"

#include <openssl/evp.h>
#include <pthread.h>
#include <stdatomic.h>
#include <string.h>

static EVP_MD *sha256_md; /* set once by fetch_sha256, kept for the life of the process */
static pthread_once_t sha256_once = PTHREAD_ONCE_INIT;

static void fetch_sha256(void)
{
    sha256_md = EVP_MD_fetch(NULL, "SHA2-256", NULL);
}

int api_sha256_init(api_sha256 *ctx)
{
    ctx->md = NULL;
    ctx->failed = 1;
    pthread_once(&sha256_once, fetch_sha256);
    if (sha256_md == NULL)
        return -1;
    ctx->md = EVP_MD_CTX_new();
    if (ctx->md == NULL)
        return -1;
    if (EVP_DigestInit_ex2(ctx->md, sha256_md, NULL) != 1)
        goto free_md;
    ctx->failed = 0;
    return 0;

free_md:
    EVP_MD_CTX_free(ctx->md);
    ctx->md = NULL;
    return -1;
}

void api_sha256_update(api_sha256 *ctx, const void *data, size_t len)
{
    if (ctx->failed || len == 0)
        return;
    if (EVP_DigestUpdate(ctx->md, data, len) != 1)
        ctx->failed = 1;
}

/* What a failed digest gets instead: 16 marker bytes and a serial number that no two
 * failures of this process share (api/sha256.h says why). */
static void failed_digest(uint8_t digest[32])
{
    static atomic_uint_fast64_t serial;
    uint64_t k = (uint64_t)atomic_fetch_add(&serial, 1) + 1;

    memcpy(digest, "ltid-sha256-fail", 16);
    memset(digest + 16, 0, 8);
    for (int i = 0; i < 8; i++)
        digest[24 + i] = (uint8_t)(k >> (56 - 8 * i));
}

int api_sha256_final(api_sha256 *ctx, uint8_t digest[32])
{
    unsigned int n = 0;
    int rc = -1;

    if (!ctx->failed && EVP_DigestFinal_ex(ctx->md, digest, &n) == 1 && n == 32)
        rc = 0;
    EVP_MD_CTX_free(ctx->md);
    ctx->md = NULL;
    ctx->failed = 1; /* finished: another final reports it */
    if (rc != 0)
        failed_digest(digest);
    return rc;
}

int api_sha256_hex(const void *data, size_t len, char hex[65])
{
    static const char digits[] = "0123456789abcdef";
    api_sha256 ctx;
    uint8_t d[32];

    api_sha256_init(&ctx); /* a failure shows in final's result */
    api_sha256_update(&ctx, data, len);
    if (api_sha256_final(&ctx, d) != 0) {
        hex[0] = '\0';
        return -1;
    }
    for (int i = 0; i < 32; i++) {
        hex[2 * i] = digits[d[i] >> 4];
        hex[2 * i + 1] = digits[d[i] & 15];
    }
    hex[64] = '\0';
    return 0;
}
