/*
 * Scan conversion: the fill rule (every pixel of a tiled square exactly
 * once), the white-square experiment of thesis fig. 2.10, plane stepping
 * against direct evaluation and the planes' error bound inside a triangle;
 * the kernels against direct evaluation, and the head's per-triangle
 * settling of the depth-map test against testing every pixel.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "delaunay.h"
#include "raster.h"
#include "render_internal.h"
#include "synth_head.h"

static unsigned seed_from_env(void)
{
    const char *s = getenv("PARKE_SEED");
    unsigned seed = s ? (unsigned)strtoul(s, NULL, 10) : 777u;
    printf("seed %u (set PARKE_SEED to change)\n", seed);
    return seed;
}

static int irand(unsigned *st, int lo, int hi)
{
    *st = *st * 1103515245u + 12345u;
    return lo + (int)((*st >> 8) % (unsigned)(hi - lo + 1));
}

#define GW 80
#define GH 72

typedef struct Count {
    uint8_t c[GH][GW];
} Count;

static void count_span(void *ctx, int y, int x0, int x1)
{
    Count *c = ctx;
    assert_true(y >= 0 && y < GH && x0 >= 0 && x1 <= GW && x0 < x1);
    for (int x = x0; x < x1; x++)
        c->c[y][x]++;
}

/* Tile the square [X0, X1) x [Y0, Y1) (Q4) with a Delaunay triangulation of
 * its corners, points on its sides and random interior points. */
static void tile_and_count(unsigned *st, int sub, int cluster)
{
    int S = 1 << sub, h = S / 2;
    int X0 = irand(st, -8 * S, 20 * S), Y0 = irand(st, -8 * S, 20 * S);
    int X1 = X0 + irand(st, 20 * S, 70 * S), Y1 = Y0 + irand(st, 20 * S, 60 * S);
    int32_t pts[2 * 200];
    int n = 0;
    int32_t corner[8] = { X0, Y0, X1, Y0, X1, Y1, X0, Y1 };
    memcpy(pts, corner, sizeof(corner));
    n = 4;
    for (int i = 0; i < 8; i++) {        /* points on the sides */
        int t = irand(st, 1, 99);
        pts[2 * n] = i < 4 ? X0 + (X1 - X0) * t / 100 : (i & 1 ? X0 : X1);
        pts[2 * n + 1] = i < 4 ? (i & 1 ? Y0 : Y1) : Y0 + (Y1 - Y0) * t / 100;
        n++;
    }
    int cy = irand(st, Y0 + 1, Y1 - 1);
    for (int i = 0; i < 120; i++, n++) {
        pts[2 * n] = irand(st, X0 + 1, X1 - 1);
        /* cluster: near-collinear points make slivers */
        int y = cluster ? cy + irand(st, -3, 3) : irand(st, Y0 + 1, Y1 - 1);
        pts[2 * n + 1] = y < Y0 + 1 ? Y0 + 1 : y > Y1 - 1 ? Y1 - 1 : y;   /* stay inside */
    }
    uint16_t tris[3 * 400];
    int nt = parke_delaunay(pts, n, tris, 400);
    assert_true(nt > 0);
    static Count c;
    memset(&c, 0, sizeof(c));
    for (int t = 0; t < nt; t++) {
        int32_t x[3], y[3];
        for (int k = 0; k < 3; k++) {
            x[k] = pts[2 * tris[3 * t + k]];
            y[k] = pts[2 * tris[3 * t + k] + 1];
        }
        ParkeRasterTri rt;
        if (parke_raster_setup(&rt, x, y, sub, GW, GH))
            parke_raster_scan(&rt, count_span, &c);
    }
    for (int py = 0; py < GH; py++)
        for (int px = 0; px < GW; px++) {
            int cx = px * S + h, cyy = py * S + h;
            int inside = cx >= X0 && cx < X1 && cyy >= Y0 && cyy < Y1;
            if (c.c[py][px] != inside)
                fail_msg("pixel (%d, %d) written %d times, expected %d", px, py, c.c[py][px], inside);
        }
}

