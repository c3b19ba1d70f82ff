/* Bad input over HTTP, end to end: every file of the JSONTestSuite parsing corpus
 * ($LTI_SOURCE/../shared/data/JSONTestSuite/test_parsing, skipped with a notice when absent)
 * posted to a real ltid's /v1/bode; semantically bad requests with their JSON Pointer; a
 * 10^12-point request answered with little work and without the daemon's memory growing. Expected values
 * (API.md Errors): n_ files (not JSON) 400; y_ files (JSON, never a valid bode request) 422,
 * except the duplicated-key ones, 400 by design (api.c rejects duplicates); i_ files 400 or
 * 422; never a 5xx, and the daemon is still up and healthy at the end. */
#include <check.h>
#include <jansson.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tests/fixture.h"
#include "tests/server/util_http.h"
#include "tests/server/util_robust.h"
#include "tests/server/util_tmp.h"

static char *dir;
static ltid_proc proc;

static void setup(void)
{
    char *db, *log;
    int rc;
    dir = tmp_dir_make();
    db = tmp_path(dir, "ltid.db");
    log = tmp_path(dir, "server.log");
    rc = ltid_start(&proc, db, log, NULL);
    ck_assert_msg(rc == 0, "ltid did not start (%d)", rc);
    free(db);
    free(log);
}

static void teardown(void)
{
    /* still alive and healthy after everything the test sent */
    http_get_expect(proc.port, "/healthz", NULL, 200);
    ck_assert_int_eq(ltid_stop(&proc, SIGTERM), 0);
    tmp_dir_remove(dir);
}

/* The problem's "status" equals the HTTP status and the content type is problem+json. */
static void assert_problem(const http_resp *r, const char *what)
{
    char ct[128];
    json_error_t err;
    json_t *p = json_loads(r->body, 0, &err);
    ck_assert_msg(p != NULL, "%s: body is not JSON: %s", what, r->body);
    ck_assert_int_eq((int)json_number_value(json_object_get(p, "status")), r->status);
    ck_assert_ptr_nonnull(http_header(r, "Content-Type", ct, sizeof ct));
    ck_assert_msg(strncmp(ct, "application/problem+json", 24) == 0, "%s: %s", what, ct);
    json_decref(p);
}

/* One corpus file POSTed as a bode request: n_ files are 400, y_ files 422 (400 for the
 * duplicated keys, refused by design), i_ files either; always as problem+json. */
static void post_file(const char *name, const char *bytes, size_t len, void *user)
{
    int *counts = user;
    http_resp r;
    char kind = name[0];
    ck_assert_msg(http_request(proc.port, "POST", "/v1/bode",
                               "Content-Type: application/json\r\n", bytes, len, 0, &r) == 0,
                  "%s: no answer (the daemon died?)", name);
    if (kind == 'n') {
        ck_assert_msg(r.status == 400, "%s: %d, want 400", name, r.status);
        counts[0]++;
    } else if (kind == 'y') {
        int want = strstr(name, "duplicated_key") != NULL ? 400 : 422;
        ck_assert_msg(r.status == want, "%s: %d, want %d", name, r.status, want);
        counts[1]++;
    } else {
        ck_assert_msg(r.status == 400 || r.status == 422, "%s: %d", name, r.status);
        counts[2]++;
    }
    assert_problem(&r, name);
    http_resp_free(&r);
}

START_TEST(json_test_suite_over_http)
{
    int counts[3] = {0, 0, 0};
    if (json_test_suite_each("json_test_suite_over_http", post_file, counts) < 0)
        return;
    printf("json_test_suite_over_http: %d n_, %d y_, %d i_ files\n", counts[0], counts[1],
           counts[2]);
    ck_assert_int_gt(counts[0], 100);
    ck_assert_int_gt(counts[1], 50);
}
END_TEST

typedef struct http_case {
    const char *path;
    const char *body;
    int status;
    const char *pointer;   /* NULL: no errors list to check */
} http_case;

static const http_case cases[] = {
    {"/v1/bode", "{\"system\": {\"ss\": {\"A\": [[1, 2]], \"B\": [[1]], \"C\": [[1]]}}}", 422,
     "/system/ss/A"},
    {"/v1/bode", "{\"system\": {\"tf\": {\"num\": [1], \"den\": [0, 0]}}}", 422, "/system/tf/den"},
    {"/v1/bode", "{\"system\": {\"tf\": {\"num\": [1, 2, 3], \"den\": [1, 1]}}}", 422,
     "/system/tf/num"},
    {"/v1/psd", "{\"system\": {\"tf\": {\"num\": [1], \"den\": [1, -1]}}}", 422, "/system"},
    {"/v1/step", "{\"system\": {\"gain\": 1}, \"t\": {\"stop\": 1e12, \"dt\": 1}}", 422, "/t"},
    {"/v1/noise", "{\"n\": \"12\"}", 422, "/n"},
    {"/v1/lsim", "{\"system\": {\"gain\": 1}, \"t\": [0, 1, 3], \"u\": [0, 1, 2]}", 422, "/t/1"},
    {"/v1/info", "{\"system\": {\"tf\": {\"num\": [1], \"den\": [1, 1]}}, \"input\": 7}", 422,
     "/input"},
    {"/v1/batch", "{\"requests\": 5}", 422, "/requests"},
    {"/v1/jobs", "{\"analysis\": \"bode\", \"request\": {\"system\": {\"tf\": {\"num\": [1], "
                 "\"den\": [0]}}}}", 422, "/request/system/tf/den"},
    {"/v1/jobs", "{\"analysis\": \"nope\", \"request\": {}}", 422, "/analysis"},
    {"/v1/jobs", "[1, 2]", 422, ""},
    {"/v1/jobs", "{\"analysis\": \"noise\", \"request\": {\"n\": 1e400}}", 400, NULL},
    {"/v1/bode", "{\"system\": {\"gain\": 1e400}}", 400, NULL},
    {"/v1/bode", "\xef\xbb\xbf{\"system\": {\"gain\": 1}}", 400, NULL},
    /* an integer past 2^63 in digits is a number like any other (JSON has no integer type;
     * the result writer prints such values so): a valid job, as the same request is a valid
     * synchronous one */
    {"/v1/noise", "{\"n\": 2, \"mean\": 10000000000000000000}", 200, NULL},
    {"/v1/jobs", "{\"analysis\": \"noise\", \"request\": {\"n\": 2, \"mean\": "
                 "10000000000000000000}}", 202, NULL},
};

