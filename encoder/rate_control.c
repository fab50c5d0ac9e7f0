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

struct ParkeRateControl {
    ParkeRateSettings s;
    int level, group;
    int64_t last_absolute;
    uint64_t bytes0, frames0;   /* counters at the last decision */
    ParkeRateStats st;
};

void parke_rate_default_settings(ParkeRateSettings *s)
{
    s->bits_per_second = 1000;
    s->fps = 25;
    s->tolerance = 0.15;
}

static double level_bps(const ParkeRateControl *rc, int i)
{
    return levels[i].bits_per_frame * rc->s.fps;
}

int parke_rate_control_new(ParkeRateControl **out, const ParkeRateSettings *s)
{
    *out = NULL;
    if (!(s->bits_per_second >= PARKE_RATE_MIN_BPS && s->bits_per_second <= PARKE_RATE_MAX_BPS) ||
        !(s->fps > 0 && s->fps <= 1000) || !(s->tolerance > 0 && s->tolerance < 1))
        return PARKE_ERR(EINVAL);
    ParkeRateControl *rc = calloc(1, sizeof(*rc));
    if (!rc)
        return PARKE_ERR(ENOMEM);
    rc->s = *s;
    rc->st.below_table = s->bits_per_second < level_bps(rc, 0);
    while (rc->level + 1 < NLEVELS && level_bps(rc, rc->level + 1) <= s->bits_per_second)
        rc->level++;
    rc->group = levels[rc->level].group;
    rc->st.lowest = rc->st.highest = rc->level;
    rc->last_absolute = -1;
    *out = rc;
    return 0;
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
    if (k == 0 || k == rc->group - 1 || n % l->code_every == 0)
        return 0;
    return PARKE_STREAM_SKIP;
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
        if (levels[i].group == rc->group)
            return i;
    return -1;
}

void parke_rate_control_update(ParkeRateControl *rc, uint64_t bytes, uint64_t frames)
{
    if (frames < rc->frames0 + (uint64_t)ceil(rc->s.fps))
        return;
    double secs = (double)(frames - rc->frames0) / rc->s.fps;
    double bps = 8.0 * (double)(bytes - rc->bytes0) / secs, target = rc->s.bits_per_second;
    rc->bytes0 = bytes;
    rc->frames0 = frames;
    rc->st.seconds++;
    int down = neighbour(rc, -1), up = neighbour(rc, 1);
    if (bps > target * (1 + rc->s.tolerance) && down >= 0) {
        rc->level = down;
        rc->st.moves_down++;
    } else if (bps < target / (1 + rc->s.tolerance) && up >= 0 &&
               bps * levels[up].bits_per_frame / levels[rc->level].bits_per_frame <= target) {
        rc->level = up;   /* only when the level above is predicted to fit */
        rc->st.moves_up++;
    }
    if (rc->level < rc->st.lowest)
        rc->st.lowest = rc->level;
    if (rc->level > rc->st.highest)
        rc->st.highest = rc->level;
}

const ParkeRateStats *parke_rate_control_stats(const ParkeRateControl *rc)
{
    return &rc->st;
}
