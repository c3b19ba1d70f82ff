/* SHA-256 (FIPS 180-4) for cache keys and ETags: api_call_key hashes the canonical request,
 * the daemon the bytes of small bodies. Computed by OpenSSL's libcrypto (which uses the
 * CPU's SHA extensions where it has them); this header keeps OpenSSL's out of the callers. */
#ifndef LTI_API_SHA256_H
#define LTI_API_SHA256_H

#include <stddef.h>
#include <stdint.h>

struct evp_md_ctx_st; /* OpenSSL's EVP_MD_CTX */

/* A digest in progress. From api_sha256_init to api_sha256_final it holds a libcrypto
 * context, which final frees: every init is followed by one final, and the struct is not
 * copied in between. */
typedef struct api_sha256 {
    struct evp_md_ctx_st *md;
    int failed;
} api_sha256;

/* Starts a digest. Returns 0, or -1 when libcrypto is out of memory (or offers no SHA-256):
 * the digest is then failed, updates do nothing and final returns -1 too, so a caller may
 * check final alone. */
int api_sha256_init(api_sha256 *ctx);
/* Adds data[0..len) (data may be NULL when len is 0). A failure shows in final's result. */
void api_sha256_update(api_sha256 *ctx, const void *data, size_t len);
/* Writes the digest of everything added into digest and frees what ctx holds. Returns 0, or
 * -1 when the digest failed (or ctx was finished already): digest then holds 32 bytes that
 * no other call in this process gives, a marker and a serial number, so that a caller who
 * stores or looks up under it without checking meets no other entry. */
int api_sha256_final(api_sha256 *ctx, uint8_t digest[32]);
/* The digest of data[0..len) as 64 lowercase hex digits and a NUL in hex. Returns 0, or -1
 * (out of memory) with hex "". */
int api_sha256_hex(const void *data, size_t len, char hex[65]);

#endif
