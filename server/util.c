/* Small helpers of the server: clocks, timestamps, random ids, constant-time compare
 * (server/util.h). */
#include "server/util.h"

#include <assert.h>
#include <errno.h>
#include <stdio.h>
#include <sys/random.h>

int64_t srv_monotonic_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int64_t srv_monotonic_ms(void)
{
    return srv_monotonic_us() / 1000;
}

int64_t srv_realtime_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int64_t srv_thread_cpu_us(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0)
        return 0;
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

struct timespec srv_realtime_after(int64_t us)
{
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    int64_t ns = t.tv_nsec + (us % 1000000) * 1000;
    t.tv_sec += (time_t)(us / 1000000 + ns / 1000000000);
    t.tv_nsec = (long)(ns % 1000000000);
    return t;
}

char *srv_rfc3339(int64_t epoch_us, char buf[32])
{
    time_t sec = (time_t)(epoch_us / 1000000);
    int ms = (int)((epoch_us % 1000000) / 1000);
    if (ms < 0) {
        ms += 1000;
        sec -= 1;
    }
    struct tm tm;
    gmtime_r(&sec, &tm);
    char date[24];
    strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%S", &tm);
    snprintf(buf, 32, "%s.%03dZ", date, ms);
    return buf;
}

char *srv_rfc3339_now(char buf[32])
{
    return srv_rfc3339(srv_realtime_us(), buf);
}

int srv_random_hex(size_t nbytes, char *hex)
{
    static const char digits[] = "0123456789abcdef";
    unsigned char raw[64];
    assert(nbytes <= sizeof raw);
    size_t got = 0;
    while (got < nbytes) {
        ssize_t n = getrandom(raw + got, nbytes - got, 0);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            return -errno;
        }
        got += (size_t)n;
    }
    for (size_t i = 0; i < nbytes; i++) {
        hex[2 * i] = digits[raw[i] >> 4];
        hex[2 * i + 1] = digits[raw[i] & 15];
    }
    hex[2 * nbytes] = '\0';
    return 0;
}

uint64_t srv_random_seed(uintptr_t salt)
{
    uint64_t s = 0;
    if (getrandom(&s, sizeof s, GRND_NONBLOCK) == (ssize_t)sizeof s)
        return s;
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    s = (uint64_t)t.tv_nsec ^ (uint64_t)t.tv_sec << 32 ^ (uint64_t)salt;
    s = (s ^ (s >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);   /* splitmix64's finalizer */
    s = (s ^ (s >> 27)) * UINT64_C(0x94d049bb133111eb);
    return s ^ (s >> 31);
}

int srv_consttime_equal(const void *a, size_t alen, const void *b, size_t blen)
{
    const unsigned char *pa = a, *pb = b;
    /* Compare over the longer length against the shorter one repeated, so the time depends
     * on the lengths only; a length mismatch still fails. */
    size_t n = alen > blen ? alen : blen;
    unsigned diff = alen != blen;
    for (size_t i = 0; i < n; i++) {
        unsigned char x = alen ? pa[i % alen] : 0;
        unsigned char y = blen ? pb[i % blen] : 0;
        diff |= (unsigned)(x ^ y);
    }
    return diff == 0;
}
