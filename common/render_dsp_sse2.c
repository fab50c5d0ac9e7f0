/*
 * SSE2 version of the warp kernel: the clamp-free spans of four or more
 * pixels eight at a time.  Texel pairs are gathered with scalar loads; the bilinear blend runs
 * in 16-bit lanes, where the result (at most 255 * 256 + 128) is exact even
 * though intermediate sums wrap modulo 2^16.  Same bytes as
 * parke_render_warp_span_c.
 */
#include "render_internal.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#include <string.h>

static inline int load_pair(const uint8_t *p)
{
    uint16_t w;
    memcpy(&w, p, 2);
    return w;
}

#define GATHER8(v, base, off)                                   \
    do {                                                        \
        v = _mm_cvtsi32_si128(load_pair((base) + (off)[0]));    \
        v = _mm_insert_epi16(v, load_pair((base) + (off)[1]), 1); \
        v = _mm_insert_epi16(v, load_pair((base) + (off)[2]), 2); \
        v = _mm_insert_epi16(v, load_pair((base) + (off)[3]), 3); \
        v = _mm_insert_epi16(v, load_pair((base) + (off)[4]), 4); \
        v = _mm_insert_epi16(v, load_pair((base) + (off)[5]), 5); \
        v = _mm_insert_epi16(v, load_pair((base) + (off)[6]), 6); \
        v = _mm_insert_epi16(v, load_pair((base) + (off)[7]), 7); \
    } while (0)

/* (t0, t1) texel pairs in 16-bit lanes -> t0 * (16 - fx) + t1 * fx */
static inline __m128i lerp_x(__m128i pair, __m128i fx)
{
    __m128i t0 = _mm_and_si128(pair, _mm_set1_epi16(0xff)), t1 = _mm_srli_epi16(pair, 8);
    return _mm_add_epi16(_mm_slli_epi16(t0, 4), _mm_mullo_epi16(_mm_sub_epi16(t1, t0), fx));
}

static inline void blend8(uint8_t *dst, __m128i top, __m128i bot, __m128i fx, __m128i fy)
{
    __m128i a = lerp_x(top, fx), b = lerp_x(bot, fx);
    __m128i v = _mm_add_epi16(_mm_slli_epi16(a, 4), _mm_mullo_epi16(_mm_sub_epi16(b, a), fy));
    v = _mm_srli_epi16(_mm_add_epi16(v, _mm_set1_epi16(128)), 8);
    _mm_storel_epi64((__m128i *)dst, _mm_packus_epi16(v, v));
}

/* Texel offsets (r >> 16) * stride + (s >> 16) and the weights of four
 * pixels: one pmaddwd on the pairs (s >> 16, r >> 16) . (1, stride). */
static inline __m128i offsets4(__m128i vs, __m128i vr, __m128i mul)
{
    __m128i pair = _mm_or_si128(_mm_srli_epi32(vs, 16),
                                _mm_and_si128(vr, _mm_set1_epi32((int)0xffff0000u)));
    return _mm_madd_epi16(pair, mul);
}

static inline __m128i weights8(__m128i lo, __m128i hi)
{
    __m128i m = _mm_set1_epi32(15);
    return _mm_packs_epi32(_mm_and_si128(_mm_srli_epi32(lo, 12), m),
                           _mm_and_si128(_mm_srli_epi32(hi, 12), m));
}

/* Eight pixels whose lanes k sit at s0 + m_k g, r0 + m_k h (Q16, texel
 * centre - 1/2) into dst[0..7] of both planes. */
static inline void block8(uint8_t *d0, uint8_t *d1, const uint8_t *p0, const uint8_t *p1,
                          ptrdiff_t st, __m128i vs, __m128i vr, __m128i vs2, __m128i vr2)
{
    __m128i mul = _mm_set1_epi32((int)(1u | (uint32_t)st << 16));
    int32_t off[8];
    _mm_storeu_si128((__m128i *)off, offsets4(vs, vr, mul));
    _mm_storeu_si128((__m128i *)(off + 4), offsets4(vs2, vr2, mul));
    __m128i vfx = weights8(vs, vs2), vfy = weights8(vr, vr2);
    __m128i top, bot;
    GATHER8(top, p0, off);
    GATHER8(bot, p0 + st, off);
    blend8(d0, top, bot, vfx, vfy);
    if (d1) {
        GATHER8(top, p1, off);
        GATHER8(bot, p1 + st, off);
        blend8(d1, top, bot, vfx, vfy);
    }
}

