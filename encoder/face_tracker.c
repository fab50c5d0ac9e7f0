/*
 * Detect-once, fit-every-frame face tracker (see face_tracker.h for the loss
 * rules).  No allocation per frame except when the detector runs.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "face_tracker.h"

#define MAX_FACES 32

struct ParkeFaceTracker {
    ParkeFaceTrackerSettings s;
    const ParkeCascade *cascade;
    const ParkeShapePredictor *sp;
    ParkeLandmarkFilter *filter;
    int is_lbp;
    int tracking;
    float box[4];           /* implied box of the last frame's (raw) points */
    int since_verify, misses;
    int faces;
    unsigned frame;
    float follow;           /* running mean of ParkeFaceResult.follow */
    float last_follow;      /* the last measured one */
    unsigned shifts;        /* box-following measurements (their shift direction) */
    int idle;               /* frames since the last search while no face is tracked */
    float lost_size;        /* detection size of the face last lost, 0 before any loss */
    int searches;           /* searches since that loss */
};

void parke_face_tracker_default_settings(ParkeFaceTrackerSettings *s)
{
    parke_detect_default_settings(&s->detect);
    s->rebox = 1;
    s->rebox_drift = 0.04f;
    s->loss_drift = 0.25f;
    s->loss_follow = 0.6f;
    s->follow_skip = 0.3f;
    s->min_face = 20;
    s->verify_interval = 25;
    s->verify_misses = 4;
    s->search_interval = 2;
    s->search_scale = 0.7f;
    s->search_full = 4;
    s->filter = 1;
    parke_landmark_filter_default_settings(&s->filter_settings);
}

int parke_face_tracker_new(ParkeFaceTracker **out, const ParkeCascade *c,
                           const ParkeShapePredictor *sp, const ParkeFaceTrackerSettings *s)
{
    ParkeFaceTrackerSettings def;
    int ww, wh, ret;
    *out = NULL;
    if (!s)
        parke_face_tracker_default_settings(&def), s = &def;
    if (!c || !sp || s->rebox < 0 || s->rebox > 8 || !(s->rebox_drift > 0) ||
        !(s->loss_drift >= s->rebox_drift) || !(s->loss_follow >= 0) ||
        !(s->follow_skip >= 0) || !(s->min_face >= 1) ||
        s->verify_interval < 0 || s->verify_misses < 1 || s->search_interval < 1 ||
        !(s->search_scale >= 0 && s->search_scale <= 1) || s->search_full < 1)
        return PARKE_ERR(EINVAL);
    ParkeFaceTracker *t = calloc(1, sizeof(*t));
    if (!t)
        return PARKE_ERR(ENOMEM);
    t->s = *s;
    t->cascade = c;
    t->sp = sp;
    parke_cascade_window(c, &ww, &wh, &t->is_lbp);
    if (s->filter && (ret = parke_landmark_filter_new(&t->filter, &s->filter_settings))) {
        free(t);
        return ret;
    }
    *out = t;
    return 0;
}

void parke_face_tracker_free(ParkeFaceTracker **t)
{
    if (!t || !*t)
        return;
    parke_landmark_filter_free(&(*t)->filter);
    free(*t);
    *t = NULL;
}

void parke_face_tracker_reset(ParkeFaceTracker *t)
{
    t->tracking = 0;
    t->idle = 0;
    t->lost_size = 0; /* a new start looks for every size */
    if (t->filter)
        parke_landmark_filter_reset(t->filter);
}

static float drift(const float a[4], const float b[4])
{
    float sa = a[2] - a[0], sb = b[2] - b[0];
    float dx = fabsf((a[0] + a[2]) - (b[0] + b[2])) * 0.5f;
    float dy = fabsf((a[1] + a[3]) - (b[1] + b[3])) * 0.5f;
    float ds = fabsf(sa - sb);
    float m = dx > dy ? dx : dy;
    return (m > ds ? m : ds) / (sa > 1 ? sa : 1);
}

