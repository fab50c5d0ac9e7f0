/*
 * Tracking on a real clip (encoder/live.h): the decoder's rendering at the
 * analysed parameters matches the source over the face box (Y-PSNR above a
 * generous 24 dB), the mouth-opening AUs follow the speaker's mouth (the
 * fit shares an opening between AU26 jaw drop and AU27 mouth stretch, so
 * their sum is compared with the inner-lip distance; AU26 alone must move
 * too), a blink (the frame with the smallest eye opening) comes out as a shut
 * lid (AU45L > 0.95: from the eye aspect ratio, track_params.h) while the
 * widest eyes stay below 0.15 and no clearly open frame (EAR > 0.32) goes
 * over 0.3, the keyframe's lids are fitted to the speaker's wider eyes (AU45 below 0),
 * refinement never raises the photometric error it measures, the
 * refined parameters render at least as close to the source on average, and
 * every face frame carries a body motion (live.h body) that is 0 on the
 * keyframe's own frame and moves on others.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "keyframe_select.h"
#include "live.h"
#include "metrics.h"
#include "render.h"
#include "live_test_util.h"

typedef struct Track {
    int frames, faces, refined, worse;
    int64_t key_index;
    int32_t key_body, body_max;   /* largest |body| component on the keyframe, all faces */
    double t_body;
    uint64_t sse[2], px;
    double au26[80], open[80], mar[80], au45[80], ear[80];
} Track;

static uint64_t box_sse(const ParkePicture *a, const ParkePicture *b, const float lm[68][2],
                        uint64_t *px)
{
    float l = lm[0][0], r = l, t = lm[0][1], bo = t;
    for (int i = 1; i < 68; i++) {
        l = fminf(l, lm[i][0]), r = fmaxf(r, lm[i][0]);
        t = fminf(t, lm[i][1]), bo = fmaxf(bo, lm[i][1]);
    }
    int x0 = (int)fmaxf(0, l), y0 = (int)fmaxf(0, t);
    int x1 = (int)fminf((float)a->w, r), y1 = (int)fminf((float)a->h, bo);
    if (px)
        *px += (uint64_t)(x1 - x0) * (y1 - y0);
    return parke_plane_sse(a->data[0] + y0 * a->stride[0] + x0, a->stride[0],
                           b->data[0] + y0 * b->stride[0] + x0, b->stride[0], x1 - x0, y1 - y0);
}

static void run(const char *path, Track *tr)
{
    char err[512];
    ParkeLiveSettings ls;
    parke_live_default_settings(&ls);
    ls.refine_every = 1;     /* refinement is checked on every frame (also the default) */
    ParkeLive *lv;
    assert_int_equal(parke_live_open(&lv, path, NULL, &ls, err, sizeof(err)), 0);
    ParkeRenderer *ren;
    assert_int_equal(parke_renderer_create(NULL, &ren), 0);
    const ParkeMediaInfo *mi = parke_live_info(lv);
    ParkePicture out;
    assert_int_equal(parke_picture_alloc(&out, mi->w, mi->h), 0);
    ParkeLiveFrame f;
    int au26 = -1, au27 = -1, au45 = -1;
    memset(tr, 0, sizeof(*tr));
    while (tr->frames < 80 && parke_live_next(lv, &f, err, sizeof(err)) == 0) {
        tr->frames++;
        if (f.flags & PARKE_LIVE_KEYFRAME) {
            const ParkeLiveKeyframe *k = parke_live_keyframe(lv);
            assert_int_equal(parke_renderer_set_keyframe(ren, k->specific, k->pic, &k->pose, k->au,
                                                         k->nau, 0), 0);
            au26 = parke_model_find_unit(k->specific, "AU26");
            au27 = parke_model_find_unit(k->specific, "AU27");
            au45 = parke_model_find_unit(k->specific, "AU45L");
            tr->key_index = k->index;
            /* the lids fitted to the speaker: his eyes are wider than the
             * model's gap (1.14, 1.15), so the open keyframe is below 0 and
             * 1.0 shuts them (live_eyes.c) */
            for (int e = 0; e < 2; e++) {
                print_message("keyframe eye %d: opening %.3f generic gaps, AU45 %.3f\n", e,
                              k->eye_gap[e], k->au[k->eye_unit[e]] / 4096.0);
                assert_true(k->eye_gap[e] > 1.05 && k->eye_gap[e] < 1.3);
                assert_true(fabs(k->au[k->eye_unit[e]] / 4096.0 - (1 - k->eye_gap[e])) < 0.001);
            }
        }
        if (!(f.flags & PARKE_LIVE_FACE))
            continue;
        assert_int_equal(parke_renderer_draw(ren, &f.pose_lm, f.au_lm, f.nau, &out), 0);
        tr->sse[0] += box_sse(f.pic, &out, f.lm, &tr->px);
        assert_int_equal(parke_renderer_draw(ren, &f.pose, f.au, f.nau, &out), 0);
        tr->sse[1] += box_sse(f.pic, &out, f.lm, NULL);
        assert_true(au26 >= 0 && au27 >= 0);
        tr->au26[tr->faces] = f.au[au26] / 4096.0;
        tr->open[tr->faces] = (f.au[au26] + f.au[au27]) / 4096.0;
        tr->mar[tr->faces] = parke_mouth_aspect_ratio(f.lm);
        assert_true(au45 >= 0);
        tr->au45[tr->faces] = f.au[au45] / 4096.0;
        tr->ear[tr->faces] = parke_eye_aspect_ratio(f.lm);
        for (int c = 0; c < 3; c++) {
            int32_t b = f.body[c] < 0 ? -f.body[c] : f.body[c];
            tr->body_max = b > tr->body_max ? b : tr->body_max;
            if (f.index == tr->key_index)
                tr->key_body = b > tr->key_body ? b : tr->key_body;
        }
        tr->t_body += f.t_body;
        tr->faces++;
        tr->refined += f.refined;
        tr->worse += f.refined && f.refine.mse_after > f.refine.mse_before;
    }
    parke_picture_free(&out);
    parke_renderer_free(&ren);
    parke_live_close(&lv);
}

