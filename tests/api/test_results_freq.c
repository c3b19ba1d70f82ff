/* Tests of api/results_freq.c and the log-grid path of api/grid.c through api_prepare +
 * api_run: the per-thread memos of the last log grid and of the last frequency axis's JSON
 * text must give exactly the bytes of a thread that starts empty, and the small bode of the
 * homework must match its closed form. */
#include <check.h>
#include <complex.h>
#include <float.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/freqresp.h"
#include "tests/api/util_api.h"

/* An analysis and its request body. */
typedef struct call_case {
    const char *analysis;
    const char *body;
} call_case;

static const call_case sequence[] = {
    {"bode", "{\"system\":{\"tf\":{\"num\":[4],\"den\":[1,0.7,4]}},"
             "\"w\":{\"start\":0.1,\"stop\":10,\"points\":200,\"spacing\":\"log\"}}"},
    /* the same grid, another system: both memos hit */
    {"bode", "{\"system\":{\"tf\":{\"num\":[1,2],\"den\":[1,0.3,9]}},"
             "\"w\":{\"start\":0.1,\"stop\":10,\"points\":200}}"},
    /* the same grid as an array of the same doubles: the axis memo hits, the grid is read */
    {"psd", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,1]}},"
            "\"w\":{\"start\":0.1,\"stop\":10,\"points\":200}}"},
    /* as many points over another range, then the first grid again */
    {"bode", "{\"system\":{\"tf\":{\"num\":[4],\"den\":[1,0.7,4]}},"
             "\"w\":{\"start\":0.01,\"stop\":100,\"points\":200}}"},
    {"bode", "{\"system\":{\"tf\":{\"num\":[1,2],\"den\":[1,0.3,9]}},"
             "\"w\":{\"start\":0.1,\"stop\":10,\"points\":200}}"},
    /* the automatic grid (500 points over the poles' range), twice with different systems */
    {"bode", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,3,2]}}}"},
    {"bode", "{\"system\":{\"tf\":{\"num\":[5],\"den\":[1,3,2]}}}"},
    /* Hz (the memo keeps the grid before the conversion), the memo's size limit (512 points)
     * and one past it (not memoized) */
    {"bode", "{\"system\":{\"tf\":{\"num\":[4],\"den\":[1,0.7,4]}},"
             "\"w\":{\"start\":0.1,\"stop\":10,\"points\":200,\"units\":\"Hz\"}}"},
    {"bode", "{\"system\":{\"tf\":{\"num\":[4],\"den\":[1,0.7,4]}},"
             "\"w\":{\"start\":0.1,\"stop\":10,\"points\":512}}"},
    {"bode", "{\"system\":{\"tf\":{\"num\":[4],\"den\":[1,0.7,4]}},"
             "\"w\":{\"start\":0.1,\"stop\":10,\"points\":513}}"},
    {"bode", "{\"system\":{\"tf\":{\"num\":[4],\"den\":[1,0.7,4]}},"
             "\"w\":{\"start\":0.1,\"stop\":10,\"points\":513}}"},
    /* a linear grid, then a log one with the same endpoints */
    {"bode", "{\"system\":{\"tf\":{\"num\":[4],\"den\":[1,0.7,4]}},"
             "\"w\":{\"start\":0.1,\"stop\":10,\"points\":200,\"spacing\":\"linear\"}}"},
    {"bode", "{\"system\":{\"tf\":{\"num\":[4],\"den\":[1,0.7,4]}},"
             "\"w\":{\"start\":0.1,\"stop\":10,\"points\":200}}"},
};

enum { NCASES = sizeof sequence / sizeof sequence[0] };

/* The raw reply of one call (status 200 required). */
static char *reply_of(const call_case *c)
{
    int status = 0;
    char *raw = NULL;
    json_t *root = api_test_call(c->analysis, c->body, API_FORMAT_JSON, &status, &raw);
    ck_assert_int_eq(status, 200);
    ck_assert_ptr_nonnull(raw);
    json_decref(root);
    return raw;
}

/* reply_of for another thread: no check assertions there; NULL unless status 200. */
static void *reply_in_thread(void *arg)
{
    const call_case *c = arg;
    int status = 0;
    char *raw = NULL;
    json_t *root = api_test_call(c->analysis, c->body, API_FORMAT_JSON, &status, &raw);
    json_decref(root);
    if (status != 200) {
        free(raw);
        return NULL;
    }
    return raw;
}

