/*
 * Body knots (docs/renderer.md §8.5, the KNOTS parameters): offsets at a few
 * columns across the picture, linear between them, that bend the body's
 * motion along x, so that a shoulder can rise while the other stays and the
 * collar can follow the head while the shoulders do not.  Each estimate
 * searches the offsets as the oracle did (docs/live-encoder.md "Body
 * knots"): a coordinate descent from the last ones, in steps of 4, 2 and
 * 1 px, on renders by the decoder's renderer in body mode (the warp
 * included), each knot drawn and compared with the camera's picture only in
 * its box of the band below the chin, plus a smoothness term between
 * neighbouring knots; the offsets are used only when they draw the band
 * closer than none.
 */
#ifndef PARKE_KNOT_MOTION_H
#define PARKE_KNOT_MOTION_H

#include <stdint.h>

#include "model.h"
#include "parke/common.h"
#include "pose.h"
#include "render.h"

typedef struct ParkeKnotTracker {
    ParkeRenderer *r;           /* body mode */
    ParkePicture pic;           /* renders */
    int k;                      /* knots */
    int raw[2 * PARKE_MAX_KNOTS];    /* last search result, pixels */
    int use;                    /* it draws the band better than no knots */
    int64_t since;              /* calls since the last search (the keyframe's: a large value) */
    int renders;                /* renders of the last estimate */
} ParkeKnotTracker;

/* Start from a keyframe (as the renderer takes it, focal Q16 px, 0 =
 * orthographic) with k knots (2..PARKE_MAX_KNOTS): offsets 0.  0 or the
 * renderer's error. */
int parke_knot_keyframe(ParkeKnotTracker *t, const ParkeModel *m, const ParkePicture *key,
                        const ParkePose *key_pose, const int32_t *key_au, int nau, int32_t focal,
                        int k);
/*
 * The knots' offsets in frame pic drawn at pose / au (Q12 by model unit) with
 * the body motion body and the neck offset neck (Q16, renderer units): rows
 * y0 .. the bottom the band compared.  knot[2 j], knot[2 j + 1] knot j's x,
 * y in Q16 pixels.  The search runs when search is set (the other calls keep
 * the last result).
 */
void parke_knot_estimate(ParkeKnotTracker *t, const ParkePicture *pic, const ParkePose *pose,
                         const int32_t *au, int nau, const int32_t body[3], const int32_t neck[2],
                         int y0, int search, int32_t *knot);
void parke_knot_free(ParkeKnotTracker *t);

#endif
