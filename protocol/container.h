/*
 * The parke file container (normative: docs/bitstream.md, 6): an 8-byte file
 * header ("PARKE", version, two reserved bytes) followed by packets back to
 * back.  The reader names the byte offset of every problem and, after one,
 * resynchronises on the next packet sync word that starts a whole packet
 * with a valid header and CRC.
 */
#ifndef PARKE_CONTAINER_H
#define PARKE_CONTAINER_H

#include <stddef.h>
#include <stdint.h>

#include "packet.h"

#define PARKE_CONTAINER_MAGIC "PARKE"
#define PARKE_CONTAINER_VERSION 1
#define PARKE_CONTAINER_HEADER 8

/* Read up to n bytes into buf; returns the count (0 at the end) or a
 * negative error.  Write all n bytes; returns 0 or a negative error. */
typedef int (*ParkeReadFn)(void *opaque, uint8_t *buf, size_t n);
typedef int (*ParkeWriteFn)(void *opaque, const uint8_t *buf, size_t n);

typedef struct ParkeContainerReader ParkeContainerReader;

typedef struct ParkeContainerStats {
    uint64_t packets;
    uint64_t errors;
    uint64_t skipped_bytes;     /* bytes passed over while resynchronising */
} ParkeContainerStats;

/*
 * Open a reader and check the file header: PARKE_ERR_DATA when the magic is
 * wrong (or the file is shorter than 8 bytes), PARKE_ERR_UNSUPPORTED for
 * another version.  On failure *out is NULL.
 */
int parke_container_reader_open(ParkeContainerReader **out, ParkeReadFn read, void *opaque);
/* A reader over a memory buffer (which must outlive the reader). */
int parke_container_reader_open_mem(ParkeContainerReader **out, const uint8_t *data, size_t size);
void parke_container_reader_close(ParkeContainerReader **r);
/*
 * Next packet.  Returns its size with *h filled and *packet pointing at the
 * whole packet (valid until the next call; the payload starts at
 * parke_packet_header_size(h)), PARKE_ERR_EOF at the end, or a negative
 * error for a problem at parke_container_error_offset() (PARKE_ERR_DATA:
 * bad sync, CRC mismatch, truncated packet; PARKE_ERR_UNSUPPORTED: another
 * packet version; a read error from the callback).  After a data error the
 * next call resynchronises and continues.
 */
int parke_container_read(ParkeContainerReader *r, ParkePacketHeader *h,
                         const uint8_t **packet);
/* Byte offset from the start of the file of the last problem. */
uint64_t parke_container_error_offset(const ParkeContainerReader *r);
/* A short text for the last problem ("CRC mismatch", ...), never NULL. */
const char *parke_container_error_text(const ParkeContainerReader *r);
const ParkeContainerStats *parke_container_stats(const ParkeContainerReader *r);

/* The 8 bytes of the file header. */
void parke_container_header(uint8_t out[PARKE_CONTAINER_HEADER]);

typedef struct ParkeContainerWriter ParkeContainerWriter;
/* Open a writer; it writes the file header at once. */
int parke_container_writer_open(ParkeContainerWriter **out, ParkeWriteFn write, void *opaque);
/* Append one packet after checking it (header validator and CRC). */
int parke_container_write(ParkeContainerWriter *w, const uint8_t *packet, size_t size);
void parke_container_writer_close(ParkeContainerWriter **w);

#endif
