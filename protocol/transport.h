/*
 * Transports: carry the packets of docs/bitstream.md (section 3.4) between
 * two ends.  Three kinds share one small interface:
 *
 *   file  the container of section 6 (one direction: a reader or a writer);
 *   tcp   a byte stream, each packet preceded by its size as u(16);
 *   udp   one packet per datagram.
 *
 *   ParkeTransportSettings s;
 *   parke_transport_default_settings(&s);
 *   parke_transport_open(&t, "udp://127.0.0.1:5000", PARKE_TRANSPORT_CONNECT, &s);
 *   parke_transport_send(t, packet, size);
 *   n = parke_transport_recv(t, buf, sizeof(buf), timeout_ms);
 *   parke_transport_close(&t);
 *
 * Both network kinds are bidirectional (the receiver's back channel uses
 * the same transport).  Every received packet is checked (header validator
 * and CRC, parke_packet_parse) and, when the settings name one, for its
 * stream_id; what fails is dropped and counted in the stats, never handed
 * out.  Memory is fixed at open: one packet of input buffer, and for TCP a
 * bounded output queue (a packet that does not fit is dropped and counted,
 * as a real-time sender would rather lose a packet than fall behind).
 *
 * Nothing blocks longer than the timeout a call is given: sockets are
 * non-blocking and waits are poll().  parke_transport_fd() gives the
 * descriptor for the caller's own poll loop.
 */
#ifndef PARKE_TRANSPORT_H
#define PARKE_TRANSPORT_H

#include <stddef.h>
#include <stdint.h>

#include "packet.h"

enum ParkeTransportMode {
    /* file: read packets.  tcp: accept one peer on the address (another
     * may connect once it has gone).  udp: bind the address; the peer is
     * the sender of the first valid packet, later strangers are dropped. */
    PARKE_TRANSPORT_LISTEN = 0,
    /* file: write packets.  tcp: connect to the address.  udp: send to the
     * address, accept packets only from it. */
    PARKE_TRANSPORT_CONNECT = 1,
};

typedef struct ParkeTransportSettings {
    /* Accept only packets of this stream_id (0..255); default -1: any. */
    int stream_id;
    /* TCP: bytes of the output queue (PARKE_PACKET_MAX + 2 .. 1 MiB); default
     * 64 KiB. */
    size_t tcp_queue_bytes;
    /* TCP connect: how long open may wait for the connection, ms (0..60000);
     * default 5000. */
    int connect_timeout_ms;
} ParkeTransportSettings;

typedef struct ParkeTransportStats {
    uint64_t sent, sent_bytes;          /* packets handed to the system */
    uint64_t received, received_bytes;  /* valid packets handed out */
    uint64_t dropped_invalid;   /* bad sync, header or CRC; datagram size != packet size */
    uint64_t dropped_stranger;  /* another stream_id, or (udp) another sender */
    uint64_t dropped_length;    /* tcp: forged length prefix (< 17 or > 1200) */
    uint64_t dropped_send;      /* send: queue full or the system refused it */
    uint64_t disconnects;       /* tcp: peer gone or framing lost (connection closed) */
} ParkeTransportStats;

typedef struct ParkeTransport ParkeTransport;

void parke_transport_default_settings(ParkeTransportSettings *s);

/*
 * Open a transport.  url is "file:PATH" (or a plain path), "tcp://HOST:PORT"
 * or "udp://HOST:PORT", HOST a numeric IPv4 address.  A port 0 to listen on
 * picks a free one (parke_transport_port).  Returns 0, PARKE_ERR(EINVAL) for
 * a bad url or settings, PARKE_ERR(ENOMEM), or the negative errno of the
 * system call that failed (connection refused, address in use, ...).
 */
int parke_transport_open(ParkeTransport **out, const char *url, int mode,
                         const ParkeTransportSettings *s);
/* Safe on NULL and *t == NULL; sets *t to NULL.  TCP: pending output that
 * can be written without waiting is written first. */
void parke_transport_close(ParkeTransport **t);

/*
 * Send one packet (a whole, valid one: size <= PARKE_PACKET_MAX).  Returns 0
 * when it was handed on, 1 when it was dropped (counted: full queue, udp
 * without a peer yet, a transient system refusal), PARKE_ERR(EINVAL) for a
 * bad argument or a file opened for reading, PARKE_ERR(EPIPE) when the tcp
 * peer has gone (connect mode), PARKE_ERR(EIO) for a file write error.
 */
int parke_transport_send(ParkeTransport *t, const uint8_t *packet, size_t size);
/*
 * Receive the next valid packet into buf (cap >= PARKE_PACKET_MAX), waiting
 * up to timeout_ms (0: do not wait; < 0: wait without limit).  Returns its
 * size, PARKE_ERR(EAGAIN) when none came in time, PARKE_ERR_EOF at the end
 * of a file or when a tcp peer of a connect-mode transport has gone (a
 * listening one waits for the next peer), PARKE_ERR(EINVAL), or a negative
 * errno.  Invalid and foreign packets are dropped and counted, and the wait
 * goes on until the timeout.
 */
int parke_transport_recv(ParkeTransport *t, uint8_t *buf, size_t cap, int timeout_ms);
/* Write queued tcp output, waiting up to timeout_ms; 0 when all is out,
 * PARKE_ERR(EAGAIN) when some remains. */
int parke_transport_flush(ParkeTransport *t, int timeout_ms);

/* The descriptor to poll for input (-1 for files and before a tcp peer). */
int parke_transport_fd(const ParkeTransport *t);
/* The local port (network transports), 0 otherwise. */
int parke_transport_port(const ParkeTransport *t);
/* 1 while a peer is known (tcp connected; udp: connect mode, or a listening
 * socket that has received a valid packet). */
int parke_transport_has_peer(const ParkeTransport *t);
const ParkeTransportStats *parke_transport_stats(const ParkeTransport *t);

#endif
