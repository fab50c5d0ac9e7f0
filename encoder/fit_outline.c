/* The cranium of the specific model sized to the head's outline in the
 * photo (docs/fitting.md, "(4b) Cranium").  The landmarks stop at the
 * brows, so above them the specific model is the generic head; a person
 * whose head and hair are larger keeps the rest outside the mesh, in the
 * rubber-sheet ring, which does not follow the head's turns. */
#include <math.h>
#include <stdlib.h>

#include "fit_internal.h"
#include "parke/common.h"
#include "project.h"

#define RAMP_MM 40.0      /* the scale grows from the brows' top over this */
#define T_LO 0.9          /* outline search along a ray, times the ring distance */
#define T_HI 1.4
#define T_STEP 0.01
#define T_HALF 0.08       /* half width of the step edge measured */
#define MIN_STEP 24       /* |dY| + |dCb| + |dCr| of a step that counts */
#define MIN_RAYS 5

static double vy(const ParkeModel *m, int v)
{
    return m->verts[v].y / 65536.0;
}

/* The model y (mm, y down) where the scale starts: the top of the
 * landmarks' vertices, so that the keyframe's landmarks do not move. */
static double ramp_start(const ParkeModel *m)
{
    double top = HUGE_VAL;
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++)
        for (int j = 0; j < 3; j++)
            if (m->landmarks[k].w[j])
                top = fmin(top, vy(m, m->landmarks[k].v[j]));
    return top;
}

static double weight(double y, double y0)
{
    double w = (y0 - y) / RAMP_MM;
    return w < 0 ? 0 : w > 1 ? 1 : w;
}

/* Vertex v at pose, orthographic (the outline and the cranium's scale are
 * measured in the camera plane). */
static void project(const ParkePosef *pose, const ParkeModel *m, int v, double uv[2])
{
    double p[3] = { m->verts[v].x / 65536.0, m->verts[v].y / 65536.0, m->verts[v].z / 65536.0 };
    (void)parke_fit_project(pose, 0, p, uv, NULL, NULL);   /* orthographic: never fails */
}

/* The projected centroid of the ring: the centre of the scale. */
static void ring_centre(const ParkePosef *pose, const ParkeModel *m, double c[2])
{
    c[0] = c[1] = 0;
    for (uint32_t k = 0; k < m->nring; k++) {
        double uv[2];
        project(pose, m, m->ring[k], uv);
        c[0] += uv[0] / m->nring, c[1] += uv[1] / m->nring;
    }
}

/* Colour at a point (nearest pixel), 0 outside the picture. */
static int colour(const ParkePicture *pic, double x, double y, int c[3])
{
    int ix = (int)floor(x), iy = (int)floor(y);
    if (ix < 0 || iy < 0 || ix >= pic->w || iy >= pic->h)
        return 0;
    c[0] = pic->data[0][iy * pic->stride[0] + ix];
    c[1] = pic->data[1][(iy / 2) * pic->stride[1] + ix / 2];
    c[2] = pic->data[2][(iy / 2) * pic->stride[2] + ix / 2];
    return 1;
}

/* Along the ray c + t (p - c): the t of the strongest colour step between
 * T_LO and T_HI inside the picture, or 0 when there is none. */
static double outline_along(const ParkePicture *pic, const double c[2], const double p[2])
{
    enum { N = (int)((T_HI - T_LO + 2 * T_HALF) / T_STEP) + 2 };
    int col[N][3], half = (int)lround(T_HALF / T_STEP);
    int n = 0;   /* the samples up to the picture's edge */
    for (; n < N; n++) {
        double t = T_LO - T_HALF + n * T_STEP;
        if (!colour(pic, c[0] + t * (p[0] - c[0]), c[1] + t * (p[1] - c[1]), col[n]))
            break;
    }
    double best = 0, bt = 0;
    for (int i = half; i + half <= n; i++) {
        int s = 0;
        for (int a = 0; a < 3; a++) {
            int in = 0, out = 0;
            for (int j = 0; j < half; j++)
                in += col[i - 1 - j][a], out += col[i + j][a];
            s += abs(in - out);
        }
        double step = (double)s / half;
        if (step > best)
            best = step, bt = T_LO - T_HALF + i * T_STEP;
    }
    return best >= MIN_STEP ? bt : 0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int parke_fit_outline_ratio(const ParkeModel *m, const ParkePosef *pose,
                            const ParkePicture *pic, double *ratio)
{
    if (!m || !pose || !pic || !ratio || !m->nring || !(pose->scale > 0))
        return PARKE_ERR(EINVAL);
    *ratio = 1;
    double c[2], *t = malloc(sizeof(double) * m->nring);
    if (!t)
        return PARKE_ERR(ENOMEM);
    ring_centre(pose, m, c);
    double y0 = ramp_start(m);
    int n = 0;
    for (uint32_t k = 0; k < m->nring; k++) {
        int v = m->ring[k];
        double uv[2];
        if (weight(vy(m, v), y0) < 1)   /* the crown and the dome only */
            continue;
        project(pose, m, v, uv);
        double tk = outline_along(pic, c, uv);
        if (tk > 0)
            t[n++] = tk;
    }
    if (n >= MIN_RAYS) {
        qsort(t, (size_t)n, sizeof(double), cmp_double);
        *ratio = n % 2 ? t[n / 2] : (t[n / 2 - 1] + t[n / 2]) / 2;
    }
    free(t);
    return n >= MIN_RAYS ? 0 : PARKE_ERR_DATA;
}

int parke_fit_scale_cranium(ParkeModel *m, const ParkePosef *pose, double k)
{
    if (!m || !pose || !m->nring || !(pose->scale > 0) || !(k > 0.5 && k < 2))
        return PARKE_ERR(EINVAL);
    int32_t *out = malloc(sizeof(int32_t) * 3 * m->nverts);
    if (!out)
        return PARKE_ERR(ENOMEM);
    double r[9], c[2];
    parke_fit_rotation(pose->yaw, pose->pitch, pose->roll, r, NULL);
    ring_centre(pose, m, c);
    /* the centre in the camera plane, mm from the projected origin */
    double cx = (c[0] - pose->tx) / pose->scale, cy = (c[1] - pose->ty) / pose->scale;
    double y0 = ramp_start(m);
    int ret = 0;
    for (uint32_t i = 0; i < m->nverts && !ret; i++) {
        double f = 1 + (k - 1) * weight(vy(m, (int)i), y0);
        double p[3] = { m->verts[i].x / 65536.0, m->verts[i].y / 65536.0, m->verts[i].z / 65536.0 };
        double q[3];
        for (int a = 0; a < 3; a++)
            q[a] = r[3 * a] * p[0] + r[3 * a + 1] * p[1] + r[3 * a + 2] * p[2];
        q[0] = cx + (q[0] - cx) * f;
        q[1] = cy + (q[1] - cy) * f;
        for (int a = 0; a < 3 && !ret; a++) {   /* R^T q: back to the model frame */
            double v = f == 1 ? p[a] * 65536 : (r[a] * q[0] + r[3 + a] * q[1] + r[6 + a] * q[2]) * 65536;
            if (!(fabs(v) <= PARKE_COORD_LIMIT))
                ret = PARKE_ERR_LIMIT;
            out[3 * i + a] = (int32_t)floor(v + 0.5);
        }
    }
    for (uint32_t i = 0; i < m->nverts && !ret; i++)
        m->verts[i].x = out[3 * i], m->verts[i].y = out[3 * i + 1], m->verts[i].z = out[3 * i + 2];
    free(out);
    return ret;
}
