/*
 * The eyelids' AU45L/R by synthesis: of two candidates per eye (the eye
 * aspect ratio's and the landmark fit's, track_params.h), the one whose
 * rendering is closer to the frame around that eye.  Neither alone is right
 * everywhere: on fgnet_franck the EAR of eyes looking down (open, the lids
 * lowered) is that of shut eyes (0.15-0.20 against 0.31 at the keyframe),
 * and the fit gives shut eyes 0.4-0.7 (docs/live-encoder.md, "Eyes").
 */
#include <math.h>
#include <stdlib.h>

#include "live_internal.h"
#include "metrics.h"
#include "render_region.h"

/* The box around eye e (0: points 42-47, AU45L; 1: 36-41, AU45R): the eye
 * and its lids, a quarter of its width to the sides and 0.45 widths up and
 * down from its centre. */
static void eye_box(const float lm[PARKE_NUM_LANDMARKS][2], int e, int w, int h, int b[4])
{
    int p0 = e ? 36 : 42;
    float l = lm[p0][0], r = l, t = lm[p0][1], bo = t;
    for (int i = p0 + 1; i < p0 + 6; i++) {
        l = fminf(l, lm[i][0]), r = fmaxf(r, lm[i][0]);
        t = fminf(t, lm[i][1]), bo = fmaxf(bo, lm[i][1]);
    }
    float ew = hypotf(lm[p0 + 3][0] - lm[p0][0], lm[p0 + 3][1] - lm[p0][1]);
    float cy = (t + bo) / 2;
    b[0] = (int)fmaxf(0, floorf(l - ew / 4));
    b[2] = (int)fminf((float)w, ceilf(r + ew / 4));
    b[1] = (int)fmaxf(0, floorf(cy - 0.45f * ew));
    b[3] = (int)fminf((float)h, ceilf(cy + 0.45f * ew));
}

static uint64_t box_sse(const ParkePicture *a, const ParkePicture *b, const int x[4])
{
    if (x[2] <= x[0] || x[3] <= x[1])
        return 0;
    return parke_plane_sse(a->data[0] + x[1] * a->stride[0] + x[0], a->stride[0],
                           b->data[0] + x[1] * b->stride[0] + x[0], b->stride[0], x[2] - x[0],
                           x[3] - x[1]);
}

int parke_live_choose_eyes(ParkeRenderer *ren, const ParkePicture *pic, ParkePicture *out,
                           const float lm[PARKE_NUM_LANDMARKS][2], const ParkePose *pose,
                           int32_t *au, int nau, const int unit[2], const int32_t alt[2])
{
    int box[2][4], all[4], differ = 0;
    int32_t cand[2][PARKE_MAX_UNITS];
    for (int e = 0; e < 2; e++) {
        eye_box(lm, e, pic->w, pic->h, box[e]);
        differ |= unit[e] >= 0 && unit[e] < nau && abs(au[unit[e]] - alt[e]) > 4096 / 20;
    }
    if (!differ)
        return 0;
    for (int k = 0; k < 4; k++)
        all[k] = k < 2 ? (box[0][k] < box[1][k] ? box[0][k] : box[1][k])
                       : (box[0][k] > box[1][k] ? box[0][k] : box[1][k]);
    uint64_t sse[2][2];
    for (int c = 0; c < 2; c++) {
        for (int u = 0; u < nau; u++)
            cand[c][u] = au[u];
        for (int e = 0; e < 2 && c; e++)
            if (unit[e] >= 0 && unit[e] < nau)
                cand[c][unit[e]] = alt[e];
        int ret = parke_renderer_draw_luma_box(ren, pose, cand[c], nau, all, out);
        if (ret < 0)
            return ret;
        for (int e = 0; e < 2; e++)
            sse[c][e] = box_sse(pic, out, box[e]);
    }
    for (int e = 0; e < 2; e++)
        if (unit[e] >= 0 && unit[e] < nau && sse[1][e] < sse[0][e])
            au[unit[e]] = alt[e];
    return 0;
}
