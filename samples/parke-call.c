/*
 * parke-call: a video call through a thin, lossy link.
 *
 *   parke-call --input CLIP --channel rate=4800,delay=150ms,loss=10% -o received.y4m
 *   parke-call --testface --script FILE --channel ... -o received.y4m
 *   parke-call --listen udp://127.0.0.1:5000 -o received.y4m          receiver
 *   parke-call --input CLIP --connect udp://127.0.0.1:5000 [--channel ...]   sender
 *
 * In one process (no --listen / --connect) sender -> channel -> receiver run
 * on a virtual clock: the call takes as long as the analysis and decoding
 * take, not as long as the clip, and the same seed gives the same call.
 * With --listen / --connect the two ends are separate processes on the real
 * clock over UDP or TCP (encoder/call.h does the work; protocol/transport.h
 * and protocol/channel.h move the packets; samples/parke-relay.c is the
 * link in between when the channel should not be in the sender).
 *
 * Output: one picture per sent frame (frames before the receiver joined are
 * black: nothing was decodable), as y4m or a PNG pattern.  A status line
 * every second and a summary at the end go to stderr; --summary adds one
 * line of key=value pairs for scripts and benchmarks.
 */
#include <getopt.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "call.h"
#include "call_window.h"
#include "channel.h"
#include "live.h"
#include "metrics.h"
#include "photo_fit.h"
#include "picture_io.h"
#include "pts.h"
#include "rate_control.h"
#include "render.h"
#include "script.h"
#include "testface.h"
#include "transport.h"

#define RING 512                /* pictures kept for comparison (about 20 s at 25 fps) */
#define CALL_KEY_WINDOW 8
#define CLOCK_TYPE 250          /* parke-call's clock packet (a reserved type, docs/call.md) */
#define UPGRADE_AFTER_US 2000000 /* the second keyframe at least this long after the first */
#define FRAMES_SHARE 0.4        /* the frames' rate control target: this share of the link */
#define UPGRADE_QUEUE_US 100000  /* and only when the link has drained to this */       /* frames the live encoder looks at for the first keyframe */

typedef struct Options {
    const char *input, *photo, *landmarks, *script, *out, *listen, *connect, *channel, *back;
    int testface, tf_w, tf_h;
    int texture_bytes, group, absolute_interval, copies, no_back;
    double vertex_step_mm;      /* --vertex-step, 0: from the link */
    int upgrade_bytes;          /* --upgrade-bytes: the second keyframe's texture, 0: none,
                                 * -1: from the link */
    int compare, summary, quiet, verbose, window;
    int64_t copy_rate;          /* --copy-rate, -1: a quarter of the channel rate */
    double frames_rate;         /* --frames-rate, -1: FRAMES_SHARE of the channel rate */
    double wait_s, idle_s, max_s;
    int64_t frames_hint;        /* --frames: the receiver pads to this many */
} Options;

/* ---- the frames to send ---- */

typedef struct Source {
    const ParkeModel *generic;
    /* script mode */
    ParkePicture photo;
    ParkePhotoFit pf;
    int have_pf;
    ParkeScript script;
    size_t next;
    int absent;
    /* clip mode */
    ParkeLive *live;
    ParkeLiveFrame lf;
    int have_key;
    ParkeStreamInput in;        /* what the keyframe gives the writer */
    int32_t au[PARKE_MAX_UNITS];
    const ParkePicture *pic;    /* the input picture of the last frame, or NULL */
    int64_t index;              /* frame number of the last frame */
    int64_t first;              /* clip: input index of frame 0 (the first face) */
    int64_t ready;              /* the last frame could go out when frame `ready` was
                                 * captured (later than its own number while the
                                 * keyframe window held it back) */
} Source;

static int script_open(Source *src, const Options *o, char *err, size_t errlen)
{
    float lm[PARKE_NUM_LANDMARKS][2];
    int ret;
    if (o->testface)
        ret = parke_testface_draw(src->generic, o->tf_w, o->tf_h, NULL, &src->photo, lm);
    else if ((ret = parke_pts_load(o->landmarks, lm, err, errlen)) >= 0)
        ret = parke_image_load(o->photo, &src->photo, err, errlen);
    if (ret < 0) {
        if (o->testface)
            snprintf(err, errlen, "cannot draw the test face: %s", parke_strerror(ret));
        return ret;
    }
    if ((ret = parke_photo_fit(src->generic, src->photo.w, src->photo.h, lm,
                               PARKE_FIT_INTERP_SPRING, 0, &src->pf, err, errlen)) < 0)
        return ret;
    src->have_pf = 1;
    ParkeScriptFrame start;
    parke_photo_fit_start(&src->pf, &start);
    if ((ret = parke_script_load(o->script, src->pf.specific, &start, &src->script, err, errlen)) < 0)
        return ret;
    src->in = (ParkeStreamInput){ .generic = src->generic, .specific = src->pf.specific,
                                  .keyframe = &src->photo, .key_pose = src->pf.pose,
                                  .key_au = src->pf.au, .rate_num = 25, .rate_den = 1 };
    src->have_key = 1;
    src->index = -1;
    return 0;
}

/* Clip mode: analyse until the first keyframe, so the writer can open. */
static int live_open(Source *src, const Options *o, char *err, size_t errlen)
{
    ParkeLiveSettings ls;
    parke_live_default_settings(&ls);
    /* a file takes the best keyframe of 2 s; a call cannot wait that long
     * before its first frame (on fgnet_franck the best of 8 frames scores
     * 0.267, of 50 frames 0.277) */
    ls.key.window = CALL_KEY_WINDOW;
    ls.body = 0;   /* the call's stream carries no body motion */
    ls.shade = 0;  /* nor shading */
    int ret = parke_live_open(&src->live, o->input, NULL, &ls, err, errlen);
    if (ret < 0)
        return ret;
    while ((ret = parke_live_next(src->live, &src->lf, err, errlen)) == 0) {
        const ParkeLiveKeyframe *k = parke_live_keyframe(src->live);
        if (k && (src->lf.flags & PARKE_LIVE_KEYFRAME)) {
            const ParkeMediaInfo *mi = parke_live_info(src->live);
            src->in = (ParkeStreamInput){ .generic = k->generic, .specific = k->specific,
                                          .keyframe = k->pic, .key_pose = k->pose, .key_au = k->au,
                                          .rate_num = mi->rate_num, .rate_den = mi->rate_den };
            src->have_key = 1;
            src->first = src->lf.index;
            src->index = -1;
            src->ready = parke_live_frames_read(src->live) - 1 - src->first;
            return 0;
        }
    }
    if (ret == PARKE_ERR_EOF)
        snprintf(err, errlen, "%s: no face in the whole clip", o->input);
    return ret < 0 ? ret : PARKE_ERR_NOFACE;
}

static int source_open(Source *src, const Options *o, char *err, size_t errlen)
{
    memset(src, 0, sizeof(*src));
    src->generic = parke_model_builtin();
    if (!src->generic) {
        snprintf(err, errlen, "the built-in head model does not load");
        return PARKE_ERR_DATA;
    }
    return o->input ? live_open(src, o, err, errlen) : script_open(src, o, err, errlen);
}

static void source_close(Source *src)
{
    parke_live_close(&src->live);
    parke_script_free(&src->script);
    if (src->have_pf)
        parke_photo_fit_free(&src->pf);
    parke_picture_free(&src->photo);
}

