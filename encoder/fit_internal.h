/* Shared helpers of the fitting files (encoder/fit*.c); not public API. */
#ifndef PARKE_FIT_INTERNAL_H
#define PARKE_FIT_INTERNAL_H

#include "fit.h"

#define PARKE_FIT_JAW_END 17     /* landmarks 0..16 are the jaw line */

/* The landmark points of a model as affine functions of the unit
 * intensities: point k = base[k] + sum_u unit[u] * disp[(k * nunits + u) * 3]. */
typedef struct ParkeFitLmModel {
    int nunits;
    double base[PARKE_NUM_LANDMARKS][3];
    double *disp;
    double lo[PARKE_MAX_UNITS], hi[PARKE_MAX_UNITS];   /* intensity box */
    uint8_t kind[PARKE_MAX_UNITS];
} ParkeFitLmModel;

int parke_fit_lmodel_init(const ParkeModel *m, ParkeFitLmModel *lmm);
void parke_fit_lmodel_free(ParkeFitLmModel *lmm);
void parke_fit_lmodel_point(const ParkeFitLmModel *lmm, const double *unit, int k, double p[3]);

/* R = Rz(roll) Rx(pitch) Ry(yaw), row-major; dr (may be NULL) receives
 * dR/dyaw, dR/dpitch, dR/droll, 9 entries each. */
void parke_fit_rotation(double yaw, double pitch, double roll, double r[9], double dr[27]);
/* Euler angles of a rotation matrix in the convention above. */
void parke_fit_euler(const double r[9], double *yaw, double *pitch, double *roll);

/* Check the landmarks: PARKE_ERR(EINVAL) for a non-finite used point,
 * PARKE_ERR_DATA for fewer than 6 used points or points that are
 * identical or on one line.  *scale gets the normalising distance (the
 * outer-eye-corner distance, or the spread of the points without it). */
int parke_fit_check_landmarks(const float lm[PARKE_NUM_LANDMARKS][2], const uint8_t *use,
                              double *scale);

/* Jaw contour frame at landmark k: unit normal n and tangent t of the
 * polyline through the used jaw landmarks. */
void parke_fit_contour_frame(const float lm[PARKE_NUM_LANDMARKS][2], const uint8_t *use,
                             int k, double n[2], double t[2]);

/* Solve the SPD system a x = b (n x n, row-major; a is overwritten, b
 * becomes x) by Cholesky; 0, or -1 when a is not positive definite. */
int parke_fit_cholesky_solve(double *a, double *b, int n);

static inline int parke_fit_used(const uint8_t *use, int k)
{
    return !use || use[k];
}

/* Contour marching (docs/fitting.md): for the jaw landmarks away from the
 * chin, the mesh vertices on a horizontal line through the bound vertex are
 * candidates, and at each pose the one on the silhouette (the extreme one
 * along the outward contour normal) stands for the landmark. */
#define PARKE_FIT_MAX_CAND 48
typedef struct ParkeFitContourSet {
    int nunits;
    int ncand[PARKE_FIT_JAW_END];
    int vert[PARKE_FIT_JAW_END][PARKE_FIT_MAX_CAND];
    double *base;     /* [JAW_END][MAX_CAND][3] */
    double *disp;     /* [JAW_END][MAX_CAND][nunits][3] */
    double obase[PARKE_FIT_JAW_END][3];   /* the model's own binding */
    double *odisp;    /* [JAW_END][nunits][3] */
} ParkeFitContourSet;

int parke_fit_contour_init(const ParkeModel *m, const ParkeFitLmModel *lmm, ParkeFitContourSet *cs);
void parke_fit_contour_free(ParkeFitContourSet *cs);
/* Pick the silhouette vertex of every marching jaw landmark at pose and
 * units, rewrite its rows in lmm, and write the vertex (or -1 for the
 * model's binding) to chosen[]. */
void parke_fit_contour_update(const ParkeFitContourSet *cs, ParkeFitLmModel *lmm,
                              const ParkePosef *pose, double focal, const double *unit,
                              const float lm[PARKE_NUM_LANDMARKS][2], const uint8_t *use,
                              int32_t chosen[PARKE_FIT_JAW_END]);

/* Weak-perspective start: the affine camera that best maps the neutral 3-D
 * landmarks to lm, made a scaled rotation.  Returns 0 or PARKE_ERR_DATA. */
int parke_fit_affine_pose(const ParkeFitLmModel *lmm, const float lm[PARKE_NUM_LANDMARKS][2],
                          const uint8_t *use, ParkePosef *pose);
/* Frontal start: yaw = pitch = 0, the best in-plane similarity. */
void parke_fit_frontal_pose(const ParkeFitLmModel *lmm, const float lm[PARKE_NUM_LANDMARKS][2],
                            const uint8_t *use, ParkePosef *pose);

#endif

