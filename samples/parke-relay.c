/*
 * parke-relay: a lossy link between two sockets, in real time.
 *
 *   parke-relay --listen udp://0.0.0.0:6000 --to udp://127.0.0.1:5000 \
 *               --channel rate=4800,delay=150ms,loss=10% [--back SPEC]
 *
 * Packets that arrive on the --listen address (from the first peer that
 * sends a valid one) go through the channel simulator (protocol/channel.h)
 * to --to; packets coming back from --to (the receiver's refresh requests)
 * go through the --back channel (default: the same delay, no loss) to the
 * peer.  TCP URLs work too (one connection each side).  What is not a valid
 * packet is dropped and counted by the transports.  It runs until SIGINT or
 * SIGTERM, --duration, or --idle seconds without any packet.
 */
#include <getopt.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "channel.h"
#include "parke/common.h"
#include "transport.h"

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

static int64_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void usage(FILE *f)
{
    fprintf(f,
        "usage: parke-relay --listen URL --to URL [--channel SPEC] [--back SPEC]\n"
        "                   [--duration S] [--idle S] [--quiet]\n"
        "Forwards parke packets from --listen to --to through a simulated link.\n"
        "  URL               udp://A.B.C.D:PORT or tcp://A.B.C.D:PORT\n"
        "  --channel SPEC    forward link, e.g. rate=4800,delay=150ms,loss=10%%\n"
        "                    (keys: rate queue delay jitter reorder loss burst=P/R bloss dup\n"
        "                    outage=START+LEN seed packets)\n"
        "  --back SPEC       the way back (default: the forward delay, nothing else)\n"
        "  --duration S      stop after S seconds\n"
        "  --idle S          stop after S seconds without packets (once one came)\n"
        "  --quiet           no statistics at the end\n");
}

typedef struct Relay {
    ParkeTransport *a, *b;      /* the sender's side, the receiver's side */
    ParkeChannel *fwd, *back;
    int64_t start, last_packet;
    uint64_t got;
} Relay;

/* Move what arrived on `from` into ch; 1 when something came. */
static int take(ParkeTransport *from, ParkeChannel *ch, int64_t now, Relay *r)
{
    uint8_t buf[PARKE_PACKET_MAX];
    int n, any = 0;
    while ((n = parke_transport_recv(from, buf, sizeof(buf), 0)) > 0) {
        parke_channel_send(ch, now, buf, (size_t)n);
        r->got++;
        any = 1;
    }
    return any;
}

static void give(ParkeChannel *ch, ParkeTransport *to, int64_t now)
{
    uint8_t buf[PARKE_CHANNEL_MAX_PACKET];
    int n;
    while ((n = parke_channel_recv(ch, now, buf, sizeof(buf), NULL)) > 0)
        parke_transport_send(to, buf, (size_t)n);     /* a drop is a loss, counted */
}

static int poll_ms(const Relay *r, int64_t now)
{
    int64_t next = parke_channel_next(r->fwd);
    int64_t nb = parke_channel_next(r->back);
    if (nb < next)
        next = nb;
    int64_t ms = next == INT64_MAX ? 100 : (next - now + 999) / 1000;
    return ms < 0 ? 0 : ms > 100 ? 100 : (int)ms;
}

static void run(Relay *r, double duration, double idle)
{
    r->start = r->last_packet = now_us();
    while (!stop) {
        int64_t t = now_us(), now = t - r->start;
        if (duration > 0 && now > duration * 1e6)
            break;
        if (idle > 0 && r->got && t - r->last_packet > idle * 1e6)
            break;
        struct pollfd p[2] = { { .fd = parke_transport_fd(r->a), .events = POLLIN },
                               { .fd = parke_transport_fd(r->b), .events = POLLIN } };
        poll(p, 2, poll_ms(r, now));
        now = now_us() - r->start;
        /* a listening tcp side without a peer has no descriptor yet: recv(0) accepts */
        if (take(r->a, r->fwd, now, r) | take(r->b, r->back, now, r))
            r->last_packet = now_us();
        give(r->fwd, r->b, now);
        give(r->back, r->a, now);
        parke_transport_flush(r->a, 0);
        parke_transport_flush(r->b, 0);
    }
}

