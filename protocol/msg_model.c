/* specific_model() (docs/bitstream.md, 5.3): keyframe parameters in
 * Exp-Golomb, then the vertex residuals range coded, one context set per
 * axis, each residual's contexts selected by the previous vertex's residual
 * on the same axis. */
#include <string.h>

#include "parke/common.h"
#include "syntax.h"

int parke_msg_specific_model_check(const ParkeMsgSpecificModel *m, const ParkeSequenceHeader *sh,
                                   uint32_t generic_vertices)
{
    if (!m || !sh)
        return PARKE_ERR(EINVAL);
    if (m->num_vertices > PARKE_MAX_VERTICES)
        return PARKE_ERR_LIMIT;
    if (m->num_vertices != generic_vertices)
        return PARKE_ERR_DATA;
    int ret = parke_quant_params_check(sh, &m->keyframe);
    if (ret < 0)
        return ret;
    int64_t lim = PARKE_MAX_VERTEX_OFFSET / (int64_t)(sh->vertex_step ? sh->vertex_step : 1);
    for (uint32_t i = 0; i < m->num_vertices; i++) {
        const ParkeVec3i *r = &m->residual[i];
        if (r->x < -lim || r->x > lim || r->y < -lim || r->y > lim || r->z < -lim || r->z > lim)
            return PARKE_ERR_LIMIT;
    }
    return 0;
}

int parke_msg_specific_model_write(ParkeBitWriter *bw, const ParkeMsgSpecificModel *m,
                                   const ParkeSequenceHeader *sh, uint32_t generic_vertices)
{
    if (!bw || parke_msg_specific_model_check(m, sh, generic_vertices) < 0)
        return PARKE_ERR(EINVAL);
    parke_bw_put_u(bw, 16, m->num_vertices);
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++)
        parke_bw_put_se(bw, m->keyframe.pose[i]);
    for (int i = 0; i < sh->num_aus; i++)
        parke_bw_put_se(bw, m->keyframe.au[i]);
    uint8_t *tail;
    size_t room = parke_bw_tail(bw, &tail);
    ParkeRangeEncoder e;
    ParkeSintCtx ctx[3];
    for (int a = 0; a < 3; a++)
        parke_sint_ctx_init(&ctx[a]);
    parke_rc_enc_init(&e, tail, room);
    ParkeVec3i prev = { 0, 0, 0 };
    for (uint32_t i = 0; i < m->num_vertices; i++) {
        const ParkeVec3i *r = &m->residual[i];
        parke_rc_enc_sint(&e, &ctx[0], prev.x, r->x);
        parke_rc_enc_sint(&e, &ctx[1], prev.y, r->y);
        parke_rc_enc_sint(&e, &ctx[2], prev.z, r->z);
        prev = *r;
    }
    int n = parke_rc_enc_finish(&e);
    if (n < 0)
        return n;
    parke_bw_commit(bw, (size_t)n);
    return parke_bw_finish(bw);
}

int parke_msg_specific_model_parse(ParkeBitReader *br, ParkeMsgSpecificModel *m,
                                   const ParkeSequenceHeader *sh, uint32_t generic_vertices)
{
    if (!br || !m || !sh)
        return PARKE_ERR(EINVAL);
    memset(&m->keyframe, 0, sizeof(m->keyframe));
    m->num_vertices = parke_br_get_u(br, 16);
    if (m->num_vertices > PARKE_MAX_VERTICES)
        return PARKE_ERR_LIMIT;
    if (m->num_vertices != generic_vertices)
        return PARKE_ERR_DATA;
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++)
        m->keyframe.pose[i] = parke_br_get_se(br);
    for (int i = 0; i < sh->num_aus; i++)
        m->keyframe.au[i] = parke_br_get_se(br);
    if (parke_br_status(br) < 0)
        return PARKE_ERR_DATA;
    const uint8_t *tail;
    size_t size = parke_br_tail(br, &tail);
    ParkeRangeDecoder d;
    ParkeSintCtx ctx[3];
    for (int a = 0; a < 3; a++)
        parke_sint_ctx_init(&ctx[a]);
    parke_rc_dec_init(&d, tail, size);
    ParkeVec3i prev = { 0, 0, 0 };
    for (uint32_t i = 0; i < m->num_vertices; i++) {
        ParkeVec3i *r = &m->residual[i];
        r->x = parke_rc_dec_sint(&d, &ctx[0], prev.x);
        r->y = parke_rc_dec_sint(&d, &ctx[1], prev.y);
        r->z = parke_rc_dec_sint(&d, &ctx[2], prev.z);
        prev = *r;
    }
    if (parke_rc_dec_finish(&d) < 0)
        return PARKE_ERR_DATA;
    return parke_msg_specific_model_check(m, sh, generic_vertices);
}
