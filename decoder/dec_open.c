/* Decoder settings, open/close and queries. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dec_internal.h"
#include "state_hash.h"

void parke_decoder_default_settings(ParkeDecoderSettings *s)
{
    memset(s, 0, sizeof(*s));
    s->max_frame_width = PARKE_MAX_FRAME_SIZE;
    s->max_frame_height = PARKE_MAX_FRAME_SIZE;
    s->max_message_size = 1u << 20;
    s->max_partials = 4;
    s->max_gap_frames = 7200;
    s->stream_id = -1;
}

static int check_settings(const ParkeDecoderSettings *s)
{
    if (s->max_frame_width < PARKE_MIN_FRAME_SIZE || s->max_frame_width > PARKE_MAX_FRAME_SIZE ||
        s->max_frame_height < PARKE_MIN_FRAME_SIZE || s->max_frame_height > PARKE_MAX_FRAME_SIZE ||
        s->max_message_size < PARKE_PACKET_MAX || s->max_message_size > PARKE_REASM_MAX_MESSAGE ||
        s->max_partials < 1 || s->max_partials > PARKE_REASM_MAX_PARTIALS ||
        s->max_gap_frames > (1u << 24) || s->stream_id < -1 || s->stream_id > 255)
        return PARKE_ERR(EINVAL);
    return 0;
}

int parke_decoder_open(ParkeDecoder **out, const ParkeDecoderSettings *s)
{
    if (!out)
        return PARKE_ERR(EINVAL);
    *out = NULL;
    ParkeDecoderSettings def;
    if (!s) {
        parke_decoder_default_settings(&def);
        s = &def;
    }
    if (check_settings(s) < 0)
        return PARKE_ERR(EINVAL);
    const ParkeModel *generic = s->model ? s->model : parke_model_builtin();
    if (!generic)
        return PARKE_ERR_DATA;
    ParkeDecoder *d = calloc(1, sizeof(*d));
    if (!d)
        return PARKE_ERR(ENOMEM);
    d->s = *s;
    d->generic = generic;
    d->stream_id = s->stream_id;
    ParkeReassemblerSettings rs;
    parke_reassembler_default_settings(&rs);
    rs.max_message_size = s->max_message_size;
    rs.max_partials = s->max_partials;
    ParkeRenderSettings ren;
    parke_render_default_settings(&ren);
    int ret = parke_reassembler_open(&d->reasm, &rs);
    if (ret >= 0)
        ret = parke_renderer_create(&ren, &d->renderer);
    if (ret >= 0 && !(d->msm = malloc(sizeof(*d->msm))))
        ret = PARKE_ERR(ENOMEM);
    if (ret < 0) {
        parke_decoder_close(&d);
        return ret;
    }
    *out = d;
    return 0;
}

void parke_decoder_close(ParkeDecoder **dec)
{
    if (!dec || !*dec)
        return;
    ParkeDecoder *d = *dec;
    parke_dec_reset_sequence(d);
    parke_reassembler_close(&d->reasm);
    parke_renderer_free(&d->renderer);
    parke_picture_free(&d->out);
    free(d->msm);
    free(d);
    *dec = NULL;
}

void parke_dec_log(ParkeDecoder *d, int level, const char *fmt, ...)
{
    char msg[sizeof(d->last_error)];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof(msg), fmt, ap);
    va_end(ap);
    if (level <= PARKE_LOG_WARNING)
        memcpy(d->last_error, msg, sizeof(msg));
    if (d->s.log)
        d->s.log(d->s.log_opaque, level, msg);
}

unsigned parke_decoder_status(const ParkeDecoder *d)
{
    if (!d)
        return 0;
    unsigned st = 0;
    if (d->have_seq)
        st |= PARKE_STATUS_HAVE_SEQUENCE;
    if (d->ready)
        st |= PARKE_STATUS_READY;
    if (d->ready && d->fc.synced)
        st |= PARKE_STATUS_SYNCED;
    if (d->poison)
        st |= PARKE_STATUS_POISONED;
    if (d->face_absent)
        st |= PARKE_STATUS_FACE_ABSENT;
    if (d->ended)
        st |= PARKE_STATUS_ENDED;
    return st;
}

const ParkeDecoderStats *parke_decoder_stats(const ParkeDecoder *d)
{
    return d ? &d->stats : NULL;
}

const char *parke_decoder_last_error(const ParkeDecoder *d)
{
    return d ? d->last_error : "";
}

uint64_t parke_decoder_state_hash(const ParkeDecoder *d)
{
    if (!d || !d->ready)
        return 0;
    ParkeReceiverState st = {
        .sh = &d->sh, .specific = d->specific, .keyframe_md5 = d->keyframe_md5,
        .fc = &d->fc, .shown = &d->shown, .rc_state = d->rc_state,
    };
    return parke_receiver_state_hash(&st);
}
