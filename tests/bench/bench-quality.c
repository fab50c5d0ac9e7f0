/*
 * bench-quality: where the decoded picture loses its PSNR.  Each clip is
 * analysed as parke-enc does (encoder/live.h, identity and scene checks off)
 * and every face frame is drawn by the decoder's renderer at the analysed
 * parameters with five keyframe textures: the source frame itself
 * ("lossless") and the AV1 still picture at 2048 (the default), 512, 1024
 * and 4096 bytes.  Measured, Y-PSNR from summed SSE as ffmpeg averages it:
 *
 *   still     the keyframe picture itself shown for every frame (what the
 *             rendering gains over sending nothing but the keyframe);
 *   ceiling   the decoded texture against its source frame, and the frame
 *             drawn at the keyframe's own parameters against that frame;
 *   regions   frame, landmark face box, outside it, below it, mouth (lips'
 *             box grown by a fifth), eyes (box of both eyes grown by a
 *             fifth), outline band (within 5 px of the jaw line 0-16);
 *   lighting  the face box after the best per-frame luma gain and offset
 *             (least squares, what a lighting parameter could buy at most);
 *   pose      face-box PSNR by |yaw| and |pitch| away from the keyframe;
 *   time      frame PSNR per second (default texture).
 *
 * The parameters are the analysed ones, before quantisation: the decoder's
 * output differs from these renders by the parameter coding only (about
 * 0.05 dB on fgnet_franck, docs/live-encoder.md).
 *
 * Usage: bench-quality [DATA_DIR] [--clip FILE --frames N] [--sheet OUT.png] [--ear-open E]
 *                      [--sheet-at F1,F2,...] [--csv OUT.csv] [--eyes-fit]
 *                      [--no-eye-choice] [--ear-shut R] [--ear-open-ratio R] [--no-fit-lids]
 *                      [--eye-stay F]
 * --eyes-fit takes AU45L/R from the landmark fit as before the EAR mapping
 * (track_params.h), --no-eye-choice from the EAR alone (live.h eye_choice);
 * --ear-shut and --ear-open-ratio set the EAR mapping; --no-fit-lids keeps the
 * generic model's lid gap (live.h fit_lids); --eye-stay sets live.h eye_stay.
 * The sheet has one row per sampled frame (evenly spread, or the frames of
 * --sheet-at): source | decoded keyframe texture rendered | error heat map
 * (|dY| x 4: black 0, red 32, yellow 64 and more).  --csv writes one line per
 * face frame: its face-box, eyes and frame dB (default texture), the pose and
 * the eye and mouth AUs as analysed and as the landmark fit alone gave them.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "live.h"
#include "metrics.h"
#include "picture_io.h"
#include "render.h"
#include "av_quiet.h"
#include "texture_encode.h"

#define NTEX 5
#define NREG 7
#define NBIN 4
#define MAX_SECONDS 240
#define SHEET_ROWS 12   /* at most, with --sheet-at */
#define SHEET_SPREAD 6  /* evenly spread rows without it */

enum { R_FRAME, R_BOX, R_OUT, R_BELOW, R_MOUTH, R_EYES, R_BAND };
static const char *const reg_name[NREG] = { "frame", "face box", "outside box", "below the box",
                                            "mouth", "eyes", "outline band" };
static const int tex_bytes[NTEX] = { 0, 2048, 512, 1024, 4096 };   /* 0: the source frame */
static const double bin_edge[NBIN] = { 0, 2, 5, 10 };          /* degrees */

typedef struct Clip {
    const char *file;
    int frames;
} Clip;

static const Clip clips[] = {
    { "video/fgnet_franck.webm", 1500 }, { "video/grid_bbaf2n.mpg", 0 },
    { "video/grid_brbk7n.mpg", 0 },      { "video/grid_lbax4n.mpg", 0 },
    { "video/grid_lrwp9a.mpg", 0 },      { "video/grid_pwij3p.mpg", 0 },
    { "video/grid_sbwe5n.mpg", 0 },      { "video/akiyo_qcif.mp4", 0 },
};

typedef struct Sse {
    double sse;
    uint64_t px;
} Sse;

