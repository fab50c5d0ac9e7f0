/*
 * parke: model-based video telephony codec.
 * Common public definitions: errors, logging, pictures, version.
 */
#ifndef PARKE_COMMON_H
#define PARKE_COMMON_H

#include <errno.h>
#include <stddef.h>
#include <stdint.h>

#define PARKE_VERSION_MAJOR 0
#define PARKE_VERSION_MINOR 1

/*
 * Errors are negative errno values, so that they mix with system errors.
 * PARKE_ERR(EINVAL) is an invalid argument, PARKE_ERR(EAGAIN) means "send
 * more input" or "take output first", and the codes below are parke's own.
 */
#define PARKE_ERR(e) (-(e))
#define PARKE_ERR_EOF        (-0x5045)  /* end of stream / input */
#define PARKE_ERR_DATA       (-0x5044)  /* invalid data in a file or bitstream */
#define PARKE_ERR_UNSUPPORTED (-0x5055) /* valid but unsupported (version, codec) */
#define PARKE_ERR_LIMIT      (-0x504c)  /* a value is past a documented limit */
#define PARKE_ERR_NOFACE     (-0x504e)  /* no face found */

/* A human-readable text for any parke or errno error code; never NULL. */
const char *parke_strerror(int err);

/* Log levels for the log callback; the library itself never prints. */
enum ParkeLogLevel {
    PARKE_LOG_ERROR = 0,
    PARKE_LOG_WARNING = 1,
    PARKE_LOG_INFO = 2,
    PARKE_LOG_DEBUG = 3,
};
typedef void (*ParkeLogCallback)(void *opaque, int level, const char *msg);

/*
 * An 8-bit Y'CbCr 4:2:0 picture (BT.601, limited range, chroma sited between
 * the four luma samples as in JPEG/MPEG-1).  Plane 0 is luma (w x h), planes 1
 * and 2 are Cb and Cr ((w+1)/2 x (h+1)/2).
 */
typedef struct ParkePicture {
    int w, h;
    uint8_t *data[3];
    ptrdiff_t stride[3];
} ParkePicture;

/* Allocate planes for a w x h picture (1 <= w, h <= 16384); zero on success. */
int parke_picture_alloc(ParkePicture *pic, int w, int h);
/* Free the planes and clear the struct; safe on a cleared struct. */
void parke_picture_free(ParkePicture *pic);
/* Copy a picture of the same size. */
void parke_picture_copy(ParkePicture *dst, const ParkePicture *src);

#endif
