/*
 * A second texture source (thesis ch. 7; docs/renderer.md §13): a patch of
 * a frame taken at other parameters than the keyframe — the mouth open —
 * with texture coordinates of its own, the model projected at the patch's
 * parameters.  The lip, teeth and mouth-cavity triangles sample it instead
 * of the keyframe in frames whose mouth is nearer the patch's than the
 * keyframe's.
 */
#include <stdlib.h>
#include <string.h>

#include "render_internal.h"

static int mouth_material(uint8_t m)
{
    return m == PARKE_MAT_LIP || m == PARKE_MAT_TEETH || m == PARKE_MAT_MOUTH;
}

void parke_render_patch_free(ParkeRenderer *r)
{
    for (int p = 0; p < 3; p++)
        free(r->ptex[p].data);
    memset(r->ptex, 0, sizeof(r->ptex));
    free(r->patch_tri);
    free(r->ppos);
    r->patch_tri = NULL;
    r->ppos = NULL;
    r->have_patch = 0;
    r->patch_on = 0;
}

int parke_renderer_clear_patch(ParkeRenderer *r)
{
    if (!r)
        return PARKE_ERR(EINVAL);
    parke_render_patch_free(r);
    return 0;
}

/* The units whose displacements move a corner of a mouth triangle: the
 * ones that open, stretch or round the mouth. */
static void find_mouth_units(ParkeRenderer *r)
{
    const ParkeModel *m = r->model;
    uint8_t *corner = calloc(m->nverts, 1);
    memset(r->mouth_unit, 0, sizeof(r->mouth_unit));
    if (!corner)
        return;
    for (uint32_t t = 0; t < m->ntris; t++)
        if (mouth_material(m->tris[t].material))
            for (int k = 0; k < 3; k++)
                corner[m->tris[t].v[k]] = 1;
    for (int u = 0; u < r->nau; u++)
        for (uint32_t i = 0; i < m->units[u].count; i++)
            if (m->units[u].d[i].vertex < m->nverts && corner[m->units[u].d[i].vertex])
                r->mouth_unit[u] = 1;
    free(corner);
}

/* AU intensities as the deformation uses them (docs/renderer.md §3.1). */
static void clamp_aus(const ParkeRenderer *r, const int32_t *au, int nau, int32_t *out)
{
    for (int u = 0; u < r->nau; u++) {
        int32_t a = u < nau ? au[u] : 0;
        out[u] = parke_clamp(a, r->model->units[u].min, r->model->units[u].max);
    }
}

static int64_t mouth_distance(const ParkeRenderer *r, const int32_t *a, const int32_t *b)
{
    int64_t d = 0;
    for (int u = 0; u < r->nau; u++)
        if (r->mouth_unit[u])
            d += a[u] > b[u] ? (int64_t)a[u] - b[u] : (int64_t)b[u] - a[u];
    return d;
}

/* A mouth triangle takes the patch when the patch saw its front and all its
 * corners lie inside the patch rectangle. */
static void select_triangles(ParkeRenderer *r, const ParkeScreenVertex *pv)
{
    const ParkeModel *m = r->model;
    int64_t x1 = 16 * (int64_t)r->ptex[0].w, y1 = 16 * (int64_t)r->ptex[0].h;
    for (uint32_t t = 0; t < m->ntris; t++) {
        const ParkeTriangle *tri = &m->tris[t];
        int32_t x[3], y[3];
        int inside = mouth_material(tri->material);
        for (int k = 0; k < 3; k++) {
            x[k] = pv[tri->v[k]].x - 16 * r->patch_x;
            y[k] = pv[tri->v[k]].y - 16 * r->patch_y;
            inside &= x[k] >= 0 && x[k] <= x1 && y[k] >= 0 && y[k] <= y1;
        }
        int64_t a2 = ((int64_t)x[1] - x[0]) * ((int64_t)y[2] - y[0]) -
                     ((int64_t)x[2] - x[0]) * ((int64_t)y[1] - y[0]);
        r->patch_tri[t] = inside && a2 > 0;
    }
}

