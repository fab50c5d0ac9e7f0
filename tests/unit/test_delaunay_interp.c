/* Delaunay interpolation: exact for affine maps, identity outside the hull,
 * flipped triangles counted, bad input refused. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "delaunay_interp.h"
#include "parke/common.h"

#define NC 16

static void affine(const double *in, double *out)
{
    double x = in[0], y = in[1];
    out[0] = 1.1 * x + 0.2 * y + 5;
    out[1] = -0.15 * x + 0.9 * y - 3;
}

static void make_controls(double *before, double *after)
{
    for (int i = 0; i < NC; i++) {
        before[2 * i] = 10.0 * (i % 4) + 0.7 * (i / 4);
        before[2 * i + 1] = 10.0 * (i / 4) + 0.3 * (i % 4) * (i % 4);
        affine(before + 2 * i, after + 2 * i);
    }
}

static void test_affine_map_is_exact(void **state)
{
    double before[2 * NC], after[2 * NC], pts[3 * 5], want[2];
    ParkeDelaunayInterpStats st;
    make_controls(before, after);
    double in[5][2] = {{5, 5}, {12.5, 17}, {29, 25}, {-20, 4}, {100, 100}};
    for (int i = 0; i < 5; i++)
        pts[3 * i] = in[i][0], pts[3 * i + 1] = in[i][1], pts[3 * i + 2] = 7;
    assert_int_equal(parke_delaunay_interp(before, after, NC, 16, pts, pts, 5, 3, &st), 0);
    assert_true(st.ntris >= NC);
    assert_int_equal(st.flipped, 0);
    assert_int_equal(st.inside, 3);
    for (int i = 0; i < 3; i++) {
        affine(in[i], want);
        /* the triangulation is of after rounded to 1/16: error below that */
        assert_true(fabs(pts[3 * i] - want[0]) < 0.1 && fabs(pts[3 * i + 1] - want[1]) < 0.1);
        assert_true(pts[3 * i + 2] == 7);
    }
    for (int i = 3; i < 5; i++)     /* outside: unchanged */
        assert_true(pts[3 * i] == in[i][0] && pts[3 * i + 1] == in[i][1]);
    /* a control point maps exactly onto its after position */
    double c[2] = {before[10], before[11]};
    assert_int_equal(parke_delaunay_interp(before, after, NC, 16, c, c, 1, 2, &st), 0);
    assert_true(fabs(c[0] - after[10]) < 1e-9 && fabs(c[1] - after[11]) < 1e-9);
}

static void test_flips_counted(void **state)
{
    double before[2 * NC], after[2 * NC];
    ParkeDelaunayInterpStats st;
    make_controls(before, after);
    before[2 * 5] += 14;            /* push an inner control point past its neighbour */
    assert_int_equal(parke_delaunay_interp(before, after, NC, 16, NULL, NULL, 0, 2, &st), 0);
    assert_true(st.flipped > 0);
}

static void test_bad_input(void **state)
{
    double before[2 * NC], after[2 * NC], p[2] = {1, 1};
    make_controls(before, after);
    after[3] = NAN;
    assert_int_equal(parke_delaunay_interp(before, after, NC, 16, p, p, 1, 2, NULL), PARKE_ERR(EINVAL));
    make_controls(before, after);
    assert_int_equal(parke_delaunay_interp(before, after, 2, 16, p, p, 1, 2, NULL), PARKE_ERR(EINVAL));
    assert_int_equal(parke_delaunay_interp(before, after, NC, 1e7, p, p, 1, 2, NULL), PARKE_ERR_LIMIT);
    for (int i = 0; i < NC; i++)
        after[2 * i] = i, after[2 * i + 1] = 2 * i;      /* one line */
    assert_int_equal(parke_delaunay_interp(before, after, NC, 16, p, p, 1, 2, NULL), PARKE_ERR_DATA);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_affine_map_is_exact),
        cmocka_unit_test(test_flips_counted),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
