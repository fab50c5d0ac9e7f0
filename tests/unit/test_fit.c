/* Generic -> specific fitting: projection, global fit, full fit on synthetic
 * and annotated landmarks, the specific model, the fixed-point conversion,
 * and degenerate input. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "fit.h"
#include "model.h"
#include "photo_fit.h"
#include "parke/common.h"
#include "project.h"
#include "pts.h"

#define PI 3.14159265358979323846

#include "synth_face.h"

static const ParkePosef true_pose = {0.25, -0.12, 0.08, 180.0, 150.0, 1.6};
static const double true_unit[4] = {0.5, 0.3, 0.4, -0.3};

static void test_projection_matches_renderer(void **state)
{
    ParkePosef pose = {0.4, -0.3, 0.2, 100, 80, 1.7};
    double p[3] = {12.5, -30.25, -41}, uv[2], ref[3], jac[12], dp[6];
    for (int f = 0; f < 2; f++) {
        double focal = f ? 500 : 0;
        assert_int_equal(parke_fit_project(&pose, focal, p, uv, jac, dp), 0);
        parke_project_point_ref(p, &pose, focal, ref);
        assert_true(fabs(uv[0] - ref[0]) < 1e-9 && fabs(uv[1] - ref[1]) < 1e-9);
        /* derivatives against central differences */
        double *par[6] = {&pose.yaw, &pose.pitch, &pose.roll, &pose.tx, &pose.ty, &pose.scale};
        for (int j = 0; j < 6; j++) {
            double h = 1e-6, keep = *par[j], a[2], b[2];
            double step = j == 5 ? keep * h : h;
            *par[j] = keep + step;
            parke_fit_project(&pose, focal, p, a, NULL, NULL);
            *par[j] = keep - step;
            parke_fit_project(&pose, focal, p, b, NULL, NULL);
            *par[j] = keep;
            /* column 5 is d/d(log scale) */
            double den = 2 * (j == 5 ? h : step);
            assert_true(fabs((a[0] - b[0]) / den - jac[2 * j]) < 1e-4);
            assert_true(fabs((a[1] - b[1]) / den - jac[2 * j + 1]) < 1e-4);
        }
        for (int j = 0; j < 3; j++) {
            double keep = p[j], a[2], b[2];
            p[j] = keep + 1e-6;
            parke_fit_project(&pose, focal, p, a, NULL, NULL);
            p[j] = keep - 1e-6;
            parke_fit_project(&pose, focal, p, b, NULL, NULL);
            p[j] = keep;
            assert_true(fabs((a[0] - b[0]) / 2e-6 - dp[j]) < 1e-4);
            assert_true(fabs((a[1] - b[1]) / 2e-6 - dp[3 + j]) < 1e-4);
        }
    }
    double behind[3] = {0, 0, -1000};
    assert_int_equal(parke_fit_project(&pose, 500, behind, uv, NULL, NULL), PARKE_ERR(EDOM));
}

static void test_global_fit_recovers_affine(void **state)
{
    Synth *s = malloc(sizeof(*s));
    float lm[68][2];
    ParkeFitGlobal g;
    assert_non_null(s);
    make_synth(s);
    /* a frontal model mapped by eq. 5.3 exactly: recover s1, s2, theta, t */
    double s1 = 1.3, s2 = 1.7, th = 0.2, t1 = 40, t2 = -25;
    for (int k = 0; k < 68; k++) {
        double p[3] = {0, 0, 0};
        const ParkeBinding *b = &s->m.landmarks[k];
        for (int j = 0; j < 3; j++)
            for (int a = 0; a < 3; a++)
                p[a] += b->w[j] / 65536.0 * (&s->verts[b->v[j]].x)[a] / 65536.0;
        lm[k][0] = (float)(s1 * (cos(th) * p[0] - sin(th) * p[1]) + t1);
        lm[k][1] = (float)(s2 * (sin(th) * p[0] + cos(th) * p[1]) + t2);
    }
    assert_int_equal(parke_fit_global(&s->m, lm, NULL, 0, 0, &g), 0);
    assert_true(fabs(g.s1 - s1) < 1e-4 && fabs(g.s2 - s2) < 1e-4);
    assert_true(fabs(g.theta - th) < 1e-5);
    assert_true(fabs(g.t1 - t1) < 1e-2 && fabs(g.t2 - t2) < 1e-2);
    assert_true(fabs(g.sz - sqrt(s1 * s2)) < 1e-4);
    assert_true(g.rms < 1e-3);
    free(s);
}

