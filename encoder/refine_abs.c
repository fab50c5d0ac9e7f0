#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit_internal.h"
#include "refine_abs.h"
#include "render.h"

#define NPOSE 6
#define MAXP (NPOSE + PARKE_REFINE_MAX_AUS)

struct ParkeRefiner {
    ParkeRefineSettings s;
    char aus[256];
    ParkeRenderer *ren;
    const ParkeModel *model;
    ParkePicture scratch;
    int have_key;
    int32_t *idx;           /* offsets of the compared pixels in the luma plane */
    float *ref, *res0, *res1, *jac;   /* camera values, residuals, Jacobian (P x N) */
    size_t cap;
};

/* One parameter being refined: where it lives and its scale. */
typedef struct Param {
    int32_t *p;             /* in the working pose / au arrays */
    int32_t lo, hi;
    double h;               /* finite-difference step, fixed-point units */
    double sigma;           /* prior deviation, fixed-point units */
    int32_t start;
} Param;

typedef struct Work {
    ParkePose pose;
    int32_t au[PARKE_MAX_UNITS];
    int nau, np;
    Param par[MAXP];
    long n;
} Work;

void parke_refine_default_settings(ParkeRefineSettings *s)
{
    s->iterations = 3;
    s->broyden = 1;
    s->refine_pose = 1;
    s->aus = "AU26,AU25,AU12L,AU12R";
    s->prior = 2;
    s->min_gain = 0.005;
    s->subsample = 1;
}

int parke_refiner_new(ParkeRefiner **out, const ParkeRefineSettings *s)
{
    *out = NULL;
    ParkeRefineSettings def;
    if (!s) {
        parke_refine_default_settings(&def);
        s = &def;
    }
    if (s->iterations < 0 || s->iterations > 20 || s->subsample < 1 || s->subsample > 4 ||
        !(s->prior >= 0) || !(s->min_gain >= 0) || (s->aus && strlen(s->aus) >= 256))
        return PARKE_ERR(EINVAL);
    ParkeRefiner *r = calloc(1, sizeof(*r));
    if (!r)
        return PARKE_ERR(ENOMEM);
    r->s = *s;
    snprintf(r->aus, sizeof(r->aus), "%s", s->aus ? s->aus : "");
    r->s.aus = r->aus;
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    rs.draw_warp = 0;   /* same face pixels, half the time */
    int ret = parke_renderer_create(&rs, &r->ren);
    if (ret < 0) {
        free(r);
        return ret;
    }
    *out = r;
    return 0;
}

void parke_refiner_free(ParkeRefiner **pr)
{
    ParkeRefiner *r = *pr;
    if (!r)
        return;
    parke_renderer_free(&r->ren);
    parke_picture_free(&r->scratch);
    free(r->idx);
    free(r->ref);
    free(r->res0);
    free(r->res1);
    free(r->jac);
    free(r);
    *pr = NULL;
}

int parke_refiner_set_keyframe(ParkeRefiner *r, const ParkeModel *model,
                               const ParkePicture *keyframe, const ParkePose *pose,
                               const int32_t *au_q12, int nau, int32_t focal)
{
    r->have_key = 0;
    int ret = parke_renderer_set_keyframe(r->ren, model, keyframe, pose, au_q12, nau, focal);
    if (ret < 0)
        return ret;
    if (r->scratch.w != keyframe->w || r->scratch.h != keyframe->h) {
        parke_picture_free(&r->scratch);
        if ((ret = parke_picture_alloc(&r->scratch, keyframe->w, keyframe->h)) < 0)
            return ret;
    }
    r->model = model;
    r->have_key = 1;
    return 0;
}

/* Room for n pixels. */
static int reserve(ParkeRefiner *r, size_t n)
{
    if (n <= r->cap)
        return 0;
    free(r->idx);
    free(r->ref);
    free(r->res0);
    free(r->res1);
    free(r->jac);
    r->idx = malloc(n * sizeof(*r->idx));
    r->ref = malloc(n * sizeof(*r->ref));
    r->res0 = malloc(n * sizeof(*r->res0));
    r->res1 = malloc(n * sizeof(*r->res1));
    r->jac = malloc(n * MAXP * sizeof(*r->jac));
    r->cap = r->idx && r->ref && r->res0 && r->res1 && r->jac ? n : 0;
    return r->cap ? 0 : PARKE_ERR(ENOMEM);
}

static void add_param(Work *w, int32_t *p, int32_t lo, int32_t hi, double h, double sigma)
{
    Param *q = &w->par[w->np++];
    q->p = p;
    q->lo = lo;
    q->hi = hi;
    q->h = h;
    q->sigma = sigma;
    q->start = *p;
}

