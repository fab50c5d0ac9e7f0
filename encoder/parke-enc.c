/*
 * parke-enc: code a person as a parke stream.
 *
 *   parke-enc --photo PHOTO --landmarks FILE.pts --script FILE -o OUT.parke
 *   parke-enc --testface [--size WxH] --script FILE -o OUT.parke
 *   parke-enc INPUT -o OUT.parke     (video mode: a clip, "-" = y4m on stdin)
 *
 * Script mode (docs/script-format.md): the photograph is the keyframe, the
 * script gives each frame's pose and action units.  The coding itself is the
 * stream writer (encoder/stream_writer.h); this program only reads inputs,
 * fits the photo, and writes files.  A video mode (tracking a camera or a
 * clip) will be another frame source feeding the same writer.
 */
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "container.h"
#include "live_encode.h"
#include "packet.h"
#include "media.h"
#include "parke/decoder.h"
#include "photo_fit.h"
#include "picture_io.h"
#include "pts.h"
#include "script.h"
#include "stream_writer.h"
#include "testface.h"

typedef struct Options {
    const char *photo, *landmarks, *script, *out, *recon, *model_path;
    const char *input, *rate_arg, *aus;   /* video mode */
    ParkeLiveSettings ls;
    int bitrate, manual;            /* manual: writer settings given, no rate control */
    int no_interp;                  /* --no-interp: no skipped frames (with the rate control:
                                       only its levels that code every frame) */
    int horizon;                    /* --setup-horizon, 0 = the rate control's default */
    int testface, tf_w, tf_h, size_set;
    int rate_num, rate_den;
    int stats, interp, extras;
    int patch;                      /* --patch: the test face's open mouth as a texture patch */
    int patch_bytes;                /* video: the mouth patch's size, 0 = --no-patch */
    int no_body;                    /* video: --no-body */
    int vertex_step_set;            /* --vertex-step given (else the mode's default) */
    ParkeStreamSettings ss;
} Options;

/* Where the output goes: a temporary file renamed into place when complete. */
typedef struct Output {
    FILE *f;
    char tmp[4096];
    const char *path;
    ParkeContainerWriter *cw;
    ParkeY4mWriter *recon;
    int recon_error;
} Output;

static void usage(FILE *f)
{
    fprintf(f,
        "usage: parke-enc (--photo PHOTO --landmarks FILE.pts | --testface) --script FILE\n"
        "                 [options] -o OUT.parke\n"
        "       parke-enc INPUT [options] -o OUT.parke\n"
        "       parke-enc --camera /dev/videoN [--size WxH] [--rate R] [options] -o OUT.parke\n"
        "Codes the person of a photograph, animated by a parameter script, as a parke stream;\n"
        "or (video mode) tracks the face of INPUT: any file libavformat opens, - for y4m on\n"
        "stdin, frame%%04d.png; raw .264 needs --rate 30000/1001.\n"
        "  --photo FILE          the keyframe photograph (PNG, JPEG, ...)\n"
        "  --landmarks FILE      its 68 iBUG landmarks (.pts)\n"
        "  --testface            instead: a face parke draws itself\n"
        "  --size WxH            size of the test face picture (default 360x288), or the\n"
        "                        wanted camera size (default 640x480)\n"
        "  --camera DEV          video mode from a V4L2 camera (YUYV or MJPEG at --size and\n"
        "                        --rate or the closest); Ctrl-C ends the stream cleanly\n"
        "  --script FILE         one frame per line (docs/script-format.md); events lost,\n"
        "                        found and resync become face_lost, face_found and an\n"
        "                        absolute group\n"
        "  --rate N[/D]          frame rate (default 25)\n"
        "  --texture av1|png     keyframe codec (default av1)\n"
        "  --texture-bytes N     AV1: largest keyframe size in bytes (default 2048; --bitrate\n"
        "                        takes less, not under 1024, when the setup would not be\n"
        "                        repaid within half the target)\n"
        "  --crf N               AV1: fixed quality 0..63 instead of a byte target\n"
        "  --group N             frames per frames packet, 1..64 (default 10)\n"
        "  --absolute-interval N an absolute (resync) group at least every N frames\n"
        "                        (default 50; 0 = only at the start and after events);\n"
        "                        --resync-interval is the same option\n"
        "  --code-every N        code every Nth frame of a group, the decoder\n"
        "                        interpolates the others (default 1: code all)\n"
        "  --skip-last           with --code-every: a group's last frame may be skipped too\n"
        "                        (the decoder holds it)\n"
        "  --repeat-setup N      resend header, model and keyframe every N frames (late joiners)\n"
        "  --reserved-messages   also write messages of reserved types, which decoders must\n"
        "                        skip (conformance streams)\n"
        "  --patch               with --testface: send the test face's open mouth as a texture\n"
        "                        patch (AV1, about 400 bytes) before the first frame\n"
        "  --pred2 pose|au|both  second-order prediction (default: first order)\n"
        "  --focal PX            perspective camera with this focal length (default orthographic)\n"
        "  --crop WxH+X+Y        send only this rectangle of the keyframe (X, Y even; the rest\n"
        "                        of the decoder's keyframe is black)\n"
        "  --model FILE          a head model file instead of the built-in one\n"
        "  --vertex-step MM      quantiser step of the specific model's vertices (default:\n"
        "                        video 1 mm, 2 mm when the rate is out of reach; else 0.25)\n"
        "  --recon OUT.y4m       write exactly what a decoder will show (- = stdout)\n"
        "video mode (ablations and speed):\n"
        "  --no-refine           landmark fit only, no analysis by synthesis\n"
        "  --one-keyframe        keep the first keyframe (no identity, cut or scene checks)\n"
        "  --refine-every N      analysis by synthesis on every Nth face frame (default 1;\n"
        "                        the frames between keep its pose correction)\n"
        "  --no-filter           no temporal filter on the fitted parameters\n"
        "  --no-interp           code every frame, none interpolated by the decoder (the\n"
        "                        rate control keeps to its levels without skipping)\n"
        "  --bitrate BITS/S      all bytes of the stream per second (default 1000; %d..%d):\n"
        "                        the setup (model, keyframe) is repaid over the file's\n"
        "                        duration, live or on a pipe over --setup-horizon; group,\n"
        "                        code-every, resync interval and AU step from a measured\n"
        "                        table, corrected each second.  --group, --code-every\n"
        "                        or --absolute-interval turn it off\n"
        "  --setup-horizon S     seconds the setup is repaid over when the duration is\n"
        "                        unknown (default 60)\n"
        "  --no-body             no body motion (the shoulders are warped with the head\n"
        "                        only; docs/renderer.md 8.5)\n"
        "  --shade               code the head's shading (the default; docs/renderer.md 8.6)\n"
        "  --no-shade            no shading of the head (its keyframe lighting stays)\n"
        "  --no-neck             no neck-base offset (the head's neck below the chin sits\n"
        "                        on the body motion alone; docs/renderer.md 8.5)\n"
        "  --neck-every N        search the neck-base offset on every N-th face frame\n"
        "                        (default 10)\n"
        "  --knots N             N body knots across the picture, each with its own motion\n"
        "                        (docs/renderer.md 8.5; 2..16, default 5; 0 = none)\n"
        "  --knot-every N        search the knots on coded frames at least N face frames\n"
        "                        apart (default 1)\n"
        "  --no-patch            no texture patch of the open mouth (docs/bitstream.md 5.10)\n"
        "  --patch-bytes N       largest size of that patch (default %d; --bitrate takes\n"
        "                        what the setup's room has left, under 250 bytes none)\n"
        "  --aus GROUPS          AU groups sent: mouth,brows,eyes,all,none (default all);\n"
        "                        the others are sent as 0\n"
        "  --stats               bits per frame and bitrate on stderr\n"
        "  -o OUT.parke          the stream (- = stdout)\n", PARKE_RATE_MIN_BPS,
        PARKE_RATE_MAX_BPS, PARKE_LIVE_PATCH_BYTES);
}

