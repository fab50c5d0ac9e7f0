/*
 * Face tracker: follows a real clip with one detection, reports no face on
 * empty frames, loses the track when the face goes away, and rejects bad
 * arguments.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "face_models.h"
#include "face_tracker.h"
#include "media.h"
#include "face_test_util.h"

static ParkeCascade *cascade;
static ParkeShapePredictor *model;

static int setup(void **state)
{
    char err[512];
    if (parke_face_cascade_open(&cascade, NULL, 0, err, sizeof(err)) ||
        parke_face_landmarks_open(&model, NULL, err, sizeof(err)))
        print_message("models unavailable: %s\n", err);
    return 0;
}

static int teardown(void **state)
{
    parke_cascade_free(&cascade);
    parke_shape_predictor_free(&model);
    return 0;
}

static void need_models(void)
{
    if (!cascade || !model) {
        print_message("skipped: install the Debian packages opencv-data and libdlib-data\n");
        skip();
    }
}

static void test_tracks_grid_clip(void **state)
{
    char path[1200], err[512];
    need_models();
    const char *data = shared_data();
    if (!data) {
        print_message("skipped: ../shared/data not found (PARKE_SHARED_DATA)\n");
        skip();
    }
    snprintf(path, sizeof(path), "%s/video/grid_bbaf2n.mpg", data);
    ParkeMediaIn *m;
    assert_int_equal(parke_media_open(&m, path, NULL, err, sizeof(err)), 0);
    ParkeFaceTracker *t;
    assert_int_equal(parke_face_tracker_new(&t, cascade, model, NULL), 0);
    const ParkePicture *pic;
    ParkeFaceResult r;
    uint8_t *g = NULL;
    int frames = 0, found = 0, detections = 0;
    float first_w = 0;
    while (frames < 40 && parke_media_read(m, &pic, err, sizeof(err)) == 0) {
        if (!g)
            g = malloc((size_t)pic->w * pic->h);
        assert_non_null(g);
        parke_face_grey_from_luma(pic->data[0], pic->stride[0], pic->w, pic->h, g, pic->w);
        assert_int_equal(parke_face_tracker_process(t, g, pic->w, pic->h, pic->w, &r), 0);
        found += r.found;
        detections += r.detected;
        if (frames == 0)
            first_w = r.fit_box[2] - r.fit_box[0];
        assert_true(r.faces == 1);
        /* the speaker hardly moves: the box stays put */
        assert_true(fabsf((r.fit_box[2] - r.fit_box[0]) - first_w) < 0.15f * first_w);
        frames++;
    }
    assert_int_equal(frames, 40);
    assert_int_equal(found, 40);
    assert_int_equal(detections, 1);
    free(g);
    parke_face_tracker_free(&t);
    parke_media_close(&m);
}

/* The reference photo franck_t30.pgm (grey, malloc'd), with the models; the
 * test skips without ../shared. */
static uint8_t *reference_face(int *w, int *h)
{
    char dir[1024], path[1200];
    need_models();
    if (!reference_dir(dir, sizeof(dir))) {
        print_message("skipped: ../shared/formats/reference not found\n");
        skip();
    }
    snprintf(path, sizeof(path), "%s/franck_t30.pgm", dir);
    uint8_t *face = read_pgm(path, w, h);
    assert_non_null(face);
    return face;
}

