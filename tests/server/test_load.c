/* Load on the ltid server: 128 keep-alive connections, each a client thread, send a mix of
 * analyses (bode, step, lsim, psd, info, noise; cached and uncached) and bad requests (422,
 * 400, 404) in rounds. Expected (docs/guarantees.md): no socket error, no 5xx, every status
 * the one its request kind must get, and the server's heap flat between rounds: the bytes the
 * allocator holds for the program after the last round at most HEAP_GROWTH_BYTES above the
 * same count after the first (warm) round.
 *
 * The server runs in this process (srv_server_start after core_runtime_init: what ltid's
 * main does, minus the signal wait) so that the allocator's own count is readable: glibc's
 * mallinfo2 in a plain build, the sanitizer runtime's count under AddressSanitizer or
 * ThreadSanitizer. The resident set is no measure of a leak under a sanitizer: ASan keeps
 * freed blocks in a quarantine of up to 256 MiB that fills as the load runs, so ltid's VmRSS
 * grew by 60 MiB in 8 s with nothing leaked; the sanitizer's count of allocated bytes leaves
 * the quarantine out. VmRSS is still printed. An unreachable block is also reported by
 * LeakSanitizer when this process exits (ASan builds), which fails the test.
 *
 * The time is bounded: 150 s in a plain build, 8 s under AddressSanitizer, 4 s under
 * ThreadSanitizer (LTI_LOAD_SECONDS overrides). */
#include <check.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/core.h"
#include "server/config.h"
#include "server/log.h"
#include "server/server.h"
#include "tests/server/util_http.h"
#include "tests/server/util_robust.h"
#include "tests/server/util_tmp.h"

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define LOAD_ASAN 1
#endif
#if __has_feature(thread_sanitizer)
#define LOAD_TSAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) && !defined(LOAD_ASAN)
#define LOAD_ASAN 1
#endif
#if defined(__SANITIZE_THREAD__) && !defined(LOAD_TSAN)
#define LOAD_TSAN 1
#endif

#if defined(LOAD_TSAN)
#define LOAD_SECONDS 4.0
#define ROUNDS 2
#elif defined(LOAD_ASAN)
#define LOAD_SECONDS 8.0
#define ROUNDS 2
#else
#define LOAD_SECONDS 150.0
#define ROUNDS 10
#endif

#if defined(LOAD_ASAN) || defined(LOAD_TSAN)
/* From the sanitizer runtime (<sanitizer/allocator_interface.h>, which GCC does not ship):
 * the bytes of blocks allocated and not yet freed; a block in ASan's quarantine counts as
 * freed. */
size_t __sanitizer_get_current_allocated_bytes(void);
#define HEAP_SOURCE "sanitizer allocated bytes"
#else
#include <malloc.h>
#define HEAP_SOURCE "mallinfo2 uordblks + hblkhd"
#endif

#define NCONN 128
/* The server's bounded stores that the test sets: the in-memory result cache and the queue of
 * results waiting for the SQLite writer (its rate is capped, so the queue need not be empty
 * when a round ends). Set small so that their filling cannot pass for a leak. */
#define CACHE_MEM_BYTES (8u << 20)
#define CACHE_WRITE_QUEUE_BYTES (8u << 20)
/* What may legitimately be added after the first round, each store from empty to full:
 * those two (16 MiB, and 1/16 more for the map of request bytes to keys beside the memory
 * cache); the replies released back to each of the 2 workers, at most 8 MiB a worker
 * (HOME_MAX_BYTES, server/server.c: 16 MiB); and 16 MiB for the rest: SQLite's page caches
 * (2 MiB by default for each of its 5 connections: the HTTP threads', one a worker and job
 * worker, the writer's), libmicrohttpd's 16 KiB a connection for the 128 connections, and the
 * allocator's per-thread caches. 48.5 MiB in all; measured, the heap moves by about 2 MiB
 * from round to round (12.6 to 14.6 MiB in a plain build). A leak of one block a request is
 * past it after 48.5 MiB / (requests after the first round): about 350 bytes a request in the
 * 150 s plain run at 1,000 requests a second (a loaded 2-core machine), 100 bytes at 3,500;
 * several KiB under ASan, where LeakSanitizer also reports an unreachable block of any size
 * when the process exits. */
