/* The in-memory hot cache: exact bytes back, LRU eviction under the byte bound, touches. The
 * expected values follow from the contract in server/memcache.h: an entry is charged its
 * body, its content type and SRV_MEMCACHE_OVERHEAD bytes. */
#include <check.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "server/body.h"
#include "server/memcache.h"

/* Keys as the server uses them: 64 characters. */
static void key_of(char c, char key[65])
{
    memset(key, c, 64);
    key[64] = '\0';
}

static int has(srv_memcache *mc, char c)
{
    char key[65], ct[32];
    char *body = NULL;
    size_t len = 0;
    key_of(c, key);
    int rc = srv_memcache_get(mc, key, &body, &len, ct, sizeof ct, 0);
    free(body);
    return rc;
}

START_TEST(test_exact_bytes)
{
    /* Expected: the bytes put come back identical, including NUL and high bytes (a body is
     * bytes, not a string), with the same length and content type, NUL-terminated. */
    srv_memcache *mc = srv_memcache_new(1 << 20, 4);
    ck_assert_ptr_nonnull(mc);
    unsigned char body[1000];
    for (size_t i = 0; i < sizeof body; i++)
        body[i] = (unsigned char)(i * 37 + 11);
    body[10] = 0;
    char key[65], ct[64];
    key_of('a', key);
    ck_assert_int_eq(srv_memcache_put(mc, key, "text/csv; charset=utf-8", body, sizeof body), 0);
    char *out = NULL;
    size_t len = 0;
    ck_assert_int_eq(srv_memcache_get(mc, key, &out, &len, ct, sizeof ct, 0), 1);
    ck_assert_uint_eq(len, sizeof body);
    ck_assert_int_eq(memcmp(out, body, len), 0);
    ck_assert_int_eq(out[len], '\0');
    ck_assert_str_eq(ct, "text/csv; charset=utf-8");
    free(out);
    /* a replacement under the same key answers the new bytes and is charged once */
    ck_assert_int_eq(srv_memcache_put(mc, key, "x", "abc", 3), 0);
    ck_assert_int_eq(srv_memcache_get(mc, key, &out, &len, ct, sizeof ct, 0), 1);
    ck_assert_uint_eq(len, 3);
    ck_assert_int_eq(memcmp(out, "abc", 3), 0);
    free(out);
    size_t bytes, entries;
    srv_memcache_stats(mc, &bytes, &entries);
    ck_assert_uint_eq(entries, 1);
    ck_assert_uint_eq(bytes, 3 + 1 + SRV_MEMCACHE_OVERHEAD);
    /* a miss leaves the outputs alone */
    key_of('b', key);
    out = (char *)body;
    ck_assert_int_eq(srv_memcache_get(mc, key, &out, &len, ct, sizeof ct, 0), 0);
    ck_assert_ptr_eq(out, body);
    srv_memcache_free(mc);
}
END_TEST

START_TEST(test_lru_under_bound)
{
    /* One shard of 700 bytes; each entry is charged 100 + 1 + 128 = 229, so three fit
     * (687) and a fourth evicts the least recently used. Put A, B, C; read A; put D: B (the
     * oldest unread) goes; A, C, D stay; 687 bytes. Then a read of C and a put of E evict A
     * (now the oldest). The bytes never pass the bound. */
    size_t bound = 700;
    srv_memcache *mc = srv_memcache_new(bound, 1);
    char body[100], key[65];
    memset(body, 'x', sizeof body);
    size_t bytes, entries;
    const char puts[] = "ABC";
    for (int i = 0; i < 3; i++) {
        key_of(puts[i], key);
        ck_assert_int_eq(srv_memcache_put(mc, key, "t", body, sizeof body), 0);
        srv_memcache_stats(mc, &bytes, &entries);
        ck_assert_uint_le(bytes, bound);
    }
    ck_assert_int_eq(has(mc, 'A'), 1);
    key_of('D', key);
    ck_assert_int_eq(srv_memcache_put(mc, key, "t", body, sizeof body), 0);
    ck_assert_int_eq(has(mc, 'B'), 0);
    ck_assert_int_eq(has(mc, 'A'), 1);
    ck_assert_int_eq(has(mc, 'C'), 1);
    ck_assert_int_eq(has(mc, 'D'), 1);
    srv_memcache_stats(mc, &bytes, &entries);
    ck_assert_uint_eq(bytes, 687);
    ck_assert_uint_eq(entries, 3);
    /* order now (most recent first): D, C, A */
    ck_assert_int_eq(has(mc, 'C'), 1);
    ck_assert_int_eq(has(mc, 'D'), 1);
    key_of('E', key);
    ck_assert_int_eq(srv_memcache_put(mc, key, "t", body, sizeof body), 0);
    ck_assert_int_eq(has(mc, 'A'), 0);
    ck_assert_int_eq(has(mc, 'C'), 1);
    ck_assert_int_eq(has(mc, 'E'), 1);
    srv_memcache_stats(mc, &bytes, &entries);
    ck_assert_uint_le(bytes, bound);
    srv_memcache_free(mc);
}
END_TEST

