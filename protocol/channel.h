/*
 * The channel simulator: what a thin, lossy link does to packets.
 *
 *   sender ──► [loss at the entry: none] ──► bottleneck queue (drop-tail,
 *   queue_bytes) ──► link at rate_bps ──► loss (random, Gilbert–Elliott
 *   bursts, outage) ──► duplication ──► delay + jitter ──► receiver
 *
 * It runs on a clock the caller gives (microseconds, non-decreasing), so the
 * same code serves a call inside one process on a virtual clock (no
 * sleeping; tests and benchmarks), and a relay between two sockets on the
 * real clock.  Everything random comes from one generator seeded by the
 * settings: the same seed and the same input give the same output.
 *
 * Order of effects, and why:
 * - A packet that finds more than queue_bytes waiting for the link is
 *   dropped at once (drop-tail, like a router's interface queue).
 * - Packets leave the link one after another at rate_bps: a packet of n
 *   bytes occupies it for 8 n / rate_bps seconds.
 * - Losses (random, bursts, outage) strike after the link: a packet lost on
 *   the wire still took its time on it.  The Gilbert–Elliott chain steps
 *   once per packet: good → bad with probability ge_p, bad → good with
 *   ge_r; in the bad state a packet is lost with probability ge_loss_bad
 *   (mean burst length 1 / ge_r packets, long-run burst loss
 *   ge_loss_bad · ge_p / (ge_p + ge_r)).  The outage loses every packet
 *   that leaves the link during [outage_start_us, outage_start_us +
 *   outage_us).
 * - A duplicated packet is a second copy after the link (it takes no rate).
 * - Delay: delay_us plus a uniform jitter in [0, jitter_us] per copy.
 *   Without `reorder` a packet is never delivered before the one sent
 *   before it (its time is raised to that one's: jitter without
 *   reordering, like a FIFO link); with `reorder` each copy keeps its own
 *   time, so jitter larger than the packet spacing reorders.
 *
 * Memory is fixed at open: max_packets slots of PARKE_CHANNEL_MAX_PACKET
 * bytes; a packet that finds no free slot is dropped and counted.
 */
#ifndef PARKE_CHANNEL_H
#define PARKE_CHANNEL_H

#include <stddef.h>
#include <stdint.h>

#define PARKE_CHANNEL_MAX_PACKET 1500   /* bytes of one packet at most */

typedef struct ParkeChannelSettings {
    int64_t rate_bps;           /* link rate in bit/s, 0 = unlimited (default 0) */
    int64_t queue_bytes;        /* bytes waiting for the link at most (drop-tail);
                                 * default 16384, 0 = no bound besides max_packets */
    int64_t delay_us;           /* fixed one-way delay, default 0 */
    int64_t jitter_us;          /* uniform extra delay 0..jitter_us, default 0 */
    int reorder;                /* 1: jitter may reorder packets; default 0 */
    double loss;                /* random loss probability 0..1, default 0 */
    double ge_p, ge_r;          /* Gilbert–Elliott transitions; ge_p = 0: off (default) */
    double ge_loss_bad;         /* loss probability in the bad state, default 1 */
    double duplicate;           /* probability of a second copy 0..1, default 0 */
    int64_t outage_start_us;    /* outage start, default 0 */
    int64_t outage_us;          /* outage length, default 0 (none) */
    uint64_t seed;              /* default 1 */
    int max_packets;            /* packets held at once, 1..65536, default 512 */
} ParkeChannelSettings;

typedef struct ParkeChannelStats {
    uint64_t offered, offered_bytes;        /* packets given to the channel */
    uint64_t delivered, delivered_bytes;    /* copies handed out (duplicates included) */
    uint64_t lost_random, lost_burst, lost_outage;
    uint64_t dropped_queue;     /* drop-tail */
    uint64_t dropped_full;      /* no free slot */
    uint64_t duplicated;
    uint64_t reordered;         /* delivered after a packet offered later */
    int64_t delay_sum_us, delay_min_us, delay_max_us;   /* over delivered copies */
    int64_t max_backlog_bytes;  /* the most bytes that waited for the link */
} ParkeChannelStats;

typedef struct ParkeChannel ParkeChannel;

void parke_channel_default_settings(ParkeChannelSettings *s);
/*
 * Settings from text, keys separated by commas (applied over *s):
 *   rate=4800 | 4.8k         bit/s          queue=BYTES
 *   delay=150ms | 0.15s | 150000us          jitter=TIME     reorder[=0|1]
 *   loss=10% | 0.1           burst=P/R (percent or fraction, Gilbert–Elliott)
 *   bloss=PROB (loss in the bad state)      dup=PROB
 *   outage=START+LEN (times, e.g. 5s+2s)    seed=N          packets=N
 * A time without a unit is in ms.  Returns 0 or PARKE_ERR(EINVAL) with a
 * one-line reason in err.
 */
int parke_channel_parse(ParkeChannelSettings *s, const char *text, char *err, size_t errlen);
/* PARKE_ERR(EINVAL) for settings out of range (probabilities outside 0..1,
 * negative times, ...), PARKE_ERR(ENOMEM). */
int parke_channel_open(ParkeChannel **out, const ParkeChannelSettings *s);
void parke_channel_close(ParkeChannel **ch);

/*
 * Offer a packet at time now_us (never before an earlier call's now_us).
 * Returns 0 when it is on its way (it may still be lost on the link: the
 * sender cannot know), 1 when it was dropped at the entry (queue or slots
 * full), PARKE_ERR(EINVAL) for size 0 or > PARKE_CHANNEL_MAX_PACKET.
 */
int parke_channel_send(ParkeChannel *ch, int64_t now_us, const uint8_t *data, size_t size);
/* The next packet due by now_us: its size (copied to buf, cap >= its
 * size), 0 when none is due, PARKE_ERR(EINVAL).  *when (may be NULL) is the
 * time it was due. */
int parke_channel_recv(ParkeChannel *ch, int64_t now_us, uint8_t *buf, size_t cap, int64_t *when);
/* Time of the next delivery, INT64_MAX when nothing is in flight. */
int64_t parke_channel_next(const ParkeChannel *ch);
/* Packets in flight. */
int parke_channel_pending(const ParkeChannel *ch);
const ParkeChannelStats *parke_channel_stats(const ParkeChannel *ch);

#endif
