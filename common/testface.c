#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "project.h"
#include "raster.h"
#include "testface.h"

typedef struct Canvas {
    int w, h;
    float *rgb;              /* 3 floats per pixel */
    float *z;
    const float (*lm)[2];
    ParkePlane depth;
    float colour[3], shade;
    int material;
} Canvas;

/* Cheap deterministic value noise in [0, 1). */
static float noise(int x, int y)
{
    uint32_t n = (uint32_t)x * 374761393u + (uint32_t)y * 668265263u;
    n = (n ^ (n >> 13)) * 1274126177u;
    return (float)((n ^ (n >> 16)) & 0xffff) / 65536.0f;
}

static float dist_to_polyline(const float (*lm)[2], int a, int b, float x, float y)
{
    float best = 1e9f;
    for (int i = a; i < b; i++) {
        float ax = lm[i][0], ay = lm[i][1], dx = lm[i + 1][0] - ax, dy = lm[i + 1][1] - ay;
        float t = ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy + 1e-6f);
        t = t < 0 ? 0 : t > 1 ? 1 : t;
        float ex = ax + t * dx - x, ey = ay + t * dy - y;
        best = fminf(best, sqrtf(ex * ex + ey * ey));
    }
    return best;
}

/* Features painted on top of the material colour: irises, brows, nostrils. */
static void features(const Canvas *c, float x, float y, float *rgb)
{
    const float (*lm)[2] = c->lm;
    float eye = hypotf(lm[45][0] - lm[36][0], lm[45][1] - lm[36][1]);
    if (c->material == PARKE_MAT_EYE) {
        for (int e = 0; e < 2; e++) {
            float cx = 0, cy = 0;
            for (int i = 0; i < 6; i++) {
                cx += lm[36 + 6 * e + i][0] / 6;
                cy += lm[36 + 6 * e + i][1] / 6;
            }
            float d = hypotf(x - cx, y - cy);
            if (d < 0.05f * eye)
                rgb[0] = rgb[1] = rgb[2] = 0.05f;
            else if (d < 0.11f * eye)
                rgb[0] = 0.35f, rgb[1] = 0.22f, rgb[2] = 0.12f;
        }
        return;
    }
    if (c->material != PARKE_MAT_SKIN)
        return;
    if (dist_to_polyline(lm, 17, 21, x, y) < 0.035f * eye || dist_to_polyline(lm, 22, 26, x, y) < 0.035f * eye)
        rgb[0] = 0.25f, rgb[1] = 0.17f, rgb[2] = 0.1f;
    for (int i = 32; i <= 34; i += 2)
        if (hypotf(x - lm[i][0], y - (lm[i][1] - 0.02f * eye)) < 0.035f * eye)
            rgb[0] = 0.3f, rgb[1] = 0.15f, rgb[2] = 0.12f;
}

static void span(void *vc, int y, int x0, int x1)
{
    Canvas *c = vc;
    for (int x = x0; x < x1; x++) {
        float z = (float)parke_plane_at(&c->depth, x, y);
        float *zb = &c->z[(size_t)y * c->w + x];
        if (z >= *zb)
            continue;
        *zb = z;
        float rgb[3], grain = 0.9f + 0.2f * noise(x / 2, y / 2);
        for (int k = 0; k < 3; k++)
            rgb[k] = c->colour[k];
        features(c, x + 0.5f, y + 0.5f, rgb);
        for (int k = 0; k < 3; k++)
            c->rgb[((size_t)y * c->w + x) * 3 + k] = rgb[k] * c->shade * grain;
    }
}

static const float material_rgb[PARKE_MAT_COUNT][3] = {
    [PARKE_MAT_SKIN] = { 0.86f, 0.66f, 0.52f }, [PARKE_MAT_LIP] = { 0.72f, 0.36f, 0.36f },
    [PARKE_MAT_EYE] = { 0.93f, 0.93f, 0.9f },   [PARKE_MAT_TEETH] = { 0.95f, 0.93f, 0.85f },
    [PARKE_MAT_MOUTH] = { 0.35f, 0.08f, 0.1f },  [PARKE_MAT_HAIR] = { 0.22f, 0.15f, 0.1f },
};

static void draw_triangle(Canvas *c, const ParkeScreenVertex *sv, const ParkeTriangle *t,
                          double scale)
{
    int32_t x[3], y[3], z[3];
    double p[3][3];
    for (int k = 0; k < 3; k++) {
        const ParkeScreenVertex *v = &sv[t->v[k]];
        x[k] = v->x;
        y[k] = v->y;
        z[k] = v->z >> 4;
        p[k][0] = v->x / 16.0;
        p[k][1] = v->y / 16.0;
        p[k][2] = v->z / 65536.0 * scale;
    }
    ParkeRasterTri rt;
    if (!parke_raster_setup(&rt, x, y, PARKE_SUBPIXEL_FRAC, c->w, c->h))
        return;
    parke_plane_init(&c->depth, &rt, z, 0);
    /* Lambert shading, light above-left in front; the outward normal of a
     * front-facing triangle is minus the cross product in this y-down frame */
    double a[3], b[3], n[3];
    for (int k = 0; k < 3; k++) {
        a[k] = p[1][k] - p[0][k];
        b[k] = p[2][k] - p[0][k];
    }
    n[0] = -(a[1] * b[2] - a[2] * b[1]);
    n[1] = -(a[2] * b[0] - a[0] * b[2]);
    n[2] = -(a[0] * b[1] - a[1] * b[0]);
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) + 1e-12;
    const double l[3] = { -0.4, -0.5, -0.768 };
    double lambert = (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) / len;
    c->shade = (float)(0.3 + 0.7 * fmax(0.0, lambert));
    c->material = t->material < PARKE_MAT_COUNT ? t->material : PARKE_MAT_SKIN;
    memcpy(c->colour, material_rgb[c->material], sizeof(c->colour));
    parke_raster_scan(&rt, span, c);
}

