#include <string.h>

#include "parke/common.h"
#include "crc32.h"
#include "packet.h"

int parke_packet_type_known(unsigned type)
{
    return type >= PARKE_PKT_SEQUENCE_HEADER && type <= PARKE_PKT_TEXTURE_PATCH;
}

const char *parke_packet_type_name(unsigned type)
{
    static const char *const names[] = {
        "reserved", "sequence_header", "specific_model", "keyframe_texture", "frames",
        "face_lost", "face_found", "end_of_stream", "texture_patch",
    };
    return type < sizeof(names) / sizeof(names[0]) ? names[type] : "reserved";
}

int parke_packet_type_fragmentable(unsigned type)
{
    /* reserved types may be fragmented (5.1), so a later version can add
     * large messages; the back channel's requests are never split */
    return type == PARKE_PKT_SPECIFIC_MODEL || type == PARKE_PKT_KEYFRAME_TEXTURE ||
           type == PARKE_PKT_TEXTURE_PATCH ||
           (!parke_packet_type_known(type) && type != PARKE_PKT_REFRESH_REQUEST);
}

size_t parke_packet_header_size(const ParkePacketHeader *h)
{
    return (h->flags & PARKE_PKT_FLAG_FRAG) ? PARKE_PACKET_FRAG_HEADER : PARKE_PACKET_HEADER;
}

int parke_packet_header_check(const ParkePacketHeader *h)
{
    if (h->version != PARKE_PACKET_VERSION || (h->flags & ~PARKE_PKT_FLAGS_KNOWN))
        return PARKE_ERR_UNSUPPORTED;
    size_t total = parke_packet_header_size(h) + h->payload_length + PARKE_PACKET_CRC;
    if (total > PARKE_PACKET_MAX)
        return PARKE_ERR_LIMIT;
    if (!(h->flags & PARKE_PKT_FLAG_FRAG))
        return 0;
    /* Known types that are never split must not carry fragment fields;
     * reserved types may (a decoder skips them whole or in pieces). */
    if (parke_packet_type_known(h->type) && !parke_packet_type_fragmentable(h->type))
        return PARKE_ERR_DATA;
    if (h->frag_count < 2 || h->frag_index >= h->frag_count)
        return PARKE_ERR_DATA;
    /* Fixed fragment size: every fragment but the last is full, so that
     * fragment i starts at byte i * PARKE_FRAG_MAX_PAYLOAD of the message. */
    if (h->frag_index + 1 < h->frag_count ? h->payload_length != PARKE_FRAG_MAX_PAYLOAD
                                          : h->payload_length == 0)
        return PARKE_ERR_DATA;
    return 0;
}

static void put16(uint8_t *p, unsigned v)
{
    p[0] = (uint8_t)(v >> 8);
    p[1] = (uint8_t)v;
}

static void put32(uint8_t *p, uint32_t v)
{
    put16(p, v >> 16);
    put16(p + 2, v & 0xFFFF);
}

static unsigned get16(const uint8_t *p)
{
    return (unsigned)p[0] << 8 | p[1];
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)get16(p) << 16 | get16(p + 2);
}

int parke_packet_write(uint8_t *buf, size_t cap, const ParkePacketHeader *h,
                       const uint8_t *payload)
{
    if (!buf || !h || (h->payload_length && !payload))
        return PARKE_ERR(EINVAL);
    int ret = parke_packet_header_check(h);
    if (ret < 0)
        return ret;
    size_t hs = parke_packet_header_size(h);
    size_t total = hs + h->payload_length + PARKE_PACKET_CRC;
    if (cap < total)
        return PARKE_ERR(ENOBUFS);
    put16(buf, PARKE_PACKET_SYNC);
    buf[2] = (uint8_t)(h->version << 4 | h->flags);
    buf[3] = h->type;
    buf[4] = h->stream_id;
    put16(buf + 5, h->seq);
    put32(buf + 7, h->timestamp);
    put16(buf + 11, h->payload_length);
    if (h->flags & PARKE_PKT_FLAG_FRAG) {
        put16(buf + 13, h->frag_index);
        put16(buf + 15, h->frag_count);
    }
    if (h->payload_length)
        memmove(buf + hs, payload, h->payload_length);
    put32(buf + hs + h->payload_length, parke_crc32(0, buf, hs + h->payload_length));
    return (int)total;
}