static int parse_int(const char *opt, const char *s, int lo, int hi, int *out)
{
    char *end;
    long v = strtol(s, &end, 10);
    if (*s == 0 || *end || v < lo || v > hi) {
        fprintf(stderr, "parke-enc: %s: expected an integer in [%d, %d], got '%s'\n", opt, lo, hi, s);
        return -1;
    }
    *out = (int)v;
    return 0;
}

static int parse_option(Options *o, int c, const char *arg)
{
    ParkeStreamSettings *ss = &o->ss;
    switch (c) {
    case 'p': o->photo = arg; return 0;
    case 'l': o->landmarks = arg; return 0;
    case 's': o->script = arg; return 0;
    case 'o': o->out = arg; return 0;
    case 'R': o->recon = arg; return 0;
    case 'm': o->model_path = arg; return 0;
    case 'T': o->testface = 1; return 0;
    case 'S': o->stats = 1; return 0;
    case 'L': o->ss.skip_last = 1; return 0;
    case 'X': o->extras = 1; return 0;
    case 'Q': o->patch = 1; return 0;
    case 'G': o->patch_bytes = 0; return 0;
    case 'D': o->no_body = 1; o->ls.body = 0; return 0;
    case 'W': o->ls.shade = 0; return 0;
    case 'w': o->ls.shade = 1; return 0;
    case 'k': o->ls.neck = 0; return 0;
    case 'n': return parse_int("--neck-every", arg, 1, 1000, &o->ls.neck_every);
    case 'U':
        if (parse_int("--knots", arg, 0, PARKE_MAX_BODY_KNOTS, &o->ls.knots) < 0 || o->ls.knots == 1) {
            fprintf(stderr, "parke-enc: --knots takes 0 or 2..%d\n", PARKE_MAX_BODY_KNOTS);
            return -1;
        }
        return 0;
    case 'Y': return parse_int("--knot-every", arg, 1, 1000, &o->ls.knot_every);
    case 'J': return parse_int("--patch-bytes", arg, 100, 1 << 16, &o->patch_bytes);
    case 'N': o->ls.refine_every = 0; return 0;
    case 'K': o->ls.identity_check = 0; o->ls.cut_diff = 0; o->ls.scene_frames = 0; return 0;
    case 'E': return parse_int("--refine-every", arg, 1, 1 << 20, &o->ls.refine_every);
    case 'F': o->ls.track.smooth = 0; return 0;
    case 'I': o->ss.code_every = 1; o->no_interp = 1; return 0;
    case 'B': return parse_int("--bitrate", arg, PARKE_RATE_MIN_BPS, PARKE_RATE_MAX_BPS, &o->bitrate);
    case 'A': o->aus = arg; return 0;
    case 'H': return parse_int("--setup-horizon", arg, 1, 1 << 20, &o->horizon);
    case 'C': o->input = arg; o->ls.camera = 1; return 0;
    case 'u': return parse_int("--repeat-setup", arg, 0, 1 << 30, &o->ss.repeat_setup);
    case 'V': {
        char *end;
        double mm = strtod(arg, &end);
        if (*arg == 0 || *end || !(mm * 65536 >= 1 && mm * 65536 <= PARKE_MAX_VERTEX_STEP)) {
            fprintf(stderr, "parke-enc: --vertex-step: expected millimetres in [1/65536, %d], "
                    "got '%s'\n", PARKE_MAX_VERTEX_STEP >> 16, arg);
            return -1;
        }
        ss->vertex_step = (int)lround(mm * 65536);
        o->vertex_step_set = 1;
        return 0;
    }
    case 'b': ss->texture.target_bytes = 0; return parse_int("--texture-bytes", arg, 1, 1 << 20, &ss->texture.target_bytes);
    case 'q': ss->texture.target_bytes = 0; return parse_int("--crf", arg, 0, 63, &ss->texture.crf);
    case 'g': o->manual = 1; return parse_int("--group", arg, 1, 64, &ss->group_frames);
    case 'a': o->manual = 1; return parse_int("--absolute-interval", arg, 0, 1 << 30, &ss->absolute_interval);
    case 'e': o->manual = 1; return parse_int("--code-every", arg, 1, 64, &ss->code_every);
    case 'f': {
        int px;
        if (parse_int("--focal", arg, 0, 32767, &px) < 0)
            return -1;
        ss->focal_q16 = o->ls.focal_q16 = px << 16;
        return 0;
    }
    case 'x':
        if (!strcmp(arg, "av1")) ss->texture.codec = PARKE_TEXTURE_AV1;
        else if (!strcmp(arg, "png")) ss->texture.codec = PARKE_TEXTURE_PNG;
        else break;
        return 0;
    case 'P':
        if (!strcmp(arg, "pose")) ss->seq_flags = PARKE_SEQ_FLAG_PRED2_POSE;
        else if (!strcmp(arg, "au")) ss->seq_flags = PARKE_SEQ_FLAG_PRED2_AU;
        else if (!strcmp(arg, "both")) ss->seq_flags = PARKE_SEQ_FLAG_PRED2_POSE | PARKE_SEQ_FLAG_PRED2_AU;
        else break;
        return 0;
    case 'c':
        if (sscanf(arg, "%dx%d+%d+%d", &o->ss.crop_w, &o->ss.crop_h, &o->ss.crop_x, &o->ss.crop_y) == 4 &&
            o->ss.crop_w >= 16 && o->ss.crop_h >= 16 && o->ss.crop_x >= 0 && o->ss.crop_y >= 0 &&
            !((o->ss.crop_x | o->ss.crop_y) & 1))
            return 0;
        break;
    case 'z':
        if (sscanf(arg, "%dx%d", &o->tf_w, &o->tf_h) == 2 && o->tf_w >= 64 && o->tf_h >= 64 &&
            o->tf_w <= 4096 && o->tf_h <= 4096) {
            o->size_set = 1;
            return 0;
        }
        break;
    case 'r':
        o->rate_arg = arg;
        if (sscanf(arg, "%d/%d", &o->rate_num, &o->rate_den) >= 1 && o->rate_num >= 1 &&
            o->rate_num <= 65535 && o->rate_den >= 1 && o->rate_den <= 65535)
            return 0;
        break;
    default:
        return -1;
    }
    fprintf(stderr, "parke-enc: bad value '%s' (--help)\n", arg);
    return -1;
}