static void test_fill_rule_tiled_square(void **state)
{
    (void)state;
    unsigned st = seed_from_env();
    for (int i = 0; i < 200; i++)
        tile_and_count(&st, i & 1 ? 5 : 4, i % 3 == 0);
}

static void test_fill_rule_culls_negative_area(void **state)
{
    (void)state;
    int32_t x[3] = { 0, 0, 300 }, y[3] = { 0, 300, 0 };   /* anticlockwise */
    ParkeRasterTri rt;
    assert_int_equal(parke_raster_setup(&rt, x, y, 4, GW, GH), 0);
    assert_true(rt.area2 < 0);
    int32_t x2[3] = { 0, 300, 0 }, y2[3] = { 0, 0, 300 };
    assert_int_equal(parke_raster_setup(&rt, x2, y2, 4, GW, GH), 1);
    /* a pixel centre exactly on a vertex or the right edge is outside:
     * triangle (8,8)-(24,8)-(8,24) in Q4 covers only pixel (0,0) */
    static Count c;
    memset(&c, 0, sizeof(c));
    int32_t x3[3] = { 8, 24, 8 }, y3[3] = { 8, 8, 24 };
    assert_int_equal(parke_raster_setup(&rt, x3, y3, 4, GW, GH), 1);
    parke_raster_scan(&rt, count_span, &c);
    assert_int_equal(c.c[0][0], 1);
    assert_int_equal(c.c[0][1], 0);
    assert_int_equal(c.c[1][0], 0);
}

/* ---- the white square experiment ---- */

#define WS 128
typedef struct WarpCheck {
    ParkeWarpSpan w;
    uint8_t count[WS][WS];
    int inner;                    /* the triangle lies inside the white square */
    int bad_dropout, bad_exact;
} WarpCheck;

static void check_span(void *ctx, int y, int x0, int x1)
{
    WarpCheck *c = ctx;
    for (int x = x0; x < x1; x++) {
        int64_t u = parke_plane_at(&c->w.u, x, y), v = parke_plane_at(&c->w.v, x, y);
        uint8_t px = parke_sample_bilinear(c->w.tex[0], u, v);
        c->w.dst[0][y * c->w.dst_stride + x] = px;
        c->count[y][x]++;
        /* inside the mapped square a pixel may be grey at the square's edge
         * (bilinear: at worst a corner, white weight (7/16)^2), never black */
        if (c->inner && px < 16 + (235 - 16) * 36 / 256)
            c->bad_dropout++;
        /* preimage at least half a texel inside the square: exactly white */
        int64_t lo = (int64_t)(32 * 2 + 1) << 15, hi = (int64_t)(96 * 2 - 1) << 15;
        if (u >= lo && u <= hi && v >= lo && v <= hi && px != 235)
            c->bad_exact++;
    }
}

