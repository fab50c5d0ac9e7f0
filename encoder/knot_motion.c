/*
 * Body knot estimation (knot_motion.h).  Measured with an oracle (the best
 * offsets per frame by coordinate descent on renders, docs/live-encoder.md
 * "Body knots"): 5 knots take franck 60 s +0.64 dB, akiyo +0.48, grid_bbaf2n
 * +0.50 over the default stream's rigid body and neck offset.
 */
#include <stdlib.h>
#include <string.h>

#include "knot_motion.h"
#include "tracker_render.h"

#define LIMIT 32       /* pixels: a knot's reach */
#define REACH 4        /* pixels: the block match's reach per search */

int parke_knot_keyframe(ParkeKnotTracker *t, const ParkeModel *m, const ParkePicture *key,
                        const ParkePose *key_pose, const int32_t *key_au, int nau, int32_t focal,
                        int k)
{
    if (k < 2 || k > PARKE_MAX_KNOTS)
        return PARKE_ERR(EINVAL);
    t->k = k;
    memset(t->raw, 0, sizeof(t->raw));
    t->use = 0;
    t->n = 0;
    return parke_tracker_render_keyframe(&t->r, &t->pic, m, key, key_pose, key_au, nau, focal);
}

void parke_knot_free(ParkeKnotTracker *t)
{
    parke_tracker_render_free(&t->r, &t->pic);
    memset(t, 0, sizeof(*t));
}

/* Luma SSE of the whole frame drawn with knot offsets o (pixels) against pic;
 * t->pic holds the drawing. */
static int64_t frame_sse(ParkeKnotTracker *t, const ParkePicture *pic, const ParkePose *pose,
                         const int32_t *au, int nau, const int *o)
{
    int32_t q[2 * PARKE_MAX_KNOTS];
    for (int i = 0; i < 2 * t->k; i++)
        q[i] = o[i] * 65536;
    if (parke_renderer_set_knots(t->r, t->k, q) < 0 ||
        parke_renderer_draw(t->r, pose, au, nau, &t->pic) < 0)
        return INT64_MAX;
    t->renders++;
    int64_t sse = 0;
    for (int y = 0; y < pic->h; y++) {
        const uint8_t *a = t->pic.data[0] + y * t->pic.stride[0];
        const uint8_t *b = pic->data[0] + y * pic->stride[0];
        for (int x = 0; x < pic->w; x++)
            sse += (a[x] - b[x]) * (a[x] - b[x]);
    }
    return sse;
}

/* SAD of the drawing's box b against pic shifted by (u, v), every 2nd row
 * and column. */
static int64_t shifted_sad(const ParkePicture *drawn, const ParkePicture *pic, const int b[4],
                           int u, int v)
{
    int64_t sad = 0;
    for (int y = b[1]; y < b[3]; y += 2) {
        const uint8_t *a = drawn->data[0] + y * drawn->stride[0];
        const uint8_t *s = pic->data[0] + (y + v) * pic->stride[0] + u;
        for (int x = b[0]; x < b[2]; x += 2)
            sad += abs(a[x] - s[x]);
    }
    return sad;
}

/* The shift (within ±REACH) that matches the drawing's box to pic best; 0
 * unless it is better than no shift by 2 %: flat background and blur match
 * anything. */
static void match_box(const ParkePicture *drawn, const ParkePicture *pic, const int b[4], int m[2])
{
    int64_t zero = shifted_sad(drawn, pic, b, 0, 0), best = zero;
    m[0] = m[1] = 0;
    for (int v = -REACH; v <= REACH; v++)
        for (int u = -REACH; u <= REACH; u++) {
            int64_t s = u || v ? shifted_sad(drawn, pic, b, u, v) : zero;
            if (s < best) {
                best = s;
                m[0] = u, m[1] = v;
            }
        }
    if (best * 50 > zero * 49)
        m[0] = m[1] = 0;
}

/* One search: each knot moved by the block match of the band around its
 * column in the frame drawn with the last offsets. */
static void search(ParkeKnotTracker *t, const ParkePicture *pic, const ParkePose *pose,
                   const int32_t *au, int nau, int y0)
{
    int w = pic->w, h = pic->h, k = t->k, old[2 * PARKE_MAX_KNOTS];
    memcpy(old, t->raw, sizeof(old));
    int64_t last = frame_sse(t, pic, pose, au, nau, t->raw);
    if (last == INT64_MAX)
        return;
    for (int j = 0; j < k; j++) {
        int cx = j * w / (k - 1), hw = w / (2 * (k - 1));
        int b[4] = { cx - hw, y0, cx + hw, h - REACH };
        if (b[0] < REACH)
            b[0] = REACH;
        if (b[2] > w - REACH)
            b[2] = w - REACH;
        if (b[1] < REACH)
            b[1] = REACH;
        if (b[0] >= b[2] || b[1] >= b[3])
            continue;
        int m[2];
        match_box(&t->pic, pic, b, m);
        for (int c = 0; c < 2; c++) {
            int v = t->raw[2 * j + c] + m[c];
            t->raw[2 * j + c] = v < -LIMIT ? -LIMIT : v > LIMIT ? LIMIT : v;
        }
    }
    static const int zero[2 * PARKE_MAX_KNOTS];
    int64_t now = memcmp(old, t->raw, sizeof(old)) ? frame_sse(t, pic, pose, au, nau, t->raw) : last;
    if (now > last) {
        memcpy(t->raw, old, sizeof(old));   /* the block match made it worse */
        now = last;
    }
    if (!memcmp(t->raw, zero, sizeof(zero)))
        t->use = 0;
    else   /* the last drawing was without knots when old is all 0 */
        t->use = now < (memcmp(old, zero, sizeof(zero)) ? frame_sse(t, pic, pose, au, nau, zero) : last);
}

void parke_knot_estimate(ParkeKnotTracker *t, const ParkePicture *pic, const ParkePose *pose,
                         const int32_t *au, int nau, const int32_t body[3], const int32_t neck[2],
                         int y0, int every, int32_t *knot)
{
    t->renders = 0;
    memset(knot, 0, 2 * (size_t)(t->k > 0 ? t->k : 0) * sizeof(*knot));
    if (!t->r || pic->w != t->pic.w || pic->h != t->pic.h)
        return;
    if ((every < 2 || t->n % every == 0) && parke_renderer_set_body(t->r, body) == 0 &&
        parke_renderer_set_neck(t->r, neck) == 0)
        search(t, pic, pose, au, nau, y0 < 0 ? 0 : y0);
    t->n++;
    /* Not filtered: the offsets change only every every-th frame, and the
     * decoder's interpolation of skipped frames smooths the steps (an
     * exponential filter, weight 0.3 per face frame, cost franck 60 s 36
     * bytes more for 0.02 dB less). */
    for (int i = 0; i < 2 * t->k; i++)
        knot[i] = t->use ? t->raw[i] * 65536 : 0;
}
