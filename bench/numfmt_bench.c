/* Throwaway timing of api_fmt_double and api_fmt_doubles (an array, as api_buf_doubles
 * writes it) against snprintf("%.17g"), not part of the build:
 *   cc -std=c11 -O2 -I. -D_DEFAULT_SOURCE bench/numfmt_bench.c api/text/numfmt.c \
 *      -o numfmt_bench -lm
 *   ./numfmt_bench
 * Prints ns per number (best of 5 passes over 10^6 doubles) for: uniform bit patterns;
 * "everyday" sizes (uniform mantissa, 10^-12 .. 10^12); what the service prints most: the
 * magnitude, dB and phase of a second-order Bode plot over a log grid, lsim-like outputs
 * (Gaussian noise and its low-pass response, 15-17 digits), a time grid k / 100 and
 * integers; and an lsim reply (t, u, y one after the other); first, the three arrays of a
 * 200-point Bode reply over and over, in cache as in the daemon. Each line also checks that
 * the array's text is the numbers' texts joined by commas. */
#include <complex.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "api/text/numfmt.h"

#define N 1000000

static uint64_t splitmix64(uint64_t *state)
{
    uint64_t z = (*state += UINT64_C(0x9e3779b97f4a7c15));
    z = (z ^ (z >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94d049bb133111eb);
    return z ^ (z >> 31);
}

static double uniform(uint64_t *state)
{
    return (double)(splitmix64(state) >> 11) * 0x1p-53;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static char array_out[API_FMT_DOUBLES_MAX(N)];

static void bench(const char *name, const double *x)
{
    char out[64];
    size_t total = 0;
    double best = 1e30, best_array = 1e30, best_printf = 1e30;
    for (int rep = 0; rep < 5; rep++) {
        double t0 = now();
        for (int i = 0; i < N; i++)
            total += api_fmt_double(x[i], out);
        double t1 = now();
        if (t1 - t0 < best)
            best = t1 - t0;
    }
    for (int rep = 0; rep < 5; rep++) {
        double t0 = now();
        total += api_fmt_doubles(x, N, 1, array_out);
        double t1 = now();
        if (t1 - t0 < best_array)
            best_array = t1 - t0;
    }
    for (int rep = 0; rep < 2; rep++) {
        double t0 = now();
        for (int i = 0; i < N; i++)
            total += (size_t)snprintf(out, sizeof out, "%.17g", x[i]);
        double t1 = now();
        if (t1 - t0 < best_printf)
            best_printf = t1 - t0;
    }
    /* the array's text is the numbers' texts joined by commas */
    size_t len = api_fmt_doubles(x, N, 1, array_out), at = 0;
    int same = 1;
    for (int i = 0; i < N && same; i++) {
        size_t one = api_fmt_double(x[i], out);
        same = at + one <= len && memcmp(array_out + at, out, one) == 0 &&
               (i == N - 1 ? at + one == len : array_out[at + one] == ',');
        at += one + 1;
    }
    printf("%-10s api_fmt_double %5.1f, api_fmt_doubles %5.1f, snprintf %%.17g %5.1f ns/number "
           "(%zu)%s\n",
           name, best * 1e9 / N, best_array * 1e9 / N, best_printf * 1e9 / N, total,
           same ? "" : " ARRAY TEXT DIFFERS");
}

/* What a 200-point Bode reply prints: magnitude, dB and phase of H(s) = 4 / (s^2 + 0.7 s +
 * 4) on w = logspace(-1, 1, 200), as three arrays, over and over (in cache, as in the
 * daemon): ns a number, best of 7 passes of 20,000 replies. */
static void bench_reply(void)
{
    enum { P = 200, REPLIES = 20000 };
    static double mag[P], db[P], deg[P];
    static char text[3][API_FMT_DOUBLES_MAX(P)];
    for (int i = 0; i < P; i++) {
        double w = 0.1 * pow(100.0, i / (P - 1.0));
        double complex h = 4.0 / ((I * w) * (I * w) + 0.7 * I * w + 4.0);
        mag[i] = cabs(h);
        db[i] = 20.0 * log10(mag[i]);
        deg[i] = carg(h) * (180.0 / M_PI);
    }
    double best = 1e30;
    size_t total = 0;
    for (int rep = 0; rep < 7; rep++) {
        double t0 = now();
        for (int r = 0; r < REPLIES; r++) {
            total += api_fmt_doubles(mag, P, 1, text[0]);
            total += api_fmt_doubles(db, P, 1, text[1]);
            total += api_fmt_doubles(deg, P, 1, text[2]);
        }
        double t1 = now();
        if (t1 - t0 < best)
            best = t1 - t0;
    }
    printf("bode reply api_fmt_doubles %5.1f ns/number (3 arrays of %d, in cache) (%zu)\n",
           best * 1e9 / (3.0 * P * REPLIES), P, total);
}

int main(void)
{
    double *x = malloc(N * sizeof *x);
    double *gauss = malloc(N * sizeof *gauss), *lowpass = malloc(N * sizeof *lowpass);
    uint64_t state = 1;
    if (x == NULL || gauss == NULL || lowpass == NULL)
        return 1;
    for (int i = 0; i < N;) {
        uint64_t b = splitmix64(&state);
        double v;
        memcpy(&v, &b, sizeof v);
        if (isfinite(v))
            x[i++] = v;
    }
    bench_reply();
    bench("bits", x);
    for (int i = 0; i < N; i++) {
        double u = uniform(&state);
        x[i] = (u - 0.5) * pow(10.0, (int)(splitmix64(&state) % 25) - 12);
    }
    bench("everyday", x);

    /* H(s) = 4 / (s^2 + 1.2 s + 4) on w = logspace(-2, 3, N) */
    for (int i = 0; i < N; i++) {
        double w = pow(10.0, -2.0 + 5.0 * i / (N - 1));
        double complex h = 4.0 / ((I * w) * (I * w) + 1.2 * I * w + 4.0);
        x[i] = cabs(h);
    }
    bench("bode mag", x);
    for (int i = 0; i < N; i++)
        x[i] = 20.0 * log10(x[i]);
    bench("bode dB", x);
    for (int i = 0; i < N; i++) {
        double w = pow(10.0, -2.0 + 5.0 * i / (N - 1));
        x[i] = carg(4.0 / ((I * w) * (I * w) + 1.2 * I * w + 4.0)) * (180.0 / M_PI);
    }
    bench("bode deg", x);

    /* Box-Muller normals, then a first-order low-pass of them */
    for (int i = 0; i < N; i += 2) {
        double u1 = 1.0 - uniform(&state), u2 = uniform(&state);
        double r = sqrt(-2.0 * log(u1));
        gauss[i] = r * cos(2.0 * M_PI * u2);
        gauss[i + 1] = r * sin(2.0 * M_PI * u2);
    }
    bench("lsim u", gauss);
    lowpass[0] = 0.0;
    for (int i = 1; i < N; i++)
        lowpass[i] = 0.99 * lowpass[i - 1] + 0.01 * gauss[i - 1];
    bench("lsim y", lowpass);
    for (int i = 0; i < N; i++)
        x[i] = (double)i / 100.0;
    bench("t = k/100", x);
    for (int i = 0; i < N; i++)
        x[i] = (double)(i - N / 2);
    bench("integers", x);
    /* an lsim reply: t, u and y one after the other, a third each */
    for (int i = 0; i < N; i++) {
        int third = i / (N / 3 + 1);
        x[i] = third == 0 ? (double)i / 100.0 : third == 1 ? gauss[i] : lowpass[i];
    }
    bench("lsim all", x);
    free(lowpass);
    free(gauss);
    free(x);
    return 0;
}
