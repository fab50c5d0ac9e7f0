/*
 * The stream writer: the coding half of the encoder, shared by the script
 * mode of parke-enc and (later) the live encoder.  It takes what analysis
 * produced — a specific model, a keyframe picture with its pose and
 * expression, then per frame a pose and AU intensities or "no face" — and
 * writes the packets of docs/bitstream.md: sequence header, specific model,
 * keyframe texture, frames groups (absolute at the start, after the face
 * returns, on request and every `absolute_interval` frames; optionally with
 * skipped frames), face_lost / face_found, end_of_stream; and a new keyframe
 * (model and texture, sequence header when it changes) whenever asked.
 *
 * It keeps its own model of the receiver — the quantised specific model, the
 * keyframe as the decoder decodes it, the frame coder, a renderer — so it
 * can report, for every frame, exactly the picture a decoder shows and the
 * decoder's state hash (parke_decoder_state_hash) and range coder state.
 *
 *   parke_stream_writer_default_settings(&s);
 *   parke_stream_writer_open(&w, &s, &input, packet_cb, opaque);
 *   for each frame: parke_stream_writer_frame(w, &frame);
 *       (another person: parke_stream_writer_new_keyframe(w, &input2, NULL, ...))
 *   parke_stream_writer_finish(w);      flushes, writes end_of_stream
 *   parke_stream_writer_close(&w);
 */
#ifndef PARKE_STREAM_WRITER_H
#define PARKE_STREAM_WRITER_H

#include <stddef.h>
#include <stdint.h>

#include "model.h"
#include "parke/common.h"
#include "pose.h"
#include "syntax.h"
#include "texture_encode.h"

/* Body knots of a KNOTS stream when the settings do not say (docs/live-encoder.md
 * "Body knots"). */
#define PARKE_STREAM_KNOTS 5

/* A finished packet; return 0 or a negative error (stops the writer). */
typedef int (*ParkePacketFn)(void *opaque, const uint8_t *packet, size_t size);

/* What the receiver shows for one frame (the reconstruction). */
typedef struct ParkeReconFrame {
    uint32_t frame_number;
    int kind;                   /* enum ParkeFrameKind of parke/decoder.h */
    const ParkePicture *pic;    /* valid during the callback */
    uint64_t state_hash;        /* = parke_decoder_state_hash() after this frame */
    uint32_t rc_state;          /* = ParkeFrameInfo.rc_state */
} ParkeReconFrame;
typedef int (*ParkeReconFn)(void *opaque, const ParkeReconFrame *f);

typedef struct ParkeStreamSettings {
    ParkeTextureSettings texture;   /* keyframe codec and size (texture_encode.h) */
    int group_frames;           /* frames per frames message, 1..64; default 10 */
    int absolute_interval;      /* an absolute group at least every N frames, 0 = only
                                 * when needed; default 50 (2 s at 25 fps) */
    int code_every;             /* code the frames whose number is a multiple of N (and
                                 * each group's first and last), skip the others; 1..64,
                                 * default 1 (code all) */
    int skip_last;              /* with code_every > 1: skip a group's first (unless
                                 * absolute) and last frames too when the pattern says so
                                 * (the decoder interpolates from the frame before the group,
                                 * or holds); default 0 */
    int repeat_setup;           /* resend header, model and keyframe every N frames for
                                 * late joiners (each followed by an absolute group);
                                 * 0 = never (default) */
    uint8_t seq_flags;          /* PARKE_SEQ_FLAG_* (prediction order, BODY, SHADE); default 0 */
    int knots;                  /* with seq_flags KNOTS: the number of body knots (2..16);
                                 * 0 = PARKE_STREAM_KNOTS */
    uint8_t stream_id;          /* default 0 */
    int focal_q16;              /* camera focal length, Q16 px, 0 = orthographic; default 0 */
    int vertex_step;            /* the specific model's residual step, Q16 mm; 0 = the
                                 * default 16384 (0.25 mm; docs/bitstream.md 9) */
    int crop_x, crop_y;         /* keyframe crop: only this rectangle of the keyframe is sent */
    int crop_w, crop_h;         /* (x, y even); crop_w = 0: the whole frame (default) */
    ParkeReconFn recon;         /* default NULL: no reconstruction (cheaper) */
    void *recon_opaque;
} ParkeStreamSettings;

/* The sequence: what analysis found in the keyframe. */
typedef struct ParkeStreamInput {
    const ParkeModel *generic;  /* both ends hold it (model name and version) */
    const ParkeModel *specific; /* the fitted one, same mesh */
    const ParkePicture *keyframe;   /* the whole frame */
    ParkePose key_pose;
    const int32_t *key_au;      /* Q12, indexed by model unit, parke_model_num_aus entries */
    int rate_num, rate_den;
} ParkeStreamInput;

