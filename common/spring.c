/*
 * Spring-frame relaxation (thesis §5.3.2) as an equilibrium problem; see
 * spring.h for the model.  Notation: for a free vertex i with neighbours j,
 * the net force is F_i = sum_j (x_j - x_i) + d_ij, where d_ij is the edge's
 * rest vector r_i - r_j (linear law) or the current edge scaled to its rest
 * length L_ij (Hooke law).  Equilibrium F = 0 is L x = b with
 * b_i = sum_j d_ij + sum_{j held} x_j and L x_i = deg_i x_i - sum_{j free} x_j.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "parke/common.h"
#include "spring.h"

#define NEAREST 16            /* solved vertices a floating part follows */

enum { FREE = 0, HELD = 1, FLOAT = 2 };

struct ParkeSpring {
    int n, nedges;
    int *ea, *eb;             /* edge end points */
    int *off, *nb, *ne;       /* CSR: neighbours and their edge ids */
    double *len;              /* Hooke rest lengths, per edge */
    double *ar;               /* aligned rest positions, 3 per vertex */
    double *x[2];             /* current x and y */
    double *b[2];             /* right-hand sides */
    double *r, *z, *p, *q;    /* CG work, 2 per vertex */
    double *he;               /* Newton: 2x2 edge Hessians (xx, xy, yy) */
    double *dv, *xs;          /* Newton step and saved state, 2 per vertex */
    int *order;               /* free vertices, breadth first from the held */
    int nfree;
    uint8_t *state;
    int *comp;                /* floating component work */
};

