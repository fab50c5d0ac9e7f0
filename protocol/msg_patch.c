/* texture_patch() (docs/bitstream.md, 5.10): the parameters of the frame a
 * second texture was taken at, its rectangle in the frame and the coded
 * picture. */
#include <string.h>

#include "parke/common.h"
#include "syntax.h"

int parke_msg_texture_patch_check(const ParkeMsgTexturePatch *m, const ParkeSequenceHeader *sh)
{
    if (!m || !sh)
        return PARKE_ERR(EINVAL);
    if (m->patch_flags)
        return PARKE_ERR_UNSUPPORTED;
    if (m->codec_id != PARKE_TEXTURE_AV1 && m->codec_id != PARKE_TEXTURE_PNG)
        return PARKE_ERR_UNSUPPORTED;
    if (m->patch_w < PARKE_MIN_FRAME_SIZE || m->patch_w > PARKE_MAX_FRAME_SIZE ||
        m->patch_h < PARKE_MIN_FRAME_SIZE || m->patch_h > PARKE_MAX_FRAME_SIZE ||
        m->size < 1 || m->size > PARKE_MAX_PATCH_BYTES)
        return PARKE_ERR_LIMIT;
    /* even corner: the chroma rectangle starts at (patch_x / 2, patch_y / 2) */
    if ((m->patch_x & 1) || (m->patch_y & 1) || m->patch_x + m->patch_w > sh->frame_width ||
        m->patch_y + m->patch_h > sh->frame_height)
        return PARKE_ERR_DATA;
    return parke_quant_params_check(sh, &m->params);
}

int parke_msg_texture_patch_write(ParkeBitWriter *bw, const ParkeMsgTexturePatch *m,
                                  const ParkeSequenceHeader *sh)
{
    if (!bw || parke_msg_texture_patch_check(m, sh) < 0 || !m->data)
        return PARKE_ERR(EINVAL);
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++)
        parke_bw_put_se(bw, m->params.pose[i]);
    for (int i = 0; i < sh->num_aus; i++)
        parke_bw_put_se(bw, m->params.au[i]);
    parke_bw_put_u(bw, 16, m->patch_x);
    parke_bw_put_u(bw, 16, m->patch_y);
    parke_bw_put_u(bw, 16, m->patch_w);
    parke_bw_put_u(bw, 16, m->patch_h);
    parke_bw_put_u(bw, 8, m->codec_id);
    parke_bw_put_u(bw, 8, m->patch_flags);
    parke_bw_align(bw);
    parke_bw_put_bytes(bw, m->data, m->size);
    return parke_bw_finish(bw);
}

int parke_msg_texture_patch_parse(ParkeBitReader *br, ParkeMsgTexturePatch *m,
                                  const ParkeSequenceHeader *sh)
{
    if (!br || !m || !sh)
        return PARKE_ERR(EINVAL);
    memset(m, 0, sizeof(*m));
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++)
        m->params.pose[i] = parke_br_get_se(br);
    for (int i = 0; i < sh->num_aus; i++)
        m->params.au[i] = parke_br_get_se(br);
    m->patch_x = (uint16_t)parke_br_get_u(br, 16);
    m->patch_y = (uint16_t)parke_br_get_u(br, 16);
    m->patch_w = (uint16_t)parke_br_get_u(br, 16);
    m->patch_h = (uint16_t)parke_br_get_u(br, 16);
    m->codec_id = (uint8_t)parke_br_get_u(br, 8);
    m->patch_flags = (uint8_t)parke_br_get_u(br, 8);
    parke_br_align(br);
    if (parke_br_status(br) < 0)
        return PARKE_ERR_DATA;
    m->size = parke_br_tail(br, &m->data);
    return parke_msg_texture_patch_check(m, sh);
}
