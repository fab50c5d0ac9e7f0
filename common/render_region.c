/*
 * Luma of the head in a box (render_region.h).  Every pixel's value depends
 * only on the triangles that cover it, drawn in index order, so clipping
 * each triangle's luma pass to the box gives the full draw's bytes there.
 */
#include <string.h>

#include "render_internal.h"
#include "render_region.h"

int parke_renderer_draw_luma_box(ParkeRenderer *r, const ParkePose *pose, const int32_t *au_q12,
                                 int nau, const int box[4], ParkePicture *out)
{
    if (!r || !pose || !out || !box || !r->have_key || out->w != r->w || out->h != r->h ||
        nau < 0 || (nau && !au_q12))
        return PARKE_ERR(EINVAL);
    int clip[4] = { box[0] < 0 ? 0 : box[0], box[1] < 0 ? 0 : box[1],
                    box[2] > r->w ? r->w : box[2], box[3] > r->h ? r->h : box[3] };
    parke_deform(r->model, au_q12, nau, r->def);
    int err = parke_project(r->def, (int)r->model->nverts, pose, r->focal, r->cur);
    if (err < 0)
        return err;
    r->cur_scale = pose->scale;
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
        int32_t *zb = r->zbuf + (size_t)y * r->w + clip[0];
        for (size_t x = 0; x < n; x++)
            zb[x] = INT32_MAX;
    }
    if (r->s.draw_head) {
        for (uint32_t t = 0; t < r->model->ntris; t++)
            parke_render_head_tri(r, t, out, clip, 0);
    }
    return 0;
}
