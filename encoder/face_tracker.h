/*
 * Face tracking on video: the cascade detector finds the face at the start
 * and after a loss; on every other frame the 68 landmarks are fitted from the
 * implied dlib box of the previous frame's landmarks (shape_predictor.h), so
 * a frame normally costs one landmark fit (< 1 ms).
 *
 * Loss (the detector runs again, on the same frame):
 *  - box drift: the implied box of the new fit is compared with the box it
 *    was fitted from; drift = max(|centre shift x|, |centre shift y|,
 *    |size change|) / size.  On a face the fit is a near fixed point of
 *    "fit, take the implied box", so drift is small (~0.01 on still frames).
 *    Above rebox_drift the face moved fast: fit once more from the new box.
 *    Still above loss_drift after that, the fit has no stable face under it:
 *    lost.
 *  - box following: the points are fitted a second time from the box moved
 *    by 10 % of its size.  On a face the trees pull the points back onto the
 *    features, so they move by a small part of the shift (follow ~0.0-0.3);
 *    on a non-face they move with the box (follow ~1).  The running mean
 *    (weight 1/2 per measurement) above loss_follow is a loss.  This catches a fit
 *    that slid off the face onto background, which drift alone does not;
 *  - a box that shrinks below min_face pixels, grows past 4 frame sides, or
 *    whose centre leaves the frame;
 *  - verification: every verify_interval frames the detector looks in a
 *    window around the face; after verify_misses misses in a row the track
 *    is dropped (this catches a fit that sits still on something that is no
 *    longer a face, which the drift test cannot see).
 * When the detector finds several faces, the largest is tracked; the count
 * is reported.
 */
#ifndef PARKE_FACE_TRACKER_H
#define PARKE_FACE_TRACKER_H

#include <stddef.h>
#include <stdint.h>

#include "cascade.h"
#include "landmark_filter.h"
#include "shape_predictor.h"

typedef struct ParkeFaceTracker ParkeFaceTracker;

typedef struct ParkeFaceTrackerSettings {
    ParkeDetectSettings detect; /* full-frame detection; defaults of cascade.h */
    int rebox;                  /* re-box passes after a detection; default 1 */
    float rebox_drift;          /* fit again when drift exceeds this; default 0.04 */
    float loss_drift;           /* lost when drift still exceeds this; default 0.25 */
    float loss_follow;          /* lost when the running mean of `follow` exceeds this;
                                   default 0.6; 0 = no check (saves one fit per frame) */
    float follow_skip;          /* while that mean is below this, measure `follow` on
                                   every 2nd frame only (the others report the last
                                   value); default 0.3, 0 = every frame */
    float min_face;             /* lost when the box gets smaller (pixels); default 20 */
    int verify_interval;        /* frames between verifications, 0 = never; default 25 */
    int verify_misses;          /* misses in a row that drop the track; default 4 */
    int search_interval;        /* without a face, run the detector on every n-th frame
                                   (and right after a loss); default 2 */
    float search_scale;         /* after a loss, searches look for faces of at least this
                                   fraction of the lost one's size (the detector's
                                   coarser scales, 40-60 % of its cost)... */
    int search_full;            /* ...except every n-th search (the first one included),
                                   which looks for every size; defaults 0.7 and 4;
                                   search_scale 0 = every search looks for every size */
    int filter;                 /* 1 (default): temporally filter the points */
    ParkeLandmarkFilterSettings filter_settings; /* landmark_filter.h defaults */
} ParkeFaceTrackerSettings;

typedef struct ParkeFaceResult {
    int found;              /* 1: a face and its points are below */
    int detected;           /* the detector ran on this frame */
    int faces;              /* faces seen by the last detector run */
    int lost;               /* the track was lost on this frame */
    ParkeRect det;          /* the detection used, when detected */
    float fit_box[4];       /* dlib-style box of the final fit (l, t, r, b) */
    float drift;            /* the consistency measure above */
    float follow;           /* how much a box shift moves the points (0: none, 1: all) */
    float raw[PARKE_SHAPE_POINTS][2]; /* unfiltered points */
    float pts[PARKE_SHAPE_POINTS][2]; /* filtered points (= raw without the filter) */
} ParkeFaceResult;

void parke_face_tracker_default_settings(ParkeFaceTrackerSettings *s);

/* The tracker borrows c and sp (they must outlive it).  s may be NULL. */
int parke_face_tracker_new(ParkeFaceTracker **out, const ParkeCascade *c,
                           const ParkeShapePredictor *sp, const ParkeFaceTrackerSettings *s);
void parke_face_tracker_free(ParkeFaceTracker **t);
/* Drop the track; the next frame starts with a detection. */
void parke_face_tracker_reset(ParkeFaceTracker *t);

/*
 * Process one 8-bit full-range grey frame.  Returns 0 (res->found says
 * whether there is a face) or a negative error.
 */
int parke_face_tracker_process(ParkeFaceTracker *t, const uint8_t *grey, int w, int h,
                               ptrdiff_t stride, ParkeFaceResult *res);

/* Limited-range luma (16..235, as ParkePicture holds it) to full-range grey. */
void parke_face_grey_from_luma(const uint8_t *y, ptrdiff_t ystride, int w, int h, uint8_t *grey,
                               ptrdiff_t gstride);

#endif
