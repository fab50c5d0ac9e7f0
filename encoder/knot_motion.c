/*
 * Body knot estimation (knot_motion.h).  Measured with an oracle (the best
 * offsets per frame by coordinate descent on renders, docs/live-encoder.md
 * "Body knots"): 5 knots take franck 60 s +0.64 dB, akiyo +0.48, grid_bbaf2n
 * +0.50 over the default stream's rigid body and neck offset.
 */
#include <string.h>

#include "knot_motion.h"
#include "render_region.h"
#include "tracker_render.h"

#define LIMIT 40       /* pixels: a knot's reach */
#define STEP 4         /* pixels: the descent's first step (then 2, 1) */
#define ITERS 3        /* rounds over the knots per step */
#define GAIN 0.01      /* a move must cut its knot's cost by this much */
#define LAMBDA 0.1     /* smoothness weight per pixel of box, SSE per px² */

int parke_knot_keyframe(ParkeKnotTracker *t, const ParkeModel *m, const ParkePicture *key,
                        const ParkePose *key_pose, const int32_t *key_au, int nau, int32_t focal,
                        int k)
{
    if (k < 2 || k > PARKE_MAX_KNOTS)
        return PARKE_ERR(EINVAL);
    t->k = k;
    memset(t->raw, 0, sizeof(t->raw));
    t->use = 0;
    t->since = INT32_MAX;
    return parke_tracker_render_keyframe(&t->r, &t->pic, m, key, key_pose, key_au, nau, focal);
}

void parke_knot_free(ParkeKnotTracker *t)
{
    parke_tracker_render_free(&t->r, &t->pic);
    memset(t, 0, sizeof(*t));
}

typedef struct Probe {
    ParkeKnotTracker *t;
    const ParkePicture *pic;
    const ParkePose *pose;
    const int32_t *au;
    int nau;
    int box[PARKE_MAX_KNOTS][4];   /* knot j's region: from knot j - 1 to j + 1, the band */
    int64_t lambda;                /* the smoothness weight, SSE per px² */
} Probe;

/* Luma SSE inside box b of the frame drawn with offsets o (pixels), the warp
 * included and the rest of the picture not drawn: a knot's box costs a
 * fifth of a whole frame's draw. */
static int64_t box_sse(const Probe *p, const int *o, const int *b)
{
    ParkeKnotTracker *t = p->t;
    int32_t q[2 * PARKE_MAX_KNOTS];
    for (int i = 0; i < 2 * t->k; i++)
        q[i] = o[i] * 65536;
    if (parke_renderer_set_knots(t->r, t->k, q) < 0 ||
        parke_renderer_draw_luma_box_warp(t->r, p->pose, p->au, p->nau, b, &t->pic) < 0)
        return INT64_MAX / 2;
    t->renders++;
    int64_t sse = 0;
    for (int y = b[1]; y < b[3]; y++) {
        const uint8_t *a = t->pic.data[0] + y * t->pic.stride[0];
        const uint8_t *c = p->pic->data[0] + y * p->pic->stride[0];
        for (int x = b[0]; x < b[2]; x++)
            sse += (a[x] - c[x]) * (a[x] - c[x]);
    }
    return sse;
}

/* Knot j's cost with offsets o: its box's SSE plus the smoothness term
 * against its neighbours (neighbours that disagree fold the body's
 * triangles between them).  (A cost for the warp's triangles turned over
 * in the box, 4 SSE per box pixel each: franck 60 s -0.04 dB instead of
 * +0.21, the lifts the camera's shoulders ask for turn thin ones over.) */
static int64_t knot_cost(const Probe *p, const int *o, int j)
{
    int64_t e = 0;
    int64_t sse = box_sse(p, o, p->box[j]);
    for (int n = j - 1; n <= j + 1; n += 2)
        if (n >= 0 && n < p->t->k)
            for (int c = 0; c < 2; c++) {
                int64_t d = o[2 * j + c] - o[2 * n + c];
                e += d * d;
            }
    return sse + p->lambda * e;
}

/* Coordinate descent of the offsets from the last ones in steps of STEP
 * halved down to 1 px (from 2 px: franck 60 s every 5th face frame +0.05 dB
 * instead of +0.21, the lean-in's shoulders outrun it), each knot on its
 * own cost; a move is taken when it cuts that cost by GAIN (the rest is
 * noise, and each move costs bits).  A knot's move changes its neighbours'
 * boxes: their costs are drawn again, and only knots next to a move are
 * tried again at the same step. */
