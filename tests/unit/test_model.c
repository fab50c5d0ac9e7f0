/*
 * The head model: the built-in generic head satisfies its invariants (counts,
 * landmarks, units, materials, an oriented mesh, lips and lids that open and
 * close), the parser converts numbers exactly, and bad files are rejected
 * with "file:line: message" naming the right line.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "model.h"
#include "parke/common.h"

static const ParkeModel *builtin(void)
{
    const ParkeModel *m = parke_model_builtin();
    assert_non_null(m);
    return m;
}

static double vmm(const ParkeModel *m, int v, int k)   /* coordinate in mm */
{
    const ParkeVec3i *p = &m->verts[v];
    return (k == 0 ? p->x : k == 1 ? p->y : p->z) / 65536.0;
}

static int face_triangle(const ParkeModel *m, const ParkeTriangle *t)
{
    double y = 0, z = 0, x = 0;
    for (int k = 0; k < 3; k++)
        x += vmm(m, t->v[k], 0) / 3, y += vmm(m, t->v[k], 1) / 3, z += vmm(m, t->v[k], 2) / 3;
    return (t->material == PARKE_MAT_SKIN || t->material == PARKE_MAT_LIP)
        && y > -80 && y < 110 && z < -25 && x > -80 && x < 80;
}

static void *get_builtin(void *arg)
{
    *(const ParkeModel **)arg = parke_model_builtin();
    return NULL;
}

/* Many threads asking at once all get the one model. */
static void test_builtin_threads(void **state)
{
    (void)state;
    pthread_t th[8];
    const ParkeModel *got[8];
    for (int i = 0; i < 8; i++)
        assert_int_equal(pthread_create(&th[i], NULL, get_builtin, &got[i]), 0);
    for (int i = 0; i < 8; i++) {
        pthread_join(th[i], NULL);
        assert_non_null(got[i]);
        assert_true(got[i] == got[0]);
    }
}

static void test_builtin_counts(void **state)
{
    (void)state;
    const ParkeModel *m = builtin();
    assert_true(m == parke_model_builtin());   /* parsed once */
    assert_string_equal(m->name, "parke-head");
    assert_in_range(m->nverts, 500, PARKE_MAX_VERTICES);
    assert_in_range(m->ntris, 1000, 2500);
    int face = 0, mats[PARKE_MAT_COUNT] = { 0 };
    for (uint32_t i = 0; i < m->ntris; i++) {
        const ParkeTriangle *t = &m->tris[i];
        for (int k = 0; k < 3; k++)
            assert_true(t->v[k] < m->nverts);
        assert_true(t->material < PARKE_MAT_COUNT);
        mats[t->material]++;
        face += face_triangle(m, t);
    }
    printf("model: %u vertices, %u triangles, %d on the face\n", m->nverts, m->ntris, face);
    assert_true(face >= 400);
    for (int k = 0; k < PARKE_MAT_COUNT; k++)
        assert_true(mats[k] > 0);
    assert_true(m->nring >= 8);
    for (uint32_t i = 0; i < m->nring; i++)
        assert_true(m->ring[i] < m->nverts);
}

static void test_builtin_landmarks(void **state)
{
    (void)state;
    const ParkeModel *m = builtin();
    for (int i = 0; i < PARKE_NUM_LANDMARKS; i++) {
        const ParkeBinding *b = &m->landmarks[i];
        assert_int_equal(b->w[0] + b->w[1] + b->w[2], 65536);
        for (int k = 0; k < 3; k++)
            assert_true(b->v[k] < m->nverts);
    }
    /* Subject's right (landmark 36) at x < 0, the chin below the nose. */
    assert_true(vmm(m, m->landmarks[36].v[0], 0) < 0);
    assert_true(vmm(m, m->landmarks[45].v[0], 0) > 0);
    assert_true(vmm(m, m->landmarks[8].v[1], 1) > vmm(m, m->landmarks[33].v[0], 1));
    /* The nose tip is in front of the eye corners. */
    assert_true(vmm(m, m->landmarks[30].v[0], 2) < vmm(m, m->landmarks[39].v[0], 2) - 15);
}

