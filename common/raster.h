/*
 * Exact integer scan conversion of triangles (docs/renderer.md §4).
 *
 * Vertices are in sub-pixel units of 2^sub per pixel; pixel (x, y) is
 * sampled at its centre (2^sub x + 2^(sub-1), 2^sub y + 2^(sub-1)).  A
 * pixel is inside when every edge function is positive, or zero on a top or
 * left edge, so triangles sharing an edge never both draw, nor both miss, a
 * pixel on it.  Only triangles of positive doubled area (clockwise on a
 * y-down screen) are drawn.
 */
#ifndef PARKE_RASTER_H
#define PARKE_RASTER_H

#include <stdint.h>

#include "fixed.h"

#define PARKE_RASTER_MAX_COORD (1 << 20)   /* |x|, |y| in sub-pixel units */
#define PARKE_PLANE_MAX_GRAD ((int64_t)1 << 40)

/* One edge as an exact DDA of the span bound ceil(n / d), stepped per row. */
typedef struct ParkeRasterEdge {
    int64_t q, r;        /* bound = q, r = remainder in [0, d) */
    int64_t qs, rs, d;   /* per-row step of the quotient and remainder */
} ParkeRasterEdge;

typedef struct ParkeRasterTri {
    int32_t x[3], y[3];
    int sub;
    int64_t area2;       /* doubled signed area, sub-pixel units squared */
    int row0, row1;      /* rows [row0, row1) after clipping */
    int cx0, cx1;        /* clip columns [cx0, cx1) */
    int nleft, nedges;   /* e[0, nleft): lower bounds (x >= q); the rest upper (x < q) */
    ParkeRasterEdge e[3];
} ParkeRasterTri;

/* An affine attribute: value at pixel (x, y) = base + gx * x + gy * y. */
typedef struct ParkePlane {
    int64_t base, gx, gy;
} ParkePlane;

/* Called for each non-empty span [x0, x1) of row y, rows top to bottom. */
typedef void (*ParkeSpanFn)(void *ctx, int y, int x0, int x1);

/*
 * Set up triangle (x[i], y[i]) for scanning into a w x h pixel grid.
 * Returns 1 if some pixel may be drawn, 0 if nothing is (area <= 0, no row
 * or column inside the grid); coordinates past PARKE_RASTER_MAX_COORD give 0
 * with area2 = 0.  When it returns 0 with area2 > 0 (clipped away), the
 * plane functions may still be used on t.
 */
int parke_raster_setup(ParkeRasterTri *t, const int32_t x[3], const int32_t y[3],
                       int sub, int w, int h);
/* The same, clipped to columns [cx0, cx1) and rows [cy0, cy1). */
int parke_raster_setup_clip(ParkeRasterTri *t, const int32_t x[3], const int32_t y[3],
                            int sub, int cx0, int cy0, int cx1, int cy1);
/* parke_raster_setup_clip of the same vertices with one more sub-pixel bit
 * (chroma after luma), from c, which a parke_raster_setup* call that
 * returned 1 set up: the per-row steps are c's (the division by dy is
 * shared), only each edge's start is computed. */
int parke_raster_setup_finer(ParkeRasterTri *t, const ParkeRasterTri *c, int cx0, int cy0, int cx1,
                             int cy1);
/* Call fn for every span of a triangle set up by parke_raster_setup. */
void parke_raster_scan(ParkeRasterTri *t, ParkeSpanFn fn, void *ctx);

/* The bound of the current row, then one row down (without a branch on
 * the remainder's carry). */
static inline int64_t parke_edge_step(ParkeRasterEdge *e)
{
    int64_t q = e->q, r = e->r + e->rs, carry = r >= e->d;
    e->q = q + e->qs + carry;
    e->r = r - (e->d & -carry);
    return q;
}

/* The rows of t with nl lower and nr upper bounds in the locals e (which the
 * span function's stores cannot alias, so they stay in registers). */
