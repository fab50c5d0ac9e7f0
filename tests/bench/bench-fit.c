/*
 * bench-fit: generic -> specific fitting.  Fit time (global, full LM), the
 * spring solvers (CG vs Gauss-Seidel, linear vs Hooke) against Delaunay
 * interpolation (residual, iterations, time, fold-overs, error on held-out
 * landmarks), and the normalised reprojection error on the annotated photos
 * and on tracked video frames.  Markdown on stdout.
 *
 * Usage: bench-fit [DATA_DIR] [FRAMES]   (default ../shared/data, 250 frames)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "face_models.h"
#include "face_tracker.h"
#include "delaunay_interp.h"
#include "fit.h"
#include "media.h"
#include "model.h"
#include "project.h"
#include "pts.h"

#include "../unit/synth_face.h"

static const char *photos[] = {"breakingbad", "einstein", "takeo"};
#define NPHOTOS 3

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

static double eye_distance(const float lm[68][2])
{
    return hypot(lm[36][0] - lm[45][0], lm[36][1] - lm[45][1]);
}

/* Landmark k of vertices v (mm) plus the fitted AUs, projected. */
static void landmark_uv(const ParkeModel *m, const double *v, const ParkeFitResult *fit, int k,
                        double uv[2])
{
    const ParkeBinding *b = &m->landmarks[k];
    double p[3] = {0, 0, 0};
    for (int j = 0; j < 3; j++) {
        if (!b->w[j])
            continue;
        double q[3] = {v[3 * b->v[j]], v[3 * b->v[j] + 1], v[3 * b->v[j] + 2]};
        for (uint32_t u = 0; u < m->nunits; u++) {
            const ParkeUnit *un = &m->units[u];
            for (uint32_t i = 0; un->kind == PARKE_UNIT_AU && fit->unit[u] != 0 && i < un->count; i++)
                if (un->d[i].vertex == b->v[j]) {
                    q[0] += fit->unit[u] * un->d[i].dx / 65536.0;
                    q[1] += fit->unit[u] * un->d[i].dy / 65536.0;
                    q[2] += fit->unit[u] * un->d[i].dz / 65536.0;
                }
        }
        for (int a = 0; a < 3; a++)
            p[a] += b->w[j] / 65536.0 * q[a];
    }
    parke_fit_project(&fit->pose, 0, p, uv, NULL, NULL);
}

/* Mean error / eye distance of the fitted model over the inner points
 * 17-67 (the jaw line slides in the fit, so it is left out here). */
static double inner_error(const ParkeModel *m, const ParkeFitResult *fit, const float lm[68][2])
{
    double *g = malloc(sizeof(double) * 3 * m->nverts), err = 0, uv[2];
    if (!g)
        return NAN;
    for (uint32_t j = 0; j < 3 * m->nverts; j++)
        g[j] = (&m->verts[j / 3].x)[j % 3] / 65536.0;
    for (uint32_t u = 0; u < m->nunits; u++)
        for (uint32_t j = 0; m->units[u].kind == PARKE_UNIT_SU && j < m->units[u].count; j++) {
            const ParkeDisplacement *d = &m->units[u].d[j];
            g[3 * d->vertex] += fit->unit[u] * d->dx / 65536.0;
            g[3 * d->vertex + 1] += fit->unit[u] * d->dy / 65536.0;
            g[3 * d->vertex + 2] += fit->unit[u] * d->dz / 65536.0;
        }
    for (int k = 17; k < 68; k++) {
        landmark_uv(m, g, fit, k, uv);
        err += hypot(uv[0] - lm[k][0], uv[1] - lm[k][1]);
    }
    free(g);
    return err / 51 / eye_distance(lm);
}

