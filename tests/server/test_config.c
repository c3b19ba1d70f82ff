/* Configuration: defaults, flags, LTID_* variables, and bad values refused. */
#include <check.h>
#include <stdio.h>
#include <string.h>

#include "server/config.h"

static const char *fake_env(const char *name)
{
    if (strcmp(name, "LTID_PORT") == 0)
        return "9001";
    if (strcmp(name, "LTID_CACHE_MAX_BYTES") == 0)
        return "1MiB";
    if (strcmp(name, "LTID_API_TOKEN") == 0)
        return "s3cret";
    return NULL;
}

static int parse(srv_config *cfg, int argc, char **argv, char *err, size_t errsz)
{
    FILE *sink = fopen("/dev/null", "w");
    int rc = srv_config_parse(cfg, argc, argv, NULL, sink, err, errsz);
    fclose(sink);
    return rc;
}

START_TEST(test_defaults)
{
    /* Expected: the defaults the issue fixes: 127.0.0.1:8080, ltid.db, queue 1024, 16 MiB
     * body (16777216), 256 MiB cache (268435456), job timeout 300 s, ttl 24 h (86400 s),
     * at least one worker, no token, no CORS. */
    srv_config cfg;
    srv_config_default(&cfg);
    ck_assert_str_eq(cfg.bind, "127.0.0.1");
    ck_assert_int_eq(cfg.port, 8080);
    ck_assert_str_eq(cfg.db, "ltid.db");
    ck_assert_uint_eq(cfg.queue, 1024);
    ck_assert_uint_eq(cfg.max_body, 16777216u);
    ck_assert_uint_eq(cfg.cache_max_bytes, 268435456u);
    ck_assert_int_eq(cfg.job_timeout_s, 300);
    ck_assert_int_eq(cfg.job_ttl_s, 86400);
    ck_assert_int_ge(cfg.workers, 1);
    ck_assert_ptr_null(cfg.api_token);
    ck_assert_ptr_null(cfg.cors_origin);
}
END_TEST

START_TEST(test_flags_and_env)
{
    /* Expected: variables apply (port 9001, cache 1 MiB = 1048576, token), flags beat them
     * (--port=0), both "--flag value" and "--flag=value" work, durations take suffixes
     * (2h = 7200 s), sizes too (64k = 65536). */
    srv_config cfg;
    srv_config_default(&cfg);
    char err[256];
    char *argv[] = {"ltid", "--port=0", "--job-ttl", "2h", "--max-body", "64k",
                    "--workers", "3", "--bind", "::1", "--log-level=debug", NULL};
    FILE *sink = fopen("/dev/null", "w");
    int rc = srv_config_parse(&cfg, 11, argv, fake_env, sink, err, sizeof err);
    fclose(sink);
    ck_assert_msg(rc == 0, "%s", err);
    ck_assert_int_eq(cfg.port, 0);
    ck_assert_uint_eq(cfg.cache_max_bytes, 1048576u);
    ck_assert_str_eq(cfg.api_token, "s3cret");
    ck_assert_int_eq(cfg.job_ttl_s, 7200);
    ck_assert_uint_eq(cfg.max_body, 65536u);
    ck_assert_int_eq(cfg.workers, 3);
    ck_assert_str_eq(cfg.bind, "::1");
    ck_assert_int_eq(cfg.log_level, SRV_LOG_DEBUG);
}
END_TEST

