/*
 * MD5 (RFC 1321), for per-frame conformance hashes (decoder --md5, tests).
 */
#ifndef PARKE_MD5_H
#define PARKE_MD5_H

#include <stddef.h>
#include <stdint.h>

#include "parke/common.h"

typedef struct ParkeMd5 {
    uint32_t h[4];
    uint64_t len;          /* bytes so far */
    uint8_t buf[64];
} ParkeMd5;

void parke_md5_init(ParkeMd5 *m);
void parke_md5_update(ParkeMd5 *m, const void *data, size_t len);
void parke_md5_final(ParkeMd5 *m, uint8_t digest[16]);
/* MD5 of a picture: the w bytes of every row of Y, then Cb, then Cr
 * ((w+1)/2 x (h+1)/2), no padding, as FFmpeg's framemd5 of yuv420p. */
void parke_md5_picture(const ParkePicture *pic, uint8_t digest[16]);
/* 32 lowercase hex digits and a terminating zero. */
void parke_md5_hex(const uint8_t digest[16], char hex[33]);

#endif
