/*
 * Cascade detector: agreement with the reference detections, edge-case
 * images, argument checks, groupRectangles, and malformed XML files.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "cascade.h"
#include "face_test_util.h"

static ParkeCascade *load_or_skip(const char *path)
{
    char err[512];
    ParkeCascade *c = NULL;
    if (!file_exists(path)) {
        print_message("skipped: %s missing (install the Debian package opencv-data)\n", path);
        skip();
    }
    int ret = parke_cascade_load(&c, path, err, sizeof(err));
    if (ret)
        fail_msg("%s", err);
    return c;
}

/* (a) the same detections as reference.json (IoU >= 0.9, same count). */
static void test_reference_detections(void **state)
{
    char dir[1024], path[1200];
    RefCase cases[REF_MAX_CASES];
    if (!reference_dir(dir, sizeof(dir))) {
        print_message("skipped: ../shared/formats/reference not found\n");
        skip();
    }
    int n = read_reference(dir, cases, REF_MAX_CASES);
    assert_true(n >= 4);
    ParkeCascade *c = load_or_skip(PARKE_CASCADE_LBP_PATH);
    for (int i = 0; i < n; i++) {
        int w, h, count;
        ParkeRect r[16];
        snprintf(path, sizeof(path), "%s/%.63s", dir, cases[i].image);
        uint8_t *g = read_pgm(path, &w, &h);
        assert_non_null(g);
        assert_int_equal(w, cases[i].w);
        assert_int_equal(parke_cascade_detect(c, g, w, h, w, NULL, r, 16, &count), 0);
        assert_int_equal(count, cases[i].ndet);
        for (int k = 0; k < cases[i].ndet; k++) {
            const int *d = cases[i].det[k];
            double best = 0;
            for (int j = 0; j < count; j++) {
                double v = rect_iou(r[j].x, r[j].y, r[j].w, r[j].h, d[0], d[1], d[2], d[3]);
                best = v > best ? v : best;
            }
            if (best < 0.9)
                fail_msg("%s: reference face %d %d %d %d: best IoU %.3f", cases[i].image, d[0],
                         d[1], d[2], d[3], best);
        }
        free(g);
    }
    parke_cascade_free(&c);
}

/* Haar finds the same faces (its boxes are larger: compare centres). */
static void test_haar_finds_reference_faces(void **state)
{
    char dir[1024], path[1200];
    RefCase cases[REF_MAX_CASES];
    if (!reference_dir(dir, sizeof(dir))) {
        print_message("skipped: ../shared/formats/reference not found\n");
        skip();
    }
    int n = read_reference(dir, cases, REF_MAX_CASES);
    ParkeCascade *c = load_or_skip(PARKE_CASCADE_HAAR_PATH);
    for (int i = 0; i < n; i++) {
        int w, h, count;
        ParkeRect r[4];
        snprintf(path, sizeof(path), "%s/%.63s", dir, cases[i].image);
        uint8_t *g = read_pgm(path, &w, &h);
        assert_non_null(g);
        assert_int_equal(parke_cascade_detect(c, g, w, h, w, NULL, r, 4, &count), 0);
        assert_true(count >= 1);
        const int *d = cases[i].det[0];
        double dx = (r[0].x + r[0].w / 2.0) - (d[0] + d[2] / 2.0);
        double dy = (r[0].y + r[0].h / 2.0) - (d[1] + d[3] / 2.0);
        assert_true(hypot(dx, dy) < 0.25 * d[2]);
        free(g);
    }
    parke_cascade_free(&c);
}

/* (d) 0x0, 1x1, smaller than the window, flat and noise images: no face, no error. */
static void test_no_face_images(void **state)
{
    ParkeCascade *c = load_or_skip(PARKE_CASCADE_LBP_PATH);
    ParkeRect r[4];
    int count = -1;
    uint8_t one = 128;
    assert_int_equal(parke_cascade_detect(c, NULL, 0, 0, 0, NULL, r, 4, &count), 0);
    assert_int_equal(count, 0);
    assert_int_equal(parke_cascade_detect(c, &one, 1, 1, 1, NULL, r, 4, &count), 0);
    assert_int_equal(count, 0);
    uint8_t *g = malloc(200 * 160);
    assert_non_null(g);
    memset(g, 90, 200 * 160);
    assert_int_equal(parke_cascade_detect(c, g, 44, 44, 200, NULL, r, 4, &count), 0);
    assert_int_equal(count, 0);
    assert_int_equal(parke_cascade_detect(c, g, 200, 160, 200, NULL, r, 4, &count), 0);
    assert_int_equal(count, 0);
    unsigned seed = 12345;
    for (int i = 0; i < 200 * 160; i++)
        g[i] = (uint8_t)((seed = seed * 1103515245u + 12345u) >> 24);
    assert_int_equal(parke_cascade_detect(c, g, 200, 160, 200, NULL, r, 4, &count), 0);
    assert_int_equal(count, 0);
    free(g);
    parke_cascade_free(&c);
}

