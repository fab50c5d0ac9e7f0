/*
 * Fill colours for surface the keyframe did not see (docs/renderer.md §7):
 * every vertex the keyframe saw takes the texture colour at its texture
 * position; the others take, pass by pass, the rounded mean of their mesh
 * neighbours coloured in earlier passes; materials with a look of their own
 * (mouth cavity, teeth, eyeball) use fixed colours.
 */
#include <stdlib.h>
#include <string.h>

#include "render_internal.h"

enum { MOUTH_Y = 40, MOUTH_CB = 120, MOUTH_CR = 150, EYE_Y = 170, EYE_C = 128,
       TEETH_Y = 210, TEETH_Y_MIN = 140, TEETH_Y_PER_MM = 6, TEETH_CB = 126, TEETH_CR = 130 };

static int cmp_u16(const void *a, const void *b)
{
    return (int)*(const uint16_t *)a - (int)*(const uint16_t *)b;
}

/* Neighbour lists (sorted, no repeats) of every vertex, CSR. */
static int adjacency(const ParkeModel *m, uint32_t **off_out, uint16_t **adj_out)
{
    uint32_t *off = calloc(m->nverts + 1, sizeof(*off));
    uint16_t *adj = malloc((size_t)m->ntris * 6 * sizeof(*adj) + 2);
    uint32_t *fillp = malloc((m->nverts + 1) * sizeof(*fillp));
    if (!off || !adj || !fillp) {
        free(off);
        free(adj);
        free(fillp);
        return PARKE_ERR(ENOMEM);
    }
    for (uint32_t t = 0; t < m->ntris; t++)
        for (int k = 0; k < 3; k++)
            off[m->tris[t].v[k] + 1] += 2;
    for (uint32_t v = 0; v < m->nverts; v++)
        off[v + 1] += off[v];
    memcpy(fillp, off, (m->nverts + 1) * sizeof(*fillp));
    for (uint32_t t = 0; t < m->ntris; t++)
        for (int k = 0; k < 3; k++) {
            uint16_t a = m->tris[t].v[k];
            adj[fillp[a]++] = m->tris[t].v[(k + 1) % 3];
            adj[fillp[a]++] = m->tris[t].v[(k + 2) % 3];
        }
    /* sort and compact each list in place */
    uint32_t w = 0;
    for (uint32_t v = 0; v < m->nverts; v++) {
        uint32_t b = off[v], e = off[v + 1];
        qsort(adj + b, e - b, sizeof(*adj), cmp_u16);
        off[v] = w;
        for (uint32_t i = b; i < e; i++)
            if (i == b || adj[i] != adj[i - 1])
                adj[w++] = adj[i];
    }
    off[m->nverts] = w;
    free(fillp);
    *off_out = off;
    *adj_out = adj;
    return 0;
}

/* The keyframe saw vertex v: on a keyframe-front triangle, inside the
 * picture, and passing the depth test at its own texel. */
static void seed_colours(const ParkeRenderer *r, uint8_t *col, uint8_t *done)
{
    const ParkeModel *m = r->model;
    memset(done, 0, m->nverts);
    for (uint32_t t = 0; t < m->ntris; t++)
        if (r->key_front[t])
            for (int k = 0; k < 3; k++)
                done[m->tris[t].v[k]] = 1;
    int64_t tol = 2 * (int64_t)r->s.depth_tolerance;
    for (uint32_t v = 0; v < m->nverts; v++) {
        const ParkeScreenVertex *p = &r->key[v];
        if (!done[v] || p->x < 0 || p->y < 0 || p->x >= 16 * r->w || p->y >= 16 * r->h ||
            2 * (int64_t)p->z - tol > r->dmax[((p->y >> 4) + 1) * (r->w + 2) + (p->x >> 4) + 1]) {
            done[v] = 0;
            continue;
        }
        col[3 * v] = parke_sample_bilinear(&r->tex[0], (int64_t)p->x << 12, (int64_t)p->y << 12);
        col[3 * v + 1] = parke_sample_bilinear(&r->tex[1], (int64_t)p->x << 11, (int64_t)p->y << 11);
        col[3 * v + 2] = parke_sample_bilinear(&r->tex[2], (int64_t)p->x << 11, (int64_t)p->y << 11);
    }
}

