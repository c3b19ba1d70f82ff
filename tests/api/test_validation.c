/* Request validation: every kind of bad request gives its status and the JSON Pointer of
 * the offending value (API.md "Errors"); the JSONTestSuite parsing corpus; limits. The
 * expected statuses and paths come from API.md's contract and the field tables' documented
 * rules. */
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/api.h"
#include "tests/fixture.h"
#include "util_api.h"

#define TF1 "{\"tf\": {\"num\": [1], \"den\": [1, 1]}}"
#define ROW8 "[0, 0, 0, 0, 0, 0, 0, 0]"
#define D9X8 "[" ROW8 "," ROW8 "," ROW8 "," ROW8 "," ROW8 "," ROW8 "," ROW8 "," ROW8 "," ROW8 "]"

typedef struct bad_case {
    const char *analysis;
    const char *body;
    int status;
    const char *path;   /* NULL: the status alone is checked (no errors list, e.g. 400) */
} bad_case;

static const bad_case cases[] = {
    /* the document */
    {"bode", "{", 400, NULL},
    {"bode", "{\"system\": 1,}", 400, NULL},
    {"bode", "{\"a\": 1, \"a\": 2}", 400, NULL},
    {"bode", "[]", 422, ""},
    {"bode", "3", 422, ""},
    {"nosuch", "{}", 404, NULL},
    {"bode", "{\"system\": " TF1 ", \"bogus\": 1}", 422, "/bogus"},
    {"bode", "{}", 422, "/system"},
    {"bode", "{\"system\": 1}", 422, "/system"},
    {"bode", "{\"system\": {}}", 422, "/system"},
    {"bode", "{\"system\": {\"tf\": {\"num\": [1], \"den\": [1]}, \"gain\": 1}}", 422, "/system"},
    {"bode", "{\"system\": {\"spline\": 1}}", 422, "/system/spline"},
    /* tf */
    {"bode", "{\"system\": {\"tf\": {\"num\": [1, 2, 3], \"den\": [1, 1]}}}", 422,
     "/system/tf/num"},
    {"bode", "{\"system\": {\"tf\": {\"num\": [1], \"den\": [0, 0]}}}", 422, "/system/tf/den"},
    {"bode", "{\"system\": {\"tf\": {\"num\": [1], \"den\": [1, \"x\"]}}}", 422,
     "/system/tf/den/1"},
    {"bode", "{\"system\": {\"tf\": {\"den\": [1, 1]}}}", 422, "/system/tf/num"},
    {"bode", "{\"system\": {\"tf\": {\"num\": [1], \"den\": [1, 1], \"x\": 0}}}", 422,
     "/system/tf/x"},
    {"bode", "{\"system\": {\"tf\": {\"num\": [], \"den\": [1, 1]}}}", 422, "/system/tf/num"},
    {"bode", "{\"system\": {\"tf\": {\"num\": 1, \"den\": [1, 1]}}}", 422, "/system/tf/num"},
    /* ss */
    {"bode", "{\"system\": {\"ss\": {\"A\": [[1, 2]], \"B\": [[1]], \"C\": [[1]]}}}", 422,
     "/system/ss/A"},
    {"bode", "{\"system\": {\"ss\": {\"A\": [[-1]], \"B\": [[1], [2]], \"C\": [[1]]}}}", 422,
     "/system/ss/B"},
    {"bode", "{\"system\": {\"ss\": {\"A\": [[-1, 0], [0, -2]], \"B\": [[1], [1, 2]], "
             "\"C\": [[1, 1]]}}}", 422, "/system/ss/B/1"},
    {"bode", "{\"system\": {\"ss\": {\"A\": [[-1]], \"B\": [[1]], \"C\": [[1, 2]]}}}", 422,
     "/system/ss/C/0"},
    {"bode", "{\"system\": {\"ss\": {\"A\": [[-1]], \"B\": [[1]], \"C\": [[1]], \"D\": [[1, "
             "2]]}}}", 422, "/system/ss/D/0"},
    {"bode", "{\"system\": {\"ss\": {\"A\": [[-1]], \"B\": [[1]], \"C\": [[1]], \"inputs\": "
             "[\"a\", \"b\"]}}}", 422, "/system/ss/inputs"},
    {"bode", "{\"system\": {\"ss\": {\"A\": [[-1]], \"B\": [[1]], \"C\": [[1], [2]], "
             "\"outputs\": [\"a\", \"a\"]}}}", 422, "/system/ss/outputs/1"},
    {"bode", "{\"system\": {\"ss\": {\"A\": [], \"B\": [], \"C\": []}}}", 422, "/system/ss/D"},
    {"bode", "{\"system\": {\"ss\": {\"A\": [[-1]], \"C\": [[1]]}}}", 422, "/system/ss/B"},
    /* zpk, gain */
    {"bode", "{\"system\": {\"zpk\": {\"poles\": [[-1, 1]]}}}", 422, "/system/zpk/poles"},
    {"bode", "{\"system\": {\"zpk\": {\"zeros\": [1, 2], \"poles\": [-1]}}}", 422,
     "/system/zpk/zeros"},
    {"bode", "{\"system\": {\"zpk\": {\"poles\": [[1, 2, 3]]}}}", 422, "/system/zpk/poles/0"},
    {"bode", "{\"system\": {\"gain\": \"2\"}}", 422, "/system/gain"},
    /* interconnections */
    {"bode", "{\"system\": {\"series\": [{\"ss\": {\"A\": [[-1]], \"B\": [[1]], \"C\": [[1], "
             "[1]]}}, " TF1 "]}}", 422, "/system/series/1"},
    {"bode", "{\"system\": {\"parallel\": [" TF1 ", {\"ss\": {\"A\": [[-1]], \"B\": [[1, 1]], "
             "\"C\": [[1]]}}]}}", 422, "/system/parallel/1"},
    {"bode", "{\"system\": {\"series\": []}}", 422, "/system/series"},
    {"bode", "{\"system\": {\"series\": [" TF1 ", {\"tf\": {\"num\": [1, 1, 1], \"den\": "
             "[1]}}]}}", 422, "/system/series/1/tf/num"},
    {"bode", "{\"system\": {\"feedback\": {\"forward\": " TF1 ", \"sign\": 2}}}", 422,
     "/system/feedback/sign"},
    {"bode", "{\"system\": {\"feedback\": {\"backward\": " TF1 "}}}", 422,
     "/system/feedback/forward"},
    {"bode", "{\"system\": {\"select\": {\"system\": " TF1 ", \"input\": 3}}}", 422,
     "/system/select/input"},
    {"bode", "{\"system\": {\"select\": {\"input\": 0}}}", 422, "/system/select/system"},
    /* flight builders */
    {"bode", "{\"system\": {\"short_period\": {\"u0\": -1, \"Z_alpha\": 0, \"M_alpha\": 0, "
             "\"M_alpha_dot\": 0, \"M_q\": 0}}}", 422, "/system/short_period/u0"},
    {"bode", "{\"system\": {\"short_period\": {\"u0\": 871, \"Z_alpha\": 0, \"M_alpha\": 0, "
             "\"M_alpha_dot\": 0}}}", 422, "/system/short_period/M_q"},
    {"bode", "{\"system\": {\"turbulence\": {\"model\": \"kolmogorov\", \"V\": 100, \"sigma\": "
             "1, \"L\": 100}}}", 422, "/system/turbulence/model"},
    {"bode", "{\"system\": {\"turbulence\": {\"sigma\": 1, \"L\": 100}}}", 422,
     "/system/turbulence/V"},
    {"bode", "{\"system\": {\"turbulence\": {\"component\": \"p\", \"V\": 100, \"sigma\": 1, "
             "\"L\": 100}}}", 422, "/system/turbulence/b"},
    {"bode", "{\"system\": {\"turbulence\": {\"V\": 100, \"altitude_ft\": 500}}}", 422,
     "/system/turbulence/severity"},
    {"bode", "{\"system\": {\"turbulence\": {\"V\": 100, \"sigma\": 1}}}", 422,
     "/system/turbulence/L"},
    /* selectors */
    {"bode", "{\"system\": " TF1 ", \"input\": 1}", 422, "/input"},
    {"bode", "{\"system\": " TF1 ", \"output\": \"nope\"}", 422, "/output"},
    {"bode", "{\"system\": " TF1 ", \"input\": 0.5}", 422, "/input"},
    /* frequency grids */
    {"bode", "{\"system\": " TF1 ", \"w\": [1, 0.5]}", 422, "/w/1"},
    {"bode", "{\"system\": " TF1 ", \"w\": [-1, 1]}", 422, "/w/0"},
    {"bode", "{\"system\": " TF1 ", \"w\": []}", 422, "/w"},
    {"bode", "{\"system\": " TF1 ", \"w\": {\"start\": 0, \"stop\": 10}}", 422, "/w/start"},
    {"bode", "{\"system\": " TF1 ", \"w\": {\"start\": 1, \"stop\": 10, \"points\": 0}}", 422,
     "/w/points"},
    {"bode", "{\"system\": " TF1 ", \"w\": {\"start\": 1, \"stop\": 10, \"points\": 3e6}}", 422,
     "/w/points"},
    {"bode", "{\"system\": " TF1 ", \"w\": {\"start\": 1, \"stop\": 10, \"units\": \"rpm\"}}",
     422, "/w/units"},
    {"bode", "{\"system\": " TF1 ", \"w\": {\"start\": \"1\", \"stop\": 10}}", 422, "/w/start"},
    {"bode", "{\"system\": " TF1 ", \"w\": {\"start\": 10, \"stop\": 1}}", 422, "/w/stop"},
    {"bode", "{\"system\": " TF1 ", \"w\": \"auto\"}", 422, "/w"},
    /* time grids */
    {"step", "{\"system\": " TF1 ", \"t\": [0, 1, 2.5, 3]}", 422, "/t/2"},
    {"step", "{\"system\": " TF1 ", \"t\": [1, 2, 3]}", 422, "/t/0"},
    {"step", "{\"system\": " TF1 ", \"t\": {\"stop\": 1, \"dt\": 0.1, \"points\": 11}}", 422,
     "/t"},
    {"step", "{\"system\": " TF1 ", \"t\": {\"stop\": 1, \"dt\": -0.1}}", 422, "/t/dt"},
    {"step", "{\"system\": " TF1 ", \"t\": {\"stop\": 1e6, \"dt\": 1e-6}}", 422, "/t"},
    {"step", "{\"system\": " TF1 ", \"t\": {\"dt\": 0.1}}", 422, "/t/stop"},
    {"impulse", "{\"system\": " TF1 ", \"t\": [0]}", 422, "/t"},
    /* lsim */
    {"lsim", "{\"system\": " TF1 ", \"t\": [0, 1]}", 422, "/u"},
    {"lsim", "{\"system\": " TF1 ", \"u\": [0, 1]}", 422, "/t"},
    {"lsim", "{\"system\": " TF1 ", \"t\": [0, 1], \"u\": [0, 1, 2]}", 422, "/u"},
    {"lsim", "{\"system\": {\"ss\": {\"A\": [[-1]], \"B\": [[1, 1]], \"C\": [[1]]}}, \"t\": [0, "
             "1], \"u\": [[0, 1]]}", 422, "/u"},
    {"lsim", "{\"system\": {\"ss\": {\"A\": [[-1]], \"B\": [[1, 1]], \"C\": [[1]]}}, \"t\": [0, "
             "1], \"u\": [[0, 1], [0]]}", 422, "/u/1"},
    {"lsim", "{\"system\": " TF1 ", \"t\": [0, 1], \"u\": [0, 1], \"x0\": [1, 2]}", 422, "/x0"},
    {"lsim", "{\"system\": " TF1 ", \"t\": [0, 1], \"u\": [0, 1], \"method\": \"rk4\"}", 422,
     "/method"},
    {"lsim", "{\"system\": " TF1 ", \"t\": [0, 1], \"u\": {\"chirp\": {}}}", 422, "/u"},
    {"lsim", "{\"system\": " TF1 ", \"t\": [0, 1], \"u\": {\"noise\": {\"std\": -1}}}", 422,
     "/u/noise/std"},
    {"lsim", "{\"system\": " TF1 ", \"t\": [0, 1], \"u\": {\"noise\": {\"seed\": -1}}}", 422,
     "/u/noise/seed"},
    {"lsim", "{\"system\": " TF1 ", \"t\": [0, 1], \"u\": {\"sine\": {}}}", 422,
     "/u/sine/frequency"},
    {"lsim", "{\"system\": " TF1 ", \"t\": [0, 1], \"u\": [0, \"a\"]}", 422, "/u/1"},
    /* psd */
    {"psd", "{\"system\": {\"tf\": {\"num\": [1], \"den\": [1, -1]}}}", 422, "/system"},
    {"psd", "{\"system\": {\"tf\": {\"num\": [1, 0], \"den\": [1, 1]}}}", 422, "/system"},
    {"psd", "{\"system\": " TF1 ", \"signal\": [1, 2], \"dt\": 1}", 422, "/signal"},
    {"psd", "{\"signal\": [1, 2, 3]}", 422, "/dt"},
    {"psd", "{\"signal\": [1, 2, 3], \"dt\": 1, \"nperseg\": 4}", 422, "/nperseg"},
    {"psd", "{\"signal\": [1, 2, 3], \"dt\": 1, \"window\": \"kaiser\"}", 422, "/window"},
    {"psd", "{\"signal\": [1, 2, 3], \"dt\": 1, \"detrend\": true}", 422, "/detrend"},
    {"psd", "{\"signal\": [1, 2, 3], \"dt\": 1, \"input_psd\": 1}", 422, "/input_psd"},
    {"psd", "{\"signal\": [1, 2, 3, 4], \"dt\": 1, \"nperseg\": 2, \"noverlap\": 2}", 422,
     "/noverlap"},
    {"psd", "{\"system\": " TF1 ", \"input_psd\": -1}", 422, "/input_psd"},
    {"psd", "{}", 422, ""},
    /* noise */
    {"noise", "{\"n\": 0}", 422, "/n"},
    {"noise", "{\"n\": 1.5}", 422, "/n"},
    {"noise", "{}", 422, "/n"},
    {"noise", "{\"n\": 1, \"seed\": -1}", 422, "/seed"},
    {"noise", "{\"n\": 1, \"seed\": 4294967296}", 422, "/seed"},
    {"noise", "{\"n\": 1, \"std\": 1, \"psd\": 1, \"dt\": 1}", 422, "/std"},
    {"noise", "{\"n\": 1, \"psd\": 1}", 422, "/dt"},
    /* turbulence analysis */
    {"turbulence", "{\"system\": " TF1 ", \"t\": [0, 1]}", 422, "/system"},
    {"turbulence", "{\"system\": {\"turbulence\": {\"V\": 100, \"sigma\": 1, \"L\": 100}}}", 422,
     "/t"},
    /* batch and compare */
    {"batch", "{\"requests\": []}", 422, "/requests"},
    {"batch", "{\"requests\": [{\"analysis\": \"batch\", \"requests\": []}]}", 422,
     "/requests/0/analysis"},
    {"batch", "{\"requests\": [{\"n\": 1}]}", 422, "/requests/0/analysis"},
    {"batch", "{\"requests\": [{\"analysis\": \"nope\"}]}", 422, "/requests/0/analysis"},
    {"batch", "{\"requests\": [3]}", 422, "/requests/0"},
    {"compare", "{\"analysis\": \"batch\", \"request\": {}, \"submitted\": {}}", 422,
     "/analysis"},
    {"compare", "{\"analysis\": \"bode\", \"request\": {\"system\": 1}, \"submitted\": {}}", 422,
     "/request/system"},
    {"compare", "{\"analysis\": \"bode\", \"request\": {\"system\": " TF1 "}}", 422,
     "/submitted"},
    /* numbers that are not finite doubles do not parse */
    {"bode", "{\"system\": {\"gain\": 1e400}}", 400, NULL},
    /* info: at most 64 channels (9 x 8 = 72 here) */
    {"info", "{\"system\": {\"ss\": {\"A\": [], \"B\": [], \"C\": [], \"D\": " D9X8 "}}}",
     422, "/system"},
    /* the order limit (500 states) is checked before building */
    {"info", "{\"system\": {\"ss\": {\"A\": [[]], \"B\": [[1]], \"C\": [[1]]}}}", 422,
     "/system/ss/A"},
};

