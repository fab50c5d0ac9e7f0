/*
 * parke_delaunay(): exact Delaunay triangulation.  Every result is checked by
 * brute force: positive winding, empty circumcircles, the triangles tile the
 * convex hull (areas sum to the hull's, each edge used at most twice and then
 * in opposite directions), every distinct point used once, duplicates unused.
 * Random inputs use a seed that is printed; PARKE_SEED=N repeats a run.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "delaunay.h"
#include "parke/common.h"

__extension__ typedef __int128 i128;

static uint64_t rng_state;

static uint32_t rnd(void)
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return (uint32_t)(rng_state >> 33);
}

static int32_t rnd_range(int32_t lo, int32_t hi)   /* inclusive */
{
    return lo + (int32_t)(rnd() % (uint32_t)(hi - lo + 1));
}

static int64_t orient(const int32_t *p, int a, int b, int c)
{
    return ((int64_t)p[2 * b] - p[2 * a]) * ((int64_t)p[2 * c + 1] - p[2 * a + 1])
         - ((int64_t)p[2 * b + 1] - p[2 * a + 1]) * ((int64_t)p[2 * c] - p[2 * a]);
}

/* d strictly inside the circle of the positively wound (a, b, c)?  Written
 * with the lifting relative to a, unlike the library's. */
static int in_circle(const int32_t *p, int a, int b, int c, int d)
{
    const i128 ax = p[2 * a], ay = p[2 * a + 1];
    i128 x[3], y[3], l[3];
    const int idx[3] = { b, c, d };
    for (int i = 0; i < 3; i++) {
        x[i] = p[2 * idx[i]] - ax;
        y[i] = p[2 * idx[i] + 1] - ay;
        l[i] = x[i] * x[i] + y[i] * y[i];
    }
    const i128 det = x[0] * (y[1] * l[2] - y[2] * l[1])
                   - y[0] * (x[1] * l[2] - x[2] * l[1])
                   + l[0] * (x[1] * y[2] - x[2] * y[1]);
    return det < 0;   /* this row order has the opposite sign */
}

static int cmp_pt(const void *a, const void *b, const int32_t *p)
{
    const int i = *(const int *)a, j = *(const int *)b;
    if (p[2 * i] != p[2 * j])
        return p[2 * i] < p[2 * j] ? -1 : 1;
    if (p[2 * i + 1] != p[2 * j + 1])
        return p[2 * i + 1] < p[2 * j + 1] ? -1 : 1;
    return i < j ? -1 : i > j;
}

static const int32_t *sort_pts;

static int cmp_sort(const void *a, const void *b)
{
    return cmp_pt(a, b, sort_pts);
}

/* Twice the hull area by Andrew's monotone chain over distinct points. */
static int64_t hull_area2(const int32_t *p, int n)
{
    int *idx = malloc(sizeof(int) * (size_t)n), *h = malloc(sizeof(int) * (size_t)(2 * n + 1));
    assert_non_null(idx);
    assert_non_null(h);
    for (int i = 0; i < n; i++)
        idx[i] = i;
    sort_pts = p;
    qsort(idx, (size_t)n, sizeof(int), cmp_sort);
    int k = 0;
    for (int i = 0; i < n; i++) {
        while (k >= 2 && orient(p, h[k - 2], h[k - 1], idx[i]) <= 0)
            k--;
        h[k++] = idx[i];
    }
    for (int i = n - 2, lo = k + 1; i >= 0; i--) {
        while (k >= lo && orient(p, h[k - 2], h[k - 1], idx[i]) <= 0)
            k--;
        h[k++] = idx[i];
    }
    int64_t a2 = 0;
    for (int i = 0; i + 1 < k; i++)
        a2 += (int64_t)p[2 * h[i]] * p[2 * h[i + 1] + 1]
            - (int64_t)p[2 * h[i + 1]] * p[2 * h[i] + 1];
    free(idx);
    free(h);
    return a2 < 0 ? -a2 : a2;
}