/* Mean error / eye distance of the global fit (eq. 5.3) at (yaw, pitch). */
static double global_error(const ParkeModel *m, const float lm[68][2], const ParkeFitGlobal *g)
{
    double r[9], sum = 0;
    ParkePosef view = {g->yaw, g->pitch, 0, 0, 0, 1};
    for (int k = 0; k < 68; k++) {
        const ParkeBinding *b = &m->landmarks[k];
        double p[3] = {0, 0, 0}, c[3];
        for (int j = 0; j < 3; j++)
            for (int a = 0; a < 3 && b->w[j]; a++)
                p[a] += b->w[j] / 65536.0 * (&m->verts[b->v[j]].x)[a] / 65536.0;
        parke_project_point_ref(p, &view, 0, c);
        double ct = cos(g->theta), st = sin(g->theta);
        double x = g->s1 * (ct * c[0] - st * c[1]) + g->t1, y = g->s2 * (st * c[0] + ct * c[1]) + g->t2;
        sum += hypot(x - lm[k][0], y - lm[k][1]);
    }
    (void)r;
    return sum / 68 / eye_distance(lm);
}

static int load_photo(const char *dir, int i, float lm[68][2])
{
    char path[1024], err[256];
    snprintf(path, sizeof(path), "%s/images/%s.pts", dir, photos[i]);
    return parke_pts_load(path, lm, err, sizeof(err));
}

static void bench_photos(const ParkeModel *m, const char *dir)
{
    printf("### Fit to the hand-annotated photos\n\n");
    printf("Mean landmark error over the 68 points divided by the outer-eye-corner distance "
           "(points 36-45); times are the minimum of 20 runs.\n\n");
    printf("| photo | global fit (eq. 5.1-5.3) | error global | full fit (LM) | LM iterations | "
           "error full | error full, points 17-67 | rms px | yaw, pitch, roll (deg) |\n");
    printf("|---|---|---|---|---|---|---|---|---|\n");
    for (int i = 0; i < NPHOTOS; i++) {
        float lm[68][2];
        ParkeFitSettings set;
        ParkeFitResult fit;
        ParkeFitGlobal g;
        double tg = 1e9, tf = 1e9;
        if (load_photo(dir, i, lm))
            continue;
        parke_fit_default_settings(&set);
        for (int r = 0; r < 20; r++) {
            double t0 = now();
            parke_fit_landmarks(m, lm, &set, &fit);
            double t1 = now();
            parke_fit_global(m, lm, &set, fit.pose.yaw, fit.pose.pitch, &g);
            double t2 = now();
            tf = fmin(tf, t1 - t0), tg = fmin(tg, t2 - t1);
        }
        printf("| %s | %.1f us | %.4f | %.2f ms | %d | %.4f | %.4f | %.2f | %.1f, %.1f, %.1f |\n",
               photos[i], tg * 1e6, global_error(m, lm, &g), tf * 1e3, fit.iterations,
               fit.mean_norm, inner_error(m, &fit, lm), fit.rms_px, fit.pose.yaw * 180 / PI, fit.pose.pitch * 180 / PI,
               fit.pose.roll * 180 / PI);
    }
    printf("\n");
}

typedef struct Method {
    const char *name;
    int interp, solver, law;
} Method;

static const Method methods[] = {
    {"spring linear, CG", PARKE_FIT_INTERP_SPRING, PARKE_SPRING_CG, PARKE_SPRING_LINEAR},
    {"spring linear, Gauss-Seidel", PARKE_FIT_INTERP_SPRING, PARKE_SPRING_GAUSS_SEIDEL,
     PARKE_SPRING_LINEAR},
    {"spring Hooke, Newton-CG", PARKE_FIT_INTERP_SPRING, PARKE_SPRING_CG, PARKE_SPRING_HOOKE},
    {"spring Hooke, Gauss-Seidel (thesis)", PARKE_FIT_INTERP_SPRING, PARKE_SPRING_GAUSS_SEIDEL,
     PARKE_SPRING_HOOKE},
    {"Delaunay interpolation", PARKE_FIT_INTERP_DELAUNAY, 0, 0},
};
#define NMETHODS 5

/* Held-out landmarks: every third inner one. */
static int held_out(int k)
{
    return k >= 17 && k % 3 == 0;
}

/* Summed error of the held-out landmarks for vertices v (mm). */
static double held_out_error(const ParkeModel *m, const double *v, const ParkeFitResult *fit,
                             const float lm[68][2])
{
    double err = 0, uv[2];
    for (int k = 0; k < 68; k++)
        if (held_out(k)) {
            landmark_uv(m, v, fit, k, uv);
            err += hypot(uv[0] - lm[k][0], uv[1] - lm[k][1]);
        }
    return err;
}