/* A face (the reference photo) that then disappears: found, then lost, then none. */
static void test_loss_when_face_goes(void **state)
{
    int w, h;
    uint8_t *face = reference_face(&w, &h);
    uint8_t *flat = malloc((size_t)w * h);
    assert_non_null(flat);
    for (int i = 0; i < w * h; i++)
        flat[i] = (uint8_t)(100 + (i % w) / 8);
    ParkeFaceTracker *t;
    ParkeFaceResult r;
    assert_int_equal(parke_face_tracker_new(&t, cascade, model, NULL), 0);
    for (int k = 0; k < 5; k++) {
        assert_int_equal(parke_face_tracker_process(t, face, w, h, w, &r), 0);
        assert_true(r.found);
        assert_int_equal(r.detected, k == 0);
        assert_true(r.follow < 0.5f);
    }
    int lost_at = -1, searches = 0;
    for (int k = 0; k < 10; k++) {
        assert_int_equal(parke_face_tracker_process(t, flat, w, h, w, &r), 0);
        if (r.lost && lost_at < 0)
            lost_at = k;
        if (lost_at >= 0)
            assert_false(r.found);
        searches += r.detected;
    }
    print_message("lost %d frames after the face went; %d searches\n", lost_at + 1, searches);
    assert_true(lost_at >= 0 && lost_at < 5);
    /* without a face the detector runs on every 2nd frame (search_interval 2) */
    assert_true(searches >= (10 - lost_at) / 2 && searches <= (10 - lost_at + 1) / 2 + 1);
    int found_after = -1;
    for (int k = 0; k < 2 && found_after < 0; k++) {
        assert_int_equal(parke_face_tracker_process(t, face, w, h, w, &r), 0);
        if (r.found && r.detected)
            found_after = k;
    }
    assert_true(found_after >= 0);
    free(face);
    free(flat);
    parke_face_tracker_free(&t);
}

/* Frames of the reference face, then flat frames; the flat frame on which
 * the track was lost (-1 none).  follows[] gets the face frames' follow. */
static int lost_after_face(uint8_t *face, uint8_t *flat, int w, int h,
                           const ParkeFaceTrackerSettings *s, float follows[6])
{
    ParkeFaceTracker *t;
    ParkeFaceResult r;
    assert_int_equal(parke_face_tracker_new(&t, cascade, model, s), 0);
    for (int k = 0; k < 6; k++) {
        assert_int_equal(parke_face_tracker_process(t, face, w, h, w, &r), 0);
        assert_true(r.found);
        follows[k] = r.follow;
    }
    int lost_at = -1;
    for (int k = 0; k < 10 && lost_at < 0; k++) {
        assert_int_equal(parke_face_tracker_process(t, flat, w, h, w, &r), 0);
        lost_at = r.lost ? k : -1;
    }
    parke_face_tracker_free(&t);
    return lost_at;
}

/* follow_skip: a confident track measures `follow` on every 2nd frame only
 * (the frames between repeat the last value) and still sees the face go at
 * most one frame later than measuring on every frame. */
static void test_follow_every_second_frame(void **state)
{
    int w, h;
    uint8_t *face = reference_face(&w, &h), *flat = malloc((size_t)w * h);
    assert_non_null(flat);
    for (int i = 0; i < w * h; i++)
        flat[i] = (uint8_t)(100 + (i % w) / 8);
    ParkeFaceTrackerSettings s;
    parke_face_tracker_default_settings(&s);
    float f_skip[6], f_every[6];
    int lost_skip = lost_after_face(face, flat, w, h, &s, f_skip);
    s.follow_skip = 0;
    int lost_every = lost_after_face(face, flat, w, h, &s, f_every);
    print_message("lost on flat frame %d (every frame: %d)\n", lost_skip, lost_every);
    assert_true(lost_every >= 0 && lost_skip >= 0 && lost_skip <= lost_every + 1);
    int repeats_skip = 0, repeats_every = 0;
    for (int k = 2; k < 6; k++) {   /* frame 0 detects; tracking from frame 1 on */
        repeats_skip += f_skip[k] == f_skip[k - 1];
        repeats_every += f_every[k] == f_every[k - 1];
    }
    assert_int_equal(repeats_skip, 2);
    assert_int_equal(repeats_every, 0);
    free(face);
    free(flat);
}

/* After a loss most searches look only for faces near the lost one's size
 * (search_scale); a face half that size is found on the next full search
 * (every search_full-th), the lost size on the first search after the loss. */
