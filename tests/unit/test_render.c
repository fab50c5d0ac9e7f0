/*
 * The renderer end to end on a synthetic head and a procedural texture:
 * pinned MD5, identity pose, nose motion, pinned border, unseen fill,
 * argument errors; and MD5 itself.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "md5.h"
#include "metrics.h"
#include "project.h"
#include "render.h"
#include "render_internal.h"
#include "render_region.h"
#include "synth_head.h"

#define W 360
#define H 288

typedef struct Fixture {
    ParkeModel *m;
    ParkePicture key, out;
    ParkePose kp;
    ParkeRenderer *r;
} Fixture;

static ParkePose key_pose(void)
{
    ParkePose p = { 0, 0, 0, (W / 2) << 16, (H / 2) << 16, 39322 };   /* 0.6 px/mm */
    return p;
}

static int setup(void **state)
{
    Fixture *f = calloc(1, sizeof(*f));
    f->m = synth_head();
    if (parke_picture_alloc(&f->key, W, H) || parke_picture_alloc(&f->out, W, H))
        return -1;
    synth_texture(&f->key);
    f->kp = key_pose();
    if (parke_renderer_create(NULL, &f->r))
        return -1;
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    Fixture *f = *state;
    parke_renderer_free(&f->r);
    parke_picture_free(&f->key);
    parke_picture_free(&f->out);
    synth_head_free(f->m);
    free(f);
    return 0;
}

static void md5_of(const ParkePicture *p, char hex[33])
{
    uint8_t d[16];
    parke_md5_picture(p, d);
    parke_md5_hex(d, hex);
}

static void test_md5_vectors(void **state)
{
    (void)state;
    static const char *in[3] = { "", "abc", "The quick brown fox jumps over the lazy dog" };
    static const char *want[3] = { "d41d8cd98f00b204e9800998ecf8427e",
                                   "900150983cd24fb0d6963f7d28e17f72",
                                   "9e107d9d372bb6826bd81d3542a419d6" };
    uint8_t d[16];
    char hex[33];
    for (int i = 0; i < 3; i++) {
        ParkeMd5 m;
        parke_md5_init(&m);
        parke_md5_update(&m, in[i], strlen(in[i]));
        parke_md5_final(&m, d);
        parke_md5_hex(d, hex);
        assert_string_equal(hex, want[i]);
    }
    /* a million 'a' in uneven pieces */
    ParkeMd5 m;
    static char a[1000];
    memset(a, 'a', sizeof(a));
    parke_md5_init(&m);
    for (int n = 0, k = 1; n < 1000000; k = k % 997 + 1) {
        int c = 1000000 - n < k ? 1000000 - n : k;
        parke_md5_update(&m, a, (size_t)c);
        n += c;
    }
    parke_md5_final(&m, d);
    parke_md5_hex(d, hex);
    assert_string_equal(hex, "7707d6ae4e027c70eea2a935c2296f21");
}

/* Frames at set poses are pinned: any change of the renderer's arithmetic
 * changes these, which must then be a deliberate change of docs/renderer.md. */
static void test_pinned_md5(void **state)
{
    Fixture *f = *state;
    /* the synthetic model is made with libm; a libm that rounds differently
     * makes another model, and the pins below do not apply to it */
    uint8_t d[16];
    char mh[33];
    ParkeMd5 mm;
    parke_md5_init(&mm);
    parke_md5_update(&mm, f->m->verts, f->m->nverts * sizeof(*f->m->verts));
    parke_md5_update(&mm, f->m->tris, f->m->ntris * sizeof(*f->m->tris));
    parke_md5_final(&mm, d);
    parke_md5_hex(d, mh);
    printf("synthetic model md5 %s\n", mh);
    if (strcmp(mh, "6867cafa8a29bbc7386bc7e301b3cf3e")) {
        printf("synthetic model differs from the pinned one (libm?): skipped\n");
        skip();
    }
    static const char *want[2] = { "9d618d82f25b19a6403150efc830110c", "ceaf18e7f155740ba551402f76aa5491" };
    int32_t focal[2] = { 0, 500 << 16 };
    for (int i = 0; i < 2; i++) {
        assert_int_equal(parke_renderer_set_keyframe(f->r, f->m, &f->key, &f->kp, NULL, 0, focal[i]), 0);
        ParkePose p = f->kp;
        p.yaw = 3641;                 /* 20 degrees */
        p.pitch = -900;
        p.roll = 700;
        p.tx += 12 << 16;
        p.ty -= 5 << 16;
        p.scale += 3000;
        int32_t au = 2048;
        assert_int_equal(parke_renderer_draw(f->r, &p, &au, 1, &f->out), 0);
        char hex[33], hex2[33];
        md5_of(&f->out, hex);
        printf("frame %d md5 %s\n", i, hex);
        /* the same frame again, after another one in between */
        ParkePose q = f->kp;
        assert_int_equal(parke_renderer_draw(f->r, &q, NULL, 0, &f->out), 0);
        assert_int_equal(parke_renderer_draw(f->r, &p, &au, 1, &f->out), 0);
        md5_of(&f->out, hex2);
        assert_string_equal(hex, hex2);
        assert_string_equal(hex, want[i]);
    }
}

static void test_identity_pose_gives_keyframe(void **state)
{
    Fixture *f = *state;
    for (int persp = 0; persp < 2; persp++) {
        int32_t au = 1000;
        assert_int_equal(parke_renderer_set_keyframe(f->r, f->m, &f->key, &f->kp, &au, 1,
                                                     persp ? 500 << 16 : 0), 0);
        assert_int_equal(parke_renderer_draw(f->r, &f->kp, &au, 1, &f->out), 0);
        double psnr = parke_picture_psnr_y(&f->key, &f->out);
        printf("identity pose (%s): Y-PSNR %.2f dB\n", persp ? "perspective" : "orthographic", psnr);
        assert_true(psnr >= 40);
    }
}

