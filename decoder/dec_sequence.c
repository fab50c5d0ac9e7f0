/* The pieces of a sequence (docs/bitstream.md 5.2-5.4): sequence header,
 * specific model, keyframe texture, and the renderer set up from them. */
#include <stdio.h>
#include <string.h>

#include "dec_internal.h"
#include "keyframe_place.h"
#include "md5.h"
#include "project.h"
#include "texture.h"

void parke_dec_reset_sequence(ParkeDecoder *d)
{
    d->have_seq = 0;
    d->seq_size = 0;
    parke_model_free(&d->specific);
    parke_picture_free(&d->keyframe);
    d->have_texture = 0;
    d->ready = 0;
    memset(&d->fc, 0, sizeof(d->fc));
    d->joined = 0;
    d->concealing = 0;
    d->face_absent = 0;
}

/* Refuse a message: log it with its packet and poison the sequence part. */
static int refuse(ParkeDecoder *d, const ParkeMessage *m, unsigned poison, int err,
                  const char *why)
{
    d->poison |= poison;
    d->ready = 0;
    parke_dec_log(d, PARKE_LOG_ERROR, "packet seq %u (%s, timestamp %u): %s (%s): refused",
                  m->seq, parke_packet_type_name(m->type), m->timestamp, why, parke_strerror(err));
    return err;
}

/* Model + keyframe -> renderer; the frame coder must wait for an absolute
 * group (2: a new model or keyframe desynchronises it). */
static int try_ready(ParkeDecoder *d, const ParkeMessage *m)
{
    d->ready = 0;
    parke_frame_coder_desync(&d->fc);
    if (!d->specific || !d->have_texture)
        return 0;
    ParkePose pose;
    int32_t au[PARKE_MAX_AUS], au_model[PARKE_MAX_UNITS] = { 0 };
    parke_dequantise(&d->sh, &d->key, &pose, au);
    int nau = parke_model_num_aus(d->specific);
    for (int j = 0; j < d->sh.num_aus; j++)
        if (d->sh.au_unit[j] < nau)
            au_model[d->sh.au_unit[j]] = au[j];
    int body = (d->sh.flags & PARKE_SEQ_FLAG_BODY) != 0, ret = 0;
    if (body != d->renderer_body) {   /* the body mode is a renderer setting (renderer.md §8.5) */
        ParkeRenderSettings rs;
        parke_render_default_settings(&rs);
        rs.body = body;
        ParkeRenderer *nr;
        if ((ret = parke_renderer_create(&rs, &nr)) < 0)
            return refuse(d, m, PARKE_DEC_POISON_INTERNAL, ret, "no renderer");
        parke_renderer_free(&d->renderer);
        d->renderer = nr;
        d->renderer_body = body;
    }
    ret = parke_renderer_set_keyframe(d->renderer, d->specific, &d->keyframe, &pose, au_model,
                                      nau, (int32_t)d->sh.focal_length);
    if (ret < 0)
        return refuse(d, m, PARKE_DEC_POISON_INTERNAL, ret, "the renderer cannot use this keyframe");
    d->poison &= ~(unsigned)PARKE_DEC_POISON_INTERNAL;
    d->ready = 1;
    return 0;
}

int parke_dec_sequence_header(ParkeDecoder *d, const ParkeMessage *m)
{
    if (d->have_seq && m->size == d->seq_size && !memcmp(m->data, d->seq_bytes, m->size))
        return 0;   /* a repetition for late joiners: changes nothing */
    ParkeSequenceHeader sh;
    ParkeBitReader br;
    parke_br_init(&br, m->data, m->size);
    if (m->size > sizeof(d->seq_bytes))     /* cannot be: the type is never fragmented */
        return refuse(d, m, PARKE_DEC_POISON_SEQUENCE, PARKE_ERR_DATA, "oversized sequence header");
    int had = d->have_seq || d->joined;
    parke_dec_reset_sequence(d);
    int ret = parke_msg_sequence_header_parse(&br, &sh);
    if (ret < 0)
        return refuse(d, m, PARKE_DEC_POISON_SEQUENCE, ret, "invalid sequence header");
    if (sh.frame_width > d->s.max_frame_width || sh.frame_height > d->s.max_frame_height)
        return refuse(d, m, PARKE_DEC_POISON_SEQUENCE, PARKE_ERR_LIMIT,
                      "frame size past the decoder's limit");
    if ((ret = parke_sequence_header_check_model(&sh, d->generic)) < 0)
        return refuse(d, m, PARKE_DEC_POISON_SEQUENCE, ret,
                      ret == PARKE_ERR_UNSUPPORTED ? "unknown head model name or version"
                                                   : "an au_unit that is not an action unit of the model");
    d->sh = sh;
    d->have_seq = 1;
    d->ended = 0;
    memcpy(d->seq_bytes, m->data, m->size);
    d->seq_size = m->size;
    d->poison = 0;
    d->nevents = 0;
    if (had)
        parke_dec_event(d, 0, PARKE_EVENT_NEW_SEQUENCE, 0);
    parke_dec_log(d, PARKE_LOG_INFO, "sequence %ux%u at %u/%u fps, %u AUs, model %s v%u",
                  sh.frame_width, sh.frame_height, sh.frame_rate_num, sh.frame_rate_den,
                  sh.num_aus, sh.model_name, sh.model_version);
    return 0;
}

