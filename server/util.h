/* Small helpers of the server: clocks, timestamps, random ids, constant-time compare. */
#ifndef LTI_SERVER_UTIL_H
#define LTI_SERVER_UTIL_H

#include <stddef.h>
#include <stdint.h>
#include <time.h>

/* Monotonic clock in milliseconds / microseconds (CLOCK_MONOTONIC). */
int64_t srv_monotonic_ms(void);
int64_t srv_monotonic_us(void);
/* Wall clock in microseconds since the epoch. */
int64_t srv_realtime_us(void);
/* The calling thread's CPU time in microseconds (CLOCK_THREAD_CPUTIME_ID); 0 if unknown. */
int64_t srv_thread_cpu_us(void);
/* The CLOCK_REALTIME time us microseconds from now, as pthread_cond_timedwait takes it. */
struct timespec srv_realtime_after(int64_t us);

/* Formats a wall-clock time given in microseconds since the epoch as RFC 3339 UTC with
 * milliseconds, "2026-01-02T03:04:05.678Z", into buf (at least 32 bytes). Returns buf. */
char *srv_rfc3339(int64_t epoch_us, char buf[32]);
/* srv_rfc3339 of the current time. */
char *srv_rfc3339_now(char buf[32]);

/* Fills hex with 2 * nbytes lowercase hex digits of fresh randomness (getrandom) and a NUL;
 * nbytes <= 64. Returns 0, or a negative errno when the kernel gives no randomness. */
int srv_random_hex(size_t nbytes, char *hex);

/* A 64-bit seed for a hash table's slot mixing: fresh randomness, or (when the kernel gives
 * none at once) the monotonic clock mixed with salt (an address will do). */
uint64_t srv_random_seed(uintptr_t salt);

/* 1 if a (length alen) equals b (length blen), else 0, in time that depends only on the
 * lengths, not on where the bytes differ. */
int srv_consttime_equal(const void *a, size_t alen, const void *b, size_t blen);

#endif