static int nose_vertex(const ParkeModel *m)
{
    int best = 0;
    for (uint32_t v = 1; v < m->nverts; v++)
        if (m->verts[v].z < m->verts[best].z)
            best = (int)v;
    return best;
}

/* Centroid of the pixels darker than 30 (the dot is 20, the mouth fill 40). */
static int dark_centroid(const ParkePicture *p, double *cx, double *cy)
{
    double sx = 0, sy = 0;
    int n = 0;
    for (int y = 0; y < p->h; y++)
        for (int x = 0; x < p->w; x++)
            if (p->data[0][y * p->stride[0] + x] < 30) {
                sx += x + 0.5;
                sy += y + 0.5;
                n++;
            }
    *cx = n ? sx / n : 0;
    *cy = n ? sy / n : 0;
    return n;
}

static void test_yaw_moves_nose(void **state)
{
    Fixture *f = *state;
    ParkePicture key;
    assert_int_equal(parke_picture_alloc(&key, W, H), 0);
    ParkeScreenVertex nk, nc;
    int nose = nose_vertex(f->m);
    assert_int_equal(parke_project(&f->m->verts[nose], 1, &f->kp, 0, &nk), 0);
    /* bright texture, a dark dot of radius 3 px where the keyframe saw the nose tip */
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double dx = x + 0.5 - nk.x / 16.0, dy = y + 0.5 - nk.y / 16.0;
            key.data[0][y * key.stride[0] + x] = dx * dx + dy * dy < 9 ? 20 : 200;
        }
    memset(key.data[1], 128, (size_t)key.stride[1] * ((H + 1) / 2) * 2);
    assert_int_equal(parke_renderer_set_keyframe(f->r, f->m, &key, &f->kp, NULL, 0, 0), 0);
    ParkePose p = f->kp;
    p.yaw = 3641;                    /* +20 degrees: the nose (-z) turns to -x */
    assert_int_equal(parke_renderer_draw(f->r, &p, NULL, 0, &f->out), 0);
    assert_int_equal(parke_project(&f->m->verts[nose], 1, &p, 0, &nc), 0);
    double cx0, cy0, cx, cy;
    assert_true(dark_centroid(&key, &cx0, &cy0) > 10);
    assert_true(dark_centroid(&f->out, &cx, &cy) > 10);
    double mm = (f->m->verts[nose].z / 65536.0) * sin(20 * SYNTH_PI / 180) * 0.6;
    printf("nose dot: keyframe x %.2f, yaw 20: x %.2f (projection %.2f, expected shift %.2f px)\n",
           cx0, cx, nc.x / 16.0, mm);
    assert_true(cx < cx0 - 10);                   /* moved left */
    assert_true(fabs(cx - nc.x / 16.0) < 1.5);    /* to where the nose tip projects */
    assert_true(fabs(cx - cx0 - mm) < 1.5);
    assert_true(fabs(cy - cy0) < 1.5);
    parke_picture_free(&key);
}

static void test_border_pinned(void **state)
{
    Fixture *f = *state;
    assert_int_equal(parke_renderer_set_keyframe(f->r, f->m, &f->key, &f->kp, NULL, 0, 0), 0);
    ParkePose p = f->kp;
    p.yaw = -5000;
    p.roll = 3000;
    p.tx += 40 << 16;
    p.ty += 25 << 16;
    p.scale = p.scale * 5 / 4;
    assert_int_equal(parke_renderer_draw(f->r, &p, NULL, 0, &f->out), 0);
    /* the picture changed ... */
    assert_true(parke_picture_psnr_y(&f->key, &f->out) < 30);
    /* ... but not the border band (2 rows and columns of luma, 1 of chroma) */
    for (int pl = 0; pl < 3; pl++) {
        int w = pl ? (W + 1) / 2 : W, h = pl ? (H + 1) / 2 : H, b = pl ? 1 : 2;
        const uint8_t *a = f->key.data[pl], *o = f->out.data[pl];
        ptrdiff_t sa = f->key.stride[pl], so = f->out.stride[pl];
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                if (x < b || y < b || x >= w - b || y >= h - b)
                    assert_int_equal(o[y * so + x], a[y * sa + x]);
    }
}

/* The synthetic head moved 40 mm down in the model frame: the lowest 30 mm
 * of its ring are below NECK_TOP (100 mm), the neck of docs/renderer.md §8.1. */
static ParkeModel *neck_model(const ParkeModel *m)
{
    ParkeModel *n;
    if (parke_model_clone(m, &n) < 0)
        return NULL;
    for (uint32_t i = 0; i < n->nverts; i++)
        n->verts[i].y += 40 << 16;
    return n;
}

/* Ring point k's inner warp point, Q4. */
static void inner_point(const ParkeRenderer *r, int k, int32_t *x, int32_t *y)
{
    *x = r->wcur[2 * (r->nborder + k)];
    *y = r->wcur[2 * (r->nborder + k) + 1];
}

/* A roll of 20 degrees: the ring's lowest vertex (the neck cut) keeps its
 * keyframe place up to the centroid's move, the top of the head turns. */