START_TEST(test_too_large)
{
    /* Expected: an entry charged more than its shard (600 + 1 + 128 > 700) is refused with 1
     * and removes an older entry of the same key (which would be stale); others stay. */
    srv_memcache *mc = srv_memcache_new(700, 1);
    char body[600], key[65];
    memset(body, 'y', sizeof body);
    key_of('A', key);
    ck_assert_int_eq(srv_memcache_put(mc, key, "t", body, 10), 0);
    key_of('B', key);
    ck_assert_int_eq(srv_memcache_put(mc, key, "t", body, 10), 0);
    ck_assert_int_eq(srv_memcache_put(mc, key, "t", body, sizeof body), 1);
    ck_assert_int_eq(has(mc, 'B'), 0);
    ck_assert_int_eq(has(mc, 'A'), 1);
    srv_memcache_free(mc);
}
END_TEST

START_TEST(test_many_entries_rehash)
{
    /* Expected: 5000 distinct keys in a bound large enough for all (5000 * (8 + 1 + 128)
     * bytes) are all found after the tables have grown, each with its own bytes. */
    srv_memcache *mc = srv_memcache_new(5000 * (8 + 1 + 128), 4);
    char key[65], ct[8];
    for (int i = 0; i < 5000; i++) {
        snprintf(key, sizeof key, "%064d", i);
        char val[9];
        snprintf(val, sizeof val, "%08d", i);
        ck_assert_int_eq(srv_memcache_put(mc, key, "t", val, 8), 0);
    }
    size_t bytes, entries;
    srv_memcache_stats(mc, &bytes, &entries);
    /* a shard holds a quarter of the bound: an uneven split may have evicted a few */
    ck_assert_uint_gt(entries, 4500);
    int found = 0;
    for (int i = 0; i < 5000; i++) {
        snprintf(key, sizeof key, "%064d", i);
        char *out = NULL;
        size_t len = 0;
        if (srv_memcache_get(mc, key, &out, &len, ct, sizeof ct, 0) == 1) {
            char val[9];
            snprintf(val, sizeof val, "%08d", i);
            ck_assert_uint_eq(len, 8);
            ck_assert_int_eq(memcmp(out, val, 8), 0);
            found++;
        }
        free(out);
    }
    ck_assert_uint_eq((size_t)found, entries);
    srv_memcache_free(mc);
}
END_TEST

START_TEST(test_touches)
{
    /* Expected: reads with ticks 5 and 9 on A and 7 on B are handed out once, with the last
     * tick per entry (A 9, B 7); a read with tick 0 touches nothing; a touched entry evicted
     * before the take still hands out its touch; a second take is empty. */
    srv_memcache *mc = srv_memcache_new(2 * (1 + 1 + 128), 1);
    char key[65], ct[8];
    char *out = NULL;
    size_t len = 0, n = 0;
    key_of('A', key);
    srv_memcache_put(mc, key, "t", "a", 1);
    ck_assert_int_eq(srv_memcache_get(mc, key, &out, &len, ct, sizeof ct, 5), 1);
    free(out);
    ck_assert_int_eq(srv_memcache_get(mc, key, &out, &len, ct, sizeof ct, 9), 1);
    free(out);
    key_of('B', key);
    srv_memcache_put(mc, key, "t", "b", 1);
    ck_assert_int_eq(srv_memcache_get(mc, key, &out, &len, ct, sizeof ct, 7), 1);
    free(out);
    key_of('C', key);   /* evicts A, the least recently used */
    srv_memcache_put(mc, key, "t", "c", 1);
    ck_assert_int_eq(srv_memcache_get(mc, key, &out, &len, ct, sizeof ct, 0), 1);
    free(out);
    ck_assert_int_eq(has(mc, 'A'), 0);
    srv_cache_touch *t = srv_memcache_take_touches(mc, &n);
    ck_assert_ptr_nonnull(t);
    ck_assert_uint_eq(n, 2);
    int64_t ta = 0, tb = 0;
    for (size_t i = 0; i < n; i++) {
        if (t[i].key[0] == 'A')
            ta = t[i].tick;
        else if (t[i].key[0] == 'B')
            tb = t[i].tick;
    }
    ck_assert_int_eq(ta, 9);
    ck_assert_int_eq(tb, 7);
    free(t);
    ck_assert_ptr_null(srv_memcache_take_touches(mc, &n));
    ck_assert_uint_eq(n, 0);
    srv_memcache_free(mc);
}
END_TEST

