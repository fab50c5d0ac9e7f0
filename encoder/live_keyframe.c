#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "live_internal.h"
#include "project.h"

#define CRANIUM_MAX 1.15   /* franck 60 s: 1.1 and 1.15 gained, 1.2 less (docs/fitting.md) */

/* Generic fit with free shape units, as the keyframe's photo fit does it. */
static int generic_fit(const ParkeLive *lv, const float lm[68][2], const ParkeFitResult *init,
                       ParkeFitResult *fit)
{
    ParkeFitSettings fs;
    parke_fit_default_settings(&fs);
    fs.init = init;
    fs.focal = lv->s.focal_q16 / 65536.0;
    return parke_fit_landmarks(lv->generic, lm, &fs, fit);
}

/* Box-averaged luma thumbnail of the whole picture. */
static void thumbnail(const ParkePicture *pic, uint8_t *th)
{
    for (int ty = 0; ty < LIVE_THUMB_H; ty++) {
        int y0 = ty * pic->h / LIVE_THUMB_H, y1 = (ty + 1) * pic->h / LIVE_THUMB_H;
        for (int tx = 0; tx < LIVE_THUMB_W; tx++) {
            int x0 = tx * pic->w / LIVE_THUMB_W, x1 = (tx + 1) * pic->w / LIVE_THUMB_W;
            long sum = 0, n = 0;
            for (int y = y0; y < y1; y++)
                for (int x = x0; x < x1; x++, n++)
                    sum += pic->data[0][y * pic->stride[0] + x];
            th[ty * LIVE_THUMB_W + tx] = (uint8_t)(n ? sum / n : 0);
        }
    }
}

/* The face box grown by half its size on each side: head, hair and neck. */
static int in_head_area(const float box[4], const ParkePicture *pic, int tx, int ty)
{
    float cx = (tx + 0.5f) * pic->w / LIVE_THUMB_W, cy = (ty + 0.5f) * pic->h / LIVE_THUMB_H;
    float bw = box[2] - box[0], bh = box[3] - box[1];
    return cx > box[0] - 0.5f * bw && cx < box[2] + 0.5f * bw && cy > box[1] - 0.5f * bh &&
           cy < box[3] + bh;
}

/* Mean |difference| of two thumbnails. */
static double thumb_diff(const uint8_t *a, const uint8_t *b)
{
    long sum = 0;
    for (int i = 0; i < LIVE_THUMB_W * LIVE_THUMB_H; i++)
        sum += abs(a[i] - b[i]);
    return (double)sum / (LIVE_THUMB_W * LIVE_THUMB_H);
}

/* The background (outside the keyframe's and this frame's head areas)
 * against the keyframe's. */
static int background_differs(ParkeLive *lv, const LiveSlot *slot, const uint8_t *th)
{
    double sum = 0;
    int n = 0;
    for (int ty = 0; ty < LIVE_THUMB_H; ty++) {
        for (int tx = 0; tx < LIVE_THUMB_W; tx++) {
            if (in_head_area(lv->key_box, &slot->pic, tx, ty) ||
                (slot->res.found && in_head_area(slot->res.fit_box, &slot->pic, tx, ty)))
                continue;
            sum += abs(th[ty * LIVE_THUMB_W + tx] - lv->key_thumb[ty * LIVE_THUMB_W + tx]);
            n++;
        }
    }
    /* with almost no background left to compare, say nothing */
    return n >= 32 && sum / n > lv->s.scene_diff;
}

/* Do the landmarks keep check_margin eye distances from the picture's edges?
 * A face cut by the edge gets landmarks and a face region that belong to no
 * one, and makes a poor keyframe. */
static int face_inside(const ParkeLive *lv, const LiveSlot *slot)
{
    const float (*lm)[2] = slot->res.pts;
    float edge = (float)(slot->pic.w + slot->pic.h);
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++)
        edge = fminf(edge, fminf(fminf(lm[k][0], lm[k][1]),
                                 fminf(slot->pic.w - 1 - lm[k][0], slot->pic.h - 1 - lm[k][1])));
    return edge >= lv->s.key.check_margin * hypot(lm[36][0] - lm[45][0], lm[36][1] - lm[45][1]);
}