void parke_spring_default_settings(ParkeSpringSettings *s)
{
    s->solver = PARKE_SPRING_CG;
    s->law = PARKE_SPRING_LINEAR;
    s->align = 1;
    s->max_iter = 20000;
    s->max_outer = 50;
    s->tol = 1e-10;
    s->outer_tol = 1e-6;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Distinct undirected edges of the triangles, sorted. */
static int collect_edges(ParkeSpring *s, const uint16_t *tris, int ntris)
{
    uint64_t *key = malloc(sizeof(*key) * (size_t)(3 * ntris + 1));
    int k = 0, m = 0;
    if (!key)
        return PARKE_ERR(ENOMEM);
    for (int t = 0; t < ntris; t++) {
        for (int e = 0; e < 3; e++) {
            uint32_t a = tris[3 * t + e], b = tris[3 * t + (e + 1) % 3];
            if (a >= (uint32_t)s->n || b >= (uint32_t)s->n) {
                free(key);
                return PARKE_ERR(EINVAL);
            }
            if (a != b)
                key[k++] = a < b ? (uint64_t)a << 32 | b : (uint64_t)b << 32 | a;
        }
    }
    qsort(key, (size_t)k, sizeof(*key), cmp_u64);
    s->ea = malloc(sizeof(int) * (size_t)(k + 1));
    s->eb = malloc(sizeof(int) * (size_t)(k + 1));
    if (!s->ea || !s->eb) {
        free(key);
        return PARKE_ERR(ENOMEM);
    }
    for (int i = 0; i < k; i++) {
        if (i > 0 && key[i] == key[i - 1])
            continue;
        s->ea[m] = (int)(key[i] >> 32);
        s->eb[m++] = (int)(key[i] & 0xffffffffu);
    }
    s->nedges = m;
    free(key);
    return 0;
}

static int build_csr(ParkeSpring *s)
{
    int n = s->n, m = s->nedges;
    s->off = calloc((size_t)n + 1, sizeof(int));
    s->nb = malloc(sizeof(int) * (size_t)(2 * m + 1));
    s->ne = malloc(sizeof(int) * (size_t)(2 * m + 1));
    if (!s->off || !s->nb || !s->ne)
        return PARKE_ERR(ENOMEM);
    for (int e = 0; e < m; e++) {
        s->off[s->ea[e] + 1]++;
        s->off[s->eb[e] + 1]++;
    }
    for (int i = 0; i < n; i++)
        s->off[i + 1] += s->off[i];
    int *fill = s->comp;      /* borrowed as a cursor per vertex */
    memcpy(fill, s->off, sizeof(int) * (size_t)n);
    for (int e = 0; e < m; e++) {
        int a = s->ea[e], b = s->eb[e];
        s->nb[fill[a]] = b;
        s->ne[fill[a]++] = e;
        s->nb[fill[b]] = a;
        s->ne[fill[b]++] = e;
    }
    return 0;
}

int parke_spring_create(ParkeSpring **out, int nverts, const uint16_t *tris, int ntris)
{
    if (!out)
        return PARKE_ERR(EINVAL);
    *out = NULL;
    if (nverts < 1 || ntris < 0 || (ntris > 0 && !tris))
        return PARKE_ERR(EINVAL);
    if (nverts > PARKE_SPRING_MAX_VERTICES || ntris > 4 * nverts)
        return PARKE_ERR_LIMIT;
    ParkeSpring *s = calloc(1, sizeof(*s));
    if (!s)
        return PARKE_ERR(ENOMEM);
    size_t n = (size_t)nverts;
    s->n = nverts;
    s->ar = malloc(sizeof(double) * 3 * n);
    for (int a = 0; a < 2; a++) {
        s->x[a] = malloc(sizeof(double) * n);
        s->b[a] = malloc(sizeof(double) * n);
    }
    s->r = malloc(sizeof(double) * 2 * n);
    s->z = malloc(sizeof(double) * 2 * n);
    s->p = malloc(sizeof(double) * 2 * n);
    s->q = malloc(sizeof(double) * 2 * n);
    s->dv = malloc(sizeof(double) * 2 * n);
    s->xs = malloc(sizeof(double) * 2 * n);
    s->order = malloc(sizeof(int) * n);
    s->comp = malloc(sizeof(int) * n);
    s->state = malloc(n);
    int ret = PARKE_ERR(ENOMEM);
    if (s->ar && s->x[0] && s->x[1] && s->b[0] && s->b[1] && s->r && s->z &&
        s->p && s->q && s->dv && s->xs && s->order && s->comp && s->state)
        ret = collect_edges(s, tris, ntris);
    if (!ret)
        ret = build_csr(s);
    if (!ret && (!(s->len = malloc(sizeof(double) * (size_t)(s->nedges + 1))) ||
                 !(s->he = malloc(sizeof(double) * 3 * (size_t)(s->nedges + 1)))))
        ret = PARKE_ERR(ENOMEM);
    if (ret) {
        parke_spring_free(&s);
        return ret;
    }
    *out = s;
    return 0;
}

void parke_spring_free(ParkeSpring **ps)
{
    ParkeSpring *s = ps ? *ps : NULL;
    if (!s)
        return;
    free(s->ea);
    free(s->eb);
    free(s->off);
    free(s->nb);
    free(s->ne);
    free(s->len);
    free(s->ar);
    for (int a = 0; a < 2; a++) {
        free(s->x[a]);
        free(s->b[a]);
    }
    free(s->r);
    free(s->z);
    free(s->p);
    free(s->q);
    free(s->he);
    free(s->dv);
    free(s->xs);
    free(s->order);
    free(s->comp);
    free(s->state);
    free(s);
    *ps = NULL;
}

int parke_spring_count(const ParkeSpring *s)
{
    return s ? s->nedges : 0;
}

/* Least-squares similarity dst ~ c * src + t in complex form (c = cr + i ci)
 * over the listed points (3 coordinates per vertex in both arrays); a
 * translation when the sources coincide. */
static void similarity_fit(const double *src, const double *dst, const int *idx,
                           int k, double t[4])
{
    double as[2] = {0, 0}, bs[2] = {0, 0}, sxx = 0, sxy = 0, var = 0;
    for (int m = 0; m < k; m++) {
        const double *a = src + 3 * idx[m], *b = dst + 3 * idx[m];
        as[0] += a[0], as[1] += a[1], bs[0] += b[0], bs[1] += b[1];
    }
    as[0] /= k, as[1] /= k, bs[0] /= k, bs[1] /= k;
    for (int m = 0; m < k; m++) {
        const double *a = src + 3 * idx[m], *b = dst + 3 * idx[m];
        double ax = a[0] - as[0], ay = a[1] - as[1];
        double bx = b[0] - bs[0], by = b[1] - bs[1];
        sxx += ax * bx + ay * by;
        sxy += ax * by - ay * bx;
        var += ax * ax + ay * ay;
    }
    t[0] = 1, t[1] = 0;
    if (var > 1e-20 * (1 + as[0] * as[0] + as[1] * as[1])) {
        t[0] = sxx / var;
        t[1] = sxy / var;
    }
    t[2] = bs[0] - (t[0] * as[0] - t[1] * as[1]);
    t[3] = bs[1] - (t[1] * as[0] + t[0] * as[1]);
}

static void apply_similarity(const double t[4], const double *in, double *out)
{
    double x = in[0], y = in[1];
    out[0] = t[0] * x - t[1] * y + t[2];
    out[1] = t[1] * x + t[0] * y + t[3];
}

/* Aligned rest state ar and the Hooke rest lengths. */
static void align_rest(ParkeSpring *s, int align, const double *rest,
                       const uint8_t *held, const double *pos)
{
    int k = 0;
    double t[4] = {1, 0, 0, 0};
    for (int i = 0; i < s->n; i++)
        if (held[i])
            s->comp[k++] = i;
    if (align && k > 0)
        similarity_fit(rest, pos, s->comp, k, t);
    for (int i = 0; i < s->n; i++) {
        apply_similarity(t, rest + 3 * i, s->ar + 3 * i);
        s->ar[3 * i + 2] = rest[3 * i + 2];
    }
    for (int e = 0; e < s->nedges; e++) {
        const double *a = s->ar + 3 * s->ea[e], *b = s->ar + 3 * s->eb[e];
        s->len[e] = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                         (a[2] - b[2]) * (a[2] - b[2]));
    }
}

