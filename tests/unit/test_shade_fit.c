/*
 * The encoder's shading fit (encoder/shade_fit.h): it finds a known planar
 * gain and offset of the head's pixels, ignores the pixels outside the mask,
 * refuses too few pixels, and gives the whole picture's result over any box
 * around the mask with its corner at multiples of 8 (live.c's head bounds).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "shade_fit.h"

#define W 160
#define H 120

/* drawn: a texture; cam: drawn under gain (1 + g + gx dx + gy dy) and offset
 * o inside the mask's rectangle, faded in over 8 pixels from its edge as
 * the decoder does (docs/renderer.md §8.6), something else outside it. */
static void make(ParkePicture *drawn, ParkePicture *cam, uint8_t *mask, const double s[4],
                 int cx, int cy)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int v = 60 + (x * 7 + y * 13) % 120 + ((x / 5 + y / 3) & 1) * 20;
            int in = x >= 30 && x < 130 && y >= 10 && y < 110;
            int d = x - 29, e = y - 9;
            d = 130 - x < d ? 130 - x : d;
            d = e < d ? e : d;
            d = 110 - y < d ? 110 - y : d;
            double f = d > 9 ? 1 : (d - 1) / 8.0;
            double c = v + f * (v * (s[0] + s[1] * (x - cx) + s[2] * (y - cy)) + s[3]);
            drawn->data[0][y * drawn->stride[0] + x] = (uint8_t)v;
            cam->data[0][y * cam->stride[0] + x] = (uint8_t)(in ? lrint(c) : 255 - v);
            mask[y * W + x] = (uint8_t)in;
        }
}

static void test_finds_the_shading(void **state)
{
    (void)state;
    ParkePicture drawn, cam;
    static uint8_t mask[W * H];
    assert_int_equal(parke_picture_alloc(&drawn, W, H), 0);
    assert_int_equal(parke_picture_alloc(&cam, W, H), 0);
    const double want[4] = { 0, -0.0015, 0.001, -6 };   /* the gain is not fitted */
    make(&drawn, &cam, mask, want, 80, 55);
    const int box[4] = { 0, 0, W, H };
    double s[4];
    assert_int_equal(parke_shade_fit(&cam, &drawn, mask, W, box, 80, 55, s), 0);
    printf("shade fit: %.4f %.5f %.5f %.2f\n", s[0], s[1], s[2], s[3]);
    assert_true(s[0] == 0);
    assert_true(fabs(s[1] - want[1]) < 0.0001);
    assert_true(fabs(s[2] - want[2]) < 0.0001);
    assert_true(fabs(s[3] - want[3]) < 0.6);
    /* no shading in, none out */
    const double none[4] = { 0, 0, 0, 0 };
    make(&drawn, &cam, mask, none, 80, 55);
    assert_int_equal(parke_shade_fit(&cam, &drawn, mask, W, box, 80, 55, s), 0);
    for (int i = 0; i < 4; i++)
        assert_true(fabs(s[i]) < 1e-9);
    /* a box of 19 x 19 pixels has 100 of every 2nd row and column: too few */
    const int small[4] = { 40, 20, 59, 39 };
    s[0] = 1;
    assert_int_equal(parke_shade_fit(&cam, &drawn, mask, W, small, 80, 55, s), 1);
    assert_true(s[0] == 0);
    parke_picture_free(&drawn);
    parke_picture_free(&cam);
}

/* The blocks start at the box's corner and the fade sees the box's edge as
 * the mask's: a box around the mask, corner at multiples of 8 and a ring
 * the mask leaves out, gives exactly the whole picture's shading; a corner
 * off the 8-pixel grid other blocks. */
static void test_box_around_the_mask(void **state)
{
    (void)state;
    ParkePicture drawn, cam;
    static uint8_t mask[W * H];
    assert_int_equal(parke_picture_alloc(&drawn, W, H), 0);
    assert_int_equal(parke_picture_alloc(&cam, W, H), 0);
    const double want[4] = { 0, -0.0015, 0.001, -6 };
    make(&drawn, &cam, mask, want, 80, 55);
    /* the mask is x 30..129, y 10..109 */
    const int full[4] = { 0, 0, W, H }, around[4] = { 24, 8, 131, 111 }, off[4] = { 26, 8, 131, 111 };
    double a[4], b[4], c[4];
    assert_int_equal(parke_shade_fit(&cam, &drawn, mask, W, full, 80, 55, a), 0);
    assert_int_equal(parke_shade_fit(&cam, &drawn, mask, W, around, 80, 55, b), 0);
    assert_int_equal(parke_shade_fit(&cam, &drawn, mask, W, off, 80, 55, c), 0);
    int differs = 0;
    for (int i = 0; i < 4; i++) {
        assert_true(a[i] == b[i]);
        differs |= a[i] != c[i];
    }
    assert_true(differs);
    parke_picture_free(&drawn);
    parke_picture_free(&cam);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_finds_the_shading),
        cmocka_unit_test(test_box_around_the_mask),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