static void script_frame(Source *src, ParkeStreamFrame *f)
{
    const ParkeScriptFrame *sf = &src->script.frames[src->next++];
    if (sf->event == PARKE_SCRIPT_EVENT_LOST)
        src->absent = 1;
    else if (sf->event == PARKE_SCRIPT_EVENT_FOUND)
        src->absent = 0;
    else if (sf->event == PARKE_SCRIPT_EVENT_RESYNC)
        f->flags |= PARKE_STREAM_RESYNC;
    if (src->absent) {
        f->flags = PARKE_STREAM_FACE_ABSENT;
        f->lost_reason = PARKE_FACE_LOST_NO_FACE;
    }
    parke_photo_fit_params(&src->pf, sf, &f->pose, src->au);
    src->pic = NULL;
}

/* The next frame: 0, PARKE_ERR_EOF, or an error.  A later keyframe of the
 * live analysis is not sent (the writer codes one sequence; the new person
 * or scene is tracked against the first keyframe). */
static int source_next(Source *src, ParkeStreamFrame *f, char *err, size_t errlen)
{
    memset(f, 0, sizeof(*f));
    f->au = src->au;
    if (!src->live) {
        if (src->next >= src->script.nframes)
            return PARKE_ERR_EOF;
        script_frame(src, f);
        src->ready = ++src->index;
        return 0;
    }
    if (src->index >= 0) {      /* the keyframe's own frame was read by live_open */
        int ret = parke_live_next(src->live, &src->lf, err, errlen);
        if (ret < 0)
            return ret;
    }
    src->index = src->lf.index - src->first;
    src->ready = parke_live_frames_read(src->live) - 1 - src->first;
    if (src->ready < src->index)
        src->ready = src->index;
    src->pic = src->lf.pic;
    if (src->lf.flags & PARKE_LIVE_FACE) {
        f->pose = src->lf.pose;
        memcpy(src->au, src->lf.au, sizeof(src->au));
    } else {
        f->flags = PARKE_STREAM_FACE_ABSENT;
        f->lost_reason = PARKE_FACE_LOST_NO_FACE;
    }
    return 0;
}

/* ---- what the receiver shows ---- */

typedef struct Ring {
    ParkePicture pic[RING];
    int64_t number[RING];
} Ring;

static void ring_put(Ring *r, int64_t n, const ParkePicture *pic)
{
    ParkePicture *p = &r->pic[n % RING];
    if (p->w != pic->w || p->h != pic->h) {
        parke_picture_free(p);
        if (parke_picture_alloc(p, pic->w, pic->h) < 0)
            return;
    }
    parke_picture_copy(p, pic);
    r->number[n % RING] = n;
}

static const ParkePicture *ring_get(const Ring *r, int64_t n)
{
    const ParkePicture *p = &r->pic[n % RING];
    return n >= 0 && p->w && r->number[n % RING] == n ? p : NULL;
}

static void ring_free(Ring *r)
{
    for (int i = 0; i < RING; i++)
        parke_picture_free(&r->pic[i]);
}

/* Y-PSNR over a whole call from the mean squared error of all its frames
 * (frames identical to the reference count as error 0), SSIM as a mean. */
typedef struct Quality {
    double mse_sum, ssim_sum;
    int64_t n;
} Quality;

static void quality_add(Quality *q, const ParkePicture *a, const ParkePicture *b)
{
    if (!a || !b || a->w != b->w || a->h != b->h)
        return;
    double ssim[4];
    double psnr = parke_picture_psnr_y(a, b);
    parke_picture_ssim(a, b, ssim);
    q->mse_sum += isfinite(psnr) ? 255.0 * 255.0 / pow(10, psnr / 10) : 0;
    q->ssim_sum += ssim[0];
    q->n++;
}

/* 99 dB stands for "identical". */
static double quality_psnr(const Quality *q)
{
    if (!q->n)
        return 0;
    double mse = q->mse_sum / (double)q->n;
    return mse > 0 ? fmin(99, 10 * log10(255.0 * 255.0 / mse)) : 99;
}

typedef struct Output {
    const char *path;
    ParkeY4mWriter *y4m;
    int png;
    int64_t written;            /* pictures written, = next frame number */
    ParkePicture last;          /* the last picture shown (for padding) */
    int failed;
} Output;

static int write_png(Output *out, const ParkePicture *pic)
{
    char path[4096], err[256];
    snprintf(path, sizeof(path), out->path, (int)out->written);
    int ret = parke_png_write_picture(path, pic, err, sizeof(err));
    if (ret < 0)
        fprintf(stderr, "parke-call: %s\n", err);
    return ret;
}

static int output_picture(Output *out, const ParkePicture *pic, int rate_num, int rate_den)
{
    char err[256];
    if (!out->path) {
        out->written++;         /* counted all the same (--window, --summary only) */
        return 0;
    }
    if (!out->png && !out->y4m &&
        parke_y4m_open(&out->y4m, out->path, pic->w, pic->h, rate_num, rate_den, err,
                       sizeof(err)) < 0) {
        fprintf(stderr, "parke-call: %s\n", err);
        return PARKE_ERR(EIO);
    }
    int ret = out->png ? write_png(out, pic) : parke_y4m_write(out->y4m, pic);
    if (ret >= 0)
        out->written++;
    return ret;
}

/* Frame n is to be shown: first black pictures for frames nothing could be
 * decoded for (before the join), then it. */
static int output_frame(Output *out, int64_t n, const ParkePicture *pic, int rate_num, int rate_den)
{
    int ret = 0;
    if (out->last.w != pic->w || out->last.h != pic->h) {
        parke_picture_free(&out->last);
        if ((ret = parke_picture_alloc(&out->last, pic->w, pic->h)) < 0)
            return ret;
        for (int p = 0; p < 3; p++) {   /* black: Y 16, Cb = Cr = 128 */
            int h = p ? (pic->h + 1) / 2 : pic->h, w = p ? (pic->w + 1) / 2 : pic->w;
            for (int y = 0; y < h; y++)
                memset(out->last.data[p] + y * out->last.stride[p], p ? 128 : 16, (size_t)w);
        }
    }
    while (out->written < n && ret >= 0)
        ret = output_picture(out, &out->last, rate_num, rate_den);
    if (ret >= 0 && out->written == n) {
        parke_picture_copy(&out->last, pic);
        ret = output_picture(out, pic, rate_num, rate_den);
    }
    return ret;
}

/* ---- statistics ---- */

typedef struct Latency {
    double *ms;
    size_t n, cap;
} Latency;

static void latency_add(Latency *l, double ms)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 1024;
        double *p = realloc(l->ms, cap * sizeof(*p));
        if (!p)
            return;
        l->ms = p;
        l->cap = cap;
    }
    l->ms[l->n++] = ms;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

typedef struct Call {
    const Options *o;
    int64_t now;                /* us since the start of the call */
    int rate_num, rate_den;
    int64_t frame_us;           /* one frame period */
    ParkeCallSender *cs;
    ParkeCallReceiver *cr;
    ParkeChannel *fwd, *back;   /* NULL: straight to the transport */
    ParkeTransport *tp;         /* separate processes */
    int64_t sent;               /* frames given to the sender */
    ParkeStreamSettings stream; /* the sender's writer settings */
    int64_t upgrade_at;         /* the second keyframe not before then, INT64_MAX: sent */
    int64_t link_bps;           /* the --channel rate, 0: not known */
    int64_t peer_start;         /* receiver: the sender's clock at call time 0, 0: not known */
    int64_t rx_start;           /* receiver: its clock at its call time 0 (the first packet) */
    int64_t next_clock;         /* sender: the next clock packet */
    int64_t start;              /* sender: CLOCK_MONOTONIC of call time 0 */
    int64_t link_free;          /* what was sent has left a link of that rate by then */
    Ring src, recon;
    Quality q_src, q_recon;
    Output out;
    CallWindow *win;            /* --window */
    int window_failed;
    Latency lat;
    uint64_t rx_bytes, rx_bytes_mark, tx_bytes;
    int64_t next_status;
    int status_tty;
    int script_source;
} Call;

