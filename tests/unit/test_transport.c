/* Transports on loopback: UDP and TCP round trips in both directions, a file
 * round trip, and what must be dropped and counted: garbage datagrams,
 * oversize datagrams, bad CRCs, strangers, forged TCP length prefixes; a peer
 * that disappears. */
#include <arpa/inet.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>
#include <cmocka.h>

#include "parke/common.h"
#include "packet.h"
#include "transport.h"

/* A valid packet with a recognisable payload. */
static int make_packet(uint8_t *buf, uint16_t seq, uint8_t stream_id, size_t payload_len)
{
    uint8_t payload[PARKE_PACKET_MAX_PAYLOAD];
    for (size_t i = 0; i < payload_len; i++)
        payload[i] = (uint8_t)(seq * 7 + i);
    ParkePacketHeader h = { .version = PARKE_PACKET_VERSION, .type = PARKE_PKT_FRAMES,
                            .stream_id = stream_id, .seq = seq, .timestamp = seq,
                            .payload_length = (uint16_t)payload_len };
    int n = parke_packet_write(buf, PARKE_PACKET_MAX, &h, payload);
    assert_true(n > 0);
    return n;
}

static size_t size_of(int i)
{
    return (size_t)(i * 97) % (PARKE_PACKET_MAX_PAYLOAD + 1);
}

/* Open a listener on a free port and a connector to it. */
static void open_pair(const char *scheme, ParkeTransport **l, ParkeTransport **c,
                      const ParkeTransportSettings *s)
{
    char url[64];
    snprintf(url, sizeof(url), "%s://127.0.0.1:0", scheme);
    assert_int_equal(parke_transport_open(l, url, PARKE_TRANSPORT_LISTEN, s), 0);
    int port = parke_transport_port(*l);
    assert_true(port > 0);
    snprintf(url, sizeof(url), "%s://127.0.0.1:%d", scheme, port);
    assert_int_equal(parke_transport_open(c, url, PARKE_TRANSPORT_CONNECT, s), 0);
}

/* n packets from a to b arrive whole and in order. */
static void round_trip(ParkeTransport *a, ParkeTransport *b, int n, uint16_t first)
{
    uint8_t pkt[PARKE_PACKET_MAX], got[PARKE_PACKET_MAX];
    for (int i = 0; i < n; i++) {
        int size = make_packet(pkt, (uint16_t)(first + i), 0, size_of(i));
        assert_int_equal(parke_transport_send(a, pkt, (size_t)size), 0);
        assert_int_equal(parke_transport_flush(a, 1000), 0);
        int r = parke_transport_recv(b, got, sizeof(got), 2000);
        assert_int_equal(r, size);
        assert_memory_equal(got, pkt, (size_t)size);
    }
}

static void test_udp_round_trip(void **state)
{
    (void)state;
    ParkeTransport *l, *c;
    uint8_t pkt[PARKE_PACKET_MAX];
    open_pair("udp", &l, &c, NULL);
    /* the listener has no peer until something valid arrived: its send drops */
    assert_int_equal(parke_transport_has_peer(l), 0);
    int size = make_packet(pkt, 1, 0, 10);
    assert_int_equal(parke_transport_send(l, pkt, (size_t)size), 1);
    assert_int_equal(parke_transport_stats(l)->dropped_send, 1);
    round_trip(c, l, 40, 100);
    assert_int_equal(parke_transport_has_peer(l), 1);
    round_trip(l, c, 40, 200);      /* the back channel */
    assert_int_equal(parke_transport_stats(l)->received, 40);
    assert_int_equal(parke_transport_stats(c)->received, 40);
    uint8_t got[PARKE_PACKET_MAX];
    assert_int_equal(parke_transport_recv(l, got, sizeof(got), 0), PARKE_ERR(EAGAIN));
    parke_transport_close(&l);
    parke_transport_close(&c);
    assert_null(l);
}

