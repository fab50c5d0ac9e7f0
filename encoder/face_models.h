/*
 * Finding and loading the face data files: the cascade (Debian opencv-data)
 * and the landmark model (Debian libdlib-data), at their Debian paths unless
 * the caller names other files.  When a default file is missing, the error
 * text names the Debian package that provides it.
 */
#ifndef PARKE_FACE_MODELS_H
#define PARKE_FACE_MODELS_H

#include <stddef.h>

#include "cascade.h"
#include "shape_predictor.h"

/* cascade_path NULL: the Debian LBP file, or the Haar one when haar != 0. */
int parke_face_cascade_open(ParkeCascade **out, const char *cascade_path, int haar, char *err,
                            size_t errlen);
/* path NULL: the Debian file.  Through the cache in parke_cache_dir(). */
int parke_face_landmarks_open(ParkeShapePredictor **out, const char *path, char *err,
                              size_t errlen);

#endif
