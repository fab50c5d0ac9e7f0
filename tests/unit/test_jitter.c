/* Receiver jitter buffer (order, duplicates, loss after the wait, late setup
 * copies, bounds), sender repetition (copies, spacing, keyframe through a
 * lossy channel) and the refresh_request message. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "channel.h"
#include "jitter.h"
#include "packet.h"
#include "parke/common.h"
#include "protect.h"
#include "syntax.h"

static int make(uint8_t *buf, uint16_t seq, uint8_t type)
{
    uint8_t payload[8] = { (uint8_t)seq, 1, 2, 3 };
    ParkePacketHeader h = { .version = PARKE_PACKET_VERSION, .type = type, .seq = seq,
                            .timestamp = seq, .payload_length = sizeof(payload) };
    int n = parke_packet_write(buf, PARKE_PACKET_MAX, &h, payload);
    assert_true(n > 0);
    return n;
}

static ParkeJitter *open_jitter(int64_t wait, int max)
{
    ParkeJitterSettings s;
    parke_jitter_default_settings(&s);
    s.wait_us = wait;
    s.max_packets = max;
    ParkeJitter *j;
    assert_int_equal(parke_jitter_open(&j, &s), 0);
    return j;
}

static void push(ParkeJitter *j, int64_t now, uint16_t seq, uint8_t type, int expect)
{
    uint8_t p[PARKE_PACKET_MAX];
    int n = make(p, seq, type);
    assert_int_equal(parke_jitter_push(j, now, p, (size_t)n), expect);
}

/* Pop once: the seq handed out, -1000 - lost for a loss, -1 for nothing. */
static int pop(ParkeJitter *j, int64_t now)
{
    uint8_t buf[PARKE_PACKET_MAX];
    int lost;
    int n = parke_jitter_pop(j, now, buf, sizeof(buf), &lost);
    assert_true(n >= 0);
    if (n == 0)
        return lost ? -1000 - lost : -1;
    ParkePacketHeader h;
    assert_int_equal(parke_packet_parse(buf, (size_t)n, &h, NULL), n);
    return h.seq;
}

static void test_reorder_and_duplicates(void **state)
{
    (void)state;
    ParkeJitter *j = open_jitter(100000, 64);
    push(j, 0, 65534, PARKE_PKT_FRAMES, 0);     /* across the seq wrap */
    push(j, 10, 0, PARKE_PKT_FRAMES, 0);
    push(j, 20, 65535, PARKE_PKT_FRAMES, 0);
    push(j, 30, 0, PARKE_PKT_FRAMES, 1);        /* duplicate while held */
    assert_int_equal(pop(j, 40), 65534);
    assert_int_equal(pop(j, 40), 65535);
    assert_int_equal(pop(j, 40), 0);
    assert_int_equal(pop(j, 40), -1);
    push(j, 50, 65535, PARKE_PKT_FRAMES, 1);    /* duplicate after release */
    const ParkeJitterStats *st = parke_jitter_stats(j);
    assert_int_equal(st->duplicates, 2);
    assert_int_equal(st->reordered, 1);
    assert_int_equal(st->released, 3);
    assert_int_equal(parke_jitter_next(j), INT64_MAX);
    parke_jitter_close(&j);
    assert_null(j);
}

static void test_gap_wait_and_late(void **state)
{
    (void)state;
    ParkeJitter *j = open_jitter(100000, 64);
    push(j, 0, 10, PARKE_PKT_SEQUENCE_HEADER, 0);
    assert_int_equal(pop(j, 0), 10);
    push(j, 1000, 13, PARKE_PKT_FRAMES, 0);     /* 11 and 12 missing */
    assert_int_equal(pop(j, 50000), -1);        /* still waiting */
    assert_int_equal(parke_jitter_next(j), 101000);
    assert_int_equal(pop(j, 101000), -1000 - 2);
    assert_int_equal(pop(j, 101000), 13);
    /* 11 comes late: a setup copy goes through, 12 a late group does not */
    push(j, 200000, 11, PARKE_PKT_KEYFRAME_TEXTURE, 0);
    push(j, 200000, 12, PARKE_PKT_FRAMES, 1);
    assert_int_equal(pop(j, 200000), 11);
    push(j, 210000, 11, PARKE_PKT_KEYFRAME_TEXTURE, 1);   /* and only once */
    const ParkeJitterStats *st = parke_jitter_stats(j);
    assert_int_equal(st->lost, 2);
    assert_int_equal(st->late, 1);
    assert_int_equal(st->late_dropped, 1);
    parke_jitter_close(&j);
}