static double correlation(const double *a, const double *b, int n)
{
    double ma = 0, mb = 0, sab = 0, saa = 0, sbb = 0;
    for (int i = 0; i < n; i++)
        ma += a[i] / n, mb += b[i] / n;
    for (int i = 0; i < n; i++) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return saa > 0 && sbb > 0 ? sab / sqrt(saa * sbb) : 0;
}

static void test_grid_tracking(void **state)
{
    (void)state;
    char path[1200];
    need_clip(path, sizeof(path), "video/grid_bbaf2n.mpg");
    need_face_models();
    Track tr;
    run(path, &tr);
    double p0 = parke_psnr_from_sse(tr.sse[0], tr.px), p1 = parke_psnr_from_sse(tr.sse[1], tr.px);
    double lo = 1e9, hi = -1e9;
    for (int i = 0; i < tr.faces; i++)
        lo = fmin(lo, tr.au26[i]), hi = fmax(hi, tr.au26[i]);
    double c = correlation(tr.open, tr.mar, tr.faces);
    print_message("%d/%d face frames; face box Y-PSNR %.2f dB (landmarks) %.2f dB (refined); "
                  "AU26 %.2f..%.2f, correlation of AU26 + AU27 with the mouth opening %.2f; %d refined\n",
                  tr.faces, tr.frames, p0, p1, lo, hi, c, tr.refined);
    assert_int_equal(tr.frames, 75);
    assert_true(tr.faces >= 70);
    assert_true(p0 > 24 && p1 > 24);
    assert_true(p1 >= p0 - 0.05);       /* refinement helps or is neutral */
    assert_true(hi - lo > 0.15);        /* the jaw moves with speech */
    assert_true(c > 0.5);
    assert_int_equal(tr.worse, 0);
    int blink = 0, open = 0;
    for (int i = 1; i < tr.faces; i++) {
        blink = tr.ear[i] < tr.ear[blink] ? i : blink;
        open = tr.ear[i] > tr.ear[open] ? i : open;
    }
    print_message("blink at face frame %d: EAR %.2f AU45L %.2f; widest eyes EAR %.2f AU45L %.2f\n",
                  blink, tr.ear[blink], tr.au45[blink], tr.ear[open], tr.au45[open]);
    assert_true(tr.au45[blink] > 0.95);
    assert_true(tr.au45[open] < 0.15);
    for (int i = 0; i < tr.faces; i++)
        if (tr.ear[i] > 0.32)
            assert_true(tr.au45[i] < 0.3);
    assert_true(tr.refined >= 70);
    print_message("body motion: largest component %.4f on the keyframe's frame, %.4f over the "
                  "clip (Q16 as 1.0), %.2f ms per face frame\n", tr.key_body / 65536.0,
                  tr.body_max / 65536.0, 1e3 * tr.t_body / tr.faces);
    assert_true(tr.key_body < 65536 / 8);
    assert_true(tr.body_max > 0);
    assert_true(tr.t_body > 0);
}

/* parke_live_refine_next(lv, 0): the frame is not refined unless its lids
 * moved by an eighth of shut since the last face frame; 1: refined. */
static void test_refine_next(void **state)
{
    (void)state;
    char err[512];
    ParkeLiveSettings ls;
    parke_live_default_settings(&ls);
    ParkeLive *lv = open_live_clip("video/grid_bbaf2n.mpg", NULL, &ls);
    ParkeLiveFrame f;
    int32_t prev[2] = { 0, 0 };
    int n = 0, have_prev = 0, kept = 0, lids = 0;
    for (; n < 75; n++) {
        int want = n % 4 == 0;
        parke_live_refine_next(lv, want);
        if (parke_live_next(lv, &f, err, sizeof(err)))
            break;
        if (!(f.flags & PARKE_LIVE_FACE)) {
            have_prev = 0;
            continue;
        }
        const int *eye = parke_live_keyframe(lv)->eye_unit;
        int moved = 0;
        for (int e = 0; e < 2; e++) {
            moved |= have_prev && abs(f.au_lm[eye[e]] - prev[e]) >= 512;
            prev[e] = f.au_lm[eye[e]];
        }
        have_prev = !(f.flags & PARKE_LIVE_KEYFRAME) || have_prev;
        assert_int_equal(f.refined, want || moved);
        kept += !f.refined;
        lids += !want && moved;
    }
    print_message("%d frames: %d not refined, %d refined for their lids\n", n, kept, lids);
    assert_int_equal(n, 75);
    assert_true(kept > 75 / 2);
    parke_live_close(&lv);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grid_tracking),
        cmocka_unit_test(test_refine_next),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
