/*
 * A small synthetic face model for the fitting tests and benchmark: a bumpy
 * half-ellipsoid grid (x right, y down, z away from the camera, mm) with the
 * 68 landmarks bound to grid triangles, two AUs (AU26 jaw drop, AU12 lip
 * corners) and two SUs (face width, face length + nose).  Header-only.
 */
#ifndef PARKE_SYNTH_FACE_H
#define PARKE_SYNTH_FACE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "project.h"

#ifndef PI
#define PI 3.14159265358979323846
#endif

#define SG 41
#define SNV (SG * SG)
#define SNT (2 * (SG - 1) * (SG - 1))

static const float synth_face68[68][2] = {
    {0}, {0}, {0}, {0}, {0}, {0}, {0}, {0}, {0}, {0}, {0}, {0}, {0}, {0}, {0}, {0}, {0},
    {-55, -40}, {-45, -46}, {-34, -48}, {-23, -46}, {-12, -42},
    {12, -42}, {23, -46}, {34, -48}, {45, -46}, {55, -40},
    {0, -28}, {0, -18}, {0, -8}, {0, 2},
    {-14, 10}, {-7, 12}, {0, 13}, {7, 12}, {14, 10},
    {-45, -22}, {-35, -27}, {-25, -27}, {-15, -22}, {-25, -17}, {-35, -17},
    {15, -22}, {25, -27}, {35, -27}, {45, -22}, {35, -17}, {25, -17},
    {-25, 38}, {-16, 33}, {-7, 31}, {0, 32}, {7, 31}, {16, 33}, {25, 38},
    {16, 44}, {7, 47}, {0, 48}, {-7, 47}, {-16, 44},
    {-20, 38}, {-8, 36}, {0, 36}, {8, 36}, {20, 38}, {8, 40}, {0, 40}, {-8, 40},
};

static inline double surface_z(double x, double y)
{
    double r = 1 - (x / 85) * (x / 85) - (y / 100) * (y / 100);
    return -60 * sqrt(fmax(0.05, r)) - 18 * exp(-((x / 10) * (x / 10) + ((y + 5) / 18) * ((y + 5) / 18)));
}

typedef struct Synth {
    ParkeModel m;
    ParkeVec3i verts[SNV];
    ParkeTriangle tris[SNT];
    ParkeUnit units[4];
    ParkeDisplacement disp[4][SNV];
} Synth;

static inline int32_t q16(double v)
{
    return (int32_t)lround(v * 65536);
}

/* Bind a landmark at (x, y) to the grid triangle under it. */
static inline void bind(Synth *s, int k, double x, double y)
{
    double step = 160.0 / (SG - 1), gx = (x + 80) / step, gy = (y + 80) / step;
    int cx = (int)floor(gx), cy = (int)floor(gy);
    double fx = gx - cx, fy = gy - cy;
    int a = cy * SG + cx, b = a + 1, c = a + SG, d = c + 1;
    ParkeBinding *bd = &s->m.landmarks[k];
    double w[3];
    int v[3];
    if (fx >= fy) {          /* triangle a, b, d */
        v[0] = a, v[1] = b, v[2] = d, w[0] = 1 - fx, w[1] = fx - fy, w[2] = fy;
    } else {                 /* triangle a, d, c */
        v[0] = a, v[1] = d, v[2] = c, w[0] = 1 - fy, w[1] = fx, w[2] = fy - fx;
    }
    int32_t w0 = (int32_t)lround(w[1] * 65536), w1 = (int32_t)lround(w[2] * 65536);
    bd->v[0] = (uint16_t)v[0], bd->v[1] = (uint16_t)v[1], bd->v[2] = (uint16_t)v[2];
    bd->w[1] = w0, bd->w[2] = w1, bd->w[0] = 65536 - w0 - w1;
}

static inline void add_unit(Synth *s, int u, const char *name, int kind, int32_t lo, int32_t hi)
{
    ParkeUnit *unit = &s->units[u];
    snprintf(unit->name, sizeof(unit->name), "%s", name);
    unit->kind = (uint8_t)kind;
    unit->min = lo, unit->max = hi;
    unit->count = SNV;
    unit->d = s->disp[u];
    for (int i = 0; i < SNV; i++) {
        double x = s->verts[i].x / 65536.0, y = s->verts[i].y / 65536.0;
        double dx = 0, dy = 0, dz = 0;
        if (u == 0)               /* AU26: jaw drop below the upper lip */
            dy = 12 * fmin(fmax((y - 35) / 10, 0), 1);
        else if (u == 1)          /* AU12: lip corners out and up */
            dx = 6 * x / 25 * exp(-((fabs(x) - 25) * (fabs(x) - 25) + (y - 38) * (y - 38)) / 200),
            dy = -4 * exp(-((fabs(x) - 25) * (fabs(x) - 25) + (y - 38) * (y - 38)) / 200);
        else if (u == 2)          /* SU: face width */
            dx = 0.12 * x;
        else                      /* SU: longer face and nose */
            dy = 0.1 * y, dz = -6 * exp(-(x * x + (y + 5) * (y + 5)) / 300);
        s->disp[u][i] = (ParkeDisplacement){(uint16_t)i, q16(dx), q16(dy), q16(dz)};
    }
}

