/*
 * Media input for the programs and the encoder: any file libavformat opens
 * (images, mp4, webm, mpg, raw .264), y4m on stdin ("-"), and image
 * sequences ("frame%04d.png").  Frames come out as 8-bit 4:2:0 pictures.
 */
#ifndef PARKE_MEDIA_H
#define PARKE_MEDIA_H

#include <stddef.h>
#include <stdint.h>

#include "parke/common.h"

typedef struct ParkeMediaIn ParkeMediaIn;

typedef struct ParkeMediaInfo {
    int w, h;
    int rate_num, rate_den;      /* frames per second as a fraction; 25/1 when unknown */
    int64_t frames;              /* -1 when unknown */
    double duration;             /* seconds from the container (the file's, else the
                                  * stream's), 0 when unknown (a pipe, a camera) */
} ParkeMediaInfo;

/*
 * Open `path` ("-" reads y4m from stdin).  `rate` ("30000/1001") overrides or
 * supplies the frame rate (raw streams have none); NULL keeps the file's.  On
 * failure a one-line reason is written to err.
 */
int parke_media_open(ParkeMediaIn **out, const char *path, const char *rate,
                     char *err, size_t errlen);
/*
 * Open a camera (encoder/camera.h: libv4l2, YUYV or MJPEG at about w x h,
 * 0 = 640x480; rate NULL = the driver's).  The frames come out of
 * parke_media_read like a file's; info.frames is -1.
 */
int parke_media_open_camera(ParkeMediaIn **out, const char *dev, int w, int h, const char *rate,
                            char *err, size_t errlen);
const ParkeMediaInfo *parke_media_info(const ParkeMediaIn *m);
/*
 * Decode the next frame.  *pic points at a picture owned by m, valid until the
 * next call.  Returns 0, PARKE_ERR_EOF at the end, or a negative error (the
 * reason in err).
 */
int parke_media_read(ParkeMediaIn *m, const ParkePicture **pic, char *err, size_t errlen);
void parke_media_close(ParkeMediaIn **m);

/* Load a still image (the first frame of any readable file) into pic, which
 * the caller frees with parke_picture_free(). */
int parke_image_load(const char *path, ParkePicture *pic, char *err, size_t errlen);

#endif