static void check_fit(const ParkeModel *m, const ParkeFitResult *fit, double tol_angle)
{
    assert_true(fabs(fit->pose.yaw - true_pose.yaw) < tol_angle);
    assert_true(fabs(fit->pose.pitch - true_pose.pitch) < tol_angle);
    assert_true(fabs(fit->pose.roll - true_pose.roll) < tol_angle / 3);
    /* scale trades against the size SUs (a gauge the priors fix): 5 % */
    assert_true(fabs(fit->pose.scale / true_pose.scale - 1) < 0.05);
    assert_true(fabs(fit->pose.tx - true_pose.tx) < 3 && fabs(fit->pose.ty - true_pose.ty) < 3);
    (void)m;
}

static void test_fit_synthetic(void **state)
{
    Synth *s = malloc(sizeof(*s));
    float lm[68][2];
    ParkeFitSettings set;
    ParkeFitResult fit;
    assert_non_null(s);
    make_synth(s);
    parke_fit_default_settings(&set);
    /* the synthetic jaw points are fixed mesh points, not a silhouette */
    set.contour_march = 0;
    /* exact landmarks: pose, units and points recovered closely */
    assert_int_equal(synth_landmarks(&s->m, true_unit, &true_pose, 0, 1, lm), 0);
    assert_int_equal(parke_fit_landmarks(&s->m, lm, &set, &fit), 0);
    print_message("exact: yaw %.4f pitch %.4f roll %.4f scale %.4f units %.3f %.3f %.3f %.3f rms %.3f px\n",
                  fit.pose.yaw, fit.pose.pitch, fit.pose.roll, fit.pose.scale, fit.unit[0],
                  fit.unit[1], fit.unit[2], fit.unit[3], fit.rms_px);
    check_fit(&s->m, &fit, 0.02);
    for (int u = 0; u < 4; u++)
        assert_true(fabs(fit.unit[u] - true_unit[u]) < 0.1);
    assert_true(fit.rms_px < 0.3);
    /* noisy landmarks (0.5 px rms): pose within tolerance, small error */
    assert_int_equal(synth_landmarks(&s->m, true_unit, &true_pose, 0.5, 7, lm), 0);
    assert_int_equal(parke_fit_landmarks(&s->m, lm, &set, &fit), 0);
    print_message("noisy: yaw %.4f pitch %.4f roll %.4f rms %.3f px, mean/eye %.4f\n",
                  fit.pose.yaw, fit.pose.pitch, fit.pose.roll, fit.rms_px, fit.mean_norm);
    check_fit(&s->m, &fit, 0.06);
    assert_true(fit.rms_px < 1.0);
    assert_true(fit.mean_norm < 0.02);
    /* AU box: intensities stay in [min, max] */
    for (int u = 0; u < 4; u++)
        assert_true(fit.unit[u] >= s->units[u].min / 4096.0 && fit.unit[u] <= s->units[u].max / 4096.0);
    free(s);
}

