#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "camera.h"

#ifndef PARKE_HAVE_V4L2

int parke_camera_open(ParkeCamera **out, const char *dev, int w, int h, int rate_num,
                      int rate_den, char *err, size_t errlen)
{
    (void)w, (void)h, (void)rate_num, (void)rate_den;
    *out = NULL;
    snprintf(err, errlen, "%s: built without libv4l2, no camera input", dev);
    return PARKE_ERR(ENOSYS);
}

const ParkeMediaInfo *parke_camera_info(const ParkeCamera *c)
{
    (void)c;
    return NULL;
}

int parke_camera_read(ParkeCamera *c, const ParkePicture **pic, char *err, size_t errlen)
{
    (void)c, (void)pic;
    snprintf(err, errlen, "no camera input");
    return PARKE_ERR(ENOSYS);
}

void parke_camera_close(ParkeCamera **c)
{
    *c = NULL;
}

#else

#include <fcntl.h>
#include <libavcodec/avcodec.h>
#include <libswscale/swscale.h>
#include <libv4l2.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>
#include <sys/stat.h>

#define NBUFS 4
#define MAX_SIDE 4096

struct ParkeCamera {
    int fd;
    uint32_t fourcc;            /* V4L2_PIX_FMT_YUYV or _MJPEG */
    size_t bytesperline;        /* YUYV row stride */
    int streaming;
    int nbufs;
    void *buf[NBUFS];
    size_t len[NBUFS];
    ParkeMediaInfo info;
    ParkePicture pic;
    AVCodecContext *jpeg;       /* MJPEG only */
    AVPacket *pkt;
    AVFrame *frame;
    struct SwsContext *sws;
};

static int xioctl(int fd, unsigned long req, void *arg)
{
    int r;
    do
        r = v4l2_ioctl(fd, req, arg);
    while (r < 0 && errno == EINTR);
    return r;
}

/* The format: YUYV at the wanted size if the driver takes it exactly, else
 * MJPEG at it, else the driver's adjustment of the YUYV request. */
static int set_format(ParkeCamera *c, const char *dev, int w, int h, char *err, size_t errlen)
{
    static const uint32_t order[] = { V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV };
    struct v4l2_format f;
    for (int i = 0; i < 3; i++) {
        memset(&f, 0, sizeof(f));
        f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        f.fmt.pix.width = (uint32_t)w;
        f.fmt.pix.height = (uint32_t)h;
        f.fmt.pix.pixelformat = order[i];
        f.fmt.pix.field = V4L2_FIELD_ANY;
        if (xioctl(c->fd, VIDIOC_S_FMT, &f) < 0)
            continue;
        int exact = f.fmt.pix.width == (uint32_t)w && f.fmt.pix.height == (uint32_t)h;
        if (f.fmt.pix.pixelformat == order[i] && (exact || i == 2))
            break;
        f.fmt.pix.pixelformat = 0;
    }
    uint32_t fw = f.fmt.pix.width, fh = f.fmt.pix.height;
    if ((f.fmt.pix.pixelformat != V4L2_PIX_FMT_YUYV && f.fmt.pix.pixelformat != V4L2_PIX_FMT_MJPEG) ||
        fw < 16 || fh < 16 || fw > MAX_SIDE || fh > MAX_SIDE) {
        snprintf(err, errlen, "%s: no YUYV or MJPEG capture format", dev);
        return PARKE_ERR(ENODEV);
    }
    c->fourcc = f.fmt.pix.pixelformat;
    c->bytesperline = f.fmt.pix.bytesperline >= 2 * fw ? f.fmt.pix.bytesperline : 2 * fw;
    c->info.w = (int)fw & ~1;
    c->info.h = (int)fh & ~1;
    return parke_picture_alloc(&c->pic, c->info.w, c->info.h);
}

static void set_rate(ParkeCamera *c, int num, int den)
{
    struct v4l2_streamparm p = { .type = V4L2_BUF_TYPE_VIDEO_CAPTURE };
    if (num > 0 && den > 0) {
        p.parm.capture.timeperframe.numerator = (uint32_t)den;
        p.parm.capture.timeperframe.denominator = (uint32_t)num;
        xioctl(c->fd, VIDIOC_S_PARM, &p);   /* a driver without it keeps its own rate */
    }
    c->info.rate_num = 25;
    c->info.rate_den = 1;
    if (xioctl(c->fd, VIDIOC_G_PARM, &p) == 0 && p.parm.capture.timeperframe.numerator &&
        p.parm.capture.timeperframe.denominator) {
        c->info.rate_num = (int)p.parm.capture.timeperframe.denominator;
        c->info.rate_den = (int)p.parm.capture.timeperframe.numerator;
    }
}

