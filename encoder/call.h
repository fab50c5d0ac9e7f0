/*
 * The two ends of a call, without any I/O: the caller moves packets between
 * them (a channel simulator, a socket, both) and gives every call the time
 * (microseconds on one clock, virtual or real).
 *
 * Sender: the stream writer (stream_writer.h) behind setup repetition
 * (protect.h), optionally under a rate control of the frames (rate_bps); it answers refresh requests from the back channel
 * (docs/bitstream.md 5.9): SYNC starts an absolute group at the next frame,
 * SETUP resends sequence header, model and keyframe (each kind answered at
 * most once per `min_answer_us`, so a flood of requests costs nothing).
 *
 * Receiver: a jitter buffer (jitter.h: seq order, one copy per seq, lost
 * packets counted after a bounded wait) in front of the decoder
 * (parke/decoder.h: a lost packet is a NULL packet; the decoder conceals by
 * holding the last parameters, so a concealed frame repeats the last
 * picture, and it never shows a frame built on state it does not have).
 * With a back channel it asks for SETUP while it has not joined and for
 * SYNC when it saw a packet missing or the decoder lost its state; without
 * one it waits for the next absolute group or repeated setup.
 *
 * Both keep statistics; the receiver reports every output frame with its
 * time, so the caller measures latency, time to first frame and recovery.
 */
#ifndef PARKE_CALL_H
#define PARKE_CALL_H

#include <stddef.h>
#include <stdint.h>

#include "jitter.h"
#include "parke/decoder.h"
#include "protect.h"
#include "stream_writer.h"

/* A packet to put on the wire (or the back channel). */
typedef int (*ParkeCallPacketFn)(void *opaque, const uint8_t *packet, size_t size);

/* ---- sender ---- */
typedef struct ParkeCallSenderSettings {
    ParkeStreamSettings stream;     /* stream writer defaults, but group_frames 5 */
    ParkeProtectSettings protect;   /* protect.h defaults */
    int64_t min_answer_us;          /* between answers of one kind, default 500000 */
    int64_t min_setup_answer_us;    /* between SETUP answers, default 1000000 */
    /* 0 (default): the stream settings as they are.  Else the frames' target
     * in bit/s, PARKE_RATE_MIN_BPS.. (frames packets only: the setup, its
     * copies and answers are not counted): the rate control (rate_control.h)
     * chooses the group (at most max_group frames), code_every, the sync
     * points and the AU step in place of stream.group_frames, code_every and
     * absolute_interval. */
    double rate_bps;
    int max_group;                  /* with rate_bps, default 10 (0.4 s at 25 fps) */
} ParkeCallSenderSettings;

typedef struct ParkeCallSenderStats {
    uint64_t frames;
    uint64_t requests;              /* valid refresh requests received */
    uint64_t sync_answers, setup_answers;
    uint64_t ignored;               /* requests inside min_answer_us of the last answer */
    uint64_t bad_back;              /* back-channel packets that are not refresh requests */
} ParkeCallSenderStats;

typedef struct ParkeCallSender ParkeCallSender;

void parke_call_sender_default_settings(ParkeCallSenderSettings *s);
/* Opens the writer (which sends the setup at once, through out). */
int parke_call_sender_open(ParkeCallSender **out, const ParkeCallSenderSettings *s,
                           const ParkeStreamInput *in, int64_t now_us, ParkeCallPacketFn fn,
                           void *opaque, char *err, size_t errlen);
void parke_call_sender_close(ParkeCallSender **cs);
/* One captured frame at now_us (flags RESYNC are added when a SYNC
 * request is pending). */
int parke_call_sender_frame(ParkeCallSender *cs, int64_t now_us, const ParkeStreamFrame *f);
/* A packet from the back channel. */
int parke_call_sender_back(ParkeCallSender *cs, int64_t now_us, const uint8_t *packet,
                           size_t size);
/* Send repetitions due by now_us; the next time one is due (INT64_MAX: none). */
int parke_call_sender_poll(ParkeCallSender *cs, int64_t now_us);
int64_t parke_call_sender_next(const ParkeCallSender *cs);
/* A new keyframe from the next frame on (stream_writer.h
 * parke_stream_writer_new_keyframe; s as there, may be NULL).  protect = 0
 * sends it once, without copies: right for a better picture of the same
 * person and model (a receiver that misses part of it keeps the keyframe it
 * has, or resyncs at the absolute group that follows), where copies would
 * only hold the frames up on a thin link; another person needs protect = 1. */
