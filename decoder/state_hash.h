/*
 * The hash of a receiver's parameter state that encoder and decoder both
 * compute (parke_decoder_state_hash, the stream writer's model of the
 * receiver), so that a test can compare them after every frame.  It covers
 * what decides the next frame's pixels and the next group's parsing: the
 * sequence header, the specific model's vertices, the keyframe picture (by
 * its MD5), the whole frame coder state and the range coder state after the
 * last frame.
 */
#ifndef PARKE_STATE_HASH_H
#define PARKE_STATE_HASH_H

#include <stdint.h>

#include "model.h"
#include "syntax.h"

typedef struct ParkeReceiverState {
    const ParkeSequenceHeader *sh;
    const ParkeModel *specific;         /* its vertices are hashed */
    const uint8_t *keyframe_md5;        /* 16 bytes: parke_md5_picture of the keyframe */
    const ParkeFrameCoder *fc;
    const ParkeQuantParams *shown;      /* parameters of the last output frame */
    uint32_t rc_state;                  /* range coder state after the last coded frame */
} ParkeReceiverState;

/* FNV-1a (64 bit) over the fields in a fixed order and byte order. */
uint64_t parke_receiver_state_hash(const ParkeReceiverState *st);

#endif
