/*
 * Fixed-point trig, rotation and projection against the float reference.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "project.h"
#include "synth_head.h"
#include "trig.h"

static unsigned seed_from_env(void)
{
    const char *s = getenv("PARKE_SEED");
    unsigned seed = s ? (unsigned)strtoul(s, NULL, 10) : 20261213u;
    printf("seed %u (set PARKE_SEED to change)\n", seed);
    return seed;
}

static double urand(unsigned *st, double lo, double hi)
{
    *st = *st * 1103515245u + 12345u;
    return lo + (hi - lo) * ((*st >> 8) & 0xffffff) / 16777216.0;
}

static void test_trig_accuracy(void **state)
{
    (void)state;
    long double maxerr = 0;
    for (int32_t a = 0; a < 65536; a++) {
        int32_t s, c;
        parke_sincos_q30(a, &s, &c);
        long double t = 2 * 3.14159265358979323846264338327950288L * a / 65536;
        long double es = fabsl(s - sinl(t) * 1073741824.0L), ec = fabsl(c - cosl(t) * 1073741824.0L);
        maxerr = es > maxerr ? es : maxerr;
        maxerr = ec > maxerr ? ec : maxerr;
    }
    printf("max |error| over all angles: %.3Lf units of 2^-30\n", maxerr);
    assert_true(maxerr <= 3.0L);
}

static void test_trig_symmetry(void **state)
{
    (void)state;
    for (int32_t a = -70000; a < 70000; a++) {
        int32_t s, c, s2, c2;
        parke_sincos_q30(a, &s, &c);
        parke_sincos_q30(-a, &s2, &c2);
        assert_int_equal(s2, -s);
        assert_int_equal(c2, c);
        parke_sincos_q30(a + 16384, &s2, &c2);
        assert_int_equal(s2, c);
        assert_int_equal(c2, -s);
        parke_sincos_q30(a + 65536, &s2, &c2);
        assert_int_equal(s2, s);
        assert_int_equal(c2, c);
    }
    int32_t s, c;
    parke_sincos_q30(0, &s, &c);
    assert_int_equal(s, 0);
    assert_int_equal(c, 1 << 30);
}

static void random_pose(unsigned *st, ParkePosef *pf)
{
    pf->yaw = urand(st, -1.4, 1.4);
    pf->pitch = urand(st, -0.8, 0.8);
    pf->roll = urand(st, -0.8, 0.8);
    pf->tx = urand(st, 0, 640);
    pf->ty = urand(st, 0, 480);
    pf->scale = urand(st, 0.3, 2.5);
}

static void test_rotation_matches_float(void **state)
{
    (void)state;
    unsigned st = seed_from_env();
    for (int i = 0; i < 2000; i++) {
        ParkePosef pf;
        ParkePose p;
        random_pose(&st, &pf);
        parke_pose_quantise(&pf, &p);
        parke_pose_dequantise(&p, &pf);
        int32_t r[9];
        parke_rotation_q30(&p, r);
        /* the columns of R are the images of the unit axes */
        for (int j = 0; j < 3; j++) {
            double e[3] = { j == 0, j == 1, j == 2 }, o[3];
            ParkePosef q = pf;
            q.tx = q.ty = 0;
            q.scale = 1;
            parke_project_point_ref(e, &q, 0, o);
            assert_true(fabs(r[j] / 1073741824.0 - o[0]) < 1e-8);
            assert_true(fabs(r[3 + j] / 1073741824.0 - o[1]) < 1e-8);
            assert_true(fabs(r[6 + j] / 1073741824.0 - o[2]) < 1e-8);
        }
    }
}

static void check_projection(double focal)
{
    unsigned st = seed_from_env();
    ParkeModel *m = synth_head();
    int n = (int)m->nverts;
    ParkeVec3i *def = malloc(n * sizeof(*def));
    ParkeScreenVertex *sv = malloc(n * sizeof(*sv));
    double *ref = malloc(3 * n * sizeof(*ref));
    double maxd = 0, maxz = 0;
    for (int i = 0; i < 300; i++) {
        ParkePosef pf;
        ParkePose p;
        random_pose(&st, &pf);
        parke_pose_quantise(&pf, &p);
        parke_pose_dequantise(&p, &pf);
        int32_t au = (int32_t)urand(&st, -1000, 5000);
        double auf = au / 4096.0;
        parke_deform(m, &au, 1, def);
        assert_int_equal(parke_project(def, n, &p, (int32_t)(focal * 65536), sv), 0);
        parke_project_ref(m, &auf, 1, &pf, focal, ref);
        for (int k = 0; k < n; k++) {
            double dx = fabs(sv[k].x / 16.0 - ref[3 * k]), dy = fabs(sv[k].y / 16.0 - ref[3 * k + 1]);
            double dz = fabs(sv[k].z / 65536.0 - ref[3 * k + 2]);
            maxd = dx > maxd ? dx : maxd;
            maxd = dy > maxd ? dy : maxd;
            maxz = dz > maxz ? dz : maxz;
        }
    }
    printf("focal %.0f: max |screen error| %.4f px, max |depth error| %.6f mm\n", focal, maxd, maxz);
    /* Q4 rounding is 1/32 px; the rest is the rounding of R, tx, f */
    assert_true(maxd <= 0.04);
    assert_true(maxz <= 0.001);
    free(def);
    free(sv);
    free(ref);
    synth_head_free(m);
}

static void test_project_orthographic(void **state)
{
    (void)state;
    check_projection(0);
}

static void test_project_perspective(void **state)
{
    (void)state;
    check_projection(600);
}

static void test_deform_clamps_intensity(void **state)
{
    (void)state;
    ParkeModel *m = synth_head();
    int n = (int)m->nverts;
    ParkeVec3i *a = malloc(n * sizeof(*a)), *b = malloc(n * sizeof(*b));
    int32_t big = 100000, one = 4096;
    parke_deform(m, &big, 1, a);
    parke_deform(m, &one, 1, b);
    assert_memory_equal(a, b, n * sizeof(*a));
    parke_deform(m, NULL, 0, a);
    for (int k = 0; k < n; k++)
        assert_int_equal(a[k].y, m->verts[k].y);
    /* a displaced vertex moves by round(4096 * d / 4096) = d */
    const ParkeDisplacement *d = &m->units[0].d[m->units[0].count - 1];
    assert_int_equal(b[d->vertex].y, m->verts[d->vertex].y + d->dy);
    ParkePose p = { 0, 0, 0, 0, 0, 0 };
    ParkeScreenVertex sv;
    assert_int_equal(parke_project(a, 1, &p, 0, &sv), PARKE_ERR(EINVAL));
    free(a);
    free(b);
    synth_head_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_trig_accuracy),
        cmocka_unit_test(test_trig_symmetry),
        cmocka_unit_test(test_rotation_matches_float),
        cmocka_unit_test(test_project_orthographic),
        cmocka_unit_test(test_project_perspective),
        cmocka_unit_test(test_deform_clamps_intensity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