static const char *state_name(const Call *c)
{
    if (!c->cr)
        return "sending";
    unsigned s = parke_decoder_status(parke_call_receiver_decoder(c->cr));
    if (s & PARKE_STATUS_ENDED)
        return "ended";
    if (s & PARKE_STATUS_FACE_ABSENT)
        return "face absent";
    if (!(s & PARKE_STATUS_HAVE_SEQUENCE))
        return "waiting";
    if (!(s & PARKE_STATUS_READY))
        return "joining";
    return s & PARKE_STATUS_SYNCED ? "synced" : "concealing";
}

static void status_line(Call *c, int last)
{
    if (c->o->quiet || (!c->cr && !c->cs)) {
        c->next_status = INT64_MAX;     /* no status: no wake-ups for it either */
        return;
    }
    if (!last && c->now < c->next_status)
        return;
    double kbps = (double)(c->rx_bytes - c->rx_bytes_mark) * 8 / 1000.0;
    c->rx_bytes_mark = c->rx_bytes;
    c->next_status = c->now + 1000000;
    if (c->cr) {
        const ParkeJitterStats *js = parke_call_receiver_jitter(c->cr);
        const ParkeCallReceiverStats *st = parke_call_receiver_stats(c->cr);
        double loss = js->released + js->lost ? 100.0 * js->lost / (js->released + js->lost) : 0;
        fprintf(stderr, "%s%7.1f s  %6.2f kbit/s  loss %5.1f %%  %-10s  frames %llu (%llu concealed)%s",
                c->status_tty ? "\r" : "", c->now / 1e6, kbps, loss, state_name(c),
                (unsigned long long)st->frames, (unsigned long long)st->concealed,
                c->status_tty && !last ? "" : "\n");
    } else {
        const ParkeCallSenderStats *ss = parke_call_sender_stats(c->cs);
        fprintf(stderr, "%s%7.1f s  sent %llu frames, %.2f kbit/s  requests %llu%s",
                c->status_tty ? "\r" : "", c->now / 1e6, (unsigned long long)c->sent,
                c->now > 100000 ? c->tx_bytes * 8e3 / c->now : 0.0, (unsigned long long)ss->requests,
                c->status_tty && !last ? "" : "\n");
    }
}

/* ---- plumbing between the two ends ---- */

static volatile sig_atomic_t stop;     /* SIGINT, SIGTERM: end the call */

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

static int64_t clock_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int recon_cb(void *opaque, const ParkeReconFrame *f)
{
    Call *c = opaque;
    ring_put(&c->recon, f->frame_number, f->pic);
    return 0;
}

static int wire_fwd(void *opaque, const uint8_t *p, size_t n)
{
    Call *c = opaque;
    c->tx_bytes += n;
    if (c->link_bps > 0) {      /* when what was sent will have left the link */
        if (c->link_free < c->now)
            c->link_free = c->now;
        c->link_free += (int64_t)n * 8000000 / c->link_bps;
    }
    if (c->fwd)
        return parke_channel_send(c->fwd, c->now, p, n) < 0 ? PARKE_ERR(EIO) : 0;
    int ret = parke_transport_send(c->tp, p, n);
    return ret < 0 && ret != PARKE_ERR(EPIPE) ? ret : 0;   /* a gone peer ends the call later */
}

static int wire_back(void *opaque, const uint8_t *p, size_t n)
{
    Call *c = opaque;
    if (c->back)
        return parke_channel_send(c->back, c->now, p, n) < 0 ? PARKE_ERR(EIO) : 0;
    int ret = parke_transport_send(c->tp, p, n);
    return ret < 0 && ret != PARKE_ERR(EPIPE) ? ret : 0;
}

/* --window: open it on the first picture, then show each one. */
static int window_frame(Call *c, const ParkePicture *pic, int64_t now)
{
    char err[256];
    if (!c->o->window)
        return 0;
    if (!c->win && call_window_open(&c->win, "parke-call", pic->w, pic->h, err, sizeof(err)) < 0) {
        fprintf(stderr, "\nparke-call: %s\n", err);
        c->window_failed = 1;
        return PARKE_ERR(EIO);
    }
    int ret = call_window_show(c->win, pic, now);
    if (call_window_closed(c->win))
        stop = 1;               /* the user closed the window: the call ends */
    return ret;
}

static int frame_cb(void *opaque, const ParkePicture *pic, const ParkeFrameInfo *info, int64_t now)
{
    Call *c = opaque;
    int64_t n = info->frame_number;
    if (!c->frame_us && info->rate_num > 0) {
        c->rate_num = info->rate_num;
        c->rate_den = info->rate_den;
        c->frame_us = (int64_t)1000000 * info->rate_den / info->rate_num;
    }
    latency_add(&c->lat, (now - n * c->frame_us) / 1000.0);
    if (c->o->verbose && info->events)
        fprintf(stderr, "%s%8.3f s  frame %lld:%s%s%s%s%s%s\n", c->status_tty ? "\r" : "", now / 1e6,
                (long long)n, info->events & PARKE_EVENT_JOINED ? " joined" : "",
                info->events & PARKE_EVENT_LOST ? " state lost" : "",
                info->events & PARKE_EVENT_RESYNCED ? " resynced" : "",
                info->events & PARKE_EVENT_FACE_LOST ? " face lost" : "",
                info->events & PARKE_EVENT_FACE_FOUND ? " face found" : "",
                info->events & PARKE_EVENT_NEW_SEQUENCE ? " new sequence" : "");
    if (c->o->compare) {
        /* script mode: the source is the rendered animation itself */
        quality_add(&c->q_src, ring_get(c->script_source ? &c->recon : &c->src, n), pic);
        quality_add(&c->q_recon, ring_get(&c->recon, n), pic);
    }
    int ret = output_frame(&c->out, n, pic, c->rate_num, c->rate_den);
    return ret < 0 ? ret : window_frame(c, pic, now);
}

/* A packet arrived for the receiver (from the channel or the socket). */
static int to_receiver(Call *c, const uint8_t *p, size_t n)
{
    c->rx_bytes += n;
    ParkePacketHeader h;
    const uint8_t *payload;
    if (parke_packet_peek(p, n, &h) > 0 && h.type == CLOCK_TYPE) {
        if (parke_packet_parse(p, n, &h, &payload) == (int)n && h.payload_length == 8) {
            int64_t t = 0;
            for (int i = 0; i < 8; i++)
                t = t << 8 | payload[i];
            c->peer_start = t;
        }
        return 0;               /* parke-call's own: not for the decoder */
    }
    return parke_call_receiver_packet(c->cr, c->now, p, n);
}

/* Across processes: the sender's CLOCK_MONOTONIC time of call time 0 (the
 * capture of frame 0), in a packet of a reserved type that only parke-call
 * sends and reads (docs/call.md), every second: the receiver measures
 * latency and time to first frame from it, both ends being on one machine. */
