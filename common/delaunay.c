/*
 * Delaunay triangulation with exact integer predicates (common/delaunay.h).
 *
 * The result is a defined function of the input point list; this is the
 * normative description (docs/renderer.md repeats it):
 *
 * Predicates, for points with |x|, |y| < 2^20, evaluated exactly:
 *   orient(a, b, c) = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
 *     (64-bit), positive for the winding every output triangle has;
 *   incircle(a, b, c, d) = det | a.x-d.x  a.y-d.y  (a.x-d.x)^2 + (a.y-d.y)^2 |
 *                              | b.x-d.x  b.y-d.y  (b.x-d.x)^2 + (b.y-d.y)^2 |
 *                              | c.x-d.x  c.y-d.y  (c.x-d.x)^2 + (c.y-d.y)^2 |
 *     (128-bit), for orient(a, b, c) > 0 positive iff d is strictly inside the
 *     circle through a, b, c, zero iff d is on it.
 *
 * Algorithm:
 *  1. Seed: s0 = point 0; s1 = the first point (lowest index) not equal to
 *     s0; s2 = the first point with orient(s0, s1, s2) != 0.  No s1 or no s2:
 *     error PARKE_ERR_DATA (all points equal or collinear).  The first
 *     triangle is (s0, s1, s2), or (s0, s2, s1) if orient(s0, s1, s2) < 0.
 *  2. Every other point p, in increasing index order, is inserted:
 *     a. p equal to a vertex already in the triangulation: skipped (a
 *        duplicate appears in no triangle).
 *     b. p strictly inside a triangle t: t is split into three triangles
 *        sharing p.
 *     c. p inside an edge e (orient == 0 between its end points) : the one
 *        or two triangles sharing e are each split in two at p.
 *     d. p outside the convex hull: p is joined to every hull edge (a, b)
 *        for which p is strictly on the outer side (orient(a, b, p) < 0 with
 *        (a, b) oriented as in its triangle); these edges form one chain.
 *        Hull edges collinear with p are not joined, so no triangle is
 *        degenerate.
 *     e. Lawson flips: each edge (a, b) opposite p in a new triangle
 *        (p, a, b) is tested against the triangle (b, a, d) on its other side
 *        (none on the hull): if incircle(b, a, d, p) > 0 (strictly inside)
 *        the edge is replaced by (p, d), and the edges (a, d) and (d, b) are
 *        tested in turn.  Cocircular points (incircle == 0) are never
 *        flipped.  The result after the insertion is the same as
 *        Bowyer-Watson's with the strict in-circle test: exactly the
 *        triangles whose circumcircle strictly contains p (and, for p outside
 *        the hull, the regions of step d) are replaced by a fan around p, so
 *        the order in which flips are done does not change it.
 *  3. Output: every triangle is rotated (keeping its winding) so that its
 *     smallest point index comes first, and the list is sorted by
 *     (v[0], v[1], v[2]) ascending.
 *
 * The search for the triangle containing p (a visibility walk starting near
 * the closest of a sample of the points already inserted) only finds where p
 * is and never changes the result.
 */
#include "delaunay.h"

#include <stdlib.h>
#include <string.h>

#include "parke/common.h"

#define GHOST (-1)   /* the vertex at infinity of the hull's ghost triangles */

typedef struct Tri {
    int32_t v[3];    /* vertices, orient(v0, v1, v2) > 0; GHOST in ghosts */
    int32_t n[3];    /* n[i]: triangle across the edge opposite v[i] */
} Tri;

typedef struct Mesh {
    const int32_t *pts;
    Tri *t;
    int nt, cap;
    int32_t *stack;
    int last;        /* where the next walk starts (a real triangle) */
    uint32_t rng;    /* varies the walk's first edge so that it cannot cycle */
    int32_t *vt;     /* per point: a triangle it was last given to (a walk start) */
    int32_t *ins;    /* the points inserted so far, in order */
    int nins;
} Mesh;

static int64_t orient(const int32_t *pts, int a, int b, int c)
{
    const int64_t ax = pts[2 * a], ay = pts[2 * a + 1];
    return (pts[2 * b] - ax) * (pts[2 * c + 1] - ay)
         - (pts[2 * b + 1] - ay) * (pts[2 * c] - ax);
}