/* ---- shared bodies ---- */

static size_t refs_of(srv_body *b)
{
    return atomic_load(&b->refs);
}

START_TEST(test_body_adopt_and_copy)
{
    /* Expected (server/body.h): an adopted buffer is used in place (bytes is the buffer
     * itself, no copy); a copy holds equal bytes at another address, NUL-terminated; both
     * start with one reference, ref adds one, release drops one (ASan reports a leak or a
     * double free if the last release does not free exactly once). */
    char *buf = malloc(6);
    ck_assert_ptr_nonnull(buf);
    memcpy(buf, "hello", 6);
    srv_body *a = srv_body_adopt(buf, 5);
    ck_assert_ptr_nonnull(a);
    ck_assert_ptr_eq(a->bytes, buf);
    ck_assert_uint_eq(a->len, 5);
    ck_assert_uint_eq(refs_of(a), 1);
    ck_assert_ptr_eq(srv_body_ref(a), a);
    ck_assert_uint_eq(refs_of(a), 2);
    srv_body_release(a);
    ck_assert_uint_eq(refs_of(a), 1);
    srv_body_release(a);
    srv_body *c = srv_body_copy("ab\0cd", 5);
    ck_assert_ptr_nonnull(c);
    ck_assert_uint_eq(c->len, 5);
    ck_assert_int_eq(memcmp(c->bytes, "ab\0cd", 6), 0);
    srv_body_release(c);
    srv_body_release(NULL);
}
END_TEST

START_TEST(test_ref_hits_share_bytes)
{
    /* Expected (server/memcache.h): a body stored with put_ref is handed out by every hit as
     * that very body (same address, so no copy), each hit adding one reference: put (cache 1
     * + ours 1 = 2), two hits (4). The copying get still answers the same bytes. */
    srv_memcache *mc = srv_memcache_new(1 << 20, 4);
    char key[65], ct[64];
    key_of('h', key);
    srv_body *b = srv_body_copy("0123456789", 10);
    ck_assert_ptr_nonnull(b);
    ck_assert_int_eq(srv_memcache_put_ref(mc, key, "application/json", b), 0);
    ck_assert_uint_eq(refs_of(b), 2);
    srv_body *h1 = NULL, *h2 = NULL;
    ck_assert_int_eq(srv_memcache_get_ref(mc, key, &h1, ct, sizeof ct, 0), 1);
    ck_assert_int_eq(srv_memcache_get_ref(mc, key, &h2, ct, sizeof ct, 0), 1);
    ck_assert_ptr_eq(h1, b);
    ck_assert_ptr_eq(h2, b);
    ck_assert_str_eq(ct, "application/json");
    ck_assert_uint_eq(refs_of(b), 4);
    char *out = NULL;
    size_t len = 0;
    ck_assert_int_eq(srv_memcache_get(mc, key, &out, &len, ct, sizeof ct, 0), 1);
    ck_assert_uint_eq(len, 10);
    ck_assert_int_eq(memcmp(out, "0123456789", 11), 0);
    ck_assert_ptr_ne(out, b->bytes);
    free(out);
    /* the charge is that of srv_memcache_put: body + content type + overhead */
    size_t bytes, entries;
    srv_memcache_stats(mc, &bytes, &entries);
    ck_assert_uint_eq(bytes, 10 + strlen("application/json") + SRV_MEMCACHE_OVERHEAD);
    /* a miss leaves the output alone */
    key_of('m', key);
    srv_body *none = b;
    ck_assert_int_eq(srv_memcache_get_ref(mc, key, &none, ct, sizeof ct, 0), 0);
    ck_assert_ptr_eq(none, b);
    srv_body_release(h1);
    srv_body_release(h2);
    srv_body_release(b);
    srv_memcache_free(mc);
}
END_TEST