START_TEST(bad_request_status_and_path)
{
    const bad_case *bc = &cases[_i];
    int status;
    char *raw = NULL;
    json_t *p = api_test_call(bc->analysis, bc->body, API_FORMAT_JSON, &status, &raw);

    ck_assert_msg(status == bc->status, "case %d (%s %s): status %d, want %d: %s", _i,
                  bc->analysis, bc->body, status, bc->status, raw);
    ck_assert_ptr_nonnull(p);
    ck_assert_int_eq((int)json_number_value(json_object_get(p, "status")), bc->status);
    ck_assert(json_is_string(json_object_get(p, "title")));
    if (bc->path != NULL)
        ck_assert_msg(api_test_has_path(p, bc->path), "case %d (%s): no error at \"%s\": %s",
                      _i, bc->body, bc->path, raw);
    if (bc->status == 400)
        ck_assert_ptr_nonnull(strstr(json_string_value(json_object_get(p, "detail")), "line"));
    json_decref(p);
    free(raw);
}
END_TEST

START_TEST(malformed_reports_line_and_column)
{
    /* "{\n  \"system\": }" breaks at line 2; jansson reports the column of the token. */
    int status;
    json_t *p = api_test_call("bode", "{\n  \"system\": }", API_FORMAT_JSON, &status, NULL);
    ck_assert_int_eq(status, 400);
    ck_assert_ptr_nonnull(strstr(json_string_value(json_object_get(p, "detail")),
                                 "line 2, column"));
    json_decref(p);
}
END_TEST

