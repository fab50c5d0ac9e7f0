/*
 * The head's shading (docs/renderer.md §8.6): a planar gain and an offset
 * on the luma the head pass drew, so that the keyframe's lighting can follow
 * a head that turns or leans towards the light.  A pass of its own over the
 * head's z-buffer coverage, after the head and the warp: the head's span
 * kernels stay as they are, and a frame without shading costs nothing.
 *
 * The correction fades in over SHADE_FADE pixels from the coverage's edge:
 * where the head mesh's silhouette covers background (a turned head, hair
 * the model does not have) a full correction paints a pale, hard-edged rim.
 * The fade's weight comes from the city-block distance to the nearest pixel
 * the head did not draw, capped (two passes along the rows by doubling
 * steps, one down and one up the columns, all in bytes).
 */
#include <string.h>

#include "render_internal.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

/* D = SHADE_FADE: the correction's weight is min(d - 1, D) / D at the
 * city-block distance d from the nearest pixel the head did not draw. */
#ifndef SHADE_FADE_SHIFT
#define SHADE_FADE_SHIFT 3
#endif
#define SHADE_FADE (1 << SHADE_FADE_SHIFT)
#define SHADE_CAP (SHADE_FADE + 1)

/* SHADE_PAD bytes of pad each side of a row buffer: at least the doubling
 * steps' sum (1 + 2 + 4 + 8 for SHADE_CAP 9) and the 15 columns a row is
 * rounded up by, a multiple of 16. */
#define SHADE_PAD (SHADE_CAP <= 16 ? 32 : SHADE_CAP <= 32 ? 64 : 128)

int parke_renderer_set_shade(ParkeRenderer *r, const int32_t shade[PARKE_SHADE_COMPONENTS])
{
    if (!r || !shade || shade[0] < -PARKE_SHADE_MAX_GAIN || shade[0] > PARKE_SHADE_MAX_GAIN ||
        shade[1] < -PARKE_SHADE_MAX_SLOPE || shade[1] > PARKE_SHADE_MAX_SLOPE ||
        shade[2] < -PARKE_SHADE_MAX_SLOPE || shade[2] > PARKE_SHADE_MAX_SLOPE ||
        shade[3] < -PARKE_SHADE_MAX_OFFSET || shade[3] > PARKE_SHADE_MAX_OFFSET)
        return PARKE_ERR(EINVAL);
    for (int i = 0; i < PARKE_SHADE_COMPONENTS; i++)
        r->shade[i] = shade[i];
    return 0;
}

size_t parke_render_shade_bytes(int w, int h)
{
    size_t w16 = ((size_t)w + 15) & ~(size_t)15;
    return w16 * (h + 1) + 2 * (w16 + 2 * SHADE_PAD);
}

static inline uint8_t min8(uint8_t a, uint8_t b)
{
    return a < b ? a : b;
}

/* The pads of a row buffer of the box's n columns from x0 as their pixels:
 * 0 inside the picture (outside the box: the head did not draw there),
 * SHADE_CAP outside it (the picture's edge is not the head's). */
static void row_pads(uint8_t *a, int n16, int x0, int w)
{
    for (int k = 1; k <= SHADE_PAD; k++) {
        a[-k] = x0 - k < 0 ? SHADE_CAP : 0;
        a[n16 - 1 + k] = x0 + n16 - 1 + k >= w ? SHADE_CAP : 0;
    }
}

/* a[i] = SHADE_CAP where the head drew (zb[i] below 2^31 - 1), else 0;
 * the columns from n to n16 as their pixels (row_pads). */
static void row_cover(uint8_t *a, const int32_t *zb, int n, int n16, int x0, int w)
{
    int i = 0;
#if defined(__SSE2__)
    const __m128i none = _mm_set1_epi32(INT32_MAX), cap = _mm_set1_epi8(SHADE_CAP);
    for (; i + 16 <= n; i += 16) {
        __m128i z0 = _mm_cmpeq_epi32(_mm_loadu_si128((const __m128i *)(zb + i)), none);
        __m128i z1 = _mm_cmpeq_epi32(_mm_loadu_si128((const __m128i *)(zb + i + 4)), none);
        __m128i z2 = _mm_cmpeq_epi32(_mm_loadu_si128((const __m128i *)(zb + i + 8)), none);
        __m128i z3 = _mm_cmpeq_epi32(_mm_loadu_si128((const __m128i *)(zb + i + 12)), none);
        __m128i z = _mm_packs_epi16(_mm_packs_epi32(z0, z1), _mm_packs_epi32(z2, z3));
        _mm_storeu_si128((__m128i *)(a + i), _mm_andnot_si128(z, cap));
    }
#endif
    for (; i < n; i++)
        a[i] = zb[i] != INT32_MAX ? SHADE_CAP : 0;
    for (; i < n16; i++)
        a[i] = x0 + i >= w ? SHADE_CAP : 0;
}