/* Free vertices reachable from a held one, breadth first (the thesis's
 * propagation order); the others are FLOAT. */
static void classify(ParkeSpring *s, const uint8_t *held)
{
    int *queue = s->comp, head = 0, tail = 0;
    s->nfree = 0;
    for (int i = 0; i < s->n; i++) {
        s->state[i] = held[i] ? HELD : FLOAT;
        if (held[i])
            queue[tail++] = i;
    }
    while (head < tail) {
        int i = queue[head++];
        for (int k = s->off[i]; k < s->off[i + 1]; k++) {
            int j = s->nb[k];
            if (s->state[j] == FLOAT) {
                s->state[j] = FREE;
                s->order[s->nfree++] = j;
                queue[tail++] = j;
            }
        }
    }
}

/* d_ij for the edge seen from vertex i, in the current state. */
static void edge_target(const ParkeSpring *s, int law, int i, int j, int e, double d[2])
{
    const double *ri = s->ar + 3 * i, *rj = s->ar + 3 * j;
    if (law == PARKE_SPRING_HOOKE) {
        double ex = s->x[0][i] - s->x[0][j], ey = s->x[1][i] - s->x[1][j];
        double ez = ri[2] - rj[2], l = sqrt(ex * ex + ey * ey + ez * ez);
        if (l > 1e-12 * (s->len[e] + 1e-300)) {
            d[0] = s->len[e] / l * ex;
            d[1] = s->len[e] / l * ey;
            return;
        }
    }
    d[0] = ri[0] - rj[0];
    d[1] = ri[1] - rj[1];
}

/* Net force F_i on every free vertex (into fv, 2 per vertex, when not
 * NULL); returns its L2 norm over both axes. */
