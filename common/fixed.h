/*
 * Fixed-point helpers of the bit-exact decoding path.  Every rounding rule the
 * decoder uses is one of these, so that docs/renderer.md can name it.
 */
#ifndef PARKE_FIXED_H
#define PARKE_FIXED_H

#include <stdint.h>

/* Arithmetic shift right with rounding half up: (x + 2^(s-1)) >> s, s >= 1. */
static inline int64_t parke_rshift_round(int64_t x, int s)
{
    return (x + ((int64_t)1 << (s - 1))) >> s;
}

/* Floor division for d > 0. */
static inline int64_t parke_floor_div(int64_t n, int64_t d)
{
    int64_t q = n / d;
    return (n % d != 0 && n < 0) ? q - 1 : q;
}

/* Ceiling division for d > 0. */
static inline int64_t parke_ceil_div(int64_t n, int64_t d)
{
    return -parke_floor_div(-n, d);
}

/* Division rounded to nearest, halves up (towards +inf), for d > 0. */
static inline int64_t parke_round_div(int64_t n, int64_t d)
{
    return parke_floor_div(2 * n + d, 2 * d);
}

static inline int32_t parke_clamp(int32_t v, int32_t lo, int32_t hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

static inline uint8_t parke_clip_u8(int32_t v)
{
    return (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
}

#endif