/* The parameters: pose first, then the named AUs the model has. */
static void setup_params(const ParkeRefiner *r, Work *w)
{
    const double deg = 65536.0 / 360;   /* Q16 turns per degree */
    w->np = 0;
    if (r->s.refine_pose) {
        add_param(w, &w->pose.yaw, -16384, 16384, 0.5 * deg, 3 * deg);
        add_param(w, &w->pose.pitch, -16384, 16384, 0.5 * deg, 3 * deg);
        add_param(w, &w->pose.roll, -16384, 16384, 0.5 * deg, 3 * deg);
        add_param(w, &w->pose.tx, INT32_MIN, INT32_MAX, 0.5 * 65536, 2 * 65536);
        add_param(w, &w->pose.ty, INT32_MIN, INT32_MAX, 0.5 * 65536, 2 * 65536);
        add_param(w, &w->pose.scale, 1, INT32_MAX, 0.005 * w->pose.scale, 0.03 * w->pose.scale);
    }
    const char *s = r->s.aus;
    while (*s && w->np < MAXP) {
        size_t len = strcspn(s, ",");
        char name[PARKE_UNIT_NAME];
        if (len < sizeof(name)) {
            memcpy(name, s, len);
            name[len] = 0;
            int u = parke_model_find_unit(r->model, name);
            if (u >= 0 && u < w->nau)
                add_param(w, &w->au[u], r->model->units[u].min, r->model->units[u].max,
                          0.05 * 4096, 0.3 * 4096);
        }
        s += len + (s[len] == ',');
    }
}

static int32_t clamp_param(const Param *q, double v)
{
    v = v < q->lo ? q->lo : v > q->hi ? q->hi : v;
    return (int32_t)lrint(v);
}

/* Render the working parameters; residuals into res; returns the SSE. */
static double render_residual(ParkeRefiner *r, Work *w, float *res)
{
    if (parke_renderer_draw(r->ren, &w->pose, w->au, w->nau, &r->scratch) < 0)
        return INFINITY;
    const uint8_t *y = r->scratch.data[0];
    double sse = 0;
    for (long i = 0; i < w->n; i++) {
        res[i] = (float)y[r->idx[i]] - r->ref[i];
        sse += (double)res[i] * res[i];
    }
    return sse;
}

static double prior_cost(const ParkeRefiner *r, const Work *w)
{
    double c = 0;
    for (int j = 0; j < w->np; j++) {
        double d = (*w->par[j].p - w->par[j].start) / w->par[j].sigma;
        c += d * d;
    }
    return c * r->s.prior * (double)w->n;
}

/* Forward-difference Jacobian at the working point (residuals res0);
 * backward at an upper bound.  Returns renders done, or -1. */
static int jacobian(ParkeRefiner *r, Work *w, double *hstep)
{
    for (int j = 0; j < w->np; j++) {
        Param *q = &w->par[j];
        int32_t keep = *q->p;
        double h = q->h;
        if (keep + h > q->hi)
            h = -h;
        *q->p = clamp_param(q, keep + h);
        hstep[j] = *q->p - keep;
        double sse = hstep[j] != 0 ? render_residual(r, w, r->res1) : 0;
        *q->p = keep;
        if (!isfinite(sse))
            return -1;
        float *col = r->jac + (size_t)j * w->n;
        float inv = hstep[j] != 0 ? (float)(1 / hstep[j]) : 0;
        for (long i = 0; i < w->n; i++)
            col[i] = hstep[j] != 0 ? (r->res1[i] - r->res0[i]) * inv : 0;
    }
    return w->np;
}

/* Normal equations of the photometric term plus the prior, in the
 * parameters' fixed-point units: (J^T J + P + lambda diag) d = -(J^T r + P (p - start)). */
static void normal_equations(const ParkeRefiner *r, const Work *w, double *a, double *g)
{
    int np = w->np;
    for (int j = 0; j < np; j++) {
        const float *cj = r->jac + (size_t)j * w->n;
        double s = 0;
        for (long i = 0; i < w->n; i++)
            s += (double)cj[i] * r->res0[i];
        g[j] = s;
        for (int k = 0; k <= j; k++) {
            const float *ck = r->jac + (size_t)k * w->n;
            double t = 0;
            for (long i = 0; i < w->n; i++)
                t += (double)cj[i] * ck[i];
            a[j * np + k] = a[k * np + j] = t;
        }
        double pw = r->s.prior * (double)w->n / (w->par[j].sigma * w->par[j].sigma);
        a[j * np + j] += pw;
        g[j] += pw * (*w->par[j].p - w->par[j].start);
    }
}

