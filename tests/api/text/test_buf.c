/* api_buf: contents and lengths after appends, the hard cap and the failed state (the
 * contract of api/text/buf.h), and JSON string escaping checked against RFC 8259 section 7 and
 * the Unicode Standard's U+FFFD substitution of maximal subparts (section 3.9, table 3-8),
 * with jansson as an independent JSON and UTF-8 parser. */
#include <check.h>
#include <jansson.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "api/text/buf.h"
#include "api/text/numfmt.h"

/* Appending pieces gives their concatenation; len counts the bytes, data is terminated. */
START_TEST(test_append_and_take)
{
    api_buf b;
    size_t len = 99;
    api_buf_init(&b, 0);
    ck_assert_int_eq(api_buf_puts(&b, "ab"), 0);
    ck_assert_int_eq(api_buf_append(&b, "c\0d", 3), 0);
    ck_assert_int_eq(api_buf_printf(&b, "[%d|%s|%5.2f]", 42, "x", 3.14159), 0);
    ck_assert_int_eq(api_buf_append(&b, NULL, 0), 0);
    /* "ab" + "c\0d" + "[42|x| 3.14]" = 2 + 3 + 12 bytes */
    ck_assert_uint_eq(b.len, 17);
    ck_assert_int_eq(memcmp(b.data, "abc\0d[42|x| 3.14]", 18), 0);
    char *s = api_buf_take(&b, &len);
    ck_assert_ptr_nonnull(s);
    ck_assert_uint_eq(len, 17);
    ck_assert_int_eq(memcmp(s, "abc\0d[42|x| 3.14]", 18), 0);
    free(s);
    /* take resets: the buffer is empty and usable again. */
    ck_assert_ptr_null(b.data);
    ck_assert_uint_eq(b.len, 0);
    ck_assert_int_eq(api_buf_puts(&b, "again"), 0);
    ck_assert_str_eq(b.data, "again");
    api_buf_free(&b);
}
END_TEST

/* An empty buffer hands out "" (not NULL), length 0. */
START_TEST(test_take_empty)
{
    api_buf b;
    size_t len = 99;
    api_buf_init(&b, 10);
    char *s = api_buf_take(&b, &len);
    ck_assert_ptr_nonnull(s);
    ck_assert_str_eq(s, "");
    ck_assert_uint_eq(len, 0);
    free(s);
    /* Nothing appended but the buffer allocated: still "" (api/text/buf.h: data NUL-terminated
     * when non-NULL). */
    api_buf_init(&b, 10);
    ck_assert_int_eq(api_buf_append(&b, NULL, 0), 0);
    ck_assert(b.data == NULL || b.data[0] == '\0');
    s = api_buf_take(&b, &len);
    ck_assert_str_eq(s, "");
    ck_assert_uint_eq(len, 0);
    free(s);
}
END_TEST

/* Many small appends grow the buffer: 100000 x "abc" is 300000 bytes, "abcabc...". */
START_TEST(test_growth)
{
    api_buf b;
    api_buf_init(&b, 0);
    for (int i = 0; i < 100000; i++)
        ck_assert_int_eq(api_buf_append(&b, "abc", 3), 0);
    ck_assert_uint_eq(b.len, 300000);
    ck_assert_uint_ge(b.cap, b.len + 1);
    for (size_t i = 0; i < b.len; i++)
        ck_assert_int_eq(b.data[i], "abc"[i % 3]);
    ck_assert_int_eq(b.data[b.len], '\0');
    api_buf_free(&b);
}
END_TEST

/* printf output longer than any small stack buffer: 1000 'x' then "!" is 1001 bytes. */
START_TEST(test_printf_long)
{
    char big[1001];
    api_buf b;
    memset(big, 'x', 1000);
    big[1000] = '\0';
    api_buf_init(&b, 0);
    ck_assert_int_eq(api_buf_printf(&b, "%s!", big), 0);
    ck_assert_uint_eq(b.len, 1001);
    ck_assert_int_eq(b.data[999], 'x');
    ck_assert_int_eq(b.data[1000], '!');
    ck_assert_int_eq(b.data[1001], '\0');
    api_buf_free(&b);
}
END_TEST

