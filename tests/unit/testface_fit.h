/* The test face as a keyframe, for the unit tests (cmocka asserts inside):
 * testface_fit, the stream tests' 128x96 photo fit; testface_keyframe, the
 * renderer tests' w x h face as fixed-point pose and AUs. */
#ifndef PARKE_TESTFACE_FIT_H
#define PARKE_TESTFACE_FIT_H

#include "fit.h"
#include "project.h"
#include "photo_fit.h"
#include "testface.h"

static inline const ParkeModel *testface_fit(ParkePicture *photo, ParkePhotoFit *pf)
{
    const ParkeModel *generic = parke_model_builtin();
    assert_non_null(generic);
    float lm[PARKE_NUM_LANDMARKS][2];
    char err[256];
    assert_int_equal(parke_testface_draw(generic, 128, 96, NULL, photo, lm), 0);
    assert_int_equal(parke_photo_fit(generic, photo->w, photo->h, lm, PARKE_FIT_INTERP_SPRING, 0, pf,
                                     err, sizeof(err)), 0);
    return generic;
}

/* Drawn at w x h, its landmarks fitted without shape units. */
static inline void testface_keyframe(const ParkeModel *m, int w, int h, ParkePicture *key,
                                     float lm[68][2], ParkePose *pose, int32_t *au, int *nau)
{
    assert_int_equal(parke_testface_draw(m, w, h, NULL, key, lm), 0);
    ParkeFitSettings fs;
    parke_fit_default_settings(&fs);
    fs.fit_su = 0;
    ParkeFitResult fit;
    assert_int_equal(parke_fit_landmarks(m, lm, &fs, &fit), 0);
    *nau = parke_model_num_aus(m);
    assert_int_equal(parke_fit_to_fixed(m, &fit, pose, au, *nau), 0);
}

#endif
