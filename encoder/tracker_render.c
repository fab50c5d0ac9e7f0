#include "tracker_render.h"

int parke_tracker_render_keyframe(ParkeRenderer **r, ParkePicture *pic, const ParkeModel *m,
                                  const ParkePicture *key, const ParkePose *key_pose,
                                  const int32_t *key_au, int nau, int32_t focal)
{
    int ret;
    if (!*r) {
        ParkeRenderSettings rs;
        parke_render_default_settings(&rs);
        rs.body = 1;
        if ((ret = parke_renderer_create(&rs, r)) < 0)
            return ret;
    }
    if (pic->w != key->w || pic->h != key->h) {
        parke_picture_free(pic);
        if ((ret = parke_picture_alloc(pic, key->w, key->h)) < 0)
            return ret;
    }
    return parke_renderer_set_keyframe(*r, m, key, key_pose, key_au, nau, focal);
}

void parke_tracker_render_free(ParkeRenderer **r, ParkePicture *pic)
{
    parke_renderer_free(r);
    parke_picture_free(pic);
}
