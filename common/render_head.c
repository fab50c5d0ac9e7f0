/*
 * Texture mapping of the head with a z-buffer and the texture depth test
 * (thesis §6.2, docs/renderer.md §6).  Triangles in index order; the luma
 * and the chroma planes are drawn as two passes of the same triangle.
 */
#include <string.h>

#include "render_internal.h"

void parke_head_fill_init(ParkeHeadSpan *c)
{
    int32_t a[3];
    int comp0 = c->chroma ? 1 : 0, n = c->chroma ? 2 : 1;
    for (int i = 0; i < n; i++) {
        for (int k = 0; k < 3; k++)
            a[k] = c->corner_fill[3 * k + comp0 + i];
        parke_plane_init(&c->fill[i], c->tri, a, PARKE_FILL_FRAC);
    }
    c->fill_ready = 1;
}

/* Bounding box of the projected vertices in pixels of a grid with 2^sub
 * sub-pixel units, clipped; clears the z-buffer there and returns the box
 * (x0, y0, x1, y1 inclusive) in box. */
static void clear_zbuf(int32_t *zb, int w, int h, const ParkeScreenVertex *sv, uint32_t n,
                       int sub, int box[4])
{
    int32_t x0 = INT32_MAX, y0 = INT32_MAX, x1 = INT32_MIN, y1 = INT32_MIN;
    for (uint32_t i = 0; i < n; i++) {
        x0 = sv[i].x < x0 ? sv[i].x : x0;
        x1 = sv[i].x > x1 ? sv[i].x : x1;
        y0 = sv[i].y < y0 ? sv[i].y : y0;
        y1 = sv[i].y > y1 ? sv[i].y : y1;
    }
    /* one pixel of margin; covers every pixel centre inside the hull */
    int64_t c0 = (x0 >> sub) - 1, c1 = (x1 >> sub) + 1, r0 = (y0 >> sub) - 1, r1 = (y1 >> sub) + 1;
    c0 = c0 < 0 ? 0 : c0;
    r0 = r0 < 0 ? 0 : r0;
    c1 = c1 >= w ? w - 1 : c1;
    r1 = r1 >= h ? h - 1 : r1;
    /* one row, then copies of it (memcpy is the fastest store loop) */
    if (c0 <= c1 && r0 <= r1) {
        int32_t *first = zb + r0 * w + c0;
        for (int64_t x = c0; x <= c1; x++)
            first[x - c0] = INT32_MAX;
        for (int64_t y = r0 + 1; y <= r1; y++)
            memcpy(zb + y * w + c0, first, (size_t)(c1 - c0 + 1) * sizeof(*zb));
    }
    box[0] = (int)c0, box[1] = (int)r0, box[2] = (int)c1, box[3] = (int)r1;
}

__extension__ typedef __int128 i128;

/* The triangle covers more than `limit` times its keyframe area, once the
 * change of the pose's scale is taken out: its texture would be smeared out
 * of a strip the keyframe saw nearly edge-on (the side of the head, the
 * ears), and at the model's outline that strip is often background; the
 * fill colour looks better.  (u, v) are the texture positions, area2 the
 * current doubled area, both in Q4 pixels; sk, sc the keyframe's and the
 * current scale. */
static int stretched(const int32_t u[3], const int32_t v[3], int64_t area2, int limit,
                     int64_t sk, int64_t sc)
{
    int64_t ka = ((int64_t)u[1] - u[0]) * ((int64_t)v[2] - v[0]) -
                 ((int64_t)u[2] - u[0]) * ((int64_t)v[1] - v[0]);
    return (i128)ka * limit * sc * sc < (i128)area2 * sk * sk;
}

/* Both gradients of the plane of a[3] are inside the clamp (|g| < 2^40)
 * without computing them: |N| < A2 2^(39 - sub - frac), which
 * floor(|N| / 2^(39 - sub - frac)) < A2 implies, makes |N 2^(sub+frac) / A2|
 * < 2^39, and parke_plane_grad rounds that to the nearest.  (|N| < 2^52.) */
