/*
 * Keyframe selection (encoder/keyframe_select.h): the score's factors react
 * to what they measure (closed eyes, open mouth, a turned head, blur), the
 * window logic stops early on a good frame and prefers a neutral mouth to a
 * smile, on a GRID clip the live pipeline picks a frontal frame with open
 * eyes and a closed mouth, and foreman's return from its profile turn keeps
 * the keyframe.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <string.h>

#include <cmocka.h>

#include "keyframe_select.h"
#include "live.h"
#include "project.h"
#include "testface.h"
#include "live_test_util.h"

static void test_score_factors(void **state)
{
    (void)state;
    const ParkeModel *m = parke_model_builtin();
    ParkePicture pic;
    float lm[68][2];
    assert_int_equal(parke_testface_draw(m, 320, 240, NULL, &pic, lm), 0);
    ParkeFitResult fit = { .mean_norm = 0.02 };
    fit.pose.scale = 1;
    ParkeKeyframeScore base, s;
    parke_keyframe_score(NULL, &pic, lm, &fit, &base);
    print_message("test face: total %.3f frontal %.2f eyes %.2f (EAR %.3f) mouth %.2f (MAR %.3f)"
                  " sharp %.2f fit %.2f\n", base.total, base.frontal, base.eyes, base.ear,
                  base.mouth, base.mar, base.sharp, base.fit);
    assert_true(base.total > 0.3);
    /* close the right eye: lids onto the corner line */
    float closed[68][2];
    memcpy(closed, lm, sizeof(closed));
    for (int i = 37; i <= 41; i++)
        if (i != 39)
            closed[i][1] = 0.5f * (lm[36][1] + lm[39][1]);
    parke_keyframe_score(NULL, &pic, closed, &fit, &s);
    assert_true(s.eyes == 0 && s.total == 0);
    /* open the mouth by a third of its width */
    memcpy(closed, lm, sizeof(closed));
    float w = lm[64][0] - lm[60][0];
    for (int i = 65; i <= 67; i++)
        closed[i][1] += w / 3;
    parke_keyframe_score(NULL, &pic, closed, &fit, &s);
    assert_true(s.mouth == 0 && s.total == 0);
    /* turn the head by 20 degrees */
    fit.pose.yaw = 20 * M_PI / 180;
    parke_keyframe_score(NULL, &pic, lm, &fit, &s);
    assert_true(s.frontal < 0.2 && s.total < 0.2 * base.total + 1e-12);
    fit.pose.yaw = 0;
    /* blur: a flat picture has no Laplacian */
    memset(pic.data[0], 100, (size_t)pic.stride[0] * pic.h);
    parke_keyframe_score(NULL, &pic, lm, &fit, &s);
    assert_true(s.sharp == 0 && s.total == 0);
    parke_picture_free(&pic);
}

static void test_choice_window(void **state)
{
    (void)state;
    ParkeKeyframeSettings ks;
    parke_keyframe_default_settings(&ks);
    ks.window = 10;
    ks.min_frames = 3;
    ks.good = 0.8;
    ParkeKeyframeChoice c;
    parke_keyframe_choice_reset(&c);
    ParkeKeyframeScore sc = { .total = 0.5 };
    assert_int_equal(parke_keyframe_choice_offer(&c, &ks, 0, &sc), 0);
    sc.total = 0.9;   /* good, but before min_frames */
    assert_int_equal(parke_keyframe_choice_offer(&c, &ks, 1, &sc), 0);
    sc.total = 0.7;
    assert_int_equal(parke_keyframe_choice_offer(&c, &ks, 2, &sc), 1);
    assert_int_equal(c.best, 1);
    /* never good: the window ends it, best kept */
    parke_keyframe_choice_reset(&c);
    int done = 0, i;
    for (i = 0; i < 20 && !done; i++) {
        sc.total = i == 4 ? 0.3 : 0.1;
        done = parke_keyframe_choice_offer(&c, &ks, i, &sc);
    }
    assert_int_equal(i, 10);
    assert_int_equal(c.best, 4);
    /* a smile (mouth 0.15 eye distances wider) loses to a plainer neutral frame */
    parke_keyframe_choice_reset(&c);
    ParkeKeyframeScore smile = { .total = 0.5, .mouth_width = 0.80 };
    ParkeKeyframeScore plain = { .total = 0.4, .mouth_width = 0.65 };
    parke_keyframe_choice_offer(&c, &ks, 0, &smile);
    assert_int_equal(c.best, 0);
    parke_keyframe_choice_offer(&c, &ks, 1, &plain);
    assert_int_equal(c.best, 1);
    assert_true(c.best_score.neutral == 1 && c.best_score.total == 0.4);
}

