/*
 * The adaptive binary range coder of parke (normative: docs/bitstream.md, 4).
 *
 * State: a 32-bit range and, in the encoder, a 33-bit low (the extra bit is
 * the carry) with a one-byte cache and a count of pending 0xFF bytes; in the
 * decoder a 32-bit code.  A probability is the chance of a 0 bit in units of
 * 2^-15, starting at one half and adapted after every bit with shift 4.
 * Bypass bits use a fixed probability of one half.  Bytes are renormalised
 * out whenever range < 2^24.  At the end the encoder picks the value with the
 * most trailing zero bits inside its final interval, writes it, and drops all
 * trailing zero bytes: the decoder reads zeros past the end of its data.
 *
 * Both ends hold the same range after every symbol; parke_rc_enc_state() and
 * parke_rc_dec_state() return it so that tests (and a conformance checker)
 * can compare encoder and decoder after every message, as Opus does.
 */
#ifndef PARKE_RANGECODER_H
#define PARKE_RANGECODER_H

#include <stddef.h>
#include <stdint.h>

#define PARKE_RC_PROB_BITS 15
#define PARKE_RC_PROB_ONE (1 << PARKE_RC_PROB_BITS)
#define PARKE_RC_PROB_INIT (PARKE_RC_PROB_ONE / 2)
#define PARKE_RC_ADAPT_SHIFT 4
#define PARKE_RC_TOP (1u << 24)      /* renormalise below this range */

/* P(bit == 0) in units of 2^-15; always within [15, 32753] after adapting. */
typedef uint16_t ParkeRcProb;

typedef struct ParkeRangeEncoder {
    uint8_t *buf;
    size_t cap;
    size_t pos;         /* bytes produced (may exceed cap after overflow) */
    uint64_t low;
    uint32_t range;
    int cache;          /* byte held back for a carry, -1 before the first */
    size_t pending;     /* 0xFF bytes held back behind the cache */
    int error;          /* sticky: out of space or value not codable */
} ParkeRangeEncoder;

typedef struct ParkeRangeDecoder {
    const uint8_t *buf;
    size_t size;
    size_t pos;         /* bytes consumed, counting the zeros past the end */
    uint32_t code;
    uint32_t range;
} ParkeRangeDecoder;

void parke_rc_prob_init(ParkeRcProb *p, size_t n);

void parke_rc_enc_init(ParkeRangeEncoder *e, uint8_t *buf, size_t cap);
void parke_rc_enc_bit(ParkeRangeEncoder *e, ParkeRcProb *p, int bit);
/* n raw bits of v (MSB first), 0 <= n <= 32, each with probability 1/2. */
void parke_rc_enc_bypass(ParkeRangeEncoder *e, uint32_t v, int n);
/* Terminate; returns the number of bytes (trailing zeros removed), or
 * PARKE_ERR(ENOBUFS) when cap was too small, PARKE_ERR(EINVAL) when a value
 * was not codable. */
int parke_rc_enc_finish(ParkeRangeEncoder *e);
uint32_t parke_rc_enc_state(const ParkeRangeEncoder *e);

void parke_rc_dec_init(ParkeRangeDecoder *d, const uint8_t *buf, size_t size);
int parke_rc_dec_bit(ParkeRangeDecoder *d, ParkeRcProb *p);
uint32_t parke_rc_dec_bypass(ParkeRangeDecoder *d, int n);
uint32_t parke_rc_dec_state(const ParkeRangeDecoder *d);
/* After the last symbol: PARKE_ERR_DATA when the data holds bytes that the
 * decoding process never read (a conforming encoder produces none). */
int parke_rc_dec_finish(const ParkeRangeDecoder *d);

/*
 * Binarised signed integers (docs/bitstream.md, 4.5), |v| <= 2^31 - 1:
 *   nonzero flag   (context zero[cond != 0]; zero[0] starts at 7/8, all
 *                  other contexts at 1/2)
 *   sign           (context sign[cond < 0 ? 0 : cond == 0 ? 1 : 2])
 *   class c = floor(log2 |v|) in unary: c ones then a zero unless c == 30,
 *                  the i-th bit with context prefix[min(i, 7)]
 *   suffix         |v| - 2^c in c bypass bits
 * `cond` is a value the caller knows at both ends (the same component's
 * previous residual, a neighbour's value) that selects contexts.
 */
#define PARKE_SINT_PREFIX_CTX 8
#define PARKE_SINT_ZERO_INIT 28672      /* zero[0] starts at P(v == 0) = 7/8 */
#define PARKE_SINT_MAX_CLASS 30

typedef struct ParkeSintCtx {
    ParkeRcProb zero[2];
    ParkeRcProb sign[3];
    ParkeRcProb prefix[PARKE_SINT_PREFIX_CTX];
} ParkeSintCtx;

void parke_sint_ctx_init(ParkeSintCtx *c);
/* INT32_MIN is not codable: it sets the encoder's error flag. */
void parke_rc_enc_sint(ParkeRangeEncoder *e, ParkeSintCtx *c, int32_t cond, int32_t v);
int32_t parke_rc_dec_sint(ParkeRangeDecoder *d, ParkeSintCtx *c, int32_t cond);

#endif
