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
 * Fit one frame.  raw (may be NULL) receives the plain fit, out the filtered
 * parameters (pose and unit[]; rms_px, mean_norm from the fit).  Returns 0 or
 * the fit's error (the state is then reset).
 */
int parke_track_params_frame(ParkeTrackParams *t, const float lm[PARKE_NUM_LANDMARKS][2],
                             ParkeFitResult *raw, ParkeFitResult *out);

#endif
