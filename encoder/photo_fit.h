/*
 * From one photograph and its 68 landmarks to what the renderer needs: the
 * specific model, the keyframe pose and expression; and from script frames
 * to the fixed-point parameters of each frame.  Shared by parke-render and
 * parke-enc --photo.
 */
#ifndef PARKE_PHOTO_FIT_H
#define PARKE_PHOTO_FIT_H

#include <stddef.h>
#include <stdint.h>

#include "fit.h"
#include "parke/common.h"
#include "script.h"

typedef struct ParkePhotoFit {
    ParkeFitResult fit;
    ParkeModel *specific;            /* neutral specific model, owned */
    ParkePose pose;                  /* keyframe pose */
    int32_t au[PARKE_MAX_UNITS];     /* keyframe AU intensities, Q12 */
    int nau;                         /* number of AUs of the model */
} ParkePhotoFit;

/*
 * Fit `generic` to landmarks lm of a w x h photo (interp: enum
 * ParkeFitInterp).  Refuses landmarks outside the photo, faces whose outer
 * eye corners are less than 8 px apart, and degenerate landmarks, with a
 * one-line reason in err.  focal: the camera's focal length in pixels, 0 =
 * orthographic (the fit projects as the stream will).
 */
int parke_photo_fit(const ParkeModel *generic, int w, int h,
                    const float lm[PARKE_NUM_LANDMARKS][2], int interp, double focal,
                    ParkePhotoFit *out, char *err, size_t errlen);
void parke_photo_fit_free(ParkePhotoFit *f);

/* The script frame that reproduces the photograph (the script's start). */
void parke_photo_fit_start(const ParkePhotoFit *f, ParkeScriptFrame *sf);
/* Fixed-point pose and AUs (nau entries, Q12) of a script frame. */
void parke_photo_fit_params(const ParkePhotoFit *f, const ParkeScriptFrame *sf,
                            ParkePose *pose, int32_t *au);

#endif
