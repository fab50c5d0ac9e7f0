/*
 * SSE2 version of the warp kernel: the clamp-free spans of four or more
 * pixels eight at a time (shorter ones in 32-bit scalar code).  Texel pairs
 * are gathered with scalar loads, or read as two rows of consecutive
 * texels when the lanes' taps are (block8_row); the bilinear blend runs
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

/* t0 * (16 - fx) + t1 * fx in 16-bit lanes */
static inline __m128i lerp2(__m128i t0, __m128i t1, __m128i fx)
{
    return _mm_add_epi16(_mm_slli_epi16(t0, 4), _mm_mullo_epi16(_mm_sub_epi16(t1, t0), fx));
}

/* (t0, t1) texel pairs in 16-bit lanes -> t0 * (16 - fx) + t1 * fx */
static inline __m128i lerp_x(__m128i pair, __m128i fx)
{
    return lerp2(_mm_and_si128(pair, _mm_set1_epi16(0xff)), _mm_srli_epi16(pair, 8), fx);
}

/* The rows' horizontal blends a (top) and b into dst[0..7]. */
static inline void blend_y(uint8_t *dst, __m128i a, __m128i b, __m128i fy)
{
    __m128i v = _mm_add_epi16(_mm_slli_epi16(a, 4), _mm_mullo_epi16(_mm_sub_epi16(b, a), fy));
    v = _mm_srli_epi16(_mm_add_epi16(v, _mm_set1_epi16(128)), 8);
    _mm_storel_epi64((__m128i *)dst, _mm_packus_epi16(v, v));
}

