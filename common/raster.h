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
    int64_t q, r;        /* bound = q; r = its remainder less d, in [-d, 0) */
    int64_t qs, rs, d;   /* per-row step of the quotient and remainder */
} ParkeRasterEdge;

/* The triangle split at its middle vertex (in y): rows [row0, rmid) lie
 * between e[0] (the edge joining the top and the bottom vertex) and e[1],
 * rows [rmid, row1) between e[0] and e[2] (raster.c says why no third edge
 * bounds them).  Each edge is started at the first row it bounds; one that
 * bounds none is not set up (d = 0). */
typedef struct ParkeRasterTri {
    int32_t x[3], y[3];
    int sub;
    int64_t area2;       /* doubled signed area, sub-pixel units squared */
    int row0, rmid, row1;
    int cx0, cx1;        /* clip columns [cx0, cx1) */
    int col0, col1;      /* the box's columns inside the clip: every span lies in [col0, col1) */
    int left;            /* e[0] is the lower bound (x >= q), e[1] and e[2] the upper; 0: the reverse */
    int clamp;           /* a bound may fall outside [cx0, cx1] (the box is not inside the clip) */
    int slot[3];         /* the vertex e[j] starts at (its end is the next one) */
    int32_t box[5];      /* least and greatest x, y, the middle vertex's y (when area2 > 0) */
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
 * returned 1 set up: the vertex order, the box and the per-row steps are
 * c's (the division by dy is shared), only each edge's start is computed. */
int parke_raster_setup_finer(ParkeRasterTri *t, const ParkeRasterTri *c, int cx0, int cy0, int cx1,
                             int cy1);
/* Call fn for every span of a triangle set up by parke_raster_setup. */
void parke_raster_scan(ParkeRasterTri *t, ParkeSpanFn fn, void *ctx);
/* The spans of a triangle set up by parke_raster_setup* (which returned 1),
 * without calling anything: row t->row0 + i is [xs[i], xe[i]), empty when
 * xs[i] >= xe[i], for i < t->row1 - t->row0; the same spans as
 * parke_raster_scan.  Each edge is stepped in a loop of its own, where its
 * state stays in registers (a scan loop with a span kernel inlined runs out
 * of them). */
void parke_raster_spans(const ParkeRasterTri *t, int32_t *xs, int32_t *xe);

/* fn for every non-empty span of parke_raster_spans' rows; with fn a
 * constant the kernel is inlined. */
static inline __attribute__((always_inline)) void
parke_raster_draw_spans(int row0, int nrows, const int32_t *xs, const int32_t *xe, ParkeSpanFn fn,
                        void *ctx)
{
    for (int i = 0; i < nrows; i++)
        if (xs[i] < xe[i])
            fn(ctx, row0 + i, xs[i], xe[i]);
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
