#include <math.h>
#include <stdlib.h>

#include "rate_control.h"
#include "stream_writer.h"

/*
 * Levels from cheap to dear.  bits_per_frame: frames packets (header and
 * CRC included) per input frame at 25 fps, the mean over grid_bbaf2n,
 * brbk7n, lbax4n, lrwp9a, pwij3p, sbwe5n and fgnet_franck's first 1500
 * frames, analysis defaults (tests/bench/bench-rate.c; the clips ranged
 * about +-15 % around the mean).  A packet costs about 17 bytes of header
 * and CRC, so the cheap end needs long groups (50 frames = 2 s of latency);
 * there the AU step and code_every buy the rest.  The closed loop moves only
 * between levels of the open-loop level's group size.
 */
static const ParkeRateLevel levels[] = {
    { 50, 12, 100, 1024, 14.5 },
    { 50, 12, 100, 512, 15.4 },
    { 50, 6, 100, 1024, 18.2 },
    { 50, 6, 100, 512, 19.9 },
    { 50, 4, 100, 512, 23.0 },
    { 50, 3, 100, 512, 25.4 },
    { 25, 4, 100, 512, 25.6 },
    { 25, 3, 100, 512, 27.9 },
    { 50, 2, 100, 512, 28.4 },
    { 25, 2, 100, 512, 30.8 },
    { 50, 2, 100, 256, 31.5 },
    { 25, 2, 100, 256, 34.0 },
    { 25, 1, 100, 512, 38.4 },
    { 25, 1, 100, 256, 43.4 },
    { 25, 1, 100, 128, 46.4 },
    { 10, 1, 100, 512, 48.1 },
    { 10, 1, 100, 256, 53.0 },
    { 10, 1, 50, 128, 57.9 },
    { 5, 1, 100, 512, 61.9 },
    { 5, 1, 100, 256, 66.8 },
    { 5, 1, 50, 128, 71.7 },
};
#define NLEVELS ((int)(sizeof(levels) / sizeof(levels[0])))

/* Seconds a surplus or a debt of the closed loop is spread over: long
 * enough that one dear second does not swing the level, short enough that
 * a 60 s run ends close to its budget. */
#define REPAY 10.0
/* The part of the parameters' budget the loop keeps in hand: a second's
 * rate swings by a third about its level's, so aiming at the budget itself
 * ends over it about half the time. */
#define RESERVE 0.03

struct ParkeRateControl {
    ParkeRateSettings s;
    int level, group;
    int64_t last_absolute;
    uint64_t bytes0, frames0;   /* counters at the last decision */
    double allowed;             /* bits the run may have spent by frames0 */
    double param_allowed;       /* of which the parameters' share */
    ParkeRateStats st;
};

void parke_rate_default_settings(ParkeRateSettings *s)
{
    s->bits_per_second = 1000;
    s->fps = 25;
    s->tolerance = 0.15;
    s->duration = 0;
    s->horizon = 60;
    s->setup_bytes = 3700;
    s->min_share = 0.5;
    s->no_skip = 0;
    s->max_group = 0;
}

/* The parameters' share of the target that the setup must leave them:
 * min_share of it, but never more than the dearest level spends (with the
 * clips' +-15 % about the table).  Reserving half of 16 kbit/s for
 * parameters that cannot use 2 shrank a 3 s clip's texture to 1 KB and
 * dropped its patch, so a higher target gave fewer bytes and less quality. */
static double param_keep(const ParkeRateSettings *s)
{
    double dearest = levels[NLEVELS - 1].bits_per_frame * s->fps * 1.15;
    return fmin(s->min_share * s->bits_per_second, dearest);
}

/* Bytes of setup the budget repays with param_keep left to the parameters. */
static double setup_room(const ParkeRateSettings *s)
{
    double over = s->duration > 0 ? s->duration : s->horizon;
    return (s->bits_per_second - param_keep(s)) * over / 8;
}

int parke_rate_texture_bytes(ParkeRateSettings *s, int texture_bytes, int patch_bytes)
{
    double room = setup_room(s) - (s->setup_bytes - texture_bytes) - patch_bytes;
    int least = texture_bytes < PARKE_RATE_MIN_TEXTURE ? texture_bytes : PARKE_RATE_MIN_TEXTURE;
    if (texture_bytes <= room)
        return texture_bytes;
    /* over: as much as fits, not under the least; out of reach whatever the
     * setup costs (a 3 s clip), the least, so that the stream comes as near
     * the target as it can (the whole setup at 1 kbit/s gave grid_bbaf2n
     * 12.3 kbit/s, more than a 12 kbit/s target's 11.3) */
    int tex = room > least ? (int)floor(room) : least;
    s->setup_bytes += tex - texture_bytes;
    return tex;
}

static double level_bps(const ParkeRateControl *rc, int i)
{
    return levels[i].bits_per_frame * rc->s.fps;
}

