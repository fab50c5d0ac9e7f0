/*
 * Keyframe texture coding (the encoder through libavcodec, the decoder with
 * libdav1d and libpng directly).  The texture must decode
 * exactly the same everywhere, so only codecs whose decoding is exact by
 * their own standard are allowed: AV1 (the default, lossy) and PNG (lossless).
 *
 * PNG payloads hold the 4:2:0 planes losslessly as one 8-bit grey image of
 * w x (h + 2 * ((h + 1) / 2)): the luma plane on top,
 * then the Cb plane, then the Cr plane, each chroma row ((w+1)/2 samples)
 * left-aligned and padded with zeros to w.
 */
#ifndef PARKE_TEXTURE_H
#define PARKE_TEXTURE_H

#include <stddef.h>
#include <stdint.h>

#include "parke/common.h"
#include "syntax.h"

/* enum ParkeTextureCodec (codec_id of docs/bitstream.md 5.4) comes from syntax.h, so
 * that both headers can be included together. */

#define PARKE_TEXTURE_MAX_BYTES (4 << 20)

/* Decode a keyframe texture that must be w x h; out is allocated here. */
int parke_texture_decode(int codec, const uint8_t *data, size_t size, int w, int h,
                         ParkePicture *out, char *err, size_t errlen);

#endif