/* The built-in model projected at a known pose, SUs and AUs, plus noise. */
static void test_fit_builtin_synthetic(void **state)
{
    const ParkeModel *m = parke_model_builtin();
    float lm[68][2];
    double unit[PARKE_MAX_UNITS] = {0};
    ParkeFitSettings set;
    ParkeFitResult fit;
    if (!m) {
        print_message("no built-in model: skipping\n");
        skip();
    }
    const char *names[] = {"AU26", "AU12L", "AU2", "SU_face_width", "SU_nose_length",
                           "SU_mouth_width"};
    const double val[] = {0.4, 0.5, 0.3, 1.0, -0.8, 0.6};
    for (int i = 0; i < 6; i++) {
        int u = parke_model_find_unit(m, names[i]);
        if (u >= 0)
            unit[u] = val[i];
    }
    for (int march = 0; march < 2; march++) {
        assert_int_equal(synth_landmarks(m, unit, &true_pose, 0.5, 5, lm), 0);
        parke_fit_default_settings(&set);
        set.contour_march = march;
        assert_int_equal(parke_fit_landmarks(m, lm, &set, &fit), 0);
        print_message("built-in, march %d: yaw %.4f pitch %.4f roll %.4f scale %.4f, rms %.2f px, "
                      "mean/eye %.4f\n", march, fit.pose.yaw, fit.pose.pitch, fit.pose.roll,
                      fit.pose.scale, fit.rms_px, fit.mean_norm);
        check_fit(m, &fit, march ? 0.08 : 0.05);
        assert_true(fit.mean_norm < (march ? 0.03 : 0.02));
    }
    /* six gross outliers (a hand over the mouth, a lost eye corner): the
     * Huber loss keeps the pose, plain least squares is pulled away */
    assert_int_equal(synth_landmarks(m, unit, &true_pose, 0.5, 5, lm), 0);
    const int out[6] = {48, 54, 57, 60, 64, 45};
    for (int i = 0; i < 6; i++)
        lm[out[i]][0] += 45, lm[out[i]][1] += 30;
    double perr[2];
    for (int robust = 0; robust < 2; robust++) {
        parke_fit_default_settings(&set);
        set.contour_march = 0;
        set.robust = robust ? 3 : 0;
        assert_int_equal(parke_fit_landmarks(m, lm, &set, &fit), 0);
        perr[robust] = fabs(fit.pose.yaw - true_pose.yaw) + fabs(fit.pose.pitch - true_pose.pitch) +
                       fabs(fit.pose.roll - true_pose.roll) +
                       fabs(fit.pose.tx - true_pose.tx) / 100 + fabs(fit.pose.ty - true_pose.ty) / 100;
        print_message("outliers, robust %d: yaw %.4f pitch %.4f roll %.4f tx %.1f ty %.1f\n",
                      robust, fit.pose.yaw, fit.pose.pitch, fit.pose.roll, fit.pose.tx, fit.pose.ty);
    }
    assert_true(perr[1] < perr[0]);
    check_fit(m, &fit, 0.08);
}

/* parke_fit_landmarks_with: one ParkeFitModel through a track of fits (marching
 * jaw, warm starts, a failed fit between) gives parke_fit_landmarks' results
 * exactly: its copy of the jaw rows is restored before every fit. */
static void test_fit_model_reused(void **state)
{
    const ParkeModel *m = parke_model_builtin();
    if (!m) {
        print_message("no built-in model: skipping\n");
        skip();
    }
    double unit[PARKE_MAX_UNITS] = {0};
    int au26 = parke_model_find_unit(m, "AU26");
    ParkeFitModel *fm;
    assert_int_equal(parke_fit_model_new(&fm, m), 0);
    ParkeFitResult prev, a, b;
    for (int f = 0; f < 8; f++) {
        float lm[68][2];
        ParkePosef pose = true_pose;
        pose.yaw += 0.12 * (f - 4);  /* the jaw's silhouette vertices change */
        pose.pitch -= 0.03 * f;
        if (au26 >= 0)
            unit[au26] = 0.1 * f;
        assert_int_equal(synth_landmarks(m, unit, &pose, 0.5, 5, lm), 0);
        ParkeFitSettings set;
        parke_fit_default_settings(&set);
        set.contour_march = f != 3;
        set.init = f > 1 ? &prev : NULL;
        if (f == 5) {   /* a refused fit leaves the model's rows as they were */
            float bad[68][2];
            memset(bad, 0, sizeof(bad));
            assert_int_equal(parke_fit_landmarks_with(fm, bad, &set, &a), PARKE_ERR_DATA);
        }
        assert_int_equal(parke_fit_landmarks(m, lm, &set, &a), 0);
        assert_int_equal(parke_fit_landmarks_with(fm, lm, &set, &b), 0);
        assert_memory_equal(&a, &b, sizeof(a));
        prev = a;
    }
    parke_fit_model_free(&fm);
    parke_fit_model_free(&fm);   /* NULL again: no-op */
    assert_int_equal(parke_fit_model_new(&fm, NULL), PARKE_ERR(EINVAL));
    assert_null(fm);
}

