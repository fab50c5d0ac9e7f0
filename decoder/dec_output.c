/* receive_frame: repeated frames first (they come before the queued group
 * in time), then the queued frames, each drawn by the renderer. */
#include <string.h>

#include "dec_internal.h"
#include "project.h"

static unsigned take_events(ParkeDecoder *d, uint32_t number, int *reason)
{
    unsigned bits = 0;
    int kept = 0;
    for (int i = 0; i < d->nevents; i++) {
        ParkeDecEvent *e = &d->events[i];
        if ((int32_t)(number - e->at) >= 0) {
            bits |= e->bits;
            if (e->bits & PARKE_EVENT_FACE_LOST)
                *reason = e->reason;
        } else {
            d->events[kept++] = *e;
        }
    }
    d->nevents = kept;
    return bits;
}

static int draw(ParkeDecoder *d, const ParkeDecSlot *s)
{
    if (d->out.w != d->sh.frame_width || d->out.h != d->sh.frame_height) {
        parke_picture_free(&d->out);
        int ret = parke_picture_alloc(&d->out, d->sh.frame_width, d->sh.frame_height);
        if (ret < 0)
            return ret;
    }
    ParkePose pose;
    int32_t au[PARKE_MAX_AUS], au_model[PARKE_MAX_UNITS] = { 0 };
    parke_dequantise(&d->sh, &s->q, &pose, au);
    int nau = parke_model_num_aus(d->specific);
    for (int j = 0; j < d->sh.num_aus; j++)
        if (d->sh.au_unit[j] < nau)
            au_model[d->sh.au_unit[j]] = au[j];
    if (d->renderer_body) {
        int32_t body[PARKE_BODY_PARAMS];
        parke_dequantise_body(&d->sh, &s->q, body);   /* the neck offset 0 without NECK */
        int ret = parke_renderer_set_body(d->renderer, body);
        if (ret >= 0)
            ret = parke_renderer_set_neck(d->renderer, body + PARKE_BODY_COMPONENTS);
        int32_t knot[PARKE_KNOT_PARAMS];
        int nk = parke_dequantise_knots(&d->sh, &s->q, knot);
        if (ret >= 0)
            ret = parke_renderer_set_knots(d->renderer, nk, knot);
        if (ret < 0)
            return ret;
    }
    int32_t shade[PARKE_SHADE_PARAMS];
    parke_dequantise_shade(&d->sh, &s->q, shade);
    int ret = parke_renderer_set_shade(d->renderer, shade);
    if (ret < 0)
        return ret;
    return parke_renderer_draw(d->renderer, &pose, au_model, nau, &d->out);
}

int parke_decoder_receive_frame(ParkeDecoder *d, ParkePicture *out, ParkeFrameInfo *info)
{
    if (!d || !out)
        return PARKE_ERR(EINVAL);
    ParkeFrameInfo fi = { 0 };
    if (d->gap_left) {
        fi.frame_number = d->gap_number++;
        fi.kind = d->gap_kind;
        d->gap_left--;
        if (fi.kind == PARKE_FRAME_FACE_ABSENT)
            d->stats.frames_face_absent++;
        else
            d->stats.frames_concealed++;
    } else if (d->qlen) {
        const ParkeDecSlot *s = &d->queue[d->qhead];
        int ret = d->ready ? draw(d, s) : PARKE_ERR(EINVAL);
        if (ret < 0)
            return ret;     /* only out of memory: the frame stays queued */
        d->qhead++;
        d->qlen--;
        fi.frame_number = s->number;
        fi.kind = s->kind;
        fi.rc_state = s->rc_state;
        d->shown = s->q;
        d->rc_state = s->rc_state;
        if (s->kind == PARKE_FRAME_DECODED)
            d->stats.frames_decoded++;
        else
            d->stats.frames_interpolated++;
    } else {
        return d->ended ? PARKE_ERR_EOF : PARKE_ERR(EAGAIN);
    }
    fi.events = take_events(d, fi.frame_number, &fi.face_lost_reason);
    fi.rate_num = d->sh.frame_rate_num;
    fi.rate_den = d->sh.frame_rate_den;
    *out = d->out;
    if (info)
        *info = fi;
    return 0;
}