/* The setup is over its room by more than the smallest texture: the target
 * is out of reach whatever the setup costs (a clip of a few seconds). */
static int out_of_reach(const ParkeRateSettings *s, double setup_bytes)
{
    return setup_bytes - setup_room(s) > PARKE_RATE_MIN_TEXTURE;
}

/* The parameters' share of the target at time t (seconds flushed).  A setup
 * a little over its room (the texture and patch encoders miss their byte
 * targets by a few per cent: franck's 3764 bytes for a room of 3750) is
 * still repaid in full; only out of reach do the parameters keep param_keep. */
static double param_bps(const ParkeRateControl *rc, double t)
{
    double b = rc->s.bits_per_second, over = rc->s.duration > 0 ? rc->s.duration : rc->s.horizon;
    if (rc->s.duration <= 0 && t >= rc->s.horizon)
        return b;
    double p = b - 8 * rc->st.setup_bytes / over, least = param_keep(&rc->s);
    if (p < least && !out_of_reach(&rc->s, rc->st.setup_bytes))
        least = 0;
    return p > least ? p : least;
}

/* Seconds from t to the end of the budget: the file's end, or live the
 * horizon while it lasts; 0 when there is none ahead. */
static double time_left(const ParkeRateControl *rc, double t)
{
    double end = rc->s.duration > 0 ? rc->s.duration : rc->s.horizon;
    return rc->s.duration <= 0 && t >= rc->s.horizon ? 0 : end > t ? end - t : 0;
}

/* Whether level i may be used: of the group (any when group is 0, but no
 * larger than max_group), and coding every frame when the settings ask for
 * no skipped frames. */
static int allowed(const ParkeRateControl *rc, int i, int group)
{
    return (!group || levels[i].group == group) &&
           (!rc->s.max_group || levels[i].group <= rc->s.max_group) &&
           (!rc->s.no_skip || levels[i].code_every == 1);
}

/* The dearest allowed level under bps (the cheapest allowed when none is). */
static int fit_level(const ParkeRateControl *rc, int group, double bps)
{
    int best = -1;
    for (int i = 0; i < NLEVELS; i++)
        if (allowed(rc, i, group) && (best < 0 || level_bps(rc, i) <= bps))
            best = i;
    return best;
}

static int smallest_group(void)
{
    int g = levels[0].group;
    for (int i = 1; i < NLEVELS; i++)
        g = levels[i].group < g ? levels[i].group : g;
    return g;
}

int parke_rate_control_new(ParkeRateControl **out, const ParkeRateSettings *s)
{
    *out = NULL;
    if (!(s->bits_per_second >= PARKE_RATE_MIN_BPS && s->bits_per_second <= PARKE_RATE_MAX_BPS) ||
        !(s->fps > 0 && s->fps <= 1000) || !(s->tolerance > 0 && s->tolerance < 1) ||
        !(s->duration >= 0 && s->duration < 1e9) || !(s->horizon >= 1 && s->horizon < 1e9) ||
        !(s->setup_bytes >= 0 && s->setup_bytes < 1e9) || !(s->min_share >= 0 && s->min_share <= 1) ||
        s->max_group < 0 || (s->max_group > 0 && s->max_group < smallest_group()))
        return PARKE_ERR(EINVAL);
    ParkeRateControl *rc = calloc(1, sizeof(*rc));
    if (!rc)
        return PARKE_ERR(ENOMEM);
    rc->s = *s;
    rc->st.setup_bytes = s->setup_bytes;
    rc->st.param_bps = param_bps(rc, 0);
    rc->level = fit_level(rc, 0, rc->st.param_bps);
    rc->st.below_table = rc->st.param_bps < level_bps(rc, rc->level);
    rc->group = levels[rc->level].group;
    rc->st.lowest = rc->st.highest = rc->level;
    rc->last_absolute = -1;
    rc->allowed = 8 * s->setup_bytes;
    *out = rc;
    return 0;
}

static void note_level(ParkeRateControl *rc)
{
    if (rc->level < rc->st.lowest)
        rc->st.lowest = rc->level;
    if (rc->level > rc->st.highest)
        rc->st.highest = rc->level;
}

void parke_rate_control_set_setup(ParkeRateControl *rc, uint64_t bytes)
{
    rc->allowed += 8 * ((double)bytes - rc->st.setup_bytes);
    rc->st.setup_bytes = (double)bytes;
    rc->bytes0 = bytes;   /* not part of the first second's rate */
    double t = (double)rc->frames0 / rc->s.fps;
    rc->st.param_bps = param_bps(rc, t);
    rc->level = fit_level(rc, rc->group, rc->st.param_bps);
    rc->st.below_table = rc->st.param_bps < level_bps(rc, rc->level);
    note_level(rc);
}

