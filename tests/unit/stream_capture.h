/*
 * What a stream writer hands out, kept for a decoder to check against: every
 * packet (copied) and, for every frame, the writer's model of the receiver
 * (frame number, kind, state hash, range-coder state, MD5 of the picture);
 * and the decoder's side of the same: every output frame's info, MD5 and
 * state hash, to compare frame by frame (assert_agree).
 * For cmocka tests; include after <cmocka.h>.
 */
#ifndef PARKE_TEST_STREAM_CAPTURE_H
#define PARKE_TEST_STREAM_CAPTURE_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "md5.h"
#include "parke/decoder.h"
#include "stream_writer.h"

#define CAPTURE_MAX_PACKETS 256
#define CAPTURE_MAX_FRAMES 128

typedef struct Recon {
    uint32_t number;
    int kind;
    uint64_t hash;
    uint32_t rc_state;
    uint8_t md5[16];
} Recon;

typedef struct Capture {
    uint8_t *packet[CAPTURE_MAX_PACKETS];
    size_t size[CAPTURE_MAX_PACKETS];
    int npackets;
    Recon recon[CAPTURE_MAX_FRAMES];
    int nrecon;
} Capture;

static int packet_cb(void *opaque, const uint8_t *pkt, size_t size)
{
    Capture *c = opaque;
    assert_true(c->npackets < CAPTURE_MAX_PACKETS);
    c->packet[c->npackets] = malloc(size);
    assert_non_null(c->packet[c->npackets]);
    memcpy(c->packet[c->npackets], pkt, size);
    c->size[c->npackets++] = size;
    return 0;
}

static int recon_cb(void *opaque, const ParkeReconFrame *f)
{
    Capture *c = opaque;
    assert_true(c->nrecon < CAPTURE_MAX_FRAMES);
    Recon *r = &c->recon[c->nrecon++];
    r->number = f->frame_number;
    r->kind = f->kind;
    r->hash = f->state_hash;
    r->rc_state = f->rc_state;
    parke_md5_picture(f->pic, r->md5);
    return 0;
}

static void free_capture(Capture *c)
{
    for (int i = 0; i < c->npackets; i++)
        free(c->packet[i]);
}

typedef struct Decoded {
    ParkeFrameInfo info[CAPTURE_MAX_FRAMES + 8];
    uint8_t md5[CAPTURE_MAX_FRAMES + 8][16];
    uint64_t hash[CAPTURE_MAX_FRAMES + 8];
    int n;
} Decoded;

static void receive_all(ParkeDecoder *dec, Decoded *d)
{
    ParkePicture pic;
    ParkeFrameInfo fi;
    int ret;
    while ((ret = parke_decoder_receive_frame(dec, &pic, &fi)) == 0) {
        assert_true(d->n < CAPTURE_MAX_FRAMES + 8);
        d->info[d->n] = fi;
        parke_md5_picture(&pic, d->md5[d->n]);
        d->hash[d->n++] = parke_decoder_state_hash(dec);
    }
    assert_true(ret == PARKE_ERR(EAGAIN) || ret == PARKE_ERR_EOF);
}

/* Decode every packet but `drop` (-1: none), frame by frame. */
static void decode(const Capture *c, int drop, Decoded *d)
{
    ParkeDecoder *dec;
    assert_int_equal(parke_decoder_open(&dec, NULL), 0);
    memset(d, 0, sizeof(*d));
    for (int i = 0; i < c->npackets; i++) {
        int ret = i == drop ? parke_decoder_send_packet(dec, NULL, 0)
                            : parke_decoder_send_packet(dec, c->packet[i], c->size[i]);
        assert_int_equal(ret, 0);
        receive_all(dec, d);
    }
    assert_int_equal(parke_decoder_drain(dec), 0);
    receive_all(dec, d);
    parke_decoder_close(&dec);
}

static void assert_agree(const Recon *r, const Decoded *d, int i)
{
    assert_int_equal(d->info[i].frame_number, r->number);
    assert_int_equal(d->info[i].kind, r->kind);
    assert_int_equal(d->info[i].rc_state, r->rc_state);
    assert_true(d->hash[i] == r->hash);
    assert_memory_equal(d->md5[i], r->md5, 16);
}

#endif
