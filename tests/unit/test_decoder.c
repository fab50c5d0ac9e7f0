/*
 * The decoder API (decoder/include/parke/decoder.h): argument checks, the
 * send/receive/drain lifecycle with EAGAIN and EOF, status and events,
 * joining mid-stream, the stream filter, poisoning by a refused specific
 * model and recovery, timestamp gaps (filled, or not past max_gap_frames),
 * and end_of_stream filling the frames up to its timestamp.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "packet.h"
#include "parke/decoder.h"
#include "photo_fit.h"
#include "stream_writer.h"
#include "testface.h"

#define NFRAMES 30
#define MAX_PACKETS 64

typedef struct Stream {
    uint8_t pkt[MAX_PACKETS][PARKE_PACKET_MAX];
    size_t size[MAX_PACKETS];
    int n;
} Stream;

static Stream g_stream;     /* made once: 64x64 test face, PNG keyframe */

static int packet_cb(void *opaque, const uint8_t *pkt, size_t size)
{
    Stream *s = opaque;
    assert_true(s->n < MAX_PACKETS);
    memcpy(s->pkt[s->n], pkt, size);
    s->size[s->n++] = size;
    return 0;
}

static int make_stream(void **state)
{
    (void)state;
    const ParkeModel *generic = parke_model_builtin();
    ParkePicture photo;
    float lm[PARKE_NUM_LANDMARKS][2];
    ParkePhotoFit pf;
    char err[256];
    if (!generic || parke_testface_draw(generic, 64, 64, NULL, &photo, lm) < 0)
        return -1;
    if (parke_photo_fit(generic, 64, 64, lm, PARKE_FIT_INTERP_SPRING, 0, &pf, err, sizeof(err)) < 0)
        return -1;
    ParkeStreamSettings s;
    parke_stream_writer_default_settings(&s);
    s.texture.codec = PARKE_TEXTURE_PNG;
    s.group_frames = 5;
    s.absolute_interval = 10;
    ParkeStreamInput in = { .generic = generic, .specific = pf.specific, .keyframe = &photo,
                            .key_pose = pf.pose, .key_au = pf.au, .rate_num = 25, .rate_den = 1 };
    ParkeStreamWriter *w;
    int ret = parke_stream_writer_open(&w, &s, &in, packet_cb, &g_stream, err, sizeof(err));
    int32_t au[PARKE_MAX_UNITS];
    for (int i = 0; ret >= 0 && i < NFRAMES; i++) {
        ParkeScriptFrame sf;
        parke_photo_fit_start(&pf, &sf);
        sf.yaw = i - 15;
        ParkeStreamFrame f = { .au = au };
        parke_photo_fit_params(&pf, &sf, &f.pose, au);
        ret = parke_stream_writer_frame(w, &f);
    }
    if (ret >= 0)
        ret = parke_stream_writer_finish(w);
    parke_stream_writer_close(&w);
    parke_photo_fit_free(&pf);
    parke_picture_free(&photo);
    return ret < 0 ? -1 : 0;
}

static int type_of(int i)
{
    ParkePacketHeader h;
    assert_true(parke_packet_peek(g_stream.pkt[i], g_stream.size[i], &h) > 0);
    return h.type;
}

/* A copy of packet i with a new timestamp / stream id and a valid CRC. */
static size_t rewrite(int i, int64_t timestamp, int stream_id, uint8_t *out)
{
    ParkePacketHeader h;
    const uint8_t *payload;
    assert_true(parke_packet_parse(g_stream.pkt[i], g_stream.size[i], &h, &payload) > 0);
    if (timestamp >= 0)
        h.timestamp = (uint32_t)timestamp;
    if (stream_id >= 0)
        h.stream_id = (uint8_t)stream_id;
    int n = parke_packet_write(out, PARKE_PACKET_MAX, &h, payload);
    assert_true(n > 0);
    return (size_t)n;
}

typedef struct Out {
    ParkeFrameInfo info[256];
    int n;
} Out;

