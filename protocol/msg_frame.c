/*
 * frames() (docs/bitstream.md, 5.5): a group of frame parameters.  The group
 * header is two bits of fixed syntax; everything else is range coded with the
 * contexts of the ParkeFrameCoder, which persist from group to group and are
 * reset at every absolute group.  Both directions run the same walk over the
 * frames (code_group) so that prediction and context selection cannot differ
 * between encoder and decoder.
 */
#include <string.h>

#include "parke/common.h"
#include "syntax.h"

static int32_t param(const ParkeFrameCoder *fc, const ParkeQuantParams *q, int i)
{
    return *parke_param_ptr(&fc->sh, (ParkeQuantParams *)q, i);
}

static void set_param(const ParkeFrameCoder *fc, ParkeQuantParams *q, int i, int32_t v)
{
    *parke_param_ptr(&fc->sh, q, i) = v;
}

int parke_frame_coder_init(ParkeFrameCoder *fc, const ParkeSequenceHeader *sh,
                           const ParkeQuantParams *keyframe)
{
    if (!fc || !sh || !keyframe || parke_sequence_header_check(sh) < 0 ||
        parke_quant_params_check(sh, keyframe) < 0)
        return PARKE_ERR(EINVAL);
    memset(fc, 0, sizeof(*fc));
    fc->sh = *sh;
    fc->key = *keyframe;
    memset(fc->key.body, 0, sizeof(fc->key.body));   /* the keyframe's body motion is 0 */
    memset(fc->key.shade, 0, sizeof(fc->key.shade)); /* and its shading */
    memset(fc->key.knot, 0, sizeof(fc->key.knot));   /* and its knots' offsets */
    fc->nparams = parke_num_params(sh);
    for (int i = 0; i < fc->nparams; i++)
        parke_param_range(sh, i, &fc->lo[i], &fc->hi[i]);
    return 0;
}

void parke_frame_coder_desync(ParkeFrameCoder *fc)
{
    if (fc)
        fc->synced = 0;
}

/* The state at an absolute frame: predictor = keyframe, fresh contexts. */
static void reset(ParkeFrameCoder *fc)
{
    for (int i = 0; i < fc->nparams; i++) {
        fc->prev[i] = fc->prev2[i] = param(fc, &fc->key, i);
        fc->last_res[i] = 0;
        parke_sint_ctx_init(&fc->ctx[i]);
    }
    parke_rc_prob_init(fc->skip_ctx, 2);
    fc->last_skipped = 0;
    fc->ncoded = 0;
    fc->synced = 1;
}

static int32_t predict(const ParkeFrameCoder *fc, int i)
{
    int au = i >= PARKE_POSE_COMPONENTS && i < PARKE_POSE_COMPONENTS + fc->sh.num_aus;
    int order2 = fc->sh.flags & (au ? PARKE_SEQ_FLAG_PRED2_AU : PARKE_SEQ_FLAG_PRED2_POSE);
    if (!order2 || fc->ncoded < 2)
        return fc->prev[i];
    int64_t p = 2 * (int64_t)fc->prev[i] - fc->prev2[i];
    return p < fc->lo[i] ? fc->lo[i] : p > fc->hi[i] ? fc->hi[i] : (int32_t)p;
}

static void update(ParkeFrameCoder *fc, const ParkeQuantParams *q, const int32_t *res)
{
    for (int i = 0; i < fc->nparams; i++) {
        fc->prev2[i] = fc->prev[i];
        fc->prev[i] = param(fc, q, i);
        fc->last_res[i] = res[i];
    }
    if (fc->ncoded < 2)
        fc->ncoded++;
}

void parke_frame_coder_last(const ParkeFrameCoder *fc, ParkeQuantParams *q)
{
    memset(q, 0, sizeof(*q));
    for (int i = 0; i < fc->nparams; i++)
        set_param(fc, q, i, fc->prev[i]);
}

void parke_msg_frames_fill_skipped(const ParkeSequenceHeader *sh, const ParkeQuantParams *before,
                                   ParkeMsgFrames *m)
{
    int last = -1;      /* index of the last coded frame seen, -1: `before` */
    for (int i = 0; i < m->count; i++) {
        if (!m->skipped[i]) {
            const ParkeQuantParams *a = last < 0 ? before : &m->frame[last];
            for (int k = last + 1; k < i; k++)
                parke_interpolate(sh, a, &m->frame[i], k - last, i - last, &m->frame[k]);
            last = i;
        }
    }
    const ParkeQuantParams *hold = last < 0 ? before : &m->frame[last];
    for (int k = last + 1; k < m->count; k++)
        m->frame[k] = *hold;
}

int parke_msg_frames_peek(const uint8_t *payload, size_t len, int *absolute, int *count)
{
    if (!payload || !len)
        return PARKE_ERR_DATA;
    if (payload[0] & 1)
        return PARKE_ERR_UNSUPPORTED;
    if (absolute)
        *absolute = payload[0] >> 7;
    if (count)
        *count = ((payload[0] >> 1) & 63) + 1;
    return 0;
}

int parke_msg_frames_check(const ParkeMsgFrames *m, const ParkeSequenceHeader *sh)
{
    if (!m || !sh)
        return PARKE_ERR(EINVAL);
    if (m->count < 1 || m->count > PARKE_MAX_GROUP_FRAMES)
        return PARKE_ERR_LIMIT;
    if (m->absolute > 1 || (m->absolute && m->skipped[0]))
        return PARKE_ERR_DATA;
    for (int i = 0; i < m->count; i++) {
        if (m->skipped[i] > 1)
            return PARKE_ERR_DATA;
        if (!m->skipped[i] && parke_quant_params_check(sh, &m->frame[i]) < 0)
            return PARKE_ERR_LIMIT;
    }
    return 0;
}

