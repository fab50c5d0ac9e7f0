/*
 * Luma of the head in a box (render_region.h).  Every pixel's value depends
 * only on the triangles that cover it, drawn in index order, so clipping
 * each triangle's luma pass to the box gives the full draw's bytes there.
 * A triangle whose three vertices lie on the same outer side of the box
 * covers no pixel of it and is skipped before its set-up: a third of the
 * head's triangles for the encoder's face boxes.
 */
#include <string.h>

#include "render_internal.h"
#include "render_region.h"

/* For each vertex, the sides of the box it is beyond (bit 0 left, 1 right,
 * 2 above, 3 below), in whole pixels: a vertex left of column c0's left
 * edge (x < c0 in sub-pixel units shifted down) is left of every pixel
 * centre of the box, and likewise for the other sides. */
static void outside_sides(const ParkeScreenVertex *v, uint32_t n, const int clip[4], uint8_t *side)
{
    int32_t x0 = clip[0] * (1 << PARKE_SUBPIXEL_FRAC), x1 = clip[2] * (1 << PARKE_SUBPIXEL_FRAC);
    int32_t y0 = clip[1] * (1 << PARKE_SUBPIXEL_FRAC), y1 = clip[3] * (1 << PARKE_SUBPIXEL_FRAC);
    for (uint32_t i = 0; i < n; i++)
        side[i] = (uint8_t)((v[i].x < x0) | (v[i].x >= x1) << 1 | (v[i].y < y0) << 2 |
                            (v[i].y >= y1) << 3);
}

/* n entries of INT32_MAX (empty): blocks of eight, which gcc -O2 turns into
 * vector stores (a plain loop, which it does not vectorise, was 4
 * instructions a pixel, 1 % of the encoder's analysis). */
static void clear_depth(int32_t *zb, size_t n)
{
    size_t x = 0;
    for (; x + 8 <= n; x += 8)
        for (int k = 0; k < 8; k++)
            zb[x + k] = INT32_MAX;
    for (; x < n; x++)
        zb[x] = INT32_MAX;
}

static int box_draw(ParkeRenderer *r, const ParkePose *pose, const int32_t *au_q12, int nau,
                    const int box[4], int warp, ParkePicture *out)
{
    if (!r || !pose || !out || !box || !r->have_key || out->w != r->w || out->h != r->h ||
        nau < 0 || (nau && !au_q12))
        return PARKE_ERR(EINVAL);
    int clip[4] = { box[0] < 0 ? 0 : box[0], box[1] < 0 ? 0 : box[1],
                    box[2] > r->w ? r->w : box[2], box[3] > r->h ? r->h : box[3] };
    parke_render_deform(r, au_q12, nau);
    int err = parke_project(r->def, (int)r->model->nverts, pose, r->focal, r->cur);
    if (err < 0)
        return err;
    r->cur_scale = pose->scale;
    parke_render_shade_centre(r, pose);
    if (r->s.body)
        parke_render_body_neck(r);
    parke_render_patch_select(r, au_q12, nau);
    r->drawn = 0;
    if (clip[0] >= clip[2] || clip[1] >= clip[3])
        return 0;
    size_t n = (size_t)(clip[2] - clip[0]);
    for (int y = clip[1]; y < clip[3]; y++) {
        memcpy(out->data[0] + y * out->stride[0] + clip[0],
               r->tex[0].data + y * r->tex[0].stride + clip[0], n);
        clear_depth(r->zbuf + (size_t)y * r->w + clip[0], n);
    }
    if (r->s.draw_head) {
        uint8_t side[PARKE_MAX_VERTICES];
        outside_sides(r->cur, r->model->nverts, clip, side);
        for (uint32_t t = 0; t < r->model->ntris; t++) {
            const uint16_t *v = r->model->tris[t].v;
            if (!(side[v[0]] & side[v[1]] & side[v[2]]))
                parke_render_head_tri(r, t, out, clip, 0);
        }
    }
    if (warp && r->s.draw_warp)
        parke_render_warp_draw(r, out, clip);
    if (r->s.draw_head)
        parke_render_shade(r, out, clip);
    return 0;
}

int parke_renderer_draw_luma_box(ParkeRenderer *r, const ParkePose *pose, const int32_t *au_q12,
                                 int nau, const int box[4], ParkePicture *out)
{
    return box_draw(r, pose, au_q12, nau, box, 0, out);
}

int parke_renderer_draw_luma_box_warp(ParkeRenderer *r, const ParkePose *pose,
                                      const int32_t *au_q12, int nau, const int box[4],
                                      ParkePicture *out)
{
    return box_draw(r, pose, au_q12, nau, box, 1, out);
}

int parke_renderer_box_mask(const ParkeRenderer *r, const int box[4], uint8_t *mask,
                            ptrdiff_t stride)
{
    if (!r || !box || !mask || !r->have_key || stride < r->w)
        return PARKE_ERR(EINVAL);
    int x0 = box[0] < 0 ? 0 : box[0], x1 = box[2] > r->w ? r->w : box[2];
    for (int y = box[1] < 0 ? 0 : box[1]; y < box[3] && y < r->h; y++) {
        const int32_t *zb = r->zbuf + (size_t)y * r->w;
        uint8_t *m = mask + (ptrdiff_t)y * stride;
        for (int x = x0; x < x1; x++)
            m[x] = zb[x] != INT32_MAX;
        if (!r->s.draw_head && x1 > x0)
            memset(m + x0, 0, (size_t)(x1 - x0));
    }
    return 0;
}

int parke_renderer_head_bounds(ParkeRenderer *r, const ParkePose *pose, const int32_t *au_q12,
                               int nau, int box[4])
{
    if (!r || !pose || !box || !r->have_key || nau < 0 || (nau && !au_q12))
        return PARKE_ERR(EINVAL);
    parke_render_deform(r, au_q12, nau);
    int err = parke_project(r->def, (int)r->model->nverts, pose, r->focal, r->cur);
    if (err < 0)
        return err;
    if (r->s.body)
        parke_render_body_neck(r);
    r->drawn = 0;
    int32_t x0 = INT32_MAX, y0 = INT32_MAX, x1 = INT32_MIN, y1 = INT32_MIN;
    for (uint32_t i = 0; i < r->model->nverts; i++) {
        const ParkeScreenVertex *v = &r->cur[i];
        x0 = v->x < x0 ? v->x : x0, x1 = v->x > x1 ? v->x : x1;
        y0 = v->y < y0 ? v->y : y0, y1 = v->y > y1 ? v->y : y1;
    }
    /* a pixel is drawn when its centre is inside the vertices' bounds: not
     * column c0 = floor(x0) - 1 nor c1 - 1 = floor(x1) + 1 (sub-pixel
     * coordinates shifted down), nor those rows */
    int sub = PARKE_SUBPIXEL_FRAC;
    int c0 = (x0 >> sub) - 1, c1 = (x1 >> sub) + 2, r0 = (y0 >> sub) - 1, r1 = (y1 >> sub) + 2;
    box[0] = c0 < 0 ? 0 : c0, box[2] = c1 > r->w ? r->w : c1;
    box[1] = r0 < 0 ? 0 : r0, box[3] = r1 > r->h ? r->h : r1;
    return 0;
}
