/*
 * A small synthetic head for renderer tests and benchmarks (no shared
 * data): an ellipsoid with a nose bump, a "jaw" AU, a MOUTH-material patch
 * behind the right ear, and the frontal silhouette as the warp ring.  Also a
 * procedural keyframe texture.  Header-only, static functions.
 */
#ifndef PARKE_SYNTH_HEAD_H
#define PARKE_SYNTH_HEAD_H

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "parke/common.h"

#define SYNTH_NLAT 18
#define SYNTH_NLON 28
#define SYNTH_PI 3.14159265358979323846

static inline int synth_vid(int i, int j)
{
    /* i = 1..NLAT-1 rings, j = 0..NLON-1; 0 = top pole, last = bottom pole */
    if (i == 0)
        return 0;
    if (i == SYNTH_NLAT)
        return 1 + (SYNTH_NLAT - 1) * SYNTH_NLON;
    return 1 + (i - 1) * SYNTH_NLON + (j % SYNTH_NLON);
}

static inline void synth_tri(ParkeModel *m, int a, int b, int c, double th, double ph)
{
    ParkeTriangle *t = &m->tris[m->ntris++];
    const ParkeVec3i *A = &m->verts[a], *B = &m->verts[b], *C = &m->verts[c];
    double ux = B->x - A->x, uy = B->y - A->y, uz = B->z - A->z;
    double vx = C->x - A->x, vy = C->y - A->y, vz = C->z - A->z;
    double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    double cx = A->x + B->x + C->x, cy = A->y + B->y + C->y, cz = A->z + B->z + C->z;
    /* front-facing (outward towards -z) must have positive screen area */
    int swap = nx * cx + ny * cy + nz * cz > 0;
    t->v[0] = (uint16_t)a;
    t->v[1] = (uint16_t)(swap ? c : b);
    t->v[2] = (uint16_t)(swap ? b : c);
    double deg = ph * 180 / SYNTH_PI, tdeg = th * 180 / SYNTH_PI;
    t->material = deg > 105 && deg < 135 && tdeg > 75 && tdeg < 105 ? PARKE_MAT_MOUTH
                  : PARKE_MAT_SKIN;
}

static inline int32_t synth_q16(double mm)
{
    return (int32_t)floor(mm * 65536 + 0.5);
}

/* Build the model; free with synth_head_free. */
static inline ParkeModel *synth_head(void)
{
    const double rx = 70, ry = 90, rz = 80;
    ParkeModel *m = calloc(1, sizeof(*m));
    int nv = 2 + (SYNTH_NLAT - 1) * SYNTH_NLON;
    m->verts = calloc((size_t)nv, sizeof(*m->verts));
    m->tris = calloc((size_t)2 * SYNTH_NLAT * SYNTH_NLON, sizeof(*m->tris));
    m->ring = calloc((size_t)2 * SYNTH_NLAT, sizeof(*m->ring));
    m->units = calloc(1, sizeof(*m->units));
    m->units[0].d = calloc((size_t)nv, sizeof(*m->units[0].d));
    strcpy(m->name, "synthetic");
    m->nverts = (uint32_t)nv;
    for (int i = 0; i <= SYNTH_NLAT; i++)
        for (int j = 0; j < ((i == 0 || i == SYNTH_NLAT) ? 1 : SYNTH_NLON); j++) {
            double th = SYNTH_PI * i / SYNTH_NLAT, ph = 2 * SYNTH_PI * j / SYNTH_NLON;
            double x = rx * sin(th) * sin(ph), y = -ry * cos(th), z = -rz * sin(th) * cos(ph);
            /* nose: a bump around the front centre */
            double d2 = (th - SYNTH_PI / 2) * (th - SYNTH_PI / 2) + (ph < SYNTH_PI ? ph * ph
                         : (2 * SYNTH_PI - ph) * (2 * SYNTH_PI - ph));
            z -= 25 * exp(-d2 / 0.03);
            ParkeVec3i *v = &m->verts[synth_vid(i, j)];
            v->x = synth_q16(x);
            v->y = synth_q16(y);
            v->z = synth_q16(z);
        }
    for (int i = 0; i < SYNTH_NLAT; i++)
        for (int j = 0; j < SYNTH_NLON; j++) {
            double th = SYNTH_PI * (i + 0.5) / SYNTH_NLAT, ph = 2 * SYNTH_PI * (j + 0.5) / SYNTH_NLON;
            int a = synth_vid(i, j), b = synth_vid(i, j + 1);
            int c = synth_vid(i + 1, j), d = synth_vid(i + 1, j + 1);
            if (i > 0)
                synth_tri(m, a, b, d, th, ph);
            if (i < SYNTH_NLAT - 1)
                synth_tri(m, a, d, c, th, ph);
        }
    /* ring: the phi = 90 meridian down, the phi = 270 meridian up */
    m->ring[m->nring++] = (uint16_t)synth_vid(0, 0);
    for (int i = 1; i < SYNTH_NLAT; i++)
        m->ring[m->nring++] = (uint16_t)synth_vid(i, SYNTH_NLON / 4);
    m->ring[m->nring++] = (uint16_t)synth_vid(SYNTH_NLAT, 0);
    for (int i = SYNTH_NLAT - 1; i >= 1; i--)
        m->ring[m->nring++] = (uint16_t)synth_vid(i, 3 * SYNTH_NLON / 4);
    /* AU26: vertices below the middle move down by up to 12 mm */
    ParkeUnit *u = &m->units[0];
    strcpy(u->name, "AU26");
    u->kind = PARKE_UNIT_AU;
    u->min = 0;
    u->max = 4096;
    for (int v = 0; v < nv; v++)
        if (m->verts[v].y > synth_q16(30)) {
            ParkeDisplacement *d = &u->d[u->count++];
            d->vertex = (uint16_t)v;
            d->dy = synth_q16(12.0 * (m->verts[v].y - synth_q16(30)) / synth_q16(60));
        }
    m->nunits = 1;
    return m;
}

static inline void synth_head_free(ParkeModel *m)
{
    if (!m)
        return;
    free(m->verts);
    free(m->tris);
    free(m->ring);
    free(m->units[0].d);
    free(m->units);
    free(m);
}

/* A procedural keyframe: smooth shading, a checker and stripes, chroma ramps. */
static inline void synth_texture(ParkePicture *p)
{
    for (int y = 0; y < p->h; y++)
        for (int x = 0; x < p->w; x++) {
            int v = 60 + (x * 97 / p->w) + (y * 53 / p->h) + ((((x >> 3) ^ (y >> 3)) & 1) ? 40 : 0);
            v += (int)(20 * sin(x * 0.21) * cos(y * 0.17));
            p->data[0][y * p->stride[0] + x] = (uint8_t)(v < 16 ? 16 : v > 235 ? 235 : v);
        }
    for (int y = 0; y < (p->h + 1) / 2; y++)
        for (int x = 0; x < (p->w + 1) / 2; x++) {
            p->data[1][y * p->stride[1] + x] = (uint8_t)(90 + (x * 60) / p->w + ((y >> 2) & 1) * 8);
            p->data[2][y * p->stride[2] + x] = (uint8_t)(100 + (y * 70) / p->h);
        }
}

#endif