/* One coded frame, encoder side. */
static void write_frame(ParkeFrameCoder *fc, ParkeRangeEncoder *e, const ParkeQuantParams *q)
{
    int32_t res[PARKE_MAX_PARAMS];
    for (int i = 0; i < fc->nparams; i++) {
        int32_t pred = fc->ncoded ? predict(fc, i) : param(fc, &fc->key, i);
        res[i] = param(fc, q, i) - pred;     /* both in [lo, hi]: no overflow */
        parke_rc_enc_sint(e, &fc->ctx[i], fc->last_res[i], res[i]);
    }
    update(fc, q, res);
}

/* One coded frame, decoder side; PARKE_ERR_DATA when a value leaves its range. */
static int read_frame(ParkeFrameCoder *fc, ParkeRangeDecoder *d, ParkeQuantParams *q)
{
    int32_t res[PARKE_MAX_PARAMS];
    memset(q, 0, sizeof(*q));
    for (int i = 0; i < fc->nparams; i++) {
        int32_t pred = fc->ncoded ? predict(fc, i) : param(fc, &fc->key, i);
        res[i] = parke_rc_dec_sint(d, &fc->ctx[i], fc->last_res[i]);
        int64_t v = (int64_t)pred + res[i];
        if (v < fc->lo[i] || v > fc->hi[i])
            return PARKE_ERR_DATA;
        set_param(fc, q, i, (int32_t)v);
    }
    update(fc, q, res);
    return 0;
}

static int write_group(ParkeFrameCoder *fc, ParkeRangeEncoder *e, const ParkeMsgFrames *m,
                       uint32_t *states)
{
    for (int i = 0; i < m->count; i++) {
        if (i == 0 && m->absolute)
            reset(fc);
        else {
            parke_rc_enc_bit(e, &fc->skip_ctx[fc->last_skipped], m->skipped[i]);
            fc->last_skipped = m->skipped[i];
        }
        if (!m->skipped[i])
            write_frame(fc, e, &m->frame[i]);
        if (states)
            states[i] = parke_rc_enc_state(e);
    }
    return 0;
}

int parke_msg_frames_write(ParkeBitWriter *bw, ParkeFrameCoder *fc, uint32_t timestamp,
                           const ParkeMsgFrames *m, uint32_t *states)
{
    if (!bw || !fc || parke_msg_frames_check(m, &fc->sh) < 0)
        return PARKE_ERR(EINVAL);
    if (!m->absolute && (!fc->synced || timestamp != fc->next_timestamp))
        return PARKE_ERR(EINVAL);
    /* Work on a copy: a group that does not fit leaves the coder as it was. */
    ParkeFrameCoder t = *fc;
    parke_bw_put_u(bw, 1, m->absolute);
    parke_bw_put_u(bw, 6, m->count - 1u);
    parke_bw_put_u(bw, 1, 0);
    uint8_t *tail;
    size_t room = parke_bw_tail(bw, &tail);
    ParkeRangeEncoder e;
    parke_rc_enc_init(&e, tail, room);
    write_group(&t, &e, m, states);
    int n = parke_rc_enc_finish(&e);
    if (n < 0)
        return n;
    parke_bw_commit(bw, (size_t)n);
    int ret = parke_bw_finish(bw);
    if (ret < 0)
        return ret;
    t.next_timestamp = timestamp + m->count;
    *fc = t;
    return ret;
}

static int read_group(ParkeFrameCoder *fc, ParkeRangeDecoder *d, ParkeMsgFrames *m,
                      uint32_t *states)
{
    for (int i = 0; i < m->count; i++) {
        if (i == 0 && m->absolute) {
            reset(fc);
            m->skipped[i] = 0;
        } else {
            m->skipped[i] = (uint8_t)parke_rc_dec_bit(d, &fc->skip_ctx[fc->last_skipped]);
            fc->last_skipped = m->skipped[i];
        }
        if (m->skipped[i])
            memset(&m->frame[i], 0, sizeof(m->frame[i]));
        else if (read_frame(fc, d, &m->frame[i]) < 0)
            return PARKE_ERR_DATA;
        if (states)
            states[i] = parke_rc_dec_state(d);
    }
    return parke_rc_dec_finish(d);
}

int parke_msg_frames_parse(ParkeBitReader *br, ParkeFrameCoder *fc, uint32_t timestamp,
                           ParkeMsgFrames *m, uint32_t *states)
{
    if (!br || !fc || !m)
        return PARKE_ERR(EINVAL);
    memset(m, 0, sizeof(*m));
    m->absolute = (uint8_t)parke_br_get_u(br, 1);
    m->count = (uint8_t)(parke_br_get_u(br, 6) + 1);
    uint32_t reserved = parke_br_get_u(br, 1);
    int ret = parke_br_status(br);
    if (ret == 0 && reserved)
        ret = PARKE_ERR_UNSUPPORTED;
    if (ret == 0 && !m->absolute && (!fc->synced || timestamp != fc->next_timestamp))
        ret = PARKE_ERR(EAGAIN);
    const uint8_t *tail;
    size_t size = parke_br_tail(br, &tail);
    ParkeRangeDecoder d;
    ParkeQuantParams before;
    parke_frame_coder_last(fc, &before);
    if (ret == 0) {
        parke_rc_dec_init(&d, tail, size);
        ret = read_group(fc, &d, m, states);
    }
    if (ret == 0)
        parke_msg_frames_fill_skipped(&fc->sh, &before, m);
    if (ret < 0) {
        fc->synced = 0;
        return ret;
    }
    fc->next_timestamp = timestamp + m->count;
    return 0;
}
