/*
 * The stream writer's texture patch (parke_stream_writer_send_patch,
 * docs/bitstream.md 5.10): the test face talks with its mouth wide open over
 * a patch of its open mouth.  The decoder agrees with the writer's
 * reconstruction after every frame (state hash, range-coder state, pixels),
 * also after a setup repetition (which drops the patch at the receiver and
 * makes the writer send it again); the patch changes the open-mouth frames
 * and not the closed ones; a decoder that lost the patch still decodes every
 * frame; a patch that arrives before the keyframe is ignored, a damaged one
 * is refused and leaves the decoder as if it had been lost; the patch is
 * counted in the setup bytes; bad rectangles are refused.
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

#include "packet.h"
#include "parke/decoder.h"
#include "stream_writer.h"
#include "syntax.h"

#define NFRAMES 24
#define REPEAT 12

typedef struct Face {
    ParkePicture photo, open;
    ParkePhotoFit pf;
    const ParkeModel *generic;
    int32_t open_au[PARKE_MAX_UNITS];
    int rect[4];
    int u25, u26;
} Face;

static void make_face(Face *f)
{
    memset(f, 0, sizeof(*f));
    f->generic = testface_fit(&f->photo, &f->pf);
    f->u25 = parke_model_find_unit(f->generic, "AU25");
    f->u26 = parke_model_find_unit(f->generic, "AU26");
    assert_true(f->u25 >= 0 && f->u26 >= 0);
    int32_t draw[PARKE_MAX_UNITS] = { 0 };
    draw[f->u25] = draw[f->u26] = 4096;
    float lm[PARKE_NUM_LANDMARKS][2];
    assert_int_equal(parke_testface_draw_au(f->generic, 128, 96, NULL, draw, f->pf.nau, &f->open,
                                            lm), 0);
    memcpy(f->open_au, f->pf.au, sizeof(f->open_au));
    f->open_au[f->u25] = f->open_au[f->u26] = 4096;
    /* the mouth of the 128x96 face: about 20 x 12 pixels around (64, 62) */
    f->rect[0] = 50, f->rect[1] = 52, f->rect[2] = 28, f->rect[3] = 20;
}

static void free_face(Face *f)
{
    parke_picture_free(&f->photo);
    parke_picture_free(&f->open);
    parke_photo_fit_free(&f->pf);
}

/* Even frames: mouth wide open; odd: as in the keyframe. */
static void encode(Face *f, Capture *c, int patch, ParkeStreamStats *stats)
{
    char err[256];
    ParkeStreamSettings s;
    parke_stream_writer_default_settings(&s);
    s.texture.codec = PARKE_TEXTURE_PNG;
    s.group_frames = 4;
    s.absolute_interval = 0;
    s.recon = recon_cb;
    s.recon_opaque = c;
    ParkeStreamInput in = { .generic = f->generic, .specific = f->pf.specific, .keyframe = &f->photo,
                            .key_pose = f->pf.pose, .key_au = f->pf.au, .rate_num = 25,
                            .rate_den = 1 };
    ParkeStreamWriter *w;
    assert_int_equal(parke_stream_writer_open(&w, &s, &in, packet_cb, c, err, sizeof(err)), 0);
    ParkeTextureSettings ts;
    parke_texture_default_settings(&ts);
    ts.target_bytes = 300;
    if (patch)
        assert_int_equal(parke_stream_writer_send_patch(w, &f->open, f->rect, &f->pf.pose,
                                                        f->open_au, &ts, err, sizeof(err)), 0);
    for (int i = 0; i < NFRAMES; i++) {
        if (i == REPEAT)
            assert_int_equal(parke_stream_writer_repeat_setup(w), 0);
        ParkeStreamFrame fr = { .pose = f->pf.pose, .au = i % 2 ? f->pf.au : f->open_au };
        assert_int_equal(parke_stream_writer_frame(w, &fr), 0);
    }
    assert_int_equal(parke_stream_writer_finish(w), 0);
    *stats = *parke_stream_writer_stats(w);
    parke_stream_writer_close(&w);
}

static int patch_packet(const Capture *c, int nth)
{
    for (int i = 0; i < c->npackets; i++) {
        ParkePacketHeader h;
        assert_true(parke_packet_peek(c->packet[i], c->size[i], &h) > 0);
        if (h.type == PARKE_PKT_TEXTURE_PATCH && nth-- == 0)
            return i;
    }
    return -1;
}

/* The test face and its two streams, with and without the patch, made once
 * for the group (cmocka group set-up). */
typedef struct Streams {
    Face f;
    Capture with, without;
    ParkeStreamStats sw, so;
} Streams;

static int make_streams(void **state)
{
    Streams *t = calloc(1, sizeof(*t));
    assert_non_null(t);
    make_face(&t->f);
    encode(&t->f, &t->with, 1, &t->sw);
    encode(&t->f, &t->without, 0, &t->so);
    *state = t;
    return 0;
}

static int free_streams(void **state)
{
    Streams *t = *state;
    free_capture(&t->with);
    free_capture(&t->without);
    free_face(&t->f);
    free(t);
    return 0;
}