static int send_clock(Call *c, int64_t start)
{
    uint8_t payload[8], pkt[64];
    for (int i = 0; i < 8; i++)
        payload[i] = (uint8_t)((uint64_t)start >> (56 - 8 * i));
    ParkePacketHeader h = { .version = PARKE_PACKET_VERSION, .type = CLOCK_TYPE,
                            .payload_length = 8 };
    int n = parke_packet_write(pkt, sizeof(pkt), &h, payload);
    if (n < 0)
        return n;
    c->tx_bytes += (uint64_t)n;
    c->next_clock = c->now + 1000000;
    n = parke_transport_send(c->tp, pkt, (size_t)n);
    return n < 0 && n != PARKE_ERR(EPIPE) ? n : 0;
}

static int64_t min64(int64_t a, int64_t b)
{
    return a < b ? a : b;
}

/* Everything due at c->now inside one process. */
static int local_step(Call *c)
{
    uint8_t p[PARKE_CHANNEL_MAX_PACKET];
    int n, ret = 0;
    while (ret >= 0 && (n = parke_channel_recv(c->fwd, c->now, p, sizeof(p), NULL)) > 0)
        ret = to_receiver(c, p, (size_t)n);
    /* (before the sender opens, while the keyframe is chosen, requests find
     * nobody to answer them) */
    while (ret >= 0 && (n = parke_channel_recv(c->back, c->now, p, sizeof(p), NULL)) > 0 && c->cs)
        ret = parke_call_sender_back(c->cs, c->now, p, (size_t)n);
    if (ret >= 0 && c->cs)
        ret = parke_call_sender_poll(c->cs, c->now);
    if (ret >= 0)
        ret = parke_call_receiver_poll(c->cr, c->now);
    status_line(c, 0);
    return ret;
}

static int64_t local_next(const Call *c)
{
    int64_t next = min64(parke_channel_next(c->fwd), parke_channel_next(c->back));
    next = min64(next, parke_call_sender_next(c->cs));
    next = min64(next, parke_call_receiver_next(c->cr));
    return min64(next, c->next_status);
}

static int local_advance(Call *c, int64_t until)
{
    int ret = 0;
    while (ret >= 0 && !stop) {
        int64_t next = local_next(c);
        if (next <= c->now)
            next = c->now + 1;
        if (next > until)
            break;
        c->now = next;
        ret = local_step(c);
    }
    if (ret >= 0) {
        c->now = until;
        ret = local_step(c);
    }
    return ret;
}

/* Nothing in flight any more (the receiver's timers do not count). */
static int local_quiet(const Call *c)
{
    return parke_channel_pending(c->fwd) == 0 && parke_channel_pending(c->back) == 0 &&
           parke_call_sender_next(c->cs) == INT64_MAX;
}

/* ---- the two ends ---- */

static int64_t frame_us(const Source *src)
{
    return (int64_t)1000000 * src->in.rate_den / src->in.rate_num;
}

static int open_sender(Call *c, Source *src, char *err, size_t errlen)
{
    const Options *o = c->o;
    ParkeCallSenderSettings ss;
    parke_call_sender_default_settings(&ss);
    ss.stream.texture.target_bytes = o->texture_bytes;
    ss.stream.vertex_step = (int)lround(o->vertex_step_mm * 65536);
    if (o->group)
        ss.stream.group_frames = o->group;
    if (o->absolute_interval >= 0)
        ss.stream.absolute_interval = o->absolute_interval;
    if (o->copies)
        ss.protect.copies = o->copies;
    if (o->compare) {
        ss.stream.recon = recon_cb;
        ss.stream.recon_opaque = c;
    }
    /* repetitions paced at a quarter of the link rate when it is known */
    ParkeChannelSettings chs;
    parke_channel_default_settings(&chs);
    if (o->channel && parke_channel_parse(&chs, o->channel, err, errlen) == 0)
        ss.protect.copy_rate_bps = chs.rate_bps / 4;
    c->link_bps = chs.rate_bps;
    if (o->copy_rate >= 0)
        ss.protect.copy_rate_bps = o->copy_rate;
    ss.rate_bps = o->frames_rate;
    c->script_source = src->live == NULL;
    c->rate_num = src->in.rate_num;
    c->rate_den = src->in.rate_den;
    c->frame_us = (int64_t)1000000 * c->rate_den / c->rate_num;
    c->stream = ss.stream;
    c->upgrade_at = o->upgrade_bytes > 0 ? c->now + UPGRADE_AFTER_US : INT64_MAX;
    return parke_call_sender_open(&c->cs, &ss, &src->in, c->now, wire_fwd, c, err, errlen);
}

static int open_receiver(Call *c)
{
    ParkeCallReceiverSettings rs;
    parke_call_receiver_default_settings(&rs);
    rs.back_channel = !c->o->no_back;
    return parke_call_receiver_open(&c->cr, &rs, c->now, frame_cb, wire_back, c);
}

/* Forward channel from --channel; the way back has the same delay (and the
 * same rate: a symmetric link) unless --back says otherwise. */
static int open_channels(Call *c, int both, char *err, size_t errlen)
{
    ParkeChannelSettings fs, bs;
    parke_channel_default_settings(&fs);
    int ret = parke_channel_parse(&fs, c->o->channel ? c->o->channel : "", err, errlen);
    if (ret < 0 || (ret = parke_channel_open(&c->fwd, &fs)) < 0 || !both)
        return ret;
    parke_channel_default_settings(&bs);
    bs.delay_us = fs.delay_us;
    bs.rate_bps = fs.rate_bps;
    bs.seed = fs.seed + 1;
    if (c->o->back && (ret = parke_channel_parse(&bs, c->o->back, err, errlen)) < 0)
        return ret;
    return parke_channel_open(&c->back, &bs);
}

/* The next frame from the source; 1 at the end of the input.  It goes out
 * at frame_time(). */
static int next_frame(Call *c, Source *src, ParkeStreamFrame *f, char *err, size_t errlen)
{
    int ret = source_next(src, f, err, errlen);
    if (ret == PARKE_ERR_EOF || (c->o->max_s > 0 && c->sent * c->frame_us >= c->o->max_s * 1e6))
        return 1;
    return ret;
}

/* When the frame source_next gave last is there to send: its capture, or
 * the capture of the frame that ended the keyframe window holding it. */
static int64_t frame_time(const Source *src, int64_t frame_us)
{
    return src->ready * frame_us;
}

/* The second keyframe: the same picture, model and pose (the analysis
 * tracks against them), its texture coded with more bytes, once the first
 * setup and its copies have left (they would queue in front of it). */
static int upgrade(Call *c, Source *src, const ParkeStreamFrame *f, char *err, size_t errlen)
{
    if (c->now < c->upgrade_at || parke_call_sender_next(c->cs) != INT64_MAX ||
        c->link_free > c->now + UPGRADE_QUEUE_US || (f->flags & PARKE_STREAM_FACE_ABSENT))
        return 0;
    c->upgrade_at = INT64_MAX;
    ParkeStreamSettings s = c->stream;
    s.texture.target_bytes = c->o->upgrade_bytes;
    return parke_call_sender_new_keyframe(c->cs, c->now, &src->in, &s, 0, err, errlen);
}

/* That frame into the sender at c->now. */
static int send_frame(Call *c, Source *src, const ParkeStreamFrame *f, char *err, size_t errlen)
{
    int ret = upgrade(c, src, f, err, errlen);
    if (ret < 0)
        return ret;
    if (c->o->compare && src->pic)
        ring_put(&c->src, c->sent, src->pic);
    c->sent++;
    return parke_call_sender_frame(c->cs, c->now, f);
}

