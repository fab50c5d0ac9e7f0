/*
 * The seeded random numbers of the randomised tests: every test prints its
 * seed (PARKE_SEED=N) and honours PARKE_SEED from the environment, so a
 * failure can be replayed.  One generator per test program (a static).
 */
#ifndef PARKE_TEST_RNG_H
#define PARKE_TEST_RNG_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static uint64_t rng;

/* xorshift64, upper bits */
static inline uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 16);
}

static inline void seed_rng(void)
{
    const char *s = getenv("PARKE_SEED");
    uint64_t seed = s ? strtoull(s, NULL, 0) : (uint64_t)time(NULL);
    printf("PARKE_SEED=%llu\n", (unsigned long long)seed);
    rng = seed * 2654435761u + 1;
}

#endif
