/*
 * Inside the decoder (decoder/include/parke/decoder.h): the context and the
 * functions the dec_*.c files share.
 *
 *   dec_open.c      settings, open/close, queries, logging
 *   dec_packet.c    packets: check, stream filter, reassembly, dispatch
 *   dec_sequence.c  sequence header, specific model, keyframe texture
 *   dec_frames.c    frames groups, face lost/found, end of stream: the timeline
 *   dec_output.c    receive_frame: synthesis of queued frames
 *   dec_patch.c     texture patch: the renderer's second texture
 */
#ifndef PARKE_DEC_INTERNAL_H
#define PARKE_DEC_INTERNAL_H

#include <stdint.h>

#include "packet.h"
#include "parke/decoder.h"
#include "render.h"
#include "syntax.h"

/* One frame waiting to be received. */
typedef struct ParkeDecSlot {
    uint32_t number;
    uint8_t kind;                   /* enum ParkeFrameKind: DECODED or INTERPOLATED */
    uint32_t rc_state;
    ParkeQuantParams q;
} ParkeDecSlot;

/* An event waiting for the first output frame numbered `at` or later. */
typedef struct ParkeDecEvent {
    uint32_t at;
    unsigned bits;                  /* enum ParkeDecoderEvent */
    int reason;                     /* face_lost reason */
} ParkeDecEvent;
#define PARKE_DEC_MAX_EVENTS 8

/* Which piece of a sequence was refused (poisons until it comes validly). */
enum {
    PARKE_DEC_POISON_SEQUENCE = 1,
    PARKE_DEC_POISON_MODEL = 2,
    PARKE_DEC_POISON_TEXTURE = 4,
    PARKE_DEC_POISON_INTERNAL = 8,  /* out of memory, renderer set-up failed */
};

struct ParkeDecoder {
    ParkeDecoderSettings s;
    const ParkeModel *generic;
    ParkeReassembler *reasm;
    int stream_id;                  /* locked stream, -1 before the first packet */
    ParkeDecoderStats stats;
    char last_error[192];

    /* the sequence */
    int have_seq;
    ParkeSequenceHeader sh;
    uint8_t seq_bytes[PARKE_PACKET_MAX_PAYLOAD];
    size_t seq_size;
    ParkeModel *specific;           /* generic + residuals; NULL until a model */
    ParkeQuantParams key;           /* keyframe parameters */
    ParkePicture keyframe;          /* full frame, the crop placed in it */
    uint8_t keyframe_md5[16];
    int have_texture;
    int ready;                      /* the renderer holds this model and keyframe */
    unsigned poison;                /* PARKE_DEC_POISON_* */
    ParkeRenderer *renderer;
    int renderer_body;              /* the renderer's body mode (the header's BODY flag) */
    ParkeFrameCoder fc;
    ParkeMsgSpecificModel *msm;     /* parse scratch (large) */
    ParkeMsgFrames group;           /* parse scratch */

    /* the timeline */
    int joined;                     /* frames of this sequence have been output */
    int concealing;                 /* state lost since the last decoded group */
    int face_absent;
    int ended;                      /* end_of_stream or drain */
    uint32_t next_out;              /* frame number of the next output frame */
    ParkeDecEvent events[PARKE_DEC_MAX_EVENTS];   /* not yet reported, in frame order */
    int nevents;

    /* output */
    uint32_t gap_left, gap_number;  /* repeated frames before the queue */
    uint8_t gap_kind;
    ParkeDecSlot queue[PARKE_MAX_GROUP_FRAMES];
    int qhead, qlen;
    ParkePicture out;               /* the last output picture */
    ParkeQuantParams shown;         /* its parameters */
    uint32_t rc_state;              /* after the last decoded frame output */
};

/* printf-style message to the log callback (no-op without one); level
 * PARKE_LOG_ERROR and WARNING messages are also kept as last_error. */
void parke_dec_log(ParkeDecoder *d, int level, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Note an event for frame `at` (merged into the last one when full). */
void parke_dec_event(ParkeDecoder *d, uint32_t at, unsigned bits, int reason);

/* Apply a whole message (dec_sequence.c / dec_frames.c). */
int parke_dec_sequence_header(ParkeDecoder *d, const ParkeMessage *m);
int parke_dec_specific_model(ParkeDecoder *d, const ParkeMessage *m);
int parke_dec_keyframe_texture(ParkeDecoder *d, const ParkeMessage *m);
int parke_dec_frames(ParkeDecoder *d, const ParkeMessage *m);
int parke_dec_face_event(ParkeDecoder *d, const ParkeMessage *m);
int parke_dec_end_of_stream(ParkeDecoder *d, const ParkeMessage *m);
int parke_dec_texture_patch(ParkeDecoder *d, const ParkeMessage *m);   /* dec_patch.c */
/* Drop everything of the current sequence (a new header, a refused one). */
void parke_dec_reset_sequence(ParkeDecoder *d);
/* Frames waiting to be received. */
int parke_dec_pending(const ParkeDecoder *d);

#endif
