/*
 * Bit-exact sine and cosine of angles in Q16 turns (common/pose.h), results
 * in Q30 (1 << 30 = 1.0).  Integer only; docs/renderer.md §2 is normative.
 */
#ifndef PARKE_TRIG_H
#define PARKE_TRIG_H

#include <stdint.h>

#define PARKE_TRIG_FRAC 30      /* results: Q30 */

/* sin and cos of `angle` (Q16 turns, any int32; only angle mod 65536
 * matters).  Max error 3 units of Q30; sin(-a) == -sin(a), cos(-a) ==
 * cos(a), sin(a + 16384) == cos(a) exactly. */
void parke_sincos_q30(int32_t angle, int32_t *s, int32_t *c);

#endif