typedef struct Acc {
    int64_t frames, faces;
    Sse reg[NTEX][NREG];
    Sse lit, lit_frame;             /* face box after gain + offset, and the frame with
                                     * that box, default texture */
    Sse yaw[NBIN], pitch[NBIN];     /* face box, default texture */
    int64_t nyaw[NBIN], npitch[NBIN];
    Sse still[NREG];                /* the keyframe picture shown as it is, no rendering */
    Sse sec[MAX_SECONDS];           /* frame, default texture */
    double sec_n[MAX_SECONDS], sec_rms[MAX_SECONDS];   /* frames, landmark fit error px */
    double sec_scale[MAX_SECONDS], sec_width[MAX_SECONDS];  /* pose scale, jaw width px */
    double key_scale, key_width;
    double ceil_tex[NTEX][2];       /* texture vs source frame: frame, face box */
    double ceil_key[NTEX][2];       /* drawn at the keyframe's parameters */
    int tex_size[NTEX];
    int64_t key_index;
    ParkeKeyframeScore key_score;
} Acc;

typedef struct Run {
    ParkeRenderer *ren[NTEX];
    ParkePicture tex[NTEX], out;
    uint8_t *mask[NREG];
    const ParkeLiveKeyframe *key;
    Acc a;
    double fps;
    uint8_t *sheet;
    int sheet_every, rows;
    FILE *csv;
} Run;

static void add(Sse *s, double sse, uint64_t px)
{
    s->sse += sse;
    s->px += px;
}

static double psnr(const Sse *s)
{
    return s->px ? parke_psnr_from_sse((uint64_t)llround(s->sse), s->px) : 0;
}

/* Box of landmarks [from, to) grown by `grow` of its size, clipped. */
static void lm_box(const float lm[68][2], int from, int to, double grow, int w, int h, int b[4])
{
    float l = lm[from][0], r = l, t = lm[from][1], bo = t;
    for (int i = from + 1; i < to; i++) {
        l = fminf(l, lm[i][0]), r = fmaxf(r, lm[i][0]);
        t = fminf(t, lm[i][1]), bo = fmaxf(bo, lm[i][1]);
    }
    float gx = (float)grow * (r - l), gy = (float)grow * (bo - t);
    b[0] = (int)fmaxf(0, l - gx), b[1] = (int)fmaxf(0, t - gy);
    b[2] = (int)fminf((float)w, r + gx), b[3] = (int)fminf((float)h, bo + gy);
}

static void fill_box(uint8_t *m, int w, const int b[4])
{
    for (int y = b[1]; y < b[3]; y++)
        memset(m + (size_t)y * w + b[0], 1, b[2] > b[0] ? (size_t)(b[2] - b[0]) : 0);
}

/* Distance from (x, y) to the segment p-q. */
static float seg_dist(float x, float y, const float p[2], const float q[2])
{
    float dx = q[0] - p[0], dy = q[1] - p[1], l2 = dx * dx + dy * dy;
    float t = l2 > 0 ? ((x - p[0]) * dx + (y - p[1]) * dy) / l2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    float ex = x - p[0] - t * dx, ey = y - p[1] - t * dy;
    return sqrtf(ex * ex + ey * ey);
}

/* The region masks of one frame from its landmarks. */
static void make_masks(Run *r, const float lm[68][2], int w, int h)
{
    size_t n = (size_t)w * h;
    int b[4];
    memset(r->mask[R_FRAME], 1, n);
    for (int k = R_BOX; k < NREG; k++)
        memset(r->mask[k], 0, n);
    lm_box(lm, 0, 68, 0, w, h, b);
    fill_box(r->mask[R_BOX], w, b);
    for (size_t i = 0; i < n; i++)
        r->mask[R_OUT][i] = !r->mask[R_BOX][i];
    if (b[3] < h)   /* neck, torso and what is behind them */
        memset(r->mask[R_BELOW] + (size_t)b[3] * w, 1, (size_t)(h - b[3]) * w);
    lm_box(lm, 48, 68, 0.2, w, h, b);
    fill_box(r->mask[R_MOUTH], w, b);
    lm_box(lm, 36, 48, 0.2, w, h, b);
    fill_box(r->mask[R_EYES], w, b);
    lm_box(lm, 0, 17, 0, w, h, b);
    for (int y = b[1] > 5 ? b[1] - 5 : 0; y < h && y < b[3] + 5; y++)
        for (int x = b[0] > 5 ? b[0] - 5 : 0; x < w && x < b[2] + 5; x++)
            for (int s = 0; s < 16; s++)
                if (seg_dist((float)x, (float)y, lm[s], lm[s + 1]) <= 5) {
                    r->mask[R_BAND][(size_t)y * w + x] = 1;
                    break;
                }
}

