/* The sending end of a call (call.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "call.h"
#include "parke/common.h"
#include "rate_control.h"
#include "stream_internal.h"

struct ParkeCallSender {
    ParkeCallSenderSettings s;
    ParkeCallSenderStats st;
    ParkeStreamWriter *w;
    ParkeProtect *prot;
    ParkeRateControl *rc;       /* NULL without rate_bps */
    int64_t rc_frames;          /* frames given to the rate control */
    ParkeCallPacketFn fn;
    void *opaque;
    int64_t now;
    int direct;                 /* answers go out once, without repetition */
    int pending_sync;
    int64_t last_sync, last_setup;
};

void parke_call_sender_default_settings(ParkeCallSenderSettings *s)
{
    memset(s, 0, sizeof(*s));
    parke_stream_writer_default_settings(&s->stream);
    s->stream.group_frames = 5;     /* 200 ms at 25 fps: latency over packet overhead */
    parke_protect_default_settings(&s->protect);
    s->min_answer_us = 500000;
    s->min_setup_answer_us = 1000000;
    s->rate_bps = 0;
    s->max_group = 10;
}

static int writer_packet(void *opaque, const uint8_t *packet, size_t size)
{
    ParkeCallSender *cs = opaque;
    if (cs->direct)
        return cs->fn(cs->opaque, packet, size);
    return parke_protect_packet(cs->prot, cs->now, packet, size);
}

/* The rate control of the frames alone: the setup was sized to the link
 * by the caller and is not repaid from the frames (setup_bytes 0); the
 * writer's group, code_every and sync points become the controller's. */
static int open_rate(ParkeCallSender *cs, const ParkeStreamInput *in, ParkeStreamSettings *st)
{
    ParkeRateSettings rs;
    parke_rate_default_settings(&rs);
    rs.bits_per_second = cs->s.rate_bps;
    rs.fps = in->rate_den > 0 ? (double)in->rate_num / in->rate_den : 0;
    rs.setup_bytes = 0;
    rs.max_group = cs->s.max_group;
    int ret = parke_rate_control_new(&cs->rc, &rs);
    if (ret < 0)
        return ret;
    st->group_frames = parke_rate_control_group(cs->rc);
    st->code_every = 1;
    st->absolute_interval = 0;
    return 0;
}

int parke_call_sender_open(ParkeCallSender **out, const ParkeCallSenderSettings *s,
                           const ParkeStreamInput *in, int64_t now_us, ParkeCallPacketFn fn,
                           void *opaque, char *err, size_t errlen)
{
    if (!out || !s || !in || !fn || s->min_answer_us < 0 || s->min_setup_answer_us < 0 ||
        !(s->rate_bps >= 0))
        return PARKE_ERR(EINVAL);
    *out = NULL;
    ParkeCallSender *cs = calloc(1, sizeof(*cs));
    if (!cs)
        return PARKE_ERR(ENOMEM);
    cs->s = *s;
    cs->fn = fn;
    cs->opaque = opaque;
    cs->now = now_us;
    cs->last_sync = cs->last_setup = INT64_MIN / 2;
    ParkeStreamSettings st = s->stream;
    int ret = parke_protect_open(&cs->prot, &s->protect, fn, opaque);
    if (ret < 0)
        snprintf(err, errlen, "call: bad protection settings");
    else if (s->rate_bps > 0 && (ret = open_rate(cs, in, &st)) < 0)
        snprintf(err, errlen, "call: rate %.0f bit/s at %d/%d frames/s: %s", s->rate_bps,
                 in->rate_num, in->rate_den, parke_strerror(ret));
    else
        ret = parke_stream_writer_open(&cs->w, &st, in, writer_packet, cs, err, errlen);
    if (ret < 0) {
        parke_call_sender_close(&cs);
        return ret;
    }
    *out = cs;
    return 0;
}

void parke_call_sender_close(ParkeCallSender **cs)
{
    if (!cs || !*cs)
        return;
    parke_stream_writer_close(&(*cs)->w);
    parke_protect_close(&(*cs)->prot);
    parke_rate_control_free(&(*cs)->rc);
    free(*cs);
    *cs = NULL;
}

/* The controller's flags and AU step on a frame (au: its quantised AUs).
 * A sync answer flushes a group early, so the writer's groups need not be
 * aligned with the controller's: a frame that will open or close a group
 * is never skipped (the decoder would hold instead of interpolate). */
static void rate_frame(ParkeCallSender *cs, ParkeStreamFrame *g, int32_t *au)
{
    for (int u = 0; u < cs->w->nau_model && u < PARKE_MAX_UNITS; u++)
        au[u] = g->au ? parke_rate_control_au(cs->rc, g->au[u]) : 0;
    g->au = au;
    unsigned flags = parke_rate_control_frame(cs->rc, cs->rc_frames++);
    int k = cs->w->group.count;
    if (k == 0 || k == cs->w->s.group_frames - 1)
        flags &= ~(unsigned)PARKE_STREAM_SKIP;
    if (g->flags & PARKE_STREAM_FACE_ABSENT)
        flags &= PARKE_STREAM_RESYNC;
    g->flags |= flags;
}