#define NCASES ((int)(sizeof cases / sizeof cases[0]))

static int has_pointer(json_t *p, const char *ptr)
{
    size_t i;
    json_t *e;
    json_array_foreach(json_object_get(p, "errors"), i, e) {
        const char *s = json_string_value(json_object_get(e, "path"));
        if (s != NULL && strcmp(s, ptr) == 0)
            return 1;
    }
    return 0;
}

START_TEST(semantic_errors_over_http)
{
    const http_case *hc = &cases[_i];
    http_resp r;
    json_error_t err;
    json_t *p;
    ck_assert_int_eq(http_post_json(proc.port, hc->path, NULL, hc->body, &r), 0);
    ck_assert_msg(r.status == hc->status, "case %d %s: %d, want %d: %s", _i, hc->path, r.status,
                  hc->status, r.body);
    if (hc->status < 300) {
        http_resp_free(&r);
        return;
    }
    assert_problem(&r, hc->path);
    p = json_loads(r.body, 0, &err);
    if (hc->pointer != NULL)
        ck_assert_msg(has_pointer(p, hc->pointer), "case %d: no error at \"%s\": %s", _i,
                      hc->pointer, r.body);
    json_decref(p);
    http_resp_free(&r);
}
END_TEST

START_TEST(huge_sizes_answer_fast_with_bounded_memory)
{
    /* Expected: 10^12 points (bode grid, noise n, lsim t) are 422 for which the daemon spends
     * under 1 s of CPU each, and the daemon's VmRSS grows by less than 32 MiB over 30 such
     * requests (10^12 doubles would be 8 TB and hours of work: the limit is checked before
     * allocating). The daemon's CPU time, not the time to the answer: on a loaded machine the
     * answer may wait for a core for any time, with no work done meanwhile. Both are printed.
     * The resident set is a fair measure here, though not in general under AddressSanitizer
     * (its quarantine holds freed blocks): 30 small requests put at most a few MiB there. */
    static const char *const bodies[][2] = {
        {"/v1/bode", "{\"system\": {\"gain\": 1}, \"w\": {\"start\": 1, \"stop\": 2, \"points\": "
                     "1e12}}"},
        {"/v1/noise", "{\"n\": 1e12}"},
        {"/v1/lsim", "{\"system\": {\"gain\": 1}, \"t\": {\"stop\": 1e12, \"dt\": 1}, \"u\": "
                     "{\"step\": {}}}"},
    };
    long rss0 = rb_rss_kib(proc.pid), rss1;
    double worst_cpu = 0, worst_wall = 0;
    for (int k = 0; k < 30; k++) {
        http_resp r;
        double c0 = rb_cpu_s(proc.pid), t0 = rb_now(), cpu, wall;
        ck_assert_double_ge(c0, 0);
        ck_assert_int_eq(http_post_json(proc.port, bodies[k % 3][0], NULL, bodies[k % 3][1], &r),
                         0);
        wall = rb_now() - t0;
        cpu = rb_cpu_s(proc.pid) - c0;
        ck_assert_int_eq(r.status, 422);
        ck_assert_msg(cpu < 1.0, "%s took %.2f s of the daemon's CPU", bodies[k % 3][0], cpu);
        worst_cpu = cpu > worst_cpu ? cpu : worst_cpu;
        worst_wall = wall > worst_wall ? wall : worst_wall;
        http_resp_free(&r);
    }
    rss1 = rb_rss_kib(proc.pid);
    printf("huge_sizes: worst %.3f s of CPU, %.3f s to the answer; VmRSS %ld -> %ld KiB\n",
           worst_cpu, worst_wall, rss0, rss1);
    ck_assert_int_gt(rss0, 0);
    ck_assert_msg(rss1 - rss0 < 32 * 1024, "VmRSS %ld -> %ld KiB", rss0, rss1);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("server_input");
    TCase *tc = tcase_create("input");

    tcase_add_checked_fixture(tc, setup, teardown);
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, json_test_suite_over_http);
    tcase_add_loop_test(tc, semantic_errors_over_http, 0, NCASES);
    tcase_add_test(tc, huge_sizes_answer_fast_with_bounded_memory);
    suite_add_tcase(s, tc);
    return ltid_suite_main("server_input", s);
}
