/*
 * The receiver's jitter buffer (docs/bitstream.md 3.4): puts the packets of
 * one stream back into seq order, passes each (seq) at most once, waits a
 * bounded time for a missing one before counting it lost, and lets a late
 * copy of a lost packet through when it is not a frames group (a repeated
 * setup message is still useful late; a late group is not: the decoder has
 * already concealed its frames).
 *
 *   parke_jitter_push(j, now, packet, size);        for each packet received
 *   while ((n = parke_jitter_pop(j, now, buf, cap, &lost)) > 0 || lost)
 *       lost ? parke_decoder_send_packet(dec, NULL, 0)
 *            : parke_decoder_send_packet(dec, buf, n);
 *
 * Times are microseconds on the caller's clock.  Memory is fixed at open.
 */
#ifndef PARKE_JITTER_H
#define PARKE_JITTER_H

#include <stddef.h>
#include <stdint.h>

#include "packet.h"

#define PARKE_JITTER_HISTORY 4096   /* seq values remembered for duplicates */

typedef struct ParkeJitterSettings {
    int64_t wait_us;            /* wait for a missing seq, default 100000 (100 ms); 0..10 s */
    int max_packets;            /* held at once (2..1024), default 64 */
} ParkeJitterSettings;

typedef struct ParkeJitterStats {
    uint64_t pushed;            /* packets given */
    uint64_t released;          /* handed out */
    uint64_t duplicates;        /* a seq already held or handed out */
    uint64_t late;              /* released after its seq was given up (not frames), or
                                 * a setup copy passed again (parke_jitter_pass_setup) */
    uint64_t late_dropped;      /* frames groups that came after their seq was given up */
    uint64_t lost;              /* seq values given up */
    uint64_t reordered;         /* handed out after a higher seq had arrived */
    uint64_t overflow;          /* dropped: buffer full */
    uint64_t invalid;           /* not a packet (parke_packet_peek failed) */
} ParkeJitterStats;

typedef struct ParkeJitter ParkeJitter;

void parke_jitter_default_settings(ParkeJitterSettings *s);
int parke_jitter_open(ParkeJitter **out, const ParkeJitterSettings *s);
void parke_jitter_close(ParkeJitter **j);
/* Returns 0 when held, 1 when dropped (duplicate, late group, full),
 * PARKE_ERR_DATA for something that is not a packet, PARKE_ERR(EINVAL). */
int parke_jitter_push(ParkeJitter *j, int64_t now_us, const uint8_t *packet, size_t size);
/*
 * The next packet in order: its size (copied to buf, cap >= PARKE_PACKET_MAX).
 * 0 with *lost > 0: that many seq values were given up (tell the decoder a
 * loss); 0 with *lost == 0: nothing is ready before parke_jitter_next().
 */
int parke_jitter_pop(ParkeJitter *j, int64_t now_us, uint8_t *buf, size_t cap, int *lost);
/* When pop may next give something: now or earlier when ready, INT64_MAX
 * when nothing is held. */
int64_t parke_jitter_next(const ParkeJitter *j);
/* While on, a copy of a setup packet (sequence header, specific model,
 * keyframe texture) already seen is handed out again instead of dropped:
 * a receiver that has not joined turns it on, because the first copy may
 * have been refused (a model before its sequence header); once joined it
 * turns it off, as a repeated model would desynchronise it.  Default off. */
void parke_jitter_pass_setup(ParkeJitter *j, int on);
/* 1 when a packet is held behind a missing seq (the gap may still fill:
 * a receiver can ask for a refresh early, before it gives the seq up). */
int parke_jitter_gap(const ParkeJitter *j);
const ParkeJitterStats *parke_jitter_stats(const ParkeJitter *j);

#endif
