/*
 * bench-live: the live encoder's analysis (encoder/live.h) on the real
 * clips.  Per clip: analysis speed (what parke-enc does per frame:
 * tracking, landmark fit with the eyes' renders, refinement, body motion and
 * neck offset;
 * live.h), and how well the decoder's rendering at the analysed parameters
 * (with the body motion and the neck offset, unquantised) matches
 * the source: Y-PSNR over the frame and over the face box, and SSIM (All,
 * ffmpeg's definition) of the frame, with the landmark fit alone and after
 * analysis by synthesis.  Only frames with a face count (the others show
 * the decoder's concealment, not the analysis).  Markdown on stdout.
 *
 * Usage: bench-live [DATA_DIR] [--clip FILE --frames N --rate R] [--sheet OUT.png]
 *        [--no-refine] [--every N] [--no-body] [--no-neck]
 *        [--iterations N] [--prior P] [--min-gain G] [--sigma-au S] [--no-filter]
 *        [--lm-cutoff HZ] [--mouth] [--aus LIST] [--region S] [--no-broyden] [--subsample N]
 * The others set the analysis for experiments: the refinement's settings
 * (refine_abs.h), the landmark fit's AU prior (fit.h sigma_au), the
 * parameters' one-euro filter off, the landmark filter's cutoff at rest
 * (landmark_filter.h min_cutoff), the mouth kept in the compared region and
 * the region's scale (live.h).  The last column counts renders and measured
 * Jacobians per refined frame.
 * The contact sheet has one row per sampled frame: source, landmark fit,
 * refined.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "live.h"
#include "metrics.h"
#include "picture_io.h"
#include "render.h"

#define SHEET_ROWS 6

typedef struct Clip {
    const char *file, *rate;
    int frames;
} Clip;

static const Clip clips[] = {
    { "video/grid_bbaf2n.mpg", NULL, 0 }, { "video/grid_brbk7n.mpg", NULL, 0 },
    { "video/grid_lbax4n.mpg", NULL, 0 }, { "video/grid_lrwp9a.mpg", NULL, 0 },
    { "video/grid_pwij3p.mpg", NULL, 0 }, { "video/grid_sbwe5n.mpg", NULL, 0 },
    { "video/fgnet_franck.webm", NULL, 1500 }, { "video/akiyo_qcif.mp4", NULL, 0 },
    { "video/foreman_cif.264", "30000/1001", 230 }, { "video/webcam_talking.mp4", NULL, 0 },
};

typedef struct Acc {
    int64_t frames, faces, keyframes, refined;
    double t_track, t_fit, t_refine, t_body, t_shade;
    uint64_t sse[2], px, box_sse[2], box_px;
    double ssim[2];
    double mse_before, mse_after;
    int worse;
    int64_t renders, jacobians;
} Acc;

typedef struct Sheet {
    const char *path;
    uint8_t *rgb;
    int w, h, rows, every;
} Sheet;

static void box_of(const float lm[68][2], int w, int h, int b[4])
{
    float l = lm[0][0], r = l, t = lm[0][1], bo = t;
    for (int i = 1; i < 68; i++) {
        l = fminf(l, lm[i][0]), r = fmaxf(r, lm[i][0]);
        t = fminf(t, lm[i][1]), bo = fmaxf(bo, lm[i][1]);
    }
    b[0] = (int)fmaxf(0, l), b[1] = (int)fmaxf(0, t);
    b[2] = (int)fminf((float)w, r), b[3] = (int)fminf((float)h, bo);
}

static void sheet_put(Sheet *sh, int row, int col, const ParkePicture *p)
{
    if (!sh->rgb || row >= SHEET_ROWS)
        return;
    ptrdiff_t stride = (ptrdiff_t)sh->w * 3 * 3;
    parke_picture_to_rgb24(p, sh->rgb + row * sh->h * stride + col * sh->w * 3, stride);
}

/* Render one set of parameters and add its errors (k: 0 landmark fit, 1 refined). */
static void measure(Acc *a, ParkeRenderer *ren, ParkePicture *out, const ParkeLiveFrame *f, int k,
                    const ParkePose *pose, const int32_t *au)
{
    if (parke_renderer_draw(ren, pose, au, f->nau, out) < 0)
        return;
    const ParkePicture *src = f->pic;
    a->sse[k] += parke_plane_sse(src->data[0], src->stride[0], out->data[0], out->stride[0],
                                 src->w, src->h);
    int b[4];
    box_of(f->lm, src->w, src->h, b);
    if (b[2] > b[0] && b[3] > b[1]) {
        size_t o = (size_t)b[1] * src->stride[0] + b[0], oo = (size_t)b[1] * out->stride[0] + b[0];
        a->box_sse[k] += parke_plane_sse(src->data[0] + o, src->stride[0], out->data[0] + oo,
                                         out->stride[0], b[2] - b[0], b[3] - b[1]);
        if (k == 0)
            a->box_px += (uint64_t)(b[2] - b[0]) * (b[3] - b[1]);
    }
    double ss[4];
    parke_picture_ssim(src, out, ss);
    a->ssim[k] += ss[3];
}