static void test_bad_arguments(void **state)
{
    ParkeCascade *c = load_or_skip(PARKE_CASCADE_LBP_PATH);
    uint8_t g[64 * 64] = { 0 };
    ParkeRect r[1];
    int count;
    ParkeDetectSettings s;
    parke_detect_default_settings(&s);
    assert_true(s.scale_factor == 1.1 && s.min_neighbors == 3 && !s.min_size && !s.max_size);
    assert_int_equal(parke_cascade_detect(c, g, 64, 64, 64, &s, r, 1, NULL), PARKE_ERR(EINVAL));
    assert_int_equal(parke_cascade_detect(c, g, 64, 64, 32, &s, r, 1, &count), PARKE_ERR(EINVAL));
    assert_int_equal(parke_cascade_detect(c, NULL, 64, 64, 64, &s, r, 1, &count),
                     PARKE_ERR(EINVAL));
    assert_int_equal(parke_cascade_detect(c, g, -1, 64, 64, &s, r, 1, &count), PARKE_ERR(EINVAL));
    s.scale_factor = 1.0;
    assert_int_equal(parke_cascade_detect(c, g, 64, 64, 64, &s, r, 1, &count), PARKE_ERR(EINVAL));
    parke_cascade_free(&c);
}

static void test_group_rectangles(void **state)
{
    ParkeRect r[16];
    int wts[16];
    /* 4 near-identical rects: one class of 4 (> 3 neighbours), averaged */
    for (int i = 0; i < 4; i++)
        r[i] = (ParkeRect){ 100 + i, 50, 40, 40 };
    /* 3 rects elsewhere: too few */
    for (int i = 4; i < 7; i++)
        r[i] = (ParkeRect){ 300, 300, 50, 50 };
    int n = parke_group_rectangles(r, 7, 3, 0.2, wts);
    assert_int_equal(n, 1);
    assert_int_equal(wts[0], 4);
    assert_int_equal(r[0].x, 102); /* 101.5 rounds to even */
    assert_int_equal(r[0].w, 40);
    /* a weak class inside a strong one is dropped */
    for (int i = 0; i < 10; i++)
        r[i] = (ParkeRect){ 100, 100, 100, 100 };
    for (int i = 10; i < 14; i++)
        r[i] = (ParkeRect){ 130, 130, 40, 40 };
    n = parke_group_rectangles(r, 14, 3, 0.2, wts);
    assert_int_equal(n, 1);
    assert_int_equal(r[0].w, 100);
    assert_int_equal(parke_group_rectangles(r, 0, 3, 0.2, NULL), 0);
}

static const char *tmpdir(void)
{
    const char *t = getenv("TMPDIR");
    return t && *t ? t : "/tmp";
}

static int load_text(const char *text, char *err, size_t errlen)
{
    char path[512];
    snprintf(path, sizeof(path), "%s/parke_test_cascade_%d.xml", tmpdir(), (int)getpid());
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    ParkeCascade *c = NULL;
    err[0] = 0;
    int ret = parke_cascade_load(&c, path, err, errlen);
    unlink(path);
    if (ret == 0)
        parke_cascade_free(&c);
    else
        assert_null(c);
    return ret;
}

#define HEAD "<?xml version=\"1.0\"?><opencv_storage><cascade><stageType>BOOST</stageType>" \
             "<featureType>LBP</featureType><height>24</height><width>24</width>" \
             "<featureParams><maxCatCount>256</maxCatCount></featureParams>"
#define STAGE(nodes) "<stageNum>1</stageNum><stages><_><maxWeakCount>1</maxWeakCount>" \
             "<stageThreshold>-1.0</stageThreshold><weakClassifiers><_><internalNodes>" nodes \
             "</internalNodes><leafValues>-0.5 0.5</leafValues></_></weakClassifiers></_></stages>"
#define FEAT(rect) "<features><_><rect>" rect "</rect></_></features></cascade></opencv_storage>"