/* One frame's verdict: 1 the keyframe's person, 0 another, -1 the frame
 * cannot tell: the face is not inside the picture, or its generic fit is
 * turned more than check_yaw from the keyframe's (the free-SU fit of a
 * turned face is far from a frontal one's, and the keyframe rendered at a
 * large turn is stretched), or a fit failed. */
static int identity_verdict(ParkeLive *lv, const LiveSlot *slot)
{
    ParkeFitResult g, sfit;
    const float (*lm)[2] = slot->res.pts;
    if (!face_inside(lv, slot) || generic_fit(lv, lm, NULL, &g) < 0 ||
        fabs(g.pose.yaw - lv->key.fit.pose.yaw) * 180 / M_PI > lv->s.key.check_yaw)
        return -1;
    double su = parke_su_distance(lv->generic, g.unit, lv->key.fit.unit);
    /* the keyframe's texture at the face's pose against the face */
    ParkeFitSettings fs;
    parke_fit_default_settings(&fs);
    fs.fit_su = 0;
    fs.focal = lv->s.focal_q16 / 65536.0;
    ParkePose pose;
    int32_t au[PARKE_MAX_UNITS];
    if (parke_fit_landmarks(lv->pf.specific, lm, &fs, &sfit) < 0 ||
        parke_fit_to_fixed(lv->pf.specific, &sfit, &pose, au, lv->pf.nau) < 0 ||
        parke_renderer_draw(lv->renderer, &pose, au, lv->pf.nau, &lv->render_pic) < 0)
        return -1;
    parke_face_region_mask(lm, 0.9, slot->pic.w, slot->pic.h, lv->mask, NULL);
    double ncc = parke_luma_ncc(&slot->pic, &lv->render_pic, lv->mask);
    return su <= lv->s.key.max_su_rms && ncc >= lv->s.key.min_ncc;
}

/* A vote starts on a return (the first face frame after frames without one)
 * and on a cut, and counts the verdicts of the comparable frames that
 * follow: the first kind to reach LIVE_ID_VOTES decides.  A single frame
 * does not: a returning same person votes "another" on single frames (a
 * GRID speaker back after 20 blank frames: SU 0.41 or NCC 0.90 on some),
 * and the tracker may hold the old face on the first frame or two of a cut
 * to a blank picture.  foreman's face comes back from its profile turn
 * touching the picture's left edge and 8-18 degrees up and aside; no frame
 * of it is comparable before the camera pans away, so the keyframe stays. */
static void start_vote(ParkeLive *lv, int reason)
{
    lv->id_reason = reason;
    lv->id_left = LIVE_ID_WAIT;
    lv->id_same = lv->id_other = 0;
}

/* 1 when the vote ends on "another person". */
static int vote(ParkeLive *lv, const LiveSlot *slot)
{
    if (lv->id_left <= 0)
        return 0;
    lv->id_left--;
    int v = identity_verdict(lv, slot);
    lv->id_same += v == 1;
    lv->id_other += v == 0;
    if (lv->id_same < LIVE_ID_VOTES && lv->id_other < LIVE_ID_VOTES)
        return 0;
    lv->id_left = 0;
    return lv->id_other >= LIVE_ID_VOTES;
}

/* A cut: the whole picture jumps from one face frame to the next (another
 * person may come without a frame without a face between them).  The vote
 * lasts while every frame has a face: a cut to a picture without one is a
 * face loss, and the vote of the returning face decides.  The largest jump
 * on ordinary clips is 10 (foreman's pan), the cut between two GRID
 * speakers 25.0. */
