/*
 * Renderer lifecycle: settings, keyframe, per-frame drawing
 * (docs/renderer.md §1).
 */
#include <stdlib.h>
#include <string.h>

#include "render_internal.h"

void parke_render_default_settings(ParkeRenderSettings *s)
{
    s->depth_tolerance = 16 << 16;
    s->ring_scale = 98304;
    s->outer_scale = 104858;
    s->border_nx = 8;
    s->border_ny = 6;
    s->border_band = 2;
    s->stretch_limit = 3;
    s->draw_warp = 1;
    s->draw_head = 1;
    s->body = 0;
}

static int check_settings(const ParkeRenderSettings *s)
{
    if (s->depth_tolerance < 0 || s->depth_tolerance > (1 << 28) ||
        s->ring_scale < 0 || s->ring_scale > (4 << 16) ||
        s->outer_scale < 0 || s->outer_scale > (8 << 16) ||
        s->border_nx < 1 || s->border_nx > 256 || s->border_ny < 1 || s->border_ny > 256 ||
        s->border_band < 0 || s->border_band > 64 || s->stretch_limit < 1 ||
        s->stretch_limit > 1024 || (s->body != 0 && s->body != 1))
        return PARKE_ERR(EINVAL);
    return 0;
}

int parke_renderer_create(const ParkeRenderSettings *s, ParkeRenderer **out)
{
    *out = NULL;
    ParkeRenderSettings def;
    if (!s) {
        parke_render_default_settings(&def);
        s = &def;
    }
    if (check_settings(s) < 0)
        return PARKE_ERR(EINVAL);
    ParkeRenderer *r = calloc(1, sizeof(*r));
    if (!r)
        return PARKE_ERR(ENOMEM);
    r->s = *s;
    parke_render_dsp_init(&r->dsp);
    *out = r;
    return 0;
}

static void drop_keyframe(ParkeRenderer *r)
{
    for (int p = 0; p < 3; p++)
        free(r->tex[p].data);
    free(r->key);
    free(r->key_front);
    free(r->corner_fill);
    free(r->seen_slack);
    free(r->dmax);
    free(r->def);
    free(r->cur);
    free(r->zbuf);
    free(r->zbuf_c);
    free(r->spans);
    free(r->shade_d);
    free(r->wkey);
    free(r->wcur);
    free(r->wtri);
    parke_render_patch_free(r);
    ParkeRenderSettings s = r->s;
    ParkeRenderDSP dsp = r->dsp;
    memset(r, 0, sizeof(*r));
    r->s = s;
    r->dsp = dsp;
}

void parke_renderer_free(ParkeRenderer **r)
{
    if (!r || !*r)
        return;
    drop_keyframe(*r);
    free(*r);
    *r = NULL;
}

int parke_tex_plane_copy(ParkeTexPlane *t, const uint8_t *src, ptrdiff_t stride, int w, int h)
{
    t->w = w;
    t->h = h;
    t->stride = w + 1;
    t->data = malloc((size_t)(w + 1) * (h + 1));
    if (!t->data)
        return PARKE_ERR(ENOMEM);
    for (int y = 0; y <= h; y++) {
        uint8_t *d = t->data + y * t->stride;
        memcpy(d, src + (y < h ? y : h - 1) * stride, (size_t)w);
        d[w] = d[w - 1];
    }
    return 0;
}

static int check_model(const ParkeModel *m)
{
    if (!m->nverts || m->nverts > PARKE_MAX_VERTICES || m->ntris > PARKE_MAX_TRIANGLES ||
        !m->verts || (m->ntris && !m->tris) || (m->nring && !m->ring))
        return PARKE_ERR_DATA;
    for (uint32_t t = 0; t < m->ntris; t++)
        for (int k = 0; k < 3; k++)
            if (m->tris[t].v[k] >= m->nverts)
                return PARKE_ERR_DATA;
    for (uint32_t k = 0; k < m->nring; k++)
        if (m->ring[k] >= m->nverts)
            return PARKE_ERR_DATA;
    if (m->nunits > PARKE_MAX_UNITS || (m->nunits && !m->units))
        return PARKE_ERR_DATA;
    for (uint32_t u = 0; u < m->nunits; u++)
        if (m->units[u].count && !m->units[u].d)
            return PARKE_ERR_DATA;
    return 0;
}