static void test_decoder_agrees(void **state)
{
    Streams *t = *state;
    Capture *with = &t->with, *without = &t->without;
    assert_true(patch_packet(with, 0) >= 0 && patch_packet(with, 1) >= 0);
    assert_true(patch_packet(with, 2) < 0);          /* once, and once after the repeat */
    assert_true(t->sw.patch_bytes > 0 && t->sw.patch_bytes <= 400);
    assert_true(t->sw.setup_bytes >= t->so.setup_bytes + t->sw.patch_bytes);
    Decoded d;
    decode(with, -1, &d);
    assert_int_equal(d.n, NFRAMES);
    assert_int_equal(with->nrecon, NFRAMES);
    for (int i = 0; i < NFRAMES; i++) {
        assert_agree(&with->recon[i], &d, i);
        /* open frames show the patch, closed ones are the keyframe's */
        int same = !memcmp(with->recon[i].md5, without->recon[i].md5, 16);
        assert_int_equal(same, i % 2);
    }
}

/* Without the first patch the frames before the repetition are the
 * patch-less ones, the later ones again the writer's. */
static void test_lost_patch(void **state)
{
    Streams *t = *state;
    Capture *with = &t->with, *without = &t->without;
    Decoded d;
    decode(with, patch_packet(with, 0), &d);
    assert_int_equal(d.n, NFRAMES);
    for (int i = 0; i < NFRAMES; i++)
        assert_memory_equal(d.md5[i], i < REPEAT ? without->recon[i].md5 : with->recon[i].md5, 16);
}

/* Packet `at` sent first (before the sequence header) or with its coded
 * picture damaged (CRC made right): either way frames decode as without it. */
static void decode_altered(const Capture *c, int at, int damage, Decoded *d)
{
    ParkeDecoder *dec;
    assert_int_equal(parke_decoder_open(&dec, NULL), 0);
    memset(d, 0, sizeof(*d));
    uint8_t bad[1200];
    ParkePacketHeader h;
    const uint8_t *payload;
    assert_true(parke_packet_parse(c->packet[at], c->size[at], &h, &payload) > 0);
    memcpy(bad, payload, h.payload_length);
    /* the coded picture cut to its first 4 bytes: no AV1 decoder takes it
     * (damage further in, libaom still returns a picture) */
    ParkePacketHeader sh_h;
    const uint8_t *sh_payload;
    assert_true(parke_packet_parse(c->packet[0], c->size[0], &sh_h, &sh_payload) > 0);
    ParkeSequenceHeader sh;
    ParkeBitReader br;
    parke_br_init(&br, sh_payload, sh_h.payload_length);
    assert_int_equal(parke_msg_sequence_header_parse(&br, &sh), 0);
    ParkeMsgTexturePatch t;
    parke_br_init(&br, payload, h.payload_length);
    assert_int_equal(parke_msg_texture_patch_parse(&br, &t, &sh), 0);
    h.payload_length = (uint16_t)(t.data - payload + 4);
    uint8_t pkt[1200];
    int n = parke_packet_write(pkt, sizeof(pkt), &h, bad);
    assert_true(n > 0);
    if (!damage)
        assert_int_equal(parke_decoder_send_packet(dec, c->packet[at], c->size[at]), 0);
    for (int i = 0; i < c->npackets; i++) {
        if (i == at && !damage)
            continue;
        if (i == at)
            assert_int_equal(parke_decoder_send_packet(dec, pkt, (size_t)n), PARKE_ERR_DATA);
        else
            assert_int_equal(parke_decoder_send_packet(dec, c->packet[i], c->size[i]), 0);
        receive_all(dec, d);
    }
    assert_int_equal(parke_decoder_drain(dec), 0);
    receive_all(dec, d);
    parke_decoder_close(&dec);
}

static void test_patch_before_keyframe_or_damaged(void **state)
{
    Streams *t = *state;
    Capture *with = &t->with, *without = &t->without;
    int at = patch_packet(with, 0);
    assert_true(at > 0);
    for (int damage = 0; damage < 2; damage++) {
        Decoded d;
        decode_altered(with, at, damage, &d);
        assert_int_equal(d.n, NFRAMES);
        for (int i = 0; i < NFRAMES; i++)
            assert_memory_equal(d.md5[i], i < REPEAT ? without->recon[i].md5 : with->recon[i].md5,
                                16);
    }
}

static void test_bad_rectangles(void **state)
{
    Face *f = &((Streams *)*state)->f;
    Capture c = { 0 };
    char err[256];
    ParkeStreamSettings s;
    parke_stream_writer_default_settings(&s);
    s.texture.codec = PARKE_TEXTURE_PNG;
    ParkeStreamInput in = { .generic = f->generic, .specific = f->pf.specific,
                            .keyframe = &f->photo, .key_pose = f->pf.pose, .key_au = f->pf.au,
                            .rate_num = 25, .rate_den = 1 };
    ParkeStreamWriter *w;
    assert_int_equal(parke_stream_writer_open(&w, &s, &in, packet_cb, &c, err, sizeof(err)), 0);
    ParkeTextureSettings ts;
    parke_texture_default_settings(&ts);
    const int bad[][4] = { { 51, 52, 28, 20 }, { 50, 52, 15, 20 }, { 110, 52, 20, 20 },
                           { 50, 80, 28, 20 }, { -2, 52, 28, 20 } };
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++)
        assert_int_equal(parke_stream_writer_send_patch(w, &f->open, bad[i], &f->pf.pose,
                                                        f->open_au, &ts, err, sizeof(err)),
                         PARKE_ERR(EINVAL));
    parke_stream_writer_close(&w);
    free_capture(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decoder_agrees),
        cmocka_unit_test(test_lost_patch),
        cmocka_unit_test(test_patch_before_keyframe_or_damaged),
        cmocka_unit_test(test_bad_rectangles),
    };
    return cmocka_run_group_tests(tests, make_streams, free_streams);
}