static int run_local(Call *c, Source *src, char *err, size_t errlen)
{
    /* the clock starts with the capture of frame 0; the setup goes out when
     * the keyframe has been chosen */
    int ret = open_channels(c, 1, err, errlen);
    if (ret >= 0 && (ret = open_receiver(c)) >= 0 &&
        (ret = local_advance(c, frame_time(src, frame_us(src)))) >= 0)
        ret = open_sender(c, src, err, errlen);
    while (ret >= 0 && !stop) {
        ParkeStreamFrame f;
        if ((ret = next_frame(c, src, &f, err, errlen)) != 0 ||
            (ret = local_advance(c, frame_time(src, c->frame_us))) < 0 ||
            (ret = send_frame(c, src, &f, err, errlen)) < 0)
            break;
    }
    if (ret >= 0)
        ret = parke_call_sender_finish(c->cs, c->now);
    /* let everything in flight arrive; give up after a minute of virtual time */
    for (int64_t end = c->now + 60000000; ret >= 0 && !stop && !local_quiet(c) && c->now < end;)
        ret = local_advance(c, min64(local_next(c), end));
    if (ret >= 0)
        ret = local_advance(c, c->now + 1000000);      /* the jitter buffer's last wait */
    if (ret >= 0)
        ret = parke_call_receiver_finish(c->cr, c->now);
    return ret;
}

static int open_transport(Call *c, const char *url, int mode)
{
    ParkeTransportSettings ts;
    parke_transport_default_settings(&ts);
    ts.stream_id = 0;
    int ret = parke_transport_open(&c->tp, url, mode, &ts);
    if (ret < 0)
        fprintf(stderr, "parke-call: %s: %s\n", url, parke_strerror(ret));
    return ret;
}

/* Real time: wait for the socket up to `until` (us since the start). */
static void wait_socket(Call *c, int64_t start, int64_t until)
{
    int64_t left = until - (clock_us() - start);
    int ms = left <= 0 ? 0 : left > 100000 ? 100 : (int)((left + 999) / 1000);
    struct pollfd p = { .fd = parke_transport_fd(c->tp), .events = POLLIN };
    if (ms > 0)
        poll(&p, p.fd >= 0, ms);
    c->now = clock_us() - start;
}

/* Sender process: back packets in, channel (if any) out, repetitions. */
static int sender_service(Call *c)
{
    uint8_t p[PARKE_CHANNEL_MAX_PACKET];
    int n, ret = 0;
    while (ret >= 0 && (n = parke_transport_recv(c->tp, p, sizeof(p), 0)) > 0)
        ret = parke_call_sender_back(c->cs, c->now, p, (size_t)n);
    if (n == PARKE_ERR_EOF)
        return PARKE_ERR_EOF;       /* the tcp peer has gone */
    while (ret >= 0 && c->fwd && (n = parke_channel_recv(c->fwd, c->now, p, sizeof(p), NULL)) > 0)
        parke_transport_send(c->tp, p, (size_t)n);
    if (ret >= 0)
        ret = parke_call_sender_poll(c->cs, c->now);
    if (ret >= 0 && c->now >= c->next_clock)
        ret = send_clock(c, c->start);
    parke_transport_flush(c->tp, 0);
    status_line(c, 0);
    return ret;
}

static int sender_wait(Call *c, int64_t start, int64_t until)
{
    int ret = 0;
    do {
        int64_t next = min64(until, parke_call_sender_next(c->cs));
        if (c->fwd)
            next = min64(next, parke_channel_next(c->fwd));
        wait_socket(c, start, next);
        ret = sender_service(c);
    } while (ret >= 0 && c->now < until && !stop);
    return ret;
}

static int run_connect(Call *c, Source *src, char *err, size_t errlen)
{
    /* always a channel (a perfect one without --channel): the setup that the
     * writer makes while it opens waits in it and leaves when the clock
     * starts, together with the first frames */
    int ret = open_transport(c, c->o->connect, PARKE_TRANSPORT_CONNECT);
    if (ret >= 0)
        ret = open_channels(c, 0, err, errlen);
    /* the clock starts with the capture of frame 0: the keyframe window
     * (analysed before the call began) is behind us already; as on the
     * virtual clock, the time the setup takes to code is not counted */
    c->now = frame_time(src, frame_us(src));
    if (ret >= 0)
        ret = open_sender(c, src, err, errlen);
    int64_t start = clock_us() - c->now;
    c->start = start;
    if (ret >= 0)
        ret = send_clock(c, start);
    while (ret >= 0 && !stop) {
        ParkeStreamFrame f;
        if ((ret = next_frame(c, src, &f, err, errlen)) != 0 ||
            (ret = sender_wait(c, start, frame_time(src, c->frame_us))) < 0 ||
            (ret = send_frame(c, src, &f, err, errlen)) < 0)
            break;
    }
    if (ret >= 0)
        ret = parke_call_sender_finish(c->cs, c->now);
    for (int64_t end = c->now + 30000000; ret >= 0 && !stop && c->now < end &&
         (parke_call_sender_next(c->cs) != INT64_MAX || (c->fwd && parke_channel_pending(c->fwd)));)
        ret = sender_wait(c, start, c->now + 100000);
    if (ret == PARKE_ERR_EOF)
        ret = 0;                    /* the receiver hung up: the call is over */
    parke_transport_flush(c->tp, 2000);
    status_line(c, 1);
    return ret;
}

static int receiver_service(Call *c, int64_t *last_packet)
{
    uint8_t p[PARKE_PACKET_MAX];
    int n, ret = 0;
    while (ret >= 0 && (n = parke_transport_recv(c->tp, p, sizeof(p), 0)) > 0) {
        *last_packet = c->now;
        ret = to_receiver(c, p, (size_t)n);
    }
    if (ret >= 0)
        ret = parke_call_receiver_poll(c->cr, c->now);
    parke_transport_flush(c->tp, 0);
    status_line(c, 0);
    return ret;
}

/* Wait for the first packet; the receiver's clock starts at its arrival
 * (times are then from the first packet, the two ends having no common
 * clock: latency does not include the first packet's own delay). */
static int first_packet(Call *c, uint8_t *p, size_t cap)
{
    int64_t give_up = clock_us() + (int64_t)(c->o->wait_s * 1e6);
    while (!stop) {
        int64_t left = give_up - clock_us();
        if (left <= 0)
            break;
        int n = parke_transport_recv(c->tp, p, cap, left > 200000 ? 200 : (int)(left / 1000));
        if (n > 0)
            return n;
        if (n != PARKE_ERR(EAGAIN))
            return n;
    }
    if (!stop)
        fprintf(stderr, "parke-call: nothing came in %.0f s\n", c->o->wait_s);
    return PARKE_ERR(ETIMEDOUT);
}