/* The cap: exactly max bytes fit; one more fails, frees, and every later call fails until
 * api_buf_free; take then gives NULL. The cap survives api_buf_free. */
START_TEST(test_cap_and_failed_state)
{
    api_buf b;
    size_t len = 99;
    api_buf_init(&b, 10);
    ck_assert_int_eq(api_buf_puts(&b, "0123456789"), 0);
    ck_assert_uint_eq(b.len, 10);
    ck_assert_int_eq(api_buf_puts(&b, "a"), -1);
    ck_assert_int_ne(b.failed, 0);
    ck_assert_ptr_null(b.data);
    ck_assert_uint_eq(b.len, 0);
    ck_assert_int_eq(api_buf_puts(&b, ""), -1);
    ck_assert_int_eq(api_buf_printf(&b, "%d", 1), -1);
    ck_assert_int_eq(api_buf_double(&b, 1.0), -1);
    ck_assert_int_eq(api_buf_json_string(&b, "x"), -1);
    ck_assert_ptr_null(api_buf_take(&b, &len));
    ck_assert_uint_eq(len, 0);
    ck_assert_int_eq(b.failed, 0); /* take reset it */
    api_buf_free(&b);
    ck_assert_uint_eq(b.max, 10);
    ck_assert_int_eq(api_buf_printf(&b, "%s", "01234567890"), -1); /* 11 bytes */
    api_buf_free(&b);
    /* A long printf past the cap fails as well: 300 bytes > 200. */
    api_buf_init(&b, 200);
    ck_assert_int_eq(api_buf_printf(&b, "%300d", 7), -1);
    ck_assert_ptr_null(b.data);
    api_buf_free(&b);
    /* Doubles up to the cap: "[1,2]" is 5 bytes, so a cap of 4 fails at the last byte. */
    const double x[2] = {1, 2};
    api_buf_init(&b, 4);
    ck_assert_int_eq(api_buf_doubles(&b, x, 2, 1), -1);
    ck_assert_ptr_null(b.data);
    api_buf_free(&b);
    api_buf_init(&b, 5);
    ck_assert_int_eq(api_buf_doubles(&b, x, 2, 1), 0);
    ck_assert_str_eq(b.data, "[1,2]");
    api_buf_free(&b);
}
END_TEST

/* Doubles in the JavaScript layout (api/text/numfmt.h, ECMA-262 Number::toString),
 * non-finite as null; a stride of 2 takes every other element. */
START_TEST(test_doubles)
{
    const double x[] = {1.0, 9.0, 0.5, 9.0, NAN, 9.0, 1e21, 9.0, -0.0, 9.0, 0.1, 9.0};
    api_buf b;
    api_buf_init(&b, 0);
    ck_assert_int_eq(api_buf_doubles(&b, x, 6, 2), 0);
    ck_assert_str_eq(b.data, "[1,0.5,null,1e+21,-0,0.1]");
    api_buf_free(&b);
    ck_assert_int_eq(api_buf_doubles(&b, x, 0, 1), 0);
    ck_assert_str_eq(b.data, "[]");
    api_buf_free(&b);
    ck_assert_int_eq(api_buf_double(&b, INFINITY), 0);
    ck_assert_int_eq(api_buf_double(&b, 123.456), 0);
    ck_assert_str_eq(b.data, "null123.456");
    api_buf_free(&b);
    /* 100000 values through the in-place path: they read back exactly with jansson (whose
     * strtod is independent of api_fmt_double). */
    double *v = malloc(100000 * sizeof *v);
    ck_assert_ptr_nonnull(v);
    for (int i = 0; i < 100000; i++)
        v[i] = sin(i) * pow(10.0, i % 41 - 20);
    ck_assert_int_eq(api_buf_doubles(&b, v, 100000, 1), 0);
    json_error_t err;
    json_t *arr = json_loadb(b.data, b.len, JSON_DECODE_INT_AS_REAL, &err);
    ck_assert_ptr_nonnull(arr);
    ck_assert_uint_eq(json_array_size(arr), 100000);
    for (int i = 0; i < 100000; i++)
        ck_assert(json_number_value(json_array_get(arr, (size_t)i)) == v[i]);
    json_decref(arr);
    free(v);
    api_buf_free(&b);
}
END_TEST

