#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit_internal.h"
#include "project.h"
#include "refine_abs.h"
#include "render.h"
#include "render_region.h"

#define NPOSE 6
#define MAXP (NPOSE + PARKE_REFINE_MAX_AUS)

struct ParkeRefiner {
    ParkeRefineSettings s;
    char aus[256];
    ParkeRenderer *ren;
    const ParkeModel *model;
    ParkePicture scratch;
    int have_key;
    int box[4];             /* bounding box of the compared pixels (l, t, r, b exclusive) */
    int32_t *idx;           /* offsets of the compared pixels in the luma plane */
    float *ref, *res0, *res1, *jac;   /* camera values, residuals, Jacobian (P x N) */
    float *tmp;             /* N floats of scratch */
    double jtj[MAXP * MAXP];   /* J^T J of the Jacobian in jac (photometric term only) */
    uint16_t *xy;           /* column and row of each compared pixel */
    size_t cap;
    /* where each unit can change the picture: the vertices of the triangles it
     * moves (foot[foot_first[u] .. foot_first[u + 1]]), and screen scratch */
    uint32_t *foot, foot_first[PARKE_MAX_UNITS + 1];
    int32_t focal;
    ParkeVec3i *def;
    ParkeScreenVertex *scr[2];
};

/* One parameter being refined: where it lives and its scale. */
typedef struct Param {
    int32_t *p;             /* in the working pose / au arrays */
    int32_t lo, hi;
    double h;               /* finite-difference step, fixed-point units */
    double sigma;           /* prior deviation, fixed-point units */
    int32_t start;
    int unit;               /* the AU, or -1 for a pose parameter */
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
    free(r->tmp);
    free(r->xy);
    free(r->foot);
    free(r->def);
    free(r->scr[0]);
    free(r->scr[1]);
    free(r);
    *pr = NULL;
}

/* For every AU, the vertices of the triangles with a vertex it displaces:
 * a pixel whose value the unit changes is covered by one of these triangles
 * before or after the change. */
static int unit_footprints(ParkeRefiner *r, const ParkeModel *m)
{
    int nau = parke_model_num_aus(m);
    free(r->foot);
    free(r->def);
    free(r->scr[0]);
    free(r->scr[1]);
    size_t cap = 0;
    for (int u = 0; u < nau; u++)
        cap += (size_t)m->units[u].count * 8 + 3;   /* a grown estimate, checked below */
    uint8_t *moved = calloc(m->nverts, 2);
    r->foot = malloc(cap * sizeof(*r->foot));
    r->def = malloc(m->nverts * sizeof(*r->def));
    r->scr[0] = malloc(m->nverts * sizeof(*r->scr[0]));
    r->scr[1] = malloc(m->nverts * sizeof(*r->scr[1]));
    int ret = moved && r->foot && r->def && r->scr[0] && r->scr[1] ? 0 : PARKE_ERR(ENOMEM);
    uint8_t *in = moved + m->nverts;
    size_t n = 0;
    for (int u = 0; u < nau && ret == 0; u++) {
        r->foot_first[u] = (uint32_t)n;
        memset(moved, 0, (size_t)m->nverts * 2);
        for (uint32_t k = 0; k < m->units[u].count; k++)
            if (m->units[u].d[k].vertex < m->nverts)
                moved[m->units[u].d[k].vertex] = 1;
        for (uint32_t t = 0; t < m->ntris; t++) {
            const uint16_t *v = m->tris[t].v;
            if (moved[v[0]] || moved[v[1]] || moved[v[2]])
                in[v[0]] = in[v[1]] = in[v[2]] = 1;
        }
        for (uint32_t v = 0; v < m->nverts && ret == 0; v++) {
            if (!in[v])
                continue;
            if (n == cap) {
                cap *= 2;
                uint32_t *f = realloc(r->foot, cap * sizeof(*f));
                if (!f) {
                    ret = PARKE_ERR(ENOMEM);
                    break;
                }
                r->foot = f;
            }
            r->foot[n++] = v;
        }
    }
    for (int u = nau; u <= PARKE_MAX_UNITS; u++)
        r->foot_first[u] = (uint32_t)n;
    free(moved);
    return ret;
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
    r->focal = focal;
    if ((ret = unit_footprints(r, model)) < 0)
        return ret;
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
    free(r->tmp);
    free(r->xy);
    r->idx = malloc(n * sizeof(*r->idx));
    r->tmp = malloc(n * sizeof(*r->tmp));
    r->xy = malloc(n * 2 * sizeof(*r->xy));
    r->ref = malloc(n * sizeof(*r->ref));
    r->res0 = malloc(n * sizeof(*r->res0));
    r->res1 = malloc(n * sizeof(*r->res1));
    r->jac = malloc(n * MAXP * sizeof(*r->jac));
    r->cap = r->idx && r->ref && r->res0 && r->res1 && r->jac && r->tmp && r->xy ? n : 0;
    return r->cap ? 0 : PARKE_ERR(ENOMEM);
}