static void receive(ParkeDecoder *dec, Out *o)
{
    ParkePicture pic;
    ParkeFrameInfo fi;
    int ret;
    while ((ret = parke_decoder_receive_frame(dec, &pic, &fi)) == 0) {
        assert_true(o->n < 256);
        assert_int_equal(pic.w, 64);
        o->info[o->n++] = fi;
    }
    assert_true(ret == PARKE_ERR(EAGAIN) || ret == PARKE_ERR_EOF);
}

static void send_range(ParkeDecoder *dec, int from, int to, Out *o)
{
    for (int i = from; i < to; i++) {
        assert_int_equal(parke_decoder_send_packet(dec, g_stream.pkt[i], g_stream.size[i]), 0);
        receive(dec, o);
    }
}

static void arguments(void **state)
{
    (void)state;
    ParkeDecoder *dec;
    ParkeDecoderSettings s;
    parke_decoder_default_settings(&s);
    s.max_partials = 0;
    assert_int_equal(parke_decoder_open(&dec, &s), PARKE_ERR(EINVAL));
    assert_null(dec);
    parke_decoder_default_settings(&s);
    s.max_frame_width = 8;
    assert_int_equal(parke_decoder_open(&dec, &s), PARKE_ERR(EINVAL));
    assert_int_equal(parke_decoder_open(NULL, NULL), PARKE_ERR(EINVAL));
    assert_int_equal(parke_decoder_open(&dec, NULL), 0);
    uint8_t b[4] = { 0 };
    ParkePicture pic;
    assert_int_equal(parke_decoder_send_packet(NULL, b, 4), PARKE_ERR(EINVAL));
    assert_int_equal(parke_decoder_send_packet(dec, NULL, 4), PARKE_ERR(EINVAL));
    assert_int_equal(parke_decoder_receive_frame(dec, NULL, NULL), PARKE_ERR(EINVAL));
    assert_int_equal(parke_decoder_receive_frame(dec, &pic, NULL), PARKE_ERR(EAGAIN));
    assert_int_equal(parke_decoder_send_packet(dec, b, 4), PARKE_ERR_DATA);
    assert_int_equal(parke_decoder_stats(dec)->bad_packets, 1);
    assert_true(parke_decoder_last_error(dec)[0] != 0);
    assert_int_equal(parke_decoder_send_packet(dec, NULL, 0), 0);      /* a loss */
    assert_int_equal(parke_decoder_stats(dec)->lost_packets, 1);
    assert_true(parke_decoder_state_hash(dec) == 0);
    parke_decoder_close(&dec);
    assert_null(dec);
    parke_decoder_close(&dec);
    parke_decoder_close(NULL);
}

static void lifecycle(void **state)
{
    (void)state;
    ParkeDecoder *dec;
    assert_int_equal(parke_decoder_open(&dec, NULL), 0);
    Out o = { 0 };
    int i = 0, again = 0;
    for (; i < g_stream.n; i++) {
        unsigned st = parke_decoder_status(dec);
        if (type_of(i) == PARKE_PKT_FRAMES)
            assert_true(st & PARKE_STATUS_READY);
        int ret = parke_decoder_send_packet(dec, g_stream.pkt[i], g_stream.size[i]);
        if (ret == PARKE_ERR(EAGAIN)) {     /* frames wait: receive, then resend */
            again++;
            receive(dec, &o);
            ret = parke_decoder_send_packet(dec, g_stream.pkt[i], g_stream.size[i]);
        }
        assert_int_equal(ret, 0);
        if (type_of(i) == PARKE_PKT_SEQUENCE_HEADER)
            assert_true(parke_decoder_status(dec) & PARKE_STATUS_HAVE_SEQUENCE);
    }
    assert_true(again > 0);
    receive(dec, &o);
    ParkePicture pic;
    assert_int_equal(parke_decoder_receive_frame(dec, &pic, NULL), PARKE_ERR_EOF);  /* end_of_stream */
    assert_int_equal(o.n, NFRAMES);
    for (int k = 0; k < o.n; k++) {
        assert_int_equal(o.info[k].frame_number, k);
        assert_int_equal(o.info[k].kind, PARKE_FRAME_DECODED);
        assert_int_equal(o.info[k].rate_num, 25);
        assert_int_equal(!!(o.info[k].events & PARKE_EVENT_JOINED), k == 0);
    }
    assert_true(parke_decoder_state_hash(dec) != 0);
    assert_int_equal(parke_decoder_stats(dec)->frames_decoded, NFRAMES);
    assert_int_equal(parke_decoder_drain(dec), 0);
    assert_int_equal(parke_decoder_send_packet(dec, g_stream.pkt[0], g_stream.size[0]), PARKE_ERR(EINVAL));
    parke_decoder_close(&dec);
}