/* api_buf_doubles reserves the worst case (API_FMT_DOUBLES_MAX) and writes in place when
 * that fits under the cap, else appends number by number: both give the same bytes (those
 * of api_fmt_double joined by commas, built here by hand), after text already in the
 * buffer, and a cap one byte short of the text fails. */
START_TEST(test_doubles_near_cap)
{
    enum { N = 3000 };
    static double x[N];
    static char want[N * 26 + 8];
    size_t w = 0;
    want[w++] = '#';
    want[w++] = '[';
    for (int i = 0; i < N; i++) {
        /* 17-digit values, a time grid and integers */
        x[i] = i % 3 == 0 ? sin(i) * 1e-3 : i % 3 == 1 ? i / 100.0 : (double)(i - N / 2);
        char one[API_FMT_DOUBLE_MAX];
        size_t len = api_fmt_double(x[i], one);
        if (i > 0)
            want[w++] = ',';
        memcpy(want + w, one, len);
        w += len;
    }
    want[w++] = ']';
    want[w] = '\0';
    /* caps: none, the worst case exactly, then the text exactly (checked path), one short */
    size_t caps[] = {0, API_FMT_DOUBLES_MAX(N) + 3, w, w - 1};
    for (size_t c = 0; c < sizeof caps / sizeof caps[0]; c++) {
        api_buf b;
        api_buf_init(&b, caps[c]);
        ck_assert_int_eq(api_buf_append(&b, "#", 1), 0);
        int rc = api_buf_doubles(&b, x, N, 1);
        if (c == 3) {
            ck_assert_int_eq(rc, -1);
            ck_assert_ptr_null(b.data);
        } else {
            ck_assert_int_eq(rc, 0);
            ck_assert_uint_eq(b.len, w);
            ck_assert_str_eq(b.data, want);
        }
        api_buf_free(&b);
    }
}
END_TEST

/* api_buf_reserve (api/text/buf.h): after reserving n bytes, appending n bytes leaves the data
 * where it was; a reservation past the cap does nothing (and the appends up to the cap
 * still work); on a failed buffer it fails. */
START_TEST(test_reserve)
{
    api_buf b;
    char chunk[1000];
    memset(chunk, 'z', sizeof chunk);
    api_buf_init(&b, 0);
    ck_assert_int_eq(api_buf_puts(&b, "head"), 0);
    ck_assert_int_eq(api_buf_reserve(&b, 100000), 0);
    const char *at = b.data;
    ck_assert_uint_ge(b.cap, 4 + 100000 + 1);
    for (int i = 0; i < 100; i++)
        ck_assert_int_eq(api_buf_append(&b, chunk, sizeof chunk), 0);
    ck_assert_ptr_eq(b.data, at);
    ck_assert_uint_eq(b.len, 4 + 100000);
    api_buf_free(&b);
    /* cap 10: reserving 20 is ignored, 10 bytes still fit */
    api_buf_init(&b, 10);
    ck_assert_int_eq(api_buf_reserve(&b, 20), 0);
    ck_assert_ptr_null(b.data);
    ck_assert_int_eq(api_buf_puts(&b, "0123456789"), 0);
    ck_assert_int_eq(api_buf_puts(&b, "x"), -1);
    ck_assert_int_eq(api_buf_reserve(&b, 1), -1);
    api_buf_free(&b);
}
END_TEST