static int alloc_keyframe(ParkeRenderer *r, const ParkeModel *m)
{
    size_t nv = m->nverts, nt = m->ntris ? m->ntris : 1;
    r->key = malloc(nv * sizeof(*r->key));
    r->cur = malloc(nv * sizeof(*r->cur));
    r->def = malloc(nv * sizeof(*r->def));
    r->def_nau = -1;
    r->key_front = malloc(nt);
    r->corner_fill = malloc(nt * 9);
    r->seen_slack = malloc(nt * 2 * sizeof(*r->seen_slack));
    r->dmax = malloc((size_t)(r->w + 2) * (r->h + 2) * sizeof(int32_t));
    r->zbuf = malloc((size_t)r->w * r->h * sizeof(int32_t));
    r->zbuf_c = malloc((size_t)r->cw * r->ch * sizeof(int32_t));
    r->spans = malloc(2 * ((size_t)r->h + r->ch) * sizeof(int32_t));
    r->shade_d = malloc(parke_render_shade_bytes(r->w, r->h));
    if (!r->key || !r->cur || !r->def || !r->key_front || !r->corner_fill || !r->seen_slack ||
        !r->dmax || !r->zbuf || !r->zbuf_c || !r->spans || !r->shade_d)
        return PARKE_ERR(ENOMEM);
    return 0;
}

int parke_renderer_set_keyframe(ParkeRenderer *r, const ParkeModel *model,
                                const ParkePicture *keyframe, const ParkePose *pose,
                                const int32_t *au_q12, int nau, int32_t focal)
{
    if (!r || !model || !keyframe || !pose || keyframe->w < 1 || keyframe->h < 1 ||
        keyframe->w > 16384 || keyframe->h > 16384 || nau < 0 || (nau && !au_q12))
        return PARKE_ERR(EINVAL);
    drop_keyframe(r);
    int err = check_model(model);
    if (err < 0)
        return err;
    r->model = model;
    r->nau = parke_model_num_aus(model);
    parke_render_patch_keyframe(r, au_q12, nau);
    r->focal = focal;
    r->key_scale = pose->scale;
    r->body_d[0] = r->body_d[1] = 0;
    r->body_s = 65536;
    r->neck_d[0] = r->neck_d[1] = 0;
    r->nknots = 0;
    memset(r->shade, 0, sizeof(r->shade));
    r->w = keyframe->w;
    r->h = keyframe->h;
    r->cw = (r->w + 1) / 2;
    r->ch = (r->h + 1) / 2;
    if ((err = alloc_keyframe(r, model)) < 0)
        goto fail;
    for (int p = 0; p < 3; p++) {
        int w = p ? r->cw : r->w, h = p ? r->ch : r->h;
        if ((err = parke_tex_plane_copy(&r->tex[p], keyframe->data[p], keyframe->stride[p], w, h)) < 0)
            goto fail;
    }
    parke_render_deform(r, au_q12, nau);
    if ((err = parke_project(r->def, (int)model->nverts, pose, focal, r->key)) < 0)
        goto fail;
    if ((err = parke_render_depth_map(r)) < 0 || (err = parke_render_fill_colours(r)) < 0 ||
        (err = parke_render_warp_setup(r)) < 0)
        goto fail;
    parke_render_seen_slack(r);
    r->have_key = 1;
    return 0;
fail:
    drop_keyframe(r);
    return err;
}