#define HEAP_GROWTH_BYTES ((long long)CACHE_MEM_BYTES + CACHE_MEM_BYTES / 16 + \
                           CACHE_WRITE_QUEUE_BYTES + (16ll << 20) + (16ll << 20))

typedef struct kind {
    const char *path;
    const char *body;     /* %d is replaced by a varying integer when vary is set */
    int vary;
    int want;             /* status this request must get */
} kind;

static const kind kinds[] = {
    {"/v1/bode", "{\"system\": {\"tf\": {\"num\": [1, %d], \"den\": [1, 3, 2]}}, \"w\": {\"start\": "
                 "0.01, \"stop\": 100, \"points\": 200}}", 1, 200},
    {"/v1/bode", "{\"system\": {\"tf\": {\"num\": [1], \"den\": [1, 1]}}}", 0, 200},
    {"/v1/step", "{\"system\": {\"tf\": {\"num\": [4], \"den\": [1, 0.%d, 4]}}}", 1, 200},
    {"/v1/lsim", "{\"system\": {\"tf\": {\"num\": [1], \"den\": [1, 1]}}, \"t\": {\"stop\": 10, "
                 "\"dt\": 0.01}, \"u\": {\"noise\": {\"seed\": %d}}}", 1, 200},
    {"/v1/psd", "{\"system\": {\"turbulence\": {\"V\": 200, \"sigma\": 1, \"L\": %d}}}", 1, 200},
    {"/v1/info", "{\"system\": {\"short_period\": {\"u0\": 871, \"Z_alpha\": -343.65, \"M_alpha\": "
                 "-1.618, \"M_alpha_dot\": -0.143, \"M_q\": -0.396}}}", 0, 200},
    {"/v1/noise", "{\"n\": 100, \"seed\": %d}", 1, 200},
    {"/v1/bode", "{\"system\": {\"tf\": {\"num\": [1, 2, 3], \"den\": [1, %d]}}}", 1, 422},
    {"/v1/step", "{\"system\": {\"tf\": {\"num\": [1], \"den\": [1, 1]}, \"x\": ", 0, 400},
    {"/v1/nosuch", "{}", 0, 404},
};

#define NKINDS ((int)(sizeof kinds / sizeof kinds[0]))

typedef struct client {
    int port;
    int index;
    double until;
    long requests, socket_errors, fivexx, wrong;
    char last_wrong[256];
} client;

/* tmpl with its one "%d" replaced by v (no format string from data). */
static void fill(char *out, size_t outsz, const char *tmpl, int v)
{
    const char *at = strstr(tmpl, "%d");
    if (at == NULL) {
        snprintf(out, outsz, "%s", tmpl);
        return;
    }
    snprintf(out, outsz, "%.*s%d%s", (int)(at - tmpl), tmpl, v, at + 2);
}

static void *client_main(void *arg)
{
    client *c = arg;
    int fd = -1;
    unsigned seq = (unsigned)c->index * 7919u;

    while (rb_now() < c->until) {
        const kind *k = &kinds[seq % NKINDS];
        char body[1024], head[4096];
        int closed = 0, st;
        if (fd < 0) {
            fd = rb_connect(c->port, 30000);
            if (fd < 0) {
                c->socket_errors++;
                msleep(50);
                continue;
            }
        }
        fill(body, sizeof body, k->body, k->vary ? (int)(1 + seq % 97) : 1);
        /* every third request skips the cache, so the load computes */
        st = rb_exchange(fd, "POST", k->path, seq % 3 == 0 ? "Cache-Control: no-store\r\n" : NULL,
                         body, strlen(body), &closed, NULL, head, sizeof head);
        c->requests++;
        if (st < 0) {
            c->socket_errors++;
            closed = 1;
        } else if (st >= 500) {
            c->fivexx++;
        } else if (st != k->want) {
            c->wrong++;
            snprintf(c->last_wrong, sizeof c->last_wrong, "%s: %d, want %d", k->path, st,
                     k->want);
        }
        if (closed) {
            close(fd);
            fd = -1;
        }
        seq++;
    }
    if (fd >= 0)
        close(fd);
    return NULL;
}

/* Bytes the allocator holds for the program now (its blocks in use, not freed ones kept for
 * reuse or in a sanitizer's quarantine). */
static long long heap_in_use(void)
{
#if defined(LOAD_ASAN) || defined(LOAD_TSAN)
    return (long long)__sanitizer_get_current_allocated_bytes();
#else
    struct mallinfo2 mi = mallinfo2();
    return (long long)(mi.uordblks + mi.hblkhd);
#endif
}