static void test_builtin_units(void **state)
{
    (void)state;
    static const char *const aus[] = {
        "AU1", "AU2", "AU4", "AU5", "AU10", "AU12L", "AU12R", "AU15", "AU16", "AU17",
        "AU18", "AU20", "AU25", "AU26", "AU27", "AU45L", "AU45R",
    };
    static const char *const sus[] = {
        "SU_face_width", "SU_face_height", "SU_jaw_width", "SU_chin_height", "SU_nose_length",
        "SU_nose_width", "SU_nose_depth", "SU_eye_spacing", "SU_eye_height", "SU_mouth_width",
        "SU_mouth_height", "SU_brow_height", "SU_head_depth",
    };
    const ParkeModel *m = builtin();
    for (size_t i = 0; i < sizeof(aus) / sizeof(aus[0]); i++) {
        const int u = parke_model_find_unit(m, aus[i]);
        assert_true(u >= 0);
        assert_int_equal(m->units[u].kind, PARKE_UNIT_AU);
        assert_true(m->units[u].count > 0);
    }
    for (size_t i = 0; i < sizeof(sus) / sizeof(sus[0]); i++) {
        const int u = parke_model_find_unit(m, sus[i]);
        assert_true(u >= 0);
        assert_int_equal(m->units[u].kind, PARKE_UNIT_SU);
    }
    assert_int_equal(parke_model_find_unit(m, "AU99"), -1);
    for (uint32_t i = 1; i < m->nunits; i++)
        assert_false(m->units[i].kind == PARKE_UNIT_AU && m->units[i - 1].kind == PARKE_UNIT_SU);
}

/* Position of vertex v in mm after unit u at intensity 1.0. */
static void moved(const ParkeModel *m, int u, int v, double *p)
{
    for (int k = 0; k < 3; k++)
        p[k] = vmm(m, v, k);
    const ParkeUnit *un = &m->units[u];
    for (uint32_t i = 0; i < un->count; i++)
        if (un->d[i].vertex == v) {
            p[0] += un->d[i].dx / 65536.0;
            p[1] += un->d[i].dy / 65536.0;
            p[2] += un->d[i].dz / 65536.0;
        }
}

