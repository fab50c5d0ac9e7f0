/*
 * parke-rd: how many bits does a face need?  parke and the codecs a call
 * would otherwise use (libaom AV1, libvpx VP9, x264), side by side.
 *
 *   parke-rd CLIP [CLIP ...] --rates 500,1000,2000,4000 [--codecs parke,av1,vp9,x264] -o DIR
 *
 * Every codec codes every clip at every target rate, everything is decoded
 * and measured against the clip: actual bitrate (all bytes over the clip's
 * duration), Y-PSNR (from the summed MSE) and SSIM as ffmpeg's psnr and ssim
 * filters define them, Y-PSNR of the face region (the first frame's face
 * detection, a centred box without a face), encoder and decoder frames per
 * second of CPU time.  DIR gets rd.csv, rd.md, CLIP-psnr.png, CLIP-ssim.png,
 * CLIP-strip.png and CLIP-sheet.png (source and decoded frames side by side).  A bad clip, rate or codec is reported and skipped.
 */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "compare_codec.h"
#include "face_models.h"
#include "face_tracker.h"
#include "media.h"
#include "rd.h"

#define MAX_RATES 32
#define MAX_EXTRA 40
#define MAX_VARIANTS 16

typedef struct Options {
    const char *out, *rate;
    int64_t rates[MAX_RATES];
    int nrates;
    const char *codecs[RD_MAX_CODECS];
    int ncodecs;
    int best, lowest, quiet;
    double seconds;
    int64_t frames, strip_frame;
    int64_t strip_rate;
    int sheet_rows;
    const char *extra[MAX_EXTRA + 1]; /* ablation switches for parke-enc, NULL-terminated */
    int nextra;
    const char *aus;
    const char *raw[MAX_EXTRA / 2]; /* --parke-arg: given to parke-enc as they are */
    int nraw;
    RdVariant variants[MAX_VARIANTS]; /* --ablate: parke with parts turned off */
    int nvariants;
} Options;

/* All results of the experiment. */
typedef struct Experiment {
    Options *o;
    RdParke parke;
    RdRow *rows;
    size_t nrows, cap;
    int failures;
    char tmp[4096];
} Experiment;

static void usage(FILE *f)
{
    fprintf(f,
        "usage: parke-rd CLIP [CLIP ...] --rates R1,R2,... [options] -o DIR\n"
        "Codes each clip with each codec at each target rate, decodes, and measures bitrate\n"
        "(all bytes over the duration), Y-PSNR, SSIM (ffmpeg's psnr/ssim definitions),\n"
        "face-region Y-PSNR and encoder/decoder frames per second (CPU time).\n"
        "  --rates LIST      target bitrates in bit/s (suffix k: kbit/s), e.g. 500,1000,8k\n"
        "  --codecs LIST     parke, av1, vp9, x264 (default all four)\n"
        "  --best            comparison codecs in their best two-pass settings instead of\n"
        "                    real time (libaom good/cpu-used 2, libvpx good/1, x264 veryslow)\n"
        "  --lowest          per codec, try the rates in increasing order and stop at the first\n"
        "                    one it reaches (within 15 %%): its lowest workable rate; targets\n"
        "                    below what a lower target came out at (/1.15) are not tried\n"
        "  --seconds S       only the first S seconds of each clip\n"
        "  --frames N        only the first N frames\n"
        "  --rate N[/D]      frame rate of raw streams (foreman_cif.264: 30000/1001)\n"
        "  --strip-rate R    target rate of the frame strip (default: the lowest rate)\n"
        "  --strip-frame N   frame shown in the strip (default: the middle one)\n"
        "  --sheet-rows N    frames in the contact sheet, spread over the clip, each beside\n"
        "                    the strip's codecs (default 6, 0 = no sheet, at most 12)\n"
        "  --quiet           no progress bar\n"
        "Ablations (passed to parke-enc when it accepts them; otherwise a message):\n"
        "  --no-refine       no analysis-by-synthesis refinement\n"
        "  --no-filter       no temporal filtering of the landmarks/parameters\n"
        "  --no-interp       code every frame (no interpolation of skipped frames)\n"
        "  --no-patch        no texture patch of the open mouth\n"
        "  --aus GROUPS      only these groups of action units\n"
        "  --parke-arg ARG   give ARG to parke-enc as it is (repeatable), e.g.\n"
        "                    --parke-arg=--code-every --parke-arg=2\n"
        "  --ablate LIST     also run these parke variants side by side, each a codec of its\n"
        "                    own (parke-VARIANT) measured like parke, and write ablation.md:\n"
        "                    no-refine, no-filter, no-interp (every frame coded, no rate\n"
        "                    control), no-mouth, no-brows, no-eyes, no-aus (AU groups not\n"
        "                    sent), refine-every=N; joined by + for one variant\n"
        "                    (no-mouth+no-eyes); all = each single one but refine-every\n"
        "  -o DIR            output folder (created)\n");
}