/* One input frame. */
enum {
    PARKE_STREAM_FACE_ABSENT = 1,   /* no face in this frame: pose/au unused */
    PARKE_STREAM_RESYNC = 2,        /* start an absolute group here */
    PARKE_STREAM_SKIP = 4,          /* do not code this frame (the decoder interpolates) */
};
typedef struct ParkeStreamFrame {
    ParkePose pose;
    const int32_t *au;          /* Q12 by model unit, as key_au */
    unsigned flags;             /* PARKE_STREAM_* */
    int lost_reason;            /* with FACE_ABSENT: enum ParkeFaceLostReason */
    int32_t body[PARKE_BODY_PARAMS]; /* with seq_flags BODY: the body motion (docs/renderer.md
                                 * §8.5): Q16 px, Q16 px, scale - 1 in Q16; with NECK
                                 * too: 3, 4 the neck base's offset, Q16 px */
    int32_t shade[4];           /* with seq_flags SHADE: the head's shading (docs/renderer.md
                                 * §8.6, parke_renderer_set_shade's units) */
    int32_t knot[PARKE_KNOT_PARAMS]; /* with seq_flags KNOTS: the body knots' offsets, Q16 px
                                 * (2 j, 2 j + 1: knot j's x, y; docs/renderer.md §8.5) */
} ParkeStreamFrame;

typedef struct ParkeStreamStats {
    uint64_t frames;            /* frames submitted */
    uint64_t coded, skipped, absent;
    uint64_t groups, absolute_groups;
    uint64_t frames_payload_bytes;  /* frames messages' payloads */
    uint64_t frames_packet_bytes;   /* their packets, header and CRC included */
    uint64_t setup_bytes;       /* sequence header + specific model + keyframe packets, of
                                 * every keyframe (repetitions are other_bytes) */
    uint64_t texture_bytes;     /* the coded keyframe pictures alone */
    uint64_t patch_bytes;       /* the coded texture patch pictures alone (their packets are
                                 * counted in setup_bytes) */
    uint64_t keyframes;         /* keyframes sent: 1 at open, +1 per new_keyframe */
    uint64_t other_bytes;       /* face_lost, face_found, end_of_stream packets */
    uint64_t packets;
} ParkeStreamStats;

typedef struct ParkeStreamWriter ParkeStreamWriter;

void parke_stream_writer_default_settings(ParkeStreamSettings *s);
/* Writes the sequence header, specific model and keyframe texture at once.
 * err receives a one-line reason on failure. */
int parke_stream_writer_open(ParkeStreamWriter **out, const ParkeStreamSettings *s,
                             const ParkeStreamInput *in, ParkePacketFn packet, void *opaque,
                             char *err, size_t errlen);
int parke_stream_writer_frame(ParkeStreamWriter *w, const ParkeStreamFrame *f);
/* Code the last frame given after all, when it was given with
 * PARKE_STREAM_SKIP and its group is not flushed yet: the caller learnt from
 * the next frame that interpolating it would be wrong (live_encode.c: an
 * eyelid that jumps).  Returns 1 when it changed that, 0 when not. */
int parke_stream_writer_unskip_last(ParkeStreamWriter *w);
/*
 * Replace the keyframe from the next frame on (another person, a scene
 * change, a better picture; docs/bitstream.md 2): flushes the group, ends a
 * face absence (face_found), sends a new sequence header when the one made
 * from `in` and the settings differs from the one in force (its scale step
 * follows the keyframe's scale; a new crop), then the specific model and the
 * keyframe texture; the next group is absolute.  s: NULL keeps the texture,
 * crop and vertex step settings, else its texture, crop_* and vertex_step
 * fields replace them (the other fields are ignored).  The frame size and
 * rate cannot change.  Later repeat_setup calls repeat this setup.  err
 * receives a one-line reason.
 */
int parke_stream_writer_new_keyframe(ParkeStreamWriter *w, const ParkeStreamInput *in,
                                     const ParkeStreamSettings *s, char *err, size_t errlen);
/* Resend the setup in force — sequence header (byte-identical), specific
 * model and keyframe texture — now, for receivers that join late; the next
 * group is absolute. */
int parke_stream_writer_repeat_setup(ParkeStreamWriter *w);
/*
 * A second texture (docs/bitstream.md 5.10): code rectangle rect (x, y even,
 * w, h >= 16, inside the frame) of pic (a whole frame) with ts, taken at pose
 * and au (Q12 by model unit), and send it before the next frame (the group is
 * flushed first); the writer's renderer uses it from there as a decoder
 * does.  It replaces an earlier patch, is repeated by repeat_setup and
 * dropped by new_keyframe.  Its packets count as setup_bytes.  err receives
 * a one-line reason.
 */
int parke_stream_writer_send_patch(ParkeStreamWriter *w, const ParkePicture *pic,
                                   const int rect[4], const ParkePose *pose,
                                   const int32_t *au_model, const ParkeTextureSettings *ts,
                                   char *err, size_t errlen);
/* Send a message of any type as it is (tests and conformance streams:
 * reserved types that a decoder must skip); flushes the group first. */
int parke_stream_writer_send_raw(ParkeStreamWriter *w, uint8_t type, const uint8_t *msg,
                                 size_t size);
/* Flush the last group and write end_of_stream. */
int parke_stream_writer_finish(ParkeStreamWriter *w);
void parke_stream_writer_close(ParkeStreamWriter **w);
const ParkeStreamStats *parke_stream_writer_stats(const ParkeStreamWriter *w);
const ParkeSequenceHeader *parke_stream_writer_header(const ParkeStreamWriter *w);

#endif
