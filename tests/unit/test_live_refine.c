/*
 * Analysis by synthesis (encoder/refine_abs.h): on a synthetic frame drawn by
 * the renderer itself at a known pose and mouth opening, refinement from a
 * perturbed start lowers the photometric error and moves towards the truth;
 * it never makes the error worse; the face mask covers the face; it compares
 * every (subsampled) pixel of any mask; bad arguments are refused.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "fit.h"
#include "project.h"
#include "refine_abs.h"
#include "render.h"
#include "testface.h"
#include "testface_fit.h"

typedef struct Scene {
    const ParkeModel *m;
    ParkePicture key, frame;
    float lm[68][2];
    ParkePose pose, truth;
    int32_t au[PARKE_MAX_UNITS], truth_au[PARKE_MAX_UNITS];
    int nau;
    uint8_t *mask;
} Scene;

/* Keyframe: the test face; frame: the renderer's own picture at `truth`. */
static void make_scene(Scene *s)
{
    memset(s, 0, sizeof(*s));
    s->m = parke_model_builtin();
    assert_non_null(s->m);
    testface_keyframe(s->m, 320, 240, &s->key, s->lm, &s->pose, s->au, &s->nau);
    ParkeRenderer *r;
    assert_int_equal(parke_renderer_create(NULL, &r), 0);
    assert_int_equal(parke_renderer_set_keyframe(r, s->m, &s->key, &s->pose, s->au, s->nau, 0), 0);
    s->truth = s->pose;
    memcpy(s->truth_au, s->au, sizeof(s->au));
    s->truth.yaw += 65536 * 3 / 360;          /* 3 degrees */
    s->truth.tx += 2 * 65536;                 /* 2 pixels */
    int au26 = parke_model_find_unit(s->m, "AU26");
    assert_true(au26 >= 0);
    s->truth_au[au26] = 2048;                 /* mouth half open */
    assert_int_equal(parke_picture_alloc(&s->frame, 320, 240), 0);
    assert_int_equal(parke_renderer_draw(r, &s->truth, s->truth_au, s->nau, &s->frame), 0);
    parke_renderer_free(&r);
    s->mask = malloc(320 * 240);
    assert_non_null(s->mask);
    assert_true(parke_face_region_mask(s->lm, 0.9, 320, 240, s->mask, NULL) > 2000);
}

static void free_scene(Scene *s)
{
    parke_picture_free(&s->key);
    parke_picture_free(&s->frame);
    free(s->mask);
}

/* Refine from the fitted pose towards the truth; returns the refined AU26. */
static int32_t refine_to_truth(Scene *s, int broyden, ParkeRefineStats *st, ParkePose *p)
{
    ParkeRefineSettings rs;
    parke_refine_default_settings(&rs);
    rs.iterations = 8;
    rs.prior = 0.01;
    rs.broyden = broyden;
    ParkeRefiner *r;
    assert_int_equal(parke_refiner_new(&r, &rs), 0);
    assert_int_equal(parke_refiner_set_keyframe(r, s->m, &s->key, &s->pose, s->au, s->nau, 0), 0);
    *p = s->pose;
    int32_t au[PARKE_MAX_UNITS];
    memcpy(au, s->au, sizeof(au));
    assert_int_equal(parke_refiner_run(r, &s->frame, s->mask, p, au, s->nau, st), 0);
    print_message("broyden %d: mse %.2f -> %.2f in %d steps, %d renders; yaw err %d -> %d, "
                  "tx err %d -> %d\n", broyden, st->mse_before, st->mse_after, st->iterations,
                  st->renders, abs(s->pose.yaw - s->truth.yaw), abs(p->yaw - s->truth.yaw),
                  abs(s->pose.tx - s->truth.tx), abs(p->tx - s->truth.tx));
    parke_refiner_free(&r);
    return au[parke_model_find_unit(s->m, "AU26")];
}

static void test_refine_moves_to_truth(void **state)
{
    (void)state;
    Scene s;
    make_scene(&s);
    ParkeRefineStats st;
    ParkePose p;
    /* measured Jacobians every step: close to the truth */
    int32_t au26 = refine_to_truth(&s, 0, &st, &p);
    assert_true(st.mse_after < 0.2 * st.mse_before);
    assert_true(abs(p.tx - s.truth.tx) < abs(s.pose.tx - s.truth.tx) / 2);
    assert_true(abs(p.yaw - s.truth.yaw) < abs(s.pose.yaw - s.truth.yaw) / 2);
    assert_true(au26 > 1024);
    /* Broyden updates: fewer renders, still well on the way */
    ParkeRefineStats sb;
    refine_to_truth(&s, 1, &sb, &p);
    assert_true(sb.mse_after < 0.5 * sb.mse_before);
    assert_true(abs(p.tx - s.truth.tx) < abs(s.pose.tx - s.truth.tx));
    assert_true(abs(p.yaw - s.truth.yaw) < abs(s.pose.yaw - s.truth.yaw));
    free_scene(&s);
}

static void test_refine_never_worse(void **state)
{
    (void)state;
    Scene s;
    make_scene(&s);
    ParkeRefiner *r;
    assert_int_equal(parke_refiner_new(&r, NULL), 0);
    assert_int_equal(parke_refiner_set_keyframe(r, s.m, &s.key, &s.pose, s.au, s.nau, 0), 0);
    /* starting at the truth: nothing to gain, the error must not grow */
    ParkePose p = s.truth;
    int32_t au[PARKE_MAX_UNITS];
    memcpy(au, s.truth_au, sizeof(au));
    ParkeRefineStats st;
    assert_int_equal(parke_refiner_run(r, &s.frame, s.mask, &p, au, s.nau, &st), 0);
    assert_true(st.mse_after <= st.mse_before);
    assert_true(st.mse_before < 1e-9);
    /* a frame that is not the face at all (flat grey): still never worse */
    memset(s.frame.data[0], 128, (size_t)s.frame.stride[0] * s.frame.h);
    p = s.pose;
    assert_int_equal(parke_refiner_run(r, &s.frame, s.mask, &p, au, s.nau, &st), 0);
    assert_true(st.mse_after <= st.mse_before);
    parke_refiner_free(&r);
    free_scene(&s);
}

