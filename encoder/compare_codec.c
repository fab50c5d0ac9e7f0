#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <libavcodec/avcodec.h>
#include <libavutil/opt.h>

#include "compare_codec.h"
#include "av_quiet.h"

/* One keyframe for the whole clip, as in a call (keyframes on request only). */
#define GOP_FRAMES 100000
/* Frames an encoder may hold before it emits their packets (look-ahead). */
#define MAX_QUEUE 256

typedef struct CodecInfo {
    const char *alias, *encoder;
    const char *decoders[3]; /* by preference; the default decoder of the id after them */
} CodecInfo;

static const CodecInfo codecs[] = {
    { "av1", "libaom-av1", { "libdav1d", "libaom-av1", NULL } },
    { "vp9", "libvpx-vp9", { "vp9", "libvpx-vp9", NULL } },
    { "x264", "libx264", { "h264", NULL, NULL } },
};

static const CodecInfo *codec_info(const char *name)
{
    for (size_t i = 0; name && i < sizeof(codecs) / sizeof(codecs[0]); i++)
        if (!strcmp(name, codecs[i].alias) || !strcmp(name, codecs[i].encoder))
            return &codecs[i];
    return NULL;
}

static const AVCodec *find_decoder(const CodecInfo *ci, const AVCodec *enc)
{
    for (int i = 0; i < 3 && ci->decoders[i]; i++) {
        const AVCodec *d = avcodec_find_decoder_by_name(ci->decoders[i]);
        if (d)
            return d;
    }
    return avcodec_find_decoder(enc->id);
}

int parke_compare_available(const char *codec, char *err, size_t errlen)
{
    const CodecInfo *ci = codec_info(codec);
    if (!ci) {
        snprintf(err, errlen, "unknown codec '%s' (av1, vp9, x264)", codec ? codec : "");
        return PARKE_ERR(EINVAL);
    }
    const AVCodec *enc = avcodec_find_encoder_by_name(ci->encoder);
    if (!enc) {
        snprintf(err, errlen, "%s: this FFmpeg build has no %s encoder", ci->alias, ci->encoder);
        return PARKE_ERR_UNSUPPORTED;
    }
    if (!find_decoder(ci, enc)) {
        snprintf(err, errlen, "%s: this FFmpeg build has no decoder for it", ci->alias);
        return PARKE_ERR_UNSUPPORTED;
    }
    return 0;
}

void parke_compare_default_settings(ParkeCompareSettings *s)
{
    *s = (ParkeCompareSettings){ .codec = "av1", .bitrate = 10000, .rate_num = 25,
                                 .rate_den = 1, .tmp_dir = "/tmp" };
}

static double cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* State of one run (one pass of the encoder, or the final pass). */
typedef struct Run {
    const ParkeCompareSettings *s;
    const CodecInfo *ci;
    int pass;                   /* 0: single pass, 1: first of two, 2: second of two */
    char stats_path[4096];      /* x264's statistics file */
    char *stats;                /* libaom/libvpx first-pass statistics (base64) */
    AVCodecContext *enc, *dec;
    AVFrame *frame, *dframe;
    AVPacket *pkt;
    ParkePicture queue[MAX_QUEUE]; /* source copies waiting for their decoded frame */
    int64_t qindex[MAX_QUEUE];
    int qhead, qlen;
    ParkePicture last;          /* the picture shown now (last decoded frame) */
    int have_last;
    ParkeCompareFrameCallback cb;
    void *opaque;
    ParkeCompareResult *res;
    double enc_time, dec_time;
    char *err;
    size_t errlen;
} Run;

static void set_opt(AVCodecContext *c, const char *k, const char *v)
{
    av_opt_set(c->priv_data, k, v, 0);
}

