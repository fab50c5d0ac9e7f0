/*
 * Keyframe texture encoding through libavcodec: libaom AV1 still pictures
 * (default) with a byte target, or lossless PNG (decoder/texture.h says how
 * the planes are packed).
 */
#ifndef PARKE_TEXTURE_ENCODE_H
#define PARKE_TEXTURE_ENCODE_H

#include <stddef.h>
#include <stdint.h>

#include "parke/common.h"
#include "texture.h"

typedef struct ParkeTextureSettings {
    int codec;          /* enum ParkeTextureCodec; default PARKE_TEXTURE_AV1 */
    int target_bytes;   /* AV1: the best quality that fits this size; default 2048; 0 = use crf */
    int crf;            /* AV1 quality 0..63 when target_bytes is 0; default 40 */
    int cpu_used;       /* libaom speed 0..8; default 6 */
} ParkeTextureSettings;

void parke_texture_default_settings(ParkeTextureSettings *s);

/* The AV1 target search's first crf for a target of target_bytes: crf 34
 * at 2048 bytes (the default), a crf step per 6 % of size from there,
 * clamped to 0..63.  Any first crf gives the same answer; a good one saves
 * encodes. */
int parke_texture_first_crf(int target_bytes);

/* Encode pic; *data (free() it) receives the payload.  For AV1 with a target,
 * the size is at most target_bytes unless even crf 63 is larger (then that). */
int parke_texture_encode(const ParkePicture *pic, const ParkeTextureSettings *s,
                         uint8_t **data, size_t *size, char *err, size_t errlen);

#endif
