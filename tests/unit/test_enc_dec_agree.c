/*
 * Encoder and decoder must not drift: a stream of the test face is coded by
 * the stream writer, which reports for every frame the picture, state hash
 * and range-coder state of its model of the receiver; the packets are then
 * decoded one by one and after every frame the decoder must hold the same
 * state hash and range-coder state and show the same pixels.  Also with a
 * frames packet dropped: its frames are concealed (the last picture again)
 * and after the next absolute group both sides agree again.  And with frames
 * given as PARKE_STREAM_SKIP, some of them coded after all
 * (parke_stream_writer_unskip_last, as live_encode.c does when a lid jumps).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "testface_fit.h"
#include "stream_capture.h"

#include "md5.h"
#include "packet.h"
#include "parke/decoder.h"
#include "photo_fit.h"
#include "stream_writer.h"
#include "testface.h"

#define NFRAMES 80

/* A talking, nodding, blinking head with a face loss and a resync. */
static void script_frame(const ParkePhotoFit *pf, int i, ParkeStreamFrame *f, int32_t *au)
{
    ParkeScriptFrame sf;
    parke_photo_fit_start(pf, &sf);
    sf.yaw = 20 * ((i * 7) % 41 - 20) / 20.0;
    sf.pitch = (i % 16 < 8 ? i % 8 : 8 - i % 8) * 1.5;
    sf.dx = (i % 10) - 5;
    sf.zoom = 1 + 0.002 * i;
    for (int u = 0; u < pf->nau; u++)
        sf.au[u] = ((i + 3 * u) % 9) / 8.0 * (u % 3 == 0);
    memset(f, 0, sizeof(*f));
    f->au = au;
    parke_photo_fit_params(pf, &sf, &f->pose, au);
    if (i >= 40 && i < 44)
        f->flags = PARKE_STREAM_FACE_ABSENT;
    if (i == 57)
        f->flags = PARKE_STREAM_RESYNC;
}

typedef void (*FrameFn)(const ParkePhotoFit *pf, int i, ParkeStreamFrame *f, int32_t *au);

/* unskip (NULL: none): frames given with PARKE_STREAM_SKIP except every 4th,
 * and every 4th + 1 of them taken back with parke_stream_writer_unskip_last;
 * unskip[i] = 1 where it did so. */
static void encode_with(Capture *c, int code_every, int group, FrameFn frame_fn, uint8_t *unskip)
{
    ParkePicture photo;
    ParkePhotoFit pf;
    const ParkeModel *generic = testface_fit(&photo, &pf);
    char err[256];
    ParkeStreamSettings s;
    parke_stream_writer_default_settings(&s);
    s.texture.codec = PARKE_TEXTURE_PNG;
    s.group_frames = group;
    s.absolute_interval = group > 5 ? 0 : 20;
    s.code_every = code_every;
    s.recon = recon_cb;
    s.recon_opaque = c;
    ParkeStreamInput in = { .generic = generic, .specific = pf.specific, .keyframe = &photo,
                            .key_pose = pf.pose, .key_au = pf.au, .rate_num = 25, .rate_den = 1 };
    ParkeStreamWriter *w;
    assert_int_equal(parke_stream_writer_open(&w, &s, &in, packet_cb, c, err, sizeof(err)), 0);
    int32_t au[PARKE_MAX_UNITS];
    for (int i = 0; i < NFRAMES; i++) {
        ParkeStreamFrame f;
        frame_fn(&pf, i, &f, au);
        if (unskip && i % 4 && !(f.flags & PARKE_STREAM_FACE_ABSENT))
            f.flags |= PARKE_STREAM_SKIP;
        assert_int_equal(parke_stream_writer_frame(w, &f), 0);
        if (unskip && i % 4 == 1 && (f.flags & PARKE_STREAM_SKIP)) {
            /* 0 when the frame closed its group (flushed) or began an absolute one */
            unskip[i] = (uint8_t)parke_stream_writer_unskip_last(w);
            assert_int_equal(parke_stream_writer_unskip_last(w), 0);   /* once only */
        }
    }
    assert_int_equal(parke_stream_writer_finish(w), 0);
    parke_stream_writer_close(&w);
    parke_photo_fit_free(&pf);
    parke_picture_free(&photo);
    assert_int_equal(c->nrecon, NFRAMES);
}

static void encode(Capture *c, int code_every)
{
    encode_with(c, code_every, 5, script_frame, NULL);
}

/* Every frame jumps between the extremes: a group of 64 such frames does not
 * fit one packet, so the writer splits it. */
