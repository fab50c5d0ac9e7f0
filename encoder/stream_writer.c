/* Stream writer set-up: the sequence header, the specific model as quantised
 * residuals, the keyframe texture, and the encoder's model of the receiver
 * built from exactly what those messages make a decoder hold. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixed.h"
#include "keyframe_place.h"
#include "md5.h"
#include "packet.h"
#include "parke/decoder.h"
#include "project.h"
#include "state_hash.h"
#include "stream_internal.h"
#include "texture.h"

void parke_stream_writer_default_settings(ParkeStreamSettings *s)
{
    memset(s, 0, sizeof(*s));
    parke_texture_default_settings(&s->texture);
    s->group_frames = 10;
    s->absolute_interval = 50;
    s->code_every = 1;
}

/* Keep a copy of a setup message so that it can be repeated. */
static int keep(ParkeStreamWriter *w, int i, const uint8_t *msg, size_t size)
{
    free(w->setup_msg[i]);
    w->setup_msg[i] = malloc(size ? size : 1);
    if (!w->setup_msg[i])
        return PARKE_ERR(ENOMEM);
    memcpy(w->setup_msg[i], msg, size);
    w->setup_size[i] = size;
    return 0;
}

int parke_stream_send(ParkeStreamWriter *w, uint8_t type, uint32_t timestamp,
                      const uint8_t *msg, size_t size, uint64_t *counter)
{
    ParkeFragmenter f;
    uint8_t buf[PARKE_PACKET_MAX];
    int ret = parke_fragmenter_init(&f, type, w->s.stream_id, timestamp, &w->seq, msg, size);
    while (ret >= 0 && (ret = parke_fragmenter_next(&f, buf, sizeof(buf))) > 0) {
        w->stats.packets++;
        if (counter)
            *counter += (uint64_t)ret;
        ret = w->packet(w->opaque, buf, (size_t)ret);
    }
    if (ret < 0)
        w->failed = ret;
    return ret;
}

/* Send a setup message (from the next frame on) and keep it: repeat_setup
 * repeats the setup in force. */
static int send_setup(ParkeStreamWriter *w, uint8_t type, const uint8_t *msg, size_t size)
{
    int ret = keep(w, type - PARKE_PKT_SEQUENCE_HEADER, msg, size);
    if (ret < 0)
        return w->failed = ret;
    return parke_stream_send(w, type, w->next_frame, msg, size, &w->stats.setup_bytes);
}

uint64_t parke_stream_hash(const ParkeStreamWriter *w)
{
    ParkeReceiverState st = {
        .sh = &w->sh, .specific = w->specific, .keyframe_md5 = w->keyframe_md5,
        .fc = &w->fc, .shown = &w->shown, .rc_state = w->rc_state,
    };
    return parke_receiver_state_hash(&st);
}

static int check_settings(const ParkeStreamSettings *s)
{
    return s->group_frames < 1 || s->group_frames > PARKE_MAX_GROUP_FRAMES ||
           s->absolute_interval < 0 || s->code_every < 1 ||
           s->code_every > PARKE_MAX_GROUP_FRAMES || (s->seq_flags & ~PARKE_SEQ_FLAGS_KNOWN) ||
           s->focal_q16 < 0 || s->vertex_step < 0 ? PARKE_ERR(EINVAL) : 0;
}

