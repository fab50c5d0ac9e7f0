/*
 * A new keyframe mid-stream (parke_stream_writer_new_keyframe): the test face
 * is coded, then replaced by the test face drawn at another pose and size —
 * another "person" whose keyframe scale changes the sequence header.  The
 * decoder must show one frame per frame number, agree with the writer's
 * reconstruction after every frame (state hash, range-coder state, pixels)
 * across the change, also when the face was absent just before it; the
 * writer counts 2 keyframes; a setup repetition after the change repeats the
 * new setup; a keyframe of another frame size is refused.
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
#include "stream_writer.h"

#define NFRAMES 60
#define SWITCH 30

/* The second person: the test face turned, smaller and off-centre. */
static void second_face(const ParkeModel *generic, ParkePicture *photo, ParkePhotoFit *pf)
{
    float lm[PARKE_NUM_LANDMARKS][2];
    char err[256];
    ParkePosef pose = { .yaw = 0.15, .pitch = 0.05, .roll = 0.04, .tx = 70, .ty = 45,
                        .scale = 0.32 };
    assert_int_equal(parke_testface_draw(generic, 128, 96, &pose, photo, lm), 0);
    assert_int_equal(parke_photo_fit(generic, photo->w, photo->h, lm, PARKE_FIT_INTERP_SPRING, 0, pf,
                                     err, sizeof(err)), 0);
}

static void frame_of(const ParkePhotoFit *pf, int i, ParkeStreamFrame *f, int32_t *au)
{
    ParkeScriptFrame sf;
    parke_photo_fit_start(pf, &sf);
    sf.yaw = (i % 12) - 6;
    sf.pitch = (i % 7) - 3;
    for (int u = 0; u < pf->nau; u++)
        sf.au[u] = ((i + u) % 5) / 4.0 * (u % 4 == 0);
    memset(f, 0, sizeof(*f));
    f->au = au;
    parke_photo_fit_params(pf, &sf, &f->pose, au);
}

/* absent: frames SWITCH-absent .. SWITCH-1 have no face; repeat: a setup
 * repetition at frame SWITCH+10. */
static void encode(Capture *c, int absent, int repeat, ParkeStreamStats *stats)
{
    ParkePicture photo, photo2;
    ParkePhotoFit pf, pf2;
    const ParkeModel *generic = testface_fit(&photo, &pf);
    second_face(generic, &photo2, &pf2);
    char err[256];
    ParkeStreamSettings s;
    parke_stream_writer_default_settings(&s);
    s.texture.codec = PARKE_TEXTURE_PNG;
    s.group_frames = 8;
    s.absolute_interval = 0;
    s.recon = recon_cb;
    s.recon_opaque = c;
    ParkeStreamInput in = { .generic = generic, .specific = pf.specific, .keyframe = &photo,
                            .key_pose = pf.pose, .key_au = pf.au, .rate_num = 25, .rate_den = 1 };
    ParkeStreamInput in2 = in;
    in2.specific = pf2.specific;
    in2.keyframe = &photo2;
    in2.key_pose = pf2.pose;
    in2.key_au = pf2.au;
    ParkeStreamWriter *w;
    assert_int_equal(parke_stream_writer_open(&w, &s, &in, packet_cb, c, err, sizeof(err)), 0);
    int32_t au[PARKE_MAX_UNITS];
    for (int i = 0; i < NFRAMES; i++) {
        ParkeStreamFrame f;
        if (i == SWITCH)
            assert_int_equal(parke_stream_writer_new_keyframe(w, &in2, NULL, err, sizeof(err)), 0);
        if (repeat && i == SWITCH + 10)
            assert_int_equal(parke_stream_writer_repeat_setup(w), 0);
        frame_of(i < SWITCH ? &pf : &pf2, i, &f, au);
        if (i >= SWITCH - absent && i < SWITCH)
            f.flags = PARKE_STREAM_FACE_ABSENT;
        assert_int_equal(parke_stream_writer_frame(w, &f), 0);
    }
    assert_int_equal(parke_stream_writer_finish(w), 0);
    *stats = *parke_stream_writer_stats(w);
    parke_stream_writer_close(&w);
    parke_photo_fit_free(&pf);
    parke_photo_fit_free(&pf2);
    parke_picture_free(&photo);
    parke_picture_free(&photo2);
    assert_int_equal(c->nrecon, NFRAMES);
}

/* Packets of `type` with their payloads. */
static int count_type(const Capture *c, uint8_t type, const uint8_t **payload, size_t *size, int max)
{
    int n = 0;
    for (int i = 0; i < c->npackets; i++) {
        ParkePacketHeader h;
        const uint8_t *p;
        assert_true(parke_packet_parse(c->packet[i], c->size[i], &h, &p) > 0);
        if (h.type != type)
            continue;
        if (n < max) {
            payload[n] = p;
            size[n] = h.payload_length;
        }
        n++;
    }
    return n;
}