/* Expected: every reply of the sequence, answered one after another by this thread (so that
 * memos filled by the earlier calls are used), is byte for byte the reply a new thread gives
 * for that request alone (its memos are empty: the grid and the axis are computed and
 * formatted afresh). */
START_TEST(test_memos_give_the_bytes_of_a_fresh_thread)
{
    for (int pass = 0; pass < 2; pass++) {
        for (int k = 0; k < NCASES; k++) {
            char *here = reply_of(&sequence[k]);
            pthread_t th;
            void *fresh = NULL;
            ck_assert_int_eq(pthread_create(&th, NULL, reply_in_thread, (void *)&sequence[k]),
                             0);
            ck_assert_int_eq(pthread_join(th, &fresh), 0);
            ck_assert_ptr_nonnull(fresh);
            ck_assert_msg(strcmp(here, fresh) == 0, "case %d (pass %d): replies differ", k,
                          pass);
            free(fresh);
            free(here);
        }
    }
}
END_TEST

/* Expected, for the homework request answered twice (the second time through both memos):
 * "w" is exactly core_grid_log(log10(0.1), log10(10), 200), the documented log grid, bit for
 * bit; the magnitude is the closed form 4 / |4 - w^2 + 0.7 jw| (long double) to 8 eps
 * relative and the phase -atan2(0.7 w, 4 - w^2) to 1e-12 degrees. */
START_TEST(test_homework_bode_closed_form)
{
    double w[200];
    core_grid_log(log10(0.1), log10(10.0), 200, w);
    for (int pass = 0; pass < 2; pass++) {
        json_t *root = api_test_ok("bode", sequence[0].body);
        json_t *jw = api_test_at(root, "/w");
        json_t *mag = api_test_at(root, "/channels/0/magnitude");
        json_t *ph = api_test_at(root, "/channels/0/phase_deg");
        ck_assert(jw != NULL && mag != NULL && ph != NULL);
        ck_assert_uint_eq(json_array_size(jw), 200);
        for (size_t k = 0; k < 200; k++) {
            double wk = json_number_value(json_array_get(jw, k));
            ck_assert_msg(api_test_to_bits(wk) == api_test_to_bits(w[k]), "w[%zu]", k);
            long double wl = wk;
            long double complex d = 4.0L - wl * wl + 0.7L * wl * I;
            double m = json_number_value(json_array_get(mag, k));
            ck_assert_double_eq_tol(m / (double)(4.0L / cabsl(d)), 1.0, 8 * DBL_EPSILON);
            double p = json_number_value(json_array_get(ph, k));
            double p_ref = (double)(-atan2l(0.7L * wl, 4.0L - wl * wl) * 180.0L / M_PI);
            ck_assert_double_eq_tol(p, p_ref, 1e-12);
        }
        json_decref(root);
    }
}
END_TEST

/* The CSV reply of the homework request (NULL unless status 200); runs in any thread. */
static void *csv_in_thread(void *arg)
{
    int status = 0;
    char *raw = NULL;
    json_t *root = api_test_call("bode", arg, API_FORMAT_CSV, &status, &raw);
    json_decref(root);
    if (status != 200) {
        free(raw);
        return NULL;
    }
    return raw;
}

/* Expected (CSV keeps its own path): the CSV reply of the homework request after its JSON
 * reply (memos filled) is the CSV reply of a new thread, and its first data row starts with
 * w = 0.1 (the grid's start). */
START_TEST(test_csv_unaffected)
{
    char *json = reply_of(&sequence[0]);
    char *here = csv_in_thread((void *)sequence[0].body);
    ck_assert_ptr_nonnull(here);
    pthread_t th;
    void *fresh = NULL;
    ck_assert_int_eq(pthread_create(&th, NULL, csv_in_thread, (void *)sequence[0].body), 0);
    ck_assert_int_eq(pthread_join(th, &fresh), 0);
    ck_assert_ptr_nonnull(fresh);
    ck_assert_str_eq(here, fresh);
    const char *row = strchr(here, '\n');
    ck_assert_ptr_nonnull(row);
    ck_assert(strncmp(row + 1, "0.1,", 4) == 0);
    free(fresh);
    free(here);
    free(json);
}
END_TEST

static Suite *results_freq_suite(void)
{
    Suite *s = suite_create("results_freq");
    TCase *tc = tcase_create("api");
    tcase_add_test(tc, test_memos_give_the_bytes_of_a_fresh_thread);
    tcase_add_test(tc, test_homework_bode_closed_form);
    tcase_add_test(tc, test_csv_unaffected);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(results_freq_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
