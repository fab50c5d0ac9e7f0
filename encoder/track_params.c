#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "keyframe_select.h"
#include "parke/common.h"
#include "project.h"
#include "track_params.h"

#define NPOSE 6
#define NPARAM (NPOSE + PARKE_MAX_UNITS)

struct ParkeTrackParams {
    const ParkeModel *m;
    ParkeFitModel *fm;         /* m's parts of the per-frame fit, made once */
    ParkeTrackSettings s;
    int have;                  /* prev and the filter state are valid */
    ParkeFitResult prev;       /* last raw fit: the warm start */
    double x[NPARAM], dx[NPARAM];   /* filtered value and speed, per parameter */
    uint8_t bypass[PARKE_MAX_UNITS];
    double face_w;             /* pixels, for tx/ty speed units */
    int eye_unit[2];           /* AU45L, AU45R (model index), -1: none */
    double key_ear[2], key_au45[2];   /* the keyframe's; key_ear 0: not set */
};

void parke_track_default_settings(ParkeTrackSettings *s)
{
    parke_fit_default_settings(&s->fit);
    s->fit.fit_su = 0;
    s->fit.max_iter = 20;
    /* a quarter of the photo fit's pull of the AUs to 0 (sigma 0.5): the
     * keyframe is neutral, the frames of a talk are not (with the landmark
     * filter's 1 Hz: bench-live face box +0.05 dB on franck, GRID better) */
    s->fit.sigma_au = 1.0;
    s->smooth = 1;
    s->rate = 25;
    s->min_cutoff = 3;
    s->beta = 2;
    s->d_cutoff = 2;
    s->eyes_ear = 1;
    s->ear_shut = 0.6;
    s->ear_open = 0.9;
}

int parke_track_params_new(ParkeTrackParams **out, const ParkeModel *specific,
                           const ParkeTrackSettings *s)
{
    *out = NULL;
    ParkeTrackSettings def;
    if (!s) {
        parke_track_default_settings(&def);
        s = &def;
    }
    if (!specific || !(s->rate > 0) || !(s->min_cutoff > 0) || !(s->beta >= 0) ||
        !(s->d_cutoff > 0) || specific->nunits > PARKE_MAX_UNITS ||
        !(s->ear_shut > 0 && s->ear_shut < s->ear_open))
        return PARKE_ERR(EINVAL);
    ParkeTrackParams *t = calloc(1, sizeof(*t));
    if (!t)
        return PARKE_ERR(ENOMEM);
    t->m = specific;
    int ret = parke_fit_model_new(&t->fm, specific);
    if (ret) {
        free(t);
        return ret;
    }
    t->s = *s;
    t->s.fit.init = NULL;
    for (uint32_t u = 0; u < specific->nunits; u++)
        t->bypass[u] = !strncmp(specific->units[u].name, "AU45", 4);
    t->eye_unit[0] = parke_model_find_unit(specific, "AU45L");
    t->eye_unit[1] = parke_model_find_unit(specific, "AU45R");
    *out = t;
    return 0;
}

void parke_track_params_free(ParkeTrackParams **t)
{
    if (*t)
        parke_fit_model_free(&(*t)->fm);
    free(*t);
    *t = NULL;
}

void parke_track_params_reset(ParkeTrackParams *t)
{
    t->have = 0;
}

int parke_track_params_set_eyes(ParkeTrackParams *t, const float key_lm[PARKE_NUM_LANDMARKS][2],
                                const ParkeFitResult *key_fit)
{
    if (!t || !key_lm || !key_fit)
        return PARKE_ERR(EINVAL);
    parke_eye_aspect_ratios(key_lm, t->key_ear);
    for (int e = 0; e < 2; e++) {
        int u = t->eye_unit[e];
        if (t->key_ear[e] < 0.1 || u < 0)
            t->key_ear[e] = 0;
        else
            t->key_au45[e] = fmin(fmax(key_fit->unit[u], t->m->units[u].min / 4096.0),
                                  t->m->units[u].max / 4096.0);
    }
    /* the fit opens the lids as far as the keyframe's (below 0 when they
     * were fitted to the person, live_eyes.c), not further */
    t->s.fit.au_min = fmin(0, fmin(t->key_au45[0], t->key_au45[1]));
    return 0;
}

