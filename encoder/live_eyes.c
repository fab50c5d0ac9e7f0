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

#include "fixed.h"
#include "live_internal.h"
#include "metrics.h"
#include "render_region.h"

/* The displacement of unit un at vertex v (Q16 mm at intensity 1.0), 0 none. */
static const ParkeDisplacement *unit_disp(const ParkeUnit *un, uint32_t v)
{
    for (uint32_t k = 0; k < un->count; k++)
        if (un->d[k].vertex == v)
            return &un->d[k];
    return NULL;
}

/* Vertex v of m drawn at the AUs au (mm, double): what the keyframe shows. */
static void drawn_vertex(const ParkeModel *m, uint32_t v, const int32_t *au, int nau, double p[3])
{
    p[0] = m->verts[v].x, p[1] = m->verts[v].y, p[2] = m->verts[v].z;
    for (int u = 0; u < nau && (uint32_t)u < m->nunits; u++) {
        const ParkeUnit *un = &m->units[u];
        const ParkeDisplacement *d = un->kind == PARKE_UNIT_AU ? unit_disp(un, v) : NULL;
        double a = parke_clamp(au[u], un->min, un->max) / 4096.0;
        if (d)
            p[0] += a * d->dx, p[1] += a * d->dy, p[2] += a * d->dz;
    }
}

/* The generic vertex at generic vertex v moved by d (the lower lid under an
 * upper-lid vertex: AU45 moves the upper lid onto it), -1 none. */
static int peer_vertex(const ParkeModel *g, const ParkeDisplacement *d)
{
    const ParkeVec3i *a = &g->verts[d->vertex];
    int64_t x = (int64_t)a->x + d->dx, y = (int64_t)a->y + d->dy, z = (int64_t)a->z + d->dz;
    for (uint32_t i = 0; i < g->nverts; i++)   /* within 0.01 mm: the text's rounding */
        if (i != d->vertex && llabs(g->verts[i].x - x) < 656 && llabs(g->verts[i].y - y) < 656 &&
            llabs(g->verts[i].z - z) < 656)
            return (int)i;
    return -1;
}

double parke_live_fit_lid(ParkeModel *m, const ParkeModel *generic, int32_t *au, int nau, int u)
{
    if (u < 0 || u >= nau || (uint32_t)u >= m->nunits || m->nverts != generic->nverts)
        return 0;
    ParkeUnit *un = &m->units[u];
    double num = 0, den = 0;
    for (uint32_t k = 0; k < un->count; k++) {
        const ParkeDisplacement *d = &un->d[k];
        int p = d->vertex < m->nverts ? peer_vertex(generic, d) : -1;
        if (p < 0)
            continue;   /* lid skin, not the lid's edge */
        double a[3], b[3];
        drawn_vertex(m, d->vertex, au, nau, a);
        drawn_vertex(m, (uint32_t)p, au, nau, b);
        num += (b[0] - a[0]) * d->dx + (b[1] - a[1]) * d->dy + (b[2] - a[2]) * d->dz;
        den += (double)d->dx * d->dx + (double)d->dy * d->dy + (double)d->dz * d->dz;
    }
    if (!(den > 0))
        return 0;
    double gap = num / den;
    int32_t key = parke_clamp(au[u], un->min, un->max);
    int32_t shut_at = parke_clamp((int32_t)lround((1 - gap) * 4096), un->min, un->max);
    /* the same drawn keyframe: the neutral lid moves by what the AU gives up */
    for (uint32_t k = 0; k < un->count; k++) {
        const ParkeDisplacement *d = &un->d[k];
        if (d->vertex >= m->nverts)
            continue;
        ParkeVec3i *v = &m->verts[d->vertex];
        v->x += (int32_t)parke_rshift_round((int64_t)(key - shut_at) * d->dx, 12);
        v->y += (int32_t)parke_rshift_round((int64_t)(key - shut_at) * d->dy, 12);
        v->z += (int32_t)parke_rshift_round((int64_t)(key - shut_at) * d->dz, 12);
    }
    au[u] = shut_at;
    return gap;
}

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

int parke_live_eye_pick(uint64_t sse_a, uint64_t sse_b, int32_t a, int32_t b, const int32_t *prev,
                        double stay)
{
    /* the candidate nearer the last frame's lid stays unless the other
     * draws closer by the margin: on akiyo's 10-pixel eyes the two
     * candidates' errors are within a few percent of each other and the
     * choice flipped her lids from frame to frame */
    int k = prev && abs(b - *prev) < abs(a - *prev);
    double w = prev ? 1 + stay : 1;
    return k ? (double)sse_a * w >= (double)sse_b : (double)sse_b * w < (double)sse_a;
}

int parke_live_choose_eyes(ParkeRenderer *ren, const ParkePicture *pic, ParkePicture *out,
                           const float lm[PARKE_NUM_LANDMARKS][2], const ParkePose *pose,
                           int32_t *au, int nau, const int unit[2], const int32_t alt[2],
                           const int32_t *prev, double stay)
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
        if (unit[e] >= 0 && unit[e] < nau &&
            parke_live_eye_pick(sse[0][e], sse[1][e], au[unit[e]], alt[e], prev ? &prev[e] : NULL,
                                stay))
            au[unit[e]] = alt[e];
    return 0;
}