static double masked_sse(const ParkePicture *a, const ParkePicture *b, const uint8_t *m,
                         uint64_t *px)
{
    double sse = 0;
    uint64_t n = 0;
    for (int y = 0; y < a->h; y++)
        for (int x = 0; x < a->w; x++) {
            if (!m[(size_t)y * a->w + x])
                continue;
            double d = (double)a->data[0][y * a->stride[0] + x] - b->data[0][y * b->stride[0] + x];
            sse += d * d;
            n++;
        }
    *px = n;
    return sse;
}

/* The face box's SSE after the least-squares gain and offset src ~ g * ren + o. */
static double lit_sse(const ParkePicture *src, const ParkePicture *ren, const uint8_t *m,
                      uint64_t *px)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
    uint64_t n = 0;
    for (int y = 0; y < src->h; y++)
        for (int x = 0; x < src->w; x++) {
            if (!m[(size_t)y * src->w + x])
                continue;
            double u = ren->data[0][y * ren->stride[0] + x], v = src->data[0][y * src->stride[0] + x];
            sx += u, sy += v, sxx += u * u, sxy += u * v, syy += v * v;
            n++;
        }
    *px = n;
    if (!n)
        return 0;
    double cxx = sxx - sx * sx / n, cxy = sxy - sx * sy / n, cyy = syy - sy * sy / n;
    return cxx > 0 ? cyy - cxy * cxy / cxx : cyy;
}

static int bin_of(double deg)
{
    int b = 0;
    while (b + 1 < NBIN && fabs(deg) >= bin_edge[b + 1])
        b++;
    return b;
}

static double turns_deg(int32_t q16)
{
    return q16 * 360.0 / 65536.0;
}

/* A new keyframe: code the textures, set every renderer. */
static int set_keyframe(Run *r, const ParkeLiveKeyframe *k)
{
    char err[256];
    r->key = k;
    r->a.key_index = k->index;
    if (k->eye_gap[0] > 0 || k->eye_gap[1] > 0)
        fprintf(stderr, "bench-quality: keyframe %lld: lid openings %.3f (left) %.3f (right) "
                "generic gaps, keyframe AU45L/R %.3f %.3f\n", (long long)k->index, k->eye_gap[0],
                k->eye_gap[1], k->eye_unit[0] >= 0 ? k->au[k->eye_unit[0]] / 4096.0 : 0,
                k->eye_unit[1] >= 0 ? k->au[k->eye_unit[1]] / 4096.0 : 0);
    r->a.key_score = k->score;
    for (int t = 0; t < NTEX; t++) {
        parke_picture_free(&r->tex[t]);
        if (!tex_bytes[t]) {
            if (parke_picture_alloc(&r->tex[t], k->pic->w, k->pic->h) < 0)
                return PARKE_ERR(ENOMEM);
            parke_picture_copy(&r->tex[t], k->pic);
        } else {
            ParkeTextureSettings ts;
            parke_texture_default_settings(&ts);
            ts.target_bytes = tex_bytes[t];
            uint8_t *data;
            size_t size;
            int ret = parke_texture_encode(k->pic, &ts, &data, &size, err, sizeof(err));
            if (ret >= 0)
                ret = parke_texture_decode(ts.codec, data, size, k->pic->w, k->pic->h, &r->tex[t],
                                           err, sizeof(err));
            if (ret < 0) {
                fprintf(stderr, "bench-quality: texture: %s\n", err);
                return ret;
            }
            free(data);
            r->a.tex_size[t] = (int)size;
        }
        int ret = parke_renderer_set_keyframe(r->ren[t], k->specific, &r->tex[t], &k->pose, k->au,
                                              k->nau, 0);
        if (ret < 0)
            return ret;
    }
    return 0;
}

