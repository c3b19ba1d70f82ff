/* lti: one analysis from the command line, through exactly the calls the daemon makes.
 *
 *   lti [--csv] [--max-body SIZE] [--max-points N] [--max-order N] ANALYSIS [FILE|-]
 *
 * Reads the request (FILE, or standard input for - or no FILE), writes the result body to
 * standard output. The limits are ltid's flags of the same names, read by the same parser
 * (server/flagval.h): "--max-body 64MiB" or "--max-body=64MiB". Exit status: 0 success; 2 an
 * invalid request (the problem+json on standard output) or command line (a message on
 * standard error); 1 an internal failure (a message on standard error). */
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "api/api.h"
#include "server/flagval.h"

/* OpenBLAS starts its worker threads when it is loaded, before main can ask for one thread
 * (core_runtime_init), and they spin on sched_yield for a while before they sleep: as long
 * as a short lti run lasts, a second core kept busy for nothing. This OpenBLAS function
 * (the one its fork handler uses) stops them; with another BLAS the weak reference is
 * NULL and nothing happens. */
extern int blas_thread_shutdown_(void) __attribute__((weak));

static void usage(FILE *out)
{
    const char *const *names = api_analysis_names();
    api_limits lim;

    api_limits_default(&lim);
    fprintf(out, "usage: lti [--csv] [LIMITS] ANALYSIS [FILE|-]\n"
                 "       lti --help | --version\n\n"
                 "Runs one ltid analysis on the JSON request in FILE (standard input for - or\n"
                 "no FILE) and writes the result to standard output (CSV with --csv).\n"
                 "Exit status: 0 success, 2 invalid request (problem+json on standard output)\n"
                 "or command line (a message on standard error), 1 internal failure.\n\n"
                 "Limits (the daemon's flags of the same names and values; --flag VALUE or\n"
                 "--flag=VALUE; sizes and counts take the suffixes K, M, G, T, as in 64MiB):\n"
                 "  --max-body SIZE    largest request in bytes (default %zu)\n"
                 "  --max-points N     samples or frequencies per array, 2M too (default %zu)\n"
                 "  --max-order N      states of a model (default %d)\n\nAnalyses:",
            lim.max_body, lim.max_points, lim.max_order);
    for (size_t i = 0; names[i] != NULL; i++)
        fprintf(out, " %s", names[i]);
    fprintf(out, "\n");
}

/* Reads the whole stream into a malloc'd buffer (at most max bytes + 1, so that the caller
 * can tell an oversized body). Returns NULL on a read or allocation failure. */
static char *read_all(FILE *in, size_t max, size_t *len)
{
    size_t cap = 65536, n = 0;
    char *buf = malloc(cap);

    if (buf == NULL)
        return NULL;
    for (;;) {
        size_t got;
        if (n == cap) {
            char *p;
            if (cap > max)
                break;
            cap *= 2;
            p = realloc(buf, cap);
            if (p == NULL) {
                free(buf);
                return NULL;
            }
            buf = p;
        }
        got = fread(buf + n, 1, cap - n, in);
        n += got;
        if (got == 0) {
            if (ferror(in)) {
                free(buf);
                return NULL;
            }
            break;
        }
    }
    *len = n;
    return buf;
}

/* The limits lti takes: ltid's flags of the same names, with the same kind of value (a size
 * for the body, a count written like a size for points, an integer for order). */
typedef enum limit_id { LIMIT_BODY, LIMIT_POINTS, LIMIT_ORDER } limit_id;

static const struct limit_flag {
    const char *flag; /* without the leading "--" */
    limit_id id;
    uint64_t min, max;
} limit_flags[] = {
    {"max-body", LIMIT_BODY, 1, (uint64_t)1 << 40},
    {"max-points", LIMIT_POINTS, 1, (uint64_t)1 << 40},
    {"max-order", LIMIT_ORDER, 1, 100000},
};

/* If argv[*i] is a limit flag, "--flag VALUE" or "--flag=VALUE", stores its value in lim,
 * leaves *i on the last argument it used and returns 1. Returns 0 for any other argument, and
 * -1 with a message naming the flag on standard error when the value is missing or bad. */
