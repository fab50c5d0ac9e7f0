/*
 * Generic -> specific model fitting from 68 landmarks (thesis ch. 5, with a
 * full least-squares fit in front of it).  Encoder side, floating point;
 * docs/fitting.md has the equations, priors and weights.
 *
 * Landmarks are float[68][2] in the pixel frame of common/pose.h ((0.5, 0.5)
 * is the centre of the top-left pixel), as parke_pts_load() returns them.
 * Camera: orthographic unless settings.focal > 0; all projection goes through
 * parke_fit_project() (the same math as parke_project_point_ref()).
 *
 * Typical use, for a keyframe:
 *     ParkeFitSettings set;  parke_fit_default_settings(&set);
 *     ParkeFitResult fit;    parke_fit_landmarks(generic, lm, &set, &fit);
 *     ParkeModel *specific;  parke_fit_specific(generic, lm, &set, &fit, &specific, NULL);
 *     ParkePose pose; int32_t au[PARKE_MAX_UNITS];
 *     parke_fit_to_fixed(generic, &fit, &pose, au, PARKE_MAX_UNITS);
 * The specific model is neutral (no expression); the photo's expression is
 * fit.unit[] of the AUs, i.e. the keyframe's AU vector au[].
 */
#ifndef PARKE_FIT_H
#define PARKE_FIT_H

#include <stdint.h>

#include "model.h"
#include "parke/common.h"
#include "pose.h"
#include "spring.h"

/* How the jaw-line landmarks 0..16, which lie on the silhouette rather than
 * on fixed mesh points, enter the fit. */
enum ParkeFitContour {
    PARKE_FIT_CONTOUR_SLIDING = 0,   /* error along the contour normal, and a
                                      * small weight along the tangent */
    PARKE_FIT_CONTOUR_WEIGHTED = 1,  /* plain point error at weight contour_normal */
};

/* How the minor vertices follow the major ones in parke_fit_specific(). */
enum ParkeFitInterp {
    PARKE_FIT_INTERP_SPRING = 0,     /* spring frame (thesis §5.3.2) */
    PARKE_FIT_INTERP_DELAUNAY = 1,   /* Delaunay interpolation (§5.3.1) */
};

typedef struct ParkeFitSettings {
    double focal;          /* focal length in pixels; 0 (default) orthographic */
    int fit_su;            /* fit shape units; default 1 */
    int fit_au;            /* fit action units; default 1 */
    double sigma_lm;       /* landmark noise, a fraction of the outer-eye-corner
                            * distance (points 36, 45); default 0.025 */
    double sigma_su;       /* prior standard deviation of an SU intensity
                            * (1.0 = the unit's full displacement; the built-in
                            * SUs are in standard deviations); default 1.0 */
    double sigma_au;       /* prior standard deviation of an AU; default 0.5 */
    double au_min;         /* lower bound of every AU over its unit's min; default 0:
                            * a unit's negative side (AU45's: lids opened past the
                            * generic gap) is the encoder's, which fits the specific
                            * model's lids (live_eyes.c), not the landmark fit's */
    int contour;           /* enum ParkeFitContour; default SLIDING */
    double contour_normal; /* jaw weight across the contour (SLIDING) or of
                            * the whole error (WEIGHTED; set it below 1 there,
                            * e.g. 0.5); default 1.0 */
    double contour_tangent;/* SLIDING: jaw weight along the contour; default 0.1 */
    int contour_march;     /* SLIDING: 1 (default) re-picks the mesh vertex of the
                            * side jaw landmarks (0-5, 11-16) on the silhouette of
                            * the current pose ("landmark marching"); 0 keeps the
                            * model's bindings */
    double robust;         /* Huber threshold on a landmark's weighted error, in
                            * units of its sigma: beyond it the error counts
                            * linearly (outliers: a hand, a failed landmark);
                            * 0 = plain least squares; default 3 */
    int max_iter;          /* Levenberg-Marquardt iterations; default 60, 1..10000 */
    int interp;            /* enum ParkeFitInterp; default SPRING */
    ParkeSpringSettings spring;   /* default parke_spring_default_settings() */
    const struct ParkeFitResult *init; /* NULL (default): estimate the head
                            * direction from scratch (three starts); else start
                            * from this fit, e.g. the previous frame's (one
                            * marching round: about 3x faster) */
    const uint8_t *use;    /* NULL (default): all 68 landmarks; else use[k] == 0
                            * leaves landmark k out of the fit and the model
                            * (e.g. to measure the error on held-out points) */
} ParkeFitSettings;