static double force_vec(const ParkeSpring *s, int law, double *fv)
{
    double sum = 0;
    for (int m = 0; m < s->nfree; m++) {
        int i = s->order[m];
        double f[2] = {0, 0}, d[2];
        for (int k = s->off[i]; k < s->off[i + 1]; k++) {
            int j = s->nb[k];
            edge_target(s, law, i, j, s->ne[k], d);
            f[0] += s->x[0][j] - s->x[0][i] + d[0];
            f[1] += s->x[1][j] - s->x[1][i] + d[1];
        }
        if (fv)
            fv[2 * i] = f[0], fv[2 * i + 1] = f[1];
        sum += f[0] * f[0] + f[1] * f[1];
    }
    return sqrt(sum);
}

static double spring_energy(const ParkeSpring *s, int law)
{
    double en = 0;
    for (int e = 0; e < s->nedges; e++) {
        int i = s->ea[e], j = s->eb[e];
        double ex = s->x[0][i] - s->x[0][j], ey = s->x[1][i] - s->x[1][j];
        if (law == PARKE_SPRING_HOOKE) {
            double ez = s->ar[3 * i + 2] - s->ar[3 * j + 2];
            double l = sqrt(ex * ex + ey * ey + ez * ez) - s->len[e];
            en += l * l;
        } else {
            ex -= s->ar[3 * i] - s->ar[3 * j];
            ey -= s->ar[3 * i + 1] - s->ar[3 * j + 1];
            en += ex * ex + ey * ey;
        }
    }
    return en;
}

static double force_norm(const ParkeSpring *s, int law, double *energy)
{
    if (energy)
        *energy = spring_energy(s, law);
    return force_vec(s, law, NULL);
}

/* b for both axes at the current state (d_ij of the Hooke law frozen). */
static void build_rhs(ParkeSpring *s, int law)
{
    for (int m = 0; m < s->nfree; m++) {
        int i = s->order[m];
        double b[2] = {0, 0}, d[2];
        for (int k = s->off[i]; k < s->off[i + 1]; k++) {
            int j = s->nb[k];
            edge_target(s, law, i, j, s->ne[k], d);
            b[0] += d[0];
            b[1] += d[1];
            if (s->state[j] == HELD) {
                b[0] += s->x[0][j];
                b[1] += s->x[1][j];
            }
        }
        s->b[0][i] = b[0];
        s->b[1][i] = b[1];
    }
}

/* y = L x on the free vertices (held neighbours contribute through b). */
static void laplacian(const ParkeSpring *s, const double *x, double *y)
{
    for (int m = 0; m < s->nfree; m++) {
        int i = s->order[m];
        double v = (s->off[i + 1] - s->off[i]) * x[i];
        for (int k = s->off[i]; k < s->off[i + 1]; k++)
            if (s->state[s->nb[k]] == FREE)
                v -= x[s->nb[k]];
        y[i] = v;
    }
}

static double dot_free(const ParkeSpring *s, const double *a, const double *b)
{
    double sum = 0;
    for (int m = 0; m < s->nfree; m++)
        sum += a[s->order[m]] * b[s->order[m]];
    return sum;
}

/* Jacobi-preconditioned CG on L x = b for one axis, warm started at x.
 * Returns the iterations used, or -1 when the limit was reached. */
