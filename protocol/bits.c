#include <string.h>

#include "parke/common.h"
#include "bits.h"

void parke_bw_init(ParkeBitWriter *bw, uint8_t *buf, size_t size)
{
    bw->buf = buf;
    bw->size = buf ? size : 0;
    bw->pos = 0;
    bw->acc = 0;
    bw->nacc = 0;
    bw->error = 0;
}

static void put_byte(ParkeBitWriter *bw, uint8_t b)
{
    if (bw->pos < bw->size)
        bw->buf[bw->pos] = b;
    else
        bw->error = 1;
    bw->pos++;
}

void parke_bw_put_u(ParkeBitWriter *bw, int n, uint32_t v)
{
    if (n <= 0)
        return;
    if (n > 32) {
        bw->error = 1;
        return;
    }
    uint64_t mask = ((uint64_t)1 << n) - 1;
    bw->acc = (bw->acc << n) | (v & mask);
    bw->nacc += n;
    while (bw->nacc >= 8) {
        bw->nacc -= 8;
        put_byte(bw, (uint8_t)(bw->acc >> bw->nacc));
    }
    bw->acc &= ((uint64_t)1 << bw->nacc) - 1;
}

void parke_bw_put_s(ParkeBitWriter *bw, int n, int32_t v)
{
    if (n < 1 || n > 32) {
        bw->error = 1;
        return;
    }
    int64_t lim = (int64_t)1 << (n - 1);
    if (v < -lim || v >= lim)
        bw->error = 1;
    parke_bw_put_u(bw, n, (uint32_t)v);
}

void parke_bw_put_ue(ParkeBitWriter *bw, uint32_t v)
{
    if (v == UINT32_MAX) {
        bw->error = 1;
        return;
    }
    uint32_t x = v + 1;
    int len = 32 - __builtin_clz(x);
    parke_bw_put_u(bw, len - 1, 0);
    parke_bw_put_u(bw, len, x);
}

void parke_bw_put_se(ParkeBitWriter *bw, int32_t v)
{
    if (v == INT32_MIN) {
        bw->error = 1;
        return;
    }
    uint32_t k = v > 0 ? 2 * (uint32_t)v - 1 : 2 * (uint32_t)(-v);
    parke_bw_put_ue(bw, k);
}

void parke_bw_align(ParkeBitWriter *bw)
{
    if (bw->nacc)
        parke_bw_put_u(bw, 8 - bw->nacc, 0);
}

void parke_bw_put_bytes(ParkeBitWriter *bw, const uint8_t *src, size_t n)
{
    if (bw->nacc) {
        bw->error = 1;
        return;
    }
    if (bw->pos <= bw->size && n <= bw->size - bw->pos) {
        if (n)
            memcpy(bw->buf + bw->pos, src, n);
    } else {
        bw->error = 1;
    }
    bw->pos += n;
}

size_t parke_bw_tail(ParkeBitWriter *bw, uint8_t **p)
{
    parke_bw_align(bw);
    if (bw->pos >= bw->size) {
        *p = NULL;
        return 0;
    }
    *p = bw->buf + bw->pos;
    return bw->size - bw->pos;
}

void parke_bw_commit(ParkeBitWriter *bw, size_t n)
{
    if (bw->nacc || bw->pos > bw->size || n > bw->size - bw->pos)
        bw->error = 1;
    bw->pos += n;
}

uint64_t parke_bw_bits(const ParkeBitWriter *bw)
{
    return (uint64_t)bw->pos * 8 + (uint64_t)bw->nacc;
}

int parke_bw_finish(ParkeBitWriter *bw)
{
    parke_bw_align(bw);
    if (bw->error)
        return bw->pos > bw->size ? PARKE_ERR(ENOBUFS) : PARKE_ERR(EINVAL);
    return bw->pos > (size_t)INT32_MAX ? PARKE_ERR(ENOBUFS) : (int)bw->pos;
}

void parke_br_init(ParkeBitReader *br, const uint8_t *buf, size_t size)
{
    br->buf = buf;
    br->size = buf ? size : 0;
    br->pos = 0;
    br->error = 0;
}

uint32_t parke_br_get_u(ParkeBitReader *br, int n)
{
    uint64_t v = 0;
    if (n > 32) {
        br->error = 1;
        return 0;
    }
    while (n > 0) {
        uint64_t byte = br->pos >> 3;
        int off = (int)(br->pos & 7);
        int take = 8 - off < n ? 8 - off : n;
        unsigned b = 0;
        if (byte < br->size)
            b = br->buf[byte];
        else
            br->error = 1;
        v = (v << take) | ((b >> (8 - off - take)) & ((1u << take) - 1));
        br->pos += (uint64_t)take;
        n -= take;
    }
    return (uint32_t)v;
}

int32_t parke_br_get_s(ParkeBitReader *br, int n)
{
    if (n < 1 || n > 32) {
        br->error = 1;
        return 0;
    }
    uint32_t v = parke_br_get_u(br, n);
    if (n < 32 && (v >> (n - 1)))
        v |= ~(uint32_t)0 << n;
    return (int32_t)v;
}

uint32_t parke_br_get_ue(ParkeBitReader *br)
{
    int lz = 0;
    while (parke_br_get_u(br, 1) == 0) {
        if (++lz == 32 || br->error) {
            br->error = 1;
            return 0;
        }
    }
    uint64_t x = ((uint64_t)1 << lz) | parke_br_get_u(br, lz);
    return (uint32_t)(x - 1);
}

int32_t parke_br_get_se(ParkeBitReader *br)
{
    uint32_t k = parke_br_get_ue(br);
    if (k & 1)
        return (int32_t)((k >> 1) + 1);
    return -(int32_t)(k >> 1);
}

void parke_br_align(ParkeBitReader *br)
{
    br->pos = (br->pos + 7) & ~(uint64_t)7;
}

void parke_br_get_bytes(ParkeBitReader *br, uint8_t *dst, size_t n)
{
    if (br->pos & 7)
        br->error = 1;
    parke_br_align(br);
    uint64_t byte = br->pos >> 3;
    size_t avail = byte < br->size ? br->size - (size_t)byte : 0;
    size_t take = n < avail ? n : avail;
    if (dst) {
        if (take)
            memcpy(dst, br->buf + byte, take);
        memset(dst + take, 0, n - take);
    }
    if (take < n)
        br->error = 1;
    br->pos += (uint64_t)n * 8;
}

size_t parke_br_tail(ParkeBitReader *br, const uint8_t **p)
{
    parke_br_align(br);
    uint64_t byte = br->pos >> 3;
    if (byte >= br->size) {
        *p = br->buf ? br->buf + br->size : NULL;
        return 0;
    }
    *p = br->buf + byte;
    return br->size - (size_t)byte;
}

uint64_t parke_br_left(const ParkeBitReader *br)
{
    uint64_t total = (uint64_t)br->size * 8;
    return br->pos < total ? total - br->pos : 0;
}

int parke_br_status(const ParkeBitReader *br)
{
    return br->error ? PARKE_ERR_DATA : 0;
}