/* The same for the fitted model (generic + SUs) before any local fit. */
static double fitted_error(const ParkeModel *m, const ParkeFitResult *fit, const float lm[68][2])
{
    double *g = malloc(sizeof(double) * 3 * m->nverts), err;
    if (!g)
        return NAN;
    for (uint32_t j = 0; j < 3 * m->nverts; j++)
        g[j] = (&m->verts[j / 3].x)[j % 3] / 65536.0;
    for (uint32_t u = 0; u < m->nunits; u++)
        for (uint32_t j = 0; m->units[u].kind == PARKE_UNIT_SU && j < m->units[u].count; j++) {
            const ParkeDisplacement *d = &m->units[u].d[j];
            g[3 * d->vertex] += fit->unit[u] * d->dx / 65536.0;
            g[3 * d->vertex + 1] += fit->unit[u] * d->dy / 65536.0;
            g[3 * d->vertex + 2] += fit->unit[u] * d->dz / 65536.0;
        }
    err = held_out_error(m, g, fit, lm);
    free(g);
    return err;
}

static void local_methods(const ParkeModel *m, const char *photo, const float lm[68][2],
                          ParkeFitSettings *set, const ParkeFitResult *fit, double *v)
{
    double nh = 0, scale = eye_distance(lm), fitted;
    for (int k = 0; k < 68; k++)
        nh += held_out(k);
    fitted = fitted_error(m, fit, lm) / nh / scale;
    for (int mi = 0; mi < NMETHODS; mi++) {
        ParkeFitSpecificStats st;
        double t = 1e9;
        set->interp = methods[mi].interp;
        set->spring.solver = methods[mi].solver;
        set->spring.law = methods[mi].law;
        for (int r = 0; r < 5; r++) {
            double t0 = now();
            int ret = parke_fit_specific_vertices(m, lm, set, fit, v, &st);
            t = fmin(t, now() - t0);
            if (ret)
                return;
        }
        double err = held_out_error(m, v, fit, lm) / nh / scale;
        if (methods[mi].interp == PARKE_FIT_INTERP_SPRING)
            printf("| %s | %s | %d (%d) | %.2g -> %.2g | %.3g | %d | %.2f ms | %d | %.4f | %.4f |\n",
                   photo, methods[mi].name, st.spring.iterations, st.spring.outer,
                   st.spring.residual0, st.spring.residual, st.spring.energy, st.spring.floating,
                   t * 1e3, st.flipped, err, fitted);
        else
            printf("| %s | %s | - | - | - | - | %.2f ms | %d | %.4f | %.4f |\n", photo,
                   methods[mi].name, t * 1e3, st.flipped, err, fitted);
    }
}

/* ---- the thesis's pipeline, for comparison: the generic model under the
 * global transform of eq. 5.1-5.3 (no SUs, no AUs) is the rest state,
 * majors moved to the points, minors by springs or Delaunay, all in the
 * photo plane (pixels) ---- */

typedef struct Thesis {
    int n;
    double *rest, *pos;
    uint8_t *held;
} Thesis;

static void thesis_rest(const ParkeModel *m, const ParkeFitGlobal *g, Thesis *t)
{
    ParkePosef view = {g->yaw, g->pitch, 0, 0, 0, 1};
    double c = cos(g->theta), sn = sin(g->theta);
    for (int i = 0; i < t->n; i++) {
        double p[3] = {m->verts[i].x / 65536.0, m->verts[i].y / 65536.0, m->verts[i].z / 65536.0};
        double q[3];
        parke_project_point_ref(p, &view, 0, q);
        t->rest[3 * i] = g->s1 * (c * q[0] - sn * q[1]) + g->t1;
        t->rest[3 * i + 1] = g->s2 * (sn * q[0] + c * q[1]) + g->t2;
        t->rest[3 * i + 2] = g->sz * q[2];
    }
}

/* Majors: the bound vertices of the used landmarks, moved by the landmark's
 * error (the built-in bindings are single vertices). */
