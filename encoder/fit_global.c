/* The global fit of thesis eq. 5.1-5.3 and the starting poses of the full
 * fit. */
#include <math.h>

#include "fit_internal.h"
#include "parke/common.h"

typedef struct Pairs {
    int n;
    double v[PARKE_NUM_LANDMARKS][2];   /* model, centred */
    double p[PARKE_NUM_LANDMARKS][2];   /* photo, centred */
    double vm[2], pm[2];                /* the centres */
} Pairs;

/* Residual of eq. 5.1 with s1, s2, t1, t2 at their optimum for theta (the
 * two 1-D regressions); s gets s1, s2. */
static double reduced_error(const Pairs *q, double theta, double s[2])
{
    double c = cos(theta), sn = sin(theta), pu[2] = {0, 0}, uu[2] = {0, 0}, pp = 0;
    for (int i = 0; i < q->n; i++) {
        double u0 = c * q->v[i][0] - sn * q->v[i][1], u1 = sn * q->v[i][0] + c * q->v[i][1];
        pu[0] += q->p[i][0] * u0, uu[0] += u0 * u0;
        pu[1] += q->p[i][1] * u1, uu[1] += u1 * u1;
        pp += q->p[i][0] * q->p[i][0] + q->p[i][1] * q->p[i][1];
    }
    for (int a = 0; a < 2; a++) {
        s[a] = uu[a] > 0 ? pu[a] / uu[a] : 0;
        pp -= s[a] * pu[a];
    }
    return pp;
}

/* theta minimising the reduced error: closed-form similarity angle as the
 * centre of a +-0.6 rad bracket, a coarse scan for the best sub-bracket, then
 * golden-section search. */
static double best_theta(const Pairs *q)
{
    double a = 0, b = 0, s[2];
    for (int i = 0; i < q->n; i++) {
        a += q->v[i][0] * q->p[i][0] + q->v[i][1] * q->p[i][1];
        b += q->v[i][0] * q->p[i][1] - q->v[i][1] * q->p[i][0];
    }
    double t0 = atan2(b, a), step = 0.05, best = t0, eb = reduced_error(q, t0, s);
    for (int k = -12; k <= 12; k++) {
        double e = reduced_error(q, t0 + k * step, s);
        if (e < eb)
            eb = e, best = t0 + k * step;
    }
    const double g = 0.6180339887498949;
    double lo = best - step, hi = best + step;
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = reduced_error(q, x1, s), f2 = reduced_error(q, x2, s);
    while (hi - lo > 1e-10) {
        if (f1 < f2) {
            hi = x2, x2 = x1, f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = reduced_error(q, x1, s);
        } else {
            lo = x1, x1 = x2, f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = reduced_error(q, x2, s);
        }
    }
    return (lo + hi) / 2;
}

int parke_fit_global(const ParkeModel *m, const float lm[PARKE_NUM_LANDMARKS][2],
                     const ParkeFitSettings *set, double yaw, double pitch,
                     ParkeFitGlobal *g)
{
    const uint8_t *use = set ? set->use : NULL;
    ParkeFitLmModel lmm;
    Pairs q = {0};
    double r[9], scale, s[2];
    if (!m || !g || !isfinite(yaw) || !isfinite(pitch))
        return PARKE_ERR(EINVAL);
    int ret = parke_fit_check_landmarks(lm, use, &scale);
    if (ret || (ret = parke_fit_lmodel_init(m, &lmm)))
        return ret;
    parke_fit_rotation(yaw, pitch, 0, r, NULL);
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++) {
        if (!parke_fit_used(use, k))
            continue;
        const double *b = lmm.base[k];
        for (int a = 0; a < 2; a++) {
            q.v[q.n][a] = r[3 * a] * b[0] + r[3 * a + 1] * b[1] + r[3 * a + 2] * b[2];
            q.p[q.n][a] = lm[k][a];
            q.vm[a] += q.v[q.n][a];
            q.pm[a] += q.p[q.n][a];
        }
        q.n++;
    }
    parke_fit_lmodel_free(&lmm);
    for (int i = 0; i < q.n; i++)
        for (int a = 0; a < 2; a++) {
            q.v[i][a] -= q.vm[a] / q.n;
            q.p[i][a] -= q.pm[a] / q.n;
        }
    g->yaw = yaw, g->pitch = pitch;
    g->theta = best_theta(&q);
    double err = reduced_error(&q, g->theta, s), c = cos(g->theta), sn = sin(g->theta);
    double vx = q.vm[0] / q.n, vy = q.vm[1] / q.n;
    g->s1 = s[0], g->s2 = s[1];
    g->t1 = q.pm[0] / q.n - s[0] * (c * vx - sn * vy);
    g->t2 = q.pm[1] / q.n - s[1] * (sn * vx + c * vy);
    g->sz = sqrt(fabs(s[0] * s[1]));
    g->rms = sqrt(fmax(0, err) / q.n);
    if (!(fabs(g->s1) > 0) || !(fabs(g->s2) > 0))
        return PARKE_ERR_DATA;
    return 0;
}

/* Inverse of a 3x3 matrix; 0 or -1 when (near) singular. */
static int inv3(const double a[9], double o[9])
{
    double c[9] = {
        a[4] * a[8] - a[5] * a[7], a[2] * a[7] - a[1] * a[8], a[1] * a[5] - a[2] * a[4],
        a[5] * a[6] - a[3] * a[8], a[0] * a[8] - a[2] * a[6], a[2] * a[3] - a[0] * a[5],
        a[3] * a[7] - a[4] * a[6], a[1] * a[6] - a[0] * a[7], a[0] * a[4] - a[1] * a[3],
    };
    double det = a[0] * c[0] + a[1] * c[3] + a[2] * c[6], norm = 0;
    for (int i = 0; i < 9; i++)
        norm = fmax(norm, fabs(a[i]));
    if (!(fabs(det) > 1e-12 * norm * norm * norm))
        return -1;
    for (int i = 0; i < 9; i++)
        o[i] = c[i] / det;
    return 0;
}

