#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <libavcodec/avcodec.h>
#include <libavutil/opt.h>

#include "av_quiet.h"
#include "texture_encode.h"

void parke_texture_default_settings(ParkeTextureSettings *s)
{
    *s = (ParkeTextureSettings){ .codec = PARKE_TEXTURE_AV1, .target_bytes = 2048,
                                 .crf = 40, .cpu_used = 6 };
}

/* Fill an AVFrame from the picture in the codec's layout. */
static int fill_frame(AVFrame *f, const ParkePicture *pic, int codec)
{
    int w = pic->w, h = pic->h, cw = (w + 1) / 2, ch = (h + 1) / 2;
    f->width = w;
    f->height = codec == PARKE_TEXTURE_PNG ? h + 2 * ch : h;
    f->format = codec == PARKE_TEXTURE_PNG ? AV_PIX_FMT_GRAY8 : AV_PIX_FMT_YUV420P;
    if (av_frame_get_buffer(f, 0) < 0)
        return PARKE_ERR(ENOMEM);
    if (codec == PARKE_TEXTURE_PNG) {
        uint8_t *d = f->data[0];
        ptrdiff_t ls = f->linesize[0];
        for (int y = 0; y < f->height; y++)
            memset(d + y * ls, 0, w);
        for (int y = 0; y < h; y++)
            memcpy(d + y * ls, pic->data[0] + y * pic->stride[0], w);
        for (int y = 0; y < ch; y++) {
            memcpy(d + (h + y) * ls, pic->data[1] + y * pic->stride[1], cw);
            memcpy(d + (h + ch + y) * ls, pic->data[2] + y * pic->stride[2], cw);
        }
        return 0;
    }
    for (int p = 0; p < 3; p++) {
        int pw = p ? cw : w, ph = p ? ch : h;
        for (int y = 0; y < ph; y++)
            memcpy(f->data[p] + y * f->linesize[p], pic->data[p] + y * pic->stride[p], pw);
    }
    return 0;
}

static int encode_once(const AVFrame *frame, int codec, int crf, int cpu_used,
                       uint8_t **data, size_t *size, char *err, size_t errlen)
{
    const AVCodec *c = codec == PARKE_TEXTURE_PNG ? avcodec_find_encoder(AV_CODEC_ID_PNG)
                                                  : avcodec_find_encoder_by_name("libaom-av1");
    if (!c) {
        snprintf(err, errlen, "this FFmpeg has no %s encoder", codec == PARKE_TEXTURE_PNG ? "PNG" : "libaom-av1");
        return PARKE_ERR_UNSUPPORTED;
    }
    AVCodecContext *ctx = avcodec_alloc_context3(c);
    AVPacket *pkt = av_packet_alloc();
    int ret = PARKE_ERR(ENOMEM);
    if (!ctx || !pkt)
        goto end;
    ctx->width = frame->width;
    ctx->height = frame->height;
    ctx->pix_fmt = frame->format;
    ctx->time_base = (AVRational){ 1, 25 };
    ctx->thread_count = 1;
    if (codec == PARKE_TEXTURE_AV1) {
        char v[16];
        snprintf(v, sizeof(v), "%d", crf);
        av_opt_set(ctx->priv_data, "crf", v, 0);
        snprintf(v, sizeof(v), "%d", cpu_used);
        av_opt_set(ctx->priv_data, "cpu-used", v, 0);
        av_opt_set(ctx->priv_data, "still-picture", "1", 0);
        /* libaom takes some faces (franck's) for screen content and searches
         * intra block copies: 3/4 of the encode's time for 1.5 % of the bytes */
        av_opt_set(ctx->priv_data, "enable-intrabc", "0", 0);
        ctx->bit_rate = 0;
    }
    if (avcodec_open2(ctx, c, NULL) < 0) {
        snprintf(err, errlen, "cannot open the %s encoder", c->name);
        ret = PARKE_ERR_UNSUPPORTED;
        goto end;
    }
    ret = avcodec_send_frame(ctx, frame);
    if (ret >= 0)
        ret = avcodec_send_frame(ctx, NULL);
    if (ret >= 0)
        ret = avcodec_receive_packet(ctx, pkt);
    if (ret < 0) {
        snprintf(err, errlen, "%s failed to encode the texture", c->name);
        ret = PARKE_ERR_DATA;
        goto end;
    }
    *data = malloc(pkt->size);
    if (!*data) {
        ret = PARKE_ERR(ENOMEM);
        goto end;
    }
    memcpy(*data, pkt->data, pkt->size);
    *size = pkt->size;
    ret = 0;
end:
    av_packet_free(&pkt);
    avcodec_free_context(&ctx);
    return ret;
}

