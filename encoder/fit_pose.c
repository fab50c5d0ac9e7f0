/* The full fit: pose, SUs and AUs to the landmarks by Levenberg-Marquardt
 * with Tikhonov priors and box constraints (docs/fitting.md). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit_internal.h"
#include "parke/common.h"

#define NPOSE 6
#define MAXP (NPOSE + PARKE_MAX_UNITS)
#define MAXR (2 * PARKE_NUM_LANDMARKS + PARKE_MAX_UNITS)
#define ANGLE_MAX 1.5      /* yaw, pitch within about +-86 degrees */

typedef struct Problem {
    ParkeFitLmModel *lmm;
    const ParkeFitContourSet *cs;  /* contour marching, or NULL */
    int32_t contour[PARKE_FIT_JAW_END];
    const float (*lm)[2];
    const ParkeFitSettings *set;
    double sigma;                  /* landmark noise, pixels */
    int nact, act[PARKE_MAX_UNITS];/* fitted units */
    double unit[PARKE_MAX_UNITS];  /* all intensities */
    double lo[MAXP], hi[MAXP];     /* box of every parameter */
    double jn[PARKE_FIT_JAW_END][2], jt[PARKE_FIT_JAW_END][2];
    double cost;                   /* objective at the last residuals() */
} Problem;

static void unpack(Problem *pb, const double *x, ParkePosef *pose)
{
    pose->yaw = x[0], pose->pitch = x[1], pose->roll = x[2];
    pose->tx = x[3], pose->ty = x[4], pose->scale = exp(x[5]);
    for (int i = 0; i < pb->nact; i++)
        pb->unit[pb->act[i]] = x[NPOSE + i];
}

/* The two residual rows of landmark k and their weights' basis. */
static int landmark_rows(const Problem *pb, int k, double w[2][2])
{
    double sc = 1 / pb->sigma;
    if (k >= PARKE_FIT_JAW_END) {
        w[0][0] = sc, w[0][1] = 0, w[1][0] = 0, w[1][1] = sc;
    } else if (pb->set->contour == PARKE_FIT_CONTOUR_SLIDING) {
        double a = sc * pb->set->contour_normal, b = sc * pb->set->contour_tangent;
        w[0][0] = a * pb->jn[k][0], w[0][1] = a * pb->jn[k][1];
        w[1][0] = b * pb->jt[k][0], w[1][1] = b * pb->jt[k][1];
    } else {
        double a = sc * pb->set->contour_normal;
        w[0][0] = a, w[0][1] = 0, w[1][0] = 0, w[1][1] = a;
    }
    return 2;
}

/* Huber on a landmark's weighted error norm rho (threshold c): the cost
 * goes to pb->cost, and the two rows (and Jacobian rows) are scaled by the
 * square root of the IRLS weight min(1, c / rho), so that J^T r is the exact
 * gradient of the Huber cost. */
static void robustify(Problem *pb, double *r, double *J, int np)
{
    double rho = hypot(r[0], r[1]), c = pb->set->robust;
    if (!(c > 0) || rho <= c) {
        pb->cost += rho * rho / 2;
        return;
    }
    double sw = sqrt(c / rho);
    pb->cost += c * (rho - c / 2);
    r[0] *= sw, r[1] *= sw;
    for (int j = 0; J && j < 2 * np; j++)
        J[j] *= sw;
}

/* Residuals r (nr of them) and, when J != NULL, the Jacobian (nr x np,
 * row-major); the objective goes to pb->cost.  Returns nr, or -1 when a
 * point is behind the camera. */