/* first[i] = index of the first point equal to point i. */
static void first_copies(const int32_t *p, int n, int *first)
{
    int *idx = malloc(sizeof(int) * (size_t)n);
    assert_non_null(idx);
    for (int i = 0; i < n; i++)
        idx[i] = i;
    sort_pts = p;
    qsort(idx, (size_t)n, sizeof(int), cmp_sort);
    for (int k = 0; k < n; k++) {
        const int i = idx[k];
        const int same = k > 0 && p[2 * i] == p[2 * idx[k - 1]] && p[2 * i + 1] == p[2 * idx[k - 1] + 1];
        first[i] = same ? first[idx[k - 1]] : i;
    }
    free(idx);
}

static int cmp_edge(const void *a, const void *b)
{
    const uint32_t *x = a, *y = b;
    if (x[0] != y[0])
        return x[0] < y[0] ? -1 : 1;
    return x[1] < y[1] ? -1 : x[1] > y[1];
}

/* Each undirected edge at most twice, and then in opposite directions. */
static void check_edges(const uint16_t *t, int nt)
{
    uint32_t *e = malloc(sizeof(uint32_t) * 3 * (size_t)nt * 2);
    assert_non_null(e);
    for (int i = 0; i < nt; i++)
        for (int k = 0; k < 3; k++) {
            const uint32_t a = t[3 * i + k], b = t[3 * i + (k + 1) % 3];
            e[2 * (3 * i + k)] = a < b ? a : b;
            e[2 * (3 * i + k) + 1] = (a < b ? b : a) | (a < b ? 0u : 0x10000u);
        }
    /* Sort by (min, max): the direction flag is in bit 16 of the second. */
    for (int i = 0; i < 3 * nt; i++)
        e[2 * i + 1] = ((e[2 * i + 1] & 0xffff) << 1) | (e[2 * i + 1] >> 16);
    qsort(e, (size_t)(3 * nt), 2 * sizeof(uint32_t), cmp_edge);
    for (int i = 0; i + 1 < 3 * nt; i++) {
        if (e[2 * i] != e[2 * i + 2] || (e[2 * i + 1] >> 1) != (e[2 * i + 3] >> 1))
            continue;
        assert_int_not_equal(e[2 * i + 1] & 1, e[2 * i + 3] & 1);
        if (i + 2 < 3 * nt)
            assert_false(e[2 * i] == e[2 * i + 4] && (e[2 * i + 1] >> 1) == (e[2 * i + 5] >> 1));
    }
    free(e);
}

static int tri_less(const uint16_t *a, const uint16_t *b)   /* lexicographic, strict */
{
    for (int k = 0; k < 3; k++)
        if (a[k] != b[k])
            return a[k] < b[k];
    return 0;
}

/* Triangulate and check everything; returns the triangle count. */
static int check_triangulation(const int32_t *p, int n, uint16_t **out)
{
    uint16_t *t = malloc(sizeof(uint16_t) * 3 * 2 * (size_t)n);
    int *first = malloc(sizeof(int) * (size_t)n), *used = calloc((size_t)n, sizeof(int));
    assert_true(t && first && used);
    const int nt = parke_delaunay(p, n, t, 2 * n);
    assert_true(nt > 0);
    first_copies(p, n, first);
    int64_t area2 = 0;
    for (int i = 0; i < nt; i++) {
        const int a = t[3 * i], b = t[3 * i + 1], c = t[3 * i + 2];
        const int64_t o = orient(p, a, b, c);
        assert_true(o > 0);
        area2 += o;
        used[a] = used[b] = used[c] = 1;
        for (int d = 0; d < n; d++)
            if (in_circle(p, a, b, c, d))
                fail_msg("point %d inside the circumcircle of (%d %d %d)", d, a, b, c);
    }
    for (int i = 0; i < nt; i++) {   /* canonical: smallest index first, sorted list */
        assert_true(t[3 * i] < t[3 * i + 1] && t[3 * i] < t[3 * i + 2]);
        if (i > 0)
            assert_true(tri_less(&t[3 * (i - 1)], &t[3 * i]));
    }
    for (int i = 0; i < n; i++)
        assert_int_equal(used[i], first[i] == i);
    assert_true(area2 == hull_area2(p, n));
    check_edges(t, nt);
    free(first);
    free(used);
    if (out)
        *out = t;
    else
        free(t);
    return nt;
}

/* Seed the generator from PARKE_SEED or the clock, and say which. */
static void seed_rng(const char *test)
{
    const char *s = getenv("PARKE_SEED");
    const uint64_t seed = s ? strtoull(s, NULL, 0) : (uint64_t)time(NULL);
    printf("%s: PARKE_SEED=%llu\n", test, (unsigned long long)seed);
    rng_state = seed * 2654435761u + 1;
}