static int grad_small(const ParkeRasterTri *t, const int32_t a[3], int frac)
{
    int64_t da1 = (int64_t)a[1] - a[0], da2 = (int64_t)a[2] - a[0];
    int64_t dx1 = (int64_t)t->x[1] - t->x[0], dx2 = (int64_t)t->x[2] - t->x[0];
    int64_t dy1 = (int64_t)t->y[1] - t->y[0], dy2 = (int64_t)t->y[2] - t->y[0];
    int64_t nx = da1 * dy2 - da2 * dy1, ny = da2 * dx1 - da1 * dx2;
    int k = 39 - t->sub - frac;
    nx = nx < 0 ? -nx : nx;
    ny = ny < 0 ? -ny : ny;
    return (nx >> k) < t->area2 && (ny >> k) < t->area2;
}

/* The vertex ranges of a triangle's planes, for pass_plain. */
typedef struct PlainTest {
    int64_t z[2], u[2], v[2], zk[2];
    int grads;                   /* no plane the kernel reads has a clamped gradient */
} PlainTest;

/* g: the gradients of z, u, v, zk (those the kernels read) */
static void plain_test(PlainTest *p, const int64_t g[4][2],
                       const int32_t z[3], const int32_t u[3], const int32_t v[3],
                       const int32_t zk[3])
{
    parke_vertex_range(z, p->z);
    parke_vertex_range(u, p->u);
    parke_vertex_range(v, p->v);
    parke_vertex_range(zk, p->zk);
    p->grads = !parke_grad_clamped(g[0][0], g[0][1]) && !parke_grad_clamped(g[1][0], g[1][1]) &&
               !parke_grad_clamped(g[2][0], g[2][1]) && !parke_grad_clamped(g[3][0], g[3][1]);
}

/* No pixel of the pass (pass 0 luma, 1 chroma) needs a clamp in the head
 * kernel: depth inside +-PARKE_DEPTH_LIMIT, the bilinear taps inside the
 * texture (so the depth-map texel is inside the map), and for the depth-map
 * test the keyframe depth inside int32.  The scan draws only pixel centres
 * inside the triangle, so the vertex ranges and parke_plane_error decide. */
static int pass_plain(const PlainTest *p, const ParkeHeadSpan *c, const ParkeRasterTri *t,
                      int pass)
{
    int64_t m = parke_plane_error(t);
    if (!p->grads || !parke_range_inside(p->z, PARKE_DEPTH_FRAC - pass, m, -PARKE_DEPTH_LIMIT,
                                         PARKE_DEPTH_LIMIT))
        return 0;
    if (!c->seen_possible)
        return 1;
    if (!parke_uv_inside(c->tex[0], p->u, p->v, PARKE_TEX_FRAC - pass, m))
        return 0;
    return c->all_seen ||
           parke_range_inside(p->zk, PARKE_DEPTH_FRAC - pass, m, INT32_MIN, INT32_MAX);
}

/* Settle the depth-map test for every pixel of a triangle that takes
 * texture, when the keyframe's slack (parke_render_seen_slack) exceeds the
 * planes' error.  The exact plane is, at a pixel centre inside the
 * triangle, between its vertex values; A(x, y) differs from it by less than
 * ((W + H) >> (sub + 1)) + 2 units of 2^-f (W, H: the triangle's extent in
 * sub-pixel units; each gradient is within 1/2 of the exact one, the base
 * within 1/2; docs/renderer.md §4).  So K (luma A_zk, sub 4; chroma 2 A_zk,
 * sub 5) is off by less than M = ((W + H) >> 5) + 4 in Q17, and u, v by
 * less than M units of 2^-16 (luma) or 2^-15 (chroma) texels: with
 * M < 2^15, less than one texel, which the slack box's margin covers.  A
 * clamped gradient of u, v or zk breaks the bound: then every pixel is
 * tested.  Decided before any of those gradients is computed, so that a
 * settled triangle computes only the ones it uses. */