static int parse_args(int argc, char **argv, Options *o)
{
    static const struct option longopts[] = {
        { "photo", 1, 0, 'p' }, { "landmarks", 1, 0, 'l' }, { "script", 1, 0, 's' },
        { "recon", 1, 0, 'R' }, { "model", 1, 0, 'm' }, { "testface", 0, 0, 'T' },
        { "stats", 0, 0, 'S' }, { "texture-bytes", 1, 0, 'b' }, { "crf", 1, 0, 'q' },
        { "group", 1, 0, 'g' }, { "absolute-interval", 1, 0, 'a' }, { "code-every", 1, 0, 'e' },
        { "texture", 1, 0, 'x' }, { "pred2", 1, 0, 'P' }, { "size", 1, 0, 'z' },
        { "skip-last", 0, 0, 'L' }, { "reserved-messages", 0, 0, 'X' }, { "patch", 0, 0, 'Q' },
        { "no-patch", 0, 0, 'G' }, { "patch-bytes", 1, 0, 'J' }, { "no-body", 0, 0, 'D' },
        { "no-shade", 0, 0, 'W' }, { "shade", 0, 0, 'w' },
        { "no-neck", 0, 0, 'k' }, { "neck-every", 1, 0, 'n' },
        { "knots", 1, 0, 'U' }, { "knot-every", 1, 0, 'Y' },
        { "repeat-setup", 1, 0, 'u' }, { "rate", 1, 0, 'r' }, { "focal", 1, 0, 'f' },
        { "crop", 1, 0, 'c' }, { "resync-interval", 1, 0, 'a' }, { "help", 0, 0, 'h' },
        { "one-keyframe", 0, 0, 'K' }, { "no-refine", 0, 0, 'N' }, { "refine-every", 1, 0, 'E' }, { "no-filter", 0, 0, 'F' },
        { "no-interp", 0, 0, 'I' }, { "aus", 1, 0, 'A' }, { "bitrate", 1, 0, 'B' },
        { "camera", 1, 0, 'C' }, { "setup-horizon", 1, 0, 'H' }, { "vertex-step", 1, 0, 'V' },
        { 0, 0, 0, 0 }
    };
    memset(o, 0, sizeof(*o));
    o->rate_num = 25;
    o->rate_den = 1;
    o->tf_w = 360;
    o->tf_h = 288;
    o->patch_bytes = PARKE_LIVE_PATCH_BYTES;
    parke_stream_writer_default_settings(&o->ss);
    parke_live_default_settings(&o->ls);
    int c;
    while ((c = getopt_long(argc, argv, "o:h", longopts, NULL)) != -1) {
        if (c == 'h') {
            usage(stdout);
            exit(0);
        }
        if (c == '?' || parse_option(o, c, optarg) < 0)
            return -1;
    }
    int video = !o->script && !o->photo && !o->landmarks && !o->testface && o->out;
    if (video && (o->ls.camera ? optind == argc : optind == argc - 1)) {
        if (!o->ls.camera)
            o->input = argv[optind];
        o->ls.camera_w = o->size_set ? o->tf_w : 0;
        o->ls.camera_h = o->size_set ? o->tf_h : 0;
        if (o->manual && o->bitrate) {
            fprintf(stderr, "parke-enc: --bitrate and --group/--code-every/--absolute-interval "
                    "exclude each other\n");
            return -1;
        }
        if (!o->bitrate)
            o->bitrate = 1000;
        if (!o->vertex_step_set)
            o->ss.vertex_step = PARKE_LIVE_VERTEX_STEP;
        return 0;
    }
    if (o->bitrate) {
        fprintf(stderr, "parke-enc: --bitrate is for the video mode\n");
        return -1;
    }
    if (o->patch && !o->testface) {
        fprintf(stderr, "parke-enc: --patch draws the test face's open mouth: it needs --testface\n");
        return -1;
    }
    if (optind != argc || !o->out || !o->script ||
        (o->testface ? o->photo != NULL : !o->photo || !o->landmarks)) {
        fprintf(stderr, "parke-enc: need --photo and --landmarks (or --testface), --script and -o (--help)\n");
        return -1;
    }
    return 0;
}