static int cg_axis(ParkeSpring *s, double *x, const double *b, double tol, int max_iter)
{
    double bn = sqrt(dot_free(s, b, b)), rz, lim;
    laplacian(s, x, s->q);
    for (int m = 0; m < s->nfree; m++) {
        int i = s->order[m];
        s->r[i] = b[i] - s->q[i];
        s->z[i] = s->r[i] / (s->off[i + 1] - s->off[i]);
        s->p[i] = s->z[i];
    }
    rz = dot_free(s, s->r, s->z);
    lim = tol * (bn > 0 ? bn : 1);
    for (int it = 0; it < max_iter; it++) {
        if (sqrt(dot_free(s, s->r, s->r)) <= lim)
            return it;
        laplacian(s, s->p, s->q);
        double pq = dot_free(s, s->p, s->q);
        if (!(pq > 0))
            return it;        /* exact solution reached (p = 0) */
        double alpha = rz / pq, rz1;
        for (int m = 0; m < s->nfree; m++) {
            int i = s->order[m];
            x[i] += alpha * s->p[i];
            s->r[i] -= alpha * s->q[i];
            s->z[i] = s->r[i] / (s->off[i + 1] - s->off[i]);
        }
        rz1 = dot_free(s, s->r, s->z);
        for (int m = 0; m < s->nfree; m++) {
            int i = s->order[m];
            s->p[i] = s->z[i] + rz1 / rz * s->p[i];
        }
        rz = rz1;
    }
    return sqrt(dot_free(s, s->r, s->r)) <= lim ? max_iter : -1;
}

/* One Gauss-Seidel sweep: each free vertex, in order, to the balance of its
 * springs (for the Hooke law this is the thesis's update with step 1/deg). */
static void gs_sweep(ParkeSpring *s, int law)
{
    for (int m = 0; m < s->nfree; m++) {
        int i = s->order[m];
        double sx = 0, sy = 0, d[2];
        int deg = s->off[i + 1] - s->off[i];
        for (int k = s->off[i]; k < s->off[i + 1]; k++) {
            int j = s->nb[k];
            edge_target(s, law, i, j, s->ne[k], d);
            sx += s->x[0][j] + d[0];
            sy += s->x[1][j] + d[1];
        }
        s->x[0][i] = sx / deg;
        s->x[1][i] = sy / deg;
    }
}

static double rhs_norm(const ParkeSpring *s)
{
    return sqrt(dot_free(s, s->b[0], s->b[0]) + dot_free(s, s->b[1], s->b[1]));
}

/* Hessians of E/2 per edge for the Hooke law: (1 - L/l) I + L/l^3 u u^T
 * (u the in-plane edge vector, l its 3-D length); indefinite where springs
 * are compressed, which the truncated CG of newton_cg() handles.  The
 * Jacobi preconditioner (into b[0], b[1]) uses the same blocks with their
 * eigenvalues clamped to >= HMIN, so that it stays positive. */
#define HMIN 1e-2
static void edge_hessians(ParkeSpring *s)
{
    for (int m = 0; m < s->nfree; m++)
        s->b[0][s->order[m]] = s->b[1][s->order[m]] = 0;
    for (int e = 0; e < s->nedges; e++) {
        int i = s->ea[e], j = s->eb[e];
        double ux = s->x[0][i] - s->x[0][j], uy = s->x[1][i] - s->x[1][j];
        double ez = s->ar[3 * i + 2] - s->ar[3 * j + 2], u2 = ux * ux + uy * uy;
        double l = sqrt(u2 + ez * ez), L = s->len[e], *h = s->he + 3 * e;
        double lp = 1, lu = 1, nx = 1, ny = 0;
        if (l > 1e-12 * (L + 1e-300)) {
            lp = 1 - L / l;
            lu = lp + L * u2 / (l * l * l);
        }
        if (u2 > 0)
            nx = ux / sqrt(u2), ny = uy / sqrt(u2);
        h[0] = lp + (lu - lp) * nx * nx;
        h[1] = (lu - lp) * nx * ny;
        h[2] = lp + (lu - lp) * ny * ny;
        double cp = fmax(lp, HMIN), cu = fmax(lu, HMIN);
        for (int k = 0; k < 2; k++) {
            int v = k ? j : i;
            if (s->state[v] == FREE)
                s->b[0][v] += cp + (cu - cp) * nx * nx, s->b[1][v] += cp + (cu - cp) * ny * ny;
        }
    }
}

