/*
 * The texture depth map (thesis §6.2, docs/renderer.md §5): the depth of the
 * model as the keyframe camera saw it, one cell per luma texel, and its
 * maximum over every 3x3 neighbourhood, which the texture test reads.
 */
#include <stdlib.h>

#include "render_internal.h"

typedef struct DepthSpan {
    ParkePlane z;
    int32_t *map;
    int w;
} DepthSpan;

static void depth_span(void *vc, int y, int x0, int x1)
{
    DepthSpan *c = vc;
    int32_t *m = c->map + (ptrdiff_t)y * c->w;
    int64_t z = parke_plane_at(&c->z, x0, y);
    for (int x = x0; x < x1; x++, z += c->z.gx) {
        int64_t zc = z < -PARKE_DEPTH_LIMIT ? -PARKE_DEPTH_LIMIT
                     : z > PARKE_DEPTH_LIMIT ? PARKE_DEPTH_LIMIT : z;
        if (zc < m[x])
            m[x] = (int32_t)zc;
    }
}

/* dmax[(y+1)(w+2) + x+1] = max of map over the non-empty 3x3 cells around
 * (x, y) inside the picture, PARKE_DEPTH_OUTSIDE when there is none (no
 * surface there: not seen); the one-cell border is PARKE_DEPTH_OUTSIDE. */
static void max3x3(const int32_t *map, int w, int h, int32_t *dmax)
{
    ptrdiff_t ds = w + 2;
    for (int i = 0; i < (w + 2) * (h + 2); i++)
        dmax[i] = PARKE_DEPTH_OUTSIDE;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            int32_t m = INT32_MIN;
            for (int j = y - 1; j <= y + 1; j++)
                for (int i = x - 1; i <= x + 1; i++)
                    if (j >= 0 && j < h && i >= 0 && i < w && map[j * w + i] > m &&
                        map[j * w + i] != PARKE_DEPTH_EMPTY)
                        m = map[j * w + i];
            dmax[(y + 1) * ds + x + 1] = m;
        }
}

int parke_render_depth_map(ParkeRenderer *r)
{
    const ParkeModel *m = r->model;
    int32_t *map = malloc((size_t)r->w * r->h * sizeof(int32_t));
    if (!map)
        return PARKE_ERR(ENOMEM);
    for (int i = 0; i < r->w * r->h; i++)
        map[i] = PARKE_DEPTH_EMPTY;
    DepthSpan c = { .map = map, .w = r->w };
    for (uint32_t t = 0; t < m->ntris; t++) {
        const ParkeTriangle *tri = &m->tris[t];
        int32_t x[3], y[3], z[3];
        for (int k = 0; k < 3; k++) {
            x[k] = r->key[tri->v[k]].x;
            y[k] = r->key[tri->v[k]].y;
            z[k] = r->key[tri->v[k]].z;
        }
        ParkeRasterTri rt;
        int vis = parke_raster_setup(&rt, x, y, PARKE_SUBPIXEL_FRAC, r->w, r->h);
        r->key_front[t] = rt.area2 > 0;
        if (!vis)
            continue;
        parke_plane_init(&c.z, &rt, z, PARKE_DEPTH_FRAC);
        parke_raster_scan(&rt, depth_span, &c);
    }
    max3x3(map, r->w, r->h, r->dmax);
    free(map);
    return 0;
}

/* Boxes larger than this are not scanned (a hostile keyframe could make
 * every triangle cover the picture); their triangles test every pixel. */
#define SLACK_MAX_TEXELS 1024

void parke_render_seen_slack(ParkeRenderer *r)
{
    const ParkeModel *m = r->model;
    ptrdiff_t ds = r->w + 2;
    int64_t tol2 = 2 * (int64_t)r->s.depth_tolerance;
    for (uint32_t t = 0; t < m->ntris; t++) {
        int64_t *slack = &r->seen_slack[2 * t];
        slack[0] = slack[1] = INT64_MIN;
        if (!r->key_front[t])
            continue;
        const ParkeScreenVertex *k[3];
        for (int i = 0; i < 3; i++)
            k[i] = &r->key[m->tris[t].v[i]];
        int32_t u0 = k[0]->x, u1 = k[0]->x, v0 = k[0]->y, v1 = k[0]->y, z0 = k[0]->z, z1 = k[0]->z;
        for (int i = 1; i < 3; i++) {
            u0 = k[i]->x < u0 ? k[i]->x : u0, u1 = k[i]->x > u1 ? k[i]->x : u1;
            v0 = k[i]->y < v0 ? k[i]->y : v0, v1 = k[i]->y > v1 ? k[i]->y : v1;
            z0 = k[i]->z < z0 ? k[i]->z : z0, z1 = k[i]->z > z1 ? k[i]->z : z1;
        }
        /* the texels a pixel can test, after the clamp to [-1, w] x [-1, h] */
        int64_t tx0 = ((int64_t)u0 >> 4) - 1, tx1 = ((int64_t)u1 >> 4) + 1;
        int64_t ty0 = ((int64_t)v0 >> 4) - 1, ty1 = ((int64_t)v1 >> 4) + 1;
        tx0 = tx0 < -1 ? -1 : tx0 > r->w ? r->w : tx0;
        tx1 = tx1 < -1 ? -1 : tx1 > r->w ? r->w : tx1;
        ty0 = ty0 < -1 ? -1 : ty0 > r->h ? r->h : ty0;
        ty1 = ty1 < -1 ? -1 : ty1 > r->h ? r->h : ty1;
        if ((tx1 - tx0 + 1) * (ty1 - ty0 + 1) > SLACK_MAX_TEXELS)
            continue;
        int32_t dlo = INT32_MAX, dhi = INT32_MIN;
        for (int64_t y = ty0; y <= ty1; y++)
            for (int64_t x = tx0; x <= tx1; x++) {
                int32_t d = r->dmax[(y + 1) * ds + x + 1];
                dlo = d < dlo ? d : dlo;
                dhi = d > dhi ? d : dhi;
            }
        /* K is the Q17 keyframe depth: 2 z_k interpolated */
        slack[0] = dlo - (2 * (int64_t)z1 - tol2);
        slack[1] = (2 * (int64_t)z0 - tol2) - dhi;
    }
}