static int write_cb(void *opaque, const uint8_t *buf, size_t n)
{
    return fwrite(buf, 1, n, ((Output *)opaque)->f) == n ? 0 : PARKE_ERR(EIO);
}

static int packet_cb(void *opaque, const uint8_t *packet, size_t size)
{
    return parke_container_write(((Output *)opaque)->cw, packet, size);
}

static int recon_cb(void *opaque, const ParkeReconFrame *f)
{
    Output *out = opaque;
    return out->recon ? parke_y4m_write(out->recon, f->pic) : 0;
}

static int output_open(Output *out, const Options *o)
{
    out->path = o->out;
    if (!strcmp(o->out, "-")) {
        out->f = stdout;
    } else {
        snprintf(out->tmp, sizeof(out->tmp), "%s.tmp", o->out);
        if (!(out->f = fopen(out->tmp, "wb"))) {
            fprintf(stderr, "parke-enc: cannot write %s\n", out->tmp);
            return PARKE_ERR(EIO);
        }
    }
    int ret = parke_container_writer_open(&out->cw, write_cb, out);
    if (ret < 0)
        fprintf(stderr, "parke-enc: %s: %s\n", o->out, parke_strerror(ret));
    return ret;
}

/* commit: rename the finished file into place; else remove it. */
static int output_close(Output *out, int commit)
{
    parke_container_writer_close(&out->cw);
    int ret = 0;
    if (out->f && out->f != stdout) {
        if (fclose(out->f) != 0)
            ret = PARKE_ERR(EIO);
        if (commit && ret == 0 && rename(out->tmp, out->path) != 0)
            ret = PARKE_ERR(EIO);
        if (!commit || ret < 0)
            remove(out->tmp);
    } else if (out->f && fflush(out->f) != 0) {
        ret = PARKE_ERR(EIO);
    }
    if (out->recon && parke_y4m_close(&out->recon, commit && ret == 0) < 0)
        ret = PARKE_ERR(EIO);
    return ret;
}

/* The keyframe photo and its fit. */
typedef struct Source {
    const ParkeModel *generic;
    ParkeModel *loaded;
    ParkePicture photo;
    ParkePhotoFit pf;
    ParkeScript script;
    int testface;
    ParkePicture photo2;        /* the keyframe of a script's `keyframe` line (test face) */
    ParkePhotoFit pf2;
    const ParkePhotoFit *cur;   /* the fit in force */
} Source;

static int source_open(Source *src, const Options *o)
{
    char err[512];
    float lm[PARKE_NUM_LANDMARKS][2];
    int ret;
    src->generic = parke_model_builtin();
    src->testface = o->testface;
    src->cur = &src->pf;
    if (o->model_path) {
        if ((ret = parke_model_load(o->model_path, &src->loaded, err, sizeof(err))) < 0) {
            fprintf(stderr, "parke-enc: %s\n", err);
            return ret;
        }
        src->generic = src->loaded;
    }
    if (!src->generic) {
        fprintf(stderr, "parke-enc: the built-in head model does not load\n");
        return PARKE_ERR_DATA;
    }
    if (o->testface) {
        if ((ret = parke_testface_draw(src->generic, o->tf_w, o->tf_h, NULL, &src->photo, lm)) < 0) {
            fprintf(stderr, "parke-enc: cannot draw the test face: %s\n", parke_strerror(ret));
            return ret;
        }
    } else if ((ret = parke_pts_load(o->landmarks, lm, err, sizeof(err))) < 0 ||
               (ret = parke_image_load(o->photo, &src->photo, err, sizeof(err))) < 0) {
        fprintf(stderr, "parke-enc: %s\n", err);
        return ret;
    }
    /* a photograph is fitted with the stream's camera; the test face is drawn
     * by an orthographic one (common/testface.h) */
    double focal = o->testface ? 0 : o->ss.focal_q16 / 65536.0;
    if ((ret = parke_photo_fit(src->generic, src->photo.w, src->photo.h, lm, PARKE_FIT_INTERP_SPRING,
                               focal, &src->pf, err, sizeof(err))) < 0) {
        fprintf(stderr, "parke-enc: %s: %s\n", o->testface ? "test face" : o->landmarks, err);
        return ret;
    }
    ParkeScriptFrame start;
    parke_photo_fit_start(&src->pf, &start);
    if ((ret = parke_script_load(o->script, src->pf.specific, &start, &src->script, err, sizeof(err))) < 0)
        fprintf(stderr, "parke-enc: %s\n", err);
    return ret;
}