int parke_rate_control_patch_bytes(const ParkeRateControl *rc, int bytes)
{
    double left = setup_room(&rc->s) - rc->st.setup_bytes;
    if (out_of_reach(&rc->s, rc->st.setup_bytes))
        return 0;   /* as near the target as the stream can come */
    if (left >= bytes)
        return bytes;
    return left < PARKE_RATE_MIN_PATCH ? 0 : (int)floor(left);
}

void parke_rate_control_add_setup(ParkeRateControl *rc, uint64_t bytes)
{
    rc->allowed += 8.0 * (double)bytes;
    rc->st.setup_bytes += (double)bytes;
    rc->bytes0 += bytes;
    rc->st.param_bps = param_bps(rc, (double)rc->frames0 / rc->s.fps);
}

void parke_rate_control_free(ParkeRateControl **rc)
{
    free(*rc);
    *rc = NULL;
}

const ParkeRateLevel *parke_rate_control_level(const ParkeRateControl *rc)
{
    return &levels[rc->level];
}

int parke_rate_control_group(const ParkeRateControl *rc)
{
    return rc->group;
}

unsigned parke_rate_control_frame(ParkeRateControl *rc, int64_t n)
{
    const ParkeRateLevel *l = &levels[rc->level];
    int64_t k = n % rc->group;
    /* Resync only at a group start so that groups stay aligned to the
     * frame number and the group's last frame (never skipped) is known. */
    if (k == 0 && (rc->last_absolute < 0 || n - rc->last_absolute >= l->absolute_interval)) {
        rc->last_absolute = n;
        return PARKE_STREAM_RESYNC;
    }
    return parke_rate_control_codes(rc, n) ? 0 : PARKE_STREAM_SKIP;
}

int parke_rate_control_codes(const ParkeRateControl *rc, int64_t n)
{
    int64_t k = n % rc->group;
    return k == 0 || k == rc->group - 1 || n % levels[rc->level].code_every == 0;
}

int32_t parke_rate_control_au(const ParkeRateControl *rc, int32_t au)
{
    int32_t step = levels[rc->level].au_step;
    int32_t q = (int32_t)lround((double)au / step);
    return q * step;
}

/* The next level down (dir -1) or up (+1) with the writer's group size, or -1. */
static int neighbour(const ParkeRateControl *rc, int dir)
{
    for (int i = rc->level + dir; i >= 0 && i < NLEVELS; i += dir)
        if (allowed(rc, i, rc->group))
            return i;
    return -1;
}

void parke_rate_control_update(ParkeRateControl *rc, uint64_t bytes, uint64_t frames)
{
    if (frames < rc->frames0 + (uint64_t)ceil(rc->s.fps))
        return;
    double t0 = (double)rc->frames0 / rc->s.fps, secs = (double)(frames - rc->frames0) / rc->s.fps;
    double bps = 8.0 * (double)(bytes - rc->bytes0) / secs;
    rc->allowed += param_bps(rc, t0) * secs;
    rc->param_allowed += param_bps(rc, t0) * secs;
    rc->bytes0 = bytes;
    rc->frames0 = frames;
    rc->st.seconds++;
    /* The share of the next second: the plan plus what this run is
     * under (or minus what it is over) its budget so far, over REPAY.  When
     * the budget can be kept, the debt is repaid over what is left before
     * its end when that is sooner (so that a 60 s clip ends at its target,
     * not 5 % over it with the debt of its last seconds; not in less than
     * the time to the next decision), and RESERVE of the parameters' budget
     * is kept in hand.  Out of reach (a 3 s clip) the loop keeps to the
     * share as it is. */
    rc->st.param_bps = param_bps(rc, t0 + secs);
    double left = time_left(rc, t0 + secs), repay = REPAY, reserve = RESERVE;
    if (out_of_reach(&rc->s, rc->st.setup_bytes))
        left = 0, reserve = 0;
    if (left > 0 && left < repay)
        repay = left > secs ? left : secs;
    double target = (1 - reserve) * rc->st.param_bps +
                    (rc->allowed - reserve * rc->param_allowed - 8.0 * (double)bytes) / repay;
    if (target < 0)
        target = 0;
    int down = neighbour(rc, -1), up = neighbour(rc, 1);
    if (bps > target * (1 + rc->s.tolerance) && down >= 0) {
        rc->level = down;
        rc->st.moves_down++;
    } else if (bps < target / (1 + rc->s.tolerance) && up >= 0 &&
               bps * levels[up].bits_per_frame / levels[rc->level].bits_per_frame <= target) {
        rc->level = up;   /* only when the level above is predicted to fit */
        rc->st.moves_up++;
    }
    note_level(rc);
}

const ParkeRateStats *parke_rate_control_stats(const ParkeRateControl *rc)
{
    return &rc->st;
}

int parke_rate_control_out_of_reach(const ParkeRateControl *rc)
{
    return out_of_reach(&rc->s, rc->st.setup_bytes);
}
