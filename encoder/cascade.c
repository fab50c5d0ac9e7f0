/*
 * Cascade detection (FACE-DATA-FORMATS.md b.2-b.4): for every pyramid scale
 * f = 1, 1.1, 1.21, ... the image is resized bilinearly to 1/f, its integral
 * image is built, and the cascade's fixed window is evaluated at every step-th
 * position.  All integral arithmetic is uint32_t modulo 2^32: a block sum
 * (< 2^32) comes out right even where the whole-image sums wrap.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cascade_internal.h"

#define RESIZE_BITS 11 /* cv::resize INTER_LINEAR weight precision */

typedef struct Scratch {
    uint32_t *sum, *sqsum;  /* integral images, stride `stride` */
    ptrdiff_t stride;
    int32_t *hrow[2];       /* horizontally resized source rows, << RESIZE_BITS */
    int hrow_y[2];
    int32_t *xofs;          /* per output column: source column and weight */
    int32_t *xw;
    uint8_t *line;          /* one resized output row */
    int32_t *fofs;          /* per feature: 16 (LBP) or 12 (Haar) corner offsets */
    int32_t nofs[4];      /* Haar normalisation rectangle corners */
    ParkeRect *hits;
    int nhits, caphits;
} Scratch;

void parke_detect_default_settings(ParkeDetectSettings *s)
{
    s->scale_factor = 1.1;
    s->min_neighbors = 3;
    s->min_size = 0;
    s->max_size = 0;
}

static void feature_offsets(const ParkeCascade *c, Scratch *sc)
{
    int32_t st = (int32_t)sc->stride;
    for (int i = 0; i < c->nfeatures; i++) {
        const ParkeCascadeFeature *f = &c->features[i];
        int32_t *o = sc->fofs + (ptrdiff_t)i * 16;
        if (c->is_lbp) {
            for (int j = 0; j < 4; j++)
                for (int k = 0; k < 4; k++)
                    o[j * 4 + k] = (f->r[0][1] + j * f->r[0][3]) * st + f->r[0][0] + k * f->r[0][2];
            continue;
        }
        for (int r = 0; r < f->nrects; r++) {
            const int16_t *q = f->r[r];
            o[r * 4 + 0] = q[1] * st + q[0];
            o[r * 4 + 1] = q[1] * st + q[0] + q[2];
            o[r * 4 + 2] = (q[1] + q[3]) * st + q[0];
            o[r * 4 + 3] = (q[1] + q[3]) * st + q[0] + q[2];
        }
    }
    sc->nofs[0] = st + 1;
    sc->nofs[1] = st + c->win_w - 1;
    sc->nofs[2] = (c->win_h - 1) * st + 1;
    sc->nofs[3] = (c->win_h - 1) * st + c->win_w - 1;
}

/* Source position and weight of each output column (OpenCV's coordinate rule). */
static void column_table(Scratch *sc, int sw, int dw)
{
    double scale = (double)sw / dw;
    for (int x = 0; x < dw; x++) {
        float fx = (float)((x + 0.5) * scale - 0.5);
        int sx = (int)floorf(fx);
        fx -= (float)sx;
        if (sx < 0)
            sx = 0, fx = 0;
        if (sx >= sw - 1)
            sx = sw - 1, fx = 0;
        sc->xofs[x] = sx;
        sc->xw[x] = (int32_t)lrintf(fx * (1 << RESIZE_BITS));
    }
}

static void resize_row(const Scratch *sc, const uint8_t *src, int sw, int dw, int32_t *out)
{
    for (int x = 0; x < dw; x++) {
        int sx = sc->xofs[x], a = sc->xw[x];
        int s1 = sx + 1 < sw ? src[sx + 1] : src[sx];
        out[x] = src[sx] * ((1 << RESIZE_BITS) - a) + s1 * a;
    }
}

static const int32_t *source_row(Scratch *sc, const uint8_t *grey, ptrdiff_t stride, int sw,
                                 int dw, int y)
{
    for (int i = 0; i < 2; i++)
        if (sc->hrow_y[i] == y)
            return sc->hrow[i];
    int slot = sc->hrow_y[0] > sc->hrow_y[1]; /* replace the older (lower) row */
    resize_row(sc, grey + (ptrdiff_t)y * stride, sw, dw, sc->hrow[slot]);
    sc->hrow_y[slot] = y;
    return sc->hrow[slot];
}