static void test_search_after_loss(void **state)
{
    int w, h;
    uint8_t *face = reference_face(&w, &h), *flat = malloc((size_t)w * h),
            *small = malloc((size_t)w * h);
    assert_non_null(flat);
    assert_non_null(small);
    for (int i = 0; i < w * h; i++)
        flat[i] = (uint8_t)(100 + (i % w) / 8);
    /* the photo at half size (2x2 means) in the flat frame's top-left quarter */
    memcpy(small, flat, (size_t)w * h);
    for (int y = 0; y < h / 2; y++)
        for (int x = 0; x < w / 2; x++) {
            const uint8_t *p = face + 2 * y * w + 2 * x;
            small[y * w + x] = (uint8_t)((p[0] + p[1] + p[w] + p[w + 1] + 2) / 4);
        }
    for (int scale = 0; scale < 2; scale++) {
        ParkeFaceTrackerSettings s;
        parke_face_tracker_default_settings(&s);
        if (!scale)
            s.search_scale = 0;
        ParkeFaceTracker *t;
        ParkeFaceResult r;
        assert_int_equal(parke_face_tracker_new(&t, cascade, model, &s), 0);
        for (int k = 0; k < 3; k++)
            assert_int_equal(parke_face_tracker_process(t, face, w, h, w, &r), 0);
        assert_true(r.found);
        int lost = 0;
        for (int k = 0; k < 10 && !lost; k++) {
            assert_int_equal(parke_face_tracker_process(t, flat, w, h, w, &r), 0);
            lost = r.lost;
        }
        assert_true(lost && r.detected && !r.found); /* search 0 (full) on the loss frame */
        int searches = 0;
        for (int k = 0; k < 20 && !r.found; k++) {
            assert_int_equal(parke_face_tracker_process(t, small, w, h, w, &r), 0);
            searches += r.detected;
        }
        print_message("search_scale %g: the half-size face on search %d after the loss\n",
                      s.search_scale, searches);
        assert_true(r.found);
        assert_int_equal(searches, scale ? s.search_full : 1);
        /* the face at its own size again: lost on flat frames, found on search 0 */
        for (int k = 0; k < 10 && !r.lost; k++)
            assert_int_equal(parke_face_tracker_process(t, flat, w, h, w, &r), 0);
        assert_true(r.lost);
        for (int k = 0; k < 2 && !r.found; k++)
            assert_int_equal(parke_face_tracker_process(t, face, w, h, w, &r), 0);
        assert_true(r.found);
        parke_face_tracker_free(&t);
    }
    free(face);
    free(flat);
    free(small);
}

static void test_tiny_frames_and_arguments(void **state)
{
    need_models();
    ParkeFaceTracker *t;
    ParkeFaceResult r;
    ParkeFaceTrackerSettings s;
    uint8_t px[4] = { 1, 2, 3, 4 };
    parke_face_tracker_default_settings(&s);
    assert_int_equal(parke_face_tracker_new(&t, cascade, model, &s), 0);
    assert_int_equal(parke_face_tracker_process(t, px, 1, 1, 1, &r), 0);
    assert_false(r.found);
    assert_int_equal(parke_face_tracker_process(t, px, 2, 2, 2, &r), 0);
    assert_false(r.found);
    assert_int_equal(parke_face_tracker_process(t, px, 0, 0, 0, &r), PARKE_ERR(EINVAL));
    assert_int_equal(parke_face_tracker_process(t, NULL, 1, 1, 1, &r), PARKE_ERR(EINVAL));
    parke_face_tracker_free(&t);
    s.loss_drift = 0.01f; /* below rebox_drift */
    assert_int_equal(parke_face_tracker_new(&t, cascade, model, &s), PARKE_ERR(EINVAL));
    assert_int_equal(parke_face_tracker_new(&t, NULL, model, NULL), PARKE_ERR(EINVAL));
}

static void test_grey_from_luma(void **state)
{
    uint8_t y[4] = { 0, 16, 126, 235 }, g[4];
    parke_face_grey_from_luma(y, 4, 4, 1, g, 4);
    assert_int_equal(g[0], 0);
    assert_int_equal(g[1], 0);
    assert_int_equal(g[2], 128);
    assert_int_equal(g[3], 255);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tracks_grid_clip),
        cmocka_unit_test(test_loss_when_face_goes),
        cmocka_unit_test(test_follow_every_second_frame),
        cmocka_unit_test(test_search_after_loss),
        cmocka_unit_test(test_tiny_frames_and_arguments),
        cmocka_unit_test(test_grey_from_luma),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
