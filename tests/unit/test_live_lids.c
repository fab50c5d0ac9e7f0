/*
 * The eyelids fitted to the person (encoder/live_eyes.c parke_live_fit_lid):
 * a specific model whose upper lid stands higher or lower than the generic
 * model's gap gets its lid vertices and the keyframe's AU45 moved together,
 * so that the keyframe draws the same lids and AU45 = 1 puts the upper lid's
 * edge onto the lower lid; past the unit's range the AU stops at its end.
 * The eye choice keeps the candidate nearer the last frame's lids unless the
 * other draws closer by a margin.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdlib.h>

#include <cmocka.h>

#include "fixed.h"
#include "live_internal.h"
#include "model.h"
#include "project.h"

/* The generic vertex that vertex d->vertex moves onto at AU45 = 1, -1 none. */
static int peer(const ParkeModel *g, const ParkeDisplacement *d)
{
    const ParkeVec3i *a = &g->verts[d->vertex];
    for (uint32_t i = 0; i < g->nverts; i++)
        if (i != d->vertex && llabs((int64_t)g->verts[i].x - a->x - d->dx) < 656 &&
            llabs((int64_t)g->verts[i].y - a->y - d->dy) < 656 &&
            llabs((int64_t)g->verts[i].z - a->z - d->dz) < 656)
            return (int)i;
    return -1;
}

/* Vertex v of m at intensity a of unit u alone (docs/renderer.md §3.1). */
static void deformed(const ParkeModel *m, int u, int32_t a, uint32_t v, int64_t p[3])
{
    p[0] = m->verts[v].x, p[1] = m->verts[v].y, p[2] = m->verts[v].z;
    const ParkeUnit *un = &m->units[u];
    a = parke_clamp(a, un->min, un->max);
    for (uint32_t k = 0; k < un->count; k++)
        if (un->d[k].vertex == v) {
            p[0] += parke_rshift_round((int64_t)a * un->d[k].dx, 12);
            p[1] += parke_rshift_round((int64_t)a * un->d[k].dy, 12);
            p[2] += parke_rshift_round((int64_t)a * un->d[k].dz, 12);
        }
}

/* A specific model whose AU45L lid edge stands at `gap` generic gaps from
 * the lower lid at keyframe AU45L key (Q12); fitted, checked. */
static void check_gap(double gap, int32_t key, int32_t want_au, int shuts)
{
    const ParkeModel *g = parke_model_builtin();
    assert_non_null(g);
    ParkeModel *m;
    assert_int_equal(parke_model_clone(g, &m), 0);
    int u = parke_model_find_unit(m, "AU45L");
    assert_true(u >= 0);
    const ParkeUnit *un = &m->units[u];
    /* the edge at gap - key/4096 generic gaps at AU45L 0 */
    double up = gap - 1 + key / 4096.0;
    int edges = 0;
    for (uint32_t k = 0; k < un->count; k++) {
        const ParkeDisplacement *d = &un->d[k];
        if (peer(g, d) < 0)
            continue;
        m->verts[d->vertex].x -= (int32_t)lround(up * d->dx);
        m->verts[d->vertex].y -= (int32_t)lround(up * d->dy);
        m->verts[d->vertex].z -= (int32_t)lround(up * d->dz);
        edges++;
    }
    assert_true(edges >= 5);
    int nau = parke_model_num_aus(m);
    int32_t au[PARKE_MAX_UNITS] = { 0 };
    au[u] = key;
    static int64_t before[PARKE_MAX_VERTICES][3];
    for (uint32_t k = 0; k < un->count; k++)
        deformed(m, u, key, un->d[k].vertex, before[k]);
    double got = parke_live_fit_lid(m, g, au, nau, u);
    print_message("gap %.2f at AU45L %.2f: fitted %.4f, keyframe AU45L %.4f\n", gap, key / 4096.0,
                  got, au[u] / 4096.0);
    assert_true(got > gap - 0.01 && got < gap + 0.01);
    assert_true(abs(au[u] - want_au) <= 4);
    for (uint32_t k = 0; k < un->count; k++) {
        int64_t now[3], shut[3];
        deformed(m, u, au[u], un->d[k].vertex, now);
        for (int c = 0; c < 3; c++)   /* the keyframe draws the same lids */
            assert_true(llabs(now[c] - before[k][c]) <= 1);
        int p = peer(g, &un->d[k]);
        if (p < 0 || !shuts)
            continue;
        deformed(m, u, 4096, un->d[k].vertex, shut);
        assert_true(llabs(shut[0] - m->verts[p].x) < 656);   /* 0.01 mm */
        assert_true(llabs(shut[1] - m->verts[p].y) < 656);
        assert_true(llabs(shut[2] - m->verts[p].z) < 656);
    }
    parke_model_free(&m);
}

