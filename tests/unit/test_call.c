/*
 * Calls between the two ends of encoder/call.h through the channel simulator
 * on a virtual clock, directly and over UDP and TCP on loopback: one output
 * frame per sent frame from the join on; every frame the receiver decodes
 * (not concealed) is exactly what the sender's model of the receiver showed
 * — pixels, state hash and range-coder state — also across losses and
 * resynchronisation; loss, reordering and duplication; with and without the
 * back channel; packets from strangers and garbage are counted and dropped.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "testface_fit.h"

#include "call.h"
#include "channel.h"
#include "md5.h"
#include "photo_fit.h"
#include "testface.h"
#include "transport.h"

#define NFRAMES 150
#define FRAME_US 40000

typedef struct Shown {
    uint8_t md5[16];
    uint64_t hash;
    uint32_t rc_state;
    int kind, have;
} Shown;

typedef struct Call {
    int64_t now;
    ParkeCallSender *cs;
    ParkeCallReceiver *cr;
    ParkeChannel *fwd, *back;
    ParkeTransport *tx, *rx;    /* sender side, receiver side (NULL: direct) */
    int garbage;
    uint32_t steps;
    Shown sent[NFRAMES];        /* the sender's model of the receiver */
    Shown got[NFRAMES];         /* what the receiver showed */
    int nframes, out_of_order, compared, mismatches;
    uint32_t last_number;
} Call;

static int recon_cb(void *opaque, const ParkeReconFrame *f)
{
    Call *c = opaque;
    assert_true(f->frame_number < NFRAMES);
    Shown *s = &c->sent[f->frame_number];
    parke_md5_picture(f->pic, s->md5);
    s->hash = f->state_hash;
    s->rc_state = f->rc_state;
    s->kind = f->kind;
    s->have = 1;
    return 0;
}

static int frame_cb(void *opaque, const ParkePicture *pic, const ParkeFrameInfo *info, int64_t now)
{
    (void)now;
    Call *c = opaque;
    assert_true(info->frame_number < NFRAMES);
    if (c->nframes && info->frame_number != c->last_number + 1)
        c->out_of_order++;
    c->last_number = info->frame_number;
    c->nframes++;
    Shown *g = &c->got[info->frame_number];
    assert_int_equal(g->have, 0);       /* one output per frame number */
    parke_md5_picture(pic, g->md5);
    g->hash = parke_decoder_state_hash(parke_call_receiver_decoder(c->cr));
    g->rc_state = info->rc_state;
    g->kind = info->kind;
    g->have = 1;
    return 0;
}

static int fwd_cb(void *opaque, const uint8_t *p, size_t n)
{
    Call *c = opaque;
    if (getenv("PARKE_CALL_TRACE")) {
        ParkePacketHeader h;
        parke_packet_peek(p, n, &h);
        printf("%8.3f send seq %u type %u ts %u size %zu\n", c->now / 1e6, h.seq, h.type, h.timestamp, n);
    }
    return parke_channel_send(c->fwd, c->now, p, n) < 0 ? PARKE_ERR(EIO) : 0;
}

static int back_cb(void *opaque, const uint8_t *p, size_t n)
{
    Call *c = opaque;
    return parke_channel_send(c->back, c->now, p, n) < 0 ? PARKE_ERR(EIO) : 0;
}

/* A packet leaves a channel: directly, or through the socket pair. */
static void deliver(Call *c, int forward, const uint8_t *p, int n)
{
    uint8_t buf[PARKE_PACKET_MAX];
    if (c->tx) {
        ParkeTransport *from = forward ? c->tx : c->rx, *to = forward ? c->rx : c->tx;
        assert_int_equal(parke_transport_send(from, p, (size_t)n), 0);
        assert_int_equal(parke_transport_flush(from, 2000), 0);
        assert_int_equal(parke_transport_recv(to, buf, sizeof(buf), 2000), n);
        assert_memory_equal(buf, p, (size_t)n);
        p = buf;
    }
    if (getenv("PARKE_CALL_TRACE")) {
        ParkePacketHeader h;
        parke_packet_peek(p, (size_t)n, &h);
        printf("%8.3f %s seq %u type %u ts %u\n", c->now / 1e6, forward ? "->" : "<-", h.seq, h.type, h.timestamp);
    }
    if (forward)
        assert_int_equal(parke_call_receiver_packet(c->cr, c->now, p, (size_t)n), 0);
    else
        assert_int_equal(parke_call_sender_back(c->cs, c->now, p, (size_t)n), 0);
}