static void test_random(void **state)
{
    (void)state;
    seed_rng("random");
    static const int32_t spans[] = { 3, 10, 100, 5000, PARKE_DELAUNAY_MAX_COORD - 1 };
    for (int round = 0; round < 60; round++) {
        const int n = 3 + (int)(rnd() % 300);
        const int32_t span = spans[round % 5];
        int32_t *p = malloc(sizeof(int32_t) * 2 * (size_t)n);
        assert_non_null(p);
        int ok = 0;
        while (!ok) {
            for (int i = 0; i < 2 * n; i++)
                p[i] = rnd_range(-span, span);
            for (int i = 2; i < n && !ok; i++)
                ok = orient(p, 0, 1, i) != 0;
        }
        check_triangulation(p, n, NULL);
        free(p);
    }
}

static void test_many(void **state)
{
    (void)state;
    seed_rng("many");
    const int n = 3000;
    int32_t *p = malloc(sizeof(int32_t) * 2 * n);
    assert_non_null(p);
    for (int i = 0; i < 2 * n; i++)
        p[i] = rnd_range(0, 719);
    check_triangulation(p, n, NULL);
    free(p);
}

static void test_grid(void **state)
{
    (void)state;
    /* k x k lattice: every unit square is cocircular.  Shuffled and not. */
    seed_rng("grid");
    for (int k = 2; k <= 30; k += 7) {
        const int n = k * k;
        int32_t *p = malloc(sizeof(int32_t) * 2 * (size_t)n);
        assert_non_null(p);
        for (int i = 0; i < n; i++)
            p[2 * i] = 13 * (i % k), p[2 * i + 1] = 13 * (i / k);
        assert_int_equal(check_triangulation(p, n, NULL), 2 * (k - 1) * (k - 1));
        for (int i = n - 1; i > 0; i--) {
            const int j = (int)(rnd() % (uint32_t)(i + 1));
            int32_t tx = p[2 * i], ty = p[2 * i + 1];
            p[2 * i] = p[2 * j], p[2 * i + 1] = p[2 * j + 1];
            p[2 * j] = tx, p[2 * j + 1] = ty;
        }
        if (k > 2)
            assert_int_equal(check_triangulation(p, n, NULL), 2 * (k - 1) * (k - 1));
        free(p);
    }
}

static void test_circle(void **state)
{
    (void)state;
    /* All points on one circle (x^2 + y^2 = 5^2 * 13^2 has 12+ lattice points)
     * plus the centre: a fan, and without the centre any triangulation. */
    static const int32_t c[] = { 65, 0, 63, 16, 60, 25, 56, 33, 52, 39, 39, 52, 33, 56,
                                 25, 60, 16, 63, 0, 65, -16, 63, -25, 60, -33, 56, -39, 52,
                                 -52, 39, -56, 33, -60, 25, -63, 16, -65, 0, -63, -16, -60,
                                 -25, -56, -33, -52, -39, -39, -52, -33, -56, -25, -60, -16,
                                 -63, 0, -65, 16, -63, 25, -60, 33, -56, 39, -52, 52, -39,
                                 56, -33, 60, -25, 63, -16, 0, 0 };
    const int n = (int)(sizeof(c) / sizeof(c[0]) / 2);
    for (int i = 0; i < n; i++)
        assert_int_equal((int64_t)c[2 * i] * c[2 * i] + (int64_t)c[2 * i + 1] * c[2 * i + 1],
                         i == n - 1 ? 0 : 65 * 65);
    assert_int_equal(check_triangulation(c, n, NULL), n - 1);
    assert_int_equal(check_triangulation(c, n - 1, NULL), n - 3);
}