/* The global fit of eq. 5.1-5.3: the model, seen from (yaw, pitch), is
 * mapped in the photo plane by x' = A (x, y, 1)^T with
 * A = [s1 cos t, -s1 sin t, t1; s2 sin t, s2 cos t, t2] and the depth scaled by
 * sz = sqrt(|s1 s2|). */
typedef struct ParkeFitGlobal {
    double yaw, pitch;     /* view rotation Rx(pitch) Ry(yaw), radians */
    double s1, s2, theta, t1, t2, sz;
    double rms;            /* rms point error, pixels */
} ParkeFitGlobal;

typedef struct ParkeFitResult {
    ParkePosef pose;
    double unit[PARKE_MAX_UNITS]; /* intensity of every unit by model index
                                   * (AUs and SUs), 1.0 = full; 0 if not fitted */
    double rms_px;         /* rms Euclidean landmark error, pixels */
    double mean_norm;      /* mean Euclidean landmark error / outer-eye-corner distance */
    double cost;           /* final value of the objective (docs/fitting.md) */
    int iterations;        /* LM iterations, all starts */
    int32_t contour[17];   /* jaw landmark k stands for this vertex (contour
                            * marching), or -1: the model's binding */
} ParkeFitResult;

typedef struct ParkeFitSpecificStats {
    ParkeSpringStats spring;      /* SPRING: the relaxation */
    int majors;            /* vertices held at landmark positions */
    int flipped;           /* front-facing triangles whose projection turned over */
    int outside;           /* DELAUNAY: minor vertices outside the hull */
    double max_move;       /* largest vertex move against generic + SUs, mm */
} ParkeFitSpecificStats;

void parke_fit_default_settings(ParkeFitSettings *s);

/*
 * Eq. 5.1-5.3 at a given view direction: s1, s2, t1, t2 in closed form for
 * each theta, theta by minimising the reduced error exactly (closed-form
 * start, then golden-section search to 1e-9 rad).  Points with
 * set->use[k] == 0 are left out; set may be NULL.  Returns 0,
 * PARKE_ERR(EINVAL) (NULL, a non-finite landmark), PARKE_ERR_DATA (the
 * landmarks are degenerate: identical or on one line).
 */
int parke_fit_global(const ParkeModel *m, const float lm[PARKE_NUM_LANDMARKS][2],
                     const ParkeFitSettings *set, double yaw, double pitch,
                     ParkeFitGlobal *g);

/*
 * The full fit: pose (yaw, pitch, roll, tx, ty, scale), SUs and AUs by
 * Levenberg-Marquardt with Tikhonov priors and the units' [min, max] as box
 * constraints; the head direction is estimated from the landmarks (affine
 * camera from the 2-D-3-D correspondences, and a frontal start; the better
 * one is kept).  Errors as parke_fit_global, plus PARKE_ERR(EINVAL) for bad
 * settings and PARKE_ERR_DATA when the model has no usable landmarks.
 */
int parke_fit_landmarks(const ParkeModel *m, const float lm[PARKE_NUM_LANDMARKS][2],
                        const ParkeFitSettings *set, ParkeFitResult *fit);

/*
 * The same fit with the model's parts made once (parke_fit_model_new) for
 * every frame of a track: the same results as parke_fit_landmarks.  One fit
 * at a time per ParkeFitModel; the model must outlive it.
 */
typedef struct ParkeFitModel ParkeFitModel;
int parke_fit_model_new(ParkeFitModel **out, const ParkeModel *m);
void parke_fit_model_free(ParkeFitModel **fm);
int parke_fit_landmarks_with(ParkeFitModel *fm, const float lm[PARKE_NUM_LANDMARKS][2],
                             const ParkeFitSettings *set, ParkeFitResult *fit);

