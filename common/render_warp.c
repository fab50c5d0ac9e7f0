/*
 * Rubber-sheet warp of the background (thesis ch. 2, docs/renderer.md §8):
 * control points on the frame border (fixed), a ring that follows the head
 * (its neck part keeps the keyframe's rotation) and an outer ring that moves
 * by half, triangulated once at the keyframe.  In body mode (§8.5) a row of
 * body points, the bottom edge and the neck follow a body motion, bent along
 * x by the body knots' offsets.
 */
#include <stdlib.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "delaunay.h"
#include "render_internal.h"

static int32_t clampi(int64_t v, int64_t lo, int64_t hi)
{
    return (int32_t)(v < lo ? lo : v > hi ? hi : v);
}

static int border_points(const ParkeRenderer *r, int32_t *p)
{
    int nx = r->s.border_nx, ny = r->s.border_ny, n = 0;
    int64_t W = 16 * (int64_t)r->w, H = 16 * (int64_t)r->h;
    for (int e = 0; e < 2; e++)
        for (int i = 0; i <= nx; i++) {
            p[2 * n] = (int32_t)(i * W / nx);
            p[2 * n + 1] = (int32_t)(e ? H : 0);
            n++;
        }
    for (int e = 0; e < 2; e++)
        for (int j = 1; j < ny; j++) {
            p[2 * n] = (int32_t)(e ? W : 0);
            p[2 * n + 1] = (int32_t)(j * H / ny);
            n++;
        }
    return n;
}

/* Ring vertices below this model y (Q16 mm, y down from the ear canals; the
 * built-in model's chin is near 100 mm) are the neck: the body they sit on
 * does not turn with the head, so they keep the keyframe's rotation, fully at
 * the ring's lowest vertex (docs/renderer.md §8.1). */
#define NECK_TOP (100 * 65536)

typedef struct RingBase {
    const ParkeModel *m;
    const ParkeScreenVertex *sv, *key;
    int64_t cx, cy, kx, ky;       /* centroids of sv's and key's ring points */
    int64_t sc, sk;               /* pose scale of the frame and the keyframe */
    int64_t ymax;                 /* lowest ring vertex, model y */
    int neck;                     /* 0 at the keyframe: the ring points as they are */
} RingBase;

static void centroid(const ParkeModel *m, const ParkeScreenVertex *sv, int64_t *cx, int64_t *cy)
{
    int64_t sx = 0, sy = 0;
    for (uint32_t k = 0; k < m->nring; k++) {
        sx += sv[m->ring[k]].x;
        sy += sv[m->ring[k]].y;
    }
    *cx = parke_round_div(sx, m->nring);
    *cy = parke_round_div(sy, m->nring);
}

/* Ring point k: the head's, or for the neck a blend of it with the keyframe's
 * ring point moved with the ring's centroid and scaled with the pose. */
static void ring_point(const RingBase *b, int k, int64_t *x, int64_t *y)
{
    const ParkeScreenVertex *p = &b->sv[b->m->ring[k]];
    int64_t vy = b->m->verts[b->m->ring[k]].y;
    *x = p->x;
    *y = p->y;
    if (!b->neck || vy <= NECK_TOP)
        return;
    const ParkeScreenVertex *q = &b->key[b->m->ring[k]];
    int64_t w = parke_round_div((b->ymax - vy) * 65536, b->ymax - NECK_TOP);
    int64_t bx = b->cx + parke_round_div((q->x - b->kx) * b->sc, b->sk);
    int64_t by = b->cy + parke_round_div((q->y - b->ky) * b->sc, b->sk);
    *x = bx + parke_rshift_round((*x - bx) * w, 16);
    *y = by + parke_rshift_round((*y - by) * w, 16);
}

static void ring_base(const ParkeRenderer *r, const ParkeScreenVertex *sv, int key, RingBase *b)
{
    const ParkeModel *m = r->model;
    b->m = m;
    b->sv = sv;
    b->key = r->key;
    b->neck = !key && !r->s.body;   /* body mode: the neck is in sv already */
    b->sc = r->cur_scale;
    b->sk = r->key_scale;
    b->ymax = m->verts[m->ring[0]].y;
    for (uint32_t k = 1; k < m->nring; k++)
        if (m->verts[m->ring[k]].y > b->ymax)
            b->ymax = m->verts[m->ring[k]].y;
    centroid(m, sv, &b->cx, &b->cy);
    centroid(m, r->key, &b->kx, &b->ky);
}

/* The body motion of a keyframe position (Q4) on one axis: scaled about the
 * picture's bottom centre, then translated. */