static void test_wide_eye(void **state)
{
    (void)state;
    check_gap(1.2, 0, -819, 1);         /* GRID's eyes: 1.09-1.25 generic gaps */
}

static void test_half_shut_keyframe(void **state)
{
    (void)state;
    check_gap(1.1, 1000, -410, 1);      /* the keyframe's AU45 given back */
}

static void test_narrow_eye(void **state)
{
    (void)state;
    check_gap(0.8, 0, 819, 1);          /* akiyo's lowered lids: 0.53 */
}

static void test_past_the_range(void **state)
{
    (void)state;
    check_gap(1.7, 0, -2048, 0);        /* AU45 stops at its minimum -0.5 */
}

static void test_no_unit(void **state)
{
    (void)state;
    const ParkeModel *g = parke_model_builtin();
    ParkeModel *m;
    assert_int_equal(parke_model_clone(g, &m), 0);
    int32_t au[PARKE_MAX_UNITS] = { 0 };
    int nau = parke_model_num_aus(m);
    assert_true(parke_live_fit_lid(m, g, au, nau, -1) == 0);
    assert_true(parke_live_fit_lid(m, g, au, nau, nau) == 0);
    /* a unit without a lid edge (AU26 moves the jaw) is left alone */
    int u = parke_model_find_unit(m, "AU26");
    int32_t x0 = m->verts[m->units[u].d[0].vertex].y;
    assert_true(parke_live_fit_lid(m, g, au, nau, u) == 0);
    assert_int_equal(m->verts[m->units[u].d[0].vertex].y, x0);
    assert_int_equal(au[u], 0);
    parke_model_free(&m);
}

/* The eye choice's hysteresis (parke_live_eye_pick): a = the EAR's AU45,
 * b = the fit's, errors of their renders around the eye. */
static void test_eye_pick(void **state)
{
    (void)state;
    const int32_t near_a = 1900, near_b = 0;
    /* no last frame: the lower error, a on a tie */
    assert_int_equal(parke_live_eye_pick(100, 99, 2048, 0, NULL, 0.1), 1);
    assert_int_equal(parke_live_eye_pick(100, 100, 2048, 0, NULL, 0.1), 0);
    assert_int_equal(parke_live_eye_pick(99, 100, 2048, 0, NULL, 0.1), 0);
    /* last frame near a: b must be better by a tenth */
    assert_int_equal(parke_live_eye_pick(100, 95, 2048, 0, &near_a, 0.1), 0);
    assert_int_equal(parke_live_eye_pick(100, 90, 2048, 0, &near_a, 0.1), 1);
    /* last frame near b: b stays unless a is better by a tenth */
    assert_int_equal(parke_live_eye_pick(95, 100, 2048, 0, &near_b, 0.1), 1);
    assert_int_equal(parke_live_eye_pick(90, 100, 2048, 0, &near_b, 0.1), 0);
    /* a blink (the shut lid's render far closer) goes through */
    assert_int_equal(parke_live_eye_pick(300, 1000, 4096, 0, &near_b, 0.1), 0);
    /* stay 0: the lower error whatever the last frame */
    assert_int_equal(parke_live_eye_pick(100, 99, 2048, 0, &near_a, 0), 1);
    assert_int_equal(parke_live_eye_pick(99, 100, 2048, 0, &near_b, 0), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wide_eye),
        cmocka_unit_test(test_half_shut_keyframe),
        cmocka_unit_test(test_narrow_eye),
        cmocka_unit_test(test_past_the_range),
        cmocka_unit_test(test_no_unit),
        cmocka_unit_test(test_eye_pick),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