static void add_param(Work *w, int32_t *p, int32_t lo, int32_t hi, double h, double sigma)
{
    Param *q = &w->par[w->np++];
    q->unit = p >= w->au && p < w->au + PARKE_MAX_UNITS ? (int)(p - w->au) : -1;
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

/* The vector loops over the pixels: restrict, and blocks of eight that the
 * compiler turns into two SSE2 operations (at -O2 it vectorises no loop
 * that needs a scalar remainder, and none that it would have to version for
 * aliasing). */
static void scaled_difference(float *restrict out, const float *restrict a,
                              const float *restrict b, float scale, long n)
{
    long i = 0;
    for (; i + 8 <= n; i += 8) {
        for (int k = 0; k < 8; k++)
            out[i + k] = (a[i + k] - b[i + k]) * scale;
    }
    for (; i < n; i++)
        out[i] = (a[i] - b[i]) * scale;
}

static void axpy(float *restrict y, const float *restrict x, float a, long n)
{
    long i = 0;
    for (; i + 8 <= n; i += 8) {
        for (int k = 0; k < 8; k++)
            y[i + k] += a * x[i + k];
    }
    for (; i < n; i++)
        y[i] += a * x[i];
}

/* Render the working parameters (the luma in the compared pixels' box only);
 * residuals into res; returns the SSE.  With `part` (a box inside r->box)
 * only that box is drawn, and the pixels outside it keep res0's residuals:
 * the change drawn cannot reach them. */
static double render_residual(ParkeRefiner *r, Work *w, float *res, const int *part)
{
    if (parke_renderer_draw_luma_box(r->ren, &w->pose, w->au, w->nau, part ? part : r->box,
                                     &r->scratch) < 0)
        return INFINITY;
    const uint8_t *y = r->scratch.data[0];
    double sse = 0;
    if (!part) {
        for (long i = 0; i < w->n; i++) {
            res[i] = (float)y[r->idx[i]] - r->ref[i];
            sse += (double)res[i] * res[i];
        }
        return sse;
    }
    /* inside the part: unsigned x - x0 < x1 - x0, one test per axis */
    unsigned pw = (unsigned)(part[2] - part[0]), ph = (unsigned)(part[3] - part[1]);
    for (long i = 0; i < w->n; i++) {
        int in = (unsigned)(r->xy[2 * i] - part[0]) < pw && (unsigned)(r->xy[2 * i + 1] - part[1]) < ph;
        res[i] = in ? (float)y[r->idx[i]] - r->ref[i] : r->res0[i];
        sse += (double)res[i] * res[i];
    }
    return sse;
}

/* The box (within r->box) of the pixels that unit u can change between the
 * working point's vertices (r->scr[0]) and the current w->au (r->scr[1]):
 * its footprint triangles' vertices before and after, one pixel more. */
static int unit_box(ParkeRefiner *r, const Work *w, int u, int box[4])
{
    parke_deform(r->model, w->au, w->nau, r->def);
    if (parke_project(r->def, (int)r->model->nverts, &w->pose, r->focal, r->scr[1]) < 0)
        return -1;
    int32_t x0 = INT32_MAX, y0 = INT32_MAX, x1 = INT32_MIN, y1 = INT32_MIN;
    for (uint32_t k = r->foot_first[u]; k < r->foot_first[u + 1]; k++) {
        for (int s = 0; s < 2; s++) {
            const ParkeScreenVertex *v = &r->scr[s][r->foot[k]];
            x0 = v->x < x0 ? v->x : x0, x1 = v->x > x1 ? v->x : x1;
            y0 = v->y < y0 ? v->y : y0, y1 = v->y > y1 ? v->y : y1;
        }
    }
    const int *b = r->box;
    if (x0 > x1) {
        box[0] = box[2] = b[0], box[1] = box[3] = b[1];   /* moves nothing */
        return 0;
    }
    int sub = PARKE_SUBPIXEL_FRAC;
    int c0 = (x0 >> sub) - 1, c1 = (x1 >> sub) + 2, r0 = (y0 >> sub) - 1, r1 = (y1 >> sub) + 2;
    box[0] = c0 > b[0] ? c0 : b[0], box[2] = c1 < b[2] ? c1 : b[2];
    box[1] = r0 > b[1] ? r0 : b[1], box[3] = r1 < b[3] ? r1 : b[3];
    if (box[2] < box[0])
        box[2] = box[0];
    if (box[3] < box[1])
        box[3] = box[1];
    return 0;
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
static int jacobian(ParkeRefiner *r, Work *w)
{
    int renders = 0;
    parke_deform(r->model, w->au, w->nau, r->def);
    if (parke_project(r->def, (int)r->model->nverts, &w->pose, r->focal, r->scr[0]) < 0)
        return -1;
    for (int j = 0; j < w->np; j++) {
        Param *q = &w->par[j];
        int32_t keep = *q->p;
        double h = q->h;
        if (keep + h > q->hi)
            h = -h;
        *q->p = clamp_param(q, keep + h);
        double step = *q->p - keep;
        int part[4];
        if (step != 0 && q->unit >= 0 && unit_box(r, w, q->unit, part) < 0)
            return -1;
        double sse = step != 0 ? render_residual(r, w, r->res1, q->unit >= 0 ? part : NULL) : 0;
        renders += step != 0;
        *q->p = keep;
        if (!isfinite(sse))
            return -1;
        float *col = r->jac + (size_t)j * w->n;
        if (step != 0)
            scaled_difference(col, r->res1, r->res0, (float)(1 / step), w->n);
        else
            memset(col, 0, sizeof(*col) * (size_t)w->n);
    }
    return renders;
}

/* Sum of a[i] b[i]: eight float lanes (two SSE2 registers; one dependent
 * chain of additions was most of a refinement's arithmetic), each block of
 * DOT_BLOCK pixels added into a double, so the float sums stay short. */
#define DOT_BLOCK 256
static double dot(const float *a, const float *b, long n)
{
    double total = 0;
    for (long i0 = 0; i0 < n; i0 += DOT_BLOCK) {
        long m = n - i0 < DOT_BLOCK ? n - i0 : DOT_BLOCK;
        const float *x = a + i0, *y = b + i0;
        float s[8] = { 0, 0, 0, 0, 0, 0, 0, 0 };
        long i = 0;
        for (; i + 8 <= m; i += 8) {
            for (int k = 0; k < 8; k++)
                s[k] += x[i + k] * y[i + k];
        }
        for (; i < m; i++)
            s[0] += x[i] * y[i];
        total += (((double)s[0] + s[1]) + ((double)s[2] + s[3])) +
                 (((double)s[4] + s[5]) + ((double)s[6] + s[7]));
    }
    return total;
}

/* J^T J of a measured Jacobian, pixel block by pixel block, so that the
 * block's columns stay in the first-level cache across the np (np + 1) / 2
 * products. */
static void gram(ParkeRefiner *r, const Work *w)
{
    int np = w->np;
    memset(r->jtj, 0, sizeof(double) * np * np);
    for (long i0 = 0; i0 < w->n; i0 += DOT_BLOCK) {
        long m = w->n - i0 < DOT_BLOCK ? w->n - i0 : DOT_BLOCK;
        for (int j = 0; j < np; j++) {
            const float *cj = r->jac + (size_t)j * w->n + i0;
            for (int k = 0; k <= j; k++)
                r->jtj[j * np + k] += dot(cj, r->jac + (size_t)k * w->n + i0, m);
        }
    }
    for (int j = 0; j < np; j++)
        for (int k = 0; k < j; k++)
            r->jtj[k * np + j] = r->jtj[j * np + k];
}

/* Normal equations of the photometric term plus the prior, in the
 * parameters' fixed-point units: (J^T J + P + lambda diag) d = -(J^T r + P (p - start)). */
static void normal_equations(const ParkeRefiner *r, const Work *w, double *a, double *g)
{
    int np = w->np;
    memcpy(a, r->jtj, sizeof(double) * np * np);
    for (int j = 0; j < np; j++) {
        g[j] = dot(r->jac + (size_t)j * w->n, r->res0, w->n);
        double pw = r->s.prior * (double)w->n / (w->par[j].sigma * w->par[j].sigma);
        a[j * np + j] += pw;
        g[j] += pw * (*w->par[j].p - w->par[j].start);
    }
}

/* Try the damped Gauss-Newton step from the current point and, when it does
 * not lower the cost, half of it.  Returns the new cost, or `cost` when both
 * failed.  (Three more tries with lambda raised 4 times each, as before, were
 * almost the same step: bench-live's ten clips accepted 149 of 2232 such
 * tries, the half step 216 of 771.) */
static double try_steps(ParkeRefiner *r, Work *w, const double *a0, const double *g, double cost,
                        double *lambda, int *renders)
{
    int np = w->np;
    int32_t keep[MAXP];
    double a[MAXP * MAXP], d[MAXP];
    for (int j = 0; j < np; j++)
        keep[j] = *w->par[j].p;
    memcpy(a, a0, sizeof(double) * np * np);
    for (int j = 0; j < np; j++) {
        a[j * np + j] *= 1 + *lambda;
        d[j] = -g[j];
    }
    int solved = parke_fit_cholesky_solve(a, d, np) == 0;
    for (int t = 0; t < 2; t++) {
        if (solved) {
            for (int j = 0; j < np; j++)
                *w->par[j].p = clamp_param(&w->par[j], keep[j] + d[j] / (1 << t));
            double c = render_residual(r, w, r->res1, NULL) + prior_cost(r, w);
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
 * by their finite-difference steps so that no unit dominates the norm:
 * J' = J + m k^T with m the residual change J did not predict.  J^T J
 * follows without a pass per pair of columns:
 * J'^T J' = J^T J + u k^T + k u^T + (m^T m) k k^T, u = J^T m. */
static void broyden_update(ParkeRefiner *r, const Work *w, const int32_t *before)
{
    double d[MAXP], k[MAXP], u[MAXP], dd = 0;
    int np = w->np;
    for (int j = 0; j < np; j++) {
        d[j] = (double)*w->par[j].p - before[j];
        dd += (d[j] / w->par[j].h) * (d[j] / w->par[j].h);
    }
    if (!(dd > 0))
        return;
    /* column by column, so that each loop is a plain vector operation */
    long n = w->n;
    float *miss = r->tmp;
    scaled_difference(miss, r->res0, r->res1, 1, n);
    for (int j = 0; j < np; j++)
        axpy(miss, r->jac + (size_t)j * n, (float)-d[j], n);
    double mm = dot(miss, miss, n);
    for (int j = 0; j < np; j++) {
        float *c = r->jac + (size_t)j * n;
        k[j] = d[j] / (w->par[j].h * w->par[j].h) / dd;
        u[j] = dot(c, miss, n);
        axpy(c, miss, (float)k[j], n);
    }
    for (int j = 0; j < np; j++)
        for (int l = 0; l < np; l++)
            r->jtj[j * np + l] += u[j] * k[l] + k[j] * u[l] + mm * k[j] * k[l];
}

/* The first and one past the last nonzero byte of m[0, n) (first = end = n
 * when none): 8 bytes at a time over the zeros at either end. */
static void row_span(const uint8_t *m, int n, int *first, int *end)
{
    int a = 0, e = n;
    uint64_t v;
    for (; a + 8 <= n && (memcpy(&v, m + a, 8), v == 0); a += 8)
        ;
    for (; a < n && !m[a]; a++)
        ;
    for (; e - 8 >= a && (memcpy(&v, m + e - 8, 8), v == 0); e -= 8)
        ;
    for (; e > a && !m[e - 1]; e--)
        ;
    *first = a, *end = a < n ? e : n;
}

/* The compared pixels: mask, subsampled; camera luma into ref.  The mask is
 * the face (a fifth of the frame or less): its box first, each row's span
 * found over the zeros a word at a time, then the pixels inside the box. */
static long gather(ParkeRefiner *r, const ParkePicture *frame, const uint8_t *mask)
{
    int step = r->s.subsample;
    long n = 0;
    int *b = r->box;
    b[0] = frame->w, b[1] = frame->h, b[2] = b[3] = 0;
    for (int y = 0; y < frame->h; y += step) {
        const uint8_t *m = mask + (size_t)y * frame->w;
        int first, end;
        row_span(m, frame->w, &first, &end);
        for (int x = (first + step - 1) / step * step; x < end; x += step) {
            if (!m[x])
                continue;
            b[0] = x < b[0] ? x : b[0], b[2] = x >= b[2] ? x + 1 : b[2];
            b[1] = y < b[1] ? y : b[1], b[3] = y + 1;
            n++;
        }
    }
    if (n == 0 || reserve(r, (size_t)n) < 0)
        return n ? -1 : 0;
    n = 0;
    for (int y = b[1]; y < b[3]; y += step) {
        for (int x = b[0]; x < b[2]; x += step) {
            if (!mask[(size_t)y * frame->w + x])
                continue;
            r->idx[n] = (int32_t)(y * r->scratch.stride[0] + x);
            r->xy[2 * n] = (uint16_t)x;
            r->xy[2 * n + 1] = (uint16_t)y;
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
        double a[MAXP * MAXP], g[MAXP];
        int32_t before[MAXP];
        if (fresh) {
            int n = jacobian(r, w);
            if (n < 0)
                break;
            st->renders += n;
            st->jacobians++;
            gram(r, w);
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
            /* slow progress on an updated Jacobian: measure it again, when
             * it can serve two more steps; for one (the default's second
             * step of 3) its 10 renders gained 0.00-0.02 dB face box */
            if (fresh || it + 2 >= r->s.iterations)
                break;
            fresh = 1;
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
    double cost = render_residual(r, &w, r->res0, NULL);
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

/* Rasterise polygon poly (n points, at most 32) scaled by `scale` about its
 * centroid into mask with `value`: the pixels whose centre is inside by the
 * even-odd rule; returns the pixels set and the bounding box.  Row by row:
 * a centre is inside when an odd number of the row's edge crossings lie
 * right of it. */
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
        double yc = y + 0.5, cross[32];
        int m = 0;
        for (int i = 0, j = n - 1; i < n; j = i++) {
            if ((poly[i][1] > yc) != (poly[j][1] > yc))
                cross[m++] = poly[j][0] + (yc - poly[j][1]) * (poly[i][0] - poly[j][0]) /
                                              (poly[i][1] - poly[j][1]);
        }
        for (int i = 1; i < m; i++) {   /* insertion sort: a handful of crossings */
            double v = cross[i];
            int k = i;
            for (; k > 0 && cross[k - 1] > v; k--)
                cross[k] = cross[k - 1];
            cross[k] = v;
        }
        int le = 0;   /* crossings at or left of the centre */
        for (int x = x0; x < x1; x++) {
            double xc = x + 0.5;
            while (le < m && !(xc < cross[le]))
                le++;
            if ((m - le) & 1) {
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
