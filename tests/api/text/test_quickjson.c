/* The quick reader (api/text/quickjson.h) against jansson, the reference it must equal: for
 * every text it accepts, json_loadb with api_prepare's flags must accept it too and give the
 * same tree (types, key order, string bytes, the bits of every number). The texts: the
 * JSONTestSuite corpus (Seriot's y_/n_/i_ parsing cases), pseudo-random documents inside and
 * outside the subset, each also with single-byte mutations, and hand-written edge cases whose
 * expected acceptance is stated with them. Acceptance is counted, so that the comparison is
 * not between jansson and an always-declining reader. */
#include <check.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/api.h"
#include "api/text/quickjson.h"
#include "tests/fixture.h"

#define FLAGS (JSON_REJECT_DUPLICATES | JSON_DECODE_ANY | JSON_ALLOW_NUL | JSON_DECODE_INT_AS_REAL)

/* 1 when a and b are the same tree: same types, object keys in the same order, same string
 * bytes, numbers with the same bits. */
static int same_tree(const json_t *a, const json_t *b)
{
    if (json_typeof(a) != json_typeof(b))
        return 0;
    switch (json_typeof(a)) {
    case JSON_OBJECT: {
        void *ia = json_object_iter((json_t *)a), *ib = json_object_iter((json_t *)b);
        if (json_object_size(a) != json_object_size(b))
            return 0;
        while (ia != NULL && ib != NULL) {
            size_t la = json_object_iter_key_len(ia), lb = json_object_iter_key_len(ib);
            if (la != lb || memcmp(json_object_iter_key(ia), json_object_iter_key(ib), la) != 0)
                return 0;
            if (!same_tree(json_object_iter_value(ia), json_object_iter_value(ib)))
                return 0;
            ia = json_object_iter_next((json_t *)a, ia);
            ib = json_object_iter_next((json_t *)b, ib);
        }
        return ia == NULL && ib == NULL;
    }
    case JSON_ARRAY:
        if (json_array_size(a) != json_array_size(b))
            return 0;
        for (size_t i = 0; i < json_array_size(a); i++)
            if (!same_tree(json_array_get(a, i), json_array_get(b, i)))
                return 0;
        return 1;
    case JSON_STRING:
        return json_string_length(a) == json_string_length(b) &&
               memcmp(json_string_value(a), json_string_value(b), json_string_length(a)) == 0;
    case JSON_REAL: {
        double x = json_real_value(a), y = json_real_value(b);
        return memcmp(&x, &y, sizeof x) == 0;
    }
    case JSON_INTEGER:
        return json_integer_value(a) == json_integer_value(b);
    default:
        return 1; /* true, false, null */
    }
}

/* Reads text both ways; returns 1 when the quick reader accepted it (then jansson must have,
 * with the same tree), 0 when it declined. */
static int check_text(const char *text, size_t len)
{
    json_error_t err;
    json_t *q = api_quick_load(text, len);
    json_t *j = json_loadb(text, len, FLAGS, &err);
    int accepted = q != NULL;

    if (q != NULL) {
        ck_assert_msg(j != NULL, "quick accepted what jansson refuses (%s): %.*s", err.text,
                      (int)(len < 200 ? len : 200), text);
        ck_assert_msg(same_tree(q, j), "trees differ: %.*s", (int)(len < 200 ? len : 200),
                      text);
    }
    json_decref(q);
    json_decref(j);
    return accepted;
}

static int check_str(const char *text)
{
    return check_text(text, strlen(text));
}

/* Hand-written cases: what each must give is stated beside it (RFC 8259 grammar for
 * validity; the subset of api/text/quickjson.h for acceptance). */