static int residuals(Problem *pb, const double *x, double *r, double *J, int np)
{
    ParkePosef pose;
    int nr = 0;
    unpack(pb, x, &pose);
    pb->cost = 0;
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++) {
        if (!parke_fit_used(pb->set->use, k))
            continue;
        double p[3], uv[2], jac[12], dp[6], w[2][2];
        parke_fit_lmodel_point(pb->lmm, pb->unit, k, p);
        if (parke_fit_project(&pose, pb->set->focal, p, uv, J ? jac : NULL, J ? dp : NULL))
            return -1;
        double e[2] = {uv[0] - pb->lm[k][0], uv[1] - pb->lm[k][1]};
        landmark_rows(pb, k, w);
        for (int row = 0; row < 2; row++, nr++) {
            r[nr] = w[row][0] * e[0] + w[row][1] * e[1];
            if (!J)
                continue;
            double *jr = J + (size_t)nr * np;
            for (int j = 0; j < NPOSE; j++)
                jr[j] = w[row][0] * jac[2 * j] + w[row][1] * jac[2 * j + 1];
            for (int i = 0; i < pb->nact; i++) {
                const double *d = pb->lmm->disp + ((size_t)k * pb->lmm->nunits + pb->act[i]) * 3;
                double du = dp[0] * d[0] + dp[1] * d[1] + dp[2] * d[2];
                double dv = dp[3] * d[0] + dp[4] * d[1] + dp[5] * d[2];
                jr[NPOSE + i] = w[row][0] * du + w[row][1] * dv;
            }
        }
        robustify(pb, r + nr - 2, J ? J + (size_t)(nr - 2) * np : NULL, np);
    }
    for (int i = 0; i < pb->nact; i++, nr++) {
        double sg = pb->lmm->kind[pb->act[i]] == PARKE_UNIT_SU ? pb->set->sigma_su
                                                               : pb->set->sigma_au;
        r[nr] = x[NPOSE + i] / sg;
        pb->cost += r[nr] * r[nr] / 2;
        if (J) {
            memset(J + (size_t)nr * np, 0, sizeof(double) * (size_t)np);
            J[(size_t)nr * np + NPOSE + i] = 1 / sg;
        }
    }
    return nr;
}

