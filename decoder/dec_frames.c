/*
 * The timeline (docs/bitstream.md 5.5-5.7, 8): frames groups are parsed
 * into the output queue; every frame number the decoder cannot decode after
 * it joined — lost or damaged groups, the time the face was away, the frames
 * before end_of_stream — becomes a repeat of the last output picture, so the
 * output has one frame per frame number.
 */
#include <string.h>

#include "dec_internal.h"

int parke_dec_pending(const ParkeDecoder *d)
{
    return d->gap_left > 0 || d->qlen > 0;
}

void parke_dec_event(ParkeDecoder *d, uint32_t at, unsigned bits, int reason)
{
    if (d->nevents == PARKE_DEC_MAX_EVENTS) {
        d->events[d->nevents - 1].bits |= bits;
        return;
    }
    ParkeDecEvent *e = &d->events[d->nevents++];
    e->at = at;
    e->bits = bits;
    e->reason = reason;
}

/* Repeat the last picture for the frames up to (not including) `until`. */
static void fill_to(ParkeDecoder *d, uint32_t until)
{
    uint32_t gap = until - d->next_out;
    if (!d->joined || gap == 0 || gap > 0x80000000u)
        return;     /* nothing shown yet, no gap, or a timestamp from the past */
    if (gap > d->s.max_gap_frames) {
        parke_dec_log(d, PARKE_LOG_WARNING,
                      "timestamps jump by %u frames (from %u to %u): the gap is not filled",
                      gap, d->next_out, until);
        parke_dec_event(d, until, PARKE_EVENT_LOST, 0);
        d->next_out = until;
        return;
    }
    d->gap_number = d->next_out;
    d->gap_left = gap;
    d->gap_kind = d->face_absent ? PARKE_FRAME_FACE_ABSENT : PARKE_FRAME_CONCEALED;
    d->next_out = until;
}

/* A group that cannot be decoded: its frames are concealed (8). */
static void conceal_group(ParkeDecoder *d, const ParkeMessage *m, int count)
{
    if (d->joined && !d->concealing && !d->face_absent)
        parke_dec_event(d, d->next_out, PARKE_EVENT_LOST, 0);   /* the gap starts there */
    d->concealing = 1;
    if (count > 0)
        fill_to(d, m->timestamp + (uint32_t)count);
}

/* Queue the frames of a decoded group from next_out on. */
static void queue_group(ParkeDecoder *d, const ParkeMessage *m, const uint32_t *states)
{
    const ParkeMsgFrames *g = &d->group;
    if (!d->joined) {
        d->joined = 1;
        d->next_out = m->timestamp;
        parke_dec_event(d, m->timestamp, PARKE_EVENT_JOINED, 0);
    } else {
        fill_to(d, m->timestamp);
        if (d->concealing)
            parke_dec_event(d, m->timestamp, PARKE_EVENT_RESYNCED, 0);
    }
    d->concealing = 0;
    d->face_absent = 0;
    d->qhead = 0;
    d->qlen = 0;
    for (int k = 0; k < g->count; k++) {
        uint32_t n = m->timestamp + (uint32_t)k;
        if ((int32_t)(n - d->next_out) < 0)
            continue;   /* already shown (overlapping timestamps) */
        ParkeDecSlot *s = &d->queue[d->qlen++];
        s->number = n;
        s->kind = g->skipped[k] ? PARKE_FRAME_INTERPOLATED : PARKE_FRAME_DECODED;
        s->rc_state = states[k];
        s->q = g->frame[k];
        d->next_out = n + 1;
    }
}

int parke_dec_frames(ParkeDecoder *d, const ParkeMessage *m)
{
    int absolute = 0, count = 0;
    int ret = parke_msg_frames_peek(m->data, m->size, &absolute, &count);
    if (ret < 0) {
        parke_frame_coder_desync(&d->fc);
        conceal_group(d, m, 0);
        parke_dec_log(d, PARKE_LOG_WARNING, "packet seq %u (frames, timestamp %u): %s: skipped",
                      m->seq, m->timestamp, ret == PARKE_ERR_UNSUPPORTED ? "reserved bit set"
                                                                          : "empty group");
        return ret;
    }
    if (!d->ready) {
        /* joining: normal until the first keyframe; poisoned: concealed */
        if (d->poison)
            conceal_group(d, m, count);
        return 0;
    }
    uint32_t states[PARKE_MAX_GROUP_FRAMES];
    ParkeBitReader br;
    parke_br_init(&br, m->data, m->size);
    ret = parke_msg_frames_parse(&br, &d->fc, m->timestamp, &d->group, states);
    if (ret == PARKE_ERR(EAGAIN)) {
        parke_dec_log(d, PARKE_LOG_INFO, "packet seq %u (frames, timestamp %u): predicted group "
                      "without its reference: concealed until an absolute group", m->seq, m->timestamp);
        conceal_group(d, m, count);
        return 0;
    }
    if (ret < 0) {
        conceal_group(d, m, count);
        parke_dec_log(d, PARKE_LOG_WARNING, "packet seq %u (frames, timestamp %u): %s: skipped, "
                      "concealed until an absolute group", m->seq, m->timestamp,
                      ret == PARKE_ERR_UNSUPPORTED ? "unsupported group"
                                                   : "malformed group (value out of range or bad termination)");
        return ret;
    }
    queue_group(d, m, states);
    return 0;
}

int parke_dec_face_event(ParkeDecoder *d, const ParkeMessage *m)
{
    fill_to(d, m->timestamp);
    if (m->type == PARKE_PKT_FACE_FOUND) {
        if (d->face_absent)
            parke_dec_event(d, m->timestamp, PARKE_EVENT_FACE_FOUND, 0);
        d->face_absent = 0;
        return 0;
    }
    ParkeMsgFaceLost fl;
    ParkeBitReader br;
    parke_br_init(&br, m->data, m->size);
    int ret = parke_msg_face_lost_parse(&br, &fl);
    if (ret < 0)
        fl.reason = PARKE_FACE_LOST_UNKNOWN;    /* a face_lost all the same */
    d->face_absent = 1;
    parke_dec_event(d, m->timestamp, PARKE_EVENT_FACE_LOST, fl.reason);
    return 0;
}

int parke_dec_end_of_stream(ParkeDecoder *d, const ParkeMessage *m)
{
    fill_to(d, m->timestamp);
    d->ended = 1;
    return 0;
}