static void thesis_majors(const ParkeModel *m, const float lm[68][2], const uint8_t *use, Thesis *t)
{
    memcpy(t->pos, t->rest, sizeof(double) * 3 * (size_t)t->n);
    memset(t->held, 0, (size_t)t->n);
    for (int k = 0; k < 68; k++) {
        const ParkeBinding *b = &m->landmarks[k];
        double uv[2] = {0, 0};
        if (!use[k])
            continue;
        for (int j = 0; j < 3; j++)
            for (int a = 0; a < 2; a++)
                uv[a] += b->w[j] / 65536.0 * t->rest[3 * b->v[j] + a];
        for (int j = 0; j < 3; j++)
            if (b->w[j]) {
                t->held[b->v[j]] = 1;
                t->pos[3 * b->v[j]] = t->rest[3 * b->v[j]] + lm[k][0] - uv[0];
                t->pos[3 * b->v[j] + 1] = t->rest[3 * b->v[j] + 1] + lm[k][1] - uv[1];
            }
    }
}

static double thesis_held_out(const ParkeModel *m, const Thesis *t, const float lm[68][2])
{
    double err = 0, n = 0;
    for (int k = 0; k < 68; k++) {
        const ParkeBinding *b = &m->landmarks[k];
        double uv[2] = {0, 0};
        if (!held_out(k))
            continue;
        for (int j = 0; j < 3; j++)
            for (int a = 0; a < 2; a++)
                uv[a] += b->w[j] / 65536.0 * t->pos[3 * b->v[j] + a];
        err += hypot(uv[0] - lm[k][0], uv[1] - lm[k][1]), n++;
    }
    return err / n / eye_distance(lm);
}

static int thesis_local(const ParkeModel *m, Thesis *t, int mi, ParkeSpringStats *st)
{
    if (methods[mi].interp == PARKE_FIT_INTERP_DELAUNAY) {
        int nh = 0, k = 0, ret;
        for (int i = 0; i < t->n; i++)
            nh += t->held[i];
        double *ctl = malloc(sizeof(double) * 4 * (size_t)nh);
        if (!ctl)
            return -1;
        for (int i = 0; i < t->n; i++)
            if (t->held[i]) {
                ctl[2 * k] = t->rest[3 * i], ctl[2 * k + 1] = t->rest[3 * i + 1];
                ctl[2 * (nh + k)] = t->pos[3 * i], ctl[2 * (nh + k) + 1] = t->pos[3 * i + 1];
                k++;
            }
        double *out = malloc(sizeof(double) * 3 * (size_t)t->n);
        ret = out ? parke_delaunay_interp(ctl, ctl + 2 * nh, nh, 16, t->rest, out, t->n, 3, NULL) : -1;
        for (int i = 0; !ret && i < t->n; i++)
            if (!t->held[i])
                t->pos[3 * i] = out[3 * i], t->pos[3 * i + 1] = out[3 * i + 1];
        free(out);
        free(ctl);
        return ret;
    }
    ParkeSpring *sp = NULL;
    ParkeSpringSettings set;
    uint16_t *tris = malloc(sizeof(uint16_t) * 3 * m->ntris);
    int ret = -1;
    for (uint32_t i = 0; tris && i < 3 * m->ntris; i++)
        tris[i] = m->tris[i / 3].v[i % 3];
    if (tris && !parke_spring_create(&sp, t->n, tris, (int)m->ntris)) {
        parke_spring_default_settings(&set);
        set.solver = methods[mi].solver, set.law = methods[mi].law;
        ret = parke_spring_solve(sp, &set, t->rest, t->held, t->pos, st);
        ret = ret == PARKE_ERR(EAGAIN) ? 0 : ret;
    }
    parke_spring_free(&sp);
    free(tris);
    return ret;
}