static double dist(const double *a, const double *b)
{
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

static void test_builtin_lips_and_lids(void **state)
{
    (void)state;
    const ParkeModel *m = builtin();
    const int up = m->landmarks[62].v[0], lo = m->landmarks[66].v[0];
    assert_int_not_equal(up, lo);   /* separate upper and lower lips */
    double a[3], b[3];
    const int au26 = parke_model_find_unit(m, "AU26"), au25 = parke_model_find_unit(m, "AU25");
    moved(m, au26, up, a);
    moved(m, au26, lo, b);
    printf("AU26: lips %.1f mm apart\n", dist(a, b));
    assert_true(dist(a, b) >= 15 && dist(a, b) <= 21);   /* 15-20 mm at the incisors */
    moved(m, au25, up, a);
    moved(m, au25, lo, b);
    assert_true(dist(a, b) > 2);
    /* AU12L pulls the subject's left mouth corner (54, x > 0) 8-10 mm up and
     * out, and leaves the right one (48) alone. */
    const int au12l = parke_model_find_unit(m, "AU12L");
    const int c54 = m->landmarks[54].v[0], c48 = m->landmarks[48].v[0];
    moved(m, au12l, c54, a);
    const double p54[3] = { vmm(m, c54, 0), vmm(m, c54, 1), vmm(m, c54, 2) };
    printf("AU12L: corner moves %.1f mm\n", dist(a, p54));
    assert_true(dist(a, p54) >= 8 && dist(a, p54) <= 10);
    assert_true(a[0] > p54[0] && a[1] < p54[1]);
    moved(m, au12l, c48, a);
    assert_true(a[0] == vmm(m, c48, 0) && a[1] == vmm(m, c48, 1));
    /* AU45L puts the left upper lid (43, 44) onto the lower lid (47, 46). */
    const int au45l = parke_model_find_unit(m, "AU45L");
    static const int pairs[2][2] = { { 43, 47 }, { 44, 46 } };
    for (int i = 0; i < 2; i++) {
        moved(m, au45l, m->landmarks[pairs[i][0]].v[0], a);
        moved(m, au45l, m->landmarks[pairs[i][1]].v[0], b);
        assert_true(dist(a, b) < 0.01);
        moved(m, au45l, m->landmarks[pairs[i][0] - 6].v[0], a);   /* the right eye stays */
        assert_true(fabs(a[1] - vmm(m, m->landmarks[pairs[i][0] - 6].v[0], 1)) < 1e-9);
    }
}

/* The loop of boundary edges (edges of one triangle only) through vertex v:
 * its vertices in order, or 0 when v is on no boundary. */
static int boundary_loop(const ParkeModel *m, int v, int *loop, int max)
{
    int *next = malloc(sizeof(int) * m->nverts);
    assert_non_null(next);
    for (uint32_t i = 0; i < m->nverts; i++)
        next[i] = -1;
    for (uint32_t i = 0; i < m->ntris; i++)
        for (int k = 0; k < 3; k++) {
            const int a = m->tris[i].v[k], b = m->tris[i].v[(k + 1) % 3];
            int twin = 0;
            for (uint32_t j = 0; j < m->ntris && !twin; j++)
                for (int l = 0; l < 3; l++)
                    twin |= m->tris[j].v[l] == b && m->tris[j].v[(l + 1) % 3] == a;
            if (!twin)
                next[a] = b;
        }
    int n = 0;
    for (int c = v; next[c] >= 0 && n < max; c = next[c]) {
        loop[n++] = c;
        if (next[c] == v)
            break;
    }
    free(next);
    return n;
}

/* AU45L closes the left eye's opening completely; AU26 moves the lower teeth
 * and not the upper ones. */
static void test_builtin_eye_closes(void **state)
{
    (void)state;
    const ParkeModel *m = builtin();
    int loop[64];
    const int n = boundary_loop(m, m->landmarks[43].v[0], loop, 64);
    assert_true(n >= 6);
    const int u = parke_model_find_unit(m, "AU45L");
    double open = 0, closed = 0;
    for (int i = 0; i < n; i++) {
        double a[3], b[3];
        const int p = loop[i], q = loop[(i + 1) % n];
        open += vmm(m, p, 0) * vmm(m, q, 1) - vmm(m, q, 0) * vmm(m, p, 1);
        moved(m, u, p, a);
        moved(m, u, q, b);
        closed += a[0] * b[1] - b[0] * a[1];
    }
    printf("left eye opening: %.1f mm^2, closed by AU45L: %.4f mm^2\n", fabs(open) / 2,
           fabs(closed) / 2);
    assert_true(fabs(open) / 2 > 50);
    assert_true(fabs(closed) / 2 < 0.05);
    const int au26 = parke_model_find_unit(m, "AU26");
    const double ym = vmm(m, m->landmarks[62].v[0], 1);
    int upper = 0, lower = 0;
    for (uint32_t i = 0; i < m->ntris; i++) {
        if (m->tris[i].material != PARKE_MAT_TEETH)
            continue;
        for (int k = 0; k < 3; k++) {
            double p[3];
            const int v = m->tris[i].v[k];
            moved(m, au26, v, p);
            const double d = fabs(p[1] - vmm(m, v, 1)) + fabs(p[2] - vmm(m, v, 2));
            if (d == 0) {   /* the upper row: fixed, above the lip line */
                assert_true(vmm(m, v, 1) < ym + 1);
                upper++;
            } else {        /* the lower row: moves with the jaw */
                assert_true(d > 8 && vmm(m, v, 1) > ym);
                lower++;
            }
        }
    }
    assert_true(upper > 0 && lower > 0);
}

/* Depth of the front-facing eyeball surface under the image point (x, y), or
 * +inf where there is none. */
static double eyeball_depth(const ParkeModel *m, double x, double y)
{
    double best = INFINITY;
    for (uint32_t i = 0; i < m->ntris; i++) {
        const ParkeTriangle *t = &m->tris[i];
        if (t->material != PARKE_MAT_EYE)
            continue;
        double px[3], py[3], pz[3];
        for (int k = 0; k < 3; k++)
            px[k] = vmm(m, t->v[k], 0), py[k] = vmm(m, t->v[k], 1), pz[k] = vmm(m, t->v[k], 2);
        const double area = (px[1] - px[0]) * (py[2] - py[0]) - (py[1] - py[0]) * (px[2] - px[0]);
        if (area <= 0)
            continue;
        const double w0 = ((px[1] - x) * (py[2] - y) - (py[1] - y) * (px[2] - x)) / area;
        const double w1 = ((px[2] - x) * (py[0] - y) - (py[2] - y) * (px[0] - x)) / area;
        const double w2 = 1 - w0 - w1;
        if (w0 >= 0 && w1 >= 0 && w2 >= 0 && w0 * pz[0] + w1 * pz[1] + w2 * pz[2] < best)
            best = w0 * pz[0] + w1 * pz[1] + w2 * pz[2];
    }
    return best;
}

/* While the lids close (AU45L/R at 0.25 ... 1) they stay in front of the
 * eyeballs, so that a z-buffer never shows the eyeball through a lid. */
static void test_builtin_lids_in_front(void **state)
{
    (void)state;
    const ParkeModel *m = builtin();
    static const char *const names[2] = { "AU45L", "AU45R" };
    for (int e = 0; e < 2; e++) {
        const ParkeUnit *u = &m->units[parke_model_find_unit(m, names[e])];
        for (int step = 1; step <= 4; step++)
            for (uint32_t i = 0; i < u->count; i++) {
                const ParkeDisplacement *d = &u->d[i];
                const double a = step / 4.0;
                const double x = vmm(m, d->vertex, 0) + a * d->dx / 65536.0;
                const double y = vmm(m, d->vertex, 1) + a * d->dy / 65536.0;
                const double z = vmm(m, d->vertex, 2) + a * d->dz / 65536.0;
                if (z >= eyeball_depth(m, x, y))
                    fail_msg("%s at %.2f: vertex %u behind the eyeball", names[e], a, d->vertex);
            }
    }
}

typedef struct Edge {
    uint32_t a, b;   /* a < b */
    int dir;         /* +1 if used as a -> b */
} Edge;

static int cmp_edge(const void *pa, const void *pb)
{
    const Edge *x = pa, *y = pb;
    if (x->a != y->a)
        return x->a < y->a ? -1 : 1;
    return x->b < y->b ? -1 : x->b > y->b;
}

/* Each undirected edge at most twice, and then in opposite directions. */
static void test_builtin_manifold(void **state)
{
    (void)state;
    const ParkeModel *m = builtin();
    Edge *e = malloc(sizeof(Edge) * 3 * m->ntris);
    assert_non_null(e);
    for (uint32_t i = 0; i < m->ntris; i++)
        for (int k = 0; k < 3; k++) {
            const uint32_t p = m->tris[i].v[k], q = m->tris[i].v[(k + 1) % 3];
            e[3 * i + k] = (Edge){ p < q ? p : q, p < q ? q : p, p < q ? 1 : -1 };
        }
    qsort(e, 3 * (size_t)m->ntris, sizeof(Edge), cmp_edge);
    int boundary = 0;
    for (size_t i = 0; i < 3 * (size_t)m->ntris;) {
        size_t j = i;
        int sum = 0;
        while (j < 3 * (size_t)m->ntris && !cmp_edge(&e[i], &e[j]))
            sum += e[j++].dir;
        assert_true(j - i <= 2);
        if (j - i == 2)
            assert_int_equal(sum, 0);
        boundary += j - i == 1;
        i = j;
    }
    printf("manifold: %d boundary edges\n", boundary);
    free(e);
}

/* Front-facing = positive signed area in the y-down image: the face seen from
 * the front is almost all front-facing. */
static void test_builtin_winding(void **state)
{
    (void)state;
    const ParkeModel *m = builtin();
    int face = 0, pos = 0;
    for (uint32_t i = 0; i < m->ntris; i++) {
        const ParkeTriangle *t = &m->tris[i];
        if (!face_triangle(m, t))
            continue;
        const double ax = vmm(m, t->v[0], 0), ay = vmm(m, t->v[0], 1);
        const double area = (vmm(m, t->v[1], 0) - ax) * (vmm(m, t->v[2], 1) - ay)
                          - (vmm(m, t->v[1], 1) - ay) * (vmm(m, t->v[2], 0) - ax);
        face++;
        pos += area > 0;
    }
    assert_true(pos >= face * 95 / 100);
}

static void test_clone(void **state)
{
    (void)state;
    const ParkeModel *m = builtin();
    ParkeModel *c = NULL;
    assert_int_equal(parke_model_clone(m, &c), 0);
    assert_true(c->verts != m->verts && c->units != m->units);
    assert_memory_equal(c->verts, m->verts, m->nverts * sizeof(*m->verts));
    assert_memory_equal(c->tris, m->tris, m->ntris * sizeof(*m->tris));
    assert_memory_equal(c->landmarks, m->landmarks, sizeof(m->landmarks));
    for (uint32_t i = 0; i < m->nunits; i++)
        assert_memory_equal(c->units[i].d, m->units[i].d, m->units[i].count * sizeof(*m->units[i].d));
    c->verts[0].x += 1;
    assert_int_not_equal(c->verts[0].x, m->verts[0].x);
    parke_model_free(&c);
    assert_null(c);
    parke_model_free(&c);
}

/* A small valid model, one record per line (line numbers in the comments). */
static char base_lines[100][80];
static int nbase;

static void make_base(void)
{
    nbase = 0;
#define L(...) snprintf(base_lines[nbase++], sizeof(base_lines[0]), __VA_ARGS__)
    L("parke-model 1");                 /* 1 */
    L("name tiny   # comment");         /* 2 */
    L("version 3");                     /* 3 */
    L("vertices 4");                    /* 4 */
    L("v 0 0 0 0");                     /* 5 */
    L("v 1 10 0 0");                    /* 6 */
    L("v 2 0 10 0");                    /* 7 */
    L("v 3 0 0 10");                    /* 8 */
    L("triangles 2");                   /* 9 */
    L("t 0 0 1 2 skin");                /* 10 */
    L("t 1 0 2 3 hair");                /* 11 */
    L("landmarks 68");                  /* 12 */
    for (int i = 0; i < 68; i++)        /* 13 .. 80 */
        L("l %d v %d", i, i % 4);
    L("ring 3");                        /* 81 */
    L("r 0");                           /* 82 */
    L("r 1");                           /* 83 */
    L("r 2");                           /* 84 */
    L("units 2");                       /* 85 */
    L("unit AU26 au 0 1 1");            /* 86 */
    L("d 1 0 1.5 0");                   /* 87 */
    L("unit SU_x su -3 3 0");           /* 88 */
    L("end");                           /* 89 */
#undef L
}

/* The base text with line `line` (1-based) replaced (NULL: removed). */
static char *text_with(int line, const char *repl, size_t *len)
{
    make_base();
    char *t = malloc(16384);
    assert_non_null(t);
    size_t n = 0;
    for (int i = 0; i < nbase; i++) {
        const char *s = i + 1 == line ? repl : base_lines[i];
        if (s)
            n += (size_t)snprintf(t + n, 16384 - n, "%s\n", s);
    }
    *len = n;
    return t;
}

static int parse_with(int line, const char *repl, char *err, ParkeModel **m)
{
    size_t len;
    char *t = text_with(line, repl, &len);
    const int ret = parke_model_parse(t, len, "bad.pmodel", m, err, 256);
    free(t);
    return ret;
}

static void test_parse_good(void **state)
{
    (void)state;
    ParkeModel *m = NULL;
    char err[256];
    assert_int_equal(parse_with(0, NULL, err, &m), 0);
    assert_string_equal(m->name, "tiny");
    assert_int_equal(m->version, 3);
    assert_int_equal(m->nverts, 4);
    assert_int_equal(m->verts[1].x, 10 * 65536);
    assert_int_equal(m->tris[1].material, PARKE_MAT_HAIR);
    assert_int_equal(m->landmarks[5].v[0], 1);
    assert_int_equal(m->landmarks[5].w[0], 65536);
    assert_int_equal(m->nring, 3);
    assert_int_equal(m->nunits, 2);
    assert_int_equal(m->units[0].max, 4096);
    assert_int_equal(m->units[0].d[0].dy, 98304);
    assert_int_equal(m->units[1].min, -3 * 4096);
    assert_int_equal(m->units[1].count, 0);
    assert_int_equal(parke_model_find_unit(m, "SU_x"), 1);
    parke_model_free(&m);
}

static void test_parse_numbers(void **state)
{
    (void)state;
    static const struct {
        const char *text;
        int ok;
        int32_t q16;
    } cases[] = {
        { "1.5", 1, 98304 }, { "-1.5", 1, -98304 }, { "+2", 1, 131072 }, { "0.00001", 1, 1 },
        { "-0.00001", 1, -1 }, { "0.000007629", 1, 0 }, { "-0.000007630", 1, -1 },
        { "0.000007629394531", 0, 0 }, { "10000", 1, 655360000 },
        { "-10000.000000000", 1, -655360000 }, { "123.456789", 1, 8090864 },
        { "007.25", 1, 475136 }, { "0.0000076293945", 0, 0 }, { "0.000022888", 1, 1 },
        { "0.000022889", 1, 2 },
    };
    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        char line[80], err[256];
        ParkeModel *m = NULL;
        snprintf(line, sizeof(line), "v 1 10 0 %s", cases[i].text);
        const int ret = parse_with(6, line, err, &m);
        if (!cases[i].ok) {
            assert_int_equal(ret, PARKE_ERR_DATA);
            continue;
        }
        if (ret != 0 || m->verts[1].z != cases[i].q16)
            fail_msg("'%s': %d %s", cases[i].text, ret, err);
        parke_model_free(&m);
    }
}