static void test_bounds(void **state)
{
    (void)state;
    ParkeJitter *j = open_jitter(100000, 4);
    push(j, 0, 0, PARKE_PKT_FRAMES, 0);
    for (int i = 2; i < 5; i++)                 /* 1 missing: 0, 2, 3, 4 fill the 4 slots */
        push(j, 0, (uint16_t)i, PARKE_PKT_FRAMES, 0);
    push(j, 0, 5, PARKE_PKT_FRAMES, 1);         /* full */
    assert_int_equal(parke_jitter_stats(j)->overflow, 1);
    uint8_t junk[40] = { 0x70, 0x6B };
    assert_int_equal(parke_jitter_push(j, 0, junk, sizeof(junk)), PARKE_ERR_DATA);
    assert_int_equal(parke_jitter_stats(j)->invalid, 1);
    int lost;
    assert_int_equal(parke_jitter_pop(j, 0, junk, sizeof(junk), &lost), PARKE_ERR(EINVAL));
    parke_jitter_close(&j);
    ParkeJitterSettings s = { .wait_us = -1, .max_packets = 4 };
    assert_int_equal(parke_jitter_open(&j, &s), PARKE_ERR(EINVAL));
}

typedef struct Sink {
    int64_t now;
    int n;
    uint16_t seq[64];
    int64_t when[64];
    ParkeChannel *ch;
} Sink;

static int sink_fn(void *opaque, const uint8_t *p, size_t size)
{
    Sink *s = opaque;
    if (s->ch)
        return parke_channel_send(s->ch, s->now, p, size) < 0 ? PARKE_ERR(EIO) : 0;
    ParkePacketHeader h;
    assert_int_equal(parke_packet_parse(p, size, &h, NULL), (int)size);
    assert_true(s->n < 64);
    s->seq[s->n] = h.seq;
    s->when[s->n++] = s->now;
    return 0;
}

static void test_protect_copies(void **state)
{
    (void)state;
    ParkeProtectSettings ps;
    parke_protect_default_settings(&ps);
    ps.copies = 3;
    Sink sink = { 0 };
    ParkeProtect *p;
    assert_int_equal(parke_protect_open(&p, &ps, sink_fn, &sink), 0);
    uint8_t pkt[PARKE_PACKET_MAX];
    int n = make(pkt, 1, PARKE_PKT_KEYFRAME_TEXTURE);
    assert_int_equal(parke_protect_packet(p, 0, pkt, (size_t)n), 0);
    n = make(pkt, 2, PARKE_PKT_FRAMES);
    assert_int_equal(parke_protect_packet(p, 1000, pkt, (size_t)n), 0);
    for (sink.now = 0; sink.now <= 1000000; sink.now += 10000)
        assert_int_equal(parke_protect_poll(p, sink.now), 0);
    n = make(pkt, 3, PARKE_PKT_END_OF_STREAM);
    assert_int_equal(parke_protect_packet(p, sink.now, pkt, (size_t)n), 0);
    assert_int_equal(parke_protect_flush(p), 0);
    /* keyframe 3 times, 300 ms apart; the group once; end_of_stream 3 times */
    assert_int_equal(sink.n, 7);
    assert_int_equal(sink.seq[0], 1);
    assert_int_equal(sink.seq[1], 2);
    assert_int_equal(sink.seq[2], 1);
    assert_int_equal(sink.when[2], 300000);
    assert_int_equal(sink.seq[3], 1);
    assert_int_equal(sink.when[3], 600000);
    assert_int_equal(sink.seq[4], 3);
    assert_int_equal(sink.seq[6], 3);
    assert_int_equal(parke_protect_stats(p)->repeats, 4);
    assert_int_equal(parke_protect_next(p), INT64_MAX);
    parke_protect_close(&p);
}

/* A 4-fragment setup through 20 % loss: with 2 spaced copies and the
 * jitter buffer, the setup arrives whole far more often than without. */