/* Tracking: from the previous frame's fit, and with a perspective camera. */
static void test_fit_warm_start_and_perspective(void **state)
{
    Synth *s = malloc(sizeof(*s));
    float lm[68][2];
    ParkeFitSettings set;
    ParkeFitResult fit, prev;
    assert_non_null(s);
    make_synth(s);
    parke_fit_default_settings(&set);
    set.contour_march = 0;
    assert_int_equal(synth_landmarks(&s->m, true_unit, &true_pose, 0.5, 11, lm), 0);
    memset(&prev, 0, sizeof(prev));
    prev.pose = true_pose;
    prev.pose.yaw += 0.1, prev.pose.roll -= 0.05, prev.pose.tx += 4;
    set.init = &prev;
    assert_int_equal(parke_fit_landmarks(&s->m, lm, &set, &fit), 0);
    check_fit(&s->m, &fit, 0.06);
    prev.pose.scale = 0;
    assert_int_equal(parke_fit_landmarks(&s->m, lm, &set, &fit), PARKE_ERR(EINVAL));
    set.init = NULL;
    /* perspective: landmarks projected with f = 400 px, fitted with it */
    double *v = malloc(sizeof(double) * 3 * SNV);
    assert_non_null(v);
    for (int k = 0; k < 68; k++) {
        const ParkeBinding *b = &s->m.landmarks[k];
        double p[3] = {0, 0, 0}, out[3];
        for (int j = 0; j < 3; j++) {
            int vi = b->v[j];
            double q[3] = {s->verts[vi].x / 65536.0, s->verts[vi].y / 65536.0, s->verts[vi].z / 65536.0};
            for (int u = 0; u < 4; u++) {
                q[0] += true_unit[u] * s->disp[u][vi].dx / 65536.0;
                q[1] += true_unit[u] * s->disp[u][vi].dy / 65536.0;
                q[2] += true_unit[u] * s->disp[u][vi].dz / 65536.0;
            }
            for (int a = 0; a < 3; a++)
                p[a] += b->w[j] / 65536.0 * q[a];
        }
        parke_project_point_ref(p, &true_pose, 400, out);
        lm[k][0] = (float)out[0], lm[k][1] = (float)out[1];
    }
    set.focal = 400;
    assert_int_equal(parke_fit_landmarks(&s->m, lm, &set, &fit), 0);
    print_message("perspective: yaw %.4f pitch %.4f scale %.4f rms %.3f px\n", fit.pose.yaw,
                  fit.pose.pitch, fit.pose.scale, fit.rms_px);
    check_fit(&s->m, &fit, 0.03);
    assert_true(fit.rms_px < 0.5);
    assert_int_equal(parke_fit_specific_vertices(&s->m, lm, &set, &fit, v, NULL), 0);
    free(v);
    free(s);
}

/* The photo fit projects as the stream's camera does: landmarks of the
 * built-in model seen by a near perspective camera (f = 300 px, 300 mm away)
 * fit with that focal length, and not orthographically (which the live
 * encoder did under parke-enc --focal before it passed the focal on). */
