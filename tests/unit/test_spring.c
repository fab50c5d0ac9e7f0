/* Spring-frame relaxation: equilibrium, solver agreement, rigid motions,
 * floating parts and degenerate input. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "parke/common.h"
#include "spring.h"

#define GW 9
#define GH 7
#define NGRID (GW * GH)
#define NV (NGRID + 3)           /* plus one separate triangle (an "eyeball") */
#define NT (2 * (GW - 1) * (GH - 1) + 1)

typedef struct Mesh {
    double rest[3 * NV];
    uint8_t held[NV];
    uint16_t tris[3 * NT];
} Mesh;

/* A bumpy grid, held on its border and at two inner points, plus a loose
 * triangle inside its hull. */
static void make_mesh(Mesh *m)
{
    int t = 0;
    memset(m, 0, sizeof(*m));
    for (int y = 0; y < GH; y++)
        for (int x = 0; x < GW; x++) {
            int i = y * GW + x;
            m->rest[3 * i] = 10.0 * x + 1.5 * sin(y);
            m->rest[3 * i + 1] = 8.0 * y + 1.0 * cos(x);
            m->rest[3 * i + 2] = 5.0 * sin(0.5 * x) * cos(0.4 * y);
            m->held[i] = x == 0 || y == 0 || x == GW - 1 || y == GH - 1;
        }
    m->held[2 * GW + 3] = 1;
    m->held[4 * GW + 5] = 1;
    for (int y = 0; y + 1 < GH; y++)
        for (int x = 0; x + 1 < GW; x++) {
            uint16_t a = (uint16_t)(y * GW + x), b = (uint16_t)(a + 1);
            uint16_t c = (uint16_t)(a + GW), d = (uint16_t)(c + 1);
            uint16_t q[6] = {a, b, d, a, d, c};
            memcpy(m->tris + 3 * t, q, sizeof(q));
            t += 2;
        }
    for (int k = 0; k < 3; k++) {
        int i = NGRID + k;
        m->rest[3 * i] = 40 + 3 * (k == 1);
        m->rest[3 * i + 1] = 24 + 3 * (k == 2);
        m->rest[3 * i + 2] = -2;
        m->tris[3 * t + k] = (uint16_t)i;
    }
}

/* Targets: the rest positions, with some held vertices pushed around. */
static void deform_targets(const Mesh *m, double *pos)
{
    memcpy(pos, m->rest, sizeof(m->rest));
    for (int i = 0; i < NV; i++)
        if (m->held[i]) {
            pos[3 * i] += 2.0 * sin(0.7 * i);
            pos[3 * i + 1] += 1.5 * cos(1.3 * i);
        }
}

static void solve(const Mesh *m, int solver, int law, int align, double *pos,
                  ParkeSpringStats *st)
{
    ParkeSpring *s = NULL;
    ParkeSpringSettings set;
    parke_spring_default_settings(&set);
    set.solver = solver;
    set.law = law;
    set.align = align;
    set.max_iter = 200000;
    set.max_outer = 2000;
    set.outer_tol = 1e-9;
    assert_int_equal(parke_spring_create(&s, NV, m->tris, NT), 0);
    assert_int_equal(parke_spring_count(s), (GW - 1) * GH + GW * (GH - 1) + (GW - 1) * (GH - 1) + 3);
    int ret = parke_spring_solve(s, &set, m->rest, m->held, pos, st);
    if (ret)
        print_message("solver %d law %d align %d: %d after %d iterations, %d outer, residual %g of %g\n",
                      solver, law, align, ret, st->iterations, st->outer, st->residual, st->residual0);
    assert_int_equal(ret, 0);
    parke_spring_free(&s);
    assert_null(s);
}

/* Independent check of equilibrium of the linear law: the net force on every
 * free grid vertex, recomputed here from the triangles. */