static void test_white_square(void **state)
{
    (void)state;
    unsigned st = seed_from_env();
    static uint8_t tex[(WS + 1) * (WS + 1)], out[WS * WS];
    for (int y = 0; y <= WS; y++)
        for (int x = 0; x <= WS; x++) {
            int xx = x < WS ? x : WS - 1, yy = y < WS ? y : WS - 1;
            tex[y * (WS + 1) + x] = xx >= 32 && xx < 96 && yy >= 32 && yy < 96 ? 235 : 16;
        }
    ParkeTexPlane tp = { tex, WS + 1, WS, WS };
    for (int iter = 0; iter < 50; iter++) {
        int32_t before[2 * 25], after[2 * 25];
        for (int j = 0; j < 5; j++)
            for (int i = 0; i < 5; i++) {
                int k = j * 5 + i, inner = i > 0 && i < 4 && j > 0 && j < 4;
                before[2 * k] = i * 32 * 16;
                before[2 * k + 1] = j * 32 * 16;
                after[2 * k] = before[2 * k] + (inner ? irand(&st, -120, 120) : 0);
                after[2 * k + 1] = before[2 * k + 1] + (inner ? irand(&st, -120, 120) : 0);
            }
        uint16_t tris[3 * 50];
        int nt = parke_delaunay(before, 25, tris, 50);
        assert_true(nt > 0);
        static WarpCheck c;
        memset(&c, 0, sizeof(c));
        memset(out, 0, sizeof(out));
        c.w.dst[0] = out;
        c.w.dst_stride = WS;
        c.w.tex[0] = &tp;
        c.w.nplanes = 1;
        for (int t = 0; t < nt; t++) {
            int32_t x[3], y[3], u[3], v[3];
            c.inner = 1;
            for (int k = 0; k < 3; k++) {
                int p = tris[3 * t + k];
                x[k] = after[2 * p], y[k] = after[2 * p + 1];
                u[k] = before[2 * p], v[k] = before[2 * p + 1];
                c.inner &= u[k] >= 32 * 16 && u[k] <= 96 * 16 && v[k] >= 32 * 16 && v[k] <= 96 * 16;
            }
            ParkeRasterTri rt;
            int vis = parke_raster_setup(&rt, x, y, 4, WS, WS);
            /* moves of at most 7.5 px on a 32 px grid cannot fold the mesh */
            assert_true(rt.area2 > 0);
            if (!vis)
                continue;
            parke_plane_init(&c.w.u, &rt, u, PARKE_TEX_FRAC);
            parke_plane_init(&c.w.v, &rt, v, PARKE_TEX_FRAC);
            parke_raster_scan(&rt, check_span, &c);
        }
        for (int y = 0; y < WS; y++)
            for (int x = 0; x < WS; x++)
                if (c.count[y][x] != 1)
                    fail_msg("iteration %d: pixel (%d, %d) drawn %d times", iter, x, y, c.count[y][x]);
        if (c.bad_dropout || c.bad_exact)
            fail_msg("iteration %d: %d dark pixels in the square, %d not exactly white",
                     iter, c.bad_dropout, c.bad_exact);
    }
}

/* ---- planes ---- */

typedef struct StepCheck {
    ParkePlane p;
    int spans;
} StepCheck;

static void step_span(void *ctx, int y, int x0, int x1)
{
    StepCheck *c = ctx;
    int64_t a = parke_plane_at(&c->p, x0, y);
    for (int x = x0; x < x1; x++, a += c->p.gx)
        assert_true(a == parke_plane_at(&c->p, x, y));
    c->spans++;
}

static void test_plane_stepping_and_accuracy(void **state)
{
    (void)state;
    unsigned st = seed_from_env();
    int drawn = 0;
    for (int i = 0; i < 3000; i++) {
        int32_t x[3], y[3], a[3];
        for (int k = 0; k < 3; k++) {
            x[k] = irand(&st, -200, 1400);
            y[k] = irand(&st, -200, 1200);
            a[k] = irand(&st, -(1 << 20), 1 << 20);
        }
        int sub = 4 + (i & 1), frac = irand(&st, 0, 12);
        ParkeRasterTri rt;
        if (!parke_raster_setup(&rt, x, y, sub, GW, GH))
            continue;
        StepCheck c = { .spans = 0 };
        parke_plane_init(&c.p, &rt, a, frac);
        parke_raster_scan(&rt, step_span, &c);
        drawn += c.spans > 0;
        /* at every vertex the plane gives the vertex value, within the
         * rounding of base (1/2) and gradients (1/2 per pixel of distance) */
        if (c.p.gx == PARKE_PLANE_MAX_GRAD || c.p.gx == -PARKE_PLANE_MAX_GRAD ||
            c.p.gy == PARKE_PLANE_MAX_GRAD || c.p.gy == -PARKE_PLANE_MAX_GRAD)
            continue;       /* a sliver with a clamped gradient */
        for (int k = 0; k < 3; k++) {
            double px = (x[k] - (1 << (sub - 1))) / (double)(1 << sub);
            double py = (y[k] - (1 << (sub - 1))) / (double)(1 << sub);
            double val = c.p.base + c.p.gx * px + c.p.gy * py;
            double err = fabs(val - a[k] * (double)(1 << frac));
            double dist = (fabs((double)x[k] - x[0]) + fabs((double)y[k] - y[0])) / (1 << sub);
            if (err > 0.5 + 0.5 * dist + 1e-6)
                fail_msg("vertex %d: plane %.3f, value %.3f, bound %.3f", k, val,
                         a[k] * (double)(1 << frac), 0.5 + 0.5 * dist);
        }
    }
    assert_true(drawn > 100);
}