static void test_neck_keeps_rotation(void **state)
{
    Fixture *f = *state;
    ParkeModel *m = neck_model(f->m);
    assert_non_null(m);
    int low = 0, top = 0;
    for (uint32_t k = 1; k < m->nring; k++) {
        if (m->verts[m->ring[k]].y > m->verts[m->ring[low]].y)
            low = (int)k;
        if (m->verts[m->ring[k]].y < m->verts[m->ring[top]].y)
            top = (int)k;
    }
    assert_int_equal(parke_renderer_set_keyframe(f->r, m, &f->key, &f->kp, NULL, 0, 0), 0);
    int32_t kx[2], ky[2], cx[2], cy[2];
    inner_point(f->r, low, &kx[0], &ky[0]);
    inner_point(f->r, top, &kx[1], &ky[1]);
    ParkePose p = f->kp;
    p.roll = 3641;
    assert_int_equal(parke_renderer_draw(f->r, &p, NULL, 0, &f->out), 0);
    inner_point(f->r, low, &cx[0], &cy[0]);
    inner_point(f->r, top, &cx[1], &cy[1]);
    /* rigidly the lowest point, 105 px below the pivot, would move about
     * twice as far as the top one, 57 px above it; as the neck it moves
     * with the ring's centroid only (measured: 10 px against the top's 18) */
    int dlow = abs(cx[0] - kx[0]), dtop = abs(cx[1] - kx[1]);
    assert_true(dtop > 10 * 16);
    assert_true(dlow < dtop);
    parke_model_free(&m);
}

/* Body mode (docs/renderer.md §8.5): the body points and the bottom edge's
 * inner points follow the body motion, the rest of the border stays, the
 * neck cut moves with the body; without the setting set_body is refused and
 * nothing moves (the MD5 pins hold the rest). */
static void test_body_points(void **state)
{
    Fixture *f = *state;
    int32_t move[3] = { 8 << 16, -3 * 65536, 0 };
    assert_int_equal(parke_renderer_set_keyframe(f->r, f->m, &f->key, &f->kp, NULL, 0, 0), 0);
    assert_int_equal(parke_renderer_set_body(f->r, move), PARKE_ERR(EINVAL));
    assert_int_equal(f->r->nbody, 0);
    ParkeRenderSettings s;
    parke_render_default_settings(&s);
    s.body = 1;
    ParkeRenderer *r;
    assert_int_equal(parke_renderer_create(&s, &r), 0);
    ParkeModel *m = neck_model(f->m);
    assert_non_null(m);
    assert_int_equal(parke_renderer_set_keyframe(r, m, &f->key, &f->kp, NULL, 0, 0), 0);
    assert_true(r->nbody > 0);
    int32_t bad[3] = { 0, 0, (1 << 14) + 1 };
    assert_int_equal(parke_renderer_set_body(r, bad), PARKE_ERR(EINVAL));
    /* no motion at the keyframe's pose: the keyframe itself */
    assert_int_equal(parke_renderer_draw(r, &f->kp, NULL, 0, &f->out), 0);
    for (int y = 0; y < H; y++)
        assert_memory_equal(f->out.data[0] + y * f->out.stride[0], f->key.data[0] + y * f->key.stride[0], W);
    assert_int_equal(parke_renderer_set_body(r, move), 0);
    assert_int_equal(parke_renderer_draw(r, &f->kp, NULL, 0, &f->out), 0);
    int nx = s.border_nx;
    for (int i = 0; i < r->nborder; i++) {
        int dx = r->wcur[2 * i] - r->wkey[2 * i], dy = r->wcur[2 * i + 1] - r->wkey[2 * i + 1];
        int bottom_inner = i >= nx + 2 && i <= 2 * nx;
        assert_int_equal(dx, bottom_inner ? 128 : 0);   /* 8 px, inside the corners */
        assert_int_equal(dy, 0);
    }
    for (int k = r->nwarp - r->nbody; k < r->nwarp; k++) {
        assert_int_equal(r->wcur[2 * k] - r->wkey[2 * k], 128);
        assert_int_equal(r->wcur[2 * k + 1] - r->wkey[2 * k + 1], -48);
    }
    int low = 0;
    for (uint32_t k = 1; k < m->nring; k++)
        if (m->verts[m->ring[k]].y > m->verts[m->ring[low]].y)
            low = (int)k;
    const ParkeScreenVertex *lc = &r->cur[m->ring[low]], *lk = &r->key[m->ring[low]];
    assert_int_equal(lc->x - lk->x, 128);   /* the neck cut sits on the body */
    assert_int_equal(lc->y - lk->y, -48);
    /* the neck offset moves the cut off the body by itself, and only the
     * neck: a vertex above it keeps its place */
    int32_t noff[2] = { -5 * 65536, 2 << 16 }, nbad[2] = { 0, (1 << 22) + 1 };
    assert_int_equal(parke_renderer_set_neck(f->r, noff), PARKE_ERR(EINVAL));
    assert_int_equal(parke_renderer_set_neck(r, nbad), PARKE_ERR(EINVAL));
    int top = 0;
    for (uint32_t v = 1; v < m->nverts; v++)
        if (m->verts[v].y < m->verts[top].y)
            top = (int)v;
    ParkeScreenVertex top0 = r->cur[top];
    assert_int_equal(parke_renderer_set_neck(r, noff), 0);
    assert_int_equal(parke_renderer_draw(r, &f->kp, NULL, 0, &f->out), 0);
    assert_int_equal(lc->x - lk->x, 128 - 80);
    assert_int_equal(lc->y - lk->y, -48 + 32);
    assert_int_equal(r->cur[top].x, top0.x);
    assert_int_equal(r->cur[top].y, top0.y);
    int32_t zero[2] = { 0, 0 };
    assert_int_equal(parke_renderer_set_neck(r, zero), 0);
    /* a scale of 1.25 about the bottom centre: the bottom edge spreads, and
     * a translation far to the left pins its points 1 px inside the corner */
    int32_t wide[3] = { 0, 0, 1 << 14 }, left[3] = { -64 * 65536, 0, 1 << 14 };
    assert_int_equal(parke_renderer_set_body(r, wide), 0);
    assert_int_equal(parke_renderer_draw(r, &f->kp, NULL, 0, &f->out), 0);
    for (int i = nx + 2; i <= 2 * nx; i++) {
        int32_t x = r->wkey[2 * i], c = 8 * W;
        int32_t want = c + (int32_t)(((int64_t)(x - c) * 81920 + 32768) >> 16);
        assert_int_equal(r->wcur[2 * i], want < 16 ? 16 : want > 16 * W - 16 ? 16 * W - 16 : want);
    }
    assert_int_equal(parke_renderer_set_body(r, left), 0);
    assert_int_equal(parke_renderer_draw(r, &f->kp, NULL, 0, &f->out), 0);
    assert_int_equal(r->wcur[2 * (nx + 2)], 16);
    parke_renderer_free(&r);
    parke_model_free(&m);
}