static void source_close(Source *src)
{
    parke_script_free(&src->script);
    parke_photo_fit_free(&src->pf);
    parke_photo_fit_free(&src->pf2);
    parke_picture_free(&src->photo2);
    parke_model_free(&src->loaded);
    parke_picture_free(&src->photo);
}

/* Messages of reserved types (5.1): unfragmented (types 0 and 9) and a
 * fragmented one of a later version (type 10). */
static int send_reserved(ParkeStreamWriter *w)
{
    static uint8_t junk[2500];
    for (size_t i = 0; i < sizeof(junk); i++)
        junk[i] = (uint8_t)(i * 37 + (i >> 3));
    int ret = parke_stream_writer_send_raw(w, 0, junk, 40);
    if (ret >= 0)
        ret = parke_stream_writer_send_raw(w, 10, junk, sizeof(junk));
    if (ret >= 0)
        ret = parke_stream_writer_send_raw(w, 9, junk, 300);
    return ret;
}

/* A script's `keyframe` line: with --testface the test face drawn turned,
 * smaller and off-centre (another "person", whose keyframe scale also makes
 * a new sequence header), with --photo the photo again. */
/* A script line's shading in the renderer's units (common/render.h, §8.6). */
static void script_shade(const ParkeScriptFrame *sf, int32_t shade[4])
{
    shade[0] = (int32_t)lrint((sf->shade_gain - 1) * 65536);
    shade[1] = (int32_t)lrint(sf->shade_gx / 100 * 65536);
    shade[2] = (int32_t)lrint(sf->shade_gy / 100 * 65536);
    shade[3] = (int32_t)lrint(sf->shade_offset * 16);   /* the script's ranges fit (script.c) */
}

static int script_keyframe(ParkeStreamWriter *w, Source *src, const Options *o)
{
    char err[512];
    int ret = 0;
    if (src->testface && !src->photo2.data[0]) {
        float lm[PARKE_NUM_LANDMARKS][2];
        int pw = src->photo.w, ph = src->photo.h;
        ParkePosef pose = { .yaw = 0.15, .pitch = 0.05, .roll = 0.04, .tx = pw * 0.55,
                            .ty = ph * 0.47, .scale = 0.25 * pw / 90.0 };
        if ((ret = parke_testface_draw(src->generic, pw, ph, &pose, &src->photo2, lm)) < 0 ||
            (ret = parke_photo_fit(src->generic, pw, ph, lm, PARKE_FIT_INTERP_SPRING, 0,
                                   &src->pf2, err, sizeof(err))) < 0) {
            fprintf(stderr, "parke-enc: the second test face: %s\n", parke_strerror(ret));
            return ret;
        }
    }
    src->cur = src->testface ? &src->pf2 : &src->pf;
    ParkeStreamInput in = { .generic = src->generic, .specific = src->cur->specific,
                            .keyframe = src->testface ? &src->photo2 : &src->photo,
                            .key_pose = src->cur->pose, .key_au = src->cur->au,
                            .rate_num = o->rate_num, .rate_den = o->rate_den };
    if ((ret = parke_stream_writer_new_keyframe(w, &in, NULL, err, sizeof(err))) < 0)
        fprintf(stderr, "parke-enc: new keyframe: %s\n", err);
    return ret;
}

/* The rectangle around landmarks 48-67 (the mouth), 4 px of margin, even
 * corner, at least 16 x 16, inside the w x h frame. */
static void mouth_rect(const float lm[PARKE_NUM_LANDMARKS][2], int w, int h, int rect[4])
{
    float x0 = lm[48][0], y0 = lm[48][1], x1 = x0, y1 = y0;
    for (int i = 49; i < 68; i++) {
        x0 = fminf(x0, lm[i][0]), x1 = fmaxf(x1, lm[i][0]);
        y0 = fminf(y0, lm[i][1]), y1 = fmaxf(y1, lm[i][1]);
    }
    int xa = ((int)x0 - 4) & ~1, ya = ((int)y0 - 4) & ~1, xb = (int)x1 + 5, yb = (int)y1 + 5;
    xa = xa < 0 ? 0 : xa > w - 16 ? (w - 16) & ~1 : xa;
    ya = ya < 0 ? 0 : ya > h - 16 ? (h - 16) & ~1 : ya;
    xb = xb > w ? w : xb < xa + 16 ? xa + 16 : xb;
    yb = yb > h ? h : yb < ya + 16 ? ya + 16 : yb;
    rect[0] = xa, rect[1] = ya, rect[2] = xb - xa, rect[3] = yb - ya;
}

/* --patch: the test face drawn with its mouth wide open (AU25 = AU26 = 1)
 * where the keyframe was drawn, its mouth rectangle sent as a texture patch
 * at the keyframe's pose with those AUs. */
