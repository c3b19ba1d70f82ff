/* The large-numeric-array fast path of api_prepare (api/text/fastjson.h) changes nothing that a
 * client sees. The reference is api_prepare with the fast path switched off (plain jansson,
 * the behaviour before the fast path): for every body here both must give the same status
 * and byte-identical problem replies (messages, JSON Pointer paths, line and column of
 * malformed JSON), or the same canonical request. Each body is also checked to take the fast
 * path (or, where said, not to), so that the comparison is not between two jansson runs. */
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/api.h"
#include "api/text/fastjson.h"
#include "api/internal.h"
#include "tests/fixture.h"

/* "[0.5,1.5,...]" of n numbers k + 0.5 (k = 0 .. n-1) separated by sep, into a malloc'd
 * string; bad_at >= 0 puts the text bad there instead. */
static char *num_array(int n, const char *sep, int bad_at, const char *bad)
{
    size_t cap = (size_t)n * 32 + 64, used = 0;
    char *s = malloc(cap);
    ck_assert_ptr_nonnull(s);
    s[used++] = '[';
    for (int k = 0; k < n; k++) {
        int w;
        if (k == bad_at)
            w = snprintf(s + used, cap - used, "%s%s", k > 0 ? sep : "", bad);
        else
            w = snprintf(s + used, cap - used, "%s%d.5", k > 0 ? sep : "", k);
        used += (size_t)w;
    }
    s[used++] = ']';
    s[used] = '\0';
    return s;
}

/* f with its first "%s" replaced by a and its second by b (b may be NULL: ""), malloc'd */
static char *fmt(const char *f, const char *a, const char *b)
{
    size_t n = strlen(f) + strlen(a) + (b != NULL ? strlen(b) : 0) + 1, used = 0;
    char *s = malloc(n);
    int seen = 0;
    ck_assert_ptr_nonnull(s);
    for (const char *p = f; *p != '\0'; p++) {
        if (p[0] == '%' && p[1] == 's') {
            const char *r = seen == 0 ? a : (b != NULL ? b : "");
            memcpy(s + used, r, strlen(r));
            used += strlen(r);
            seen++;
            p++;
        } else {
            s[used++] = *p;
        }
    }
    s[used] = '\0';
    return s;
}

/* Prepares body both ways and compares; returns how many arrays the fast path took. */
static size_t same_both_ways(const char *analysis, const char *body, size_t len)
{
    api_call *cf = NULL, *cp = NULL;
    api_reply rf = {0}, rp = {0};
    api_fast_arrays fa;
    size_t taken;
    int a, b;

    ck_assert_int_eq(api_fast_scan(body, len, &fa), 0);
    taken = fa.count;
    api_fast_free(&fa);
    api_fast_json_enabled = 0;
    b = api_prepare(analysis, body, len, NULL, &cp, &rp);
    api_fast_json_enabled = 1;
    a = api_prepare(analysis, body, len, NULL, &cf, &rf);
    ck_assert_int_eq(a, b);
    if (a == 0) {
        ck_assert_str_eq(api_call_canonical(cf), api_call_canonical(cp));
        /* and the same replies, byte for byte, in both formats */
        for (int f = 0; f < 2; f++) {
            api_reply qf = {0}, qp = {0};
            api_run(cf, (api_format)f, NULL, &qf);
            api_run(cp, (api_format)f, NULL, &qp);
            ck_assert_ptr_nonnull(qf.body);
            ck_assert_ptr_nonnull(qp.body);
            ck_assert_int_eq(qf.status, qp.status);
            ck_assert_uint_eq(qf.len, qp.len);
            ck_assert_msg(memcmp(qf.body, qp.body, qf.len) == 0, "replies differ (format %d)",
                          f);
            api_reply_free(&qf);
            api_reply_free(&qp);
        }
    } else {
        ck_assert_int_eq(rf.status, rp.status);
        ck_assert_msg(strcmp(rf.body, rp.body) == 0, "fast: %s\nplain: %s", rf.body, rp.body);
    }
    api_call_free(cf);
    api_call_free(cp);
    api_reply_free(&rf);
    api_reply_free(&rp);
    return taken;
}

