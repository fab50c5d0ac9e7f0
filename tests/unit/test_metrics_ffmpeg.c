/*
 * Our Y-PSNR and SSIM (common/metrics.h, as parke-rd reports them) agree
 * with ffmpeg's psnr and ssim filters on a real clip: the first 30 frames of
 * grid_bbaf2n and a copy coded by x264 at a low rate through compare_codec
 * (which this also exercises: every source frame comes back once, in order).
 * Needs ../shared/data and the ffmpeg program; skips without either.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "compare_codec.h"
#include "media.h"
#include "metrics.h"
#include "picture_io.h"

#define FRAMES 30

typedef struct Pair {
    ParkeY4mWriter *ref, *deg;
    uint64_t sse_y, n_y;
    double ssim_all, ssim_y;
    int64_t next;
} Pair;

typedef struct Src {
    ParkeMediaIn *m;
} Src;

static int src_read(void *opaque, const ParkePicture **pic)
{
    char err[256];
    return parke_media_read(((Src *)opaque)->m, pic, err, sizeof(err));
}

static int on_frame(void *opaque, int64_t index, const ParkePicture *src, const ParkePicture *dec)
{
    Pair *p = opaque;
    double s[4];
    if (index != p->next++ || !dec)
        return PARKE_ERR_DATA;
    p->sse_y += parke_plane_sse(src->data[0], src->stride[0], dec->data[0], dec->stride[0],
                                src->w, src->h);
    p->n_y += (uint64_t)src->w * (uint64_t)src->h;
    parke_picture_ssim(src, dec, s);
    p->ssim_all += s[3];
    p->ssim_y += s[0];
    int ret = parke_y4m_write(p->ref, src);
    return ret < 0 ? ret : parke_y4m_write(p->deg, dec);
}

/* Run ffmpeg with `filter` on deg vs ref; the summary line into line. */
static int ffmpeg_filter(const char *deg, const char *ref, const char *filter, const char *key,
                         char *line, size_t len)
{
    char cmd[2048];
    snprintf(cmd, sizeof(cmd), "ffmpeg -hide_banner -nostats -i '%s' -i '%s' -lavfi '[0:v][1:v]%s' "
             "-f null - 2>&1", deg, ref, filter);
    FILE *f = popen(cmd, "r");
    int found = -1;
    if (!f)
        return -1;
    while (fgets(line, (int)len, f))
        if (strstr(line, key) && (found = 0) == 0)
            break;
    while (fgetc(f) != EOF)
        ;
    pclose(f);
    return found;
}

static double field(const char *line, const char *name)
{
    const char *s = strstr(line, name);
    return s ? atof(s + strlen(name)) : -1;
}

static int have_ffmpeg(void)
{
    return system("ffmpeg -hide_banner -version >/dev/null 2>&1") == 0;
}

static void make_pair(const char *clip, const char *ref, const char *deg, Pair *p)
{
    char err[256];
    Src src = { 0 };
    assert_int_equal(parke_media_open(&src.m, clip, NULL, err, sizeof(err)), 0);
    assert_int_equal(parke_y4m_open(&p->ref, ref, 360, 288, 25, 1, err, sizeof(err)), 0);
    assert_int_equal(parke_y4m_open(&p->deg, deg, 360, 288, 25, 1, err, sizeof(err)), 0);
    ParkeCompareSettings s;
    ParkeCompareResult res;
    parke_compare_default_settings(&s);
    s.codec = "x264";
    s.bitrate = 40000;
    s.max_frames = FRAMES;
    ParkeCompareSource cs = { &src, src_read, NULL };
    int ret = parke_compare_run(&s, &cs, on_frame, p, &res, err, sizeof(err));
    if (ret < 0)
        print_message("compare: %s\n", err);
    assert_int_equal(ret, 0);
    assert_int_equal(res.frames, FRAMES);
    assert_int_equal(p->next, FRAMES);
    assert_true(res.bytes > 100);
    assert_int_equal(parke_y4m_close(&p->ref, 1), 0);
    assert_int_equal(parke_y4m_close(&p->deg, 1), 0);
    parke_media_close(&src.m);
}

static void test_agrees_with_ffmpeg(void **state)
{
    const char *data = getenv("PARKE_SHARED_DATA");
    char clip[1024], dir[] = "/tmp/parke-metrics-XXXXXX", ref[1100], deg[1100], line[1024];
    if (!data || snprintf(clip, sizeof(clip), "%s/video/grid_bbaf2n.mpg", data) <= 0 ||
        access(clip, R_OK)) {
        print_message("skipped: ../shared/data (PARKE_SHARED_DATA) not found\n");
        skip();
    }
    if (parke_compare_available("x264", line, sizeof(line)) < 0) {
        print_message("skipped: %s\n", line);
        skip();
    }
    if (!have_ffmpeg()) {
        print_message("skipped: no ffmpeg program\n");
        skip();
    }
    assert_non_null(mkdtemp(dir));
    snprintf(ref, sizeof(ref), "%s/ref.y4m", dir);
    snprintf(deg, sizeof(deg), "%s/deg.y4m", dir);
    Pair p = { 0 };
    make_pair(clip, ref, deg, &p);
    double psnr = parke_psnr_from_sse(p.sse_y, p.n_y);
    assert_true(psnr > 20 && psnr < 45); /* a real loss, not identical files */
    assert_int_equal(ffmpeg_filter(deg, ref, "psnr", "PSNR y:", line, sizeof(line)), 0);
    double ff_psnr = field(line, "y:");
    print_message("Y-PSNR ours %.4f ffmpeg %.4f\n", psnr, ff_psnr);
    assert_true(fabs(psnr - ff_psnr) <= 0.01);
    assert_int_equal(ffmpeg_filter(deg, ref, "ssim", "SSIM Y:", line, sizeof(line)), 0);
    double ff_y = field(line, "Y:"), ff_all = field(line, "All:");
    print_message("SSIM Y ours %.6f ffmpeg %.6f, All ours %.6f ffmpeg %.6f\n", p.ssim_y / FRAMES,
                  ff_y, p.ssim_all / FRAMES, ff_all);
    assert_true(fabs(p.ssim_y / FRAMES - ff_y) <= 1e-3);
    assert_true(fabs(p.ssim_all / FRAMES - ff_all) <= 1e-3);
    unlink(ref);
    unlink(deg);
    rmdir(dir);
}

static void test_compare_rejects(void **state)
{
    ParkeCompareSettings s;
    ParkeCompareResult res;
    char err[256];
    Src src = { 0 };
    ParkeCompareSource cs = { &src, src_read, NULL };
    parke_compare_default_settings(&s);
    s.codec = "mpeg9";
    assert_int_equal(parke_compare_run(&s, &cs, on_frame, NULL, &res, err, sizeof(err)), PARKE_ERR(EINVAL));
    assert_non_null(strstr(err, "mpeg9"));
    s.codec = "av1";
    s.bitrate = 5;
    assert_int_equal(parke_compare_run(&s, &cs, on_frame, NULL, &res, err, sizeof(err)), PARKE_ERR(EINVAL));
    s.bitrate = 10000;
    s.best = 1; /* two passes need a source that can start again */
    assert_int_equal(parke_compare_run(&s, &cs, on_frame, NULL, &res, err, sizeof(err)),
                     PARKE_ERR_UNSUPPORTED);
    assert_int_equal(parke_compare_available("vp9", err, sizeof(err)) == 0 ||
                     parke_compare_available("vp9", err, sizeof(err)) == PARKE_ERR_UNSUPPORTED, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_agrees_with_ffmpeg),
        cmocka_unit_test(test_compare_rejects),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
