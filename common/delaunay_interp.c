/* Delaunay interpolation (delaunay_interp.h). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "delaunay.h"
#include "delaunay_interp.h"
#include "parke/common.h"

static double orient(const double *p, int a, int b, int c)
{
    return (p[2 * b] - p[2 * a]) * (p[2 * c + 1] - p[2 * a + 1]) -
           (p[2 * b + 1] - p[2 * a + 1]) * (p[2 * c] - p[2 * a]);
}

/* Barycentric coordinates of q in triangle t of p; 1 if inside. */
static int barycentric(const double *p, const uint16_t *t, const double q[2], double l[3])
{
    double ax = p[2 * t[0]], ay = p[2 * t[0] + 1];
    double ux = p[2 * t[1]] - ax, uy = p[2 * t[1] + 1] - ay;
    double vx = p[2 * t[2]] - ax, vy = p[2 * t[2] + 1] - ay;
    double det = ux * vy - uy * vx, qx = q[0] - ax, qy = q[1] - ay;
    double eps = 1e-9;
    if (det == 0)
        return 0;
    l[1] = (qx * vy - qy * vx) / det;
    l[2] = (ux * qy - uy * qx) / det;
    l[0] = 1 - l[1] - l[2];
    return l[0] >= -eps && l[1] >= -eps && l[2] >= -eps;
}

static int triangulate(const double *after, int n, double quantum, uint16_t *tris)
{
    int32_t *pts = malloc(sizeof(int32_t) * 2 * (size_t)n);
    if (!pts)
        return PARKE_ERR(ENOMEM);
    for (int i = 0; i < 2 * n; i++) {
        double v = nearbyint(after[i] * quantum);
        if (!(fabs(v) < PARKE_DELAUNAY_MAX_COORD)) {
            free(pts);
            return PARKE_ERR_LIMIT;
        }
        pts[i] = (int32_t)v;
    }
    int nt = parke_delaunay(pts, n, tris, 2 * n);
    free(pts);
    return nt;
}

static void map_point(const double *before, const double *after, const uint16_t *tris,
                      int nt, const uint8_t *flip, const double *in, double *out,
                      ParkeDelaunayInterpStats *st)
{
    double q[2] = {in[0], in[1]}, l[3];
    int hit = -1;
    for (int t = 0; t < nt; t++) {
        double lt[3];
        if (!barycentric(before, tris + 3 * t, q, lt))
            continue;
        if (hit < 0 || (flip[hit] && !flip[t])) {
            hit = t;
            l[0] = lt[0], l[1] = lt[1], l[2] = lt[2];
        }
        if (!flip[t])
            break;
    }
    if (hit < 0) {
        out[0] = q[0], out[1] = q[1];
        return;
    }
    const uint16_t *t = tris + 3 * hit;
    st->inside++;
    st->in_flipped += flip[hit];
    out[0] = l[0] * after[2 * t[0]] + l[1] * after[2 * t[1]] + l[2] * after[2 * t[2]];
    out[1] = l[0] * after[2 * t[0] + 1] + l[1] * after[2 * t[1] + 1] + l[2] * after[2 * t[2] + 1];
}

int parke_delaunay_interp(const double *before, const double *after, int nctrl,
                          double quantum, const double *in, double *out, int npts,
                          int stride, ParkeDelaunayInterpStats *stats)
{
    ParkeDelaunayInterpStats st = {0};
    if (!before || !after || nctrl < 3 || nctrl > 65536 || npts < 0 || stride < 2 ||
        (npts > 0 && (!in || !out)) || !(quantum > 0) || !isfinite(quantum))
        return PARKE_ERR(EINVAL);
    for (int i = 0; i < 2 * nctrl; i++)
        if (!isfinite(before[i]) || !isfinite(after[i]))
            return PARKE_ERR(EINVAL);
    for (int i = 0; i < npts; i++)
        if (!isfinite(in[(size_t)stride * i]) || !isfinite(in[(size_t)stride * i + 1]))
            return PARKE_ERR(EINVAL);
    uint16_t *tris = malloc(sizeof(uint16_t) * 6 * (size_t)nctrl);
    uint8_t *flip = malloc(2 * (size_t)nctrl);
    if (!tris || !flip) {
        free(tris);
        free(flip);
        return PARKE_ERR(ENOMEM);
    }
    int nt = triangulate(after, nctrl, quantum, tris);
    for (int t = 0; t < nt; t++) {
        flip[t] = orient(before, tris[3 * t], tris[3 * t + 1], tris[3 * t + 2]) <= 0;
        st.flipped += flip[t];
    }
    st.ntris = nt > 0 ? nt : 0;
    for (int i = 0; nt > 0 && i < npts; i++)
        map_point(before, after, tris, nt, flip, in + (size_t)stride * i,
                  out + (size_t)stride * i, &st);
    free(tris);
    free(flip);
    if (nt < 0)
        return nt;
    if (stats)
        *stats = st;
    return 0;
}