static double max_linear_force(const Mesh *m, const double *pos)
{
    double f[2 * NV] = {0}, worst = 0;
    for (int t = 0; t < NT; t++)
        for (int e = 0; e < 3; e++) {
            int i = m->tris[3 * t + e], j = m->tris[3 * t + (e + 1) % 3];
            /* interior edges belong to two triangles: weight each half */
            int inner = 0;
            for (int u = 0; u < NT; u++)
                for (int g = 0; g < 3 && u != t; g++) {
                    int a = m->tris[3 * u + g], b = m->tris[3 * u + (g + 1) % 3];
                    inner |= (a == j && b == i) || (a == i && b == j);
                }
            double w = inner ? 0.5 : 1.0;
            for (int a = 0; a < 2; a++) {
                double d = (pos[3 * j + a] - pos[3 * i + a]) - (m->rest[3 * j + a] - m->rest[3 * i + a]);
                f[2 * i + a] += w * d;
                f[2 * j + a] -= w * d;
            }
        }
    for (int i = 0; i < NGRID; i++)
        if (!m->held[i])
            worst = fmax(worst, fmax(fabs(f[2 * i]), fabs(f[2 * i + 1])));
    return worst;
}

static void test_linear_equilibrium(void **state)
{
    Mesh m;
    double pos[3 * NV];
    ParkeSpringStats st;
    make_mesh(&m);
    deform_targets(&m, pos);
    solve(&m, PARKE_SPRING_CG, PARKE_SPRING_LINEAR, 0, pos, &st);
    assert_true(st.residual0 > 1.0);
    assert_true(st.residual < 1e-8 * st.residual0);
    assert_true(st.iterations > 0);
    assert_int_equal(st.floating, 3);
    assert_true(max_linear_force(&m, pos) < 1e-7);
    for (int i = 0; i < NV; i++)
        assert_true(pos[3 * i + 2] == m.rest[3 * i + 2]);     /* depth fixed */
}

static double max_diff(const double *a, const double *b, int n)
{
    double d = 0;
    for (int i = 0; i < n; i++)
        d = fmax(d, fabs(a[i] - b[i]));
    return d;
}

static void test_cg_matches_gauss_seidel(void **state)
{
    Mesh m;
    double a[3 * NV], b[3 * NV];
    ParkeSpringStats sa, sb;
    make_mesh(&m);
    for (int law = PARKE_SPRING_LINEAR; law <= PARKE_SPRING_HOOKE; law++) {
        deform_targets(&m, a);
        deform_targets(&m, b);
        solve(&m, PARKE_SPRING_CG, law, 1, a, &sa);
        solve(&m, PARKE_SPRING_GAUSS_SEIDEL, law, 1, b, &sb);
        assert_true(max_diff(a, b, 3 * NV) < 1e-6);
        assert_true(sb.iterations > sa.iterations / 4);   /* both really iterated */
    }
}

static void test_hooke_lowers_its_energy(void **state)
{
    Mesh m;
    double lin[3 * NV], hk[3 * NV];
    ParkeSpringStats sl, sh, sx;
    make_mesh(&m);
    deform_targets(&m, lin);
    deform_targets(&m, hk);
    solve(&m, PARKE_SPRING_CG, PARKE_SPRING_LINEAR, 0, lin, &sl);
    solve(&m, PARKE_SPRING_CG, PARKE_SPRING_HOOKE, 0, hk, &sh);
    assert_true(sh.outer > 1 && sh.outer <= 30);     /* Newton: a few steps */
    assert_true(sh.residual <= 1e-9 * sh.residual0 * 1.0001);
    /* Hooke energy of the linear solution, measured by a zero-step solve */
    ParkeSpring *s = NULL;
    ParkeSpringSettings set;
    uint8_t all[NV];
    memset(all, 1, sizeof(all));
    parke_spring_default_settings(&set);
    set.law = PARKE_SPRING_HOOKE;
    set.align = 0;
    assert_int_equal(parke_spring_create(&s, NV, m.tris, NT), 0);
    assert_int_equal(parke_spring_solve(s, &set, m.rest, all, lin, &sx), 0);
    parke_spring_free(&s);
    assert_true(sh.energy < sx.energy);
}

