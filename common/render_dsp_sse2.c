/*
 * SSE2 version of the warp kernel: the clamp-free spans eight pixels at a
 * time.  Texel pairs are gathered with scalar loads; the bilinear blend runs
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

/*
 * Inside the texture (parke_span_inside) with n >= 8 pixels, every s, r of
 * the span is in [0, 2^30] and |gu|, |gv| <= 2^30 / 7, so four lanes of
 * s + k gu fit in int32 (lanes past the span may wrap; they are not used).
 */
void parke_render_warp_span_sse2(void *vc, int y, int x0, int x1)
{
    const ParkeWarpSpan *c = vc;
    int64_t u = parke_plane_at(&c->u, x0, y), v = parke_plane_at(&c->v, x0, y);
    int64_t gu = c->u.gx, gv = c->v.gx;
    const ParkeTexPlane *t0 = c->tex[0], *t1 = c->tex[1];
    if (x1 - x0 < 8 || !parke_span_inside(t0, u, v, gu, gv, x1 - x0)) {
        parke_render_warp_span_c(vc, y, x0, x1);
        return;
    }
    uint8_t *d0 = c->dst[0] + y * c->dst_stride;
    uint8_t *d1 = c->nplanes > 1 ? c->dst[1] + y * c->dst_stride : NULL;
    const uint8_t *p0 = t0->data, *p1 = d1 ? t1->data : NULL;
    ptrdiff_t st = t0->stride;       /* Cb and Cr planes have the same size */
    int32_t s0 = (int32_t)(u - 32768), r0 = (int32_t)(v - 32768), g = (int32_t)gu, h = (int32_t)gv;
    __m128i vs = _mm_add_epi32(_mm_set1_epi32(s0), _mm_set_epi32(3 * g, 2 * g, g, 0));
    __m128i vr = _mm_add_epi32(_mm_set1_epi32(r0), _mm_set_epi32(3 * h, 2 * h, h, 0));
    __m128i s4 = _mm_set1_epi32(4 * g), r4 = _mm_set1_epi32(4 * h);
    __m128i mul = _mm_set1_epi32((int)(1u | (uint32_t)st << 16));
    int x = x0;
    for (; x + 8 <= x1; x += 8) {
        __m128i vs2 = _mm_add_epi32(vs, s4), vr2 = _mm_add_epi32(vr, r4);
        int32_t off[8];
        _mm_storeu_si128((__m128i *)off, offsets4(vs, vr, mul));
        _mm_storeu_si128((__m128i *)(off + 4), offsets4(vs2, vr2, mul));
        __m128i vfx = weights8(vs, vs2), vfy = weights8(vr, vr2);
        __m128i top, bot;
        GATHER8(top, p0, off);
        GATHER8(bot, p0 + st, off);
        blend8(d0 + x, top, bot, vfx, vfy);
        if (d1) {
            GATHER8(top, p1, off);
            GATHER8(bot, p1 + st, off);
            blend8(d1 + x, top, bot, vfx, vfy);
        }
        vs = _mm_add_epi32(vs2, s4);
        vr = _mm_add_epi32(vr2, r4);
    }
    int64_t s = u - 32768 + gu * (x - x0), r = v - 32768 + gv * (x - x0);
    for (; x < x1; x++, s += gu, r += gv) {
        d0[x] = parke_sample_inside(p0, st, s, r);
        if (d1)
            d1[x] = parke_sample_inside(p1, st, s, r);
    }
}
#else
void parke_render_warp_span_sse2(void *vc, int y, int x0, int x1)
{
    parke_render_warp_span_c(vc, y, x0, x1);
}
#endif