int parke_fit_cholesky_solve(double *a, double *b, int n)
{
    for (int j = 0; j < n; j++) {
        double d = a[j * n + j];
        for (int k = 0; k < j; k++)
            d -= a[j * n + k] * a[j * n + k];
        if (!(d > 0))
            return -1;
        d = sqrt(d);
        a[j * n + j] = d;
        for (int i = j + 1; i < n; i++) {
            double v = a[i * n + j];
            for (int k = 0; k < j; k++)
                v -= a[i * n + k] * a[j * n + k];
            a[i * n + j] = v / d;
        }
    }
    for (int i = 0; i < n; i++) {
        for (int k = 0; k < i; k++)
            b[i] -= a[i * n + k] * b[k];
        b[i] /= a[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        for (int k = i + 1; k < n; k++)
            b[i] -= a[k * n + i] * b[k];
        b[i] /= a[i * n + i];
    }
    return 0;
}

/* Work space of one fit (on the heap: about 160 KB). */
typedef struct Work {
    double r[MAXR], rn[MAXR];
    double J[MAXR * MAXP];
    double a[MAXP * MAXP], g[MAXP];
} Work;

/* One damped step: (J^T J + mu D) d = -J^T r, parameters at a bound whose
 * gradient points outwards held (projected LM).  Writes x + d, clamped. */
static int lm_step(const Problem *pb, Work *w, const double *x, const double *r,
                   const double *J, int nr, int np, double mu, double *xn)
{
    double *a = w->a, *g = w->g;
    for (int i = 0; i < np; i++) {
        g[i] = 0;
        for (int k = 0; k < nr; k++)
            g[i] += J[(size_t)k * np + i] * r[k];
        for (int j = 0; j <= i; j++) {
            double s = 0;
            for (int k = 0; k < nr; k++)
                s += J[(size_t)k * np + i] * J[(size_t)k * np + j];
            a[i * np + j] = a[j * np + i] = s;
        }
    }
    for (int i = 0; i < np; i++) {
        int held = (x[i] <= pb->lo[i] && g[i] > 0) || (x[i] >= pb->hi[i] && g[i] < 0);
        if (held) {
            for (int j = 0; j < np; j++)
                a[i * np + j] = a[j * np + i] = 0;
            a[i * np + i] = 1, g[i] = 0;
        } else {
            a[i * np + i] += mu * (a[i * np + i] + 1e-9);
        }
        g[i] = -g[i];
    }
    if (parke_fit_cholesky_solve(a, g, np))
        return -1;
    for (int i = 0; i < np; i++) {
        double v = x[i] + g[i];
        xn[i] = v < pb->lo[i] ? pb->lo[i] : v > pb->hi[i] ? pb->hi[i] : v;
    }
    return 0;
}


/* Levenberg-Marquardt from x; returns the final cost (HUGE_VAL if the
 * start is infeasible) and adds the iterations to *iters. */
static double lm_run(Problem *pb, Work *w, double *x, int np, int max_iter, int *iters)
{
    double xn[MAXP], mu = 1e-3, cost;
    int nr = residuals(pb, x, w->r, w->J, np);
    if (nr < 0)
        return HUGE_VAL;
    cost = pb->cost;
    for (int it = 0; it < max_iter; it++) {
        (*iters)++;
        if (lm_step(pb, w, x, w->r, w->J, nr, np, mu, xn)) {
            mu *= 10;
            continue;
        }
        int nn = residuals(pb, xn, w->rn, NULL, np);
        double cn = nn < 0 ? HUGE_VAL : pb->cost;
        if (cn < cost) {
            double rel = (cost - cn) / (cost + 1e-300);
            memcpy(x, xn, sizeof(double) * (size_t)np);
            cost = cn;
            residuals(pb, x, w->r, w->J, np);
            mu = fmax(mu * 0.3, 1e-10);
            if (rel < 1e-10)
                break;
        } else if ((mu *= 4) > 1e8) {
            break;
        }
    }
    unpack(pb, x, &(ParkePosef){0});
    return cost;
}

static void setup(Problem *pb, ParkeFitLmModel *lmm, const float lm[PARKE_NUM_LANDMARKS][2],
                  const ParkeFitSettings *set, double scale)
{
    memset(pb, 0, sizeof(*pb));
    pb->lmm = lmm, pb->lm = lm, pb->set = set;
    pb->sigma = set->sigma_lm * scale;
    double lo[NPOSE] = {-ANGLE_MAX, -ANGLE_MAX, -10, -1e7, -1e7, log(1e-6)};
    double hi[NPOSE] = {ANGLE_MAX, ANGLE_MAX, 10, 1e7, 1e7, log(1e6)};
    for (int j = 0; j < NPOSE; j++)
        pb->lo[j] = lo[j], pb->hi[j] = hi[j];
    for (int u = 0; u < lmm->nunits; u++) {
        int want = lmm->kind[u] == PARKE_UNIT_SU ? set->fit_su : set->fit_au;
        double ulo = lmm->kind[u] == PARKE_UNIT_AU ? fmax(lmm->lo[u], set->au_min) : lmm->lo[u];
        pb->unit[u] = fmin(fmax(0, ulo), lmm->hi[u]);
        if (want && lmm->hi[u] > ulo) {
            pb->lo[NPOSE + pb->nact] = ulo;
            pb->hi[NPOSE + pb->nact] = lmm->hi[u];
            pb->act[pb->nact++] = u;
        }
    }
    for (int k = 0; k < PARKE_FIT_JAW_END; k++) {
        parke_fit_contour_frame(lm, set->use, k, pb->jn[k], pb->jt[k]);
        pb->contour[k] = -1;
    }
}

static void pack_pose(const ParkePosef *p, double *x)
{
    x[0] = fmin(fmax(p->yaw, -ANGLE_MAX), ANGLE_MAX);
    x[1] = fmin(fmax(p->pitch, -ANGLE_MAX), ANGLE_MAX);
    x[2] = p->roll, x[3] = p->tx, x[4] = p->ty, x[5] = log(p->scale);
}

/* Rigid fits from the affine start, its mirror in yaw, and the frontal
 * start; the best pose goes to x[0..5].  Returns 0, or -1 when none works. */
static int start_pose(Problem *pb, Work *w, const float lm[PARKE_NUM_LANDMARKS][2],
                      double *x, int *iters)
{
    ParkePosef st[3];
    int ns = 0, nact = pb->nact, best = -1;
    double bc = HUGE_VAL;
    if (!parke_fit_affine_pose(pb->lmm, lm, pb->set->use, &st[0])) {
        st[1] = st[0];
        st[1].yaw = -st[1].yaw;
        ns = 2;
    }
    parke_fit_frontal_pose(pb->lmm, lm, pb->set->use, &st[ns++]);
    pb->nact = 0;
    for (int i = 0; i < ns; i++) {
        double xs[MAXP];
        pack_pose(&st[i], xs);
        double c = lm_run(pb, w, xs, NPOSE, 30, iters);
        if (c < bc)
            bc = c, best = i, memcpy(x, xs, sizeof(double) * NPOSE);
    }
    pb->nact = nact;
    return best < 0 ? -1 : 0;
}

/* The full fit from x; with marching, the silhouette vertices are picked
 * at the current estimate before each of `rounds` refits (the silhouette
 * moves with the pose). */
static double refine(Problem *pb, Work *w, const float lm[PARKE_NUM_LANDMARKS][2], double *x,
                     int rounds, int *iters)
{
    double cost = HUGE_VAL;
    for (int round = 0; round < (pb->cs ? rounds : 1); round++) {
        if (pb->cs) {
            ParkePosef pose;
            unpack(pb, x, &pose);
            parke_fit_contour_update(pb->cs, pb->lmm, &pose, pb->set->focal, pb->unit, lm,
                                     pb->set->use, pb->contour);
        }
        cost = lm_run(pb, w, x, NPOSE + pb->nact, pb->set->max_iter, iters);
    }
    return cost;
}

static double fit_all(Problem *pb, Work *w, const float lm[PARKE_NUM_LANDMARKS][2],
                      double *x, int *iters)
{
    const ParkeFitResult *init = pb->set->init;
    if (init) {               /* tracking: start from the previous fit */
        pack_pose(&init->pose, x);
        for (int i = 0; i < pb->nact; i++)
            x[NPOSE + i] = fmin(fmax(init->unit[pb->act[i]], pb->lo[NPOSE + i]), pb->hi[NPOSE + i]);
        return refine(pb, w, lm, x, 1, iters);
    }
    if (start_pose(pb, w, lm, x, iters))
        return HUGE_VAL;
    for (int i = 0; i < pb->nact; i++)
        x[NPOSE + i] = fmin(fmax(0, pb->lo[NPOSE + i]), pb->hi[NPOSE + i]);
    return refine(pb, w, lm, x, 3, iters);
}

static int check_settings(const ParkeFitSettings *s)
{
    if (!(s->focal >= 0) || !isfinite(s->focal) || !(s->sigma_lm > 0) ||
        !(s->sigma_su > 0) || !(s->sigma_au > 0) || !(s->contour_normal >= 0) ||
        !(s->contour_tangent >= 0) || s->max_iter < 1 || s->max_iter > 10000 ||
        !(s->robust >= 0) || !isfinite(s->robust) ||
        (unsigned)s->contour > PARKE_FIT_CONTOUR_WEIGHTED ||
        (unsigned)s->interp > PARKE_FIT_INTERP_DELAUNAY)
        return PARKE_ERR(EINVAL);
    if (s->init) {
        const ParkePosef *p = &s->init->pose;
        if (!isfinite(p->yaw) || !isfinite(p->pitch) || !isfinite(p->roll) ||
            !isfinite(p->tx) || !isfinite(p->ty) || !(p->scale > 0) || !isfinite(p->scale))
            return PARKE_ERR(EINVAL);
        for (int u = 0; u < PARKE_MAX_UNITS; u++)
            if (!isfinite(s->init->unit[u]))
                return PARKE_ERR(EINVAL);
    }
    return 0;
}

/* Euclidean errors of the fitted landmarks. */
static void measure(Problem *pb, const double *x, double scale, ParkeFitResult *fit)
{
    ParkePosef pose;
    double sum2 = 0, sum = 0;
    int n = 0;
    unpack(pb, x, &pose);
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++) {
        double p[3], uv[2];
        if (!parke_fit_used(pb->set->use, k))
            continue;
        parke_fit_lmodel_point(pb->lmm, pb->unit, k, p);
        if (parke_fit_project(&pose, pb->set->focal, p, uv, NULL, NULL))
            continue;
        double e = hypot(uv[0] - pb->lm[k][0], uv[1] - pb->lm[k][1]);
        sum2 += e * e, sum += e, n++;
    }
    fit->rms_px = n ? sqrt(sum2 / n) : 0;
    fit->mean_norm = n ? sum / n / scale : 0;
}

