/*
 * Least-squares shading of the head (shade_fit.h) on block means: the
 * shading is smooth, and a fit on single pixels of a misregistered head
 * takes contrast out (the drawn pixel predicts the camera's only in part, so
 * the gain comes out below 1 with an offset that makes up for it: a blur,
 * not light).  The means of 8 x 8 blocks keep the light and lose most of
 * the misregistration.  Every 2nd row and column is sampled.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "shade_fit.h"

/* Solve the symmetric 4x4 system a s = b by Gaussian elimination with
 * partial pivoting; 1 when singular. */
static int solve4(double a[4][4], double b[4], double s[4])
{
    for (int c = 0; c < 4; c++) {
        int p = c;
        for (int r = c + 1; r < 4; r++)
            if (fabs(a[r][c]) > fabs(a[p][c]))
                p = r;
        if (fabs(a[p][c]) < 1e-9)
            return 1;
        if (p != c) {
            for (int k = 0; k < 4; k++) {
                double t = a[c][k];
                a[c][k] = a[p][k];
                a[p][k] = t;
            }
            double t = b[c];
            b[c] = b[p];
            b[p] = t;
        }
        for (int r = c + 1; r < 4; r++) {
            double f = a[r][c] / a[c][c];
            for (int k = c; k < 4; k++)
                a[r][k] -= f * a[c][k];
            b[r] -= f * b[c];
        }
    }
    for (int c = 3; c >= 0; c--) {
        double v = b[c];
        for (int k = c + 1; k < 4; k++)
            v -= a[c][k] * s[k];
        s[c] = v / a[c][c];
    }
    return 0;
}

typedef struct Sum {
    int32_t n, c, d;          /* pixels sampled, sums of camera and drawn luma */
    int32_t f, fd;            /* sums of the fade's weight (0..8) and of it times drawn */
} Sum;

typedef struct Block {
    double w, v, t, dx, dy;   /* pixels, drawn mean, camera minus drawn, centre - (cx, cy) */
    double f;                 /* the fade's mean weight (0..1) */
} Block;

/* v: the drawn mean under the fade's weight; the shading's part of the
 * block mean is v (s0 + s1 dx + s2 dy) + f s3. */
static double residual(const Block *u, const double s[4])
{
    return u->t - (u->v * (s[0] + s[1] * u->dx + s[2] * u->dy) + u->f * s[3]);
}

/* The weighted least squares over the blocks whose residual under s_in is
 * below cut (cut = HUGE_VAL: all; s then need not be set). */
static int fit_blocks(const Block *use, int n, double cut, double s[4])
{
    double a[4][4] = { { 0 } }, b[4] = { 0 }, in[4];
    memcpy(in, s, sizeof(in));
    int m = 0;
    for (int k = 0; k < n; k++) {
        const Block *u = &use[k];
        if (cut < HUGE_VAL && fabs(residual(u, in)) > cut)
            continue;
        double row[4] = { u->v, u->v * u->dx, u->v * u->dy, u->f };
        for (int p = 0; p < 4; p++) {
            for (int q = p; q < 4; q++)
                a[p][q] += u->w * row[p] * row[q];
            b[p] += u->w * row[p] * u->t;
        }
        m++;
    }
    if (m < 12)
        return 1;
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < i; k++)
            a[i][k] = a[k][i];
    /* the gain itself is not fitted (s[0] = 0): on the block means it still
     * took contrast out wherever the texture differs (an open mouth), and
     * the slopes and the offset carry the light (docs/live-encoder.md) */
    for (int k = 0; k < 4; k++)
        a[0][k] = a[k][0] = 0;
    a[0][0] = 1, b[0] = 0;
    return solve4(a, b, s);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *d, int n)
{
    qsort(d, (size_t)n, sizeof(*d), cmp_double);
    return n & 1 ? d[n / 2] : 0.5 * (d[n / 2 - 1] + d[n / 2]);
}

/* Blocks of SHADE_BLOCK x SHADE_BLOCK pixels; a block counts when the head
 * covers at least 3/4 of the pixels sampled in it. */
#define SHADE_BLOCK 8

/* The decoder's fade (docs/renderer.md §8.6): f[i] = min(d - 1, 8) at the
 * city-block distance d of the box's pixel i from the nearest pixel of the
 * picture the mask leaves out (outside the box: left out, outside the
 * picture: not), by two chamfer passes. */