/* Passes over the vertices in index order; a pass only reads colours of
 * earlier passes (done == 1), marking its own as 2 until it ends. */
static void propagate(const ParkeModel *m, const uint32_t *off, const uint16_t *adj,
                      uint8_t *col, uint8_t *done)
{
    uint32_t sum[3] = { 0, 0, 0 }, nseen = 0;
    for (uint32_t v = 0; v < m->nverts; v++)
        if (done[v]) {
            for (int c = 0; c < 3; c++)
                sum[c] += col[3 * v + c];
            nseen++;
        }
    for (int changed = 1; changed;) {
        changed = 0;
        for (uint32_t v = 0; v < m->nverts; v++) {
            if (done[v])
                continue;
            uint32_t s[3] = { 0, 0, 0 }, n = 0;
            for (uint32_t i = off[v]; i < off[v + 1]; i++)
                if (done[adj[i]] == 1) {
                    for (int c = 0; c < 3; c++)
                        s[c] += col[3 * adj[i] + c];
                    n++;
                }
            if (!n)
                continue;
            for (int c = 0; c < 3; c++)
                col[3 * v + c] = (uint8_t)((s[c] + n / 2) / n);
            done[v] = 2;
            changed = 1;
        }
        for (uint32_t v = 0; v < m->nverts; v++)
            done[v] = done[v] ? 1 : 0;
    }
    /* never reached (no path to a seen vertex): the mean of the seen ones */
    for (uint32_t v = 0; v < m->nverts; v++)
        if (!done[v])
            for (int c = 0; c < 3; c++)
                col[3 * v + c] = nseen ? (uint8_t)((sum[c] + nseen / 2) / nseen) : 128;
}

static void material_corners(ParkeRenderer *r, const uint8_t *col)
{
    const ParkeModel *m = r->model;
    int32_t zmin = INT32_MAX;
    for (uint32_t t = 0; t < m->ntris; t++)
        if (m->tris[t].material == PARKE_MAT_TEETH)
            for (int k = 0; k < 3; k++)
                zmin = m->verts[m->tris[t].v[k]].z < zmin ? m->verts[m->tris[t].v[k]].z : zmin;
    for (uint32_t t = 0; t < m->ntris; t++)
        for (int k = 0; k < 3; k++) {
            uint8_t *f = &r->corner_fill[9 * t + 3 * k];
            uint16_t v = m->tris[t].v[k];
            int64_t mm;
            switch (m->tris[t].material) {
            case PARKE_MAT_MOUTH:
                f[0] = MOUTH_Y, f[1] = MOUTH_CB, f[2] = MOUTH_CR;
                break;
            case PARKE_MAT_EYE:
                f[0] = EYE_Y, f[1] = f[2] = EYE_C;
                break;
            case PARKE_MAT_TEETH:
                /* darker with depth behind the front-most tooth vertex */
                mm = ((int64_t)m->verts[v].z - zmin) >> 16;
                mm = TEETH_Y - TEETH_Y_PER_MM * mm;
                f[0] = (uint8_t)(mm < TEETH_Y_MIN ? TEETH_Y_MIN : mm);
                f[1] = TEETH_CB, f[2] = TEETH_CR;
                break;
            default:
                memcpy(f, &col[3 * v], 3);
            }
        }
}

int parke_render_fill_colours(ParkeRenderer *r)
{
    const ParkeModel *m = r->model;
    uint8_t *col = malloc((size_t)m->nverts * 3), *done = malloc(m->nverts);
    uint32_t *off = NULL;
    uint16_t *adj = NULL;
    int err = !col || !done ? PARKE_ERR(ENOMEM) : adjacency(m, &off, &adj);
    if (err >= 0) {
        seed_colours(r, col, done);
        propagate(m, off, adj, col, done);
        material_corners(r, col);
    }
    free(col);
    free(done);
    free(off);
    free(adj);
    return err;
}
