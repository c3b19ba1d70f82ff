/* The record of recently dropped cache keys (server/seen.c). Expected values follow from its
 * definition (server/seen.h): a table of fingerprints (a key's first 16 hex digits) in which
 * marking a key writes its fingerprint into one slot. So a key never marked, whose
 * fingerprint no marked key shares, is never reported; a key just marked is reported; keys
 * that share a fingerprint are one key to the table; and a table of S slots reports at most
 * S of any number of marked keys, the last one marked among them. */
#include <check.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "server/seen.h"

/* A 64-hex-digit key whose first 16 digits spell v and whose other 48 are `rest`'s. */
static void key_of(uint64_t v, unsigned rest, char key[65])
{
    snprintf(key, 65, "%016llx%048u", (unsigned long long)v, rest);
}

START_TEST(test_mark_then_check)
{
    srv_seen *ss = srv_seen_new(16);
    ck_assert_ptr_nonnull(ss);
    char a[65], b[65], a2[65];
    key_of(0x0123456789abcdefULL, 0, a);
    key_of(0xfedcba9876543210ULL, 0, b);
    key_of(0x0123456789abcdefULL, 7, a2);   /* a's fingerprint, other trailing digits */
    ck_assert_int_eq(srv_seen_check(ss, a), 0);   /* empty */
    srv_seen_mark(ss, a);
    ck_assert_int_eq(srv_seen_check(ss, a), 1);
    ck_assert_int_eq(srv_seen_check(ss, b), 0);
    ck_assert_int_eq(srv_seen_check(ss, a2), 1);  /* the same 64 bits: the same key here */
    srv_seen_mark(ss, a);                         /* marking twice changes nothing */
    ck_assert_int_eq(srv_seen_check(ss, a), 1);
    ck_assert_int_eq(srv_seen_check(ss, b), 0);
    srv_seen_free(ss);
    srv_seen_free(NULL);
}
END_TEST

START_TEST(test_small_table_forgets)
{
    /* 2 slots, 100 keys marked in turn: the last one is reported, and at most 2 are. */
    srv_seen *ss = srv_seen_new(1);
    ck_assert_ptr_nonnull(ss);
    char key[65];
    for (uint64_t v = 1; v <= 100; v++) {
        key_of(v * 0x9e3779b97f4a7c15ULL, 0, key);
        srv_seen_mark(ss, key);
        ck_assert_int_eq(srv_seen_check(ss, key), 1);
    }
    int reported = 0;
    for (uint64_t v = 1; v <= 100; v++) {
        key_of(v * 0x9e3779b97f4a7c15ULL, 0, key);
        reported += srv_seen_check(ss, key);
    }
    ck_assert_int_ge(reported, 1);
    ck_assert_int_le(reported, 2);
    srv_seen_free(ss);
}
END_TEST

enum { KEYS = 20000 };

typedef struct marker {
    srv_seen *ss;
    uint64_t base;
} marker;

static void *mark_all(void *arg)
{
    marker *m = arg;
    char key[65];
    for (int pass = 0; pass < 5; pass++)
        for (uint64_t i = 0; i < KEYS; i++) {
            key_of(m->base + i, 0, key);
            srv_seen_mark(m->ss, key);
        }
    return NULL;
}

START_TEST(test_concurrent_marks_never_report_others)
{
    /* One thread marks keys 1..KEYS over and over while this one asks for keys whose
     * fingerprints no marked key has (from 2^40 on): each answer must be 0. Afterwards
     * every slot holds a marked key or nothing, so at least one marked key is reported. */
    srv_seen *ss = srv_seen_new(12);
    ck_assert_ptr_nonnull(ss);
    marker m = {ss, 1};
    pthread_t t;
    ck_assert_int_eq(pthread_create(&t, NULL, mark_all, &m), 0);
    char key[65];
    for (int pass = 0; pass < 5; pass++)
        for (uint64_t i = 0; i < KEYS; i++) {
            key_of(((uint64_t)1 << 40) + i, 0, key);
            ck_assert_int_eq(srv_seen_check(ss, key), 0);
        }
    ck_assert_int_eq(pthread_join(t, NULL), 0);
    int reported = 0;
    for (uint64_t i = 0; i < KEYS; i++) {
        key_of(1 + i, 0, key);
        reported += srv_seen_check(ss, key);
    }
    ck_assert_int_ge(reported, 1);
    ck_assert_int_le(reported, 1 << 12);
    srv_seen_free(ss);
}
END_TEST

static Suite *seen_suite(void)
{
    Suite *s = suite_create("seen");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_mark_then_check);
    tcase_add_test(tc, test_small_table_forgets);
    tcase_add_test(tc, test_concurrent_marks_never_report_others);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(seen_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? 0 : 1;
}
