/*
 * Media input through libavformat/libavcodec/libswscale.  Every source ends up
 * as 8-bit 4:2:0 limited-range BT.601, the one format the codec works in.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/parseutils.h>
#include <libswscale/swscale.h>

#include "camera.h"
#include "media.h"
#include "av_quiet.h"

#define MAX_SIDE 16384
#define MAX_PIXELS (64 << 20)

struct ParkeMediaIn {
    AVFormatContext *fmt;
    AVCodecContext *dec;
    AVPacket *pkt;
    AVFrame *frame;
    struct SwsContext *sws;
    int stream;
    int draining;
    ParkeMediaInfo info;
    ParkePicture pic;
    ParkeCamera *cam;           /* a camera (camera.h) instead of libavformat */
};

static void set_err(char *err, size_t errlen, const char *path, const char *what, int averr)
{
    char buf[AV_ERROR_MAX_STRING_SIZE] = "";
    if (averr)
        av_strerror(averr, buf, sizeof(buf));
    if (err && errlen)
        snprintf(err, errlen, "%s: %s%s%s", path, what, averr ? ": " : "", buf);
}

static int parse_rate(const char *rate, int *num, int *den)
{
    AVRational r;
    if (av_parse_video_rate(&r, rate) < 0 || r.num <= 0 || r.den <= 0 ||
        r.num / r.den > 1000)
        return PARKE_ERR(EINVAL);
    *num = r.num;
    *den = r.den;
    return 0;
}

static int open_decoder(ParkeMediaIn *m, const char *path, char *err, size_t errlen)
{
    int s = av_find_best_stream(m->fmt, AVMEDIA_TYPE_VIDEO, -1, -1, NULL, 0);
    if (s < 0) {
        set_err(err, errlen, path, "no video stream", 0);
        return PARKE_ERR_UNSUPPORTED;
    }
    AVStream *st = m->fmt->streams[s];
    const AVCodec *codec = avcodec_find_decoder(st->codecpar->codec_id);
    if (!codec) {
        set_err(err, errlen, path, "no decoder for this video codec", 0);
        return PARKE_ERR_UNSUPPORTED;
    }
    m->dec = avcodec_alloc_context3(codec);
    if (!m->dec)
        return PARKE_ERR(ENOMEM);
    int ret = avcodec_parameters_to_context(m->dec, st->codecpar);
    if (ret >= 0) {
        m->dec->thread_count = 1;
        m->dec->max_pixels = MAX_PIXELS;
        ret = avcodec_open2(m->dec, codec, NULL);
    }
    if (ret < 0) {
        set_err(err, errlen, path, "cannot open the video decoder", ret);
        return PARKE_ERR_UNSUPPORTED;
    }
    m->stream = s;
    m->info.w = st->codecpar->width;
    m->info.h = st->codecpar->height;
    /* refuse before decoding, so a huge picture costs no memory */
    if (m->info.w > MAX_SIDE || m->info.h > MAX_SIDE ||
        (int64_t)m->info.w * m->info.h > MAX_PIXELS) {
        char what[96];
        snprintf(what, sizeof(what), "picture size %dx%d is past the limit (%d per side, %d Mpixel)",
                 m->info.w, m->info.h, MAX_SIDE, MAX_PIXELS >> 20);
        set_err(err, errlen, path, what, 0);
        return PARKE_ERR_LIMIT;
    }
    AVRational r = st->avg_frame_rate.num > 0 ? st->avg_frame_rate : st->r_frame_rate;
    if (r.num > 0 && r.den > 0) {
        m->info.rate_num = r.num;
        m->info.rate_den = r.den;
    }
    m->info.frames = st->nb_frames > 0 ? st->nb_frames : -1;
    if (m->fmt->duration > 0)
        m->info.duration = (double)m->fmt->duration / AV_TIME_BASE;
    else if (st->duration > 0 && st->time_base.num > 0 && st->time_base.den > 0)
        m->info.duration = (double)st->duration * av_q2d(st->time_base);
    return 0;
}

