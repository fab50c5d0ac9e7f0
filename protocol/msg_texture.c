/* keyframe_texture() (docs/bitstream.md, 5.4) and the small messages
 * face_lost() (5.7); face_found() and end_of_stream() are empty. */
#include <string.h>

#include "parke/common.h"
#include "syntax.h"

int parke_msg_keyframe_texture_check(const ParkeMsgKeyframeTexture *m,
                                     const ParkeSequenceHeader *sh)
{
    if (!m || !sh)
        return PARKE_ERR(EINVAL);
    if (m->codec_id != PARKE_TEXTURE_AV1 && m->codec_id != PARKE_TEXTURE_PNG)
        return PARKE_ERR_UNSUPPORTED;
    if (m->width < PARKE_MIN_FRAME_SIZE || m->width > PARKE_MAX_FRAME_SIZE ||
        m->height < PARKE_MIN_FRAME_SIZE || m->height > PARKE_MAX_FRAME_SIZE)
        return PARKE_ERR_LIMIT;
    if (m->width != sh->crop_w || m->height != sh->crop_h)
        return PARKE_ERR_DATA;
    if (m->size < 1 || m->size > PARKE_MAX_TEXTURE_BYTES)
        return PARKE_ERR_LIMIT;
    return 0;
}

int parke_msg_keyframe_texture_write(ParkeBitWriter *bw, const ParkeMsgKeyframeTexture *m,
                                     const ParkeSequenceHeader *sh)
{
    if (!bw || parke_msg_keyframe_texture_check(m, sh) < 0 || !m->data)
        return PARKE_ERR(EINVAL);
    parke_bw_put_u(bw, 8, m->codec_id);
    parke_bw_put_u(bw, 16, m->width);
    parke_bw_put_u(bw, 16, m->height);
    parke_bw_put_bytes(bw, m->data, m->size);
    return parke_bw_finish(bw);
}

int parke_msg_keyframe_texture_parse(ParkeBitReader *br, ParkeMsgKeyframeTexture *m,
                                     const ParkeSequenceHeader *sh)
{
    if (!br || !m || !sh)
        return PARKE_ERR(EINVAL);
    memset(m, 0, sizeof(*m));
    m->codec_id = (uint8_t)parke_br_get_u(br, 8);
    m->width = (uint16_t)parke_br_get_u(br, 16);
    m->height = (uint16_t)parke_br_get_u(br, 16);
    if (parke_br_status(br) < 0)
        return PARKE_ERR_DATA;
    m->size = parke_br_tail(br, &m->data);
    return parke_msg_keyframe_texture_check(m, sh);
}

int parke_msg_face_lost_write(ParkeBitWriter *bw, const ParkeMsgFaceLost *m)
{
    if (!bw || !m || m->reason > PARKE_FACE_LOST_MANY_FACES)
        return PARKE_ERR(EINVAL);
    parke_bw_put_u(bw, 8, m->reason);
    return parke_bw_finish(bw);
}

int parke_msg_face_lost_parse(ParkeBitReader *br, ParkeMsgFaceLost *m)
{
    if (!br || !m)
        return PARKE_ERR(EINVAL);
    m->reason = (uint8_t)parke_br_get_u(br, 8);
    if (parke_br_status(br) < 0)
        return PARKE_ERR_DATA;
    if (m->reason > PARKE_FACE_LOST_MANY_FACES)
        m->reason = PARKE_FACE_LOST_UNKNOWN;
    return 0;
}