static int send_testface_patch(ParkeStreamWriter *w, const Source *src)
{
    int32_t au[PARKE_MAX_UNITS] = { 0 }, key_au[PARKE_MAX_UNITS];
    int u25 = parke_model_find_unit(src->generic, "AU25"), u26 = parke_model_find_unit(src->generic, "AU26");
    if (u25 < 0 || u26 < 0 || src->pf.nau > PARKE_MAX_UNITS)
        return PARKE_ERR(EINVAL);
    au[u25] = au[u26] = 4096;
    memcpy(key_au, src->pf.au, sizeof(key_au));
    key_au[u25] = key_au[u26] = 4096;
    ParkePicture open;
    float lm[PARKE_NUM_LANDMARKS][2];
    int ret = parke_testface_draw_au(src->generic, src->photo.w, src->photo.h, NULL, au, src->pf.nau,
                                     &open, lm);
    if (ret < 0)
        return ret;
    int rect[4];
    mouth_rect(lm, open.w, open.h, rect);
    ParkeTextureSettings ts;
    parke_texture_default_settings(&ts);
    ts.target_bytes = 400;
    char err[256];
    if ((ret = parke_stream_writer_send_patch(w, &open, rect, &src->pf.pose, key_au, &ts, err,
                                              sizeof(err))) < 0)
        fprintf(stderr, "parke-enc: texture patch: %s\n", err);
    parke_picture_free(&open);
    return ret;
}

/* Script frames -> writer frames; `lost` starts an absence that `found` or
 * `keyframe` ends. */
static int run_script(ParkeStreamWriter *w, Source *src, const Options *o)
{
    int absent = 0, ret = o->extras ? send_reserved(w) : 0;
    if (ret >= 0 && o->patch)
        ret = send_testface_patch(w, src);
    int32_t au[PARKE_MAX_UNITS];
    for (size_t i = 0; i < src->script.nframes && ret >= 0; i++) {
        const ParkeScriptFrame *sf = &src->script.frames[i];
        ParkeStreamFrame f = { .au = au };
        if (sf->event == PARKE_SCRIPT_EVENT_LOST)
            absent = 1;
        else if (sf->event == PARKE_SCRIPT_EVENT_FOUND)
            absent = 0;
        else if (sf->event == PARKE_SCRIPT_EVENT_RESYNC)
            f.flags |= PARKE_STREAM_RESYNC;
        else if (sf->event == PARKE_SCRIPT_EVENT_KEYFRAME && (ret = script_keyframe(w, src, o)) < 0)
            return ret;
        if (sf->event == PARKE_SCRIPT_EVENT_KEYFRAME)
            absent = 0;
        if (absent) {
            f.flags = PARKE_STREAM_FACE_ABSENT;
            f.lost_reason = PARKE_FACE_LOST_NO_FACE;
        }
        parke_photo_fit_params(src->cur, sf, &f.pose, au);
        f.body[0] = (int32_t)lrint(sf->body_dx * 65536);
        f.body[1] = (int32_t)lrint(sf->body_dy * 65536);
        f.body[2] = (int32_t)lrint((sf->body_zoom - 1) * 65536);
        f.body[3] = (int32_t)lrint(sf->neck_dx * 65536);
        f.body[4] = (int32_t)lrint(sf->neck_dy * 65536);
        script_shade(sf, f.shade);
        for (int c = 0; c < PARKE_KNOT_PARAMS; c++)
            f.knot[c] = (int32_t)lrint(sf->knot[c] * 65536);
        ret = parke_stream_writer_frame(w, &f);
    }
    return ret < 0 ? ret : parke_stream_writer_finish(w);
}

static void print_stats(const ParkeStreamWriter *w, const Options *o)
{
    const ParkeStreamStats *st = parke_stream_writer_stats(w);
    double frames = st->frames ? (double)st->frames : 1, fps = (double)o->rate_num / o->rate_den;
    double payload = 8.0 * st->frames_payload_bytes / frames, packets = 8.0 * st->frames_packet_bytes / frames;
    uint64_t total = 8 + st->setup_bytes + st->frames_packet_bytes + st->other_bytes;
    fprintf(stderr,
            "parke-enc: %llu frames (%llu coded, %llu skipped, %llu without face), %llu groups "
            "(%llu absolute)\n"
            "parke-enc: frame parameters: %.1f bits/frame payload, %.1f bits/frame with packets "
            "= %.3f kbit/s at %.2f fps\n"
            "parke-enc: setup %llu bytes (keyframe texture %llu, model vertex step %g mm), total "
            "%llu bytes in %llu packets\n",
            (unsigned long long)st->frames, (unsigned long long)st->coded,
            (unsigned long long)st->skipped, (unsigned long long)st->absent,
            (unsigned long long)st->groups, (unsigned long long)st->absolute_groups, payload, packets,
            packets * fps / 1000, fps, (unsigned long long)st->setup_bytes,
            (unsigned long long)st->texture_bytes,
            parke_stream_writer_header(w)->vertex_step / 65536.0, (unsigned long long)total,
            (unsigned long long)st->packets);
}