static int64_t min64(int64_t a, int64_t b)
{
    return a < b ? a : b;
}

/* Bytes that are no packet, and a valid packet of another stream. */
static void inject(Call *c)
{
    uint8_t junk[PARKE_PACKET_MAX];
    uint32_t i = c->steps++;
    for (size_t k = 0; k < sizeof(junk); k++)
        junk[k] = (uint8_t)(k * 131 + i * 7);
    junk[0] = 0x70, junk[1] = 0x6B;     /* even with the sync word */
    assert_int_equal(parke_call_receiver_packet(c->cr, c->now, junk, i % 1200 + 1), 0);
    uint8_t payload[4] = { 0 };
    ParkePacketHeader h = { .version = 1, .type = PARKE_PKT_FRAMES, .stream_id = 9,
                            .seq = (uint16_t)i, .timestamp = i, .payload_length = 4 };
    int n = parke_packet_write(junk, sizeof(junk), &h, payload);
    assert_int_equal(parke_call_receiver_packet(c->cr, c->now, junk, (size_t)n), 0);
    assert_int_equal(parke_call_sender_back(c->cs, c->now, junk, (size_t)n), 0);
}

/* Run everything due at c->now. */
static void step(Call *c)
{
    uint8_t p[PARKE_PACKET_MAX];
    int n;
    if (c->garbage)
        inject(c);
    while ((n = parke_channel_recv(c->fwd, c->now, p, sizeof(p), NULL)) > 0)
        deliver(c, 1, p, n);
    while ((n = parke_channel_recv(c->back, c->now, p, sizeof(p), NULL)) > 0)
        deliver(c, 0, p, n);
    assert_int_equal(parke_call_sender_poll(c->cs, c->now), 0);
    assert_int_equal(parke_call_receiver_poll(c->cr, c->now), 0);
}

static void advance_to(Call *c, int64_t until)
{
    for (;;) {
        int64_t next = min64(parke_channel_next(c->fwd), parke_channel_next(c->back));
        next = min64(next, parke_call_sender_next(c->cs));
        next = min64(next, parke_call_receiver_next(c->cr));
        if (next < c->now + 1)
            next = c->now + 1;      /* due now: already handled by step */
        if (next > until)
            break;
        c->now = next;
        step(c);
    }
    c->now = until;
    step(c);
}

typedef struct Setup {
    const char *channel;
    const char *transport;      /* NULL, "udp" or "tcp" */
    int back_channel;
    int absolute_interval;
    int garbage;                /* strangers' packets and garbage at every step */
    int upgrade_frame;          /* > 0: a better keyframe texture (unprotected) here */
    double rate_bps;            /* > 0: the sender's rate control of the frames */
    double vertex_step_mm;      /* > 0: the model's residual step (a thin link's setup) */
} Setup;

static void log_cb(void *opaque, int level, const char *msg)
{
    (void)opaque;
    printf("decoder [%d]: %s\n", level, msg);
}

static void open_transports(Call *c, const char *scheme)
{
    char url[64];
    snprintf(url, sizeof(url), "%s://127.0.0.1:0", scheme);
    assert_int_equal(parke_transport_open(&c->rx, url, PARKE_TRANSPORT_LISTEN, NULL), 0);
    snprintf(url, sizeof(url), "%s://127.0.0.1:%d", scheme, parke_transport_port(c->rx));
    assert_int_equal(parke_transport_open(&c->tx, url, PARKE_TRANSPORT_CONNECT, NULL), 0);
}