static int setup_arrivals(int copies, int trials)
{
    int whole = 0;
    for (int t = 0; t < trials; t++) {
        ParkeChannelSettings cs;
        parke_channel_default_settings(&cs);
        cs.loss = 0.2;
        cs.seed = (uint64_t)t + 1;
        Sink sink = { 0 };
        assert_int_equal(parke_channel_open(&sink.ch, &cs), 0);
        ParkeProtectSettings ps;
        parke_protect_default_settings(&ps);
        ps.copies = copies;
        ParkeProtect *p;
        assert_int_equal(parke_protect_open(&p, &ps, sink_fn, &sink), 0);
        ParkeJitter *j = open_jitter(100000, 64);
        uint8_t pkt[PARKE_PACKET_MAX];
        int got[4] = { 0 };
        for (sink.now = 0; sink.now < 2000000; sink.now += 20000) {
            if (sink.now < 80000) {
                int n = make(pkt, (uint16_t)(sink.now / 20000), PARKE_PKT_KEYFRAME_TEXTURE);
                assert_int_equal(parke_protect_packet(p, sink.now, pkt, (size_t)n), 0);
            }
            assert_int_equal(parke_protect_poll(p, sink.now), 0);
            int n;
            while ((n = parke_channel_recv(sink.ch, sink.now, pkt, sizeof(pkt), NULL)) > 0)
                parke_jitter_push(j, sink.now, pkt, (size_t)n);
            int s;
            while ((s = pop(j, sink.now)) != -1)
                if (s >= 0 && s < 4)
                    got[s] = 1;
        }
        whole += got[0] && got[1] && got[2] && got[3];
        parke_jitter_close(&j);
        parke_protect_close(&p);
        parke_channel_close(&sink.ch);
    }
    return whole;
}

static void test_protect_through_loss(void **state)
{
    (void)state;
    int once = setup_arrivals(1, 400), twice = setup_arrivals(2, 400);
    printf("4-packet setup at 20%% loss: whole %d/400 unprotected, %d/400 with 2 copies\n",
           once, twice);
    /* expected 0.8^4 = 41 % and 0.96^4 = 85 % */
    assert_true(once > 120 && once < 210);
    assert_true(twice > 310);
}

static void test_refresh_request(void **state)
{
    (void)state;
    uint8_t buf[16];
    ParkeBitWriter bw;
    ParkeBitReader br;
    ParkeMsgRefreshRequest m = { .need = PARKE_REFRESH_SYNC | PARKE_REFRESH_SETUP,
                                 .last_frame = 0xFFFFFFFFu }, r;
    parke_bw_init(&bw, buf, sizeof(buf));
    assert_int_equal(parke_msg_refresh_request_write(&bw, &m), 5);
    parke_br_init(&br, buf, 5);
    assert_int_equal(parke_msg_refresh_request_parse(&br, &r), 0);
    assert_int_equal(r.need, m.need);
    assert_int_equal(r.last_frame, m.last_frame);
    /* reserved bits are ignored; nothing known left, or too short: malformed */
    buf[0] = 0x81;
    parke_br_init(&br, buf, 5);
    assert_int_equal(parke_msg_refresh_request_parse(&br, &r), 0);
    assert_int_equal(r.need, PARKE_REFRESH_SYNC);
    buf[0] = 0x80;
    parke_br_init(&br, buf, 5);
    assert_int_equal(parke_msg_refresh_request_parse(&br, &r), PARKE_ERR_DATA);
    buf[0] = 1;
    parke_br_init(&br, buf, 3);
    assert_int_equal(parke_msg_refresh_request_parse(&br, &r), PARKE_ERR_DATA);
    m.need = 4;
    parke_bw_init(&bw, buf, sizeof(buf));
    assert_int_equal(parke_msg_refresh_request_write(&bw, &m), PARKE_ERR(EINVAL));
    /* a decoder skips it: not a type this version decodes */
    assert_int_equal(parke_packet_type_known(PARKE_PKT_REFRESH_REQUEST), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reorder_and_duplicates),
        cmocka_unit_test(test_gap_wait_and_late),
        cmocka_unit_test(test_bounds),
        cmocka_unit_test(test_protect_copies),
        cmocka_unit_test(test_protect_through_loss),
        cmocka_unit_test(test_refresh_request),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
