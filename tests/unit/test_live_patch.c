/*
 * The live encoder's choice of a texture patch (encoder/live_patch.h): no
 * patch for a mouth that never opens beyond the keyframe's in ten windows,
 * the first opening after the window at once; the widest open,
 * least turned frame of the window otherwise, due at the window's end; a
 * frame open and frontal enough is due at once; once per keyframe, again
 * after a restart; none at all with bytes = 0.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "live_patch.h"
#include "project.h"

typedef struct Clip {
    const ParkeModel *m;
    ParkePicture pic;
    ParkePose key;
    int32_t key_au[PARKE_MAX_UNITS];
    int u25, u26;
} Clip;

static void make_clip(Clip *c)
{
    memset(c, 0, sizeof(*c));
    c->m = parke_model_builtin();
    assert_non_null(c->m);
    assert_int_equal(parke_picture_alloc(&c->pic, 64, 64), 0);
    c->key = (ParkePose){ .tx = 32 << 16, .ty = 32 << 16, .scale = 1 << 15 };
    c->u25 = parke_model_find_unit(c->m, "AU25");
    c->u26 = parke_model_find_unit(c->m, "AU26");
    assert_true(c->u25 >= 0 && c->u26 >= 0);
}

/* Offer one frame with AU26 = open (Q12) and yaw = turn (Q16 turns). */
static int offer(ParkeLivePatch *p, Clip *c, int64_t index, int32_t open, int32_t turn)
{
    ParkePose pose = c->key;
    pose.yaw = turn;
    int32_t au[PARKE_MAX_UNITS] = { 0 };
    au[c->u26] = open;
    return parke_live_patch_offer(p, c->m, index, &c->pic, &pose, au, &c->key, c->key_au);
}

static void test_choice(void **state)
{
    (void)state;
    Clip c;
    make_clip(&c);
    ParkeLivePatch p;
    parke_live_patch_init(&p, 500, 15);          /* a window of 15 frames (1 s) */
    assert_int_equal(p.window, 15);
    for (int i = 0; i < 20; i++)                 /* not open enough */
        assert_int_equal(offer(&p, &c, i, 500, 0), 0);
    assert_int_equal(offer(&p, &c, 20, 1000, 0), 1);   /* after the window: at once */
    assert_int_equal(p.index, 20);
    parke_live_patch_restart(&p);
    for (int i = 0; i < 150; i++)                /* ten windows without an opening */
        assert_int_equal(offer(&p, &c, i, 500, 0), 0);
    assert_int_equal(offer(&p, &c, 150, 4096, 0), 0);  /* given up */
    parke_live_patch_restart(&p);                /* a new keyframe */
    assert_int_equal(offer(&p, &c, 20, 1000, 0), 0);
    assert_int_equal(offer(&p, &c, 21, 2000, 2000), 0);  /* wider, but turned 11 degrees */
    assert_int_equal(offer(&p, &c, 22, 1500, 100), 0);
    for (int i = 23; i < 34; i++)
        assert_int_equal(offer(&p, &c, i, 0, 0), 0);
    assert_int_equal(offer(&p, &c, 34, 0, 0), 1);      /* due at the window's end */
    assert_int_equal(p.index, 22);
    assert_int_equal(p.au[c.u26], 1500);
    assert_int_equal(offer(&p, &c, 35, 4096, 0), 0);   /* once per keyframe */
    parke_live_patch_free(&p);
    parke_picture_free(&c.pic);
}

static void test_due_at_once(void **state)
{
    (void)state;
    Clip c;
    make_clip(&c);
    ParkeLivePatch p;
    parke_live_patch_init(&p, 500, 25);
    assert_int_equal(offer(&p, &c, 0, 1500, 0), 0);
    assert_int_equal(offer(&p, &c, 1, 3000, 1500), 0);   /* open, but turned 8 degrees */
    assert_int_equal(offer(&p, &c, 2, 2500, 300), 1);    /* open and frontal: now */
    assert_int_equal(p.index, 2);
    parke_live_patch_free(&p);
    parke_live_patch_init(&p, 0, 25);                    /* --no-patch */
    for (int i = 0; i < 60; i++)
        assert_int_equal(offer(&p, &c, i, 4096, 0), 0);
    parke_live_patch_free(&p);
    parke_picture_free(&c.pic);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_choice),
        cmocka_unit_test(test_due_at_once),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
