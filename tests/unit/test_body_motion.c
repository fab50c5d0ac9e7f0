/*
 * The encoder's body motion estimate (encoder/body_motion.h) on a synthetic
 * picture: a textured torso below a face box, moved by a known translation
 * and scale about the bottom centre, recovered within a generous bound.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <cmocka.h>

#include "body_motion.h"

#define W 360
#define H 288

/* A smooth random texture: the torso (an ellipse of shoulders) on a plain
 * background, so that its outline and its texture both carry the motion. */
static double torso(double x, double y)
{
    double dx = (x - 180) / 150, dy = (y - 300) / 120;
    if (dx * dx + dy * dy > 1)
        return 60;
    return 140 + 40 * sin(x * 0.11) * cos(y * 0.07) + 25 * sin((x + 2 * y) * 0.05);
}

/* The picture of the torso moved by (tx, ty) px and scale s about (W/2, H). */
static void draw(ParkePicture *p, double tx, double ty, double s)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double kx = W / 2.0 + (x - tx - W / 2.0) / s, ky = H + (y - ty - H) / s;
            p->data[0][y * p->stride[0] + x] = (uint8_t)lrint(torso(kx, ky));
        }
}

static void recover(double tx, double ty, double s)
{
    ParkePicture key, cur;
    assert_int_equal(parke_picture_alloc(&key, W, H), 0);
    assert_int_equal(parke_picture_alloc(&cur, W, H), 0);
    draw(&key, 0, 0, 1);
    ParkeBodyTracker t = { 0 };
    assert_int_equal(parke_body_keyframe(&t, &key), 0);
    const int box[5] = { 140, 40, 220, 170, 110 };   /* face x0, y0, x1, y1, nose row */
    int32_t b[3] = { 0, 0, 0 };
    /* the motion builds up over 10 frames, then holds (the tracker follows
     * from frame to frame and its output is smoothed) */
    for (int f = 1; f <= 20; f++) {
        double a = f < 10 ? f / 10.0 : 1;
        draw(&cur, a * tx, a * ty, 1 + a * (s - 1));
        parke_body_estimate(&t, &cur, box, b);
    }
    double ex = b[0] / 65536.0, ey = b[1] / 65536.0, es = 1 + b[2] / 65536.0;
    printf("body (%.1f, %.1f, %.3f): estimated (%.2f, %.2f, %.3f)\n", tx, ty, s, ex, ey, es);
    assert_true(fabs(ex - tx) < 1.5);
    assert_true(fabs(ey - ty) < 1.5);
    assert_true(fabs(es - s) < 0.02);
    parke_body_free(&t);
    parke_picture_free(&key);
    parke_picture_free(&cur);
}

static void test_still(void **state)
{
    (void)state;
    recover(0, 0, 1);
}

static void test_shift(void **state)
{
    (void)state;
    recover(8, -5, 1);
}

static void test_lean_in(void **state)
{
    (void)state;
    recover(-4, -10, 1.08);
}

/* No keyframe, or a picture of another size: no motion. */
static void test_no_keyframe(void **state)
{
    (void)state;
    ParkePicture p;
    assert_int_equal(parke_picture_alloc(&p, W, H), 0);
    ParkeBodyTracker t = { 0 };
    const int box[5] = { 140, 40, 220, 170, 110 };
    int32_t b[3] = { 1, 1, 1 };
    parke_body_estimate(&t, &p, box, b);
    assert_true(b[0] == 0 && b[1] == 0 && b[2] == 0);
    parke_picture_free(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_still),
        cmocka_unit_test(test_shift),
        cmocka_unit_test(test_lean_in),
        cmocka_unit_test(test_no_keyframe),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