static int64_t body_map(const ParkeRenderer *r, int64_t v, int axis)
{
    int64_t a = axis ? 16 * (int64_t)r->h : 8 * (int64_t)r->w;
    return a + parke_rshift_round((v - a) * r->body_s, 16) + r->body_d[axis];
}

/* The knots' offset (Q4) at keyframe column x (Q4) on one axis: linear
 * between the knots at j W / (n - 1), constant beyond the first and last. */
static int64_t knot_offset(const ParkeRenderer *r, int64_t x, int axis)
{
    int n = r->nknots;
    if (!n)
        return 0;
    int64_t W = 16 * (int64_t)r->w;
    if (x <= 0)
        return r->knot_d[0][axis];
    if (x >= W)
        return r->knot_d[n - 1][axis];
    int j = (int)(x * (n - 1) / W);      /* x_j <= x <= x_{j+1} */
    int64_t x0 = j * W / (n - 1), x1 = (j + 1) * W / (n - 1);
    int64_t a = r->knot_d[j][axis], b = r->knot_d[j + 1][axis];
    return a + parke_round_div((x - x0) * (b - a), x1 - x0);
}

/* The body's map of keyframe point (x, y) with the knots' offset at x. */
static int64_t body_knot_map(const ParkeRenderer *r, int64_t x, int64_t y, int axis)
{
    return body_map(r, axis ? y : x, axis) + knot_offset(r, x, axis);
}

/* Body mode, in a frame: the bottom edge's inner points slide along it (the
 * map is increasing, so they keep their order; the corners stay), the body
 * points move with the body. */
static void body_points_move(const ParkeRenderer *r, int32_t *pts)
{
    int nx = r->s.border_nx;
    int64_t W = 16 * (int64_t)r->w, lim = PARKE_SCREEN_LIMIT;
    for (int i = nx + 2; i < 2 * nx + 1; i++)
        pts[2 * i] = clampi(body_knot_map(r, r->wkey[2 * i], 0, 0), 16, W - 16);
    for (int k = r->nwarp - r->nbody; k < r->nwarp; k++) {
        const int32_t *p = r->wkey + 2 * k;
        pts[2 * k] = clampi(body_knot_map(r, p[0], p[1], 0), -lim, lim);
        pts[2 * k + 1] = clampi(body_knot_map(r, p[0], p[1], 1), -lim, lim);
    }
}

/* Ring points from projected vertices sv: inner ring scaled about the ring
 * centroid by ring_scale, outer ring by outer_scale and clamped to the frame.
 * key = 1: keyframe positions; 0: current (the outer ring moves by half). */
void parke_render_warp_points(const ParkeRenderer *r, const ParkeScreenVertex *sv, int key,
                              int32_t *pts)
{
    int n = (int)r->model->nring;
    int32_t *in = pts + 2 * r->nborder, *out = in + 2 * n;
    if (!key && r->s.body)
        body_points_move(r, pts);
    if (!n)
        return;
    RingBase b;
    ring_base(r, sv, key, &b);
    int64_t sx = 0, sy = 0, x, y;
    for (int k = 0; k < n; k++) {
        ring_point(&b, k, &x, &y);
        sx += x;
        sy += y;
    }
    int64_t cx = parke_round_div(sx, n), cy = parke_round_div(sy, n);
    int64_t lim = PARKE_SCREEN_LIMIT, W = 16 * (int64_t)r->w, H = 16 * (int64_t)r->h;
    for (int k = 0; k < n; k++) {
        ring_point(&b, k, &x, &y);
        int64_t dx = x - cx, dy = y - cy;
        in[2 * k] = clampi(cx + parke_rshift_round(dx * r->s.ring_scale, 16), -lim, lim);
        in[2 * k + 1] = clampi(cy + parke_rshift_round(dy * r->s.ring_scale, 16), -lim, lim);
        int64_t ox = clampi(cx + parke_rshift_round(dx * r->s.outer_scale, 16), 0, W);
        int64_t oy = clampi(cy + parke_rshift_round(dy * r->s.outer_scale, 16), 0, H);
        if (!key) {
            const int32_t *o = r->wkey + 2 * (r->nborder + n + k);
            ox = o[0] + parke_rshift_round(ox - o[0], 1);
            oy = o[1] + parke_rshift_round(oy - o[1], 1);
            int64_t vy = r->model->verts[r->model->ring[k]].y;
            if (r->s.body && vy > NECK_TOP) {
                /* below the chin the outer ring goes over to the body's motion */
                int64_t w = parke_round_div((b.ymax - vy) * 65536, b.ymax - NECK_TOP);
                int64_t mx = body_knot_map(r, o[0], o[1], 0), my = body_knot_map(r, o[0], o[1], 1);
                ox = clampi(mx + parke_rshift_round((ox - mx) * w, 16), 0, W);
                oy = clampi(my + parke_rshift_round((oy - my) * w, 16), 0, H);
            }
        }
        out[2 * k] = (int32_t)ox;
        out[2 * k + 1] = (int32_t)oy;
    }
}

