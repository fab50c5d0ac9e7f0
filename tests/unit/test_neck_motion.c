/*
 * The encoder's neck-base offset estimate (encoder/neck_motion.h): a frame
 * drawn by the decoder's renderer with a known neck offset (the collar
 * shifted against the body) is recovered, and a frame drawn without one
 * gives none.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <cmocka.h>

#include "neck_motion.h"
#include "tracker_scene.h"

#define W 360
#define H 288

/* The frame drawn with neck offset (nx, ny) px, body still; the estimate
 * after `calls` frames, pixels. */
static void recover(double nx, double ny, int calls, double est[2])
{
    const ParkeModel *m = parke_model_builtin();
    ParkePicture key, cur;
    ParkePose kp;
    ParkeRenderer *r;
    tracker_scene(W, H, &key, &cur, &kp, &r);
    int32_t off[2] = { (int32_t)lrint(nx * 65536), (int32_t)lrint(ny * 65536) };
    assert_int_equal(parke_renderer_set_neck(r, off), 0);
    assert_int_equal(parke_renderer_draw(r, &kp, NULL, 0, &cur), 0);
    ParkeNeckTracker t = { 0 };
    assert_int_equal(parke_neck_keyframe(&t, m, &key, &kp, NULL, 0, 0), 0);
    const int32_t body[3] = { 0, 0, 0 };
    const int band[4] = { 80, 150, 280, H };
    int32_t neck[2] = { 0, 0 };
    for (int f = 0; f < calls; f++)
        parke_neck_estimate(&t, &cur, &kp, NULL, 0, body, band, 1, neck);
    est[0] = neck[0] / 65536.0, est[1] = neck[1] / 65536.0;
    printf("neck (%.1f, %.1f): estimated (%.2f, %.2f), %d renders in the last call\n", nx, ny,
           est[0], est[1], t.renders);
    parke_neck_free(&t);
    parke_renderer_free(&r);
    parke_picture_free(&key);
    parke_picture_free(&cur);
}

static void test_shifted_collar(void **state)
{
    (void)state;
    double e[2];
    recover(6, -4, 20, e);
    assert_true(fabs(e[0] - 6) < 1);
    assert_true(fabs(e[1] + 4) < 1);
    recover(-3, 5, 20, e);
    assert_true(fabs(e[0] + 3) < 1);
    assert_true(fabs(e[1] - 5) < 1);
}

static void test_still_collar(void **state)
{
    (void)state;
    double e[2];
    recover(0, 0, 10, e);
    assert_true(fabs(e[0]) < 0.01 && fabs(e[1]) < 0.01);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shifted_collar),
        cmocka_unit_test(test_still_collar),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