static int raw_udp_to(int port)
{
    int fd = socket(AF_INET, SOCK_DGRAM, 0);
    assert_true(fd >= 0);
    struct sockaddr_in a = { .sin_family = AF_INET, .sin_port = htons((uint16_t)port) };
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    assert_int_equal(connect(fd, (struct sockaddr *)&a, sizeof(a)), 0);
    return fd;
}

static void test_udp_garbage_and_strangers(void **state)
{
    (void)state;
    ParkeTransportSettings s;
    parke_transport_default_settings(&s);
    s.stream_id = 3;
    ParkeTransport *l;
    assert_int_equal(parke_transport_open(&l, "udp://127.0.0.1:0", PARKE_TRANSPORT_LISTEN, &s), 0);
    int port = parke_transport_port(l);
    int fd = raw_udp_to(port), other = raw_udp_to(port);
    uint8_t pkt[PARKE_PACKET_MAX + 200], got[PARKE_PACKET_MAX];
    memset(pkt, 0xA5, sizeof(pkt));
    assert_int_equal(send(fd, pkt, 100, 0), 100);                   /* garbage */
    assert_int_equal(send(fd, pkt, sizeof(pkt), 0), (ssize_t)sizeof(pkt)); /* oversize */
    int n = make_packet(pkt, 5, 3, 50);
    pkt[20] ^= 1;                                                   /* bad CRC */
    assert_int_equal(send(fd, pkt, (size_t)n, 0), n);
    n = make_packet(pkt, 6, 3, 50);
    assert_int_equal(send(fd, pkt, (size_t)n + 1, 0), n + 1);       /* a byte too many */
    n = make_packet(pkt, 7, 9, 50);                                 /* another stream */
    assert_int_equal(send(fd, pkt, (size_t)n, 0), n);
    n = make_packet(pkt, 8, 3, 50);                                 /* the real one */
    assert_int_equal(send(fd, pkt, (size_t)n, 0), n);
    assert_int_equal(parke_transport_recv(l, got, sizeof(got), 2000), n);
    assert_memory_equal(got, pkt, (size_t)n);
    /* the peer is now fd's address: a second sender is a stranger */
    n = make_packet(pkt, 9, 3, 50);
    assert_int_equal(send(other, pkt, (size_t)n, 0), n);
    assert_int_equal(parke_transport_recv(l, got, sizeof(got), 300), PARKE_ERR(EAGAIN));
    const ParkeTransportStats *st = parke_transport_stats(l);
    assert_int_equal(st->received, 1);
    assert_int_equal(st->dropped_invalid, 4);
    assert_int_equal(st->dropped_stranger, 2);
    close(fd);
    close(other);
    parke_transport_close(&l);
}

static void test_tcp_round_trip(void **state)
{
    (void)state;
    ParkeTransport *l, *c;
    open_pair("tcp", &l, &c, NULL);
    round_trip(c, l, 60, 10);
    round_trip(l, c, 60, 300);
    /* many at once: the queue holds them, the receiver takes them in order */
    uint8_t pkt[PARKE_PACKET_MAX], got[PARKE_PACKET_MAX];
    for (int i = 0; i < 30; i++) {
        int size = make_packet(pkt, (uint16_t)i, 0, 300);
        assert_int_equal(parke_transport_send(c, pkt, (size_t)size), 0);
    }
    assert_int_equal(parke_transport_flush(c, 2000), 0);
    for (int i = 0; i < 30; i++) {
        int size = make_packet(pkt, (uint16_t)i, 0, 300);
        assert_int_equal(parke_transport_recv(l, got, sizeof(got), 2000), size);
        assert_memory_equal(got, pkt, (size_t)size);
    }
    parke_transport_close(&l);
    parke_transport_close(&c);
}

