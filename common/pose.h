/*
 * Head pose and camera: the conventions shared by the encoder (floating point,
 * for fitting) and the decoder (fixed point, normative in docs/renderer.md).
 *
 * Rotation R = Rz(roll) * Rx(pitch) * Ry(yaw), a model point p goes to the
 * camera frame as p' = R p (x right, y down, z away from the camera), with
 *   Rx(a) = [1 0 0; 0 c -s; 0 s c], Ry(a) = [c 0 s; 0 1 0; -s 0 c],
 *   Rz(a) = [c -s 0; s c 0; 0 0 1],  c = cos a, s = sin a.
 * Projection with focal length f in pixels (f = 0: orthographic):
 *   orthographic: u = tx + scale * p'.x,  v = ty + scale * p'.y
 *   perspective:  d0 = f / scale (mm from the camera to the head origin),
 *                 k = d0 / (d0 + p'.z),  u = tx + scale * k * p'.x, v likewise.
 * (u, v) are pixel coordinates with (0, 0) the top-left corner of the picture,
 * so the centre of the top-left pixel is (0.5, 0.5).  Depth for hidden
 * surfaces is p'.z (smaller is nearer).
 */
#ifndef PARKE_POSE_H
#define PARKE_POSE_H

#include <stdint.h>

#define PARKE_ANGLE_FRAC 16      /* angles: Q16 turns, 65536 = 360 degrees */
#define PARKE_POS_FRAC 16        /* tx, ty: Q16 pixels */
#define PARKE_SCALE_FRAC 16      /* scale: Q16 pixels per mm */
#define PARKE_FOCAL_FRAC 16      /* focal length: Q16 pixels */

/* Fixed-point pose, as the decoder holds it. */
typedef struct ParkePose {
    int32_t yaw, pitch, roll;    /* Q16 turns, |angle| <= 16384 (90 degrees) */
    int32_t tx, ty;              /* Q16 pixels */
    int32_t scale;               /* Q16 pixels per mm, > 0 */
} ParkePose;

/* Floating-point pose, as the encoder's fitting works with it. */
typedef struct ParkePosef {
    double yaw, pitch, roll;     /* radians */
    double tx, ty;               /* pixels */
    double scale;                /* pixels per mm */
} ParkePosef;

#endif
