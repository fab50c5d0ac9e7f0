/*
 * The body motion of a frame against the keyframe (docs/renderer.md §8.5):
 * a translation and a scale about the picture's bottom centre that carry the
 * keyframe's shoulders onto the frame's, found by a coordinate descent on the
 * luma SAD at quarter resolution, started from the last frame's motion.
 */
#ifndef PARKE_BODY_MOTION_H
#define PARKE_BODY_MOTION_H

#include <stdint.h>

#include "parke/common.h"

typedef struct ParkeBodyTracker {
    int w, h;                   /* quarter resolution */
    float *key, *cur;
    int *col_i;                 /* scratch: per column, the keyframe column and fraction */
    float *col_f;
    uint16_t *col_sum;          /* scratch: four rows' sums, 4 w columns */
    double m[3];                /* last estimate: x, y (quarter px), scale */
    double out[3];              /* filtered: x, y (full px), scale */
} ParkeBodyTracker;

/* Start from a keyframe (the whole frame): motion 0.  0 or PARKE_ERR(ENOMEM). */
int parke_body_keyframe(ParkeBodyTracker *t, const ParkePicture *key);
/*
 * The motion of pic, whose face lies inside box (x0, y0, x1, y1, full
 * pixels; the shoulders are looked for below row box[4], the nose, and
 * outside the box's columns): body[0], body[1] Q16 pixels, body[2] the
 * scale minus 1 in Q16, within the bitstream's ranges.
 */
void parke_body_estimate(ParkeBodyTracker *t, const ParkePicture *pic, const int box[5],
                         int32_t body[3]);
void parke_body_free(ParkeBodyTracker *t);

#endif
