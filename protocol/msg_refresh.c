/* refresh_request (docs/bitstream.md 5.9): the receiver asks the sender for
 * a sync point or for the whole setup over the back channel. */
#include "parke/common.h"
#include "syntax.h"

#define KNOWN_NEED (PARKE_REFRESH_SYNC | PARKE_REFRESH_SETUP)

int parke_msg_refresh_request_write(ParkeBitWriter *bw, const ParkeMsgRefreshRequest *m)
{
    if (!bw || !m || m->need == 0 || (m->need & ~KNOWN_NEED))
        return PARKE_ERR(EINVAL);
    parke_bw_put_u(bw, 8, m->need);
    parke_bw_put_u(bw, 32, m->last_frame);
    return parke_bw_finish(bw);
}

int parke_msg_refresh_request_parse(ParkeBitReader *br, ParkeMsgRefreshRequest *m)
{
    if (!br || !m)
        return PARKE_ERR(EINVAL);
    m->need = (uint8_t)(parke_br_get_u(br, 8) & KNOWN_NEED);
    m->last_frame = parke_br_get_u(br, 32);
    if (parke_br_status(br) < 0 || m->need == 0)
        return PARKE_ERR_DATA;
    return 0;
}