static int raw_tcp_to(int port)
{
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    assert_true(fd >= 0);
    struct sockaddr_in a = { .sin_family = AF_INET, .sin_port = htons((uint16_t)port) };
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    assert_int_equal(connect(fd, (struct sockaddr *)&a, sizeof(a)), 0);
    return fd;
}

/* Wait until the listener has dropped the raw peer (its recv returns 0). */
static void expect_closed(int fd)
{
    uint8_t b;
    struct timeval tv = { .tv_sec = 3 };
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    assert_true(recv(fd, &b, 1, 0) <= 0);
    close(fd);
}

static void test_tcp_forged_lengths(void **state)
{
    (void)state;
    ParkeTransport *l;
    uint8_t buf[2 + PARKE_PACKET_MAX], got[PARKE_PACKET_MAX];
    assert_int_equal(parke_transport_open(&l, "tcp://127.0.0.1:0", PARKE_TRANSPORT_LISTEN, NULL), 0);
    int port = parke_transport_port(l);
    /* a length far past 1200 */
    int fd = raw_tcp_to(port);
    buf[0] = 0xFF, buf[1] = 0xFF;
    memset(buf + 2, 0, 100);
    assert_int_equal(send(fd, buf, 102, 0), 102);
    assert_int_equal(parke_transport_recv(l, got, sizeof(got), 300), PARKE_ERR(EAGAIN));
    expect_closed(fd);
    /* a length below the smallest packet */
    fd = raw_tcp_to(port);
    buf[0] = 0, buf[1] = 3;
    assert_int_equal(send(fd, buf, 5, 0), 5);
    assert_int_equal(parke_transport_recv(l, got, sizeof(got), 300), PARKE_ERR(EAGAIN));
    expect_closed(fd);
    /* a plausible length in front of garbage */
    fd = raw_tcp_to(port);
    buf[0] = 0, buf[1] = 40;
    memset(buf + 2, 0x70, 40);
    assert_int_equal(send(fd, buf, 42, 0), 42);
    assert_int_equal(parke_transport_recv(l, got, sizeof(got), 300), PARKE_ERR(EAGAIN));
    expect_closed(fd);
    const ParkeTransportStats *st = parke_transport_stats(l);
    assert_int_equal(st->dropped_length, 2);
    assert_int_equal(st->dropped_invalid, 1);
    assert_int_equal(st->disconnects, 3);
    /* the listener takes the next, honest peer */
    ParkeTransport *c;
    char url[64];
    snprintf(url, sizeof(url), "tcp://127.0.0.1:%d", port);
    assert_int_equal(parke_transport_open(&c, url, PARKE_TRANSPORT_CONNECT, NULL), 0);
    round_trip(c, l, 5, 0);
    assert_int_equal(st->received, 5);
    parke_transport_close(&c);
    parke_transport_close(&l);
}

static void test_peer_disappears(void **state)
{
    (void)state;
    ParkeTransport *l, *c;
    uint8_t pkt[PARKE_PACKET_MAX], got[PARKE_PACKET_MAX];
    open_pair("tcp", &l, &c, NULL);
    round_trip(c, l, 3, 0);
    parke_transport_close(&l);
    /* the connector sees the end, its sends fail cleanly */
    assert_int_equal(parke_transport_recv(c, got, sizeof(got), 2000), PARKE_ERR_EOF);
    int size = make_packet(pkt, 1, 0, 20);
    assert_int_equal(parke_transport_send(c, pkt, (size_t)size), PARKE_ERR(EPIPE));
    assert_int_equal(parke_transport_stats(c)->disconnects, 1);
    parke_transport_close(&c);

    /* a listener whose peer goes waits for the next one */
    open_pair("tcp", &l, &c, NULL);
    round_trip(c, l, 2, 0);
    parke_transport_close(&c);
    assert_int_equal(parke_transport_recv(l, got, sizeof(got), 300), PARKE_ERR(EAGAIN));
    assert_int_equal(parke_transport_stats(l)->disconnects, 1);
    parke_transport_close(&l);

    /* udp: the receiver is gone; sending goes on (lost datagrams), nothing hangs */
    open_pair("udp", &l, &c, NULL);
    round_trip(c, l, 2, 0);
    parke_transport_close(&l);
    for (int i = 0; i < 5; i++) {
        int r = parke_transport_send(c, pkt, (size_t)size);
        assert_true(r == 0 || r == 1);
        assert_int_equal(parke_transport_recv(c, got, sizeof(got), 20), PARKE_ERR(EAGAIN));
    }
    parke_transport_close(&c);
}

