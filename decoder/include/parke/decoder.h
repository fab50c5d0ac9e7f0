/*
 * The parke decoder: packets in, pictures out (docs/bitstream.md is the
 * normative decoding process, docs/renderer.md the synthesis).
 *
 *   ParkeDecoderSettings s;
 *   parke_decoder_default_settings(&s);
 *   ParkeDecoder *dec;
 *   parke_decoder_open(&dec, &s);
 *   for each packet received (or NULL, 0 for one known lost):
 *       parke_decoder_send_packet(dec, data, size);
 *       while (parke_decoder_receive_frame(dec, &pic, &info) == 0)
 *           show pic;
 *   parke_decoder_drain(dec);              end of input
 *   while (parke_decoder_receive_frame(dec, &pic, &info) == 0) show pic;
 *   parke_decoder_close(&dec);
 *
 * Lifecycle as libavcodec's send/receive: send_packet returns
 * PARKE_ERR(EAGAIN) while frames of an earlier packet wait to be received
 * (the packet is then not consumed: receive them and send it again);
 * receive_frame returns PARKE_ERR(EAGAIN) when it needs another packet and
 * PARKE_ERR_EOF once drained (or after an end_of_stream message) with no
 * frame left.
 *
 * One output frame per frame number: decoded frames, skipped frames
 * (interpolated inside their group, docs/bitstream.md 5.6), and frames the
 * decoder could not decode after it had joined the stream (a lost or damaged
 * group, the time the face was lost, the gap before end_of_stream), which
 * repeat the last output picture.  Before the decoder has joined a sequence
 * (sequence header, specific model, keyframe texture and an absolute group)
 * it outputs nothing: it never shows a frame it did not decode.
 *
 * Errors in the data never stop the decoder: send_packet returns a negative
 * code naming what was wrong with that packet or its message (and the log
 * callback gets a sentence with the packet's seq, type and the reason), the
 * packet or message is skipped as docs/bitstream.md section 8 says, and the
 * next packet is accepted.  A refused sequence header, specific model or
 * keyframe texture poisons the decoder for the sequence
 * (parke_decoder_status) until the missing piece arrives validly.
 */
#ifndef PARKE_DECODER_H
#define PARKE_DECODER_H

#include <stddef.h>
#include <stdint.h>

#include "parke/common.h"

typedef struct ParkeDecoder ParkeDecoder;

typedef struct ParkeDecoderSettings {
    /* Largest frame_width / frame_height accepted (16..4096); default 4096.
     * Fuzzers and embedded receivers lower it: a larger sequence header is
     * refused with PARKE_ERR_LIMIT. */
    int max_frame_width, max_frame_height;
    /* Largest reassembled message in bytes (1200..64 MiB); default 1 MiB. */
    size_t max_message_size;
    /* Incomplete fragmented messages held at once (1..64); default 4. */
    int max_partials;
    /* Largest timestamp gap (in frames) the decoder fills with repeated
     * pictures; a larger jump is not filled (the frame numbers jump, with
     * PARKE_EVENT_LOST).  Default 7200 (two minutes at 60 fps); 0..2^24.
     * Bounds the work a single hostile packet can cause. */
    uint32_t max_gap_frames;
    /* Decode only this stream_id (0..255); default -1: the stream of the
     * first valid packet. */
    int stream_id;
    /* Generic head model; default NULL: parke_model_builtin().  Must
     * outlive the decoder.  (const struct ParkeModel * from common/model.h.) */
    const struct ParkeModel *model;
    /* Log callback (default NULL: silent) and its opaque pointer. */
    ParkeLogCallback log;
    void *log_opaque;
} ParkeDecoderSettings;

/* What an output frame is (ParkeFrameInfo.kind). */
enum ParkeFrameKind {
    PARKE_FRAME_DECODED = 0,        /* a coded frame */
    PARKE_FRAME_INTERPOLATED = 1,   /* a skipped frame, reconstructed in its group */
    PARKE_FRAME_CONCEALED = 2,      /* not decodable (loss, damage): the last picture again */
    PARKE_FRAME_FACE_ABSENT = 3,    /* between face_lost and face_found: the last picture */
};

/* Events (bits of ParkeFrameInfo.events), reported on the first frame they
 * concern. */
enum ParkeDecoderEvent {
    PARKE_EVENT_JOINED = 1 << 0,    /* first decoded frame of a sequence */
    PARKE_EVENT_LOST = 1 << 1,      /* state lost: frames are concealed until an absolute group */
    PARKE_EVENT_RESYNCED = 1 << 2,  /* first decoded frame after concealment */
    PARKE_EVENT_FACE_LOST = 1 << 3, /* a face_lost message starts here */
    PARKE_EVENT_FACE_FOUND = 1 << 4,/* a face_found message applies from here */
    PARKE_EVENT_NEW_SEQUENCE = 1 << 5, /* first frame of a sequence after a different header */
};