typedef struct Run {
    ParkeRenderer *ren;
    ParkePicture out;
    Acc a;
    Sheet sh;
    int64_t sheet_next;
    int rows;
    int body;                   /* the renderer draws the body motion */
} Run;

static int on_frame(Run *r, ParkeLive *lv, const ParkeLiveFrame *f)
{
    Acc *a = &r->a;
    a->frames++;
    if (f->flags & PARKE_LIVE_KEYFRAME) {
        const ParkeLiveKeyframe *k = parke_live_keyframe(lv);
        int ret = parke_renderer_set_keyframe(r->ren, k->specific, k->pic, &k->pose, k->au, k->nau, 0);
        if (ret < 0)
            return ret;
        a->keyframes++;
    }
    a->t_track += f->t_track;
    if (!(f->flags & PARKE_LIVE_FACE))
        return 0;
    a->faces++;
    a->t_fit += f->t_fit;
    a->t_refine += f->t_refine;
    a->t_body += f->t_body;
    a->t_shade += f->t_shade;
    a->px += (uint64_t)f->pic->w * f->pic->h;
    int row = f->index >= r->sheet_next && r->rows < SHEET_ROWS ? r->rows : SHEET_ROWS;
    if (r->body && (parke_renderer_set_body(r->ren, f->body) < 0 ||
                    parke_renderer_set_neck(r->ren, f->neck) < 0))
        return -1;
    measure(a, r->ren, &r->out, f, 0, &f->pose_lm, f->au_lm);
    sheet_put(&r->sh, row, 1, &r->out);
    measure(a, r->ren, &r->out, f, 1, &f->pose, f->au);
    sheet_put(&r->sh, row, 2, &r->out);
    sheet_put(&r->sh, row, 0, f->pic);
    if (row < SHEET_ROWS) {
        r->rows++;
        r->sheet_next = f->index + r->sh.every;
    }
    if (f->refined) {
        a->refined++;
        a->mse_before += f->refine.mse_before;
        a->mse_after += f->refine.mse_after;
        a->worse += f->refine.mse_after > f->refine.mse_before;
        a->renders += f->refine.renders;
        a->jacobians += f->refine.jacobians;
    }
    return 0;
}

static int run_clip(const char *path, const char *rate, int max_frames, const ParkeLiveSettings *ls,
                    const char *sheet, Acc *acc)
{
    char err[512];
    ParkeLive *lv;
    if (parke_live_open(&lv, path, rate, ls, err, sizeof(err)) < 0) {
        fprintf(stderr, "bench-live: %s: %s\n", path, err);
        return -1;
    }
    const ParkeMediaInfo *mi = parke_live_info(lv);
    Run r = { .body = ls->body };
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    rs.body = ls->body;
    int ret = parke_renderer_create(&rs, &r.ren);
    if (ret >= 0)
        ret = parke_picture_alloc(&r.out, mi->w, mi->h);
    int64_t total = max_frames > 0 ? max_frames : mi->frames > 0 ? mi->frames : 75;
    r.sh = (Sheet){ .path = sheet, .w = mi->w, .h = mi->h, .every = (int)(total / SHEET_ROWS) };
    if (r.sh.every < 1)
        r.sh.every = 1;
    if (sheet && !(r.sh.rgb = calloc((size_t)mi->w * 9 * mi->h * SHEET_ROWS, 1)))
        ret = -1;
    ParkeLiveFrame f;
    while (ret >= 0 && (max_frames <= 0 || r.a.frames < max_frames) &&
           (ret = parke_live_next(lv, &f, err, sizeof(err))) == 0)
        ret = on_frame(&r, lv, &f);
    if (ret < 0 && ret != PARKE_ERR_EOF)
        fprintf(stderr, "bench-live: %s: %s\n", path, err);
    if (sheet && r.rows > 0 &&
        parke_png_write(sheet, r.sh.rgb, mi->w * 3, mi->h * r.rows, (ptrdiff_t)mi->w * 9, 3, err,
                        sizeof(err)) < 0)
        fprintf(stderr, "bench-live: %s\n", err);
    free(r.sh.rgb);
    parke_picture_free(&r.out);
    parke_renderer_free(&r.ren);
    parke_live_close(&lv);
    *acc = r.a;
    return ret == PARKE_ERR_EOF ? 0 : ret;
}

