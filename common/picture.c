#include <stdlib.h>
#include <string.h>

#include "parke/common.h"

int parke_picture_alloc(ParkePicture *pic, int w, int h)
{
    memset(pic, 0, sizeof(*pic));
    if (w < 1 || h < 1 || w > 16384 || h > 16384)
        return PARKE_ERR_LIMIT;
    int cw = (w + 1) / 2, ch = (h + 1) / 2;
    /* one block: stride padded to 32 bytes so that kernels may read a little past w */
    ptrdiff_t ys = (w + 31) & ~31, cs = (cw + 31) & ~31;
    size_t size = (size_t)ys * h + 2 * (size_t)cs * ch;
    uint8_t *buf = calloc(1, size + 64);
    if (!buf)
        return PARKE_ERR(ENOMEM);
    pic->w = w;
    pic->h = h;
    pic->data[0] = buf;
    pic->data[1] = buf + ys * h;
    pic->data[2] = pic->data[1] + cs * ch;
    pic->stride[0] = ys;
    pic->stride[1] = pic->stride[2] = cs;
    return 0;
}

void parke_picture_free(ParkePicture *pic)
{
    if (pic)
        free(pic->data[0]);
    memset(pic, 0, sizeof(*pic));
}

void parke_picture_copy(ParkePicture *dst, const ParkePicture *src)
{
    for (int p = 0; p < 3; p++) {
        int w = p ? (src->w + 1) / 2 : src->w, h = p ? (src->h + 1) / 2 : src->h;
        for (int y = 0; y < h; y++)
            memcpy(dst->data[p] + y * dst->stride[p], src->data[p] + y * src->stride[p], w);
    }
}
