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

/*
 * SSIM of one plane as ffmpeg's ssim filter computes it (the x264 method):
 * sums over 4x4 blocks, SSIM of every 8x8 window made of 2x2 neighbouring
 * blocks (windows overlap by 4 pixels), averaged.  Planes smaller than 8x8
 * give 1.0 when equal and 0 otherwise.
 */
double parke_plane_ssim(const uint8_t *a, ptrdiff_t as, const uint8_t *b, ptrdiff_t bs, int w, int h);
/* SSIM of a picture: per plane and "All" (planes weighted by their sample
 * counts, as ffmpeg's ssim filter weights them).  ssim[0..2] Y, Cb, Cr; ssim[3] All. */
void parke_picture_ssim(const ParkePicture *a, const ParkePicture *b, double ssim[4]);

#endif
