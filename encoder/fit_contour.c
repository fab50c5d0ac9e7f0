/* Contour marching for the jaw-line landmarks (fit_internal.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit_internal.h"
#include "parke/common.h"

/* Jaw landmarks that march: the sides, not the chin (6..10), whose contour
 * is the bottom of the face rather than a side silhouette. */
static int marches(int k)
{
    return k <= 5 || k >= 11;
}

/* The bound vertex of landmark k with the largest weight. */
static int main_vertex(const ParkeModel *m, int k)
{
    const ParkeBinding *b = &m->landmarks[k];
    int j = b->w[1] > b->w[0] ? 1 : 0;
    j = b->w[2] > b->w[j] ? 2 : j;
    return b->v[j] < m->nverts ? b->v[j] : -1;
}

static int find_root(int *parent, int v)
{
    while (parent[v] != v)
        v = parent[v] = parent[parent[v]];
    return v;
}

/* Candidate vertices: of skin triangles (not eyeballs, teeth or the mouth
 * cavity) and in the same connected part of the mesh as the jaw line (not
 * separate ears), marked 1 in the returned array. */
static uint8_t *skin_vertices(const ParkeModel *m)
{
    uint8_t *skin = calloc(m->nverts, 1);
    int *parent = malloc(sizeof(int) * m->nverts), jaw = main_vertex(m, 8);
    if (!skin || !parent || jaw < 0) {
        free(parent);
        return skin;
    }
    for (uint32_t i = 0; i < m->nverts; i++)
        parent[i] = (int)i;
    for (uint32_t t = 0; t < m->ntris; t++)
        for (int j = 0; j < 3; j++) {
            uint32_t a = m->tris[t].v[j], b = m->tris[t].v[(j + 1) % 3];
            if (a < m->nverts && b < m->nverts)
                parent[find_root(parent, (int)a)] = find_root(parent, (int)b);
        }
    for (uint32_t t = 0; t < m->ntris; t++)
        if (m->tris[t].material == PARKE_MAT_SKIN)
            for (int j = 0; j < 3; j++) {
                uint32_t v = m->tris[t].v[j];
                if (v < m->nverts && find_root(parent, (int)v) == find_root(parent, jaw))
                    skin[v] = 1;
            }
    free(parent);
    return skin;
}

static void candidates(ParkeFitContourSet *cs, const ParkeModel *m, const uint8_t *skin, int k)
{
    int v0 = main_vertex(m, k);
    if (v0 < 0 || !marches(k))
        return;
    double x0 = m->verts[v0].x / 65536.0, y0 = m->verts[v0].y / 65536.0, z0 = m->verts[v0].z / 65536.0;
    for (uint32_t i = 0; i < m->nverts && cs->ncand[k] < PARKE_FIT_MAX_CAND; i++) {
        double x = m->verts[i].x / 65536.0, y = m->verts[i].y / 65536.0, z = m->verts[i].z / 65536.0;
        if (!skin[i] || fabs(y - y0) > 6 || !(x0 != 0) || x / x0 < 0.3 || x / x0 > 1.15 ||
            z < z0 - 80 || z > z0 + 25)
            continue;
        cs->vert[k][cs->ncand[k]++] = (int)i;
    }
}

/* Base points and unit displacements of every candidate: one pass over the
 * units' displacements (slots of a vertex chained from first[v]), instead of
 * one pass per candidate; each row is summed in the same order as before. */
static int candidate_rows(ParkeFitContourSet *cs, const ParkeModel *m, size_t nu)
{
    enum { NSLOT = PARKE_FIT_JAW_END * PARKE_FIT_MAX_CAND };
    int *first = malloc(sizeof(int) * m->nverts), next[NSLOT];
    if (!first)
        return PARKE_ERR(ENOMEM);
    for (uint32_t v = 0; v < m->nverts; v++)
        first[v] = -1;
    for (int k = 0; k < PARKE_FIT_JAW_END; k++)
        for (int c = 0; c < cs->ncand[k]; c++) {
            int slot = k * PARKE_FIT_MAX_CAND + c, v = cs->vert[k][c];
            double *base = cs->base + (size_t)slot * 3;
            base[0] = m->verts[v].x / 65536.0;
            base[1] = m->verts[v].y / 65536.0;
            base[2] = m->verts[v].z / 65536.0;
            memset(cs->disp + (size_t)slot * nu * 3, 0, sizeof(double) * 3 * m->nunits);
            next[slot] = first[v];
            first[v] = slot;
        }
    for (uint32_t u = 0; u < m->nunits; u++)
        for (uint32_t i = 0; i < m->units[u].count; i++) {
            const ParkeDisplacement *e = &m->units[u].d[i];
            for (int slot = e->vertex < m->nverts ? first[e->vertex] : -1; slot >= 0;
                 slot = next[slot]) {
                double *d = cs->disp + ((size_t)slot * nu + u) * 3;
                d[0] += e->dx / 65536.0;
                d[1] += e->dy / 65536.0;
                d[2] += e->dz / 65536.0;
            }
        }
    free(first);
    return 0;
}

