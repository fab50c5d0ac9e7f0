/*
 * A smooth texture over the whole picture, for the trackers' tests (neck,
 * knots): every shift of the body shows in it.  Header-only.
 */
#ifndef PARKE_SMOOTH_TEXTURE_H
#define PARKE_SMOOTH_TEXTURE_H

#include <math.h>
#include <stdint.h>

#include "render.h"

static void smooth_texture(ParkePicture *p)
{
    for (int y = 0; y < p->h; y++)
        for (int x = 0; x < p->w; x++)
            p->data[0][y * p->stride[0] + x] =
                (uint8_t)lrint(128 + 50 * sin(x * 0.13) * cos(y * 0.09) + 30 * sin((x + 2 * y) * 0.04));
    for (int pl = 1; pl < 3; pl++)
        for (int y = 0; y < (p->h + 1) / 2; y++)
            for (int x = 0; x < (p->w + 1) / 2; x++)
                p->data[pl][y * p->stride[pl] + x] = (uint8_t)(128 + (x + y) % 16);
}

#endif