int parke_renderer_set_patch(ParkeRenderer *r, const ParkePicture *patch, int px, int py,
                             const ParkePose *pose, const int32_t *au_q12, int nau)
{
    if (!r || !r->have_key || !patch || !pose || patch->w < 1 || patch->h < 1 || px < 0 ||
        py < 0 || (px & 1) || (py & 1) || px + patch->w > r->w || py + patch->h > r->h ||
        nau < 0 || (nau && !au_q12))
        return PARKE_ERR(EINVAL);
    parke_render_patch_free(r);
    const ParkeModel *m = r->model;
    r->patch_x = px;
    r->patch_y = py;
    r->patch_tri = malloc(m->ntris ? m->ntris : 1);
    r->ppos = malloc(2 * m->nverts * sizeof(*r->ppos));
    ParkeScreenVertex *pv = malloc(m->nverts * sizeof(*pv));
    int err = r->patch_tri && r->ppos && pv ? 0 : PARKE_ERR(ENOMEM);
    for (int p = 0; p < 3 && err >= 0; p++)
        err = parke_tex_plane_copy(&r->ptex[p], patch->data[p], patch->stride[p],
                        p ? (patch->w + 1) / 2 : patch->w, p ? (patch->h + 1) / 2 : patch->h);
    if (err >= 0) {
        parke_render_deform(r, au_q12, nau);
        err = parke_project(r->def, (int)m->nverts, pose, r->focal, pv);
    }
    if (err < 0) {
        free(pv);
        parke_render_patch_free(r);
        return err;
    }
    for (uint32_t v = 0; v < m->nverts; v++) {
        r->ppos[2 * v] = pv[v].x - 16 * px;
        r->ppos[2 * v + 1] = pv[v].y - 16 * py;
    }
    select_triangles(r, pv);
    free(pv);
    find_mouth_units(r);
    clamp_aus(r, au_q12, nau, r->patch_au);
    r->have_patch = 1;
    return 0;
}

void parke_render_patch_keyframe(ParkeRenderer *r, const int32_t *au_q12, int nau)
{
    clamp_aus(r, au_q12, nau, r->key_au);
}

void parke_render_patch_select(ParkeRenderer *r, const int32_t *au_q12, int nau)
{
    r->patch_on = 0;
    if (!r->have_patch)
        return;
    int32_t cur[PARKE_MAX_UNITS];
    clamp_aus(r, au_q12, nau, cur);
    r->patch_on = mouth_distance(r, cur, r->patch_au) < mouth_distance(r, cur, r->key_au);
}

typedef struct PatchSpan {
    ParkePlane z, u, v;
    int nplanes;
    uint8_t *dst[2];
    ptrdiff_t dst_stride;
    int32_t *zbuf;
    ptrdiff_t zstride;
    const ParkeTexPlane *tex[2];
} PatchSpan;

static void patch_span(void *vc, int y, int x0, int x1)
{
    PatchSpan *c = vc;
    int64_t z = parke_plane_at(&c->z, x0, y), u = parke_plane_at(&c->u, x0, y);
    int64_t v = parke_plane_at(&c->v, x0, y);
    int32_t *zb = c->zbuf + y * c->zstride;
    for (int x = x0; x < x1; x++, z += c->z.gx, u += c->u.gx, v += c->v.gx) {
        int32_t zi = (int32_t)(z < -PARKE_DEPTH_LIMIT ? -PARKE_DEPTH_LIMIT
                               : z > PARKE_DEPTH_LIMIT ? PARKE_DEPTH_LIMIT : z);
        if (zi >= zb[x])
            continue;
        zb[x] = zi;
        for (int p = 0; p < c->nplanes; p++)
            c->dst[p][y * c->dst_stride + x] = parke_sample_bilinear(c->tex[p], u, v);
    }
}

void parke_render_patch_tri(ParkeRenderer *r, uint32_t t, ParkePicture *out, const int clip[4],
                            int chroma)
{
    const ParkeTriangle *tri = &r->model->tris[t];
    int32_t x[3], y[3], z[3], u[3], v[3];
    for (int k = 0; k < 3; k++) {
        const ParkeScreenVertex *c = &r->cur[tri->v[k]];
        x[k] = c->x, y[k] = c->y, z[k] = c->z;
        u[k] = r->ppos[2 * tri->v[k]];
        v[k] = r->ppos[2 * tri->v[k] + 1];
    }
    ParkeRasterTri rt;
    for (int pass = 0; pass < 1 + !!chroma; pass++) {
        int vis = pass ? parke_raster_setup(&rt, x, y, PARKE_SUBPIXEL_FRAC + 1, r->cw, r->ch)
                       : parke_raster_setup_clip(&rt, x, y, PARKE_SUBPIXEL_FRAC, clip[0], clip[1],
                                                 clip[2], clip[3]);
        if (rt.area2 <= 0)
            return;
        if (!vis)
            continue;
        PatchSpan c = { .nplanes = pass + 1, .dst = { out->data[pass], out->data[2] },
                        .dst_stride = out->stride[pass], .zbuf = pass ? r->zbuf_c : r->zbuf,
                        .zstride = pass ? r->cw : r->w,
                        .tex = { &r->ptex[pass], &r->ptex[2] } };
        parke_plane_init(&c.z, &rt, z, PARKE_DEPTH_FRAC - pass);
        parke_plane_init(&c.u, &rt, u, PARKE_TEX_FRAC - pass);
        parke_plane_init(&c.v, &rt, v, PARKE_TEX_FRAC - pass);
        parke_raster_scan(&rt, patch_span, &c);
    }
}