/* The MOUTH patch sits behind the right ear (back-facing in the frontal
 * keyframe): turned into view it shows the cavity colour, not texture. */
static void test_unseen_gets_fill(void **state)
{
    Fixture *f = *state;
    assert_int_equal(parke_renderer_set_keyframe(f->r, f->m, &f->key, &f->kp, NULL, 0, 0), 0);
    ParkePose p = f->kp;
    p.yaw = 12743;                   /* 70 degrees */
    assert_int_equal(parke_renderer_draw(f->r, &p, NULL, 0, &f->out), 0);
    int n = (int)f->m->nverts, checked = 0;
    ParkeVec3i *def = malloc(n * sizeof(*def));
    ParkeScreenVertex *sv = malloc(n * sizeof(*sv));
    parke_deform(f->m, NULL, 0, def);
    parke_project(def, n, &p, 0, sv);
    for (uint32_t t = 0; t < f->m->ntris; t++) {
        const ParkeTriangle *tr = &f->m->tris[t];
        if (tr->material != PARKE_MAT_MOUTH)
            continue;
        const ParkeScreenVertex *a = &sv[tr->v[0]], *b = &sv[tr->v[1]], *c = &sv[tr->v[2]];
        int64_t area = (int64_t)(b->x - a->x) * (c->y - a->y) - (int64_t)(c->x - a->x) * (b->y - a->y);
        if (area < 16 * 256 * 4)
            continue;                 /* small on screen: its centre pixel may be shared */
        int x = (a->x + b->x + c->x) / 48, y = (a->y + b->y + c->y) / 48;
        assert_int_equal(f->out.data[0][y * f->out.stride[0] + x], 40);
        assert_int_equal(f->out.data[1][(y / 2) * f->out.stride[1] + x / 2], 120);
        assert_int_equal(f->out.data[2][(y / 2) * f->out.stride[2] + x / 2], 150);
        checked++;
    }
    printf("mouth triangles checked: %d\n", checked);
    assert_true(checked >= 2);
    /* skin the keyframe never saw: Gouraud between its corner fill colours */
    int skin = 0;
    for (uint32_t t = 0; t < f->m->ntris; t++) {
        const ParkeTriangle *tr = &f->m->tris[t];
        if (tr->material != PARKE_MAT_SKIN || f->r->key_front[t])
            continue;
        const ParkeScreenVertex *a = &sv[tr->v[0]], *b = &sv[tr->v[1]], *c = &sv[tr->v[2]];
        int64_t area = (int64_t)(b->x - a->x) * (c->y - a->y) - (int64_t)(c->x - a->x) * (b->y - a->y);
        if (area < 16 * 256 * 4)
            continue;
        const uint8_t *cf = &f->r->corner_fill[9 * t];
        int lo = 255, hi = 0;
        for (int k = 0; k < 3; k++) {
            lo = cf[3 * k] < lo ? cf[3 * k] : lo;
            hi = cf[3 * k] > hi ? cf[3 * k] : hi;
        }
        int x = (a->x + b->x + c->x) / 48, y = (a->y + b->y + c->y) / 48;
        int px = f->out.data[0][y * f->out.stride[0] + x];
        assert_true(px >= lo && px <= hi);
        skin++;
    }
    printf("unseen skin triangles checked: %d\n", skin);
    assert_true(skin >= 10);
    free(def);
    free(sv);
}

/* Poses far outside any sensible range are drawn without overflow or
 * crash (run under the sanitizers). */
static void test_extreme_poses(void **state)
{
    Fixture *f = *state;
    unsigned st = 99;
    for (int persp = 0; persp < 2; persp++) {
        assert_int_equal(parke_renderer_set_keyframe(f->r, f->m, &f->key, &f->kp, NULL, 0,
                                                     persp ? INT32_MAX : 0), 0);
        for (int i = 0; i < 200; i++) {
            ParkePose p;
            int32_t v[6];
            for (int k = 0; k < 6; k++) {
                st = st * 1103515245u + 12345u;
                v[k] = (int32_t)(st ^ (st << 13));
            }
            p.yaw = v[0], p.pitch = v[1], p.roll = v[2], p.tx = v[3], p.ty = v[4];
            p.scale = v[5] == INT32_MIN ? 1 : (v[5] < 0 ? -v[5] : v[5]);
            if (!p.scale)
                p.scale = 1;
            if (i & 1) {                 /* plausible position, huge scale */
                p.tx = f->kp.tx + (v[3] >> 8);
                p.ty = f->kp.ty + (v[4] >> 8);
            }
            int32_t au = v[0];
            assert_int_equal(parke_renderer_draw(f->r, &p, &au, 1, &f->out), 0);
        }
    }
}

/* The built-in generic model: identity pose gives the keyframe back, a turn
 * changes the picture, the same frame twice gives the same MD5 (not pinned:
 * the model may still change). */
