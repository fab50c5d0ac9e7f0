/* Shared by the transport implementations (transport*.c); not public. */
#ifndef PARKE_TRANSPORT_INTERNAL_H
#define PARKE_TRANSPORT_INTERNAL_H

#include <netinet/in.h>
#include <stdio.h>

#include "container.h"
#include "transport.h"

enum { PARKE_TRANSPORT_FILE, PARKE_TRANSPORT_TCP, PARKE_TRANSPORT_UDP };

struct ParkeTransport {
    int kind, mode;
    ParkeTransportSettings s;
    ParkeTransportStats st;
    /* network */
    struct sockaddr_in addr;    /* the url's address */
    struct sockaddr_in peer;
    int have_peer;
    int fd;                     /* the connection / the datagram socket, or -1 */
    int lfd;                    /* tcp listen socket, or -1 */
    int peer_gone;              /* tcp connect mode: the connection ended */
    /* tcp input: one length prefix and packet at most */
    uint8_t in[2 + PARKE_PACKET_MAX];
    size_t in_len;
    /* tcp output queue: bytes out[out_pos..out_len) wait to be written */
    uint8_t *out;
    size_t out_pos, out_len, out_cap;
    /* file */
    FILE *f;
    int own_file;
    ParkeContainerReader *cr;
    ParkeContainerWriter *cw;
};

/* Monotonic clock in ms. */
int64_t parke_transport_now_ms(void);
/* Remaining ms until deadline (deadline < 0: no limit, returns -1). */
int parke_transport_left_ms(int64_t deadline);
/* Check a received packet: 0 when valid and of our stream, else 1 after
 * counting the drop (invalid or stranger). */
int parke_transport_check(ParkeTransport *t, const uint8_t *buf, size_t n);
int parke_transport_set_nonblock(int fd);

int parke_transport_file_open(ParkeTransport *t, const char *path);
void parke_transport_file_close(ParkeTransport *t);
int parke_transport_file_send(ParkeTransport *t, const uint8_t *p, size_t n);
int parke_transport_file_recv(ParkeTransport *t, uint8_t *buf, size_t cap);

int parke_transport_tcp_open(ParkeTransport *t);
void parke_transport_tcp_close(ParkeTransport *t);
int parke_transport_tcp_send(ParkeTransport *t, const uint8_t *p, size_t n);
int parke_transport_tcp_recv(ParkeTransport *t, uint8_t *buf, size_t cap, int timeout_ms);
int parke_transport_tcp_flush(ParkeTransport *t, int timeout_ms);

int parke_transport_udp_open(ParkeTransport *t);
int parke_transport_udp_send(ParkeTransport *t, const uint8_t *p, size_t n);
int parke_transport_udp_recv(ParkeTransport *t, uint8_t *buf, size_t cap, int timeout_ms);

#endif