static void test_file_round_trip(void **state)
{
    (void)state;
    char path[] = "/tmp/parke_transport_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    ParkeTransport *w, *r;
    uint8_t pkt[PARKE_PACKET_MAX], got[PARKE_PACKET_MAX];
    assert_int_equal(parke_transport_open(&w, path, PARKE_TRANSPORT_CONNECT, NULL), 0);
    for (int i = 0; i < 20; i++) {
        int size = make_packet(pkt, (uint16_t)i, (uint8_t)(i & 1), size_of(i));
        assert_int_equal(parke_transport_send(w, pkt, (size_t)size), 0);
    }
    assert_int_equal(parke_transport_recv(w, got, sizeof(got), 0), PARKE_ERR(EINVAL));
    parke_transport_close(&w);
    ParkeTransportSettings s;
    parke_transport_default_settings(&s);
    s.stream_id = 1;
    char url[64];
    snprintf(url, sizeof(url), "file:%s", path);
    assert_int_equal(parke_transport_open(&r, url, PARKE_TRANSPORT_LISTEN, &s), 0);
    for (int i = 1; i < 20; i += 2) {
        int size = make_packet(pkt, (uint16_t)i, 1, size_of(i));
        assert_int_equal(parke_transport_recv(r, got, sizeof(got), 0), size);
        assert_memory_equal(got, pkt, (size_t)size);
    }
    assert_int_equal(parke_transport_recv(r, got, sizeof(got), 0), PARKE_ERR_EOF);
    assert_int_equal(parke_transport_stats(r)->dropped_stranger, 10);
    parke_transport_close(&r);
    remove(path);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    ParkeTransport *t = (ParkeTransport *)1;
    assert_int_equal(parke_transport_open(&t, "udp://localhost:5", PARKE_TRANSPORT_LISTEN, NULL),
                     PARKE_ERR(EINVAL));
    assert_null(t);
    assert_int_equal(parke_transport_open(&t, "tcp://127.0.0.1:99999", PARKE_TRANSPORT_LISTEN, NULL),
                     PARKE_ERR(EINVAL));
    assert_int_equal(parke_transport_open(&t, "udp://127.0.0.1", PARKE_TRANSPORT_LISTEN, NULL),
                     PARKE_ERR(EINVAL));
    assert_int_equal(parke_transport_open(&t, "udp://127.0.0.1:0", 7, NULL), PARKE_ERR(EINVAL));
    ParkeTransportSettings s;
    parke_transport_default_settings(&s);
    s.stream_id = 256;
    assert_int_equal(parke_transport_open(&t, "udp://127.0.0.1:0", 0, &s), PARKE_ERR(EINVAL));
    assert_int_equal(parke_transport_open(&t, "/nonexistent/dir/x.parke", PARKE_TRANSPORT_CONNECT,
                                          NULL) < 0, 1);
    assert_int_equal(parke_transport_send(NULL, (const uint8_t *)"", 0), PARKE_ERR(EINVAL));
    parke_transport_close(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_udp_round_trip),
        cmocka_unit_test(test_udp_garbage_and_strangers),
        cmocka_unit_test(test_tcp_round_trip),
        cmocka_unit_test(test_tcp_forged_lengths),
        cmocka_unit_test(test_peer_disappears),
        cmocka_unit_test(test_file_round_trip),
        cmocka_unit_test(test_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
