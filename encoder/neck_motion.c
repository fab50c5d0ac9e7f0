/*
 * Neck-base offset estimation (neck_motion.h).  Measured with an oracle (the
 * best offset per frame on a ±12 px grid against the source, collar helper's
 * session 5, docs/live-encoder.md "Below the chin"): franck 60 s 26.97 ->
 * 27.31 dB, the same offsets smoothed over 1 s 27.28; so a slow offset found
 * every few frames carries the gain.
 */
#include <stdlib.h>
#include <string.h>

#include "neck_motion.h"
#include "tracker_render.h"
#include "render_region.h"

#define LIMIT 24       /* pixels: the search's reach */
#define ITERS 3        /* moves per axis and search */
#define SMOOTH 0.3     /* weight of the search's result in the output, per face frame */

int parke_neck_keyframe(ParkeNeckTracker *t, const ParkeModel *m, const ParkePicture *key,
                        const ParkePose *key_pose, const int32_t *key_au, int nau, int32_t focal)
{
    t->raw[0] = t->raw[1] = t->out[0] = t->out[1] = 0;
    t->use = 0;
    t->n = 0;
    return parke_tracker_render_keyframe(&t->r, &t->pic, m, key, key_pose, key_au, nau, focal);
}

void parke_neck_free(ParkeNeckTracker *t)
{
    parke_tracker_render_free(&t->r, &t->pic);
    memset(t, 0, sizeof(*t));
}

typedef struct Probe {
    ParkeNeckTracker *t;
    const ParkePicture *pic;
    const ParkePose *pose;
    const int32_t *au;
    int nau;
    const int *box;
} Probe;

/* Luma SAD inside the box of the head drawn with neck offset o (pixels):
 * the search's cost, the head pass alone (a quarter of a whole frame's). */
static int64_t band_sad(const Probe *p, const int o[2])
{
    ParkeNeckTracker *t = p->t;
    int32_t q[2] = { o[0] * 65536, o[1] * 65536 };
    if (parke_renderer_set_neck(t->r, q) < 0 ||
        parke_renderer_draw_luma_box(t->r, p->pose, p->au, p->nau, p->box, &t->pic) < 0)
        return INT64_MAX;
    t->renders++;
    int64_t sad = 0;
    for (int y = p->box[1]; y < p->box[3]; y++) {
        const uint8_t *a = t->pic.data[0] + y * t->pic.stride[0];
        const uint8_t *b = p->pic->data[0] + y * p->pic->stride[0];
        for (int x = p->box[0]; x < p->box[2]; x++)
            sad += abs(a[x] - b[x]);
    }
    return sad;
}

/* Luma SSE of the whole frame drawn with offset o, the warp included: the
 * band's SAD of the head alone liked offsets that cost webcam_talking
 * 0.14 dB and grid_lbax4n 0.09 dB (the warp around the neck moves too). */
static int64_t frame_sse(const Probe *p, const int o[2])
{
    ParkeNeckTracker *t = p->t;
    int32_t q[2] = { o[0] * 65536, o[1] * 65536 };
    if (parke_renderer_set_neck(t->r, q) < 0 ||
        parke_renderer_draw(t->r, p->pose, p->au, p->nau, &t->pic) < 0)
        return INT64_MAX;
    t->renders++;
    int64_t sse = 0;
    for (int y = 0; y < t->pic.h; y++) {
        const uint8_t *a = t->pic.data[0] + y * t->pic.stride[0];
        const uint8_t *b = p->pic->data[0] + y * p->pic->stride[0];
        for (int x = 0; x < t->pic.w; x++)
            sse += (a[x] - b[x]) * (a[x] - b[x]);
    }
    return sse;
}

/* Coordinate descent in 1 px steps from the last result.  (Steps of 2 px
 * first: franck 60 s +0.02 dB for twice the renders.) */
static void search(const Probe *p, int m[2])
{
    int64_t best = band_sad(p, m);
    for (int it = 0, moved = 1; moved && it < ITERS; it++) {
        moved = 0;
        for (int c = 0; c < 2; c++)
            for (int sgn = -1; sgn <= 1; sgn += 2) {
                int n[2] = { m[0], m[1] };
                n[c] += sgn;
                if (n[c] < -LIMIT || n[c] > LIMIT)
                    continue;
                int64_t v = band_sad(p, n);
                if (v < best) {
                    best = v;
                    m[0] = n[0], m[1] = n[1];
                    moved = 1;
                    break;      /* this axis moved: on to the other */
                }
            }
    }
}

void parke_neck_estimate(ParkeNeckTracker *t, const ParkePicture *pic, const ParkePose *pose,
                         const int32_t *au, int nau, const int32_t body[3], const int box[4],
                         int every, int32_t neck[2])
{
    neck[0] = neck[1] = 0;
    t->renders = 0;
    if (!t->r || pic->w != t->pic.w || pic->h != t->pic.h)
        return;
    int b[4] = { box[0] < 0 ? 0 : box[0], box[1] < 0 ? 0 : box[1],
                 box[2] > pic->w ? pic->w : box[2], box[3] > pic->h ? pic->h : box[3] };
    if (b[0] < b[2] && b[1] < b[3] && (every < 2 || t->n % every == 0) &&
        parke_renderer_set_body(t->r, body) == 0) {
        Probe p = { t, pic, pose, au, nau, b };
        search(&p, t->raw);
        /* the offset goes out only when the whole frame is better for it */
        static const int zero[2] = { 0, 0 };
        t->use = (t->raw[0] || t->raw[1]) && frame_sse(&p, t->raw) < frame_sse(&p, zero);
    }
    t->n++;
    for (int c = 0; c < 2; c++) {
        t->out[c] += SMOOTH * ((t->use ? t->raw[c] : 0) - t->out[c]);
        neck[c] = (int32_t)(t->out[c] * 65536);
    }
}
