/*
 * Keyframe choice for the live encoder: which of the first frames becomes
 * the texture the decoder warps for the whole scene, and when a later frame
 * needs a new one (another person, another scene).
 *
 * The score of a candidate frame is a product of five factors in [0, 1], so
 * that one bad property (a blink, a turned head) rules a frame out whatever
 * the others say:
 *   frontal = exp(-(yaw^2 + pitch^2) / (2 sigma_angle^2))   fitted head angles
 *   eyes    = ramp(min(EAR_left, EAR_right); ear_closed, ear_open)
 *             EAR = (|p37 p41| + |p38 p40|) / (2 |p36 p39|), the other eye alike
 *   mouth   = 1 - ramp(MAR; mar_closed, mar_open)
 *             MAR = (|p61 p67| + |p62 p66| + |p63 p65|) / (3 |p60 p64|)
 *   sharp   = v / (v + sharp_half), v = variance of the 4-neighbour Laplacian
 *             of the luma over the central half of the landmark box
 *   fit     = 1 / (1 + (mean_norm / fit_half)^2), the fit's mean landmark
 *             error over the outer-eye-corner distance
 * with ramp(x; a, b) = clamp((x - a) / (b - a), 0, 1), and a sixth factor the
 * selector adds, since a smile cannot be told from one frame:
 *   neutral = exp(-(max(0, W - W_min) / smile_half)^2)
 *             W = |p48 p54| / |p36 p45|, mouth width over the outer-eye-corner
 *             distance; W_min the smallest W of the window so far
 * (a smile widens the mouth by 0.1-0.15 eye distances; the specific model is
 * neutral by construction, so a smiling keyframe smiles in every rendered
 * frame, and AU12 cannot go below 0).  The selector keeps the best frame of
 * a window and stops early at a score of `good`.
 *
 * Identity check, for a face that comes back after a loss: the returning
 * face is fitted with free shape units against the generic model and its SU
 * vector compared with the keyframe's (rms difference in the SUs' standard
 * deviations), and the face region of the frame is compared with the
 * keyframe's texture rendered at the fitted pose (normalised
 * cross-correlation of the luma, which ignores gain and offset).  Either
 * test failing asks for a new keyframe.  On the six GRID speakers (a face
 * after 20 blank frames, against the keyframe of the clip before): the same
 * person gave SU rms 0.13-0.22 and correlation 0.96-0.99, another one SU rms
 * 0.50-0.86 and correlation 0.51-0.89 (18 pairs); the defaults sit between.
 */
#ifndef PARKE_KEYFRAME_SELECT_H
#define PARKE_KEYFRAME_SELECT_H

#include <stdint.h>

#include "fit.h"
#include "parke/common.h"

typedef struct ParkeKeyframeSettings {
    double sigma_angle;   /* degrees; default 10 */
    double ear_closed, ear_open;   /* default 0.12, 0.30 */
    double mar_closed, mar_open;   /* default 0.04, 0.20 */
    double sharp_half;    /* grey levels^2; default 40 */
    double fit_half;      /* default 0.08 */
    double smile_half;    /* default 0.05 */
    double good;          /* stop the window at this score; default 0.6 */
    int min_frames;       /* frames always looked at before an early stop; default 5 */
    int window;           /* frames looked at at most, 1..PARKE_KEYFRAME_MAX_WINDOW;
                           * default 50 (2 s at 25 fps) */
    double max_su_rms;    /* identity: SU difference that means another person;
                           * default 0.4 */
    double min_ncc;       /* identity: texture correlation below this is another
                           * person; default 0.92 */
    double check_yaw;     /* identity: frames turned more than this (degrees) from
                           * the keyframe do not vote; default 12 */
    double check_margin;  /* identity: nor frames whose landmarks come closer to the
                           * picture's edge than this many eye distances; default 0.25 */
} ParkeKeyframeSettings;

#define PARKE_KEYFRAME_MAX_WINDOW 250

typedef struct ParkeKeyframeScore {
    double total;                       /* the product (neutral: 1 until the selector sets it) */
    double frontal, eyes, mouth, sharp, fit, neutral;
    double yaw_deg, pitch_deg, ear, mar, laplacian_var, mean_norm, mouth_width;
} ParkeKeyframeScore;

void parke_keyframe_default_settings(ParkeKeyframeSettings *s);

/* Eye and mouth aspect ratios of 68 landmarks (definitions above);
 * parke_eye_aspect_ratio() is the smaller eye's.  parke_eye_aspect_ratios()
 * gives both: ear[0] the person's left eye (points 42-47, the one AU45L
 * closes), ear[1] the right eye (36-41, AU45R). */
double parke_eye_aspect_ratio(const float lm[PARKE_NUM_LANDMARKS][2]);
void parke_eye_aspect_ratios(const float lm[PARKE_NUM_LANDMARKS][2], double ear[2]);
double parke_mouth_aspect_ratio(const float lm[PARKE_NUM_LANDMARKS][2]);
/* The landmarks' bounding box: box = left, top, right, bottom (pixels). */
void parke_landmark_bounds(const float lm[PARKE_NUM_LANDMARKS][2], float box[4]);

/* Variance of the Laplacian of the luma inside the box (l, t, r, b pixels,
 * clipped to the picture); 0 for a box of fewer than 3x3 pixels. */
double parke_laplacian_variance(const ParkePicture *pic, const float box[4]);

/* Score a frame: its picture, landmarks and the landmark fit (pose and
 * mean_norm are used).  s may be NULL for the defaults. */
void parke_keyframe_score(const ParkeKeyframeSettings *s, const ParkePicture *pic,
                          const float lm[PARKE_NUM_LANDMARKS][2], const ParkeFitResult *fit,
                          ParkeKeyframeScore *out);

/* The running choice over a window. */
typedef struct ParkeKeyframeChoice {
    int seen;             /* frames offered (with a face) */
    int best;             /* index of the best offer, -1 before the first */
    ParkeKeyframeScore best_score;   /* with its neutral factor */
    int index[PARKE_KEYFRAME_MAX_WINDOW];
    ParkeKeyframeScore score[PARKE_KEYFRAME_MAX_WINDOW];
    double min_width;
} ParkeKeyframeChoice;

void parke_keyframe_choice_reset(ParkeKeyframeChoice *c);
/* Offer frame `index` with its score; returns 1 when the window is complete
 * (good enough after min_frames, or window frames seen).  The best is chosen
 * again over all offers with the neutral factor of the window so far. */
int parke_keyframe_choice_offer(ParkeKeyframeChoice *c, const ParkeKeyframeSettings *s,
                                int index, const ParkeKeyframeScore *score);

/*
 * Identity: SU rms difference between two unit vectors (only the SUs of m
 * are compared), and normalised cross-correlation of the luma of a and b
 * where mask != 0 (w x h bytes, stride w).  ncc is 0 for fewer than 16
 * pixels or a flat region.
 */
double parke_su_distance(const ParkeModel *m, const double *unit_a, const double *unit_b);
double parke_luma_ncc(const ParkePicture *a, const ParkePicture *b, const uint8_t *mask);

#endif