static int encode(const Options *o, Source *src, Output *out)
{
    char err[512];
    ParkeStreamSettings ss = o->ss;
    if (o->recon) {
        ss.recon = recon_cb;
        ss.recon_opaque = out;
        if (parke_y4m_open(&out->recon, o->recon, src->photo.w, src->photo.h, o->rate_num,
                           o->rate_den, err, sizeof(err)) < 0) {
            fprintf(stderr, "parke-enc: %s\n", err);
            return PARKE_ERR(EIO);
        }
    }
    ParkeStreamInput in = { .generic = src->generic, .specific = src->pf.specific,
                            .keyframe = &src->photo, .key_pose = src->pf.pose, .key_au = src->pf.au,
                            .rate_num = o->rate_num, .rate_den = o->rate_den };
    for (size_t i = 0; i < src->script.nframes; i++) {   /* a script that moves the body */
        const ParkeScriptFrame *sf = &src->script.frames[i];
        if (sf->body_dx != 0 || sf->body_dy != 0 || sf->body_zoom != 1)
            ss.seq_flags |= PARKE_SEQ_FLAG_BODY;
        if (sf->neck_dx != 0 || sf->neck_dy != 0)   /* one that moves the neck base */
            ss.seq_flags |= PARKE_SEQ_FLAG_BODY | PARKE_SEQ_FLAG_NECK;
        if (sf->shade_gain != 1 || sf->shade_gx != 0 || sf->shade_gy != 0 || sf->shade_offset != 0)
            ss.seq_flags |= PARKE_SEQ_FLAG_SHADE;
        for (int j = 0; j < 16; j++)   /* knots: as many as the highest one moved, 2 at least */
            if (sf->knot[2 * j] != 0 || sf->knot[2 * j + 1] != 0) {
                ss.seq_flags |= PARKE_SEQ_FLAG_BODY | PARKE_SEQ_FLAG_KNOTS;
                ss.knots = j + 1 > ss.knots ? (j + 1 > 2 ? j + 1 : 2) : ss.knots;
            }
    }
    ParkeStreamWriter *w;
    int ret = parke_stream_writer_open(&w, &ss, &in, packet_cb, out, err, sizeof(err));
    if (ret < 0) {
        fprintf(stderr, "parke-enc: %s\n", err);
        return ret;
    }
    if ((ret = run_script(w, src, o)) < 0)
        fprintf(stderr, "parke-enc: %s: %s\n", o->out, parke_strerror(ret));
    else if (o->stats)
        print_stats(w, o);
    parke_stream_writer_close(&w);
    return ret;
}

/* The rate controller for --bitrate: it drives skip, resync and the AU step
 * per frame, so the writer codes every frame it is given and never resyncs
 * on its own. */
static int rate_open(const Options *o, const ParkeMediaInfo *mi, ParkeStreamSettings *ss,
                     ParkeRateControl **rc)
{
    *rc = NULL;
    if (o->manual)
        return 0;
    ParkeRateSettings rs;
    parke_rate_default_settings(&rs);
    rs.bits_per_second = o->bitrate;
    rs.fps = (double)mi->rate_num / mi->rate_den;
    rs.no_skip = o->no_interp;
    rs.duration = o->ls.camera ? 0 : mi->duration;
    /* the default estimate is for the default 2 KB keyframe */
    if (ss->texture.codec == PARKE_TEXTURE_AV1 && ss->texture.target_bytes > 0)
        rs.setup_bytes += ss->texture.target_bytes - 2048;
    if (o->horizon)
        rs.horizon = o->horizon;
    /* a setup the budget cannot repay: a smaller keyframe texture (the
     * patch is sized by the live encoder from the setup as coded) */
    if (ss->texture.codec == PARKE_TEXTURE_AV1 && ss->texture.target_bytes > 0)
        ss->texture.target_bytes = parke_rate_texture_bytes(&rs, ss->texture.target_bytes,
                                                            o->patch_bytes);
    int ret = parke_rate_control_new(rc, &rs);
    if (ret < 0) {
        fprintf(stderr, "parke-enc: --bitrate %d at %.3f fps: %s\n", o->bitrate, rs.fps,
                parke_strerror(ret));
        return ret;
    }
    /* out of reach: the least setup, a coarser model too */
    if (!o->vertex_step_set && parke_rate_control_out_of_reach(*rc))
        ss->vertex_step = PARKE_LIVE_VERTEX_STEP_LEAST;
    ss->group_frames = parke_rate_control_group(*rc);
    ss->code_every = 1;
    ss->absolute_interval = 0;
    return 0;
}

static void print_rate(const ParkeRateControl *rc, const ParkeStreamWriter *w, const Options *o)
{
    const ParkeStreamStats *st = parke_stream_writer_stats(w);
    double secs = st->frames ? (double)st->frames * o->rate_den / o->rate_num : 1;
    uint64_t total = 8 + st->setup_bytes + st->frames_packet_bytes + st->other_bytes;
    if (rc) {
        const ParkeRateStats *rs = parke_rate_control_stats(rc);
        const ParkeRateLevel *l = parke_rate_control_level(rc);
        fprintf(stderr, "parke-enc: --bitrate %d (all bytes; setup %.0f bytes repaid, parameters' "
                "share now %.0f bit/s)%s%s: group %d, levels %d..%d, %lld down / %lld up in %lld s; "
                "last: code-every %d, resync %d, AU step %d/4096\n", o->bitrate, rs->setup_bytes,
                rs->param_bps, rs->below_table ? ", below the cheapest level" : "",
                parke_rate_control_out_of_reach(rc) ? ", out of reach for this length (least "
                "texture, no patch)" : "",
                parke_rate_control_group(rc), rs->lowest, rs->highest, (long long)rs->moves_down,
                (long long)rs->moves_up, (long long)rs->seconds, l->code_every,
                l->absolute_interval, l->au_step);
    }
    fprintf(stderr, "parke-enc: parameters %.3f kbit/s (frames + face_lost/found packets), "
            "all bytes %.3f kbit/s over %.2f s\n",
            8.0 * (double)(st->frames_packet_bytes + st->other_bytes) / secs / 1000,
            8.0 * (double)total / secs / 1000, secs);
}

static volatile sig_atomic_t stop_flag;

static void on_sigint(int sig)
{
    (void)sig;
    stop_flag = 1;
}