/* y = H v over the free vertices (held ones do not move: v = 0 there). */
static void hessian_apply(const ParkeSpring *s, const double *v, double *y)
{
    for (int m = 0; m < s->nfree; m++)
        y[2 * s->order[m]] = y[2 * s->order[m] + 1] = 0;
    for (int e = 0; e < s->nedges; e++) {
        int i = s->ea[e], j = s->eb[e], fi = s->state[i] == FREE, fj = s->state[j] == FREE;
        if (!fi && !fj)
            continue;
        double dx = (fi ? v[2 * i] : 0) - (fj ? v[2 * j] : 0);
        double dy = (fi ? v[2 * i + 1] : 0) - (fj ? v[2 * j + 1] : 0);
        const double *h = s->he + 3 * e;
        double hx = h[0] * dx + h[1] * dy, hy = h[1] * dx + h[2] * dy;
        if (fi)
            y[2 * i] += hx, y[2 * i + 1] += hy;
        if (fj)
            y[2 * j] -= hx, y[2 * j + 1] -= hy;
    }
}

static double dot2(const ParkeSpring *s, const double *a, const double *b)
{
    double sum = 0;
    for (int m = 0; m < s->nfree; m++) {
        int i = s->order[m];
        sum += a[2 * i] * b[2 * i] + a[2 * i + 1] * b[2 * i + 1];
    }
    return sum;
}

/* Newton-CG (truncated): Jacobi-PCG on H dv = r (r holds the force on
 * entry) stopped at a relative residual rtol or at the first direction of
 * non-positive curvature, the iterate so far being a descent direction (the
 * preconditioned force when that happens at once).  Returns iterations. */
static int newton_cg(ParkeSpring *s, double rtol, int max_iter)
{
    double lim = rtol * sqrt(dot2(s, s->r, s->r)), rz = 0;
    int it = 0;
    for (int m = 0; m < s->nfree; m++) {
        int i = s->order[m];
        for (int a = 0; a < 2; a++) {
            s->dv[2 * i + a] = 0;
            s->z[2 * i + a] = s->p[2 * i + a] = s->r[2 * i + a] / s->b[a][i];
        }
    }
    rz = dot2(s, s->r, s->z);
    for (; it < max_iter && sqrt(dot2(s, s->r, s->r)) > lim; it++) {
        hessian_apply(s, s->p, s->q);
        double pq = dot2(s, s->p, s->q), alpha, rz1;
        if (!(pq > 0)) {
            if (it == 0)      /* negative curvature at once: steepest descent */
                memcpy(s->dv, s->p, sizeof(double) * 2 * (size_t)s->n);
            break;
        }
        alpha = rz / pq;
        for (int m = 0; m < s->nfree; m++)
            for (int a = 0, i = s->order[m]; a < 2; a++) {
                s->dv[2 * i + a] += alpha * s->p[2 * i + a];
                s->r[2 * i + a] -= alpha * s->q[2 * i + a];
                s->z[2 * i + a] = s->r[2 * i + a] / s->b[a][i];
            }
        rz1 = dot2(s, s->r, s->z);
        for (int m = 0; m < s->nfree; m++)
            for (int a = 0, i = s->order[m]; a < 2; a++)
                s->p[2 * i + a] = s->z[2 * i + a] + rz1 / rz * s->p[2 * i + a];
        rz = rz1;
    }
    return it;
}

/* Backtracking along dv to sufficient decrease of the Hooke energy
 * (Armijo; dE/dt = -2 F.dv); near the minimum, where energy differences
 * drown in rounding, a step that keeps the energy within rounding and
 * lowers the force norm f0 is taken as well. */