static void count_packed(const json_t *v, size_t *count)
{
    if (api_fast_packed(v, NULL)) {
        (*count)++;
    } else if (json_is_array(v)) {
        for (size_t i = 0; i < json_array_size(v); i++)
            count_packed(json_array_get(v, i), count);
    } else if (json_is_object(v)) {
        const char *key;
        json_t *x;
        json_object_foreach((json_t *)v, key, x)
            count_packed(x, count);
    }
}

/* body read through the fast path with places: the restored tree (the caller drops it). */
static json_t *restored(const char *body, const api_fast_places *places)
{
    api_fast_arrays fa;
    json_error_t err;
    json_t *root;

    ck_assert_int_eq(api_fast_scan(body, strlen(body), &fa), 0);
    root = json_loadb(fa.text != NULL ? fa.text : body, fa.text != NULL ? fa.len : strlen(body),
                      JSON_DECODE_ANY | JSON_DECODE_INT_AS_REAL, &err);
    ck_assert_ptr_nonnull(root);
    ck_assert_int_eq(api_fast_restore(root, &fa, places), 0);
    api_fast_free(&fa);
    return root;
}

/* How many arrays of body api_fast_restore leaves packed where api_prepare asks it to (read
 * by the getters from their doubles rather than from a jansson array). */
static size_t packed_in(const char *body)
{
    json_t *root = restored(body, &api_request_packed_places);
    size_t count = 0;

    count_packed(root, &count);
    json_decref(root);
    return count;
}

/* 1 when v is the array [0.5, 1.5, ..., n - 0.5] (num_array's), packed or not. */
static int is_num_array(const json_t *v, size_t n)
{
    size_t len = 0;

    if (api_fast_packed(v, &len)) {
        if (len != n)
            return 0;
        for (size_t k = 0; k < n; k++) {
            if (api_fast_packed_at(v, k) != (double)k + 0.5)
                return 0;
        }
        return 1;
    }
    if (!json_is_array(v) || json_array_size(v) != n)
        return 0;
    for (size_t k = 0; k < n; k++) {
        const json_t *x = json_array_get(v, k);
        if (!json_is_real(x) || json_real_value(x) != (double)k + 0.5)
            return 0;
    }
    return 1;
}

/* api_fast_restore leaves packed exactly what its table names, whatever the keys: the value
 * of a listed key, each element of the array under a listed array key, nothing under a plain
 * key; every other array comes back as the jansson array of the same numbers. With no table
 * entries nothing stays packed. */
START_TEST(restore_follows_places)
{
    static const char *const keys[] = {"x", NULL};
    static const char *const array_keys[] = {"rows", NULL};
    static const char *const plain_keys[] = {"keep", NULL};
    const api_fast_places places = {keys, array_keys, plain_keys};
    const api_fast_places none = {NULL, NULL, NULL};
    char *a = num_array(64, ",", -1, NULL);
    char body[8192];
    json_t *root;
    size_t count = 0;

    snprintf(body, sizeof body,
             "{\"x\":%s,\"y\":%s,\"rows\":[%s,%s],\"keep\":{\"x\":%s},\"z\":[%s]}", a, a, a, a,
             a, a);
    root = restored(body, &places);
    count_packed(root, &count);
    ck_assert_uint_eq(count, 3);
    ck_assert(api_fast_packed(json_object_get(root, "x"), NULL));
    ck_assert(api_fast_packed(json_array_get(json_object_get(root, "rows"), 1), NULL));
    ck_assert(!api_fast_packed(json_object_get(json_object_get(root, "keep"), "x"), NULL));
    ck_assert(is_num_array(json_object_get(root, "x"), 64));
    ck_assert(is_num_array(json_object_get(root, "y"), 64));
    ck_assert(is_num_array(json_array_get(json_object_get(root, "rows"), 0), 64));
    ck_assert(is_num_array(json_object_get(json_object_get(root, "keep"), "x"), 64));
    ck_assert(is_num_array(json_array_get(json_object_get(root, "z"), 0), 64));
    json_decref(root);

    root = restored(body, &none);
    count = 0;
    count_packed(root, &count);
    ck_assert_uint_eq(count, 0);
    ck_assert(is_num_array(json_object_get(root, "x"), 64));
    json_decref(root);
    free(a);
}
END_TEST