static void test_parse_errors(void **state)
{
    (void)state;
    static const struct {
        int line;              /* replaced line (0: none) */
        const char *repl;      /* NULL: the line is removed */
        int err_line;
        const char *msg;
        int code;
    } cases[] = {
        { 1, "parke-mode 1", 1, "not a parke model", PARKE_ERR_DATA },
        { 1, "parke-model 2", 1, "format version 2 is not supported", PARKE_ERR_UNSUPPORTED },
        { 2, "name abcdefghijklmnopqrstuvwxyz0123456789", 2, "longer than 31", PARKE_ERR_DATA },
        { 4, "vertices 5000", 4, "vertices 5000 is past the limit 4096", PARKE_ERR_LIMIT },
        { 4, "vertices 99999999999999999999", 4, "past the limit", PARKE_ERR_LIMIT },
        { 4, "vertices", 4, "'vertices' needs 2 fields, found 1", PARKE_ERR_DATA },
        { 6, "v 1 nan 0 0", 6, "x 'nan' is not a decimal number", PARKE_ERR_DATA },
        { 6, "v 1 inf 0 0", 6, "not a decimal number", PARKE_ERR_DATA },
        { 6, "v 1 1e3 0 0", 6, "not a decimal number", PARKE_ERR_DATA },
        { 6, "v 1 .5 0 0", 6, "not a decimal number", PARKE_ERR_DATA },
        { 6, "v 1 0 1. 0", 6, "y '1.' is not a decimal number", PARKE_ERR_DATA },
        { 6, "v 1 0 0 10000.5", 6, "z 10000.5 is out of range", PARKE_ERR_DATA },
        { 6, "v 1 0 0 0.0000000001", 6, "more than 9 decimals", PARKE_ERR_DATA },
        { 6, "v 2 10 0 0", 6, "v 2 out of order (expected v 1)", PARKE_ERR_DATA },
        { 6, "v 1 10 0", 6, "'v' needs 5 fields, found 4", PARKE_ERR_DATA },
        { 7, "vertex 2 0 10 0", 7, "unknown keyword 'vertex' (expected 'v')", PARKE_ERR_DATA },
        { 9, "landmarks 68", 9, "'landmarks' where 'triangles' was expected", PARKE_ERR_DATA },
        { 10, "t 0 0 1 9000 skin", 10, "triangle 0 uses vertex 9000 but there are 4 vertices",
          PARKE_ERR_DATA },
        { 10, "tri 0 0 1 2 skin", 10, "unknown keyword 'tri'", PARKE_ERR_DATA },
        { 10, "t 0 0 1 2", 10, "'t' needs 6 fields, found 5", PARKE_ERR_DATA },
        { 10, "t 0 0 1 1 skin", 10, "triangle 0 is degenerate", PARKE_ERR_DATA },
        { 8, "v 3 0 20 0", 11, "triangle 1 is degenerate", PARKE_ERR_DATA },
        { 10, "t 0 0 1 2 skn", 10, "unknown material 'skn'", PARKE_ERR_DATA },
        { 12, "landmarks 60", 12, "60 landmarks, the model needs 68", PARKE_ERR_DATA },
        { 13, "l 0 b 0 1 2 30000 30000 5535", 13, "weights sum to 65535, not 65536",
          PARKE_ERR_DATA },
        { 13, "l 0 b 0 1 2 70000 0 0", 13, "past the limit", PARKE_ERR_LIMIT },
        { 13, "l 0 x 0", 13, "neither 'v' nor 'b'", PARKE_ERR_DATA },
        { 30, "l 18 v 0", 30, "landmark 17 is missing (found 18)", PARKE_ERR_DATA },
        { 30, NULL, 30, "landmark 17 is missing (found 18)", PARKE_ERR_DATA },
        { 81, "ring 2", 81, "'ring' needs at least 3 entries", PARKE_ERR_DATA },
        { 84, "r 0", 84, "do not repeat its first vertex", PARKE_ERR_DATA },
        { 85, "units 65", 85, "units 65 is past the limit 64", PARKE_ERR_LIMIT },
        { 86, "unit AU26 au 0 1 2", 88, "'unit' where 'd' was expected", PARKE_ERR_DATA },
        { 86, "unit AU26 au 0 1 5", 86, "displacement count 5 is past the limit 4",
          PARKE_ERR_LIMIT },
        { 86, "unit AU-26 au 0 1 1", 86, "has a character", PARKE_ERR_DATA },
        { 86, "unit AU26 au 0.5 1 1", 86, "the range must contain 0", PARKE_ERR_DATA },
        { 86, "unit AU26 xu 0 1 1", 86, "neither 'au' nor 'su'", PARKE_ERR_DATA },
        { 86, "unit AU26 au 0 17 1", 86, "max 17 is out of range", PARKE_ERR_DATA },
        { 87, "d 9 0 1 0", 87, "vertex 9 but there are 4 vertices", PARKE_ERR_DATA },
        { 88, "unit AU26 su -3 3 0", 88, "duplicate unit name 'AU26'", PARKE_ERR_DATA },
        { 89, NULL, 89, "unexpected end of file, expected 'end'", PARKE_ERR_DATA },
        { 89, "end now", 89, "'end' needs 1 fields, found 2", PARKE_ERR_DATA },
        { 89, "end\nv 9 0 0 0", 90, "text after 'end'", PARKE_ERR_DATA },
    };
    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        char err[256], want[64];
        ParkeModel *m = (ParkeModel *)&err;   /* must be reset to NULL */
        const int ret = parse_with(cases[i].line, cases[i].repl, err, &m);
        snprintf(want, sizeof(want), "bad.pmodel:%d: ", cases[i].err_line);
        if (ret != cases[i].code || strncmp(err, want, strlen(want)) || !strstr(err, cases[i].msg))
            fail_msg("case %zu: got %d \"%s\", want %d \"%s%s\"", i, ret, err, cases[i].code,
                     want, cases[i].msg);
        assert_null(m);
    }
}

