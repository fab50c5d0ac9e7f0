#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "live_internal.h"
#include "project.h"
#include "render_region.h"
#include "shade_fit.h"

/* CPU time of this thread: the stages run on it alone, and on a loaded
 * machine wall time measures the other processes too. */
static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

void parke_live_default_settings(ParkeLiveSettings *s)
{
    memset(s, 0, sizeof(*s));
    parke_face_tracker_default_settings(&s->tracker);
    parke_keyframe_default_settings(&s->key);
    parke_track_default_settings(&s->track);
    parke_refine_default_settings(&s->refine);
    s->refine_every = 1;
    s->refine_region = 1.15;
    s->eye_choice = 1;
    s->body = 1;
    s->shade = 1;   /* +0.23 dB on franck; §8.6 fades it at the silhouette */
    s->neck = 1;
    s->neck_every = 10;
    s->knots = 5;
    s->knot_every = 1;
    s->fit_lids = 1;
    s->cranium = 0.75;
    s->eye_stay = 0.1;
    s->identity_check = 1;
    s->scene_diff = 28;
    s->scene_frames = 5;
    s->cut_diff = 12;
    s->haar_fallback = 25;
}

static int open_parts(ParkeLive *lv, const char *path, const char *rate, char *err, size_t errlen)
{
    int ret;
    lv->haar_on = lv->s.haar;
    if ((ret = parke_face_cascade_open(&lv->cascade, lv->s.cascade_path, lv->s.haar, err,
                                       errlen)) < 0 ||
        (ret = parke_face_landmarks_open(&lv->sp, lv->s.landmarks_path, err, errlen)) < 0 ||
        (ret = lv->s.camera ? parke_media_open_camera(&lv->media, path, lv->s.camera_w,
                                                      lv->s.camera_h, rate, err, errlen)
                            : parke_media_open(&lv->media, path, rate, err, errlen)) < 0)
        return ret;
    const ParkeMediaInfo *mi = parke_media_info(lv->media);
    double fps = (double)mi->rate_num / mi->rate_den;
    lv->s.tracker.filter_settings.rate = fps;
    lv->s.track.rate = fps;
    lv->s.track.fit.focal = lv->s.focal_q16 / 65536.0;
    lv->cap = lv->s.key.window + 1;
    size_t px = (size_t)mi->w * mi->h;
    lv->grey = malloc(px);
    lv->mask = malloc(px);
    lv->cover = malloc(px);
    lv->slots = calloc((size_t)lv->cap, sizeof(*lv->slots));
    if (!lv->grey || !lv->mask || !lv->cover || !lv->slots) {
        snprintf(err, errlen, "out of memory");
        return PARKE_ERR(ENOMEM);
    }
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    rs.draw_warp = 0;
    if ((ret = parke_face_tracker_new(&lv->tracker, lv->cascade, lv->sp, &lv->s.tracker)) < 0 ||
        (ret = parke_refiner_new(&lv->refiner, &lv->s.refine)) < 0 ||
        (ret = parke_renderer_create(&rs, &lv->renderer)) < 0)
        snprintf(err, errlen, "bad analysis settings: %s", parke_strerror(ret));
    return ret;
}

int parke_live_open(ParkeLive **out, const char *path, const char *rate,
                    const ParkeLiveSettings *s, char *err, size_t errlen)
{
    *out = NULL;
    if (!path || (s && (s->key.window < 1 || s->key.window > PARKE_KEYFRAME_MAX_WINDOW || s->refine_every < 0))) {
        snprintf(err, errlen, "bad arguments");
        return PARKE_ERR(EINVAL);
    }
    ParkeLive *lv = calloc(1, sizeof(*lv));
    if (!lv) {
        snprintf(err, errlen, "out of memory");
        return PARKE_ERR(ENOMEM);
    }
    if (s)
        lv->s = *s;
    else
        parke_live_default_settings(&lv->s);
    lv->generic = lv->s.generic ? lv->s.generic : parke_model_builtin();
    int ret = lv->generic ? open_parts(lv, path, rate, err, errlen) : PARKE_ERR_DATA;
    if (!lv->generic)
        snprintf(err, errlen, "the built-in head model does not load");
    if (ret < 0) {
        parke_live_close(&lv);
        return ret;
    }
    *out = lv;
    return 0;
}