/* render_head.c's bound: at every pixel centre drawn, the plane is within
 * ((W + H) >> (sub + 1)) + 2 units of the exact interpolation of the vertex
 * values (W, H the triangle's extent, sub-pixel units), for unclamped
 * gradients.  Checked exactly: A2 (A - a0 2^f) against 2^f (Nx dX + Ny dY). */
typedef struct BoundCheck {
    ParkePlane p;
    const ParkeRasterTri *t;
    int64_t nx, ny, a0, bound;
    int frac, pixels;
} BoundCheck;

__extension__ typedef __int128 i128;

static void bound_span(void *ctx, int y, int x0, int x1)
{
    BoundCheck *c = ctx;
    const ParkeRasterTri *t = c->t;
    int64_t hf = (int64_t)1 << (t->sub - 1);
    for (int x = x0; x < x1; x++) {
        int64_t dx = ((int64_t)x << t->sub) + hf - t->x[0], dy = ((int64_t)y << t->sub) + hf - t->y[0];
        i128 exact = ((i128)c->nx * dx + (i128)c->ny * dy) * ((int64_t)1 << c->frac);
        i128 got = (i128)(parke_plane_at(&c->p, x, y) - c->a0 * ((int64_t)1 << c->frac)) * t->area2;
        i128 err = got - exact;
        if (err < 0)
            err = -err;
        if (err >= (i128)c->bound * t->area2)
            fail_msg("pixel (%d, %d): error above the bound %lld", x, y, (long long)c->bound);
        c->pixels++;
    }
}

static void test_plane_error_bound(void **state)
{
    (void)state;
    unsigned st = seed_from_env();
    long pixels = 0;
    for (int i = 0; i < 4000; i++) {
        int32_t x[3], y[3], a[3];
        int big = i & 2;      /* large values and triangles, or head-like small ones */
        for (int k = 0; k < 3; k++) {
            x[k] = big ? irand(&st, -200, 1400) : 400 + irand(&st, -60, 60);
            y[k] = big ? irand(&st, -200, 1200) : 500 + irand(&st, -60, 60);
            a[k] = big ? irand(&st, -(1 << 28), 1 << 28) : irand(&st, -(1 << 20), 1 << 20);
        }
        int sub = 4 + (i & 1), frac = irand(&st, 0, 12);
        ParkeRasterTri rt;
        if (!parke_raster_setup(&rt, x, y, sub, GW, GH) &&
            !parke_raster_setup(&rt, x, y, sub, 1 << 10, 1 << 10))
            continue;
        BoundCheck c = { .t = &rt, .a0 = a[0], .frac = frac };
        parke_plane_init(&c.p, &rt, a, frac);
        if (c.p.gx <= -PARKE_PLANE_MAX_GRAD || c.p.gx >= PARKE_PLANE_MAX_GRAD ||
            c.p.gy <= -PARKE_PLANE_MAX_GRAD || c.p.gy >= PARKE_PLANE_MAX_GRAD)
            continue;
        c.nx = ((int64_t)a[1] - a[0]) * (y[2] - y[0]) - ((int64_t)a[2] - a[0]) * (y[1] - y[0]);
        c.ny = ((int64_t)a[2] - a[0]) * (x[1] - x[0]) - ((int64_t)a[1] - a[0]) * (x[2] - x[0]);
        int32_t x0 = x[0], x1 = x[0], y0 = y[0], y1 = y[0];
        for (int k = 1; k < 3; k++) {
            x0 = x[k] < x0 ? x[k] : x0, x1 = x[k] > x1 ? x[k] : x1;
            y0 = y[k] < y0 ? y[k] : y0, y1 = y[k] > y1 ? y[k] : y1;
        }
        c.bound = (((int64_t)x1 - x0 + y1 - y0) >> (sub + 1)) + 2;
        assert_int_equal(parke_plane_error(&rt), c.bound);   /* from the set-up's box */
        parke_raster_scan(&rt, bound_span, &c);
        pixels += c.pixels;
    }
    printf("%ld pixels checked\n", pixels);
    assert_true(pixels > 100000);
}

