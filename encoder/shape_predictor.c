/*
 * ERT inference (FACE-DATA-FORMATS.md a.5) and the box helpers of a.6.
 * Everything is float with a fixed number of coordinates (136), so the leaf
 * additions vectorise; a fit touches no heap memory.
 */
#include <math.h>
#include <string.h>

#include "shape_predictor_internal.h"

/* 2x2 part [[a, -b], [b, a]] of the least-squares similarity initial -> cur. */
static void similarity(const ParkeShapePredictor *sp, const float *cur, float *a, float *b)
{
    double mx = 0, my = 0, sa = 0, sb = 0;
    for (int i = 0; i < PARKE_SHAPE_POINTS; i++)
        mx += cur[2 * i], my += cur[2 * i + 1];
    mx /= PARKE_SHAPE_POINTS;
    my /= PARKE_SHAPE_POINTS;
    for (int i = 0; i < PARKE_SHAPE_POINTS; i++) {
        double fx = sp->init_centred[2 * i], fy = sp->init_centred[2 * i + 1];
        double tx = cur[2 * i] - mx, ty = cur[2 * i + 1] - my;
        sa += fx * tx + fy * ty;
        sb += fx * ty - fy * tx;
    }
    *a = (float)(sa / sp->init_norm);
    *b = (float)(sb / sp->init_norm);
}

/* Sample the level's feature pixels around the current shape. */
static void sample(const ParkeSpLevel *lv, const float *cur, float a, float b, const uint8_t *grey,
                   int w, int h, ptrdiff_t stride, const float box[4], float *feat)
{
    double bw = (double)box[2] - box[0], bh = (double)box[3] - box[1];
    for (int k = 0; k < lv->npixels; k++) {
        int j = lv->anchor[k];
        float dx = lv->delta[2 * k], dy = lv->delta[2 * k + 1];
        float ux = a * dx - b * dy + cur[2 * j], uy = b * dx + a * dy + cur[2 * j + 1];
        double X = floor(box[0] + ux * bw + 0.5), Y = floor(box[1] + uy * bh + 0.5);
        feat[k] = X >= 0 && X < w && Y >= 0 && Y < h
                      ? grey[(ptrdiff_t)Y * stride + (ptrdiff_t)X] : 0.f;
    }
}

/*
 * The features of a level do not depend on the shape the trees add to, so
 * all leaves are found first and added after: the walks' mispredicted
 * branches no longer stall the leaf loads, and the leaf to come is
 * prefetched (the leaves are most of the 100 MB model, none in cache).  The
 * additions keep the tree order, so the result is the same to the bit.
 */
static void run_trees(const ParkeShapePredictor *sp, const ParkeSpLevel *lv, const float *feat,
                      float *restrict cur)
{
    enum { AHEAD = 8 };
    const int ns = sp->nsplits, nt = lv->ntrees;
    const float *leaf[PARKE_SP_MAX_TREES];
    for (int t = 0; t < nt; t++) {
        const ParkeSpSplit *s = lv->splits + (size_t)t * ns;
        int i = 0;
        while (i < ns)
            i = 2 * i + 2 - (feat[s[i].idx1] - feat[s[i].idx2] > s[i].thresh);
        leaf[t] = lv->leaves + ((size_t)t * sp->nleaves + (size_t)(i - ns)) * PARKE_SP_COORDS;
    }
    for (int t = 0; t < nt; t++) {
        if (t + AHEAD < nt)
            for (int k = 0; k < PARKE_SP_COORDS; k += 16)
                __builtin_prefetch(leaf[t + AHEAD] + k);
        const float *restrict l = leaf[t];
        for (int k = 0; k < PARKE_SP_COORDS; k++)
            cur[k] += l[k];
    }
}

int parke_shape_predictor_fit(const ParkeShapePredictor *sp, const uint8_t *grey, int w, int h,
                              ptrdiff_t stride, const float box[4],
                              float pts[PARKE_SHAPE_POINTS][2])
{
    float cur[PARKE_SP_COORDS], feat[PARKE_SP_MAX_PIXELS];
    if (!sp || !grey || !box || !pts || w < 1 || h < 1 || stride < w)
        return PARKE_ERR(EINVAL);
    for (int i = 0; i < 4; i++)
        if (!(fabsf(box[i]) < 1e6f))
            return PARKE_ERR(EINVAL);
    memcpy(cur, sp->initial, sizeof(cur));
    for (int l = 0; l < sp->nlevels; l++) {
        const ParkeSpLevel *lv = &sp->level[l];
        float a, b;
        similarity(sp, cur, &a, &b);
        sample(lv, cur, a, b, grey, w, h, stride, box, feat);
        run_trees(sp, lv, feat, cur);
    }
    double bw = (double)box[2] - box[0], bh = (double)box[3] - box[1];
    for (int i = 0; i < PARKE_SHAPE_POINTS; i++) {
        pts[i][0] = (float)(box[0] + cur[2 * i] * bw);
        pts[i][1] = (float)(box[1] + cur[2 * i + 1] * bh);
    }
    return 0;
}

void parke_shape_implied_box(const ParkeShapePredictor *sp,
                             const float pts[PARKE_SHAPE_POINTS][2], float box[4])
{
    double mx = 0, my = 0, sa = 0, sb = 0;
    for (int i = 0; i < PARKE_SHAPE_POINTS; i++)
        mx += pts[i][0], my += pts[i][1];
    mx /= PARKE_SHAPE_POINTS;
    my /= PARKE_SHAPE_POINTS;
    for (int i = 0; i < PARKE_SHAPE_POINTS; i++) {
        double fx = sp->init_centred[2 * i], fy = sp->init_centred[2 * i + 1];
        double tx = pts[i][0] - mx, ty = pts[i][1] - my;
        sa += fx * tx + fy * ty;
        sb += fx * ty - fy * tx;
    }
    double s = sqrt(sa * sa + sb * sb) / sp->init_norm;
    box[0] = (float)(mx - s * sp->init_mean[0]);
    box[1] = (float)(my - s * sp->init_mean[1]);
    box[2] = (float)(box[0] + s);
    box[3] = (float)(box[1] + s);
}

void parke_shape_box_from_detection(const ParkeRect *det, int is_lbp, float box[4])
{
    /* measured offsets of the implied dlib box against each cascade's box (a.6) */
    float dx = is_lbp ? -0.16f : 0.02f, dy = is_lbp ? -0.17f : 0.10f;
    float size = (is_lbp ? 1.31f : 0.92f) * (float)det->w;
    box[0] = (float)det->x + dx * (float)det->w;
    box[1] = (float)det->y + dy * (float)det->h;
    box[2] = box[0] + size;
    box[3] = box[1] + size;
}

int parke_shape_predictor_fit_detection(const ParkeShapePredictor *sp, const uint8_t *grey,
                                        int w, int h, ptrdiff_t stride, const ParkeRect *det,
                                        int is_lbp, int rebox,
                                        float pts[PARKE_SHAPE_POINTS][2], float fit_box[4])
{
    if (!det || !fit_box || rebox < 0)
        return PARKE_ERR(EINVAL);
    parke_shape_box_from_detection(det, is_lbp, fit_box);
    int ret = parke_shape_predictor_fit(sp, grey, w, h, stride, fit_box, pts);
    for (int i = 0; i < rebox && !ret; i++) {
        parke_shape_implied_box(sp, pts, fit_box);
        ret = parke_shape_predictor_fit(sp, grey, w, h, stride, fit_box, pts);
    }
    return ret;
}