void parke_live_close(ParkeLive **plv)
{
    ParkeLive *lv = *plv;
    if (!lv)
        return;
    parke_live_keyframe_free(lv);
    parke_body_free(&lv->body);
    parke_neck_free(&lv->neck);
    parke_knot_free(&lv->knot);
    parke_refiner_free(&lv->refiner);
    parke_renderer_free(&lv->renderer);
    parke_face_tracker_free(&lv->tracker);
    parke_shape_predictor_free(&lv->sp);
    parke_cascade_free(&lv->cascade);
    parke_media_close(&lv->media);
    for (int i = 0; lv->slots && i < lv->cap; i++)
        parke_picture_free(&lv->slots[i].pic);
    free(lv->slots);
    free(lv->grey);
    free(lv->mask);
    free(lv->cover);
    parke_picture_free(&lv->key_pic);
    parke_picture_free(&lv->render_pic);
    free(lv);
    *plv = NULL;
}

const ParkeMediaInfo *parke_live_info(const ParkeLive *lv)
{
    return parke_media_info(lv->media);
}

const ParkeLiveKeyframe *parke_live_keyframe(const ParkeLive *lv)
{
    return lv->have_key ? &lv->key : NULL;
}

int64_t parke_live_frames_read(const ParkeLive *lv)
{
    return lv->frames_read;
}

/* The default LBP cascade found nothing for a while: try the Haar one. */
static int haar_fallback(ParkeLive *lv, char *err, size_t errlen)
{
    ParkeCascade *c;
    int ret = parke_face_cascade_open(&c, NULL, 1, err, errlen);
    if (ret < 0)
        return ret;
    parke_face_tracker_free(&lv->tracker);
    parke_cascade_free(&lv->cascade);
    lv->cascade = c;
    lv->haar_on = 1;
    return parke_face_tracker_new(&lv->tracker, lv->cascade, lv->sp, &lv->s.tracker);
}

int parke_live_read_slot(ParkeLive *lv, char *err, size_t errlen)
{
    const ParkePicture *pic;
    int ret = parke_media_read(lv->media, &pic, err, errlen);
    if (ret < 0)
        return ret;
    const ParkeMediaInfo *mi = parke_media_info(lv->media);
    if (pic->w != mi->w || pic->h != mi->h) {
        snprintf(err, errlen, "frame %lld changes size", (long long)lv->frames_read);
        return PARKE_ERR_UNSUPPORTED;
    }
    if (!lv->ever_found && !lv->haar_on && !lv->s.cascade_path && lv->s.haar_fallback > 0 &&
        lv->frames_read == lv->s.haar_fallback && (ret = haar_fallback(lv, err, errlen)) < 0)
        return ret;
    LiveSlot *s = &lv->slots[lv->nbuf];
    if (!s->pic.data[0] && (ret = parke_picture_alloc(&s->pic, pic->w, pic->h)) < 0)
        return ret;
    parke_picture_copy(&s->pic, pic);
    s->index = lv->frames_read++;
    double t0 = now();
    parke_face_grey_from_luma(pic->data[0], pic->stride[0], pic->w, pic->h, lv->grey, pic->w);
    ret = parke_face_tracker_process(lv->tracker, lv->grey, pic->w, pic->h, pic->w, &s->res);
    s->t_track = now() - t0;
    if (ret < 0) {
        snprintf(err, errlen, "face tracker: %s", parke_strerror(ret));
        return ret;
    }
    lv->ever_found |= s->res.found;
    lv->nbuf++;
    return 0;
}

static void pose_delta(const ParkePose *a, const ParkePose *b, ParkePose *d)
{
    d->yaw = a->yaw - b->yaw;
    d->pitch = a->pitch - b->pitch;
    d->roll = a->roll - b->roll;
    d->tx = a->tx - b->tx;
    d->ty = a->ty - b->ty;
    d->scale = a->scale - b->scale;
}