static void test_parse_bytes(void **state)
{
    (void)state;
    char err[256], line[700];
    ParkeModel *m = NULL;
    memset(line, 'x', sizeof(line) - 1);
    line[0] = '#', line[sizeof(line) - 1] = 0;
    assert_int_equal(parse_with(3, line, err, &m), PARKE_ERR_DATA);
    assert_non_null(strstr(err, "bad.pmodel:3: line longer than 512"));
    size_t len;
    char *t = text_with(0, NULL, &len);
    t[20] = '\0';   /* inside line 2 */
    assert_int_equal(parke_model_parse(t, len, "bad.pmodel", &m, err, sizeof(err)), PARKE_ERR_DATA);
    assert_non_null(strstr(err, "bad.pmodel:2: NUL byte"));
    /* Every truncation is an error, never a crash. */
    for (size_t k = 0; k < len; k++)
        if (parke_model_parse(t, k, "bad.pmodel", &m, err, sizeof(err)) == 0)
            parke_model_free(&m);
    free(t);
    assert_int_equal(parke_model_parse("", 0, "e.pmodel", &m, err, sizeof(err)), PARKE_ERR_DATA);
    assert_int_equal(parke_model_parse(NULL, 0, "e.pmodel", NULL, err, sizeof(err)),
                     PARKE_ERR(EINVAL));
    /* A tiny error buffer is still terminated. */
    char small[8];
    assert_int_equal(parke_model_parse("x\n", 2, "bad.pmodel", &m, small, sizeof(small)),
                     PARKE_ERR_DATA);
    assert_true(strlen(small) < sizeof(small));
}

