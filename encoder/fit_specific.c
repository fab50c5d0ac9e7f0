/* The specific model from a fit (thesis §5.1-5.3), and the float -> fixed
 * conversion of the keyframe pose and AUs. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "delaunay_interp.h"
#include "fit_internal.h"
#include "fixed.h"
#include "parke/common.h"
#include "project.h"

#define PI 3.14159265358979323846

typedef struct Build {
    int n;
    double *base;     /* generic + SUs, model frame, mm */
    double *expr;     /* base + AUs: the face of the photo */
    double *cam;      /* expr in the camera frame at the fitted pose */
    double *pos;      /* camera frame after the local fit */
    double *off;      /* summed pixel offsets of major vertices */
    double *ppm;      /* pixels per mm at each vertex (depth dependent) */
    int *cnt;
    uint8_t *held;
    double r[9];
} Build;

static void build_free(Build *b)
{
    free(b->base);
    free(b->expr);
    free(b->cam);
    free(b->pos);
    free(b->off);
    free(b->ppm);
    free(b->cnt);
    free(b->held);
}

static int build_alloc(Build *b, int n)
{
    memset(b, 0, sizeof(*b));
    b->n = n;
    b->base = malloc(sizeof(double) * 3 * (size_t)n);
    b->expr = malloc(sizeof(double) * 3 * (size_t)n);
    b->cam = malloc(sizeof(double) * 3 * (size_t)n);
    b->pos = malloc(sizeof(double) * 3 * (size_t)n);
    b->off = calloc(2 * (size_t)n, sizeof(double));
    b->ppm = malloc(sizeof(double) * (size_t)n);
    b->cnt = calloc((size_t)n, sizeof(int));
    b->held = calloc((size_t)n, 1);
    if (b->base && b->expr && b->cam && b->pos && b->off && b->ppm && b->cnt && b->held)
        return 0;
    build_free(b);
    return PARKE_ERR(ENOMEM);
}

static void add_unit(const ParkeModel *m, int u, double c, double *v)
{
    const ParkeUnit *unit = &m->units[u];
    c = fmin(fmax(c, unit->min / 4096.0), unit->max / 4096.0);
    for (uint32_t i = 0; c != 0 && i < unit->count; i++) {
        const ParkeDisplacement *d = &unit->d[i];
        if (d->vertex >= m->nverts)
            continue;
        v[3 * d->vertex] += c * d->dx / 65536.0;
        v[3 * d->vertex + 1] += c * d->dy / 65536.0;
        v[3 * d->vertex + 2] += c * d->dz / 65536.0;
    }
}

/* base, expr and the camera frame at the fitted pose. */
static int pose_model(Build *b, const ParkeModel *m, const ParkeFitSettings *set,
                      const ParkeFitResult *fit)
{
    const ParkePosef *p = &fit->pose;
    for (int i = 0; i < b->n; i++) {
        b->base[3 * i] = m->verts[i].x / 65536.0;
        b->base[3 * i + 1] = m->verts[i].y / 65536.0;
        b->base[3 * i + 2] = m->verts[i].z / 65536.0;
    }
    for (uint32_t u = 0; u < m->nunits; u++)
        if (m->units[u].kind == PARKE_UNIT_SU)
            add_unit(m, (int)u, fit->unit[u], b->base);
    memcpy(b->expr, b->base, sizeof(double) * 3 * (size_t)b->n);
    for (uint32_t u = 0; u < m->nunits; u++)
        if (m->units[u].kind == PARKE_UNIT_AU)
            add_unit(m, (int)u, fit->unit[u], b->expr);
    parke_fit_rotation(p->yaw, p->pitch, p->roll, b->r, NULL);
    for (int i = 0; i < b->n; i++) {
        const double *e = b->expr + 3 * i;
        double *c = b->cam + 3 * i;
        for (int a = 0; a < 3; a++)
            c[a] = b->r[3 * a] * e[0] + b->r[3 * a + 1] * e[1] + b->r[3 * a + 2] * e[2];
        b->ppm[i] = p->scale;
        if (set->focal > 0) {
            double d = set->focal / p->scale + c[2];
            if (!(d > 0))
                return PARKE_ERR(EDOM);
            b->ppm[i] = set->focal / d;
        }
    }
    return 0;
}

/* Photo-plane error of landmark k at the fit (pixels), along the contour
 * normal only for a sliding jaw landmark. */
