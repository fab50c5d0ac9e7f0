/* The receiving end of a call (call.h). */
#include <stdlib.h>
#include <string.h>

#include "call.h"
#include "parke/common.h"
#include "syntax.h"

#define MAX_SETUP_RETRY_US 8000000

struct ParkeCallReceiver {
    ParkeCallReceiverSettings s;
    ParkeCallReceiverStats st;
    ParkeDecoder *dec;
    ParkeJitter *jit;
    ParkeCallFrameFn frame_fn;
    ParkeCallPacketFn back_fn;
    void *opaque;
    int64_t now;
    uint16_t back_seq;
    int stream_id;              /* of the call */
    int64_t next_setup_req, setup_retry;
    int64_t last_sync_req;
    int64_t ready_since;        /* -1 while not ready */
    int loss_seen;              /* the jitter buffer gave a packet up */
    int64_t last_packet;        /* time of the last packet the jitter buffer took */
    int finished;
    int in_loss;
    uint32_t loss_frame, last_frame;
    int have_frame;
    uint8_t buf[PARKE_PACKET_MAX];
};

void parke_call_receiver_default_settings(ParkeCallReceiverSettings *s)
{
    memset(s, 0, sizeof(*s));
    parke_decoder_default_settings(&s->decoder);
    parke_jitter_default_settings(&s->jitter);
    s->back_channel = 1;
    s->stream_id = 0;
    s->setup_wait_us = 2000000;
    s->setup_retry_us = 1000000;
    s->sync_retry_us = 500000;
}

int parke_call_receiver_open(ParkeCallReceiver **out, const ParkeCallReceiverSettings *s,
                             int64_t now_us, ParkeCallFrameFn frame, ParkeCallPacketFn back,
                             void *opaque)
{
    if (!out || !s || !frame || s->stream_id < 0 || s->stream_id > 255 || s->setup_wait_us < 0 || s->setup_retry_us <= 0 ||
        s->sync_retry_us <= 0)
        return PARKE_ERR(EINVAL);
    *out = NULL;
    ParkeCallReceiver *cr = calloc(1, sizeof(*cr));
    if (!cr)
        return PARKE_ERR(ENOMEM);
    cr->s = *s;
    cr->frame_fn = frame;
    cr->back_fn = s->back_channel ? back : NULL;
    cr->opaque = opaque;
    cr->now = now_us;
    cr->stream_id = s->stream_id;
    cr->next_setup_req = now_us + s->setup_wait_us;
    cr->setup_retry = s->setup_retry_us;
    cr->last_sync_req = INT64_MIN / 2;
    cr->ready_since = -1;
    cr->st.first_frame_us = -1;
    ParkeDecoderSettings ds = s->decoder;
    ds.stream_id = s->stream_id;
    int ret = parke_decoder_open(&cr->dec, &ds);
    if (ret >= 0)
        ret = parke_jitter_open(&cr->jit, &s->jitter);
    if (ret < 0) {
        parke_call_receiver_close(&cr);
        return ret;
    }
    *out = cr;
    return 0;
}

void parke_call_receiver_close(ParkeCallReceiver **cr)
{
    if (!cr || !*cr)
        return;
    parke_decoder_close(&(*cr)->dec);
    parke_jitter_close(&(*cr)->jit);
    free(*cr);
    *cr = NULL;
}

static void count_frame(ParkeCallReceiver *cr, const ParkeFrameInfo *info)
{
    ParkeCallReceiverStats *st = &cr->st;
    st->frames++;
    st->decoded += info->kind == PARKE_FRAME_DECODED;
    st->interpolated += info->kind == PARKE_FRAME_INTERPOLATED;
    st->concealed += info->kind == PARKE_FRAME_CONCEALED;
    st->absent += info->kind == PARKE_FRAME_FACE_ABSENT;
    if (st->first_frame_us < 0) {
        st->first_frame_us = cr->now;
        st->first_frame_number = info->frame_number;
    }
    if ((info->events & PARKE_EVENT_LOST) && !cr->in_loss) {
        st->losses++;
        cr->in_loss = 1;
        cr->loss_frame = info->frame_number;
    }
    if ((info->events & PARKE_EVENT_RESYNCED) && cr->in_loss) {
        uint64_t n = info->frame_number - cr->loss_frame;
        st->recoveries++;
        st->recovery_frames_sum += n;
        if (n > st->recovery_frames_max)
            st->recovery_frames_max = n;
        cr->in_loss = 0;
    }
    if (info->kind == PARKE_FRAME_DECODED || info->kind == PARKE_FRAME_INTERPOLATED) {
        cr->last_frame = info->frame_number;
        cr->have_frame = 1;
    }
}

