/* Packets: header round trips, CRC, the validator, the stateless inspector,
 * fragmentation and reassembly under loss, duplication and reordering. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <cmocka.h>

#include "parke/common.h"
#include "packet.h"

#include "test_rng.h"

static ParkePacketHeader random_header(void)
{
    ParkePacketHeader h = { 0 };
    h.version = PARKE_PACKET_VERSION;
    h.type = (uint8_t)rnd();
    h.stream_id = (uint8_t)rnd();
    h.seq = (uint16_t)rnd();
    h.timestamp = rnd() ^ (rnd() << 16);
    h.payload_length = (uint16_t)(rnd() % (PARKE_PACKET_MAX_PAYLOAD + 1));
    if (parke_packet_type_fragmentable(h.type) && rnd() % 2) {
        h.flags = PARKE_PKT_FLAG_FRAG;
        h.frag_count = (uint16_t)(2 + rnd() % 100);
        h.frag_index = (uint16_t)(rnd() % h.frag_count);
        h.payload_length = h.frag_index + 1 < h.frag_count ? PARKE_FRAG_MAX_PAYLOAD :
                           (uint16_t)(1 + rnd() % PARKE_FRAG_MAX_PAYLOAD);
    }
    return h;
}

static void assert_header_equal(const ParkePacketHeader *a, const ParkePacketHeader *b)
{
    assert_int_equal(a->version, b->version);
    assert_int_equal(a->flags, b->flags);
    assert_int_equal(a->type, b->type);
    assert_int_equal(a->stream_id, b->stream_id);
    assert_int_equal(a->seq, b->seq);
    assert_int_equal(a->timestamp, b->timestamp);
    assert_int_equal(a->payload_length, b->payload_length);
    assert_int_equal(a->frag_index, b->frag_index);
    assert_int_equal(a->frag_count, b->frag_count);
}

static void test_round_trip(void **state)
{
    uint8_t payload[PARKE_PACKET_MAX], pkt[PARKE_PACKET_MAX];
    for (int t = 0; t < 500; t++) {
        ParkePacketHeader h = random_header(), g, i;
        for (int k = 0; k < h.payload_length; k++)
            payload[k] = (uint8_t)rnd();
        int size = parke_packet_write(pkt, sizeof(pkt), &h, payload);
        assert_int_equal(size, (int)(parke_packet_header_size(&h) + h.payload_length + 4));
        assert_true(size <= PARKE_PACKET_MAX);
        assert_int_equal(parke_packet_peek(pkt, (size_t)size, &i), size);
        const uint8_t *p;
        assert_int_equal(parke_packet_parse(pkt, (size_t)size, &g, &p), size);
        assert_header_equal(&g, &h);
        assert_header_equal(&i, &h);
        assert_memory_equal(p, payload, h.payload_length);
    }
}

static void test_layout(void **state)
{
    ParkePacketHeader h = { .version = 1, .type = PARKE_PKT_FRAMES, .stream_id = 7,
                            .seq = 0x1234, .timestamp = 0xA0B0C0D0, .payload_length = 2 };
    uint8_t pkt[32], payload[2] = { 0xAB, 0xCD };
    assert_int_equal(parke_packet_write(pkt, sizeof(pkt), &h, payload), 19);
    const uint8_t expect[15] = { 0x70, 0x6B, 0x10, 4, 7, 0x12, 0x34, 0xA0, 0xB0, 0xC0, 0xD0,
                                 0, 2, 0xAB, 0xCD };
    assert_memory_equal(pkt, expect, sizeof(expect));
}

static void test_every_bit_flip_detected(void **state)
{
    uint8_t pkt[64], payload[20];
    ParkePacketHeader h = { .version = 1, .type = PARKE_PKT_FRAMES, .payload_length = 20 };
    for (int k = 0; k < 20; k++)
        payload[k] = (uint8_t)rnd();
    int size = parke_packet_write(pkt, sizeof(pkt), &h, payload);
    for (int bit = 0; bit < size * 8; bit++) {
        pkt[bit / 8] ^= (uint8_t)(1 << (bit % 8));
        ParkePacketHeader g;
        assert_true(parke_packet_parse(pkt, (size_t)size, &g, NULL) < 0);
        pkt[bit / 8] ^= (uint8_t)(1 << (bit % 8));
    }
    ParkePacketHeader g;
    assert_int_equal(parke_packet_parse(pkt, (size_t)size, &g, NULL), size);
    assert_int_equal(parke_packet_parse(pkt, (size_t)size - 1, &g, NULL), PARKE_ERR_DATA);
    assert_int_equal(parke_packet_peek(pkt, 12, &g), PARKE_ERR(EAGAIN));
    assert_int_equal(parke_packet_peek(pkt, 13, &g), size);
}

static void test_validator(void **state)
{
    const ParkePacketHeader ok = { .version = 1, .type = PARKE_PKT_KEYFRAME_TEXTURE,
                                   .flags = PARKE_PKT_FLAG_FRAG, .frag_index = 1,
                                   .frag_count = 3, .payload_length = PARKE_FRAG_MAX_PAYLOAD };
    assert_int_equal(parke_packet_header_check(&ok), 0);
    ParkePacketHeader h = ok;
    h.version = 2;
    assert_int_equal(parke_packet_header_check(&h), PARKE_ERR_UNSUPPORTED);
    h = ok;
    h.flags |= 2;
    assert_int_equal(parke_packet_header_check(&h), PARKE_ERR_UNSUPPORTED);
    h = ok;
    h.payload_length = PARKE_FRAG_MAX_PAYLOAD + 1;
    assert_int_equal(parke_packet_header_check(&h), PARKE_ERR_LIMIT);
    h = ok;
    h.payload_length = 100;                     /* non-last fragment not full */
    assert_int_equal(parke_packet_header_check(&h), PARKE_ERR_DATA);
    h = ok;
    h.frag_index = 2;
    h.payload_length = 0;                       /* empty last fragment */
    assert_int_equal(parke_packet_header_check(&h), PARKE_ERR_DATA);
    h.payload_length = 5;
    assert_int_equal(parke_packet_header_check(&h), 0);
    h.frag_index = 3;                           /* index past count */
    assert_int_equal(parke_packet_header_check(&h), PARKE_ERR_DATA);
    h = ok;
    h.frag_count = 1;
    h.frag_index = 0;
    assert_int_equal(parke_packet_header_check(&h), PARKE_ERR_DATA);
    h = ok;
    h.type = PARKE_PKT_FRAMES;                  /* never fragmented */
    assert_int_equal(parke_packet_header_check(&h), PARKE_ERR_DATA);
    h = (ParkePacketHeader){ .version = 1, .type = PARKE_PKT_FRAMES,
                             .payload_length = PARKE_PACKET_MAX_PAYLOAD };
    assert_int_equal(parke_packet_header_check(&h), 0);
    h.payload_length++;
    assert_int_equal(parke_packet_header_check(&h), PARKE_ERR_LIMIT);
    uint8_t pkt[PARKE_PACKET_MAX + 8];
    assert_int_equal(parke_packet_write(pkt, sizeof(pkt), &h, pkt), PARKE_ERR_LIMIT);
    /* The parser applies the same validator. */
    h.payload_length = 4;
    int size = parke_packet_write(pkt, sizeof(pkt), &h, pkt);
    assert_true(size > 0);
    pkt[2] = 0x20 | (pkt[2] & 15);              /* version 2 */
    assert_int_equal(parke_packet_parse(pkt, (size_t)size, &h, NULL), PARKE_ERR_UNSUPPORTED);
    pkt[0] = 0;
    assert_int_equal(parke_packet_parse(pkt, (size_t)size, &h, NULL), PARKE_ERR_DATA);
}