/* AU45L/R from the eyes' opening against the keyframe's (header). */
static void eyes_from_ear(const ParkeTrackParams *t, const float (*lm)[2], ParkeFitResult *out)
{
    double ear[2];
    parke_eye_aspect_ratios(lm, ear);
    for (int e = 0; e < 2; e++) {
        if (!(t->key_ear[e] > 0))
            continue;
        double r = ear[e] / t->key_ear[e];
        double shut = (t->s.ear_open - r) / (t->s.ear_open - t->s.ear_shut);
        shut = shut < 0 ? 0 : shut > 1 ? 1 : shut;
        int u = t->eye_unit[e];
        out->unit[u] = t->key_au45[e] + (t->m->units[u].max / 4096.0 - t->key_au45[e]) * shut;
    }
}

/* Parameters in the units the speeds are measured in (header). */
static void to_vector(const ParkeTrackParams *t, const ParkeFitResult *f, double *v)
{
    double k = 180 / M_PI;
    v[0] = f->pose.yaw * k;
    v[1] = f->pose.pitch * k;
    v[2] = f->pose.roll * k;
    v[3] = f->pose.tx * 100 / t->face_w;
    v[4] = f->pose.ty * 100 / t->face_w;
    v[5] = log(f->pose.scale) * 100;
    for (uint32_t u = 0; u < t->m->nunits; u++)
        v[NPOSE + u] = f->unit[u] * 100;
}

static void from_vector(const ParkeTrackParams *t, const double *v, ParkeFitResult *f)
{
    double k = M_PI / 180;
    f->pose.yaw = v[0] * k;
    f->pose.pitch = v[1] * k;
    f->pose.roll = v[2] * k;
    f->pose.tx = v[3] * t->face_w / 100;
    f->pose.ty = v[4] * t->face_w / 100;
    f->pose.scale = exp(v[5] / 100);
    for (uint32_t u = 0; u < t->m->nunits; u++)
        f->unit[u] = v[NPOSE + u] / 100;
}

static double alpha(double cutoff, double rate)
{
    double tau = 1 / (2 * M_PI * cutoff);
    return 1 / (1 + tau * rate);
}

/* One-euro step over every parameter (Casiez et al. 2012). */
static void filter(ParkeTrackParams *t, const double *v)
{
    int n = NPOSE + (int)t->m->nunits;
    double ad = alpha(t->s.d_cutoff, t->s.rate);
    for (int i = 0; i < n; i++) {
        if (i >= NPOSE && t->bypass[i - NPOSE]) {
            t->x[i] = v[i];
            continue;
        }
        double d = (v[i] - t->x[i]) * t->s.rate;
        t->dx[i] += ad * (d - t->dx[i]);
        double a = alpha(t->s.min_cutoff + t->s.beta * fabs(t->dx[i]), t->s.rate);
        t->x[i] += a * (v[i] - t->x[i]);
    }
}

int parke_track_params_frame(ParkeTrackParams *t, const float lm[PARKE_NUM_LANDMARKS][2],
                             const float (*eye_lm)[2], ParkeFitResult *raw, ParkeFitResult *out)
{
    ParkeFitSettings fs = t->s.fit;
    fs.init = t->have ? &t->prev : NULL;
    ParkeFitResult fit;
    int ret = parke_fit_landmarks_with(t->fm, lm, &fs, &fit);
    if (ret < 0) {
        t->have = 0;
        return ret;
    }
    if (raw)
        *raw = fit;
    *out = fit;
    if (t->s.smooth) {
        double v[NPARAM];
        if (!t->have) {
            t->face_w = hypot(lm[16][0] - lm[0][0], lm[16][1] - lm[0][1]);
            if (!(t->face_w > 1))
                t->face_w = 1;
        }
        to_vector(t, &fit, v);
        if (!t->have) {
            memcpy(t->x, v, sizeof(v));
            memset(t->dx, 0, sizeof(t->dx));
        } else {
            filter(t, v);
        }
        from_vector(t, t->x, out);
    }
    if (t->s.eyes_ear)
        eyes_from_ear(t, eye_lm ? eye_lm : lm, out);
    t->prev = fit;
    t->have = 1;
    return 0;
}