static int make_header(ParkeStreamWriter *w, const ParkeStreamInput *in)
{
    ParkeSequenceHeader *sh = &w->sh;
    parke_sequence_header_default(sh, in->keyframe->w, in->keyframe->h, in->key_pose.scale);
    sh->frame_rate_num = (uint16_t)in->rate_num;
    sh->frame_rate_den = (uint16_t)in->rate_den;
    sh->focal_length = (uint32_t)w->s.focal_q16;
    if (w->s.vertex_step)
        sh->vertex_step = (uint32_t)w->s.vertex_step;
    snprintf(sh->model_name, sizeof(sh->model_name), "%s", in->generic->name);
    sh->model_version = in->generic->version;
    w->nau_model = parke_model_num_aus(in->generic);
    sh->num_aus = (uint8_t)(w->nau_model < PARKE_MAX_AUS ? w->nau_model : PARKE_MAX_AUS);
    for (int j = 0; j < sh->num_aus; j++)
        sh->au_unit[j] = (uint8_t)j;
    sh->flags = w->s.seq_flags;
    if (sh->flags & PARKE_SEQ_FLAG_BODY) {
        sh->body_step[0] = sh->body_step[1] = 1 << 15;   /* 0.5 px */
        sh->body_step[2] = 256;                          /* 1/256 */
    }
    if (sh->flags & PARKE_SEQ_FLAG_NECK)
        sh->body_step[3] = sh->body_step[4] = 1 << 16;   /* 1 px */
    if (sh->flags & PARKE_SEQ_FLAG_KNOTS) {
        sh->knot_count = (uint8_t)(w->s.knots ? w->s.knots : PARKE_STREAM_KNOTS);
        sh->knot_step = 1 << 16;                         /* 1 px */
    }
    if (sh->flags & PARKE_SEQ_FLAG_SHADE) {
        /* docs/live-encoder.md "Shading": a gain step of 1/64, slopes of 1/64
         * over 64 px, one luma level */
        sh->shade_step[0] = 1024;
        sh->shade_step[1] = sh->shade_step[2] = 16;
        sh->shade_step[3] = 16;
    }
    if (w->s.crop_w) {
        if ((w->s.crop_x | w->s.crop_y) & 1 || w->s.crop_x < 0 || w->s.crop_y < 0 ||
            w->s.crop_w > 65535 || w->s.crop_h > 65535 || w->s.crop_x > 65535 || w->s.crop_y > 65535)
            return PARKE_ERR(EINVAL);
        sh->crop_x = (uint16_t)w->s.crop_x;
        sh->crop_y = (uint16_t)w->s.crop_y;
        sh->crop_w = (uint16_t)w->s.crop_w;
        sh->crop_h = (uint16_t)w->s.crop_h;
    }
    int ret = parke_sequence_header_check(sh);
    if (ret >= 0)
        ret = parke_sequence_header_check_model(sh, in->generic);
    return ret;
}

static void quantise(const ParkeStreamWriter *w, const ParkePose *pose, const int32_t *au_model,
                     ParkeQuantParams *q)
{
    int32_t au[PARKE_MAX_AUS] = { 0 };
    for (int j = 0; j < w->sh.num_aus; j++)
        au[j] = au_model ? au_model[w->sh.au_unit[j]] : 0;
    parke_quantise(&w->sh, pose, au, q);
}

static int send_header(ParkeStreamWriter *w)
{
    uint8_t buf[PARKE_PACKET_MAX_PAYLOAD];
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    int n = parke_msg_sequence_header_write(&bw, &w->sh);
    return n < 0 ? n : send_setup(w, PARKE_PKT_SEQUENCE_HEADER, buf, (size_t)n);
}

static int32_t residual(int32_t s, int32_t g, int32_t step, int32_t lim)
{
    int64_t r = parke_round_div((int64_t)s - g, step);
    return (int32_t)(r < -lim ? -lim : r > lim ? lim : r);
}

/* Residuals against the generic model; the receiver's model is rebuilt from
 * them, exactly as the decoder does. */
static int send_model(ParkeStreamWriter *w, const ParkeStreamInput *in, ParkeMsgSpecificModel *m)
{
    parke_model_free(&w->specific);
    int ret = parke_model_clone(in->generic, &w->specific);
    if (ret < 0)
        return ret;
    int32_t step = (int32_t)w->sh.vertex_step, lim = PARKE_MAX_VERTEX_OFFSET / step;
    m->num_vertices = in->generic->nverts;
    quantise(w, &in->key_pose, in->key_au, &m->keyframe);
    for (uint32_t v = 0; v < m->num_vertices; v++) {
        const ParkeVec3i *g = &in->generic->verts[v], *s = &in->specific->verts[v];
        ParkeVec3i *r = &m->residual[v];
        r->x = residual(s->x, g->x, step, lim);
        r->y = residual(s->y, g->y, step, lim);
        r->z = residual(s->z, g->z, step, lim);
        w->specific->verts[v].x = g->x + r->x * step;
        w->specific->verts[v].y = g->y + r->y * step;
        w->specific->verts[v].z = g->z + r->z * step;
    }
    size_t cap = 16 + (size_t)m->num_vertices * 3 * 10 + 64 * 10;
    uint8_t *buf = malloc(cap);
    if (!buf)
        return PARKE_ERR(ENOMEM);
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, cap);
    ret = parke_msg_specific_model_write(&bw, m, &w->sh, in->generic->nverts);
    if (ret >= 0)
        ret = send_setup(w, PARKE_PKT_SPECIFIC_MODEL, buf, (size_t)ret);
    free(buf);
    if (ret >= 0)
        ret = parke_frame_coder_init(&w->fc, &w->sh, &m->keyframe);
    return ret;
}