/* The head drawn with the per-triangle settling of the depth-map test
 * (parke_render_seen_slack) and with the test at every pixel, and with the
 * clamp-free kernels (render_head.c, pass_plain) and without them: the same
 * bytes, at poses that turn surface the keyframe saw and did not see into
 * view, with keyframes facing and turned, orthographic and perspective. */
static void test_seen_slack_same_pixels(void **state)
{
    (void)state;
    const int w = 360, h = 288;
    ParkeModel *m = synth_head();
    ParkePicture key, a, b;
    assert_int_equal(parke_picture_alloc(&key, w, h), 0);
    assert_int_equal(parke_picture_alloc(&a, w, h), 0);
    assert_int_equal(parke_picture_alloc(&b, w, h), 0);
    synth_texture(&key);
    ParkeRenderer *r;
    assert_int_equal(parke_renderer_create(NULL, &r), 0);
    int settled = 0, unseen = 0;
    for (int k = 0; k < 6; k++) {
        ParkePose kp = { 0, 0, 0, (w / 2) << 16, (h / 2) << 16, 39322 };
        if (k >= 4)                                  /* the keyframe's head over its corner */
            kp.tx = 10 << 16, kp.ty = 20 << 16;
        kp.yaw = k & 1 ? 7282 : 0;                   /* 40 degrees */
        int32_t focal = k & 2 ? 500 << 16 : 0;
        assert_int_equal(parke_renderer_set_keyframe(r, m, &key, &kp, NULL, 0, focal), 0);
        for (uint32_t t = 0; t < m->ntris; t++) {
            settled += r->seen_slack[2 * t] >= 4;
            unseen += r->seen_slack[2 * t + 1] > 4;
        }
        for (int i = 0; i < 12; i++) {
            ParkePose p = kp;
            p.yaw = (int32_t)(-9000 + 1600 * i);
            p.pitch = (int32_t)(700 * (i % 5) - 1400);
            p.roll = (int32_t)(300 * (i % 3) - 300);
            p.tx += (i % 4 - 1) * (30 << 16);        /* partly out of the picture too */
            p.scale += (i % 3) * 9000;
            int32_t au = 400 * i;
            r->no_seen_slack = 0;
            assert_int_equal(parke_renderer_draw(r, &p, &au, 1, &a), 0);
            for (int variant = 0; variant < 3; variant++) {
                r->no_seen_slack = variant != 1;
                r->no_plain = variant != 0;
                assert_int_equal(parke_renderer_draw(r, &p, &au, 1, &b), 0);
                for (int c = 0; c < 3; c++) {
                    int pw = c ? (w + 1) / 2 : w, ph = c ? (h + 1) / 2 : h;
                    for (int y = 0; y < ph; y++)
                        assert_memory_equal(a.data[c] + y * a.stride[c],
                                            b.data[c] + y * b.stride[c], pw);
                }
            }
            r->no_plain = 0;
        }
    }
    printf("triangles settled seen %d, unseen %d (over 6 keyframes)\n", settled, unseen);
    assert_true(settled > 0);
    parke_renderer_free(&r);
    parke_picture_free(&key);
    parke_picture_free(&a);
    parke_picture_free(&b);
    synth_head_free(m);
}

/* The DSP warp kernels (C and the one for this CPU) equal direct per-pixel
 * evaluation (checkasm-style). */
/* Direct evaluation of both planes of a two-plane warp span. */
static void direct2_span(void *ctx, int y, int x0, int x1)
{
    const ParkeWarpSpan *w = ctx;
    for (int x = x0; x < x1; x++) {
        int64_t u = parke_plane_at(&w->u, x, y), v = parke_plane_at(&w->v, x, y);
        w->dst[0][y * w->dst_stride + x] = parke_sample_bilinear(w->tex[0], u, v);
        w->dst[1][y * w->dst_stride + x] = parke_sample_bilinear(w->tex[1], u, v);
    }
}