/* The heap of the server at rest after a round: GET /metrics first (it waits for the results
 * already answered to reach SQLite), then the least of a few samples 50 ms apart, so that a
 * connection still being torn down or a batch of the cache writer in flight is not counted. A
 * leak raises every sample. */
static long long heap_at_rest(int port)
{
    long long least = -1;
    http_get_expect(port, "/metrics", NULL, 200);
    for (int i = 0; i < 10; i++) {
        long long b = heap_in_use();
        if (least < 0 || b < least)
            least = b;
        msleep(50);
    }
    return least;
}

START_TEST(mixed_load_128_connections)
{
    const char *env = getenv("LTI_LOAD_SECONDS");
    double total = env != NULL ? atof(env) : LOAD_SECONDS;
    double per_round = total / ROUNDS;
    char *d = tmp_dir_make(), *db = tmp_path(d, "ltid.db"), err[256];
    static client cl[NCONN];
    pthread_t th[NCONN];
    long long heap[ROUNDS];
    long requests = 0, errors = 0, fivexx = 0, wrong = 0;
    srv_config cfg;
    srv_server *srv = NULL;
    double t0;
    int port;

    srv_config_default(&cfg);
    cfg.port = 0;
    cfg.db = db;
    cfg.workers = 2;
    cfg.max_connections_per_ip = 512;
    cfg.cache_mem_bytes = CACHE_MEM_BYTES;
    cfg.cache_write_queue = CACHE_WRITE_QUEUE_BYTES;
    cfg.log_level = SRV_LOG_WARN;
    srv_log_set_level(cfg.log_level);
    ck_assert_msg(srv_server_start(&cfg, &srv, err, sizeof err) == 0, "server did not start: %s",
                  err);
    port = srv_server_port(srv);
    t0 = rb_now();
    for (int round = 0; round < ROUNDS; round++) {
        double until = rb_now() + per_round;
        for (int i = 0; i < NCONN; i++) {
            cl[i] = (client){.port = port, .index = i + round * NCONN, .until = until};
            ck_assert_int_eq(pthread_create(&th[i], NULL, client_main, &cl[i]), 0);
        }
        for (int i = 0; i < NCONN; i++) {
            pthread_join(th[i], NULL);
            requests += cl[i].requests;
            errors += cl[i].socket_errors;
            fivexx += cl[i].fivexx;
            wrong += cl[i].wrong;
            if (cl[i].wrong > 0)
                fprintf(stderr, "client %d: %s\n", i, cl[i].last_wrong);
        }
        heap[round] = heap_at_rest(port);
        printf("load round %d: %ld requests so far, heap %lld KiB (%s), VmRSS %ld KiB\n", round,
               requests, heap[round] / 1024, HEAP_SOURCE, rb_rss_kib(getpid()));
        fflush(stdout);   /* the rounds are seen in the log even when a check fails later */
    }
    printf("load: %d connections, %.0f s, %ld requests (%.0f/s), %ld socket errors, %ld 5xx, "
           "heap %lld -> %lld KiB\n", NCONN, rb_now() - t0, requests,
           (double)requests / (rb_now() - t0), errors, fivexx, heap[0] / 1024,
           heap[ROUNDS - 1] / 1024);
    srv_server_free(srv);
    ck_assert_int_eq(errors, 0);
    ck_assert_int_eq(fivexx, 0);
    ck_assert_int_eq(wrong, 0);
    ck_assert_int_gt(requests, NCONN);
    ck_assert_int_gt(heap[0], 0);
    ck_assert_msg(heap[ROUNDS - 1] - heap[0] <= HEAP_GROWTH_BYTES,
                  "heap in use grew from %lld to %lld KiB (%s), more than %lld KiB", heap[0] / 1024,
                  heap[ROUNDS - 1] / 1024, HEAP_SOURCE, HEAP_GROWTH_BYTES / 1024);
    free(db);
    tmp_dir_remove(d);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("server_load");
    TCase *tc = tcase_create("load");
    SRunner *sr;
    int failed;

    core_runtime_init();   /* as ltid's main: one BLAS thread, the workers are the parallelism */
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, mixed_load_128_connections);
    suite_add_tcase(s, tc);
    sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? 0 : 1;
}
