/*
 * One-euro landmark filter (see landmark_filter.h).  Per point and frame:
 *   v  = (x - x_prev_filtered) * rate / face_size    (face sizes per second)
 *   v' = lowpass(v, d_cutoff)
 *   fc = min_cutoff + beta * max(0, |v'| - own_floor, |v'_face| - face_floor)
 *   x' = lowpass(x, fc)
 * with lowpass(x, fc): y += alpha (x - y), alpha = 1 / (1 + rate / (2 pi fc)).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "landmark_filter.h"

#define NPTS PARKE_FILTER_POINTS

struct ParkeLandmarkFilter {
    ParkeLandmarkFilterSettings s;
    int primed;
    double x[NPTS][2], dx[NPTS][2];  /* filtered positions and speeds */
    double cx[2], cdx[2];            /* the same for the face centre */
};

void parke_landmark_filter_default_settings(ParkeLandmarkFilterSettings *s)
{
    s->rate = 25;
    s->min_cutoff = 1.0;
    s->beta = 60;
    s->d_cutoff = 2.0;
    s->own_floor = 0.3;
    s->face_floor = 0.1;
}

int parke_landmark_filter_new(ParkeLandmarkFilter **out, const ParkeLandmarkFilterSettings *s)
{
    ParkeLandmarkFilterSettings def;
    *out = NULL;
    if (!s)
        parke_landmark_filter_default_settings(&def), s = &def;
    if (!(s->rate > 0 && s->rate < 1e4) || !(s->min_cutoff > 0 && s->min_cutoff < 1e6) ||
        !(s->beta >= 0 && s->beta < 1e6) || !(s->d_cutoff > 0 && s->d_cutoff < 1e6) ||
        !(s->own_floor >= 0 && s->own_floor < 1e6) || !(s->face_floor >= 0 && s->face_floor < 1e6))
        return PARKE_ERR(EINVAL);
    ParkeLandmarkFilter *f = calloc(1, sizeof(*f));
    if (!f)
        return PARKE_ERR(ENOMEM);
    f->s = *s;
    *out = f;
    return 0;
}

void parke_landmark_filter_free(ParkeLandmarkFilter **f)
{
    if (f) {
        free(*f);
        *f = NULL;
    }
}

void parke_landmark_filter_reset(ParkeLandmarkFilter *f)
{
    f->primed = 0;
}

static double alpha(double rate, double cutoff)
{
    return 1.0 / (1.0 + rate / (2 * 3.14159265358979323846 * cutoff));
}

/* Update a speed estimate from the new sample; returns its magnitude. */
static double speed(double *d, const double *prev, const double *now, double k, double a)
{
    for (int c = 0; c < 2; c++)
        d[c] += a * ((now[c] - prev[c]) * k - d[c]);
    return hypot(d[0], d[1]);
}

void parke_landmark_filter_apply(ParkeLandmarkFilter *f, const float in[NPTS][2],
                                 float face_size, float out[NPTS][2])
{
    const ParkeLandmarkFilterSettings *s = &f->s;
    double c[2] = { 0, 0 };
    for (int i = 0; i < NPTS; i++)
        c[0] += in[i][0] / (double)NPTS, c[1] += in[i][1] / (double)NPTS;
    if (!f->primed || !(face_size > 0)) {
        for (int i = 0; i < NPTS; i++) {
            f->x[i][0] = out[i][0] = in[i][0];
            f->x[i][1] = out[i][1] = in[i][1];
            f->dx[i][0] = f->dx[i][1] = 0;
        }
        memcpy(f->cx, c, sizeof(c));
        f->cdx[0] = f->cdx[1] = 0;
        f->primed = 1;
        return;
    }
    double k = s->rate / face_size, ad = alpha(s->rate, s->d_cutoff);
    double vface = speed(f->cdx, f->cx, c, k, ad) - s->face_floor;
    memcpy(f->cx, c, sizeof(c));
    for (int i = 0; i < NPTS; i++) {
        double x[2] = { in[i][0], in[i][1] };
        double v = speed(f->dx[i], f->x[i], x, k, ad) - s->own_floor;
        double vmax = v > vface ? v : vface;
        double a = alpha(s->rate, s->min_cutoff + s->beta * (vmax > 0 ? vmax : 0));
        for (int d = 0; d < 2; d++) {
            f->x[i][d] += a * (x[d] - f->x[i][d]);
            out[i][d] = (float)f->x[i][d];
        }
    }
}