static size_t same_str(const char *analysis, const char *body)
{
    return same_both_ways(analysis, body, strlen(body));
}

START_TEST(valid_requests)
{
    /* Valid psd, lsim and bode requests with arrays of 64 to 5000 numbers (one line, or one
     * number per line with spaces and tabs, an input given as rows, a 70-state model's
     * matrices): the same canonical text either way. */
    char *sig = num_array(5000, ",", -1, NULL);
    char *sig2 = num_array(100, " ,\n\t ", -1, NULL);
    char *t = num_array(64, ",", -1, NULL);
    char *body;

    body = fmt("{\"signal\": %s, \"dt\": 0.01}", sig, NULL);
    ck_assert_uint_eq(same_str("psd", body), 1);
    free(body);
    body = fmt("{\n  \"signal\":\n  %s\n  ,\"dt\": 0.01\n}\n", sig2, NULL);
    ck_assert_uint_eq(same_str("psd", body), 1);
    free(body);
    {
        /* t = 0.5, 1.5, ... is not a valid lsim grid start, so shift: lsim needs t[0] = 0 */
        char *tt = num_array(64, ",", 0, "0");
        body = fmt("{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"t\":%s,\"u\":[%s]}", tt,
                   tt);
        ck_assert_uint_eq(same_str("lsim", body), 2);
        free(body);
        free(tt);
    }
    {
        /* a 70-state diagonal-ish model: rows of 70 numbers */
        size_t cap = 70 * 70 * 8 + 4096, used = 0;
        char *m = malloc(cap);
        ck_assert_ptr_nonnull(m);
        used += (size_t)snprintf(m + used, cap - used, "{\"system\":{\"ss\":{\"A\":[");
        for (int i = 0; i < 70; i++) {
            used += (size_t)snprintf(m + used, cap - used, "%s[", i > 0 ? "," : "");
            for (int j = 0; j < 70; j++)
                used += (size_t)snprintf(m + used, cap - used, "%s%s", j > 0 ? "," : "",
                                         i == j ? "-1" : (j == i + 1 ? "0.5" : "0"));
            used += (size_t)snprintf(m + used, cap - used, "]");
        }
        used += (size_t)snprintf(m + used, cap - used, "],\"B\":[");
        for (int i = 0; i < 70; i++)
            used += (size_t)snprintf(m + used, cap - used, "%s[1]", i > 0 ? "," : "");
        used += (size_t)snprintf(m + used, cap - used, "],\"C\":[[");
        for (int j = 0; j < 70; j++)
            used += (size_t)snprintf(m + used, cap - used, "%s1", j > 0 ? "," : "");
        used += (size_t)snprintf(m + used, cap - used, "]],\"D\":[[0]]}},\"w\":%s}", t);
        ck_assert_uint_eq(same_str("bode", m), 72);
        free(m);
    }
    free(sig);
    free(sig2);
    free(t);
}
END_TEST