int parke_fit_contour_init(const ParkeModel *m, const ParkeFitLmModel *lmm, ParkeFitContourSet *cs)
{
    size_t nu = (size_t)lmm->nunits + 1;
    memset(cs, 0, sizeof(*cs));
    cs->nunits = lmm->nunits;
    uint8_t *skin = skin_vertices(m);
    cs->base = malloc(sizeof(double) * PARKE_FIT_JAW_END * PARKE_FIT_MAX_CAND * 3);
    cs->disp = malloc(sizeof(double) * PARKE_FIT_JAW_END * PARKE_FIT_MAX_CAND * nu * 3);
    cs->odisp = malloc(sizeof(double) * PARKE_FIT_JAW_END * nu * 3);
    if (!skin || !cs->base || !cs->disp || !cs->odisp) {
        free(skin);
        parke_fit_contour_free(cs);
        return PARKE_ERR(ENOMEM);
    }
    for (int k = 0; k < PARKE_FIT_JAW_END; k++) {
        candidates(cs, m, skin, k);
        memcpy(cs->obase[k], lmm->base[k], sizeof(cs->obase[k]));
        memcpy(cs->odisp + k * nu * 3, lmm->disp + (size_t)k * lmm->nunits * 3,
               sizeof(double) * 3 * (size_t)lmm->nunits);
    }
    free(skin);
    if (candidate_rows(cs, m, nu) < 0) {
        parke_fit_contour_free(cs);
        return PARKE_ERR(ENOMEM);
    }
    return 0;
}

void parke_fit_contour_free(ParkeFitContourSet *cs)
{
    free(cs->base);
    free(cs->disp);
    free(cs->odisp);
    cs->base = cs->disp = cs->odisp = NULL;
}

static double outward_score(const ParkePosef *pose, double focal, const double *base,
                            const double *disp, int nunits, const double *unit, const double o[2])
{
    double p[3] = {base[0], base[1], base[2]}, uv[2];
    for (int u = 0; u < nunits; u++)
        for (int a = 0; a < 3; a++)
            p[a] += unit[u] * disp[3 * u + a];
    if (parke_fit_project(pose, focal, p, uv, NULL, NULL))
        return -HUGE_VAL;
    return o[0] * uv[0] + o[1] * uv[1];
}

void parke_fit_contour_update(const ParkeFitContourSet *cs, ParkeFitLmModel *lmm,
                              const ParkePosef *pose, double focal, const double *unit,
                              const float lm[PARKE_NUM_LANDMARKS][2], const uint8_t *use,
                              int32_t chosen[PARKE_FIT_JAW_END])
{
    size_t nu = (size_t)cs->nunits + 1;
    double cx = 0, cy = 0;
    int nc = 0;
    for (int k = 27; k < 36; k++)          /* the nose: inside the contour */
        if (parke_fit_used(use, k))
            cx += lm[k][0], cy += lm[k][1], nc++;
    for (int k = 0; k < PARKE_FIT_JAW_END; k++) {
        double n[2], t[2], o[2];
        const double *bb = cs->obase[k], *bd = cs->odisp + k * nu * 3;
        chosen[k] = -1;
        if (cs->ncand[k] > 0 && nc > 0 && parke_fit_used(use, k)) {
            parke_fit_contour_frame(lm, use, k, n, t);
            double side = n[0] * (lm[k][0] - cx / nc) + n[1] * (lm[k][1] - cy / nc);
            o[0] = side < 0 ? -n[0] : n[0], o[1] = side < 0 ? -n[1] : n[1];
            double best = outward_score(pose, focal, bb, bd, cs->nunits, unit, o);
            for (int c = 0; c < cs->ncand[k]; c++) {
                const double *b = cs->base + (k * PARKE_FIT_MAX_CAND + c) * 3;
                const double *d = cs->disp + (k * PARKE_FIT_MAX_CAND + c) * nu * 3;
                double sc = outward_score(pose, focal, b, d, cs->nunits, unit, o);
                if (sc > best)
                    best = sc, bb = b, bd = d, chosen[k] = cs->vert[k][c];
            }
        }
        memcpy(lmm->base[k], bb, sizeof(lmm->base[k]));
        memcpy(lmm->disp + (size_t)k * lmm->nunits * 3, bd, sizeof(double) * 3 * (size_t)lmm->nunits);
    }
}