START_TEST(test_evicted_while_referenced)
{
    /* One shard of 700 bytes, entries charged 100 + 1 + 128 = 229 (three fit, as in
     * test_lru_under_bound). A hit's reference to A outlives A's eviction by B, C, D: after
     * the eviction A is gone from the cache (a miss), the cache dropped its reference (ours
     * is the only one left: 1) and the bytes read back unchanged (ASan reports any use after
     * free). */
    srv_memcache *mc = srv_memcache_new(700, 1);
    char body[100], key[65], ct[8];
    memset(body, 'A', sizeof body);
    key_of('A', key);
    ck_assert_int_eq(srv_memcache_put(mc, key, "t", body, sizeof body), 0);
    srv_body *held = NULL;
    ck_assert_int_eq(srv_memcache_get_ref(mc, key, &held, ct, sizeof ct, 0), 1);
    ck_assert_uint_eq(refs_of(held), 2);
    const char others[] = "BCD";
    for (int i = 0; i < 3; i++) {
        key_of(others[i], key);
        memset(body, others[i], sizeof body);
        ck_assert_int_eq(srv_memcache_put(mc, key, "t", body, sizeof body), 0);
    }
    ck_assert_int_eq(has(mc, 'A'), 0);
    ck_assert_uint_eq(refs_of(held), 1);
    ck_assert_uint_eq(held->len, 100);
    for (size_t i = 0; i < held->len; i++)
        ck_assert_int_eq(held->bytes[i], 'A');
    ck_assert_int_eq(held->bytes[100], '\0');
    srv_body_release(held);
    /* freeing the cache while a reference is held leaves that reference valid too */
    key_of('D', key);
    ck_assert_int_eq(srv_memcache_get_ref(mc, key, &held, ct, sizeof ct, 0), 1);
    srv_memcache_free(mc);
    ck_assert_uint_eq(refs_of(held), 1);
    ck_assert_int_eq(held->bytes[99], 'D');
    srv_body_release(held);
}
END_TEST

START_TEST(test_replace_while_referenced)
{
    /* Expected: replacing key K while a hit holds its old body leaves that body as it was
     * ("old", now referenced by us only: 1), a new hit answers the new bytes ("new!") as a
     * different body, and the entry count stays 1 with the charge of the new entry only
     * (4 + 1 + 128). A too-large put_ref (shard of 700, 1000 bytes) returns 1, takes no
     * reference and removes K. */
    srv_memcache *mc = srv_memcache_new(700, 1);
    char key[65], ct[8];
    key_of('K', key);
    ck_assert_int_eq(srv_memcache_put(mc, key, "t", "old", 3), 0);
    srv_body *old = NULL, *cur = NULL;
    ck_assert_int_eq(srv_memcache_get_ref(mc, key, &old, ct, sizeof ct, 0), 1);
    srv_body *nb = srv_body_copy("new!", 4);
    ck_assert_ptr_nonnull(nb);
    ck_assert_int_eq(srv_memcache_put_ref(mc, key, "t", nb), 0);
    srv_body_release(nb);
    ck_assert_uint_eq(refs_of(old), 1);
    ck_assert_uint_eq(old->len, 3);
    ck_assert_int_eq(memcmp(old->bytes, "old", 4), 0);
    ck_assert_int_eq(srv_memcache_get_ref(mc, key, &cur, ct, sizeof ct, 0), 1);
    ck_assert_ptr_ne(cur, old);
    ck_assert_uint_eq(cur->len, 4);
    ck_assert_int_eq(memcmp(cur->bytes, "new!", 5), 0);
    size_t bytes, entries;
    srv_memcache_stats(mc, &bytes, &entries);
    ck_assert_uint_eq(entries, 1);
    ck_assert_uint_eq(bytes, 4 + 1 + SRV_MEMCACHE_OVERHEAD);
    srv_body_release(old);
    srv_body_release(cur);
    char big[1000];
    memset(big, 'z', sizeof big);
    srv_body *large = srv_body_copy(big, sizeof big);
    ck_assert_ptr_nonnull(large);
    ck_assert_int_eq(srv_memcache_put_ref(mc, key, "t", large), 1);
    ck_assert_uint_eq(refs_of(large), 1);
    ck_assert_int_eq(has(mc, 'K'), 0);
    srv_body_release(large);
    srv_memcache_free(mc);
}
END_TEST