static int run_listen(Call *c)
{
    uint8_t p[PARKE_PACKET_MAX];
    int ret = open_transport(c, c->o->listen, PARKE_TRANSPORT_LISTEN), n = 0;
    if (ret >= 0 && (n = ret = first_packet(c, p, sizeof(p))) > 0)
        ret = open_receiver(c);
    int64_t start = clock_us(), last_packet = 0;
    c->rx_start = start;
    if (ret >= 0)
        ret = to_receiver(c, p, (size_t)n);
    while (ret >= 0 && !stop) {
        unsigned s = parke_decoder_status(parke_call_receiver_decoder(c->cr));
        if (s & PARKE_STATUS_ENDED)
            break;
        if (c->now - last_packet > c->o->idle_s * 1e6 ||
            (c->o->max_s > 0 && c->now > c->o->max_s * 1e6)) {
            if (!c->o->quiet)
                fprintf(stderr, "\nparke-call: no packet for %.1f s: the sender has gone\n",
                        c->o->idle_s);
            break;
        }
        wait_socket(c, start, min64(parke_call_receiver_next(c->cr), c->now + 100000));
        ret = receiver_service(c, &last_packet);
    }
    if (ret >= 0)
        ret = parke_call_receiver_finish(c->cr, c->now);
    status_line(c, 1);
    return ret;
}

/* ---- summary ---- */

static void summary(Call *c)
{
    const Options *o = c->o;
    double fs = c->frame_us / 1e6;
    double secs = c->sent ? c->sent * fs : c->now / 1e6;
    double lat_mean = 0, lat_med = 0, lat_max = 0;
    if (c->lat.n) {
        qsort(c->lat.ms, c->lat.n, sizeof(double), cmp_double);
        for (size_t i = 0; i < c->lat.n; i++)
            c->lat.ms[i] += (double)(c->peer_start ? c->rx_start - c->peer_start : 0) / 1000;
        for (size_t i = 0; i < c->lat.n; i++)
            lat_mean += c->lat.ms[i] / (double)c->lat.n;
        lat_med = c->lat.ms[c->lat.n / 2];
        lat_max = c->lat.ms[c->lat.n - 1];
    }
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    double kbps = secs > 0 ? c->tx_bytes * 8 / secs / 1000 : 0;
    if (!c->cr) {
        const ParkeCallSenderStats *ss = parke_call_sender_stats(c->cs);
        if (!o->quiet)
            fprintf(stderr, "parke-call: sent %lld frames (%.1f s) at %.2f kbit/s; %llu refresh "
                    "requests (%llu sync and %llu setup answered)\n", (long long)c->sent, secs,
                    kbps, (unsigned long long)ss->requests, (unsigned long long)ss->sync_answers,
                    (unsigned long long)ss->setup_answers);
        if (o->summary)
            printf("summary: frames_sent=%lld kbps=%.3f requests=%llu peak_rss_kb=%ld\n",
                   (long long)c->sent, kbps, (unsigned long long)ss->requests, ru.ru_maxrss);
        return;
    }
    const ParkeCallReceiverStats *st = parke_call_receiver_stats(c->cr);
    const ParkeJitterStats *js = parke_call_receiver_jitter(c->cr);
    /* across processes, times from the sender's clock when it sent it */
    int64_t offset = c->peer_start ? c->rx_start - c->peer_start : 0;
    double ttff = st->first_frame_us >= 0 ? (st->first_frame_us + offset) / 1e6 : -1;
    const char *clock = !o->listen ? "the capture of frame 0, on the call's clock"
                        : c->peer_start ? "the sender's capture of frame 0 (its clock packet)"
                                        : "this end's first packet: the sender sent no clock";
    double rec_mean = st->recoveries ? (double)st->recovery_frames_sum / st->recoveries * fs : 0;
    double rec_max = (double)st->recovery_frames_max * fs;
    double psnr = quality_psnr(&c->q_src);
    double ssim = c->q_src.n ? c->q_src.ssim_sum / c->q_src.n : 0;
    double psnr_lf = quality_psnr(&c->q_recon);
    double ssim_lf = c->q_recon.n ? c->q_recon.ssim_sum / c->q_recon.n : 0;
    if (!o->quiet) {
        fprintf(stderr, "parke-call: %lld frames shown", (long long)c->out.written);
        if (c->sent)
            fprintf(stderr, " of %lld sent", (long long)c->sent);
        fprintf(stderr, " (%llu decoded, %llu interpolated, %llu concealed, %llu without face, "
                "%u black before the join)\n", (unsigned long long)st->decoded,
                (unsigned long long)st->interpolated, (unsigned long long)st->concealed,
                (unsigned long long)st->absent, st->first_frame_us >= 0 ? st->first_frame_number : 0);
        fprintf(stderr, "parke-call: time to first frame %.2f s; end-to-end latency mean %.0f ms, "
                "median %.0f ms, max %.0f ms (from %s)\n", ttff, lat_mean, lat_med, lat_max, clock);
        fprintf(stderr, "parke-call: %llu losses of state, %llu recoveries (mean %.2f s, max %.2f "
                "s of concealed video); packets lost %llu, duplicates %llu, reordered %llu, late "
                "%llu; refresh requests %llu sync, %llu setup\n",
                (unsigned long long)st->losses, (unsigned long long)st->recoveries, rec_mean,
                rec_max, (unsigned long long)js->lost, (unsigned long long)js->duplicates,
                (unsigned long long)js->reordered, (unsigned long long)js->late,
                (unsigned long long)st->sync_requests, (unsigned long long)st->setup_requests);
        if (c->q_src.n || c->q_recon.n)
            fprintf(stderr, "parke-call: received vs source: Y-PSNR %.2f dB, SSIM %.4f (%lld "
                    "frames); vs the loss-free call: %.2f dB, %.4f\n", psnr, ssim,
                    (long long)c->q_src.n, psnr_lf, ssim_lf);
        if (c->fwd) {
            const ParkeChannelStats *ch = parke_channel_stats(c->fwd);
            fprintf(stderr, "parke-call: sent %.2f kbit/s; channel: %llu packets, %llu lost, %llu "
                    "tail drops, %llu duplicated, %llu reordered\n", kbps,
                    (unsigned long long)ch->offered,
                    (unsigned long long)(ch->lost_random + ch->lost_burst + ch->lost_outage),
                    (unsigned long long)ch->dropped_queue, (unsigned long long)ch->duplicated,
                    (unsigned long long)ch->reordered);
        }
    }
    if (o->summary)
        printf("summary: frames_sent=%lld frames_shown=%lld decoded=%llu interpolated=%llu "
               "concealed=%llu first_frame_s=%.3f first_frame_number=%u latency_ms_mean=%.1f "
               "latency_ms_median=%.1f latency_ms_max=%.1f losses=%llu recoveries=%llu "
               "recovery_s_mean=%.3f recovery_s_max=%.3f psnr_src=%.3f ssim_src=%.4f "
               "psnr_lossfree=%.3f ssim_lossfree=%.4f kbps=%.3f packets_lost=%llu "
               "sync_requests=%llu setup_requests=%llu peak_rss_kb=%ld clock=%s\n",
               (long long)c->sent, (long long)c->out.written, (unsigned long long)st->decoded,
               (unsigned long long)st->interpolated, (unsigned long long)st->concealed, ttff,
               st->first_frame_number, lat_mean, lat_med, lat_max, (unsigned long long)st->losses,
               (unsigned long long)st->recoveries, rec_mean, rec_max, psnr, ssim, psnr_lf, ssim_lf,
               kbps, (unsigned long long)js->lost, (unsigned long long)st->sync_requests,
               (unsigned long long)st->setup_requests, ru.ru_maxrss,
               !c->o->listen ? "call" : c->peer_start ? "sender" : "first_packet");
}

/* ---- options ---- */