/* d ln(size) / d crf about 30..50 on the clips' keyframes (-0.051..-0.065) */
#define SIZE_SLOPE (-0.06)

int parke_texture_first_crf(int target_bytes)
{
    double c = 34 + log((target_bytes > 0 ? target_bytes : 1) / 2048.0) / SIZE_SLOPE;
    return c < 0 ? 0 : c > 63 ? 63 : (int)lrint(c);
}

/*
 * The lowest crf (best quality) whose payload fits.  Every AV1 encode costs
 * 30-150 ms, so the probes go where the log of the size, about linear in
 * crf, says the answer is: a bracket no (crf that does not fit) < answer <=
 * fit is narrowed from a first guess until fit = no + 1.  The first guess
 * is parke_texture_first_crf: a 2 KB keyframe takes crf 34 about (the
 * clips' 26-35), and the line of SIZE_SLOPE through that point puts the
 * 1 KB least texture of a short clip at 46 (GRID's answers 45-46, where a
 * first probe at 34 made 3-4 encodes of 2); a guess within one of the
 * answer ends in 2 encodes (the answer and the crf below it).  With a size
 * that never grows with crf this is the answer a bisection of 0..63 gives,
 * whatever the first guess, in 2-4 encodes instead of 6.
 */
static int encode_to_target(const AVFrame *frame, const ParkeTextureSettings *s,
                            uint8_t **data, size_t *size, char *err, size_t errlen)
{
    int no = -1, fit = 64, c = parke_texture_first_crf(s->target_bytes), ret;
    double ln_t = log((double)s->target_bytes), ln_no = 0, ln_fit = 0;
    uint8_t *best = NULL;
    size_t best_size = 0;
    while (fit > no + 1) {
        uint8_t *d;
        size_t n;
        if ((ret = encode_once(frame, PARKE_TEXTURE_AV1, c, s->cpu_used, &d, &n, err, errlen)) < 0) {
            free(best);
            return ret;
        }
        double ln_n = log((double)(n ? n : 1));
        if (n <= (size_t)s->target_bytes || c == 63) {
            free(best);
            best = d, best_size = n, fit = c, ln_fit = ln_n;
            if (n > (size_t)s->target_bytes)
                break;                       /* even crf 63 is too big: take it */
        } else {
            free(d);
            no = c, ln_no = ln_n;
        }
        /* the next probe: along the measured line between the bracket's
         * ends, or the slope from the one end known; strictly inside */
        double guess = no >= 0 && fit < 64 ? no + (fit - no) * (ln_no - ln_t) / (ln_no - ln_fit)
                       : no >= 0 ? no + (ln_t - ln_no) / SIZE_SLOPE : fit + (ln_t - ln_fit) / SIZE_SLOPE;
        c = (int)lrint(guess);
        c = c <= no ? no + 1 : c >= fit ? fit - 1 : c;
        c = c > 63 ? 63 : c;
    }
    *data = best;
    *size = best_size;
    return 0;
}

int parke_texture_encode(const ParkePicture *pic, const ParkeTextureSettings *s,
                         uint8_t **data, size_t *size, char *err, size_t errlen)
{
    *data = NULL;
    *size = 0;
    if (s->codec != PARKE_TEXTURE_AV1 && s->codec != PARKE_TEXTURE_PNG)
        return PARKE_ERR(EINVAL);
    if (s->crf < 0 || s->crf > 63 || s->target_bytes < 0 || s->cpu_used < 0 || s->cpu_used > 8)
        return PARKE_ERR(EINVAL);
    parke_av_quiet();
    AVFrame *frame = av_frame_alloc();
    if (!frame)
        return PARKE_ERR(ENOMEM);
    int ret = fill_frame(frame, pic, s->codec);
    if (ret >= 0) {
        if (s->codec == PARKE_TEXTURE_AV1 && s->target_bytes > 0)
            ret = encode_to_target(frame, s, data, size, err, errlen);
        else
            ret = encode_once(frame, s->codec, s->crf, s->cpu_used, data, size, err, errlen);
    }
    av_frame_free(&frame);
    return ret;
}
