/*
 * Y'CbCr 4:2:0 (BT.601 limited range) to RGB24 for PNG output
 * (docs/renderer.md §9): Q16 coefficients, nearest chroma sample.
 */
#include "fixed.h"
#include "render.h"

void parke_picture_to_rgb24(const ParkePicture *pic, uint8_t *rgb, ptrdiff_t rgb_stride)
{
    for (int y = 0; y < pic->h; y++) {
        const uint8_t *py = pic->data[0] + y * pic->stride[0];
        const uint8_t *pb = pic->data[1] + (y >> 1) * pic->stride[1];
        const uint8_t *pr = pic->data[2] + (y >> 1) * pic->stride[2];
        uint8_t *d = rgb + y * rgb_stride;
        for (int x = 0; x < pic->w; x++) {
            int32_t l = 76309 * (py[x] - 16) + 32768;
            int32_t cb = pb[x >> 1] - 128, cr = pr[x >> 1] - 128;
            d[3 * x] = parke_clip_u8((l + 104597 * cr) >> 16);
            d[3 * x + 1] = parke_clip_u8((l - 25675 * cb - 53279 * cr) >> 16);
            d[3 * x + 2] = parke_clip_u8((l + 132201 * cb) >> 16);
        }
    }
}