static void usage(FILE *f)
{
    fprintf(f,
        "usage: parke-call SOURCE [--channel SPEC] -o OUT          sender, link, receiver in one process\n"
        "       parke-call SOURCE --connect URL [--channel SPEC]   the sending end\n"
        "       parke-call --listen URL -o OUT                      the receiving end\n"
        "SOURCE: --input CLIP (a video file or - for y4m; analysed by the live encoder)\n"
        "        --testface [--size WxH] --script FILE\n"
        "        --photo PHOTO --landmarks FILE.pts --script FILE\n"
        "  --channel SPEC        the link: rate=4800,delay=150ms,jitter=20ms,reorder,loss=10%%,\n"
        "                        burst=P/R,bloss=P,dup=1%%,queue=BYTES,outage=5s+2s,seed=N\n"
        "                        (in one process the default is a perfect link)\n"
        "  --back SPEC           the way back (default: the same rate and delay, no loss)\n"
        "  URL                   udp://A.B.C.D:PORT or tcp://A.B.C.D:PORT\n"
        "  -o OUT                received video: .y4m, - (stdout) or a PNG pattern out%%04d.png\n"
        "  --window              show the received video (SDL2; in one process the call then\n"
        "                        plays in real time; closing the window ends the call)\n"
        "  --texture-bytes N     first keyframe's size (default: 0.5 s of the link, 300..2048)\n"
        "  --vertex-step MM      the model's residual step (default from the link: 4 mm up to\n"
        "                        6 kbit/s, 2 mm up to 12 kbit/s, 1 mm above, else 0.25 mm)\n"
        "  --upgrade-bytes N     a second, better keyframe texture once the first setup is\n"
        "                        through (default: 1 s of the link, when more than the first;\n"
        "                        0: none)\n"
        "  --frames-rate BPS     the frames' target: the rate control chooses frames per packet\n"
        "                        (up to 10), frames the receiver interpolates, sync points and\n"
        "                        the AU step (default: 0.4 of the --channel rate; without a\n"
        "                        rate, --group or --absolute-interval: 0 = none)\n"
        "  --group N             frames per packet, no rate control (default 5)\n"
        "  --absolute-interval N a sync point every N frames, no rate control (default 50;\n"
        "                        0: only on request)\n"
        "  --copies N            setup packets sent N times (default 2)\n"
        "  --copy-rate BPS       pace the setup copies (default: a quarter of the --channel\n"
        "                        rate when it has one, else unpaced)\n"
        "  --no-back-channel     the receiver never asks for a refresh\n"
        "  --compare             Y-PSNR/SSIM of the received frames against the source and the\n"
        "                        loss-free call (one process only)\n"
        "  --frames N            receiver: pad the output to N frames\n"
        "  --wait S              receiver: give up when nothing came in S s (default 30)\n"
        "  --idle S              receiver: the call ends S s after the last packet (default 5)\n"
        "  --max-time S          stop after S s of call time\n"
        "  --summary             one line of key=value results on stdout\n"
        "  --quiet               no status line or summary on stderr\n"
        "  --verbose             the receiver's events (joined, state lost, resynced, ...)\n");
}

static int parse_num(const char *opt, const char *s, double lo, double hi, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (*s == 0 || *end || !(v >= lo && v <= hi)) {
        fprintf(stderr, "parke-call: %s: expected a number in [%g, %g], got '%s'\n", opt, lo, hi, s);
        return -1;
    }
    *out = v;
    return 0;
}

static int parse_option(Options *o, int c, const char *arg)
{
    double v;
    switch (c) {
    case 'i': o->input = arg; return 0;
    case 'p': o->photo = arg; return 0;
    case 'l': o->landmarks = arg; return 0;
    case 's': o->script = arg; return 0;
    case 'o': o->out = arg; return 0;
    case 'L': o->listen = arg; return 0;
    case 'C': o->connect = arg; return 0;
    case 'c': o->channel = arg; return 0;
    case 'b': o->back = arg; return 0;
    case 'T': o->testface = 1; return 0;
    case 'n': o->no_back = 1; return 0;
    case 'm': o->compare = 1; return 0;
    case 'S': o->summary = 1; return 0;
    case 'q': o->quiet = 1; return 0;
    case 'v': o->verbose = 1; return 0;
    case 'W': o->window = 1; return 0;
    case 'z':
        if (sscanf(arg, "%dx%d", &o->tf_w, &o->tf_h) == 2 && o->tf_w >= 64 && o->tf_h >= 64 &&
            o->tf_w <= 4096 && o->tf_h <= 4096)
            return 0;
        fprintf(stderr, "parke-call: --size: expected WxH (64..4096), got '%s'\n", arg);
        return -1;
    }
    int ret = 0;
    switch (c) {
    case 'U': ret = parse_num("--upgrade-bytes", arg, 0, 1 << 20, &v); o->upgrade_bytes = (int)v; break;
    case 'V': ret = parse_num("--vertex-step", arg, 1.0 / 65536, 16, &o->vertex_step_mm); break;
    case 'x': ret = parse_num("--texture-bytes", arg, 100, 1 << 20, &v); o->texture_bytes = (int)v; break;
    case 'g': ret = parse_num("--group", arg, 1, 64, &v); o->group = (int)v; break;
    case 'a': ret = parse_num("--absolute-interval", arg, 0, 1 << 30, &v); o->absolute_interval = (int)v; break;
    case 'k': ret = parse_num("--copies", arg, 1, 8, &v); o->copies = (int)v; break;
    case 'R': ret = parse_num("--copy-rate", arg, 0, 1e9, &v); o->copy_rate = (int64_t)v; break;
    case 'F':
        ret = parse_num("--frames-rate", arg, 0, PARKE_RATE_MAX_BPS, &o->frames_rate);
        if (ret == 0 && o->frames_rate > 0 && o->frames_rate < PARKE_RATE_MIN_BPS) {
            fprintf(stderr, "parke-call: --frames-rate: 0 or %d..%d bit/s\n", PARKE_RATE_MIN_BPS,
                    PARKE_RATE_MAX_BPS);
            ret = -1;
        }
        break;
    case 'N': ret = parse_num("--frames", arg, 0, 1e9, &v); o->frames_hint = (int64_t)v; break;
    case 'w': ret = parse_num("--wait", arg, 0, 86400, &o->wait_s); break;
    case 'I': ret = parse_num("--idle", arg, 0.1, 86400, &o->idle_s); break;
    case 'M': ret = parse_num("--max-time", arg, 0, 1e7, &o->max_s); break;
    default: return -1;
    }
    return ret;
}

static int check_options(Options *o)
{
    int sources = !!o->input + !!o->testface + !!o->photo;
    if (o->listen && o->connect) {
        fprintf(stderr, "parke-call: --listen and --connect are the two ends: one per process\n");
        return -1;
    }
    if (o->listen ? sources != 0 : sources != 1) {
        fprintf(stderr, "parke-call: %s (--help)\n", o->listen ? "a listening receiver takes no source"
                : "need one source: --input, --testface or --photo");
        return -1;
    }
    if ((o->testface || o->photo) && (!o->script || (o->photo && !o->landmarks))) {
        fprintf(stderr, "parke-call: --testface and --photo need --script (and --photo --landmarks)\n");
        return -1;
    }
    if (!o->connect && !o->out && !o->summary && !o->window) {
        fprintf(stderr, "parke-call: need -o OUT, --window or --summary (--help)\n");
        return -1;
    }
    if (o->window && o->connect) {
        fprintf(stderr, "parke-call: --window shows what a receiver gets: not with --connect\n");
        return -1;
    }
    if (o->window && !call_window_available()) {
        char err[256];
        CallWindow *w;
        call_window_open(&w, "", 16, 16, err, sizeof(err));
        fprintf(stderr, "parke-call: %s\n", err);
        return -1;
    }
    if (o->compare && (o->listen || o->connect)) {
        fprintf(stderr, "parke-call: --compare works in one process only\n");
        return -1;
    }
    return 0;
}