int parke_call_sender_frame(ParkeCallSender *cs, int64_t now_us, const ParkeStreamFrame *f)
{
    if (!cs || !f)
        return PARKE_ERR(EINVAL);
    cs->now = now_us;
    int ret = parke_protect_poll(cs->prot, now_us);
    if (ret < 0)
        return ret;
    ParkeStreamFrame g = *f;
    int answer = cs->pending_sync && !(g.flags & PARKE_STREAM_FACE_ABSENT);
    if (answer) {
        g.flags |= PARKE_STREAM_RESYNC;
        cs->pending_sync = 0;
    }
    int32_t au[PARKE_MAX_UNITS];
    if (cs->rc)
        rate_frame(cs, &g, au);
    cs->st.frames++;
    ret = parke_stream_writer_frame(cs->w, &g);
    if (ret >= 0 && cs->rc) {
        const ParkeStreamStats *ws = parke_stream_writer_stats(cs->w);
        /* the receiver shows nothing before the first group: that one is as
         * short as without the rate control (a thin link's long groups would
         * make the first picture later) */
        if (ws->groups == 0 && cs->w->group.count >= cs->s.stream.group_frames)
            ret = parke_stream_flush(cs->w);
        parke_rate_control_update(cs->rc, ws->frames_packet_bytes,
                                  ws->coded + ws->skipped + ws->absent);
    }
    /* the receiver is waiting: send the sync point now, as a group of one
     * frame, rather than when its group is full (up to group_frames later) */
    if (ret >= 0 && answer)
        ret = parke_stream_flush(cs->w);
    return ret;
}

static int answer_setup(ParkeCallSender *cs)
{
    if (cs->now - cs->last_setup < cs->s.min_setup_answer_us) {
        cs->st.ignored++;
        return 0;
    }
    cs->last_setup = cs->last_sync = cs->now;
    cs->st.setup_answers++;
    cs->direct = 1;
    int ret = parke_stream_writer_repeat_setup(cs->w);     /* the next group is absolute */
    cs->direct = 0;
    return ret;
}

int parke_call_sender_new_keyframe(ParkeCallSender *cs, int64_t now_us, const ParkeStreamInput *in,
                                   const ParkeStreamSettings *s, int protect, char *err,
                                   size_t errlen)
{
    if (!cs || !in)
        return PARKE_ERR(EINVAL);
    cs->now = now_us;
    int ret = parke_protect_poll(cs->prot, now_us);
    if (ret < 0)
        return ret;
    cs->direct = !protect;
    ret = parke_stream_writer_new_keyframe(cs->w, in, s, err, errlen);
    cs->direct = 0;
    return ret;
}

int parke_call_sender_back(ParkeCallSender *cs, int64_t now_us, const uint8_t *packet,
                           size_t size)
{
    if (!cs || !packet)
        return PARKE_ERR(EINVAL);
    cs->now = now_us;
    ParkePacketHeader h;
    const uint8_t *payload;
    ParkeMsgRefreshRequest m;
    ParkeBitReader br;
    int n = parke_packet_parse(packet, size, &h, &payload);
    if (n >= 0 && (size_t)n == size && h.type == PARKE_PKT_REFRESH_REQUEST &&
        !(h.flags & PARKE_PKT_FLAG_FRAG)) {
        parke_br_init(&br, payload, h.payload_length);
        n = parke_msg_refresh_request_parse(&br, &m);
    } else {
        n = PARKE_ERR_DATA;
    }
    if (n < 0) {
        cs->st.bad_back++;
        return 0;                   /* not ours to act on; never an error of the call */
    }
    cs->st.requests++;
    if (m.need & PARKE_REFRESH_SETUP)
        return answer_setup(cs);
    if (now_us - cs->last_sync < cs->s.min_answer_us) {
        cs->st.ignored++;
        return 0;
    }
    cs->last_sync = now_us;
    cs->pending_sync = 1;
    cs->st.sync_answers++;
    return 0;
}

int parke_call_sender_poll(ParkeCallSender *cs, int64_t now_us)
{
    if (!cs)
        return PARKE_ERR(EINVAL);
    cs->now = now_us;
    return parke_protect_poll(cs->prot, now_us);
}

int64_t parke_call_sender_next(const ParkeCallSender *cs)
{
    return cs ? parke_protect_next(cs->prot) : INT64_MAX;
}

int parke_call_sender_finish(ParkeCallSender *cs, int64_t now_us)
{
    if (!cs)
        return PARKE_ERR(EINVAL);
    cs->now = now_us;
    int ret = parke_protect_poll(cs->prot, now_us);
    return ret < 0 ? ret : parke_stream_writer_finish(cs->w);
}

const ParkeCallSenderStats *parke_call_sender_stats(const ParkeCallSender *cs)
{
    return cs ? &cs->st : NULL;
}

ParkeStreamWriter *parke_call_sender_writer(ParkeCallSender *cs)
{
    return cs ? cs->w : NULL;
}
