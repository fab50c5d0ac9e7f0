/*
 * Temporal filter for tracked landmarks: a one-euro filter (Casiez, Roussel &
 * Vogel, CHI 2012) per point, whose cutoff rises with speed so that still
 * stretches are smoothed hard while real motion passes with little lag.
 * Two changes to the textbook filter:
 *  - speeds are measured in face sizes per second (the caller passes the face
 *    size in pixels), so one setting works for small and large faces;
 *  - a point's cutoff follows the larger of the speed of the whole face (the
 *    mean of all points, so that during a head turn every point opens up at
 *    once) and the point's own speed (so that a talking mouth opens its own
 *    points), each less a noise floor, so that the estimation noise of a
 *    still face does not open the filter.
 */
#ifndef PARKE_LANDMARK_FILTER_H
#define PARKE_LANDMARK_FILTER_H

#include "parke/common.h"

#define PARKE_FILTER_POINTS 68

typedef struct ParkeLandmarkFilter ParkeLandmarkFilter;

typedef struct ParkeLandmarkFilterSettings {
    double rate;        /* frames per second, > 0; default 25 */
    double min_cutoff;  /* Hz, cutoff when still; default 1.0 (0.5, tuned for jitter,
                         * lagged the analysis: bench-live, 1.0 with track_params'
                         * sigma_au 1.0, face box +0.05 dB on franck, +0.07 to
                         * +1.07 on GRID; still-face jitter about the same) */
    double beta;        /* Hz per (face size per second); default 60 (tuned) */
    double d_cutoff;    /* Hz, cutoff of the speed estimate; default 2.0 */
    double own_floor;   /* face sizes per second: a point's own speed counts only
                           above this (its noise level on still faces); default 0.3 */
    double face_floor;  /* the same for the face's speed; default 0.1 */
} ParkeLandmarkFilterSettings;

void parke_landmark_filter_default_settings(ParkeLandmarkFilterSettings *s);

/* s may be NULL for the defaults; invalid settings give PARKE_ERR(EINVAL). */
int parke_landmark_filter_new(ParkeLandmarkFilter **out, const ParkeLandmarkFilterSettings *s);
void parke_landmark_filter_free(ParkeLandmarkFilter **f);

/* Forget the history (after a tracking loss); the next frame passes unfiltered. */
void parke_landmark_filter_reset(ParkeLandmarkFilter *f);

/*
 * Filter one frame: in -> out (may be the same array).  face_size is the
 * face's size in pixels (e.g. the width of the fit box), > 0.
 */
void parke_landmark_filter_apply(ParkeLandmarkFilter *f, const float in[PARKE_FILTER_POINTS][2],
                                 float face_size, float out[PARKE_FILTER_POINTS][2]);

#endif