START_TEST(several_problems_listed)
{
    /* Two independent bad fields: both are listed (unknown field and a wrong type). */
    int status;
    json_t *p = api_test_call("bode", "{\"system\": " TF1 ", \"x\": 1, \"w\": true}",
                              API_FORMAT_JSON, &status, NULL);
    ck_assert_int_eq(status, 422);
    ck_assert(api_test_has_path(p, "/x"));
    ck_assert(api_test_has_path(p, "/w"));
    json_decref(p);
}
END_TEST

START_TEST(body_over_limit_is_413)
{
    /* max_body = 10 bytes: a 20-byte body is 413 before parsing. */
    api_limits lim;
    api_call *call = NULL;
    api_reply rep = {0};
    const char *body = "{\"n\": 1, \"seed\": 12}";
    api_limits_default(&lim);
    lim.max_body = 10;
    ck_assert_int_eq(api_prepare("noise", body, strlen(body), &lim, &call, &rep), -1);
    ck_assert_int_eq(rep.status, 413);
    ck_assert_ptr_null(call);
    api_reply_free(&rep);
}
END_TEST

/* "{"system": {"series": [{"series": [ ... TF1 ... ]}]}}" nested depth times. */
static char *nested_series(int depth)
{
    size_t cap = (size_t)depth * 16 + 128, len = 0;
    char *s = malloc(cap);
    len += (size_t)snprintf(s + len, cap - len, "{\"system\": ");
    for (int i = 0; i < depth; i++)
        len += (size_t)snprintf(s + len, cap - len, "{\"series\": [");
    len += (size_t)snprintf(s + len, cap - len, "%s", TF1);
    for (int i = 0; i < depth; i++)
        len += (size_t)snprintf(s + len, cap - len, "]}");
    snprintf(s + len, cap - len, ", \"w\": [1]}");
    return s;
}