static inline void make_synth(Synth *s)
{
    memset(s, 0, sizeof(*s));
    double step = 160.0 / (SG - 1);
    for (int y = 0; y < SG; y++)
        for (int x = 0; x < SG; x++) {
            double px = -80 + step * x, py = -80 + step * y;
            s->verts[y * SG + x] = (ParkeVec3i){q16(px), q16(py), q16(surface_z(px, py))};
        }
    int t = 0;
    for (int y = 0; y + 1 < SG; y++)
        for (int x = 0; x + 1 < SG; x++) {
            uint16_t a = (uint16_t)(y * SG + x), b = (uint16_t)(a + 1), c = (uint16_t)(a + SG),
                     d = (uint16_t)(c + 1);
            s->tris[t++] = (ParkeTriangle){{a, b, d}, PARKE_MAT_SKIN};
            s->tris[t++] = (ParkeTriangle){{a, d, c}, PARKE_MAT_SKIN};
        }
    snprintf(s->m.name, sizeof(s->m.name), "synthetic");
    s->m.nverts = SNV, s->m.verts = s->verts;
    s->m.ntris = SNT, s->m.tris = s->tris;
    for (int k = 0; k < 68; k++) {
        double x = synth_face68[k][0], y = synth_face68[k][1];
        if (k < 17) {
            double tt = k / 16.0;
            x = -66 * cos(PI * tt), y = -20 + 70 * sin(PI * tt);
        }
        bind(s, k, x, y);
    }
    add_unit(s, 0, "AU26", PARKE_UNIT_AU, 0, 4096);
    add_unit(s, 1, "AU12", PARKE_UNIT_AU, 0, 4096);
    add_unit(s, 2, "SU_width", PARKE_UNIT_SU, -4096, 4096);
    add_unit(s, 3, "SU_length", PARKE_UNIT_SU, -4096, 4096);
    s->m.nunits = 4, s->m.units = s->units;
}

/* Landmarks of model m with unit intensities at pose, via the renderer's
 * float reference (independent of the fitting code), plus noise. */
static inline int synth_landmarks(const ParkeModel *m, const double *unit, const ParkePosef *pose,
                            double noise, unsigned seed, float lm[68][2])
{
    double *v = malloc(sizeof(double) * 3 * m->nverts);
    if (!v)
        return -1;
    for (uint32_t i = 0; i < m->nverts; i++) {
        v[3 * i] = m->verts[i].x / 65536.0;
        v[3 * i + 1] = m->verts[i].y / 65536.0;
        v[3 * i + 2] = m->verts[i].z / 65536.0;
    }
    for (uint32_t u = 0; u < m->nunits; u++)
        for (uint32_t j = 0; j < m->units[u].count; j++) {
            const ParkeDisplacement *d = &m->units[u].d[j];
            v[3 * d->vertex] += unit[u] * d->dx / 65536.0;
            v[3 * d->vertex + 1] += unit[u] * d->dy / 65536.0;
            v[3 * d->vertex + 2] += unit[u] * d->dz / 65536.0;
        }
    for (int k = 0; k < 68; k++) {
        const ParkeBinding *b = &m->landmarks[k];
        double p[3] = {0, 0, 0}, out[3];
        for (int j = 0; j < 3; j++)
            for (int a = 0; a < 3; a++)
                p[a] += b->w[j] / 65536.0 * v[3 * b->v[j] + a];
        parke_project_point_ref(p, pose, 0, out);
        for (int a = 0; a < 2; a++) {
            seed = seed * 1103515245u + 12345u;
            double g = ((seed >> 8) & 0xffff) / 65536.0 - 0.5;   /* uniform, var 1/12 */
            lm[k][a] = (float)(out[a] + noise * g * sqrt(12.0));
        }
    }
    free(v);
    return 0;
}

#endif