static int is_cut(ParkeLive *lv, const LiveSlot *slot, const uint8_t *th)
{
    int next = lv->prev_thumb_next > 0 && slot->index == lv->prev_thumb_next;
    double d = next ? thumb_diff(th, lv->prev_thumb) : 0;
    memcpy(lv->prev_thumb, th, sizeof(lv->prev_thumb));
    lv->prev_thumb_next = slot->index + 1;
    if (!next && lv->id_reason == PARKE_LIVE_KEY_SCENE)
        lv->id_left = 0;
    return lv->s.cut_diff > 0 && d > lv->s.cut_diff;
}

int parke_live_keyframe_reason(ParkeLive *lv, const LiveSlot *slot)
{
    uint8_t th[LIVE_THUMB_W * LIVE_THUMB_H];
    thumbnail(&slot->pic, th);
    if (is_cut(lv, slot, th))
        start_vote(lv, PARKE_LIVE_KEY_SCENE);     /* a cut reports as a scene change */
    else if (!lv->face_prev && lv->ever_face && lv->s.identity_check)
        start_vote(lv, PARKE_LIVE_KEY_IDENTITY);
    if (vote(lv, slot))
        return lv->id_reason;
    if (lv->s.scene_frames <= 0)
        return -1;
    /* in a row of frames with the face inside the picture: a new keyframe
     * is only worth taking of a whole face (foreman's background has
     * changed by 28-33 when his face comes back from its turn against the
     * picture's left edge, and its next 12 frames before the pan have none) */
    lv->scene_count = face_inside(lv, slot) && background_differs(lv, slot, th) ?
                      lv->scene_count + 1 : 0;
    return lv->scene_count >= lv->s.scene_frames ? PARKE_LIVE_KEY_SCENE : -1;
}

void parke_live_keyframe_free(ParkeLive *lv)
{
    parke_track_params_free(&lv->track);
    parke_photo_fit_free(&lv->pf);
    lv->have_key = 0;
}

/* The specific model's cranium towards the head's outline in the keyframe
 * (fit.h parke_fit_outline_ratio): a share of the measured ratio, at most
 * CRANIUM_MAX; without an outline (a face at the picture's top) it stays. */
static void size_cranium(ParkeLive *lv, const ParkePicture *pic)
{
    double ratio;
    if (!(lv->s.cranium > 0) ||
        parke_fit_outline_ratio(lv->pf.specific, &lv->pf.fit.pose, pic, &ratio) < 0)
        return;
    double k = fmin(1 + lv->s.cranium * (ratio - 1), CRANIUM_MAX);
    if (k > 1)   /* on an error the model stays as it was */
        (void)parke_fit_scale_cranium(lv->pf.specific, &lv->pf.fit.pose, k);
}