static int32_t add_clamped(int32_t v, int32_t d, int32_t lo, int32_t hi)
{
    int64_t s = (int64_t)v + d;
    return (int32_t)(s < lo ? lo : s > hi ? hi : s);
}

/* Frames between refinements keep the last refinement's pose correction, so
 * that the picture does not jump between refined and plain frames. */
static void add_correction(ParkePose *p, const ParkePose *c)
{
    p->yaw = add_clamped(p->yaw, c->yaw, -16384, 16384);
    p->pitch = add_clamped(p->pitch, c->pitch, -16384, 16384);
    p->roll = add_clamped(p->roll, c->roll, -16384, 16384);
    p->tx = add_clamped(p->tx, c->tx, INT32_MIN, INT32_MAX);
    p->ty = add_clamped(p->ty, c->ty, INT32_MIN, INT32_MAX);
    p->scale = add_clamped(p->scale, c->scale, 1, INT32_MAX);
}

/* AU45L/R: the EAR's (in f->au) or the plain fit's, by the rendering. */
static void choose_eyes(ParkeLive *lv, const LiveSlot *s, const ParkeFitResult *plain,
                        ParkeLiveFrame *f)
{
    const ParkeModel *m = lv->pf.specific;
    const int *unit = lv->key.eye_unit;
    int32_t alt[2] = { 0, 0 };
    for (int e = 0; e < 2; e++)
        if (unit[e] >= 0) {
            const ParkeUnit *u = &m->units[unit[e]];
            double q = round(plain->unit[unit[e]] * 4096);
            alt[e] = (int32_t)(q < u->min ? u->min : q > u->max ? u->max : q);
        }
    /* on a renderer error the EAR's stay */
    (void)parke_live_choose_eyes(lv->renderer, &s->pic, &lv->render_pic, s->res.pts, &f->pose,
                                 f->au, f->nau, unit, alt, lv->face_prev ? lv->eye_prev : NULL,
                                 lv->s.eye_stay);
    for (int e = 0; e < 2; e++)
        lv->eye_prev[e] = unit[e] >= 0 ? f->au[unit[e]] : 0;
}

/* Do the lids move by LID_MOVE or more since the last face frame?  Such a
 * frame is refined even when its caller does not code it (refine_next 0):
 * the encoder codes a blink's frames out of turn (live_encode.c lid_jump). */
static int lids_moving(ParkeLive *lv, const ParkeLiveFrame *f)
{
    int moving = 0;
    for (int e = 0; e < 2; e++) {
        int u = lv->key.eye_unit[e];
        int32_t v = u >= 0 ? f->au[u] : 0;
        moving |= lv->face_prev && abs(v - lv->lid_prev[e]) >= LID_MOVE;
        lv->lid_prev[e] = v;
    }
    return moving;
}

/* Pose and AUs of a face frame: landmark fit, then (every refine_every-th
 * face frame) analysis by synthesis.  Returns 0, or 1 when the fit failed
 * (the frame is then treated as faceless). */
static int analyse(ParkeLive *lv, const LiveSlot *s, ParkeLiveFrame *f)
{
    double t0 = now();
    ParkeFitResult fit, plain;
    const ParkeModel *m = lv->pf.specific;
    if (parke_track_params_frame(lv->track, s->res.pts, s->res.raw, &plain, &fit) < 0 ||
        parke_fit_to_fixed(m, &fit, &f->pose, f->au, lv->pf.nau) < 0)
        return 1;
    f->nau = lv->pf.nau;
    f->fit_rms_px = fit.rms_px;
    f->pose_lm = f->pose;
    /* before the refinement, which draws the eyes as chosen */
    if (lv->s.eye_choice && lv->s.track.eyes_ear)
        choose_eyes(lv, s, &plain, f);
    int lids = lids_moving(lv, f);
    memcpy(f->au_lm, f->au, sizeof(f->au));
    double t1 = now();
    f->t_fit = t1 - t0;
    if (lv->s.refine_every > 0 && lv->face_frames % lv->s.refine_every == 0 &&
        (!lv->no_refine_next || lids)) {
        parke_face_region_mask(s->res.pts, lv->s.refine_region, s->pic.w, s->pic.h, lv->mask, NULL);
        if (!lv->s.refine_mouth)
            parke_face_region_cut_mouth(s->res.pts, 1.3, s->pic.w, s->pic.h, lv->mask);
        f->refined = parke_refiner_run(lv->refiner, &s->pic, lv->mask, &f->pose, f->au, f->nau,
                                       &f->refine) == 0;
        f->t_refine = now() - t1;
        if (f->refined)
            pose_delta(&f->pose, &f->pose_lm, &lv->corr);
        lv->have_corr = f->refined;
    } else if (lv->have_corr) {
        add_correction(&f->pose, &lv->corr);
    }
    lv->face_frames++;
    return 0;
}

