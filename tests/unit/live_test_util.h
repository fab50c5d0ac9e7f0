/*
 * Helpers of the live-encoder tests (header-only, static): the shared data
 * folder and whether the face data files are installed, with cmocka skips.
 */
#ifndef PARKE_LIVE_TEST_UTIL_H
#define PARKE_LIVE_TEST_UTIL_H

#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "face_models.h"
#include "live.h"

/* Path of a file of ../shared/data into buf, or skip the test. */
static inline const char *need_clip(char *buf, size_t n, const char *name)
{
    const char *d = getenv("PARKE_SHARED_DATA");
    if (!d || !*d || access(d, R_OK) != 0) {
        print_message("skipped: ../shared/data not found (PARKE_SHARED_DATA)\n");
        skip();
    }
    snprintf(buf, n, "%s/%s", d, name);
    if (access(buf, R_OK) != 0) {
        print_message("skipped: %s is missing\n", buf);
        skip();
    }
    return buf;
}

/* Skip unless the cascade and the landmark model load. */
static inline void need_face_models(void)
{
    char err[512];
    ParkeCascade *c = NULL;
    ParkeShapePredictor *sp = NULL;
    int ok = parke_face_cascade_open(&c, NULL, 0, err, sizeof(err)) == 0 &&
             parke_face_landmarks_open(&sp, NULL, err, sizeof(err)) == 0;
    parke_cascade_free(&c);
    parke_shape_predictor_free(&sp);
    if (!ok) {
        print_message("skipped: %s (install opencv-data and libdlib-data)\n", err);
        skip();
    }
}

/* The live analysis of ../shared/data/name (rate: parke_live_open's, NULL
 * for the file's own) with settings ls, or skip the test without the clip
 * or the face data. */
static inline ParkeLive *open_live_clip(const char *name, const char *rate,
                                        const ParkeLiveSettings *ls)
{
    char path[1200], err[512];
    need_clip(path, sizeof(path), name);
    need_face_models();
    ParkeLive *lv = NULL;
    if (parke_live_open(&lv, path, rate, ls, err, sizeof(err)) != 0)
        fail_msg("%s: %s", path, err);
    return lv;
}

#endif