/* Random byte changes in a valid text: every result is a clean success or a
 * clean error with a message.  PARKE_SEED=N repeats a run. */
static void test_parse_mutations(void **state)
{
    (void)state;
    const char *env = getenv("PARKE_SEED");
    uint64_t rng = env ? strtoull(env, NULL, 0) : (uint64_t)time(NULL);
    printf("mutations: PARKE_SEED=%llu\n", (unsigned long long)rng);
    static const char alphabet[] = "0123456789.-+ \n#abdeltvrx\t9";
    size_t len;
    char *base = text_with(0, NULL, &len);
    char *t = malloc(len);
    assert_non_null(t);
    for (int iter = 0; iter < 3000; iter++) {
        memcpy(t, base, len);
        const int changes = 1 + iter % 3;
        for (int k = 0; k < changes; k++) {
            rng = rng * 6364136223846793005ull + 1442695040888963407ull;
            const size_t at = (size_t)(rng >> 33) % len;
            t[at] = alphabet[(rng >> 20) % (sizeof(alphabet) - 1)];
        }
        char err[256];
        ParkeModel *m = NULL;
        const int ret = parke_model_parse(t, len, "mut.pmodel", &m, err, sizeof(err));
        if (ret == 0) {
            assert_non_null(m);
            parke_model_free(&m);
        } else {
            assert_true(ret < 0);
            assert_null(m);
            assert_int_equal(strncmp(err, "mut.pmodel:", 11), 0);
        }
    }
    free(t);
    free(base);
}

