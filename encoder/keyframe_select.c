#include <math.h>
#include <string.h>

#include "keyframe_select.h"

void parke_keyframe_default_settings(ParkeKeyframeSettings *s)
{
    s->sigma_angle = 10;
    s->ear_closed = 0.12;
    s->ear_open = 0.30;   /* 0.22 took a half-shut franck (EAR 0.24; open 0.31-0.36) */
    s->mar_closed = 0.04;
    s->mar_open = 0.20;
    s->sharp_half = 40;
    s->fit_half = 0.08;
    s->smile_half = 0.05;
    s->good = 0.6;
    s->min_frames = 5;
    s->window = 50;
    s->max_su_rms = 0.4;
    s->min_ncc = 0.92;
    s->check_yaw = 12;        /* GRID speakers: within 9.3 of another's keyframe */
    s->check_margin = 0.25;   /* GRID speakers: 0.33 and more */
}

static double dist(const float lm[][2], int a, int b)
{
    return hypot(lm[a][0] - lm[b][0], lm[a][1] - lm[b][1]);
}

static double ramp(double x, double a, double b)
{
    double t = (x - a) / (b - a);
    return t < 0 ? 0 : t > 1 ? 1 : t;
}

/* One eye: corners c0, c1, upper lid u0, u1, lower lid l0, l1 (facing pairs). */
static double eye_ratio(const float lm[][2], int c0, int u0, int u1, int c1, int l1, int l0)
{
    double w = dist(lm, c0, c1);
    return w > 0 ? (dist(lm, u0, l0) + dist(lm, u1, l1)) / (2 * w) : 0;
}

void parke_eye_aspect_ratios(const float lm[PARKE_NUM_LANDMARKS][2], double ear[2])
{
    ear[0] = eye_ratio(lm, 42, 43, 44, 45, 46, 47);
    ear[1] = eye_ratio(lm, 36, 37, 38, 39, 40, 41);
}

double parke_eye_aspect_ratio(const float lm[PARKE_NUM_LANDMARKS][2])
{
    double e[2];
    parke_eye_aspect_ratios(lm, e);
    return e[0] < e[1] ? e[0] : e[1];   /* one closed eye makes a bad keyframe */
}

double parke_mouth_aspect_ratio(const float lm[PARKE_NUM_LANDMARKS][2])
{
    double w = dist(lm, 60, 64);
    return w > 0 ? (dist(lm, 61, 67) + dist(lm, 62, 66) + dist(lm, 63, 65)) / (3 * w) : 0;
}

double parke_laplacian_variance(const ParkePicture *pic, const float box[4])
{
    int x0 = (int)fmaxf(box[0], 1), y0 = (int)fmaxf(box[1], 1);
    int x1 = (int)fminf(box[2], (float)pic->w - 1), y1 = (int)fminf(box[3], (float)pic->h - 1);
    if (x1 - x0 < 3 || y1 - y0 < 3)
        return 0;
    const uint8_t *p = pic->data[0];
    ptrdiff_t s = pic->stride[0];
    double sum = 0, sum2 = 0;
    long n = 0;
    for (int y = y0; y < y1; y++) {
        for (int x = x0; x < x1; x++) {
            const uint8_t *q = p + y * s + x;
            int lap = q[-1] + q[1] + q[-s] + q[s] - 4 * q[0];
            sum += lap;
            sum2 += (double)lap * lap;
            n++;
        }
    }
    double mean = sum / n;
    return sum2 / n - mean * mean;
}

void parke_landmark_bounds(const float lm[PARKE_NUM_LANDMARKS][2], float box[4])
{
    float l = lm[0][0], r = l, t = lm[0][1], b = t;
    for (int i = 1; i < PARKE_NUM_LANDMARKS; i++) {
        l = fminf(l, lm[i][0]);
        r = fmaxf(r, lm[i][0]);
        t = fminf(t, lm[i][1]);
        b = fmaxf(b, lm[i][1]);
    }
    box[0] = l, box[1] = t, box[2] = r, box[3] = b;
}

/* The central half of the landmark box: the face without background. */
static void inner_box(const float lm[PARKE_NUM_LANDMARKS][2], float box[4])
{
    parke_landmark_bounds(lm, box);
    float dx = (box[2] - box[0]) / 4, dy = (box[3] - box[1]) / 4;
    box[0] += dx;
    box[1] += dy;
    box[2] -= dx;
    box[3] -= dy;
}

