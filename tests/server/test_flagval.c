/* The values of command-line flags (server/flagval.c): sizes and durations with their
 * suffixes, integers, ranges, and the message naming the flag, shared by ltid and lti. */
#include <check.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "server/flagval.h"

START_TEST(test_parse_helpers)
{
    /* Expected: binary multiples (16MiB = 16 * 2^20 = 16777216; 1G = 2^30), plain bytes,
     * durations (5m = 300, 1d = 86400), and malformed inputs refused. */
    uint64_t u;
    int64_t d;
    ck_assert_int_eq(srv_parse_size("16MiB", &u), 0);
    ck_assert_uint_eq(u, 16777216u);
    ck_assert_int_eq(srv_parse_size("1G", &u), 0);
    ck_assert_uint_eq(u, 1073741824u);
    ck_assert_int_eq(srv_parse_size("512", &u), 0);
    ck_assert_uint_eq(u, 512u);
    ck_assert_int_eq(srv_parse_size("-1", &u), -1);
    ck_assert_int_eq(srv_parse_size("12Q", &u), -1);
    ck_assert_int_eq(srv_parse_duration("5m", &d), 0);
    ck_assert_int_eq(d, 300);
    ck_assert_int_eq(srv_parse_duration("1d", &d), 0);
    ck_assert_int_eq(d, 86400);
    ck_assert_int_eq(srv_parse_duration("1w", &d), -1);
    ck_assert_int_eq(srv_parse_duration("", &d), -1);
}
END_TEST

START_TEST(test_sizes)
{
    /* Expected (binary multiples, K = 2^10 ... T = 2^40): 64MiB = 64 * 2^20 = 67108864 in
     * every spelling ltid documents (M, Mi, MiB, MB, either case of the multiple and of b, a
     * space before the suffix); 1K = 1024, 1G = 1073741824, 1T = 1099511627776; plain bytes
     * with or without B; the largest values: 2^64 - 1 bytes, and (2^64 - 1) >> 40 = 16777215 T
     * = 18446742974197923840. */
    static const struct {
        const char *text;
        uint64_t bytes;
    } cases[] = {
        {"64MiB", 67108864u}, {"64M", 67108864u}, {"64Mi", 67108864u}, {"64MB", 67108864u},
        {"64mib", 67108864u}, {"64mb", 67108864u}, {"64 MiB", 67108864u},
        {"1K", 1024u}, {"1k", 1024u}, {"1KiB", 1024u}, {"1kb", 1024u},
        {"16MiB", 16777216u}, {"1G", 1073741824u}, {"1GiB", 1073741824u},
        {"1T", 1099511627776u}, {"4GiB", 4294967296u},
        {"0", 0u}, {"512", 512u}, {"512B", 512u}, {"16777216", 16777216u},
        {"18446744073709551615", UINT64_MAX}, {"16777215T", 18446742974197923840u},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        uint64_t u = 7;
        ck_assert_msg(srv_parse_size(cases[i].text, &u) == 0, "'%s' refused", cases[i].text);
        ck_assert_msg(u == cases[i].bytes, "'%s': %llu", cases[i].text, (unsigned long long)u);
    }
}
END_TEST

START_TEST(test_sizes_refused)
{
    /* Expected: -1 and the output untouched for a sign, a leading space, no digits, a
     * fraction, an unknown or repeated suffix, trailing text, "i" or a lowercase "b" without a
     * multiple, and values past 2^64 - 1 (2^64 in digits; 16777216 T = 2^64). */
    static const char *const bad[] = {
        "", "-1", "+1", " 1", "M", "1.5M", "12XB", "12Q", "1KK", "64MiBs", "64iB", "512b",
        "64 M iB", "18446744073709551616", "16777216T", "1P",
    };
    ck_assert_int_eq(srv_parse_size(NULL, &(uint64_t){0}), -1);
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        uint64_t u = 7;
        ck_assert_msg(srv_parse_size(bad[i], &u) == -1, "'%s' accepted", bad[i]);
        ck_assert_uint_eq(u, 7);
    }
}
END_TEST

START_TEST(test_durations)
{
    /* Expected: seconds, minutes (60), hours (3600), days (86400): 300 = 300s = 5m; 24h =
     * 86400; 7d = 604800; the largest, INT64_MAX s and floor(INT64_MAX / 86400) =
     * 106751991167300 d = 9223372036854720000 s. Refused (output untouched): another or an
     * upper-case suffix, a space, a sign, a fraction, no digits, and values past INT64_MAX. */
    static const struct {
        const char *text;
        int64_t seconds;
    } cases[] = {
        {"300", 300}, {"300s", 300}, {"5m", 300}, {"24h", 86400}, {"7d", 604800}, {"0", 0},
        {"9223372036854775807", INT64_MAX}, {"106751991167300d", 9223372036854720000},
    };
    static const char *const bad[] = {
        "", "1w", "5M", "5 m", " 5", "-5", "+5", "1.5h", "5ms", "s",
        "9223372036854775808", "106751991167301d",
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int64_t d = -7;
        ck_assert_msg(srv_parse_duration(cases[i].text, &d) == 0, "'%s' refused",
                      cases[i].text);
        ck_assert_msg(d == cases[i].seconds, "'%s': %lld", cases[i].text, (long long)d);
    }
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        int64_t d = -7;
        ck_assert_msg(srv_parse_duration(bad[i], &d) == -1, "'%s' accepted", bad[i]);
        ck_assert_int_eq(d, -7);
    }
}
END_TEST

