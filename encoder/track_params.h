/*
 * Per-frame pose and expression from tracked landmarks: a least-squares fit
 * of the keyframe's specific model (fit.h) with the shape units held (the
 * specific model already carries them), warm-started from the previous
 * frame, then a light one-euro filter per parameter.
 *
 * The landmarks normally come filtered already (face_tracker.h); the
 * parameter filter only takes off the fit's own jitter (the jaw contour
 * marching, the prior), with cutoffs that open with speed so that a nod or
 * a spoken syllable passes.  The eyelid AUs (AU45*) bypass it: a blink lasts
 * 3-5 frames and any smoothing would halve it.
 *
 * Once the keyframe's eyes are known (parke_track_params_set_eyes), AU45L/R
 * do not come from the fit but from each eye's aspect ratio (EAR,
 * keyframe_select.h) against the keyframe's: dlib's points on a shut eye
 * stay about half the open EAR apart (0.14-0.20 against 0.33-0.37 on the
 * GRID clips), so the fit, which closes the model's lids onto those points,
 * gave 0.5-0.9 on shut eyes and kept the iris visible.  The EAR is measured
 * on the tracker's unfiltered points: the landmark filter holds a reopening
 * lid back by 3-6 frames.
 */
#ifndef PARKE_TRACK_PARAMS_H
#define PARKE_TRACK_PARAMS_H

#include <stdint.h>

#include "fit.h"
#include "pose.h"

typedef struct ParkeTrackParams ParkeTrackParams;

typedef struct ParkeTrackSettings {
    ParkeFitSettings fit;   /* parke_fit_default_settings with fit_su = 0,
                             * max_iter 20 and sigma_au 1.0 */
    int smooth;             /* 1 (default): filter the parameters */
    double rate;            /* frames per second; default 25 */
    double min_cutoff;      /* Hz at rest; default 3 */
    double beta;            /* cutoff rise per unit of speed (see below); default 2 */
    double d_cutoff;        /* Hz, speed estimate; default 2 */
    /* Speeds are measured per second in: degrees (angles), face widths/100
     * (tx, ty), percent (scale), AU intensity * 100. */
    int eyes_ear;           /* 1 (default): AU45L/R from the EAR once set_eyes was called */
    double ear_shut;        /* EAR / the keyframe's EAR at or under which an eye is
                             * shut (AU45 1); default 0.6 */
    double ear_open;        /* at or over which it is as open as in the keyframe (the
                             * keyframe's AU45); linear between; default 0.9 */
} ParkeTrackSettings;

void parke_track_default_settings(ParkeTrackSettings *s);

/* The tracker borrows `specific` (it must outlive it). */
int parke_track_params_new(ParkeTrackParams **out, const ParkeModel *specific,
                           const ParkeTrackSettings *s);
void parke_track_params_free(ParkeTrackParams **t);
/* Forget the previous frame (after a loss or a new keyframe): the next fit
 * starts cold and passes the filter unchanged. */
void parke_track_params_reset(ParkeTrackParams *t);

/*
 * The keyframe's eyes, for AU45 from the EAR: its landmarks (unfiltered, as
 * parke_track_params_frame's eye_lm) and its fit (the AU45L/R it was drawn
 * with).  An eye with an EAR under 0.1 (shut on the keyframe) keeps the fit's
 * AU45.  Returns 0 or PARKE_ERR(EINVAL).
 */
int parke_track_params_set_eyes(ParkeTrackParams *t, const float key_lm[PARKE_NUM_LANDMARKS][2],
                                const ParkeFitResult *key_fit);

/*
 * Fit one frame.  eye_lm: the points the eyes' opening is measured on (the
 * tracker's unfiltered ones; NULL: lm).  raw (may be NULL) receives the
 * plain fit, out the filtered parameters (pose and unit[]; rms_px, mean_norm
 * from the fit) with AU45L/R from the EAR (above).  Returns 0 or the fit's
 * error (the state is then reset).
 */
int parke_track_params_frame(ParkeTrackParams *t, const float lm[PARKE_NUM_LANDMARKS][2],
                             const float (*eye_lm)[2], ParkeFitResult *raw, ParkeFitResult *out);

#endif
