/*
 * Frames into groups (docs/bitstream.md 5.5-5.7): collect up to group_frames
 * frames, start an absolute group when one is due, mark the frames to skip,
 * code the group (halving it when it does not fit one packet), and show each
 * frame as the receiver will.
 */
#include <string.h>

#include "packet.h"
#include "parke/decoder.h"
#include "stream_internal.h"

static int emit(ParkeStreamWriter *w, uint32_t number, int kind, uint32_t rc_state)
{
    if (!w->s.recon)
        return 0;
    ParkeReconFrame f = { .frame_number = number, .kind = kind, .pic = &w->recon,
                          .state_hash = parke_stream_hash(w), .rc_state = rc_state };
    return w->s.recon(w->s.recon_opaque, &f);
}

static int show_group(ParkeStreamWriter *w, uint32_t start, const ParkeMsgFrames *g,
                      const uint32_t *states)
{
    int ret = 0;
    for (int k = 0; k < g->count && ret >= 0; k++) {
        w->shown = g->frame[k];
        w->rc_state = states[k];
        if (w->s.recon) {
            ParkePose pose;
            int32_t au[PARKE_MAX_AUS], au_model[PARKE_MAX_UNITS] = { 0 };
            parke_dequantise(&w->sh, &g->frame[k], &pose, au);
            for (int j = 0; j < w->sh.num_aus; j++)
                au_model[w->sh.au_unit[j]] = au[j];
            if (w->sh.flags & PARKE_SEQ_FLAG_BODY) {
                int32_t body[PARKE_BODY_PARAMS];
                parke_dequantise_body(&w->sh, &g->frame[k], body);
                ret = parke_renderer_set_body(w->renderer, body);
                if (ret >= 0)
                    ret = parke_renderer_set_neck(w->renderer, body + PARKE_BODY_COMPONENTS);
                int32_t knot[PARKE_KNOT_PARAMS];
                int nk = parke_dequantise_knots(&w->sh, &g->frame[k], knot);
                if (ret >= 0)
                    ret = parke_renderer_set_knots(w->renderer, nk, knot);
            }
            int32_t shade[PARKE_SHADE_PARAMS];
            parke_dequantise_shade(&w->sh, &g->frame[k], shade);
            if (ret >= 0)
                ret = parke_renderer_set_shade(w->renderer, shade);
            if (ret >= 0)
                ret = parke_renderer_draw(w->renderer, &pose, au_model, w->nau_model, &w->recon);
        }
        if (ret >= 0)
            ret = emit(w, start + (uint32_t)k,
                       g->skipped[k] ? PARKE_FRAME_INTERPOLATED : PARKE_FRAME_DECODED, states[k]);
    }
    return ret;
}

/* Code the first `count` frames of w->group as one message. */
static int write_part(ParkeStreamWriter *w, int count)
{
    ParkeMsgFrames m = w->group;
    m.count = (uint8_t)count;
    ParkeQuantParams before;
    parke_frame_coder_last(&w->fc, &before);
    uint8_t buf[PARKE_PACKET_MAX_PAYLOAD];
    uint32_t states[PARKE_MAX_GROUP_FRAMES];
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    int n = parke_msg_frames_write(&bw, &w->fc, w->group_start, &m, states);
    if (n < 0)
        return n;
    w->stats.groups++;
    w->stats.absolute_groups += m.absolute;
    w->stats.frames_payload_bytes += (uint64_t)n;
    int ret = parke_stream_send(w, PARKE_PKT_FRAMES, w->group_start, buf, (size_t)n,
                                &w->stats.frames_packet_bytes);
    if (ret < 0)
        return ret;
    parke_msg_frames_fill_skipped(&w->sh, &before, &m);
    return show_group(w, w->group_start, &m, states);
}

static void mark_skipped(ParkeStreamWriter *w)
{
    ParkeMsgFrames *g = &w->group;
    int every = w->s.code_every, skipped = 0;
    for (int k = 0; k < g->count; k++) {
        if (k == 0 && g->absolute)
            g->skipped[k] = 0;
        else if (every > 1 && (w->group_start + (uint32_t)k) % (uint32_t)every != 0 &&
                 ((k != 0 && k != g->count - 1) || w->s.skip_last))
            g->skipped[k] = 1;
        skipped += g->skipped[k];
    }
    w->stats.skipped += (uint64_t)skipped;
    w->stats.coded += (uint64_t)(g->count - skipped);
}

