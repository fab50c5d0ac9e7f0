/*
 * Scan conversion by exact span bounds (docs/renderer.md §4).  For an edge
 * a -> b with dy != 0 the pixels of row y (centre yc) on its inner side are
 *   x >= ceil(n / d)  (dy < 0, left edge, pixel on the edge is inside)
 *   x <  ceil(n / d)  (dy > 0, right edge, pixel on the edge is outside)
 * with n = |dy| (a.x - h) + sign(dy) dx (yc - a.y), d = |dy| 2^sub, h = 2^(sub-1).
 * Horizontal edges only bound the rows: yc in [min y, max y).  n grows by
 * sign(dy) dx 2^sub per row, so the bound is stepped exactly with a remainder.
 *
 * Only two edges bound a row.  Above the middle vertex M (yc < M.y) the
 * edge M -> bottom meets the closed triangle only at heights >= M.y, so
 * every pixel the other two edges admit is strictly inside it; below (and
 * at) M.y the same holds for top -> M, except that a pixel centre exactly
 * on M is on both short edges, which lie on the same side (both lower or
 * both upper bounds) and so take it or leave it alike.  A part's edges
 * cross its rows between their ends: their bounds lie in the triangle's
 * box of columns.
 */
#include <stddef.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "raster.h"

#include "fixed.h"

/* The bound of the current row, then one row down.  r in [-d, 0) and rs in
 * [0, d), so s = r + rs is in [-d, d): the quotient carries one when s >= 0,
 * which the sign mask gives without a branch or a flag. */
static inline int64_t edge_step(ParkeRasterEdge *e)
{
    int64_t q = e->q, s = e->r + e->rs;
    int64_t keep = s >> 63;           /* -1: no carry, 0: carry */
    e->q = q + e->qs + 1 + keep;
    e->r = s - (e->d & ~keep);
    return q;
}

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
    e->r = n - 1 - e->q * e->d;
}