static void jumpy_frame(const ParkePhotoFit *pf, int i, ParkeStreamFrame *f, int32_t *au)
{
    ParkeScriptFrame sf;
    parke_photo_fit_start(pf, &sf);
    int odd = i & 1;
    sf.yaw = odd ? 90 : -90;
    sf.pitch = odd ? -90 : 90;
    sf.roll = odd ? 90 : -90;
    sf.dx = odd ? 16384 : -16384;
    sf.dy = odd ? -16384 : 16384;
    sf.zoom = odd ? 10 : 0.1;
    for (int u = 0; u < pf->nau; u++)
        sf.au[u] = (odd + u) & 1;
    memset(f, 0, sizeof(*f));
    f->au = au;
    parke_photo_fit_params(pf, &sf, &f->pose, au);
}

static void run_agree(int code_every)
{
    Capture c = { 0 };
    Decoded d;
    encode(&c, code_every);
    decode(&c, -1, &d);
    assert_int_equal(d.n, NFRAMES);
    for (int i = 0; i < NFRAMES; i++)
        assert_agree(&c.recon[i], &d, i);
    assert_int_equal(d.info[40].kind, PARKE_FRAME_FACE_ABSENT);
    assert_true(d.info[40].events & PARKE_EVENT_FACE_LOST);
    assert_true(d.info[44].events & PARKE_EVENT_FACE_FOUND);
    free_capture(&c);
}

static void agree_every_frame(void **state)
{
    (void)state;
    run_agree(1);
}

static void agree_with_skipped_frames(void **state)
{
    (void)state;
    run_agree(3);
}

/* The first frames packet with timestamp >= from that is a predicted group. */
static int find_predicted(const Capture *c, uint32_t from)
{
    for (int i = 0; i < c->npackets; i++) {
        ParkePacketHeader h;
        const uint8_t *payload;
        assert_true(parke_packet_parse(c->packet[i], c->size[i], &h, &payload) > 0);
        int absolute, count;
        if (h.type == PARKE_PKT_FRAMES && h.timestamp >= from &&
            parke_msg_frames_peek(payload, h.payload_length, &absolute, &count) == 0 && !absolute)
            return i;
    }
    return -1;
}

static void agree_after_loss(void **state)
{
    (void)state;
    Capture c = { 0 };
    Decoded d;
    encode(&c, 1);
    int drop = find_predicted(&c, 5);   /* frames 5..9: the next absolute group is at 20 */
    assert_true(drop > 0);
    decode(&c, drop, &d);
    assert_int_equal(d.n, NFRAMES);     /* one output frame per frame number */
    int resynced = -1;
    for (int i = 0; i < NFRAMES; i++) {
        assert_int_equal(d.info[i].frame_number, c.recon[i].number);
        if (i < 5) {
            assert_agree(&c.recon[i], &d, i);
        } else if (resynced < 0 && d.info[i].kind == PARKE_FRAME_CONCEALED) {
            assert_memory_equal(d.md5[i], c.recon[4].md5, 16);    /* the last picture held */
            if (i == 5)
                assert_true(d.info[i].events & PARKE_EVENT_LOST);
        } else {
            if (resynced < 0) {
                resynced = i;
                assert_true(d.info[i].events & PARKE_EVENT_RESYNCED);
            }
            assert_agree(&c.recon[i], &d, i);
        }
    }
    assert_int_equal(resynced, 20);
    free_capture(&c);
}

/* A group too large for one packet is split; both sides still agree. */
static void agree_when_groups_split(void **state)
{
    (void)state;
    Capture c = { 0 };
    Decoded d;
    encode_with(&c, 1, 64, jumpy_frame, NULL);
    int frames_packets = 0;
    for (int i = 0; i < c.npackets; i++)
        frames_packets += c.packet[i][3] == PARKE_PKT_FRAMES;
    assert_true(frames_packets > 2);    /* 80 frames in groups of at most 64: split */
    decode(&c, -1, &d);
    assert_int_equal(d.n, NFRAMES);
    for (int i = 0; i < NFRAMES; i++)
        assert_agree(&c.recon[i], &d, i);
    free_capture(&c);
}

/* Skipped frames coded after all: decoded, not interpolated, and both
 * sides agree. */
static void agree_when_unskipped(void **state)
{
    (void)state;
    Capture c = { 0 };
    Decoded d;
    uint8_t unskip[NFRAMES] = { 0 };
    encode_with(&c, 1, 10, script_frame, unskip);
    decode(&c, -1, &d);
    assert_int_equal(d.n, NFRAMES);
    int interpolated = 0, unskipped = 0;
    for (int i = 0; i < NFRAMES; i++) {
        assert_agree(&c.recon[i], &d, i);
        if (unskip[i])
            assert_int_equal(d.info[i].kind, PARKE_FRAME_DECODED);
        unskipped += unskip[i];
        interpolated += d.info[i].kind == PARKE_FRAME_INTERPOLATED;
    }
    assert_true(unskipped >= 10);
    assert_true(interpolated > 20);   /* the others stay skipped */
    free_capture(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(agree_every_frame),
        cmocka_unit_test(agree_with_skipped_frames),
        cmocka_unit_test(agree_after_loss),
        cmocka_unit_test(agree_when_groups_split),
        cmocka_unit_test(agree_when_unskipped),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