static void test_photo_fit_perspective(void **state)
{
    const ParkeModel *m = parke_model_builtin();
    const ParkePosef pose = {0.15, -0.1, 0.05, 180.0, 150.0, 1.0};
    float lm[68][2];
    assert_non_null(m);
    for (int k = 0; k < 68; k++) {
        const ParkeBinding *b = &m->landmarks[k];
        double p[3] = {0, 0, 0}, out[3];
        for (int j = 0; j < 3; j++) {
            const ParkeVec3i *v = &m->verts[b->v[j]];
            p[0] += b->w[j] / 65536.0 * v->x / 65536.0;
            p[1] += b->w[j] / 65536.0 * v->y / 65536.0;
            p[2] += b->w[j] / 65536.0 * v->z / 65536.0;
        }
        parke_project_point_ref(p, &pose, 300, out);
        lm[k][0] = (float)out[0], lm[k][1] = (float)out[1];
    }
    ParkePhotoFit persp, ortho;
    char err[256];
    assert_int_equal(parke_photo_fit(m, 360, 288, lm, PARKE_FIT_INTERP_SPRING, 300, &persp, err,
                                     sizeof(err)), 0);
    assert_int_equal(parke_photo_fit(m, 360, 288, lm, PARKE_FIT_INTERP_SPRING, 0, &ortho, err,
                                     sizeof(err)), 0);
    print_message("photo fit rms: focal 300 %.3f px, orthographic %.3f px; yaw %.3f / %.3f\n",
                  persp.fit.rms_px, ortho.fit.rms_px, persp.fit.pose.yaw, ortho.fit.pose.yaw);
    /* the jaw line's silhouette march leaves ~2 px; orthographic ~6.5 */
    assert_true(persp.fit.rms_px < 2.5);
    assert_true(persp.fit.rms_px < 0.5 * ortho.fit.rms_px);
    assert_true(fabs(persp.fit.pose.yaw - pose.yaw) < 0.03);
    parke_photo_fit_free(&persp);
    parke_photo_fit_free(&ortho);
    (void)state;
}

/* The specific model puts the landmarks on the photo at the fitted pose and
 * AUs, and is neutral. */
static void test_specific_model(void **state)
{
    Synth *s = malloc(sizeof(*s));
    float lm[68][2];
    ParkeFitSettings set;
    ParkeFitResult fit;
    ParkeFitSpecificStats st;
    double *v = malloc(sizeof(double) * 3 * SNV);
    assert_non_null(s);
    assert_non_null(v);
    make_synth(s);
    parke_fit_default_settings(&set);
    assert_int_equal(synth_landmarks(&s->m, true_unit, &true_pose, 1.0, 3, lm), 0);
    assert_int_equal(parke_fit_landmarks(&s->m, lm, &set, &fit), 0);
    for (int interp = 0; interp < 2; interp++) {
        set.interp = interp;
        assert_int_equal(parke_fit_specific_vertices(&s->m, lm, &set, &fit, v, &st), 0);
        assert_true(st.majors >= 68 && st.majors <= 3 * 68);
        ParkeModel *sp = NULL;
        assert_int_equal(parke_fit_specific(&s->m, lm, &set, &fit, &sp, NULL), 0);
        /* project specific + fitted AUs with the renderer's reference */
        double au[2] = {fit.unit[0], fit.unit[1]};
        double *out = malloc(sizeof(double) * 3 * SNV);
        assert_non_null(out);
        parke_project_ref(sp, au, 2, &fit.pose, 0, out);
        for (int k = 0; k < 68; k++) {
            ParkeBinding b0 = sp->landmarks[k];
            if (k < 17 && fit.contour[k] >= 0)     /* marched onto the silhouette */
                b0 = (ParkeBinding){{(uint16_t)fit.contour[k], 0, 0}, {65536, 0, 0}};
            const ParkeBinding *b = &b0;
            double uv[2] = {0, 0};
            for (int j = 0; j < 3; j++)
                for (int a = 0; a < 2; a++)
                    uv[a] += b->w[j] / 65536.0 * out[3 * b->v[j] + a];
            double e[2] = {uv[0] - lm[k][0], uv[1] - lm[k][1]};
            if (k >= 17) {
                if (hypot(e[0], e[1]) >= 0.01)
                    print_message("interp %d landmark %d: error %g %g\n", interp, k, e[0], e[1]);
                assert_true(hypot(e[0], e[1]) < 0.01);
            } else {        /* sliding: on the contour, i.e. no normal error */
                double t[2] = {lm[k < 16 ? k + 1 : 16][0] - lm[k > 0 ? k - 1 : 0][0],
                               lm[k < 16 ? k + 1 : 16][1] - lm[k > 0 ? k - 1 : 0][1]};
                double l = hypot(t[0], t[1]);
                assert_true(fabs((e[0] * -t[1] + e[1] * t[0]) / l) < 0.01);
            }
        }
        /* neutral: the open jaw is not baked in (AU26 moves the chin) */
        parke_project_ref(sp, NULL, 0, &fit.pose, 0, out);
        int chin = sp->landmarks[57].v[0];
        double uvn = out[3 * chin + 1];
        parke_project_ref(sp, au, 2, &fit.pose, 0, out);
        assert_true(out[3 * chin + 1] - uvn > 2.0);
        assert_int_equal(sp->nverts, SNV);
        free(out);
        parke_model_free(&sp);
    }
    free(v);
    free(s);
}

