/* The in-memory set of cache keys held in SQLite (server/keyset.c). Expected values follow
 * from the set's definition: a key added is reported "maybe present" until removed; a key never
 * added is reported absent unless its first 64 bits equal an added key's; a disabled set
 * reports every key as maybe present. The reference for the large randomized case is a plain
 * array of the keys added and not yet removed, checked by linear search. */
#include <check.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "server/keyset.h"

/* A 64-hex-digit key whose first 16 digits spell v (the rest fixed). */
static void key_of(uint64_t v, char key[65])
{
    snprintf(key, 65, "%016llx%048d", (unsigned long long)v, 0);
}

START_TEST(test_add_remove)
{
    srv_keyset *ks = srv_keyset_new();
    ck_assert_ptr_nonnull(ks);
    char a[65], b[65];
    key_of(0x0123456789abcdefULL, a);
    key_of(0xfedcba9876543210ULL, b);
    /* empty: nothing is present */
    ck_assert_int_eq(srv_keyset_maybe(ks, a), 0);
    ck_assert_int_eq(srv_keyset_add(ks, a), 0);
    ck_assert_int_eq(srv_keyset_maybe(ks, a), 1);
    ck_assert_int_eq(srv_keyset_maybe(ks, b), 0);
    /* adding twice keeps one member */
    ck_assert_int_eq(srv_keyset_add(ks, a), 0);
    ck_assert_uint_eq(srv_keyset_count(ks), 1);
    /* upper-case hex is the same key (the fingerprint reads digits, not bytes) */
    char upper[65];
    for (int i = 0; i < 65; i++)
        upper[i] = (char)(a[i] >= 'a' && a[i] <= 'f' ? a[i] - 'a' + 'A' : a[i]);
    ck_assert_int_eq(srv_keyset_maybe(ks, upper), 1);
    srv_keyset_remove(ks, a);
    ck_assert_int_eq(srv_keyset_maybe(ks, a), 0);
    ck_assert_uint_eq(srv_keyset_count(ks), 0);
    /* removing an absent key changes nothing */
    srv_keyset_remove(ks, b);
    ck_assert_uint_eq(srv_keyset_count(ks), 0);
    /* the zero fingerprint is a key like any other (stored as 1 internally) */
    char z[65];
    key_of(0, z);
    ck_assert_int_eq(srv_keyset_maybe(ks, z), 0);
    ck_assert_int_eq(srv_keyset_add(ks, z), 0);
    ck_assert_int_eq(srv_keyset_maybe(ks, z), 1);
    srv_keyset_free(ks);
}
END_TEST

START_TEST(test_disabled_says_maybe)
{
    srv_keyset *ks = srv_keyset_new();
    char a[65];
    key_of(42, a);
    ck_assert_int_eq(srv_keyset_maybe(ks, a), 0);
    srv_keyset_disable(ks);
    ck_assert_int_eq(srv_keyset_maybe(ks, a), 1);
    srv_keyset_free(ks);
}
END_TEST

static uint64_t next_rand(uint64_t *s)
{
    /* splitmix64 (Steele, Lea, Flood 2014): any well-mixed sequence serves here */
    uint64_t z = (*s += UINT64_C(0x9e3779b97f4a7c15));
    z = (z ^ (z >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94d049bb133111eb);
    return z ^ (z >> 31);
}

START_TEST(test_against_plain_array)
{
    /* 20000 random operations (2/3 adds, 1/3 removes of a random live key) over values that
     * share their top bits in small groups, so that shards fill unevenly, runs form and
     * removals shift them; after every 500 operations every live key must be present, and
     * 200 random values not live absent (one equal to a value added and removed earlier is
     * absent too; a 64-bit collision with a live one is skipped as the array says). The count must equal the array's length throughout. */
    srv_keyset *ks = srv_keyset_new();
    enum { OPS = 20000 };
    uint64_t *live = malloc(OPS * sizeof *live);
    size_t nlive = 0;
    uint64_t rs = 7;
    char key[65];
    for (int op = 1; op <= OPS; op++) {
        uint64_t r = next_rand(&rs);
        if (nlive == 0 || r % 3 != 0) {
            uint64_t v = (r & UINT64_C(0xf000000000000000)) | (next_rand(&rs) >> 20) | 2;
            int dup = 0;
            for (size_t i = 0; i < nlive && !dup; i++)
                dup = live[i] == v;
            key_of(v, key);
            ck_assert_int_eq(srv_keyset_add(ks, key), 0);
            if (!dup)
                live[nlive++] = v;
        } else {
            size_t i = (size_t)(next_rand(&rs) % nlive);
            key_of(live[i], key);
            srv_keyset_remove(ks, key);
            ck_assert_int_eq(srv_keyset_maybe(ks, key), 0);
            live[i] = live[--nlive];
        }
        if (op % 500 == 0) {
            ck_assert_uint_eq(srv_keyset_count(ks), nlive);
            for (size_t i = 0; i < nlive; i++) {
                key_of(live[i], key);
                ck_assert_msg(srv_keyset_maybe(ks, key) == 1, "live key %zu lost at op %d",
                              i, op);
            }
            for (int j = 0; j < 200; j++) {
                uint64_t v = next_rand(&rs);
                key_of(v, key);
                int added = 0;
                for (size_t i = 0; i < nlive && !added; i++)
                    added = live[i] == v;
                if (!added)
                    ck_assert_int_eq(srv_keyset_maybe(ks, key), 0);
            }
        }
    }
    free(live);
    srv_keyset_free(ks);
}
END_TEST

static Suite *keyset_suite(void)
{
    Suite *s = suite_create("keyset");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_add_remove);
    tcase_add_test(tc, test_disabled_says_maybe);
    tcase_add_test(tc, test_against_plain_array);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(keyset_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? 0 : 1;
}
