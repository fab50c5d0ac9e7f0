#include <stdio.h>
#include <string.h>

#include "face_models.h"

/* Append the package hint to err when a default file is missing. */
static void hint(int ret, const char *package, char *err, size_t errlen)
{
    size_t n = err ? strlen(err) : 0;
    if (ret == PARKE_ERR(ENOENT) && err && n + 1 < errlen)
        snprintf(err + n, errlen - n, " (install the Debian package %s)", package);
}

int parke_face_cascade_open(ParkeCascade **out, const char *cascade_path, int haar, char *err,
                            size_t errlen)
{
    const char *path = cascade_path ? cascade_path
                                    : haar ? PARKE_CASCADE_HAAR_PATH : PARKE_CASCADE_LBP_PATH;
    int ret = parke_cascade_load(out, path, err, errlen);
    if (!cascade_path)
        hint(ret, PARKE_CASCADE_PACKAGE, err, errlen);
    return ret;
}

int parke_face_landmarks_open(ParkeShapePredictor **out, const char *path, char *err,
                              size_t errlen)
{
    char dir[4096];
    int ret = parke_shape_predictor_load_cached(out, path ? path : PARKE_SHAPE_PREDICTOR_PATH,
                                                parke_cache_dir(dir, sizeof(dir)) ? NULL : dir,
                                                NULL, err, errlen);
    if (!path)
        hint(ret, PARKE_SHAPE_PREDICTOR_PACKAGE, err, errlen);
    return ret;
}
