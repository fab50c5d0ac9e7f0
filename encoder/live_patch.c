/* The live encoder's choice of a texture patch (live_patch.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "live_patch.h"
#include "project.h"

void parke_live_patch_init(ParkeLivePatch *p, int bytes, double fps)
{
    memset(p, 0, sizeof(*p));
    p->bytes = bytes;
    p->window = (int)(fps > 0 ? fps : 25);
    p->min_open = 614;
    p->good_open = 1638;
    p->good_turn = 910;
    p->done = bytes <= 0;
}

void parke_live_patch_free(ParkeLivePatch *p)
{
    parke_picture_free(&p->pic);
}

void parke_live_patch_restart(ParkeLivePatch *p)
{
    p->seen = 0;
    p->have = 0;
    p->done = p->bytes <= 0;
}

static int32_t unit(const ParkeModel *m, const int32_t *au, const char *name)
{
    int u = parke_model_find_unit(m, name);
    return u >= 0 && u < parke_model_num_aus(m) ? au[u] : 0;
}

/* Opening beyond the keyframe's, less 1/8 more for every Q16 turn of yaw and
 * pitch away from the keyframe's pose (a degree costs about 0.05): a wide
 * open mouth seen as the keyframe saw the face. */
static int32_t score(const ParkeModel *m, const ParkePose *pose, const int32_t *au,
                     const ParkePose *kp, const int32_t *kau, int32_t *open, int64_t *turn)
{
    static const char *const names[] = { "AU25", "AU26", "AU27" };
    *open = 0;
    for (int i = 0; i < 3; i++)
        *open += unit(m, au, names[i]) - unit(m, kau, names[i]);
    *turn = llabs((int64_t)pose->yaw - kp->yaw) + llabs((int64_t)pose->pitch - kp->pitch);
    int64_t s = *open - *turn * 9 / 8;
    return (int32_t)(s < INT32_MIN / 2 ? INT32_MIN / 2 : s);
}

static int keep(ParkeLivePatch *p, const ParkePicture *pic)
{
    if (p->pic.w != pic->w || p->pic.h != pic->h) {
        parke_picture_free(&p->pic);
        int ret = parke_picture_alloc(&p->pic, pic->w, pic->h);
        if (ret < 0)
            return ret;
    }
    for (int k = 0; k < 3; k++) {
        int w = k ? (pic->w + 1) / 2 : pic->w, h = k ? (pic->h + 1) / 2 : pic->h;
        for (int y = 0; y < h; y++)
            memcpy(p->pic.data[k] + y * p->pic.stride[k], pic->data[k] + y * pic->stride[k],
                   (size_t)w);
    }
    return 0;
}

int parke_live_patch_offer(ParkeLivePatch *p, const ParkeModel *m, int64_t index,
                           const ParkePicture *pic, const ParkePose *pose, const int32_t *au,
                           const ParkePose *key_pose, const int32_t *key_au)
{
    if (p->done)
        return 0;
    int32_t open;
    int64_t turn;
    int32_t s = score(m, pose, au, key_pose, key_au, &open, &turn);
    if (open >= p->min_open && (!p->have || s > p->best)) {
        int ret = keep(p, pic);
        if (ret < 0)
            return ret;
        p->have = 1;
        p->best = s;
        p->pose = *pose;
        p->index = index;
        memcpy(p->au, au, sizeof(p->au));
    }
    if (++p->seen < p->window && !(open >= p->good_open && turn <= p->good_turn))
        return 0;
    /* no opening yet: the first one of the next 10 windows goes out at once */
    if (!p->have) {
        p->done = p->seen >= 10 * (int64_t)p->window;
        return 0;
    }
    p->done = 1;
    return 1;
}

/* The lip, teeth and mouth triangles at the candidate's parameters: their
 * box, 3 px of margin, even corner, at least 16 x 16, inside the frame. */
static int mouth_rect(const ParkeLivePatch *p, const ParkeModel *m, int32_t focal, int rect[4])
{
    ParkeVec3i *def = malloc(m->nverts * sizeof(*def));
    ParkeScreenVertex *sv = malloc(m->nverts * sizeof(*sv));
    int ret = def && sv ? 0 : PARKE_ERR(ENOMEM);
    if (ret >= 0) {
        parke_deform(m, p->au, parke_model_num_aus(m), def);
        ret = parke_project(def, (int)m->nverts, &p->pose, focal, sv);
    }
    int32_t x0 = INT32_MAX, y0 = INT32_MAX, x1 = INT32_MIN, y1 = INT32_MIN;
    for (uint32_t t = 0; ret >= 0 && t < m->ntris; t++) {
        uint8_t mat = m->tris[t].material;
        if (mat != PARKE_MAT_LIP && mat != PARKE_MAT_TEETH && mat != PARKE_MAT_MOUTH)
            continue;
        for (int k = 0; k < 3; k++) {
            const ParkeScreenVertex *v = &sv[m->tris[t].v[k]];
            x0 = v->x < x0 ? v->x : x0, x1 = v->x > x1 ? v->x : x1;
            y0 = v->y < y0 ? v->y : y0, y1 = v->y > y1 ? v->y : y1;
        }
    }
    free(def);
    free(sv);
    if (ret < 0)
        return ret;
    int w = p->pic.w, h = p->pic.h;
    int xa = ((x0 >> 4) - 3) & ~1, ya = ((y0 >> 4) - 3) & ~1, xb = (x1 >> 4) + 4, yb = (y1 >> 4) + 4;
    if (x0 > x1 || xb <= 0 || yb <= 0 || xa >= w || ya >= h || w < 16 || h < 16)
        return PARKE_ERR(ERANGE);      /* no mouth in the picture */
    xa = xa < 0 ? 0 : xa > w - 16 ? (w - 16) & ~1 : xa;
    ya = ya < 0 ? 0 : ya > h - 16 ? (h - 16) & ~1 : ya;
    xb = xb > w ? w : xb < xa + 16 ? xa + 16 : xb;
    yb = yb > h ? h : yb < ya + 16 ? ya + 16 : yb;
    rect[0] = xa, rect[1] = ya, rect[2] = xb - xa, rect[3] = yb - ya;
    return 0;
}

int parke_live_patch_send(ParkeLivePatch *p, ParkeStreamWriter *w, const ParkeModel *m,
                          char *err, size_t errlen)
{
    const ParkeSequenceHeader *sh = parke_stream_writer_header(w);
    int rect[4];
    int ret = mouth_rect(p, m, (int32_t)sh->focal_length, rect);
    if (ret == PARKE_ERR(ERANGE))
        return 0;
    if (ret < 0) {
        snprintf(err, errlen, "texture patch: %s", parke_strerror(ret));
        return ret;
    }
    ParkeTextureSettings ts;
    parke_texture_default_settings(&ts);
    ts.target_bytes = p->bytes;
    return parke_stream_writer_send_patch(w, &p->pic, rect, &p->pose, p->au, &ts, err, errlen);
}
