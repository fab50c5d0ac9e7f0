/*
 * Messages of the parke bitstream: one struct per message, a validator per
 * header struct used by both its writer and its parser (so the encoder cannot
 * emit what a decoder rejects), and write/parse functions.  Field names are
 * the syntax element names of docs/bitstream.md, section 5, which is the
 * normative description; the limits below are the decoder limits of 7.
 *
 * Writers return the number of bytes the message took (after byte alignment)
 * or a negative error; parsers return 0 or a negative error:
 *   PARKE_ERR(EINVAL)      a NULL argument or a struct the validator refuses
 *                          on the writing side (programmer error),
 *   PARKE_ERR_DATA         malformed data (truncated, inconsistent),
 *   PARKE_ERR_LIMIT        a field past a decoder limit,
 *   PARKE_ERR_UNSUPPORTED  a reserved value (codec id, flag) this version
 *                          does not know,
 *   PARKE_ERR(ENOBUFS)     the writer's budget is too small.
 * Validators return 0, PARKE_ERR_LIMIT, PARKE_ERR_DATA or
 * PARKE_ERR_UNSUPPORTED.
 */
#ifndef PARKE_SYNTAX_H
#define PARKE_SYNTAX_H

#include <stddef.h>
#include <stdint.h>

#include "bits.h"
#include "model.h"
#include "pose.h"
#include "rangecoder.h"

/* ---- decoder limits (docs/bitstream.md, 7) ---- */
#define PARKE_MIN_FRAME_SIZE 16
#define PARKE_MAX_FRAME_SIZE 4096
#define PARKE_MAX_FRAME_RATE 240            /* frames per second */
#define PARKE_MAX_FOCAL ((uint32_t)INT32_MAX) /* Q16 pixels (32767.99 px) */
#define PARKE_MODEL_NAME_MAX 31
#define PARKE_MAX_AUS PARKE_MAX_UNITS       /* 64 */
#define PARKE_MAX_ANGLE_STEP 1024           /* Q16 turns (5.6 degrees) */
#define PARKE_MAX_POS_STEP (1 << 20)        /* Q16 pixels (16 px) */
#define PARKE_MAX_SCALE_STEP (1 << 16)      /* Q16 px/mm (1 px/mm) */
#define PARKE_MAX_AU_STEP 1024              /* Q12 (0.25) */
#define PARKE_MAX_VERTEX_STEP (1 << 20)     /* Q16 mm (16 mm) */
#define PARKE_MAX_ANGLE 16384               /* |yaw|, |pitch|, |roll| in Q16 turns */
#define PARKE_MAX_POS (1 << 29)             /* |tx|, |ty| in Q16 pixels (8192 px) */
#define PARKE_MAX_SCALE (1 << 24)           /* scale in Q16 px/mm, > 0 */
#define PARKE_MAX_AU_VALUE 8192             /* |intensity| in Q12 (2.0) */
#define PARKE_MAX_VERTEX_OFFSET (1 << 24)   /* |residual| in Q16 mm (256 mm) */
#define PARKE_MAX_GROUP_FRAMES 64
#define PARKE_MAX_TEXTURE_BYTES (1u << 20)
#define PARKE_MAX_PATCH_BYTES (1u << 16)    /* texture_patch picture */

/* Pose components in the order they are coded. */
enum ParkePoseComponent {
    PARKE_POSE_YAW = 0,
    PARKE_POSE_PITCH,
    PARKE_POSE_ROLL,
    PARKE_POSE_TX,
    PARKE_POSE_TY,
    PARKE_POSE_SCALE,
    PARKE_POSE_COMPONENTS
};
/* Body motion (docs/renderer.md §8.5), coded after the AUs with BODY set:
 * translation x, y (Q16 pixels) and scale minus 1 (Q16). */
#define PARKE_BODY_COMPONENTS 3
#define PARKE_MAX_BODY_POS (1 << 22)        /* |body x|, |body y| in Q16 pixels (64 px) */
#define PARKE_MAX_BODY_SCALE (1 << 14)      /* |body scale - 1| in Q16 (0.25) */
#define PARKE_MAX_BODY_POS_STEP (1 << 20)   /* Q16 pixels (16 px) */
#define PARKE_MAX_BODY_SCALE_STEP 4096      /* Q16 (1/16) */
/* With NECK (only with BODY) two more after them: the offset x, y of the
 * head's neck base (Q16 pixels, the ranges of body x, y). */