__extension__ typedef __int128 i128;

static int incircle_sign(const int32_t *pts, int a, int b, int c, int d)
{
    const int64_t dx = pts[2 * d], dy = pts[2 * d + 1];
    const int64_t ax = pts[2 * a] - dx, ay = pts[2 * a + 1] - dy;
    const int64_t bx = pts[2 * b] - dx, by = pts[2 * b + 1] - dy;
    const int64_t cx = pts[2 * c] - dx, cy = pts[2 * c + 1] - dy;
    const i128 al = ax * ax + ay * ay, bl = bx * bx + by * by;
    const i128 cl = cx * cx + cy * cy;
    const i128 det = (i128)ax * ((i128)by * cl - (i128)cy * bl)
                   - (i128)ay * ((i128)bx * cl - (i128)cx * bl)
                   + al * ((i128)bx * cy - (i128)cx * by);
    return (det > 0) - (det < 0);
}

static int is_ghost(const Tri *t)
{
    return t->v[0] == GHOST || t->v[1] == GHOST || t->v[2] == GHOST;
}

static int ghost_index(const Tri *t)
{
    return t->v[0] == GHOST ? 0 : t->v[1] == GHOST ? 1 : 2;
}

/* Index i of t's edge opposite v[i] that borders triangle u. */
static int edge_to(const Tri *t, int u)
{
    return t->n[0] == u ? 0 : t->n[1] == u ? 1 : 2;
}

static void set_tri(Mesh *m, int t, int v0, int v1, int v2, int n0, int n1, int n2)
{
    Tri *tr = &m->t[t];
    tr->v[0] = v0, tr->v[1] = v1, tr->v[2] = v2;
    tr->n[0] = n0, tr->n[1] = n1, tr->n[2] = n2;
    if (v0 >= 0)
        m->vt[v0] = t;
    if (v1 >= 0)
        m->vt[v1] = t;
    if (v2 >= 0)
        m->vt[v2] = t;
}

/* Jump and walk: start from the triangle of the nearest of about n^(1/3)
 * inserted points spread over the insertion order, so that walks stay short.
 * Where a walk starts never changes the result. */
static int walk_start(const Mesh *m, int p)
{
    int k = 4;
    while (k * k * k < m->nins)
        k++;
    const int step = m->nins / k > 0 ? m->nins / k : 1;
    const int64_t px = m->pts[2 * p], py = m->pts[2 * p + 1];
    int64_t best = INT64_MAX;
    int start = m->last;
    for (int i = 0; i < m->nins; i += step) {
        const int v = m->ins[i];
        const int64_t dx = m->pts[2 * v] - px, dy = m->pts[2 * v + 1] - py;
        const int t = m->vt[v];
        const Tri *tr = &m->t[t];
        if (dx * dx + dy * dy < best && !is_ghost(tr)
            && (tr->v[0] == v || tr->v[1] == v || tr->v[2] == v)) {
            best = dx * dx + dy * dy;
            start = t;
        }
    }
    return start;
}

/* Point the neighbour u (which bordered `old`) at `t` instead. */
static void relink(Mesh *m, int u, int old, int t)
{
    if (u >= 0)
        m->t[u].n[edge_to(&m->t[u], old)] = t;
}

static int new_tri(Mesh *m)
{
    return m->nt < m->cap ? m->nt++ : -1;
}

/* The flip pass of step 2e for the edges pushed on the stack. */
static void legalize(Mesh *m, int p, int sp)
{
    while (sp > 0) {
        const int t = m->stack[--sp];
        Tri *tr = &m->t[t];
        const int i = tr->v[0] == p ? 0 : tr->v[1] == p ? 1 : 2;
        const int u = tr->n[i];
        if (u < 0 || is_ghost(&m->t[u]))
            continue;
        const int a = tr->v[(i + 1) % 3], b = tr->v[(i + 2) % 3];
        Tri *ur = &m->t[u];
        const int j = edge_to(ur, t);
        const int d = ur->v[j];
        if (incircle_sign(m->pts, b, a, d, p) <= 0)
            continue;
        /* u = (d, b, a) rotated; its neighbours across (d, b) and (a, d). */
        const int u_db = ur->n[(j + 2) % 3], u_ad = ur->n[(j + 1) % 3];
        const int t_pa = tr->n[(i + 2) % 3], t_bp = tr->n[(i + 1) % 3];
        set_tri(m, t, p, a, d, u_ad, u, t_pa);
        set_tri(m, u, p, d, b, u_db, t_bp, t);
        relink(m, u_ad, u, t);
        relink(m, t_bp, t, u);
        m->stack[sp++] = t;
        m->stack[sp++] = u;
    }
}