/* "500", "8k", "1.5k" -> bit/s; 0 for anything else. */
static int64_t parse_rate(const char *s, size_t len)
{
    char buf[32], *end;
    if (len == 0 || len >= sizeof(buf))
        return 0;
    memcpy(buf, s, len);
    buf[len] = 0;
    double v = strtod(buf, &end);
    if (end == buf)
        return 0;
    if (*end == 'k' || *end == 'K')
        v *= 1000, end++;
    if (*end || !(v >= 100 && v <= 1e8))
        return 0;
    return (int64_t)(v + 0.5);
}

static void parse_rates(Options *o, const char *list)
{
    for (const char *s = list; *s;) {
        size_t len = strcspn(s, ",");
        int64_t r = parse_rate(s, len);
        if (!r)
            fprintf(stderr, "parke-rd: rate '%.*s' makes no sense (bit/s between 100 and 1e8, "
                    "e.g. 500 or 8k): skipped\n", (int)len, s);
        else if (o->nrates < MAX_RATES)
            o->rates[o->nrates++] = r;
        s += len + (s[len] == ',');
    }
}

static void parse_codecs(Options *o, char *list)
{
    o->ncodecs = 0;
    for (char *save = NULL, *c = strtok_r(list, ",", &save); c; c = strtok_r(NULL, ",", &save))
        if (o->ncodecs < RD_MAX_CODECS)
            o->codecs[o->ncodecs++] = c;
}