START_TEST(test_similar_keys)
{
    /* Expected: keys that differ in one character only (at the first, a middle and the last
     * position) or in length (a 63-character prefix of a stored key) are distinct entries:
     * each answers its own one-byte value, and the prefix is a miss until stored. */
    srv_memcache *mc = srv_memcache_new(1 << 16, 1);
    char base[65], key[65], ct[8];
    key_of('5', base);
    const int pos[] = {0, 31, 63};
    ck_assert_int_eq(srv_memcache_put(mc, base, "t", "b", 1), 0);
    for (int i = 0; i < 3; i++) {
        memcpy(key, base, sizeof key);
        key[pos[i]] = '6';
        char v = (char)('0' + i);
        ck_assert_int_eq(srv_memcache_put(mc, key, "t", &v, 1), 0);
    }
    srv_body *b = NULL;
    memcpy(key, base, sizeof key);
    key[63] = '\0';
    ck_assert_int_eq(srv_memcache_get_ref(mc, key, &b, ct, sizeof ct, 0), 0);
    ck_assert_int_eq(srv_memcache_put(mc, key, "t", "p", 1), 0);
    ck_assert_int_eq(srv_memcache_get_ref(mc, key, &b, ct, sizeof ct, 0), 1);
    ck_assert_int_eq(b->bytes[0], 'p');
    srv_body_release(b);
    ck_assert_int_eq(srv_memcache_get_ref(mc, base, &b, ct, sizeof ct, 0), 1);
    ck_assert_int_eq(b->bytes[0], 'b');
    srv_body_release(b);
    for (int i = 0; i < 3; i++) {
        memcpy(key, base, sizeof key);
        key[pos[i]] = '6';
        ck_assert_int_eq(srv_memcache_get_ref(mc, key, &b, ct, sizeof ct, 0), 1);
        ck_assert_int_eq(b->bytes[0], '0' + i);
        srv_body_release(b);
    }
    srv_memcache_free(mc);
}
END_TEST

/* ---- threads: hits, replacements and evictions at once (for ThreadSanitizer / ASan) ---- */

#define THREADS 4
#define ROUNDS 4000

static srv_memcache *shared_mc;

/* The bytes stored under key i: 200 bytes of ('a' + i % 26). */
static void value_of(int i, char v[200])
{
    memset(v, 'a' + i % 26, 200);
}

static void *hammer(void *arg)
{
    unsigned seed = (unsigned)(uintptr_t)arg;
    char key[65], ct[8], v[200];
    for (int r = 0; r < ROUNDS; r++) {
        seed = seed * 1103515245u + 12345u;
        int i = (int)(seed >> 16) % 64;
        snprintf(key, sizeof key, "%064d", i);
        srv_body *b = NULL;
        if (srv_memcache_get_ref(shared_mc, key, &b, ct, sizeof ct, (int64_t)r + 1) == 1) {
            /* every body under key i holds value_of(i), even one evicted meanwhile */
            value_of(i, v);
            if (b->len != sizeof v || memcmp(b->bytes, v, sizeof v) != 0) {
                srv_body_release(b);
                return (void *)1;
            }
            srv_body_release(b);
        } else {
            value_of(i, v);
            srv_body *nb = srv_body_copy(v, sizeof v);
            if (nb == NULL)
                return (void *)1;
            srv_memcache_put_ref(shared_mc, key, "t", nb);
            srv_body_release(nb);
        }
    }
    return NULL;
}

START_TEST(test_threads)
{
    /* Expected: 4 threads reading and storing 64 keys in a cache that holds about 16 of them
     * (2 shards of 2 * 8 * 329 bytes; each entry 200 + 1 + 128 = 329) never see a body other
     * than the one stored for its key, and the cache stays within its bound. */
    shared_mc = srv_memcache_new(2 * 8 * 329, 2);
    ck_assert_ptr_nonnull(shared_mc);
    pthread_t t[THREADS];
    for (int i = 0; i < THREADS; i++)
        ck_assert_int_eq(pthread_create(&t[i], NULL, hammer, (void *)(uintptr_t)(i + 1)), 0);
    int bad = 0;
    for (int i = 0; i < THREADS; i++) {
        void *ret = NULL;
        pthread_join(t[i], &ret);
        bad += ret != NULL;
    }
    ck_assert_int_eq(bad, 0);
    size_t bytes, entries;
    srv_memcache_stats(shared_mc, &bytes, &entries);
    ck_assert_uint_le(bytes, 2 * 8 * 329);
    size_t n = 0;
    free(srv_memcache_take_touches(shared_mc, &n));
    srv_memcache_free(shared_mc);
}
END_TEST

static Suite *memcache_suite(void)
{
    Suite *s = suite_create("memcache");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_exact_bytes);
    tcase_add_test(tc, test_lru_under_bound);
    tcase_add_test(tc, test_too_large);
    tcase_add_test(tc, test_many_entries_rehash);
    tcase_add_test(tc, test_touches);
    tcase_add_test(tc, test_body_adopt_and_copy);
    tcase_add_test(tc, test_ref_hits_share_bytes);
    tcase_add_test(tc, test_evicted_while_referenced);
    tcase_add_test(tc, test_replace_while_referenced);
    tcase_add_test(tc, test_similar_keys);
    tcase_add_test(tc, test_threads);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(memcache_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? 0 : 1;
}