static void thesis_rows(const ParkeModel *m, const char *photo, const float lm[68][2],
                        const uint8_t *use, const ParkeFitResult *fit)
{
    ParkeFitSettings set;
    ParkeFitGlobal g;
    Thesis t = {(int)m->nverts, malloc(sizeof(double) * 3 * m->nverts),
                malloc(sizeof(double) * 3 * m->nverts), malloc(m->nverts)};
    parke_fit_default_settings(&set);
    set.use = use;
    if (t.rest && t.pos && t.held && !parke_fit_global(m, lm, &set, fit->pose.yaw, fit->pose.pitch, &g)) {
        thesis_rest(m, &g, &t);
        for (int mi = 0; mi < NMETHODS; mi++) {
            ParkeSpringStats st = {0};
            thesis_majors(m, lm, use, &t);
            double t0 = now();
            if (thesis_local(m, &t, mi, &st))
                continue;
            double ms = (now() - t0) * 1e3, err = thesis_held_out(m, &t, lm);
            if (methods[mi].interp == PARKE_FIT_INTERP_DELAUNAY)
                printf("| %s | thesis: global fit + %s | - | - | - | - | %.2f ms | - | %.4f | - |\n",
                       photo, methods[mi].name, ms, err);
            else
                printf("| %s | thesis: global fit + %s | %d (%d) | %.2g -> %.2g | %.3g | %d | "
                       "%.2f ms | - | %.4f | - |\n", photo, methods[mi].name, st.iterations,
                       st.outer, st.residual0, st.residual, st.energy, st.floating, ms, err);
        }
    }
    free(t.rest);
    free(t.pos);
    free(t.held);
}

static void bench_local(const ParkeModel *m, const char *dir)
{
    double *v = malloc(sizeof(double) * 3 * m->nverts);
    if (!v)
        return;
    printf("### Local fit: spring frame vs Delaunay interpolation\n\n");
    printf("Specific model from the photo's landmarks with every third inner landmark held "
           "out (17 points): `held-out` is their mean error / eye distance on the specific "
           "model (with the fitted AUs) against the annotation; `fitted` the same on the fitted "
           "model before the local fit.  Residual: L2 norm of the net spring force on the free "
           "vertices (start -> end, mm), tolerance 1e-10 relative (linear) or 1e-6 (Hooke); "
           "floating: vertices with no edge path to a held one, moved rigidly.  "
           "Folds: front-facing triangles turned over.  Time: the whole "
           "parke_fit_specific_vertices(), minimum of 5 runs.  `thesis:` rows are the "
           "thesis's pipeline for comparison: the generic model under the global transform "
           "of eq. 5.1-5.3 (no SUs, no AUs) as the rest state, in pixels, one run.\n\n");
    printf("| photo | method | iterations (outer) | residual | energy | floating | time | folds | "
           "held-out | fitted |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for (int i = 0; i < NPHOTOS; i++) {
        float lm[68][2];
        uint8_t use[68];
        ParkeFitSettings set;
        ParkeFitResult fit;
        if (load_photo(dir, i, lm))
            continue;
        for (int k = 0; k < 68; k++)
            use[k] = !held_out(k);
        parke_fit_default_settings(&set);
        set.use = use;
        if (!parke_fit_landmarks(m, lm, &set, &fit)) {
            local_methods(m, photos[i], lm, &set, &fit, v);
            thesis_rows(m, photos[i], lm, use, &fit);
        }
    }
    printf("\n");
    free(v);
}