#define KNOT_EVERY 5   /* face frames between knot searches when no caller says what it codes */

/* The body motion against the keyframe: the shoulders, below the nose tip
 * and beside the landmarks' box grown by a tenth (body_motion.h). */
static void estimate_body(ParkeLive *lv, ParkeLiveFrame *f)
{
    double t0 = now();
    float lb[4];
    parke_landmark_bounds(f->lm, lb);
    float g = 0.1f * (lb[2] - lb[0]);
    int box[5] = { (int)(lb[0] - g), (int)lb[1], (int)(lb[2] + g), (int)lb[3], (int)f->lm[30][1] };
    parke_body_estimate(&lv->body, f->pic, box, f->body);
    if (lv->s.neck) {
        /* the band below the chin, a quarter of the face's width wider on each side */
        float fh = f->lm[8][1] - lb[1], gw = 0.25f * (lb[2] - lb[0]);
        int band[4] = { (int)(lb[0] - gw), (int)(f->lm[8][1] - 0.15f * fh), (int)(lb[2] + gw),
                        f->pic->h };
        parke_neck_estimate(&lv->neck, f->pic, &f->pose, f->au, f->nau, f->body, band,
                            lv->s.neck_every, f->neck);
    }
    if (lv->s.knots) {
        /* on the frames the encoder codes (its knots are sent fresh; the
         * decoder interpolates the others), at least knot_every apart; every
         * KNOT_EVERY-th face frame when the caller does not say */
        int64_t since = lv->knot.since;
        int search = lv->refine_told ? !lv->no_refine_next && since >= lv->s.knot_every
                                     : since >= KNOT_EVERY;
        parke_knot_estimate(&lv->knot, f->pic, &f->pose, f->au, f->nau, f->body, f->neck,
                            (int)f->lm[8][1], search, f->knot);   /* the band from the chin down */
    }
    f->t_body = now() - t0;
}

/* The head's shading of the frame as the analysis renderer draws it (no
 * shading), on every SHADE_EVERY-th face frame (the
 * others keep it); each estimate moves the running one by SHADE_ALPHA (a
 * time constant of about half a second at 25 frames/s: the light changes
 * slowly, and a steady shading costs no bits). */
