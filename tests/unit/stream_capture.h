/*
 * What a stream writer hands out, kept for a decoder to check against: every
 * packet (copied) and, for every frame, the writer's model of the receiver
 * (frame number, kind, state hash, range-coder state, MD5 of the picture).
 * For cmocka tests; include after <cmocka.h>.
 */
#ifndef PARKE_TEST_STREAM_CAPTURE_H
#define PARKE_TEST_STREAM_CAPTURE_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "md5.h"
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

#endif