/* At the keyframe's own frame: the ceilings the texture and the model set. */
static void ceilings(Run *r, const ParkeLiveFrame *f)
{
    for (int t = 0; t < NTEX; t++) {
        uint64_t px;
        double s = masked_sse(f->pic, &r->tex[t], r->mask[R_FRAME], &px);
        r->a.ceil_tex[t][0] = parke_psnr_from_sse((uint64_t)llround(s), px);
        s = masked_sse(f->pic, &r->tex[t], r->mask[R_BOX], &px);
        r->a.ceil_tex[t][1] = parke_psnr_from_sse((uint64_t)llround(s), px);
        if (parke_renderer_draw(r->ren[t], &r->key->pose, r->key->au, r->key->nau, &r->out) < 0)
            continue;
        s = masked_sse(f->pic, &r->out, r->mask[R_FRAME], &px);
        r->a.ceil_key[t][0] = parke_psnr_from_sse((uint64_t)llround(s), px);
        s = masked_sse(f->pic, &r->out, r->mask[R_BOX], &px);
        r->a.ceil_key[t][1] = parke_psnr_from_sse((uint64_t)llround(s), px);
    }
}

/* Heat colour of a luma error: black, red at 32, yellow from 64. */
static void heat(int d, uint8_t rgb[3])
{
    int v = abs(d) * 4;
    rgb[0] = (uint8_t)(v > 255 ? 255 : v);
    rgb[1] = (uint8_t)(v > 255 ? (v - 256 > 255 ? 255 : v - 256) : 0);
    rgb[2] = 0;
}

static void sheet_row(Run *r, const ParkePicture *src)
{
    int w = src->w, h = src->h;
    ptrdiff_t stride = (ptrdiff_t)w * 3 * 3;
    uint8_t *row = r->sheet + (size_t)r->rows * h * stride;
    parke_picture_to_rgb24(src, row, stride);
    parke_picture_to_rgb24(&r->out, row + w * 3, stride);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            heat(src->data[0][y * src->stride[0] + x] - r->out.data[0][y * r->out.stride[0] + x],
                 row + y * stride + (2 * w + x) * 3);
    r->rows++;
}

static int64_t opt_sheet_at[SHEET_ROWS];
static int opt_sheet_n;

static int sheet_wants(const Run *r, int64_t index)
{
    if (!opt_sheet_n)
        return index >= (int64_t)r->rows * r->sheet_every;
    return r->rows < opt_sheet_n && index >= opt_sheet_at[r->rows];
}

static double au_of(const ParkeLiveKeyframe *k, const int32_t *au, const char *name)
{
    int u = parke_model_find_unit(k->specific, name);
    return u >= 0 && u < k->nau ? au[u] / 4096.0 : 0;
}

static double dist(const float a[2], const float b[2])
{
    return hypot(a[0] - b[0], a[1] - b[1]);
}

/* The smaller eye's aspect ratio, as the keyframe selector measures it. */
static double ear(const float lm[68][2])
{
    double l = (dist(lm[37], lm[41]) + dist(lm[38], lm[40])) / (2 * dist(lm[36], lm[39]));
    double r = (dist(lm[43], lm[47]) + dist(lm[44], lm[46])) / (2 * dist(lm[42], lm[45]));
    return l < r ? l : r;
}

static void csv_pose(FILE *o, const ParkePose *p, const ParkePose *k)
{
    fprintf(o, ",%.2f,%.2f,%.2f,%.2f,%.2f,%.4f", turns_deg(p->yaw - k->yaw),
            turns_deg(p->pitch - k->pitch), turns_deg(p->roll - k->roll), p->tx / 65536.0,
            p->ty / 65536.0, (double)p->scale / k->scale);
}