/* Even-odd test of (x, y) against the closed polygon pt[0..n-1]. */
static int inside(const double (*pt)[2], int n, double x, double y)
{
    int in = 0;
    for (int i = 0, j = n - 1; i < n; j = i++)
        if ((pt[i][1] > y) != (pt[j][1] > y) &&
            x < pt[j][0] + (y - pt[j][1]) * (pt[i][0] - pt[j][0]) / (pt[i][1] - pt[j][1]))
            in = !in;
    return in;
}

/* The built-in head at a tilted pose on a plain picture, the head's outline
 * painted at 1.2 times the projected ring: the outline is found there, the
 * cranium scaled to it, the landmarks' vertices do not move. */
static void test_cranium_outline(void **state)
{
    const ParkeModel *g = parke_model_builtin();
    ParkeModel *m = NULL;
    assert_non_null(g);
    assert_int_equal(parke_model_clone(g, &m), 0);
    ParkePosef pose = { 0.1, -0.15, 0.08, 160, 150, 0.9 };
    double *ring = malloc(sizeof(double) * 2 * m->nring), c[2] = { 0, 0 };
    assert_non_null(ring);
    for (uint32_t k = 0; k < m->nring; k++) {
        const ParkeVec3i *v = &m->verts[m->ring[k]];
        double p[3] = { v->x / 65536.0, v->y / 65536.0, v->z / 65536.0 };
        assert_int_equal(parke_fit_project(&pose, 0, p, ring + 2 * k, NULL, NULL), 0);
        c[0] += ring[2 * k] / m->nring, c[1] += ring[2 * k + 1] / m->nring;
    }
    for (uint32_t k = 0; k < 2 * m->nring; k++)
        ring[k] = c[k % 2] + (ring[k] - c[k % 2]) * 1.2;
    ParkePicture pic;
    assert_int_equal(parke_picture_alloc(&pic, 320, 320), 0);
    for (int y = 0; y < 320; y++)
        for (int x = 0; x < 320; x++) {
            int in = inside((const double (*)[2])ring, (int)m->nring, x + 0.5, y + 0.5);
            pic.data[0][y * pic.stride[0] + x] = in ? 90 : 160;
            pic.data[1][(y / 2) * pic.stride[1] + x / 2] = in ? 120 : 190;
            pic.data[2][(y / 2) * pic.stride[2] + x / 2] = 128;
        }
    double ratio = 0;
    assert_int_equal(parke_fit_outline_ratio(m, &pose, &pic, &ratio), 0);
    print_message("outline ratio %.3f (painted 1.2)\n", ratio);
    assert_true(fabs(ratio - 1.2) < 0.02);
    assert_int_equal(parke_fit_scale_cranium(m, &pose, ratio), 0);
    for (int k = 0; k < PARKE_NUM_LANDMARKS; k++)
        for (int j = 0; j < 3; j++) {
            int v = m->landmarks[k].v[j];
            assert_int_equal(m->verts[v].x, g->verts[v].x);
            assert_int_equal(m->verts[v].y, g->verts[v].y);
            assert_int_equal(m->verts[v].z, g->verts[v].z);
        }
    assert_int_equal(parke_fit_outline_ratio(m, &pose, &pic, &ratio), 0);
    print_message("after the scale %.3f\n", ratio);
    assert_true(fabs(ratio - 1.0) < 0.02);
    /* a plain picture has no outline: ratio 1 */
    memset(pic.data[0], 100, (size_t)pic.stride[0] * 320);
    memset(pic.data[1], 128, (size_t)pic.stride[1] * 160);
    assert_int_equal(parke_fit_outline_ratio(m, &pose, &pic, &ratio), PARKE_ERR_DATA);
    assert_true(ratio == 1);
    assert_int_equal(parke_fit_scale_cranium(m, &pose, 3), PARKE_ERR(EINVAL));
    parke_picture_free(&pic);
    free(ring);
    parke_model_free(&m);
}

