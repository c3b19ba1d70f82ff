/* Tests of server/body.c: shared reply bodies and their homes (the lists that bring a body
 * released on another thread back to the thread that made it). Under AddressSanitizer a
 * body freed twice or never fails the run; ThreadSanitizer checks the lists' ordering. */
#include <check.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "server/body.h"

static char *text(const char *s)
{
    size_t n = strlen(s);
    char *b = malloc(n + 1);
    ck_assert_ptr_nonnull(b);
    memcpy(b, s, n + 1);
    return b;
}

static size_t home_count(srv_body_home *h)
{
    size_t n = 0;
    for (srv_body *b = atomic_load(&h->head); b != NULL; b = b->next)
        n++;
    return n;
}

/* The last release sends the body home (its bytes still readable there), not an earlier
 * one; the drain frees it and empties the home. */
START_TEST(test_last_release_goes_home)
{
    srv_body_home home;
    srv_body_home_init(&home, 1 << 20);
    srv_body *b = srv_body_adopt_at(text("{\"w\":[1]}"), 9, &home);
    ck_assert_ptr_nonnull(b);
    srv_body_ref(b);
    srv_body_release(b);
    ck_assert_uint_eq(home_count(&home), 0);
    srv_body_release(b);
    ck_assert_uint_eq(home_count(&home), 1);
    ck_assert_uint_eq(atomic_load(&home.bytes), 10);
    ck_assert_str_eq(atomic_load(&home.head)->bytes, "{\"w\":[1]}");
    srv_body_home_drain(&home);
    ck_assert_uint_eq(home_count(&home), 0);
    ck_assert_uint_eq(atomic_load(&home.bytes), 0);
    srv_body_home_drain(&home); /* empty: nothing happens */
}
END_TEST

/* A home holds at most about max_bytes: a body that would pass it is freed at once, and one
 * without a home (adopt, copy) is always freed at once. */
START_TEST(test_full_home_and_no_home)
{
    srv_body_home home;
    srv_body_home_init(&home, 25);
    srv_body_release(srv_body_adopt_at(text("0123456789"), 10, &home)); /* 11 bytes */
    srv_body_release(srv_body_adopt_at(text("0123456789"), 10, &home)); /* 22 */
    srv_body_release(srv_body_adopt_at(text("0123456789"), 10, &home)); /* 33 > 25: freed */
    ck_assert_uint_eq(home_count(&home), 2);
    ck_assert_uint_eq(atomic_load(&home.bytes), 22);
    srv_body_release(srv_body_adopt(text("abc"), 3));
    srv_body_release(srv_body_copy("abc", 3));
    ck_assert_uint_eq(home_count(&home), 2);
    srv_body_home_drain(&home);
    ck_assert_uint_eq(atomic_load(&home.bytes), 0);
}
END_TEST

enum { THREADS = 4, PER_THREAD = 5000 };

typedef struct releaser {
    srv_body **bodies;
    size_t n;
} releaser;

static void *release_all(void *arg)
{
    releaser *r = arg;
    for (size_t i = 0; i < r->n; i++) {
        /* read the bytes, as a response being sent does, then let go */
        ck_assert_int_eq(r->bodies[i]->bytes[0], 'x');
        srv_body_release(r->bodies[i]);
    }
    return NULL;
}

/* Four threads release bodies the main thread made, while it drains: every body comes
 * back or is freed exactly once (AddressSanitizer), and the home ends empty. */
START_TEST(test_concurrent_releases_and_drains)
{
    srv_body_home home;
    srv_body_home_init(&home, 64 << 10); /* small: some releases find it full */
    static srv_body *bodies[THREADS][PER_THREAD];
    releaser rs[THREADS];
    pthread_t th[THREADS];
    for (int t = 0; t < THREADS; t++) {
        for (int i = 0; i < PER_THREAD; i++) {
            char *b = malloc(65);
            ck_assert_ptr_nonnull(b);
            memset(b, 'x', 64);
            b[64] = '\0';
            bodies[t][i] = srv_body_adopt_at(b, 64, &home);
            ck_assert_ptr_nonnull(bodies[t][i]);
        }
        rs[t].bodies = bodies[t];
        rs[t].n = PER_THREAD;
    }
    for (int t = 0; t < THREADS; t++)
        ck_assert_int_eq(pthread_create(&th[t], NULL, release_all, &rs[t]), 0);
    for (int k = 0; k < 2000; k++)
        srv_body_home_drain(&home);
    for (int t = 0; t < THREADS; t++)
        pthread_join(th[t], NULL);
    srv_body_home_drain(&home);
    ck_assert_uint_eq(home_count(&home), 0);
    ck_assert_uint_eq(atomic_load(&home.bytes), 0);
}
END_TEST

static Suite *body_suite(void)
{
    Suite *s = suite_create("body");
    TCase *tc = tcase_create("server");
    tcase_add_test(tc, test_last_release_goes_home);
    tcase_add_test(tc, test_full_home_and_no_home);
    tcase_add_test(tc, test_concurrent_releases_and_drains);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(body_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