static void csv_row(Run *r, const ParkeLiveFrame *f, double box_mse)
{
    static const char *const aus[] = { "AU45L", "AU45R", "AU5", "AU26", "AU27", "AU25" };
    FILE *o = r->csv;
    uint64_t px;
    double eyes = masked_sse(f->pic, &r->out, r->mask[R_EYES], &px) / (px ? px : 1);
    double fr = masked_sse(f->pic, &r->out, r->mask[R_FRAME], &px) / (px ? px : 1);
    fprintf(o, "%lld,%.2f,%.2f,%.2f,%.2f,%.3f,%.1f,%.1f", (long long)f->index,
            10 * log10(65025 / box_mse), 10 * log10(65025 / eyes), 10 * log10(65025 / fr),
            f->fit_rms_px, ear(f->lm), f->refined ? f->refine.mse_before : 0,
            f->refined ? f->refine.mse_after : 0);
    csv_pose(o, &f->pose, &r->key->pose);
    csv_pose(o, &f->pose_lm, &r->key->pose);
    for (size_t i = 0; i < sizeof(aus) / sizeof(aus[0]); i++)
        fprintf(o, ",%.3f,%.3f", au_of(r->key, f->au, aus[i]), au_of(r->key, f->au_lm, aus[i]));
    fprintf(o, ",%.1f\n", f->lm[16][0] - f->lm[0][0]);
}

static void measure(Run *r, const ParkeLiveFrame *f)
{
    Acc *a = &r->a;
    const ParkePicture *src = f->pic;
    make_masks(r, f->lm, src->w, src->h);
    if (f->index == a->key_index) {
        ceilings(r, f);
        a->key_scale = r->key->pose.scale / 65536.0;
        a->key_width = f->lm[16][0] - f->lm[0][0];
    }
    for (int k = 0; k < NREG; k++) {
        uint64_t px;
        double s = masked_sse(src, r->key->pic, r->mask[k], &px);
        add(&a->still[k], s, px);
    }
    static const int order[NTEX] = { 0, 4, 3, 2, 1 };   /* the default (1) last: sheet, bins */
    for (int i = 0; i < NTEX; i++) {
        int t = order[i];
        if (parke_renderer_draw(r->ren[t], &f->pose, f->au, f->nau, &r->out) < 0)
            return;
        for (int k = 0; k < NREG; k++) {
            uint64_t px;
            double s = masked_sse(src, &r->out, r->mask[k], &px);
            add(&a->reg[t][k], s, px);
        }
    }
    uint64_t px;
    double s = lit_sse(src, &r->out, r->mask[R_BOX], &px);
    add(&a->lit, s, px);
    double box = masked_sse(src, &r->out, r->mask[R_BOX], &px);
    double box_mse = box / (px ? px : 1);
    uint64_t opx;
    double out_sse = masked_sse(src, &r->out, r->mask[R_OUT], &opx);
    add(&a->lit_frame, s + out_sse, px + opx);
    int by = bin_of(turns_deg(f->pose.yaw - r->key->pose.yaw));
    int bp = bin_of(turns_deg(f->pose.pitch - r->key->pose.pitch));
    add(&a->yaw[by], box, px);
    add(&a->pitch[bp], box, px);
    a->nyaw[by]++;
    a->npitch[bp]++;
    int sec = (int)(f->index / r->fps);
    if (sec < MAX_SECONDS) {
        double fs = masked_sse(src, &r->out, r->mask[R_FRAME], &px);
        add(&a->sec[sec], fs, px);
        a->sec_n[sec]++;
        a->sec_rms[sec] += f->fit_rms_px;
        a->sec_scale[sec] += f->pose.scale / 65536.0;
        a->sec_width[sec] += f->lm[16][0] - f->lm[0][0];
    }
    if (r->sheet && r->rows < (opt_sheet_n ? SHEET_ROWS : SHEET_SPREAD) && sheet_wants(r, f->index))
        sheet_row(r, src);
    if (r->csv)
        csv_row(r, f, box_mse);
}

static double opt_ear_open;   /* --ear-open: the keyframe's eyes-open EAR, 0 = default */
static const char *opt_csv;   /* --csv: per-frame numbers */
static int opt_eyes_fit;      /* --eyes-fit: AU45 from the landmark fit, not the EAR */
static int opt_no_eye_choice; /* --no-eye-choice: the EAR's AU45, not chosen by rendering */
static int opt_no_fit_lids;   /* --no-fit-lids: AU45 = 1 closes the generic gap */
static double opt_eye_stay = -1;   /* --eye-stay: live.h eye_stay, < 0 = default */
static double opt_ear_shut, opt_ear_open_ratio;   /* --ear-shut, --ear-open-ratio */