static int line_search(ParkeSpring *s, double e0, double f0)
{
    force_vec(s, PARKE_SPRING_HOOKE, s->q);
    double slope = 2 * dot2(s, s->q, s->dv);
    for (int m = 0; m < s->nfree; m++) {
        int i = s->order[m];
        s->xs[2 * i] = s->x[0][i], s->xs[2 * i + 1] = s->x[1][i];
    }
    for (double t = 1; t > 1e-6; t *= 0.5) {
        for (int m = 0; m < s->nfree; m++) {
            int i = s->order[m];
            s->x[0][i] = s->xs[2 * i] + t * s->dv[2 * i];
            s->x[1][i] = s->xs[2 * i + 1] + t * s->dv[2 * i + 1];
        }
        double e = spring_energy(s, PARKE_SPRING_HOOKE);
        if (e <= e0 - 1e-4 * t * slope ||
            (e <= e0 * (1 + 1e-13) && force_vec(s, PARKE_SPRING_HOOKE, NULL) < f0))
            return 0;
    }
    for (int m = 0; m < s->nfree; m++) {
        int i = s->order[m];
        s->x[0][i] = s->xs[2 * i], s->x[1][i] = s->xs[2 * i + 1];
    }
    return -1;
}

/* Newton on the Hooke energy from the current state, each step by
 * truncated CG, then a line search. */
static int solve_newton(ParkeSpring *s, const ParkeSpringSettings *set,
                        ParkeSpringStats *st, double lim)
{
    for (int o = 0; o < set->max_outer; o++) {
        double f = force_vec(s, PARKE_SPRING_HOOKE, s->r);
        if (f <= lim)
            return 0;
        st->outer++;
        edge_hessians(s);
        st->iterations += newton_cg(s, 1e-3, set->max_iter);
        if (line_search(s, spring_energy(s, PARKE_SPRING_HOOKE), f) < 0)
            break;            /* no descent left: at the precision limit */
    }
    return force_vec(s, PARKE_SPRING_HOOKE, NULL) <= lim ? 0 : PARKE_ERR(EAGAIN);
}

/* Linear law: one Laplacian solve per axis.  Hooke law: that solve as the
 * start, then Newton. */
static int solve_cg(ParkeSpring *s, const ParkeSpringSettings *set, ParkeSpringStats *st,
                    double lim)
{
    int ret = 0;
    build_rhs(s, PARKE_SPRING_LINEAR);
    for (int a = 0; a < 2; a++) {
        int it = cg_axis(s, s->x[a], s->b[a], set->tol, set->max_iter);
        st->iterations += it < 0 ? set->max_iter : it;
        if (it < 0)
            ret = PARKE_ERR(EAGAIN);
    }
    if (set->law == PARKE_SPRING_HOOKE)
        ret = solve_newton(s, set, st, lim);
    return ret;
}

static int solve_gs(ParkeSpring *s, const ParkeSpringSettings *set, ParkeSpringStats *st,
                    double lim)
{
    build_rhs(s, set->law);
    if (set->law == PARKE_SPRING_LINEAR)
        lim = set->tol * rhs_norm(s);
    for (int it = 0; it < set->max_iter; it++) {
        if (it % 4 == 0 && force_norm(s, set->law, NULL) <= lim)
            return 0;
        gs_sweep(s, set->law);
        st->iterations++;
    }
    return force_norm(s, set->law, NULL) <= lim ? 0 : PARKE_ERR(EAGAIN);
}

/* Every component with no held vertex follows the similarity transform of
 * the NEAREST solved vertices (by rest distance to its centroid). */
