/*
 * UDP transport: one packet per datagram (docs/bitstream.md 3.4).  A
 * datagram is valid when it holds exactly one valid packet; anything else
 * (a longer or shorter datagram, garbage, a stranger's stream) is dropped
 * and counted.
 */
#define _GNU_SOURCE 1 /* accept4, SOCK_NONBLOCK, MSG_NOSIGNAL */
#include <arpa/inet.h>
#include <poll.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "parke/common.h"
#include "transport_internal.h"

int parke_transport_udp_open(ParkeTransport *t)
{
    int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (fd < 0)
        return PARKE_ERR(errno);
    t->fd = fd;
    if (t->mode == PARKE_TRANSPORT_LISTEN) {
        int one = 1;
        setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
        if (bind(fd, (struct sockaddr *)&t->addr, sizeof(t->addr)) < 0)
            return PARKE_ERR(errno);
        return 0;
    }
    /* connected: the kernel delivers only the peer's datagrams */
    if (connect(fd, (struct sockaddr *)&t->addr, sizeof(t->addr)) < 0)
        return PARKE_ERR(errno);
    t->peer = t->addr;
    t->have_peer = 1;
    return 0;
}

int parke_transport_udp_send(ParkeTransport *t, const uint8_t *p, size_t n)
{
    if (!t->have_peer) {
        t->st.dropped_send++;
        return 1;
    }
    ssize_t ret;
    do {
        if (t->mode == PARKE_TRANSPORT_CONNECT)
            ret = send(t->fd, p, n, MSG_DONTWAIT | MSG_NOSIGNAL);
        else
            ret = sendto(t->fd, p, n, MSG_DONTWAIT | MSG_NOSIGNAL, (struct sockaddr *)&t->peer,
                         sizeof(t->peer));
    } while (ret < 0 && errno == EINTR);
    if (ret != (ssize_t)n) {
        /* full socket buffer, or ECONNREFUSED from an earlier datagram that
         * found nobody: a datagram network loses packets, the call goes on */
        t->st.dropped_send++;
        return 1;
    }
    t->st.sent++;
    t->st.sent_bytes += n;
    return 0;
}

static int same_addr(const struct sockaddr_in *a, const struct sockaddr_in *b)
{
    return a->sin_port == b->sin_port && a->sin_addr.s_addr == b->sin_addr.s_addr;
}

/* One datagram: its size, 0 when none waits, or a negative error. */
static int read_datagram(ParkeTransport *t, uint8_t *buf, size_t cap, struct sockaddr_in *src)
{
    socklen_t len = sizeof(*src);
    memset(src, 0, sizeof(*src));
    ssize_t n = recvfrom(t->fd, buf, cap > PARKE_PACKET_MAX ? PARKE_PACKET_MAX + 1 : cap,
                         MSG_DONTWAIT | MSG_TRUNC, (struct sockaddr *)src, &len);
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR))
        return 0;
    if (n < 0 && (errno == ECONNREFUSED || errno == EHOSTUNREACH || errno == ENETUNREACH))
        return 0;                   /* an ICMP error for an earlier send: not data */
    if (n < 0)
        return PARKE_ERR(errno);
    if (n == 0 || n > PARKE_PACKET_MAX || (size_t)n > cap) {
        t->st.dropped_invalid++;    /* empty or longer than any packet (MSG_TRUNC: true size) */
        return PARKE_ERR(EAGAIN);
    }
    return (int)n;
}

int parke_transport_udp_recv(ParkeTransport *t, uint8_t *buf, size_t cap, int timeout_ms)
{
    int64_t deadline = timeout_ms < 0 ? -1 : parke_transport_now_ms() + timeout_ms;
    int spins = 0;
    for (;;) {
        struct sockaddr_in src;
        int n = read_datagram(t, buf, cap, &src);
        if (n > 0) {
            if (t->have_peer && t->mode == PARKE_TRANSPORT_LISTEN && !same_addr(&src, &t->peer)) {
                t->st.dropped_stranger++;
            } else if (!parke_transport_check(t, buf, (size_t)n)) {
                if (!t->have_peer) {
                    t->peer = src;
                    t->have_peer = 1;
                }
                t->st.received++;
                t->st.received_bytes += (uint64_t)n;
                return n;
            }
        } else if (n < 0 && n != PARKE_ERR(EAGAIN)) {
            return n;
        }
        int left = parke_transport_left_ms(deadline);
        if (left == 0 && (n == 0 || ++spins > 64))
            return PARKE_ERR(EAGAIN);   /* a flood must not hold the caller */
        if (n == 0) {
            struct pollfd p = { .fd = t->fd, .events = POLLIN };
            if (poll(&p, 1, left) < 0 && errno != EINTR)
                return PARKE_ERR(errno);
        }
    }
}