#define SHADE_EVERY 3
#define SHADE_ALPHA (1.0 / 4)
static void estimate_shade(ParkeLive *lv, const LiveSlot *s, ParkeLiveFrame *f)
{
    double t0 = now(), e[4];
    if (lv->have_shade && lv->face_frames % SHADE_EVERY) {
        memcpy(f->shade, lv->shade_q, sizeof(f->shade));
        f->t_shade = now() - t0;
        return;
    }
    /* the head's bounds, not the whole picture (a fifth of it on GRID): the
     * fit sees only the head's pixels, and from a multiple of 8 its 8 x 8
     * blocks are the whole picture's; the bounds' uncovered outer ring keeps
     * the fade's distances, so the result is the same */
    int box[4] = { 0, 0, 0, 0 };
    int cx = (int)(f->pose.tx >> 16), cy = (int)(f->pose.ty >> 16);
    int ret = parke_renderer_head_bounds(lv->renderer, &f->pose, f->au, f->nau, box);
    box[0] &= ~7;
    box[1] &= ~7;
    if (ret < 0 ||
        parke_renderer_draw_luma_box(lv->renderer, &f->pose, f->au, f->nau, box,
                                     &lv->render_pic) < 0 ||
        parke_renderer_box_mask(lv->renderer, box, lv->cover, s->pic.w) < 0 ||
        parke_shade_fit(&s->pic, &lv->render_pic, lv->cover, s->pic.w, box, cx, cy, e))
        memcpy(e, lv->shade, sizeof(e));   /* keep the last */
    for (int i = 0; i < 4; i++)
        lv->shade[i] = lv->have_shade ? lv->shade[i] + SHADE_ALPHA * (e[i] - lv->shade[i]) : e[i];
    lv->have_shade = 1;
    static const double unit[4] = { 65536, 65536, 65536, 16 };
    static const int32_t max[4] = { PARKE_SHADE_MAX_GAIN, PARKE_SHADE_MAX_SLOPE,
                                    PARKE_SHADE_MAX_SLOPE, PARKE_SHADE_MAX_OFFSET };
    for (int i = 0; i < 4; i++) {
        double v = round(lv->shade[i] * unit[i]);
        f->shade[i] = (int32_t)(v < -max[i] ? -max[i] : v > max[i] ? max[i] : v);
    }
    memcpy(lv->shade_q, f->shade, sizeof(lv->shade_q));
    f->t_shade = now() - t0;
}

static void emit(ParkeLive *lv, const LiveSlot *s, ParkeLiveFrame *f)
{
    memset(f, 0, sizeof(*f));
    f->index = s->index;
    f->pic = &s->pic;
    f->t_track = s->t_track;
    memcpy(f->lm, s->res.pts, sizeof(f->lm));
    if (lv->key_pending) {
        f->flags |= PARKE_LIVE_KEYFRAME;
        lv->key_pending = 0;
        lv->face_prev = 0;
        lv->have_corr = 0;
        lv->have_shade = 0;
        parke_track_params_reset(lv->track);
    }
    int face = lv->have_key && s->res.found && analyse(lv, s, f) == 0;
    if (face) {
        f->flags |= PARKE_LIVE_FACE;
        if (lv->s.body)
            estimate_body(lv, f);
        if (lv->s.shade)
            estimate_shade(lv, s, f);
        if (!lv->face_prev && lv->ever_face && !(f->flags & PARKE_LIVE_KEYFRAME))
            f->flags |= PARKE_LIVE_FOUND;
        lv->ever_face = 1;
    } else {
        if (lv->face_prev)
            f->flags |= PARKE_LIVE_LOST;
        if (lv->track)
            parke_track_params_reset(lv->track);
        lv->have_corr = 0;
        lv->have_shade = 0;
    }
    lv->face_prev = face;
    lv->no_refine_next = 0;
}

/* Does the frame just read (slot 0) start a keyframe choice, and why? */
static int needs_keyframe(ParkeLive *lv, const LiveSlot *s)
{
    if (!s->res.found)
        return -1;
    if (!lv->have_key)
        return PARKE_LIVE_KEY_START;
    return parke_live_keyframe_reason(lv, s);
}

void parke_live_refine_next(ParkeLive *lv, int refine)
{
    lv->refine_told = 1;
    lv->no_refine_next = !refine;
}

int parke_live_next(ParkeLive *lv, ParkeLiveFrame *f, char *err, size_t errlen)
{
    if (lv->pos < lv->nbuf) {
        emit(lv, &lv->slots[lv->pos++], f);
        return 0;
    }
    lv->pos = lv->nbuf = 0;
    if (lv->eof)
        return PARKE_ERR_EOF;
    int ret = parke_live_read_slot(lv, err, errlen);
    if (ret == PARKE_ERR_EOF)
        lv->eof = 1;
    if (ret < 0)
        return ret;
    int reason = needs_keyframe(lv, &lv->slots[0]);
    if (reason >= 0 && (ret = parke_live_select_keyframe(lv, reason, err, errlen)) < 0)
        return ret;
    emit(lv, &lv->slots[lv->pos++], f);
    return 0;
}
