/*
 * The offset of the head's neck base (docs/renderer.md §8.5, the NECK
 * parameters): the collar and the neck opening below the chin are drawn by
 * the head's neck, whose base the body motion alone places; the offset that
 * makes the rendered band below the chin match the camera's is found by a
 * coordinate descent on the luma SAD of renders (the decoder's renderer, head
 * pass only), started from the last estimate, kept only when it draws the
 * whole frame (warp included) closer to the camera's than no offset, and
 * smoothed over time.
 */
#ifndef PARKE_NECK_MOTION_H
#define PARKE_NECK_MOTION_H

#include <stdint.h>

#include "model.h"
#include "parke/common.h"
#include "pose.h"
#include "render.h"

typedef struct ParkeNeckTracker {
    ParkeRenderer *r;           /* body mode, no warp */
    ParkePicture pic;           /* renders */
    int raw[2];                 /* last search result, pixels */
    int use;                    /* it draws the whole frame better than no offset */
    double out[2];              /* smoothed, pixels */
    int64_t n;                  /* face frames since the keyframe */
    int renders;                /* renders of the last estimate */
} ParkeNeckTracker;

/* Start from a keyframe (as the renderer takes it, focal Q16 px, 0 =
 * orthographic: the stream's camera): offset 0.  0 or the renderer's error. */
int parke_neck_keyframe(ParkeNeckTracker *t, const ParkeModel *m, const ParkePicture *key,
                        const ParkePose *key_pose, const int32_t *key_au, int nau, int32_t focal);
/*
 * The offset in frame pic drawn at pose / au (Q12 by model unit) with the
 * body motion body (Q16, renderer units): box (x0, y0, x1, y1) the band
 * below the chin compared.  neck[0], neck[1] in Q16 pixels.  The search
 * runs on every every-th call (the rest keep the last result).
 */
void parke_neck_estimate(ParkeNeckTracker *t, const ParkePicture *pic, const ParkePose *pose,
                         const int32_t *au, int nau, const int32_t body[3], const int box[4],
                         int every, int32_t neck[2]);
void parke_neck_free(ParkeNeckTracker *t);

#endif