static int take_frames(ParkeCallReceiver *cr)
{
    ParkePicture pic;
    ParkeFrameInfo info;
    int ret;
    while ((ret = parke_decoder_receive_frame(cr->dec, &pic, &info)) == 0) {
        count_frame(cr, &info);
        if ((ret = cr->frame_fn(cr->opaque, &pic, &info, cr->now)) < 0)
            return ret;
    }
    return ret == PARKE_ERR(EAGAIN) || ret == PARKE_ERR_EOF ? 0 : ret;
}

/* One packet (or NULL: a loss) into the decoder; errors in the data are
 * counted, never passed up. */
static int feed(ParkeCallReceiver *cr, const uint8_t *data, size_t size)
{
    for (;;) {
        int ret = parke_decoder_send_packet(cr->dec, data, size);
        if (ret == PARKE_ERR(EAGAIN)) {
            if ((ret = take_frames(cr)) < 0)
                return ret;
            continue;
        }
        if (ret == PARKE_ERR(ENOMEM) || ret == PARKE_ERR(EINVAL))
            return ret;
        if (ret < 0)
            cr->st.refused++;
        return take_frames(cr);
    }
}

int parke_call_receiver_packet(ParkeCallReceiver *cr, int64_t now_us, const uint8_t *packet,
                               size_t size)
{
    if (!cr || !packet)
        return PARKE_ERR(EINVAL);
    cr->now = now_us;
    cr->st.packets++;
    if (cr->finished)
        return 0;                   /* the call is over: late packets are ignored */
    ParkePacketHeader h;
    if (parke_packet_peek(packet, size, &h) > 0 && h.stream_id != cr->stream_id) {
        cr->st.strangers++;
        return 0;
    }
    if (parke_jitter_push(cr->jit, now_us, packet, size) != 0)
        return parke_call_receiver_poll(cr, now_us);
    cr->last_packet = now_us;
    /* a gap: ask at once rather than after the jitter buffer's wait (if the
     * packet was only late, the price is one absolute group) */
    if (parke_jitter_gap(cr->jit))
        cr->loss_seen = 1;
    return parke_call_receiver_poll(cr, now_us);
}

static int send_request(ParkeCallReceiver *cr, unsigned need)
{
    uint8_t payload[8], pkt[64];
    ParkeBitWriter bw;
    ParkeMsgRefreshRequest m = { .need = (uint8_t)need,
                                 .last_frame = cr->have_frame ? cr->last_frame : 0xFFFFFFFFu };
    parke_bw_init(&bw, payload, sizeof(payload));
    int n = parke_msg_refresh_request_write(&bw, &m);
    if (n < 0)
        return n;
    ParkePacketHeader h = { .version = PARKE_PACKET_VERSION, .type = PARKE_PKT_REFRESH_REQUEST,
                            .stream_id = (uint8_t)cr->stream_id,
                            .seq = cr->back_seq++, .timestamp = m.last_frame,
                            .payload_length = (uint16_t)n };
    if ((n = parke_packet_write(pkt, sizeof(pkt), &h, payload)) < 0)
        return n;
    if (need & PARKE_REFRESH_SETUP)
        cr->st.setup_requests++;
    else
        cr->st.sync_requests++;
    return cr->back_fn(cr->opaque, pkt, (size_t)n);
}