/* The encoder options of the header comment, per codec and mode. */
static void configure_encoder(Run *r, AVCodecContext *c, int64_t bitrate)
{
    const ParkeCompareSettings *s = r->s;
    int rt = !s->best;
    c->bit_rate = bitrate;
    if (rt && strcmp(r->ci->alias, "x264")) {
        c->rc_min_rate = c->rc_max_rate = bitrate; /* the wrappers' CBR switch */
        c->rc_buffer_size = (int)(bitrate > INT_MAX ? INT_MAX : bitrate);
    }
    if (!strcmp(r->ci->alias, "av1")) {
        set_opt(c, "usage", rt ? "realtime" : "good");
        set_opt(c, "cpu-used", rt ? "8" : "2");
        if (rt)
            set_opt(c, "lag-in-frames", "0");
    } else if (!strcmp(r->ci->alias, "vp9")) {
        set_opt(c, "deadline", rt ? "realtime" : "good");
        set_opt(c, "cpu-used", rt ? "8" : "1");
        if (rt)
            set_opt(c, "lag-in-frames", "0");
    } else {
        set_opt(c, "preset", rt ? "veryfast" : "veryslow");
        if (rt) {
            set_opt(c, "tune", "zerolatency");
            c->rc_max_rate = bitrate;
            c->rc_buffer_size = (int)(bitrate > INT_MAX ? INT_MAX : bitrate);
        } else {
            set_opt(c, "stats", r->stats_path);
        }
    }
    if (r->pass == 1)
        c->flags |= AV_CODEC_FLAG_PASS1;
    if (r->pass == 2) {
        c->flags |= AV_CODEC_FLAG_PASS2;
        c->stats_in = r->stats;
    }
}

/* A fresh encoder context at this rate; 0 or a negative error. */
static int open_encoder(Run *r, const AVCodec *enc, int w, int h, int64_t bitrate)
{
    avcodec_free_context(&r->enc);
    AVCodecContext *c = r->enc = avcodec_alloc_context3(enc);
    if (!c)
        return PARKE_ERR(ENOMEM);
    c->width = w;
    c->height = h;
    c->pix_fmt = AV_PIX_FMT_YUV420P;
    c->color_range = AVCOL_RANGE_MPEG;
    c->time_base = (AVRational){ r->s->rate_den, r->s->rate_num };
    c->framerate = (AVRational){ r->s->rate_num, r->s->rate_den };
    c->gop_size = GOP_FRAMES;
    c->thread_count = 1;
    configure_encoder(r, c, bitrate);
    return avcodec_open2(c, enc, NULL) < 0 ? PARKE_ERR_UNSUPPORTED : 0;
}

static int open_codecs(Run *r, int w, int h)
{
    const AVCodec *enc = avcodec_find_encoder_by_name(r->ci->encoder);
    const AVCodec *dec = find_decoder(r->ci, enc);
    if (!(r->dec = avcodec_alloc_context3(dec)))
        return PARKE_ERR(ENOMEM);
    int64_t rate = r->s->bitrate;
    int ret = open_encoder(r, enc, w, h, rate);
    /* x264's second pass refuses a rate below its estimate of the minimum the
     * first pass allows: step up to the lowest it takes, so that the row shows
     * that rate as not reached instead of no result at all */
    while (ret == PARKE_ERR_UNSUPPORTED && r->pass == 2 && !strcmp(r->ci->alias, "x264") &&
           rate < 100000000) {
        rate += rate / 8 + 1;
        ret = open_encoder(r, enc, w, h, rate);
    }
    if (ret < 0) {
        snprintf(r->err, r->errlen, "%s: the encoder does not open at %lld bit/s", r->ci->encoder,
                 (long long)r->s->bitrate);
        return ret;
    }
    r->res->opened_bitrate = rate;
    AVCodecContext *c = r->enc;
    snprintf(r->res->encoder, sizeof(r->res->encoder), "%s", enc->name);
    snprintf(r->res->decoder, sizeof(r->res->decoder), "%s", dec->name);
    if (c->extradata_size > 0 && (c->flags & AV_CODEC_FLAG_GLOBAL_HEADER))
        r->res->bytes += (uint64_t)c->extradata_size;
    r->dec->thread_count = 1;
    if (r->pass != 1 && avcodec_open2(r->dec, dec, NULL) < 0) {
        snprintf(r->err, r->errlen, "%s: the decoder does not open", dec->name);
        return PARKE_ERR_UNSUPPORTED;
    }
    return 0;
}