START_TEST(nesting_limits)
{
    /* max_depth = 64: 64 nested series are fine (magnitude of 1/(s+1) at w = 1 is 1/sqrt 2),
     * 65 are 422 at the innermost offending /system/series/0/... path. */
    int status;
    char *ok = nested_series(64), *bad = nested_series(65);
    json_t *r = api_test_call("bode", ok, API_FORMAT_JSON, &status, NULL);
    ck_assert_int_eq(status, 200);
    ck_assert_double_eq_tol(api_test_num(r, "/channels/0/magnitude/0"), 0.7071067811865476,
                            1e-15);
    json_decref(r);
    r = api_test_call("bode", bad, API_FORMAT_JSON, &status, NULL);
    ck_assert_int_eq(status, 422);
    ck_assert_ptr_nonnull(strstr(json_string_value(api_test_at(r, "/errors/0/path")),
                                 "/system/series/0/series/0"));
    json_decref(r);
    free(ok);
    free(bad);
}
END_TEST

START_TEST(json_too_deep_is_422)
{
    /* 3000 nested arrays (balanced) exceed jansson's depth: 422 "nested too deeply";
     * unbalanced (never closed) they are malformed: 400. */
    size_t n = 3000;
    char *s = malloc(2 * n + 16);
    int status;
    json_t *p;
    size_t len = 0;
    memcpy(s, "{\"a\":", 5);
    len = 5;
    for (size_t i = 0; i < n; i++)
        s[len++] = '[';
    for (size_t i = 0; i < n; i++)
        s[len++] = ']';
    s[len++] = '}';
    s[len] = '\0';
    p = api_test_call("bode", s, API_FORMAT_JSON, &status, NULL);
    ck_assert_int_eq(status, 422);
    ck_assert_ptr_nonnull(strstr(json_string_value(json_object_get(p, "detail")),
                                 "nested too deeply"));
    json_decref(p);
    s[5 + n] = '\0';
    p = api_test_call("bode", s, API_FORMAT_JSON, &status, NULL);
    ck_assert_int_eq(status, 400);
    json_decref(p);
    free(s);
}
END_TEST

