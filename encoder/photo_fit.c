#include <math.h>
#include <stdio.h>
#include <string.h>

#include "photo_fit.h"
#include "project.h"

/* The landmarks must describe a face inside the photo that is large enough. */
static int check_landmarks(const float lm[68][2], int w, int h, char *err, size_t errlen)
{
    for (int i = 0; i < 68; i++) {
        if (!isfinite(lm[i][0]) || !isfinite(lm[i][1]) || lm[i][0] < -0.1 * w ||
            lm[i][0] > 1.1 * w || lm[i][1] < -0.1 * h || lm[i][1] > 1.1 * h) {
            snprintf(err, errlen, "landmark %d (%.1f, %.1f) lies outside the %dx%d photo",
                     i, lm[i][0], lm[i][1], w, h);
            return PARKE_ERR_DATA;
        }
    }
    double eye = hypot(lm[45][0] - lm[36][0], lm[45][1] - lm[36][1]);
    if (eye < 8) {
        snprintf(err, errlen, "the face is too small (outer eye corners %.1f px apart, need 8)", eye);
        return PARKE_ERR_DATA;
    }
    return 0;
}

int parke_photo_fit(const ParkeModel *generic, int w, int h,
                    const float lm[PARKE_NUM_LANDMARKS][2], int interp, double focal,
                    ParkePhotoFit *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof(*out));
    int ret = check_landmarks(lm, w, h, err, errlen);
    if (ret < 0)
        return ret;
    ParkeFitSettings fs;
    parke_fit_default_settings(&fs);
    fs.interp = interp;
    fs.focal = focal;
    if ((ret = parke_fit_landmarks(generic, lm, &fs, &out->fit)) < 0 ||
        (ret = parke_fit_specific(generic, lm, &fs, &out->fit, &out->specific, NULL)) < 0) {
        snprintf(err, errlen, "the model does not fit these landmarks: %s", parke_strerror(ret));
        return ret;
    }
    out->nau = parke_model_num_aus(out->specific);
    if ((ret = parke_fit_to_fixed(out->specific, &out->fit, &out->pose, out->au, out->nau)) < 0) {
        snprintf(err, errlen, "the fitted pose is out of range");
        parke_photo_fit_free(out);
    }
    return ret;
}

void parke_photo_fit_free(ParkePhotoFit *f)
{
    parke_model_free(&f->specific);
    memset(f, 0, sizeof(*f));
}

void parke_photo_fit_start(const ParkePhotoFit *f, ParkeScriptFrame *sf)
{
    memset(sf, 0, sizeof(*sf));
    sf->yaw = f->fit.pose.yaw * 180 / M_PI;
    sf->pitch = f->fit.pose.pitch * 180 / M_PI;
    sf->roll = f->fit.pose.roll * 180 / M_PI;
    sf->zoom = 1.0;
    sf->body_zoom = 1.0;
    sf->shade_gain = 1.0;
    for (int u = 0; u < f->nau; u++)
        sf->au[u] = f->fit.unit[u];
}

void parke_photo_fit_params(const ParkePhotoFit *f, const ParkeScriptFrame *sf,
                            ParkePose *pose, int32_t *au)
{
    ParkePosef pf = f->fit.pose;
    pf.yaw = sf->yaw * M_PI / 180;
    pf.pitch = sf->pitch * M_PI / 180;
    pf.roll = sf->roll * M_PI / 180;
    pf.tx += sf->dx;
    pf.ty += sf->dy;
    pf.scale *= sf->zoom;
    parke_pose_quantise(&pf, pose);
    for (int u = 0; u < f->nau; u++)
        au[u] = (int32_t)lround(sf->au[u] * 4096);
}
