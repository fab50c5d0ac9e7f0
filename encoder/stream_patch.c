/* The texture patch of the stream writer (docs/bitstream.md 5.10): a
 * rectangle of a frame coded as a second texture, sent between two groups,
 * repeated with the setup, and given to the writer's model of the receiver
 * exactly as a decoder decodes it. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "packet.h"
#include "stream_internal.h"
#include "texture.h"

static int cut_rect(const ParkePicture *pic, const int rect[4], ParkePicture *crop)
{
    int ret = parke_picture_alloc(crop, rect[2], rect[3]);
    for (int p = 0; p < 3 && ret >= 0; p++) {
        int cw = p ? (rect[2] + 1) / 2 : rect[2], ch = p ? (rect[3] + 1) / 2 : rect[3];
        int x0 = p ? rect[0] / 2 : rect[0], y0 = p ? rect[1] / 2 : rect[1];
        for (int y = 0; y < ch; y++)
            memcpy(crop->data[p] + y * crop->stride[p], pic->data[p] + (y0 + y) * pic->stride[p] + x0,
                   (size_t)cw);
    }
    return ret;
}

/* The message: quantised parameters, rectangle, coded picture. */
static int write_patch(ParkeStreamWriter *w, const int rect[4], const ParkePose *pose,
                       const int32_t *au_model, int codec, const uint8_t *data, size_t size,
                       ParkeMsgTexturePatch *t, uint8_t **msg)
{
    int32_t au[PARKE_MAX_AUS] = { 0 };
    for (int j = 0; j < w->sh.num_aus; j++)
        au[j] = au_model ? au_model[w->sh.au_unit[j]] : 0;
    memset(t, 0, sizeof(*t));
    parke_quantise(&w->sh, pose, au, &t->params);
    t->patch_x = (uint16_t)rect[0];
    t->patch_y = (uint16_t)rect[1];
    t->patch_w = (uint16_t)rect[2];
    t->patch_h = (uint16_t)rect[3];
    t->codec_id = (uint8_t)codec;
    t->data = data;
    t->size = size;
    size_t cap = size + 64 + 10 * PARKE_MAX_PARAMS;
    if (!(*msg = malloc(cap)))
        return PARKE_ERR(ENOMEM);
    ParkeBitWriter bw;
    parke_bw_init(&bw, *msg, cap);
    return parke_msg_texture_patch_write(&bw, t, &w->sh);
}

/* The decoder's renderer gets the decoded picture at the dequantised
 * parameters (decoder/dec_patch.c). */
static int receiver_patch(ParkeStreamWriter *w, const ParkeMsgTexturePatch *t, char *err,
                          size_t errlen)
{
    ParkePicture dec;
    int ret = parke_texture_decode(t->codec_id, t->data, t->size, t->patch_w, t->patch_h, &dec,
                                   err, errlen);
    if (ret < 0)
        return ret;
    ParkePose pose;
    int32_t au[PARKE_MAX_AUS], au_model[PARKE_MAX_UNITS] = { 0 };
    parke_dequantise(&w->sh, &t->params, &pose, au);
    for (int j = 0; j < w->sh.num_aus; j++)
        au_model[w->sh.au_unit[j]] = au[j];
    ret = parke_renderer_set_patch(w->renderer, &dec, t->patch_x, t->patch_y, &pose, au_model,
                                   w->nau_model);
    parke_picture_free(&dec);
    return ret;
}

int parke_stream_writer_send_patch(ParkeStreamWriter *w, const ParkePicture *pic,
                                   const int rect[4], const ParkePose *pose,
                                   const int32_t *au_model, const ParkeTextureSettings *ts,
                                   char *err, size_t errlen)
{
    snprintf(err, errlen, "invalid arguments");
    if (!w || !pic || !rect || !pose || !ts || pic->w != w->sh.frame_width ||
        pic->h != w->sh.frame_height || rect[0] < 0 || rect[1] < 0 || (rect[0] | rect[1]) & 1 ||
        rect[2] < PARKE_MIN_FRAME_SIZE || rect[3] < PARKE_MIN_FRAME_SIZE ||
        rect[0] + rect[2] > pic->w || rect[1] + rect[3] > pic->h)
        return PARKE_ERR(EINVAL);
    int ret = w->failed ? w->failed : parke_stream_flush(w);
    uint8_t *data = NULL, *msg = NULL;
    size_t size = 0;
    ParkePicture crop = { 0 };
    ParkeMsgTexturePatch t;
    if (ret >= 0 && (ret = cut_rect(pic, rect, &crop)) >= 0)
        ret = parke_texture_encode(&crop, ts, &data, &size, err, errlen);
    int n = 0;
    if (ret >= 0 && (ret = n = write_patch(w, rect, pose, au_model, ts->codec, data, size, &t, &msg)) < 0)
        snprintf(err, errlen, "the patch does not fit the bitstream (%zu bytes)", size);
    if (ret >= 0 && (ret = receiver_patch(w, &t, err, errlen)) < 0 && ret != PARKE_ERR_DATA)
        snprintf(err, errlen, "the renderer cannot use the patch: %s", parke_strerror(ret));
    if (ret >= 0) {
        ret = parke_stream_send(w, PARKE_PKT_TEXTURE_PATCH, w->next_frame, msg, (size_t)n,
                                &w->stats.setup_bytes);
        w->stats.patch_bytes += size;
        free(w->patch_msg);
        w->patch_msg = msg;
        w->patch_size = (size_t)n;
        msg = NULL;
    }
    parke_picture_free(&crop);
    free(data);
    free(msg);
    return ret < 0 ? ret : 0;
}

int parke_stream_repeat_patch(ParkeStreamWriter *w)
{
    if (!w->patch_msg)
        return 0;
    return parke_stream_send(w, PARKE_PKT_TEXTURE_PATCH, w->next_frame, w->patch_msg,
                             w->patch_size, &w->stats.other_bytes);
}

void parke_stream_drop_patch(ParkeStreamWriter *w)
{
    free(w->patch_msg);
    w->patch_msg = NULL;
    w->patch_size = 0;
}
