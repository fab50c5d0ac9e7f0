/*
 * TCP transport: each packet preceded by its size as u(16), big-endian
 * (docs/bitstream.md 3.4).  A size outside 17..1200 or an invalid packet
 * means framing is lost: the connection is closed, as the reference relay
 * does; a listening transport then accepts the next peer.
 */
#define _GNU_SOURCE 1 /* accept4, SOCK_NONBLOCK, MSG_NOSIGNAL */
#include <arpa/inet.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "parke/common.h"
#include "transport_internal.h"

static int new_socket(void)
{
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    return fd < 0 ? PARKE_ERR(errno) : fd;
}

/* Small packets should leave at once (a call, not a download). */
static void set_nodelay(int fd)
{
    int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
}

static int wait_fd(int fd, short events, int timeout_ms)
{
    struct pollfd p = { .fd = fd, .events = events };
    int ret;
    do
        ret = poll(&p, 1, timeout_ms);
    while (ret < 0 && errno == EINTR);
    return ret < 0 ? PARKE_ERR(errno) : ret;
}

static int do_connect(ParkeTransport *t)
{
    int fd = new_socket();
    if (fd < 0)
        return fd;
    t->fd = fd;
    if (connect(fd, (struct sockaddr *)&t->addr, sizeof(t->addr)) < 0) {
        if (errno != EINPROGRESS)
            return PARKE_ERR(errno);
        int ret = wait_fd(fd, POLLOUT, t->s.connect_timeout_ms);
        if (ret <= 0)
            return ret < 0 ? ret : PARKE_ERR(ETIMEDOUT);
        int err = 0;
        socklen_t len = sizeof(err);
        if (getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) < 0 || err)
            return PARKE_ERR(err ? err : errno);
    }
    set_nodelay(fd);
    return 0;
}

static int do_listen(ParkeTransport *t)
{
    int fd = new_socket(), one = 1;
    if (fd < 0)
        return fd;
    t->lfd = fd;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    if (bind(fd, (struct sockaddr *)&t->addr, sizeof(t->addr)) < 0 || listen(fd, 4) < 0)
        return PARKE_ERR(errno);
    return 0;
}

int parke_transport_tcp_open(ParkeTransport *t)
{
    t->out_cap = t->s.tcp_queue_bytes;
    if (!(t->out = malloc(t->out_cap)))
        return PARKE_ERR(ENOMEM);
    return t->mode == PARKE_TRANSPORT_CONNECT ? do_connect(t) : do_listen(t);
}

static void drop_connection(ParkeTransport *t)
{
    if (t->fd >= 0)
        close(t->fd);
    t->fd = -1;
    t->in_len = 0;
    t->out_pos = t->out_len = 0;
    t->st.disconnects++;
    if (t->mode == PARKE_TRANSPORT_CONNECT)
        t->peer_gone = 1;
}

/* Listen mode: take a waiting peer, if any, without blocking. */
static void try_accept(ParkeTransport *t)
{
    if (t->fd >= 0 || t->lfd < 0)
        return;
    int fd = accept4(t->lfd, NULL, NULL, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd >= 0) {
        set_nodelay(fd);
        t->fd = fd;
    }
}