static int fill_frame(AVFrame *f, const ParkePicture *pic, int64_t pts)
{
    int cw = (pic->w + 1) / 2, ch = (pic->h + 1) / 2;
    if (av_frame_make_writable(f) < 0)
        return PARKE_ERR(ENOMEM);
    for (int p = 0; p < 3; p++) {
        int pw = p ? cw : pic->w, ph = p ? ch : pic->h;
        for (int y = 0; y < ph; y++)
            memcpy(f->data[p] + y * f->linesize[p], pic->data[p] + y * pic->stride[p], pw);
    }
    f->pts = pts;
    return 0;
}

/* Hand the oldest queued source frame to the callback with what is shown. */
static int emit_front(Run *r)
{
    ParkePicture *src = &r->queue[r->qhead];
    int ret = r->cb(r->opaque, r->qindex[r->qhead], src, r->have_last ? &r->last : NULL);
    r->qhead = (r->qhead + 1) % MAX_QUEUE;
    r->qlen--;
    return ret < 0 ? ret : 0;
}

/* A decoded frame: earlier queued frames were dropped by the encoder and
 * show the previous picture; the frame of its pts shows this one. */
static int on_decoded(Run *r, const AVFrame *f)
{
    int64_t pts = f->best_effort_timestamp != AV_NOPTS_VALUE ? f->best_effort_timestamp : f->pts;
    int ret;
    while (r->qlen > 0 && pts != AV_NOPTS_VALUE && r->qindex[r->qhead] < pts)
        if ((ret = emit_front(r)) < 0)
            return ret;
    if (f->width != r->last.w || f->height != r->last.h || f->format != AV_PIX_FMT_YUV420P) {
        snprintf(r->err, r->errlen, "%s: decoded a frame of another size or format", r->res->decoder);
        return PARKE_ERR_DATA;
    }
    ParkePicture view = { .w = f->width, .h = f->height };
    for (int p = 0; p < 3; p++) {
        view.data[p] = f->data[p];
        view.stride[p] = f->linesize[p];
    }
    parke_picture_copy(&r->last, &view);
    r->have_last = 1;
    r->res->decoded++;
    return r->qlen > 0 ? emit_front(r) : 0;
}

static int decode_failed(Run *r)
{
    snprintf(r->err, r->errlen, "%s: decoding failed", r->res->decoder);
    return PARKE_ERR_DATA;
}

static int decode_packet(Run *r, const AVPacket *pkt)
{
    double t0 = cpu_seconds();
    if (avcodec_send_packet(r->dec, pkt) < 0)
        return decode_failed(r);
    for (;;) {
        int ret = avcodec_receive_frame(r->dec, r->dframe);
        if (ret == AVERROR(EAGAIN) || ret == AVERROR_EOF)
            break;
        if (ret < 0)
            return decode_failed(r);
        r->dec_time += cpu_seconds() - t0;
        ret = on_decoded(r, r->dframe);
        av_frame_unref(r->dframe);
        if (ret < 0)
            return ret;
        t0 = cpu_seconds();
    }
    r->dec_time += cpu_seconds() - t0;
    return 0;
}

/* Send one frame (NULL: flush) and take every packet it produced. */
static int encode_frame(Run *r, const AVFrame *f)
{
    double t0 = cpu_seconds();
    int ret = avcodec_send_frame(r->enc, f);
    if (ret < 0) {
        snprintf(r->err, r->errlen, "%s: encoding failed", r->res->encoder);
        return PARKE_ERR_DATA;
    }
    for (;;) {
        ret = avcodec_receive_packet(r->enc, r->pkt);
        if (ret == AVERROR(EAGAIN) || ret == AVERROR_EOF)
            break;
        if (ret < 0) {
            snprintf(r->err, r->errlen, "%s: encoding failed", r->res->encoder);
            return PARKE_ERR_DATA;
        }
        r->enc_time += cpu_seconds() - t0;
        r->res->bytes += (uint64_t)r->pkt->size;
        ret = r->pass == 1 ? 0 : decode_packet(r, r->pkt);
        av_packet_unref(r->pkt);
        if (ret < 0)
            return ret;
        t0 = cpu_seconds();
    }
    r->enc_time += cpu_seconds() - t0;
    return 0;
}