int parke_fit_affine_pose(const ParkeFitLmModel *lmm, const float lm[PARKE_NUM_LANDMARKS][2],
                          const uint8_t *use, ParkePosef *pose)
{
    double bm[3] = {0}, qm[2] = {0}, bb[9] = {0}, qb[6] = {0}, ib[9], mm[6];
    int n = 0;
    for (int k = PARKE_FIT_JAW_END; k < PARKE_NUM_LANDMARKS; k++)
        if (parke_fit_used(use, k)) {
            for (int a = 0; a < 3; a++)
                bm[a] += lmm->base[k][a];
            qm[0] += lm[k][0], qm[1] += lm[k][1], n++;
        }
    if (n < 6)
        return PARKE_ERR_DATA;
    for (int a = 0; a < 3; a++)
        bm[a] /= n;
    qm[0] /= n, qm[1] /= n;
    for (int k = PARKE_FIT_JAW_END; k < PARKE_NUM_LANDMARKS; k++) {
        if (!parke_fit_used(use, k))
            continue;
        double b[3] = {lmm->base[k][0] - bm[0], lmm->base[k][1] - bm[1], lmm->base[k][2] - bm[2]};
        double q[2] = {lm[k][0] - qm[0], lm[k][1] - qm[1]};
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++)
                bb[3 * i + j] += b[i] * b[j];
            qb[i] += q[0] * b[i], qb[3 + i] += q[1] * b[i];
        }
    }
    if (inv3(bb, ib))
        return PARKE_ERR_DATA;
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 3; j++)
            mm[3 * i + j] = qb[3 * i] * ib[j] + qb[3 * i + 1] * ib[3 + j] + qb[3 * i + 2] * ib[6 + j];
    /* nearest scaled rotation rows: (M M^T)^(-1/2) M */
    double a = mm[0] * mm[0] + mm[1] * mm[1] + mm[2] * mm[2];
    double b = mm[0] * mm[3] + mm[1] * mm[4] + mm[2] * mm[5];
    double c = mm[3] * mm[3] + mm[4] * mm[4] + mm[5] * mm[5];
    double det = a * c - b * b;
    if (!(det > 1e-12 * (a + c) * (a + c)))
        return PARKE_ERR_DATA;
    double d = sqrt(det), tau = sqrt(a + c + 2 * d);
    double s11 = (a + d) / tau, s12 = b / tau, s22 = (c + d) / tau, sd = s11 * s22 - s12 * s12;
    double i11 = s22 / sd, i12 = -s12 / sd, i22 = s11 / sd, r[9];
    for (int j = 0; j < 3; j++) {
        r[j] = i11 * mm[j] + i12 * mm[3 + j];
        r[3 + j] = i12 * mm[j] + i22 * mm[3 + j];
    }
    r[6] = r[1] * r[5] - r[2] * r[4];
    r[7] = r[2] * r[3] - r[0] * r[5];
    r[8] = r[0] * r[4] - r[1] * r[3];
    parke_fit_euler(r, &pose->yaw, &pose->pitch, &pose->roll);
    /* the singular values of M are the square roots of the eigenvalues of M M^T */
    pose->scale = (sqrt((a + c) / 2 + sqrt((a - c) * (a - c) / 4 + b * b)) +
                   sqrt(fmax(0, (a + c) / 2 - sqrt((a - c) * (a - c) / 4 + b * b)))) / 2;
    pose->tx = qm[0] - pose->scale * (r[0] * bm[0] + r[1] * bm[1] + r[2] * bm[2]);
    pose->ty = qm[1] - pose->scale * (r[3] * bm[0] + r[4] * bm[1] + r[5] * bm[2]);
    return pose->scale > 0 ? 0 : PARKE_ERR_DATA;
}

void parke_fit_frontal_pose(const ParkeFitLmModel *lmm, const float lm[PARKE_NUM_LANDMARKS][2],
                            const uint8_t *use, ParkePosef *pose)
{
    double vm[2] = {0}, pm[2] = {0}, a = 0, b = 0, var = 0;
    int n = 0;
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++)
        if (parke_fit_used(use, k)) {
            vm[0] += lmm->base[k][0], vm[1] += lmm->base[k][1];
            pm[0] += lm[k][0], pm[1] += lm[k][1], n++;
        }
    n = n ? n : 1;
    vm[0] /= n, vm[1] /= n, pm[0] /= n, pm[1] /= n;
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++) {
        if (!parke_fit_used(use, k))
            continue;
        double vx = lmm->base[k][0] - vm[0], vy = lmm->base[k][1] - vm[1];
        double px = lm[k][0] - pm[0], py = lm[k][1] - pm[1];
        a += vx * px + vy * py, b += vx * py - vy * px, var += vx * vx + vy * vy;
    }
    pose->yaw = pose->pitch = 0;
    pose->roll = atan2(b, a);
    pose->scale = var > 0 ? hypot(a, b) / var : 1;
    if (!(pose->scale > 0))
        pose->scale = 1;
    double c = cos(pose->roll), s = sin(pose->roll);
    pose->tx = pm[0] - pose->scale * (c * vm[0] - s * vm[1]);
    pose->ty = pm[1] - pose->scale * (s * vm[0] + c * vm[1]);
}