/*
 * Inside the texture (parke_span_inside), every s, r of the span is in
 * [0, 2^30], so |(n - 1) gu|, |(n - 1) gv| <= 2^30 and every lane, always a
 * pixel of the span, fits in int32.  Spans of 8 or more: blocks of eight,
 * the last one ending at x1 (it redraws a few pixels with the same
 * values); shorter spans: one block whose lanes past the span repeat its
 * last pixel, of which n bytes are stored.
 */
void parke_render_warp_span_sse2(void *vc, int y, int x0, int x1)
{
    const ParkeWarpSpan *c = vc;
    int n = x1 - x0;
    if (n < 4) {
        parke_render_warp_span_c(vc, y, x0, x1);
        return;
    }
    int64_t u = parke_plane_at(&c->u, x0, y), v = parke_plane_at(&c->v, x0, y);
    int64_t gu = c->u.gx, gv = c->v.gx;
    const ParkeTexPlane *t0 = c->tex[0], *t1 = c->tex[1];
    if (!c->inside && !parke_span_inside(t0, u, v, gu, gv, n)) {
        parke_render_warp_span_c(vc, y, x0, x1);
        return;
    }
    uint8_t *d0 = c->dst[0] + y * c->dst_stride;
    uint8_t *d1 = c->nplanes > 1 ? c->dst[1] + y * c->dst_stride : NULL;
    const uint8_t *p0 = t0->data, *p1 = d1 ? t1->data : NULL;
    ptrdiff_t st = t0->stride;       /* Cb and Cr planes have the same size */
    int32_t s0 = (int32_t)(u - 32768), r0 = (int32_t)(v - 32768), g = (int32_t)gu, h = (int32_t)gv;
    if (n < 8) {
        int32_t m[8];
        for (int k = 0; k < 8; k++)
            m[k] = k < n ? k : n - 1;
        uint8_t b0[8], b1[8];
        block8(b0, d1 ? b1 : NULL, p0, p1, st,
               _mm_add_epi32(_mm_set1_epi32(s0), _mm_set_epi32(m[3] * g, m[2] * g, m[1] * g, 0)),
               _mm_add_epi32(_mm_set1_epi32(r0), _mm_set_epi32(m[3] * h, m[2] * h, m[1] * h, 0)),
               _mm_add_epi32(_mm_set1_epi32(s0),
                             _mm_set_epi32(m[7] * g, m[6] * g, m[5] * g, m[4] * g)),
               _mm_add_epi32(_mm_set1_epi32(r0),
                             _mm_set_epi32(m[7] * h, m[6] * h, m[5] * h, m[4] * h)));
        memcpy(d0 + x0, b0, (size_t)n);
        if (d1)
            memcpy(d1 + x0, b1, (size_t)n);
        return;
    }
    __m128i s4 = _mm_set1_epi32(4 * g), r4 = _mm_set1_epi32(4 * h);
    for (int x = x0;; x += 8) {
        x = x + 8 > x1 ? x1 - 8 : x;
        int32_t k = x - x0;
        __m128i vs = _mm_add_epi32(_mm_set1_epi32(s0 + k * g), _mm_set_epi32(3 * g, 2 * g, g, 0));
        __m128i vr = _mm_add_epi32(_mm_set1_epi32(r0 + k * h), _mm_set_epi32(3 * h, 2 * h, h, 0));
        block8(d0 + x, d1 ? d1 + x : NULL, p0, p1, st, vs, vr, _mm_add_epi32(vs, s4),
               _mm_add_epi32(vr, r4));
        if (x + 8 == x1)
            break;
    }
}
#else
void parke_render_warp_span_sse2(void *vc, int y, int x0, int x1)
{
    parke_render_warp_span_c(vc, y, x0, x1);
}
#endif
