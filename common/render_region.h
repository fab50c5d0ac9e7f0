/*
 * The head's luma inside a box, for the encoder's analysis by synthesis
 * (encoder/refine_abs.h): it compares luma over the face only, and most of a
 * full draw (chroma, the warp, the rest of the head) would be thrown away.
 */
#ifndef PARKE_RENDER_REGION_H
#define PARKE_RENDER_REGION_H

#include "render.h"

/*
 * Draw the luma plane of out inside box (columns [box[0], box[2]), rows
 * [box[1], box[3]), clipped to the picture) as parke_renderer_draw with
 * draw_warp = 0 draws it: the keyframe, then the head.  Pixels outside the
 * box and the chroma planes are left as they are (the shading's fade, §8.6,
 * sees the head's coverage inside the box only: within 8 pixels of a box
 * edge the head crosses it differs).  Returns 0,
 * PARKE_ERR(EINVAL) as parke_renderer_draw.  No allocation.  Afterwards
 * parke_renderer_head_mask refuses until the next full draw.
 */
int parke_renderer_draw_luma_box(ParkeRenderer *r, const ParkePose *pose, const int32_t *au_q12,
                                 int nau, const int box[4], ParkePicture *out);

/* The same with the warp as parke_renderer_draw draws it (the settings'
 * draw_warp): inside the box the full draw's luma, for the body knots'
 * search (encoder/knot_motion.h), whose offsets move the warp below the
 * chin.  The warp's triangles all beyond one side of the box are skipped. */
int parke_renderer_draw_luma_box_warp(ParkeRenderer *r, const ParkePose *pose,
                                      const int32_t *au_q12, int nau, const int box[4],
                                      ParkePicture *out);

/* After draw_luma_box with this box: mask[y * stride + x] = 1 for the
 * pixels of the box (clipped) the head covers, else 0; the rest of mask is
 * left alone.  PARKE_ERR(EINVAL) without a keyframe. */
int parke_renderer_box_mask(const ParkeRenderer *r, const int box[4], uint8_t *mask,
                            ptrdiff_t stride);

/*
 * box = the pixels the head can cover when drawn at pose and au_q12: its
 * vertices' bounds (body mode's neck included) and a pixel more on each
 * side, clipped to the picture (box[0] >= box[2] or box[1] >= box[3] when
 * the head is off it); the head covers no pixel of the box's outermost rows
 * and columns that are not the picture's.  draw_luma_box and box_mask draw
 * and mark nothing of the head outside it.  Returns 0, PARKE_ERR(EINVAL) as
 * parke_renderer_draw.  No allocation.  Afterwards parke_renderer_head_mask
 * refuses until the next full draw.
 */
int parke_renderer_head_bounds(ParkeRenderer *r, const ParkePose *pose, const int32_t *au_q12,
                               int nau, int box[4]);

#endif
