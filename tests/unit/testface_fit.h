/* The test face as a keyframe: drawn at w x h, its landmarks fitted (no
 * shape units) and turned into the renderer's fixed-point pose and AUs.
 * For the unit tests that render the test face (cmocka asserts inside). */
#ifndef PARKE_TESTFACE_FIT_H
#define PARKE_TESTFACE_FIT_H

#include "fit.h"
#include "testface.h"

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