/* Fit the chosen frame and set every part up for it. */
static int build_keyframe(ParkeLive *lv, const LiveSlot *slot, const ParkeKeyframeScore *score,
                          int reason, char *err, size_t errlen)
{
    parke_live_keyframe_free(lv);
    char why[256];
    int ret = parke_photo_fit(lv->generic, slot->pic.w, slot->pic.h, slot->res.pts,
                              PARKE_FIT_INTERP_SPRING, lv->s.focal_q16 / 65536.0, &lv->pf, why,
                              sizeof(why));
    if (ret < 0)
        return 0;   /* not this face (too small, degenerate): no keyframe yet */
    size_cranium(lv, &slot->pic);
    if (lv->key_pic.w != slot->pic.w || lv->key_pic.h != slot->pic.h) {
        parke_picture_free(&lv->key_pic);
        parke_picture_free(&lv->render_pic);
        if ((ret = parke_picture_alloc(&lv->key_pic, slot->pic.w, slot->pic.h)) < 0 ||
            (ret = parke_picture_alloc(&lv->render_pic, slot->pic.w, slot->pic.h)) < 0)
            return ret;
    }
    parke_picture_copy(&lv->key_pic, &slot->pic);
    ParkeModel *m = lv->pf.specific;
    int eye_unit[2] = { parke_model_find_unit(m, "AU45L"), parke_model_find_unit(m, "AU45R") };
    double gap[2] = { 0, 0 };
    for (int e = 0; e < 2 && lv->s.fit_lids; e++)
        if ((gap[e] = parke_live_fit_lid(m, lv->generic, lv->pf.au, lv->pf.nau, eye_unit[e])) > 0)
            lv->pf.fit.unit[eye_unit[e]] = lv->pf.au[eye_unit[e]] / 4096.0;
    if ((ret = parke_refiner_set_keyframe(lv->refiner, m, &lv->key_pic, &lv->pf.pose, lv->pf.au,
                                          lv->pf.nau, lv->s.focal_q16)) < 0 ||
        (ret = parke_renderer_set_keyframe(lv->renderer, m, &lv->key_pic, &lv->pf.pose, lv->pf.au,
                                           lv->pf.nau, lv->s.focal_q16)) < 0 ||
        (ret = parke_track_params_new(&lv->track, m, &lv->s.track)) < 0 ||
        (ret = parke_track_params_set_eyes(lv->track, slot->res.raw, &lv->pf.fit)) < 0 ||
        (lv->s.body && (ret = parke_body_keyframe(&lv->body, &lv->key_pic)) < 0) ||
        (lv->s.body && lv->s.neck &&
         (ret = parke_neck_keyframe(&lv->neck, m, &lv->key_pic, &lv->pf.pose, lv->pf.au,
                                    lv->pf.nau, lv->s.focal_q16)) < 0) ||
        (lv->s.body && lv->s.knots &&
         (ret = parke_knot_keyframe(&lv->knot, m, &lv->key_pic, &lv->pf.pose, lv->pf.au,
                                    lv->pf.nau, lv->s.focal_q16, lv->s.knots)) < 0)) {
        snprintf(err, errlen, "keyframe setup failed: %s", parke_strerror(ret));
        return ret;
    }
    thumbnail(&lv->key_pic, lv->key_thumb);
    memcpy(lv->key_box, slot->res.fit_box, sizeof(lv->key_box));
    lv->key = (ParkeLiveKeyframe){ .index = slot->index, .reason = reason, .generic = lv->generic,
                                   .specific = m, .pic = &lv->key_pic, .pose = lv->pf.pose,
                                   .au = lv->pf.au, .nau = lv->pf.nau, .score = *score,
                                   .fit = lv->pf.fit,
                                   .eye_unit = { eye_unit[0], eye_unit[1] },
                                   .eye_gap = { gap[0], gap[1] } };
    lv->have_key = lv->key_pending = 1;
    lv->scene_count = 0;
    lv->id_left = 0;
    return 0;
}

int parke_live_select_keyframe(ParkeLive *lv, int reason, char *err, size_t errlen)
{
    ParkeKeyframeChoice ch;
    parke_keyframe_choice_reset(&ch);
    ParkeFitResult prev, fit;
    int have_prev = 0, done = 0, ret = 0;
    for (int i = 0; !done; i++) {
        if (i == lv->nbuf) {
            if (lv->nbuf == lv->cap || lv->eof)
                break;
            if ((ret = parke_live_read_slot(lv, err, errlen)) == PARKE_ERR_EOF) {
                lv->eof = 1;
                break;
            }
            if (ret < 0)
                return ret;
        }
        LiveSlot *s = &lv->slots[i];
        if (!s->res.found || generic_fit(lv, s->res.pts, have_prev ? &prev : NULL, &fit) < 0) {
            have_prev = 0;
            continue;
        }
        ParkeKeyframeScore sc;
        parke_keyframe_score(&lv->s.key, &s->pic, s->res.pts, &fit, &sc);
        done = parke_keyframe_choice_offer(&ch, &lv->s.key, i, &sc);
        prev = fit;
        have_prev = 1;
    }
    if (ch.best < 0)
        return 0;
    return build_keyframe(lv, &lv->slots[ch.best], &ch.best_score, reason, err, errlen);
}