START_TEST(edge_cases)
{
    /* inside the subset, valid: accepted */
    const char *yes[] = {
        "{}", "[]", "0", "-0", "1e5", "1E+5", "-1.25e-3", "1e-400", "\"\"", "true", "false",
        "null", " \t\r\n[1 , 2]\n", "{\"a\":{\"b\":[true,false,null]}}",
        "\"\\\" \\\\ \\/ \\b \\f \\n \\r \\t\"", "\"\\u0001\\u007f\\u0041\"",
        "{\"a\":1,\"b\":2,\"A\":3}", "[[[[[[[[[[1]]]]]]]]]]",
        "{\"system\":{\"tf\":{\"num\":[4],\"den\":[1,0.7,4]}},\"w\":{\"start\":0.1}}",
        "123456789012345678901234567890", "4.9406564584124654e-324", "2.2250738585072011e-308",
    };
    /* valid JSON outside the subset, or not valid: declined */
    const char *no[] = {
        "", " ", "{\"a\":1,\"a\":2}", "1e400", "-1e400", "\"\\u0000\"", "\"\\u00e9\"",
        "\"\xc3\xa9\"", "\"\\ud83d\\ude00\"", "[1,]", "{\"a\":1,}", "01", "1.", ".5", "+1",
        "[1 2]", "{\"a\" 1}", "{1:2}", "truex", "nul", "[1]x", "\"a", "\"\t\"", "NaN",
        "Infinity", "[", "{", "\"\\x\"", "\"\\u12\"", "1e", "-", "[true1]",
    };
    for (size_t i = 0; i < sizeof yes / sizeof yes[0]; i++)
        ck_assert_msg(check_str(yes[i]) == 1, "declined: %s", yes[i]);
    for (size_t i = 0; i < sizeof no / sizeof no[0]; i++)
        ck_assert_msg(check_str(no[i]) == 0, "accepted: %s", no[i]);
    /* -0 keeps its sign (strtod("-0") is negative zero) */
    json_t *z = api_quick_load("-0", 2);
    ck_assert_ptr_nonnull(z);
    ck_assert(signbit(json_real_value(z)));
    json_decref(z);
    /* the placeholder escape of api/text/fastjson.c decodes to the byte 1 */
    json_t *m = api_quick_load("\"\\u00017\"", 9);
    ck_assert_ptr_nonnull(m);
    ck_assert_uint_eq(json_string_length(m), 2);
    ck_assert_int_eq(json_string_value(m)[0], 1);
    json_decref(m);
}
END_TEST

/* API_QUICK_DEPTH_MAX levels are read, one more is declined (jansson reads both). */
START_TEST(depth_limit)
{
    char text[2 * API_QUICK_DEPTH_MAX + 8];
    for (int d = API_QUICK_DEPTH_MAX; d <= API_QUICK_DEPTH_MAX + 1; d++) {
        size_t n = 0;
        for (int i = 0; i < d; i++)
            text[n++] = '[';
        for (int i = 0; i < d; i++)
            text[n++] = ']';
        ck_assert_int_eq(check_text(text, n), d == API_QUICK_DEPTH_MAX ? 1 : 0);
    }
}
END_TEST

typedef struct corpus_counts {
    int files, accepted;
} corpus_counts;

/* One corpus file as it is and with its first byte dropped (check_text compares the quick
 * reader with jansson on each). */
static void quick_file(const char *name, const char *bytes, size_t len, void *user)
{
    corpus_counts *c = user;
    (void)name;
    c->accepted += check_text(bytes, len);
    if (len > 1)
        check_text(bytes + 1, len - 1);
    c->files++;
}

/* Every file of the JSONTestSuite corpus, and each with its first byte dropped. */
START_TEST(json_test_suite)
{
    corpus_counts c = {0, 0};
    if (json_test_suite_each("json_test_suite", quick_file, &c) < 0)
        return;
    ck_assert_int_gt(c.files, 300);
    /* the corpus's plain y_ cases (numbers, arrays, objects, ASCII strings) */
    ck_assert_int_gt(c.accepted, 40);
}
END_TEST

static uint64_t rng = 0x243f6a8885a308d3u;
static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

typedef struct text {
    char *s;
    size_t len, cap;
} text;

