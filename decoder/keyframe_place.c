#include <string.h>

#include "keyframe_place.h"

int parke_keyframe_place(const ParkeSequenceHeader *sh, const ParkePicture *crop, ParkePicture *out)
{
    int ret = parke_picture_alloc(out, sh->frame_width, sh->frame_height);
    if (ret < 0)
        return ret;
    for (int p = 0; p < 3; p++) {
        int w = p ? (out->w + 1) / 2 : out->w, h = p ? (out->h + 1) / 2 : out->h;
        int cw = p ? (crop->w + 1) / 2 : crop->w, ch = p ? (crop->h + 1) / 2 : crop->h;
        int x0 = p ? sh->crop_x >> 1 : sh->crop_x, y0 = p ? sh->crop_y >> 1 : sh->crop_y;
        for (int y = 0; y < h; y++)
            memset(out->data[p] + y * out->stride[p], p ? 128 : 16, (size_t)w);
        if (cw > w - x0)
            cw = w - x0;
        for (int y = 0; y < ch && y0 + y < h && cw > 0; y++)
            memcpy(out->data[p] + (y0 + y) * out->stride[p] + x0, crop->data[p] + y * crop->stride[p],
                   (size_t)cw);
    }
    return 0;
}