/* The crop rectangle of the keyframe (chroma at half the even offsets). */
static int cut_crop(const ParkeSequenceHeader *sh, const ParkePicture *pic, ParkePicture *crop)
{
    int ret = parke_picture_alloc(crop, sh->crop_w, sh->crop_h);
    for (int p = 0; p < 3 && ret >= 0; p++) {
        int cw = p ? (crop->w + 1) / 2 : crop->w, ch = p ? (crop->h + 1) / 2 : crop->h;
        int sw = p ? (pic->w + 1) / 2 : pic->w;
        int x0 = p ? sh->crop_x >> 1 : sh->crop_x, y0 = p ? sh->crop_y >> 1 : sh->crop_y;
        int n = cw < sw - x0 ? cw : sw - x0;
        for (int y = 0; y < ch; y++)
            memcpy(crop->data[p] + y * crop->stride[p], pic->data[p] + (y0 + y) * pic->stride[p] + x0,
                   (size_t)n);
    }
    return ret;
}

/* Code the keyframe crop, and decode and place it as the receiver will. */
static int send_texture(ParkeStreamWriter *w, const ParkePicture *pic, char *err, size_t errlen)
{
    uint8_t *data = NULL, *buf = NULL;
    size_t size = 0;
    ParkePicture crop = { 0 }, dec = { 0 };
    int ret = cut_crop(&w->sh, pic, &crop);
    if (ret >= 0)
        ret = parke_texture_encode(&crop, &w->s.texture, &data, &size, err, errlen);
    ParkeMsgKeyframeTexture t = { .codec_id = (uint8_t)w->s.texture.codec, .width = w->sh.crop_w,
                                  .height = w->sh.crop_h, .data = data, .size = size };
    size_t cap = size + 16;
    if (ret >= 0 && !(buf = malloc(cap)))
        ret = PARKE_ERR(ENOMEM);
    ParkeBitWriter bw;
    if (ret >= 0) {
        parke_bw_init(&bw, buf, cap);
        ret = parke_msg_keyframe_texture_write(&bw, &t, &w->sh);
        if (ret < 0)
            snprintf(err, errlen, "the keyframe texture does not fit the bitstream (%zu bytes)", size);
    }
    if (ret >= 0)
        ret = send_setup(w, PARKE_PKT_KEYFRAME_TEXTURE, buf, (size_t)ret);
    if (ret >= 0)
        ret = parke_texture_decode(t.codec_id, data, size, t.width, t.height, &dec, err, errlen);
    parke_picture_free(&w->keyframe);
    if (ret >= 0 && (ret = parke_keyframe_place(&w->sh, &dec, &w->keyframe)) >= 0)
        parke_md5_picture(&w->keyframe, w->keyframe_md5);
    w->stats.texture_bytes += size;
    parke_picture_free(&crop);
    parke_picture_free(&dec);
    free(buf);
    free(data);
    return ret;
}

/* The receiver's renderer: its model, its keyframe, the dequantised
 * keyframe parameters (what dec_sequence.c does). */
static int setup_renderer(ParkeStreamWriter *w)
{
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    rs.body = (w->sh.flags & PARKE_SEQ_FLAG_BODY) != 0;
    ParkePose pose;
    int32_t au[PARKE_MAX_AUS], au_model[PARKE_MAX_UNITS] = { 0 };
    parke_dequantise(&w->sh, &w->fc.key, &pose, au);
    for (int j = 0; j < w->sh.num_aus; j++)
        au_model[w->sh.au_unit[j]] = au[j];
    int ret = w->renderer ? 0 : parke_renderer_create(&rs, &w->renderer);
    if (ret >= 0)
        ret = parke_renderer_set_keyframe(w->renderer, w->specific, &w->keyframe, &pose, au_model,
                                          w->nau_model, (int32_t)w->sh.focal_length);
    if (ret >= 0 && !w->recon.data[0])
        ret = parke_picture_alloc(&w->recon, w->sh.frame_width, w->sh.frame_height);
    return ret;
}