static void check_warp_kernel(int simd)
{
    unsigned st = seed_from_env();
    static uint8_t tex[(GW + 1) * (GH + 1)], tex2[(GW + 1) * (GH + 1)], d0[GW * GH], d1[GW * GH];
    static uint8_t e0[GW * GH], e1[GW * GH];
    for (size_t i = 0; i < sizeof(tex); i++) {
        tex[i] = (uint8_t)irand(&st, 0, 255);
        tex2[i] = (uint8_t)irand(&st, 0, 255);
    }
    ParkeTexPlane tp = { tex, GW + 1, GW, GH }, tp2 = { tex2, GW + 1, GW, GH };
    ParkeRenderDSP dsp;
    if (simd)
        parke_render_dsp_init(&dsp);
    else
        parke_render_dsp_init_c(&dsp);
    printf("warp kernel: %s\n", dsp.warp_span == parke_render_warp_span_c ? "C" : "SIMD");
    int inside = 0, inside_box = 0;
    for (int i = 0; i < 500; i++) {
        int32_t x[3], y[3], u[3], v[3];
        for (int k = 0; k < 3; k++) {
            x[k] = irand(&st, -100, GW * 16 + 100);
            y[k] = irand(&st, -100, GH * 16 + 100);
            /* odd triangles inside the texture or at its edge */
            u[k] = i & 1 ? irand(&st, 0, GW * 16) : irand(&st, -300, GW * 16 + 300);
            v[k] = i & 1 ? irand(&st, 0, GH * 16) : irand(&st, -300, GH * 16 + 300);
            if (i % 4 == 2) {
                /* nearly the identity, the vertices past the grid and
                 * their texture positions past the texture (a warp
                 * triangle at the frame border): only the box decides */
                u[k] = x[k] - x[k] / 32 + irand(&st, 0, 16);
                v[k] = y[k] - y[k] / 32 + irand(&st, 0, 16);
            }
        }
        ParkeRasterTri rt, rt2;
        if (!parke_raster_setup(&rt, x, y, 4, GW, GH))
            continue;
        rt2 = rt;
        ParkeWarpSpan w = { .nplanes = 1, .dst = { d0 }, .dst_stride = GW, .tex = { &tp } };
        parke_plane_init(&w.u, &rt, u, PARKE_TEX_FRAC);
        parke_plane_init(&w.v, &rt, v, PARKE_TEX_FRAC);
        /* every other triangle: the pass-wide inside test as render_warp.c
         * makes it (the kernels then skip the one per span) */
        int64_t ur[2], vr[2];
        parke_vertex_range(u, ur);
        parke_vertex_range(v, vr);
        w.inside = (i & 1) && !parke_grad_clamped(w.u.gx, w.u.gy) &&
                   !parke_grad_clamped(w.v.gx, w.v.gy) &&
                   parke_uv_inside(&tp, ur, vr, PARKE_TEX_FRAC, parke_plane_error(&rt));
        /* and the test on the corners of the pass's box of pixel centres */
        int box = !w.inside && (i & 2) && parke_box_uv_inside(&tp, &w.u, &w.v, &rt);
        w.inside |= box;
        inside += w.inside;
        inside_box += box;
        memset(d0, 0, sizeof(d0));
        memset(d1, 0, sizeof(d1));
        parke_raster_scan(&rt, dsp.warp_span, &w);
        WarpCheck *c = calloc(1, sizeof(*c));
        c->w = w;
        c->w.dst[0] = d1;
        parke_raster_scan(&rt2, check_span, c);
        free(c);
        assert_memory_equal(d0, d1, sizeof(d0));
        /* two planes (the chroma case) */
        ParkeWarpSpan w2 = w;
        w2.nplanes = 2;
        w2.dst[0] = d0, w2.dst[1] = d1;
        w2.tex[1] = &tp2;
        ParkeRasterTri rt3 = rt2;
        memset(d0, 0, sizeof(d0));
        memset(d1, 0, sizeof(d1));
        parke_raster_setup(&rt, x, y, 4, GW, GH);
        parke_raster_scan(&rt, dsp.warp_span, &w2);
        ParkeWarpSpan we = w2;
        we.dst[0] = e0, we.dst[1] = e1;
        memset(e0, 0, sizeof(e0));
        memset(e1, 0, sizeof(e1));
        parke_raster_setup(&rt3, x, y, 4, GW, GH);
        parke_raster_scan(&rt3, direct2_span, &we);
        assert_memory_equal(d0, e0, sizeof(d0));
        assert_memory_equal(d1, e1, sizeof(d1));
    }
    printf("%d passes inside the texture, %d by their box\n", inside, inside_box);
    assert_true(inside > 50);
    assert_true(inside_box > 10);
}