/* One doubling step along a row: out[i] = min(a[i], min(a[i - k], a[i + k]) + k,
 * up[i] + 1) (up: the row above's distance, or NULL). */
static void row_step(uint8_t *out, const uint8_t *a, const uint8_t *up, int k, int n)
{
    int i = 0;
#if defined(__SSE2__)
    const __m128i kk = _mm_set1_epi8((char)k), one = _mm_set1_epi8(1);
    for (; i + 16 <= n; i += 16) {
        __m128i s = _mm_min_epu8(_mm_loadu_si128((const __m128i *)(a + i - k)),
                                 _mm_loadu_si128((const __m128i *)(a + i + k)));
        s = _mm_min_epu8(_mm_loadu_si128((const __m128i *)(a + i)), _mm_add_epi8(s, kk));
        if (up)
            s = _mm_min_epu8(s, _mm_add_epi8(_mm_loadu_si128((const __m128i *)(up + i)), one));
        _mm_storeu_si128((__m128i *)(out + i), s);
    }
#endif
    for (; i < n; i++) {
        uint8_t v = min8(a[i], (uint8_t)(min8(a[i - k], a[i + k]) + k));
        out[i] = up ? min8(v, (uint8_t)(up[i] + 1)) : v;
    }
}

/* The row's distance d, capped, from its coverage and the row above's
 * (up): first along the row, min over |j| < 2^k of a[i + j] + |j| by steps
 * of 1, 2, 4, ... (every such j is a sum of distinct steps of one sign; a
 * and b padded by row_pads), the last step into d with the step down the
 * columns. */
static void row_distance(uint8_t *d, uint8_t *a, uint8_t *b, const uint8_t *up, const int32_t *zb,
                         int n, int n16, int x0, int w)
{
    row_cover(a, zb, n, n16, x0, w);
    for (int k = 1; k < SHADE_CAP; k <<= 1) {
        int last = 2 * k >= SHADE_CAP;
        row_step(last ? d : b, a, last ? up : NULL, k, n16);
        uint8_t *t = a;
        a = b;
        b = t;
    }
}

/* d[i] = min(d[i], e[i] + 1): one step of the distance down or up a column. */
static void column_step(uint8_t *d, const uint8_t *e, int n)
{
    int i = 0;
#if defined(__SSE2__)
    const __m128i one = _mm_set1_epi8(1);
    for (; i + 16 <= n; i += 16) {
        __m128i v = _mm_add_epi8(_mm_loadu_si128((const __m128i *)(e + i)), one);
        v = _mm_min_epu8(_mm_loadu_si128((const __m128i *)(d + i)), v);
        _mm_storeu_si128((__m128i *)(d + i), v);
    }
#endif
    for (; i < n; i++)
        d[i] = min8(d[i], (uint8_t)(e[i] + 1));
}

/* One pixel of §8.6: G the Q16 gain - 1, oq the offset in whole levels, d
 * the distance. */