static void test_builtin_model(void **state)
{
    Fixture *f = *state;
    const ParkeModel *b = parke_model_builtin();
    if (!b) {
        printf("no built-in model in this build: skipped\n");
        skip();
    }
    int32_t lo = INT32_MAX, hi = INT32_MIN;
    for (uint32_t v = 0; v < b->nverts; v++) {
        lo = b->verts[v].y < lo ? b->verts[v].y : lo;
        hi = b->verts[v].y > hi ? b->verts[v].y : hi;
    }
    ParkePose kp = f->kp;
    kp.scale = (int32_t)((int64_t)(H / 3) * 65536 * 65536 / (hi - lo));
    assert_int_equal(parke_renderer_set_keyframe(f->r, b, &f->key, &kp, NULL, 0, 600 << 16), 0);
    assert_int_equal(parke_renderer_draw(f->r, &kp, NULL, 0, &f->out), 0);
    double psnr = parke_picture_psnr_y(&f->key, &f->out);
    printf("built-in model (%u triangles), identity pose: Y-PSNR %.2f dB\n", b->ntris, psnr);
    assert_true(psnr >= 40);
    ParkePose p = kp;
    p.yaw = 3641;
    assert_int_equal(parke_renderer_draw(f->r, &p, NULL, 0, &f->out), 0);
    assert_true(parke_picture_psnr_y(&f->key, &f->out) < 35);
    char h1[33], h2[33];
    md5_of(&f->out, h1);
    assert_int_equal(parke_renderer_draw(f->r, &kp, NULL, 0, &f->out), 0);
    assert_int_equal(parke_renderer_draw(f->r, &p, NULL, 0, &f->out), 0);
    md5_of(&f->out, h2);
    assert_string_equal(h1, h2);
}

static void dump_plane(FILE *f, const char *name, const uint8_t *d, ptrdiff_t s, int w, int h)
{
    fprintf(f, "\"%s\": [", name);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            fprintf(f, "%s%d", x || y ? "," : "", d[y * s + x]);
    fprintf(f, "],\n");
}

/* Everything tests/conformance/renderer_ref.py needs to redo one frame. */
/* The texture patch of a frame (docs/renderer.md §13), when one is set. */
typedef struct DumpPatch {
    const ParkePicture *pic;
    int px, py;
    ParkePose pose;
    int32_t au;
} DumpPatch;

static void dump_patch(FILE *f, const DumpPatch *pt)
{
    const ParkePose *q = &pt->pose;
    int w = pt->pic->w, h = pt->pic->h, cw = (w + 1) / 2, ch = (h + 1) / 2;
    fprintf(f, "\"patch\": {\"px\": %d, \"py\": %d, \"pw\": %d, \"ph\": %d, \"pau\": %d,\n",
            pt->px, pt->py, w, h, pt->au);
    fprintf(f, "\"pp\": [%d,%d,%d,%d,%d,%d],\n", q->yaw, q->pitch, q->roll, q->tx, q->ty, q->scale);
    static const char *pn[3] = { "pY", "pU", "pV" };
    for (int pl = 0; pl < 3; pl++)
        dump_plane(f, pn[pl], pt->pic->data[pl], pt->pic->stride[pl], pl ? cw : w, pl ? ch : h);
    fprintf(f, "\"end\": 0},\n");
}

static void dump_frame(FILE *f, const ParkeModel *m, const ParkeRenderer *r, const ParkePicture *key,
                       const ParkePicture *out, const ParkePose *kp, const ParkePose *p,
                       int32_t kau, int32_t au, int32_t focal, const DumpPatch *pt,
                       const int32_t *body, const int32_t *shade, const int32_t *knots, int nknots)
{
    fprintf(f, "{\"W\": %d, \"H\": %d, \"focal\": %d, \"kau\": %d, \"au\": %d,\n",
            key->w, key->h, focal, kau, au);
    if (body)
        fprintf(f, "\"body\": [%d,%d,%d,%d,%d],\n", body[0], body[1], body[2], body[3], body[4]);
    if (shade)
        fprintf(f, "\"shade\": [%d,%d,%d,%d],\n", shade[0], shade[1], shade[2], shade[3]);
    if (nknots) {
        fprintf(f, "\"knots\": [");
        for (int i = 0; i < 2 * nknots; i++)
            fprintf(f, "%s%d", i ? "," : "", knots[i]);
        fprintf(f, "],\n");
    }
    fprintf(f, "\"kp\": [%d,%d,%d,%d,%d,%d], \"p\": [%d,%d,%d,%d,%d,%d],\n", kp->yaw, kp->pitch,
            kp->roll, kp->tx, kp->ty, kp->scale, p->yaw, p->pitch, p->roll, p->tx, p->ty, p->scale);
    fprintf(f, "\"verts\": [");
    for (uint32_t i = 0; i < m->nverts; i++)
        fprintf(f, "%s[%d,%d,%d]", i ? "," : "", m->verts[i].x, m->verts[i].y, m->verts[i].z);
    fprintf(f, "],\n\"tris\": [");
    for (uint32_t i = 0; i < m->ntris; i++)
        fprintf(f, "%s[%d,%d,%d,%d]", i ? "," : "", m->tris[i].v[0], m->tris[i].v[1],
                m->tris[i].v[2], m->tris[i].material);
    fprintf(f, "],\n\"ring\": [");
    for (uint32_t i = 0; i < m->nring; i++)
        fprintf(f, "%s%d", i ? "," : "", m->ring[i]);
    const ParkeUnit *u = &m->units[0];
    fprintf(f, "],\n\"umin\": %d, \"umax\": %d, \"disp\": [", u->min, u->max);
    for (uint32_t i = 0; i < u->count; i++)
        fprintf(f, "%s[%d,%d,%d,%d]", i ? "," : "", u->d[i].vertex, u->d[i].dx, u->d[i].dy, u->d[i].dz);
    fprintf(f, "],\n\"wtri\": [");
    for (int i = 0; i < r->nwtri; i++)
        fprintf(f, "%s[%d,%d,%d]", i ? "," : "", r->wtri[3 * i], r->wtri[3 * i + 1], r->wtri[3 * i + 2]);
    fprintf(f, "],\n");
    int cw = (key->w + 1) / 2, ch = (key->h + 1) / 2;
    static const char *kn[3] = { "kY", "kU", "kV" }, *on[3] = { "oY", "oU", "oV" };
    for (int pl = 0; pl < 3; pl++)
        dump_plane(f, kn[pl], key->data[pl], key->stride[pl], pl ? cw : key->w, pl ? ch : key->h);
    for (int pl = 0; pl < 3; pl++)
        dump_plane(f, on[pl], out->data[pl], out->stride[pl], pl ? cw : key->w, pl ? ch : key->h);
    if (pt)
        dump_patch(f, pt);
    fprintf(f, "\"end\": 0}\n");
}

