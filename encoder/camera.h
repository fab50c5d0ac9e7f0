/*
 * Camera input through libv4l2 (video4linux2 with libv4l's format
 * conversions): open the device, negotiate a capture format — YUYV at the
 * requested size and rate, else MJPEG, else whatever YUYV/MJPEG size the
 * driver offers closest to the request — and stream through mmap buffers.
 * Frames come out as 8-bit 4:2:0 pictures like media.h's; media.h's
 * parke_media_open_camera() wraps this so the live pipeline reads a camera
 * through the same parke_media_read().
 *
 * Built without libv4l2 (no PARKE_HAVE_V4L2) open fails with
 * PARKE_ERR(ENOSYS).
 */
#ifndef PARKE_CAMERA_H
#define PARKE_CAMERA_H

#include <stddef.h>

#include "media.h"
#include "parke/common.h"

typedef struct ParkeCamera ParkeCamera;

/*
 * w, h: the wanted size (0: 640x480); rate_num/rate_den: the wanted frame
 * rate (0: the driver's).  PARKE_ERR(ENOENT) for a device that does not
 * exist, PARKE_ERR(ENODEV) for one that is not a video capture device, a
 * one-line reason in err.
 */
int parke_camera_open(ParkeCamera **out, const char *dev, int w, int h, int rate_num,
                      int rate_den, char *err, size_t errlen);
/* Size and rate as negotiated; frames -1 (a live source). */
const ParkeMediaInfo *parke_camera_info(const ParkeCamera *c);
/* The next frame (blocks up to 2 s): 0, or an error with the reason in err. */
int parke_camera_read(ParkeCamera *c, const ParkePicture **pic, char *err, size_t errlen);
void parke_camera_close(ParkeCamera **c);

#endif