/* Index of the first frames packet with this timestamp. */
static int frames_packet(uint32_t ts)
{
    for (int i = 0; i < g_stream.n; i++) {
        ParkePacketHeader h;
        parke_packet_peek(g_stream.pkt[i], g_stream.size[i], &h);
        if (h.type == PARKE_PKT_FRAMES && h.timestamp == ts)
            return i;
    }
    fail();
    return -1;
}

static void join_mid_stream(void **state)
{
    (void)state;
    ParkeDecoder *dec;
    assert_int_equal(parke_decoder_open(&dec, NULL), 0);
    Out o = { 0 };
    int first = frames_packet(0);
    send_range(dec, 0, first - 1, &o);          /* no texture yet */
    send_range(dec, frames_packet(5), g_stream.n, &o);  /* a predicted group first */
    assert_int_equal(o.n, 0);                   /* nothing to show without a keyframe */
    parke_decoder_close(&dec);

    assert_int_equal(parke_decoder_open(&dec, NULL), 0);
    send_range(dec, 0, first, &o);
    send_range(dec, frames_packet(5), g_stream.n, &o);
    /* joins at the next absolute group (frame 10), never shows 5..9 */
    assert_int_equal(o.n, NFRAMES - 10);
    assert_int_equal(o.info[0].frame_number, 10);
    assert_true(o.info[0].events & PARKE_EVENT_JOINED);
    parke_decoder_close(&dec);
}

static void other_stream_ignored(void **state)
{
    (void)state;
    ParkeDecoderSettings s;
    parke_decoder_default_settings(&s);
    s.stream_id = 5;
    ParkeDecoder *dec;
    assert_int_equal(parke_decoder_open(&dec, &s), 0);
    Out o = { 0 };
    send_range(dec, 0, g_stream.n, &o);
    assert_int_equal(o.n, 0);
    assert_int_equal(parke_decoder_status(dec) & PARKE_STATUS_HAVE_SEQUENCE, 0);
    uint8_t p[PARKE_PACKET_MAX];
    for (int i = 0; i < g_stream.n; i++) {      /* the same packets as stream 5 */
        assert_int_equal(parke_decoder_send_packet(dec, p, rewrite(i, -1, 5, p)), 0);
        receive(dec, &o);
    }
    assert_int_equal(o.n, NFRAMES);
    parke_decoder_close(&dec);
}