/* Full-frame detection and the first fit; res->found = 0 when there is no face. */
static int start(ParkeFaceTracker *t, const uint8_t *grey, int w, int h, ptrdiff_t stride,
                 ParkeFaceResult *res)
{
    ParkeRect faces[MAX_FACES];
    ParkeDetectSettings ds = t->s.detect;
    /* after a loss the face comes back at about its size (foreman's turn and pan):
     * most searches skip the small scales, which hold most of the windows */
    int coarse = (int)(t->s.search_scale * t->lost_size);
    if (t->searches++ % t->s.search_full && coarse > ds.min_size)
        ds.min_size = coarse;
    int n, ret = parke_cascade_detect(t->cascade, grey, w, h, stride, &ds, faces, MAX_FACES, &n);
    if (ret)
        return ret;
    res->detected = 1;
    res->faces = t->faces = n;
    t->tracking = 0;
    if (t->filter)
        parke_landmark_filter_reset(t->filter);
    if (n == 0)
        return 0;
    res->det = faces[0]; /* largest first */
    ret = parke_shape_predictor_fit_detection(t->sp, grey, w, h, stride, &faces[0], t->is_lbp,
                                              t->s.rebox, res->raw, res->fit_box);
    if (ret)
        return ret;
    t->tracking = 1;
    t->since_verify = t->misses = 0;
    t->follow = t->last_follow = 0;
    res->found = 1;
    return 0;
}

/* Box size / detection size: the a.6 box maps of the two cascades. */
static float box_map(const ParkeFaceTracker *t)
{
    return t->is_lbp ? 1.31f : 0.92f;
}

/* Is there a detection in a window around the tracked box? */
static int verify(ParkeFaceTracker *t, const uint8_t *grey, int w, int h, ptrdiff_t stride)
{
    float size = t->box[2] - t->box[0], map = box_map(t);
    int x0 = (int)floorf(t->box[0] - 0.5f * size), y0 = (int)floorf(t->box[1] - 0.5f * size);
    int x1 = (int)ceilf(t->box[2] + 0.5f * size), y1 = (int)ceilf(t->box[3] + 0.5f * size);
    x0 = x0 > 0 ? x0 : 0, y0 = y0 > 0 ? y0 : 0;
    x1 = x1 < w ? x1 : w, y1 = y1 < h ? y1 : h;
    if (x1 <= x0 || y1 <= y0)
        return 0;
    ParkeDetectSettings ds = t->s.detect;
    ds.min_size = (int)(0.6f * size / map);
    ds.max_size = (int)(1.6f * size / map) + 1;
    ParkeRect r[4];
    int n;
    if (parke_cascade_detect(t->cascade, grey + y0 * stride + x0, x1 - x0, y1 - y0, stride, &ds,
                             r, 4, &n))
        return 1; /* out of memory is not evidence against the face */
    return n > 0;
}

/*
 * How much of a box shift the fit follows: fit again from the box moved by
 * 10 % of its size (the direction turns every frame) and compare.  On a face
 * the trees pull the points back onto the features (small ratio); on
 * something else the points just move with the box (ratio near 1).
 */
static int follows_box(ParkeFaceTracker *t, const uint8_t *grey, int w, int h, ptrdiff_t stride,
                       const float box[4], float pts[PARKE_SHAPE_POINTS][2], float *ratio)
{
    float q[PARKE_SHAPE_POINTS][2], b[4];
    float d = 0.1f * (box[2] - box[0]);
    if (!(d >= 0.5f)) { /* a degenerate box: nothing to measure, count it as following */
        *ratio = 1;
        return 0;
    }
    float dx = (t->shifts & 1) ? d : -d, dy = (t->shifts & 2) ? d : -d;
    t->shifts++;
    b[0] = box[0] + dx, b[2] = box[2] + dx, b[1] = box[1] + dy, b[3] = box[3] + dy;
    int ret = parke_shape_predictor_fit(t->sp, grey, w, h, stride, b, q);
    if (ret)
        return ret;
    double e = 0;
    for (int i = 0; i < PARKE_SHAPE_POINTS; i++)
        e += (q[i][0] - pts[i][0]) * dx + (q[i][1] - pts[i][1]) * dy;
    *ratio = (float)(e / PARKE_SHAPE_POINTS / (2.0 * d * d));
    return 0;
}