/* Track a clip with the cascade + shape predictor and fit every frame. */
static void bench_clip(const ParkeModel *m, ParkeFaceTracker *tr, const char *dir,
                       const char *name, int max_frames)
{
    char path[1024], err[256];
    ParkeMediaIn *in = NULL;
    const ParkePicture *pic;
    uint8_t *grey = NULL;
    double sum = 0, sumg = 0, tf = 0, worst = 0, tw = 0, sumw = 0;
    int frames = 0, found = 0, fitted = 0, nw = 0, have_prev = 0;
    ParkeFitResult prev;
    snprintf(path, sizeof(path), "%s/video/%s", dir, name);
    if (parke_media_open(&in, path, NULL, err, sizeof(err))) {
        printf("| %s | (cannot open: %s) | | | | |\n", name, err);
        return;
    }
    parke_face_tracker_reset(tr);
    while (frames < max_frames && !parke_media_read(in, &pic, err, sizeof(err))) {
        ParkeFaceResult res;
        ParkeFitSettings set;
        ParkeFitResult fit;
        ParkeFitGlobal g;
        float lm[68][2];
        frames++;
        if (!grey && !(grey = malloc((size_t)pic->w * pic->h)))
            break;
        parke_face_grey_from_luma(pic->data[0], pic->stride[0], pic->w, pic->h, grey, pic->w);
        if (parke_face_tracker_process(tr, grey, pic->w, pic->h, pic->w, &res) || !res.found) {
            have_prev = 0;
            continue;
        }
        found++;
        for (int k = 0; k < 68; k++)       /* dlib: (0, 0) is the top-left pixel centre */
            lm[k][0] = res.raw[k][0] + 0.5f, lm[k][1] = res.raw[k][1] + 0.5f;
        parke_fit_default_settings(&set);
        double t0 = now();
        if (parke_fit_landmarks(m, lm, &set, &fit))
            continue;
        tf += now() - t0;
        /* tracking: warm start from the previous frame's warm fit */
        ParkeFitResult wf;
        set.init = have_prev ? &prev : NULL;
        t0 = now();
        if (!parke_fit_landmarks(m, lm, &set, &wf)) {
            tw += now() - t0, sumw += wf.mean_norm, nw++;
            prev = wf, have_prev = 1;
        }
        set.init = NULL;
        if (!parke_fit_global(m, lm, &set, fit.pose.yaw, fit.pose.pitch, &g))
            sumg += global_error(m, lm, &g);
        sum += fit.mean_norm, worst = fmax(worst, fit.mean_norm);
        fitted++;
    }
    free(grey);
    parke_media_close(&in);
    if (!fitted) {
        printf("| %s | %d | %d | - | - | - | - | - | - |\n", name, frames, found);
        return;
    }
    printf("| %s | %d | %d | %.4f | %.4f | %.4f | %.2f ms | %.4f | %.2f ms |\n", name, frames,
           found, sumg / fitted, sum / fitted, worst, tf / fitted * 1e3, nw ? sumw / nw : 0,
           nw ? tw / nw * 1e3 : 0);
}

static void bench_video(const ParkeModel *m, const char *dir, int max_frames)
{
    ParkeCascade *c = NULL;
    ParkeShapePredictor *sp = NULL;
    ParkeFaceTracker *tr = NULL;
    char err[256];
    static const char *clips[] = {"grid_bbaf2n.mpg", "fgnet_franck.webm"};
    printf("### Fit to tracked video frames\n\n");
    if (parke_face_cascade_open(&c, NULL, 0, err, sizeof(err)) ||
        parke_face_landmarks_open(&sp, NULL, err, sizeof(err)) ||
        parke_face_tracker_new(&tr, c, sp, NULL)) {
        printf("(skipped: %s)\n\n", err);
        goto done;
    }
    printf("Landmarks from the cascade detector + dlib shape predictor (unfiltered), the "
           "first %d frames; error = mean landmark error of the fit / eye distance, averaged "
           "over the frames with a face (worst frame too); warm start: each frame's fit "
           "starts from the previous frame's (settings.init), as a tracker would.\n\n", max_frames);
    printf("| clip | frames | faces | error global | error full fit | worst frame | "
           "fit time / frame | error, warm start | time, warm start |\n"
           "|---|---|---|---|---|---|---|---|---|\n");
    for (int i = 0; i < 2; i++)
        bench_clip(m, tr, dir, clips[i], max_frames);
    printf("\n");
done:
    parke_face_tracker_free(&tr);
    parke_shape_predictor_free(&sp);
    parke_cascade_free(&c);
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : PARKE_SOURCE_DIR "/../shared/data";
    int frames = argc > 2 ? atoi(argv[2]) : 250;
    const ParkeModel *m = parke_model_builtin();
    Synth *synth = NULL;
    printf("## Model fitting (bench-fit)\n\n");
    if (!m) {
        synth = malloc(sizeof(*synth));
        if (!synth)
            return 1;
        make_synth(synth);
        m = &synth->m;
        printf("(no built-in model: the synthetic test face instead)\n\n");
    }
    printf("Model `%s`: %u vertices, %u triangles, %u units; orthographic camera.\n\n",
           m->name, m->nverts, m->ntris, m->nunits);
    bench_photos(m, dir);
    bench_local(m, dir);
    bench_video(m, dir, frames > 0 ? frames : 250);
    free(synth);
    return 0;
}