static int queue_source(Run *r, const ParkePicture *pic, int64_t index)
{
    if (r->qlen == MAX_QUEUE) {
        snprintf(r->err, r->errlen, "%s: holds more than %d frames", r->res->encoder, MAX_QUEUE);
        return PARKE_ERR_LIMIT;
    }
    int slot = (r->qhead + r->qlen) % MAX_QUEUE;
    if (!r->queue[slot].data[0] && parke_picture_alloc(&r->queue[slot], pic->w, pic->h) < 0)
        return PARKE_ERR(ENOMEM);
    parke_picture_copy(&r->queue[slot], pic);
    r->qindex[slot] = index;
    r->qlen++;
    return 0;
}

/* Open the codecs on the size of the first frame, allocate the buffers. */
static int start(Run *r, const ParkePicture *first)
{
    if (first->w < 16 || first->h < 16 || (first->w & 1) || (first->h & 1)) {
        snprintf(r->err, r->errlen, "%dx%d: the comparison codecs need an even size >= 16",
                 first->w, first->h);
        return PARKE_ERR_UNSUPPORTED;
    }
    int ret = open_codecs(r, first->w, first->h);
    if (ret < 0)
        return ret;
    if (!(r->frame = av_frame_alloc()) || !(r->dframe = av_frame_alloc()) ||
        !(r->pkt = av_packet_alloc()) || parke_picture_alloc(&r->last, first->w, first->h) < 0)
        return PARKE_ERR(ENOMEM);
    r->frame->width = first->w;
    r->frame->height = first->h;
    r->frame->format = AV_PIX_FMT_YUV420P;
    if (av_frame_get_buffer(r->frame, 0) < 0)
        return PARKE_ERR(ENOMEM);
    return 0;
}

static int read_source(Run *r, const ParkeCompareSource *src, const ParkePicture **pic)
{
    int ret = src->read(src->opaque, pic);
    if (ret < 0 && ret != PARKE_ERR_EOF && !r->err[0])
        snprintf(r->err, r->errlen, "reading the source: %s", parke_strerror(ret));
    return ret;
}

/* Flush the encoder; then the decoder, then show what is left in the queue. */
static int finish(Run *r)
{
    int ret = encode_frame(r, NULL);
    if (ret < 0 || r->pass == 1)
        return ret;
    if ((ret = decode_packet(r, NULL)) < 0)
        return ret;
    while (r->qlen > 0)
        if ((ret = emit_front(r)) < 0)
            return ret;
    return 0;
}

static int run_pass(Run *r, const ParkeCompareSource *src)
{
    const ParkePicture *pic;
    int64_t n = 0;
    int ret;
    while (!r->s->max_frames || n < r->s->max_frames) {
        if ((ret = read_source(r, src, &pic)) == PARKE_ERR_EOF)
            break;
        if (ret < 0)
            return ret;
        if (!r->enc && (ret = start(r, pic)) < 0)
            return ret;
        if (pic->w != r->last.w || pic->h != r->last.h) {
            snprintf(r->err, r->errlen, "frame %lld changes size", (long long)n);
            return PARKE_ERR_UNSUPPORTED;
        }
        if ((r->pass != 1 && (ret = queue_source(r, pic, n)) < 0) ||
            (ret = fill_frame(r->frame, pic, n)) < 0 || (ret = encode_frame(r, r->frame)) < 0)
            return ret;
        n++;
    }
    if (!r->enc) {
        snprintf(r->err, r->errlen, "the source has no frames");
        return PARKE_ERR_DATA;
    }
    r->res->frames = n;
    return finish(r);
}