static void test_duplicates_collinear(void **state)
{
    (void)state;
    /* Duplicates of every point, collinear runs on the hull and inside. */
    static const int32_t p[] = { 0, 0, 10, 0, 0, 0, 20, 0, 5, 0, 10, 10, 10, 0, 0, 10,
                                 5, 5, 5, 5, 20, 10, 15, 0, 0, 5, 10, 5, 20, 5, 10, 10 };
    const int n = (int)(sizeof(p) / sizeof(p[0]) / 2);
    uint16_t *t = NULL;
    const int nt = check_triangulation(p, n, &t);
    /* 12 distinct points, 10 of them on the boundary: 2*12 - 2 - 10. */
    assert_int_equal(nt, 12);
    free(t);
    static const int32_t line[] = { 0, 0, 1, 1, 2, 2, 0, 0, 5, 5, -3, -3 };
    uint16_t tt[64];
    assert_int_equal(parke_delaunay(line, 6, tt, 12), PARKE_ERR_DATA);
    static const int32_t same[] = { 4, 4, 4, 4, 4, 4, 4, 4 };
    assert_int_equal(parke_delaunay(same, 4, tt, 12), PARKE_ERR_DATA);
    /* Collinear first points, then one off the line. */
    static const int32_t late[] = { 0, 0, 1, 0, 2, 0, 3, 0, 4, 0, 2, 3 };
    assert_int_equal(check_triangulation(late, 6, NULL), 4);
}

static void test_limits(void **state)
{
    (void)state;
    const int32_t M = PARKE_DELAUNAY_MAX_COORD - 1;
    const int32_t big[] = { -M, -M, M, -M, M, M, -M, M, 0, 0, M - 1, M, 1 - M, -M + 1,
                            M, M - 1, -M, 3, 2, -M };
    check_triangulation(big, 10, NULL);
    /* A nearly flat triangle at full range: orientation needs all 64 bits. */
    const int32_t flat[] = { -M, -M, M, M - 1, M, M, -M + 1, -M, 0, 0 };
    check_triangulation(flat, 5, NULL);
    uint16_t t[64];
    const int32_t over[] = { 0, 0, PARKE_DELAUNAY_MAX_COORD, 0, 0, 1 };
    assert_int_equal(parke_delaunay(over, 3, t, 4), PARKE_ERR_LIMIT);
    const int32_t under[] = { 0, 0, 1, 0, 0, -PARKE_DELAUNAY_MAX_COORD };
    assert_int_equal(parke_delaunay(under, 3, t, 4), PARKE_ERR_LIMIT);
    const int32_t tri[] = { 0, 0, 1, 0, 0, 1, 1, 1 };
    assert_int_equal(parke_delaunay(tri, 2, t, 4), PARKE_ERR(EINVAL));
    assert_int_equal(parke_delaunay(NULL, 3, t, 4), PARKE_ERR(EINVAL));
    assert_int_equal(parke_delaunay(tri, 3, NULL, 4), PARKE_ERR(EINVAL));
    assert_int_equal(parke_delaunay(tri, 4, t, 1), PARKE_ERR(ENOSPC));
    assert_int_equal(parke_delaunay(tri, 4, t, 2), 2);
    /* The one triangle (0,0) (1,0) (0,1) is positive in the y-down frame. */
    assert_int_equal(parke_delaunay(tri, 3, t, 1), 1);
    assert_int_equal(t[0], 0);
    assert_int_equal(t[1], 1);
    assert_int_equal(t[2], 2);
}

static void test_deterministic(void **state)
{
    (void)state;
    /* The same input gives the same sorted, rotated output; a lattice
     * square's diagonal follows the documented rule: points (0,0) (1,0)
     * (1,1) first, then (0,1), which is on the circle and is not flipped
     * in, so the diagonal (0,0)-(1,1) stays. */
    const int32_t sq[] = { 0, 0, 1, 0, 1, 1, 0, 1 };
    uint16_t t[12];
    assert_int_equal(parke_delaunay(sq, 4, t, 4), 2);
    const uint16_t want[] = { 0, 1, 2, 0, 2, 3 };
    assert_memory_equal(t, want, sizeof(want));
    const int32_t sq2[] = { 1, 0, 0, 1, 0, 0, 1, 1 };
    assert_int_equal(parke_delaunay(sq2, 4, t, 4), 2);
    const uint16_t want2[] = { 0, 1, 2, 0, 3, 1 };
    assert_memory_equal(t, want2, sizeof(want2));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random),
        cmocka_unit_test(test_many),
        cmocka_unit_test(test_grid),
        cmocka_unit_test(test_circle),
        cmocka_unit_test(test_duplicates_collinear),
        cmocka_unit_test(test_limits),
        cmocka_unit_test(test_deterministic),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