START_TEST(test_bad_values)
{
    /* Expected: each of these is refused (-1) with a message naming the flag: a port above
     * 65535, a non-numeric worker count, zero workers, an address that is not an IP literal,
     * a size with an unknown suffix, an unknown flag, a flag without its value. */
    static const char *const cases[][2] = {
        {"--port=70000", "port"},   {"--workers=many", "workers"}, {"--workers=0", "workers"},
        {"--bind=example", "bind"}, {"--max-body=3X", "max-body"}, {"--colour=red", "colour"},
        {"--db", "db"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        srv_config cfg;
        srv_config_default(&cfg);
        char err[256];
        char *argv[] = {"ltid", (char *)cases[i][0], NULL};
        ck_assert_int_eq(parse(&cfg, 2, argv, err, sizeof err), -1);
        ck_assert_msg(strstr(err, cases[i][1]) != NULL, "%s: message '%s'", cases[i][0], err);
    }
}
END_TEST

START_TEST(test_help_lists_flags)
{
    /* Expected: --help returns 1 and its text names every flag of the issue and its
     * variable (LTID_PORT). */
    char buf[8192] = {0};
    FILE *mem = fmemopen(buf, sizeof buf - 1, "w");
    srv_config cfg;
    srv_config_default(&cfg);
    char err[64];
    char *argv[] = {"ltid", "--help", NULL};
    ck_assert_int_eq(srv_config_parse(&cfg, 2, argv, NULL, mem, err, sizeof err), 1);
    fclose(mem);
    static const char *const flags[] = {"--bind", "--port", "--db", "--workers", "--queue",
                                        "--max-body", "--max-points", "--max-order",
                                        "--cache-max-bytes", "--job-timeout", "--job-ttl",
                                        "--api-token", "--cors-origin", "--log-level",
                                        "LTID_PORT"};
    for (size_t i = 0; i < sizeof flags / sizeof flags[0]; i++)
        ck_assert_msg(strstr(buf, flags[i]) != NULL, "help lacks %s", flags[i]);
}
END_TEST

static const char *env_max_body(const char *name)
{
    if (strcmp(name, "LTID_MAX_BODY") == 0)
        return "64MiB";
    if (strcmp(name, "LTID_JOB_TTL") == 0)
        return "1w";
    return NULL;
}

static const char *env_max_body_only(const char *name)
{
    return strcmp(name, "LTID_MAX_BODY") == 0 ? "64MiB" : NULL;
}

START_TEST(test_size_suffixes_and_messages)
{
    /* Expected: --max-body 64MiB = 64 * 2^20 = 67108864 bytes whether given as "--flag=value",
     * "--flag value" or LTID_MAX_BODY, and --max-points takes a size too (2M = 2097152); a bad
     * value is refused with the message of server/flagval.c after where it came from, exactly
     * (ltid's --max-body range is 1024 .. 2^32 = 4294967296; --job-ttl 1 .. INT_MAX). */
    char *forms[][3] = {{"ltid", "--max-body=64MiB", NULL}, {"ltid", "--max-body", "64MiB"}};
    for (size_t i = 0; i < 2; i++) {
        srv_config cfg;
        srv_config_default(&cfg);
        char err[256];
        ck_assert_msg(parse(&cfg, forms[i][2] != NULL ? 3 : 2, forms[i], err, sizeof err) == 0,
                      "%s", err);
        ck_assert_uint_eq(cfg.max_body, 67108864u);
    }
    srv_config cfg;
    srv_config_default(&cfg);
    char err[256];
    char *points[] = {"ltid", "--max-points=2M", NULL};
    ck_assert_int_eq(parse(&cfg, 2, points, err, sizeof err), 0);
    ck_assert_uint_eq(cfg.max_points, 2097152u);

    FILE *sink = fopen("/dev/null", "w");
    char *none[] = {"ltid", NULL};
    srv_config_default(&cfg);
    ck_assert_int_eq(srv_config_parse(&cfg, 1, none, env_max_body_only, sink, err, sizeof err),
                     0);
    ck_assert_uint_eq(cfg.max_body, 67108864u);
    srv_config_default(&cfg);
    ck_assert_int_eq(srv_config_parse(&cfg, 1, none, env_max_body, sink, err, sizeof err), -1);
    ck_assert_str_eq(err, "LTID_JOB_TTL: --job-ttl '1w': expected seconds from 1 to "
                          "2147483647 (suffixes s, m, h, d)");
    fclose(sink);

    char *bad[] = {"ltid", "--max-body", "12XB", NULL};
    srv_config_default(&cfg);
    ck_assert_int_eq(parse(&cfg, 3, bad, err, sizeof err), -1);
    ck_assert_str_eq(err, "command line: --max-body '12XB': expected a size from 1024 to "
                          "4294967296 bytes (suffixes K, M, G, T, e.g. 16MiB)");
    char *small[] = {"ltid", "--max-body=1KiB", NULL};
    ck_assert_int_eq(parse(&cfg, 2, small, err, sizeof err), 0);
    ck_assert_uint_eq(cfg.max_body, 1024u);
    char *tiny[] = {"ltid", "--max-body=1023", NULL};
    ck_assert_int_eq(parse(&cfg, 2, tiny, err, sizeof err), -1);
    ck_assert_ptr_nonnull(strstr(err, "--max-body '1023'"));
}
END_TEST

static Suite *config_suite(void)
{
    Suite *s = suite_create("config");
    TCase *tc = tcase_create("config");
    tcase_add_test(tc, test_defaults);
    tcase_add_test(tc, test_flags_and_env);
    tcase_add_test(tc, test_bad_values);
    tcase_add_test(tc, test_help_lists_flags);
    tcase_add_test(tc, test_size_suffixes_and_messages);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(config_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? 0 : 1;
}