/* Returns 1 for a left edge (lower bound). */
static inline __attribute__((always_inline)) int edge_init(ParkeRasterEdge *e, int32_t ax, int32_t ay, int32_t bx, int32_t by,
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

/* The middle vertex in y (ties: top and bottom are the first of the least
 * and of the greatest y; area > 0, so not all three are equal), the vertex
 * each edge slot starts at, and the box: e[0] joins top and bottom, e[1]
 * top and middle, e[2] middle and bottom.  Edge k of the winding runs from
 * vertex k to k + 1 and misses vertex k + 2, so e[0] is edge (mid + 1) % 3,
 * e[1] (bot + 1) % 3, e[2] (top + 1) % 3. */
static inline __attribute__((always_inline)) void tri_order(ParkeRasterTri *t)
{
    const int32_t *x = t->x, *y = t->y;
    int a = 0, b = 0;
    int32_t xmin = x[0], xmax = x[0];
    for (int i = 1; i < 3; i++) {
        a = y[i] < y[a] ? i : a;
        b = y[i] > y[b] ? i : b;
        xmin = x[i] < xmin ? x[i] : xmin;
        xmax = x[i] > xmax ? x[i] : xmax;
    }
    int m = 3 - a - b;
    t->slot[0] = m == 2 ? 0 : m + 1;
    t->slot[1] = b == 2 ? 0 : b + 1;
    t->slot[2] = a == 2 ? 0 : a + 1;
    t->box[0] = xmin;
    t->box[1] = xmax;
    t->box[2] = y[a];
    t->box[3] = y[b];
    t->box[4] = y[m];
}

/* The first row whose centre is at or below y: ceil((y - 2^(sub-1)) / 2^sub). */
static inline int64_t row_at(int32_t y, int sub)
{
    return -((((int64_t)1 << (sub - 1)) - y) >> sub);
}

/* Rows [row0, rmid, row1) and clip columns of the triangle of box t->box in
 * a grid of 2^t->sub units; 0 when no pixel centre of the clip is in its
 * box.  Every bound a part's edges give lies in the box's columns [c0, c1]
 * (the edges cross a row of the part between their ends), so only a box
 * reaching past the clip needs the bounds clamped. */
static inline __attribute__((always_inline)) int
tri_rows(ParkeRasterTri *t, int cx0, int cy0, int cx1, int cy1)
{
    const int32_t *b = t->box;
    int sub = t->sub;
    /* rows whose centre yc satisfies ymin <= yc < ymax, likewise columns */
    int64_t r0 = row_at(b[2], sub), r1 = row_at(b[3], sub), rm = row_at(b[4], sub);
    int64_t c0 = row_at(b[0], sub), c1 = row_at(b[1], sub);
    r0 = r0 < cy0 ? cy0 : r0;
    r1 = r1 > cy1 ? cy1 : r1;
    /* no pixel centre in the box (tiny triangles): nothing to draw */
    if (r0 >= r1 || c0 >= c1 || c1 <= cx0 || c0 >= cx1)
        return 0;
    rm = rm < r0 ? r0 : rm > r1 ? r1 : rm;
    t->row0 = (int)r0;
    t->rmid = (int)rm;
    t->row1 = (int)r1;
    t->cx0 = cx0;
    t->cx1 = cx1;
    t->col0 = (int)(c0 < cx0 ? cx0 : c0);
    t->col1 = (int)(c1 > cx1 ? cx1 : c1);
    t->clamp = c0 < cx0 || c1 > cx1;
    return 1;
}

/* Edge slot j bounds rows from this one on (e[0], e[1] from row0, e[2]
 * from rmid), and bounds some row at all. */
static inline int edge_first_row(const ParkeRasterTri *t, int j)
{
    return j == 2 ? t->rmid : t->row0;
}

static inline int edge_used(const ParkeRasterTri *t, int j)
{
    return j == 0 || (j == 1 ? t->row0 < t->rmid : t->rmid < t->row1);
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
    tri_order(t);
    if (!tri_rows(t, cx0, cy0, cx1, cy1))
        return 0;
    for (int j = 0; j < 3; j++) {
        int a = t->slot[j], b = a == 2 ? 0 : a + 1;
        t->e[j] = (ParkeRasterEdge){ 0 };
        if (edge_used(t, j)) {
            int lower = edge_init(&t->e[j], x[a], y[a], x[b], y[b], sub, edge_first_row(t, j));
            if (j == 0)
                t->left = lower;
        }
    }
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
    memcpy(t->slot, c->slot, sizeof(t->slot));
    memcpy(t->box, c->box, sizeof(t->box));
    if (!tri_rows(t, cx0, cy0, cx1, cy1))
        return 0;
    t->left = c->left;
    for (int j = 0; j < 3; j++) {
        int a = t->slot[j], b = a == 2 ? 0 : a + 1;
        ParkeRasterEdge *e = &t->e[j];
        *e = (ParkeRasterEdge){ 0 };
        if (!edge_used(t, j))
            continue;
        if (!c->e[j].d) {
            /* a part with no row at the coarser grid's centres */
            edge_init(e, x[a], y[a], x[b], y[b], t->sub, edge_first_row(t, j));
            continue;
        }
        /* one more sub-pixel bit doubles d and the remainder step and
         * leaves the quotient step as it is */
        e->d = c->e[j].d << 1;
        e->qs = c->e[j].qs;
        e->rs = c->e[j].rs << 1;
        edge_start(e, x[a], y[a], x[b], y[b], t->sub, edge_first_row(t, j));
    }
    return 1;
}

#if defined(__SSE2__)
/*
 * Both edges of a part in the two low 32-bit lanes of SSE2 registers (the
 * long edge in lane 0): every value fits in 32 bits, the bound q (a column
 * between the edge's ends, |q| <= 2^16 + 1, and one step past the last
 * row), the remainder r in [-d, 0) and the steps (d < 2^26, |qs| < 2^21),
 * and each lane steps as edge_step.
 */
typedef struct EdgePair {
    __m128i q, r, qs1, rs, d;
} EdgePair;

/* q, r (lo) and qs, rs (hi) of an edge: the low halves of the int64s
 * (x86 is little-endian) in lanes 0 and 2. */
_Static_assert(offsetof(ParkeRasterEdge, r) == 8 && offsetof(ParkeRasterEdge, qs) == 16 &&
                   offsetof(ParkeRasterEdge, rs) == 24,
               "edge_load reads q, r and qs, rs as pairs");
static inline void edge_load(const ParkeRasterEdge *e, __m128i *lo, __m128i *hi)
{
    *lo = _mm_loadu_si128((const __m128i *)&e->q);
    *hi = _mm_loadu_si128((const __m128i *)&e->qs);
}

/* Lane 0 the long edge l (or, with l NULL, lane 0 of p as it is), lane 1
 * s; lanes 2 and 3 are don't-cares. */
static inline void pair_set(EdgePair *p, const ParkeRasterEdge *l, const ParkeRasterEdge *s)
{
    __m128i sa, sb;
    edge_load(s, &sa, &sb);
    __m128i sd = _mm_cvtsi32_si128((int32_t)s->d), one = _mm_set1_epi32(1);
    if (l) {
        __m128i la, lb;
        edge_load(l, &la, &lb);
        p->q = _mm_unpacklo_epi32(la, sa);
        p->r = _mm_unpackhi_epi32(la, sa);
        p->qs1 = _mm_add_epi32(_mm_unpacklo_epi32(lb, sb), one);
        p->rs = _mm_unpackhi_epi32(lb, sb);
        p->d = _mm_unpacklo_epi32(_mm_cvtsi32_si128((int32_t)l->d), sd);
        return;
    }
    p->q = _mm_unpacklo_epi32(p->q, sa);
    p->r = _mm_unpacklo_epi32(p->r, _mm_srli_si128(sa, 8));
    p->qs1 = _mm_unpacklo_epi32(p->qs1, _mm_add_epi32(sb, one));
    p->rs = _mm_unpacklo_epi32(p->rs, _mm_srli_si128(sb, 8));
    p->d = _mm_unpacklo_epi32(p->d, sd);
}

/* Rows [0, n) of the pair into lb (lane 0) and sb (lane 1), clamped to
 * [lo, hi] when clamp (SSE2 has no 32-bit min and max: by compares). */
static inline __attribute__((always_inline)) void
pair_rows(EdgePair *p, int n, int32_t *lb, int32_t *sb, int32_t lo, int32_t hi, const int clamp)
{
    __m128i q = p->q, r = p->r;
    const __m128i qs1 = p->qs1, rs = p->rs, d = p->d;
    const __m128i vlo = _mm_set1_epi32(lo), vhi = _mm_set1_epi32(hi);
    for (int i = 0; i < n; i++) {
        __m128i b = q;
        __m128i s = _mm_add_epi32(r, rs);
        __m128i keep = _mm_srai_epi32(s, 31);      /* -1: no carry, 0: carry */
        q = _mm_add_epi32(_mm_add_epi32(q, qs1), keep);
        r = _mm_sub_epi32(s, _mm_andnot_si128(keep, d));
        if (clamp) {
            __m128i m = _mm_cmplt_epi32(b, vlo);
            b = _mm_or_si128(_mm_and_si128(m, vlo), _mm_andnot_si128(m, b));
            m = _mm_cmpgt_epi32(b, vhi);
            b = _mm_or_si128(_mm_and_si128(m, vhi), _mm_andnot_si128(m, b));
        }
        lb[i] = _mm_cvtsi128_si32(b);
        sb[i] = _mm_cvtsi128_si32(_mm_shuffle_epi32(b, _MM_SHUFFLE(1, 1, 1, 1)));
    }
    p->q = q;
    p->r = r;
}

static inline __attribute__((always_inline)) void
spans(const ParkeRasterTri *t, int32_t *xs, int32_t *xe, const int clamp)
{
    int n1 = t->rmid - t->row0, n2 = t->row1 - t->rmid;
    int32_t *lb = t->left ? xs : xe, *sb = t->left ? xe : xs;
    EdgePair p;
    pair_set(&p, &t->e[0], &t->e[1]);
    pair_rows(&p, n1, lb, sb, t->cx0, t->cx1, clamp);
    if (n2 > 0) {
        pair_set(&p, NULL, &t->e[2]);
        pair_rows(&p, n2, lb + n1, sb + n1, t->cx0, t->cx1, clamp);
    }
}
#else
/* Rows [0, n) between the long edge l and the short edge s into lb and
 * sb (l's and s's bounds), clamped to [lo, hi] when clamp.  Both edges in
 * one loop: one loop exit to predict per part. */
static inline __attribute__((always_inline)) void
part_rows(ParkeRasterEdge *l, ParkeRasterEdge s, int n, int32_t *lb, int32_t *sb, int64_t lo,
          int64_t hi, const int clamp)
{
    for (int i = 0; i < n; i++) {
        int64_t a = edge_step(l), b = edge_step(&s);
        if (clamp) {
            a = a < lo ? lo : a > hi ? hi : a;
            b = b < lo ? lo : b > hi ? hi : b;
        }
        lb[i] = (int32_t)a;
        sb[i] = (int32_t)b;
    }
}

/* Clamping to the clip columns keeps every span's emptiness and, inside the
 * clip, its ends.  The long edge goes on from the first part's rows into
 * the second's. */
static inline __attribute__((always_inline)) void
spans(const ParkeRasterTri *t, int32_t *xs, int32_t *xe, const int clamp)
{
    int n1 = t->rmid - t->row0, n2 = t->row1 - t->rmid;
    int32_t *lb = t->left ? xs : xe, *sb = t->left ? xe : xs;
    ParkeRasterEdge l = t->e[0];
    part_rows(&l, t->e[1], n1, lb, sb, t->cx0, t->cx1, clamp);
    part_rows(&l, t->e[2], n2, lb + n1, sb + n1, t->cx0, t->cx1, clamp);
}

#endif

void parke_raster_spans(const ParkeRasterTri *t, int32_t *xs, int32_t *xe)
{
    if (t->clamp)
        spans(t, xs, xe, 1);
    else
        spans(t, xs, xe, 0);
}

/* Rows [r, r1) between the long edge l and the short edge s. */
static void raster_part(const ParkeRasterTri *t, int r, int r1, ParkeRasterEdge *l,
                        ParkeRasterEdge *s, ParkeSpanFn fn, void *ctx)
{
    for (; r < r1; r++) {
        int64_t a = edge_step(l), b = edge_step(s);
        int64_t xs = t->left ? a : b, xe = t->left ? b : a;
        xs = xs < t->cx0 ? t->cx0 : xs;
        xe = xe > t->cx1 ? t->cx1 : xe;
        if (xs < xe)
            fn(ctx, r, (int)xs, (int)xe);
    }
}

void parke_raster_scan(ParkeRasterTri *t, ParkeSpanFn fn, void *ctx)
{
    ParkeRasterEdge l = t->e[0], s = t->e[1];
    raster_part(t, t->row0, t->rmid, &l, &s, fn, ctx);
    s = t->e[2];
    raster_part(t, t->rmid, t->row1, &l, &s, fn, ctx);
}

void parke_plane_init(ParkePlane *p, const ParkeRasterTri *t, const int32_t a[3], int frac)
{
    int64_t gx, gy;
    parke_plane_grad(t, a, frac, &gx, &gy);
    parke_plane_base(p, t, a[0], frac, gx, gy);
}