static void check_json_string(const char *in, const char *want)
{
    api_buf b;
    api_buf_init(&b, 0);
    ck_assert_int_eq(api_buf_json_string(&b, in), 0);
    ck_assert_str_eq(b.data, want);
    api_buf_free(&b);
}

/* RFC 8259 section 7: '"' and '\' escaped, control characters as the two-character
 * escapes \b \f \n \r \t or \u00XX; '/' and DEL need no escape. */
START_TEST(test_json_escapes)
{
    check_json_string("", "\"\"");
    check_json_string("plain text", "\"plain text\"");
    check_json_string("a\"b\\c/d", "\"a\\\"b\\\\c/d\"");
    check_json_string("\b\f\n\r\t", "\"\\b\\f\\n\\r\\t\"");
    check_json_string("\x01\x1f\x7f", "\"\\u0001\\u001f\x7f\"");
    check_json_string("x\x0by", "\"x\\u000by\"");
}
END_TEST

/* Valid UTF-8 passes unchanged: e-acute (2 bytes), euro sign (3), U+10FFFF and U+1F600 (4),
 * U+2028 (3, legal in JSON strings). */
START_TEST(test_json_utf8_valid)
{
    check_json_string("caf\xc3\xa9 \xe2\x82\xac \xf4\x8f\xbf\xbf \xf0\x9f\x98\x80 \xe2\x80\xa8",
                      "\"caf\xc3\xa9 \xe2\x82\xac \xf4\x8f\xbf\xbf \xf0\x9f\x98\x80 \xe2\x80\xa8\"");
}
END_TEST

#define FFFD "\xef\xbf\xbd"

/* Invalid UTF-8: one U+FFFD per maximal subpart (Unicode 15 section 3.9; the examples of
 * tables 3-8 to 3-11). */
START_TEST(test_json_utf8_invalid)
{
    check_json_string("\xff", "\"" FFFD "\"");
    check_json_string("a\x80z", "\"a" FFFD "z\"");                 /* lone continuation */
    check_json_string("\xc0\xaf", "\"" FFFD FFFD "\"");              /* overlong '/' */
    check_json_string("\xe0\x80\xaf", "\"" FFFD FFFD FFFD "\"");     /* overlong, 3 bytes */
    check_json_string("\xed\xa0\x80", "\"" FFFD FFFD FFFD "\"");     /* surrogate D800 */
    check_json_string("\xf4\x90\x80\x80", "\"" FFFD FFFD FFFD FFFD "\""); /* > U+10FFFF */
    check_json_string("\xe2\x82x", "\"" FFFD "x\"");                 /* truncated euro */
    check_json_string("\xf0\x9f\x98", "\"" FFFD "\"");               /* truncated at end */
    check_json_string("\xf0\x9f\x98\"", "\"" FFFD "\\\"\"");
    /* Table 3-8's example: 61 F1 80 80 E1 80 C2 62 80 63 80 BF 64 -> a FFFD FFFD FFFD b
     * FFFD c FFFD FFFD d. */
    check_json_string("\x61\xf1\x80\x80\xe1\x80\xc2\x62\x80\x63\x80\xbf\x64",
                      "\"a" FFFD FFFD FFFD "b" FFFD "c" FFFD FFFD "d\"");
}
END_TEST