/* (c) malformed XML: each gives a clean error with a reason. */
static void test_malformed_xml(void **state)
{
    char err[512];
    static const struct { const char *text; int ret; } cases[] = {
        { HEAD STAGE("0 -1 0 -1 -1 -1 -1 -1 -1 -1 -1") FEAT("0 0 8 8"), 0 },
        { "this is not xml", PARKE_ERR_DATA },
        { HEAD STAGE("0 -1 0 -1 -1 -1 -1 -1 -1 -1 -1") "<features><_><rect>0 0", PARKE_ERR_DATA },
        { HEAD STAGE("0 -1 5 -1 -1 -1 -1 -1 -1 -1 -1") FEAT("0 0 8 8"), PARKE_ERR_DATA },
        { HEAD STAGE("0 -1 0 -1 -1 -1 -1 -1 -1 -1 -1") FEAT("0 0 9 8"), PARKE_ERR_DATA },
        { HEAD STAGE("0 -1 0 -1 -1 -1 -1 -1 -1 -1") FEAT("0 0 8 8"), PARKE_ERR_DATA },
        { HEAD STAGE("0 7 0 -1 -1 -1 -1 -1 -1 -1 -1") FEAT("0 0 8 8"), PARKE_ERR_DATA },
        { HEAD STAGE("0 -9 0 -1 -1 -1 -1 -1 -1 -1 -1") FEAT("0 0 8 8"), PARKE_ERR_DATA },
        { HEAD STAGE("0 -1 0 -1 -1 -1 x -1 -1 -1 -1") FEAT("0 0 8 8"), PARKE_ERR_DATA },
        { HEAD "<stageNum>3</stageNum><stages><_><maxWeakCount>1</maxWeakCount>"
               "<stageThreshold>-1.0</stageThreshold><weakClassifiers><_><internalNodes>"
               "0 -1 0 -1 -1 -1 -1 -1 -1 -1 -1</internalNodes><leafValues>-0.5 0.5"
               "</leafValues></_></weakClassifiers></_></stages>" FEAT("0 0 8 8"),
          PARKE_ERR_DATA },
        { HEAD "<stageNum>99999999</stageNum>" FEAT("0 0 8 8"), PARKE_ERR_DATA },
        { "<?xml version=\"1.0\"?><opencv_storage><haarcascade_frontalface type_id="
          "\"opencv-haar-classifier\"></haarcascade_frontalface></opencv_storage>",
          PARKE_ERR_UNSUPPORTED },
        { "", PARKE_ERR_DATA },
    };
    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        int ret = load_text(cases[i].text, err, sizeof(err));
        if (ret != cases[i].ret)
            fail_msg("case %zu: got %d (%s), want %d", i, ret, err, cases[i].ret);
        if (ret)
            assert_true(strlen(err) > 0 && !strchr(err, '\n'));
    }
    ParkeCascade *c = (ParkeCascade *)1;
    assert_int_equal(parke_cascade_load(&c, "/nonexistent/cascade.xml", err, sizeof(err)),
                     PARKE_ERR(ENOENT));
    assert_null(c);
}

/* Random byte changes of a small valid cascade: loads or fails cleanly, detection runs. */
static void test_random_xml_corruptions(void **state)
{
    static const char good[] = HEAD STAGE("0 -1 0 -1 -1 -1 -1 -1 -1 -1 -1") FEAT("0 0 8 8");
    static const char alphabet[] = "0123456789-. <>/_e";
    char text[sizeof(good)], err[512], path[512];
    unsigned seed = 4242;
    uint8_t img[48 * 48];
    memset(img, 77, sizeof(img));
    snprintf(path, sizeof(path), "%s/parke_test_cascade_fuzz_%d.xml", tmpdir(), (int)getpid());
    print_message("seed %u\n", seed);
    for (int iter = 0; iter < 300; iter++) {
        memcpy(text, good, sizeof(good));
        for (int k = 0; k < 1 + iter % 4; k++) {
            seed = seed * 1103515245u + 12345u;
            size_t at = (seed >> 8) % (sizeof(good) - 1);
            seed = seed * 1103515245u + 12345u;
            text[at] = alphabet[(seed >> 16) % (sizeof(alphabet) - 1)];
        }
        FILE *f = fopen(path, "wb");
        assert_non_null(f);
        fputs(text, f);
        fclose(f);
        ParkeCascade *c = NULL;
        int ret = parke_cascade_load(&c, path, err, sizeof(err));
        if (ret == 0) {
            ParkeRect r[2];
            int n;
            assert_int_equal(parke_cascade_detect(c, img, 48, 48, 48, NULL, r, 2, &n), 0);
        } else {
            assert_null(c);
        }
        parke_cascade_free(&c);
    }
    unlink(path);
}

/* The real file cut in half is an error, never a crash. */
static void test_truncated_xml(void **state)
{
    size_t len = 0;
    if (!file_exists(PARKE_CASCADE_LBP_PATH)) {
        print_message("skipped: opencv-data not installed\n");
        skip();
    }
    char *text = slurp(PARKE_CASCADE_LBP_PATH, &len);
    assert_non_null(text);
    char err[512];
    size_t cuts[] = { len / 2, len - 40, 200 };
    for (int i = 0; i < 3; i++) {
        text[cuts[i]] = 0;
        assert_true(load_text(text, err, sizeof(err)) < 0);
    }
    free(text);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reference_detections),
        cmocka_unit_test(test_haar_finds_reference_faces),
        cmocka_unit_test(test_no_face_images),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_group_rectangles),
        cmocka_unit_test(test_malformed_xml),
        cmocka_unit_test(test_truncated_xml),
        cmocka_unit_test(test_random_xml_corruptions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