static void test_warp_kernel_matches_direct(void **state)
{
    (void)state;
    check_warp_kernel(0);
    check_warp_kernel(1);
}

/* parke_raster_setup_finer (chroma from the luma set-up) gives the very
 * set-up parke_raster_setup_clip makes with one more sub-pixel bit: rows,
 * edge order, every edge's start and step; small and large triangles,
 * horizontal edges, clip rectangles. */
static void test_setup_finer_matches(void **state)
{
    (void)state;
    unsigned st = seed_from_env();
    int checked = 0;
    for (int i = 0; i < 20000; i++) {
        int32_t x[3], y[3];
        int big = i % 3 == 0, c = 400 + irand(&st, -300, 300);
        for (int k = 0; k < 3; k++) {
            x[k] = big ? irand(&st, -3000, 9000) : c + irand(&st, -40, 40);
            y[k] = big ? irand(&st, -3000, 8000) : c + irand(&st, -40, 40);
        }
        if (i % 7 == 0)
            y[1] = y[0];                      /* a horizontal edge */
        int cx0 = irand(&st, -5, 20), cy0 = irand(&st, -5, 20);
        int cx1 = cx0 + irand(&st, 1, 300), cy1 = cy0 + irand(&st, 1, 300);
        ParkeRasterTri l, a, b;
        if (!parke_raster_setup_clip(&l, x, y, 4, 0, 0, 400, 300))
            continue;
        int ra = parke_raster_setup_clip(&a, x, y, 5, cx0, cy0, cx1, cy1);
        int rb = parke_raster_setup_finer(&b, &l, cx0, cy0, cx1, cy1);
        assert_int_equal(ra, rb);
        if (!ra)
            continue;
        assert_int_equal(a.area2, b.area2);
        assert_int_equal(a.sub, b.sub);
        assert_int_equal(a.row0, b.row0);
        assert_int_equal(a.row1, b.row1);
        assert_int_equal(a.cx0, b.cx0);
        assert_int_equal(a.cx1, b.cx1);
        assert_int_equal(a.rmid, b.rmid);
        assert_int_equal(a.left, b.left);
        assert_int_equal(a.clamp, b.clamp);
        for (int k = 0; k < 5; k++)
            assert_int_equal(a.box[k], b.box[k]);
        for (int k = 0; k < 3; k++) {
            assert_int_equal(a.slot[k], b.slot[k]);
            assert_int_equal(a.e[k].q, b.e[k].q);
            assert_int_equal(a.e[k].r, b.e[k].r);
            assert_int_equal(a.e[k].qs, b.e[k].qs);
            assert_int_equal(a.e[k].rs, b.e[k].rs);
            assert_int_equal(a.e[k].d, b.e[k].d);
        }
        checked++;
    }
    print_message("%d set-ups compared\n", checked);
    assert_true(checked > 3000);
}

/* The §4 fill rule itself: every edge function positive, or zero on a top
 * or left edge. */
static int inside_rule(const int32_t x[3], const int32_t y[3], int64_t px, int64_t py)
{
    for (int i = 0; i < 3; i++) {
        int j = i == 2 ? 0 : i + 1;
        int64_t e = ((int64_t)x[j] - x[i]) * (py - y[i]) - ((int64_t)y[j] - y[i]) * (px - x[i]);
        int top_left = (y[j] == y[i] && x[j] > x[i]) || y[j] < y[i];
        if (e < 0 || (e == 0 && !top_left))
            return 0;
    }
    return 1;
}

