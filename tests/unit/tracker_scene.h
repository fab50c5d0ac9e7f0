/*
 * The trackers' tests' scene (neck, knots): a keyframe of a smooth texture
 * over the whole picture, in which every shift of the body shows, and a
 * body-mode renderer keyed to it at a frontal pose.  Header-only.
 */
#ifndef PARKE_TRACKER_SCENE_H
#define PARKE_TRACKER_SCENE_H

#include <math.h>
#include <stdint.h>

#include "model.h"
#include "render.h"

static void smooth_texture(ParkePicture *p)
{
    for (int y = 0; y < p->h; y++)
        for (int x = 0; x < p->w; x++)
            p->data[0][y * p->stride[0] + x] =
                (uint8_t)lrint(128 + 50 * sin(x * 0.13) * cos(y * 0.09) + 30 * sin((x + 2 * y) * 0.04));
    for (int pl = 1; pl < 3; pl++)
        for (int y = 0; y < (p->h + 1) / 2; y++)
            for (int x = 0; x < (p->w + 1) / 2; x++)
                p->data[pl][y * p->stride[pl] + x] = (uint8_t)(128 + (x + y) % 16);
}

/* key and cur allocated w x h, key textured, *r a body-mode renderer keyed to
 * key at *kp (frontal, 0.61 px/mm); each step asserted. */
static void tracker_scene(int w, int h, ParkePicture *key, ParkePicture *cur, ParkePose *kp,
                          ParkeRenderer **r)
{
    assert_int_equal(parke_picture_alloc(key, w, h), 0);
    assert_int_equal(parke_picture_alloc(cur, w, h), 0);
    smooth_texture(key);
    *kp = (ParkePose){ 0, 0, 0, 180 << 16, 110 << 16, 40000 };
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    rs.body = 1;
    assert_int_equal(parke_renderer_create(&rs, r), 0);
    assert_int_equal(parke_renderer_set_keyframe(*r, parke_model_builtin(), key, kp, NULL, 0, 0), 0);
}

#endif