/* When the next refresh request is due, INT64_MAX for none. */
static int64_t request_due(const ParkeCallReceiver *cr)
{
    unsigned status = parke_decoder_status(cr->dec);
    if (!cr->back_fn || (status & (PARKE_STATUS_ENDED | PARKE_STATUS_FACE_ABSENT)))
        return INT64_MAX;
    if (!(status & PARKE_STATUS_READY)) {
        /* while packets keep coming without a gap the setup is on its way (a
         * thin link takes seconds for a keyframe): ask only after a loss or
         * a silence */
        int64_t quiet = cr->last_packet + cr->s.setup_wait_us;
        return cr->loss_seen || quiet < cr->next_setup_req ? cr->next_setup_req : quiet;
    }
    if (cr->ready_since < 0)
        return INT64_MAX;           /* updated by the next poll */
    if (!(status & PARKE_STATUS_SYNCED)) {
        int64_t t = cr->last_sync_req + cr->s.sync_retry_us;
        int64_t grace = cr->ready_since + cr->s.sync_retry_us / 2;
        return t > grace ? t : grace;
    }
    if (cr->loss_seen)
        return cr->last_sync_req + cr->s.sync_retry_us / 4;
    return INT64_MAX;
}

static int requests(ParkeCallReceiver *cr)
{
    unsigned status = parke_decoder_status(cr->dec);
    parke_jitter_pass_setup(cr->jit, !(status & PARKE_STATUS_READY));
    if (!(status & PARKE_STATUS_READY)) {
        cr->ready_since = -1;
    } else if (cr->ready_since < 0) {
        cr->ready_since = cr->now;
        cr->setup_retry = cr->s.setup_retry_us;
    }
    if (cr->now < request_due(cr))
        return 0;
    if (!(status & PARKE_STATUS_READY)) {
        cr->loss_seen = 0;
        cr->next_setup_req = cr->now + cr->setup_retry;
        cr->setup_retry = cr->setup_retry * 2 > MAX_SETUP_RETRY_US ? MAX_SETUP_RETRY_US
                                                                   : cr->setup_retry * 2;
        return send_request(cr, PARKE_REFRESH_SETUP);
    }
    cr->last_sync_req = cr->now;
    cr->loss_seen = 0;
    return send_request(cr, PARKE_REFRESH_SYNC);
}

int parke_call_receiver_poll(ParkeCallReceiver *cr, int64_t now_us)
{
    if (!cr)
        return PARKE_ERR(EINVAL);
    cr->now = now_us;
    if (cr->finished)
        return 0;
    for (;;) {
        int lost, n = parke_jitter_pop(cr->jit, now_us, cr->buf, sizeof(cr->buf), &lost);
        if (n < 0)
            return n;
        if (n == 0 && lost == 0)
            break;
        if (lost)
            cr->loss_seen = 1;
        int ret = lost ? feed(cr, NULL, 0) : feed(cr, cr->buf, (size_t)n);
        if (ret < 0)
            return ret;
    }
    return requests(cr);
}

int64_t parke_call_receiver_next(const ParkeCallReceiver *cr)
{
    if (!cr)
        return INT64_MAX;
    int64_t j = parke_jitter_next(cr->jit), r = request_due(cr);
    return j < r ? j : r;
}

int parke_call_receiver_finish(ParkeCallReceiver *cr, int64_t now_us)
{
    if (!cr)
        return PARKE_ERR(EINVAL);
    cr->now = now_us;
    if (cr->finished)
        return 0;
    cr->finished = 1;
    for (;;) {
        int lost, n = parke_jitter_pop(cr->jit, INT64_MAX / 2, cr->buf, sizeof(cr->buf), &lost);
        if (n < 0)
            return n;
        if (n == 0 && lost == 0)
            break;
        int ret = lost ? feed(cr, NULL, 0) : feed(cr, cr->buf, (size_t)n);
        if (ret < 0)
            return ret;
    }
    parke_decoder_drain(cr->dec);
    return take_frames(cr);
}

const ParkeCallReceiverStats *parke_call_receiver_stats(const ParkeCallReceiver *cr)
{
    return cr ? &cr->st : NULL;
}

const ParkeDecoder *parke_call_receiver_decoder(const ParkeCallReceiver *cr)
{
    return cr ? cr->dec : NULL;
}

const ParkeJitterStats *parke_call_receiver_jitter(const ParkeCallReceiver *cr)
{
    return cr ? parke_jitter_stats(cr->jit) : NULL;
}