/* Write what the socket takes now. */
static int flush_some(ParkeTransport *t)
{
    while (t->fd >= 0 && t->out_pos < t->out_len) {
        ssize_t n = send(t->fd, t->out + t->out_pos, t->out_len - t->out_pos,
                         MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
            return 0;
        if (n <= 0) {
            drop_connection(t);
            return PARKE_ERR(EPIPE);
        }
        t->out_pos += (size_t)n;
    }
    if (t->out_pos == t->out_len)
        t->out_pos = t->out_len = 0;
    return 0;
}

void parke_transport_tcp_close(ParkeTransport *t)
{
    if (t->fd >= 0)
        flush_some(t);
}

int parke_transport_tcp_send(ParkeTransport *t, const uint8_t *p, size_t n)
{
    if (t->peer_gone)
        return PARKE_ERR(EPIPE);
    try_accept(t);
    if (t->fd < 0) {
        t->st.dropped_send++;       /* nobody to send to yet */
        return 1;
    }
    if (t->out_cap - t->out_len < n + 2 && t->out_pos) {
        memmove(t->out, t->out + t->out_pos, t->out_len - t->out_pos);
        t->out_len -= t->out_pos;
        t->out_pos = 0;
    }
    if (t->out_cap - t->out_len < n + 2) {
        t->st.dropped_send++;
        return flush_some(t) < 0 && t->peer_gone ? PARKE_ERR(EPIPE) : 1;
    }
    t->out[t->out_len] = (uint8_t)(n >> 8);
    t->out[t->out_len + 1] = (uint8_t)n;
    memcpy(t->out + t->out_len + 2, p, n);
    t->out_len += n + 2;
    t->st.sent++;
    t->st.sent_bytes += n;
    int ret = flush_some(t);
    return ret < 0 && t->peer_gone ? ret : 0;
}

int parke_transport_tcp_flush(ParkeTransport *t, int timeout_ms)
{
    int64_t deadline = timeout_ms < 0 ? -1 : parke_transport_now_ms() + timeout_ms;
    for (;;) {
        int ret = flush_some(t);
        if (ret < 0)
            return ret;
        if (t->out_len == 0 || t->fd < 0)
            return 0;
        int left = parke_transport_left_ms(deadline);
        if (left == 0)
            return PARKE_ERR(EAGAIN);
        if ((ret = wait_fd(t->fd, POLLOUT, left)) < 0)
            return ret;
    }
}

/*
 * A whole packet in t->in?  1: yes (copied out, size in *size), 0: need more
 * bytes, -1: framing lost (the connection was dropped).
 */
static int take_packet(ParkeTransport *t, uint8_t *buf, int *size)
{
    if (t->in_len < 2)
        return 0;
    size_t len = (size_t)t->in[0] << 8 | t->in[1];
    if (len < PARKE_PACKET_MIN || len > PARKE_PACKET_MAX) {
        t->st.dropped_length++;
        drop_connection(t);
        return -1;
    }
    if (t->in_len < len + 2)
        return 0;
    t->in_len = 0;
    uint64_t before = t->st.dropped_invalid;
    if (parke_transport_check(t, t->in + 2, len)) {
        if (t->st.dropped_invalid != before)
            drop_connection(t);     /* a stranger's packet keeps framing; garbage does not */
        return -1;
    }
    memcpy(buf, t->in + 2, len);
    *size = (int)len;
    return 1;
}

/* Read no further than the current packet, so the buffer stays bounded. */
static int read_some(ParkeTransport *t)
{
    size_t want = 2;
    if (t->in_len >= 2)
        want = 2 + ((size_t)t->in[0] << 8 | t->in[1]);
    ssize_t n = recv(t->fd, t->in + t->in_len, want - t->in_len, MSG_DONTWAIT);
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR))
        return 0;
    if (n <= 0) {
        drop_connection(t);
        return -1;
    }
    t->in_len += (size_t)n;
    return 1;
}

int parke_transport_tcp_recv(ParkeTransport *t, uint8_t *buf, size_t cap, int timeout_ms)
{
    (void)cap;
    int64_t deadline = timeout_ms < 0 ? -1 : parke_transport_now_ms() + timeout_ms;
    int spins = 0;
    for (;;) {
        if (t->peer_gone)
            return PARKE_ERR_EOF;
        /* a flood of data must not hold the caller past its timeout */
        if (parke_transport_left_ms(deadline) == 0 && ++spins > 64)
            return PARKE_ERR(EAGAIN);
        try_accept(t);
        int size, got = 0, ret;
        if (t->fd >= 0) {
            flush_some(t);
            if (t->fd >= 0 && (got = take_packet(t, buf, &size)) == 1) {
                t->st.received++;
                t->st.received_bytes += (uint64_t)size;
                return size;
            }
            if (got < 0 || (t->fd >= 0 && read_some(t) != 0))
                continue;
        }
        int left = parke_transport_left_ms(deadline);
        if (left == 0)
            return PARKE_ERR(EAGAIN);
        int fd = t->fd >= 0 ? t->fd : t->lfd;
        if (fd < 0)
            return PARKE_ERR_EOF;
        short ev = POLLIN | (t->fd >= 0 && t->out_len ? POLLOUT : 0);
        if ((ret = wait_fd(fd, ev, left)) < 0)
            return ret;
    }
}