/* One tracked frame: fit from the last implied box, re-box on fast motion. */
static int follow(ParkeFaceTracker *t, const uint8_t *grey, int w, int h, ptrdiff_t stride,
                  ParkeFaceResult *res)
{
    float box[4];
    memcpy(res->fit_box, t->box, sizeof(box));
    int ret = parke_shape_predictor_fit(t->sp, grey, w, h, stride, res->fit_box, res->raw);
    if (ret)
        return ret;
    parke_shape_implied_box(t->sp, res->raw, box);
    res->drift = drift(res->fit_box, box);
    if (res->drift > t->s.rebox_drift) {
        memcpy(res->fit_box, box, sizeof(box));
        if ((ret = parke_shape_predictor_fit(t->sp, grey, w, h, stride, res->fit_box, res->raw)))
            return ret;
        parke_shape_implied_box(t->sp, res->raw, box);
        res->drift = drift(res->fit_box, box);
    }
    /* a face that follows the box little is measured on every 2nd frame
     * only: one measurement of a non-face lifts the mean over follow_skip,
     * so a loss is seen at most one frame later */
    int skip = t->s.follow_skip > 0 && t->follow < t->s.follow_skip && (t->frame & 1);
    if (t->s.loss_follow > 0 && !skip) {
        if ((ret = follows_box(t, grey, w, h, stride, res->fit_box, res->raw, &res->follow)))
            return ret;
        t->follow = 0.5f * t->follow + 0.5f * res->follow;
        t->last_follow = res->follow;
    } else if (t->s.loss_follow > 0) {
        res->follow = t->last_follow;
    }
    float size = box[2] - box[0], cx = (box[0] + box[2]) / 2, cy = (box[1] + box[3]) / 2;
    int lost = res->drift > t->s.loss_drift ||
               (t->s.loss_follow > 0 && t->follow > t->s.loss_follow) ||
               !(size >= t->s.min_face) || size > 4.0f * (w > h ? w : h) ||
               !(cx >= 0 && cy >= 0 && cx < w && cy < h);
    if (!lost && t->s.verify_interval && ++t->since_verify >= t->s.verify_interval) {
        t->since_verify = 0;
        memcpy(t->box, box, sizeof(box));
        t->misses = verify(t, grey, w, h, stride) ? 0 : t->misses + 1;
        lost = t->misses >= t->s.verify_misses;
    }
    if (lost)
        return 1;
    res->found = 1;
    res->faces = t->faces;
    return 0;
}

int parke_face_tracker_process(ParkeFaceTracker *t, const uint8_t *grey, int w, int h,
                               ptrdiff_t stride, ParkeFaceResult *res)
{
    if (!t || !res || w < 1 || h < 1 || !grey || stride < w)
        return PARKE_ERR(EINVAL);
    memset(res, 0, sizeof(*res));
    res->faces = t->faces;
    t->frame++;
    int ret = 1;
    if (t->tracking && (ret = follow(t, grey, w, h, stride, res)) < 0)
        return ret;
    if (ret > 0) {
        int lost = t->tracking;
        if (lost) {
            t->lost_size = (t->box[2] - t->box[0]) / box_map(t);
            t->searches = 0;
        }
        memset(res, 0, sizeof(*res));
        res->lost = lost;
        res->faces = t->faces;
        /* searching: right away after a loss, then every search_interval frames */
        if (lost || t->idle++ % t->s.search_interval == 0) {
            if ((ret = start(t, grey, w, h, stride, res)))
                return ret;
            t->idle = 1;
        }
    }
    if (!res->found)
        return 0;
    parke_shape_implied_box(t->sp, res->raw, t->box);
    if (t->filter)
        parke_landmark_filter_apply(t->filter, (const float(*)[2])res->raw,
                                    res->fit_box[2] - res->fit_box[0], res->pts);
    else
        memcpy(res->pts, res->raw, sizeof(res->pts));
    return 0;
}

void parke_face_grey_from_luma(const uint8_t *y, ptrdiff_t ystride, int w, int h, uint8_t *grey,
                               ptrdiff_t gstride)
{
    uint8_t lut[256];
    for (int v = 0; v < 256; v++) {
        int g = (int)lrint((v - 16) * 255.0 / 219.0);
        lut[v] = (uint8_t)(g < 0 ? 0 : g > 255 ? 255 : g);
    }
    for (int r = 0; r < h; r++)
        for (int x = 0; x < w; x++)
            grey[r * gstride + x] = lut[y[r * ystride + x]];
}
