/* The keyframe of the stream tests: the 128x96 test face and its fit. */
#ifndef PARKE_TESTFACE_FIT_H
#define PARKE_TESTFACE_FIT_H

#include "photo_fit.h"
#include "testface.h"

static inline const ParkeModel *testface_fit(ParkePicture *photo, ParkePhotoFit *pf)
{
    const ParkeModel *generic = parke_model_builtin();
    assert_non_null(generic);
    float lm[PARKE_NUM_LANDMARKS][2];
    char err[256];
    assert_int_equal(parke_testface_draw(generic, 128, 96, NULL, photo, lm), 0);
    assert_int_equal(parke_photo_fit(generic, photo->w, photo->h, lm, PARKE_FIT_INTERP_SPRING, pf,
                                     err, sizeof(err)), 0);
    return generic;
}

#endif
