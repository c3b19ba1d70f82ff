/* SHA-256 against the FIPS 180-4 example vectors (NIST CSRC "Examples with intermediate
 * values", SHA256.pdf and SHA2_Additional.pdf) and the published tables, through both the
 * one-shot and the incremental interface of api/sha256.h; the incremental one fed in pieces
 * of every size agrees with the one-shot one on long pseudo-random inputs; a failed digest
 * says so and gives a value no other digest gives. */
#include <check.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "api/sha256.h"

static void hex_of(const uint8_t d[32], char hex[65])
{
    static const char digits[] = "0123456789abcdef";
    for (int i = 0; i < 32; i++) {
        hex[2 * i] = digits[d[i] >> 4];
        hex[2 * i + 1] = digits[d[i] & 15];
    }
    hex[64] = '\0';
}

/* NIST one-block example: SHA-256("abc"). */
START_TEST(test_abc)
{
    char hex[65];
    ck_assert_int_eq(api_sha256_hex("abc", 3, hex), 0);
    ck_assert_str_eq(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}
END_TEST

/* NIST two-block example: the 448-bit message "abcdbcde...nopq" (padding spills into a
 * second block). */
START_TEST(test_448_bits)
{
    const char *m = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    char hex[65];
    ck_assert_uint_eq(strlen(m), 56);
    ck_assert_int_eq(api_sha256_hex(m, strlen(m), hex), 0);
    ck_assert_str_eq(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}
END_TEST

/* NIST long message example: one million 'a', fed in uneven pieces through the incremental
 * interface so that the block buffering is exercised. */
START_TEST(test_million_a)
{
    static char chunk[1000];
    const size_t pieces[] = {1, 63, 64, 65, 127, 999, 1000, 7};
    api_sha256 ctx;
    uint8_t d[32];
    char hex[65];
    size_t left = 1000000, k = 0;
    memset(chunk, 'a', sizeof chunk);
    ck_assert_int_eq(api_sha256_init(&ctx), 0);
    while (left > 0) {
        size_t n = pieces[k++ % (sizeof pieces / sizeof pieces[0])];
        if (n > left)
            n = left;
        api_sha256_update(&ctx, chunk, n);
        left -= n;
    }
    ck_assert_int_eq(api_sha256_final(&ctx, d), 0);
    hex_of(d, hex);
    ck_assert_str_eq(hex, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}
END_TEST

/* SHA-256 of the empty message, from the same published test vector tables (and
 * coreutils sha256sum of an empty file). */
START_TEST(test_empty)
{
    char hex[65];
    ck_assert_int_eq(api_sha256_hex("", 0, hex), 0);
    ck_assert_str_eq(hex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}
END_TEST

/* The 896-bit message "abcdefghbcdefghi...nopqrstu" (the FIPS 180-4 SHA-512 two-block
 * example text) hashed with SHA-256: the value in the published SHA test vector tables
 * (di-mgt.com.au "Test vectors for SHA-1, SHA-2 and SHA-3"), also what coreutils sha256sum
 * prints. Fed one byte at a time; the one-shot path must agree. */
START_TEST(test_896_bits_bytewise)
{
    const char *m = "abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmn"
                    "hijklmnoijklmnopjklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu";
    api_sha256 ctx;
    uint8_t d[32];
    char hex[65], one[65];
    ck_assert_uint_eq(strlen(m), 112);
    ck_assert_int_eq(api_sha256_init(&ctx), 0);
    for (size_t i = 0; m[i] != '\0'; i++)
        api_sha256_update(&ctx, m + i, 1);
    ck_assert_int_eq(api_sha256_final(&ctx, d), 0);
    hex_of(d, hex);
    ck_assert_str_eq(hex, "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
    ck_assert_int_eq(api_sha256_hex(m, strlen(m), one), 0);
    ck_assert_str_eq(one, hex);
}
END_TEST

/* xorshift64 (Marsaglia 2003): reproducible pseudo-random bytes for the comparison. */
static uint64_t next_random(uint64_t *state)
{
    uint64_t x = *state;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    *state = x;
    return x;
}

/* The digest of data fed in pseudo-random pieces of 1..300 bytes (so that updates start and
 * end anywhere in a 64-byte block, and some span several blocks). */
static void digest_in_pieces(const uint8_t *data, size_t len, uint64_t seed, uint8_t d[32])
{
    api_sha256 ctx;
    size_t at = 0;
    ck_assert_int_eq(api_sha256_init(&ctx), 0);
    while (at < len) {
        size_t n = 1 + (size_t)(next_random(&seed) % 300);
        if (n > len - at)
            n = len - at;
        api_sha256_update(&ctx, data + at, n);
        at += n;
    }
    ck_assert_int_eq(api_sha256_final(&ctx, d), 0);
}

/* Every length 0..200 bytes, then 60 lengths up to 1 MB, from unaligned starts: the
 * piecewise digest equals the one-shot one (the NIST vectors above pin the function down;
 * this pins the wrapper's handling of pieces). */
START_TEST(test_pieces_match_one_shot)
{
    const size_t maxlen = 1 << 20;
    uint8_t *data = malloc(maxlen);
    uint64_t state = 0x9e3779b97f4a7c15u;
    ck_assert_ptr_nonnull(data);
    for (size_t i = 0; i < maxlen; i++)
        data[i] = (uint8_t)(next_random(&state) >> 56);
    for (size_t k = 0; k < 261; k++) {
        size_t len = k <= 200 ? k : (size_t)(next_random(&state) % maxlen);
        size_t off = (size_t)(next_random(&state) % 64);
        uint8_t d[32];
        char hs[65], hone[65];
        if (len > maxlen - off)
            len = maxlen - off;
        digest_in_pieces(data + off, len, state, d);
        hex_of(d, hs);
        ck_assert_int_eq(api_sha256_hex(data + off, len, hone), 0);
        ck_assert_str_eq(hone, hs);
    }
    free(data);
}
END_TEST

/* A finished digest finished again fails (api/sha256.h): -1, and each time 32 bytes that are
 * neither the real digest nor the previous failure's, so that a caller who ignores the -1
 * finds nothing stored under them. */
START_TEST(test_failed_digest_is_unique)
{
    api_sha256 ctx;
    uint8_t d[32], f1[32], f2[32];
    char hex[65];
    ck_assert_int_eq(api_sha256_init(&ctx), 0);
    api_sha256_update(&ctx, "abc", 3);
    ck_assert_int_eq(api_sha256_final(&ctx, d), 0);
    hex_of(d, hex);
    ck_assert_str_eq(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    api_sha256_update(&ctx, "abc", 3); /* on a finished digest: nothing */
    ck_assert_int_eq(api_sha256_final(&ctx, f1), -1);
    ck_assert_int_eq(api_sha256_final(&ctx, f2), -1);
    ck_assert_mem_ne(f1, d, 32);
    ck_assert_mem_ne(f2, d, 32);
    ck_assert_mem_ne(f1, f2, 32);
}
END_TEST

static Suite *sha256_suite(void)
{
    Suite *s = suite_create("sha256");
    TCase *tc = tcase_create("nist");
    tcase_add_test(tc, test_abc);
    tcase_add_test(tc, test_448_bits);
    tcase_add_test(tc, test_million_a);
    tcase_add_test(tc, test_empty);
    tcase_add_test(tc, test_896_bits_bytewise);
    tcase_add_test(tc, test_pieces_match_one_shot);
    tcase_add_test(tc, test_failed_digest_is_unique);
    tcase_set_timeout(tc, 60);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(sha256_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