static int check_input(const ParkeStreamInput *in, char *err, size_t errlen)
{
    if (!in->generic || !in->specific || !in->keyframe || in->specific->nverts != in->generic->nverts) {
        snprintf(err, errlen, "the specific model is not made from the generic one");
        return PARKE_ERR(EINVAL);
    }
    if (in->rate_num < 1 || in->rate_num > 65535 || in->rate_den < 1 || in->rate_den > 65535) {
        snprintf(err, errlen, "frame rate %d/%d is not representable", in->rate_num, in->rate_den);
        return PARKE_ERR(EINVAL);
    }
    return 0;
}

/* The setup of one keyframe — the sequence header (when `header`), the
 * specific model and the texture — and the receiver's renderer for it; the
 * next group is absolute. */
static int send_keyframe(ParkeStreamWriter *w, const ParkeStreamInput *in, int header,
                         char *err, size_t errlen)
{
    ParkeMsgSpecificModel *m = malloc(sizeof(*m));
    int ret = m ? 0 : PARKE_ERR(ENOMEM);
    if (ret < 0)
        snprintf(err, errlen, "out of memory");
    else if ((header && (ret = send_header(w)) < 0) || (ret = send_model(w, in, m)) < 0)
        snprintf(err, errlen, "cannot write the specific model: %s", parke_strerror(ret));
    else if ((ret = send_texture(w, in->keyframe, err, errlen)) >= 0 &&
             (ret = setup_renderer(w)) < 0)
        snprintf(err, errlen, "cannot set up the renderer: %s", parke_strerror(ret));
    free(m);
    if (ret < 0)
        return w->failed = ret;
    w->shown = w->fc.key;
    w->need_absolute = 1;
    w->stats.keyframes++;
    return 0;
}

static int header_error(ParkeStreamWriter *w, const ParkeStreamInput *in, char *err, size_t errlen)
{
    snprintf(err, errlen, "the sequence header is out of range (frame size %dx%d, rate, "
             "crop %dx%d+%d+%d inside the frame with even offsets, model)", in->keyframe->w,
             in->keyframe->h, w->s.crop_w, w->s.crop_h, w->s.crop_x, w->s.crop_y);
    return PARKE_ERR(EINVAL);
}

int parke_stream_writer_open(ParkeStreamWriter **out, const ParkeStreamSettings *s,
                             const ParkeStreamInput *in, ParkePacketFn packet, void *opaque,
                             char *err, size_t errlen)
{
    snprintf(err, errlen, "invalid settings");
    if (!out || !s || !in || !packet || check_settings(s) < 0)
        return PARKE_ERR(EINVAL);
    *out = NULL;
    int ret = check_input(in, err, errlen);
    if (ret < 0)
        return ret;
    ParkeStreamWriter *w = calloc(1, sizeof(*w));
    if (!w) {
        snprintf(err, errlen, "out of memory");
        return PARKE_ERR(ENOMEM);
    }
    w->s = *s;
    w->packet = packet;
    w->opaque = opaque;
    if ((ret = make_header(w, in)) < 0)
        ret = header_error(w, in, err, errlen);
    else
        ret = send_keyframe(w, in, 1, err, errlen);
    if (ret < 0) {
        parke_stream_writer_close(&w);
        return ret;
    }
    *out = w;
    return 0;
}

/* Does the header in w->sh differ from the one sent (a new sequence)? */
static int header_changed(const ParkeStreamWriter *w)
{
    uint8_t buf[PARKE_PACKET_MAX_PAYLOAD];
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    int n = parke_msg_sequence_header_write(&bw, &w->sh);
    return n < 0 || (size_t)n != w->setup_size[0] || memcmp(buf, w->setup_msg[0], (size_t)n);
}