static void test_grid_keyframe(void **state)
{
    (void)state;
    char err[512];
    ParkeLiveSettings ls;
    parke_live_default_settings(&ls);
    ls.refine_every = 0;
    ParkeLive *lv = open_live_clip("video/grid_bbaf2n.mpg", NULL, &ls);
    ParkeLiveFrame f;
    assert_int_equal(parke_live_next(lv, &f, err, sizeof(err)), 0);
    assert_true(f.flags & PARKE_LIVE_KEYFRAME);
    const ParkeLiveKeyframe *k = parke_live_keyframe(lv);
    assert_non_null(k);
    const ParkeKeyframeScore *s = &k->score;
    print_message("keyframe %lld: total %.3f yaw %.1f pitch %.1f EAR %.3f MAR %.3f lap %.0f fit %.3f\n",
                  (long long)k->index, s->total, s->yaw_deg, s->pitch_deg, s->ear, s->mar,
                  s->laplacian_var, s->mean_norm);
    assert_int_equal(k->reason, PARKE_LIVE_KEY_START);
    assert_true(fabs(s->yaw_deg) < 10 && fabs(s->pitch_deg) < 10);
    assert_true(s->ear > ls.key.ear_open);      /* eyes open */
    assert_true(s->mar < ls.key.mar_closed + 0.03);   /* mouth closed */
    /* the chosen frame is as open-eyed as the median frame of the clip's start */
    double ears[60];
    int n = 0;
    do {
        if (f.flags & PARKE_LIVE_FACE)
            ears[n++] = parke_eye_aspect_ratio(f.lm);
    } while (n < 60 && parke_live_next(lv, &f, err, sizeof(err)) == 0);
    int below = 0;
    for (int i = 0; i < n; i++)
        below += ears[i] < s->ear;
    assert_true(below >= n / 2);
    parke_live_close(&lv);
}

/* foreman's face comes back from its profile turn (frame 173) against the
 * picture's left edge, turned up and aside, while the background has moved:
 * neither the identity vote nor the scene check may take a second keyframe
 * of it (it used to, at frame 187, as "another person"). */
static void test_foreman_return_keeps_keyframe(void **state)
{
    (void)state;
    char err[512];
    ParkeLiveSettings ls;
    parke_live_default_settings(&ls);
    ls.refine_every = 0;
    ParkeLive *lv = open_live_clip("video/foreman_cif.264", "30000/1001", &ls);
    ParkeLiveFrame f;
    int keyframes = 0, lost = 0, found = 0, n;
    for (n = 0; n < 230 && parke_live_next(lv, &f, err, sizeof(err)) == 0; n++) {
        keyframes += !!(f.flags & PARKE_LIVE_KEYFRAME);
        lost += !!(f.flags & PARKE_LIVE_LOST);
        found += !!(f.flags & PARKE_LIVE_FOUND);
    }
    print_message("%d frames, %d keyframes, face lost %d, found %d times\n", n, keyframes, lost,
                  found);
    assert_int_equal(n, 230);
    assert_int_equal(keyframes, 1);
    assert_true(found >= 1);    /* the face did come back: the check had to decide */
    assert_int_equal(parke_live_keyframe(lv)->reason, PARKE_LIVE_KEY_START);
    parke_live_close(&lv);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_score_factors),
        cmocka_unit_test(test_choice_window),
        cmocka_unit_test(test_grid_keyframe),
        cmocka_unit_test(test_foreman_return_keeps_keyframe),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
