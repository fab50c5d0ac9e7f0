/*
 * The texture patch (common/render_patch.c, docs/renderer.md §13): with the
 * mouth open as in the patch, the mouth is drawn from the patch — closer to
 * the open-mouth picture than the keyframe's stretched lips, and only inside
 * the patch's rectangle; with the mouth nearer the keyframe's, or after a
 * new keyframe or clear_patch, the picture is the one without a patch, byte
 * for byte; the luma box draw agrees with the full draw; bad arguments are
 * refused.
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
#include "testface.h"
#include "testface_fit.h"

#define W 256
#define H 192

typedef struct Scene {
    const ParkeModel *m;
    ParkePicture key, open, crop, a, b;
    ParkePose pose;
    int32_t au[PARKE_MAX_UNITS], au_open[PARKE_MAX_UNITS];
    int nau, au25, au26;
    int rect[4];                 /* x, y, w, h of the patch */
    ParkeRenderer *r;
} Scene;

/* The rectangle around the open mouth's landmarks, 4 px of margin, even corner. */
static void mouth_rect(const float lm[68][2], int rect[4])
{
    float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
    for (int i = 48; i < 68; i++) {
        x0 = lm[i][0] < x0 ? lm[i][0] : x0;
        x1 = lm[i][0] > x1 ? lm[i][0] : x1;
        y0 = lm[i][1] < y0 ? lm[i][1] : y0;
        y1 = lm[i][1] > y1 ? lm[i][1] : y1;
    }
    rect[0] = ((int)x0 - 4) & ~1;
    rect[1] = ((int)y0 - 4) & ~1;
    rect[2] = (int)x1 + 5 - rect[0];
    rect[3] = (int)y1 + 5 - rect[1];
    rect[2] = rect[2] < 16 ? 16 : rect[2];
    rect[3] = rect[3] < 16 ? 16 : rect[3];
}

static void cut(const ParkePicture *pic, const int rect[4], ParkePicture *crop)
{
    assert_int_equal(parke_picture_alloc(crop, rect[2], rect[3]), 0);
    for (int p = 0; p < 3; p++) {
        int w = p ? (rect[2] + 1) / 2 : rect[2], h = p ? (rect[3] + 1) / 2 : rect[3];
        int x0 = p ? rect[0] / 2 : rect[0], y0 = p ? rect[1] / 2 : rect[1];
        for (int y = 0; y < h; y++)
            memcpy(crop->data[p] + y * crop->stride[p], pic->data[p] + (y0 + y) * pic->stride[p] + x0,
                   (size_t)w);
    }
}

static void make_scene(Scene *s)
{
    memset(s, 0, sizeof(*s));
    s->m = parke_model_builtin();
    assert_non_null(s->m);
    float lm[68][2];
    testface_keyframe(s->m, W, H, &s->key, lm, &s->pose, s->au, &s->nau);
    s->au25 = parke_model_find_unit(s->m, "AU25");
    s->au26 = parke_model_find_unit(s->m, "AU26");
    assert_true(s->au25 >= 0 && s->au26 >= 0);
    memcpy(s->au_open, s->au, sizeof(s->au));
    s->au_open[s->au25] = 4096;
    s->au_open[s->au26] = 4096;
    /* the same face with the mouth open, drawn at the pose of the keyframe */
    int32_t draw_au[PARKE_MAX_UNITS] = { 0 };
    draw_au[s->au25] = draw_au[s->au26] = 4096;
    assert_int_equal(parke_testface_draw_au(s->m, W, H, NULL, draw_au, s->nau, &s->open, lm), 0);
    mouth_rect(lm, s->rect);
    cut(&s->open, s->rect, &s->crop);
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    assert_int_equal(parke_renderer_create(&rs, &s->r), 0);
    assert_int_equal(parke_renderer_set_keyframe(s->r, s->m, &s->key, &s->pose, s->au, s->nau, 0), 0);
    assert_int_equal(parke_picture_alloc(&s->a, W, H), 0);
    assert_int_equal(parke_picture_alloc(&s->b, W, H), 0);
}