int parke_stream_writer_new_keyframe(ParkeStreamWriter *w, const ParkeStreamInput *in,
                                     const ParkeStreamSettings *s, char *err, size_t errlen)
{
    snprintf(err, errlen, "invalid arguments");
    if (!w || !in)
        return PARKE_ERR(EINVAL);
    if (w->failed) {
        snprintf(err, errlen, "the writer failed before: %s", parke_strerror(w->failed));
        return w->failed;
    }
    int ret = check_input(in, err, errlen);
    if (ret < 0)
        return ret;
    if (in->keyframe->w != w->sh.frame_width || in->keyframe->h != w->sh.frame_height ||
        in->rate_num != w->sh.frame_rate_num || in->rate_den != w->sh.frame_rate_den) {
        snprintf(err, errlen, "a new keyframe cannot change the frame size or rate");
        return PARKE_ERR(EINVAL);
    }
    ParkeStreamSettings old = w->s;
    ParkeSequenceHeader old_sh = w->sh;
    if (s) {
        w->s.texture = s->texture;
        w->s.crop_x = s->crop_x;
        w->s.crop_y = s->crop_y;
        w->s.crop_w = s->crop_w;
        w->s.crop_h = s->crop_h;
        w->s.vertex_step = s->vertex_step;
    }
    if (w->s.vertex_step < 0) {
        w->s = old;
        return PARKE_ERR(EINVAL);
    }
    if ((ret = make_header(w, in)) < 0) {
        ret = header_error(w, in, err, errlen);
        w->s = old;
        w->sh = old_sh;
        return ret;
    }
    int header = header_changed(w);
    ParkeSequenceHeader sh = w->sh;
    w->sh = old_sh;
    /* the frames so far belong to the old keyframe; a new sequence only
     * shows on the receiver from its absolute group, so a face absence is
     * ended first, which makes the receiver fill the frames up to here */
    if ((ret = parke_stream_flush(w)) < 0 || (ret = parke_stream_end_absence(w)) < 0) {
        snprintf(err, errlen, "%s", parke_strerror(ret));
        return ret;
    }
    w->sh = sh;
    parke_stream_drop_patch(w);     /* it belonged to the old keyframe */
    return send_keyframe(w, in, header, err, errlen);
}

void parke_stream_writer_close(ParkeStreamWriter **pw)
{
    if (!pw || !*pw)
        return;
    ParkeStreamWriter *w = *pw;
    parke_renderer_free(&w->renderer);
    parke_model_free(&w->specific);
    parke_picture_free(&w->keyframe);
    parke_picture_free(&w->recon);
    for (int i = 0; i < 3; i++)
        free(w->setup_msg[i]);
    parke_stream_drop_patch(w);
    free(w);
    *pw = NULL;
}

const ParkeStreamStats *parke_stream_writer_stats(const ParkeStreamWriter *w)
{
    return w ? &w->stats : NULL;
}

const ParkeSequenceHeader *parke_stream_writer_header(const ParkeStreamWriter *w)
{
    return w ? &w->sh : NULL;
}

int parke_stream_writer_repeat_setup(ParkeStreamWriter *w)
{
    if (!w)
        return PARKE_ERR(EINVAL);
    int ret = w->failed ? w->failed : parke_stream_flush(w);
    for (int i = 0; i < 3 && ret >= 0; i++)
        ret = parke_stream_send(w, (uint8_t)(PARKE_PKT_SEQUENCE_HEADER + i), w->next_frame,
                                w->setup_msg[i], w->setup_size[i], &w->stats.other_bytes);
    if (ret >= 0)
        ret = parke_stream_repeat_patch(w);   /* the repeated keyframe dropped it */
    /* a new model or keyframe desynchronises the receiver's frame coder */
    w->need_absolute = 1;
    return ret;
}

int parke_stream_writer_send_raw(ParkeStreamWriter *w, uint8_t type, const uint8_t *msg,
                                 size_t size)
{
    if (!w || (!msg && size))
        return PARKE_ERR(EINVAL);
    int ret = w->failed ? w->failed : parke_stream_flush(w);
    if (ret >= 0)
        ret = parke_stream_send(w, type, w->next_frame, msg, size, &w->stats.other_bytes);
    if (ret >= 0 && type >= PARKE_PKT_SEQUENCE_HEADER && type <= PARKE_PKT_KEYFRAME_TEXTURE)
        w->need_absolute = 1;
    return ret;
}