static int start_streaming(ParkeCamera *c, const char *dev, char *err, size_t errlen)
{
    struct v4l2_requestbuffers rb = { .count = NBUFS, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE,
                                      .memory = V4L2_MEMORY_MMAP };
    if (xioctl(c->fd, VIDIOC_REQBUFS, &rb) < 0 || rb.count < 2) {
        snprintf(err, errlen, "%s: no mmap streaming: %s", dev, strerror(errno));
        return PARKE_ERR(ENODEV);
    }
    for (uint32_t i = 0; i < rb.count && i < NBUFS; i++) {
        struct v4l2_buffer b = { .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP,
                                 .index = i };
        if (xioctl(c->fd, VIDIOC_QUERYBUF, &b) < 0)
            break;
        c->buf[i] = v4l2_mmap(NULL, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, c->fd, b.m.offset);
        if (c->buf[i] == MAP_FAILED) {
            c->buf[i] = NULL;
            break;
        }
        c->len[i] = b.length;
        c->nbufs++;
        if (xioctl(c->fd, VIDIOC_QBUF, &b) < 0)
            break;
    }
    enum v4l2_buf_type t = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (c->nbufs < 2 || xioctl(c->fd, VIDIOC_STREAMON, &t) < 0) {
        snprintf(err, errlen, "%s: cannot start streaming: %s", dev, strerror(errno));
        return PARKE_ERR(EIO);
    }
    c->streaming = 1;
    return 0;
}

static int open_jpeg(ParkeCamera *c)
{
    const AVCodec *codec = avcodec_find_decoder(AV_CODEC_ID_MJPEG);
    if (!codec || !(c->jpeg = avcodec_alloc_context3(codec)) ||
        avcodec_open2(c->jpeg, codec, NULL) < 0 || !(c->pkt = av_packet_alloc()) ||
        !(c->frame = av_frame_alloc()))
        return PARKE_ERR(ENOMEM);
    return 0;
}

/* The device must exist and be a capture device before anything else. */
static int check_device(ParkeCamera *c, const char *dev, char *err, size_t errlen)
{
    struct stat st;
    if (stat(dev, &st) < 0) {
        snprintf(err, errlen, "%s: no such device", dev);
        return PARKE_ERR(ENOENT);
    }
    if (!S_ISCHR(st.st_mode) || (c->fd = v4l2_open(dev, O_RDWR | O_NONBLOCK)) < 0) {
        snprintf(err, errlen, "%s: not a video capture device", dev);
        return PARKE_ERR(ENODEV);
    }
    struct v4l2_capability cap;
    memset(&cap, 0, sizeof(cap));
    uint32_t caps = 0;
    if (xioctl(c->fd, VIDIOC_QUERYCAP, &cap) == 0)
        caps = cap.capabilities & V4L2_CAP_DEVICE_CAPS ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE) || !(caps & V4L2_CAP_STREAMING)) {
        snprintf(err, errlen, "%s: not a video capture device", dev);
        return PARKE_ERR(ENODEV);
    }
    return 0;
}

int parke_camera_open(ParkeCamera **out, const char *dev, int w, int h, int rate_num,
                      int rate_den, char *err, size_t errlen)
{
    *out = NULL;
    ParkeCamera *c = calloc(1, sizeof(*c));
    if (!c) {
        snprintf(err, errlen, "out of memory");
        return PARKE_ERR(ENOMEM);
    }
    c->fd = -1;
    c->info.frames = -1;
    int ret = check_device(c, dev, err, errlen);
    if (ret >= 0)
        ret = set_format(c, dev, w > 0 ? w : 640, h > 0 ? h : 480, err, errlen);
    if (ret >= 0) {
        set_rate(c, rate_num, rate_den);
        ret = c->fourcc == V4L2_PIX_FMT_MJPEG ? open_jpeg(c) : 0;
        if (ret < 0)
            snprintf(err, errlen, "%s: no MJPEG decoder", dev);
    }
    if (ret >= 0)
        ret = start_streaming(c, dev, err, errlen);
    if (ret < 0) {
        parke_camera_close(&c);
        return ret;
    }
    *out = c;
    return 0;
}