/* specific = generic + residual * vertex_step (5.3), exact in 32 bits. */
static int build_specific(ParkeDecoder *d)
{
    ParkeModel *s;
    int ret = parke_model_clone(d->generic, &s);
    if (ret < 0)
        return ret;
    int32_t step = (int32_t)d->sh.vertex_step;
    for (uint32_t v = 0; v < s->nverts; v++) {
        s->verts[v].x += d->msm->residual[v].x * step;
        s->verts[v].y += d->msm->residual[v].y * step;
        s->verts[v].z += d->msm->residual[v].z * step;
    }
    parke_model_free(&d->specific);
    d->specific = s;
    return 0;
}

int parke_dec_specific_model(ParkeDecoder *d, const ParkeMessage *m)
{
    if (!d->have_seq)
        return refuse(d, m, PARKE_DEC_POISON_MODEL, PARKE_ERR_DATA, "no sequence header before it");
    ParkeBitReader br;
    parke_br_init(&br, m->data, m->size);
    parke_model_free(&d->specific);
    int ret = parke_msg_specific_model_parse(&br, d->msm, &d->sh, d->generic->nverts);
    if (ret < 0)
        return refuse(d, m, PARKE_DEC_POISON_MODEL, ret,
                      ret == PARKE_ERR_LIMIT ? "vertex count or residual past the limits"
                                             : "invalid specific model");
    if ((ret = build_specific(d)) < 0)
        return refuse(d, m, PARKE_DEC_POISON_MODEL, ret, "cannot build the specific model");
    d->key = d->msm->keyframe;
    if ((ret = parke_frame_coder_init(&d->fc, &d->sh, &d->key)) < 0)
        return refuse(d, m, PARKE_DEC_POISON_MODEL, PARKE_ERR_DATA, "invalid keyframe parameters");
    d->poison &= ~(unsigned)PARKE_DEC_POISON_MODEL;
    return try_ready(d, m);
}

/* The decoded crop, placed into a black frame (docs/bitstream.md 5.4). */
static int place_keyframe(ParkeDecoder *d, const ParkePicture *crop)
{
    parke_picture_free(&d->keyframe);
    int ret = parke_keyframe_place(&d->sh, crop, &d->keyframe);
    if (ret >= 0)
        parke_md5_picture(&d->keyframe, d->keyframe_md5);
    return ret;
}

int parke_dec_keyframe_texture(ParkeDecoder *d, const ParkeMessage *m)
{
    if (!d->have_seq)
        return refuse(d, m, PARKE_DEC_POISON_TEXTURE, PARKE_ERR_DATA, "no sequence header before it");
    d->have_texture = 0;
    ParkeMsgKeyframeTexture t;
    ParkeBitReader br;
    parke_br_init(&br, m->data, m->size);
    int ret = parke_msg_keyframe_texture_parse(&br, &t, &d->sh);
    if (ret < 0)
        return refuse(d, m, PARKE_DEC_POISON_TEXTURE, ret,
                      ret == PARKE_ERR_UNSUPPORTED ? "unsupported texture codec"
                                                   : "invalid keyframe texture");
    ParkePicture crop;
    char err[160];
    if ((ret = parke_texture_decode(t.codec_id, t.data, t.size, t.width, t.height, &crop, err,
                                    sizeof(err))) < 0)
        return refuse(d, m, PARKE_DEC_POISON_TEXTURE, ret, err);
    ret = place_keyframe(d, &crop);
    parke_picture_free(&crop);
    if (ret < 0)
        return refuse(d, m, PARKE_DEC_POISON_TEXTURE, ret, "cannot hold the keyframe");
    d->have_texture = 1;
    d->poison &= ~(unsigned)PARKE_DEC_POISON_TEXTURE;
    return try_ready(d, m);
}
