/*
 * Sender-side loss protection by repetition (docs/bitstream.md 3.4): the
 * packets a call cannot start or end without — sequence header, specific
 * model, keyframe texture (every fragment), end_of_stream — are sent again,
 * byte-identical, `copies - 1` more times, each copy `spacing_us` after the
 * one before, so one loss burst does not take all of them.  A receiver keeps
 * one copy of each seq (protocol/jitter.h); the fragments of a keyframe come
 * together from whichever copies arrived (the reassembler names a fragment
 * by its seq).  With independent loss p a fragment is lost with p^copies:
 * at 20 % loss and 2 copies, a 3-packet setup arrives whole with
 * probability (1 - 0.04)^3 = 88 % without any back channel (62 % unprotected).
 * Absolute frames groups (the sync points a receiver recovers at) go out
 * `absolute_copies` times back to back: they must arrive before the next
 * group to be of use.
 *
 *   parke_protect_packet(p, now, packet, size);   every packet the writer makes
 *   parke_protect_poll(p, now);                   copies due by now
 *
 * Both hand packets to the output callback in the order they should go out.
 */
#ifndef PARKE_PROTECT_H
#define PARKE_PROTECT_H

#include <stddef.h>
#include <stdint.h>

#include "packet.h"

typedef int (*ParkeProtectOutFn)(void *opaque, const uint8_t *packet, size_t size);

typedef struct ParkeProtectSettings {
    int copies;                 /* setup packets go out this many times, 1..8; default 2 */
    int eos_copies;             /* end_of_stream, 1..8; default 3 */
    int absolute_copies;        /* a frames packet with an absolute group, 1..8, sent
                                 * right after each other (a late group is of no use to
                                 * a receiver that has concealed it); default 2 */
    int64_t spacing_us;         /* between copies, default 300000 (300 ms) */
    int max_held;               /* copies waiting at most (1..4096), default 256 */
    /* Pace the setup copies to at most this many bit/s (0: no pacing,
     * the default), so that on a thin link they do not queue up in front of
     * the frames: a 1.3 KB setup copied at once adds 2 s of delay at 4.8
     * kbit/s, paced at a quarter of the rate it adds little.  end_of_stream
     * and absolute-group copies are not paced. */
    int64_t copy_rate_bps;
} ParkeProtectSettings;

typedef struct ParkeProtectStats {
    uint64_t packets;           /* packets passed through */
    uint64_t repeats;           /* copies sent */
    uint64_t dropped;           /* copies not scheduled: too many waiting */
} ParkeProtectStats;

typedef struct ParkeProtect ParkeProtect;

void parke_protect_default_settings(ParkeProtectSettings *s);
int parke_protect_open(ParkeProtect **out, const ParkeProtectSettings *s, ParkeProtectOutFn fn,
                       void *opaque);
void parke_protect_close(ParkeProtect **p);
/* Send a packet now and schedule its copies.  Returns the callback's error
 * or 0; PARKE_ERR_DATA when it is not a packet. */
int parke_protect_packet(ParkeProtect *p, int64_t now_us, const uint8_t *packet, size_t size);
/* Send the copies due by now_us. */
int parke_protect_poll(ParkeProtect *p, int64_t now_us);
/* Time of the next copy, INT64_MAX when none waits. */
int64_t parke_protect_next(const ParkeProtect *p);
/* Send every waiting copy now (end of the call). */
int parke_protect_flush(ParkeProtect *p);
const ParkeProtectStats *parke_protect_stats(const ParkeProtect *p);

#endif