static void fade_weights(const uint8_t *mask, ptrdiff_t mask_stride, int x0, int y0, int bw,
                         int bh, int w, int h, uint8_t *f)
{
    for (int y = 0; y < bh; y++)
        for (int x = 0; x < bw; x++) {
            int d = mask[(ptrdiff_t)(y0 + y) * mask_stride + x0 + x] ? 9 : 0;
            if (d && ((x == 0 && x0 > 0) || (y == 0 && y0 > 0)))
                d = 1;
            if (d && x > 0 && f[y * bw + x - 1] + 1 < d)
                d = f[y * bw + x - 1] + 1;
            if (d && y > 0 && f[(y - 1) * bw + x] + 1 < d)
                d = f[(y - 1) * bw + x] + 1;
            f[y * bw + x] = (uint8_t)d;
        }
    for (int y = bh - 1; y >= 0; y--)
        for (int x = bw - 1; x >= 0; x--) {
            int d = f[y * bw + x];
            if (d && ((x == bw - 1 && x0 + bw < w) || (y == bh - 1 && y0 + bh < h)))
                d = 1;
            if (d && x < bw - 1 && f[y * bw + x + 1] + 1 < d)
                d = f[y * bw + x + 1] + 1;
            if (d && y < bh - 1 && f[(y + 1) * bw + x] + 1 < d)
                d = f[(y + 1) * bw + x] + 1;
            f[y * bw + x] = (uint8_t)d;
        }
    for (size_t i = 0; i < (size_t)bw * bh; i++)
        f[i] = f[i] ? f[i] - 1 : 0;
}

int parke_shade_fit(const ParkePicture *cam, const ParkePicture *drawn, const uint8_t *mask,
                    ptrdiff_t mask_stride, const int box[4], int cx, int cy, double s[4])
{
    memset(s, 0, 4 * sizeof(*s));
    int x0 = box[0] < 0 ? 0 : box[0], y0 = box[1] < 0 ? 0 : box[1];
    int x1 = box[2] > cam->w ? cam->w : box[2], y1 = box[3] > cam->h ? cam->h : box[3];
    if (x1 <= x0 || y1 <= y0)
        return 1;
    int bw = (x1 - x0 + SHADE_BLOCK - 1) / SHADE_BLOCK, bh = (y1 - y0 + SHADE_BLOCK - 1) / SHADE_BLOCK;
    size_t nb = (size_t)bw * bh;
    Sum *blk = calloc(nb, sizeof(*blk));
    Block *use = malloc(nb * sizeof(*use));
    double *dev = malloc(nb * sizeof(*dev));
    uint8_t *fade = malloc((size_t)(x1 - x0) * (y1 - y0));
    int ret = 1;
    if (!blk || !use || !dev || !fade)
        goto done;
    fade_weights(mask, mask_stride, x0, y0, x1 - x0, y1 - y0, cam->w, cam->h, fade);
    for (int y = y0; y < y1; y += 2) {
        const uint8_t *c = cam->data[0] + (ptrdiff_t)y * cam->stride[0];
        const uint8_t *d = drawn->data[0] + (ptrdiff_t)y * drawn->stride[0];
        const uint8_t *m = mask + (ptrdiff_t)y * mask_stride;
        const uint8_t *fw = fade + (size_t)(y - y0) * (x1 - x0) - x0;
        int row = (y - y0) / SHADE_BLOCK * bw;
        for (int x = x0; x < x1; x += 2)
            if (m[x]) {
                int k = row + (x - x0) / SHADE_BLOCK;
                blk[k].n++, blk[k].c += c[x], blk[k].d += d[x];
                blk[k].f += fw[x], blk[k].fd += fw[x] * d[x];
            }
    }
    const int full = (SHADE_BLOCK / 2) * (SHADE_BLOCK / 2);
    int n = 0;
    for (int j = 0; j < bh; j++)
        for (int i = 0; i < bw; i++) {
            int k = j * bw + i;
            if (4 * blk[k].n < 3 * full)
                continue;
            Block *u = &use[n++];
            u->w = blk[k].n;
            u->v = (double)blk[k].fd / (8 * u->w);
            u->f = (double)blk[k].f / (8 * u->w);
            u->t = (double)(blk[k].c - blk[k].d) / u->w;
            u->dx = x0 + i * SHADE_BLOCK + SHADE_BLOCK / 2 - cx;
            u->dy = y0 + j * SHADE_BLOCK + SHADE_BLOCK / 2 - cy;
        }
    if (n < 12 || fit_blocks(use, n, HUGE_VAL, s))
        goto done;
    /* again without the blocks the plane does not explain (an open mouth,
     * the eyes, an edge the head misses): three robust deviations, at
     * least two luma levels */
    for (int k = 0; k < n; k++)
        dev[k] = fabs(residual(&use[k], s));
    double cut = fmax(2, 3 * 1.4826 * median(dev, n)), r[4];
    memcpy(r, s, sizeof(r));
    if (fit_blocks(use, n, cut, r) == 0)
        memcpy(s, r, sizeof(r));
    ret = 0;
done:
    if (ret)
        memset(s, 0, 4 * sizeof(*s));
    free(blk);
    free(use);
    free(dev);
    free(fade);
    return ret;
}