/* The setup follows the link, when it is known.  The first keyframe must
 * reach the receiver within about a second of the link: the texture gets
 * half a second of it (300..2048 bytes) and the model's vertex step is coarse
 * on a thin link (fgnet_franck's model codes in 1477 bytes at 0.25 mm, 695
 * at 1 mm, 224 at 4 mm, and the call's Y-PSNR moved by under 0.06 dB between
 * them).  A second keyframe (--upgrade-bytes: one second of the link for
 * the texture, when that is more) follows once the first setup and its
 * copies are through. */
static void default_setup(Options *o)
{
    ParkeChannelSettings s;
    char err[256];
    parke_channel_default_settings(&s);
    int64_t rate = 0;
    if (o->channel && parke_channel_parse(&s, o->channel, err, sizeof(err)) == 0)
        rate = s.rate_bps;
    if (!o->texture_bytes) {
        int64_t b = rate * 5 / 80;
        o->texture_bytes = !rate ? 2048 : b < 300 ? 300 : b > 2048 ? 2048 : (int)b;
    }
    if (!o->vertex_step_mm && rate)
        o->vertex_step_mm = rate <= 6000 ? 4 : rate <= 12000 ? 2 : 1;
    if (o->upgrade_bytes < 0) {
        int64_t b = rate / 8;
        o->upgrade_bytes = b > 2048 ? 2048 : b > o->texture_bytes ? (int)b : 0;
    }
    if (o->frames_rate < 0) {
        double f = FRAMES_SHARE * (double)rate;
        o->frames_rate = o->group || o->absolute_interval >= 0 || f <= 0 ? 0
                         : f < PARKE_RATE_MIN_BPS ? PARKE_RATE_MIN_BPS : f;
    }
}

static int parse_args(int argc, char **argv, Options *o)
{
    static const struct option longopts[] = {
        { "input", 1, 0, 'i' }, { "photo", 1, 0, 'p' }, { "landmarks", 1, 0, 'l' },
        { "script", 1, 0, 's' }, { "listen", 1, 0, 'L' }, { "connect", 1, 0, 'C' },
        { "channel", 1, 0, 'c' }, { "back", 1, 0, 'b' }, { "testface", 0, 0, 'T' },
        { "size", 1, 0, 'z' }, { "texture-bytes", 1, 0, 'x' }, { "vertex-step", 1, 0, 'V' }, { "upgrade-bytes", 1, 0, 'U' }, { "group", 1, 0, 'g' },
        { "absolute-interval", 1, 0, 'a' }, { "copies", 1, 0, 'k' }, { "copy-rate", 1, 0, 'R' },
        { "frames-rate", 1, 0, 'F' },
        { "no-back-channel", 0, 0, 'n' }, { "compare", 0, 0, 'm' }, { "frames", 1, 0, 'N' },
        { "wait", 1, 0, 'w' }, { "idle", 1, 0, 'I' }, { "max-time", 1, 0, 'M' },
        { "summary", 0, 0, 'S' }, { "quiet", 0, 0, 'q' }, { "verbose", 0, 0, 'v' }, { "window", 0, 0, 'W' }, { "help", 0, 0, 'h' }, { 0, 0, 0, 0 }
    };
    memset(o, 0, sizeof(*o));
    o->tf_w = 360;
    o->tf_h = 288;
    o->absolute_interval = -1;
    o->copy_rate = -1;
    o->frames_rate = -1;
    o->upgrade_bytes = -1;
    o->wait_s = 30;
    o->idle_s = 5;
    int c;
    while ((c = getopt_long(argc, argv, "o:h", longopts, NULL)) != -1) {
        if (c == 'h') {
            usage(stdout);
            exit(0);
        }
        if (c == '?' || parse_option(o, c, optarg) < 0)
            return -1;
    }
    if (optind != argc) {
        fprintf(stderr, "parke-call: unexpected argument '%s' (--help)\n", argv[optind]);
        return -1;
    }
    if (check_options(o) < 0)
        return -1;
    if (o->out) {
        const char *pct = strchr(o->out, '%');
        size_t n = strlen(o->out);
        c = n > 4 && !strcmp(o->out + n - 4, ".png");
        if (c && (!pct || strchr(pct + 1, '%'))) {
            fprintf(stderr, "parke-call: -o %s: a PNG pattern needs one %%d (out%%04d.png)\n", o->out);
            return -1;
        }
    }
    default_setup(o);
    return 0;
}

/* The receiver's output ends with one picture per sent frame: frames
 * after the last one shown (all their packets lost, end_of_stream too)
 * repeat it. */
static int pad_output(Call *c, int64_t frames)
{
    int ret = 0;
    while (ret >= 0 && c->out.last.w && c->out.written < frames)
        ret = output_picture(&c->out, &c->out.last, c->rate_num, c->rate_den);
    return ret;
}

int main(int argc, char **argv)
{
    Options o;
    if (parse_args(argc, argv, &o) < 0)
        return 2;
    signal(SIGPIPE, SIG_IGN);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    char err[512] = "";
    Source src;
    Call *c = calloc(1, sizeof(*c));
    if (!c)
        return 1;
    c->o = &o;
    c->out.path = o.out;
    c->out.png = o.out && strchr(o.out, '%') != NULL;
    c->status_tty = isatty(2);
    c->rate_num = 25;
    c->rate_den = 1;
    int ret = 0;
    if (!o.listen && (ret = source_open(&src, &o, err, sizeof(err))) < 0)
        fprintf(stderr, "parke-call: %s\n", err[0] ? err : parke_strerror(ret));
    if (ret >= 0) {
        ret = o.listen ? run_listen(c) : o.connect ? run_connect(c, &src, err, sizeof(err))
                                                  : run_local(c, &src, err, sizeof(err));
        if (ret < 0 && ret != PARKE_ERR(ETIMEDOUT) && !c->window_failed)
            fprintf(stderr, "\nparke-call: %s\n", err[0] ? err : parke_strerror(ret));
    }
    if (ret >= 0)
        ret = pad_output(c, o.listen ? o.frames_hint : c->sent);
    if (ret >= 0 && o.out && !c->out.written && !o.connect) {
        fprintf(stderr, "parke-call: no frame could be shown\n");
        ret = PARKE_ERR_DATA;
    }
    if (c->out.y4m && parke_y4m_close(&c->out.y4m, ret >= 0) < 0 && ret >= 0)
        ret = PARKE_ERR(EIO);
    if (ret >= 0 || c->cr || c->cs)
        summary(c);
    if (!o.listen)
        source_close(&src);
    parke_call_sender_close(&c->cs);
    parke_call_receiver_close(&c->cr);
    parke_channel_close(&c->fwd);
    parke_channel_close(&c->back);
    parke_transport_close(&c->tp);
    ring_free(&c->src);
    ring_free(&c->recon);
    parke_picture_free(&c->out.last);
    if (c->win && !o.quiet)
        fprintf(stderr, "parke-call: window: %lld frames shown\n", (long long)call_window_frames(c->win));
    call_window_close(&c->win);
    free(c->lat.ms);
    free(c);
    return ret < 0 ? 1 : 0;
}
