/*
 * Rate control of the video mode: from a target in bits per second to the
 * stream writer's knobs.  Open loop: a table of levels measured on the GRID
 * clips and fgnet_franck (bits per frame of the frames packets, headers and
 * CRC included, at 25 fps), the dearest level that fits the target.  Closed
 * loop: after every second of flushed frames the measured rate of that second
 * is compared with the target and the controller moves one level down (more
 * than 15 % over) or up (more than 15 % under, when the level above is
 * predicted to fit).
 *
 * A level has the group size (frames per frames packet; fixed when the
 * writer opens, so only the open loop chooses it), code_every (frames
 * between coded frames; the decoder interpolates the rest), the absolute
 * (resync) interval and the AU quantiser step.  The writer's header step
 * stays 1/32; a coarser step is applied to the parameters before the writer
 * sees them (parke_rate_control_au), so the AU residuals are more often 0.
 *
 * The target counts every byte of the stream: the setup (container header,
 * sequence header, specific model, keyframe texture) is repaid out of the
 * parameters' share.  With the run's duration T known (a file) the
 * parameters get B - 8 * setup / T for the whole run; live (T unknown) they
 * get B - 8 * setup / horizon for the first `horizon` seconds and B after,
 * so that from the horizon on all bytes average at most B.  The share never
 * falls under min_share * B: on a clip too short to repay its setup (3.6 KB
 * is 9.7 kbit/s over GRID's 3 s) the target is out of reach whatever the
 * parameters do, and the cheapest level would cost the mouth about 1 dB
 * (face crop on grid_bbaf2n) for 6 % of the bytes.  Before the
 * writer has coded the setup, the open loop uses `setup_bytes` as its
 * size; parke_rate_control_set_setup() gives the real one.  What the loop
 * has spent is compared with what it may have spent so far (the setup plus
 * the parameters' rate over the time flushed); a surplus or a debt is spread
 * over the next REPAY seconds, or over the time left to the end of the
 * budget (the duration, live the horizon) when that is sooner, and a few
 * per cent of the parameters' budget are kept in hand, so that the run ends
 * at or under its target (rate_control.c).  A setup over its room by more
 * than the smallest texture is out of reach: then the loop keeps to the
 * min_share share without either.
 */
#ifndef PARKE_RATE_CONTROL_H
#define PARKE_RATE_CONTROL_H

#include <stdint.h>

#include "parke/common.h"

#define PARKE_RATE_MIN_BPS 100
#define PARKE_RATE_MAX_BPS 1000000

typedef struct ParkeRateLevel {
    int group;                  /* frames per frames packet */
    int code_every;             /* code every Nth frame */
    int absolute_interval;      /* frames between absolute groups (a multiple of group) */
    int au_step;                /* Q12 */
    double bits_per_frame;      /* measured (see rate_control.c) */
} ParkeRateLevel;

typedef struct ParkeRateSettings {
    double bits_per_second;     /* all bytes; PARKE_RATE_MIN_BPS..PARKE_RATE_MAX_BPS; default 1000 */
    double fps;                 /* default 25 */
    double tolerance;           /* relative error that moves the level; default 0.15 */
    double duration;            /* seconds of the run when known (a file), 0 = live; default 0 */
    double horizon;             /* live: seconds the setup is repaid over; default 60 */
    double setup_bytes;         /* setup size expected before it is known; default 3700
                                 * (2 KB AV1 keyframe + model + header: 3627-3646 bytes
                                 * on fgnet_franck and grid_bbaf2n) */
    double min_share;           /* the parameters keep at least this fraction of the target
                                 * when the setup cannot be repaid (a clip of a few
                                 * seconds); default 0.5 */
    int no_skip;                /* 1: only levels that code every frame (code_every 1), so
                                 * that an ablation without the decoder's interpolation
                                 * runs at the same target; default 0 */
    int max_group;              /* 0 (default): any group size; else only levels of at most
                                 * this many frames per frames packet (a call: the frames
                                 * wait for their packet, 10 = 0.4 s at 25 fps) */
} ParkeRateSettings;