static void test_garbage_never_crashes(void **state)
{
    for (int t = 0; t < 2000; t++) {
        size_t n = rnd() % 64;
        uint8_t *g = malloc(n ? n : 1);
        assert_non_null(g);
        for (size_t i = 0; i < n; i++)
            g[i] = (uint8_t)rnd();
        if (n >= 2 && rnd() % 2) {
            g[0] = 0x70;
            g[1] = 0x6B;
        }
        ParkePacketHeader h;
        const uint8_t *p;
        int ret = parke_packet_parse(g, n, &h, &p);
        assert_true(ret < 0 || (size_t)ret <= n);
        free(g);
    }
}

/* ---- fragmentation ---- */

typedef struct Pkt {
    uint8_t b[PARKE_PACKET_MAX];
    int size;
} Pkt;

static int fragment_stream(Pkt *out, int max, uint8_t type, uint8_t stream, uint32_t ts,
                           uint16_t *seq, const uint8_t *msg, size_t size)
{
    ParkeFragmenter f;
    int n = parke_fragmenter_init(&f, type, stream, ts, seq, msg, size);
    assert_true(n > 0 && n <= max);
    for (int i = 0; i < n; i++) {
        out[i].size = parke_fragmenter_next(&f, out[i].b, sizeof(out[i].b));
        assert_true(out[i].size > 0 && out[i].size <= PARKE_PACKET_MAX);
    }
    assert_int_equal(parke_fragmenter_next(&f, out[0].b, PARKE_PACKET_MAX), 0);
    return n;
}

