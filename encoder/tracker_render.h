/*
 * A renderer of a tracker's own (the neck-base and body-knot searches):
 * body mode, keyed to the stream's keyframe, with a picture of the frame's
 * size to draw its candidates into.
 */
#ifndef PARKE_TRACKER_RENDER_H
#define PARKE_TRACKER_RENDER_H

#include <stdint.h>

#include "model.h"
#include "pose.h"
#include "render.h"

/* Create *r (body mode) if it is NULL, size pic to the keyframe, and key *r
 * to the keyframe.  0 or a negative error. */
int parke_tracker_render_keyframe(ParkeRenderer **r, ParkePicture *pic, const ParkeModel *m,
                                  const ParkePicture *key, const ParkePose *key_pose,
                                  const int32_t *key_au, int nau, int32_t focal);

void parke_tracker_render_free(ParkeRenderer **r, ParkePicture *pic);

#endif