/* Is (x, y) inside the polygon of the n points p (crossing number, exact)? */
static int inside_polygon(const int32_t *p, int n, int64_t x, int64_t y)
{
    int in = 0;
    for (int i = 0, j = n - 1; i < n; j = i++) {
        int64_t ax = p[2 * j], ay = p[2 * j + 1], bx = p[2 * i], by = p[2 * i + 1];
        if ((ay > y) == (by > y))
            continue;
        /* x left of the edge's crossing of row y */
        int64_t l = (x - ax) * (by - ay), rr = (bx - ax) * (y - ay);
        if (by > ay ? l < rr : l > rr)
            in ^= 1;
    }
    return in;
}

/* Body mode, at the keyframe: a row of points at 220/256 of the way from the
 * ring's centroid down to the bottom edge, at the bottom edge's columns,
 * except those inside the outer ring (the shoulders, where a torso moves). */
static int body_points_key(const ParkeRenderer *r, int32_t *p)
{
    int nx = r->s.border_nx, nr = (int)r->model->nring, n = 0;
    if (!r->s.body || !nr)
        return 0;
    int64_t cx, cy, W = 16 * (int64_t)r->w, H = 16 * (int64_t)r->h;
    centroid(r->model, r->key, &cx, &cy);
    int64_t y = cy + parke_rshift_round((H - cy) * 220, 8);
    const int32_t *outer = r->wkey + 2 * (r->nborder + nr);
    for (int i = 1; i < nx; i++) {
        int64_t x = i * W / nx;
        if (inside_polygon(outer, nr, x, y))
            continue;
        p[2 * n] = (int32_t)x;
        p[2 * n + 1] = (int32_t)y;
        n++;
    }
    return n;
}

int parke_render_warp_setup(ParkeRenderer *r)
{
    int nb = 2 * (r->s.border_nx + 1) + 2 * (r->s.border_ny - 1);
    int n = nb + 2 * (int)r->model->nring, nmax = n + (r->s.body ? r->s.border_nx - 1 : 0);
    if (nmax > 65536)
        return PARKE_ERR_LIMIT;
    r->nborder = nb;
    r->nwarp = n;
    r->nbody = 0;
    r->wkey = malloc((size_t)nmax * 2 * sizeof(int32_t));
    r->wcur = malloc((size_t)nmax * 2 * sizeof(int32_t));
    r->wtri = malloc((size_t)nmax * 2 * 3 * sizeof(uint16_t));
    if (!r->wkey || !r->wcur || !r->wtri)
        return PARKE_ERR(ENOMEM);
    border_points(r, r->wkey);
    parke_render_warp_points(r, r->key, 1, r->wkey);
    r->nbody = body_points_key(r, r->wkey + 2 * n);
    r->nwarp = n += r->nbody;
    memcpy(r->wcur, r->wkey, (size_t)n * 2 * sizeof(int32_t));
    int nt = parke_delaunay(r->wkey, n, r->wtri, 2 * n);
    if (nt < 0)
        return nt;
    r->nwtri = nt;
    return 0;
}

/* Body mode: the §8.1 neck rule on every head vertex below the chin, the
 * neck's base carried by the body's motion of the ring's centroid and the
 * neck offset, so that the head's own neck and collar stay on the body
 * (docs/renderer.md §8.5). */
void parke_render_body_neck(ParkeRenderer *r)
{
    const ParkeModel *m = r->model;
    if (!m->nring)
        return;
    RingBase b;
    ring_base(r, r->cur, 0, &b);
    if (b.ymax <= NECK_TOP)
        return;
    /* the base's motion: the body's at the centroid, plus the neck's own offset */
    int64_t tx = body_map(r, b.kx, 0) - b.kx + r->neck_d[0];
    int64_t ty = body_map(r, b.ky, 1) - b.ky + r->neck_d[1];
    for (uint32_t v = 0; v < m->nverts; v++) {
        int64_t vy = m->verts[v].y;
        if (vy <= NECK_TOP)
            continue;
        int64_t w = vy >= b.ymax ? 0 : parke_round_div((b.ymax - vy) * 65536, b.ymax - NECK_TOP);
        const ParkeScreenVertex *q = &r->key[v];
        ParkeScreenVertex *p = &r->cur[v];
        int64_t bx = b.cx + parke_round_div((q->x - b.kx) * b.sc, b.sk) + tx +
                     knot_offset(r, q->x, 0);
        int64_t by = b.cy + parke_round_div((q->y - b.ky) * b.sc, b.sk) + ty +
                     knot_offset(r, q->x, 1);
        p->x = clampi(bx + parke_rshift_round((p->x - bx) * w, 16), -PARKE_SCREEN_LIMIT,
                      PARKE_SCREEN_LIMIT);
        p->y = clampi(by + parke_rshift_round((p->y - by) * w, 16), -PARKE_SCREEN_LIMIT,
                      PARKE_SCREEN_LIMIT);
    }
}