static int fragment(Pkt *out, int max, uint8_t type, uint32_t ts, uint16_t *seq,
                    const uint8_t *msg, size_t size)
{
    return fragment_stream(out, max, type, 3, ts, seq, msg, size);
}

static int push(ParkeReassembler *r, const Pkt *p, ParkeMessage *m)
{
    ParkePacketHeader h;
    const uint8_t *payload;
    assert_int_equal(parke_packet_parse(p->b, (size_t)p->size, &h, &payload), p->size);
    return parke_reassembler_push(r, &h, payload, m);
}

static void shuffle(Pkt **v, int n)
{
    for (int i = n - 1; i > 0; i--) {
        int j = (int)(rnd() % (unsigned)(i + 1));
        Pkt *t = v[i];
        v[i] = v[j];
        v[j] = t;
    }
}

#define MAXP 256

static void test_fragment_shuffle_duplicate(void **state)
{
    static Pkt pk[2][MAXP];
    static Pkt *order[4 * MAXP];
    static uint8_t msg[2][200000];
    ParkeReassembler *r;
    assert_int_equal(parke_reassembler_open(&r, NULL), 0);
    /* one stream's sequence numbers go on across the messages (and wrap);
     * restarting them would make a new message look like a late copy of a
     * recent one with the same first seq and count, which is dropped */
    uint16_t seq = (uint16_t)(65500 + rnd() % 40);
    for (int t = 0; t < 20; t++) {
        size_t size[2];
        int n[2], total = 0;
        for (int m = 0; m < 2; m++) {
            size[m] = 1 + rnd() % sizeof(msg[m]);
            for (size_t i = 0; i < size[m]; i++)
                msg[m][i] = (uint8_t)rnd();
            n[m] = fragment(pk[m], MAXP, PARKE_PKT_KEYFRAME_TEXTURE, (uint32_t)t, &seq,
                            msg[m], size[m]);
            for (int i = 0; i < n[m]; i++) {
                order[total++] = &pk[m][i];
                /* duplicate a fragment; a whole (unfragmented) packet passes
                 * the reassembler as it is: its copies are the jitter buffer's
                 * to drop (docs/bitstream.md 3.4) */
                if (n[m] > 1 && rnd() % 4 == 0)
                    order[total++] = &pk[m][i];
            }
        }
        shuffle(order, total);
        int done = 0;
        for (int i = 0; i < total; i++) {
            ParkeMessage out;
            int ret = push(r, order[i], &out);
            assert_true(ret == 0 || ret == 1);
            if (ret == 1) {
                int m = out.size == size[0] && !memcmp(out.data, msg[0], size[0]) ? 0 : 1;
                assert_int_equal(out.size, size[m]);
                assert_memory_equal(out.data, msg[m], size[m]);
                assert_int_equal(out.type, PARKE_PKT_KEYFRAME_TEXTURE);
                assert_int_equal(out.timestamp, (uint32_t)t);
                done++;
            }
        }
        assert_int_equal(done, 2);
        assert_int_equal(parke_reassembler_partials(r), 0);
    }
    assert_true(parke_reassembler_stats(r)->duplicates > 0);
    parke_reassembler_close(&r);
    assert_null(r);
}

static void test_missing_fragment_and_eviction(void **state)
{
    static Pkt pk[MAXP], filler;
    static uint8_t msg[20000];
    ParkeReassemblerSettings s;
    parke_reassembler_default_settings(&s);
    s.max_age = 50;
    ParkeReassembler *r;
    assert_int_equal(parke_reassembler_open(&r, &s), 0);
    uint16_t seq = 0;
    int n = fragment(pk, MAXP, PARKE_PKT_SPECIFIC_MODEL, 0, &seq, msg, sizeof(msg));
    assert_true(n >= 3);
    ParkeMessage out;
    for (int i = 0; i < n; i++)
        if (i != 1)
            assert_int_equal(push(r, &pk[i], &out), 0);
    assert_int_equal(parke_reassembler_partials(r), 1);
    /* Unfragmented packets pass straight through, and age the partial. */
    ParkePacketHeader h = { .version = 1, .type = PARKE_PKT_FRAMES, .payload_length = 1 };
    for (int i = 0; i < 60; i++) {
        h.seq = seq++;
        filler.size = parke_packet_write(filler.b, sizeof(filler.b), &h, msg);
        assert_int_equal(push(r, &filler, &out), 1);
        assert_int_equal(out.size, 1);
    }
    assert_int_equal(parke_reassembler_partials(r), 0);
    assert_int_equal(parke_reassembler_stats(r)->evicted, 1);
    /* The late fragment alone does not give a message. */
    assert_int_equal(push(r, &pk[1], &out), 0);
    parke_reassembler_close(&r);
}