/* The keyframes sent, with the input frame each was taken from and why. */
static void print_keyframes(const ParkeLiveEncodeStats *st)
{
    static const char *why[] = { "start", "another person", "scene change" };
    fprintf(stderr, "parke-enc: %lld keyframes sent:", (long long)st->keyframes);
    for (int64_t i = 0; i < st->keyframes && i < PARKE_LIVE_MAX_KEYS_LISTED; i++)
        fprintf(stderr, "%s input frame %lld (%s)", i ? "," : "", (long long)st->key_list[i],
                why[st->key_reason[i] >= 0 && st->key_reason[i] <= 2 ? st->key_reason[i] : 0]);
    fprintf(stderr, "%s\n", st->keyframes > PARKE_LIVE_MAX_KEYS_LISTED ? ", ..." : "");
}

/* Video mode: live analysis into the same writer (encoder/live_encode.h). */
static int encode_video(Options *o, Output *out)
{
    char err[512];
    ParkeLiveEncoder *e;
    uint64_t mask = ~(uint64_t)0;
    int ret = o->aus ? parke_live_au_groups(parke_model_builtin(), o->aus, &mask, err,
                                            sizeof(err)) : 0;
    if (ret >= 0)
        ret = parke_live_encoder_open(&e, o->input, o->rate_arg, &o->ls, err, sizeof(err));
    if (ret < 0) {
        fprintf(stderr, "parke-enc: %s\n", err);
        return ret;
    }
    parke_live_encoder_set_aus(e, mask);
    const ParkeMediaInfo *mi = parke_live_encoder_info(e);
    o->rate_num = mi->rate_num;
    o->rate_den = mi->rate_den;
    ParkeStreamSettings ss = o->ss;
    if (!o->no_body)
        ss.seq_flags |= PARKE_SEQ_FLAG_BODY;
    if (o->ls.shade)
        ss.seq_flags |= PARKE_SEQ_FLAG_SHADE;
    if (!o->no_body && o->ls.neck)
        ss.seq_flags |= PARKE_SEQ_FLAG_NECK;
    if (!o->no_body && o->ls.knots) {
        ss.seq_flags |= PARKE_SEQ_FLAG_KNOTS;
        ss.knots = o->ls.knots;
    }
    ParkeRateControl *rc;
    parke_live_encoder_set_patch(e, o->patch_bytes);
    if ((ret = rate_open(o, mi, &ss, &rc)) < 0) {
        parke_live_encoder_close(&e);
        return ret;
    }
    parke_live_encoder_set_rate(e, rc);
    if (o->ls.camera) {
        parke_live_encoder_set_stop(e, &stop_flag);
        signal(SIGINT, on_sigint);
    }
    if (o->recon) {
        ss.recon = recon_cb;
        ss.recon_opaque = out;
        ret = parke_y4m_open(&out->recon, o->recon, mi->w, mi->h, mi->rate_num, mi->rate_den,
                             err, sizeof(err));
    }
    if (ret >= 0 && (ret = parke_live_encoder_run(e, &ss, packet_cb, out, err, sizeof(err))) >= 0 &&
        o->stats) {
        const ParkeLiveEncodeStats *st = parke_live_encoder_stats(e);
        fprintf(stderr, "parke-enc: keyframe = input frame %lld (score %.2f); %lld frames before "
                "the first face (shown as the keyframe); analysis %.1f frames/s, %lld of %lld face "
                "frames refined, %.2f renders/frame\n", (long long)st->key_index,
                st->key_score.total, (long long)st->before_face,
                st->analysis_s > 0 ? st->frames / st->analysis_s : 0, (long long)st->refined,
                (long long)st->faces, st->faces ? (double)st->renders / st->faces : 0);
        print_keyframes(st);
        if (st->patches)
            fprintf(stderr, "parke-enc: texture patch of the open mouth from input frame %lld, "
                    "%llu bytes\n", (long long)st->patch_index,
                    (unsigned long long)parke_stream_writer_stats(parke_live_encoder_writer(e))->patch_bytes);
        print_stats(parke_live_encoder_writer(e), o);
        print_rate(rc, parke_live_encoder_writer(e), o);
    }
    if (ret < 0)
        fprintf(stderr, "parke-enc: %s: %s\n", o->input, err);
    parke_live_encoder_close(&e);
    parke_rate_control_free(&rc);
    return ret;
}

int main(int argc, char **argv)
{
    Options o;
    if (parse_args(argc, argv, &o) < 0)
        return 2;
    if (o.input) {
        Output vout = { 0 };
        int vret = output_open(&vout, &o);
        if (vret >= 0)
            vret = encode_video(&o, &vout);
        int vc = output_close(&vout, vret >= 0);
        if (vret >= 0 && vc < 0)
            fprintf(stderr, "parke-enc: %s: write error\n", o.out);
        else if (vret >= 0 && strcmp(o.out, "-"))
            fprintf(stderr, "parke-enc: wrote %s\n", o.out);
        return vret < 0 || vc < 0 ? 1 : 0;
    }
    Source src = { 0 };
    Output out = { 0 };
    int ret = source_open(&src, &o);
    if (ret >= 0 && (ret = output_open(&out, &o)) >= 0)
        ret = encode(&o, &src, &out);
    int cret = output_close(&out, ret >= 0);
    if (ret >= 0 && cret < 0) {
        fprintf(stderr, "parke-enc: %s: write error\n", o.out);
        ret = cret;
    }
    if (ret >= 0 && strcmp(o.out, "-"))
        fprintf(stderr, "parke-enc: wrote %s\n", o.out);
    source_close(&src);
    return ret < 0 ? 1 : 0;
}