/* Try damped steps from the current point until one lowers the cost (at most
 * 4 tries).  Returns the new cost, or `cost` when every try failed. */
static double try_steps(ParkeRefiner *r, Work *w, const double *a0, const double *g, double cost,
                        double *lambda, int *renders)
{
    int np = w->np;
    int32_t keep[MAXP];
    for (int j = 0; j < np; j++)
        keep[j] = *w->par[j].p;
    for (int t = 0; t < 4; t++) {
        double a[MAXP * MAXP], d[MAXP];
        memcpy(a, a0, sizeof(double) * np * np);
        for (int j = 0; j < np; j++) {
            a[j * np + j] *= 1 + *lambda;
            d[j] = -g[j];
        }
        if (parke_fit_cholesky_solve(a, d, np) == 0) {
            for (int j = 0; j < np; j++)
                *w->par[j].p = clamp_param(&w->par[j], keep[j] + d[j]);
            double c = render_residual(r, w, r->res1) + prior_cost(r, w);
            (*renders)++;
            if (c < cost) {
                float *tmp = r->res0;
                r->res0 = r->res1;
                r->res1 = tmp;
                *lambda *= 0.3;
                return c;
            }
        }
        for (int j = 0; j < np; j++)
            *w->par[j].p = keep[j];
        *lambda = *lambda * 4 + 1e-3;
    }
    return cost;
}

/* Broyden's rank-one update of the Jacobian after an accepted step from
 * `before` (the residuals moved from res1 to res0), in the parameters scaled
 * by their finite-difference steps so that no unit dominates the norm. */
static void broyden_update(ParkeRefiner *r, const Work *w, const int32_t *before)
{
    double d[MAXP], dd = 0;
    for (int j = 0; j < w->np; j++) {
        d[j] = (double)*w->par[j].p - before[j];
        dd += (d[j] / w->par[j].h) * (d[j] / w->par[j].h);
    }
    if (!(dd > 0))
        return;
    float coef[MAXP];
    for (int j = 0; j < w->np; j++)
        coef[j] = (float)(d[j] / (w->par[j].h * w->par[j].h) / dd);
    for (long i = 0; i < w->n; i++) {
        double pred = 0;
        for (int j = 0; j < w->np; j++)
            pred += (double)r->jac[(size_t)j * w->n + i] * d[j];
        float miss = (float)((r->res0[i] - r->res1[i]) - pred);
        for (int j = 0; j < w->np; j++)
            r->jac[(size_t)j * w->n + i] += miss * coef[j];
    }
}

/* The compared pixels: mask, subsampled; camera luma into ref. */
static long gather(ParkeRefiner *r, const ParkePicture *frame, const uint8_t *mask)
{
    int step = r->s.subsample;
    long n = 0;
    for (int y = 0; y < frame->h; y += step) {
        for (int x = 0; x < frame->w; x += step)
            n += mask[(size_t)y * frame->w + x] != 0;
    }
    if (n == 0 || reserve(r, (size_t)n) < 0)
        return n ? -1 : 0;
    n = 0;
    for (int y = 0; y < frame->h; y += step) {
        for (int x = 0; x < frame->w; x += step) {
            if (!mask[(size_t)y * frame->w + x])
                continue;
            r->idx[n] = (int32_t)(y * r->scratch.stride[0] + x);
            r->ref[n++] = frame->data[0][y * frame->stride[0] + x];
        }
    }
    return n;
}

/* The Gauss-Newton steps from the start (cost, residuals in res0). */
static void iterate(ParkeRefiner *r, Work *w, double cost, ParkeRefineStats *st)
{
    double lambda = 1e-3;
    int fresh = 1;   /* the Jacobian must be measured (not updated) */
    for (int it = 0; it < r->s.iterations && w->np > 0; it++) {
        double hstep[MAXP], a[MAXP * MAXP], g[MAXP];
        int32_t before[MAXP];
        if (fresh) {
            if (jacobian(r, w, hstep) < 0)
                break;
            st->renders += w->np;
        }
        normal_equations(r, w, a, g);
        for (int j = 0; j < w->np; j++)
            before[j] = *w->par[j].p;
        double c = try_steps(r, w, a, g, cost, &lambda, &st->renders);
        if (!(c < cost)) {
            if (fresh)
                break;
            fresh = 1;   /* the updated Jacobian misled: measure it again */
            continue;
        }
        st->iterations++;
        double gain = (cost - c) / cost;
        cost = c;
        if (gain < r->s.min_gain) {
            if (fresh)
                break;
            fresh = 1;   /* slow progress on an updated Jacobian: measure it */
            continue;
        }
        if (r->s.broyden)
            broyden_update(r, w, before);
        fresh = !r->s.broyden;
    }
}

