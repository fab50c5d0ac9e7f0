/*
 * parke_renderer_draw_luma_box (common/render_region.h): inside the box its
 * luma is byte for byte the full draw's with the warp off, for random poses,
 * mouth openings and boxes (also boxes past the picture's edges); outside
 * the box and in chroma nothing is written; with the warp in body mode the
 * full draw's luma with the warp; the model's deformation reused
 * while the AUs stay the same draws the same bytes; the head's bounds hold
 * every pixel the head covers, tightly, with an uncovered outer ring; bad
 * arguments are refused.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "fit.h"
#include "project.h"
#include "render.h"
#include "render_region.h"
#include "test_rng.h"
#include "testface.h"
#include "testface_fit.h"

#define W 320
#define H 240

typedef struct Scene {
    const ParkeModel *m;
    ParkePicture key, full, part;
    ParkePose pose;
    int32_t au[PARKE_MAX_UNITS];
    int nau;
    ParkeRenderer *r;
} Scene;

static void make_scene(Scene *s)
{
    memset(s, 0, sizeof(*s));
    s->m = parke_model_builtin();
    assert_non_null(s->m);
    float lm[68][2];
    testface_keyframe(s->m, W, H, &s->key, lm, &s->pose, s->au, &s->nau);
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    rs.draw_warp = 0;
    assert_int_equal(parke_renderer_create(&rs, &s->r), 0);
    assert_int_equal(parke_renderer_set_keyframe(s->r, s->m, &s->key, &s->pose, s->au, s->nau, 0),
                     0);
    assert_int_equal(parke_picture_alloc(&s->full, W, H), 0);
    assert_int_equal(parke_picture_alloc(&s->part, W, H), 0);
}

static void free_scene(Scene *s)
{
    parke_renderer_free(&s->r);
    parke_picture_free(&s->key);
    parke_picture_free(&s->full);
    parke_picture_free(&s->part);
}

static int rnd_in(int lo, int hi)
{
    return lo + (int)(rnd() % (uint32_t)(hi - lo + 1));
}

/* s->part's luma equals s->full's inside box and is still 7 outside it
 * (iteration it in the message); returns the pixels compared and adds those
 * of them that differ from the keyframe to *changed. */
static long box_equals_full(const Scene *s, const int box[4], int it, long *changed)
{
    long compared = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int in = x >= box[0] && x < box[2] && y >= box[1] && y < box[3];
            uint8_t want = in ? s->full.data[0][y * s->full.stride[0] + x] : 7;
            uint8_t got = s->part.data[0][y * s->part.stride[0] + x];
            if (got != want)
                fail_msg("iteration %d pixel (%d, %d) %s the box: %d, want %d", it, x, y,
                         in ? "inside" : "outside", got, want);
            compared += in;
            *changed += in && want != s->key.data[0][y * s->key.stride[0] + x];
        }
    return compared;
}

static void test_box_equals_full_draw(void **state)
{
    (void)state;
    seed_rng();
    Scene s;
    make_scene(&s);
    int au26 = parke_model_find_unit(s.m, "AU26"), au12 = parke_model_find_unit(s.m, "AU12L");
    assert_true(au26 >= 0 && au12 >= 0);
    long compared = 0, head_px = 0;
    for (int it = 0; it < 40; it++) {
        ParkePose p = s.pose;
        p.yaw += rnd_in(-3000, 3000);      /* up to ~16 degrees */
        p.pitch += rnd_in(-2000, 2000);
        p.roll += rnd_in(-1500, 1500);
        p.tx += rnd_in(-20, 20) * 65536 + rnd_in(0, 65535);
        p.ty += rnd_in(-20, 20) * 65536 + rnd_in(0, 65535);
        p.scale += rnd_in(-p.scale / 10, p.scale / 10);
        int32_t au[PARKE_MAX_UNITS];
        memcpy(au, s.au, sizeof(au));
        au[au26] = rnd_in(0, 4096);
        au[au12] = rnd_in(0, 4096);
        int box[4] = { rnd_in(-20, W / 2), rnd_in(-20, H / 2), 0, 0 };
        box[2] = box[0] + rnd_in(1, W / 2 + 40);
        box[3] = box[1] + rnd_in(1, H / 2 + 40);
        assert_int_equal(parke_renderer_draw(s.r, &p, au, s.nau, &s.full), 0);
        for (int k = 0; k < 3; k++)
            memset(s.part.data[k], 7, (size_t)s.part.stride[k] * (k ? (H + 1) / 2 : H));
        assert_int_equal(parke_renderer_draw_luma_box(s.r, &p, au, s.nau, box, &s.part), 0);
        compared += box_equals_full(&s, box, it, &head_px);
        assert_int_equal(s.part.data[1][0], 7);
        assert_int_equal(s.part.data[2][s.part.stride[2] * (H / 2 - 1) + W / 2 - 1], 7);
    }
    print_message("%ld pixels compared, %ld of them differ from the keyframe\n", compared, head_px);
    assert_true(head_px > 10000);   /* the head was in the boxes, not only background */
    free_scene(&s);
}

