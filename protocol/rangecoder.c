/*
 * Binary range coder in the family of Subbotin's and LZMA's coders: the
 * encoder keeps low one bit wider than range so that a carry out of the
 * 32-bit window is caught, and holds back the last byte (cache) plus any run
 * of 0xFF bytes behind it (pending) until it knows whether a carry will still
 * ripple into them.  Nothing is output for the byte before the first one: the
 * interval never leaves [0, 2^32) at the top level, so no carry reaches it.
 */
#include "parke/common.h"
#include "rangecoder.h"

void parke_rc_prob_init(ParkeRcProb *p, size_t n)
{
    for (size_t i = 0; i < n; i++)
        p[i] = PARKE_RC_PROB_INIT;
}

void parke_rc_enc_init(ParkeRangeEncoder *e, uint8_t *buf, size_t cap)
{
    e->buf = buf;
    e->cap = buf ? cap : 0;
    e->pos = 0;
    e->low = 0;
    e->range = 0xFFFFFFFFu;
    e->cache = -1;
    e->pending = 0;
    e->error = 0;
}

static void out_byte(ParkeRangeEncoder *e, unsigned b)
{
    if (e->pos < e->cap)
        e->buf[e->pos] = (uint8_t)b;
    else
        e->error = 1;
    e->pos++;
}

/* Move the top byte of low into the cache/pending pipeline. */
static void shift_low(ParkeRangeEncoder *e)
{
    if (e->low < 0xFF000000u || e->low > 0xFFFFFFFFu) {
        unsigned carry = (unsigned)(e->low >> 32);
        if (e->cache >= 0)
            out_byte(e, (unsigned)e->cache + carry);
        for (; e->pending; e->pending--)
            out_byte(e, 0xFFu + carry);
        e->cache = (int)((e->low >> 24) & 0xFF);
    } else {
        e->pending++;
    }
    e->low = (e->low & 0x00FFFFFFu) << 8;
}

static void enc_normalise(ParkeRangeEncoder *e)
{
    while (e->range < PARKE_RC_TOP) {
        e->range <<= 8;
        shift_low(e);
    }
}

void parke_rc_enc_bit(ParkeRangeEncoder *e, ParkeRcProb *p, int bit)
{
    uint32_t bound = (e->range >> PARKE_RC_PROB_BITS) * *p;
    if (!bit) {
        e->range = bound;
        *p += (PARKE_RC_PROB_ONE - *p) >> PARKE_RC_ADAPT_SHIFT;
    } else {
        e->low += bound;
        e->range -= bound;
        *p -= *p >> PARKE_RC_ADAPT_SHIFT;
    }
    enc_normalise(e);
}

void parke_rc_enc_bypass(ParkeRangeEncoder *e, uint32_t v, int n)
{
    for (int i = n - 1; i >= 0; i--) {
        uint32_t bound = e->range >> 1;
        if ((v >> i) & 1) {
            e->low += bound;
            e->range -= bound;
        } else {
            e->range = bound;
        }
        enc_normalise(e);
    }
}

int parke_rc_enc_finish(ParkeRangeEncoder *e)
{
    /* The value in [low, low + range) with the most trailing zero bits. */
    uint64_t hi = e->low + e->range;
    for (int k = 32; k >= 0; k--) {
        uint64_t mask = ((uint64_t)1 << k) - 1;
        uint64_t x = (e->low + mask) & ~mask;
        if (x < hi) {
            e->low = x;
            break;
        }
    }
    for (int i = 0; i < 5; i++)
        shift_low(e);
    if (e->error)
        return e->pos > e->cap ? PARKE_ERR(ENOBUFS) : PARKE_ERR(EINVAL);
    while (e->pos > 0 && e->buf[e->pos - 1] == 0)
        e->pos--;
    return (int)e->pos;
}

uint32_t parke_rc_enc_state(const ParkeRangeEncoder *e)
{
    return e->range;
}

static unsigned in_byte(ParkeRangeDecoder *d)
{
    unsigned b = d->pos < d->size ? d->buf[d->pos] : 0;
    d->pos++;
    return b;
}

