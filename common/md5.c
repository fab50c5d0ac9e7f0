/*
 * MD5 after RFC 1321: 64-byte blocks, four rounds of 16 steps, little-endian
 * words.  K[i] = floor(|sin(i + 1)| * 2^32).
 */
#include "md5.h"

#include <string.h>

static const uint32_t K[64] = {
    3614090360u, 3905402710u, 606105819u, 3250441966u, 4118548399u, 1200080426u, 2821735955u, 4249261313u, 1770035416u, 2336552879u, 4294925233u, 2304563134u, 1804603682u, 4254626195u, 2792965006u, 1236535329u, 4129170786u, 3225465664u, 643717713u, 3921069994u, 3593408605u, 38016083u, 3634488961u, 3889429448u, 568446438u, 3275163606u, 4107603335u, 1163531501u, 2850285829u, 4243563512u, 1735328473u, 2368359562u, 4294588738u, 2272392833u, 1839030562u, 4259657740u, 2763975236u, 1272893353u, 4139469664u, 3200236656u, 681279174u, 3936430074u, 3572445317u, 76029189u, 3654602809u, 3873151461u, 530742520u, 3299628645u, 4096336452u, 1126891415u, 2878612391u, 4237533241u, 1700485571u, 2399980690u, 4293915773u, 2240044497u, 1873313359u, 4264355552u, 2734768916u, 1309151649u, 4149444226u, 3174756917u, 718787259u, 3951481745u
};
static const uint8_t S[16] = { 7, 12, 17, 22, 5, 9, 14, 20, 4, 11, 16, 23, 6, 10, 15, 21 };

static uint32_t rotl(uint32_t x, int s)
{
    return (x << s) | (x >> (32 - s));
}

static void block(uint32_t h[4], const uint8_t *p)
{
    uint32_t w[16];
    for (int i = 0; i < 16; i++)
        w[i] = (uint32_t)p[4 * i] | (uint32_t)p[4 * i + 1] << 8 |
               (uint32_t)p[4 * i + 2] << 16 | (uint32_t)p[4 * i + 3] << 24;
    uint32_t a = h[0], b = h[1], c = h[2], d = h[3];
    for (int i = 0; i < 64; i++) {
        uint32_t f;
        int g, r = i >> 4;
        if (r == 0) {
            f = (b & c) | (~b & d);
            g = i;
        } else if (r == 1) {
            f = (d & b) | (~d & c);
            g = (5 * i + 1) & 15;
        } else if (r == 2) {
            f = b ^ c ^ d;
            g = (3 * i + 5) & 15;
        } else {
            f = c ^ (b | ~d);
            g = (7 * i) & 15;
        }
        uint32_t t = d;
        d = c;
        c = b;
        b = b + rotl(a + f + K[i] + w[g], S[r * 4 + (i & 3)]);
        a = t;
    }
    h[0] += a;
    h[1] += b;
    h[2] += c;
    h[3] += d;
}

void parke_md5_init(ParkeMd5 *m)
{
    m->h[0] = 0x67452301u;
    m->h[1] = 0xefcdab89u;
    m->h[2] = 0x98badcfeu;
    m->h[3] = 0x10325476u;
    m->len = 0;
}

void parke_md5_update(ParkeMd5 *m, const void *data, size_t len)
{
    const uint8_t *p = data;
    size_t fill = (size_t)(m->len & 63);
    m->len += len;
    if (fill) {
        size_t n = 64 - fill < len ? 64 - fill : len;
        memcpy(m->buf + fill, p, n);
        p += n;
        len -= n;
        if (fill + n < 64)
            return;
        block(m->h, m->buf);
    }
    for (; len >= 64; p += 64, len -= 64)
        block(m->h, p);
    if (len)
        memcpy(m->buf, p, len);
}

void parke_md5_final(ParkeMd5 *m, uint8_t digest[16])
{
    uint64_t bits = m->len * 8;
    uint8_t pad[72] = { 0x80 };
    size_t fill = (size_t)(m->len & 63);
    size_t n = fill < 56 ? 56 - fill : 120 - fill;
    for (int i = 0; i < 8; i++)
        pad[n + i] = (uint8_t)(bits >> (8 * i));
    parke_md5_update(m, pad, n + 8);
    for (int i = 0; i < 16; i++)
        digest[i] = (uint8_t)(m->h[i >> 2] >> (8 * (i & 3)));
}

void parke_md5_picture(const ParkePicture *pic, uint8_t digest[16])
{
    ParkeMd5 m;
    parke_md5_init(&m);
    for (int p = 0; p < 3; p++) {
        int w = p ? (pic->w + 1) / 2 : pic->w, h = p ? (pic->h + 1) / 2 : pic->h;
        for (int y = 0; y < h; y++)
            parke_md5_update(&m, pic->data[p] + y * pic->stride[p], (size_t)w);
    }
    parke_md5_final(&m, digest);
}

void parke_md5_hex(const uint8_t digest[16], char hex[33])
{
    static const char d[] = "0123456789abcdef";
    for (int i = 0; i < 16; i++) {
        hex[2 * i] = d[digest[i] >> 4];
        hex[2 * i + 1] = d[digest[i] & 15];
    }
    hex[32] = 0;
}