static void add(text *t, const char *s, size_t n)
{
    if (t->len + n + 1 > t->cap) {
        t->cap = (t->len + n + 1) * 2;
        t->s = realloc(t->s, t->cap);
        ck_assert_ptr_nonnull(t->s);
    }
    memcpy(t->s + t->len, s, n);
    t->len += n;
    t->s[t->len] = '\0';
}

static void adds(text *t, const char *s)
{
    add(t, s, strlen(s));
}

static void ws(text *t)
{
    static const char *const w[] = {"", "", "", " ", "\n", "\t ", "\r\n  "};
    adds(t, w[next() % 7]);
}

/* A random string body: mostly plain, now and then an escape or (outside: 1) a byte the
 * subset leaves to jansson. */
static void gen_string(text *t, int outside)
{
    static const char *const esc[] = {"\\\"", "\\\\", "\\/", "\\n", "\\t", "\\u0041",
                                      "\\u0001", "\\u001F"};
    static const char *const odd[] = {"\xc3\xa9", "\\u00e9", "\\u0000", "\\ud83d\\ude00",
                                      "\xff", "\x01"};
    int n = (int)(next() % 8);
    adds(t, "\"");
    for (int i = 0; i < n; i++) {
        uint64_t r = next() % 16;
        if (r == 0)
            adds(t, esc[next() % 8]);
        else if (r == 1 && outside)
            adds(t, odd[next() % 6]);
        else {
            char ch = (char)('a' + next() % 26);
            add(t, &ch, 1);
        }
    }
    adds(t, "\"");
}

static void gen_number(text *t, int outside)
{
    char buf[64];
    switch (next() % 6) {
    case 0:
        snprintf(buf, sizeof buf, "%d", (int)(next() % 2000) - 1000);
        break;
    case 1:
        snprintf(buf, sizeof buf, "%.17g", (double)(int64_t)next() * 0x1p-40);
        break;
    case 2:
        snprintf(buf, sizeof buf, "%.3e", (double)(next() % 100000) * 1e-3);
        break;
    case 3:
        snprintf(buf, sizeof buf, "%dE%+d", (int)(next() % 10), (int)(next() % 620) - 320);
        break;
    case 4:
        snprintf(buf, sizeof buf, "-0.%llu", (unsigned long long)(next() % 1000000));
        break;
    default:
        snprintf(buf, sizeof buf, "%s", outside ? "1e999" : "0");
    }
    adds(t, buf);
}

static void gen_value(text *t, int depth, int outside)
{
    uint64_t r = next() % (depth > 5 ? 5 : 8);
    if (r < 3) {
        gen_number(t, outside);
    } else if (r == 3) {
        gen_string(t, outside);
    } else if (r == 4) {
        static const char *const lit[] = {"true", "false", "null"};
        adds(t, lit[next() % 3]);
    } else if (r < 6) {
        int n = (int)(next() % 5);
        adds(t, "[");
        for (int i = 0; i < n; i++) {
            if (i > 0)
                adds(t, ",");
            ws(t);
            gen_value(t, depth + 1, outside);
            ws(t);
        }
        adds(t, "]");
    } else {
        int n = (int)(next() % 5);
        adds(t, "{");
        for (int i = 0; i < n; i++) {
            char key[16];
            if (i > 0)
                adds(t, ",");
            ws(t);
            /* few distinct keys: outside the subset duplicates happen */
            snprintf(key, sizeof key, "\"k%d\"", outside ? (int)(next() % 3) : i);
            adds(t, key);
            ws(t);
            adds(t, ":");
            ws(t);
            gen_value(t, depth + 1, outside);
            ws(t);
        }
        adds(t, "}");
    }
}

/* 20000 random documents inside the subset (each must be accepted) and 20000 that may leave
 * it; each also with three random single-byte changes (deleted, replaced, inserted) that
 * jansson judges. */
