/*
 * Writing decoded pictures: y4m streams (files or stdout, for ffmpeg/ffplay)
 * and PNG images (libpng).  Files are written under a temporary name and
 * renamed only when complete, so a failed run never leaves an output that
 * looks finished.
 */
#ifndef PARKE_PICTURE_IO_H
#define PARKE_PICTURE_IO_H

#include <stddef.h>
#include <stdint.h>

#include "parke/common.h"

typedef struct ParkeY4mWriter ParkeY4mWriter;

/* Open path ("-" for stdout) for w x h 4:2:0 frames at rate_num/rate_den. */
int parke_y4m_open(ParkeY4mWriter **out, const char *path, int w, int h,
                   int rate_num, int rate_den, char *err, size_t errlen);
int parke_y4m_write(ParkeY4mWriter *y, const ParkePicture *pic);
/* Finish: commit = 1 renames the file into place, 0 removes it.  Returns the
 * first error seen (a write error makes the commit fail). */
int parke_y4m_close(ParkeY4mWriter **y, int commit);

/* Write 8-bit RGB (3 bytes per pixel) or grey (1 byte) as a PNG file. */
int parke_png_write(const char *path, const uint8_t *pixels, int w, int h,
                    ptrdiff_t stride, int channels, char *err, size_t errlen);

/* Write a 4:2:0 picture as an RGB PNG (docs/renderer.md's BT.601 conversion). */
int parke_png_write_picture(const char *path, const ParkePicture *pic, char *err, size_t errlen);

#endif