/* The model's parts of a fit, made once: the landmarks' rows and the jaw's
 * candidate vertices (parke_fit_landmarks made them on every frame, 0.1 ms). */
struct ParkeFitModel {
    const ParkeModel *m;
    ParkeFitLmModel lmm;    /* as made; a fit's contour march rewrites a copy's jaw rows */
    ParkeFitLmModel work;   /* that copy */
    size_t disp_bytes;
    ParkeFitContourSet cs;
    int have_cs;
    Work w;
};

int parke_fit_model_new(ParkeFitModel **out, const ParkeModel *m)
{
    *out = NULL;
    ParkeFitModel *fm = calloc(1, sizeof(*fm));
    if (!fm)
        return PARKE_ERR(ENOMEM);
    int ret = parke_fit_lmodel_init(m, &fm->lmm);
    if (ret) {
        free(fm);
        return ret;
    }
    fm->m = m;
    fm->disp_bytes = sizeof(double) * PARKE_NUM_LANDMARKS * (fm->lmm.nunits + 1) * 3;
    fm->work.disp = malloc(fm->disp_bytes);
    if (!fm->work.disp) {
        parke_fit_model_free(&fm);
        return PARKE_ERR(ENOMEM);
    }
    *out = fm;
    return 0;
}

void parke_fit_model_free(ParkeFitModel **fm)
{
    if (!fm || !*fm)
        return;
    parke_fit_lmodel_free(&(*fm)->lmm);
    parke_fit_lmodel_free(&(*fm)->work);
    if ((*fm)->have_cs)
        parke_fit_contour_free(&(*fm)->cs);
    free(*fm);
    *fm = NULL;
}