int parke_stream_flush(ParkeStreamWriter *w)
{
    ParkeMsgFrames *g = &w->group;
    if (g->count == 0)
        return 0;
    mark_skipped(w);
    while (g->count > 0) {
        int c = g->count, ret;
        while ((ret = write_part(w, c)) == PARKE_ERR(ENOBUFS) && c > 1)
            c /= 2;     /* values at the limits: too many bits for one packet */
        if (ret < 0)
            return w->failed = ret;
        g->count = (uint8_t)(g->count - c);
        memmove(g->skipped, g->skipped + c, g->count);
        memmove(g->frame, g->frame + c, g->count * sizeof(g->frame[0]));
        g->absolute = 0;
        w->group_start += (uint32_t)c;
    }
    return 0;
}

static int send_small(ParkeStreamWriter *w, uint8_t type, uint32_t ts, int reason)
{
    uint8_t buf[4] = { 0 };
    size_t n = 0;
    if (type == PARKE_PKT_FACE_LOST) {
        ParkeBitWriter bw;
        ParkeMsgFaceLost fl = { .reason = (uint8_t)reason };
        parke_bw_init(&bw, buf, sizeof(buf));
        int ret = parke_msg_face_lost_write(&bw, &fl);
        if (ret < 0)
            return ret;
        n = (size_t)ret;
    }
    return parke_stream_send(w, type, ts, buf, n, &w->stats.other_bytes);
}

static int absent_frame(ParkeStreamWriter *w, const ParkeStreamFrame *f)
{
    uint32_t n = w->next_frame++;
    w->stats.absent++;
    if (!w->face_absent) {
        int ret = parke_stream_flush(w);
        if (ret >= 0)
            ret = send_small(w, PARKE_PKT_FACE_LOST, n, f->lost_reason);
        if (ret < 0)
            return ret;
        w->face_absent = 1;
    }
    /* the receiver repeats its last picture (nothing before it joined) */
    return w->stats.groups ? emit(w, n, PARKE_FRAME_FACE_ABSENT, 0) : 0;
}

int parke_stream_end_absence(ParkeStreamWriter *w)
{
    if (!w->face_absent)
        return 0;
    int ret = send_small(w, PARKE_PKT_FACE_FOUND, w->next_frame, 0);
    if (ret < 0)
        return ret;
    w->face_absent = 0;
    w->need_absolute = 1;
    return 0;
}

int parke_stream_writer_frame(ParkeStreamWriter *w, const ParkeStreamFrame *f)
{
    if (!w || !f)
        return PARKE_ERR(EINVAL);
    if (w->failed)
        return w->failed;
    w->stats.frames++;
    if (f->flags & PARKE_STREAM_FACE_ABSENT)
        return absent_frame(w, f);
    uint32_t n = w->next_frame;
    int ret = parke_stream_end_absence(w);
    if (ret < 0)
        return ret;
    if (w->s.repeat_setup && n - w->last_setup >= (uint32_t)w->s.repeat_setup) {
        w->last_setup = n;
        if ((ret = parke_stream_writer_repeat_setup(w)) < 0)
            return ret;
    }
    if ((f->flags & PARKE_STREAM_RESYNC) ||
        (w->s.absolute_interval && n - w->last_absolute >= (uint32_t)w->s.absolute_interval))
        w->need_absolute = 1;
    ParkeMsgFrames *g = &w->group;
    if ((w->need_absolute && g->count) && (ret = parke_stream_flush(w)) < 0)
        return ret;
    if (g->count == 0) {
        w->group_start = n;
        g->absolute = (uint8_t)w->need_absolute;
        if (w->need_absolute)
            w->last_absolute = n;
        w->need_absolute = 0;
    }
    int k = g->count++;
    ParkeQuantParams *q = &g->frame[k];
    int32_t au[PARKE_MAX_AUS] = { 0 };
    for (int j = 0; j < w->sh.num_aus; j++)
        au[j] = f->au ? f->au[w->sh.au_unit[j]] : 0;
    parke_quantise(&w->sh, &f->pose, au, q);
    parke_quantise_body(&w->sh, f->body, q);
    parke_quantise_shade(&w->sh, f->shade, q);
    parke_quantise_knots(&w->sh, f->knot, q);
    g->skipped[k] = (f->flags & PARKE_STREAM_SKIP) && !(k == 0 && g->absolute);
    w->next_frame++;
    return g->count == w->s.group_frames ? parke_stream_flush(w) : 0;
}

int parke_stream_writer_unskip_last(ParkeStreamWriter *w)
{
    if (!w)
        return 0;
    ParkeMsgFrames *g = &w->group;
    if (g->count == 0 || !g->skipped[g->count - 1])
        return 0;
    g->skipped[g->count - 1] = 0;
    return 1;
}

int parke_stream_writer_finish(ParkeStreamWriter *w)
{
    if (!w)
        return PARKE_ERR(EINVAL);
    if (w->failed)
        return w->failed;
    int ret = parke_stream_flush(w);
    if (ret >= 0)
        ret = send_small(w, PARKE_PKT_END_OF_STREAM, w->next_frame, 0);
    return ret;
}