START_TEST(output_size_checked_before_allocating)
{
    /* max_points = 100: a 3-output, 2-input model on 80 frequencies is 6 x 80 = 480
     * channel points > 4 x 100. */
    api_limits lim;
    api_call *call = NULL;
    api_reply rep = {0};
    const char *body = "{\"system\": {\"ss\": {\"A\": [[-1]], \"B\": [[1, 1]], \"C\": [[1], "
                       "[1], [1]]}}, \"w\": {\"start\": 1, \"stop\": 10, \"points\": 80}}";
    api_limits_default(&lim);
    lim.max_points = 100;
    ck_assert_int_eq(api_prepare("bode", body, strlen(body), &lim, &call, &rep), -1);
    ck_assert_int_eq(rep.status, 422);
    ck_assert_ptr_nonnull(strstr(rep.body, "\"/w\""));
    api_reply_free(&rep);
}
END_TEST

START_TEST(batch_output_bounded)
{
    /* max_points = 100: a batch limit of 16 x 100 = 1600 numbers; 40 noise requests of 50
     * samples produce 2000 (api_call_cost): 422 at /requests. 20 of them (1000) pass. */
    api_limits lim;
    api_call *call = NULL;
    api_reply rep = {0};
    char body[8192];
    size_t len = 0;
    api_limits_default(&lim);
    lim.max_points = 100;
    for (int round = 0; round < 2; round++) {
        int count = round == 0 ? 40 : 20;
        len = (size_t)snprintf(body, sizeof body, "{\"requests\": [");
        for (int i = 0; i < count; i++)
            len += (size_t)snprintf(body + len, sizeof body - len, "%s{\"analysis\": \"noise\", "
                                    "\"n\": 50}", i > 0 ? ", " : "");
        len += (size_t)snprintf(body + len, sizeof body - len, "]}");
        if (round == 0) {
            ck_assert_int_eq(api_prepare("batch", body, len, &lim, &call, &rep), -1);
            ck_assert_int_eq(rep.status, 422);
            ck_assert_ptr_nonnull(strstr(rep.body, "\"/requests\""));
        } else {
            ck_assert_int_eq(api_prepare("batch", body, len, &lim, &call, &rep), 0);
        }
        api_reply_free(&rep);
        api_call_free(call);
        call = NULL;
    }
}
END_TEST