#define PARKE_NECK_COMPONENTS 2
#define PARKE_BODY_PARAMS (PARKE_BODY_COMPONENTS + PARKE_NECK_COMPONENTS)
/* The head's shading (docs/renderer.md §8.6), coded last with SHADE set:
 * gain - 1 (Q16), its x and y slopes (Q16 per pixel), the offset (Q4 luma);
 * the ranges are the renderer's PARKE_SHADE_MAX_* (common/render.h). */
#define PARKE_SHADE_PARAMS 4
/* With KNOTS (only with BODY), after them: knot_count body knots' offsets
 * (docs/renderer.md §8.5), x then y of each (Q16 pixels, the ranges of body
 * x, y); 2 .. PARKE_MAX_BODY_KNOTS knots. */
#define PARKE_MAX_BODY_KNOTS 16
#define PARKE_KNOT_PARAMS (2 * PARKE_MAX_BODY_KNOTS)
#define PARKE_MAX_PARAMS (PARKE_POSE_COMPONENTS + PARKE_MAX_AUS + PARKE_BODY_PARAMS + \
                          PARKE_SHADE_PARAMS + PARKE_KNOT_PARAMS)

/* sequence_header flags */
#define PARKE_SEQ_FLAG_PRED2_POSE 0x01   /* second-order prediction of pose (and body) */
#define PARKE_SEQ_FLAG_PRED2_AU 0x02     /* second-order prediction of AUs */
#define PARKE_SEQ_FLAG_BODY 0x04         /* frames carry a body motion; body_step follows */
#define PARKE_SEQ_FLAG_NECK 0x08         /* with BODY: and a neck-base offset; neck_step follows */
#define PARKE_SEQ_FLAG_SHADE 0x10        /* frames carry the head's shading; shade_step follows */
#define PARKE_SEQ_FLAG_KNOTS 0x20        /* with BODY: body knots; knot_count, knot_step follow */
#define PARKE_SEQ_FLAGS_KNOWN 0x3F

typedef struct ParkeSequenceHeader {
    uint16_t frame_width, frame_height;         /* 16..4096 */
    uint16_t frame_rate_num, frame_rate_den;    /* 1 <= num/den <= 240 */
    uint32_t focal_length;                      /* Q16 pixels, 0 = orthographic */
    char model_name[PARKE_MODEL_NAME_MAX + 1];  /* 1..31 printable ASCII bytes */
    uint32_t model_version;
    uint8_t num_aus;                            /* 0..64 */
    uint8_t au_unit[PARKE_MAX_AUS];             /* model unit index of each coded AU, distinct */
    uint32_t pose_step[PARKE_POSE_COMPONENTS];  /* quantiser steps (units of ParkePose) */
    uint16_t au_step;                           /* Q12 */
    uint32_t vertex_step;                       /* Q16 mm, specific-model residuals */
    uint16_t crop_x, crop_y, crop_w, crop_h;    /* keyframe crop inside the frame */
    uint8_t flags;                              /* PARKE_SEQ_FLAG_* */
    uint32_t body_step[PARKE_BODY_PARAMS];      /* with BODY: Q16 px, Q16 px, Q16; with NECK
                                                 * 3, 4 the neck_step x, y (Q16 px) */
    uint32_t shade_step[PARKE_SHADE_PARAMS];    /* with SHADE: of ParkeQuantParams.shade */
    uint8_t knot_count;                         /* with KNOTS: 2..PARKE_MAX_BODY_KNOTS */
    uint32_t knot_step;                         /* with KNOTS: Q16 px, of ParkeQuantParams.knot */
} ParkeSequenceHeader;

/* Quantised parameters of one frame: pose[] and au[] are integers q; the
 * decoder's values are q * step (parke_dequantise()). */
typedef struct ParkeQuantParams {
    int32_t pose[PARKE_POSE_COMPONENTS];
    int32_t au[PARKE_MAX_AUS];
    int32_t body[PARKE_BODY_PARAMS];            /* 0-2 coded only with BODY, 3-4 (the neck
                                                 * offset) only with NECK; else 0 */
    int32_t shade[PARKE_SHADE_PARAMS];          /* coded only with SHADE; else 0 */
    int32_t knot[PARKE_KNOT_PARAMS];            /* 2 j, 2 j + 1: knot j's x, y, coded only
                                                 * with KNOTS (j < knot_count); else 0 */
} ParkeQuantParams;

/* Large (about 48 KiB): allocate it rather than putting it on the stack. */
typedef struct ParkeMsgSpecificModel {
    uint32_t num_vertices;                      /* = the generic model's count */
    ParkeQuantParams keyframe;                  /* keyframe pose and AU intensities */
    ParkeVec3i residual[PARKE_MAX_VERTICES];    /* in units of vertex_step */
} ParkeMsgSpecificModel;

