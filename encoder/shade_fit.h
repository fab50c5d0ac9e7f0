/*
 * The head's shading against the camera (docs/renderer.md §8.6,
 * docs/live-encoder.md "Shading"): the planar gain and offset that take the
 * head as drawn closest to the camera frame in least squares.
 */
#ifndef PARKE_SHADE_FIT_H
#define PARKE_SHADE_FIT_H

#include <stdint.h>

#include "parke/common.h"

/*
 * Over the pixels of box (columns [box[0], box[2]), rows [box[1], box[3]))
 * with mask[y * mask_stride + x] set, every 2nd row and column, in blocks of
 * 8 x 8 pixels that the mask covers to 3/4: the shading s (gain - 1, its x
 * and y slopes per pixel about (cx, cy), the offset in luma levels) with
 * s[0] = 0 minimising the sum over the blocks' means of (cam - (drawn (1 +
 * s1 dx + s2 dy) + s3))^2, weighted by their pixels, then again without the
 * blocks whose residual is over three robust deviations (at least 2 levels).
 * Returns 0, or 1 when fewer than 12 blocks count, the system is singular
 * or memory runs out (s is then 0).
 */
int parke_shade_fit(const ParkePicture *cam, const ParkePicture *drawn, const uint8_t *mask,
                    ptrdiff_t mask_stride, const int box[4], int cx, int cy, double s[4]);

#endif
