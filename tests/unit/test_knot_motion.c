/*
 * The encoder's body knot estimate (encoder/knot_motion.h): a frame drawn by
 * the decoder's renderer with one shoulder raised (the right-hand knots
 * moved up, the others still) is recovered knot by knot, a band lifted as
 * a whole by knots that agree, and a frame drawn without knots gives none.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <cmocka.h>

#include "knot_motion.h"
#include "tracker_scene.h"

#define W 360
#define H 288
#define K 5

/* The frame drawn with knot offsets d (pixels, x and y of each), body and
 * neck still; the estimate after `calls` frames, pixels. */
static void recover(const double d[2 * K], int calls, double est[2 * K])
{
    const ParkeModel *m = parke_model_builtin();
    ParkePicture key, cur;
    ParkePose kp;
    ParkeRenderer *r;
    tracker_scene(W, H, &key, &cur, &kp, &r);
    int32_t q[2 * K];
    for (int i = 0; i < 2 * K; i++)
        q[i] = (int32_t)lrint(d[i] * 65536);
    assert_int_equal(parke_renderer_set_knots(r, K, q), 0);
    assert_int_equal(parke_renderer_draw(r, &kp, NULL, 0, &cur), 0);
    ParkeKnotTracker t = { 0 };
    assert_int_equal(parke_knot_keyframe(&t, m, &key, &kp, NULL, 0, 0, K), 0);
    const int32_t body[3] = { 0, 0, 0 }, neck[2] = { 0, 0 };
    int32_t knot[2 * K] = { 0 };
    for (int f = 0; f < calls; f++)
        parke_knot_estimate(&t, &cur, &kp, NULL, 0, body, neck, 190, 1, knot);
    printf("knots:");
    for (int i = 0; i < 2 * K; i++) {
        est[i] = knot[i] / 65536.0;
        printf(" %.1f->%.2f", d[i], est[i]);
    }
    printf(" (%d renders in the last call)\n", t.renders);
    parke_knot_free(&t);
    parke_renderer_free(&r);
    parke_picture_free(&key);
    parke_picture_free(&cur);
}

static void test_raised_shoulder(void **state)
{
    (void)state;
    /* the right shoulder 6 px up and 2 px out, its neighbour 3 px up */
    const double d[2 * K] = { 0, 0, 0, 0, 0, 0, 0, -3, 2, -6 };
    double e[2 * K];
    recover(d, 30, e);
    for (int i = 0; i < 2 * (K - 1); i++)
        assert_true(fabs(e[i] - d[i]) < 1.5);
    /* the outermost knot's box sees it only partly (the bottom edge stays
     * at the bottom and the body points beside it take the neighbour's
     * share): at least half of the way up, not inwards */
    assert_true(e[2 * K - 1] <= -3 && e[2 * K - 2] >= 0);
}

/* The whole band lifted 8 px: the knots agree (no sawtooth of neighbours
 * pulled apart, which folds the body's triangles), the outermost ones too,
 * whose boxes see the lift only partly. */
static void test_lift_no_fold(void **state)
{
    (void)state;
    double d[2 * K];
    for (int j = 0; j < K; j++)
        d[2 * j] = 0, d[2 * j + 1] = -8;
    double e[2 * K];
    recover(d, 3, e);
    for (int j = 0; j < K; j++) {
        assert_true(fabs(e[2 * j]) <= 1 && fabs(e[2 * j + 1] + 8) <= 1);
        if (j)
            assert_true(fabs(e[2 * j + 1] - e[2 * j - 1]) <= 1);
    }
}

static void test_still_body(void **state)
{
    (void)state;
    const double d[2 * K] = { 0 };
    double e[2 * K];
    recover(d, 10, e);
    for (int i = 0; i < 2 * K; i++)
        assert_true(fabs(e[i]) < 0.01);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_raised_shoulder),
        cmocka_unit_test(test_lift_no_fold),
        cmocka_unit_test(test_still_body),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