enum ParkeTextureCodec {
    PARKE_TEXTURE_AV1 = 0,      /* AV1 low-overhead OBU stream, one frame */
    PARKE_TEXTURE_PNG = 1,      /* lossless */
};

typedef struct ParkeMsgKeyframeTexture {
    uint8_t codec_id;           /* enum ParkeTextureCodec */
    uint16_t width, height;     /* = crop_w, crop_h of the sequence header */
    const uint8_t *data;        /* coded picture; parse points into the input */
    size_t size;                /* 1..PARKE_MAX_TEXTURE_BYTES */
} ParkeMsgKeyframeTexture;

/* texture_patch (5.10): a second texture, taken at other parameters. */
typedef struct ParkeMsgTexturePatch {
    ParkeQuantParams params;    /* pose and AUs of the frame the patch was taken at */
    uint16_t patch_x, patch_y;  /* even; the rectangle lies inside the frame */
    uint16_t patch_w, patch_h;  /* 16..4096 */
    uint8_t codec_id;           /* enum ParkeTextureCodec */
    uint8_t patch_flags;        /* reserved, 0 (else unsupported) */
    const uint8_t *data;        /* coded picture; parse points into the input */
    size_t size;                /* 1..PARKE_MAX_PATCH_BYTES */
} ParkeMsgTexturePatch;

enum ParkeFrameType {
    PARKE_FRAME_CODED = 0,      /* absolute or predicted (by position in the group) */
    PARKE_FRAME_SKIPPED = 1,    /* not coded: interpolated by the decoder */
};

typedef struct ParkeMsgFrames {
    uint8_t absolute;           /* 1: frame 0 is absolute (a sync point) */
    uint8_t count;              /* 1..64 frames, at timestamps t0 .. t0+count-1 */
    uint8_t skipped[PARKE_MAX_GROUP_FRAMES];
    ParkeQuantParams frame[PARKE_MAX_GROUP_FRAMES];
} ParkeMsgFrames;

enum ParkeFaceLostReason {
    PARKE_FACE_LOST_UNKNOWN = 0,
    PARKE_FACE_LOST_NO_FACE = 1,
    PARKE_FACE_LOST_OCCLUDED = 2,
    PARKE_FACE_LOST_MANY_FACES = 3,
};

typedef struct ParkeMsgFaceLost {
    uint8_t reason;             /* enum ParkeFaceLostReason; others read as UNKNOWN */
} ParkeMsgFaceLost;

/* ---- sequence header ---- */
int parke_sequence_header_check(const ParkeSequenceHeader *sh);
/* Defaults: the suggested quantiser steps (0.25 degree, 0.25 px, 0.2 % of
 * `scale`, 1/32 AU, 1/4 mm vertices), the whole frame as crop. */
void parke_sequence_header_default(ParkeSequenceHeader *sh, int width, int height,
                                   int32_t scale);
int parke_msg_sequence_header_write(ParkeBitWriter *bw, const ParkeSequenceHeader *sh);
int parke_msg_sequence_header_parse(ParkeBitReader *br, ParkeSequenceHeader *sh);
/* The decoder's check of a header against the generic model it holds: the
 * same name and version (else PARKE_ERR_UNSUPPORTED), every au_unit an AU of
 * the model (else PARKE_ERR_DATA). */
int parke_sequence_header_check_model(const ParkeSequenceHeader *sh, const ParkeModel *m);

/* ---- quantised parameters ---- */
/* Valid range [*lo, *hi] of the quantised value of parameter i (pose
 * components, then AUs) under the header's steps. */
void parke_param_range(const ParkeSequenceHeader *sh, int i, int32_t *lo, int32_t *hi);
/* Coded parameters per frame: 6 + num_aus (+ 3 with BODY, + 2 with NECK, + 4 with
 * SHADE, + 2 knot_count with KNOTS); i-th of q. */
int parke_num_params(const ParkeSequenceHeader *sh);
/* Of them after the AUs: 0, 3 (BODY) or 5 (BODY and NECK). */
int parke_num_body_params(const ParkeSequenceHeader *sh);
int32_t *parke_param_ptr(const ParkeSequenceHeader *sh, ParkeQuantParams *q, int i);
/* Body motion of q (0 without BODY): Q16 px, Q16 px, Q16, then the neck
 * offset (0 without NECK): Q16 px, Q16 px (renderer units). */