void parke_rc_dec_init(ParkeRangeDecoder *d, const uint8_t *buf, size_t size)
{
    d->buf = buf;
    d->size = buf ? size : 0;
    d->pos = 0;
    d->code = 0;
    d->range = 0xFFFFFFFFu;
    for (int i = 0; i < 4; i++)
        d->code = (d->code << 8) | in_byte(d);
}

static void dec_normalise(ParkeRangeDecoder *d)
{
    while (d->range < PARKE_RC_TOP) {
        d->range <<= 8;
        d->code = (d->code << 8) | in_byte(d);
    }
}

int parke_rc_dec_bit(ParkeRangeDecoder *d, ParkeRcProb *p)
{
    uint32_t bound = (d->range >> PARKE_RC_PROB_BITS) * *p;
    int bit;
    if (d->code < bound) {
        d->range = bound;
        *p += (PARKE_RC_PROB_ONE - *p) >> PARKE_RC_ADAPT_SHIFT;
        bit = 0;
    } else {
        d->code -= bound;
        d->range -= bound;
        *p -= *p >> PARKE_RC_ADAPT_SHIFT;
        bit = 1;
    }
    dec_normalise(d);
    return bit;
}

uint32_t parke_rc_dec_bypass(ParkeRangeDecoder *d, int n)
{
    uint32_t v = 0;
    for (int i = 0; i < n; i++) {
        uint32_t bound = d->range >> 1;
        int bit = d->code >= bound;
        if (bit) {
            d->code -= bound;
            d->range -= bound;
        } else {
            d->range = bound;
        }
        v = (v << 1) | (uint32_t)bit;
        dec_normalise(d);
    }
    return v;
}

uint32_t parke_rc_dec_state(const ParkeRangeDecoder *d)
{
    return d->range;
}

int parke_rc_dec_finish(const ParkeRangeDecoder *d)
{
    return d->pos < d->size ? PARKE_ERR_DATA : 0;
}

void parke_sint_ctx_init(ParkeSintCtx *c)
{
    parke_rc_prob_init(c->zero, 2);
    /* Most residuals after a zero residual are zero again: start there. */
    c->zero[0] = PARKE_SINT_ZERO_INIT;
    parke_rc_prob_init(c->sign, 3);
    parke_rc_prob_init(c->prefix, PARKE_SINT_PREFIX_CTX);
}

static int sign_ctx(int32_t cond)
{
    return cond < 0 ? 0 : cond == 0 ? 1 : 2;
}

static ParkeRcProb *prefix_ctx(ParkeSintCtx *c, int i)
{
    return &c->prefix[i < PARKE_SINT_PREFIX_CTX ? i : PARKE_SINT_PREFIX_CTX - 1];
}

void parke_rc_enc_sint(ParkeRangeEncoder *e, ParkeSintCtx *c, int32_t cond, int32_t v)
{
    if (v == INT32_MIN) {
        e->error = 1;
        v = 0;
    }
    parke_rc_enc_bit(e, &c->zero[cond != 0], v != 0);
    if (v == 0)
        return;
    parke_rc_enc_bit(e, &c->sign[sign_ctx(cond)], v < 0);
    uint32_t mag = v < 0 ? (uint32_t)-v : (uint32_t)v;
    int cls = 31 - __builtin_clz(mag);
    for (int i = 0; i < cls; i++)
        parke_rc_enc_bit(e, prefix_ctx(c, i), 1);
    if (cls < PARKE_SINT_MAX_CLASS)
        parke_rc_enc_bit(e, prefix_ctx(c, cls), 0);
    parke_rc_enc_bypass(e, mag - (1u << cls), cls);
}

int32_t parke_rc_dec_sint(ParkeRangeDecoder *d, ParkeSintCtx *c, int32_t cond)
{
    if (!parke_rc_dec_bit(d, &c->zero[cond != 0]))
        return 0;
    int neg = parke_rc_dec_bit(d, &c->sign[sign_ctx(cond)]);
    int cls = 0;
    while (cls < PARKE_SINT_MAX_CLASS && parke_rc_dec_bit(d, prefix_ctx(c, cls)))
        cls++;
    uint32_t mag = (1u << cls) + parke_rc_dec_bypass(d, cls);
    return neg ? -(int32_t)mag : (int32_t)mag;
}