/* docs/renderer.md is enough to redo a frame: an independent Python
 * implementation of it matches the C renderer byte for byte. */
static void test_matches_doc_reference(void **state)
{
    Fixture *f = *state;
    if (system("python3 -c 'import json' >/dev/null 2>&1") != 0) {
        printf("no python3: skipped\n");
        skip();
    }
    const int w = 97, h = 75;          /* odd sizes on purpose */
    ParkePicture key, out;
    assert_int_equal(parke_picture_alloc(&key, w, h), 0);
    assert_int_equal(parke_picture_alloc(&out, w, h), 0);
    synth_texture(&key);
    ParkePose kp = { 0, 300, -200, (w / 2) << 16, (h / 2) << 16, 16384 };
    /* the 4th frame: a model with a neck (§8.1), rolled; the 5th: a texture
     * patch (§13) of another picture, taken turned with the jaw further open */
    static const int32_t focal[5] = { 0, 300 << 16, 300 << 16, 0, 300 << 16 },
                         yaw[5] = { 9000, 9000, -12000, 3000, 2000 },
                         roll[5] = { 900, 900, 900, 3000, 0 };
    ParkePicture ppic;
    assert_int_equal(parke_picture_alloc(&ppic, w - 6, h - 4), 0);
    for (int pl = 0; pl < 3; pl++)
        for (int y = 0; y < (pl ? (ppic.h + 1) / 2 : ppic.h); y++)
            for (int x = 0; x < (pl ? (ppic.w + 1) / 2 : ppic.w); x++)
                ppic.data[pl][y * ppic.stride[pl] + x] = (uint8_t)(255 - key.data[pl][(y + 1) * key.stride[pl] + x + 2]);
    DumpPatch pt = { .pic = &ppic, .px = 4, .py = 2, .pose = kp, .au = 4000 };
    pt.pose.yaw = 1500;
    /* lips where the jaw moves the front of the head, so that its AU is a
     * mouth unit and the patch saw them */
    ParkeModel *lips;
    assert_int_equal(parke_model_clone(f->m, &lips), 0);
    uint8_t *moved = calloc(lips->nverts, 1);
    assert_non_null(moved);
    for (uint32_t k = 0; k < lips->units[0].count; k++)
        moved[lips->units[0].d[k].vertex] = lips->units[0].d[k].dy != 0;
    int nlips = 0;
    for (uint32_t t = 0; t < lips->ntris; t++) {
        const uint16_t *v = lips->tris[t].v;
        if (moved[v[0]] && moved[v[1]] && moved[v[2]] && lips->verts[v[0]].z < -40 * 65536) {
            lips->tris[t].material = PARKE_MAT_LIP;
            nlips++;
        }
    }
    free(moved);
    assert_true(nlips > 4);
    ParkeModel *neck = neck_model(f->m);
    assert_non_null(neck);
    char path[] = "/tmp/parke-render-ref-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    /* the 6th and 7th: body mode (§8.5) on the model with a neck, a body
     * motion that rises and widens, and one that pushes the bottom edge's
     * points against the corners; the 2nd and 7th shaded (§8.6), the 7th
     * past the clamps of gain and luma */
    ParkeRenderSettings bs;
    parke_render_default_settings(&bs);
    bs.body = 1;
    ParkeRenderer *br;
    assert_int_equal(parke_renderer_create(&bs, &br), 0);
    /* the 8th: body mode with a neck offset (§8.5); the 9th: with body knots
     * too, rounding and pulling the bottom edge past its clamps */
    static const int32_t body[9][5] = { [5] = { 5 << 16, -4 * 65536, 4000 },
                                        [6] = { -60 * 65536, 9 << 16, -16000 },
                                        [7] = { 3 << 16, -2 * 65536, 2000, -(7 << 16) - 999,
                                                (11 << 16) + 2048 },
                                        [8] = { 3 << 16, -2 * 65536, 2000, -(3 << 16), 5 << 16 } };
    static const int32_t knots[10] = { 40 << 16, -(6 << 16) + 2047, -(5 << 16), 12 << 16, 2049,
                                       -(9 << 16) - 777, 7 << 16, 3 << 16, -(60 << 16), -(20 << 16) };
    static const int32_t shade[9][4] = { [1] = { 9000, -700, 450, -37 },
                                         [6] = { 32768, 2048, -2048, 4096 } };
    for (int i = 0; i < 9; i++) {
        int32_t kau = 700, au = 3000;
        const ParkeModel *m = i == 3 || i > 4 ? neck : i == 4 ? lips : f->m;
        ParkeRenderer *rr = i > 4 ? br : f->r;
        assert_int_equal(parke_renderer_set_keyframe(rr, m, &key, &kp, &kau, 1, focal[i % 5]), 0);
        ParkePose p = kp;
        p.yaw = yaw[i % 5], p.pitch = -1200, p.roll = roll[i % 5];
        p.tx += 7 << 16, p.ty -= 3 << 16, p.scale += 2000;
        if (i == 4)
            assert_int_equal(parke_renderer_set_patch(rr, &ppic, pt.px, pt.py, &pt.pose, &pt.au, 1),
                             0);
        if (i > 4) {
            assert_int_equal(parke_renderer_set_body(rr, body[i]), 0);
            assert_int_equal(parke_renderer_set_neck(rr, body[i] + 3), 0);
            assert_int_equal(parke_renderer_set_knots(rr, i == 8 ? 5 : 0, knots), 0);
        }
        int shaded = i == 1 || i == 6;
        if (shaded)
            assert_int_equal(parke_renderer_set_shade(rr, shade[i]), 0);
        assert_int_equal(parke_renderer_draw(rr, &p, &au, 1, &out), 0);
        FILE *df = fopen(path, "w");
        assert_non_null(df);
        dump_frame(df, m, rr, &key, &out, &kp, &p, kau, au, focal[i % 5], i == 4 ? &pt : NULL,
                   i > 4 ? body[i] : NULL, shaded ? shade[i] : NULL, knots, i == 8 ? 5 : 0);
        fclose(df);
        char cmd[512];
        snprintf(cmd, sizeof(cmd), "python3 %s/tests/conformance/renderer_ref.py %s",
                 PARKE_SOURCE_DIR, path);
        assert_int_equal(system(cmd), 0);
    }
    remove(path);
    parke_renderer_free(&br);
    parke_picture_free(&ppic);
    parke_model_free(&lips);
    parke_model_free(&neck);
    parke_picture_free(&key);
    parke_picture_free(&out);
}