int parke_packet_peek(const uint8_t *buf, size_t len, ParkePacketHeader *h)
{
    if (!buf || !h)
        return PARKE_ERR(EINVAL);
    if (len < PARKE_PACKET_HEADER)
        return PARKE_ERR(EAGAIN);
    if (get16(buf) != PARKE_PACKET_SYNC)
        return PARKE_ERR_DATA;
    memset(h, 0, sizeof(*h));
    h->version = buf[2] >> 4;
    h->flags = buf[2] & 15;
    h->type = buf[3];
    h->stream_id = buf[4];
    h->seq = (uint16_t)get16(buf + 5);
    h->timestamp = get32(buf + 7);
    h->payload_length = (uint16_t)get16(buf + 11);
    if (h->version != PARKE_PACKET_VERSION)
        return PARKE_ERR_UNSUPPORTED;
    if (h->flags & PARKE_PKT_FLAG_FRAG) {
        if (len < PARKE_PACKET_FRAG_HEADER)
            return PARKE_ERR(EAGAIN);
        h->frag_index = (uint16_t)get16(buf + 13);
        h->frag_count = (uint16_t)get16(buf + 15);
    }
    int ret = parke_packet_header_check(h);
    if (ret < 0)
        return ret;
    return (int)(parke_packet_header_size(h) + h->payload_length + PARKE_PACKET_CRC);
}

int parke_packet_parse(const uint8_t *buf, size_t len, ParkePacketHeader *h,
                       const uint8_t **payload)
{
    int size = parke_packet_peek(buf, len, h);
    if (size == PARKE_ERR(EAGAIN))
        return PARKE_ERR_DATA;
    if (size < 0)
        return size;
    if ((size_t)size > len)
        return PARKE_ERR_DATA;
    size_t body = (size_t)size - PARKE_PACKET_CRC;
    if (parke_crc32(0, buf, body) != get32(buf + body))
        return PARKE_ERR_DATA;
    if (payload)
        *payload = buf + parke_packet_header_size(h);
    return size;
}

int parke_fragmenter_init(ParkeFragmenter *f, uint8_t type, uint8_t stream_id,
                          uint32_t timestamp, uint16_t *seq,
                          const uint8_t *msg, size_t size)
{
    if (!f || !seq || (size && !msg))
        return PARKE_ERR(EINVAL);
    memset(f, 0, sizeof(*f));
    f->h.version = PARKE_PACKET_VERSION;
    f->h.type = type;
    f->h.stream_id = stream_id;
    f->h.timestamp = timestamp;
    f->msg = msg;
    f->size = size;
    f->next_seq = *seq;
    if (size <= PARKE_PACKET_MAX_PAYLOAD) {
        f->count = 1;
    } else {
        size_t n = (size + PARKE_FRAG_MAX_PAYLOAD - 1) / PARKE_FRAG_MAX_PAYLOAD;
        if (!parke_packet_type_fragmentable(type) || n > UINT16_MAX)
            return PARKE_ERR_LIMIT;
        f->count = (uint16_t)n;
        f->h.flags = PARKE_PKT_FLAG_FRAG;
        f->h.frag_count = (uint16_t)n;
    }
    *seq = (uint16_t)(*seq + f->count);
    return f->count;
}

int parke_fragmenter_next(ParkeFragmenter *f, uint8_t *buf, size_t cap)
{
    if (!f || !buf)
        return PARKE_ERR(EINVAL);
    if (f->index >= f->count)
        return 0;
    size_t chunk = f->size - f->offset;
    if (f->count > 1 && chunk > PARKE_FRAG_MAX_PAYLOAD)
        chunk = PARKE_FRAG_MAX_PAYLOAD;
    f->h.seq = f->next_seq;
    f->h.payload_length = (uint16_t)chunk;
    f->h.frag_index = f->count > 1 ? f->index : 0;
    int ret = parke_packet_write(buf, cap, &f->h, f->msg ? f->msg + f->offset : NULL);
    if (ret < 0)
        return ret;
    f->offset += chunk;
    f->index++;
    f->next_seq++;
    return ret;
}