static inline uint8_t shade_pixel(uint8_t y, int32_t G, int32_t oq, uint8_t d)
{
    int32_t g = G >> 4;
    g = g < -4096 ? -4096 : g > 4096 ? 4096 : g;
    int32_t e = ((y * g + 2048) >> 12) + oq;
    int32_t wt = d > 0 ? d - 1 : 0;
    int32_t v = y + ((e * wt + SHADE_FADE / 2) >> SHADE_FADE_SHIFT);
    return (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
}

#if defined(__SSE2__)
/* Eight pixels from i: the gain's 32-bit lanes g (pixels i..i+3) and
 * g + 4 gx, to Q12 in 16-bit lanes; (Y G + 2048) >> 12 as
 * ((32 Y G) >> 16 + 1) >> 1 by pmulhw; the weight's product fits in 16 bits
 * (|e| <= 511). */
static inline void shade8(uint8_t *y, const uint8_t *d, __m128i g, __m128i gx4, __m128i oq)
{
    const __m128i zero = _mm_setzero_si128(), one = _mm_set1_epi16(1);
    __m128i G = _mm_packs_epi32(_mm_srai_epi32(g, 4), _mm_srai_epi32(_mm_add_epi32(g, gx4), 4));
    G = _mm_min_epi16(_mm_max_epi16(G, _mm_set1_epi16(-4096)), _mm_set1_epi16(4096));
    __m128i Y = _mm_unpacklo_epi8(_mm_loadl_epi64((const __m128i *)y), zero);
    __m128i e = _mm_mulhi_epi16(_mm_slli_epi16(Y, 5), G);
    e = _mm_add_epi16(_mm_srai_epi16(_mm_add_epi16(e, one), 1), oq);
    __m128i wt = _mm_subs_epu8(_mm_loadl_epi64((const __m128i *)d), _mm_set1_epi8(1));
    wt = _mm_unpacklo_epi8(wt, zero);
    e = _mm_srai_epi16(_mm_add_epi16(_mm_mullo_epi16(e, wt), _mm_set1_epi16(SHADE_FADE / 2)),
                       SHADE_FADE_SHIFT);
    _mm_storel_epi64((__m128i *)y, _mm_packus_epi16(_mm_add_epi16(Y, e), zero));
}
#endif

/* One row: G0 the gain - 1 at its first pixel, gx its step; d the distance
 * (0 where the head did not draw: no change).  Sixteen pixels with no
 * weight are skipped. */
static void shade_row(uint8_t *y, const uint8_t *d, int n, int32_t G0, int32_t gx, int32_t oq)
{
    int i = 0;
#if defined(__SSE2__)
    const __m128i one = _mm_set1_epi8(1), voff = _mm_set1_epi16((int16_t)oq);
    const __m128i gx4 = _mm_set1_epi32(4 * gx), gx8 = _mm_set1_epi32(8 * gx);
    __m128i g = _mm_add_epi32(_mm_set1_epi32(G0), _mm_set_epi32(3 * gx, 2 * gx, gx, 0));
    for (; i + 16 <= n; i += 16) {
        __m128i w = _mm_subs_epu8(_mm_loadu_si128((const __m128i *)(d + i)), one);
        if (_mm_movemask_epi8(_mm_cmpeq_epi8(w, _mm_setzero_si128())) != 0xffff) {
            shade8(y + i, d + i, g, gx4, voff);
            shade8(y + i + 8, d + i + 8, _mm_add_epi32(g, gx8), gx4, voff);
        }
        g = _mm_add_epi32(g, _mm_add_epi32(gx8, gx8));
    }
#endif
    for (; i < n; i++)
        if (d[i] > 1)
            y[i] = shade_pixel(y[i], G0 + gx * i, oq, d[i]);
}

void parke_render_shade(ParkeRenderer *r, ParkePicture *out, const int box[4])
{
    const int32_t *s = r->shade;
    if (!s[0] && !s[1] && !s[2] && !s[3])
        return;
    int x0 = box[0] < 0 ? 0 : box[0], y0 = box[1] < 0 ? 0 : box[1];
    int x1 = box[2] > r->w ? r->w : box[2], y1 = box[3] > r->h ? r->h : box[3];
    if (x0 >= x1 || y0 >= y1)
        return;
    int n = x1 - x0, n16 = (n + 15) & ~15;   /* the row buffers' columns */
    size_t stride = (size_t)n16;
    uint8_t *dist = r->shade_d, *edge = dist + stride * (y1 - y0);
    uint8_t *ra = edge + n16 + SHADE_PAD, *rb = ra + n16 + 2 * SHADE_PAD;
    /* down the columns: the row above the box is the head's edge unless it
     * is outside the picture */
    row_pads(ra, n16, x0, r->w);
    row_pads(rb, n16, x0, r->w);
    memset(edge, y0 > 0 ? 0 : SHADE_CAP, (size_t)n16);
    const uint8_t *above = edge;
    for (int y = y0; y < y1; y++) {
        uint8_t *d = dist + stride * (y - y0);
        row_distance(d, ra, rb, above, r->zbuf + (size_t)y * r->w + x0, n, n16, x0, r->w);
        above = d;
    }
    /* and up (the row below likewise), shading each row when its distance
     * is final */
    memset(edge, y1 < r->h ? 0 : SHADE_CAP, (size_t)n16);
    const uint8_t *below = edge;
    for (int y = y1 - 1; y >= y0; y--) {
        uint8_t *d = dist + stride * (y - y0);
        column_step(d, below, n16);
        below = d;
        int32_t G0 = s[0] + s[1] * (x0 - r->shade_cx) + s[2] * (y - r->shade_cy);
        shade_row(out->data[0] + (ptrdiff_t)y * out->stride[0] + x0, d, n, G0, s[1],
                  (s[3] + 8) >> 4);
    }
}