/*
 * The specific model: generic + the fitted SUs; the major vertices (those
 * of the landmark bindings) moved parallel to the photo plane so that the
 * landmarks project onto lm at the fitted pose and AUs (jaw landmarks only
 * along the contour normal under SLIDING); minor vertices by the spring
 * frame or Delaunay interpolation; camera-frame depth kept; then the fitted
 * AUs taken off again, so the model is neutral.  verts: 3 * m->nverts
 * coordinates in mm.  stats may be NULL.  Returns 0 or a negative error.
 */
int parke_fit_specific_vertices(const ParkeModel *m, const float lm[PARKE_NUM_LANDMARKS][2],
                                const ParkeFitSettings *set, const ParkeFitResult *fit,
                                double *verts, ParkeFitSpecificStats *stats);
/* The same as a ParkeModel: a clone of m with the vertices replaced (Q16,
 * rounded to nearest); free with parke_model_free().  PARKE_ERR_LIMIT when
 * a vertex is past PARKE_COORD_LIMIT. */
int parke_fit_specific(const ParkeModel *m, const float lm[PARKE_NUM_LANDMARKS][2],
                       const ParkeFitSettings *set, const ParkeFitResult *fit,
                       ParkeModel **out, ParkeFitSpecificStats *stats);

/*
 * The head's outline above the brows in the photo, against the model's
 * (docs/fitting.md, "(4b) Cranium"): along the ray from the projected
 * centroid of m's ring through each ring vertex of the crown and the dome
 * (at pose), the strongest colour step (|dY| + |dCb| + |dCr| of the means
 * over 0.08 of the distance each side, at least 24) between 0.9 and 1.4
 * times the vertex's distance; *ratio = the median of those factors.
 * Orthographic.  Returns 0; PARKE_ERR_DATA (and *ratio = 1) when fewer than
 * 5 rays found a step; PARKE_ERR(EINVAL), PARKE_ERR(ENOMEM).
 */
int parke_fit_outline_ratio(const ParkeModel *m, const ParkePosef *pose,
                            const ParkePicture *pic, double *ratio);
/*
 * Scale m's cranium by k in the camera plane of pose (orthographic) about
 * the projected centroid of the ring, depth kept: by 1 at the top of the
 * landmarks' vertices (the picture of the face at pose does not change),
 * by k from 40 mm above it, linearly between.  In place; m is unchanged on
 * error (PARKE_ERR(EINVAL), PARKE_ERR(ENOMEM), PARKE_ERR_LIMIT).
 */
int parke_fit_scale_cranium(ParkeModel *m, const ParkePosef *pose, double k);

/*
 * Float -> fixed conversion for the keyframe: the pose by
 * parke_pose_quantise() (round to nearest, halves up; angles wrapped to
 * [-pi, pi) and clamped to +-90 degrees as common/pose.h allows; scale at
 * least 1 unit), and the first nau unit intensities (the AUs come first in
 * the model) as Q12 rounded to nearest, halves up, clamped to the unit's
 * [min, max].  Entries past m->nunits are set to 0.  Returns 0 or
 * PARKE_ERR(EINVAL).
 */
int parke_fit_to_fixed(const ParkeModel *m, const ParkeFitResult *fit, ParkePose *pose,
                       int32_t *au_q12, int nau);

/*
 * The projection every fit uses (common/pose.h): model point p (mm) at pose
 * to pixels uv; with jac != NULL also d(uv)/d(yaw, pitch, roll, tx, ty,
 * log scale) in jac[0..5] (2 rows each: jac[2j], jac[2j+1]) and d(uv)/dp in
 * dp (2 x 3, row-major, when not NULL).  Returns 0, or PARKE_ERR(EDOM) when
 * the point is at or behind the camera (perspective).
 */
int parke_fit_project(const ParkePosef *pose, double focal, const double p[3], double uv[2],
                      double jac[12], double dp[6]);

#endif