int parke_media_open(ParkeMediaIn **out, const char *path, const char *rate,
                     char *err, size_t errlen)
{
    *out = NULL;
    ParkeMediaIn *m = calloc(1, sizeof(*m));
    if (!m)
        return PARKE_ERR(ENOMEM);
    m->info = (ParkeMediaInfo){ .rate_num = 25, .rate_den = 1, .frames = -1 };
    int num = 0, den = 0, ret;
    AVDictionary *opts = NULL;
    if (rate) {
        if ((ret = parse_rate(rate, &num, &den)) < 0) {
            set_err(err, errlen, rate, "not a frame rate (expected e.g. 25 or 30000/1001)", 0);
            free(m);
            return ret;
        }
        av_dict_set(&opts, "framerate", rate, 0);
    }
    const AVInputFormat *ifmt = NULL;
    const char *url = path;
    if (!strcmp(path, "-")) {
        ifmt = av_find_input_format("yuv4mpegpipe");
        url = "pipe:0";
    }
    parke_av_quiet();
    ret = avformat_open_input(&m->fmt, url, ifmt, &opts);
    av_dict_free(&opts);
    if (ret < 0) {
        set_err(err, errlen, path, "cannot open", ret);
        free(m);
        return ret == AVERROR(ENOENT) ? PARKE_ERR(ENOENT) : PARKE_ERR_UNSUPPORTED;
    }
    /* libavcodec refuses bigger frames itself, so no probe allocates without bound */
    /* probing may add streams (MPEG program streams): free only the nopts made */
    unsigned nopts = m->fmt->nb_streams;
    AVDictionary **sopts = calloc(nopts ? nopts : 1, sizeof(*sopts));
    for (unsigned i = 0; sopts && i < nopts; i++)
        av_dict_set_int(&sopts[i], "max_pixels", MAX_PIXELS, 0);
    ret = avformat_find_stream_info(m->fmt, sopts);
    for (unsigned i = 0; sopts && i < nopts; i++)
        av_dict_free(&sopts[i]);
    free(sopts);
    if (ret < 0) {
        set_err(err, errlen, path, "cannot read stream information", ret);
        parke_media_close(&m);
        return PARKE_ERR_DATA;
    }
    if ((ret = open_decoder(m, path, err, errlen)) < 0) {
        parke_media_close(&m);
        return ret;
    }
    if (rate) {
        m->info.rate_num = num;
        m->info.rate_den = den;
    }
    m->pkt = av_packet_alloc();
    m->frame = av_frame_alloc();
    if (!m->pkt || !m->frame) {
        parke_media_close(&m);
        return PARKE_ERR(ENOMEM);
    }
    *out = m;
    return 0;
}

const ParkeMediaInfo *parke_media_info(const ParkeMediaIn *m)
{
    return &m->info;
}

/* Convert the decoded frame into m->pic, (re)allocating on a size change. */
static int convert(ParkeMediaIn *m, const char *path, char *err, size_t errlen)
{
    AVFrame *f = m->frame;
    if (f->width < 1 || f->height < 1 || f->width > MAX_SIDE || f->height > MAX_SIDE) {
        set_err(err, errlen, path, "frame size out of range (1..16384)", 0);
        return PARKE_ERR_LIMIT;
    }
    if (m->pic.w != f->width || m->pic.h != f->height) {
        parke_picture_free(&m->pic);
        int ret = parke_picture_alloc(&m->pic, f->width, f->height);
        if (ret < 0)
            return ret;
        m->info.w = f->width;
        m->info.h = f->height;
    }
    m->sws = sws_getCachedContext(m->sws, f->width, f->height, f->format,
                                  f->width, f->height, AV_PIX_FMT_YUV420P,
                                  SWS_BICUBIC | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INT,
                                  NULL, NULL, NULL);
    if (!m->sws) {
        set_err(err, errlen, path, "unsupported pixel format", 0);
        return PARKE_ERR_UNSUPPORTED;
    }
    if (f->color_range == AVCOL_RANGE_JPEG) {
        const int *coefs = sws_getCoefficients(SWS_CS_ITU601);
        sws_setColorspaceDetails(m->sws, coefs, 1, coefs, 0, 0, 1 << 16, 1 << 16);
    }
    int stride[4] = { (int)m->pic.stride[0], (int)m->pic.stride[1], (int)m->pic.stride[2], 0 };
    uint8_t *dst[4] = { m->pic.data[0], m->pic.data[1], m->pic.data[2], NULL };
    sws_scale(m->sws, (const uint8_t *const *)f->data, f->linesize, 0, f->height, dst, stride);
    return 0;
}