void parke_render_deform(ParkeRenderer *r, const int32_t *au_q12, int nau)
{
    if (!au_q12)
        nau = 0;
    if (nau == r->def_nau && (!nau || !memcmp(au_q12, r->def_au, sizeof(int32_t) * nau)))
        return;
    parke_deform(r->model, au_q12, nau, r->def);
    r->def_nau = nau <= PARKE_MAX_UNITS ? nau : -1;
    if (r->def_nau > 0)
        memcpy(r->def_au, au_q12, sizeof(int32_t) * nau);
}

/* The keyframe picture itself, from the texture copies. */
static void copy_keyframe(const ParkeRenderer *r, ParkePicture *out)
{
    for (int p = 0; p < 3; p++) {
        const ParkeTexPlane *t = &r->tex[p];
        for (int y = 0; y < t->h; y++)
            memcpy(out->data[p] + y * out->stride[p], t->data + y * t->stride, (size_t)t->w);
    }
}

int parke_renderer_draw(ParkeRenderer *r, const ParkePose *pose, const int32_t *au_q12,
                        int nau, ParkePicture *out)
{
    if (!r || !pose || !out || !r->have_key || out->w != r->w || out->h != r->h ||
        out->stride[1] != out->stride[2] || nau < 0 || (nau && !au_q12))
        return PARKE_ERR(EINVAL);
    parke_render_deform(r, au_q12, nau);
    int err = parke_project(r->def, (int)r->model->nverts, pose, r->focal, r->cur);
    if (err < 0)
        return err;
    r->cur_scale = pose->scale;
    parke_render_shade_centre(r, pose);
    if (r->s.body)
        parke_render_body_neck(r);
    parke_render_patch_select(r, au_q12, nau);
    copy_keyframe(r, out);
    /* the head first: the warp then skips the pixels it covers, which the
     * head would overwrite anyway (neither pass reads out) */
    if (r->s.draw_head)
        parke_render_head_draw(r, out);
    if (r->s.draw_warp)
        parke_render_warp_draw(r, out, NULL);
    if (r->s.draw_head) {
        const int *b = r->head_box;
        const int box[4] = { b[0], b[1], b[2] + 1, b[3] + 1 };
        parke_render_shade(r, out, box);
    }
    r->drawn = 1;
    return 0;
}

int parke_renderer_set_body(ParkeRenderer *r, const int32_t body[3])
{
    if (!r || !body || !r->s.body || body[0] < -(1 << 22) || body[0] > (1 << 22) ||
        body[1] < -(1 << 22) || body[1] > (1 << 22) || body[2] < -(1 << 14) ||
        body[2] > (1 << 14))
        return PARKE_ERR(EINVAL);
    r->body_d[0] = (int32_t)parke_rshift_round(body[0], 12);
    r->body_d[1] = (int32_t)parke_rshift_round(body[1], 12);
    r->body_s = 65536 + body[2];
    return 0;
}

int parke_renderer_set_neck(ParkeRenderer *r, const int32_t neck[2])
{
    if (!r || !neck || !r->s.body || neck[0] < -(1 << 22) || neck[0] > (1 << 22) ||
        neck[1] < -(1 << 22) || neck[1] > (1 << 22))
        return PARKE_ERR(EINVAL);
    r->neck_d[0] = (int32_t)parke_rshift_round(neck[0], 12);
    r->neck_d[1] = (int32_t)parke_rshift_round(neck[1], 12);
    return 0;
}

int parke_renderer_set_knots(ParkeRenderer *r, int n, const int32_t *d)
{
    if (!r || !r->s.body || n < 0 || n == 1 || n > PARKE_MAX_KNOTS || (n && !d))
        return PARKE_ERR(EINVAL);
    for (int i = 0; i < 2 * n; i++)
        if (d[i] < -(1 << 22) || d[i] > (1 << 22))
            return PARKE_ERR(EINVAL);
    r->nknots = n;
    for (int i = 0; i < 2 * n; i++)
        r->knot_d[i / 2][i % 2] = (int32_t)parke_rshift_round(d[i], 12);
    return 0;
}