static void free_scene(Scene *s)
{
    parke_renderer_free(&s->r);
    parke_picture_free(&s->key);
    parke_picture_free(&s->open);
    parke_picture_free(&s->crop);
    parke_picture_free(&s->a);
    parke_picture_free(&s->b);
}

static void set_patch(Scene *s)
{
    assert_int_equal(parke_renderer_set_patch(s->r, &s->crop, s->rect[0], s->rect[1], &s->pose,
                                              s->au_open, s->nau), 0);
}

static int same_picture(const ParkePicture *a, const ParkePicture *b)
{
    for (int p = 0; p < 3; p++) {
        int w = p ? (a->w + 1) / 2 : a->w, h = p ? (a->h + 1) / 2 : a->h;
        for (int y = 0; y < h; y++)
            if (memcmp(a->data[p] + y * a->stride[p], b->data[p] + y * b->stride[p], (size_t)w))
                return 0;
    }
    return 1;
}

static void test_open_mouth_from_patch(void **state)
{
    (void)state;
    Scene s;
    make_scene(&s);
    assert_int_equal(parke_renderer_draw(s.r, &s.pose, s.au_open, s.nau, &s.a), 0);
    set_patch(&s);
    assert_int_equal(parke_renderer_draw(s.r, &s.pose, s.au_open, s.nau, &s.b), 0);
    long sad_a = 0, sad_b = 0, changed = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int va = s.a.data[0][y * s.a.stride[0] + x], vb = s.b.data[0][y * s.b.stride[0] + x];
            int vo = s.open.data[0][y * s.open.stride[0] + x];
            int inside = x >= s.rect[0] && x < s.rect[0] + s.rect[2] && y >= s.rect[1] &&
                         y < s.rect[1] + s.rect[3];
            if (va != vb) {
                changed++;
                assert_true(inside);
            }
            if (inside) {
                sad_a += abs(va - vo);
                sad_b += abs(vb - vo);
            }
        }
    print_message("patch %dx%d+%d+%d: %ld pixels changed, SAD to the open mouth %ld -> %ld\n",
                  s.rect[2], s.rect[3], s.rect[0], s.rect[1], changed, sad_a, sad_b);
    assert_true(changed > 50);
    /* the teeth, cavity and open lips are the patch's; what is left is the
     * chin and cheeks, which still stretch the keyframe (measured 49500 -> 26627) */
    assert_true(sad_b * 3 < sad_a * 2);
    /* the encoder's luma box draw agrees with the full draw */
    ParkePicture box;
    assert_int_equal(parke_picture_alloc(&box, W, H), 0);
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    rs.draw_warp = 0;
    ParkeRenderer *nw;
    assert_int_equal(parke_renderer_create(&rs, &nw), 0);
    assert_int_equal(parke_renderer_set_keyframe(nw, s.m, &s.key, &s.pose, s.au, s.nau, 0), 0);
    assert_int_equal(parke_renderer_set_patch(nw, &s.crop, s.rect[0], s.rect[1], &s.pose,
                                              s.au_open, s.nau), 0);
    assert_int_equal(parke_renderer_draw(nw, &s.pose, s.au_open, s.nau, &s.a), 0);
    int b4[4] = { s.rect[0], s.rect[1], s.rect[0] + s.rect[2], s.rect[1] + s.rect[3] };
    assert_int_equal(parke_renderer_draw_luma_box(nw, &s.pose, s.au_open, s.nau, b4, &box), 0);
    for (int y = b4[1]; y < b4[3]; y++)
        assert_memory_equal(box.data[0] + y * box.stride[0] + b4[0],
                            s.a.data[0] + y * s.a.stride[0] + b4[0], (size_t)(b4[2] - b4[0]));
    parke_renderer_free(&nw);
    parke_picture_free(&box);
    free_scene(&s);
}

/* The patch is used when the mouth units are nearer the patch's than the
 * keyframe's (L1 over the units that move a mouth corner); a tie keeps the
 * keyframe. */