static void seen_mode(ParkeHeadSpan *c, const int64_t slack[2], const ParkeRasterTri *t,
                      const int32_t u[3], const int32_t v[3], const int32_t zk[3])
{
    const int32_t *b = t->box;
    int64_t m = ((((int64_t)b[1] - b[0]) + ((int64_t)b[3] - b[2])) >> 5) + 4;
    if (m >= 32768 || (slack[0] < m && slack[1] <= m))
        return;
    if (!grad_small(t, u, PARKE_TEX_FRAC) || !grad_small(t, v, PARKE_TEX_FRAC) ||
        !grad_small(t, zk, PARKE_DEPTH_FRAC)) {
        /* near the clamp: the exact gradients decide */
        int64_t g[2];
        const int32_t *a[3] = { u, v, zk };
        for (int i = 0; i < 3; i++) {
            parke_plane_grad(t, a[i], i < 2 ? PARKE_TEX_FRAC : PARKE_DEPTH_FRAC, &g[0], &g[1]);
            for (int k = 0; k < 2; k++)
                if (g[k] <= -PARKE_PLANE_MAX_GRAD || g[k] >= PARKE_PLANE_MAX_GRAD)
                    return;
        }
    }
    if (slack[0] >= m)
        c->all_seen = 1;
    else
        c->seen_possible = 0;
}

