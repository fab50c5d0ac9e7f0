#include <stdio.h>
#include <string.h>

#include <libavcodec/avcodec.h>
#include <libavutil/pixdesc.h>

#include "texture.h"

static const AVCodec *find_decoder(int codec)
{
    if (codec == PARKE_TEXTURE_PNG)
        return avcodec_find_decoder(AV_CODEC_ID_PNG);
    /* dav1d first: it is the fastest; libaom and the native decoder agree with
     * it bit for bit, as AV1 decoding is exact */
    const AVCodec *c = avcodec_find_decoder_by_name("libdav1d");
    return c ? c : avcodec_find_decoder(AV_CODEC_ID_AV1);
}

/* Run one packet through a fresh decoder and keep the single picture. */
static int decode_one(const AVCodec *codec, const uint8_t *data, size_t size, int64_t max_pixels,
                      AVFrame *frame, char *err, size_t errlen)
{
    AVCodecContext *ctx = avcodec_alloc_context3(codec);
    AVPacket *pkt = av_packet_alloc();
    int ret = PARKE_ERR(ENOMEM);
    if (!ctx || !pkt)
        goto end;
    ctx->thread_count = 1;
    /* the picture may only be as large as the texture we expect: a hostile
     * payload must not make the codec allocate for a larger one */
    ctx->max_pixels = max_pixels;
    if (avcodec_open2(ctx, codec, NULL) < 0) {
        snprintf(err, errlen, "cannot open the %s decoder", codec->name);
        ret = PARKE_ERR_UNSUPPORTED;
        goto end;
    }
    if (av_new_packet(pkt, (int)size) < 0)
        goto end;
    memcpy(pkt->data, data, size);
    ret = avcodec_send_packet(ctx, pkt);
    if (ret >= 0)
        ret = avcodec_send_packet(ctx, NULL);
    if (ret >= 0)
        ret = avcodec_receive_frame(ctx, frame);
    if (ret < 0) {
        snprintf(err, errlen, "%s cannot decode the texture", codec->name);
        ret = PARKE_ERR_DATA;
    }
end:
    av_packet_free(&pkt);
    avcodec_free_context(&ctx);
    return ret;
}

static void copy_plane(uint8_t *dst, ptrdiff_t ds, const uint8_t *src, ptrdiff_t ss, int w, int h)
{
    for (int y = 0; y < h; y++)
        memcpy(dst + y * ds, src + y * ss, w);
}

static int unpack(const AVFrame *f, int codec, int w, int h, ParkePicture *out, char *err, size_t errlen)
{
    int cw = (w + 1) / 2, ch = (h + 1) / 2;
    int want_h = codec == PARKE_TEXTURE_PNG ? h + 2 * ch : h;
    int want_fmt = codec == PARKE_TEXTURE_PNG ? AV_PIX_FMT_GRAY8 : AV_PIX_FMT_YUV420P;
    if (f->width != w || f->height != want_h) {
        snprintf(err, errlen, "texture is %dx%d, the header says %dx%d", f->width, f->height, w, want_h);
        return PARKE_ERR_DATA;
    }
    if (f->format != want_fmt && !(codec == PARKE_TEXTURE_AV1 && f->format == AV_PIX_FMT_YUVJ420P)) {
        snprintf(err, errlen, "texture pixel format %s is not allowed",
                 av_get_pix_fmt_name(f->format) ? av_get_pix_fmt_name(f->format) : "?");
        return PARKE_ERR_UNSUPPORTED;
    }
    int ret = parke_picture_alloc(out, w, h);
    if (ret < 0)
        return ret;
    if (codec == PARKE_TEXTURE_PNG) {
        const uint8_t *s = f->data[0];
        ptrdiff_t ls = f->linesize[0];
        copy_plane(out->data[0], out->stride[0], s, ls, w, h);
        copy_plane(out->data[1], out->stride[1], s + h * ls, ls, cw, ch);
        copy_plane(out->data[2], out->stride[2], s + (h + ch) * ls, ls, cw, ch);
    } else {
        copy_plane(out->data[0], out->stride[0], f->data[0], f->linesize[0], w, h);
        copy_plane(out->data[1], out->stride[1], f->data[1], f->linesize[1], cw, ch);
        copy_plane(out->data[2], out->stride[2], f->data[2], f->linesize[2], cw, ch);
    }
    return 0;
}

int parke_texture_decode(int codec, const uint8_t *data, size_t size, int w, int h,
                         ParkePicture *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof(*out));
    if (codec != PARKE_TEXTURE_AV1 && codec != PARKE_TEXTURE_PNG) {
        snprintf(err, errlen, "unknown texture codec %d", codec);
        return PARKE_ERR_UNSUPPORTED;
    }
    if (!data || size == 0 || size > PARKE_TEXTURE_MAX_BYTES || w < 1 || h < 1 || w > 4096 || h > 4096) {
        snprintf(err, errlen, "texture of %zu bytes, %dx%d: outside the limits", size, w, h);
        return PARKE_ERR_LIMIT;
    }
    parke_av_quiet();
    const AVCodec *codec_impl = find_decoder(codec);
    if (!codec_impl) {
        snprintf(err, errlen, "this FFmpeg has no %s decoder", codec == PARKE_TEXTURE_PNG ? "PNG" : "AV1");
        return PARKE_ERR_UNSUPPORTED;
    }
    AVFrame *frame = av_frame_alloc();
    if (!frame)
        return PARKE_ERR(ENOMEM);
    /* PNG packs the chroma planes below the luma: twice the rows at most */
    int ret = decode_one(codec_impl, data, size, (int64_t)(w + 128) * (2 * h + 128), frame, err, errlen);
    if (ret >= 0)
        ret = unpack(frame, codec, w, h, out, err, errlen);
    av_frame_free(&frame);
    return ret;
}