static void run_call(Call *c, const Setup *su)
{
    memset(c, 0, sizeof(*c));
    ParkePicture photo;
    ParkePhotoFit pf;
    const ParkeModel *generic = testface_fit(&photo, &pf);
    char err[256];
    ParkeChannelSettings chs;
    parke_channel_default_settings(&chs);
    assert_int_equal(parke_channel_parse(&chs, su->channel, err, sizeof(err)), 0);
    assert_int_equal(parke_channel_open(&c->fwd, &chs), 0);
    chs.seed += 1000;
    assert_int_equal(parke_channel_open(&c->back, &chs), 0);
    if (su->transport)
        open_transports(c, su->transport);
    c->garbage = su->garbage;

    ParkeCallSenderSettings ss;
    parke_call_sender_default_settings(&ss);
    ss.stream.texture.target_bytes = 400;    /* AV1 (the default codec), small */
    ss.stream.absolute_interval = su->absolute_interval;
    ss.stream.recon = recon_cb;
    ss.stream.recon_opaque = c;
    ss.rate_bps = su->rate_bps;
    if (su->vertex_step_mm > 0)
        ss.stream.vertex_step = (int32_t)lround(su->vertex_step_mm * 65536);
    ParkeStreamInput in = { .generic = generic, .specific = pf.specific, .keyframe = &photo,
                            .key_pose = pf.pose, .key_au = pf.au, .rate_num = 25, .rate_den = 1 };
    ParkeCallReceiverSettings rs;
    parke_call_receiver_default_settings(&rs);
    rs.back_channel = su->back_channel;
    if (getenv("PARKE_CALL_LOG"))
        rs.decoder.log = log_cb;
    assert_int_equal(parke_call_receiver_open(&c->cr, &rs, 0, frame_cb, back_cb, c), 0);
    assert_int_equal(parke_call_sender_open(&c->cs, &ss, &in, 0, fwd_cb, c, err, sizeof(err)), 0);

    int32_t au[PARKE_MAX_UNITS];
    for (int i = 0; i < NFRAMES; i++) {
        advance_to(c, (int64_t)i * FRAME_US);
        if (su->upgrade_frame && i == su->upgrade_frame) {
            ParkeStreamSettings up = ss.stream;
            up.texture.target_bytes = 1500;
            assert_int_equal(parke_call_sender_new_keyframe(c->cs, c->now, &in, &up, 0, err,
                                                            sizeof(err)), 0);
        }
        ParkeScriptFrame sf;
        parke_photo_fit_start(&pf, &sf);
        sf.yaw = 15 * sin(i * 0.1);
        sf.pitch = 5 * sin(i * 0.23);
        for (int u = 0; u < pf.nau; u++)
            sf.au[u] = (u % 4 == 0) * 0.5 * (1 + sin(i * 0.3 + u));
        ParkeStreamFrame f = { .au = au };
        parke_photo_fit_params(&pf, &sf, &f.pose, au);
        assert_int_equal(parke_call_sender_frame(c->cs, c->now, &f), 0);
    }
    assert_int_equal(parke_call_sender_finish(c->cs, c->now), 0);
    advance_to(c, c->now + 20000000);   /* 20 s for everything in flight */
    assert_int_equal(parke_call_receiver_finish(c->cr, c->now), 0);

    /* every decoded frame is the sender's picture with the sender's state */
    for (int i = 0; i < NFRAMES; i++) {
        Shown *g = &c->got[i], *s = &c->sent[i];
        assert_true(s->have);
        if (!g->have || (g->kind != PARKE_FRAME_DECODED && g->kind != PARKE_FRAME_INTERPOLATED))
            continue;
        c->compared++;
        if (memcmp(g->md5, s->md5, 16) || g->hash != s->hash || g->rc_state != s->rc_state ||
            g->kind != s->kind)
            c->mismatches++;
    }
    parke_photo_fit_free(&pf);
    parke_picture_free(&photo);
    const ParkeCallReceiverStats *st = parke_call_receiver_stats(c->cr);
    printf("%s%s%s: first frame %u at %.2f s, %llu frames, %llu concealed, %llu losses, "
           "%llu recoveries (max %llu frames), %llu sync / %llu setup requests\n", su->channel,
           su->transport ? " over " : "", su->transport ? su->transport : "",
           st->first_frame_number, st->first_frame_us / 1e6, (unsigned long long)st->frames,
           (unsigned long long)st->concealed, (unsigned long long)st->losses,
           (unsigned long long)st->recoveries, (unsigned long long)st->recovery_frames_max,
           (unsigned long long)st->sync_requests, (unsigned long long)st->setup_requests);
    const ParkeChannelStats *fs = parke_channel_stats(c->fwd);
    const ParkeJitterStats *js = parke_call_receiver_jitter(c->cr);
    const ParkeDecoderStats *ds = parke_decoder_stats(parke_call_receiver_decoder(c->cr));
    printf("  channel: %llu offered, %llu delivered, %llu lost, %llu tail drops; jitter: %llu "
           "lost, %llu late, %llu dup; decoder: %llu msgs, %llu refused, %llu lost pkts\n",
           (unsigned long long)fs->offered, (unsigned long long)fs->delivered,
           (unsigned long long)(fs->lost_random + fs->lost_burst),
           (unsigned long long)fs->dropped_queue, (unsigned long long)js->lost,
           (unsigned long long)js->late, (unsigned long long)js->duplicates,
           (unsigned long long)ds->messages, (unsigned long long)ds->refused_messages,
           (unsigned long long)ds->lost_packets);
}

