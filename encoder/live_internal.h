/* Shared between live.c (the frame loop) and live_keyframe.c (choosing and
 * building keyframes, identity and scene checks). */
#ifndef PARKE_LIVE_INTERNAL_H
#define PARKE_LIVE_INTERNAL_H

#include "body_motion.h"
#include "knot_motion.h"
#include "neck_motion.h"
#include "face_models.h"
#include "live.h"
#include "photo_fit.h"
#include "render.h"

#define LIVE_THUMB_W 32
#define LIVE_THUMB_H 24
#define LID_MOVE 512             /* AU45 change (Q12) that refines a frame anyway: an eighth
                                  * of shut; the encoder's forced blink frames cross a quarter */
#define LIVE_ID_VOTES 3          /* verdicts of one kind that decide the identity check */
#define LIVE_ID_WAIT 250         /* face frames it waits for them (10 s at 25 fps) */

/* A frame read and tracked, waiting to be analysed. */
typedef struct LiveSlot {
    ParkePicture pic;
    ParkeFaceResult res;
    int64_t index;
    double t_track;
} LiveSlot;

struct ParkeLive {
    ParkeLiveSettings s;
    ParkeMediaIn *media;
    ParkeCascade *cascade;
    ParkeShapePredictor *sp;
    ParkeFaceTracker *tracker;
    const ParkeModel *generic;
    uint8_t *grey, *mask;
    uint8_t *cover;              /* the head's coverage (estimate_shade) */
    LiveSlot *slots;
    int cap, nbuf, pos;          /* held frames; the next one to emit */
    int eof;
    int64_t frames_read;
    /* the keyframe */
    int have_key, key_pending;
    ParkeLiveKeyframe key;
    ParkePhotoFit pf;
    ParkePicture key_pic;
    uint8_t key_thumb[LIVE_THUMB_W * LIVE_THUMB_H];
    float key_box[4];
    ParkeTrackParams *track;
    ParkeRefiner *refiner;
    ParkeRenderer *renderer;     /* identity check renders */
    ParkePicture render_pic;
    ParkeBodyTracker body;       /* against the keyframe (s.body) */
    double shade[4];             /* the smoothed shading (s.shade), frame units */
    int32_t shade_q[4];          /* and in the renderer's units */
    int have_shade;              /* shade holds an estimate since the keyframe or a loss */
    ParkeNeckTracker neck;       /* renders against the frame (s.body && s.neck) */
    ParkeKnotTracker knot;       /* likewise (s.body && s.knots) */
    /* the frame loop */
    int face_prev, ever_face, scene_count;
    uint8_t prev_thumb[LIVE_THUMB_W * LIVE_THUMB_H];  /* the last face frame (cut detection) */
    int64_t prev_thumb_next;     /* its input frame + 1, 0 none */
    int id_reason, id_left;      /* the identity vote: why it started (a return or a cut),
                                  * face frames it may still take, 0 none */
    int id_same, id_other;       /* its verdicts so far */
    int32_t eye_prev[2];         /* AU45L/R chosen on the last frame (valid when face_prev) */
    int have_corr;               /* corr: refined - landmark pose of the last refined frame */
    int no_refine_next;          /* parke_live_refine_next(lv, 0) for the next frame */
    int refine_told;             /* parke_live_refine_next was called: it says what is coded */
    int32_t lid_prev[2];         /* AU45L/R of the last face frame before its refinement */
    ParkePose corr;
    int ever_found, haar_on;     /* the tracker found a face once; Haar cascade loaded */
    int64_t face_frames;
};

/* Read the next input frame into slot lv->nbuf and track it; PARKE_ERR_EOF at the end. */
int parke_live_read_slot(ParkeLive *lv, char *err, size_t errlen);
/* Hold frames from lv->slots[0] on until the selector is done; build the
 * keyframe from the best (lv->key_pending is set).  No face at all: no
 * keyframe, returns 0. */
int parke_live_select_keyframe(ParkeLive *lv, int reason, char *err, size_t errlen);
/* Does the face frame in slot (a keyframe in place) start a new keyframe?
 * PARKE_LIVE_KEY_IDENTITY (another person after a face loss),
 * PARKE_LIVE_KEY_SCENE (a cut to another person, or the background differs
 * from the keyframe's for scene_frames frames), -1 no. */
int parke_live_keyframe_reason(ParkeLive *lv, const LiveSlot *slot);
void parke_live_keyframe_free(ParkeLive *lv);
/* 1 when candidate b (error sse_b) is to be taken over a (sse_a): with
 * the last frame's value prev (NULL: none) the candidate nearer to it is
 * kept unless the other's error is lower by the fraction stay; else the
 * lower error, a on a tie. */
int parke_live_eye_pick(uint64_t sse_a, uint64_t sse_b, int32_t a, int32_t b, const int32_t *prev,
                        double stay);
/* Per eye (unit[0] AU45L on points 42-47, unit[1] AU45R on 36-41; -1 none)
 * au[unit] or alt, whichever draws closer to pic around that eye; with the
 * last face frame's lids prev (NULL: none) the one nearer to them is kept
 * unless the other's error is lower by the fraction stay.  out is a picture
 * of pic's size to draw into.  Returns 0 or the renderer's error (au
 * unchanged). */
int parke_live_choose_eyes(ParkeRenderer *ren, const ParkePicture *pic, ParkePicture *out,
                           const float lm[PARKE_NUM_LANDMARKS][2], const ParkePose *pose,
                           int32_t *au, int nau, const int unit[2], const int32_t alt[2],
                           const int32_t *prev, double stay);
/* Eyelids fitted to the person: the specific model's lid vertices of AU45
 * unit u and the keyframe's au[u] moved together (the keyframe draws the same)
 * so that AU45 = 1 puts the upper lid's edge onto the lower lid as the
 * keyframe shows them (least squares over the edge's vertices) instead of
 * closing only the generic model's gap, within the unit's range.  Returns
 * the keyframe's opening in generic gaps (0: not found). */
double parke_live_fit_lid(ParkeModel *m, const ParkeModel *generic, int32_t *au, int nau, int u);

#endif