static int landmark_error(const Build *b, const ParkeBinding *bd, const float lm[2], int k,
                          const float all[PARKE_NUM_LANDMARKS][2], const ParkeFitSettings *set,
                          const ParkeFitResult *fit, double d[2])
{
    double p[3] = {0, 0, 0}, uv[2], n[2], t[2];
    for (int j = 0; j < 3; j++) {
        if (bd->w[j] && bd->v[j] >= b->n)
            return PARKE_ERR_DATA;
        for (int a = 0; a < 3 && bd->w[j]; a++)
            p[a] += bd->w[j] / 65536.0 * b->expr[3 * bd->v[j] + a];
    }
    if (parke_fit_project(&fit->pose, set->focal, p, uv, NULL, NULL))
        return PARKE_ERR(EDOM);
    d[0] = lm[0] - uv[0], d[1] = lm[1] - uv[1];
    if (k < PARKE_FIT_JAW_END && set->contour == PARKE_FIT_CONTOUR_SLIDING) {
        parke_fit_contour_frame(all, set->use, k, n, t);
        double dn = d[0] * n[0] + d[1] * n[1];
        d[0] = dn * n[0], d[1] = dn * n[1];
    }
    return 0;
}

/* W W^T for the bindings of the used landmarks (W: landmark x vertex
 * weights), with a small ridge for landmarks bound alike. */
static void binding_gram(const ParkeBinding *bind, const int *ks, int nk, double *g)
{
    double tr = 0;
    for (int a = 0; a < nk; a++)
        for (int c = 0; c < nk; c++) {
            const ParkeBinding *x = &bind[ks[a]], *y = &bind[ks[c]];
            double v = 0;
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    if (x->w[i] && y->w[j] && x->v[i] == y->v[j])
                        v += x->w[i] / 65536.0 * (y->w[j] / 65536.0);
            g[a * nk + c] = v;
            tr += a == c ? v : 0;
        }
    for (int a = 0; a < nk; a++)
        g[a * nk + a] += 1e-9 * tr / nk + 1e-300;
}

/* Offsets of the major vertices: the smallest vertex moves (pixels) that
 * put every used landmark exactly on its photo position (minimum norm
 * solution of W off = d, W the binding weights); targets into pos. */
static int major_offsets(Build *b, const ParkeModel *m, const float lm[PARKE_NUM_LANDMARKS][2],
                         const ParkeFitSettings *set, const ParkeFitResult *fit)
{
    ParkeBinding bind[PARKE_NUM_LANDMARKS];
    int ks[PARKE_NUM_LANDMARKS], nk = 0, majors = 0, ret = 0;
    double d[2][PARKE_NUM_LANDMARKS], e[2] = {0, 0};
    double *g = malloc(sizeof(double) * 2 * PARKE_NUM_LANDMARKS * PARKE_NUM_LANDMARKS);
    if (!g)
        return PARKE_ERR(ENOMEM);
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++) {
        bind[k] = m->landmarks[k];
        /* a marched jaw landmark stands for its silhouette vertex */
        if (k < PARKE_FIT_JAW_END && fit->contour[k] >= 0 && fit->contour[k] < b->n)
            bind[k] = (ParkeBinding){{(uint16_t)fit->contour[k], 0, 0}, {65536, 0, 0}};
    }
    for (int k = 0; k < PARKE_NUM_LANDMARKS && !ret; k++) {
        if (!parke_fit_used(set->use, k))
            continue;
        ret = landmark_error(b, &bind[k], lm[k], k, lm, set, fit, e);
        d[0][nk] = e[0], d[1][nk] = e[1];
        ks[nk++] = k;
    }
    for (int a = 0; a < 2 && !ret; a++) {
        binding_gram(bind, ks, nk, g);
        ret = parke_fit_cholesky_solve(g, d[a], nk) ? PARKE_ERR_DATA : 0;
    }
    free(g);
    for (int c = 0; c < nk && !ret; c++) {
        const ParkeBinding *bd = &bind[ks[c]];
        for (int j = 0; j < 3; j++) {
            int v = bd->v[j];
            if (!bd->w[j])
                continue;
            b->off[2 * v] += bd->w[j] / 65536.0 * d[0][c];
            b->off[2 * v + 1] += bd->w[j] / 65536.0 * d[1][c];
            majors += b->cnt[v]++ == 0;
        }
    }
    for (int i = 0; i < b->n && !ret; i++) {
        double *q = b->pos + 3 * i;
        memcpy(q, b->cam + 3 * i, sizeof(double) * 3);
        if (!b->cnt[i])
            continue;
        b->held[i] = 1;
        q[0] += b->off[2 * i] / b->ppm[i];
        q[1] += b->off[2 * i + 1] / b->ppm[i];
    }
    return ret ? ret : majors;
}

