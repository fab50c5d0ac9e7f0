/*
 * CRC-32 of IEEE 802.3 / zlib: polynomial 0x04C11DB7 used reflected
 * (0xEDB88320), initial value 0xFFFFFFFF, final XOR 0xFFFFFFFF.
 * parke_crc32(0, "123456789", 9) == 0xCBF43926.
 */
#ifndef PARKE_CRC32_H
#define PARKE_CRC32_H

#include <stddef.h>
#include <stdint.h>

/* Continue a CRC: pass 0 to start, then the previous result to extend it
 * over more bytes (crc(a ++ b) == parke_crc32(parke_crc32(0, a), b)). */
uint32_t parke_crc32(uint32_t crc, const void *data, size_t len);

#endif