static void close_call(Call *c)
{
    parke_call_sender_close(&c->cs);
    parke_call_receiver_close(&c->cr);
    parke_channel_close(&c->fwd);
    parke_channel_close(&c->back);
    parke_transport_close(&c->tx);
    parke_transport_close(&c->rx);
}

/* From the first frame shown to the last, one frame per frame number. */
static void assert_complete(const Call *c)
{
    const ParkeCallReceiverStats *st = parke_call_receiver_stats(c->cr);
    assert_true(st->first_frame_us >= 0);
    assert_int_equal(c->out_of_order, 0);
    assert_int_equal(c->nframes, NFRAMES - (int)st->first_frame_number);
    assert_int_equal(c->mismatches, 0);
}

static void test_clean_call(void **state)
{
    (void)state;
    Call c;
    Setup su = { "rate=9600,delay=150ms", NULL, 1, 50 , 0, 0, 0, 0 };
    run_call(&c, &su);
    const ParkeCallReceiverStats *st = parke_call_receiver_stats(c.cr);
    assert_complete(&c);
    assert_int_equal(st->first_frame_number, 0);
    assert_int_equal(st->concealed, 0);
    assert_int_equal(c.compared, NFRAMES);
    assert_int_equal(st->sync_requests + st->setup_requests, 0);
    /* the setup copies were dropped as duplicates before the decoder */
    assert_true(parke_call_receiver_jitter(c.cr)->duplicates >= 3);
    assert_int_equal(parke_decoder_stats(parke_call_receiver_decoder(c.cr))->refused_messages, 0);
    close_call(&c);
}

/* A second keyframe (the same picture coded with more bytes) in the middle
 * of a clean call: the receiver takes it without a lost frame, every frame
 * still equals the sender's, and it goes out once (no copies of it reach the
 * jitter buffer). */
static void test_upgrade(void **state)
{
    (void)state;
    Call c;
    Setup plain = { "rate=9600,delay=150ms", NULL, 1, 50, 0, 0, 0, 0 };
    run_call(&c, &plain);
    uint64_t dups = parke_call_receiver_jitter(c.cr)->duplicates;
    uint64_t syncs = parke_call_sender_stats(c.cs)->sync_answers;
    close_call(&c);
    Setup su = { "rate=9600,delay=150ms", NULL, 1, 50, 0, 60, 0, 0 };
    run_call(&c, &su);
    const ParkeCallReceiverStats *st = parke_call_receiver_stats(c.cr);
    assert_complete(&c);
    assert_int_equal(st->concealed, 0);
    assert_int_equal(c.compared, NFRAMES);
    assert_int_equal(parke_stream_writer_stats(parke_call_sender_writer(c.cs))->keyframes, 2);
    assert_true(parke_decoder_stats(parke_call_receiver_decoder(c.cr))->messages >
                parke_stream_writer_stats(parke_call_sender_writer(c.cs))->groups);
    /* the only new duplicates: the second copies of absolute groups that
     * answered SYNC requests (the receiver asks while the new model waits for
     * its absolute group behind the texture) */
    ParkeCallSenderSettings ds;
    parke_call_sender_default_settings(&ds);
    uint64_t more_syncs = parke_call_sender_stats(c.cs)->sync_answers - syncs;
    assert_int_equal(parke_call_receiver_jitter(c.cr)->duplicates,
                     dups + more_syncs * (uint64_t)(ds.protect.absolute_copies - 1));
    assert_int_equal(parke_decoder_stats(parke_call_receiver_decoder(c.cr))->refused_messages, 0);
    close_call(&c);
}