static void descend(Probe *p)
{
    ParkeKnotTracker *t = p->t;
    int k = t->k, *o = t->raw, dirty[PARKE_MAX_KNOTS], todo[PARKE_MAX_KNOTS];
    int64_t cur[PARKE_MAX_KNOTS];
    for (int j = 0; j < k; j++)
        dirty[j] = 1;
    for (int step = STEP; step >= 1; step /= 2) {
        for (int j = 0; j < k; j++)
            todo[j] = 1;
        for (int it = 0, moved = 1; moved && it < ITERS; it++) {
            int next[PARKE_MAX_KNOTS] = { 0 };
            moved = 0;
            for (int j = 0; j < k; j++)
                for (int c = 0; c < 2 && todo[j]; c++) {
                    if (dirty[j]) {
                        cur[j] = knot_cost(p, o, j);
                        dirty[j] = 0;
                    }
                    for (int sgn = -1; sgn <= 1; sgn += 2) {
                        int n[2 * PARKE_MAX_KNOTS];
                        memcpy(n, o, sizeof(n));
                        n[2 * j + c] += sgn * step;
                        if (n[2 * j + c] < -LIMIT || n[2 * j + c] > LIMIT)
                            continue;
                        int64_t v = knot_cost(p, n, j);
                        if (v < cur[j] - (int64_t)(GAIN * cur[j])) {
                            memcpy(o, n, sizeof(n));
                            cur[j] = v;
                            moved = 1;
                            for (int i = j - 1; i <= j + 1; i++)
                                if (i >= 0 && i < k) {
                                    dirty[i] |= i != j;
                                    next[i] = 1;
                                }
                            break;
                        }
                    }
                }
            memcpy(todo, next, sizeof(next));
        }
    }
}

/* One search over the band from row y0 down: the descent, then the offsets
 * used only when they draw the band closer than none (the whole frame's
 * SSE decided the same on franck 60 s, for a third of the pixels drawn). */
static void search(ParkeKnotTracker *t, const ParkePicture *pic, const ParkePose *pose,
                   const int32_t *au, int nau, int y0)
{
    int w = pic->w, h = pic->h, k = t->k;
    Probe p = { t, pic, pose, au, nau, { { 0 } }, 0 };
    for (int j = 0; j < k; j++) {
        int *b = p.box[j];
        b[0] = j ? (j - 1) * w / (k - 1) : 0;
        b[1] = y0;
        b[2] = j + 1 < k ? (j + 1) * w / (k - 1) : w;
        b[3] = h;
    }
    /* LAMBDA per pixel of a knot's half box */
    p.lambda = (int64_t)(LAMBDA * (w / (k - 1)) * (h - y0));
    descend(&p);
    static const int zero[2 * PARKE_MAX_KNOTS];
    const int band[4] = { 0, y0, w, h };
    t->use = memcmp(t->raw, zero, sizeof(zero)) &&
             box_sse(&p, t->raw, band) < box_sse(&p, zero, band);
}

void parke_knot_estimate(ParkeKnotTracker *t, const ParkePicture *pic, const ParkePose *pose,
                         const int32_t *au, int nau, const int32_t body[3], const int32_t neck[2],
                         int y0, int search_now, int32_t *knot)
{
    t->renders = 0;
    memset(knot, 0, 2 * (size_t)(t->k > 0 ? t->k : 0) * sizeof(*knot));
    if (!t->r || pic->w != t->pic.w || pic->h != t->pic.h)
        return;
    if (search_now && parke_renderer_set_body(t->r, body) == 0 &&
        parke_renderer_set_neck(t->r, neck) == 0) {
        search(t, pic, pose, au, nau, y0 < 0 ? 0 : y0 < pic->h ? y0 : pic->h - 1);
        t->since = 0;
    }
    t->since++;
    /* Not filtered: the offsets change only on searched frames, and the
     * decoder's interpolation of skipped frames smooths the steps (an
     * exponential filter, weight 0.3 per face frame, cost franck 60 s 36
     * bytes more for 0.02 dB less). */
    for (int i = 0; i < 2 * t->k; i++)
        knot[i] = t->use ? t->raw[i] * 65536 : 0;
}