void parke_render_head_tri(ParkeRenderer *r, uint32_t t, ParkePicture *out, const int clip[4],
                           int chroma)
{
    if (r->patch_on && r->patch_tri[t]) {
        parke_render_patch_tri(r, t, out, clip, chroma);   /* render_patch.c */
        return;
    }
    const ParkeTriangle *tri = &r->model->tris[t];
    const ParkeScreenVertex *a = &r->cur[tri->v[0]], *b = &r->cur[tri->v[1]], *d = &r->cur[tri->v[2]];
    /* back-facing (about a third of the head's triangles): culled before the
     * gathering and the set-up, which would give the same area2 <= 0
     * (|coordinates| <= PARKE_SCREEN_LIMIT, so the products fit) */
    if (((int64_t)b->x - a->x) * ((int64_t)d->y - a->y) -
            ((int64_t)d->x - a->x) * ((int64_t)b->y - a->y) <= 0)
        return;
    int32_t x[3], y[3], z[3], u[3], v[3], zk[3];
    for (int k = 0; k < 3; k++) {
        const ParkeScreenVertex *c = &r->cur[tri->v[k]], *kv = &r->key[tri->v[k]];
        x[k] = c->x, y[k] = c->y, z[k] = c->z;
        u[k] = kv->x, v[k] = kv->y, zk[k] = kv->z;
    }
    ParkeRasterTri rt[2];
    int vis[2];
    vis[0] = parke_raster_setup_clip(&rt[0], x, y, PARKE_SUBPIXEL_FRAC, clip[0], clip[1], clip[2],
                                     clip[3]);
    if (rt[0].area2 <= 0)
        return;                          /* back-facing or degenerate */
    /* the chroma edges from the luma ones when those were set up */
    vis[1] = chroma && (vis[0] ? parke_raster_setup_finer(&rt[1], &rt[0], 0, 0, r->cw, r->ch)
                               : parke_raster_setup(&rt[1], x, y, PARKE_SUBPIXEL_FRAC + 1, r->cw,
                                                    r->ch));
    if (!vis[0] && !vis[1])
        return;                          /* no pixel centre inside */
    ParkeHeadSpan c;
    int64_t g[4][2] = { { 0 } };
    c.seen_possible = r->key_front[t] && !stretched(u, v, rt[0].area2, r->s.stretch_limit,
                                                        r->key_scale, r->cur_scale);
    c.all_seen = 0;
    if (c.seen_possible && !r->no_seen_slack)
        seen_mode(&c, r->seen_slack + 2 * t, &rt[0], u, v, zk);
    /* only the planes the kernels read: u, v where the texture is sampled,
     * zk where the depth-map test is not settled (the others stay 0) */
    parke_plane_grad(&rt[0], z, PARKE_DEPTH_FRAC, &g[0][0], &g[0][1]);
    if (c.seen_possible) {
        parke_plane_grad(&rt[0], u, PARKE_TEX_FRAC, &g[1][0], &g[1][1]);
        parke_plane_grad(&rt[0], v, PARKE_TEX_FRAC, &g[2][0], &g[2][1]);
    }
    if (c.seen_possible && !c.all_seen)
        parke_plane_grad(&rt[0], zk, PARKE_DEPTH_FRAC, &g[3][0], &g[3][1]);
    int need_uv = c.seen_possible, need_zk = c.seen_possible && !c.all_seen;
    PlainTest plain;
    plain_test(&plain, (const int64_t(*)[2])g, z, u, v, zk);
    c.corner_fill = &r->corner_fill[9 * t];
    c.dmax = r->dmax;
    c.dstride = r->w + 2;
    c.dw = r->w;
    c.dh = r->h;
    c.tol = 2 * (int64_t)r->s.depth_tolerance;
    for (int pass = 0; pass < 2; pass++) {
        if (!vis[pass])
            continue;
        ParkeRasterTri *pt = &rt[pass];
        /* chroma: one more sub-pixel bit and one less fraction bit, so the
         * gradients are the same numbers */
        parke_plane_base(&c.z, pt, z[0], PARKE_DEPTH_FRAC - pass, g[0][0], g[0][1]);
        c.u = c.v = c.zk = (ParkePlane){ 0, 0, 0 };
        if (need_uv) {
            parke_plane_base(&c.u, pt, u[0], PARKE_TEX_FRAC - pass, g[1][0], g[1][1]);
            parke_plane_base(&c.v, pt, v[0], PARKE_TEX_FRAC - pass, g[2][0], g[2][1]);
        }
        if (need_zk)
            parke_plane_base(&c.zk, pt, zk[0], PARKE_DEPTH_FRAC - pass, g[3][0], g[3][1]);
        c.tri = pt;
        c.row0 = pt->row0;
        c.nrows = pt->row1 - pt->row0;
        int32_t *xs = pass ? r->spans + 2 * r->h : r->spans, *xe = xs + (pass ? r->ch : r->h);
        parke_raster_spans(pt, xs, xe);
        c.xs = xs;
        c.xe = xe;
        c.fill_ready = 0;
        c.chroma = pass;
        c.dst[0] = out->data[pass];
        c.dst[1] = out->data[2];
        c.dst_stride = out->stride[pass];
        c.zbuf = pass ? r->zbuf_c : r->zbuf;
        c.zstride = pass ? r->cw : r->w;
        c.tex[0] = &r->tex[pass];
        c.tex[1] = &r->tex[2];
        c.plain = !r->no_plain && pass_plain(&plain, &c, pt, pass);
        (pass ? r->dsp.head_chroma : r->dsp.head_luma)(&c);
    }
}

void parke_render_head_draw(ParkeRenderer *r, ParkePicture *out)
{
    const ParkeModel *m = r->model;
    int all[4] = { 0, 0, r->w, r->h };
    clear_zbuf(r->zbuf, r->w, r->h, r->cur, m->nverts, PARKE_SUBPIXEL_FRAC, r->head_box);
    clear_zbuf(r->zbuf_c, r->cw, r->ch, r->cur, m->nverts, PARKE_SUBPIXEL_FRAC + 1, r->head_box_c);
    for (uint32_t t = 0; t < m->ntris; t++)
        parke_render_head_tri(r, t, out, all, 1);
}

int parke_renderer_head_mask(const ParkeRenderer *r, uint8_t *mask, ptrdiff_t stride)
{
    if (!r || !mask || !r->have_key || !r->drawn || stride < r->w)
        return PARKE_ERR(EINVAL);
    const int *b = r->head_box;
    for (int y = 0; y < r->h; y++)
        for (int x = 0; x < r->w; x++)
            mask[y * stride + x] = r->s.draw_head && x >= b[0] && x <= b[2] && y >= b[1] &&
                                   y <= b[3] && r->zbuf[y * r->w + x] != INT32_MAX;
    return 0;
}
