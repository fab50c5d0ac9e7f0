/*
 * Bit writer and bit reader of the parke bitstream (docs/bitstream.md, 2).
 *
 * Bits are written and read most significant bit first.  Both sides keep a
 * sticky error flag instead of returning an error from every call, so that a
 * syntax function writes or reads a whole structure and checks the flag once
 * at its end (a syntax boundary):
 *   - the writer never writes past its byte budget; when the budget is
 *     exceeded it sets the flag and keeps counting bits, so the caller learns
 *     how many bytes would have been needed;
 *   - the reader returns zero bits past the end of its buffer (never reading
 *     past it) and sets the flag.
 */
#ifndef PARKE_BITS_H
#define PARKE_BITS_H

#include <stddef.h>
#include <stdint.h>

typedef struct ParkeBitWriter {
    uint8_t *buf;
    size_t size;        /* byte budget */
    size_t pos;         /* whole bytes produced (may exceed size after overflow) */
    uint64_t acc;       /* pending bits, right-aligned */
    int nacc;           /* number of pending bits, 0..7 between calls */
    int error;          /* sticky: budget exceeded or value not representable */
} ParkeBitWriter;

typedef struct ParkeBitReader {
    const uint8_t *buf;
    size_t size;        /* bytes */
    uint64_t pos;       /* bit position; may run past size * 8 */
    int error;          /* sticky: read past the end or malformed code */
} ParkeBitReader;

void parke_bw_init(ParkeBitWriter *bw, uint8_t *buf, size_t size);
/* u(n): the n low bits of v, 0 <= n <= 32. */
void parke_bw_put_u(ParkeBitWriter *bw, int n, uint32_t v);
/* i(n): v in two's complement, -2^(n-1) <= v < 2^(n-1), 1 <= n <= 32;
 * a value out of range sets the error flag. */
void parke_bw_put_s(ParkeBitWriter *bw, int n, int32_t v);
/* ue(v): Exp-Golomb, v <= 0xFFFFFFFE (0xFFFFFFFF sets the error flag). */
void parke_bw_put_ue(ParkeBitWriter *bw, uint32_t v);
/* se(v): signed Exp-Golomb, |v| <= 2^31 - 1 (INT32_MIN sets the error flag). */
void parke_bw_put_se(ParkeBitWriter *bw, int32_t v);
/* Zero bits up to the next byte boundary. */
void parke_bw_align(ParkeBitWriter *bw);
/* Raw bytes; the writer must be byte-aligned (else the error flag is set). */
void parke_bw_put_bytes(ParkeBitWriter *bw, const uint8_t *src, size_t n);
/* After aligning: room left in the budget for data written directly (e.g.
 * range-coded), *p pointing at it; then commit how many bytes were used. */
size_t parke_bw_tail(ParkeBitWriter *bw, uint8_t **p);
void parke_bw_commit(ParkeBitWriter *bw, size_t n);
/* Bits written so far, including pending ones and any past the budget. */
uint64_t parke_bw_bits(const ParkeBitWriter *bw);
/* Align, then return the number of bytes written, or PARKE_ERR(ENOBUFS) when
 * the budget was exceeded, or PARKE_ERR(EINVAL) when a value was not
 * representable. */
int parke_bw_finish(ParkeBitWriter *bw);

void parke_br_init(ParkeBitReader *br, const uint8_t *buf, size_t size);
/* u(n), 0 <= n <= 32. */
uint32_t parke_br_get_u(ParkeBitReader *br, int n);
/* i(n), 1 <= n <= 32, sign-extended. */
int32_t parke_br_get_s(ParkeBitReader *br, int n);
/* ue(v); more than 31 leading zeros sets the error flag and returns 0. */
uint32_t parke_br_get_ue(ParkeBitReader *br);
/* se(v). */
int32_t parke_br_get_se(ParkeBitReader *br);
/* Skip to the next byte boundary. */
void parke_br_align(ParkeBitReader *br);
/* The reader must be byte-aligned; n bytes are copied to dst (or skipped
 * when dst is NULL).  Past the end dst gets zeros and the flag is set. */
void parke_br_get_bytes(ParkeBitReader *br, uint8_t *dst, size_t n);
/* After aligning: the unread bytes, for data that runs to the end of the
 * buffer (e.g. range-coded data).  Returns the count; *p points at them. */
size_t parke_br_tail(ParkeBitReader *br, const uint8_t **p);
/* Bits not yet read (0 once past the end). */
uint64_t parke_br_left(const ParkeBitReader *br);
/* 0, or PARKE_ERR_DATA once any read went past the end or a code was bad. */
int parke_br_status(const ParkeBitReader *br);

#endif
