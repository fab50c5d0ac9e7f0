/*
 * Landmark filter: still input passes unchanged, noise on a still face is
 * reduced, steady motion and a slow drift are followed with little lag,
 * reset, settings.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "landmark_filter.h"

#define N PARKE_FILTER_POINTS

static unsigned seed = 20261213;

/* Roughly normal noise (sum of 4 uniforms), deviation sigma. */
static float noise(float sigma)
{
    float s = 0;
    for (int i = 0; i < 4; i++) {
        seed = seed * 1664525u + 1013904223u;
        s += (float)(seed >> 8) / (float)(1 << 24) - 0.5f;
    }
    return s * sigma * 1.732f;
}

static void face(float p[N][2], float dx, float dy)
{
    for (int i = 0; i < N; i++) {
        p[i][0] = 100 + 2.0f * (float)(i % 10) + dx;
        p[i][1] = 80 + 3.0f * (float)(i / 10) + dy;
    }
}

static void test_still_passes(void **state)
{
    ParkeLandmarkFilter *f;
    float in[N][2], out[N][2];
    assert_int_equal(parke_landmark_filter_new(&f, NULL), 0);
    face(in, 0, 0);
    for (int t = 0; t < 50; t++) {
        parke_landmark_filter_apply(f, (const float(*)[2])in, 100, out);
        for (int i = 0; i < N; i++) {
            assert_float_equal(out[i][0], in[i][0], 1e-4);
            assert_float_equal(out[i][1], in[i][1], 1e-4);
        }
    }
    parke_landmark_filter_free(&f);
    assert_null(f);
}

static void test_noise_reduced(void **state)
{
    ParkeLandmarkFilter *f;
    float in[N][2], out[N][2], prev_in[N][2], prev_out[N][2];
    double sin = 0, sout = 0;
    print_message("seed %u\n", seed);
    assert_int_equal(parke_landmark_filter_new(&f, NULL), 0);
    for (int t = 0; t < 200; t++) {
        face(in, 0, 0);
        for (int i = 0; i < N; i++)
            in[i][0] += noise(0.4f), in[i][1] += noise(0.4f);
        parke_landmark_filter_apply(f, (const float(*)[2])in, 120, out);
        if (t > 10)
            for (int i = 0; i < N; i++)
                for (int d = 0; d < 2; d++) {
                    sin += pow(in[i][d] - prev_in[i][d], 2);
                    sout += pow(out[i][d] - prev_out[i][d], 2);
                }
        memcpy(prev_in, in, sizeof(in));
        memcpy(prev_out, out, sizeof(out));
    }
    print_message("frame-to-frame RMS: in %.3f, out %.3f\n", sqrt(sin), sqrt(sout));
    assert_true(sout < 0.25 * sin); /* at least halves the RMS motion */
    parke_landmark_filter_free(&f);
}

/* A head moving 4 px per frame: after settling the output trails by < 1 px. */
static void test_motion_followed(void **state)
{
    ParkeLandmarkFilter *f;
    float in[N][2], out[N][2];
    assert_int_equal(parke_landmark_filter_new(&f, NULL), 0);
    for (int t = 0; t < 40; t++) {
        face(in, 4.0f * (float)t, -1.0f * (float)t);
        parke_landmark_filter_apply(f, (const float(*)[2])in, 100, out);
        if (t >= 10)
            for (int i = 0; i < N; i++)
                assert_true(hypotf(out[i][0] - in[i][0], out[i][1] - in[i][1]) < 1.0f);
    }
    /* a sudden stop: the output settles on the new place within 10 frames */
    for (int t = 0; t < 10; t++)
        parke_landmark_filter_apply(f, (const float(*)[2])in, 100, out);
    assert_true(fabsf(out[0][0] - in[0][0]) < 0.2f);
    parke_landmark_filter_free(&f);
}

/* A slow drift under the speed floors (0.1 px per frame on a 100 px face, a
 * head leaning in) is followed by the cutoff at rest alone: after 100 frames
 * it trails by under 0.6 px (0.4 at 1 Hz; 0.5 Hz trailed by 0.8 px, and the
 * analysis drawn at those landmarks lost face-box PSNR). */
static void test_slow_drift_followed(void **state)
{
    ParkeLandmarkFilter *f;
    float in[N][2], out[N][2];
    assert_int_equal(parke_landmark_filter_new(&f, NULL), 0);
    for (int t = 0; t < 100; t++) {
        face(in, 0.1f * (float)t, 0);
        parke_landmark_filter_apply(f, (const float(*)[2])in, 100, out);
    }
    for (int i = 0; i < N; i++)
        assert_true(fabsf(out[i][0] - in[i][0]) < 0.6f && fabsf(out[i][1] - in[i][1]) < 1e-3f);
    parke_landmark_filter_free(&f);
}

static void test_reset_and_settings(void **state)
{
    ParkeLandmarkFilter *f;
    ParkeLandmarkFilterSettings s;
    float in[N][2], out[N][2];
    parke_landmark_filter_default_settings(&s);
    assert_true(s.rate == 25 && s.min_cutoff > 0 && s.beta >= 0);
    assert_int_equal(parke_landmark_filter_new(&f, &s), 0);
    face(in, 0, 0);
    parke_landmark_filter_apply(f, (const float(*)[2])in, 100, out);
    face(in, 50, 0);
    parke_landmark_filter_reset(f);
    parke_landmark_filter_apply(f, (const float(*)[2])in, 100, out);
    assert_float_equal(out[5][0], in[5][0], 0); /* first frame after a reset is unfiltered */
    parke_landmark_filter_apply(f, (const float(*)[2])in, 100, in); /* in place */
    parke_landmark_filter_free(&f);
    ParkeLandmarkFilterSettings bad = s;
    bad.rate = 0;
    assert_int_equal(parke_landmark_filter_new(&f, &bad), PARKE_ERR(EINVAL));
    bad = s;
    bad.min_cutoff = NAN;
    assert_int_equal(parke_landmark_filter_new(&f, &bad), PARKE_ERR(EINVAL));
    bad = s;
    bad.beta = -1;
    assert_int_equal(parke_landmark_filter_new(&f, &bad), PARKE_ERR(EINVAL));
    assert_null(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_still_passes),
        cmocka_unit_test(test_noise_reduced),
        cmocka_unit_test(test_motion_followed),
        cmocka_unit_test(test_slow_drift_followed),
        cmocka_unit_test(test_reset_and_settings),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