const ParkeMediaInfo *parke_camera_info(const ParkeCamera *c)
{
    return &c->info;
}

/* YUYV (Y0 U Y1 V) to 4:2:0: chroma of each even row (the odd row's dropped). */
static void yuyv_to_420(ParkeCamera *c, const uint8_t *src, size_t len, size_t stride)
{
    ParkePicture *p = &c->pic;
    for (int y = 0; y < p->h && (size_t)(y + 1) * stride <= len; y++) {
        const uint8_t *s = src + (size_t)y * stride;
        uint8_t *d = p->data[0] + y * p->stride[0];
        for (int x = 0; x < p->w; x++)
            d[x] = s[2 * x];
        if (y & 1)
            continue;
        uint8_t *u = p->data[1] + (y / 2) * p->stride[1], *v = p->data[2] + (y / 2) * p->stride[2];
        for (int x = 0; x < p->w / 2; x++) {
            u[x] = s[4 * x + 1];
            v[x] = s[4 * x + 3];
        }
    }
}

static int jpeg_to_420(ParkeCamera *c, const uint8_t *src, size_t len)
{
    c->pkt->data = (uint8_t *)src;
    c->pkt->size = (int)len;
    int ret = avcodec_send_packet(c->jpeg, c->pkt);
    if (ret >= 0)
        ret = avcodec_receive_frame(c->jpeg, c->frame);
    if (ret < 0)
        return PARKE_ERR_DATA;
    AVFrame *f = c->frame;
    c->sws = sws_getCachedContext(c->sws, f->width, f->height, f->format, c->pic.w, c->pic.h,
                                  AV_PIX_FMT_YUV420P, SWS_BILINEAR, NULL, NULL, NULL);
    if (!c->sws) {
        av_frame_unref(f);
        return PARKE_ERR(ENOMEM);
    }
    int stride[3] = { (int)c->pic.stride[0], (int)c->pic.stride[1], (int)c->pic.stride[2] };
    sws_scale(c->sws, (const uint8_t *const *)f->data, f->linesize, 0, f->height, c->pic.data,
              stride);
    av_frame_unref(f);
    return 0;
}

int parke_camera_read(ParkeCamera *c, const ParkePicture **pic, char *err, size_t errlen)
{
    struct pollfd pf = { .fd = c->fd, .events = POLLIN };
    struct v4l2_buffer b = { .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP };
    for (;;) {
        if (xioctl(c->fd, VIDIOC_DQBUF, &b) == 0)
            break;
        if (errno != EAGAIN || poll(&pf, 1, 2000) <= 0) {
            snprintf(err, errlen, "camera: no frame: %s", errno == EAGAIN ? "timeout" : strerror(errno));
            return PARKE_ERR(EIO);
        }
    }
    int ret = 0;
    if (b.index < (uint32_t)c->nbufs && b.bytesused <= c->len[b.index]) {
        if (c->fourcc == V4L2_PIX_FMT_YUYV)
            yuyv_to_420(c, c->buf[b.index], b.bytesused, c->bytesperline);
        else
            ret = jpeg_to_420(c, c->buf[b.index], b.bytesused);
    }
    xioctl(c->fd, VIDIOC_QBUF, &b);
    if (ret < 0) {
        snprintf(err, errlen, "camera: bad frame: %s", parke_strerror(ret));
        return ret;
    }
    *pic = &c->pic;
    return 0;
}

void parke_camera_close(ParkeCamera **pc)
{
    ParkeCamera *c = *pc;
    if (!c)
        return;
    if (c->streaming) {
        enum v4l2_buf_type t = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        xioctl(c->fd, VIDIOC_STREAMOFF, &t);
    }
    for (int i = 0; i < c->nbufs; i++)
        v4l2_munmap(c->buf[i], c->len[i]);
    if (c->fd >= 0)
        v4l2_close(c->fd);
    sws_freeContext(c->sws);
    av_frame_free(&c->frame);
    av_packet_free(&c->pkt);
    avcodec_free_context(&c->jpeg);
    parke_picture_free(&c->pic);
    free(c);
    *pc = NULL;
}

#endif
