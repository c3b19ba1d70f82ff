/* bode_small_bench: the daemon's work for one small bode request without the HTTP, timed.
 *
 * Usage: bode_small_bench [REQUESTS [POINTS [GRIDS]]]   (defaults 100000, 200, same)
 *
 * Each request is {"system":{"tf":{"num":[4],"den":[1,c,4]}},"w":{"start":0.1,"stop":10,
 * "points":POINTS,"spacing":"log"}} with a damping coefficient c that differs in every
 * request (0.7 + k * 2^-20, so that no two requests are the same, as cache misses are); with
 * GRIDS "distinct" the stop frequency differs too (10 + k * 2^-20: no two grids the same, so
 * the per-thread memos of the last grid and axis never help), and
 * goes through what a worker of ltid does for a miss: api_prepare, api_call_key (the
 * canonical request and its SHA-256) and api_run to JSON. The bodies are written before the
 * clocks start. Prints one JSON line: requests, points, wall seconds in all, microseconds of
 * this thread's CPU time per request in all and per phase (prepare, key, run), wall
 * microseconds per request, requests per CPU second (one core), and the bytes of the last
 * reply. CPU time is the figure to compare on a shared machine: it leaves out the time the
 * thread waited for a core.
 *
 * Built against the project's static libraries, e.g. from the repository root after a Release
 * build in build-rel:
 *   cc -std=c11 -O2 -I . -o /tmp/bode_small_bench bench/bode_small_bench.c \
 *      build-rel/libltapi.a build-rel/libltcore.a \
 *      $(pkg-config --libs jansson libcrypto lapacke openblas fftw3) -lfftw3_threads \
 *      -lpthread -lm */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "api/api.h"

#define BODY_MAX 256

static double clock_s(clockid_t id)
{
    struct timespec ts;

    clock_gettime(id, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_s(void)
{
    return clock_s(CLOCK_THREAD_CPUTIME_ID);
}

int main(int argc, char **argv)
{
    long nreq = argc > 1 ? strtol(argv[1], NULL, 10) : 100000;
    long points = argc > 2 ? strtol(argv[2], NULL, 10) : 200;
    int distinct_grids = argc > 3 && strcmp(argv[3], "distinct") == 0;
    char *bodies;
    size_t *lens;
    double t_prep = 0.0, t_key = 0.0, t_run = 0.0, t0, t1, t2, t3, start, start_cpu;
    size_t last_len = 0;
    int rc = 1;

    if (nreq < 1 || nreq > 100000000 || points < 1 || points > 1000000 ||
        (argc > 3 && !distinct_grids && strcmp(argv[3], "same") != 0)) {
        fprintf(stderr, "usage: %s [REQUESTS [POINTS [same|distinct]]]\n", argv[0]);
        return 2;
    }
    bodies = malloc((size_t)nreq * BODY_MAX);
    lens = malloc((size_t)nreq * sizeof *lens);
    if (bodies == NULL || lens == NULL)
        goto out;
    for (long k = 0; k < nreq; k++) {
        int len = snprintf(bodies + (size_t)k * BODY_MAX, BODY_MAX,
                           "{\"system\":{\"tf\":{\"num\":[4],\"den\":[1,%.17g,4]}},"
                           "\"w\":{\"start\":0.1,\"stop\":%.17g,\"points\":%ld,"
                           "\"spacing\":\"log\"}}",
                           0.7 + (double)(k % 1000000) * 0x1p-20,
                           distinct_grids ? 10.0 + (double)k * 0x1p-20 : 10.0, points);
        if (len < 0 || len >= BODY_MAX)
            goto out;
        lens[k] = (size_t)len;
    }
    start = clock_s(CLOCK_MONOTONIC);
    start_cpu = cpu_s();
    for (long k = 0; k < nreq; k++) {
        api_call *call = NULL;
        api_reply rep = {0};
        char key[65];

        t0 = cpu_s();
        if (api_prepare("bode", bodies + (size_t)k * BODY_MAX, lens[k], NULL, &call, &rep)
            != 0) {
            fprintf(stderr, "bode_small_bench: request %ld refused: %s\n", k,
                    rep.body != NULL ? rep.body : "");
            api_reply_free(&rep);
            goto out;
        }
        t1 = cpu_s();
        if (api_call_key(call, API_FORMAT_JSON, key) != 0) {
            api_call_free(call);
            goto out;
        }
        t2 = cpu_s();
        api_run(call, API_FORMAT_JSON, NULL, &rep);
        t3 = cpu_s();
        if (rep.status != 200) {
            fprintf(stderr, "bode_small_bench: request %ld failed: %s\n", k,
                    rep.body != NULL ? rep.body : "");
            api_reply_free(&rep);
            api_call_free(call);
            goto out;
        }
        last_len = rep.len;
        api_reply_free(&rep);
        api_call_free(call);
        t_prep += t1 - t0;
        t_key += t2 - t1;
        t_run += t3 - t2;
    }
    {
        double wall = clock_s(CLOCK_MONOTONIC) - start, cpu = cpu_s() - start_cpu;
        printf("{\"requests\":%ld,\"points\":%ld,\"seconds\":%.6f,\"cpu_us_per_request\":%.3f,"
               "\"cpu_us_prepare\":%.3f,\"cpu_us_key\":%.3f,\"cpu_us_run\":%.3f,"
               "\"wall_us_per_request\":%.3f,\"requests_per_cpu_s\":%.0f,"
               "\"reply_bytes\":%zu}\n",
               nreq, points, wall, 1e6 * cpu / (double)nreq, 1e6 * t_prep / (double)nreq,
               1e6 * t_key / (double)nreq, 1e6 * t_run / (double)nreq,
               1e6 * wall / (double)nreq, (double)nreq / cpu, last_len);
    }
    rc = 0;
out:
    free(lens);
    free(bodies);
    return rc;
}