static int cmp_rate(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* The variants go into the codec list right after parke (at the end without it). */
static int add_variants(Options *o)
{
    int at = o->ncodecs;
    for (int c = 0; c < o->ncodecs; c++)
        if (!strcmp(o->codecs[c], "parke"))
            at = c + 1;
    if (o->ncodecs + o->nvariants > RD_MAX_CODECS) {
        fprintf(stderr, "parke-rd: more than %d codecs and variants\n", RD_MAX_CODECS);
        return -1;
    }
    for (int v = 0; v < o->nvariants && o->aus; v++)
        for (int i = 0; i < o->variants[v].nargs; i++)
            if (!strcmp(o->variants[v].args[i], "--aus")) {
                fprintf(stderr, "parke-rd: --aus and the variant %s exclude each other\n",
                        o->variants[v].codec);
                return -1;
            }
    memmove(&o->codecs[at + o->nvariants], &o->codecs[at],
            (size_t)(o->ncodecs - at) * sizeof(o->codecs[0]));
    for (int v = 0; v < o->nvariants; v++)
        o->codecs[at + v] = o->variants[v].codec;
    o->ncodecs += o->nvariants;
    return 0;
}

static int parse_args(Options *o, int argc, char **argv)
{
    static const struct option longopts[] = {
        { "rates", 1, 0, 'r' }, { "codecs", 1, 0, 'c' }, { "best", 0, 0, 'B' },
        { "lowest", 0, 0, 'L' }, { "seconds", 1, 0, 's' }, { "frames", 1, 0, 'n' },
        { "rate", 1, 0, 'F' }, { "strip-rate", 1, 0, 'S' }, { "strip-frame", 1, 0, 'f' },
        { "sheet-rows", 1, 0, 'R' },
        { "quiet", 0, 0, 'q' }, { "no-refine", 0, 0, 1 }, { "no-filter", 0, 0, 2 },
        { "no-interp", 0, 0, 3 }, { "no-patch", 0, 0, 4 }, { "aus", 1, 0, 'a' },
        { "parke-arg", 1, 0, 'P' }, { "ablate", 1, 0, 'X' },
        { "help", 0, 0, 'h' }, { 0, 0, 0, 0 }
    };
    static const char *ablation[] = { NULL, "--no-refine", "--no-filter", "--no-interp", "--no-patch" };
    static char all[] = "parke,av1,vp9,x264";
    parse_codecs(o, all);
    o->sheet_rows = 6;
    int c;
    char *end, err[256];
    while ((c = getopt_long(argc, argv, "o:h", longopts, NULL)) != -1) {
        switch (c) {
        case 'o': o->out = optarg; break;
        case 'r': parse_rates(o, optarg); break;
        case 'c': parse_codecs(o, optarg); break;
        case 'B': o->best = 1; break;
        case 'L': o->lowest = 1; break;
        case 'q': o->quiet = 1; break;
        case 'F': o->rate = optarg; break;
        case 'a': o->aus = optarg; break;
        case 'P':
            if (o->nraw < MAX_EXTRA / 2)
                o->raw[o->nraw++] = optarg;
            break;
        case 'X':
            if (rd_variants_parse(optarg, o->variants, MAX_VARIANTS, &o->nvariants, err,
                                  sizeof(err)) < 0) {
                fprintf(stderr, "parke-rd: %s\n", err);
                return -1;
            }
            break;
        case 1: case 2: case 3: case 4:
            if (o->nextra < MAX_EXTRA)
                o->extra[o->nextra++] = ablation[c];
            break;
        case 's':
            o->seconds = strtod(optarg, &end);
            if (*end || !(o->seconds > 0 && o->seconds < 1e6)) {
                fprintf(stderr, "parke-rd: --seconds: expected a positive number, got '%s'\n", optarg);
                return -1;
            }
            break;
        case 'n': case 'f':
            if ((c == 'n' ? (o->frames = strtoll(optarg, &end, 10)) : (o->strip_frame = strtoll(optarg, &end, 10))) < (c == 'n') || *end) {
                fprintf(stderr, "parke-rd: bad frame count '%s'\n", optarg);
                return -1;
            }
            break;
        case 'R':
            o->sheet_rows = (int)strtol(optarg, &end, 10);
            if (*end || !*optarg || o->sheet_rows < 0 || o->sheet_rows > RD_SHEET_MAX) {
                fprintf(stderr, "parke-rd: --sheet-rows: expected 0..%d, got '%s'\n", RD_SHEET_MAX, optarg);
                return -1;
            }
            break;
        case 'S':
            if (!(o->strip_rate = parse_rate(optarg, strlen(optarg)))) {
                fprintf(stderr, "parke-rd: --strip-rate: '%s' makes no sense\n", optarg);
                return -1;
            }
            break;
        case 'h': usage(stdout); exit(0);
        default: usage(stderr); return -1;
        }
    }
    if (!o->out || optind >= argc) {
        fprintf(stderr, "parke-rd: need at least one clip and -o DIR (--help)\n");
        return -1;
    }
    if (!o->nrates) {
        fprintf(stderr, "parke-rd: no usable rate (--rates 500,1000,2000)\n");
        return -1;
    }
    qsort(o->rates, (size_t)o->nrates, sizeof(o->rates[0]), cmp_rate);
    return add_variants(o);
}

/* ---- sources ---- */

typedef struct ClipSource {
    const RdClip *clip;
    ParkeMediaIn *m;
    char err[256];
} ClipSource;

static int clip_read(void *opaque, const ParkePicture **pic)
{
    ClipSource *cs = opaque;
    return parke_media_read(cs->m, pic, cs->err, sizeof(cs->err));
}

static int clip_rewind(void *opaque)
{
    ClipSource *cs = opaque;
    parke_media_close(&cs->m);
    return parke_media_open(&cs->m, cs->clip->path, cs->clip->rate, cs->err, sizeof(cs->err));
}

/* ---- one clip ---- */

typedef struct ClipRun {
    RdClip clip;
    char name[64];
    ParkeRect face;
    int face_found;
    int64_t total;              /* frames that will be measured, 0 = unknown */
    int64_t strip_rate, strip_frame;
    ParkePicture strip[RD_MAX_CODECS + 1];
    char strip_label[RD_MAX_CODECS + 1][96];
    int nstrip;
    /* the contact sheet: the strip's columns (0 = the source) at these frames */
    int64_t sheet_frame[RD_SHEET_MAX];
    int nsheet;
    ParkePicture sheet[RD_MAX_CODECS + 1][RD_SHEET_MAX];
} ClipRun;

static void clip_name(const char *path, char *name, size_t len)
{
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    size_t n = strcspn(base, ".");
    snprintf(name, len, "%.*s", (int)(n ? n : strlen(base)), base);
}

/* The face box of the first frame, or the centred middle third without a face. */
static void find_face(ClipRun *cr, const ParkePicture *pic)
{
    ParkeCascade *c = NULL;
    char err[256];
    uint8_t *grey = malloc((size_t)pic->w * (size_t)pic->h);
    int count = 0;
    ParkeRect r;
    if (grey && parke_face_cascade_open(&c, NULL, 0, err, sizeof(err)) >= 0) {
        parke_face_grey_from_luma(pic->data[0], pic->stride[0], pic->w, pic->h, grey, pic->w);
        if (parke_cascade_detect(c, grey, pic->w, pic->h, pic->w, NULL, &r, 1, &count) < 0)
            count = 0;
    }
    parke_cascade_free(&c);
    free(grey);
    cr->face_found = count > 0;
    if (count > 0 && r.w > 0 && r.h > 0)
        cr->face = r;
    else
        cr->face = (ParkeRect){ pic->w / 3, pic->h / 3, pic->w / 3, pic->h / 3 };
    /* inside the picture */
    if (cr->face.x < 0) cr->face.w += cr->face.x, cr->face.x = 0;
    if (cr->face.y < 0) cr->face.h += cr->face.y, cr->face.y = 0;
    if (cr->face.x + cr->face.w > pic->w) cr->face.w = pic->w - cr->face.x;
    if (cr->face.y + cr->face.h > pic->h) cr->face.h = pic->h - cr->face.y;
}

/* Back to the first frame of the clip. */
static int reopen(ParkeMediaIn **m, const ClipRun *cr, const ParkePicture **pic, char *err,
                  size_t errlen)
{
    parke_media_close(m);
    int ret = parke_media_open(m, cr->clip.path, cr->clip.rate, err, errlen);
    return ret < 0 ? ret : parke_media_read(*m, pic, err, errlen);
}

/* Open the clip once: its size, rate, frame count, face box and the source
 * frame of the strip. */
static int probe_clip(const Options *o, const char *path, ClipRun *cr)
{
    ParkeMediaIn *m = NULL;
    const ParkePicture *pic;
    char err[256];
    int ret = parke_media_open(&m, path, o->rate, err, sizeof(err));
    if (ret < 0 || (ret = parke_media_read(m, &pic, err, sizeof(err))) < 0) {
        if (ret == PARKE_ERR_EOF)
            fprintf(stderr, "parke-rd: %s: no frames: skipped\n", path);
        else
            fprintf(stderr, "parke-rd: %s: skipped\n", err);
        if (m)
            parke_media_close(&m);
        return -1;
    }
    const ParkeMediaInfo *info = parke_media_info(m);
    cr->clip = (RdClip){ .path = path, .rate = o->rate, .w = pic->w, .h = pic->h,
                         .rate_num = info->rate_num, .rate_den = info->rate_den };
    clip_name(path, cr->name, sizeof(cr->name));
    if (o->frames)
        cr->clip.max_frames = o->frames;
    if (o->seconds > 0) {
        int64_t n = (int64_t)(o->seconds * info->rate_num / info->rate_den + 0.5);
        cr->clip.max_frames = cr->clip.max_frames && cr->clip.max_frames < n ? cr->clip.max_frames : (n > 0 ? n : 1);
    }
    cr->total = info->frames > 0 ? info->frames : 0;
    /* a limit caps a known count; an unknown one is counted below, up to the
     * limit (a 3 s clip under --seconds 60 is 75 frames, not 1500) */
    if (cr->clip.max_frames && cr->total && cr->clip.max_frames < cr->total)
        cr->total = cr->clip.max_frames;
    find_face(cr, pic);
    if (!cr->total) { /* no count in the file: count (the strip shows the middle frame) */
        for (cr->total = 1; (!cr->clip.max_frames || cr->total < cr->clip.max_frames) &&
                            parke_media_read(m, &pic, err, sizeof(err)) >= 0;)
            cr->total++;
        if (reopen(&m, cr, &pic, err, sizeof(err)) < 0) {
            fprintf(stderr, "parke-rd: %s: %s: skipped\n", path, err);
            parke_media_close(&m);
            return -1;
        }
    }
    cr->clip.frames = cr->total;
    cr->strip_frame = o->strip_frame ? o->strip_frame : cr->total / 2;
    cr->strip_rate = o->strip_rate ? o->strip_rate : o->rates[0];
    cr->nsheet = cr->total >= o->sheet_rows ? o->sheet_rows : (int)cr->total;
    for (int k = 0; k < cr->nsheet; k++) /* the middles of equal parts */
        cr->sheet_frame[k] = (2 * k + 1) * cr->total / (2 * cr->nsheet);
    int64_t i = 0;
    while (i < cr->strip_frame && parke_media_read(m, &pic, err, sizeof(err)) >= 0)
        i++;
    if (i == cr->strip_frame && parke_picture_alloc(&cr->strip[0], pic->w, pic->h) >= 0) {
        parke_picture_copy(&cr->strip[0], pic);
        snprintf(cr->strip_label[0], sizeof(cr->strip_label[0]), "%s\nsource, frame %lld",
                 cr->name, (long long)cr->strip_frame);
        cr->nstrip = 1;
    }
    parke_media_close(&m);
    return 0;
}

static RdRow *new_row(Experiment *ex)
{
    if (ex->nrows == ex->cap) {
        size_t cap = ex->cap ? ex->cap * 2 : 64;
        RdRow *r = realloc(ex->rows, cap * sizeof(*r));
        if (!r)
            return NULL;
        ex->rows = r, ex->cap = cap;
    }
    RdRow *row = &ex->rows[ex->nrows++];
    memset(row, 0, sizeof(*row));
    return row;
}

static int run_comparison(const ClipRun *cr, const Options *o, const char *codec, int64_t rate,
                          RdMeasure *m, RdRow *row, char *err, size_t errlen, const char *tmp)
{
    ParkeCompareSettings s;
    ParkeCompareResult res;
    ClipSource cs = { .clip = &cr->clip };
    parke_compare_default_settings(&s);
    s.codec = codec;
    s.bitrate = rate;
    s.rate_num = cr->clip.rate_num;
    s.rate_den = cr->clip.rate_den;
    s.best = o->best;
    s.max_frames = cr->clip.max_frames;
    s.tmp_dir = tmp;
    int ret = parke_media_open(&cs.m, cr->clip.path, cr->clip.rate, err, errlen);
    if (ret < 0)
        return ret;
    ParkeCompareSource src = { &cs, clip_read, clip_rewind };
    ret = parke_compare_run(&s, &src, rd_measure_frame, m, &res, err, errlen);
    parke_media_close(&cs.m);
    if (ret < 0)
        return ret;
    row->bytes = res.bytes;
    row->actual = res.actual_bitrate;
    if (res.opened_bitrate > rate)
        snprintf(row->note, sizeof(row->note), "%s refuses the target: opened at %.2f kbit/s", res.encoder,
                 res.opened_bitrate / 1000.0);
    row->enc_fps = res.enc_fps;
    row->dec_fps = res.dec_fps;
    return 0;
}

static const RdVariant *variant_of(const Options *o, const char *codec)
{
    for (int v = 0; v < o->nvariants; v++)
        if (!strcmp(o->variants[v].codec, codec))
            return &o->variants[v];
    return NULL;
}

static int is_parke(const Options *o, const char *codec)
{
    return !strcmp(codec, "parke") || variant_of(o, codec);
}

/* parke-enc's switches of a run: the experiment's, then the variant's. */
static void parke_args(const Options *o, const RdVariant *v, const char **args)
{
    int n = 0;
    for (int i = 0; i < o->nextra; i++)
        args[n++] = o->extra[i];
    for (int i = 0; v && i < v->nargs; i++)
        args[n++] = v->args[i];
    args[n] = NULL;
}

/* One clip x codec x rate into a new row.  Returns the row or NULL. */
static RdRow *run_one(Experiment *ex, ClipRun *cr, const char *codec, int64_t rate)
{
    RdRow *row = new_row(ex);
    char label[96], err[512] = "";
    if (!row)
        return NULL;
    snprintf(row->clip, sizeof(row->clip), "%s", cr->name);
    snprintf(row->codec, sizeof(row->codec), "%s", codec);
    row->target = rate;
    snprintf(label, sizeof(label), "%s %s %.4g kbit/s", cr->name, codec, rate / 1000.0); /* 0: own */
    int want_strip = (rate == cr->strip_rate || rate == 0) && cr->nstrip > 0 && cr->nstrip <= RD_MAX_CODECS;
    RdMeasure m = { .face = cr->face, .strip_index = cr->strip_frame, .total = cr->total,
                    .label = label, .quiet = ex->o->quiet,
                    .strip = want_strip ? &cr->strip[cr->nstrip] : NULL,
                    .sheet_index = cr->sheet_frame, .nsheet = cr->nsheet,
                    .sheet = want_strip ? cr->sheet[cr->nstrip] : NULL, .sheet_src = cr->sheet[0] };
    rd_progress(label, 0, cr->total, ex->o->quiet);
    const RdVariant *v = variant_of(ex->o, codec);
    const char *args[MAX_EXTRA + RD_VARIANT_ARGS + 1];
    parke_args(ex->o, v, args);
    int ret = is_parke(ex->o, codec)
        ? rd_parke_run(&ex->parke, &cr->clip, rate, args, ex->tmp, &m, row, err, sizeof(err))
        : run_comparison(cr, ex->o, codec, rate, &m, row, err, sizeof(err), ex->tmp);
    if (!ex->o->quiet && isatty(2))
        fprintf(stderr, "\r%-80s\r", "");
    if (ret < 0) {
        snprintf(row->note, sizeof(row->note), "failed: %s", err[0] ? err : parke_strerror(ret));
        fprintf(stderr, "parke-rd: %s %s at %lld bit/s: %s\n", cr->name, codec, (long long)rate, row->note);
        ex->failures++;
        return row;
    }
    rd_measure_finish(&m, row);
    row->ok = 1;
    row->reached = !rate || row->actual <= PARKE_COMPARE_RATE_TOLERANCE * (double)rate;
    const char *manual = rd_parke_manual(args);
    if (!rate && manual)
        snprintf(row->note, sizeof(row->note), "%s turns the rate control off: its own rate",
                 manual);
    else if (!rate)
        snprintf(row->note, sizeof(row->note), "parke-enc has no --bitrate: its own rate");
    else if (!row->reached) {
        char why[sizeof(row->note)];
        snprintf(why, sizeof(why), "%s", row->note);
        snprintf(row->note, sizeof(row->note), "target not reached: lowest reached %.2f kbit/s%s%s",
                 row->actual / 1000, why[0] ? " (" : "", why[0] ? why : "");
        if (why[0])
            snprintf(row->note + strlen(row->note), sizeof(row->note) - strlen(row->note), ")");
    }
    if (m.strip && m.strip->data[0])
        snprintf(cr->strip_label[cr->nstrip++], sizeof(cr->strip_label[0]), "%s\n%.2f kbit/s\n%.2f dB, SSIM %.3f",
                 codec, row->actual / 1000, row->psnr_y, row->ssim);
    char target[32] = "its own rate";
    if (rate)
        snprintf(target, sizeof(target), "%7.2f kbit/s", rate / 1000.0);
    fprintf(stderr, "parke-rd: %s %-5s target %s: %7.2f kbit/s, %.2f dB, SSIM %.4f%s\n",
            cr->name, codec, target, row->actual / 1000, row->psnr_y, row->ssim,
            row->reached ? "" : " (target not reached)");
    return row;
}

/* Whether the codec can run at all; a message when not. */
static int codec_usable(Experiment *ex, const char *codec)
{
    char err[256];
    const RdVariant *v = variant_of(ex->o, codec);
    if (v && ex->parke.available) {
        for (int i = 0; i < v->nargs; i++)
            if (!strncmp(v->args[i], "--", 2) && !rd_parke_accepts(&ex->parke, v->args[i] + 2)) {
                fprintf(stderr, "parke-rd: %s: parke-enc has no %s: skipped\n", codec,
                        v->args[i]);
                return 0;
            }
    }
    if (is_parke(ex->o, codec)) {
        if (!ex->parke.available)
            fprintf(stderr, "parke-rd: %s: %s: skipped\n", codec, ex->parke.why);
        else if (!ex->parke.has_bitrate && !v)
            fprintf(stderr, "parke-rd: parke-enc has no --bitrate: parke runs once per clip at "
                    "its own rate\n");
        return ex->parke.available;
    }
    if (parke_compare_available(codec, err, sizeof(err)) < 0) {
        fprintf(stderr, "parke-rd: %s: skipped\n", err);
        return 0;
    }
    return 1;
}

static void run_clip(Experiment *ex, ClipRun *cr, const int *usable)
{
    const Options *o = ex->o;
    for (int c = 0; c < o->ncodecs; c++) {
        if (!usable[c])
            continue;
        const char *args[MAX_EXTRA + RD_VARIANT_ARGS + 1];
        parke_args(o, variant_of(o, o->codecs[c]), args);
        int own_rate = is_parke(o, o->codecs[c]) && (!ex->parke.has_bitrate || rd_parke_manual(args));
        double floor_bps = 0; /* --lowest: the rate a missed target came out at */
        for (int r = 0; r < (own_rate ? 1 : o->nrates); r++) {
            /* a target far below what a lower target already gave is out of reach too:
             * the codec is at its floor (saves runs that repeat the same row) */
            if (o->lowest && PARKE_COMPARE_RATE_TOLERANCE * (double)o->rates[r] < floor_bps &&
                o->rates[r] != cr->strip_rate && r + 1 < o->nrates)
                continue;
            RdRow *row = run_one(ex, cr, o->codecs[c], own_rate ? 0 : o->rates[r]);
            if (!row)
                return;
            if (o->lowest && row->ok && row->reached)
                break;
            if (row->ok)
                floor_bps = row->actual;
        }
    }
}

/* ---- output ---- */

static int write_csv(const Experiment *ex, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fprintf(f, "clip,codec,target_bps,actual_bps,reached,frames,bytes,psnr_y,ssim,ssim_y,"
               "face_psnr_y,enc_fps,dec_fps,note\n");
    for (size_t i = 0; i < ex->nrows; i++) {
        const RdRow *r = &ex->rows[i];
        fprintf(f, "%s,%s,%lld,%.1f,%d,%lld,%llu,%.4f,%.5f,%.5f,%.4f,%.1f,%.1f,\"%s\"\n", r->clip,
                r->codec, (long long)r->target, r->actual, r->reached, (long long)r->frames,
                (unsigned long long)r->bytes, r->psnr_y, r->ssim, r->ssim_y, r->face_psnr_y,
                r->enc_fps, r->dec_fps, r->note);
    }
    return fclose(f);
}

static int write_md(const Experiment *ex, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fprintf(f, "| clip | codec | target kbit/s | actual kbit/s | Y-PSNR dB | SSIM | face Y-PSNR dB "
               "| enc fps | dec fps | note |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n");
    for (size_t i = 0; i < ex->nrows; i++) {
        const RdRow *r = &ex->rows[i];
        char target[32] = "-";
        if (r->target)
            snprintf(target, sizeof(target), "%.2f", r->target / 1000.0);
        if (!r->ok)
            fprintf(f, "| %s | %s | %s | | | | | | | %s |\n", r->clip, r->codec, target, r->note);
        else
            fprintf(f, "| %s | %s | %s | %.2f | %.2f | %.4f | %.2f | %.0f | %.0f | %s |\n", r->clip,
                    r->codec, target, r->actual / 1000, r->psnr_y, r->ssim, r->face_psnr_y,
                    r->enc_fps, r->dec_fps, r->note);
    }
    return fclose(f);
}

/* A square around the face box, 1.6 times its size, inside the picture. */
static ParkeRect strip_crop(const ClipRun *cr)
{
    int w = cr->clip.w, h = cr->clip.h;
    int side = (int)(1.6 * (cr->face.w > cr->face.h ? cr->face.w : cr->face.h));
    side = side < 16 ? 16 : side;
    side = side > w ? w : side;
    side = side > h ? h : side;
    int x = cr->face.x + cr->face.w / 2 - side / 2, y = cr->face.y + cr->face.h / 2 - side / 2;
    x = x < 0 ? 0 : x + side > w ? w - side : x;
    y = y < 0 ? 0 : y + side > h ? h - side : y;
    return (ParkeRect){ x, y, side, side };
}

static void write_plots(const Experiment *ex, const ClipRun *cr)
{
    char path[4200], title[160], err[256];
    const char *dir = ex->o->out;
    for (int ssim = 0; ssim < 2; ssim++) {
        snprintf(path, sizeof(path), "%s/%s-%s.png", dir, cr->name, ssim ? "ssim" : "psnr");
        snprintf(title, sizeof(title), "%s: %s, %lld frames%s", cr->name, ssim ? "SSIM" : "Y-PSNR",
                 (long long)cr->total, ex->o->best ? " (best two-pass)" : " (real time)");
        if (rd_plot_curves(path, title, ex->rows, ex->nrows, cr->name, ssim, err, sizeof(err)) < 0)
            fprintf(stderr, "parke-rd: %s\n", err);
    }
    if (cr->nstrip > 1) {
        const char *labels[RD_MAX_CODECS + 1];
        for (int i = 0; i < cr->nstrip; i++)
            labels[i] = cr->strip_label[i];
        snprintf(path, sizeof(path), "%s/%s-strip.png", dir, cr->name);
        if (rd_plot_strip(path, cr->strip, labels, cr->nstrip, strip_crop(cr), err, sizeof(err)) < 0)
            fprintf(stderr, "parke-rd: %s\n", err);
        labels[0] = "source";
        snprintf(path, sizeof(path), "%s/%s-sheet.png", dir, cr->name);
        if (cr->nsheet && rd_plot_sheet(path, cr->sheet, labels, cr->nstrip, cr->sheet_frame,
                                        cr->nsheet, strip_crop(cr), err, sizeof(err)) < 0)
            fprintf(stderr, "parke-rd: %s\n", err);
    }
}

static int write_tables(const Experiment *ex)
{
    char csv[4200], md[4200], ab[4200];
    snprintf(csv, sizeof(csv), "%s/rd.csv", ex->o->out);
    snprintf(md, sizeof(md), "%s/rd.md", ex->o->out);
    snprintf(ab, sizeof(ab), "%s/ablation.md", ex->o->out);
    if (write_csv(ex, csv) || write_md(ex, md) ||
        (ex->o->nvariants && rd_write_ablation(ab, ex->rows, ex->nrows))) {
        fprintf(stderr, "parke-rd: cannot write %s / %s%s\n", csv, md,
                ex->o->nvariants ? " / ablation.md" : "");
        return -1;
    }
    return 0;
}

/* Keep the ablation switches parke-enc takes; say which it does not. */
static void filter_ablations(Experiment *ex)
{
    Options *o = ex->o;
    int n = 0;
    for (int i = 0; i < o->nextra; i++) {
        if (!ex->parke.available || rd_parke_accepts(&ex->parke, o->extra[i] + 2))
            o->extra[n++] = o->extra[i];
        else
            fprintf(stderr, "parke-rd: parke-enc does not accept %s: ignored\n", o->extra[i]);
    }
    if (o->aus && ex->parke.available && !rd_parke_accepts(&ex->parke, "aus"))
        fprintf(stderr, "parke-rd: parke-enc does not accept --aus: ignored\n");
    else if (o->aus && n + 2 <= MAX_EXTRA)
        o->extra[n++] = "--aus", o->extra[n++] = o->aus; /* n + 2 <= MAX_EXTRA */
    for (int i = 0; i < o->nraw && n < MAX_EXTRA - 1; i++)
        o->extra[n++] = o->raw[i];
    o->extra[n] = NULL;
    o->nextra = n;
}

static int make_dirs(Experiment *ex)
{
    if (mkdir(ex->o->out, 0755) < 0 && errno != EEXIST) {
        fprintf(stderr, "parke-rd: cannot create %s: %s\n", ex->o->out, strerror(errno));
        return -1;
    }
    snprintf(ex->tmp, sizeof(ex->tmp), "%s/.rd-tmp-%ld", ex->o->out, (long)getpid());
    if (mkdir(ex->tmp, 0755) < 0) {
        fprintf(stderr, "parke-rd: cannot create %s: %s\n", ex->tmp, strerror(errno));
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    Options o = { 0 };
    Experiment ex = { .o = &o };
    int usable[RD_MAX_CODECS], nusable = 0, clips = 0;
    if (parse_args(&o, argc, argv) < 0 || make_dirs(&ex) < 0)
        return 2;
    rd_parke_probe(&ex.parke);
    filter_ablations(&ex);
    for (int c = 0; c < o.ncodecs; c++)
        nusable += usable[c] = codec_usable(&ex, o.codecs[c]);
    for (int i = optind; i < argc && nusable; i++) {
        ClipRun cr = { 0 };
        if (probe_clip(&o, argv[i], &cr) < 0) {
            ex.failures++;
            continue;
        }
        clips++;
        run_clip(&ex, &cr, usable);
        write_plots(&ex, &cr);
        for (int k = 0; k <= RD_MAX_CODECS; k++) {
            parke_picture_free(&cr.strip[k]);
            for (int r = 0; r < RD_SHEET_MAX; r++)
                parke_picture_free(&cr.sheet[k][r]);
        }
        write_tables(&ex);
    }
    int ret = write_tables(&ex);
    rmdir(ex.tmp);
    rd_parke_free(&ex.parke);
    free(ex.rows);
    rd_plot_shutdown();
    if (!nusable || !clips) {
        fprintf(stderr, "parke-rd: nothing to measure (no usable codec or clip)\n");
        return 1;
    }
    fprintf(stderr, "parke-rd: wrote %s/rd.csv, rd.md and the plots%s\n", o.out,
            ex.failures ? " (some items failed, see above)" : "");
    return ret < 0 ? 1 : 0;
}