static void run_close(Run *r)
{
    if (r->enc)
        r->enc->stats_in = NULL; /* ours */
    avcodec_free_context(&r->enc);
    avcodec_free_context(&r->dec);
    av_frame_free(&r->frame);
    av_frame_free(&r->dframe);
    av_packet_free(&r->pkt);
    for (int i = 0; i < MAX_QUEUE; i++)
        parke_picture_free(&r->queue[i]);
    parke_picture_free(&r->last);
    r->qhead = r->qlen = r->have_last = 0;
    r->enc_time = r->dec_time = 0;
}

/* First pass of a two-pass run: keep the statistics, discard the rest. */
static int first_pass(Run *r, const ParkeCompareSource *src)
{
    r->pass = 1;
    int ret = run_pass(r, src);
    if (ret >= 0 && r->enc->stats_out && !(r->stats = strdup(r->enc->stats_out)))
        ret = PARKE_ERR(ENOMEM);
    run_close(r);
    memset(r->res, 0, sizeof(*r->res));
    if (ret >= 0 && (ret = src->rewind(src->opaque)) < 0)
        snprintf(r->err, r->errlen, "the source cannot start again for the second pass");
    r->pass = 2;
    return ret;
}

static int check_settings(const ParkeCompareSettings *s, const ParkeCompareSource *src,
                          char *err, size_t errlen)
{
    int ret = parke_compare_available(s->codec, err, errlen);
    if (ret < 0)
        return ret;
    if (s->bitrate < 100 || s->bitrate > 100000000) {
        snprintf(err, errlen, "bitrate %lld bit/s is outside 100 .. 100000000", (long long)s->bitrate);
        return PARKE_ERR(EINVAL);
    }
    if (s->rate_num < 1 || s->rate_den < 1 || s->max_frames < 0 || !src || !src->read) {
        snprintf(err, errlen, "invalid frame rate, frame count or source");
        return PARKE_ERR(EINVAL);
    }
    if (s->best && !src->rewind) {
        snprintf(err, errlen, "two-pass coding needs a source that can start again");
        return PARKE_ERR_UNSUPPORTED;
    }
    return 0;
}

int parke_compare_run(const ParkeCompareSettings *s, const ParkeCompareSource *src,
                      ParkeCompareFrameCallback cb, void *opaque, ParkeCompareResult *res,
                      char *err, size_t errlen)
{
    char dummy[1];
    if (!err || !errlen) {
        err = dummy;
        errlen = sizeof(dummy);
    }
    err[0] = 0;
    if (!s || !cb || !res)
        return PARKE_ERR(EINVAL);
    int ret = check_settings(s, src, err, errlen);
    if (ret < 0)
        return ret;
    parke_av_quiet();
    memset(res, 0, sizeof(*res));
    Run r = { .s = s, .ci = codec_info(s->codec), .cb = cb, .opaque = opaque, .res = res,
              .err = err, .errlen = errlen };
    snprintf(r.stats_path, sizeof(r.stats_path), "%s/parke-rd-x264-%ld.log",
             s->tmp_dir ? s->tmp_dir : "/tmp", (long)getpid());
    if (s->best)
        ret = first_pass(&r, src);
    if (ret >= 0)
        ret = run_pass(&r, src);
    double enc_t = r.enc_time, dec_t = r.dec_time;
    run_close(&r);
    free(r.stats);
    if (s->best && !strcmp(r.ci->alias, "x264")) {
        char more[4200];
        unlink(r.stats_path);
        snprintf(more, sizeof(more), "%s.mbtree", r.stats_path);
        unlink(more);
    }
    if (ret < 0)
        return ret;
    double seconds = (double)res->frames * s->rate_den / s->rate_num;
    res->actual_bitrate = (double)res->bytes * 8.0 / seconds;
    res->reached = res->actual_bitrate <= PARKE_COMPARE_RATE_TOLERANCE * (double)s->bitrate;
    res->enc_fps = enc_t > 0 ? (double)res->frames / enc_t : 0;
    res->dec_fps = dec_t > 0 ? (double)res->decoded / dec_t : 0;
    return 0;
}