START_TEST(random_documents)
{
    static const char bytes[] = "{}[],:\"\\ 0123456789-+.eEtrufalsn\x01\x80";
    text t = {0};
    int accepted_outside = 0;

    for (int k = 0; k < 40000; k++) {
        int outside = k >= 20000;
        t.len = 0;
        ws(&t);
        gen_value(&t, 0, outside);
        ws(&t);
        int acc = check_text(t.s, t.len);
        if (!outside)
            ck_assert_msg(acc == 1, "declined: %s", t.s);
        accepted_outside += acc;
        for (int m = 0; m < 3; m++) {
            char *c = malloc(t.len + 2);
            size_t at = (size_t)(next() % (t.len + 1)), n = t.len;
            char b = bytes[next() % (sizeof bytes - 1)];
            ck_assert_ptr_nonnull(c);
            memcpy(c, t.s, t.len);
            if (m == 0 && at < n) {
                memmove(c + at, c + at + 1, n - at - 1);
                n--;
            } else if (m == 1 && at < n) {
                c[at] = b;
            } else {
                memmove(c + at + 1, c + at, n - at);
                c[at] = b;
                n++;
            }
            check_text(c, n);
            free(c);
        }
    }
    /* some of the free-form documents happen to be inside the subset too */
    ck_assert_int_gt(accepted_outside, 1000);
    free(t.s);
}
END_TEST

/* api_prepare with and without the quick reader: the same canonical request and the same
 * reply, byte for byte (the quick reader is only a faster way to the same tree), and the
 * same problem for bodies it declines. */
START_TEST(prepare_both_ways)
{
    const char *bodies[][2] = {
        {"bode", "{\"system\":{\"tf\":{\"num\":[4],\"den\":[1,0.7,4]}},\"w\":{\"start\":0.1,"
                 "\"stop\":10,\"points\":50,\"spacing\":\"log\"}}"},
        {"step", "{\"system\":{\"ss\":{\"A\":[[-1,2],[0,-3]],\"B\":[[1],[1]],\"C\":[[1,0]],"
                 "\"outputs\":[\"p\\u0041\"]}},\"t\":{\"stop\":5,\"points\":30}}"},
        {"bode", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,1]}},\"system\":1}"},
        {"bode", "{\"system\":{\"tf\":{\"num\":[1],\"den\":[1,1e999]}}}"},
        {"info", "{\"system\":{\"ss\":{\"A\":[[-1]],\"B\":[[1]],\"C\":[[1]],"
                 "\"inputs\":[\"\xc3\xa9l\xc3\xa9vateur\"]}}}"},
    };
    for (size_t i = 0; i < sizeof bodies / sizeof bodies[0]; i++) {
        api_call *c[2] = {NULL, NULL};
        api_reply p[2] = {{0}, {0}}, r[2] = {{0}, {0}};
        int rc[2];
        for (int q = 0; q < 2; q++) {
            api_quick_json_enabled = q;
            rc[q] = api_prepare(bodies[i][0], bodies[i][1], strlen(bodies[i][1]), NULL, &c[q],
                                &p[q]);
            if (rc[q] == 0)
                api_run(c[q], API_FORMAT_JSON, NULL, &r[q]);
        }
        api_quick_json_enabled = 1;
        ck_assert_int_eq(rc[0], rc[1]);
        if (rc[0] == 0) {
            ck_assert_str_eq(api_call_canonical(c[0]), api_call_canonical(c[1]));
            ck_assert_int_eq(r[0].status, r[1].status);
            ck_assert_uint_eq(r[0].len, r[1].len);
            ck_assert(memcmp(r[0].body, r[1].body, r[0].len) == 0);
        } else {
            ck_assert_str_eq(p[0].body, p[1].body);
        }
        for (int q = 0; q < 2; q++) {
            api_call_free(c[q]);
            api_reply_free(&p[q]);
            api_reply_free(&r[q]);
        }
    }
}
END_TEST

static Suite *quickjson_suite(void)
{
    Suite *s = suite_create("quickjson");
    TCase *tc = tcase_create("against_jansson");
    tcase_add_test(tc, edge_cases);
    tcase_add_test(tc, depth_limit);
    tcase_add_test(tc, json_test_suite);
    tcase_add_test(tc, random_documents);
    tcase_add_test(tc, prepare_both_ways);
    tcase_set_timeout(tc, 120);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(quickjson_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
