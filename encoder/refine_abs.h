/*
 * Analysis by synthesis: refine a frame's pose and some AUs so that the
 * decoder's own rendering (common/render.h, the same fixed-point parameters
 * the stream carries) matches the camera frame.
 *
 * Cost = sum over the face pixels of (rendered Y - camera Y)^2
 *      + N * prior * sum_j ((p_j - start_j) / sigma_j)^2
 * (N = number of pixels, so the prior is "grey levels^2 per pixel per
 * sigma^2").  Minimised by Levenberg-Marquardt-damped Gauss-Newton with
 * forward-difference Jacobians: one render per parameter for the Jacobian,
 * then (broyden) rank-one updates, plus one render per tried step.  A step that does not lower the cost is refused and
 * the damping raised; the loop ends after `iterations`, or when an accepted
 * step gains less than min_gain of the cost.  The result is never worse than
 * the start (the start is kept when nothing helps).
 *
 * The refiner draws with its own renderer, only the luma inside the compared
 * pixels' box (common/render_region.h: the same bytes as a full draw with
 * the warp off there), and for an AU's Jacobian column only the box its
 * triangles can reach: a render costs the face, not the picture.
 */
#ifndef PARKE_REFINE_ABS_H
#define PARKE_REFINE_ABS_H

#include <stddef.h>
#include <stdint.h>

#include "model.h"
#include "parke/common.h"
#include "pose.h"

#define PARKE_REFINE_MAX_AUS 8

typedef struct ParkeRefiner ParkeRefiner;

typedef struct ParkeRefineSettings {
    int iterations;         /* Gauss-Newton iterations, 0..20; default 3 */
    int broyden;            /* 1 (default): after the first step, update the Jacobian
                             * by Broyden's rank-one formula (one render per step
                             * instead of one per parameter); it is measured again
                             * when an updated one gives no descent */
    int refine_pose;        /* refine the 6 pose parameters; default 1 */
    const char *aus;        /* comma-separated AU names to refine (at most
                             * PARKE_REFINE_MAX_AUS; names the model lacks are
                             * ignored); default "AU26,AU25,AU12L,AU12R" */
    double prior;           /* weight of the pull to the start; default 2 */
    double min_gain;        /* relative cost decrease that continues; default 0.005 */
    int subsample;          /* use every n-th pixel in x and y, 1..4; default 1 */
} ParkeRefineSettings;

typedef struct ParkeRefineStats {
    double mse_before, mse_after;   /* photometric error per face pixel (no prior) */
    int pixels;             /* face pixels compared */
    int iterations;         /* accepted steps */
    int renders;
    int jacobians;          /* Jacobians measured by finite differences */
} ParkeRefineStats;

void parke_refine_default_settings(ParkeRefineSettings *s);
/* s may be NULL.  PARKE_ERR(EINVAL) for bad settings. */
int parke_refiner_new(ParkeRefiner **out, const ParkeRefineSettings *s);
void parke_refiner_free(ParkeRefiner **r);

/* As parke_renderer_set_keyframe (the model must outlive the refiner or the
 * next call). */
int parke_refiner_set_keyframe(ParkeRefiner *r, const ParkeModel *model,
                               const ParkePicture *keyframe, const ParkePose *pose,
                               const int32_t *au_q12, int nau, int32_t focal);

/*
 * Refine pose and au_q12 (nau entries, in and out) against frame (the
 * keyframe's size) over the pixels where mask != 0 (frame->w bytes per
 * row).  Returns 0, PARKE_ERR(EINVAL) (no keyframe, size mismatch),
 * PARKE_ERR(ENOMEM).  With no mask pixel nothing changes.
 */
int parke_refiner_run(ParkeRefiner *r, const ParkePicture *frame, const uint8_t *mask,
                      ParkePose *pose, int32_t *au_q12, int nau, ParkeRefineStats *st);

/*
 * The face region from 68 landmarks: the polygon of the jaw line (0..16)
 * closed over the eyebrows (26..17), shrunk towards its centroid by
 * `shrink` (0.9: a margin inside the face outline), into mask (w x h,
 * stride w, 1 inside).  box (may be NULL) receives its bounding box
 * (l, t, r, b).  Returns the number of pixels inside.
 */
long parke_face_region_mask(const float lm[PARKE_NUM_LANDMARKS][2], double shrink, int w, int h,
                            uint8_t *mask, int box[4]);
/*
 * Take the mouth opening out of a mask: the inner-lip polygon (60..67) grown
 * by `grow` about its centroid (e.g. 1.3) is set to 0.  The model's mouth
 * interior (fill colours, two rows of teeth) is not the speaker's, so there
 * the photometric error would favour a closed mouth.  Returns the pixels
 * cleared.
 */
long parke_face_region_cut_mouth(const float lm[PARKE_NUM_LANDMARKS][2], double grow, int w,
                                 int h, uint8_t *mask);

#endif