enum { LOC_INSIDE, LOC_EDGE, LOC_VERTEX, LOC_OUTSIDE };

/* Visibility walk from m->last: sets *tri (and *edge for LOC_EDGE, the index
 * of the vertex opposite the edge; for LOC_OUTSIDE *tri is a ghost whose hull
 * edge p is strictly outside of). */
static int walk(Mesh *m, int p, int *tri, int *edge)
{
    int t = walk_start(m, p), from = -1;
    for (long steps = 0; steps <= 4L * m->nt + 16; steps++) {
        const Tri *tr = &m->t[t];
        if (is_ghost(tr)) {
            *tri = t;
            return LOC_OUTSIDE;
        }
        int64_t o[3];
        for (int i = 0; i < 3; i++)
            o[i] = orient(m->pts, tr->v[(i + 1) % 3], tr->v[(i + 2) % 3], p);
        m->rng = m->rng * 1103515245u + 12345u;
        const int start = (int)((m->rng >> 16) % 3);
        int next = -1, zeros = 0, zi = 0;
        for (int k = 0; k < 3; k++) {
            const int i = (start + k) % 3;
            if (o[i] < 0 && tr->n[i] != from && next < 0)
                next = tr->n[i];
            if (o[i] == 0)
                zeros++, zi = i;
        }
        if (next < 0)
            for (int i = 0; i < 3; i++)
                if (o[i] < 0)
                    next = tr->n[i];
        if (next >= 0) {
            from = t;
            t = next;
            continue;
        }
        *tri = t;
        *edge = zi;
        return zeros == 0 ? LOC_INSIDE : zeros == 1 ? LOC_EDGE : LOC_VERTEX;
    }
    return -1;
}

/* The walk's safety net (never needed on a Delaunay mesh): scan everything. */
static int scan(Mesh *m, int p, int *tri, int *edge)
{
    for (int t = 0; t < m->nt; t++) {
        const Tri *tr = &m->t[t];
        if (is_ghost(tr))
            continue;
        int neg = 0, zeros = 0, zi = 0;
        for (int i = 0; i < 3; i++) {
            const int64_t o = orient(m->pts, tr->v[(i + 1) % 3], tr->v[(i + 2) % 3], p);
            if (o < 0 && is_ghost(&m->t[tr->n[i]])) {
                *tri = tr->n[i];   /* strictly outside a hull edge */
                return LOC_OUTSIDE;
            }
            neg += o < 0;
            if (o == 0)
                zeros++, zi = i;
        }
        if (neg)
            continue;
        *tri = t;
        *edge = zi;
        return zeros == 0 ? LOC_INSIDE : zeros == 1 ? LOC_EDGE : LOC_VERTEX;
    }
    return -1;
}

/* Step 2b: split t = (a, b, c) into (a, b, p), (b, c, p), (c, a, p). */
static int insert_inside(Mesh *m, int t, int p)
{
    const int t1 = new_tri(m), t2 = new_tri(m);
    if (t1 < 0 || t2 < 0)
        return PARKE_ERR(ENOSPC);
    const Tri o = m->t[t];
    set_tri(m, t, o.v[0], o.v[1], p, t1, t2, o.n[2]);
    set_tri(m, t1, o.v[1], o.v[2], p, t2, t, o.n[0]);
    set_tri(m, t2, o.v[2], o.v[0], p, t, t1, o.n[1]);
    relink(m, o.n[0], t, t1);
    relink(m, o.n[1], t, t2);
    m->stack[0] = t, m->stack[1] = t1, m->stack[2] = t2;
    legalize(m, p, 3);
    m->last = t;
    return 0;
}

/* Split triangle t at p on its edge opposite v[i]: t keeps (v[i], v[i+1], p),
 * the new triangle s is (v[i], p, v[i+2]).  Returns s, or -1. */