static void place_floating(ParkeSpring *s, double *pos)
{
    int nsolved = s->n - s->nfree;
    for (int i = 0; i < s->n; i++)
        nsolved -= s->state[i] == FLOAT;
    for (int seed = 0; seed < s->n; seed++) {
        if (s->state[seed] != FLOAT)
            continue;
        int *part = s->comp, np = 0, head = 0;
        double c[2] = {0, 0}, t[4] = {1, 0, 0, 0};
        s->state[seed] = 3;                      /* visited */
        part[np++] = seed;
        while (head < np) {
            int i = part[head++];
            c[0] += s->ar[3 * i], c[1] += s->ar[3 * i + 1];
            for (int k = s->off[i]; k < s->off[i + 1]; k++)
                if (s->state[s->nb[k]] == FLOAT) {
                    s->state[s->nb[k]] = 3;
                    part[np++] = s->nb[k];
                }
        }
        c[0] /= np, c[1] /= np;
        if (nsolved > 0) {
            int near[NEAREST], nn = 0;
            double dist[NEAREST];
            for (int j = 0; j < s->n; j++) {
                if (s->state[j] != FREE && s->state[j] != HELD)
                    continue;
                double dx = s->ar[3 * j] - c[0], dy = s->ar[3 * j + 1] - c[1];
                double d = dx * dx + dy * dy;
                int k = nn < NEAREST ? nn++ : NEAREST;
                while (k > 0 && dist[k - 1] > d) {
                    if (k < NEAREST)
                        dist[k] = dist[k - 1], near[k] = near[k - 1];
                    k--;
                }
                if (k < NEAREST)
                    dist[k] = d, near[k] = j;
            }
            similarity_fit(s->ar, pos, near, nn, t);
        }
        for (int m = 0; m < np; m++)
            apply_similarity(t, s->ar + 3 * part[m], pos + 3 * part[m]);
    }
    for (int i = 0; i < s->n; i++)
        if (s->state[i] == 3)
            s->state[i] = FLOAT;
}

static double coord_scale(const ParkeSpring *s)
{
    double m = 1;
    for (int i = 0; i < s->n; i++)
        m = fmax(m, fmax(fabs(s->ar[3 * i]), fabs(s->ar[3 * i + 1])));
    return m * sqrt((double)s->nfree);
}

static int check_input(const ParkeSpring *s, const ParkeSpringSettings *set,
                       const double *rest, const uint8_t *held, const double *pos)
{
    if (!s || !set || !rest || !held || !pos || set->max_iter < 1 ||
        set->max_iter > 10000000 || set->max_outer < 1 || set->max_outer > 100000 ||
        !(set->tol > 0) || !(set->outer_tol > 0) ||
        (unsigned)set->solver > PARKE_SPRING_GAUSS_SEIDEL ||
        (unsigned)set->law > PARKE_SPRING_HOOKE)
        return PARKE_ERR(EINVAL);
    for (int i = 0; i < s->n; i++) {
        if (!isfinite(rest[3 * i]) || !isfinite(rest[3 * i + 1]) || !isfinite(rest[3 * i + 2]))
            return PARKE_ERR(EINVAL);
        if (held[i] && (!isfinite(pos[3 * i]) || !isfinite(pos[3 * i + 1])))
            return PARKE_ERR(EINVAL);
    }
    return 0;
}

int parke_spring_solve(ParkeSpring *s, const ParkeSpringSettings *set,
                       const double *rest, const uint8_t *held, double *pos,
                       ParkeSpringStats *stats)
{
    ParkeSpringStats st = {0};
    int ret = check_input(s, set, rest, held, pos);
    if (ret)
        return ret;
    align_rest(s, set->align, rest, held, pos);
    classify(s, held);
    for (int i = 0; i < s->n; i++) {
        const double *src = held[i] ? pos + 3 * i : s->ar + 3 * i;
        s->x[0][i] = src[0];
        s->x[1][i] = src[1];
    }
    st.residual0 = force_norm(s, set->law, NULL);
    if (s->nfree > 0 && st.residual0 > 0) {
        /* the Hooke tolerance, floored near the rounding level of the
         * coordinates so that an exact start does not ask for the impossible */
        double lim = fmax(set->outer_tol * st.residual0, 1e-13 * coord_scale(s));
        ret = set->solver == PARKE_SPRING_CG ? solve_cg(s, set, &st, lim)
                                             : solve_gs(s, set, &st, lim);
    }
    st.residual = force_norm(s, set->law, &st.energy);
    for (int i = 0; i < s->n; i++) {
        st.floating += s->state[i] == FLOAT;
        pos[3 * i] = s->x[0][i];
        pos[3 * i + 1] = s->x[1][i];
        pos[3 * i + 2] = rest[3 * i + 2];
    }
    place_floating(s, pos);
    if (stats)
        *stats = st;
    return ret;
}