/* Resize the image to dw x dh and build its integral image(s) in sc. */
static void build_level(const ParkeCascade *c, Scratch *sc, const uint8_t *grey, int w, int h,
                        ptrdiff_t stride, int dw, int dh)
{
    ptrdiff_t st = sc->stride;
    double scale = (double)h / dh;
    column_table(sc, w, dw);
    sc->hrow_y[0] = sc->hrow_y[1] = -1;
    memset(sc->sum, 0, sizeof(uint32_t) * (size_t)(dw + 1));
    if (!c->is_lbp)
        memset(sc->sqsum, 0, sizeof(uint32_t) * (size_t)(dw + 1));
    for (int y = 0; y < dh; y++) {
        float fy = (float)((y + 0.5) * scale - 0.5);
        int sy = (int)floorf(fy);
        fy -= (float)sy;
        if (sy < 0)
            sy = 0, fy = 0;
        if (sy >= h - 1)
            sy = h - 1, fy = 0;
        int32_t b = (int32_t)lrintf(fy * (1 << RESIZE_BITS));
        const int32_t *r0 = source_row(sc, grey, stride, w, dw, sy);
        const int32_t *r1 = sy + 1 < h ? source_row(sc, grey, stride, w, dw, sy + 1) : r0;
        for (int x = 0; x < dw; x++)
            sc->line[x] = (uint8_t)((r0[x] * ((1 << RESIZE_BITS) - b) + r1[x] * b +
                                     (1 << (2 * RESIZE_BITS - 1))) >> (2 * RESIZE_BITS));
        uint32_t *s = sc->sum + (y + 1) * st, *sp = s - st;
        uint32_t acc = 0;
        s[0] = 0;
        for (int x = 0; x < dw; x++) {
            acc += sc->line[x];
            s[x + 1] = sp[x + 1] + acc;
        }
        if (c->is_lbp)
            continue;
        uint32_t *q = sc->sqsum + (y + 1) * st, *qp = q - st;
        acc = 0;
        q[0] = 0;
        for (int x = 0; x < dw; x++) {
            acc += (uint32_t)sc->line[x] * sc->line[x];
            q[x + 1] = qp[x + 1] + acc;
        }
    }
}

#define BLOCK(p, o, a, b, cc, d) ((int32_t)((p)[(o)[a]] - (p)[(o)[b]] - (p)[(o)[cc]] + (p)[(o)[d]]))

static inline int lbp_code(const uint32_t *p, const int32_t *o)
{
    int32_t cv = BLOCK(p, o, 5, 6, 9, 10);
    return (BLOCK(p, o, 0, 1, 4, 5) >= cv) << 7 | (BLOCK(p, o, 1, 2, 5, 6) >= cv) << 6 |
           (BLOCK(p, o, 2, 3, 6, 7) >= cv) << 5 | (BLOCK(p, o, 6, 7, 10, 11) >= cv) << 4 |
           (BLOCK(p, o, 10, 11, 14, 15) >= cv) << 3 | (BLOCK(p, o, 9, 10, 13, 14) >= cv) << 2 |
           (BLOCK(p, o, 8, 9, 12, 13) >= cv) << 1 | (BLOCK(p, o, 4, 5, 8, 9) >= cv);
}

/* Returns the number of stages passed (nstages = a face; 0 = failed at stage 0). */
static int eval_lbp_stumps(const ParkeCascade *c, const Scratch *sc, const uint32_t *p)
{
    for (int si = 0; si < c->nstages; si++) {
        const ParkeCascadeStage *st = &c->stages[si];
        const ParkeCascadeStump *sp = c->stumps + st->tree0, *end = sp + st->ntrees;
        double sum = 0;
        for (; sp < end; sp++) {
            int code = lbp_code(p, sc->fofs + sp->feature * 16);
            sum += sp->leaf[!((sp->subset[code >> 5] >> (code & 31)) & 1)];
        }
        if (sum < st->threshold)
            return si;
    }
    return c->nstages;
}

static int eval_lbp(const ParkeCascade *c, const Scratch *sc, const uint32_t *p)
{
    if (c->all_stumps)
        return eval_lbp_stumps(c, sc, p);
    for (int si = 0; si < c->nstages; si++) {
        const ParkeCascadeStage *st = &c->stages[si];
        double sum = 0;
        for (int t = st->tree0; t < st->tree0 + st->ntrees; t++) {
            const ParkeCascadeTree *tr = &c->trees[t];
            const ParkeCascadeNode *nodes = c->nodes + tr->node0;
            int i = 0;
            for (;;) {
                const ParkeCascadeNode *nd = &nodes[i];
                int code = lbp_code(p, sc->fofs + (ptrdiff_t)nd->feature * 16);
                int next = (nd->subset[code >> 5] >> (code & 31)) & 1 ? nd->left : nd->right;
                if (next <= 0) {
                    sum += c->leaves[tr->leaf0 - next];
                    break;
                }
                i = next;
            }
        }
        if (sum < st->threshold)
            return si;
    }
    return c->nstages;
}

