/* Keyframe texture coding: PNG is lossless, AV1 meets its byte target, and
 * bad payloads are refused cleanly. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "metrics.h"
#include "texture.h"
#include "texture_encode.h"

/* A smooth procedural picture with some detail: a face-like blob on a ramp. */
static void make_picture(ParkePicture *p, int w, int h)
{
    assert_int_equal(parke_picture_alloc(p, w, h), 0);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            int dx = x - w / 2, dy = y - h / 2;
            int blob = dx * dx + dy * dy < (w * w) / 16 ? 60 : 0;
            p->data[0][y * p->stride[0] + x] = (uint8_t)(40 + (x * 100) / w + blob + ((x ^ y) & 7));
        }
    for (int y = 0; y < (h + 1) / 2; y++)
        for (int x = 0; x < (w + 1) / 2; x++) {
            p->data[1][y * p->stride[1] + x] = (uint8_t)(110 + (y * 20) / h);
            p->data[2][y * p->stride[2] + x] = (uint8_t)(140 + (x * 20) / w);
        }
}

static int planes_equal(const ParkePicture *a, const ParkePicture *b)
{
    for (int p = 0; p < 3; p++) {
        int w = p ? (a->w + 1) / 2 : a->w, h = p ? (a->h + 1) / 2 : a->h;
        for (int y = 0; y < h; y++)
            if (memcmp(a->data[p] + y * a->stride[p], b->data[p] + y * b->stride[p], w))
                return 0;
    }
    return 1;
}

static void png_is_lossless(void **state)
{
    (void)state;
    ParkePicture src, dec;
    make_picture(&src, 61, 47);   /* odd sizes exercise the chroma packing */
    ParkeTextureSettings s;
    parke_texture_default_settings(&s);
    s.codec = PARKE_TEXTURE_PNG;
    uint8_t *data;
    size_t size;
    char err[256];
    assert_int_equal(parke_texture_encode(&src, &s, &data, &size, err, sizeof(err)), 0);
    assert_int_equal(parke_texture_decode(PARKE_TEXTURE_PNG, data, size, 61, 47, &dec, err, sizeof(err)), 0);
    assert_true(planes_equal(&src, &dec));
    /* the header's size must match the payload's */
    ParkePicture wrong;
    assert_int_equal(parke_texture_decode(PARKE_TEXTURE_PNG, data, size, 60, 47, &wrong, err, sizeof(err)),
                     PARKE_ERR_DATA);
    free(data);
    parke_picture_free(&src);
    parke_picture_free(&dec);
}

static void av1_meets_target(void **state)
{
    (void)state;
    ParkePicture src, dec;
    make_picture(&src, 176, 144);
    ParkeTextureSettings s;
    parke_texture_default_settings(&s);
    s.target_bytes = 1500;
    uint8_t *data;
    size_t size;
    char err[256];
    assert_int_equal(parke_texture_encode(&src, &s, &data, &size, err, sizeof(err)), 0);
    assert_true(size > 0 && size <= 1500);
    assert_int_equal(parke_texture_decode(PARKE_TEXTURE_AV1, data, size, 176, 144, &dec, err, sizeof(err)), 0);
    assert_true(parke_picture_psnr_y(&src, &dec) > 28.0);
    free(data);
    parke_picture_free(&src);
    parke_picture_free(&dec);
}

static size_t av1_size_at(const ParkePicture *src, int crf)
{
    ParkeTextureSettings s;
    parke_texture_default_settings(&s);
    s.target_bytes = 0;
    s.crf = crf;
    uint8_t *data;
    size_t size;
    char err[256];
    assert_int_equal(parke_texture_encode(src, &s, &data, &size, err, sizeof(err)), 0);
    free(data);
    return size;
}

/* The crf search returns the lowest crf that fits, as a bisection of 0..63
 * finds it: its size, and one crf lower is over the target; a target below
 * crf 63's size gives crf 63. */
static void av1_target_is_lowest_crf(void **state)
{
    (void)state;
    ParkePicture src;
    make_picture(&src, 176, 144);
    ParkeTextureSettings s;
    parke_texture_default_settings(&s);
    uint8_t *data;
    size_t size;
    char err[256];
    const int targets[] = { 700, 1500, 3000, 1 };
    for (int t = 0; t < 4; t++) {
        int lo = 0, hi = 63, best = 63;
        while (lo <= hi) {
            int mid = (lo + hi) / 2;
            if (av1_size_at(&src, mid) <= (size_t)targets[t])
                best = mid, hi = mid - 1;
            else
                lo = mid + 1;
        }
        s.target_bytes = targets[t];
        assert_int_equal(parke_texture_encode(&src, &s, &data, &size, err, sizeof(err)), 0);
        print_message("target %d: %zu bytes, bisection crf %d\n", targets[t], size, best);
        assert_int_equal(size, av1_size_at(&src, best));
        assert_true(size <= (size_t)targets[t] || best == 63);
        assert_true(best == 0 || av1_size_at(&src, best - 1) > (size_t)targets[t]);
        free(data);
    }
    parke_picture_free(&src);
}

/* The search's first probe: crf 34 at the default 2 KB, 46 at the 1 KB
 * least texture (a short clip's keyframe: GRID's answers are 45-46), lower
 * for more bytes, clamped to 0..63. */
static void av1_first_crf(void **state)
{
    (void)state;
    assert_int_equal(parke_texture_first_crf(2048), 34);
    assert_int_equal(parke_texture_first_crf(1024), 46);
    for (int t = 100; t < 100000; t = t * 5 / 4)
        assert_true(parke_texture_first_crf(t) >= parke_texture_first_crf(t * 5 / 4));
    assert_int_equal(parke_texture_first_crf(1), 63);
    assert_int_equal(parke_texture_first_crf(1 << 20), 0);
}

static void garbage_is_refused(void **state)
{
    (void)state;
    uint8_t junk[64];
    for (int i = 0; i < 64; i++)
        junk[i] = (uint8_t)(i * 37 + 11);
    ParkePicture out;
    char err[256];
    assert_true(parke_texture_decode(PARKE_TEXTURE_AV1, junk, sizeof(junk), 64, 64, &out, err, sizeof(err)) < 0);
    assert_null(out.data[0]);
    assert_true(parke_texture_decode(PARKE_TEXTURE_PNG, junk, sizeof(junk), 64, 64, &out, err, sizeof(err)) < 0);
    assert_int_equal(parke_texture_decode(7, junk, sizeof(junk), 64, 64, &out, err, sizeof(err)),
                     PARKE_ERR_UNSUPPORTED);
    assert_int_equal(parke_texture_decode(PARKE_TEXTURE_PNG, junk, 0, 64, 64, &out, err, sizeof(err)),
                     PARKE_ERR_LIMIT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(png_is_lossless),
        cmocka_unit_test(av1_meets_target),
        cmocka_unit_test(av1_target_is_lowest_crf),
        cmocka_unit_test(av1_first_crf),
        cmocka_unit_test(garbage_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