/* The frames packets' rate over the call, bit/s. */
static double frames_bps(const Call *c)
{
    const ParkeStreamStats *ws = parke_stream_writer_stats(parke_call_sender_writer(c->cs));
    return 8.0 * (double)ws->frames_packet_bytes / (NFRAMES * (FRAME_US / 1e6));
}

/* A thin link, 1.6 kbit/s: without the rate control the frames alone (5 to a
 * packet, every one coded at the 1/32 AU step) take all of it, so the queue
 * the setup leaves never drains; with a target of 0.4 of the link
 * (parke-call's default) they stay well under it, every decoded frame still
 * the sender's picture. */
static void test_rate_control_thin_link(void **state)
{
    (void)state;
    Call c;
    Setup plain = { "rate=1600,delay=150ms", NULL, 1, 50, 0, 0, 0, 4 };
    run_call(&c, &plain);
    double free_bps = frames_bps(&c);
    int64_t free_backlog = parke_channel_stats(c.fwd)->max_backlog_bytes;
    close_call(&c);
    Setup su = { "rate=1600,delay=150ms", NULL, 1, 50, 0, 0, 640, 4 };
    run_call(&c, &su);
    double rc_bps = frames_bps(&c);
    const ParkeStreamStats *ws = parke_stream_writer_stats(parke_call_sender_writer(c.cs));
    printf("frames %.0f bit/s without the rate control, %.0f with (target 640; %llu groups, "
           "%llu interpolated); largest backlog %lld -> %lld bytes\n", free_bps, rc_bps,
           (unsigned long long)ws->groups, (unsigned long long)ws->skipped,
           (long long)free_backlog, (long long)parke_channel_stats(c.fwd)->max_backlog_bytes);
    assert_complete(&c);
    assert_true(parke_channel_stats(c.fwd)->max_backlog_bytes < free_backlog);
    assert_true(free_bps > 0.9 * 1600);     /* the premise: uncontrolled they fill the link */
    /* the cheapest level of at most 10 frames to a packet (48 bits a frame)
     * is above the target here, but well under the link */
    assert_true(rc_bps < 0.8 * 1600);
    assert_true(c.compared > NFRAMES / 2);
    close_call(&c);
}

static void test_loss_resync_agreement(void **state)
{
    (void)state;
    Call c;
    Setup su = { "rate=9600,delay=100ms,loss=10%,outage=3s+300ms,seed=3", NULL, 1, 0 , 0, 0, 0, 0 };
    run_call(&c, &su);
    const ParkeCallReceiverStats *st = parke_call_receiver_stats(c.cr);
    const ParkeCallSenderStats *ss = parke_call_sender_stats(c.cs);
    printf("10%% loss: %llu frames, %llu concealed, %llu losses, %llu recoveries "
           "(max %llu frames), %llu sync requests, %llu answered\n",
           (unsigned long long)st->frames, (unsigned long long)st->concealed,
           (unsigned long long)st->losses, (unsigned long long)st->recoveries,
           (unsigned long long)st->recovery_frames_max, (unsigned long long)st->sync_requests,
           (unsigned long long)ss->sync_answers);
    assert_complete(&c);
    /* no periodic sync points: every recovery came from a refresh request */
    assert_true(st->losses >= 1);
    assert_true(st->recoveries >= 1);
    assert_true(st->sync_requests >= 1);
    assert_true(ss->sync_answers >= 1);
    assert_true(st->concealed > 0);
    assert_true(c.compared > NFRAMES / 2);
    close_call(&c);
}