static int split_half(Mesh *m, int t, int i, int p)
{
    const int s = new_tri(m);
    if (s < 0)
        return -1;
    const Tri o = m->t[t];
    const int a = o.v[i], b = o.v[(i + 1) % 3], c = o.v[(i + 2) % 3];
    const int n_b = o.n[(i + 1) % 3], n_c = o.n[(i + 2) % 3];
    set_tri(m, t, a, b, p, o.n[i], s, n_c);
    set_tri(m, s, a, p, c, o.n[i], n_b, t);
    relink(m, n_b, t, s);
    return s;
}

/* Step 2c: p inside the edge of t opposite v[i]. */
static int insert_edge(Mesh *m, int t, int i, int p)
{
    const int u = m->t[t].n[i];
    const int j = edge_to(&m->t[u], t);
    const int s = split_half(m, t, i, p);
    const int su = s < 0 ? -1 : split_half(m, u, j, p);
    if (su < 0)
        return PARKE_ERR(ENOSPC);
    /* t = (a, b, p) faces su = (d, p, b); s = (a, p, c) faces u = (d, c, p). */
    m->t[t].n[0] = su, m->t[su].n[0] = t;
    m->t[s].n[0] = u, m->t[u].n[0] = s;
    int sp = 0;
    m->stack[sp++] = t;
    m->stack[sp++] = s;
    if (!is_ghost(&m->t[u])) {
        m->stack[sp++] = u;
        m->stack[sp++] = su;
    }
    legalize(m, p, sp);
    m->last = t;
    return 0;
}

/* A ghost's hull edge (h0, h1): its real triangle holds it as h1 -> h0. */
static int ghost_sees(const Mesh *m, int g, int p)
{
    const Tri *tr = &m->t[g];
    const int k = ghost_index(tr);
    return orient(m->pts, tr->v[(k + 1) % 3], tr->v[(k + 2) % 3], p) > 0;
}

static int ghost_next(const Mesh *m, int g)   /* the ghost sharing h0 */
{
    const Tri *tr = &m->t[g];
    return tr->n[(ghost_index(tr) + 2) % 3];
}

static int ghost_prev(const Mesh *m, int g)   /* the ghost sharing h1 */
{
    const Tri *tr = &m->t[g];
    return tr->n[(ghost_index(tr) + 1) % 3];
}

/* Step 2d: p outside the hull, seen by the hull edge of ghost g. */
static int insert_outside(Mesh *m, int g, int p)
{
    int first = g, last = g, sp = 0;
    while (ghost_sees(m, ghost_next(m, last), p))
        last = ghost_next(m, last);
    while (ghost_sees(m, ghost_prev(m, first), p))
        first = ghost_prev(m, first);
    const int prev = ghost_prev(m, first), next = ghost_next(m, last);
    const int gl = new_tri(m), gr = new_tri(m);
    if (gl < 0 || gr < 0)
        return PARKE_ERR(ENOSPC);
    const int kf = ghost_index(&m->t[first]), kl = ghost_index(&m->t[last]);
    const int L = m->t[first].v[(kf + 2) % 3], R = m->t[last].v[(kl + 1) % 3];
    for (int c = first, done = 0; !done; ) {
        const int nc = ghost_next(m, c);
        m->t[c].v[ghost_index(&m->t[c])] = p;   /* (h0, h1, p) is real now */
        m->vt[p] = c;
        m->stack[sp++] = c;
        done = c == last;
        c = nc;
    }
    /* The ghost slots were at kf / kl; the new edges (L, p) and (p, R). */
    m->t[first].n[(kf + 1) % 3] = gl;
    m->t[last].n[(kl + 2) % 3] = gr;
    set_tri(m, gl, p, L, GHOST, prev, gr, first);
    set_tri(m, gr, R, p, GHOST, gl, next, last);
    relink(m, prev, first, gl);
    relink(m, next, last, gr);
    legalize(m, p, sp);
    m->last = first;
    return 0;
}

static int insert(Mesh *m, int p)
{
    int t = 0, e = 0, ret;
    int loc = walk(m, p, &t, &e);
    if (loc < 0)
        loc = scan(m, p, &t, &e);
    switch (loc) {
    case LOC_INSIDE:
        ret = insert_inside(m, t, p);
        break;
    case LOC_EDGE:
        ret = insert_edge(m, t, e, p);
        break;
    case LOC_OUTSIDE:
        ret = insert_outside(m, t, p);
        break;
    case LOC_VERTEX:
        return 0;   /* a duplicate */
    default:
        return PARKE_ERR_DATA;   /* unreachable on a valid mesh */
    }
    m->ins[m->nins++] = p;
    return ret;
}