typedef struct SpanCheck {
    int row0, nrows;
    const int32_t *xs, *xe;
    int calls;
} SpanCheck;

/* parke_raster_scan's spans are parke_raster_spans' non-empty rows */
static void scan_vs_spans(void *ctx, int y, int x0, int x1)
{
    SpanCheck *c = ctx;
    int i = y - c->row0;
    assert_true(i >= 0 && i < c->nrows);
    assert_int_equal(x0, c->xs[i]);
    assert_int_equal(x1, c->xe[i]);
    c->calls++;
}

/* The split at the middle vertex (two edges per row, clamps only for a box
 * past the clip) against the fill rule at every pixel centre of the clip:
 * small and thin triangles, vertices on pixel centres and on the same row,
 * big ones clipped. */
static void test_spans_match_fill_rule(void **state)
{
    (void)state;
    unsigned st = seed_from_env();
    static int32_t xs[4096], xe[4096];
    int drawn = 0;
    for (int i = 0; i < 30000; i++) {
        int sub = i & 1 ? 5 : 4, S = 1 << sub, big = i % 10 == 0;
        int32_t x[3], y[3];
        int c = irand(&st, 0, 40 * S);
        for (int k = 0; k < 3; k++) {
            x[k] = big ? irand(&st, -60 * S, 100 * S) : c + irand(&st, -6 * S, 6 * S);
            y[k] = big ? irand(&st, -60 * S, 100 * S) : c + irand(&st, -6 * S, 6 * S);
            if (i % 3 == 0)   /* on pixel centres and edges */
                x[k] = x[k] / (S / 2) * (S / 2), y[k] = y[k] / (S / 2) * (S / 2);
        }
        if (i % 5 == 0)
            y[irand(&st, 0, 2)] = y[irand(&st, 0, 2)];
        int cx0 = irand(&st, -4, 20), cy0 = irand(&st, -4, 20);
        int cx1 = cx0 + irand(&st, 1, 40), cy1 = cy0 + irand(&st, 1, 40);
        ParkeRasterTri t;
        int vis = parke_raster_setup_clip(&t, x, y, sub, cx0, cy0, cx1, cy1);
        int n = vis ? t.row1 - t.row0 : 0;
        if (vis)
            parke_raster_spans(&t, xs, xe);
        int any = 0;
        for (int py = cy0; py < cy1; py++)
            for (int px = cx0; px < cx1; px++) {
                int want = t.area2 > 0 && inside_rule(x, y, (int64_t)px * S + S / 2,
                                                      (int64_t)py * S + S / 2);
                int got = vis && py >= t.row0 && py < t.row1 && px >= xs[py - t.row0] &&
                          px < xe[py - t.row0];
                if (want != got)
                    fail_msg("triangle %d: pixel (%d, %d) drawn %d, rule %d", i, px, py, got, want);
                any |= want;
            }
        drawn += any;
        if (vis) {
            SpanCheck sc = { t.row0, n, xs, xe, 0 };
            parke_raster_scan(&t, scan_vs_spans, &sc);
            int rows = 0;
            for (int k = 0; k < n; k++)
                rows += xs[k] < xe[k];
            assert_int_equal(sc.calls, rows);
        }
    }
    print_message("%d triangles with pixels\n", drawn);
    assert_true(drawn > 3000);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fill_rule_tiled_square),
        cmocka_unit_test(test_fill_rule_culls_negative_area),
        cmocka_unit_test(test_white_square),
        cmocka_unit_test(test_plane_stepping_and_accuracy),
        cmocka_unit_test(test_plane_error_bound),
        cmocka_unit_test(test_warp_kernel_matches_direct),
        cmocka_unit_test(test_seen_slack_same_pixels),
        cmocka_unit_test(test_setup_finer_matches),
        cmocka_unit_test(test_spans_match_fill_rule),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