/* A soft patterned wall and dark shoulders, so the warp has something to move. */
static void background(Canvas *c, const ParkePosef *pose)
{
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            float *px = &c->rgb[((size_t)y * c->w + x) * 3];
            float stripe = 0.06f * (float)sin(x * 0.09) * (float)sin(y * 0.07);
            float g = 0.55f + 0.25f * y / c->h + stripe;
            px[0] = g * 0.75f;
            px[1] = g * 0.82f;
            px[2] = g * 0.9f;
            double dx = (x - pose->tx) / (170 * pose->scale), dy = (y - c->h) / (90 * pose->scale);
            if (dx * dx + dy * dy < 1.0) {
                px[0] = 0.2f;
                px[1] = 0.25f;
                px[2] = 0.4f + 0.05f * noise(x / 3, y / 3);
            }
            c->z[(size_t)y * c->w + x] = 1e30f;
        }
}

static void to_yuv420(const Canvas *c, ParkePicture *pic)
{
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            const float *p = &c->rgb[((size_t)y * c->w + x) * 3];
            double yv = 16 + 65.481 * p[0] + 128.553 * p[1] + 24.966 * p[2];
            pic->data[0][y * pic->stride[0] + x] = (uint8_t)fmin(235, fmax(16, yv + 0.5));
        }
    for (int y = 0; y < (c->h + 1) / 2; y++)
        for (int x = 0; x < (c->w + 1) / 2; x++) {
            double r = 0, g = 0, b = 0;
            int n = 0;
            for (int j = 2 * y; j < 2 * y + 2 && j < c->h; j++)
                for (int i = 2 * x; i < 2 * x + 2 && i < c->w; i++, n++) {
                    const float *p = &c->rgb[((size_t)j * c->w + i) * 3];
                    r += p[0];
                    g += p[1];
                    b += p[2];
                }
            r /= n, g /= n, b /= n;
            double cb = 128 - 37.797 * r - 74.203 * g + 112.0 * b;
            double cr = 128 + 112.0 * r - 93.786 * g - 18.214 * b;
            pic->data[1][y * pic->stride[1] + x] = (uint8_t)fmin(240, fmax(16, cb + 0.5));
            pic->data[2][y * pic->stride[2] + x] = (uint8_t)fmin(240, fmax(16, cr + 0.5));
        }
}

static void landmarks(const ParkeModel *m, const double *proj, float lm[PARKE_NUM_LANDMARKS][2])
{
    for (int i = 0; i < PARKE_NUM_LANDMARKS; i++) {
        const ParkeBinding *b = &m->landmarks[i];
        double x = 0, y = 0;
        for (int k = 0; k < 3; k++) {
            x += proj[3 * b->v[k]] * (b->w[k] / 65536.0);
            y += proj[3 * b->v[k] + 1] * (b->w[k] / 65536.0);
        }
        lm[i][0] = (float)x;
        lm[i][1] = (float)y;
    }
}

int parke_testface_draw(const ParkeModel *m, int w, int h, const ParkePosef *pose_in,
                        ParkePicture *pic, float lm[PARKE_NUM_LANDMARKS][2])
{
    return parke_testface_draw_au(m, w, h, pose_in, NULL, 0, pic, lm);
}

int parke_testface_draw_au(const ParkeModel *m, int w, int h, const ParkePosef *pose_in,
                           const int32_t *au_q12, int nau, ParkePicture *pic,
                           float lm[PARKE_NUM_LANDMARKS][2])
{
    if (!m || w < 64 || h < 64 || w > 4096 || h > 4096 || nau < 0 || nau > PARKE_MAX_UNITS ||
        (nau && !au_q12))
        return PARKE_ERR(EINVAL);
    double auf[PARKE_MAX_UNITS];
    for (int u = 0; u < nau; u++)
        auf[u] = au_q12[u] / 4096.0;
    /* frontal, centred a little above the middle, outer eye corners ~30 % of w apart */
    ParkePosef pose = { .tx = w * 0.5, .ty = h * 0.45, .scale = 0.3 * w / 90.0 };
    if (pose_in)
        pose = *pose_in;
    Canvas c = { .w = w, .h = h };
    ParkeVec3i *dv = malloc(sizeof(*dv) * m->nverts);
    ParkeScreenVertex *sv = malloc(sizeof(*sv) * m->nverts);
    double *proj = malloc(sizeof(double) * 3 * m->nverts);
    c.rgb = malloc(sizeof(float) * 3 * (size_t)w * h);
    c.z = malloc(sizeof(float) * (size_t)w * h);
    int ret = PARKE_ERR(ENOMEM);
    if (!dv || !sv || !proj || !c.rgb || !c.z || (ret = parke_picture_alloc(pic, w, h)) < 0)
        goto end;
    ParkePose fixed;
    parke_pose_quantise(&pose, &fixed);
    parke_deform(m, au_q12, nau, dv);
    if ((ret = parke_project(dv, (int)m->nverts, &fixed, 0, sv)) < 0)
        goto end;
    parke_project_ref(m, nau ? auf : NULL, nau, &pose, 0, proj);
    landmarks(m, proj, lm);
    c.lm = (const float(*)[2])lm;
    background(&c, &pose);
    for (uint32_t t = 0; t < m->ntris; t++)
        draw_triangle(&c, sv, &m->tris[t], pose.scale);
    to_yuv420(&c, pic);
end:
    if (ret < 0)
        parke_picture_free(pic);
    free(dv);
    free(sv);
    free(proj);
    free(c.rgb);
    free(c.z);
    return ret;
}
