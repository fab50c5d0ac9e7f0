/*
 * Deformation, pose and projection of the head model, bit-exact
 * (docs/renderer.md §3), with a floating-point reference of the same math
 * for the encoder's fitting.
 */
#ifndef PARKE_PROJECT_H
#define PARKE_PROJECT_H

#include <stdint.h>

#include "model.h"
#include "pose.h"

#define PARKE_SUBPIXEL_FRAC 4            /* screen positions: Q4 pixels */
#define PARKE_COORD_LIMIT (1 << 26)      /* |model coordinate| after deformation, Q16 mm */
#define PARKE_SCREEN_LIMIT (1 << 19)     /* |screen coordinate|, Q4 pixels */

/* A projected vertex: x, y in Q4 pixels (0, 0 = top-left corner of the
 * picture), z = camera-frame depth p'.z in Q16 mm (smaller is nearer). */
typedef struct ParkeScreenVertex {
    int32_t x, y, z;
} ParkeScreenVertex;

/* Number of leading units of kind PARKE_UNIT_AU: the length of the AU
 * intensity arrays the renderer takes. */
int parke_model_num_aus(const ParkeModel *m);

/* R = Rz(roll) Rx(pitch) Ry(yaw) in Q30, row-major. */
void parke_rotation_q30(const ParkePose *pose, int32_t r[9]);

/*
 * Model vertices plus the AU displacements: out[i] = v[i] + sum over AUs of
 * clamp(au_q12[u], min, max) * d, rounded once per coordinate, clamped to
 * +-PARKE_COORD_LIMIT.  au_q12 may be NULL (neutral).  nau = entries of
 * au_q12 (extra entries ignored, missing ones are 0).
 */
void parke_deform(const ParkeModel *m, const int32_t *au_q12, int nau, ParkeVec3i *out);

/* Pose and project n points (Q16 mm model frame).  focal: Q16 pixels, 0 =
 * orthographic.  Returns 0, or PARKE_ERR(EINVAL) for scale <= 0 or focal < 0. */
int parke_project(const ParkeVec3i *p, int n, const ParkePose *pose, int32_t focal,
                  ParkeScreenVertex *out);

/* Floating-point reference of parke_deform + parke_project: au[u] with 1.0 =
 * full intensity (NULL = neutral), focal in pixels (0 = orthographic).
 * Writes out[3*i] = x px, out[3*i+1] = y px, out[3*i+2] = depth mm. */
void parke_project_ref(const ParkeModel *m, const double *au, int nau,
                       const ParkePosef *pose, double focal, double *out);
/* One point p (mm, already deformed), same conventions. */
void parke_project_point_ref(const double p[3], const ParkePosef *pose, double focal,
                             double out[3]);

/* Quantise a float pose to the fixed-point one (round to nearest). */
void parke_pose_quantise(const ParkePosef *in, ParkePose *out);
/* The float pose a fixed-point pose stands for. */
void parke_pose_dequantise(const ParkePose *in, ParkePosef *out);

#endif