static void print_row(const char *name, int64_t limit, const Acc *a)
{
    double n = a->faces ? (double)a->faces : 1;
    double t = a->t_track + a->t_fit + a->t_refine + a->t_body + a->t_shade;
    printf("| %s | %lld/%lld | %lld | %.0f | %.1f / %.1f / %.1f / %.2f | %.2f / %.2f | %.2f / %.2f |"
           " %.4f / %.4f | %.1f%% (%d worse), %.1f renders, %.2f Jacobians |\n",
           name, (long long)a->faces, (long long)a->frames, (long long)a->keyframes,
           t > 0 ? a->frames / t : 0, 1e3 * a->t_track / (a->frames ? a->frames : 1),
           1e3 * a->t_fit / n, 1e3 * a->t_refine / n, 1e3 * a->t_body / n,
           parke_psnr_from_sse(a->sse[0], a->px), parke_psnr_from_sse(a->sse[1], a->px),
           parke_psnr_from_sse(a->box_sse[0], a->box_px), parke_psnr_from_sse(a->box_sse[1], a->box_px),
           a->ssim[0] / n, a->ssim[1] / n,
           a->mse_before > 0 ? 100 * (1 - a->mse_after / a->mse_before) : 0, a->worse,
           a->refined ? (double)a->renders / a->refined : 0,
           a->refined ? (double)a->jacobians / a->refined : 0);
    (void)limit;
}

static void header(void)
{
    printf("## Live analysis (bench-live)\n\n"
           "Rendered with the decoder's renderer at the analysed parameters against the source, "
           "frames with a face only. PSNR from the summed SSE (ffmpeg's average), SSIM All "
           "(ffmpeg's ssim filter), both `landmark fit / refined`. Drawn with the body motion. ms: tracking per frame / "
           "landmark fit (with the eyes' renders) / refinement / body motion per face frame. Last column: photometric error reduction "
           "of the refinement over the face region, and renders per refined frame.\n\n"
           "| clip | face/frames | keyframes | analysis fps | ms track / fit / refine / body |"
           " Y-PSNR frame dB | Y-PSNR face box dB | SSIM | refinement |\n"
           "|---|---|---|---|---|---|---|---|---|\n");
}

int main(int argc, char **argv)
{
    const char *data = "../shared/data", *clip = NULL, *rate = NULL, *sheet = NULL;
    int frames = 0;
    ParkeLiveSettings ls;
    parke_live_default_settings(&ls);
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--clip") && i + 1 < argc) clip = argv[++i];
        else if (!strcmp(argv[i], "--frames") && i + 1 < argc) frames = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--rate") && i + 1 < argc) rate = argv[++i];
        else if (!strcmp(argv[i], "--sheet") && i + 1 < argc) sheet = argv[++i];
        else if (!strcmp(argv[i], "--every") && i + 1 < argc) ls.refine_every = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--no-refine")) ls.refine_every = 0;
        else if (!strcmp(argv[i], "--no-body")) ls.body = 0;
        else if (!strcmp(argv[i], "--no-neck")) ls.neck = 0;
        else if (!strcmp(argv[i], "--iterations") && i + 1 < argc)
            ls.refine.iterations = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--prior") && i + 1 < argc) ls.refine.prior = atof(argv[++i]);
        else if (!strcmp(argv[i], "--sigma-au") && i + 1 < argc)
            ls.track.fit.sigma_au = atof(argv[++i]);
        else if (!strcmp(argv[i], "--no-filter")) ls.track.smooth = 0;
        else if (!strcmp(argv[i], "--lm-cutoff") && i + 1 < argc)
            ls.tracker.filter_settings.min_cutoff = atof(argv[++i]);
        else if (!strcmp(argv[i], "--mouth")) ls.refine_mouth = 1;
        else if (!strcmp(argv[i], "--aus") && i + 1 < argc) ls.refine.aus = argv[++i];
        else if (!strcmp(argv[i], "--region") && i + 1 < argc) ls.refine_region = atof(argv[++i]);
        else if (!strcmp(argv[i], "--no-broyden")) ls.refine.broyden = 0;
        else if (!strcmp(argv[i], "--min-gain") && i + 1 < argc) ls.refine.min_gain = atof(argv[++i]);
        else if (!strcmp(argv[i], "--subsample") && i + 1 < argc) ls.refine.subsample = atoi(argv[++i]);
        else data = argv[i];
    }
    header();
    Acc a;
    if (clip) {
        if (run_clip(clip, rate, frames, &ls, sheet, &a) < 0)
            return 1;
        print_row(clip, frames, &a);
        return 0;
    }
    int status = 0;
    for (size_t i = 0; i < sizeof(clips) / sizeof(clips[0]); i++) {
        char path[1024];
        snprintf(path, sizeof(path), "%s/%s", data, clips[i].file);
        if (run_clip(path, clips[i].rate, clips[i].frames, &ls, NULL, &a) < 0) {
            status = 1;
            continue;
        }
        print_row(clips[i].file + 6, clips[i].frames, &a);
    }
    return status;
}