static int run_clip(const char *path, int max_frames, const char *sheet, Acc *acc)
{
    char err[512];
    ParkeLiveSettings ls;
    parke_live_default_settings(&ls);
    if (opt_ear_open > 0)
        ls.key.ear_open = opt_ear_open;
    ls.track.eyes_ear = !opt_eyes_fit;
    ls.eye_choice = !opt_no_eye_choice;
    ls.fit_lids = !opt_no_fit_lids;
    if (opt_eye_stay >= 0)
        ls.eye_stay = opt_eye_stay;
    if (opt_ear_shut > 0)
        ls.track.ear_shut = opt_ear_shut;
    if (opt_ear_open_ratio > 0)
        ls.track.ear_open = opt_ear_open_ratio;
    ls.identity_check = 0;   /* as the video mode runs it (live_encode.c) */
    ls.scene_frames = 0;
    ParkeLive *lv;
    if (parke_live_open(&lv, path, NULL, &ls, err, sizeof(err)) < 0) {
        fprintf(stderr, "bench-quality: %s: %s\n", path, err);
        return -1;
    }
    const ParkeMediaInfo *mi = parke_live_info(lv);
    Run *r = calloc(1, sizeof(*r));
    int ret = r ? 0 : PARKE_ERR(ENOMEM);
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    for (int t = 0; t < NTEX && ret >= 0; t++)
        ret = parke_renderer_create(&rs, &r->ren[t]);
    for (int k = 0; k < NREG && ret >= 0; k++)
        ret = (r->mask[k] = malloc((size_t)mi->w * mi->h)) ? 0 : PARKE_ERR(ENOMEM);
    if (ret >= 0)
        ret = parke_picture_alloc(&r->out, mi->w, mi->h);
    int64_t total = max_frames > 0 ? max_frames : mi->frames > 0 ? mi->frames : 75;
    r->sheet_every = (int)(total / SHEET_SPREAD) > 0 ? (int)(total / SHEET_SPREAD) : 1;
    if (ret >= 0 && sheet && !(r->sheet = calloc((size_t)mi->w * 9 * mi->h * SHEET_ROWS, 1)))
        ret = PARKE_ERR(ENOMEM);
    if (ret >= 0 && opt_csv) {
        if (!(r->csv = fopen(opt_csv, "w")))
            ret = PARKE_ERR(EIO);
        else
            fprintf(r->csv, "frame,box_db,eyes_db,frame_db,fit_rms_px,ear,refine_mse0,refine_mse1,"
                            "yaw,pitch,roll,tx,ty,scale,yaw_lm,pitch_lm,roll_lm,tx_lm,ty_lm,scale_lm,"
                            "au45l,au45l_lm,au45r,au45r_lm,au5,au5_lm,au26,au26_lm,au27,au27_lm,"
                            "au25,au25_lm,jaw_w\n");
    }
    r->fps = (double)mi->rate_num / mi->rate_den;
    r->a.key_index = -1;
    ParkeLiveFrame f;
    while (ret >= 0 && (max_frames <= 0 || r->a.frames < max_frames) &&
           (ret = parke_live_next(lv, &f, err, sizeof(err))) == 0) {
        r->a.frames++;
        if ((f.flags & PARKE_LIVE_KEYFRAME) && (ret = set_keyframe(r, parke_live_keyframe(lv))) < 0)
            break;
        if (f.flags & PARKE_LIVE_FACE) {
            r->a.faces++;
            measure(r, &f);
        }
    }
    if (ret < 0 && ret != PARKE_ERR_EOF)
        fprintf(stderr, "bench-quality: %s: %s\n", path, err);
    if (sheet && r->rows > 0 &&
        parke_png_write(sheet, r->sheet, mi->w * 3, mi->h * r->rows, (ptrdiff_t)mi->w * 9, 3, err,
                        sizeof(err)) < 0)
        fprintf(stderr, "bench-quality: %s\n", err);
    if (r) {
        *acc = r->a;
        if (r->csv)
            fclose(r->csv);
        free(r->sheet);
        for (int k = 0; k < NREG; k++)
            free(r->mask[k]);
        for (int t = 0; t < NTEX; t++) {
            parke_renderer_free(&r->ren[t]);
            parke_picture_free(&r->tex[t]);
        }
        parke_picture_free(&r->out);
        free(r);
    }
    parke_live_close(&lv);
    return ret == PARKE_ERR_EOF ? 0 : ret;
}