int parke_fit_landmarks_with(ParkeFitModel *fm, const float lm[PARKE_NUM_LANDMARKS][2],
                             const ParkeFitSettings *set, ParkeFitResult *fit)
{
    Problem pb;
    double scale, x[MAXP];
    int march = set && set->contour == PARKE_FIT_CONTOUR_SLIDING && set->contour_march;
    if (!fm || !set || !fit || check_settings(set))
        return PARKE_ERR(EINVAL);
    int ret = parke_fit_check_landmarks(lm, set->use, &scale);
    if (ret)
        return ret;
    if (march && !fm->have_cs) {
        if (parke_fit_contour_init(fm->m, &fm->lmm, &fm->cs))
            return PARKE_ERR(ENOMEM);
        fm->have_cs = 1;
    }
    ParkeFitLmModel *lmm = &fm->work;
    double *disp = lmm->disp;
    *lmm = fm->lmm;
    lmm->disp = disp;
    memcpy(disp, fm->lmm.disp, fm->disp_bytes);
    memset(fit, 0, sizeof(*fit));
    for (int k = 0; k < PARKE_FIT_JAW_END; k++)
        fit->contour[k] = -1;
    setup(&pb, lmm, lm, set, scale);
    pb.cs = march ? &fm->cs : NULL;
    fit->cost = fit_all(&pb, &fm->w, lm, x, &fit->iterations);
    if (isfinite(fit->cost)) {
        unpack(&pb, x, &fit->pose);
        fit->pose.roll = remainder(fit->pose.roll, 2 * 3.14159265358979323846);
        for (int u = 0; u < lmm->nunits; u++)
            fit->unit[u] = pb.unit[u];
        memcpy(fit->contour, pb.contour, sizeof(fit->contour));
        measure(&pb, x, scale, fit);
    } else {
        ret = PARKE_ERR_DATA;
    }
    return ret;
}

int parke_fit_landmarks(const ParkeModel *m, const float lm[PARKE_NUM_LANDMARKS][2],
                        const ParkeFitSettings *set, ParkeFitResult *fit)
{
    double scale;
    ParkeFitModel *fm;
    if (!m || !set || !fit || check_settings(set))
        return PARKE_ERR(EINVAL);
    int ret = parke_fit_check_landmarks(lm, set->use, &scale);
    if (ret || (ret = parke_fit_model_new(&fm, m)))
        return ret;
    ret = parke_fit_landmarks_with(fm, lm, set, fit);
    parke_fit_model_free(&fm);
    return ret;
}