/* The head mask covers every pixel the head pass changed. */
static void test_head_mask(void **state)
{
    Fixture *f = *state;
    ParkeRenderSettings s;
    parke_render_default_settings(&s);
    s.draw_head = 0;
    ParkeRenderer *bg;
    static uint8_t mask[W * H];
    assert_int_equal(parke_renderer_create(&s, &bg), 0);
    assert_int_equal(parke_renderer_set_keyframe(bg, f->m, &f->key, &f->kp, NULL, 0, 0), 0);
    assert_int_equal(parke_renderer_set_keyframe(f->r, f->m, &f->key, &f->kp, NULL, 0, 0), 0);
    assert_int_equal(parke_renderer_head_mask(f->r, mask, W), PARKE_ERR(EINVAL));
    ParkePicture nohead;
    assert_int_equal(parke_picture_alloc(&nohead, W, H), 0);
    ParkePose p = f->kp;
    p.yaw = 2500;
    p.tx += 9 << 16;
    assert_int_equal(parke_renderer_draw(f->r, &p, NULL, 0, &f->out), 0);
    assert_int_equal(parke_renderer_draw(bg, &p, NULL, 0, &nohead), 0);
    assert_int_equal(parke_renderer_head_mask(f->r, mask, W), 0);
    int n = 0, changed = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int d = f->out.data[0][y * f->out.stride[0] + x] != nohead.data[0][y * nohead.stride[0] + x];
            n += mask[y * W + x];
            changed += d;
            if (d)
                assert_int_equal(mask[y * W + x], 1);
        }
    printf("head mask: %d pixels, %d changed by the head pass\n", n, changed);
    /* the head (about 84 x 108 px) */
    assert_true(n > 5000 && n < 12000);
    assert_true(changed > n / 2);
    parke_picture_free(&nohead);
    parke_renderer_free(&bg);
}

/* The fade's distance of §8.6 for pixel (x, y) by brute force: the
 * city-block distance to the nearest pixel of the picture the head does not
 * cover, at most 9. */
static int shade_distance(const uint8_t *mask, int x, int y)
{
    if (!mask[y * W + x])
        return 0;
    int d = 9;
    for (int v = y - 8; v <= y + 8; v++)
        for (int u = x - 8; u <= x + 8; u++) {
            int du = abs(u - x) + abs(v - y);
            if (du < d && u >= 0 && v >= 0 && u < W && v < H && !mask[v * W + u])
                d = du;
        }
    return d;
}

/* The head's shading (§8.6) changes the luma the head covers, by the gain
 * about the pose's translation and the offset, faded in over 8 pixels from
 * the coverage's edge, and nothing else; the luma box draw shades alike
 * away from its box's edges; set_keyframe turns it off. */