static void test_to_fixed(void **state)
{
    Synth *s = malloc(sizeof(*s));
    ParkeFitResult fit = {0};
    ParkePose p;
    int32_t au[6];
    assert_non_null(s);
    make_synth(s);
    fit.pose = (ParkePosef){2 * PI / 65536 * 100.5, -0.3, 2 * PI + 0.1, 12.25, -3.5 / 65536, 1.5};
    fit.unit[0] = 0.50012;              /* 2048.49 -> 2048 */
    fit.unit[1] = 1.7;                  /* clamped to max 4096 */
    fit.unit[2] = 0.3;                  /* an SU: not part of the keyframe AUs */
    assert_int_equal(parke_fit_to_fixed(&s->m, &fit, &p, au, 6), 0);
    assert_int_equal(p.yaw, 101);       /* 100.5 rounds half up */
    assert_int_equal(p.pitch, (int32_t)floor(-0.3 / (2 * PI) * 65536 + 0.5));
    assert_int_equal(p.roll, (int32_t)floor(0.1 / (2 * PI) * 65536 + 0.5));   /* wrapped */
    assert_int_equal(p.tx, 12 * 65536 + 16384);
    assert_int_equal(p.ty, -3);         /* -3.5 rounds half up */
    assert_int_equal(p.scale, 98304);
    assert_int_equal(au[0], 2048);
    assert_int_equal(au[1], 4096);
    assert_int_equal(au[2], 0);
    assert_int_equal(au[5], 0);
    fit.pose.yaw = 3.0;                 /* past 90 degrees: clamped */
    assert_int_equal(parke_fit_to_fixed(&s->m, &fit, &p, au, 6), 0);
    assert_int_equal(p.yaw, 16384);
    fit.pose.scale = NAN;
    assert_int_equal(parke_fit_to_fixed(&s->m, &fit, &p, au, 6), PARKE_ERR(EINVAL));
    free(s);
}

static void test_degenerate_landmarks(void **state)
{
    Synth *s = malloc(sizeof(*s));
    float lm[68][2];
    ParkeFitSettings set;
    ParkeFitResult fit;
    ParkeFitGlobal g;
    double v[3 * SNV];
    assert_non_null(s);
    make_synth(s);
    parke_fit_default_settings(&set);
    for (int k = 0; k < 68; k++)
        lm[k][0] = 10 + 2.0f * k, lm[k][1] = 5 + 1.0f * k;            /* one line */
    assert_int_equal(parke_fit_landmarks(&s->m, lm, &set, &fit), PARKE_ERR_DATA);
    assert_int_equal(parke_fit_global(&s->m, lm, &set, 0, 0, &g), PARKE_ERR_DATA);
    for (int k = 0; k < 68; k++)
        lm[k][0] = 50, lm[k][1] = 60;                                  /* identical */
    assert_int_equal(parke_fit_landmarks(&s->m, lm, &set, &fit), PARKE_ERR_DATA);
    assert_int_equal(synth_landmarks(&s->m, true_unit, &true_pose, 0, 1, lm), 0);
    lm[40][1] = NAN;
    assert_int_equal(parke_fit_landmarks(&s->m, lm, &set, &fit), PARKE_ERR(EINVAL));
    assert_int_equal(parke_fit_global(&s->m, lm, &set, 0, 0, &g), PARKE_ERR(EINVAL));
    fit.pose = true_pose;
    assert_int_equal(parke_fit_specific_vertices(&s->m, lm, &set, &fit, v, NULL), PARKE_ERR(EINVAL));
    /* a NaN point left out by the mask is fine */
    uint8_t use[68];
    memset(use, 1, sizeof(use));
    use[40] = 0;
    set.use = use;
    assert_int_equal(parke_fit_landmarks(&s->m, lm, &set, &fit), 0);
    assert_int_equal(parke_fit_specific_vertices(&s->m, lm, &set, &fit, v, NULL), 0);
    for (int i = 0; i < 3 * SNV; i++)
        assert_true(isfinite(v[i]));
    set.use = NULL;
    set.sigma_lm = 0;
    assert_int_equal(parke_fit_landmarks(&s->m, lm, &set, &fit), PARKE_ERR(EINVAL));
    assert_int_equal(parke_fit_landmarks(NULL, lm, &set, &fit), PARKE_ERR(EINVAL));
    free(s);
}

