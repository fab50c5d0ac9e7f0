/*
 * The keyframe picture the renderer uses (docs/bitstream.md 5.4): the whole
 * frame, black (luma 16, chroma 128), with the decoded crop placed at
 * (crop_x, crop_y) and its chroma at (crop_x >> 1, crop_y >> 1), cut at the
 * frame's edges.  Decoder and encoder (its model of the receiver) both call it.
 */
#ifndef PARKE_KEYFRAME_PLACE_H
#define PARKE_KEYFRAME_PLACE_H

#include "parke/common.h"
#include "syntax.h"

/* out is allocated here (frame_width x frame_height). */
int parke_keyframe_place(const ParkeSequenceHeader *sh, const ParkePicture *crop, ParkePicture *out);

#endif
