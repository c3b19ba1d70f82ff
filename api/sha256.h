/* SHA-256 (FIPS 180-4), for cache keys and ETags. */
#ifndef LTI_API_SHA256_H
#define LTI_API_SHA256_H

#include <stddef.h>
#include <stdint.h>

typedef struct api_sha256 {
    uint32_t h[8];
    uint64_t bytes;
    uint8_t block[64];
    size_t fill;
} api_sha256;

void api_sha256_init(api_sha256 *ctx);
void api_sha256_update(api_sha256 *ctx, const void *data, size_t len);
void api_sha256_final(api_sha256 *ctx, uint8_t digest[32]);
/* One-shot digest as 64 lowercase hex characters plus NUL into hex. */
void api_sha256_hex(const void *data, size_t len, char hex[65]);

/* The compression function behind the digests: chosen at first use (API_SHA256_AUTO: the
 * SHA-NI one when the CPU has the SHA extensions, else the portable C one). Both give the
 * same digests; the choice exists so that tests can run and compare both. */
enum { API_SHA256_AUTO = 0, API_SHA256_PORTABLE = 1, API_SHA256_SHANI = 2 };
/* Selects impl for every later digest (all threads). Returns 0, or -1 (nothing changed)
 * for an unknown value or API_SHA256_SHANI on a CPU or build without it. Safe while other
 * threads hash: the two compute the same function, a digest may mix them. */
int api_sha256_select(int impl);
/* The implementation in use: API_SHA256_PORTABLE or API_SHA256_SHANI. */
int api_sha256_impl(void);

#endif