static inline __attribute__((always_inline)) void
parke_raster_rows(const ParkeRasterTri *t, ParkeRasterEdge *e, const int nl, const int nr,
                  ParkeSpanFn fn, void *ctx)
{
    for (int row = t->row0; row < t->row1; row++) {
        int64_t xs = t->cx0, xe = t->cx1;
        for (int i = 0; i < nl; i++) {
            int64_t q = parke_edge_step(&e[i]);
            xs = q > xs ? q : xs;
        }
        for (int i = nl; i < nl + nr; i++) {
            int64_t q = parke_edge_step(&e[i]);
            xe = q < xe ? q : xe;
        }
        if (xs < xe)
            fn(ctx, row, (int)xs, (int)xe);
    }
}

/* parke_raster_scan for a hot caller: with fn a constant the compiler
 * inlines the span function into the row loop (t itself is not advanced).
 * always_inline: without it GCC -O2 emits one shared copy that calls fn
 * through the pointer on every row. */
static inline __attribute__((always_inline)) void
parke_raster_scan_inline(const ParkeRasterTri *t, ParkeSpanFn fn, void *ctx)
{
    ParkeRasterEdge e[3];
    int nl = t->nleft, nr = t->nedges - t->nleft;
    for (int i = 0; i < 3; i++)
        e[i] = t->e[i < t->nedges ? i : 0];
    /* a triangle drawn (area > 0) has at most one horizontal edge and at
     * least one edge going up and one going down: (1, 1), (1, 2), (2, 1) */
    if (nl == 1 && nr == 1)
        parke_raster_rows(t, e, 1, 1, fn, ctx);
    else if (nl == 1)
        parke_raster_rows(t, e, 1, 2, fn, ctx);
    else
        parke_raster_rows(t, e, 2, 1, fn, ctx);
}

/* Gradients of attribute values a[3] (at the vertices) per pixel, in units of
 * 2^-frac: g = round_div(N << (sub + frac), area2), clamped to
 * +-PARKE_PLANE_MAX_GRAD.  |a| <= 2^28, sub + frac <= 20. */
static inline void parke_plane_grad(const ParkeRasterTri *t, const int32_t a[3], int frac,
                                    int64_t *gx, int64_t *gy)
{
    int64_t da1 = (int64_t)a[1] - a[0], da2 = (int64_t)a[2] - a[0];
    int64_t dx1 = (int64_t)t->x[1] - t->x[0], dx2 = (int64_t)t->x[2] - t->x[0];
    int64_t dy1 = (int64_t)t->y[1] - t->y[0], dy2 = (int64_t)t->y[2] - t->y[0];
    int s = t->sub + frac;
    int64_t nx = da1 * dy2 - da2 * dy1, ny = da2 * dx1 - da1 * dx2;
    int64_t lim = PARKE_PLANE_MAX_GRAD;
    int64_t g = parke_round_div(nx * ((int64_t)1 << s), t->area2);
    *gx = g < -lim ? -lim : g > lim ? lim : g;
    g = parke_round_div(ny * ((int64_t)1 << s), t->area2);
    *gy = g < -lim ? -lim : g > lim ? lim : g;
}

/* The plane through a[0] at vertex 0 with the given gradients. */
static inline void parke_plane_base(ParkePlane *p, const ParkeRasterTri *t, int32_t a0, int frac,
                                    int64_t gx, int64_t gy)
{
    int64_t h = (int64_t)1 << (t->sub - 1);
    p->gx = gx;
    p->gy = gy;
    p->base = (int64_t)a0 * ((int64_t)1 << frac) -
              parke_rshift_round(gx * (t->x[0] - h) + gy * (t->y[0] - h), t->sub);
}

/* Both of the above. */
void parke_plane_init(ParkePlane *p, const ParkeRasterTri *t, const int32_t a[3], int frac);

static inline int64_t parke_plane_at(const ParkePlane *p, int x, int y)
{
    return p->base + p->gx * x + p->gy * y;
}

#endif
