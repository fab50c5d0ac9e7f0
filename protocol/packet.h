/*
 * Packets of parke (normative: docs/bitstream.md, 3).  Every packet is at
 * most PARKE_PACKET_MAX bytes, so the same packets travel in files, over TCP
 * (each preceded by a 16-bit length) and over UDP (one per datagram).
 *
 *   sync u(16) = 0x706B ("pk")   version u(4)   flags u(4)   type u(8)
 *   stream_id u(8)   seq u(16)   timestamp u(32)   payload_length u(16)
 *   [frag_index u(16)  frag_count u(16)]   when flags & PARKE_PKT_FLAG_FRAG
 *   payload (payload_length bytes)
 *   crc u(32): CRC-32 of every byte from sync to the end of the payload
 */
#ifndef PARKE_PACKET_H
#define PARKE_PACKET_H

#include <stddef.h>
#include <stdint.h>

#define PARKE_PACKET_SYNC 0x706Bu
#define PARKE_PACKET_VERSION 1
#define PARKE_PACKET_MAX 1200
#define PARKE_PACKET_HEADER 13          /* without the fragment fields */
#define PARKE_PACKET_FRAG_HEADER 17     /* with them */
#define PARKE_PACKET_CRC 4
#define PARKE_PACKET_MIN (PARKE_PACKET_HEADER + PARKE_PACKET_CRC)
/* Largest payload of an unfragmented packet, and of one fragment. */
#define PARKE_PACKET_MAX_PAYLOAD (PARKE_PACKET_MAX - PARKE_PACKET_HEADER - PARKE_PACKET_CRC)
#define PARKE_FRAG_MAX_PAYLOAD (PARKE_PACKET_MAX - PARKE_PACKET_FRAG_HEADER - PARKE_PACKET_CRC)

#define PARKE_PKT_FLAG_FRAG 0x1         /* fragment fields present */
#define PARKE_PKT_FLAGS_KNOWN 0x1       /* the other flag bits are reserved, 0 */

/* Packet types (the message a packet carries, docs/bitstream.md, 5). */
enum ParkePacketType {
    PARKE_PKT_SEQUENCE_HEADER = 1,
    PARKE_PKT_SPECIFIC_MODEL = 2,   /* fragmentable */
    PARKE_PKT_KEYFRAME_TEXTURE = 3, /* fragmentable */
    PARKE_PKT_FRAMES = 4,
    PARKE_PKT_FACE_LOST = 5,
    PARKE_PKT_FACE_FOUND = 6,
    PARKE_PKT_END_OF_STREAM = 7,
    PARKE_PKT_TEXTURE_PATCH = 8,    /* fragmentable; a second texture (5.10) */
    /* Back channel, receiver to sender (docs/bitstream.md 5.9); a decoder
     * skips it like a reserved type (parke_packet_type_known() is 0). */
    PARKE_PKT_REFRESH_REQUEST = 9,
    /* 0 and 10..255 are reserved: a decoder skips them (and type 9). */
};

typedef struct ParkePacketHeader {
    uint8_t version;            /* PARKE_PACKET_VERSION */
    uint8_t flags;              /* PARKE_PKT_FLAG_* */
    uint8_t type;               /* enum ParkePacketType */
    uint8_t stream_id;
    uint16_t seq;               /* +1 per packet of a stream, modulo 2^16 */
    uint32_t timestamp;         /* frame number (frame periods of the sequence) */
    uint16_t payload_length;
    uint16_t frag_index;        /* only with PARKE_PKT_FLAG_FRAG */
    uint16_t frag_count;        /* 2..65535, frag_index < frag_count */
} ParkePacketHeader;

/* 1 when type is one this version decodes (1..8), 0 for reserved types. */
int parke_packet_type_known(unsigned type);
/* "sequence_header", "frames", ... or "reserved" (for logs). */
const char *parke_packet_type_name(unsigned type);
/* 1 for the types whose messages may be split into fragments (2, 3, 8 and the
 * reserved types but 9). */
int parke_packet_type_fragmentable(unsigned type);

/* The validator used by writer and parser: PARKE_ERR_UNSUPPORTED for
 * another version or reserved flags, PARKE_ERR_DATA for inconsistent
 * fragment fields, PARKE_ERR_LIMIT when the packet would exceed 1200 bytes. */
int parke_packet_header_check(const ParkePacketHeader *h);
/* Bytes of the header (13 or 17). */
size_t parke_packet_header_size(const ParkePacketHeader *h);