/* parke_renderer_head_bounds: the full draw's head pixels (head_mask) lie
 * inside the box and off its outer ring (unless that is the picture's
 * edge), and the box is the covered pixels' bounds grown by at most 16
 * pixels, for random poses and mouths, the head partly off the picture. */
static void test_head_bounds(void **state)
{
    (void)state;
    seed_rng();
    Scene s;
    make_scene(&s);
    int au26 = parke_model_find_unit(s.m, "AU26");
    assert_true(au26 >= 0);
    uint8_t *mask = malloc(W * H);
    assert_non_null(mask);
    int clipped = 0;
    for (int it = 0; it < 40; it++) {
        ParkePose p = s.pose;
        p.yaw += rnd_in(-3000, 3000);
        p.pitch += rnd_in(-2000, 2000);
        p.roll += rnd_in(-1500, 1500);
        p.tx += rnd_in(-120, 120) * 65536 + rnd_in(0, 65535);
        p.ty += rnd_in(-90, 90) * 65536 + rnd_in(0, 65535);
        p.scale += rnd_in(-p.scale / 10, p.scale / 10);
        int32_t au[PARKE_MAX_UNITS];
        memcpy(au, s.au, sizeof(au));
        au[au26] = rnd_in(0, 4096);
        int box[4];
        assert_int_equal(parke_renderer_head_bounds(s.r, &p, au, s.nau, box), 0);
        assert_int_equal(parke_renderer_draw(s.r, &p, au, s.nau, &s.full), 0);
        assert_int_equal(parke_renderer_head_mask(s.r, mask, W), 0);
        int b[4] = { W, H, 0, 0 };   /* the covered pixels' bounds */
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) {
                if (!mask[y * W + x])
                    continue;
                b[0] = x < b[0] ? x : b[0], b[2] = x >= b[2] ? x + 1 : b[2];
                b[1] = y < b[1] ? y : b[1], b[3] = y >= b[3] ? y + 1 : b[3];
            }
        if (b[0] >= b[2])
            continue;   /* nothing drawn */
        assert_true(box[0] == 0 || box[0] < b[0]);
        assert_true(box[1] == 0 || box[1] < b[1]);
        assert_true(box[2] == W || box[2] > b[2]);
        assert_true(box[3] == H || box[3] > b[3]);
        /* tight: the vertices of culled (back-facing) triangles lie up to
         * about 10 pixels outside the drawn ones */
        assert_true(b[0] - box[0] <= 16 && b[1] - box[1] <= 16);
        assert_true(box[2] - b[2] <= 16 && box[3] - b[3] <= 16);
        clipped += box[0] == 0 || box[1] == 0 || box[2] == W || box[3] == H;
    }
    assert_true(clipped > 0);   /* some heads crossed the picture's edge */
    free(mask);
    free_scene(&s);
}

/* parke_renderer_draw_luma_box_warp in body mode: inside the box the full
 * draw's luma with the warp, for random poses, body motions, neck offsets,
 * knot offsets (some pulling hard enough to fold the body's triangles) and
 * boxes; outside the box nothing is written. */
static void test_box_warp_equals_full_draw(void **state)
{
    (void)state;
    seed_rng();
    Scene s;
    memset(&s, 0, sizeof(s));
    s.m = parke_model_builtin();
    float lm[68][2];
    testface_keyframe(s.m, W, H, &s.key, lm, &s.pose, s.au, &s.nau);
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    rs.body = 1;
    assert_int_equal(parke_renderer_create(&rs, &s.r), 0);
    assert_int_equal(parke_renderer_set_keyframe(s.r, s.m, &s.key, &s.pose, s.au, s.nau, 0), 0);
    assert_int_equal(parke_picture_alloc(&s.full, W, H), 0);
    assert_int_equal(parke_picture_alloc(&s.part, W, H), 0);
    long compared = 0, moved = 0;
    for (int it = 0; it < 40; it++) {
        ParkePose p = s.pose;
        p.yaw += rnd_in(-2000, 2000);
        p.tx += rnd_in(-10, 10) * 65536 + rnd_in(0, 65535);
        p.ty += rnd_in(-10, 10) * 65536 + rnd_in(0, 65535);
        int32_t body[3] = { rnd_in(-8, 8) * 65536 + rnd_in(0, 65535),
                            rnd_in(-8, 8) * 65536 + rnd_in(0, 65535), rnd_in(-3000, 3000) };
        int32_t neck[2] = { rnd_in(-6, 6) * 65536, rnd_in(-6, 6) * 65536 };
        int lim = it % 4 == 3 ? 40 : 12, nk = 2 + it % 6;
        int32_t knot[2 * 8];
        for (int i = 0; i < 2 * nk; i++)
            knot[i] = rnd_in(-lim, lim) * 65536 + rnd_in(0, 65535);
        assert_int_equal(parke_renderer_set_body(s.r, body), 0);
        assert_int_equal(parke_renderer_set_neck(s.r, neck), 0);
        assert_int_equal(parke_renderer_set_knots(s.r, nk, knot), 0);
        int box[4] = { rnd_in(-20, W / 2), rnd_in(H / 4, H - 10), 0, 0 };
        box[2] = box[0] + rnd_in(1, W / 2 + 40);
        box[3] = box[1] + rnd_in(1, H / 2 + 40);
        assert_int_equal(parke_renderer_draw(s.r, &p, s.au, s.nau, &s.full), 0);
        memset(s.part.data[0], 7, (size_t)s.part.stride[0] * H);
        assert_int_equal(parke_renderer_draw_luma_box_warp(s.r, &p, s.au, s.nau, box, &s.part), 0);
        compared += box_equals_full(&s, box, it, &moved);
    }
    print_message("%ld pixels compared, %ld of them differ from the keyframe\n", compared, moved);
    assert_true(moved > 20000);   /* the warp and the head moved inside the boxes */
    free_scene(&s);
}