int parke_call_sender_new_keyframe(ParkeCallSender *cs, int64_t now_us, const ParkeStreamInput *in,
                                   const ParkeStreamSettings *s, int protect, char *err,
                                   size_t errlen);
/* Flush the last group and send end_of_stream; its copies and any others
 * still waiting go out on later polls (poll until next is INT64_MAX). */
int parke_call_sender_finish(ParkeCallSender *cs, int64_t now_us);
const ParkeCallSenderStats *parke_call_sender_stats(const ParkeCallSender *cs);
ParkeStreamWriter *parke_call_sender_writer(ParkeCallSender *cs);

/* ---- receiver ---- */
typedef struct ParkeCallReceiverSettings {
    /* The stream of the call (0..255), default 0; packets of other streams
     * are strangers: counted and dropped before the jitter buffer (the
     * decoder's stream_id is set to it). */
    int stream_id;
    ParkeDecoderSettings decoder;   /* decoder defaults */
    ParkeJitterSettings jitter;     /* jitter.h defaults */
    int back_channel;               /* 1 (default): send refresh requests */
    int64_t setup_wait_us;          /* not joined: a SETUP request after this long
                                     * without any packet (a thin link takes seconds
                                     * for a keyframe, so a silence is the sign, not
                                     * the time), at once after a seq gap; default
                                     * 2000000 */
    int64_t setup_retry_us;         /* then this, doubling up to 8 s; default 1000000 */
    int64_t sync_retry_us;          /* SYNC requests while lost, default 500000 */
} ParkeCallReceiverSettings;

/* One output frame: pic is valid during the callback. */
typedef int (*ParkeCallFrameFn)(void *opaque, const ParkePicture *pic, const ParkeFrameInfo *info,
                                int64_t now_us);

typedef struct ParkeCallReceiverStats {
    uint64_t packets;               /* given to parke_call_receiver_packet */
    uint64_t frames, decoded, interpolated, concealed, absent;
    int64_t first_frame_us;         /* time of the first output frame, -1 before */
    uint32_t first_frame_number;    /* its frame number */
    uint64_t sync_requests, setup_requests;
    uint64_t losses;                /* PARKE_EVENT_LOST */
    uint64_t recoveries;            /* PARKE_EVENT_RESYNCED */
    /* frames concealed from a LOST event to its RESYNCED, over recoveries */
    uint64_t recovery_frames_sum, recovery_frames_max;
    uint64_t refused;               /* packets the decoder refused (errors in data) */
    uint64_t strangers;             /* packets of another stream */
} ParkeCallReceiverStats;

typedef struct ParkeCallReceiver ParkeCallReceiver;

void parke_call_receiver_default_settings(ParkeCallReceiverSettings *s);
/* frame gets every output frame; back (may be NULL: no back channel)
 * refresh requests. */
int parke_call_receiver_open(ParkeCallReceiver **out, const ParkeCallReceiverSettings *s,
                             int64_t now_us, ParkeCallFrameFn frame, ParkeCallPacketFn back,
                             void *opaque);
void parke_call_receiver_close(ParkeCallReceiver **cr);
/* A packet from the network (any bytes: what is not a packet is counted
 * and dropped). */
int parke_call_receiver_packet(ParkeCallReceiver *cr, int64_t now_us, const uint8_t *packet,
                               size_t size);
/* Let the jitter buffer release what is due and send due refresh requests. */
int parke_call_receiver_poll(ParkeCallReceiver *cr, int64_t now_us);
/* The next time poll has something to do (INT64_MAX: nothing but packets). */
int64_t parke_call_receiver_next(const ParkeCallReceiver *cr);
/* No more input: release the jitter buffer, drain the decoder. */
int parke_call_receiver_finish(ParkeCallReceiver *cr, int64_t now_us);
const ParkeCallReceiverStats *parke_call_receiver_stats(const ParkeCallReceiver *cr);
const ParkeDecoder *parke_call_receiver_decoder(const ParkeCallReceiver *cr);
const ParkeJitterStats *parke_call_receiver_jitter(const ParkeCallReceiver *cr);

#endif
