/*
 * The live encoder's texture patch (docs/bitstream.md 5.10): after a
 * keyframe, the frame of the next `window` face frames whose mouth is open
 * widest beyond the keyframe's (AU25 + AU26 + AU27) and whose head is turned
 * least from the keyframe's pose is kept; at the end of the window (or at
 * once, for a frame open and frontal enough; or, when none opened in the
 * window, the first that does in the next 9 windows) its mouth
 * rectangle (the model's lip, teeth and mouth triangles projected at its
 * parameters) goes out as a patch of about `bytes` bytes, once per keyframe.
 * A frame with the mouth opened by less than `min_open` is not worth one.
 */
#ifndef PARKE_LIVE_PATCH_H
#define PARKE_LIVE_PATCH_H

#include <stdint.h>

#include "model.h"
#include "parke/common.h"
#include "pose.h"
#include "stream_writer.h"

typedef struct ParkeLivePatch {
    int bytes;                  /* AV1 target of the patch picture, 0 = no patch; default 500 */
    int window;                 /* face frames looked at after a keyframe; default 1 s (every
                                 * frame before the patch that opens the mouth shows the
                                 * fill colour's dark hole; 1.5 s gave GRID's 3 s clips less) */
    int32_t min_open;           /* Q12 opening beyond the keyframe's; default 614 (0.15:
                                 * GRID's speech opens AU25+26+27 by 0.2-0.5 as analysed) */
    int32_t good_open;          /* a frame open this much and turned at most `good_turn`
                                 * goes out at once (every frame before the patch shows the
                                 * fill colour's dark hole); default 1638 (0.4) */
    int32_t good_turn;          /* Q16 turns of yaw + pitch; default 910 (5 degrees) */
    /* state */
    int64_t seen;               /* face frames looked at since the keyframe */
    int done;                   /* sent, or nothing worth sending, for this keyframe */
    int have;                   /* a candidate is held */
    int32_t best;               /* its score */
    ParkePicture pic;           /* its frame */
    ParkePose pose;
    int32_t au[PARKE_MAX_UNITS];
    int64_t index;              /* its input frame */
} ParkeLivePatch;

void parke_live_patch_init(ParkeLivePatch *p, int bytes, double fps);
void parke_live_patch_free(ParkeLivePatch *p);
/* A new keyframe: look again. */
void parke_live_patch_restart(ParkeLivePatch *p);
/* One face frame (input frame index, pic, pose, au by model unit) under the keyframe (key_pose,
 * key_au) of model m.  Returns 1 when the window is over and a patch is due
 * (parke_live_patch_send), 0 otherwise, negative on error. */
int parke_live_patch_offer(ParkeLivePatch *p, const ParkeModel *m, int64_t index,
                           const ParkePicture *pic, const ParkePose *pose, const int32_t *au,
                           const ParkePose *key_pose, const int32_t *key_au);
/* Send the candidate through w (specific model m for its rectangle);
 * err receives a one-line reason. */
int parke_live_patch_send(ParkeLivePatch *p, ParkeStreamWriter *w, const ParkeModel *m,
                          char *err, size_t errlen);

#endif
