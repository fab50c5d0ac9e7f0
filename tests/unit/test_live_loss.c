/*
 * Loss and recovery (encoder/live.h): a clip made in the test from GRID
 * frames with blank frames between them reports face lost on the blank
 * stretch and found when the face returns; the same person keeps the
 * keyframe, another speaker after the gap gets a new one (identity check);
 * frames before the first face come out without a keyframe.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "live.h"
#include "media.h"
#include "picture_io.h"
#include "live_test_util.h"

/* Append frames [from, to) of a clip to the y4m writer. */
static void copy_frames(ParkeY4mWriter *y, const char *clip, int from, int to)
{
    char err[512];
    ParkeMediaIn *m;
    assert_int_equal(parke_media_open(&m, clip, NULL, err, sizeof(err)), 0);
    const ParkePicture *pic;
    for (int i = 0; i < to && parke_media_read(m, &pic, err, sizeof(err)) == 0; i++)
        if (i >= from)
            assert_int_equal(parke_y4m_write(y, pic), 0);
    parke_media_close(&m);
}

static void blank_frames(ParkeY4mWriter *y, int n)
{
    ParkePicture p;
    assert_int_equal(parke_picture_alloc(&p, 360, 288), 0);
    memset(p.data[0], 60, (size_t)p.stride[0] * p.h);
    memset(p.data[1], 128, (size_t)p.stride[1] * ((p.h + 1) / 2));
    memset(p.data[2], 128, (size_t)p.stride[2] * ((p.h + 1) / 2));
    for (int i = 0; i < n; i++)
        assert_int_equal(parke_y4m_write(y, &p), 0);
    parke_picture_free(&p);
}

typedef struct Events {
    int frames, faces, lost_at, found_at, keyframes, second_key_at, second_reason;
    int flags[128];
} Events;

static void run(const char *path, Events *ev)
{
    char err[512];
    ParkeLiveSettings ls;
    parke_live_default_settings(&ls);
    ls.refine_every = 0;
    ParkeLive *lv;
    assert_int_equal(parke_live_open(&lv, path, NULL, &ls, err, sizeof(err)), 0);
    memset(ev, 0, sizeof(*ev));
    ev->lost_at = ev->found_at = ev->second_key_at = -1;
    ParkeLiveFrame f;
    while (parke_live_next(lv, &f, err, sizeof(err)) == 0 && ev->frames < 128) {
        assert_int_equal(f.index, ev->frames);
        ev->flags[ev->frames] = (int)f.flags;
        ev->faces += !!(f.flags & PARKE_LIVE_FACE);
        if ((f.flags & PARKE_LIVE_LOST) && ev->lost_at < 0)
            ev->lost_at = ev->frames;
        if ((f.flags & PARKE_LIVE_FOUND) && ev->found_at < 0)
            ev->found_at = ev->frames;
        if (f.flags & PARKE_LIVE_KEYFRAME) {
            if (++ev->keyframes == 2) {
                ev->second_key_at = ev->frames;
                ev->second_reason = parke_live_keyframe(lv)->reason;
            }
        }
        if (!parke_live_keyframe(lv))
            assert_false(f.flags & PARKE_LIVE_FACE);
        ev->frames++;
    }
    parke_live_close(&lv);
}

/* blank x lead, clip a frames 0..30, blank x 20, clip b frames 30..60 */
static void make_clip(const char *out, const char *a, const char *b, int lead)
{
    char err[512];
    ParkeY4mWriter *y;
    assert_int_equal(parke_y4m_open(&y, out, 360, 288, 25, 1, err, sizeof(err)), 0);
    blank_frames(y, lead);
    copy_frames(y, a, 0, 30);
    blank_frames(y, 20);
    copy_frames(y, b, 30, 60);
    assert_int_equal(parke_y4m_close(&y, 1), 0);
}

static void test_lost_and_found_same_person(void **state)
{
    (void)state;
    char a[1200], tmp[256];
    need_clip(a, sizeof(a), "video/grid_bbaf2n.mpg");
    need_face_models();
    snprintf(tmp, sizeof(tmp), "/tmp/parke_test_live_loss_%d.y4m", (int)getpid());
    make_clip(tmp, a, a, 5);
    Events ev;
    run(tmp, &ev);
    remove(tmp);
    print_message("%d frames, %d with a face, lost at %d, found at %d, %d keyframes\n",
                  ev.frames, ev.faces, ev.lost_at, ev.found_at, ev.keyframes);
    assert_int_equal(ev.frames, 85);
    /* before the face: nothing; the detector runs every 2nd frame without a face */
    int first = ev.flags[5] ? 5 : 6;
    for (int i = 0; i < first; i++)
        assert_int_equal(ev.flags[i], 0);
    assert_true(ev.flags[first] & PARKE_LIVE_KEYFRAME);
    assert_true(ev.lost_at >= 35 && ev.lost_at <= 37);
    assert_true(ev.found_at >= 55 && ev.found_at <= 58);
    for (int i = ev.lost_at; i < 55; i++)
        assert_false(ev.flags[i] & PARKE_LIVE_FACE);
    assert_int_equal(ev.keyframes, 1);
    assert_true(ev.faces >= 55);
}

static void test_other_person_new_keyframe(void **state)
{
    (void)state;
    char a[1200], b[1200], tmp[256];
    need_clip(a, sizeof(a), "video/grid_bbaf2n.mpg");
    need_clip(b, sizeof(b), "video/grid_sbwe5n.mpg");
    need_face_models();
    snprintf(tmp, sizeof(tmp), "/tmp/parke_test_live_other_%d.y4m", (int)getpid());
    make_clip(tmp, a, b, 0);
    Events ev;
    run(tmp, &ev);
    remove(tmp);
    print_message("%d frames, lost at %d, found at %d, %d keyframes, second at %d (reason %d)\n",
                  ev.frames, ev.lost_at, ev.found_at, ev.keyframes, ev.second_key_at,
                  ev.second_reason);
    assert_int_equal(ev.frames, 80);
    assert_true(ev.lost_at >= 30 && ev.lost_at <= 32);
    assert_int_equal(ev.keyframes, 2);
    assert_true(ev.second_key_at >= 50 && ev.second_key_at <= 53);
    assert_int_equal(ev.second_reason, PARKE_LIVE_KEY_IDENTITY);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lost_and_found_same_person),
        cmocka_unit_test(test_other_person_new_keyframe),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