int parke_media_open_camera(ParkeMediaIn **out, const char *dev, int w, int h, const char *rate,
                            char *err, size_t errlen)
{
    *out = NULL;
    int num = 0, den = 0, ret;
    if (rate && parse_rate(rate, &num, &den) < 0) {
        set_err(err, errlen, rate, "not a frame rate (expected e.g. 25 or 30000/1001)", 0);
        return PARKE_ERR(EINVAL);
    }
    ParkeMediaIn *m = calloc(1, sizeof(*m));
    if (!m)
        return PARKE_ERR(ENOMEM);
    if ((ret = parke_camera_open(&m->cam, dev, w, h, num, den, err, errlen)) < 0) {
        free(m);
        return ret;
    }
    m->info = *parke_camera_info(m->cam);
    *out = m;
    return 0;
}

int parke_media_read(ParkeMediaIn *m, const ParkePicture **pic, char *err, size_t errlen)
{
    if (m->cam)
        return parke_camera_read(m->cam, pic, err, errlen);
    const char *path = m->fmt->url;
    for (;;) {
        int ret = avcodec_receive_frame(m->dec, m->frame);
        if (ret == 0) {
            ret = convert(m, path, err, errlen);
            av_frame_unref(m->frame);
            if (ret < 0)
                return ret;
            *pic = &m->pic;
            return 0;
        }
        if (ret == AVERROR_EOF)
            return PARKE_ERR_EOF;
        if (ret != AVERROR(EAGAIN)) {
            set_err(err, errlen, path, "decoding failed", ret);
            return PARKE_ERR_DATA;
        }
        if (m->draining)
            return PARKE_ERR_EOF;
        ret = av_read_frame(m->fmt, m->pkt);
        if (ret < 0) {
            m->draining = 1;
            avcodec_send_packet(m->dec, NULL);
            continue;
        }
        if (m->pkt->stream_index == m->stream) {
            ret = avcodec_send_packet(m->dec, m->pkt);
            /* a damaged packet is skipped; the decoder resynchronises */
            (void)ret;
        }
        av_packet_unref(m->pkt);
    }
}

void parke_media_close(ParkeMediaIn **pm)
{
    ParkeMediaIn *m = *pm;
    if (!m)
        return;
    parke_camera_close(&m->cam);
    sws_freeContext(m->sws);
    av_frame_free(&m->frame);
    av_packet_free(&m->pkt);
    avcodec_free_context(&m->dec);
    avformat_close_input(&m->fmt);
    parke_picture_free(&m->pic);
    free(m);
    *pm = NULL;
}

int parke_image_load(const char *path, ParkePicture *pic, char *err, size_t errlen)
{
    memset(pic, 0, sizeof(*pic));
    ParkeMediaIn *m;
    int ret = parke_media_open(&m, path, NULL, err, errlen);
    if (ret < 0)
        return ret;
    const ParkePicture *src;
    ret = parke_media_read(m, &src, err, errlen);
    if (ret == PARKE_ERR_EOF) {
        set_err(err, errlen, path, "no picture could be decoded (damaged, or past the limit of 64 Mpixel)", 0);
        ret = PARKE_ERR_DATA;
    }
    if (ret == 0 && (ret = parke_picture_alloc(pic, src->w, src->h)) == 0)
        parke_picture_copy(pic, src);
    parke_media_close(&m);
    return ret;
}
