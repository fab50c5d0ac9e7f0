/* The transport interface: url parsing, dispatch, the common packet check. */
#define _GNU_SOURCE 1 /* accept4, SOCK_NONBLOCK, MSG_NOSIGNAL */
#include <arpa/inet.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "parke/common.h"
#include "transport_internal.h"

void parke_transport_default_settings(ParkeTransportSettings *s)
{
    memset(s, 0, sizeof(*s));
    s->stream_id = -1;
    s->tcp_queue_bytes = 64 * 1024;
    s->connect_timeout_ms = 5000;
}

int64_t parke_transport_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

int parke_transport_left_ms(int64_t deadline)
{
    if (deadline < 0)
        return -1;
    int64_t left = deadline - parke_transport_now_ms();
    return left < 0 ? 0 : left > 1 << 30 ? 1 << 30 : (int)left;
}

int parke_transport_set_nonblock(int fd)
{
    int fl = fcntl(fd, F_GETFL);
    if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0)
        return PARKE_ERR(errno);
    return 0;
}

int parke_transport_check(ParkeTransport *t, const uint8_t *buf, size_t n)
{
    ParkePacketHeader h;
    int size = parke_packet_parse(buf, n, &h, NULL);
    if (size < 0 || (size_t)size != n) {
        t->st.dropped_invalid++;
        return 1;
    }
    if (t->s.stream_id >= 0 && h.stream_id != t->s.stream_id) {
        t->st.dropped_stranger++;
        return 1;
    }
    return 0;
}

/* "A.B.C.D:PORT" into addr. */
static int parse_addr(const char *s, struct sockaddr_in *addr)
{
    const char *colon = strrchr(s, ':');
    char host[64];
    if (!colon || colon == s || (size_t)(colon - s) >= sizeof(host))
        return PARKE_ERR(EINVAL);
    memcpy(host, s, (size_t)(colon - s));
    host[colon - s] = 0;
    char *end;
    long port = strtol(colon + 1, &end, 10);
    if (colon[1] == 0 || *end || port < 0 || port > 65535)
        return PARKE_ERR(EINVAL);
    memset(addr, 0, sizeof(*addr));
    addr->sin_family = AF_INET;
    addr->sin_port = htons((uint16_t)port);
    if (inet_pton(AF_INET, host, &addr->sin_addr) != 1)
        return PARKE_ERR(EINVAL);
    return 0;
}

static int check_settings(const ParkeTransportSettings *s)
{
    if (s->stream_id < -1 || s->stream_id > 255 || s->tcp_queue_bytes < PARKE_PACKET_MAX + 2 ||
        s->tcp_queue_bytes > (1u << 20) || s->connect_timeout_ms < 0 ||
        s->connect_timeout_ms > 60000)
        return PARKE_ERR(EINVAL);
    return 0;
}

static int open_kind(ParkeTransport *t, const char *url)
{
    if (!strncmp(url, "tcp://", 6) || !strncmp(url, "udp://", 6)) {
        t->kind = url[0] == 't' ? PARKE_TRANSPORT_TCP : PARKE_TRANSPORT_UDP;
        int ret = parse_addr(url + 6, &t->addr);
        if (ret < 0)
            return ret;
        return t->kind == PARKE_TRANSPORT_TCP ? parke_transport_tcp_open(t)
                                              : parke_transport_udp_open(t);
    }
    t->kind = PARKE_TRANSPORT_FILE;
    if (!strncmp(url, "file:", 5))
        url += 5;
    return *url ? parke_transport_file_open(t, url) : PARKE_ERR(EINVAL);
}

int parke_transport_open(ParkeTransport **out, const char *url, int mode,
                         const ParkeTransportSettings *s)
{
    ParkeTransportSettings def;
    if (!out)
        return PARKE_ERR(EINVAL);
    *out = NULL;
    if (!s) {
        parke_transport_default_settings(&def);
        s = &def;
    }
    if (!url || (mode != PARKE_TRANSPORT_LISTEN && mode != PARKE_TRANSPORT_CONNECT) ||
        check_settings(s) < 0)
        return PARKE_ERR(EINVAL);
    ParkeTransport *t = calloc(1, sizeof(*t));
    if (!t)
        return PARKE_ERR(ENOMEM);
    t->mode = mode;
    t->s = *s;
    t->fd = t->lfd = -1;
    int ret = open_kind(t, url);
    if (ret < 0) {
        parke_transport_close(&t);
        return ret;
    }
    *out = t;
    return 0;
}

void parke_transport_close(ParkeTransport **tp)
{
    ParkeTransport *t = tp ? *tp : NULL;
    if (!t)
        return;
    if (t->kind == PARKE_TRANSPORT_FILE)
        parke_transport_file_close(t);
    else if (t->kind == PARKE_TRANSPORT_TCP)
        parke_transport_tcp_close(t);
    if (t->fd >= 0)
        close(t->fd);
    if (t->lfd >= 0)
        close(t->lfd);
    free(t->out);
    free(t);
    *tp = NULL;
}

int parke_transport_send(ParkeTransport *t, const uint8_t *packet, size_t size)
{
    if (!t || !packet || size < PARKE_PACKET_MIN || size > PARKE_PACKET_MAX)
        return PARKE_ERR(EINVAL);
    switch (t->kind) {
    case PARKE_TRANSPORT_FILE: return parke_transport_file_send(t, packet, size);
    case PARKE_TRANSPORT_TCP: return parke_transport_tcp_send(t, packet, size);
    default: return parke_transport_udp_send(t, packet, size);
    }
}

int parke_transport_recv(ParkeTransport *t, uint8_t *buf, size_t cap, int timeout_ms)
{
    if (!t || !buf || cap < PARKE_PACKET_MAX)
        return PARKE_ERR(EINVAL);
    switch (t->kind) {
    case PARKE_TRANSPORT_FILE: return parke_transport_file_recv(t, buf, cap);
    case PARKE_TRANSPORT_TCP: return parke_transport_tcp_recv(t, buf, cap, timeout_ms);
    default: return parke_transport_udp_recv(t, buf, cap, timeout_ms);
    }
}

int parke_transport_flush(ParkeTransport *t, int timeout_ms)
{
    if (!t)
        return PARKE_ERR(EINVAL);
    if (t->kind == PARKE_TRANSPORT_TCP)
        return parke_transport_tcp_flush(t, timeout_ms);
    if (t->kind == PARKE_TRANSPORT_FILE && t->f && fflush(t->f) != 0)
        return PARKE_ERR(EIO);
    return 0;
}

int parke_transport_fd(const ParkeTransport *t)
{
    return t && t->kind != PARKE_TRANSPORT_FILE ? t->fd : -1;
}

int parke_transport_port(const ParkeTransport *t)
{
    if (!t || t->kind == PARKE_TRANSPORT_FILE)
        return 0;
    struct sockaddr_in a;
    socklen_t len = sizeof(a);
    int fd = t->lfd >= 0 ? t->lfd : t->fd;
    if (fd < 0 || getsockname(fd, (struct sockaddr *)&a, &len) < 0)
        return 0;
    return ntohs(a.sin_port);
}

int parke_transport_has_peer(const ParkeTransport *t)
{
    if (!t || t->kind == PARKE_TRANSPORT_FILE)
        return 0;
    if (t->kind == PARKE_TRANSPORT_TCP)
        return t->fd >= 0;
    return t->have_peer;
}

const ParkeTransportStats *parke_transport_stats(const ParkeTransport *t)
{
    return t ? &t->st : NULL;
}