/* Step 1: the first triangle and its three ghosts.  Returns -1 when all
 * points are equal or collinear, else fills s[3] with the seed indices. */
static int seed(Mesh *m, int n, int s[3])
{
    const int32_t *q = m->pts;
    int s1 = -1, s2 = -1;
    for (int i = 1; i < n && s1 < 0; i++)
        if (q[2 * i] != q[0] || q[2 * i + 1] != q[1])
            s1 = i;
    for (int i = s1 + 1; s1 > 0 && i < n && s2 < 0; i++)
        if (orient(q, 0, s1, i) != 0)
            s2 = i;
    if (s2 < 0)
        return -1;
    s[0] = 0, s[1] = s1, s[2] = s2;
    const int a = 0, b = orient(q, 0, s1, s2) > 0 ? s1 : s2, c = s1 + s2 - b;
    set_tri(m, 0, a, b, c, 1, 2, 3);
    set_tri(m, 1, c, b, GHOST, 3, 2, 0);
    set_tri(m, 2, a, c, GHOST, 1, 3, 0);
    set_tri(m, 3, b, a, GHOST, 2, 1, 0);
    m->nt = 4;
    m->last = 0;
    m->ins[0] = 0, m->ins[1] = s1, m->ins[2] = s2;
    m->nins = 3;
    return 0;
}

static int cmp_tri(const void *pa, const void *pb)
{
    const uint16_t *a = pa, *b = pb;
    for (int i = 0; i < 3; i++)
        if (a[i] != b[i])
            return a[i] < b[i] ? -1 : 1;
    return 0;
}

/* Step 3: the real triangles, canonically rotated and sorted. */
static int output(const Mesh *m, uint16_t *tris, int max_tris)
{
    int k = 0;
    for (int t = 0; t < m->nt; t++) {
        const Tri *tr = &m->t[t];
        if (is_ghost(tr))
            continue;
        if (k >= max_tris)
            return PARKE_ERR(ENOSPC);
        const int r = tr->v[0] < tr->v[1] ? (tr->v[0] < tr->v[2] ? 0 : 2)
                                          : (tr->v[1] < tr->v[2] ? 1 : 2);
        for (int i = 0; i < 3; i++)
            tris[3 * k + i] = (uint16_t)tr->v[(r + i) % 3];
        k++;
    }
    qsort(tris, (size_t)k, 3 * sizeof(*tris), cmp_tri);
    return k;
}

int parke_delaunay(const int32_t *pts, int n, uint16_t *tris, int max_tris)
{
    if (!pts || n < 3 || n > 65536 || max_tris < 0 || (!tris && max_tris > 0))
        return PARKE_ERR(EINVAL);
    for (int i = 0; i < 2 * n; i++)
        if (pts[i] <= -PARKE_DELAUNAY_MAX_COORD || pts[i] >= PARKE_DELAUNAY_MAX_COORD)
            return PARKE_ERR_LIMIT;
    Mesh m = { .pts = pts, .cap = 2 * n + 4, .rng = 1 };
    m.t = malloc((size_t)m.cap * sizeof(*m.t));
    m.stack = malloc((size_t)m.cap * sizeof(*m.stack));
    m.vt = calloc((size_t)n, sizeof(*m.vt));
    m.ins = malloc((size_t)n * sizeof(*m.ins));
    int ret = PARKE_ERR(ENOMEM), s[3];
    if (!m.t || !m.stack || !m.vt || !m.ins)
        goto end;
    ret = PARKE_ERR_DATA;
    if (seed(&m, n, s) < 0)
        goto end;
    ret = 0;
    for (int i = 1; i < n && ret >= 0; i++)
        if (i != s[1] && i != s[2])
            ret = insert(&m, i);
    if (ret >= 0)
        ret = output(&m, tris, max_tris);
end:
    free(m.t);
    free(m.stack);
    free(m.vt);
    free(m.ins);
    return ret;
}
