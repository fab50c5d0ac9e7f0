/*
 * Scan conversion by exact span bounds (docs/renderer.md §4).  For an edge
 * a -> b with dy != 0 the pixels of row y (centre yc) on its inner side are
 *   x >= ceil(n / d)  (dy < 0, left edge, pixel on the edge is inside)
 *   x <  ceil(n / d)  (dy > 0, right edge, pixel on the edge is outside)
 * with n = |dy| (a.x - h) + sign(dy) dx (yc - a.y), d = |dy| 2^sub, h = 2^(sub-1).
 * Horizontal edges only bound the rows: yc in [min y, max y).  n grows by
 * sign(dy) dx 2^sub per row, so the bound is stepped exactly with a remainder.
 */
#include <string.h>

#include "raster.h"

#include "fixed.h"

/* The bound at row and its remainder, for the edge a -> b whose per-row
 * step (qs, rs, d) is already in e.  always_inline, like tri_rows: called
 * for every head triangle pass. */
static inline __attribute__((always_inline)) void
edge_start(ParkeRasterEdge *e, int32_t ax, int32_t ay, int32_t bx, int32_t by, int sub, int row)
{
    int64_t dx = (int64_t)bx - ax, dy = (int64_t)by - ay;
    int64_t ady = dy < 0 ? -dy : dy, sdx = dy < 0 ? -dx : dx;
    int64_t h = (int64_t)1 << (sub - 1);
    int64_t yc = (int64_t)row * ((int64_t)1 << sub) + h;
    int64_t n = ady * (ax - h) + sdx * (yc - ay);
    /* ceil(n / d) = floor((n + d - 1) / d) */
    e->q = parke_floor_div(n + e->d - 1, e->d);
    e->r = n + e->d - 1 - e->q * e->d;
}

/* Returns 1 for a left edge (lower bound). */
static int edge_init(ParkeRasterEdge *e, int32_t ax, int32_t ay, int32_t bx, int32_t by,
                     int sub, int row)
{
    int64_t dx = (int64_t)bx - ax, dy = (int64_t)by - ay;
    int64_t ady = dy < 0 ? -dy : dy, sdx = dy < 0 ? -dx : dx;
    e->d = ady << sub;
    /* the step sdx 2^sub over d = ady 2^sub: the quotient of sdx / ady (32
     * bits: |dx|, |dy| < 2^21) and its remainder times 2^sub */
    int32_t qs = (int32_t)sdx / (int32_t)ady, rs = (int32_t)sdx - qs * (int32_t)ady;
    if (rs < 0)
        qs -= 1, rs += (int32_t)ady;
    e->qs = qs;
    e->rs = (int64_t)rs << sub;
    edge_start(e, ax, ay, bx, by, sub, row);
    return dy < 0;
}

/* Rows [row0, row1) and clip columns of the triangle t->x, t->y in a grid
 * of 2^t->sub units; 0 when no pixel centre of the clip is in its box. */
static inline __attribute__((always_inline)) int
tri_rows(ParkeRasterTri *t, int cx0, int cy0, int cx1, int cy1)
{
    const int32_t *x = t->x, *y = t->y;
    int32_t ymin = y[0], ymax = y[0], xmin = x[0], xmax = x[0];
    for (int i = 1; i < 3; i++) {
        ymin = y[i] < ymin ? y[i] : ymin;
        ymax = y[i] > ymax ? y[i] : ymax;
        xmin = x[i] < xmin ? x[i] : xmin;
        xmax = x[i] > xmax ? x[i] : xmax;
    }
    int sub = t->sub;
    int64_t half = (int64_t)1 << (sub - 1);
    /* rows whose centre yc satisfies ymin <= yc < ymax, likewise columns;
     * ceil(n / 2^sub) = -((-n) >> sub) */
    int64_t r0 = -((half - ymin) >> sub), r1 = -((half - ymax) >> sub);
    int64_t c0 = -((half - xmin) >> sub), c1 = -((half - xmax) >> sub);
    r0 = r0 < cy0 ? cy0 : r0;
    r1 = r1 > cy1 ? cy1 : r1;
    /* no pixel centre in the box (tiny triangles): nothing to draw */
    if (r0 >= r1 || c0 >= c1 || c1 <= cx0 || c0 >= cx1)
        return 0;
    t->row0 = (int)r0;
    t->row1 = (int)r1;
    t->cx0 = cx0;
    t->cx1 = cx1;
    return 1;
}