START_TEST(test_flag_messages)
{
    /* Expected: values in range are stored (64MiB = 67108864 within ltid's --max-body range
     * 1024 .. 2^32; 2M points = 2097152; 2h = 7200 s; 500 states); a bad or out-of-range value gives -1, leaves the
     * output alone, and the one-line message names the flag and the value, with the range and
     * the syntax, exactly as both programs print it after their prefix. */
    char err[256];
    uint64_t u = 0;
    int64_t v = 0;
    ck_assert_int_eq(srv_flag_size("max-body", "64MiB", 1024, (uint64_t)1 << 32, &u, err,
                                   sizeof err), 0);
    ck_assert_uint_eq(u, 67108864u);
    ck_assert_int_eq(srv_flag_size("max-body", "12XB", 1024, (uint64_t)1 << 32, &u, err,
                                   sizeof err), -1);
    ck_assert_uint_eq(u, 67108864u);
    ck_assert_str_eq(err, "--max-body '12XB': expected a size from 1024 to 4294967296 bytes "
                          "(suffixes K, M, G, T, e.g. 16MiB)");
    ck_assert_int_eq(srv_flag_size("max-body", "1K", 2048, 4096, &u, err, sizeof err), -1);
    ck_assert_str_eq(err, "--max-body '1K': expected a size from 2048 to 4096 bytes "
                          "(suffixes K, M, G, T, e.g. 16MiB)");

    /* A count takes the same suffixes (2M = 2 * 2^20 = 2097152) and says "count", no bytes. */
    ck_assert_int_eq(srv_flag_count("max-points", "2M", 1, (uint64_t)1 << 40, &u, err,
                                    sizeof err), 0);
    ck_assert_uint_eq(u, 2097152u);
    ck_assert_int_eq(srv_flag_count("max-points", "0", 1, (uint64_t)1 << 40, &u, err,
                                    sizeof err), -1);
    ck_assert_uint_eq(u, 2097152u);
    ck_assert_str_eq(err, "--max-points '0': expected a count from 1 to 1099511627776 "
                          "(suffixes K, M, G, T, e.g. 2M)");

    ck_assert_int_eq(srv_flag_duration("job-ttl", "2h", 1, INT_MAX, &v, err, sizeof err), 0);
    ck_assert_int_eq(v, 7200);
    ck_assert_int_eq(srv_flag_duration("job-ttl", "1w", 1, INT_MAX, &v, err, sizeof err), -1);
    ck_assert_int_eq(v, 7200);
    ck_assert_str_eq(err, "--job-ttl '1w': expected seconds from 1 to 2147483647 "
                          "(suffixes s, m, h, d)");

    ck_assert_int_eq(srv_flag_int("max-order", "500", 1, 100000, &v, err, sizeof err), 0);
    ck_assert_int_eq(v, 500);
    static const char *const bad_ints[] = {"0", "100001", "", "12abc", "1K", "many"};
    for (size_t i = 0; i < sizeof bad_ints / sizeof bad_ints[0]; i++) {
        ck_assert_msg(srv_flag_int("max-order", bad_ints[i], 1, 100000, &v, err, sizeof err)
                          == -1, "'%s' accepted", bad_ints[i]);
        ck_assert_int_eq(v, 500);
        char want[128];
        snprintf(want, sizeof want, "--max-order '%s': expected an integer from 1 to 100000",
                 bad_ints[i]);
        ck_assert_str_eq(err, want);
    }

    /* A short buffer gets the start of the message, terminated. */
    char small[12];
    ck_assert_int_eq(srv_flag_size("max-body", "x", 1, 2, &u, small, sizeof small), -1);
    ck_assert_str_eq(small, "--max-body ");
}
END_TEST

static Suite *flagval_suite(void)
{
    Suite *s = suite_create("flagval");
    TCase *tc = tcase_create("flagval");
    tcase_add_test(tc, test_parse_helpers);
    tcase_add_test(tc, test_sizes);
    tcase_add_test(tc, test_sizes_refused);
    tcase_add_test(tc, test_durations);
    tcase_add_test(tc, test_flag_messages);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(flagval_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