void parke_dequantise_body(const ParkeSequenceHeader *sh, const ParkeQuantParams *q,
                           int32_t body[PARKE_BODY_PARAMS]);
void parke_quantise_body(const ParkeSequenceHeader *sh, const int32_t body[PARKE_BODY_PARAMS],
                         ParkeQuantParams *q);
/* The head's shading of q (0 without SHADE), renderer units (common/render.h). */
void parke_dequantise_shade(const ParkeSequenceHeader *sh, const ParkeQuantParams *q,
                            int32_t shade[PARKE_SHADE_PARAMS]);
void parke_quantise_shade(const ParkeSequenceHeader *sh, const int32_t shade[PARKE_SHADE_PARAMS],
                          ParkeQuantParams *q);
/* The body knots' offsets of q, Q16 pixels (2 j, 2 j + 1: knot j's x, y);
 * returns the number of knots (0 without KNOTS, then knot[] is all 0). */
int parke_dequantise_knots(const ParkeSequenceHeader *sh, const ParkeQuantParams *q,
                           int32_t knot[PARKE_KNOT_PARAMS]);
void parke_quantise_knots(const ParkeSequenceHeader *sh, const int32_t knot[PARKE_KNOT_PARAMS],
                          ParkeQuantParams *q);
/* PARKE_ERR_LIMIT when a value is out of its range. */
int parke_quant_params_check(const ParkeSequenceHeader *sh, const ParkeQuantParams *q);
/* Dequantise: pose in ParkePose units, AUs in Q12 (au[i] for coded AU i). */
void parke_dequantise(const ParkeSequenceHeader *sh, const ParkeQuantParams *q,
                      ParkePose *pose, int32_t *au);
/* Quantise (encoder side, informative): round to nearest, halves up,
 * clamped to the valid ranges. */
void parke_quantise(const ParkeSequenceHeader *sh, const ParkePose *pose,
                    const int32_t *au, ParkeQuantParams *q);
/* Skipped frame k of n between coded frames a (k = 0) and b (k = n):
 * out = a + round_div((b - a) * k, n), 0 < k < n (docs/bitstream.md, 5.6). */
void parke_interpolate(const ParkeSequenceHeader *sh, const ParkeQuantParams *a,
                       const ParkeQuantParams *b, int k, int n, ParkeQuantParams *out);

/* ---- specific model ---- */
/* generic_vertices: the vertex count of the generic model both ends hold. */
int parke_msg_specific_model_check(const ParkeMsgSpecificModel *m, const ParkeSequenceHeader *sh,
                                   uint32_t generic_vertices);
int parke_msg_specific_model_write(ParkeBitWriter *bw, const ParkeMsgSpecificModel *m,
                                   const ParkeSequenceHeader *sh, uint32_t generic_vertices);
int parke_msg_specific_model_parse(ParkeBitReader *br, ParkeMsgSpecificModel *m,
                                   const ParkeSequenceHeader *sh, uint32_t generic_vertices);

/* ---- keyframe texture ---- */
int parke_msg_keyframe_texture_check(const ParkeMsgKeyframeTexture *m,
                                     const ParkeSequenceHeader *sh);
int parke_msg_keyframe_texture_write(ParkeBitWriter *bw, const ParkeMsgKeyframeTexture *m,
                                     const ParkeSequenceHeader *sh);
/* m->data points into the reader's buffer. */
int parke_msg_keyframe_texture_parse(ParkeBitReader *br, ParkeMsgKeyframeTexture *m,
                                     const ParkeSequenceHeader *sh);

/* ---- texture patch ---- */
int parke_msg_texture_patch_check(const ParkeMsgTexturePatch *m, const ParkeSequenceHeader *sh);
int parke_msg_texture_patch_write(ParkeBitWriter *bw, const ParkeMsgTexturePatch *m,
                                  const ParkeSequenceHeader *sh);
/* m->data points into the reader's buffer. */
int parke_msg_texture_patch_parse(ParkeBitReader *br, ParkeMsgTexturePatch *m,
                                  const ParkeSequenceHeader *sh);

/* ---- frame parameters ---- */
/*
 * Prediction and context state of the frame-parameter coding, kept
 * identically by encoder and decoder.  It is reset by every absolute group
 * and lost (synced = 0) on a gap in the timestamps, a parse error or
 * parke_frame_coder_desync(); while unsynced only an absolute group decodes.
 */