/* Random landmark sets on the built-in model: an error or a finite fit and
 * a finite specific model, never a crash (seeded, reproducible). */
static void test_random_landmarks(void **state)
{
    const ParkeModel *m = parke_model_builtin();
    unsigned seed = 12345;
    if (!m) {
        print_message("no built-in model: skipping\n");
        skip();
    }
    double *v = malloc(sizeof(double) * 3 * m->nverts);
    assert_non_null(v);
    for (int trial = 0; trial < 12; trial++) {
        float lm[68][2];
        ParkeFitSettings set;
        ParkeFitResult fit;
        for (int k = 0; k < 68; k++)
            for (int a = 0; a < 2; a++) {
                seed = seed * 1103515245u + 12345u;
                lm[k][a] = (float)(((seed >> 8) & 0xffff) / 65536.0 * 300);
            }
        parke_fit_default_settings(&set);
        set.interp = trial & 1;
        if (parke_fit_landmarks(m, lm, &set, &fit))
            continue;
        assert_true(isfinite(fit.pose.yaw) && isfinite(fit.pose.scale) && fit.pose.scale > 0);
        int ret = parke_fit_specific_vertices(m, lm, &set, &fit, v, NULL);
        assert_true(ret == 0 || ret == PARKE_ERR_DATA);
        for (uint32_t i = 0; ret == 0 && i < 3 * m->nverts; i++)
            assert_true(isfinite(v[i]));
    }
    free(v);
}

/* The built-in model on the hand-annotated photos of ../shared/data. */
static void test_fit_annotated_photos(void **state)
{
    static const char *names[] = {"breakingbad", "einstein", "takeo"};
    const char *dir = getenv("PARKE_SHARED_DATA");
    const ParkeModel *m = parke_model_builtin();
    char path[1024], err[256];
    if (!dir) {
        print_message("PARKE_SHARED_DATA not set: skipping the annotated photos\n");
        skip();
    }
    if (!m) {
        print_message("no built-in model: skipping the annotated photos\n");
        skip();
    }
    for (int i = 0; i < 3; i++) {
        float lm[68][2];
        ParkeFitSettings set;
        ParkeFitResult fit;
        snprintf(path, sizeof(path), "%s/images/%s.pts", dir, names[i]);
        if (parke_pts_load(path, lm, err, sizeof(err))) {
            print_message("%s: %s: skipping\n", path, err);
            skip();
        }
        parke_fit_default_settings(&set);
        assert_int_equal(parke_fit_landmarks(m, lm, &set, &fit), 0);
        print_message("%s: mean error %.4f of the eye-corner distance (%.2f px rms), "
                      "yaw %.1f pitch %.1f roll %.1f deg\n", names[i], fit.mean_norm, fit.rms_px,
                      fit.pose.yaw * 180 / PI, fit.pose.pitch * 180 / PI, fit.pose.roll * 180 / PI);
        assert_true(fit.mean_norm < 0.12);
        ParkeModel *sp = NULL;
        assert_int_equal(parke_fit_specific(m, lm, &set, &fit, &sp, NULL), 0);
        parke_model_free(&sp);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_projection_matches_renderer),
        cmocka_unit_test(test_global_fit_recovers_affine),
        cmocka_unit_test(test_fit_synthetic),
        cmocka_unit_test(test_fit_model_reused),
        cmocka_unit_test(test_fit_builtin_synthetic),
        cmocka_unit_test(test_fit_warm_start_and_perspective),
        cmocka_unit_test(test_photo_fit_perspective),
        cmocka_unit_test(test_specific_model),
        cmocka_unit_test(test_cranium_outline),
        cmocka_unit_test(test_to_fixed),
        cmocka_unit_test(test_degenerate_landmarks),
        cmocka_unit_test(test_random_landmarks),
        cmocka_unit_test(test_fit_annotated_photos),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