START_TEST(invalid_requests)
{
    /* Problems inside and after a large array: a non-finite or non-number element (422 at
     * its index: the fast path declines the array), an overflowing number (400 from
     * jansson), a leading zero, (valid: an underflowing number, integers beyond 64 bits, a
     * subnormal, an upper-case exponent), malformed JSON on the same line after the array and on a
     * later line, a duplicate key after it, a missing comma or colon around it, invalid
     * UTF-8 after it, a top-level array, and a body spelling the placeholder's escape. */
    static const struct { const char *f; int bad_at; const char *bad; size_t taken; } cases[] = {
        {"{\"signal\": %s, \"dt\": 0.01}", 70, "null", 0},
        {"{\"signal\": %s, \"dt\": 0.01}", 70, "\"1\"", 0},
        {"{\"signal\": %s, \"dt\": 0.01}", 70, "1e400", 0},
        {"{\"signal\": %s, \"dt\": 0.01}", 70, "-1e400", 0},
        {"{\"signal\": %s, \"dt\": 0.01}", 70, "01", 0},
        {"{\"signal\": %s, \"dt\": 0.01}", 70, "1.", 0},
        {"{\"signal\": %s, \"dt\": 0.01}", 70, "1e-400", 1},
        {"{\"signal\": %s, \"dt\": 0.01}", 70, "123456789012345678901234567890", 1},
        {"{\"signal\": %s, \"dt\": 0.01}", 70, "-9223372036854775809", 1},
        {"{\"signal\": %s, \"dt\": 0.01}", 70, "4.9406564584124654e-324", 1},
        {"{\"signal\": %s, \"dt\": 0.01}", 70, "1E+2", 1},
        {"{\"signal\": %s, \"dt\": 0.01,}", -1, NULL, 1},
        {"{\"signal\": %s, \"dt\": 0.01\n\n   ,,}", -1, NULL, 1},
        {"{\"signal\": %s, \"dt\": 0.01, \"dt\": 0.02}", -1, NULL, 1},
        {"{\"signal\": %s\n, \"x\": 1, \"x\": 2}", -1, NULL, 1},
        {"{\"signal\": %s \"dt\": 0.01}", -1, NULL, 1},
        {"{\"signal\" %s, \"dt\": 0.01}", -1, NULL, 0},
        {"{\"signal\": %s, \"dt\": \"\xff\"}", -1, NULL, 1},
        {"{\"signal\": %s, \"d\xc3\xa9\": tru}", -1, NULL, 1},
        {"{\"signal\": %s, \"dt\": 0.01", -1, NULL, 1},
        {"%s", -1, NULL, 0},
        {"[%s]", -1, NULL, 1},
        {"{\"signal\": [%s], \"dt\": 0.01}", -1, NULL, 1},
        {"{\"signal\": %s, \"dt\": 0.01, \"m\": \"\\u0001\"}", -1, NULL, 0},
        {"{\"signal\": %s, \"dt\": 0.01} x", -1, NULL, 1},
        {"{\"signal\": %s, \"signal\": %s}", -1, NULL, 2},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char *arr = num_array(80, ",", cases[i].bad_at, cases[i].bad);
        char *body = fmt(cases[i].f, arr, strstr(cases[i].f, "%s, \"signal\": %s") ? arr : NULL);
        size_t taken = same_str("psd", body);
        ck_assert_msg(taken == cases[i].taken, "case %zu: %zu arrays taken", i, taken);
        free(body);
        free(arr);
    }
}
END_TEST

/* Writes sep"key":value (n bytes of value) at out + at; returns the new end. */
static size_t put_member(char *out, size_t at, char sep, char key, const char *v, size_t n)
{
    const char head[5] = {sep, '"', key, '"', ':'};
    memcpy(out + at, head, sizeof head);
    memcpy(out + at + sizeof head, v, n);
    return at + sizeof head + n;
}

/* Writes {"k1":v1,"k2":v2} (values of n1 and n2 bytes) into out, which has room for
 * n1 + n2 + 11 bytes. Returns the length written (no NUL). */
static size_t two_members(char *out, char k1, const char *v1, size_t n1, char k2,
                          const char *v2, size_t n2)
{
    size_t at = put_member(out, 0, '{', k1, v1, n1);
    at = put_member(out, at, ',', k2, v2, n2);
    out[at++] = '}';
    return at;
}

typedef struct around {
    const char *arr;
    int count;
} around;

