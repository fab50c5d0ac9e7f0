/*
 * The per-pixel kernels in plain C.  Values are stepped by adding the plane
 * gradients, which equals parke_plane_at() exactly (integer arithmetic).
 */
#include "render_internal.h"

void parke_render_warp_span_c(void *vc, int y, int x0, int x1)
{
    const ParkeWarpSpan *c = vc;
    int64_t u = parke_plane_at(&c->u, x0, y), v = parke_plane_at(&c->v, x0, y);
    int64_t gu = c->u.gx, gv = c->v.gx;
    uint8_t *d0 = c->dst[0] + y * c->dst_stride;
    uint8_t *d1 = c->nplanes > 1 ? c->dst[1] + y * c->dst_stride : NULL;
    const ParkeTexPlane *t0 = c->tex[0], *t1 = c->tex[1];
    if (c->inside || parke_span_inside(t0, u, v, gu, gv, x1 - x0)) {
        /* locals: the stores through d0 could alias *t0 for the compiler */
        int64_t s = u - 32768, r = v - 32768;
        const uint8_t *p0 = t0->data;
        ptrdiff_t s0 = t0->stride;
        if (!d1) {
            for (int x = x0; x < x1; x++, s += gu, r += gv)
                d0[x] = parke_sample_inside(p0, s0, s, r);
            return;
        }
        const uint8_t *p1 = t1->data;
        ptrdiff_t s1 = t1->stride;
        for (int x = x0; x < x1; x++, s += gu, r += gv) {
            d0[x] = parke_sample_inside(p0, s0, s, r);
            d1[x] = parke_sample_inside(p1, s1, s, r);
        }
        return;
    }
    for (int x = x0; x < x1; x++, u += gu, v += gv) {
        d0[x] = parke_sample_bilinear(t0, u, v);
        if (d1)
            d1[x] = parke_sample_bilinear(t1, u, v);
    }
}

static int32_t clamp_depth(int64_t z)
{
    return (int32_t)(z < -PARKE_DEPTH_LIMIT ? -PARKE_DEPTH_LIMIT
                     : z > PARKE_DEPTH_LIMIT ? PARKE_DEPTH_LIMIT : z);
}

/* Did the keyframe see the surface at luma texel (tx, ty), keyframe depth
 * zk (Q17 mm)?  docs/renderer.md §6.2 step 2. */
static int seen(const ParkeHeadSpan *c, int64_t tx, int64_t ty, int64_t zk)
{
    tx = tx < -1 ? -1 : tx > c->dw ? c->dw : tx;
    ty = ty < -1 ? -1 : ty > c->dh ? c->dh : ty;
    return zk - c->tol <= c->dmax[(ty + 1) * c->dstride + tx + 1];
}