void parke_keyframe_score(const ParkeKeyframeSettings *s, const ParkePicture *pic,
                          const float lm[PARKE_NUM_LANDMARKS][2], const ParkeFitResult *fit,
                          ParkeKeyframeScore *o)
{
    ParkeKeyframeSettings def;
    if (!s) {
        parke_keyframe_default_settings(&def);
        s = &def;
    }
    float box[4];
    inner_box(lm, box);
    o->yaw_deg = fit->pose.yaw * 180 / M_PI;
    o->pitch_deg = fit->pose.pitch * 180 / M_PI;
    o->ear = parke_eye_aspect_ratio(lm);
    o->mar = parke_mouth_aspect_ratio(lm);
    o->laplacian_var = parke_laplacian_variance(pic, box);
    o->mean_norm = fit->mean_norm;
    double eye = dist(lm, 36, 45);
    o->mouth_width = eye > 0 ? dist(lm, 48, 54) / eye : 0;
    o->neutral = 1;
    double a2 = o->yaw_deg * o->yaw_deg + o->pitch_deg * o->pitch_deg;
    o->frontal = exp(-a2 / (2 * s->sigma_angle * s->sigma_angle));
    o->eyes = ramp(o->ear, s->ear_closed, s->ear_open);
    o->mouth = 1 - ramp(o->mar, s->mar_closed, s->mar_open);
    o->sharp = o->laplacian_var / (o->laplacian_var + s->sharp_half);
    double e = o->mean_norm / s->fit_half;
    o->fit = 1 / (1 + e * e);
    o->total = o->frontal * o->eyes * o->mouth * o->sharp * o->fit;
    if (!isfinite(o->total))
        o->total = 0;
}

void parke_keyframe_choice_reset(ParkeKeyframeChoice *c)
{
    memset(c, 0, sizeof(*c));
    c->best = -1;
}

int parke_keyframe_choice_offer(ParkeKeyframeChoice *c, const ParkeKeyframeSettings *s,
                                int index, const ParkeKeyframeScore *score)
{
    if (c->seen >= PARKE_KEYFRAME_MAX_WINDOW)
        return 1;
    if (c->seen == 0 || score->mouth_width < c->min_width)
        c->min_width = score->mouth_width;
    c->index[c->seen] = index;
    c->score[c->seen++] = *score;
    c->best = -1;
    for (int i = 0; i < c->seen; i++) {
        ParkeKeyframeScore sc = c->score[i];
        double wide = fmax(0, sc.mouth_width - c->min_width) / s->smile_half;
        sc.neutral = exp(-wide * wide);
        sc.total *= sc.neutral;
        if (c->best < 0 || sc.total > c->best_score.total) {
            c->best = c->index[i];
            c->best_score = sc;
        }
    }
    return c->seen >= s->window || (c->seen >= s->min_frames && c->best_score.total >= s->good);
}

double parke_su_distance(const ParkeModel *m, const double *a, const double *b)
{
    double sum = 0;
    int n = 0;
    for (uint32_t u = 0; u < m->nunits; u++) {
        if (m->units[u].kind != PARKE_UNIT_SU)
            continue;
        sum += (a[u] - b[u]) * (a[u] - b[u]);
        n++;
    }
    return n ? sqrt(sum / n) : 0;
}

double parke_luma_ncc(const ParkePicture *a, const ParkePicture *b, const uint8_t *mask)
{
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    long n = 0;
    for (int y = 0; y < a->h; y++) {
        const uint8_t *pa = a->data[0] + y * a->stride[0], *pb = b->data[0] + y * b->stride[0];
        const uint8_t *pm = mask + (size_t)y * a->w;
        for (int x = 0; x < a->w; x++) {
            if (!pm[x])
                continue;
            sa += pa[x];
            sb += pb[x];
            saa += (double)pa[x] * pa[x];
            sbb += (double)pb[x] * pb[x];
            sab += (double)pa[x] * pb[x];
            n++;
        }
    }
    if (n < 16)
        return 0;
    double va = saa - sa * sa / n, vb = sbb - sb * sb / n, cov = sab - sa * sb / n;
    return va > 1e-9 && vb > 1e-9 ? cov / sqrt(va * vb) : 0;
}
