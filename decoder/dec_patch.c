/* texture_patch (docs/bitstream.md 5.10): a second texture for the
 * renderer.  It needs the keyframe it belongs to: without one it is
 * ignored, and a new keyframe, model or sequence drops it (the renderer's
 * set_keyframe does). */
#include <stdio.h>

#include "dec_internal.h"
#include "project.h"
#include "texture.h"

/* A patch that cannot be used leaves the frames without one (no poison:
 * the keyframe alone still renders every frame). */
static int refuse_patch(ParkeDecoder *d, const ParkeMessage *m, int err, const char *why)
{
    parke_renderer_clear_patch(d->renderer);
    parke_dec_log(d, PARKE_LOG_WARNING, "packet seq %u (texture_patch, timestamp %u): %s (%s): refused",
                  m->seq, m->timestamp, why, parke_strerror(err));
    return err;
}

int parke_dec_texture_patch(ParkeDecoder *d, const ParkeMessage *m)
{
    if (!d->ready) {
        parke_dec_log(d, PARKE_LOG_DEBUG, "packet seq %u: texture_patch without a keyframe: ignored",
                      m->seq);
        return 0;
    }
    ParkeMsgTexturePatch t;
    ParkeBitReader br;
    parke_br_init(&br, m->data, m->size);
    int ret = parke_msg_texture_patch_parse(&br, &t, &d->sh);
    if (ret < 0)
        return refuse_patch(d, m, ret, ret == PARKE_ERR_UNSUPPORTED ? "unsupported codec or flags"
                                                                    : "invalid texture patch");
    ParkePicture pic;
    char err[160];
    if ((ret = parke_texture_decode(t.codec_id, t.data, t.size, t.patch_w, t.patch_h, &pic, err,
                                    sizeof(err))) < 0)
        return refuse_patch(d, m, ret, err);
    ParkePose pose;
    int32_t au[PARKE_MAX_AUS], au_model[PARKE_MAX_UNITS] = { 0 };
    parke_dequantise(&d->sh, &t.params, &pose, au);
    int nau = parke_model_num_aus(d->specific);
    for (int j = 0; j < d->sh.num_aus; j++)
        if (d->sh.au_unit[j] < nau)
            au_model[d->sh.au_unit[j]] = au[j];
    ret = parke_renderer_set_patch(d->renderer, &pic, t.patch_x, t.patch_y, &pose, au_model, nau);
    parke_picture_free(&pic);
    if (ret < 0)
        return refuse_patch(d, m, ret, "the renderer cannot use this patch");
    parke_dec_log(d, PARKE_LOG_INFO, "texture patch %ux%u at (%u, %u), %zu bytes", t.patch_w,
                  t.patch_h, t.patch_x, t.patch_y, t.size);
    return 0;
}