static void poisoned_by_bad_model(void **state)
{
    (void)state;
    ParkeDecoder *dec;
    assert_int_equal(parke_decoder_open(&dec, NULL), 0);
    Out o = { 0 };
    int model = -1;
    for (int i = 0; i < g_stream.n && model < 0; i++)
        if (type_of(i) == PARKE_PKT_SPECIFIC_MODEL)
            model = i;
    assert_true(model > 0);
    send_range(dec, 0, frames_packet(10), &o);
    int n0 = o.n;
    assert_int_equal(n0, 10);
    /* a specific model with a wrong vertex count, CRC intact: refused */
    ParkePacketHeader h;
    const uint8_t *payload;
    uint8_t bad[PARKE_PACKET_MAX], msg[PARKE_PACKET_MAX];
    assert_true(parke_packet_parse(g_stream.pkt[model], g_stream.size[model], &h, &payload) > 0);
    assert_int_equal(h.flags, 0);               /* unfragmented at this size */
    memcpy(msg, payload, h.payload_length);
    msg[0] = 0;
    msg[1] = 3;
    int n = parke_packet_write(bad, sizeof(bad), &h, msg);
    assert_int_equal(parke_decoder_send_packet(dec, bad, (size_t)n), PARKE_ERR_DATA);
    assert_true(parke_decoder_status(dec) & PARKE_STATUS_POISONED);
    assert_false(parke_decoder_status(dec) & PARKE_STATUS_READY);
    send_range(dec, frames_packet(10), frames_packet(20), &o);
    for (int k = n0; k < o.n; k++)              /* concealed: nothing new */
        assert_int_equal(o.info[k].kind, PARKE_FRAME_CONCEALED);
    assert_true(o.info[n0].events & PARKE_EVENT_LOST);
    /* the valid model again: the next absolute group decodes */
    send_range(dec, model, model + 1, &o);
    assert_false(parke_decoder_status(dec) & PARKE_STATUS_POISONED);
    int n1 = o.n;
    send_range(dec, frames_packet(20), g_stream.n, &o);
    assert_int_equal(o.info[n1].frame_number, 20);
    assert_int_equal(o.info[n1].kind, PARKE_FRAME_DECODED);
    assert_true(o.info[n1].events & PARKE_EVENT_RESYNCED);
    assert_int_equal(o.n, NFRAMES);
    parke_decoder_close(&dec);
}

static void gaps(void **state)
{
    (void)state;
    ParkeDecoderSettings s;
    parke_decoder_default_settings(&s);
    s.max_gap_frames = 100;
    ParkeDecoder *dec;
    assert_int_equal(parke_decoder_open(&dec, &s), 0);
    Out o = { 0 };
    send_range(dec, 0, frames_packet(10), &o);
    /* the absolute group of frames 10..14 moved to 50: frames 10..49 are concealed */
    uint8_t p[PARKE_PACKET_MAX];
    assert_int_equal(parke_decoder_send_packet(dec, p, rewrite(frames_packet(10), 50, -1, p)), 0);
    receive(dec, &o);
    assert_int_equal(o.n, 55);
    assert_int_equal(o.info[10].kind, PARKE_FRAME_CONCEALED);
    assert_int_equal(o.info[49].frame_number, 49);
    assert_int_equal(o.info[50].kind, PARKE_FRAME_DECODED);
    /* moved by a million frames: not filled, the numbers jump */
    assert_int_equal(parke_decoder_send_packet(dec, p, rewrite(frames_packet(20), 1000000, -1, p)), 0);
    receive(dec, &o);
    assert_int_equal(o.n, 60);
    assert_int_equal(o.info[55].frame_number, 1000000);
    assert_true(o.info[55].events & PARKE_EVENT_LOST);
    /* end_of_stream at 1000010 fills the 5 frames after the group */
    int eos = g_stream.n - 1;
    assert_int_equal(type_of(eos), PARKE_PKT_END_OF_STREAM);
    assert_int_equal(parke_decoder_send_packet(dec, p, rewrite(eos, 1000010, -1, p)), 0);
    receive(dec, &o);
    assert_int_equal(o.n, 65);
    assert_int_equal(o.info[64].frame_number, 1000009);
    assert_int_equal(o.info[64].kind, PARKE_FRAME_CONCEALED);
    assert_true(parke_decoder_status(dec) & PARKE_STATUS_ENDED);
    parke_decoder_close(&dec);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(arguments),
        cmocka_unit_test(lifecycle),
        cmocka_unit_test(join_mid_stream),
        cmocka_unit_test(other_stream_ignored),
        cmocka_unit_test(poisoned_by_bad_model),
        cmocka_unit_test(gaps),
    };
    return cmocka_run_group_tests(tests, make_stream, NULL);
}