/* Write header, payload (h->payload_length bytes) and CRC into buf.  Returns
 * the packet size or a negative error (PARKE_ERR(ENOBUFS): cap too small). */
int parke_packet_write(uint8_t *buf, size_t cap, const ParkePacketHeader *h,
                       const uint8_t *payload);

/*
 * Stateless inspector: parse the header at buf (len bytes available) without
 * checking the CRC.  Returns the whole packet size (which may exceed len:
 * then read more), PARKE_ERR(EAGAIN) when fewer than 13 bytes are there,
 * PARKE_ERR_DATA for a bad sync word, or the validator's error.
 */
int parke_packet_peek(const uint8_t *buf, size_t len, ParkePacketHeader *h);
/* Parse and check the CRC.  On success returns the packet size and sets
 * *payload to the payload inside buf; PARKE_ERR_DATA on a CRC mismatch or
 * when len is shorter than the packet. */
int parke_packet_parse(const uint8_t *buf, size_t len, ParkePacketHeader *h,
                       const uint8_t **payload);

/* Fragmenter: splits a message into the packets that carry it. */
typedef struct ParkeFragmenter {
    ParkePacketHeader h;        /* template: type, stream_id, timestamp */
    const uint8_t *msg;
    size_t size;
    size_t offset;
    uint16_t next_seq;
    uint16_t index, count;
} ParkeFragmenter;

/*
 * Start splitting msg (size bytes) of the given type.  A message that fits
 * one packet (size <= PARKE_PACKET_MAX_PAYLOAD) gives one unfragmented
 * packet; a larger one of a fragmentable type gives ceil(size / 1179)
 * fragments, all but the last carrying PARKE_FRAG_MAX_PAYLOAD bytes.  *seq is
 * the stream's sequence counter; it is advanced by the number of packets.
 * Returns the packet count, PARKE_ERR_LIMIT when the message is too large
 * for its type (or for 65535 fragments).
 */
int parke_fragmenter_init(ParkeFragmenter *f, uint8_t type, uint8_t stream_id,
                          uint32_t timestamp, uint16_t *seq,
                          const uint8_t *msg, size_t size);
/* Write the next packet into buf (cap >= PARKE_PACKET_MAX is always enough).
 * Returns its size, 0 when all packets were written, or a negative error. */
int parke_fragmenter_next(ParkeFragmenter *f, uint8_t *buf, size_t cap);

/* A whole message, as the reassembler hands it out. */
typedef struct ParkeMessage {
    uint8_t type;
    uint8_t stream_id;
    uint16_t seq;               /* of its first packet */
    uint32_t timestamp;
    const uint8_t *data;        /* valid until the next push or free */
    size_t size;
} ParkeMessage;

typedef struct ParkeReassemblerSettings {
    size_t max_message_size;    /* default 1 MiB, at most PARKE_REASM_MAX_MESSAGE */
    int max_partials;           /* concurrent partial messages, default 4, 1..64 */
    int max_age;                /* a partial that got no fragment during the last
                                   max_age pushed packets (of any stream) is
                                   dropped; default 2048, 1..32767 */
} ParkeReassemblerSettings;

#define PARKE_REASM_MAX_MESSAGE (64u << 20)
#define PARKE_REASM_MAX_PARTIALS 64

typedef struct ParkeReassemblerStats {
    uint64_t messages, fragments, duplicates, evicted, rejected;
} ParkeReassemblerStats;

typedef struct ParkeReassembler ParkeReassembler;

void parke_reassembler_default_settings(ParkeReassemblerSettings *s);
int parke_reassembler_open(ParkeReassembler **out, const ParkeReassemblerSettings *s);
void parke_reassembler_close(ParkeReassembler **r);
/*
 * Feed one packet (already checked by parke_packet_parse).  Returns 1 when
 * *out holds a complete message (an unfragmented packet's payload, or a
 * reassembled one), 0 when the packet was stored or was a duplicate,
 * PARKE_ERR_LIMIT when the message is larger than the settings allow,
 * PARKE_ERR_DATA when fragments of one message disagree (that partial is
 * dropped), PARKE_ERR(ENOMEM).  Incomplete messages never come out: the
 * caller sees a missing message as a gap.
 */
int parke_reassembler_push(ParkeReassembler *r, const ParkePacketHeader *h,
                           const uint8_t *payload, ParkeMessage *out);
/* Number of partial messages held now. */
int parke_reassembler_partials(const ParkeReassembler *r);
const ParkeReassemblerStats *parke_reassembler_stats(const ParkeReassembler *r);

#endif