typedef struct ParkeFrameCoder {
    ParkeSequenceHeader sh;
    ParkeQuantParams key;               /* keyframe parameters: the absolute predictor */
    int nparams;                        /* parke_num_params() */
    int synced;
    uint32_t next_timestamp;            /* expected timestamp of the next group */
    int ncoded;                         /* coded frames since the reset, saturating at 2 */
    int32_t prev[PARKE_MAX_PARAMS];     /* last coded frame */
    int32_t prev2[PARKE_MAX_PARAMS];    /* the one before */
    int32_t last_res[PARKE_MAX_PARAMS]; /* last residual, selects contexts */
    int32_t lo[PARKE_MAX_PARAMS], hi[PARKE_MAX_PARAMS];
    ParkeSintCtx ctx[PARKE_MAX_PARAMS];
    ParkeRcProb skip_ctx[2];
    int last_skipped;
} ParkeFrameCoder;

/* Start a coder for a sequence (both validated by the caller's parse or by
 * the check functions); returns PARKE_ERR(EINVAL) for an invalid header or
 * keyframe parameters. */
int parke_frame_coder_init(ParkeFrameCoder *fc, const ParkeSequenceHeader *sh,
                           const ParkeQuantParams *keyframe);
/* A packet went missing: predicted groups are refused until an absolute one. */
void parke_frame_coder_desync(ParkeFrameCoder *fc);

int parke_msg_frames_check(const ParkeMsgFrames *m, const ParkeSequenceHeader *sh);
/*
 * Code a group of frames starting at frame `timestamp` (the packet's).  A
 * predicted group (absolute == 0) must follow the previous group without a
 * gap.  When `states` is not NULL, states[i] receives the range coder state
 * after frame i (the value a decoder reports for the same frame).
 */
int parke_msg_frames_write(ParkeBitWriter *bw, ParkeFrameCoder *fc, uint32_t timestamp,
                           const ParkeMsgFrames *m, uint32_t *states);
/* PARKE_ERR(EAGAIN): a predicted group while unsynchronised or after a gap
 * (conceal until the next absolute group); other errors desync the coder.
 * On success skipped frames hold their reconstructed values
 * (parke_msg_frames_fill_skipped), so every frame of m is ready to render. */
int parke_msg_frames_parse(ParkeBitReader *br, ParkeFrameCoder *fc, uint32_t timestamp,
                           ParkeMsgFrames *m, uint32_t *states);
/*
 * Reconstruct the skipped frames of a group (docs/bitstream.md, 5.6): a run
 * of skipped frames between two coded frames of the group is interpolated
 * with parke_interpolate(); a run with no coded frame after it in the group
 * holds the last coded value.  `before` is the last coded frame before the
 * group (used by a predicted group that starts with skipped frames).
 * The encoder calls it to know what the decoder shows.
 */
void parke_msg_frames_fill_skipped(const ParkeSequenceHeader *sh, const ParkeQuantParams *before,
                                   ParkeMsgFrames *m);
/* Stateless inspection of a frames payload (for jitter buffers): whether
 * the group is absolute (a sync point) and how many frames it covers.
 * PARKE_ERR_DATA for an empty payload, PARKE_ERR_UNSUPPORTED when the
 * reserved bit is set. */
int parke_msg_frames_peek(const uint8_t *payload, size_t len, int *absolute, int *count);
/* The last coded frame's values held by the coder. */
void parke_frame_coder_last(const ParkeFrameCoder *fc, ParkeQuantParams *q);

/* ---- small messages ---- */
int parke_msg_face_lost_write(ParkeBitWriter *bw, const ParkeMsgFaceLost *m);
int parke_msg_face_lost_parse(ParkeBitReader *br, ParkeMsgFaceLost *m);
/* face_found and end_of_stream have empty payloads (no functions needed). */

/* ---- back channel (5.9) ---- */
enum {
    PARKE_REFRESH_SYNC = 1,     /* send an absolute group */
    PARKE_REFRESH_SETUP = 2,    /* send sequence header, specific model, keyframe texture */
};
typedef struct ParkeMsgRefreshRequest {
    uint8_t need;               /* PARKE_REFRESH_* bits, at least one; others reserved (0) */
    uint32_t last_frame;        /* last frame the receiver decoded, 0xFFFFFFFF for none */
} ParkeMsgRefreshRequest;
int parke_msg_refresh_request_write(ParkeBitWriter *bw, const ParkeMsgRefreshRequest *m);
/* Reserved need bits are ignored; need == 0 after that is PARKE_ERR_DATA. */
int parke_msg_refresh_request_parse(ParkeBitReader *br, ParkeMsgRefreshRequest *m);

#endif