static void test_load(void **state)
{
    (void)state;
    char err[256];
    ParkeModel *m = NULL;
    assert_true(parke_model_load("/nonexistent/x.pmodel", &m, err, sizeof(err)) < 0);
    assert_non_null(strstr(err, "/nonexistent/x.pmodel"));
    assert_int_equal(parke_model_load(PARKE_SOURCE_DIR "/common/models/parke-head.pmodel", &m,
                                      err, sizeof(err)), 0);
    const ParkeModel *b = builtin();
    assert_int_equal(m->nverts, b->nverts);
    assert_memory_equal(m->verts, b->verts, b->nverts * sizeof(*b->verts));
    parke_model_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_builtin_threads),
        cmocka_unit_test(test_builtin_counts),
        cmocka_unit_test(test_builtin_landmarks),
        cmocka_unit_test(test_builtin_units),
        cmocka_unit_test(test_builtin_lips_and_lids),
        cmocka_unit_test(test_builtin_manifold),
        cmocka_unit_test(test_builtin_eye_closes),
        cmocka_unit_test(test_builtin_lids_in_front),
        cmocka_unit_test(test_builtin_winding),
        cmocka_unit_test(test_clone),
        cmocka_unit_test(test_parse_good),
        cmocka_unit_test(test_parse_numbers),
        cmocka_unit_test(test_parse_errors),
        cmocka_unit_test(test_parse_bytes),
        cmocka_unit_test(test_parse_mutations),
        cmocka_unit_test(test_load),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
