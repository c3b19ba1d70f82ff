/* Test helper: a small seeded generator, so that the random models of the core suites are the
 * same on every run and machine. */
#ifndef LTI_TESTS_CORE_UTIL_RNG_H
#define LTI_TESTS_CORE_UTIL_RNG_H

#include <stdint.h>

/* xorshift64* (Vigna): the next uniform double in [-1, 1) from *state, which it advances.
 * *state must start nonzero. */
double util_rng_uniform(uint64_t *state);

#endif