static void test_no_back_channel(void **state)
{
    (void)state;
    Call c;
    Setup su = { "rate=9600,delay=100ms,loss=10%,outage=3s+300ms,seed=5", NULL, 0, 25 , 0, 0, 0, 0 };
    run_call(&c, &su);
    const ParkeCallReceiverStats *st = parke_call_receiver_stats(c.cr);
    assert_complete(&c);
    assert_int_equal(st->sync_requests + st->setup_requests, 0);
    assert_int_equal(parke_call_sender_stats(c.cs)->requests, 0);
    assert_true(st->losses >= 1 && st->recoveries >= 1);
    /* recovery waits for the periodic absolute group: at most 25 frames + a group */
    assert_true(st->recovery_frames_max <= 25 + 5);
    close_call(&c);
}

static void test_udp_loopback(void **state)
{
    (void)state;
    Call c;
    Setup su = { "rate=9600,delay=100ms,jitter=80ms,reorder,loss=5%,dup=5%,seed=11", "udp", 1, 50 , 0, 0, 0, 0 };
    run_call(&c, &su);
    const ParkeJitterStats *js = parke_call_receiver_jitter(c.cr);
    printf("udp: reordered %llu, duplicates %llu, lost %llu\n", (unsigned long long)js->reordered,
           (unsigned long long)js->duplicates, (unsigned long long)js->lost);
    assert_complete(&c);
    assert_true(js->reordered > 0);
    assert_true(js->duplicates > 0);
    assert_true(parke_transport_stats(c.rx)->received > 30);
    assert_int_equal(parke_transport_stats(c.rx)->dropped_invalid, 0);
    close_call(&c);
}

static void test_tcp_loopback(void **state)
{
    (void)state;
    Call c;
    Setup su = { "rate=4800,delay=150ms,jitter=30ms,reorder,loss=5%,dup=3%,seed=12", "tcp", 1, 50 , 0, 0, 0, 0 };
    run_call(&c, &su);
    assert_complete(&c);
    assert_true(parke_call_receiver_jitter(c.cr)->duplicates > 0);
    assert_true(parke_transport_stats(c.tx)->received >= 1 ||
                parke_call_receiver_stats(c.cr)->sync_requests == 0);
    close_call(&c);
}

/* A lossy start: the setup still arrives (repetition, SETUP requests). */
static void test_lossy_start(void **state)
{
    (void)state;
    for (int seed = 1; seed <= 4; seed++) {
        Call c;
        char spec[128];
        snprintf(spec, sizeof(spec), "rate=9600,delay=100ms,loss=20%%,seed=%d", seed);
        Setup su = { spec, NULL, 1, 50 , 0, 0, 0, 0 };
        run_call(&c, &su);
        assert_complete(&c);
        assert_true(parke_call_receiver_stats(c.cr)->first_frame_number < 50);
        close_call(&c);
    }
}

static void test_strangers_and_garbage(void **state)
{
    (void)state;
    Call c;
    Setup su = { "rate=9600,delay=100ms,loss=5%,seed=2", NULL, 1, 50, 1, 0, 0, 0 };
    run_call(&c, &su);
    assert_complete(&c);
    assert_true(parke_call_receiver_jitter(c.cr)->invalid > 100);
    assert_true(parke_call_sender_stats(c.cs)->bad_back > 100);
    assert_true(parke_call_receiver_stats(c.cr)->strangers > 100);     /* the other stream */
    close_call(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_clean_call),
        cmocka_unit_test(test_upgrade),
        cmocka_unit_test(test_rate_control_thin_link),
        cmocka_unit_test(test_loss_resync_agreement),
        cmocka_unit_test(test_no_back_channel),
        cmocka_unit_test(test_udp_loopback),
        cmocka_unit_test(test_tcp_loopback),
        cmocka_unit_test(test_lossy_start),
        cmocka_unit_test(test_strangers_and_garbage),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