static void check_agree(int absent, int repeat)
{
    Capture c = { 0 };
    Decoded d;
    ParkeStreamStats st;
    encode(&c, absent, repeat, &st);
    decode(&c, -1, &d);
    assert_int_equal(d.n, NFRAMES);
    for (int i = 0; i < NFRAMES; i++) {
        assert_int_equal(d.info[i].frame_number, (uint32_t)i);
        assert_agree(&c.recon[i], &d, i);
    }
    if (absent)
        assert_int_equal(d.info[SWITCH - 1].kind, PARKE_FRAME_FACE_ABSENT);
    assert_int_equal(d.info[SWITCH].kind, PARKE_FRAME_DECODED);
    /* the new keyframe shows: the picture is not the held old one */
    assert_memory_not_equal(d.md5[SWITCH], d.md5[SWITCH - 1], 16);
    assert_true(d.hash[SWITCH] != d.hash[SWITCH - 1]);
    assert_int_equal(st.keyframes, 2);
    /* another scale step: a new sequence header, a new model and texture */
    const uint8_t *hp[4], *mp[4], *tp[4];
    size_t hs[4], ms[4], ts[4];
    assert_int_equal(count_type(&c, PARKE_PKT_SEQUENCE_HEADER, hp, hs, 4), 2 + repeat);
    assert_int_equal(count_type(&c, PARKE_PKT_SPECIFIC_MODEL, mp, ms, 4), 2 + repeat);
    assert_true(hs[0] != hs[1] || memcmp(hp[0], hp[1], hs[0]));
    assert_true(ms[0] != ms[1] || memcmp(mp[0], mp[1], ms[0]));
    if (repeat) {
        /* the repetition is the setup in force: the second one */
        assert_true(hs[2] == hs[1] && !memcmp(hp[2], hp[1], hs[1]));
        assert_true(ms[2] == ms[1] && !memcmp(mp[2], mp[1], ms[1]));
        int nt = count_type(&c, PARKE_PKT_KEYFRAME_TEXTURE, tp, ts, 4);
        assert_true(nt >= 3);
    }
    free_capture(&c);
}

static void agree_across_keyframe(void **state)
{
    (void)state;
    check_agree(0, 0);
}

static void agree_after_face_absence(void **state)
{
    (void)state;
    check_agree(5, 0);
}

static void repeat_sends_new_setup(void **state)
{
    (void)state;
    check_agree(0, 1);
}

static int drop_cb(void *opaque, const uint8_t *pkt, size_t size)
{
    (void)opaque;
    (void)pkt;
    (void)size;
    return 0;
}

static void other_size_refused(void **state)
{
    (void)state;
    ParkePicture photo, big;
    ParkePhotoFit pf;
    const ParkeModel *generic = testface_fit(&photo, &pf);
    assert_int_equal(parke_picture_alloc(&big, 160, 96), 0);
    char err[256];
    ParkeStreamSettings s;
    parke_stream_writer_default_settings(&s);
    s.texture.codec = PARKE_TEXTURE_PNG;
    ParkeStreamInput in = { .generic = generic, .specific = pf.specific, .keyframe = &photo,
                            .key_pose = pf.pose, .key_au = pf.au, .rate_num = 25, .rate_den = 1 };
    ParkeStreamWriter *w;
    assert_int_equal(parke_stream_writer_open(&w, &s, &in, drop_cb, NULL, err, sizeof(err)), 0);
    ParkeStreamInput bad = in;
    bad.keyframe = &big;
    assert_int_equal(parke_stream_writer_new_keyframe(w, &bad, NULL, err, sizeof(err)),
                     PARKE_ERR(EINVAL));
    assert_non_null(strstr(err, "frame size"));
    bad = in;
    bad.rate_num = 30;
    assert_int_equal(parke_stream_writer_new_keyframe(w, &bad, NULL, err, sizeof(err)),
                     PARKE_ERR(EINVAL));
    ParkeStreamSettings s2 = s;
    s2.crop_w = 20;     /* odd offsets or a crop outside the frame: refused, old one kept */
    s2.crop_h = 20;
    s2.crop_x = 3;
    assert_int_equal(parke_stream_writer_new_keyframe(w, &in, &s2, err, sizeof(err)),
                     PARKE_ERR(EINVAL));
    /* the writer goes on with the keyframe it had */
    ParkeStreamFrame f = { .pose = pf.pose, .au = pf.au };
    assert_int_equal(parke_stream_writer_frame(w, &f), 0);
    assert_int_equal(parke_stream_writer_stats(w)->keyframes, 1);
    assert_int_equal(parke_stream_writer_header(w)->crop_w, 128);
    assert_int_equal(parke_stream_writer_finish(w), 0);
    parke_stream_writer_close(&w);
    parke_picture_free(&big);
    parke_photo_fit_free(&pf);
    parke_picture_free(&photo);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(agree_across_keyframe),
        cmocka_unit_test(agree_after_face_absence),
        cmocka_unit_test(repeat_sends_new_setup),
        cmocka_unit_test(other_size_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