typedef struct ParkeFrameInfo {
    uint32_t frame_number;      /* the frame's timestamp (docs/bitstream.md 2) */
    int kind;                   /* enum ParkeFrameKind */
    unsigned events;            /* enum ParkeDecoderEvent bits */
    int face_lost_reason;       /* with PARKE_EVENT_FACE_LOST: enum ParkeFaceLostReason */
    /* Range coder state after the frame (docs/bitstream.md 4.5) for decoded
     * and interpolated frames; 0 for repeated ones. */
    uint32_t rc_state;
    int rate_num, rate_den;     /* frame rate of the sequence */
} ParkeFrameInfo;

/* Status bits (parke_decoder_status). */
enum ParkeDecoderStatus {
    PARKE_STATUS_HAVE_SEQUENCE = 1 << 0,    /* a valid sequence header is active */
    PARKE_STATUS_READY = 1 << 1,            /* model and keyframe too: groups decode */
    PARKE_STATUS_SYNCED = 1 << 2,           /* predicted groups decode */
    PARKE_STATUS_POISONED = 1 << 3,         /* a header/model/texture was refused */
    PARKE_STATUS_FACE_ABSENT = 1 << 4,      /* between face_lost and face_found */
    PARKE_STATUS_ENDED = 1 << 5,            /* end_of_stream received or drained */
};

typedef struct ParkeDecoderStats {
    uint64_t packets;           /* packets sent (NULL ones not counted) */
    uint64_t lost_packets;      /* NULL packets */
    uint64_t bad_packets;       /* refused: invalid, unsupported, other stream */
    uint64_t messages;          /* whole messages handled */
    uint64_t refused_messages;  /* messages refused or skipped because of an error */
    uint64_t frames_decoded, frames_interpolated, frames_concealed, frames_face_absent;
} ParkeDecoderStats;

void parke_decoder_default_settings(ParkeDecoderSettings *s);
/* Returns 0, PARKE_ERR(EINVAL) for settings out of range,
 * PARKE_ERR(ENOMEM), PARKE_ERR_DATA when the generic model is missing. */
int parke_decoder_open(ParkeDecoder **out, const ParkeDecoderSettings *s);
/* Safe on NULL and on *dec == NULL; sets *dec to NULL. */
void parke_decoder_close(ParkeDecoder **dec);

/*
 * Send one packet (docs/bitstream.md 3: header, payload, CRC; the bytes are
 * copied as needed, the caller keeps ownership).  data == NULL (size 0)
 * says "a packet was lost here".  Returns
 *   0                      accepted (its message, if complete, was applied);
 *   PARKE_ERR(EAGAIN)      frames are waiting: receive them, then resend;
 *   PARKE_ERR(EINVAL)      NULL dec, or data == NULL with size != 0;
 *   PARKE_ERR_DATA / _LIMIT / _UNSUPPORTED
 *                          the packet or its message was refused (the reason
 *                          went to the log callback); the decoder goes on;
 *   PARKE_ERR(ENOMEM)      out of memory: the message is lost as if its
 *                          packets were (a specific model or keyframe that
 *                          cannot be held poisons the sequence until it
 *                          arrives again).
 * After parke_decoder_drain() or an end_of_stream message further packets
 * are ignored (0) until a new sequence header arrives.
 */
int parke_decoder_send_packet(ParkeDecoder *dec, const uint8_t *data, size_t size);
/* No more input: pending frames can be received, then PARKE_ERR_EOF. */
int parke_decoder_drain(ParkeDecoder *dec);
/*
 * The next frame.  *out receives planes owned by the decoder, valid until the
 * next call on dec; info (may be NULL) what the frame is.  Returns 0,
 * PARKE_ERR(EAGAIN) (send more), PARKE_ERR_EOF (drained), PARKE_ERR(EINVAL).
 */
int parke_decoder_receive_frame(ParkeDecoder *dec, ParkePicture *out, ParkeFrameInfo *info);

/* enum ParkeDecoderStatus bits. */
unsigned parke_decoder_status(const ParkeDecoder *dec);
const ParkeDecoderStats *parke_decoder_stats(const ParkeDecoder *dec);
/* A short text for the last refused packet or message ("" when none). */
const char *parke_decoder_last_error(const ParkeDecoder *dec);

/*
 * A hash of the decoder's parameter state — sequence header, specific
 * model, keyframe parameters, the frame coder (predictors, residuals,
 * contexts, sync), the last output parameters — and the range coder state
 * after the last decoded frame.  The encoder computes the same over its model
 * of the receiver (encoder/stream_writer.h); equal hashes after every frame
 * mean the two have not drifted.  0 before a sequence is ready.
 */
uint64_t parke_decoder_state_hash(const ParkeDecoder *dec);

#endif
