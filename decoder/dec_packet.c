/* Packets into messages: the packet check (docs/bitstream.md 3.1), the
 * stream filter, reassembly (3.3) and the dispatch of whole messages (5.1,
 * section 8 for what is skipped). */
#include <stdio.h>
#include <string.h>

#include "dec_internal.h"

static int dispatch(ParkeDecoder *d, const ParkeMessage *m)
{
    if (d->ended && m->type != PARKE_PKT_SEQUENCE_HEADER)
        return 0;   /* after end_of_stream only a new sequence counts */
    switch (m->type) {
    case PARKE_PKT_SEQUENCE_HEADER: return parke_dec_sequence_header(d, m);
    case PARKE_PKT_SPECIFIC_MODEL: return parke_dec_specific_model(d, m);
    case PARKE_PKT_KEYFRAME_TEXTURE: return parke_dec_keyframe_texture(d, m);
    case PARKE_PKT_FRAMES: return parke_dec_frames(d, m);
    case PARKE_PKT_FACE_LOST:
    case PARKE_PKT_FACE_FOUND: return parke_dec_face_event(d, m);
    case PARKE_PKT_END_OF_STREAM: return parke_dec_end_of_stream(d, m);
    case PARKE_PKT_TEXTURE_PATCH: return parke_dec_texture_patch(d, m);
    }
    /* reserved types (0, 9..255): skipped without any other effect (5.1) */
    parke_dec_log(d, PARKE_LOG_DEBUG, "packet seq %u: skipping a message of reserved type %u",
                  m->seq, m->type);
    return 0;
}

/* The packet header's fields for a log line, when at least they parse. */
static void describe(const uint8_t *data, size_t size, char *buf, size_t len)
{
    ParkePacketHeader h;
    if (parke_packet_peek(data, size, &h) >= 0)
        snprintf(buf, len, "packet seq %u (%s, timestamp %u, %zu bytes)", h.seq,
                 parke_packet_type_name(h.type), h.timestamp, size);
    else
        snprintf(buf, len, "packet of %zu bytes", size);
}

static int refuse_packet(ParkeDecoder *d, const uint8_t *data, size_t size, int err,
                         const char *why)
{
    char what[96];
    describe(data, size, what, sizeof(what));
    d->stats.bad_packets++;
    parke_dec_log(d, PARKE_LOG_WARNING, "%s: %s: skipped", what, why);
    return err;
}

static int check_packet(ParkeDecoder *d, const uint8_t *data, size_t size,
                        ParkePacketHeader *h, const uint8_t **payload)
{
    int ret = parke_packet_peek(data, size, h);
    if (ret == PARKE_ERR(EAGAIN))
        return refuse_packet(d, data, size, PARKE_ERR_DATA, "shorter than a packet header");
    if (ret == PARKE_ERR_UNSUPPORTED)
        return refuse_packet(d, data, size, ret, "unsupported packet version or flags");
    if (ret == PARKE_ERR_LIMIT)
        return refuse_packet(d, data, size, ret, "longer than 1200 bytes");
    if (ret < 0)
        return refuse_packet(d, data, size, ret, "bad sync word or header");
    if ((size_t)ret != size)
        return refuse_packet(d, data, size, PARKE_ERR_DATA,
                             (size_t)ret > size ? "cut short (payload_length runs past the end)"
                                                : "followed by extra bytes");
    if ((ret = parke_packet_parse(data, size, h, payload)) < 0)
        return refuse_packet(d, data, size, ret, "CRC mismatch");
    return 0;
}

int parke_decoder_send_packet(ParkeDecoder *d, const uint8_t *data, size_t size)
{
    if (!d || (!data && size))
        return PARKE_ERR(EINVAL);
    if (d->ended == 2)
        return PARKE_ERR(EINVAL);   /* drained: no more input by contract */
    if (parke_dec_pending(d))
        return PARKE_ERR(EAGAIN);
    if (!data) {
        /* A lost frames group shows in the next group's timestamp, where its
         * frames are concealed; nothing else to do here. */
        d->stats.lost_packets++;
        parke_dec_log(d, PARKE_LOG_DEBUG, "a packet was lost");
        return 0;
    }
    d->stats.packets++;
    ParkePacketHeader h;
    const uint8_t *payload;
    int ret = check_packet(d, data, size, &h, &payload);
    if (ret < 0)
        return ret;
    if (d->stream_id < 0)
        d->stream_id = h.stream_id;
    if (h.stream_id != d->stream_id) {
        d->stats.bad_packets++;
        parke_dec_log(d, PARKE_LOG_DEBUG, "packet seq %u: stream %u is not stream %d: ignored",
                      h.seq, h.stream_id, d->stream_id);
        return 0;
    }
    ParkeMessage m;
    ret = parke_reassembler_push(d->reasm, &h, payload, &m);
    if (ret < 0) {
        d->stats.refused_messages++;
        parke_dec_log(d, PARKE_LOG_WARNING, "packet seq %u (%s, fragment %u of %u): %s: the message is lost",
                      h.seq, parke_packet_type_name(h.type), h.frag_index, h.frag_count,
                      ret == PARKE_ERR_LIMIT ? "message larger than max_message_size"
                      : ret == PARKE_ERR(ENOMEM) ? "out of memory" : "fragments that disagree");
        return ret;
    }
    if (ret == 0)
        return 0;
    d->stats.messages++;
    ret = dispatch(d, &m);
    if (ret < 0)
        d->stats.refused_messages++;
    return ret;
}

int parke_decoder_drain(ParkeDecoder *d)
{
    if (!d)
        return PARKE_ERR(EINVAL);
    d->ended = 2;
    return 0;
}