static uint64_t splitmix64(uint64_t *state)
{
    uint64_t z = (*state += UINT64_C(0x9e3779b97f4a7c15));
    z = (z ^ (z >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94d049bb133111eb);
    return z ^ (z >> 31);
}

/* Random byte strings: the literal always parses with jansson (strict UTF-8, strict JSON);
 * and when the input is valid UTF-8 (jansson accepts it as a string) the parsed value is the
 * input itself. */
START_TEST(test_json_random_bytes)
{
    uint64_t state = 3;
    int valid_seen = 0;
    for (int t = 0; t < 20000; t++) {
        unsigned char in[33];
        size_t n = splitmix64(&state) % 32;
        int ascii_only = t % 2 == 0;
        for (size_t i = 0; i < n; i++) {
            unsigned char c = (unsigned char)splitmix64(&state);
            if (ascii_only)
                c &= 0x7f;
            in[i] = c == 0 ? 'z' : c;
        }
        in[n] = '\0';
        api_buf b;
        api_buf_init(&b, 0);
        ck_assert_int_eq(api_buf_json_string(&b, (const char *)in), 0);
        json_error_t err;
        json_t *j = json_loadb(b.data, b.len, JSON_DECODE_ANY, &err);
        ck_assert_msg(j != NULL, "not JSON: %s", err.text);
        ck_assert(json_is_string(j));
        json_t *direct = json_stringn((const char *)in, n);
        if (direct != NULL) {
            valid_seen++;
            ck_assert_uint_eq(json_string_length(j), n);
            ck_assert_int_eq(memcmp(json_string_value(j), in, n), 0);
            json_decref(direct);
        }
        json_decref(j);
        api_buf_free(&b);
    }
    ck_assert_int_ge(valid_seen, 10000); /* every ASCII string is valid */
}
END_TEST

/* RFC 4180 section 2: a field with a comma, a double quote or a line break is enclosed in
 * double quotes (rule 6) and a quote inside it is doubled (rule 7); any other field is
 * written as it is (rule 5 allows quotes around any field, the writer adds none). */
START_TEST(test_csv_fields)
{
    static const char *const cases[][2] = {
        {"", ""},
        {"magnitude", "magnitude"},
        {"y0/u0 dB", "y0/u0 dB"},
        {"a,b", "\"a,b\""},
        {"say \"hi\"", "\"say \"\"hi\"\"\""},
        {"\"", "\"\"\"\""},
        {"line\r\nbreak", "\"line\r\nbreak\""},
        {"lf\nonly", "\"lf\nonly\""},
        {"\",\"", "\"\"\",\"\"\""},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        api_buf b;
        char *out;
        size_t len = 0;
        api_buf_init(&b, 0);
        ck_assert_int_eq(api_buf_csv_field(&b, cases[i][0]), 0);
        out = api_buf_take(&b, &len);
        ck_assert_ptr_nonnull(out);
        ck_assert_str_eq(out, cases[i][1]);
        ck_assert_uint_eq(len, strlen(cases[i][1]));
        free(out);
    }
}
END_TEST

/* A field that passes the cap fails the buffer like any other append. */
START_TEST(test_csv_field_cap)
{
    api_buf b;
    api_buf_init(&b, 6);
    ck_assert_int_eq(api_buf_csv_field(&b, "a\"b"), 0); /* "a""b" is 6 bytes */
    ck_assert_str_eq(b.data, "\"a\"\"b\"");
    ck_assert_int_eq(api_buf_csv_field(&b, ","), -1);
    ck_assert_int_eq(b.failed, 1);
    ck_assert_ptr_null(api_buf_take(&b, NULL));
}
END_TEST

static Suite *buf_suite(void)
{
    Suite *s = suite_create("buf");
    TCase *tc = tcase_create("buf");
    tcase_add_test(tc, test_append_and_take);
    tcase_add_test(tc, test_take_empty);
    tcase_add_test(tc, test_growth);
    tcase_add_test(tc, test_printf_long);
    tcase_add_test(tc, test_cap_and_failed_state);
    tcase_add_test(tc, test_doubles);
    tcase_add_test(tc, test_doubles_near_cap);
    tcase_add_test(tc, test_reserve);
    tcase_add_test(tc, test_json_escapes);
    tcase_add_test(tc, test_json_utf8_valid);
    tcase_add_test(tc, test_json_utf8_invalid);
    tcase_add_test(tc, test_json_random_bytes);
    tcase_add_test(tc, test_csv_fields);
    tcase_add_test(tc, test_csv_field_cap);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(buf_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
