/*
 * The head's shading (docs/renderer.md §8.6): a planar gain and an offset
 * on the luma the head pass drew, so that the keyframe's lighting can follow
 * a head that turns or leans towards the light.  A pass of its own over the
 * head's z-buffer coverage, after the head and the warp: the head's span
 * kernels stay as they are, and a frame without shading costs nothing.
 */
#include "render_internal.h"

int parke_renderer_set_shade(ParkeRenderer *r, const int32_t shade[PARKE_SHADE_COMPONENTS])
{
    if (!r || !shade || shade[0] < -PARKE_SHADE_MAX_GAIN || shade[0] > PARKE_SHADE_MAX_GAIN ||
        shade[1] < -PARKE_SHADE_MAX_SLOPE || shade[1] > PARKE_SHADE_MAX_SLOPE ||
        shade[2] < -PARKE_SHADE_MAX_SLOPE || shade[2] > PARKE_SHADE_MAX_SLOPE ||
        shade[3] < -PARKE_SHADE_MAX_OFFSET || shade[3] > PARKE_SHADE_MAX_OFFSET)
        return PARKE_ERR(EINVAL);
    for (int i = 0; i < PARKE_SHADE_COMPONENTS; i++)
        r->shade[i] = shade[i];
    return 0;
}

/* One row: every pixel is shaded and the head's kept, without a branch or
 * a carried sum, so that the compiler can run the row in vector lanes; the
 * gain fits in 32 bits (|g0| + |gx| (|x - cx|) < 2^25 inside the limits). */
static void shade_row(uint8_t *y, const int32_t *zb, int n, int32_t g0, int32_t gx, int32_t off)
{
    for (int i = 0; i < n; i++) {
        int32_t g = g0 + gx * i;
        g = g < 0 ? 0 : g > 2 * 65536 ? 2 * 65536 : g;
        int32_t v = (y[i] * g + off + 32768) >> 16;
        v = v < 0 ? 0 : v > 255 ? 255 : v;
        y[i] = zb[i] != INT32_MAX ? (uint8_t)v : y[i];
    }
}

void parke_render_shade(ParkeRenderer *r, ParkePicture *out, const int box[4])
{
    const int32_t *s = r->shade;
    if (!s[0] && !s[1] && !s[2] && !s[3])
        return;
    int x0 = box[0] < 0 ? 0 : box[0], y0 = box[1] < 0 ? 0 : box[1];
    int x1 = box[2] > r->w ? r->w : box[2], y1 = box[3] > r->h ? r->h : box[3];
    int32_t off = s[3] * 4096;    /* Q4 luma to Q16 */
    for (int y = y0; y < y1 && x0 < x1; y++) {
        int32_t g = 65536 + s[0] + s[1] * (x0 - r->shade_cx) + s[2] * (y - r->shade_cy);
        shade_row(out->data[0] + (ptrdiff_t)y * out->stride[0] + x0,
                  r->zbuf + (size_t)y * r->w + x0, x1 - x0, g, s[1], off);
    }
}