static void around_file(const char *name, const char *bytes, size_t len, void *user)
{
    around *c = user;
    size_t alen = strlen(c->arr);
    char *body = malloc(len + alen + 32);
    (void)name;
    ck_assert_ptr_nonnull(body);
    size_t blen = two_members(body, 'a', c->arr, alen, 'b', bytes, len);
    ck_assert_uint_ge(same_both_ways("psd", body, blen), 1);
    blen = two_members(body, 'b', bytes, len, 'a', c->arr, alen);
    same_both_ways("psd", body, blen);
    free(body);
    c->count++;
}

/* The JSONTestSuite corpus, when it is there, with a 100-number array placed before each
 * file's text ({"a":[...],"b":<file>}) and after it ({"b":<file>,"a":[...]}): the same reply
 * either way, whatever the file holds (the array before is always taken). */
START_TEST(json_test_suite_around_arrays)
{
    char *arr = num_array(100, ",", -1, NULL);
    around c = {arr, 0};
    int files = json_test_suite_each("json_test_suite_around_arrays", around_file, &c);
    free(arr);
    if (files < 0)
        return;
    ck_assert_int_gt(c.count, 100);
}
END_TEST

START_TEST(packed_arrays)
{
    /* The arrays the getters read without a jansson tree (signal, t, w, u as one array and
     * as one array per input, tf num and den) give the same canonical text and the same
     * replies as plain jansson, valid or not (the problems and their JSON Pointer paths
     * below come from the plain path, the reference); each body states how many arrays stay
     * packed, so that the packed route is the one compared. Arrays elsewhere (ss matrix rows,
     * x0, a compare's submitted result) are rebuilt as jansson arrays: 0 packed. */
    static const char *const ss2 =
        "{\"ss\":{\"A\":[[-1]],\"B\":[[1,0.5]],\"C\":[[1]],\"D\":[[0,0]]}}";
    char *a64 = num_array(64, ",", 0, "0");       /* 0, 1.5, 2.5, ...: increasing from 0 */
    char *a65 = num_array(65, ",", 0, "0");
    char *w_dec = num_array(80, ",", 70, "1");    /* not increasing at index 70 */
    char *w_neg = num_array(80, ",", 3, "-2");    /* negative at index 3 */
    char *t_bad = num_array(64, ",", -1, NULL);   /* 0.5, 1.5, ...: does not start at 0 */
    char *coef = num_array(70, " , ", -1, NULL);
    char *sig = num_array(3000, ",", -1, NULL);
    static char buf[131072];
    static const struct { const char *analysis, *f; size_t packed; } cases[] = {
        /* lsim: t and u one array; u one array per input; wrong u lengths and shapes */
        {"lsim", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"t\":%1,\"u\":%1}", 2},
        {"lsim", "{\"system\":%S,\"t\":%1,\"u\":[%1,%1]}", 3},
        {"lsim", "{\"system\":%S,\"t\":%1,\"u\":[%1,%2]}", 3},
        {"lsim", "{\"system\":%S,\"t\":%1,\"u\":[%1,[1,2]]}", 2},
        {"lsim", "{\"system\":%S,\"t\":%1,\"u\":[%1]}", 2},
        {"lsim", "{\"system\":%S,\"t\":%1,\"u\":%1}", 2},
        {"lsim", "{\"system\":%S,\"t\":%1,\"u\":[%1,%1,%1]}", 4},
        {"lsim", "{\"system\":%S,\"t\":%1,\"u\":[%1,\"x\"]}", 2},
        {"lsim", "{\"system\":%S,\"t\":%1,\"u\":[%1,1]}", 2},
        {"lsim", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"t\":[0,1],\"u\":[1,%1]}", 1},
        {"lsim", "{\"system\":%S,\"t\":%1,\"u\":{\"noise\":{\"t\":%1}}}", 2},
        {"lsim", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"t\":%1,\"u\":%2}", 2},
        {"lsim", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"t\":%T,\"u\":%1}", 2},
        {"lsim", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"t\":%1,\"u\":%1,"
                 "\"x0\":%1}", 2},
        {"lsim", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"t\":%1,"
                 "\"u\":{\"step\":%1}}", 1},
        /* step: a given t */
        {"step", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"t\":%1}", 1},
        {"step", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"t\":{\"stop\":%1}}", 0},
        /* bode: w given; not increasing; negative; w given where a number is wanted */
        {"bode", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"w\":%1}", 1},
        {"bode", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"w\":%D}", 1},
        {"bode", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"w\":%N}", 1},
        {"bode", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"w\":{\"start\":%1}}", 0},
        /* tf with 70 coefficients: num longer than den (improper), both, num only */
        {"bode", "{\"system\":{\"tf\":{\"num\":%C,\"den\":[1,2]}}}", 1},
        {"info", "{\"system\":{\"tf\":{\"num\":%C,\"den\":%C}}}", 2},
        {"info", "{\"system\":{\"tf\":{\"num\":[1],\"den\":%C}}}", 1},
        {"info", "{\"system\":{\"tf\":{\"num\":[1],\"den\":%C,\"x\":%C}}}", 1},
        /* psd: data form; given to bode (unknown field); model form with w; both */
        {"psd", "{\"signal\":%G,\"dt\":0.01,\"nperseg\":128}", 1},
        {"psd", "{\"signal\":%G,\"dt\":0.01,\"method\":\"periodogram\"}", 1},
        {"bode", "{\"signal\":%G,\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}}}", 1},
        {"psd", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},\"w\":%1}", 1},
        {"psd", "{\"signal\":%G,\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}}}", 1},
        {"psd", "{\"signal\":%G,\"dt\":%1}", 1},
        /* batch items, and compare (its submitted fields stay jansson arrays) */
        {"batch", "{\"requests\":[{\"analysis\":\"psd\",\"signal\":%G,\"dt\":1},"
                  "{\"analysis\":\"bode\",\"system\":{\"tf\":{\"num\":[1],\"den\":[1,2]}},"
                  "\"w\":%1}]}", 2},
        {"compare", "{\"analysis\":\"bode\",\"request\":{\"system\":{\"tf\":{\"num\":[1],"
                    "\"den\":[1,2]}},\"w\":%1},\"submitted\":{\"w\":%1}}", 1},
        /* ss matrix rows of 65 columns (A of order 1 with B, C wide rows: an error) */
        {"bode", "{\"system\":{\"ss\":{\"A\":[[-1]],\"B\":[%L],\"C\":[[1]],\"D\":[%L]}}}", 0},
    };

    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        size_t used = 0;
        for (const char *p = cases[i].f; *p != '\0'; p++) {
            const char *r = NULL;
            if (p[0] == '%') {
                switch (p[1]) {
                case '1': r = a64; break;
                case '2': r = a65; break;
                case 'D': r = w_dec; break;
                case 'N': r = w_neg; break;
                case 'T': r = t_bad; break;
                case 'C': r = coef; break;
                case 'G': r = sig; break;
                case 'S': r = ss2; break;
                case 'L': r = a65; break;
                default: break;
                }
            }
            if (r != NULL) {
                ck_assert_uint_lt(used + strlen(r), sizeof buf);
                memcpy(buf + used, r, strlen(r));
                used += strlen(r);
                p++;
            } else {
                ck_assert_uint_lt(used + 1, sizeof buf);
                buf[used++] = *p;
            }
        }
        ck_assert_uint_lt(used, sizeof buf);
        buf[used] = '\0';
        ck_assert_msg(packed_in(buf) == cases[i].packed, "case %zu: %zu packed", i,
                      packed_in(buf));
        ck_assert_uint_ge(same_str(cases[i].analysis, buf), cases[i].packed);
    }
    free(a64);
    free(a65);
    free(w_dec);
    free(w_neg);
    free(t_bad);
    free(coef);
    free(sig);
}
END_TEST

static Suite *fastjson_suite(void)
{
    Suite *s = suite_create("fastjson");
    TCase *tc = tcase_create("core");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, valid_requests);
    tcase_add_test(tc, invalid_requests);
    tcase_add_test(tc, packed_arrays);
    tcase_add_test(tc, restore_follows_places);
    tcase_add_test(tc, json_test_suite_around_arrays);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(fastjson_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