/* The renderer deforms the model again only when the AUs differ from the
 * last draw's (parke_render_deform): draws in a row with the same AUs at
 * other poses, the AUs changed in place, none, and back give the bytes of a
 * renderer made to deform before every draw (a draw with another number of
 * AUs between). */
static void test_deform_reused(void **state)
{
    (void)state;
    Scene s;
    make_scene(&s);
    ParkeRenderer *fresh;
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    rs.draw_warp = 0;
    assert_int_equal(parke_renderer_create(&rs, &fresh), 0);
    assert_int_equal(parke_renderer_set_keyframe(fresh, s.m, &s.key, &s.pose, s.au, s.nau, 0), 0);
    int au26 = parke_model_find_unit(s.m, "AU26");
    assert_true(au26 >= 0);
    int32_t au[PARKE_MAX_UNITS];
    memcpy(au, s.au, sizeof(au));
    int box[4] = { 0, 0, W, H };
    for (int it = 0; it < 6; it++) {
        ParkePose p = s.pose;
        p.yaw += 300 * it;
        if (it == 2)
            au[au26] = 3000;   /* the same array, another mouth */
        if (it == 4)
            au[au26] = s.au[au26];
        int nau = it == 3 ? 0 : s.nau;
        assert_int_equal(parke_renderer_draw_luma_box(s.r, &p, nau ? au : NULL, nau, box, &s.part), 0);
        /* a draw with another number of AUs first, so that `fresh` deforms */
        assert_int_equal(parke_renderer_draw_luma_box(fresh, &p, s.au, nau ? 0 : s.nau, box, &s.full), 0);
        assert_int_equal(parke_renderer_draw_luma_box(fresh, &p, nau ? au : NULL, nau, box, &s.full), 0);
        for (int y = 0; y < H; y++)
            if (memcmp(s.part.data[0] + y * s.part.stride[0], s.full.data[0] + y * s.full.stride[0], W))
                fail_msg("draw %d row %d differs from the fresh renderer's", it, y);
    }
    parke_renderer_free(&fresh);
    free_scene(&s);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    Scene s;
    make_scene(&s);
    int box[4] = { 0, 0, W, H };
    assert_int_equal(parke_renderer_draw_luma_box(s.r, &s.pose, s.au, s.nau, NULL, &s.part),
                     PARKE_ERR(EINVAL));
    assert_int_equal(parke_renderer_draw_luma_box(s.r, &s.pose, NULL, 3, box, &s.part),
                     PARKE_ERR(EINVAL));
    ParkePicture small;
    assert_int_equal(parke_picture_alloc(&small, W / 2, H), 0);
    assert_int_equal(parke_renderer_draw_luma_box(s.r, &s.pose, s.au, s.nau, box, &small),
                     PARKE_ERR(EINVAL));
    parke_picture_free(&small);
    /* an empty box draws nothing and succeeds */
    int empty[4] = { 50, 50, 50, 80 };
    memset(s.part.data[0], 9, (size_t)s.part.stride[0] * H);
    assert_int_equal(parke_renderer_draw_luma_box(s.r, &s.pose, s.au, s.nau, empty, &s.part), 0);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            assert_int_equal(s.part.data[0][y * s.part.stride[0] + x], 9);
    /* the head mask needs a full draw */
    uint8_t *mask = malloc(W * H);
    assert_int_equal(parke_renderer_head_mask(s.r, mask, W), PARKE_ERR(EINVAL));
    free(mask);
    ParkeRenderer *none;
    assert_int_equal(parke_renderer_create(NULL, &none), 0);
    assert_int_equal(parke_renderer_draw_luma_box(none, &s.pose, s.au, s.nau, box, &s.part),
                     PARKE_ERR(EINVAL));
    parke_renderer_free(&none);
    free_scene(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_box_equals_full_draw),
        cmocka_unit_test(test_box_warp_equals_full_draw),
        cmocka_unit_test(test_deform_reused),
        cmocka_unit_test(test_head_bounds),
        cmocka_unit_test(test_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