static int relax_springs(Build *b, const ParkeModel *m, const ParkeFitSettings *set,
                         ParkeFitSpecificStats *st)
{
    ParkeSpring *sp = NULL;
    uint16_t *tris = malloc(sizeof(uint16_t) * 3 * (m->ntris + 1));
    if (!tris)
        return PARKE_ERR(ENOMEM);
    for (uint32_t t = 0; t < m->ntris; t++)
        for (int j = 0; j < 3; j++)
            tris[3 * t + j] = m->tris[t].v[j];
    int ret = parke_spring_create(&sp, b->n, tris, (int)m->ntris);
    free(tris);
    if (ret)
        return ret;
    ret = parke_spring_solve(sp, &set->spring, b->cam, b->held, b->pos, &st->spring);
    parke_spring_free(&sp);
    return ret == PARKE_ERR(EAGAIN) ? 0 : ret;   /* the last iterate is usable */
}

static int interpolate_delaunay(Build *b, const ParkeFitSettings *set, const ParkeFitResult *fit,
                                int majors, ParkeFitSpecificStats *st)
{
    ParkeDelaunayInterpStats ds = {0};
    double *ctl = malloc(sizeof(double) * 4 * (size_t)(majors + 1));
    int k = 0, ret;
    if (!ctl)
        return PARKE_ERR(ENOMEM);
    for (int i = 0; i < b->n; i++)
        if (b->held[i]) {
            ctl[2 * k] = b->cam[3 * i], ctl[2 * k + 1] = b->cam[3 * i + 1];
            ctl[2 * (majors + k)] = b->pos[3 * i];
            ctl[2 * (majors + k) + 1] = b->pos[3 * i + 1];
            k++;
        }
    /* a 1/16-pixel grid at the head's scale */
    ret = parke_delaunay_interp(ctl, ctl + 2 * majors, majors, 16 * fit->pose.scale,
                                b->cam, b->pos, b->n, 3, &ds);
    free(ctl);
    for (int i = 0; !ret && i < b->n; i++)
        if (b->held[i]) {
            b->pos[3 * i] = b->cam[3 * i] + b->off[2 * i] / b->ppm[i];
            b->pos[3 * i + 1] = b->cam[3 * i + 1] + b->off[2 * i + 1] / b->ppm[i];
        }
    st->outside = b->n - ds.inside;
    (void)set;
    return ret;
}

/* Front-facing triangles (positive projected area at the fitted model)
 * whose projection turned over in the local fit. */
static int count_flipped(const Build *b, const ParkeModel *m)
{
    int n = 0;
    for (uint32_t t = 0; t < m->ntris; t++) {
        const uint16_t *v = m->tris[t].v;
        double a0 = 0, a1 = 0;
        const double *p[2] = {b->cam, b->pos};
        for (int k = 0; k < 2; k++) {
            const double *x = p[k] + 3 * v[0], *y = p[k] + 3 * v[1], *z = p[k] + 3 * v[2];
            double a = (y[0] - x[0]) * (z[1] - x[1]) - (y[1] - x[1]) * (z[0] - x[0]);
            *(k ? &a1 : &a0) = a;
        }
        n += a0 > 0 && a1 <= 0;
    }
    return n;
}

/* Back to the model frame, without the photo's expression. */
static void unpose(const Build *b, double *verts, ParkeFitSpecificStats *st)
{
    for (int i = 0; i < b->n; i++) {
        const double *c = b->pos + 3 * i;
        double *v = verts + 3 * i, d2 = 0;
        for (int a = 0; a < 3; a++) {
            double p = b->r[a] * c[0] + b->r[3 + a] * c[1] + b->r[6 + a] * c[2];
            v[a] = p - (b->expr[3 * i + a] - b->base[3 * i + a]);
            d2 += (v[a] - b->base[3 * i + a]) * (v[a] - b->base[3 * i + a]);
        }
        st->max_move = fmax(st->max_move, sqrt(d2));
    }
}