/* A step that does not lower the cost gets one more try, half as long, and
 * then the Jacobian is measured again or the refinement ends (the refiner
 * tried four damped steps, three of them nearly the same).  Against a frame
 * of another face (the test face mirrored) from 6 px off, 8 iterations: 6
 * steps accepted with 4 Jacobians measured and 10 step renders, where the
 * four tries took 14. */
static void test_refine_step_tries(void **state)
{
    (void)state;
    Scene s;
    make_scene(&s);
    for (int y = 0; y < s.frame.h; y++) {
        uint8_t *row = s.frame.data[0] + y * s.frame.stride[0];
        for (int x = 0; x < s.frame.w / 2; x++) {
            uint8_t t = row[x];
            row[x] = row[s.frame.w - 1 - x];
            row[s.frame.w - 1 - x] = t;
        }
    }
    ParkeRefineSettings rs;
    parke_refine_default_settings(&rs);
    rs.iterations = 8;
    ParkeRefiner *r;
    assert_int_equal(parke_refiner_new(&r, &rs), 0);
    assert_int_equal(parke_refiner_set_keyframe(r, s.m, &s.key, &s.pose, s.au, s.nau, 0), 0);
    ParkePose p = s.pose;
    p.tx -= 6 * 65536;
    int32_t au[PARKE_MAX_UNITS];
    memcpy(au, s.au, sizeof(au));
    ParkeRefineStats st;
    assert_int_equal(parke_refiner_run(r, &s.frame, s.mask, &p, au, s.nau, &st), 0);
    int steps = st.renders - 1 - 10 * st.jacobians;
    print_message("%d renders: %d Jacobians, %d steps accepted, %d step renders\n", st.renders,
                  st.jacobians, st.iterations, steps);
    assert_true(st.mse_after < st.mse_before);
    assert_true(steps > st.iterations);   /* some step failed */
    assert_true(steps <= st.iterations + st.jacobians);
    parke_refiner_free(&r);
    free_scene(&s);
}

static void test_refine_bad_arguments(void **state)
{
    (void)state;
    ParkeRefineSettings rs;
    parke_refine_default_settings(&rs);
    rs.subsample = 0;
    ParkeRefiner *r;
    assert_int_equal(parke_refiner_new(&r, &rs), PARKE_ERR(EINVAL));
    assert_null(r);
    assert_int_equal(parke_refiner_new(&r, NULL), 0);
    ParkePicture pic;
    assert_int_equal(parke_picture_alloc(&pic, 64, 64), 0);
    uint8_t mask[64 * 64] = { 0 };
    ParkePose p = { .scale = 65536 };
    int32_t au[PARKE_MAX_UNITS] = { 0 };
    ParkeRefineStats st;
    /* no keyframe yet */
    assert_int_equal(parke_refiner_run(r, &pic, mask, &p, au, 17, &st), PARKE_ERR(EINVAL));
    parke_picture_free(&pic);
    parke_refiner_free(&r);
    assert_null(r);
}

/* The compared pixels are the mask's, subsampled: scattered pixels at the
 * rows' ends and in the middle of 8-byte words, empty rows, the frame's
 * last byte, with subsample 1 and 2 (the gather skips zeros a word at a
 * time). */
static void test_refine_pixels_counted(void **state)
{
    (void)state;
    Scene s;
    make_scene(&s);
    for (int step = 1; step <= 2; step++) {
        ParkeRefineSettings rs;
        parke_refine_default_settings(&rs);
        rs.iterations = 0;
        rs.subsample = step;
        ParkeRefiner *r;
        assert_int_equal(parke_refiner_new(&r, &rs), 0);
        assert_int_equal(parke_refiner_set_keyframe(r, s.m, &s.key, &s.pose, s.au, s.nau, 0), 0);
        for (int pattern = 0; pattern < 4; pattern++) {
            memset(s.mask, 0, 320 * 240);
            for (int y = 0; y < 240; y += 1 + pattern) {
                s.mask[y * 320 + (y * 37 + pattern) % 320] = 1;
                if (y % 3 == 0)
                    s.mask[y * 320 + 319] = 1;
                if (y % 5 == 1)
                    s.mask[y * 320] = 1;
                if (y % 7 == 2)
                    memset(s.mask + y * 320 + 100 + pattern, 1, 9);
            }
            s.mask[240 * 320 - 1] = 1;
            long want = 0;
            for (int y = 0; y < 240; y += step)
                for (int x = 0; x < 320; x += step)
                    want += s.mask[y * 320 + x] != 0;
            ParkeRefineStats st;
            ParkePose p = s.pose;
            int32_t au[PARKE_MAX_UNITS];
            memcpy(au, s.au, sizeof(au));
            assert_int_equal(parke_refiner_run(r, &s.frame, s.mask, &p, au, s.nau, &st), 0);
            assert_int_equal(st.pixels, want);
        }
        parke_refiner_free(&r);
    }
    free_scene(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_refine_moves_to_truth),
        cmocka_unit_test(test_refine_never_worse),
        cmocka_unit_test(test_refine_step_tries),
        cmocka_unit_test(test_refine_pixels_counted),
        cmocka_unit_test(test_refine_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