static void test_concurrency_and_size_limits(void **state)
{
    static Pkt pk[8][MAXP];
    static uint8_t msg[5000];
    ParkeReassemblerSettings s;
    parke_reassembler_default_settings(&s);
    s.max_partials = 2;
    s.max_message_size = 4000;
    ParkeReassembler *r;
    assert_int_equal(parke_reassembler_open(&r, &s), 0);
    uint16_t seq = 0;
    int n[3];
    for (int m = 0; m < 3; m++)
        n[m] = fragment(pk[m], MAXP, PARKE_PKT_KEYFRAME_TEXTURE, 0, &seq, msg, 3000);
    ParkeMessage out;
    /* Start three messages with two slots: the oldest is evicted. */
    for (int m = 0; m < 3; m++)
        assert_int_equal(push(r, &pk[m][0], &out), 0);
    assert_int_equal(parke_reassembler_partials(r), 2);
    assert_int_equal(parke_reassembler_stats(r)->evicted, 1);
    for (int i = 1; i < n[2]; i++)
        assert_int_equal(push(r, &pk[2][i], &out), i + 1 == n[2]);
    assert_int_equal(out.size, 3000);
    /* Too large for the settings: refused at the first fragment. */
    fragment(pk[3], MAXP, PARKE_PKT_KEYFRAME_TEXTURE, 0, &seq, msg, 5000);
    assert_int_equal(push(r, &pk[3][0], &out), PARKE_ERR_LIMIT);
    /* Settings are checked. */
    ParkeReassembler *bad;
    s.max_partials = 0;
    assert_int_equal(parke_reassembler_open(&bad, &s), PARKE_ERR(EINVAL));
    parke_reassembler_close(&r);
}

static void test_streams_with_same_seq(void **state)
{
    static Pkt pk[2][MAXP];
    static uint8_t msg[2][4000];
    ParkeReassembler *r;
    assert_int_equal(parke_reassembler_open(&r, NULL), 0);
    int n[2];
    for (int m = 0; m < 2; m++) {
        uint16_t seq = 100;
        memset(msg[m], 'a' + m, sizeof(msg[m]));
        n[m] = fragment_stream(pk[m], MAXP, PARKE_PKT_SPECIFIC_MODEL, (uint8_t)m, 5, &seq,
                               msg[m], sizeof(msg[m]));
    }
    int done = 0;
    for (int i = 0; i < n[0]; i++)
        for (int m = 1; m >= 0; m--) {
            ParkeMessage out;
            if (push(r, &pk[m][i], &out) == 1) {
                assert_int_equal(out.stream_id, m);
                assert_memory_equal(out.data, msg[m], sizeof(msg[m]));
                done++;
            }
        }
    assert_int_equal(done, 2);
    parke_reassembler_close(&r);
}

static void test_fragmenter_limits(void **state)
{
    static uint8_t msg[PARKE_PACKET_MAX_PAYLOAD + 1];
    ParkeFragmenter f;
    uint16_t seq = 10;
    assert_int_equal(parke_fragmenter_init(&f, PARKE_PKT_FRAMES, 0, 0, &seq, msg,
                                           PARKE_PACKET_MAX_PAYLOAD), 1);
    assert_string_equal(parke_packet_type_name(PARKE_PKT_FRAMES), "frames");
    assert_string_equal(parke_packet_type_name(255), "reserved");
    assert_true(parke_packet_type_known(PARKE_PKT_END_OF_STREAM));
    assert_true(parke_packet_type_known(PARKE_PKT_TEXTURE_PATCH));
    assert_false(parke_packet_type_known(10));
    assert_int_equal(seq, 11);
    assert_int_equal(parke_fragmenter_init(&f, PARKE_PKT_FRAMES, 0, 0, &seq, msg,
                                           sizeof(msg)), PARKE_ERR_LIMIT);
    assert_int_equal(parke_fragmenter_init(&f, PARKE_PKT_SPECIFIC_MODEL, 0, 0, &seq, msg,
                                           sizeof(msg)), 2);
    assert_int_equal(seq, 13);
}

int main(void)
{
    seed_rng();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_layout),
        cmocka_unit_test(test_every_bit_flip_detected),
        cmocka_unit_test(test_validator),
        cmocka_unit_test(test_garbage_never_crashes),
        cmocka_unit_test(test_fragment_shuffle_duplicate),
        cmocka_unit_test(test_missing_fragment_and_eviction),
        cmocka_unit_test(test_concurrency_and_size_limits),
        cmocka_unit_test(test_streams_with_same_seq),
        cmocka_unit_test(test_fragmenter_limits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