static void test_shade(void **state)
{
    Fixture *f = *state;
    static uint8_t mask[W * H];
    const int32_t bad[4][4] = { { 32769, 0, 0, 0 }, { 0, -2049, 0, 0 }, { 0, 0, 2049, 0 },
                                { 0, 0, 0, -4097 } };
    for (int i = 0; i < 4; i++)
        assert_int_equal(parke_renderer_set_shade(f->r, bad[i]), PARKE_ERR(EINVAL));
    assert_int_equal(parke_renderer_set_shade(NULL, bad[3]), PARKE_ERR(EINVAL));
    assert_int_equal(parke_renderer_set_keyframe(f->r, f->m, &f->key, &f->kp, NULL, 0, 0), 0);
    ParkePose p = f->kp;
    p.yaw = 2500;
    p.tx += (9 << 16) + 30000;
    ParkePicture plain, box;
    assert_int_equal(parke_picture_alloc(&plain, W, H), 0);
    assert_int_equal(parke_picture_alloc(&box, W, H), 0);
    assert_int_equal(parke_renderer_draw(f->r, &p, NULL, 0, &plain), 0);
    assert_int_equal(parke_renderer_head_mask(f->r, mask, W), 0);
    const int32_t sh[4] = { 6000, -300, 200, -50 };
    assert_int_equal(parke_renderer_set_shade(f->r, sh), 0);
    assert_int_equal(parke_renderer_draw(f->r, &p, NULL, 0, &f->out), 0);
    int cx = (int)(p.tx >> 16), cy = (int)(p.ty >> 16), changed = 0, edge = 0, deep = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int v = plain.data[0][y * plain.stride[0] + x], want = v;
            int d = shade_distance(mask, x, y), full = v;
            if (d) {
                int32_t g = (sh[0] + sh[1] * (x - cx) + sh[2] * (y - cy)) >> 4;
                g = g < -4096 ? -4096 : g > 4096 ? 4096 : g;
                int32_t e = ((v * g + 2048) >> 12) + ((sh[3] + 8) >> 4);
                want = v + ((e * (d - 1) + 4) >> 3);
                want = want < 0 ? 0 : want > 255 ? 255 : want;
                full = v + e < 0 ? 0 : v + e > 255 ? 255 : v + e;
            }
            int got = f->out.data[0][y * f->out.stride[0] + x];
            assert_int_equal(got, want);
            if (d == 1) {   /* at the coverage's edge: no correction */
                assert_int_equal(got, v);
                edge += full != v;
            }
            if (d == 9) {   /* 8 pixels in and more: all of it */
                assert_int_equal(got, full);
                deep += full != v;
            }
            changed += want != v;
        }
    printf("shade: %d luma pixels changed, %d at the edge and %d deep inside would be\n", changed,
           edge, deep);
    assert_true(edge > 100 && deep > 3000);
    assert_true(changed > 3000);
    for (int pl = 1; pl < 3; pl++)   /* chroma as without shading */
        for (int y = 0; y < (H + 1) / 2; y++)
            assert_memory_equal(f->out.data[pl] + y * f->out.stride[pl],
                                plain.data[pl] + y * plain.stride[pl], (W + 1) / 2);
    const int b[4] = { 120, 60, 260, 230 };
    assert_int_equal(parke_renderer_draw_luma_box(f->r, &p, NULL, 0, b, &box), 0);
    for (int y = b[1] + 9; y < b[3] - 9; y++)   /* the head's pixels (the rest is not warped) */
        for (int x = b[0] + 9; x < b[2] - 9; x++)   /* away from the box's edge (the fade's) */
            if (mask[y * W + x])
                assert_int_equal(box.data[0][y * box.stride[0] + x],
                                 f->out.data[0][y * f->out.stride[0] + x]);
    assert_int_equal(parke_renderer_set_keyframe(f->r, f->m, &f->key, &f->kp, NULL, 0, 0), 0);
    assert_int_equal(parke_renderer_draw(f->r, &p, NULL, 0, &box), 0);
    for (int y = 0; y < H; y++)
        assert_memory_equal(box.data[0] + y * box.stride[0], plain.data[0] + y * plain.stride[0], W);
    parke_picture_free(&plain);
    parke_picture_free(&box);
}

static void test_errors(void **state)
{
    Fixture *f = *state;
    ParkeRenderer *r;
    ParkeRenderSettings s;
    parke_render_default_settings(&s);
    s.border_nx = 0;
    assert_int_equal(parke_renderer_create(&s, &r), PARKE_ERR(EINVAL));
    assert_int_equal(parke_renderer_create(NULL, &r), 0);
    ParkePose p = f->kp;
    assert_int_equal(parke_renderer_draw(r, &p, NULL, 0, &f->out), PARKE_ERR(EINVAL));
    f->m->tris[0].v[1] = (uint16_t)f->m->nverts;
    assert_int_equal(parke_renderer_set_keyframe(r, f->m, &f->key, &p, NULL, 0, 0), PARKE_ERR_DATA);
    f->m->tris[0].v[1] = 1;
    assert_int_equal(parke_renderer_set_keyframe(r, f->m, &f->key, &p, NULL, 0, 0), 0);
    ParkePicture small;
    assert_int_equal(parke_picture_alloc(&small, W / 2, H), 0);
    assert_int_equal(parke_renderer_draw(r, &p, NULL, 0, &small), PARKE_ERR(EINVAL));
    p.scale = 0;
    assert_int_equal(parke_renderer_draw(r, &p, NULL, 0, &f->out), PARKE_ERR(EINVAL));
    parke_picture_free(&small);
    parke_renderer_free(&r);
    assert_null(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_md5_vectors),
        cmocka_unit_test_setup_teardown(test_pinned_md5, setup, teardown),
        cmocka_unit_test_setup_teardown(test_identity_pose_gives_keyframe, setup, teardown),
        cmocka_unit_test_setup_teardown(test_yaw_moves_nose, setup, teardown),
        cmocka_unit_test_setup_teardown(test_border_pinned, setup, teardown),
        cmocka_unit_test_setup_teardown(test_neck_keeps_rotation, setup, teardown),
        cmocka_unit_test_setup_teardown(test_unseen_gets_fill, setup, teardown),
        cmocka_unit_test_setup_teardown(test_extreme_poses, setup, teardown),
        cmocka_unit_test_setup_teardown(test_builtin_model, setup, teardown),
        cmocka_unit_test_setup_teardown(test_matches_doc_reference, setup, teardown),
        cmocka_unit_test_setup_teardown(test_head_mask, setup, teardown),
        cmocka_unit_test_setup_teardown(test_body_points, setup, teardown),
        cmocka_unit_test_setup_teardown(test_shade, setup, teardown),
        cmocka_unit_test_setup_teardown(test_errors, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