static int parse_limit(int argc, char **argv, int *i, api_limits *lim)
{
    const char *arg = argv[*i], *value;
    const struct limit_flag *f = NULL;
    char msg[256];
    size_t len;

    if (strncmp(arg, "--", 2) != 0)
        return 0;
    len = strcspn(arg + 2, "=");
    for (size_t k = 0; k < sizeof limit_flags / sizeof limit_flags[0]; k++)
        if (strlen(limit_flags[k].flag) == len && strncmp(arg + 2, limit_flags[k].flag, len) == 0)
            f = &limit_flags[k];
    if (f == NULL)
        return 0;
    if (arg[2 + len] == '=') {
        value = arg + 2 + len + 1;
    } else if (*i + 1 < argc) {
        value = argv[++*i];
    } else {
        fprintf(stderr, "lti: --%s needs a value\n", f->flag);
        return -1;
    }
    if (f->id == LIMIT_ORDER) {
        int64_t v;
        if (srv_flag_int(f->flag, value, (int64_t)f->min, (int64_t)f->max, &v, msg,
                         sizeof msg) != 0)
            goto bad_value;
        lim->max_order = (int)v;
    } else {
        uint64_t u;
        if (f->id == LIMIT_BODY) {
            if (srv_flag_size(f->flag, value, f->min, f->max, &u, msg, sizeof msg) != 0)
                goto bad_value;
            lim->max_body = (size_t)u;
        } else {
            if (srv_flag_count(f->flag, value, f->min, f->max, &u, msg, sizeof msg) != 0)
                goto bad_value;
            lim->max_points = (size_t)u;
        }
    }
    return 1;
bad_value:
    fprintf(stderr, "lti: %s\n", msg);
    return -1;
}

/* A large reply into a pipe goes 64 KiB (the default pipe buffer) at a time, each a wake-up
 * of the reader: ask Linux for a 1 MiB buffer (the unprivileged maximum by default). Only a
 * request; elsewhere nothing changes. */
static void widen_pipe(size_t len)
{
#if defined(__linux__)
    struct stat st;
    if (len >= ((size_t)1 << 20) && fstat(STDOUT_FILENO, &st) == 0 && S_ISFIFO(st.st_mode))
        (void)fcntl(STDOUT_FILENO, 1031 /* F_SETPIPE_SZ */, 1 << 20);
#else
    (void)len;
#endif
}

static int write_reply(const api_reply *rep)
{
    widen_pipe(rep->len);
    if (fwrite(rep->body, 1, rep->len, stdout) != rep->len)
        return -1;
    if (rep->len > 0 && rep->body[rep->len - 1] != '\n')
        fputc('\n', stdout);
    return fflush(stdout) == 0 ? 0 : -1;
}

int main(int argc, char **argv)
{
    api_format fmt = API_FORMAT_JSON;
    const char *analysis = NULL, *file = NULL;
    api_limits lim;
    api_call *call = NULL;
    api_reply rep = {0};
    FILE *in = stdin;
    char *body = NULL;
    size_t len = 0;
    int status = 1;

    core_runtime_init();
    if (blas_thread_shutdown_ != NULL)
        blas_thread_shutdown_();
    api_limits_default(&lim);
    for (int i = 1; i < argc; i++) {
        int limit = parse_limit(argc, argv, &i, &lim);
        if (limit < 0)
            return 2;
        if (limit > 0)
            continue;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            return 0;
        }
        if (strcmp(argv[i], "--version") == 0) {
            printf("lti %s (%s)\n", LTI_VERSION, API_ENGINE_VERSION);
            return 0;
        }
        if (strcmp(argv[i], "--csv") == 0) {
            fmt = API_FORMAT_CSV;
        } else if (analysis == NULL) {
            analysis = argv[i];
        } else if (file == NULL) {
            file = argv[i];
        } else {
            usage(stderr);
            return 2;
        }
    }
    if (analysis == NULL) {
        usage(stderr);
        return 2;
    }
    if (file != NULL && strcmp(file, "-") != 0) {
        in = fopen(file, "rb");
        if (in == NULL) {
            fprintf(stderr, "lti: cannot open %s\n", file);
            return 1;
        }
    }
    body = read_all(in, lim.max_body, &len);
    if (in != stdin)
        fclose(in);
    if (body == NULL) {
        fprintf(stderr, "lti: cannot read the request\n");
        goto out;
    }
    if (api_prepare(analysis, body, len, &lim, &call, &rep) != 0) {
        if (rep.body == NULL) {
            fprintf(stderr, "lti: out of memory\n");
            goto out;
        }
        if (write_reply(&rep) != 0) {
            fprintf(stderr, "lti: cannot write the output\n");
            goto out;
        }
        status = rep.status >= 500 ? 1 : 2;
        if (status == 1)
            fprintf(stderr, "lti: internal failure (status %d)\n", rep.status);
        goto out;
    }
    api_run(call, fmt, NULL, &rep);
    if (rep.body == NULL) {
        fprintf(stderr, "lti: out of memory\n");
        goto out;
    }
    if (rep.status >= 500) {
        fprintf(stderr, "lti: internal failure: %.*s\n", (int)rep.len, rep.body);
        goto out;
    }
    if (write_reply(&rep) != 0) {
        fprintf(stderr, "lti: cannot write the output\n");
        goto out;
    }
    status = rep.status == 200 ? 0 : 2;
out:
    api_reply_free(&rep);
    api_call_free(call);
    free(body);
    return status;
}