/* AU25 and AU26 moved from the keyframe's towards the patch's by t in all
 * (L1, Q12): distance t from the keyframe, D - t from the patch. */
static void towards_patch(const Scene *s, int32_t t, int32_t *au)
{
    memcpy(au, s->au, sizeof(s->au));
    int32_t d25 = s->au_open[s->au25] - s->au[s->au25];
    int32_t t25 = t < d25 ? t : d25;
    au[s->au25] += t25;
    au[s->au26] += t - t25;
}

static void draw_both(Scene *s, const int32_t *au)
{
    set_patch(s);
    assert_int_equal(parke_renderer_draw(s->r, &s->pose, au, s->nau, &s->b), 0);
    assert_int_equal(parke_renderer_clear_patch(s->r), 0);
    assert_int_equal(parke_renderer_draw(s->r, &s->pose, au, s->nau, &s->a), 0);
}

/* The patch is used when the mouth units are nearer the patch's than the
 * keyframe's (L1 over the units that move a mouth corner); a tie keeps the
 * keyframe. */
static void test_selection_by_mouth_distance(void **state)
{
    (void)state;
    Scene s;
    make_scene(&s);
    int32_t au[PARKE_MAX_UNITS];
    int32_t d = s.au_open[s.au25] - s.au[s.au25] + s.au_open[s.au26] - s.au[s.au26];
    assert_true(d > 4096);
    towards_patch(&s, d / 2 + 1, au);        /* nearer the patch */
    draw_both(&s, au);
    assert_false(same_picture(&s.a, &s.b));
    towards_patch(&s, (d - 1) / 2, au);      /* nearer the keyframe */
    draw_both(&s, au);
    assert_true(same_picture(&s.a, &s.b));
    if (d % 2 == 0) {
        towards_patch(&s, d / 2, au);        /* a tie */
        draw_both(&s, au);
        assert_true(same_picture(&s.a, &s.b));
    }
    free_scene(&s);
}

static void test_keyframe_drops_patch(void **state)
{
    (void)state;
    Scene s;
    make_scene(&s);
    assert_int_equal(parke_renderer_draw(s.r, &s.pose, s.au_open, s.nau, &s.a), 0);
    set_patch(&s);
    assert_int_equal(parke_renderer_set_keyframe(s.r, s.m, &s.key, &s.pose, s.au, s.nau, 0), 0);
    assert_int_equal(parke_renderer_draw(s.r, &s.pose, s.au_open, s.nau, &s.b), 0);
    assert_true(same_picture(&s.a, &s.b));
    free_scene(&s);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    Scene s;
    make_scene(&s);
    ParkeRenderer *fresh;
    assert_int_equal(parke_renderer_create(NULL, &fresh), 0);
    assert_int_equal(parke_renderer_set_patch(fresh, &s.crop, s.rect[0], s.rect[1], &s.pose,
                                              s.au_open, s.nau), PARKE_ERR(EINVAL));
    parke_renderer_free(&fresh);
    assert_int_equal(parke_renderer_set_patch(s.r, &s.crop, s.rect[0] + 1, s.rect[1], &s.pose,
                                              s.au_open, s.nau), PARKE_ERR(EINVAL));
    assert_int_equal(parke_renderer_set_patch(s.r, &s.crop, W - s.rect[2] + 2, s.rect[1], &s.pose,
                                              s.au_open, s.nau), PARKE_ERR(EINVAL));
    assert_int_equal(parke_renderer_set_patch(s.r, NULL, 0, 0, &s.pose, s.au_open, s.nau),
                     PARKE_ERR(EINVAL));
    ParkePose bad = s.pose;
    bad.scale = 0;
    assert_int_equal(parke_renderer_set_patch(s.r, &s.crop, s.rect[0], s.rect[1], &bad, s.au_open,
                                              s.nau), PARKE_ERR(EINVAL));
    free_scene(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_open_mouth_from_patch),
        cmocka_unit_test(test_selection_by_mouth_distance),
        cmocka_unit_test(test_keyframe_drops_patch),
        cmocka_unit_test(test_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