static void print_clip(const char *name, const Acc *a)
{
    const ParkeKeyframeScore *ks = &a->key_score;
    printf("\n### %s (%lld face frames of %lld, keyframe = frame %lld)\n\n", name,
           (long long)a->faces, (long long)a->frames, (long long)a->key_index);
    printf("Keyframe score %.2f = frontal %.2f (yaw %.1f°, pitch %.1f°) x eyes %.2f (EAR %.3f) x "
           "mouth %.2f x sharp %.2f x fit %.2f x neutral %.2f.\n\n", ks->total, ks->frontal,
           ks->yaw_deg, ks->pitch_deg, ks->eyes, ks->ear, ks->mouth, ks->sharp, ks->fit, ks->neutral);
    printf("| keyframe texture | bytes | texture vs its frame: frame / face box |"
           " drawn at the keyframe's parameters: frame / face box |");
    for (int k = 0; k < NREG; k++)
        printf(" %s |", reg_name[k]);
    printf("\n|---|---|---|---|");
    for (int k = 0; k < NREG; k++)
        printf("---|");
    printf("\n");
    for (int t = 0; t < NTEX; t++) {
        if (t == 0)
            printf("| lossless (the source frame) | - |");
        else
            printf("| AV1 %d%s | %d |", tex_bytes[t], t == 1 ? " (default)" : "", a->tex_size[t]);
        printf(" %.2f / %.2f | %.2f / %.2f |", a->ceil_tex[t][0], a->ceil_tex[t][1],
               a->ceil_key[t][0], a->ceil_key[t][1]);
        for (int k = 0; k < NREG; k++)
            printf(" %.2f |", psnr(&a->reg[t][k]));
        printf("\n");
    }
    printf("| default texture: share of the frame's pixels / squared error, %% | - | - | - |");
    for (int k = 0; k < NREG; k++)
        printf(" %.0f / %.0f |", 100.0 * a->reg[1][k].px / (a->reg[1][R_FRAME].px ? a->reg[1][R_FRAME].px : 1),
               100.0 * a->reg[1][k].sse / (a->reg[1][R_FRAME].sse > 0 ? a->reg[1][R_FRAME].sse : 1));
    printf("\n| the keyframe picture as it is (no rendering) | - | - | - |");
    for (int k = 0; k < NREG; k++)
        printf(" %.2f |", psnr(&a->still[k]));
    printf("\n");
    printf("\nDefault texture: face box %.2f dB, after the best per-frame luma gain and offset "
           "over it %.2f dB (frame %.2f -> %.2f dB).\n\n", psnr(&a->reg[1][R_BOX]), psnr(&a->lit),
           psnr(&a->reg[1][R_FRAME]), psnr(&a->lit_frame));
    const Sse *fr = &a->reg[1][R_FRAME], *be = &a->reg[1][R_BELOW];
    if (fr->px > be->px && be->px) {
        double rest = (fr->sse - be->sse) / (double)(fr->px - be->px);
        Sse what = { fr->sse - be->sse + rest * (double)be->px, fr->px };
        printf("Below the box at the rest's mean squared error, the frame would be %.2f dB.\n\n",
               psnr(&what));
    }
    printf("| away from the keyframe |");
    for (int b = 0; b < NBIN; b++)
        printf(b + 1 < NBIN ? " %g-%g° |" : " >= %g° |", bin_edge[b], b + 1 < NBIN ? bin_edge[b + 1] : 0);
    printf("\n|---|");
    for (int b = 0; b < NBIN; b++)
        printf("---|");
    for (int axis = 0; axis < 2; axis++) {
        const Sse *s = axis ? a->pitch : a->yaw;
        const int64_t *n = axis ? a->npitch : a->nyaw;
        printf("\n| face box dB (frames), |%s| |", axis ? "pitch" : "yaw");
        for (int b = 0; b < NBIN; b++)
            printf(" %.2f (%lld) |", psnr(&s[b]), (long long)n[b]);
    }
    printf("\n\nPer second: frame Y-PSNR (default texture) / landmark fit error px / model scale "
           "and jaw width (landmarks 0-16) against the keyframe's, %%:\n\n");
    for (int s = 0; s < MAX_SECONDS; s++)
        if (a->sec[s].px)
            printf("%s%d s %.1f/%.1f/%.0f/%.0f", s % 10 ? ", " : s ? "\n" : "", s,
                   psnr(&a->sec[s]), a->sec_rms[s] / a->sec_n[s],
                   100 * a->sec_scale[s] / a->sec_n[s] / (a->key_scale > 0 ? a->key_scale : 1),
                   100 * a->sec_width[s] / a->sec_n[s] / (a->key_width > 0 ? a->key_width : 1));
    printf("\n");
}