/* The JSONTestSuite parsing corpus (n_: must be rejected as malformed, y_: valid JSON, which
 * is never a valid bode request). The two y_ files with duplicated keys are rejected as 400 by
 * design (JSON_REJECT_DUPLICATES). */
typedef struct corpus_counts {
    int n, y;
} corpus_counts;

static void validate_file(const char *name, const char *bytes, size_t len, void *user)
{
    corpus_counts *c = user;
    api_call *call = NULL;
    api_reply rep = {0};
    int want;
    ck_assert_int_eq(api_prepare("bode", bytes, len, NULL, &call, &rep), -1);
    ck_assert_ptr_nonnull(rep.body);
    if (name[0] == 'n') {
        want = 400;
        c->n++;
    } else if (name[0] == 'y') {
        want = strstr(name, "duplicated_key") != NULL ? 400 : 422;
        c->y++;
    } else {
        want = 0; /* implementation-defined: 400 or 422, only no crash */
    }
    if (want != 0)
        ck_assert_msg(rep.status == want, "%s: status %d, want %d", name, rep.status, want);
    else
        ck_assert(rep.status == 400 || rep.status == 422);
    api_reply_free(&rep);
}

START_TEST(json_test_suite)
{
    corpus_counts c = {0, 0};
    if (json_test_suite_each("json_test_suite", validate_file, &c) < 0)
        return;
    ck_assert_int_gt(c.n, 100);
    ck_assert_int_gt(c.y, 50);
}
END_TEST

static Suite *validation_suite(void)
{
    Suite *s = suite_create("api_validation");
    TCase *tc = tcase_create("validation");
    tcase_add_loop_test(tc, bad_request_status_and_path, 0,
                        (int)(sizeof cases / sizeof cases[0]));
    tcase_add_test(tc, malformed_reports_line_and_column);
    tcase_add_test(tc, several_problems_listed);
    tcase_add_test(tc, body_over_limit_is_413);
    tcase_add_test(tc, nesting_limits);
    tcase_add_test(tc, json_too_deep_is_422);
    tcase_add_test(tc, output_size_checked_before_allocating);
    tcase_add_test(tc, batch_output_bounded);
    tcase_add_test(tc, json_test_suite);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(validation_suite());
    int failed;
    srunner_run_all(sr, CK_NORMAL);
    failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? 0 : 1;
}
