#include <math.h>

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