static void report(const Relay *r)
{
    const ParkeChannelStats *f = parke_channel_stats(r->fwd), *b = parke_channel_stats(r->back);
    const ParkeTransportStats *ta = parke_transport_stats(r->a), *tb = parke_transport_stats(r->b);
    fprintf(stderr,
            "parke-relay: forward %llu packets in, %llu out (%llu lost, %llu tail drops, %llu "
            "duplicated, %llu reordered); back %llu in, %llu out; dropped at the sockets: %llu "
            "invalid, %llu strangers\n",
            (unsigned long long)f->offered, (unsigned long long)f->delivered,
            (unsigned long long)(f->lost_random + f->lost_burst + f->lost_outage),
            (unsigned long long)f->dropped_queue, (unsigned long long)f->duplicated,
            (unsigned long long)f->reordered, (unsigned long long)b->offered,
            (unsigned long long)b->delivered,
            (unsigned long long)(ta->dropped_invalid + tb->dropped_invalid + ta->dropped_length +
                                 tb->dropped_length),
            (unsigned long long)(ta->dropped_stranger + tb->dropped_stranger));
}

int main(int argc, char **argv)
{
    static const struct option longopts[] = {
        { "listen", 1, 0, 'l' }, { "to", 1, 0, 't' }, { "channel", 1, 0, 'c' },
        { "back", 1, 0, 'b' }, { "duration", 1, 0, 'd' }, { "idle", 1, 0, 'i' },
        { "quiet", 0, 0, 'q' }, { "help", 0, 0, 'h' }, { 0, 0, 0, 0 }
    };
    const char *listen = NULL, *to = NULL, *fspec = "", *bspec = NULL;
    double duration = 0, idle = 0;
    int quiet = 0, c;
    while ((c = getopt_long(argc, argv, "hq", longopts, NULL)) != -1) {
        switch (c) {
        case 'l': listen = optarg; break;
        case 't': to = optarg; break;
        case 'c': fspec = optarg; break;
        case 'b': bspec = optarg; break;
        case 'd': duration = atof(optarg); break;
        case 'i': idle = atof(optarg); break;
        case 'q': quiet = 1; break;
        case 'h': usage(stdout); return 0;
        default: return 2;
        }
    }
    if (!listen || !to || optind != argc) {
        fprintf(stderr, "parke-relay: need --listen and --to (--help)\n");
        return 2;
    }
    ParkeChannelSettings fs, bs;
    char err[512];
    parke_channel_default_settings(&fs);
    if (parke_channel_parse(&fs, fspec, err, sizeof(err)) < 0) {
        fprintf(stderr, "parke-relay: %s\n", err);
        return 2;
    }
    parke_channel_default_settings(&bs);
    bs.delay_us = fs.delay_us;
    bs.seed = fs.seed + 1;
    if (bspec && parke_channel_parse(&bs, bspec, err, sizeof(err)) < 0) {
        fprintf(stderr, "parke-relay: --back: %s\n", err);
        return 2;
    }
    Relay r = { 0 };
    int ret = parke_channel_open(&r.fwd, &fs);
    if (ret >= 0)
        ret = parke_channel_open(&r.back, &bs);
    if (ret >= 0 && (ret = parke_transport_open(&r.a, listen, PARKE_TRANSPORT_LISTEN, NULL)) < 0)
        fprintf(stderr, "parke-relay: %s: %s\n", listen, parke_strerror(ret));
    else if (ret >= 0 && (ret = parke_transport_open(&r.b, to, PARKE_TRANSPORT_CONNECT, NULL)) < 0)
        fprintf(stderr, "parke-relay: %s: %s\n", to, parke_strerror(ret));
    if (ret >= 0) {
        signal(SIGINT, on_signal);
        signal(SIGTERM, on_signal);
        run(&r, duration, idle);
        if (!quiet)
            report(&r);
    }
    parke_transport_close(&r.a);
    parke_transport_close(&r.b);
    parke_channel_close(&r.fwd);
    parke_channel_close(&r.back);
    return ret < 0 ? 1 : 0;
}
