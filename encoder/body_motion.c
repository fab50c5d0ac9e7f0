/*
 * Body motion estimation (body_motion.h).  Measured with the same matching
 * at half resolution and a full search as an oracle (docs/live-encoder.md):
 * the shoulders against the background carry the estimate; the collar, in
 * the face's columns, follows the neck and is left out.
 */
#include <math.h>
#include <stdlib.h>

#include "body_motion.h"

#define STEPS 3
#define ITERS 4
#define SMOOTH 0.6     /* weight of the new estimate in the output */

/* 4x4 box means; the four rows are summed first, so that the loops run
 * along rows. */
static void quarter(const ParkePicture *p, float *restrict d, int w, int h,
                    uint16_t *restrict col)
{
    ptrdiff_t s = p->stride[0];
    for (int y = 0; y < h; y++) {
        const uint8_t *restrict a = p->data[0] + 4 * y * s;
        for (int x = 0; x < 4 * w; x++)
            col[x] = (uint16_t)(a[x] + a[x + s] + a[x + 2 * s] + a[x + 3 * s]);
        for (int x = 0; x < w; x++)
            d[y * w + x] = (float)(col[4 * x] + col[4 * x + 1] + col[4 * x + 2] + col[4 * x + 3]) *
                           (1.0f / 16);
    }
}

int parke_body_keyframe(ParkeBodyTracker *t, const ParkePicture *key)
{
    parke_body_free(t);
    t->w = key->w / 4;
    t->h = key->h / 4;
    if (t->w < 4 || t->h < 4)
        return 0;
    t->key = malloc(sizeof(float) * (size_t)t->w * t->h);
    t->cur = malloc(sizeof(float) * (size_t)t->w * t->h);
    t->col_i = malloc(sizeof(int) * (size_t)t->w);
    t->col_f = malloc(sizeof(float) * (size_t)t->w);
    t->col_sum = malloc(sizeof(uint16_t) * 4 * (size_t)t->w);
    if (!t->key || !t->cur || !t->col_i || !t->col_f || !t->col_sum) {
        parke_body_free(t);
        return PARKE_ERR(ENOMEM);
    }
    quarter(key, t->key, t->w, t->h, t->col_sum);
    return 0;
}

void parke_body_free(ParkeBodyTracker *t)
{
    free(t->key);
    free(t->cur);
    free(t->col_i);
    free(t->col_f);
    free(t->col_sum);
    *t = (ParkeBodyTracker){ .m = { 0, 0, 1 }, .out = { 0, 0, 1 } };
}

/* Where the inverse map takes a row or column coordinate v of the frame in
 * the keyframe (a = the scale's anchor, d = the shift), clamped as the
 * bilinear sampling needs it: whole part and fraction.  The map is separable,
 * so it is done once per row and column rather than per pixel. */
static void axis(float v, float a, float d, float is, int n, int *i, float *f)
{
    float k = a + (v - d - a) * is;
    k = k < 0 ? 0 : k > n - 1.001f ? n - 1.001f : k;
    *i = (int)k;
    *f = k - *i;
}

/* SAD of the region against the keyframe mapped by m (the inverse map). */
static double cost(const ParkeBodyTracker *t, const int r[3], const double m[3])
{
    float ax = t->w * 0.5f, ay = (float)t->h, is = (float)(1 / m[2]);
    for (int x = 1; x < t->w - 1; x++)
        axis((float)x, ax, (float)m[0], is, t->w, &t->col_i[x], &t->col_f[x]);
    /* the columns left and right of the face's */
    int e0 = r[1] < t->w - 1 ? r[1] : t->w - 1, s1 = r[2] + 1 > e0 ? r[2] + 1 : e0;
    int span[2][2] = { { 1, e0 }, { s1 > 1 ? s1 : 1, t->w - 1 } };
    double sad = 0;
    for (int y = r[0]; y < t->h - 1; y++) {
        int iy;
        float fy;
        axis((float)y, ay, (float)m[1], is, t->h, &iy, &fy);
        const float *row = t->key + iy * t->w, *cur = t->cur + y * t->w;
        for (int k = 0; k < 2; k++)
            for (int x = span[k][0]; x < span[k][1]; x++) {
                const float *p = row + t->col_i[x];
                float fx = t->col_f[x];
                float v = (p[0] + (p[1] - p[0]) * fx) * (1 - fy) +
                          (p[t->w] + (p[t->w + 1] - p[t->w]) * fx) * fy;
                sad += fabsf(cur[x] - v);
            }
    }
    return sad;
}

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

void parke_body_estimate(ParkeBodyTracker *t, const ParkePicture *pic, const int box[5],
                         int32_t body[3])
{
    body[0] = body[1] = body[2] = 0;
    if (!t->key || pic->w / 4 != t->w || pic->h / 4 != t->h)
        return;
    quarter(pic, t->cur, t->w, t->h, t->col_sum);
    int r[3] = { box[4] / 4, box[0] / 4, (box[2] + 3) / 4 };
    if (r[0] > t->h - 4)
        r[0] = t->h - 4;
    if (r[0] < 1)
        r[0] = 1;
    double m[3] = { t->m[0], t->m[1], t->m[2] }, best = cost(t, r, m);
    static const double step[STEPS][3] = { { 1, 1, 0.02 }, { 0.5, 0.5, 0.01 }, { 0.25, 0.25, 0.005 } };
    for (int l = 0; l < STEPS; l++)
        for (int it = 0, moved = 1; moved && it < ITERS; it++) {
            moved = 0;
            for (int c = 0; c < 3; c++)
                for (int sgn = -1; sgn <= 1; sgn += 2) {
                    double n[3] = { m[0], m[1], m[2] };
                    n[c] += sgn * step[l][c];
                    n[2] = clampd(n[2], 0.78, 1.22);
                    double v = cost(t, r, n);
                    if (v < best) {
                        best = v;
                        m[0] = n[0], m[1] = n[1], m[2] = n[2];
                        moved = 1;
                    }
                }
        }
    m[0] = clampd(m[0], -15, 15);   /* quarter pixels: 60 px */
    m[1] = clampd(m[1], -15, 15);
    for (int c = 0; c < 3; c++) {
        t->m[c] = m[c];
        double v = c < 2 ? 4 * m[c] : m[c];
        t->out[c] += SMOOTH * (v - t->out[c]);
    }
    body[0] = (int32_t)lrint(t->out[0] * 65536);
    body[1] = (int32_t)lrint(t->out[1] * 65536);
    body[2] = (int32_t)lrint((t->out[2] - 1) * 65536);
}