typedef struct ParkeRateControl ParkeRateControl;

void parke_rate_default_settings(ParkeRateSettings *s);

/*
 * The setup sized to the budget.  The parameters keep min_share of the
 * target, or what the dearest level spends when that is less (a high
 * target), so the setup may take the rest of B over the duration (live:
 * the horizon): its room.
 *
 * parke_rate_texture_bytes: the keyframe texture target for a setup
 * estimated at s->setup_bytes with a texture of texture_bytes, leaving
 * patch_bytes for the mouth patch.  Over the room the texture shrinks, not
 * under PARKE_RATE_MIN_TEXTURE (on franck 1 KB is as good as 2 KB); when
 * even that texture does not fit (a 3 s clip) the target is out of reach
 * whatever the setup costs, and the texture is that least one, so that the
 * stream comes as near the target as it can (and a lower target never gives
 * more bytes than a higher one).  s->setup_bytes follows the texture's change.
 */
#define PARKE_RATE_MIN_TEXTURE 1024
int parke_rate_texture_bytes(ParkeRateSettings *s, int texture_bytes, int patch_bytes);
int parke_rate_control_new(ParkeRateControl **out, const ParkeRateSettings *s);
void parke_rate_control_free(ParkeRateControl **rc);
/* The level in force (the first one is the open-loop choice). */
const ParkeRateLevel *parke_rate_control_level(const ParkeRateControl *rc);
/* The group size for the writer (the open-loop level's). */
int parke_rate_control_group(const ParkeRateControl *rc);
/* PARKE_STREAM_SKIP / PARKE_STREAM_RESYNC for input frame n (frames in order). */
unsigned parke_rate_control_frame(ParkeRateControl *rc, int64_t n);
/* Whether parke_rate_control_frame(rc, n) would code frame n at the level in
 * force now (no side effect). */
int parke_rate_control_codes(const ParkeRateControl *rc, int64_t n);
/* An AU intensity (Q12) at the level's step. */
int32_t parke_rate_control_au(const ParkeRateControl *rc, int32_t au);
/*
 * The bytes of the setup as coded (everything before the first frames
 * packet, the container header included), once the writer has opened: the
 * parameters' rate is set again from it and the level moves to the dearest
 * one of the group that fits.
 */
void parke_rate_control_set_setup(ParkeRateControl *rc, uint64_t bytes);
/*
 * The mouth patch's size (at most bytes) that the room still has after the
 * setup coded so far; 0 (no patch) when under PARKE_RATE_MIN_PATCH, and
 * when the setup is over its room by more than the smallest texture (a clip
 * too short to repay it: out of reach, the stream as small as it can be).
 */
#define PARKE_RATE_MIN_PATCH 250
int parke_rate_control_patch_bytes(const ParkeRateControl *rc, int bytes);
/* Setup sent later (a texture patch): repaid like the setup, and not counted
 * as the parameters' rate. */
void parke_rate_control_add_setup(ParkeRateControl *rc, uint64_t bytes);
/*
 * The writer's counters so far: every byte of the stream (setup, repeated
 * setups, frames packets, face_lost/found) and frames flushed (coded +
 * skipped + absent).  Moves the level once a second's worth of frames has
 * been flushed since the last decision.
 */
void parke_rate_control_update(ParkeRateControl *rc, uint64_t bytes, uint64_t frames);

typedef struct ParkeRateStats {
    int64_t seconds, moves_down, moves_up;
    int lowest, highest;        /* level indices used */
    int below_table;            /* the parameters' share is under the cheapest level */
    double setup_bytes;         /* the setup repaid (estimate until set_setup) */
    double param_bps;           /* the parameters' share of the target now */
} ParkeRateStats;
const ParkeRateStats *parke_rate_control_stats(const ParkeRateControl *rc);
/* 1 when the setup alone (so far) is over the target's room by more than the
 * smallest texture: the target is out of reach for this duration. */
int parke_rate_control_out_of_reach(const ParkeRateControl *rc);

#endif