int parke_raster_setup(ParkeRasterTri *t, const int32_t x[3], const int32_t y[3],
                       int sub, int w, int h)
{
    return parke_raster_setup_clip(t, x, y, sub, 0, 0, w, h);
}

int parke_raster_setup_clip(ParkeRasterTri *t, const int32_t x[3], const int32_t y[3],
                            int sub, int cx0, int cy0, int cx1, int cy1)
{
    t->area2 = 0;
    for (int i = 0; i < 3; i++) {
        if (x[i] <= -PARKE_RASTER_MAX_COORD || x[i] >= PARKE_RASTER_MAX_COORD ||
            y[i] <= -PARKE_RASTER_MAX_COORD || y[i] >= PARKE_RASTER_MAX_COORD)
            return 0;
        t->x[i] = x[i];
        t->y[i] = y[i];
    }
    t->sub = sub;
    t->area2 = ((int64_t)x[1] - x[0]) * ((int64_t)y[2] - y[0]) -
               ((int64_t)x[2] - x[0]) * ((int64_t)y[1] - y[0]);
    if (t->area2 <= 0)
        return 0;
    if (!tri_rows(t, cx0, cy0, cx1, cy1))
        return 0;
    /* left edges first, so that the scan needs no test per edge */
    ParkeRasterEdge right[3];
    int nright = 0;
    t->nleft = 0;
    for (int i = 0; i < 3; i++) {
        int j = i == 2 ? 0 : i + 1;
        if (y[i] == y[j])
            continue;
        ParkeRasterEdge e;
        if (edge_init(&e, x[i], y[i], x[j], y[j], sub, t->row0))
            t->e[t->nleft++] = e;
        else
            right[nright++] = e;
    }
    for (int i = 0; i < nright; i++)
        t->e[t->nleft + i] = right[i];
    t->nedges = t->nleft + nright;
    return 1;
}

int parke_raster_setup_finer(ParkeRasterTri *t, const ParkeRasterTri *c, int cx0, int cy0, int cx1,
                             int cy1)
{
    const int32_t *x = c->x, *y = c->y;
    memcpy(t->x, x, sizeof(t->x));
    memcpy(t->y, y, sizeof(t->y));
    t->area2 = c->area2;
    t->sub = c->sub + 1;
    if (!tri_rows(t, cx0, cy0, cx1, cy1))
        return 0;
    /* the same edges in the same order (left or right by the sign of dy
     * alone); one more sub-pixel bit doubles d and the remainder step and
     * leaves the quotient step as it is */
    int nleft = 0, nright = c->nleft;
    for (int i = 0; i < 3; i++) {
        int j = i == 2 ? 0 : i + 1;
        if (y[i] == y[j])
            continue;
        int k = y[j] < y[i] ? nleft++ : nright++;
        ParkeRasterEdge *e = &t->e[k];
        e->d = c->e[k].d << 1;
        e->qs = c->e[k].qs;
        e->rs = c->e[k].rs << 1;
        edge_start(e, x[i], y[i], x[j], y[j], t->sub, t->row0);
    }
    t->nleft = c->nleft;
    t->nedges = c->nedges;
    return 1;
}

void parke_raster_scan(ParkeRasterTri *t, ParkeSpanFn fn, void *ctx)
{
    parke_raster_scan_inline(t, fn, ctx);
}

void parke_plane_init(ParkePlane *p, const ParkeRasterTri *t, const int32_t a[3], int frac)
{
    int64_t gx, gy;
    parke_plane_grad(t, a, frac, &gx, &gy);
    parke_plane_base(p, t, a[0], frac, gx, gy);
}