static void test_rigid_motion_is_exact(void **state)
{
    Mesh m;
    double pos[3 * NV], want[3 * NV];
    double c = cos(0.3), s = sin(0.3);
    ParkeSpringStats st;
    make_mesh(&m);
    for (int law = PARKE_SPRING_LINEAR; law <= PARKE_SPRING_HOOKE; law++) {
        for (int i = 0; i < NV; i++) {
            const double *r = m.rest + 3 * i;
            want[3 * i] = c * r[0] - s * r[1] + 17.25;
            want[3 * i + 1] = s * r[0] + c * r[1] - 4.5;
            want[3 * i + 2] = r[2];
        }
        memcpy(pos, want, sizeof(pos));
        for (int i = 0; i < NV; i++)
            if (!m.held[i])
                pos[3 * i] = pos[3 * i + 1] = 1e6;           /* ignored */
        solve(&m, PARKE_SPRING_CG, law, 1, pos, &st);
        assert_true(max_diff(pos, want, 3 * NV) < 1e-9);   /* incl. the loose triangle */
    }
    /* without alignment the linear law reproduces translations exactly */
    for (int i = 0; i < NV; i++) {
        want[3 * i] = m.rest[3 * i] + 3.0;
        want[3 * i + 1] = m.rest[3 * i + 1] - 2.0;
        want[3 * i + 2] = m.rest[3 * i + 2];
    }
    memcpy(pos, want, sizeof(pos));
    solve(&m, PARKE_SPRING_GAUSS_SEIDEL, PARKE_SPRING_LINEAR, 0, pos, &st);
    assert_true(max_diff(pos, want, 3 * NV) < 1e-8);
}

static void assert_all_finite(const double *p, int n)
{
    for (int i = 0; i < n; i++)
        assert_true(isfinite(p[i]));
}

static void test_degenerate_input(void **state)
{
    Mesh m;
    double pos[3 * NV], rest0[3 * NV] = {0};
    uint8_t none[NV] = {0};
    ParkeSpring *s = NULL;
    ParkeSpringSettings set;
    ParkeSpringStats st;
    make_mesh(&m);
    parke_spring_default_settings(&set);
    assert_int_equal(parke_spring_create(&s, NV, m.tris, NT), 0);
    for (int law = PARKE_SPRING_LINEAR; law <= PARKE_SPRING_HOOKE; law++) {
        for (int solver = PARKE_SPRING_CG; solver <= PARKE_SPRING_GAUSS_SEIDEL; solver++) {
            set.law = law;
            set.solver = solver;
            /* all rest points coincide: zero-length springs */
            deform_targets(&m, pos);
            assert_true(parke_spring_solve(s, &set, rest0, m.held, pos, &st) >= PARKE_ERR(EAGAIN));
            assert_all_finite(pos, 3 * NV);
            /* nothing held: the rest state */
            deform_targets(&m, pos);
            assert_int_equal(parke_spring_solve(s, &set, m.rest, none, pos, &st), 0);
            assert_true(max_diff(pos, m.rest, 3 * NV) == 0);
            assert_int_equal(st.floating, NV);
        }
    }
    /* NaN target or rest: an error, pos untouched */
    deform_targets(&m, pos);
    pos[0] = NAN;
    assert_int_equal(parke_spring_solve(s, &set, m.rest, m.held, pos, &st), PARKE_ERR(EINVAL));
    assert_true(isnan(pos[0]));
    m.rest[3 * 10 + 2] = INFINITY;
    deform_targets(&m, pos);
    assert_int_equal(parke_spring_solve(s, &set, m.rest, m.held, pos, &st), PARKE_ERR(EINVAL));
    set.tol = 0;
    assert_int_equal(parke_spring_solve(s, &set, rest0, m.held, pos, &st), PARKE_ERR(EINVAL));
    parke_spring_free(&s);
    /* bad meshes */
    m.tris[5] = NV;
    assert_int_equal(parke_spring_create(&s, NV, m.tris, NT), PARKE_ERR(EINVAL));
    assert_int_equal(parke_spring_create(&s, 0, m.tris, NT), PARKE_ERR(EINVAL));
    assert_int_equal(parke_spring_create(&s, NV, NULL, NT), PARKE_ERR(EINVAL));
    assert_null(s);
    parke_spring_free(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear_equilibrium),
        cmocka_unit_test(test_cg_matches_gauss_seidel),
        cmocka_unit_test(test_hooke_lowers_its_energy),
        cmocka_unit_test(test_rigid_motion_is_exact),
        cmocka_unit_test(test_degenerate_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
