/*
 * The video mode of the encoder: live analysis (live.h) feeding the stream
 * writer (stream_writer.h).  The writer is opened at the first keyframe.
 * Every input frame is a frame of the stream: the frames before the first
 * face are held back (as a count) and then coded as the keyframe at its own
 * pose followed by face_lost frames that hold it; later frames without a
 * face go out as FACE_ABSENT (the writer sends face_lost / face_found).  A
 * new keyframe of the analysis (another person after a face loss, a scene
 * change; live.h) is sent mid-stream by parke_stream_writer_new_keyframe.
 */
#ifndef PARKE_LIVE_ENCODE_H
#define PARKE_LIVE_ENCODE_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "live.h"
#include "rate_control.h"
#include "stream_writer.h"

typedef struct ParkeLiveEncoder ParkeLiveEncoder;

#define PARKE_LIVE_MAX_KEYS_LISTED 16

typedef struct ParkeLiveEncodeStats {
    int64_t frames;             /* input frames */
    int64_t before_face;        /* frames before the first face (coded as above) */
    int64_t faces, absent;      /* coded with a face / as absent */
    int64_t refined;
    int64_t renders;            /* renderer calls of the refinement */
    int64_t key_index;          /* input frame of the first keyframe, -1 none */
    ParkeKeyframeScore key_score;
    int64_t keyframes;          /* keyframes sent, the first included */
    int64_t key_list[PARKE_LIVE_MAX_KEYS_LISTED];   /* input frame of each (the first ones) */
    int key_reason[PARKE_LIVE_MAX_KEYS_LISTED];     /* PARKE_LIVE_KEY_* */
    double analysis_s;          /* tracking + fit + refinement + body motion */
    int64_t patches;            /* texture patches sent */
    int64_t patch_index;        /* input frame of the last one */
} ParkeLiveEncodeStats;

#define PARKE_LIVE_PATCH_BYTES 500   /* default size of the mouth's texture patch */
/* The specific model's residual step (Q16 mm) for fitted models: 1 mm, and
 * 2 mm when the rate is out of reach (docs/live-encoder.md "The model's
 * precision"); the sequence header's own default is 0.25 mm. */
#define PARKE_LIVE_VERTEX_STEP (1 << 16)
#define PARKE_LIVE_VERTEX_STEP_LEAST (2 << 16)

/* Open the input and the analysis (ls may be NULL for the defaults). */
int parke_live_encoder_open(ParkeLiveEncoder **out, const char *input, const char *rate,
                            const ParkeLiveSettings *ls, char *err, size_t errlen);
const ParkeMediaInfo *parke_live_encoder_info(const ParkeLiveEncoder *e);
/*
 * Analyse and code the whole input, then finish the stream.  Packets go to
 * packet(opaque, ...).  PARKE_ERR_NOFACE when no frame had a face (nothing
 * was written).  err receives a one-line reason on failure.
 */
int parke_live_encoder_run(ParkeLiveEncoder *e, const ParkeStreamSettings *ss,
                           ParkePacketFn packet, void *opaque, char *err, size_t errlen);
/*
 * Which AU groups are sent: a comma list of mouth (AU10-AU27), brows
 * (AU1, AU2, AU4), eyes (AU5, AU45L/R), all, none.  The units of the other
 * groups are sent as 0 (the decoder shows them at rest); *mask gets one bit
 * per model unit.  PARKE_ERR(EINVAL) for an unknown group (reason in err).
 */
int parke_live_au_groups(const ParkeModel *m, const char *groups, uint64_t *mask, char *err,
                         size_t errlen);
/* Before run: the mouth's texture patch (live_patch.h) of about `bytes`
 * bytes, 0 = none; default PARKE_LIVE_PATCH_BYTES. */
void parke_live_encoder_set_patch(ParkeLiveEncoder *e, int bytes);
/* Before run: send only the units in mask (default: all). */
void parke_live_encoder_set_aus(ParkeLiveEncoder *e, uint64_t mask);
/*
 * Before run: let rc (owned by the caller, alive until run returns) choose
 * per frame skip and resync and the AU step; the stream settings given to
 * run should then have group_frames = parke_rate_control_group(rc),
 * code_every 1 and absolute_interval 0.  NULL: no rate control.
 */
void parke_live_encoder_set_rate(ParkeLiveEncoder *e, ParkeRateControl *rc);
/* Before run: run ends the stream as at the end of the input once *flag
 * is non-zero (a camera: set from a signal handler). */
void parke_live_encoder_set_stop(ParkeLiveEncoder *e, const volatile sig_atomic_t *flag);
/* The writer after run (NULL when nothing was coded). */
const ParkeStreamWriter *parke_live_encoder_writer(const ParkeLiveEncoder *e);
const ParkeLiveEncodeStats *parke_live_encoder_stats(const ParkeLiveEncoder *e);
void parke_live_encoder_close(ParkeLiveEncoder **e);

#endif