/* The first x in [x, e) whose z-buffer entry is (covered = 1) or is not
 * (covered = 0) drawn by the head; e when there is none.  The head's box
 * is mostly long runs of either, so four entries are compared at a time. */
static inline int zbuf_run_end(const int32_t *zb, int x, int e, int covered)
{
#if defined(__SSE2__)
    const __m128i empty = _mm_set1_epi32(INT32_MAX);
    for (; x + 4 <= e; x += 4) {
        __m128i q = _mm_cmpeq_epi32(_mm_loadu_si128((const __m128i *)(zb + x)), empty);
        int m = _mm_movemask_ps(_mm_castsi128_ps(q));   /* bit set: not drawn */
        int hit = covered ? ~m & 15 : m;
        if (hit)
            return x + __builtin_ctz((unsigned)hit);
    }
#endif
    for (; x < e; x++)
        if ((zb[x] != INT32_MAX) == covered)
            return x;
    return e;
}

/* The warp kernel on the pixels of [x0, x1) the head did not draw.  Inside
 * the head's box the covered pixels are skipped run by run.  Inlined into
 * the span loops (parke_raster_draw_spans): one call per row saved. */
static inline __attribute__((always_inline)) void warp_span_around_head(void *vc, int y, int x0,
                                                                        int x1)
{
    ParkeWarpSpan *c = vc;
    const int *b = c->box;
    if (!c->zbuf || y < b[1] || y > b[3] || x1 <= b[0] || x0 > b[2]) {
        c->kernel(vc, y, x0, x1);
        return;
    }
    const int32_t *zb = c->zbuf + y * c->zstride;
    int x = x0 > b[0] ? x0 : b[0], e = x1 < b[2] + 1 ? x1 : b[2] + 1, start = x0;
    while (x < e) {
        x = zbuf_run_end(zb, x, e, 1);
        if (x == e)
            break;
        if (start < x)
            c->kernel(vc, y, start, x);
        x = start = zbuf_run_end(zb, x, e, 0);
    }
    if (start < x1)
        c->kernel(vc, y, start, x1);
}

/* One warp triangle; clip NULL: luma and chroma over the picture, else the
 * luma inside clip alone (columns [clip[0], clip[2]), rows [clip[1],
 * clip[3])), where the z-buffer is the box draw's. */
