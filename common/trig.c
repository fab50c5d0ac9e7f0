/*
 * Octant reduction, then a Taylor polynomial of sin and cos on [0, pi/4]
 * evaluated by Horner's rule in Q30 with 64-bit products, each product
 * rounded by parke_rshift_round(., 30).  docs/renderer.md §2 restates this.
 */
#include "trig.h"

#include "fixed.h"

/* round(2^30 * (-1)^k (pi/4)^(2k+1) / (2k+1)!), k = 0..5 */
static const int32_t sin_coef[6] = {
    843314857, -86699834, 2674041, -39273, 336, -2,
};
/* round(2^30 * (-1)^k (pi/4)^(2k) / (2k)!), k = 0..5 */
static const int32_t cos_coef[6] = {
    1073741824, -331168970, 17023473, -350031, 3856, -26,
};

/* sin and cos of t/8192 of an eighth turn, 0 <= t <= 8192. */
static void sincos_octant(int32_t t, int32_t *s, int32_t *c)
{
    if (t == 8192) {    /* 45 degrees: one value for both, keeps the symmetries exact */
        *s = *c = 759250125;    /* round(2^30 / sqrt(2)) */
        return;
    }
    int64_t x = (int64_t)t << 17;           /* Q30 fraction of pi/4 */
    int64_t x2 = parke_rshift_round(x * x, 30);
    int64_t p = sin_coef[5];
    for (int k = 4; k >= 0; k--)
        p = sin_coef[k] + parke_rshift_round(p * x2, 30);
    *s = (int32_t)parke_rshift_round(p * x, 30);
    p = cos_coef[5];
    for (int k = 4; k >= 0; k--)
        p = cos_coef[k] + parke_rshift_round(p * x2, 30);
    *c = (int32_t)p;
}

void parke_sincos_q30(int32_t angle, int32_t *s, int32_t *c)
{
    uint32_t a = (uint32_t)angle & 0xffff;
    int oct = (int)(a >> 13);
    int32_t r = (int32_t)(a & 0x1fff);
    int32_t ps, pc;
    sincos_octant(oct & 1 ? 8192 - r : r, &ps, &pc);
    switch (oct) {
    case 0: *s = ps;  *c = pc;  break;
    case 1: *s = pc;  *c = ps;  break;
    case 2: *s = pc;  *c = -ps; break;
    case 3: *s = ps;  *c = -pc; break;
    case 4: *s = -ps; *c = -pc; break;
    case 5: *s = -pc; *c = -ps; break;
    case 6: *s = -pc; *c = ps;  break;
    default: *s = -ps; *c = pc; break;
    }
}
