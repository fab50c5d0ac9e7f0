/* Picture quality metrics (encoder-side and benchmarks; floating point). */
#ifndef PARKE_METRICS_H
#define PARKE_METRICS_H

#include "parke/common.h"

/* Sum of squared differences of one plane. */
uint64_t parke_plane_sse(const uint8_t *a, ptrdiff_t as, const uint8_t *b, ptrdiff_t bs, int w, int h);
/* PSNR in dB of a plane from its SSE, as ffmpeg's psnr filter reports it
 * (10 log10(255^2 / MSE)); identical planes give 100. */
double parke_psnr_from_sse(uint64_t sse, uint64_t count);
/* Y-PSNR of two pictures of the same size. */
double parke_picture_psnr_y(const ParkePicture *a, const ParkePicture *b);

#endif
