/*
 * Comparison codecs for rate-distortion experiments (parke-rd, bench-rd):
 * a sequence of pictures coded by a libavcodec encoder at a target bitrate,
 * decoded back, each decoded frame handed to a callback beside its source
 * frame, so that the caller measures quality without storing the clip.
 *
 * Real-time settings (the default) are what a call would use today: one
 * pass, no look-ahead, constant bitrate, one keyframe at the start, one thread:
 *   av1  libaom-av1  usage=realtime, cpu-used=8, lag-in-frames=0, CBR
 *   vp9  libvpx-vp9  deadline=realtime, cpu-used=8, lag-in-frames=0, CBR
 *   x264 libx264     preset=veryfast, tune=zerolatency, VBV maxrate=bitrate,
 *                    bufsize = one second
 * "best" settings: two passes, good quality (libaom usage=good cpu-used=2,
 * libvpx deadline=good cpu-used=1, x264 preset=veryslow), average bitrate.
 * x264's second pass refuses a target under its estimate of the lowest rate
 * the first pass allows; it is then opened at the lowest rate it takes (in
 * steps of 1/8), which the result reports.
 *
 * Bitrate counts all bytes the encoder produced (every packet, headers and
 * the first keyframe included, plus extradata when there is any) over the
 * clip's duration (frames / frame rate).
 */
#ifndef PARKE_COMPARE_CODEC_H
#define PARKE_COMPARE_CODEC_H

#include <stddef.h>
#include <stdint.h>

#include "parke/common.h"

/* A target counts as reached when the actual rate is at most this times it. */
#define PARKE_COMPARE_RATE_TOLERANCE 1.15

/*
 * Where the source frames come from.  read() gives the next frame (owned by
 * the source, valid until the next call) and returns 0, PARKE_ERR_EOF or a
 * negative error; rewind() starts again from the first frame (two-pass runs
 * need it; NULL makes "best" fail with PARKE_ERR_UNSUPPORTED).
 */
typedef struct ParkeCompareSource {
    void *opaque;
    int (*read)(void *opaque, const ParkePicture **pic);
    int (*rewind)(void *opaque);
} ParkeCompareSource;

/*
 * Called once per source frame, in order, with the picture a receiver shows
 * for it: the decoded frame, or the previous decoded frame when the encoder
 * dropped this one (dec NULL only when nothing was decoded yet).  A negative
 * return stops the run with that error.
 */
typedef int (*ParkeCompareFrameCallback)(void *opaque, int64_t index, const ParkePicture *src,
                                         const ParkePicture *dec);

typedef struct ParkeCompareSettings {
    const char *codec;      /* "av1", "vp9", "x264" (or a libavcodec encoder name of
                               one of them: "libaom-av1", "libvpx-vp9", "libx264") */
    int64_t bitrate;        /* target in bits per second, 100 .. 100000000 */
    int rate_num, rate_den; /* frame rate; default 25/1 */
    int best;               /* 0 (default): real-time one pass; 1: best two-pass */
    int64_t max_frames;     /* stop after this many frames; default 0 = all */
    const char *tmp_dir;    /* x264's two-pass statistics file goes here; default "/tmp" */
} ParkeCompareSettings;

typedef struct ParkeCompareResult {
    char encoder[32], decoder[32]; /* the libavcodec names used */
    int64_t frames;           /* source frames coded */
    int64_t decoded;          /* frames the decoder returned (< frames when dropped) */
    uint64_t bytes;           /* all bytes produced */
    double actual_bitrate;    /* bytes * 8 / duration, bits/s */
    int64_t opened_bitrate;   /* the rate the encoder was opened at: the target, or above it
                                 when x264's second pass refuses the target as too low */
    int reached;              /* actual_bitrate <= tolerance * target */
    double enc_fps, dec_fps;  /* frames per second of CPU time (this thread; one thread) */
} ParkeCompareResult;

void parke_compare_default_settings(ParkeCompareSettings *s);

/*
 * Whether this FFmpeg has the encoder for `codec` and a decoder for its
 * format: 0, PARKE_ERR(EINVAL) for a name that is none of the three, or
 * PARKE_ERR_UNSUPPORTED (the reason in err).
 */
int parke_compare_available(const char *codec, char *err, size_t errlen);

/*
 * Code every frame of src at s->bitrate, decode, and call cb per frame.
 * Returns 0 or a negative error (the reason in err); res is filled on success.
 */
int parke_compare_run(const ParkeCompareSettings *s, const ParkeCompareSource *src,
                      ParkeCompareFrameCallback cb, void *opaque, ParkeCompareResult *res,
                      char *err, size_t errlen);

#endif
