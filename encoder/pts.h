/*
 * iBUG .pts landmark files: "version: 1", "n_points: 68", "{", 68 lines
 * "x y", "}".  The files count pixels from 1 (the centre of the top-left pixel
 * is (1, 1)); in memory parke uses the frame of common/pose.h, where that
 * centre is (0.5, 0.5).  The loader and writer convert.
 */
#ifndef PARKE_PTS_H
#define PARKE_PTS_H

#include <stddef.h>

#include "model.h"

int parke_pts_load(const char *path, float pts[PARKE_NUM_LANDMARKS][2], char *err, size_t errlen);
int parke_pts_write(const char *path, const float pts[PARKE_NUM_LANDMARKS][2], char *err, size_t errlen);

#endif
