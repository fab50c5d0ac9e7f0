/* Landmark points of the model as functions of the units; landmark checks. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit_internal.h"
#include "parke/common.h"

void parke_fit_default_settings(ParkeFitSettings *s)
{
    memset(s, 0, sizeof(*s));
    s->focal = 0;
    s->fit_su = 1;
    s->fit_au = 1;
    s->sigma_lm = 0.025;
    s->sigma_su = 1.0;
    s->sigma_au = 0.5;
    s->au_min = 0;
    s->contour = PARKE_FIT_CONTOUR_SLIDING;
    s->contour_normal = 1.0;
    s->contour_tangent = 0.1;
    s->contour_march = 1;
    s->robust = 3.0;
    s->max_iter = 60;
    s->interp = PARKE_FIT_INTERP_SPRING;
    parke_spring_default_settings(&s->spring);
    s->use = NULL;
}

/* Add w * (displacement of unit u at vertex v) to every landmark bound to v;
 * first[v] / next[] chain the (landmark, slot) pairs bound to a vertex. */
static void spread(ParkeFitLmModel *lmm, const ParkeModel *m, const int *first,
                   const int *next, int u, const ParkeDisplacement *d)
{
    for (int c = first[d->vertex]; c >= 0; c = next[c]) {
        int k = c / 3;
        double w = m->landmarks[k].w[c % 3] / 65536.0 / 65536.0;
        double *out = lmm->disp + ((size_t)k * lmm->nunits + u) * 3;
        out[0] += w * d->dx;
        out[1] += w * d->dy;
        out[2] += w * d->dz;
    }
}

int parke_fit_lmodel_init(const ParkeModel *m, ParkeFitLmModel *lmm)
{
    memset(lmm, 0, sizeof(*lmm));
    if (!m || m->nverts == 0 || !m->verts || m->nunits > PARKE_MAX_UNITS)
        return PARKE_ERR(EINVAL);
    int nu = (int)m->nunits, ret = 0;
    int *first = malloc(sizeof(int) * m->nverts), next[3 * PARKE_NUM_LANDMARKS];
    lmm->nunits = nu;
    lmm->disp = calloc((size_t)PARKE_NUM_LANDMARKS * (nu + 1) * 3, sizeof(double));
    if (!first || !lmm->disp) {
        free(first);
        parke_fit_lmodel_free(lmm);
        return PARKE_ERR(ENOMEM);
    }
    for (uint32_t v = 0; v < m->nverts; v++)
        first[v] = -1;
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++) {
        const ParkeBinding *b = &m->landmarks[k];
        for (int j = 0; j < 3; j++) {
            double w = b->w[j] / 65536.0;
            next[3 * k + j] = -1;
            if (b->w[j] == 0)
                continue;
            if (b->v[j] >= m->nverts) {
                ret = PARKE_ERR_DATA;
                continue;
            }
            const ParkeVec3i *p = &m->verts[b->v[j]];
            lmm->base[k][0] += w * p->x / 65536.0;
            lmm->base[k][1] += w * p->y / 65536.0;
            lmm->base[k][2] += w * p->z / 65536.0;
            next[3 * k + j] = first[b->v[j]];
            first[b->v[j]] = 3 * k + j;
        }
    }
    for (int u = 0; u < nu && !ret; u++) {
        const ParkeUnit *unit = &m->units[u];
        lmm->kind[u] = unit->kind;
        lmm->lo[u] = unit->min / 4096.0;
        lmm->hi[u] = unit->max / 4096.0;
        for (uint32_t i = 0; i < unit->count; i++)
            if (unit->d[i].vertex < m->nverts)
                spread(lmm, m, first, next, u, &unit->d[i]);
    }
    free(first);
    if (ret)
        parke_fit_lmodel_free(lmm);
    return ret;
}

void parke_fit_lmodel_free(ParkeFitLmModel *lmm)
{
    free(lmm->disp);
    lmm->disp = NULL;
}

void parke_fit_lmodel_point(const ParkeFitLmModel *lmm, const double *unit, int k, double p[3])
{
    const double *d = lmm->disp + (size_t)k * lmm->nunits * 3;
    p[0] = lmm->base[k][0], p[1] = lmm->base[k][1], p[2] = lmm->base[k][2];
    for (int u = 0; unit && u < lmm->nunits; u++, d += 3) {
        if (unit[u] == 0)
            continue;
        p[0] += unit[u] * d[0];
        p[1] += unit[u] * d[1];
        p[2] += unit[u] * d[2];
    }
}

int parke_fit_check_landmarks(const float lm[PARKE_NUM_LANDMARKS][2], const uint8_t *use,
                              double *scale)
{
    double mx = 0, my = 0, sxx = 0, sxy = 0, syy = 0;
    int n = 0;
    if (!lm)
        return PARKE_ERR(EINVAL);
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++) {
        if (!parke_fit_used(use, k))
            continue;
        if (!isfinite(lm[k][0]) || !isfinite(lm[k][1]) || fabsf(lm[k][0]) > 1e6f ||
            fabsf(lm[k][1]) > 1e6f)
            return PARKE_ERR(EINVAL);
        mx += lm[k][0], my += lm[k][1], n++;
    }
    if (n < 6)
        return PARKE_ERR_DATA;
    mx /= n, my /= n;
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++) {
        if (!parke_fit_used(use, k))
            continue;
        double dx = lm[k][0] - mx, dy = lm[k][1] - my;
        sxx += dx * dx / n, sxy += dx * dy / n, syy += dy * dy / n;
    }
    /* smaller eigenvalue of the covariance: the spread across the best line */
    double tr = sxx + syy, det = sxx * syy - sxy * sxy;
    double lmin = tr / 2 - sqrt(fmax(0, tr * tr / 4 - det));
    if (!(tr > 1e-6) || !(lmin > 1e-4 * tr))
        return PARKE_ERR_DATA;
    *scale = 2 * sqrt(tr);
    if (parke_fit_used(use, 36) && parke_fit_used(use, 45)) {
        double d = hypot(lm[36][0] - lm[45][0], lm[36][1] - lm[45][1]);
        if (d > 1e-3 * *scale)
            *scale = d;
    }
    return 0;
}

void parke_fit_contour_frame(const float lm[PARKE_NUM_LANDMARKS][2], const uint8_t *use,
                             int k, double n[2], double t[2])
{
    int a = k, b = k;
    while (a > 0 && (a == k || !parke_fit_used(use, a)))
        a--;
    while (b < PARKE_FIT_JAW_END - 1 && (b == k || !parke_fit_used(use, b)))
        b++;
    if (!parke_fit_used(use, a))
        a = k;
    if (!parke_fit_used(use, b))
        b = k;
    double dx = lm[b][0] - lm[a][0], dy = lm[b][1] - lm[a][1], l = hypot(dx, dy);
    if (!(l > 0))
        dx = 1, dy = 0, l = 1;
    t[0] = dx / l, t[1] = dy / l;
    n[0] = -t[1], n[1] = t[0];
}
