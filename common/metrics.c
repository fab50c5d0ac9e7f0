#include <math.h>
#include <stdlib.h>

#include "metrics.h"

uint64_t parke_plane_sse(const uint8_t *a, ptrdiff_t as, const uint8_t *b, ptrdiff_t bs, int w, int h)
{
    uint64_t sse = 0;
    for (int y = 0; y < h; y++) {
        uint32_t row = 0;   /* 255^2 * 16384 fits */
        for (int x = 0; x < w; x++) {
            int d = a[y * as + x] - b[y * bs + x];
            row += (uint32_t)(d * d);
        }
        sse += row;
    }
    return sse;
}

double parke_psnr_from_sse(uint64_t sse, uint64_t count)
{
    if (sse == 0 || count == 0)
        return 100.0;
    double mse = (double)sse / (double)count;
    return 10.0 * log10(255.0 * 255.0 / mse);
}

double parke_picture_psnr_y(const ParkePicture *a, const ParkePicture *b)
{
    uint64_t sse = parke_plane_sse(a->data[0], a->stride[0], b->data[0], b->stride[0], a->w, a->h);
    return parke_psnr_from_sse(sse, (uint64_t)a->w * a->h);
}

/* Sums over one 4x4 block: a, b, a^2 + b^2, a*b. */
static void block_sums(const uint8_t *a, ptrdiff_t as, const uint8_t *b, ptrdiff_t bs, int s[4])
{
    int s1 = 0, s2 = 0, ss = 0, s12 = 0;
    for (int y = 0; y < 4; y++)
        for (int x = 0; x < 4; x++) {
            int va = a[y * as + x], vb = b[y * bs + x];
            s1 += va;
            s2 += vb;
            ss += va * va + vb * vb;
            s12 += va * vb;
        }
    s[0] = s1;
    s[1] = s2;
    s[2] = ss;
    s[3] = s12;
}

static double window_ssim(const int *t00, const int *t01, const int *t10, const int *t11)
{
    const double c1 = .01 * .01 * 255 * 255 * 64, c2 = .03 * .03 * 255 * 255 * 64 * 63;
    int s1 = t00[0] + t01[0] + t10[0] + t11[0];
    int s2 = t00[1] + t01[1] + t10[1] + t11[1];
    int ss = t00[2] + t01[2] + t10[2] + t11[2];
    int s12 = t00[3] + t01[3] + t10[3] + t11[3];
    double vars = (double)ss * 64 - (double)s1 * s1 - (double)s2 * s2;
    double covar = (double)s12 * 64 - (double)s1 * s2;
    return (2.0 * s1 * s2 + c1) * (2.0 * covar + c2) /
           (((double)s1 * s1 + (double)s2 * s2 + c1) * (vars + c2));
}

double parke_plane_ssim(const uint8_t *a, ptrdiff_t as, const uint8_t *b, ptrdiff_t bs, int w, int h)
{
    int bw = w / 4, bh = h / 4;
    if (bw < 2 || bh < 2)
        return parke_plane_sse(a, as, b, bs, w, h) == 0 ? 1.0 : 0.0;
    int *rows = malloc(sizeof(int) * 4 * 2 * bw);
    if (!rows)
        return 0.0;
    int *prev = rows, *cur = rows + 4 * bw;
    double total = 0;
    for (int x = 0; x < bw; x++)
        block_sums(a + 4 * x, as, b + 4 * x, bs, prev + 4 * x);
    for (int y = 1; y < bh; y++) {
        for (int x = 0; x < bw; x++)
            block_sums(a + 4 * y * as + 4 * x, as, b + 4 * y * bs + 4 * x, bs, cur + 4 * x);
        for (int x = 0; x + 1 < bw; x++)
            total += window_ssim(prev + 4 * x, prev + 4 * x + 4, cur + 4 * x, cur + 4 * x + 4);
        int *t = prev;
        prev = cur;
        cur = t;
    }
    free(rows);
    return total / ((double)(bh - 1) * (bw - 1));
}

void parke_picture_ssim(const ParkePicture *a, const ParkePicture *b, double ssim[4])
{
    double weight_sum = 0, all = 0;
    for (int p = 0; p < 3; p++) {
        int w = p ? (a->w + 1) / 2 : a->w, h = p ? (a->h + 1) / 2 : a->h;
        ssim[p] = parke_plane_ssim(a->data[p], a->stride[p], b->data[p], b->stride[p], w, h);
        all += ssim[p] * w * h;
        weight_sum += (double)w * h;
    }
    ssim[3] = all / weight_sum;
}