static uint8_t fill_at(const ParkePlane *p, int x, int y)
{
    int64_t v = parke_rshift_round(parke_plane_at(p, x, y), PARKE_FILL_FRAC);
    return (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
}

/* Nothing of the span [x0, x0 + n) needs a clamp: the depth inside
 * +-PARKE_DEPTH_LIMIT, the depth test's texels (u, v >> tshift) inside the
 * padded map, the bilinear taps inside the texture.  The values are affine
 * along the span, so checking both ends is enough. */
static int span_plain(const ParkeHeadSpan *c, int64_t z, int64_t gz, int64_t u, int64_t gu,
                      int64_t v, int64_t gv, int n, int tshift)
{
    int64_t z1 = z + gz * (n - 1);
    if (z < -PARKE_DEPTH_LIMIT || z > PARKE_DEPTH_LIMIT || z1 < -PARKE_DEPTH_LIMIT ||
        z1 > PARKE_DEPTH_LIMIT)
        return 0;
    if (!c->seen_possible)
        return 1;
    int64_t tx0 = u >> tshift, ty0 = v >> tshift;
    int64_t tx1 = (u + gu * (n - 1)) >> tshift, ty1 = (v + gv * (n - 1)) >> tshift;
    if (tx0 < -1 || tx1 < -1 || tx0 > c->dw || tx1 > c->dw || ty0 < -1 || ty1 < -1 ||
        ty0 > c->dh || ty1 > c->dh)
        return 0;
    return parke_span_inside(c->tex[0], u, v, gu, gv, n);
}

enum { SEEN_NONE, SEEN_ALL, SEEN_TEST };   /* the depth-map test of a triangle */

/*
 * The head kernel without clamps (span_plain): z-buffer test, then the
 * texture where the keyframe saw the surface, else the fill colour.  nplanes
 * 1: luma (texels are the depth map's, depth Q17); 2: Cb and Cr (a chroma
 * texel is two depth-map texels, depth Q16).  Same bytes as the general loop.
 */
static inline void head_span_plain(ParkeHeadSpan *c, int y, int x0, int x1, int64_t z, int64_t u,
                                   int64_t v, int64_t zk, const int nplanes, const int mode)
{
    const int64_t gz = c->z.gx, gu = c->u.gx, gv = c->v.gx, gzk = c->zk.gx;
    const int tshift = nplanes == 1 ? 16 : 15;
    int32_t *zb = c->zbuf + y * c->zstride;
    uint8_t *d0 = c->dst[0] + y * c->dst_stride;
    uint8_t *d1 = nplanes == 2 ? c->dst[1] + y * c->dst_stride : NULL;
    const uint8_t *p0 = c->tex[0]->data, *p1 = c->tex[1]->data;
    const ptrdiff_t st = c->tex[0]->stride, ds = c->dstride;
    const int32_t *dm = c->dmax + ds + 1;
    const int64_t tol = c->tol;
    for (int x = x0; x < x1; x++, z += gz, u += gu, v += gv, zk += gzk) {
        int32_t zi = (int32_t)z;
        if (zi >= zb[x])
            continue;
        zb[x] = zi;
        if (mode == SEEN_ALL ||
            (mode == SEEN_TEST &&
             (nplanes == 1 ? zk : 2 * zk) - tol <= dm[(v >> tshift) * ds + (u >> tshift)])) {
            d0[x] = parke_sample_inside(p0, st, u - 32768, v - 32768);
            if (nplanes == 2)
                d1[x] = parke_sample_inside(p1, st, u - 32768, v - 32768);
            continue;
        }
        if (!c->fill_ready)
            parke_head_fill_init(c);
        d0[x] = fill_at(&c->fill[0], x, y);
        if (nplanes == 2)
            d1[x] = fill_at(&c->fill[1], x, y);
    }
}

/* One span's pixels of the clamp-free 32-bit kernel: the planes' values at
 * x0 (zz, s = u - 1/2, r = v - 1/2, k) and their steps along the row;
 * zb, d0, d1 the row's z-buffer and output, the rest the pass's constants
 * (head_span_fast).  always_inline: one copy per kind of pass. */
static inline __attribute__((always_inline)) void
head_pixels(ParkeHeadSpan *c, int y, int x0, int x1, uint32_t zz, uint32_t s, uint32_t r,
            uint32_t k, uint32_t gz, uint32_t gu, uint32_t gv, uint32_t gk, int32_t *zb, uint8_t *d0,
            uint8_t *d1, const uint8_t *p0, const uint8_t *p1, ptrdiff_t st, const int32_t *dm,
            ptrdiff_t ds, int64_t tol, const int nplanes, const int mode)
{
    const int tshift = nplanes == 1 ? 16 : 15;
    for (int x = x0; x < x1; x++, zz += gz, s += gu, r += gv, k += gk) {
        int32_t zi = (int32_t)zz;
        if (zi >= zb[x])
            continue;
        zb[x] = zi;
        /* chroma: the depth-map texel is u >> 15, K twice the Q16 depth */
        if (mode == SEEN_ALL ||
            (mode == SEEN_TEST &&
             (int64_t)(int32_t)k * nplanes - tol <=
                 dm[((r + 32768) >> tshift) * ds + ((s + 32768) >> tshift)])) {
            d0[x] = parke_sample_inside32(p0, st, s, r);
            if (nplanes == 2)
                d1[x] = parke_sample_inside32(p1, st, s, r);
            continue;
        }
        if (!c->fill_ready)
            parke_head_fill_init(c);
        d0[x] = fill_at(&c->fill[0], x, y);
        if (nplanes == 2)
            d1[x] = fill_at(&c->fill[1], x, y);
    }
}

/*
 * head_span_plain in 32-bit arithmetic, for a pass without clamps
 * (c->plain).  In such a span the depth is inside [-2^30, 2^30], s = u - 1/2
 * and r = v - 1/2 inside [0, (w - 1) 2^16] (w <= 16384), and for SEEN_TEST
 * the keyframe depth inside int32 (render_head.c, pass_plain), at both ends and
 * so, the planes being affine, at every pixel; stepping modulo 2^32 then
 * gives exactly those values (the gradients themselves need not fit: only
 * the sums are used).
 */
static inline __attribute__((always_inline)) void
head_span_fast(ParkeHeadSpan *c, int y, int x0, int x1, int64_t z, int64_t u, int64_t v,
               int64_t zk, const int nplanes, const int mode)
{
    uint8_t *d1 = nplanes == 2 ? c->dst[1] + y * c->dst_stride : NULL;
    head_pixels(c, y, x0, x1, (uint32_t)z, (uint32_t)(u - 32768), (uint32_t)(v - 32768),
                (uint32_t)zk, (uint32_t)c->z.gx, (uint32_t)c->u.gx, (uint32_t)c->v.gx,
                (uint32_t)c->zk.gx, c->zbuf + y * c->zstride, c->dst[0] + y * c->dst_stride, d1,
                c->tex[0]->data, c->tex[1]->data, c->tex[0]->stride, c->dmax + c->dstride + 1,
                c->dstride, c->tol, nplanes, mode);
}

/* A plane's value at column 0 of row y, modulo 2^32. */
static inline uint32_t plane_row32(const ParkePlane *p, int y)
{
    return (uint32_t)p->base + (uint32_t)p->gy * (uint32_t)y;
}

/*
 * Every span of a pass without clamps (c->plain), by head_pixels: the
 * pass's constants are read once into locals (stores through the uint8_t
 * outputs could alias *c, so a per-span kernel reloads them from c at every
 * span), and the planes are stepped from row to row modulo 2^32, where the
 * pixels' values are exact (head_span_fast).  Only the planes the seen mode
 * reads are stepped.
 */
static inline __attribute__((always_inline)) void head_pass_fast(ParkeHeadSpan *c,
                                                                 const int nplanes, const int mode)
{
    const int r0 = c->row0, n = c->nrows;
    const int32_t *xs = c->xs, *xe = c->xe;
    const int uv = mode != SEEN_NONE, zk = mode == SEEN_TEST;
    const uint32_t gz = (uint32_t)c->z.gx, hz = (uint32_t)c->z.gy;
    const uint32_t gu = uv ? (uint32_t)c->u.gx : 0, hu = uv ? (uint32_t)c->u.gy : 0;
    const uint32_t gv = uv ? (uint32_t)c->v.gx : 0, hv = uv ? (uint32_t)c->v.gy : 0;
    const uint32_t gk = zk ? (uint32_t)c->zk.gx : 0, hk = zk ? (uint32_t)c->zk.gy : 0;
    uint32_t z = plane_row32(&c->z, r0);
    uint32_t s = uv ? plane_row32(&c->u, r0) - 32768 : 0;
    uint32_t r = uv ? plane_row32(&c->v, r0) - 32768 : 0;
    uint32_t k = zk ? plane_row32(&c->zk, r0) : 0;
    const ptrdiff_t zstride = c->zstride, dstride = c->dst_stride;
    int32_t *zb = c->zbuf + r0 * zstride;
    uint8_t *d0 = c->dst[0] + r0 * dstride;
    uint8_t *d1 = nplanes == 2 ? c->dst[1] + r0 * dstride : NULL;
    const uint8_t *p0 = c->tex[0]->data, *p1 = c->tex[1]->data;
    const ptrdiff_t st = c->tex[0]->stride, ds = c->dstride;
    const int32_t *dm = c->dmax + ds + 1;
    const int64_t tol = c->tol;
    for (int i = 0; i < n; i++) {
        int x0 = xs[i], x1 = xe[i];
        if (x0 < x1) {
            uint32_t ux = (uint32_t)x0;
            head_pixels(c, r0 + i, x0, x1, z + gz * ux, s + gu * ux, r + gv * ux, k + gk * ux, gz,
                        gu, gv, gk, zb, d0, d1, p0, p1, st, dm, ds, tol, nplanes, mode);
        }
        z += hz, s += hu, r += hv, k += hk;
        zb += zstride;
        d0 += dstride;
        if (nplanes == 2)
            d1 += dstride;
    }
}

/* The clamp-free kernel for the triangle's seen mode (constant in each). */
static inline void head_span_plain_any(ParkeHeadSpan *c, int y, int x0, int x1, int64_t z,
                                       int64_t u, int64_t v, int64_t zk, const int nplanes)
{
    if (!c->seen_possible)
        head_span_fast(c, y, x0, x1, z, u, v, 0, nplanes, SEEN_NONE);
    else if (c->all_seen)
        head_span_fast(c, y, x0, x1, z, u, v, 0, nplanes, SEEN_ALL);
    else
        head_span_plain(c, y, x0, x1, z, u, v, zk, nplanes, SEEN_TEST);
}

static void head_span_luma(void *vc, int y, int x0, int x1)
{
    ParkeHeadSpan *c = vc;
    int64_t z = parke_plane_at(&c->z, x0, y), gz = c->z.gx;
    int64_t u = parke_plane_at(&c->u, x0, y), gu = c->u.gx;
    int64_t v = parke_plane_at(&c->v, x0, y), gv = c->v.gx;
    int64_t zk = parke_plane_at(&c->zk, x0, y), gzk = c->zk.gx;
    if (c->plain || span_plain(c, z, gz, u, gu, v, gv, x1 - x0, 16)) {
        head_span_plain_any(c, y, x0, x1, z, u, v, zk, 1);
        return;
    }
    int32_t *zb = c->zbuf + y * c->zstride;
    uint8_t *d = c->dst[0] + y * c->dst_stride;
    for (int x = x0; x < x1; x++, z += gz, u += gu, v += gv, zk += gzk) {
        int32_t zi = clamp_depth(z);
        if (zi >= zb[x])
            continue;
        zb[x] = zi;
        if (c->seen_possible && (c->all_seen || seen(c, u >> 16, v >> 16, zk))) {
            d[x] = parke_sample_bilinear(c->tex[0], u, v);
            continue;
        }
        if (!c->fill_ready)
            parke_head_fill_init(c);
        d[x] = fill_at(&c->fill[0], x, y);
    }
}

static void head_span_chroma(void *vc, int y, int x0, int x1)
{
    ParkeHeadSpan *c = vc;
    int64_t z = parke_plane_at(&c->z, x0, y), gz = c->z.gx;
    int64_t u = parke_plane_at(&c->u, x0, y), gu = c->u.gx;
    int64_t v = parke_plane_at(&c->v, x0, y), gv = c->v.gx;
    int64_t zk = parke_plane_at(&c->zk, x0, y), gzk = c->zk.gx;
    if (c->plain || span_plain(c, z, gz, u, gu, v, gv, x1 - x0, 15)) {
        head_span_plain_any(c, y, x0, x1, z, u, v, zk, 2);
        return;
    }
    int32_t *zb = c->zbuf + y * c->zstride;
    uint8_t *d0 = c->dst[0] + y * c->dst_stride, *d1 = c->dst[1] + y * c->dst_stride;
    for (int x = x0; x < x1; x++, z += gz, u += gu, v += gv, zk += gzk) {
        int32_t zi = clamp_depth(z);
        if (zi >= zb[x])
            continue;
        zb[x] = zi;
        /* chroma texels are two luma texels; chroma depth is Q16 mm */
        if (c->seen_possible && (c->all_seen || seen(c, u >> 15, v >> 15, 2 * zk))) {
            d0[x] = parke_sample_bilinear(c->tex[0], u, v);
            d1[x] = parke_sample_bilinear(c->tex[1], u, v);
            continue;
        }
        if (!c->fill_ready)
            parke_head_fill_init(c);
        d0[x] = fill_at(&c->fill[0], x, y);
        d1[x] = fill_at(&c->fill[1], x, y);
    }
}

/* One loop per kind of pass, each with its kernel inlined. */
static void head_luma(ParkeHeadSpan *c)
{
    if (c->plain && c->seen_possible && c->all_seen)
        head_pass_fast(c, 1, SEEN_ALL);
    else if (c->plain && !c->seen_possible)
        head_pass_fast(c, 1, SEEN_NONE);
    else if (c->plain)
        head_pass_fast(c, 1, SEEN_TEST);
    else
        parke_raster_draw_spans(c->row0, c->nrows, c->xs, c->xe, head_span_luma, c);
}

static void head_chroma(ParkeHeadSpan *c)
{
    if (c->plain && c->seen_possible && c->all_seen)
        head_pass_fast(c, 2, SEEN_ALL);
    else if (c->plain && !c->seen_possible)
        head_pass_fast(c, 2, SEEN_NONE);
    else if (c->plain)
        head_pass_fast(c, 2, SEEN_TEST);
    else
        parke_raster_draw_spans(c->row0, c->nrows, c->xs, c->xe, head_span_chroma, c);
}

void parke_render_dsp_init_c(ParkeRenderDSP *dsp)
{
    dsp->warp_span = parke_render_warp_span_c;
    dsp->head_luma = head_luma;
    dsp->head_chroma = head_chroma;
}

void parke_render_dsp_init(ParkeRenderDSP *dsp)
{
    parke_render_dsp_init_c(dsp);
#if defined(__SSE2__)
    dsp->warp_span = parke_render_warp_span_sse2;
#endif
}
