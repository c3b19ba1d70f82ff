/* Throwaway timing of api/sha256 on what the request path hashes, not part of the build:
 *   cc -std=c11 -O2 -I. -D_DEFAULT_SOURCE bench/sha256_bench.c api/sha256.c \
 *      -o sha256_bench -lcrypto
 *   taskset -c 1 ./sha256_bench
 *
 * api_call_key hashes the engine version, the analysis name and the format, each with its
 * NUL, then the canonical request text; the daemon's exact-bytes map (server) hashes the
 * analysis, the format and the body itself, for bodies up to 64 KiB. So each hash here is
 * those four updates and a final, exactly as api_call_key makes them, over a canonical text
 * of 200 B (a small bode request's is 118 B), 1 KiB (a state-space model or a short "w"
 * array) and 64 KiB (the largest body the exact-bytes map hashes). The text is the first N
 * bytes of the canonical form of a bode request with a "w" array of numbers (SHA-256 costs
 * the same for any bytes of one length). Prints, per size, the median and the fastest of 11
 * passes in ns of this thread's CPU time per hash (each pass about 8 MB of text) and the
 * last digest, so that two builds can be checked to compute the same function.
 *
 * Measured on the project's 2-core machine (x86-64 with SHA-NI, OpenSSL 3.0.19, gcc -O2),
 * nine runs of `taskset -c 1 ./sha256_bench` for each build, the two builds alternating, the
 * median of the nine medians in ns of CPU time per hash. "hand-written" is the SHA-NI code
 * api/sha256.c had before it called libcrypto, this file built against that commit's
 * api/sha256.c in a temporary checkout (git archive), same command:
 *                   200 B     1 KiB    64 KiB
 *   hand-written      186       657     37336
 *   libcrypto         248       718     37079
 * libcrypto is about 60 ns a hash slower on small texts: the EVP context it allocates and
 * frees for each digest, and its dispatch per update (a context kept from one hash to the
 * next saves about 30 ns, one update instead of four about 25). On long texts both run the
 * SHA extensions at about 1.75 GB/s. For scale: a small bode request takes about 18 us of
 * CPU in all (bench/bode_small_bench.c), so the 60 ns are 0.3 % of it.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "api/sha256.h"

#define PASSES 11
#define PASS_BYTES (8u << 20)
#define TEXT_MAX (64u << 10)

/* This thread's CPU time: on a shared machine the time it waited for a core is left out
 * (bench/bode_small_bench.c does the same). */
static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The canonical text of a bode request on a given log-spaced "w" grid, TEXT_MAX bytes (the
 * array is cut where the buffer ends: only the length matters to the hash). */
static void make_text(char *text)
{
    static const char head[] = "{\"system\":{\"tf\":{\"den\":[1,0.7,4],\"num\":[4]}},\"w\":[";
    size_t at = sizeof head - 1;
    double w = 0.1;

    memcpy(text, head, at);
    while (at < TEXT_MAX) {
        char num[40];
        int n = snprintf(num, sizeof num, "%.17g,", w);
        size_t take = (size_t)n < TEXT_MAX - at ? (size_t)n : TEXT_MAX - at;
        memcpy(text + at, num, take);
        at += take;
        w *= 1.0023052380778996; /* 1000 points a decade */
    }
}

/* One cache key's hash, as api_call_key makes it. */
static void key_hash(const char *text, size_t len, uint8_t digest[32])
{
    static const char version[] = "ltid-engine-2", analysis[] = "bode", format[] = "json";
    api_sha256 ctx;

    api_sha256_init(&ctx);
    api_sha256_update(&ctx, version, sizeof version);
    api_sha256_update(&ctx, analysis, sizeof analysis);
    api_sha256_update(&ctx, format, sizeof format);
    api_sha256_update(&ctx, text, len);
    api_sha256_final(&ctx, digest);
}

static void bench(const char *text, size_t len)
{
    size_t reps = PASS_BYTES / len;
    double ns[PASSES];
    uint8_t digest[32];
    unsigned sink = 0;

    if (reps < 100)
        reps = 100;
    for (int p = 0; p < PASSES; p++) {
        double t0 = cpu_now();
        for (size_t i = 0; i < reps; i++) {
            key_hash(text, len, digest);
            sink += digest[i & 31];
        }
        ns[p] = (cpu_now() - t0) * 1e9 / (double)reps;
    }
    qsort(ns, PASSES, sizeof ns[0], cmp_double);
    printf("%6zu B  median %9.1f ns/hash  fastest %9.1f  (%7.1f MB/s)  ", len, ns[PASSES / 2],
           ns[0], (double)len * 1e3 / ns[PASSES / 2]);
    for (int i = 0; i < 32; i++)
        printf("%02x", digest[i]);
    printf(" %u\n", sink);
}

int main(void)
{
    static const size_t sizes[] = {200, 1024, 65536};
    char *text = malloc(TEXT_MAX);

    if (text == NULL)
        return 1;
    make_text(text);
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++)
        bench(text, sizes[k]);
    free(text);
    return 0;
}