static void warp_tri(ParkeRenderer *r, const uint16_t *t, ParkePicture *out, const int *clip)
{
    int32_t x[3], y[3], u[3], v[3];
    for (int k = 0; k < 3; k++) {
        x[k] = r->wcur[2 * t[k]];
        y[k] = r->wcur[2 * t[k] + 1];
        u[k] = r->wkey[2 * t[k]];
        v[k] = r->wkey[2 * t[k] + 1];
    }
    ParkeRasterTri rt, rc;
    ParkeWarpSpan c;
    int64_t gux, guy, gvx, gvy;
    /* the outermost band rows and columns stay the keyframe's */
    int b = r->s.border_band, bc = (b + 1) / 2;
    int c0 = b, c1 = b, c2 = r->w - b, c3 = r->h - b;
    if (clip) {
        c0 = clip[0] > c0 ? clip[0] : c0;
        c1 = clip[1] > c1 ? clip[1] : c1;
        c2 = clip[2] < c2 ? clip[2] : c2;
        c3 = clip[3] < c3 ? clip[3] : c3;
        if (c0 >= c2 || c1 >= c3)
            return;
    }
    int luma = parke_raster_setup_clip(&rt, x, y, PARKE_SUBPIXEL_FRAC, c0, c1, c2, c3);
    if (rt.area2 <= 0)
        return;          /* folded over (or degenerate): not drawn */
    int chroma = clip ? 0
                 : luma ? parke_raster_setup_finer(&rc, &rt, bc, bc, r->cw - bc, r->ch - bc)
                        : parke_raster_setup_clip(&rc, x, y, PARKE_SUBPIXEL_FRAC + 1, bc, bc,
                                                  r->cw - bc, r->ch - bc);
    if (!luma && !chroma)
        return;
    /* the chroma planes (sub 5, frac 11) have the same gradients */
    parke_plane_grad(&rt, u, PARKE_TEX_FRAC, &gux, &guy);
    parke_plane_grad(&rt, v, PARKE_TEX_FRAC, &gvx, &gvy);
    int head = r->s.draw_head;
    /* the box draw's head drew (and its z-buffer holds) the clip alone */
    const int lbox[4] = { c0, c1, c2 - 1, c3 - 1 };
    c.kernel = r->dsp.warp_span;
    /* every pixel samples inside the texture: no span needs the test */
    int64_t ur[2], vr[2];
    parke_vertex_range(u, ur);
    parke_vertex_range(v, vr);
    int grads = !parke_grad_clamped(gux, guy) && !parke_grad_clamped(gvx, gvy);
    if (luma) {
        parke_plane_base(&c.u, &rt, u[0], PARKE_TEX_FRAC, gux, guy);
        parke_plane_base(&c.v, &rt, v[0], PARKE_TEX_FRAC, gvx, gvy);
        c.nplanes = 1;
        c.dst[0] = out->data[0];
        c.dst_stride = out->stride[0];
        c.tex[0] = &r->tex[0];
        c.zbuf = head ? r->zbuf : NULL;
        c.zstride = r->w;
        c.box = clip ? lbox : r->head_box;
        c.inside = (grads && parke_uv_inside(c.tex[0], ur, vr, PARKE_TEX_FRAC,
                                             parke_plane_error(&rt))) ||
                   parke_box_uv_inside(c.tex[0], &c.u, &c.v, &rt);
        parke_raster_spans(&rt, r->spans, r->spans + r->h);
        parke_raster_draw_spans(rt.row0, rt.row1 - rt.row0, r->spans, r->spans + r->h,
                                warp_span_around_head, &c);
    }
    if (chroma) {
        parke_plane_base(&c.u, &rc, u[0], PARKE_TEX_FRAC - 1, gux, guy);
        parke_plane_base(&c.v, &rc, v[0], PARKE_TEX_FRAC - 1, gvx, gvy);
        c.nplanes = 2;
        c.dst[0] = out->data[1];
        c.dst[1] = out->data[2];
        c.dst_stride = out->stride[1];
        c.tex[0] = &r->tex[1];
        c.tex[1] = &r->tex[2];
        c.zbuf = head ? r->zbuf_c : NULL;
        c.zstride = r->cw;
        c.box = r->head_box_c;
        c.inside = (grads && parke_uv_inside(c.tex[0], ur, vr, PARKE_TEX_FRAC - 1,
                                             parke_plane_error(&rc))) ||
                   parke_box_uv_inside(c.tex[0], &c.u, &c.v, &rc);
        parke_raster_spans(&rc, r->spans, r->spans + r->ch);
        parke_raster_draw_spans(rc.row0, rc.row1 - rc.row0, r->spans, r->spans + r->ch,
                                warp_span_around_head, &c);
    }
}

/* The sides of clip (bit 0 left, 1 right, 2 above, 3 below) warp point p
 * (Q4) is beyond, as render_region.c's outside_sides. */
static int point_sides(const int32_t *p, const int *clip)
{
    int32_t one = 1 << PARKE_SUBPIXEL_FRAC;
    return (p[0] < clip[0] * one) | (p[0] >= clip[2] * one) << 1 | (p[1] < clip[1] * one) << 2 |
           (p[1] >= clip[3] * one) << 3;
}

void parke_render_warp_draw(ParkeRenderer *r, ParkePicture *out, const int *clip)
{
    parke_render_warp_points(r, r->cur, 0, r->wcur);
    for (int t = 0; t < r->nwtri; t++) {
        const uint16_t *tri = &r->wtri[3 * t];
        /* a triangle at its keyframe place maps the keyframe onto itself,
         * which is already in out */
        if (!memcmp(&r->wcur[2 * tri[0]], &r->wkey[2 * tri[0]], 8) &&
            !memcmp(&r->wcur[2 * tri[1]], &r->wkey[2 * tri[1]], 8) &&
            !memcmp(&r->wcur[2 * tri[2]], &r->wkey[2 * tri[2]], 8))
            continue;
        if (clip && (point_sides(&r->wcur[2 * tri[0]], clip) & point_sides(&r->wcur[2 * tri[1]], clip) &
                     point_sides(&r->wcur[2 * tri[2]], clip)))
            continue;    /* all three beyond one side: nothing of it in the box */
        warp_tri(r, tri, out, clip);
    }
}