int main(int argc, char **argv)
{
    const char *data = "../shared/data", *clip = NULL, *sheet = NULL;
    int frames = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--clip") && i + 1 < argc) clip = argv[++i];
        else if (!strcmp(argv[i], "--frames") && i + 1 < argc) frames = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--sheet") && i + 1 < argc) sheet = argv[++i];
        else if (!strcmp(argv[i], "--ear-open") && i + 1 < argc) opt_ear_open = atof(argv[++i]);
        else if (!strcmp(argv[i], "--csv") && i + 1 < argc) opt_csv = argv[++i];
        else if (!strcmp(argv[i], "--eyes-fit")) opt_eyes_fit = 1;
        else if (!strcmp(argv[i], "--no-eye-choice")) opt_no_eye_choice = 1;
        else if (!strcmp(argv[i], "--no-fit-lids")) opt_no_fit_lids = 1;
        else if (!strcmp(argv[i], "--eye-stay") && i + 1 < argc) opt_eye_stay = atof(argv[++i]);
        else if (!strcmp(argv[i], "--ear-shut") && i + 1 < argc) opt_ear_shut = atof(argv[++i]);
        else if (!strcmp(argv[i], "--ear-open-ratio") && i + 1 < argc)
            opt_ear_open_ratio = atof(argv[++i]);
        else if (!strcmp(argv[i], "--sheet-at") && i + 1 < argc) {
            char *p = argv[++i], *end;
            while (*p && opt_sheet_n < SHEET_ROWS) {
                opt_sheet_at[opt_sheet_n++] = strtoll(p, &end, 10);
                if (end == p || (*end && *end != ','))
                    break;
                p = end + (*end == ',');
            }
        }
        else data = argv[i];
    }
    parke_av_quiet();
    printf("## Where the quality goes (bench-quality)\n\n"
           "The decoder's renderer at the analysed parameters (before quantisation) against "
           "the source, face frames only, Y-PSNR dB from the summed SSE, with five keyframe "
           "textures. Regions from the tracked landmarks: face box (all 68), mouth and eyes "
           "(their boxes grown by a fifth), outline band (within 5 px of the jaw line).\n");
    Acc *a = malloc(sizeof(*a));
    if (!a)
        return 1;
    int status = 0;
    if (clip) {
        status = run_clip(clip, frames, sheet, a) < 0;
        if (!status)
            print_clip(clip, a);
    }
    for (size_t i = 0; !clip && i < sizeof(clips) / sizeof(clips[0]); i++) {
        char path[1024];
        snprintf(path, sizeof(path), "%s/%s", data, clips[i].file);
        FILE *probe = fopen(path, "rb");
        if (!probe) {
            printf("\n(%s: not found, skipped)\n", path);
            continue;
        }
        fclose(probe);
        if (run_clip(path, clips[i].frames, NULL, a) < 0) {
            status = 1;
            continue;
        }
        print_clip(clips[i].file + 6, a);
    }
    free(a);
    return status;
}