static inline float haar_value(const ParkeCascadeFeature *f, const uint32_t *p,
                               const int32_t *o)
{
    float v = 0;
    for (int r = 0; r < f->nrects; r++)
        v += f->weight[r] * (float)BLOCK(p, o + r * 4, 0, 1, 2, 3);
    return v;
}

static int eval_haar_stumps(const ParkeCascade *c, const Scratch *sc, const uint32_t *p,
                            float norm)
{
    for (int si = 0; si < c->nstages; si++) {
        const ParkeCascadeStage *st = &c->stages[si];
        const ParkeCascadeStump *sp = c->stumps + st->tree0, *end = sp + st->ntrees;
        double sum = 0;
        for (; sp < end; sp++) {
            float v = haar_value(&c->features[sp->feature], p, sc->fofs + sp->feature * 16);
            sum += sp->leaf[!(v * norm < sp->threshold)];
        }
        if (sum < st->threshold)
            return si;
    }
    return c->nstages;
}

/* As eval_lbp; -1 when the window is too flat to be evaluated (OpenCV's setWindow). */
static int eval_haar(const ParkeCascade *c, const Scratch *sc, const uint32_t *p,
                     const uint32_t *q)
{
    double area = (double)(c->win_w - 2) * (c->win_h - 2);
    int32_t s = BLOCK(p, sc->nofs, 0, 1, 2, 3);
    uint32_t s2 = q[sc->nofs[0]] - q[sc->nofs[1]] - q[sc->nofs[2]] + q[sc->nofs[3]];
    double nf = area * s2 - (double)s * s;
    if (nf <= 0)
        return -1;
    float norm = (float)(1.0 / sqrt(nf));
    if (!(area * norm < 0.1))
        return -1;
    if (c->all_stumps)
        return eval_haar_stumps(c, sc, p, norm);
    for (int si = 0; si < c->nstages; si++) {
        const ParkeCascadeStage *st = &c->stages[si];
        double sum = 0;
        for (int t = st->tree0; t < st->tree0 + st->ntrees; t++) {
            const ParkeCascadeTree *tr = &c->trees[t];
            const ParkeCascadeNode *nodes = c->nodes + tr->node0;
            int i = 0;
            for (;;) {
                const ParkeCascadeNode *nd = &nodes[i];
                float v = haar_value(&c->features[nd->feature], p,
                                     sc->fofs + (ptrdiff_t)nd->feature * 16) * norm;
                int next = v < nd->threshold ? nd->left : nd->right;
                if (next <= 0) {
                    sum += c->leaves[tr->leaf0 - next];
                    break;
                }
                i = next;
            }
        }
        if (sum < st->threshold)
            return si;
    }
    return c->nstages;
}

static int add_hit(Scratch *sc, int x, int y, float f, const ParkeCascade *c)
{
    if (sc->nhits == sc->caphits) {
        int cap = sc->caphits ? 2 * sc->caphits : 256;
        if (cap > PARKE_CASCADE_MAX_HITS)
            return PARKE_ERR_LIMIT;
        ParkeRect *r = realloc(sc->hits, sizeof(*r) * (size_t)cap);
        if (!r)
            return PARKE_ERR(ENOMEM);
        sc->hits = r;
        sc->caphits = cap;
    }
    sc->hits[sc->nhits++] = (ParkeRect){ (int)lrintf((float)x * f), (int)lrintf((float)y * f),
                                         (int)lrintf((float)c->win_w * f),
                                         (int)lrintf((float)c->win_h * f) };
    return 0;
}

static int scan_level(const ParkeCascade *c, Scratch *sc, int dw, int dh, float f)
{
    int step = f < 2 ? 2 : 1, ret;
    for (int y = 0; y <= dh - c->win_h; y += step) {
        const uint32_t *row = sc->sum + (ptrdiff_t)y * sc->stride;
        const uint32_t *qrow = sc->sqsum ? sc->sqsum + (ptrdiff_t)y * sc->stride : NULL;
        for (int x = 0; x <= dw - c->win_w; x += step) {
            int r = c->is_lbp ? eval_lbp(c, sc, row + x) : eval_haar(c, sc, row + x, qrow + x);
            if (r == c->nstages && (ret = add_hit(sc, x, y, f, c)))
                return ret;
            if (r == 0)
                x += step;
        }
    }
    return 0;
}