static inline void blend8(uint8_t *dst, __m128i top, __m128i bot, __m128i fx, __m128i fy)
{
    blend_y(dst, lerp_x(top, fx), lerp_x(bot, fx), fy);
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

/* The horizontal blend of texels p[k], p[k + 1], k = 0..7: two 8-byte
 * loads inside the row (p[8] is at most the replicated column). */
static inline __m128i row_lerp(const uint8_t *p, __m128i fx)
{
    __m128i z = _mm_setzero_si128();
    return lerp2(_mm_unpacklo_epi8(_mm_loadl_epi64((const __m128i *)p), z),
                 _mm_unpacklo_epi8(_mm_loadl_epi64((const __m128i *)(p + 1)), z), fx);
}

/* block8 when lane k's taps are texels o + k, o + k + 1 of one row (and
 * the row below): no gather. */
static inline void block8_row(uint8_t *d0, uint8_t *d1, const uint8_t *p0, const uint8_t *p1,
                              ptrdiff_t st, ptrdiff_t o, __m128i vs, __m128i vr, __m128i vs2,
                              __m128i vr2)
{
    __m128i vfx = weights8(vs, vs2), vfy = weights8(vr, vr2);
    blend_y(d0, row_lerp(p0 + o, vfx), row_lerp(p0 + o + st, vfx), vfy);
    if (d1)
        blend_y(d1, row_lerp(p1 + o, vfx), row_lerp(p1 + o + st, vfx), vfy);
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

/* The lanes k g, k = 0..3. */
static inline __m128i lanes4(int32_t g)
{
    return _mm_set_epi32(3 * g, 2 * g, g, 0);
}

/*
 * A span whose every pixel samples inside the texture: s = u - 1/2 and
 * r = v - 1/2 are inside [0, 2^30] at every pixel, s0, r0 those at x0
 * (modulo 2^32: the planes are evaluated and stepped modulo 2^32, which
 * gives the values exactly; the bases and gradients themselves need not
 * fit).  Spans of 1-3 pixels pixel by pixel; 4-7 as one block of eight
 * lanes, the first four pixels and the last four (they overlap; the same
 * values are stored twice); 8 or more in blocks of eight, the last one
 * ending at x1 (it redraws a few pixels with the same values).  Every lane
 * is a pixel of the span.
 */
static void warp_span_inside(const ParkeWarpSpan *c, int y, int x0, int x1, uint32_t s0,
                             uint32_t r0)
{
    int n = x1 - x0;
    uint8_t *d0 = c->dst[0] + y * c->dst_stride;
    uint8_t *d1 = c->nplanes > 1 ? c->dst[1] + y * c->dst_stride : NULL;
    const uint8_t *p0 = c->tex[0]->data, *p1 = d1 ? c->tex[1]->data : NULL;
    ptrdiff_t st = c->tex[0]->stride;       /* Cb and Cr planes have the same size */
    uint32_t g = (uint32_t)c->u.gx, h = (uint32_t)c->v.gx;
    if (n < 4) {
        for (int x = x0; x < x1; x++, s0 += g, r0 += h) {
            d0[x] = parke_sample_inside32(p0, st, s0, r0);
            if (d1)
                d1[x] = parke_sample_inside32(p1, st, s0, r0);
        }
        return;
    }
    __m128i lg = lanes4((int32_t)g), lh = lanes4((int32_t)h);
    if (n < 8) {
        uint32_t k = (uint32_t)(n - 4);
        uint8_t b0[8], b1[8];
        block8(b0, d1 ? b1 : NULL, p0, p1, st, _mm_add_epi32(_mm_set1_epi32((int32_t)s0), lg),
               _mm_add_epi32(_mm_set1_epi32((int32_t)r0), lh),
               _mm_add_epi32(_mm_set1_epi32((int32_t)(s0 + k * g)), lg),
               _mm_add_epi32(_mm_set1_epi32((int32_t)(r0 + k * h)), lh));
        memcpy(d0 + x0, b0, 4);
        memcpy(d0 + x0 + k, b0 + 4, 4);
        if (d1) {
            memcpy(d1 + x0, b1, 4);
            memcpy(d1 + x0 + k, b1 + 4, 4);
        }
        return;
    }
    __m128i s4 = _mm_set1_epi32((int32_t)(4 * g)), r4 = _mm_set1_epi32((int32_t)(4 * h));
    for (int x = x0;; x += 8) {
        x = x + 8 > x1 ? x1 - 8 : x;
        uint32_t k = (uint32_t)(x - x0), sk = s0 + k * g, rk = r0 + k * h;
        __m128i vs = _mm_add_epi32(_mm_set1_epi32((int32_t)sk), lg);
        __m128i vr = _mm_add_epi32(_mm_set1_epi32((int32_t)rk), lh);
        /* lane k's column is sk >> 16 plus k and its row rk >> 16 when they
         * are at lane 7 (the columns and rows are affine in k, their
         * fractions stay in [0, 1) between the ends): the background
         * warp is mostly that close to the identity */
        if (((sk + 7 * g) >> 16) == (sk >> 16) + 7 && ((rk + 7 * h) >> 16) == (rk >> 16))
            block8_row(d0 + x, d1 ? d1 + x : NULL, p0, p1, st,
                       (ptrdiff_t)(rk >> 16) * st + (sk >> 16), vs, vr, _mm_add_epi32(vs, s4),
                       _mm_add_epi32(vr, r4));
        else
            block8(d0 + x, d1 ? d1 + x : NULL, p0, p1, st, vs, vr, _mm_add_epi32(vs, s4),
                   _mm_add_epi32(vr, r4));
        if (x + 8 == x1)
            break;
    }
}

/* A pass that samples inside everywhere (c->inside) evaluates the planes
 * modulo 2^32; otherwise a span checks its two ends (parke_span_inside:
 * the coordinates are affine along it) and one that reaches past the
 * texture is drawn with the clamps by the C kernel. */
void parke_render_warp_span_sse2(void *vc, int y, int x0, int x1)
{
    const ParkeWarpSpan *c = vc;
    if (c->inside) {
        uint32_t ux = (uint32_t)x0, uy = (uint32_t)y;
        warp_span_inside(c, y, x0, x1,
                         (uint32_t)c->u.base - 32768 + (uint32_t)c->u.gx * ux +
                             (uint32_t)c->u.gy * uy,
                         (uint32_t)c->v.base - 32768 + (uint32_t)c->v.gx * ux +
                             (uint32_t)c->v.gy * uy);
        return;
    }
    int64_t u = parke_plane_at(&c->u, x0, y), v = parke_plane_at(&c->v, x0, y);
    if (!parke_span_inside(c->tex[0], u, v, c->u.gx, c->v.gx, x1 - x0)) {
        parke_render_warp_span_c(vc, y, x0, x1);
        return;
    }
    warp_span_inside(c, y, x0, x1, (uint32_t)(u - 32768), (uint32_t)(v - 32768));
}
#else
void parke_render_warp_span_sse2(void *vc, int y, int x0, int x1)
{
    parke_render_warp_span_c(vc, y, x0, x1);
}
#endif