int parke_refiner_run(ParkeRefiner *r, const ParkePicture *frame, const uint8_t *mask,
                      ParkePose *pose, int32_t *au_q12, int nau, ParkeRefineStats *st)
{
    memset(st, 0, sizeof(*st));
    if (!r->have_key || !frame || !mask || frame->w != r->scratch.w || frame->h != r->scratch.h ||
        nau < 0 || nau > PARKE_MAX_UNITS)
        return PARKE_ERR(EINVAL);
    Work w = { .pose = *pose, .nau = nau };
    memcpy(w.au, au_q12, sizeof(int32_t) * nau);
    w.n = gather(r, frame, mask);
    if (w.n < 0)
        return PARKE_ERR(ENOMEM);
    st->pixels = (int)w.n;
    if (w.n == 0)
        return 0;
    setup_params(r, &w);
    double cost = render_residual(r, &w, r->res0);
    st->renders = 1;
    if (!isfinite(cost))
        return PARKE_ERR(EINVAL);
    st->mse_before = cost / w.n;
    iterate(r, &w, cost, st);
    double sse = 0;
    for (long i = 0; i < w.n; i++)
        sse += (double)r->res0[i] * r->res0[i];
    st->mse_after = sse / w.n;
    *pose = w.pose;
    memcpy(au_q12, w.au, sizeof(int32_t) * nau);
    return 0;
}

/* Even-odd rule against the polygon. */
static int inside(const double (*p)[2], int n, double x, double y)
{
    int in = 0;
    for (int i = 0, j = n - 1; i < n; j = i++) {
        if ((p[i][1] > y) != (p[j][1] > y) &&
            x < p[j][0] + (y - p[j][1]) * (p[i][0] - p[j][0]) / (p[i][1] - p[j][1]))
            in = !in;
    }
    return in;
}

/* Rasterise polygon poly (n points) scaled by `scale` about its centroid
 * into mask with `value`; returns the pixels set and the bounding box. */
static long fill_polygon(double (*poly)[2], int n, double scale, int w, int h, uint8_t *mask,
                         uint8_t value, int box[4])
{
    double cx = 0, cy = 0;
    for (int i = 0; i < n; i++)
        cx += poly[i][0] / n, cy += poly[i][1] / n;
    double l = INFINITY, t = INFINITY, rr = -INFINITY, b = -INFINITY;
    for (int i = 0; i < n; i++) {
        poly[i][0] = cx + scale * (poly[i][0] - cx);
        poly[i][1] = cy + scale * (poly[i][1] - cy);
        l = fmin(l, poly[i][0]), rr = fmax(rr, poly[i][0]);
        t = fmin(t, poly[i][1]), b = fmax(b, poly[i][1]);
    }
    int x0 = isfinite(l) ? (int)fmax(0, floor(l)) : 0, x1 = isfinite(rr) ? (int)fmin(w, ceil(rr)) : 0;
    int y0 = isfinite(t) ? (int)fmax(0, floor(t)) : 0, y1 = isfinite(b) ? (int)fmin(h, ceil(b)) : 0;
    long count = 0;
    for (int y = y0; y < y1; y++) {
        for (int x = x0; x < x1; x++) {
            if (inside(poly, n, x + 0.5, y + 0.5)) {
                mask[(size_t)y * w + x] = value;
                count++;
            }
        }
    }
    if (box) {
        box[0] = x0, box[1] = y0, box[2] = x1 > x0 ? x1 : x0, box[3] = y1 > y0 ? y1 : y0;
    }
    return count;
}

long parke_face_region_mask(const float lm[PARKE_NUM_LANDMARKS][2], double shrink, int w, int h,
                            uint8_t *mask, int box[4])
{
    double poly[27][2];
    int n = 0;
    for (int i = 0; i <= 16; i++, n++)
        poly[n][0] = lm[i][0], poly[n][1] = lm[i][1];
    for (int i = 26; i >= 17; i--, n++)
        poly[n][0] = lm[i][0], poly[n][1] = lm[i][1];
    memset(mask, 0, (size_t)w * h);
    return fill_polygon(poly, n, shrink, w, h, mask, 1, box);
}

long parke_face_region_cut_mouth(const float lm[PARKE_NUM_LANDMARKS][2], double grow, int w,
                                 int h, uint8_t *mask)
{
    double poly[8][2];
    for (int i = 0; i < 8; i++)
        poly[i][0] = lm[60 + i][0], poly[i][1] = lm[60 + i][1];
    return fill_polygon(poly, 8, grow, w, h, mask, 0, NULL);
}