static int scratch_alloc(const ParkeCascade *c, Scratch *sc, int w, int h)
{
    size_t cells = (size_t)(w + 1) * (h + 1);
    memset(sc, 0, sizeof(*sc));
    sc->stride = w + 1;
    sc->sum = malloc(cells * sizeof(uint32_t));
    sc->sqsum = c->is_lbp ? NULL : malloc(cells * sizeof(uint32_t));
    sc->hrow[0] = malloc(sizeof(int32_t) * (size_t)w * 4);
    sc->line = malloc((size_t)w);
    sc->fofs = malloc(sizeof(int32_t) * 16 * (size_t)c->nfeatures);
    if (!sc->sum || (!c->is_lbp && !sc->sqsum) || !sc->hrow[0] || !sc->line || !sc->fofs)
        return PARKE_ERR(ENOMEM);
    sc->hrow[1] = sc->hrow[0] + w;
    sc->xofs = sc->hrow[0] + 2 * (size_t)w;
    sc->xw = sc->hrow[0] + 3 * (size_t)w;
    feature_offsets(c, sc);
    return 0;
}

static void scratch_free(Scratch *sc)
{
    free(sc->sum);
    free(sc->sqsum);
    free(sc->hrow[0]);
    free(sc->line);
    free(sc->fofs);
    free(sc->hits);
}

static int cmp_area(const void *a, const void *b)
{
    const ParkeRect *p = a, *q = b;
    long d = (long)q->w * q->h - (long)p->w * p->h;
    if (d)
        return d > 0 ? 1 : -1;
    return p->y != q->y ? (p->y > q->y) - (p->y < q->y) : (p->x > q->x) - (p->x < q->x);
}

/* Group, clip to the image, sort largest first, copy out. */
static int finish(Scratch *sc, const ParkeDetectSettings *s, int w, int h, ParkeRect *out,
                  int max, int *count)
{
    int n = parke_group_rectangles(sc->hits, sc->nhits, s->min_neighbors, 0.2, NULL);
    if (n < 0)
        return n;
    int k = 0;
    for (int i = 0; i < n; i++) {
        ParkeRect r = sc->hits[i];
        int x1 = r.x + r.w < w ? r.x + r.w : w, y1 = r.y + r.h < h ? r.y + r.h : h;
        r.x = r.x > 0 ? r.x : 0;
        r.y = r.y > 0 ? r.y : 0;
        r.w = x1 - r.x;
        r.h = y1 - r.y;
        if (r.w > 0 && r.h > 0)
            sc->hits[k++] = r;
    }
    if (k > 1)
        qsort(sc->hits, (size_t)k, sizeof(ParkeRect), cmp_area);
    for (int i = 0; i < k && i < max; i++)
        out[i] = sc->hits[i];
    *count = k;
    return 0;
}

int parke_cascade_detect(const ParkeCascade *c, const uint8_t *grey, int w, int h,
                         ptrdiff_t stride, const ParkeDetectSettings *s,
                         ParkeRect *out, int max, int *count)
{
    ParkeDetectSettings def;
    if (!count)
        return PARKE_ERR(EINVAL);
    *count = 0;
    if (!s)
        parke_detect_default_settings(&def), s = &def;
    if (!c || w < 0 || h < 0 || w > 16384 || h > 16384 || (w && h && (!grey || stride < w)) ||
        max < 0 || (max && !out) || !(s->scale_factor > 1.0001 && s->scale_factor <= 4) ||
        s->min_neighbors < 0 || s->min_size < 0 || s->max_size < 0)
        return PARKE_ERR(EINVAL);
    if (w < c->win_w || h < c->win_h)
        return 0;
    int maxw = s->max_size ? s->max_size : w, maxh = s->max_size ? s->max_size : h;
    maxw = maxw < w ? maxw : w;
    maxh = maxh < h ? maxh : h;
    Scratch sc;
    int ret = scratch_alloc(c, &sc, w, h);
    for (double factor = 1; !ret; factor *= s->scale_factor) {
        float f = (float)factor;
        int ww = (int)lrint(c->win_w * factor), wh = (int)lrint(c->win_h * factor);
        if (ww > maxw || wh > maxh)
            break;
        if (ww < s->min_size || wh < s->min_size)
            continue;
        int dw = (int)lrintf((float)w / f), dh = (int)lrintf((float)h / f);
        if (dw < c->win_w || dh < c->win_h)
            break;
        build_level(c, &sc, grey, w, h, stride, dw, dh);
        ret = scan_level(c, &sc, dw, dh, f);
    }
    if (!ret)
        ret = finish(&sc, s, w, h, out, max, count);
    scratch_free(&sc);
    return ret;
}