int parke_fit_specific_vertices(const ParkeModel *m, const float lm[PARKE_NUM_LANDMARKS][2],
                                const ParkeFitSettings *set, const ParkeFitResult *fit,
                                double *verts, ParkeFitSpecificStats *stats)
{
    ParkeFitSpecificStats st = {0};
    Build b;
    double scale;
    if (!m || !set || !fit || !verts || m->nverts < 1 || m->nverts > PARKE_MAX_VERTICES ||
        !m->verts || (m->ntris && !m->tris) || m->nunits > PARKE_MAX_UNITS ||
        !(fit->pose.scale > 0))
        return PARKE_ERR(EINVAL);
    int ret = parke_fit_check_landmarks(lm, set->use, &scale);
    if (ret || (ret = build_alloc(&b, (int)m->nverts)))
        return ret;
    ret = pose_model(&b, m, set, fit);
    if (!ret)
        ret = st.majors = major_offsets(&b, m, lm, set, fit);
    if (ret > 0)
        ret = set->interp == PARKE_FIT_INTERP_DELAUNAY
                  ? interpolate_delaunay(&b, set, fit, st.majors, &st)
                  : relax_springs(&b, m, set, &st);
    else if (ret == 0)
        ret = PARKE_ERR_DATA;                      /* no landmark is on the mesh */
    if (!ret) {
        st.flipped = count_flipped(&b, m);
        unpose(&b, verts, &st);
        if (stats)
            *stats = st;
    }
    build_free(&b);
    return ret;
}

static int32_t quantise(double v, double unit)
{
    double q = floor(v * unit + 0.5);
    return (int32_t)fmin(fmax(q, -2147483647.0), 2147483647.0);
}

int parke_fit_specific(const ParkeModel *m, const float lm[PARKE_NUM_LANDMARKS][2],
                       const ParkeFitSettings *set, const ParkeFitResult *fit,
                       ParkeModel **out, ParkeFitSpecificStats *stats)
{
    if (!out || !m)
        return PARKE_ERR(EINVAL);
    *out = NULL;
    if (m->nverts < 1 || m->nverts > PARKE_MAX_VERTICES)
        return PARKE_ERR(EINVAL);
    double *v = malloc(sizeof(double) * 3 * m->nverts);
    ParkeModel *s = NULL;
    if (!v)
        return PARKE_ERR(ENOMEM);
    int ret = parke_fit_specific_vertices(m, lm, set, fit, v, stats);
    for (uint32_t i = 0; !ret && i < 3 * m->nverts; i++)
        if (!(fabs(v[i]) * 65536.0 <= PARKE_COORD_LIMIT))
            ret = PARKE_ERR_LIMIT;
    if (!ret)
        ret = parke_model_clone(m, &s);
    for (uint32_t i = 0; !ret && i < m->nverts; i++) {
        s->verts[i].x = quantise(v[3 * i], 65536.0);
        s->verts[i].y = quantise(v[3 * i + 1], 65536.0);
        s->verts[i].z = quantise(v[3 * i + 2], 65536.0);
    }
    free(v);
    if (!ret)
        *out = s;
    return ret;
}

int parke_fit_to_fixed(const ParkeModel *m, const ParkeFitResult *fit, ParkePose *pose,
                       int32_t *au_q12, int nau)
{
    if (!m || !fit || !pose || nau < 0 || (nau > 0 && !au_q12) ||
        !isfinite(fit->pose.yaw) || !isfinite(fit->pose.pitch) ||
        !isfinite(fit->pose.roll) || !isfinite(fit->pose.tx) || !isfinite(fit->pose.ty) ||
        !(fit->pose.scale > 0) || !isfinite(fit->pose.scale))
        return PARKE_ERR(EINVAL);
    ParkePosef p = fit->pose;
    double *ang[3] = {&p.yaw, &p.pitch, &p.roll};
    for (int a = 0; a < 3; a++) {
        double x = remainder(*ang[a], 2 * PI);
        *ang[a] = fmin(fmax(x, -PI / 2), PI / 2);
    }
    parke_pose_quantise(&p, pose);
    if (pose->scale < 1)
        pose->scale = 1;
    for (int u = 0; u < nau; u++) {
        const ParkeUnit *unit = (uint32_t)u < m->nunits ? &m->units[u] : NULL;
        au_q12[u] = 0;
        if (unit && unit->kind == PARKE_UNIT_AU)
            au_q12[u] = parke_clamp(quantise(fit->unit[u], 4096.0), unit->min, unit->max);
    }
    return 0;
}
