/* The channel simulator on a virtual clock: loss rates (random and
 * Gilbert–Elliott bursts), the rate limit and the drop-tail queue, delay and
 * jitter with and without reordering, duplication, outage, determinism by
 * seed, the slot bound, and settings text. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "channel.h"
#include "parke/common.h"

typedef struct Run {
    int64_t delivered;
    uint64_t order_hash;        /* of the delivered packets' numbers and times */
    int lost_runs, lost_in_runs;    /* runs of consecutive lost packet numbers */
    int64_t last_when;
} Run;

/* Offer n packets of `size` bytes every interval_us (packet i carries i),
 * take deliveries as they fall due, then drain. */
static void run(ParkeChannel *ch, int n, int64_t interval_us, size_t size, Run *r)
{
    uint8_t pkt[PARKE_CHANNEL_MAX_PACKET], got[PARKE_CHANNEL_MAX_PACKET];
    memset(r, 0, sizeof(*r));
    memset(pkt, 0, sizeof(pkt));
    char *seen = calloc((size_t)n, 1);
    assert_non_null(seen);
    r->order_hash = 1469598103934665603ull;
    for (int i = 0; i <= n; i++) {
        int64_t now = i < n ? i * interval_us : INT64_MAX / 2;
        int64_t when;
        int got_n;
        while ((got_n = parke_channel_recv(ch, now, got, sizeof(got), &when)) > 0) {
            int id;
            memcpy(&id, got, sizeof(id));
            assert_true(id >= 0 && id < n);
            seen[id] = 1;
            r->delivered++;
            r->order_hash = (r->order_hash ^ (uint64_t)id ^ ((uint64_t)when << 20)) * 1099511628211ull;
            r->last_when = when;
        }
        if (i < n) {
            memcpy(pkt, &i, sizeof(i));
            assert_true(parke_channel_send(ch, now, pkt, size) >= 0);
        }
    }
    for (int i = 0; i < n; i++) {
        if (!seen[i] && (i == 0 || seen[i - 1]))
            r->lost_runs++;
        r->lost_in_runs += !seen[i];
    }
    free(seen);
}

static ParkeChannel *open_spec(const char *spec)
{
    ParkeChannelSettings s;
    char err[256];
    parke_channel_default_settings(&s);
    assert_int_equal(parke_channel_parse(&s, spec, err, sizeof(err)), 0);
    ParkeChannel *ch;
    assert_int_equal(parke_channel_open(&ch, &s), 0);
    return ch;
}

static void test_random_loss_rate(void **state)
{
    (void)state;
    const char *specs[] = { "loss=0", "loss=1%", "loss=10%", "loss=0.2" };
    const double p[] = { 0, 0.01, 0.10, 0.20 };
    for (int k = 0; k < 4; k++) {
        ParkeChannel *ch = open_spec(specs[k]);
        Run r;
        run(ch, 20000, 1000, 40, &r);
        double loss = 1 - r.delivered / 20000.0;
        printf("%s: measured loss %.4f\n", specs[k], loss);
        /* 20000 Bernoulli draws: 4 standard deviations */
        double tol = 4 * sqrt(p[k] * (1 - p[k]) / 20000) + 1e-9;
        assert_true(fabs(loss - p[k]) <= tol);
        assert_int_equal(parke_channel_stats(ch)->lost_random, 20000 - r.delivered);
        parke_channel_close(&ch);
    }
}

static void test_burst_loss(void **state)
{
    (void)state;
    /* p = 2 %, r = 25 %: loss 0.02 / 0.27 = 7.4 %, mean burst 4 packets */
    ParkeChannel *ch = open_spec("burst=2%/25%");
    Run r;
    run(ch, 40000, 1000, 40, &r);
    double loss = 1 - r.delivered / 40000.0, mean_run = (double)r.lost_in_runs / r.lost_runs;
    printf("burst: loss %.4f, mean burst %.2f packets\n", loss, mean_run);
    assert_true(fabs(loss - 0.02 / 0.27) < 0.015);
    assert_true(mean_run > 3.3 && mean_run < 4.7);
    assert_int_equal(parke_channel_stats(ch)->lost_burst, 40000 - r.delivered);
    parke_channel_close(&ch);
    /* the same loss as random loss has runs of about 1 / (1 - 0.074) */
    ch = open_spec("loss=7.4%");
    run(ch, 40000, 1000, 40, &r);
    assert_true((double)r.lost_in_runs / r.lost_runs < 1.2);
    parke_channel_close(&ch);
}

static void test_rate_and_queue(void **state)
{
    (void)state;
    /* 100-byte packets every 10 ms = 80 kbit/s into a 4800 bit/s link */
    ParkeChannel *ch = open_spec("rate=4800,queue=2000");
    Run r;
    run(ch, 1000, 10000, 100, &r);
    const ParkeChannelStats *st = parke_channel_stats(ch);
    double secs = 10.0;
    double bits = 8.0 * (double)st->delivered_bytes;
    double span = (double)r.last_when / 1e6;
    printf("rate: %.0f bit/s until the last delivery, %llu tail drops, backlog max %lld\n",
           bits / span, (unsigned long long)st->dropped_queue, (long long)st->max_backlog_bytes);
    /* never more than the link carries, plus what the queue held at the end */
    assert_true(bits <= 4800 * secs + 8 * 2000 + 800);
    assert_true(bits >= 0.95 * 4800 * secs);
    assert_true(bits / span <= 4800 * 1.001);
    assert_true(st->dropped_queue > 0);
    assert_true(st->max_backlog_bytes <= 2000);
    assert_int_equal(st->delivered + st->dropped_queue, 1000);
    /* deliveries are spaced by at least the serialisation time, 100*8/4800 s */
    assert_true(r.last_when >= (int64_t)(st->delivered - 1) * 166666);
    parke_channel_close(&ch);
    /* under the rate nothing is dropped and each packet waits only its own time */
    ch = open_spec("rate=9600");
    run(ch, 500, 100000, 100, &r);
    st = parke_channel_stats(ch);
    assert_int_equal(st->delivered, 500);
    assert_int_equal(st->delay_max_us, 83334);
    parke_channel_close(&ch);
}

static void test_delay_jitter_reorder(void **state)
{
    (void)state;
    ParkeChannel *ch = open_spec("delay=150ms,jitter=20ms");
    Run r;
    run(ch, 5000, 1000, 40, &r);
    const ParkeChannelStats *st = parke_channel_stats(ch);
    double mean = (double)st->delay_sum_us / (double)st->delivered;
    printf("delay: min %lld mean %.0f max %lld us, reordered %llu\n", (long long)st->delay_min_us,
           mean, (long long)st->delay_max_us, (unsigned long long)st->reordered);
    assert_int_equal(st->delivered, 5000);
    assert_true(st->delay_min_us >= 150000);
    assert_int_equal(st->reordered, 0);     /* jitter without reordering */
    parke_channel_close(&ch);
    /* with reorder: each delay is 150..170 ms on its own, mean 160 ms, and
     * packets 1 ms apart overtake each other */
    ch = open_spec("delay=150ms,jitter=20ms,reorder");
    run(ch, 5000, 1000, 40, &r);
    st = parke_channel_stats(ch);
    mean = (double)st->delay_sum_us / (double)st->delivered;
    assert_true(st->delay_min_us >= 150000 && st->delay_max_us <= 170000);
    assert_true(fabs(mean - 160000) < 1000);
    assert_true(st->reordered > 1000);
    parke_channel_close(&ch);
}

static void test_duplication_and_outage(void **state)
{
    (void)state;
    ParkeChannel *ch = open_spec("dup=10%");
    Run r;
    run(ch, 20000, 1000, 40, &r);
    const ParkeChannelStats *st = parke_channel_stats(ch);
    assert_int_equal(r.delivered, 20000 + (int64_t)st->duplicated);
    assert_true(fabs((double)st->duplicated / 20000 - 0.1) < 0.01);
    parke_channel_close(&ch);
    /* everything leaving the link in [2 s, 4 s) is lost, nothing else */
    ch = open_spec("outage=2s+2s");
    run(ch, 1000, 10000, 40, &r);
    st = parke_channel_stats(ch);
    assert_int_equal(st->lost_outage, 200);
    assert_int_equal(r.delivered, 800);
    assert_int_equal(r.lost_runs, 1);
    parke_channel_close(&ch);
}

static void test_determinism(void **state)
{
    (void)state;
    const char *spec = "rate=9600,delay=100ms,jitter=30ms,reorder,loss=5%,burst=1%/30%,dup=2%";
    char a[256], b[256];
    snprintf(a, sizeof(a), "%s,seed=7", spec);
    snprintf(b, sizeof(b), "%s,seed=8", spec);
    Run r1, r2, r3;
    ParkeChannel *ch = open_spec(a);
    run(ch, 3000, 20000, 60, &r1);
    parke_channel_close(&ch);
    ch = open_spec(a);
    run(ch, 3000, 20000, 60, &r2);
    parke_channel_close(&ch);
    ch = open_spec(b);
    run(ch, 3000, 20000, 60, &r3);
    parke_channel_close(&ch);
    assert_int_equal(r1.order_hash, r2.order_hash);
    assert_int_equal(r1.delivered, r2.delivered);
    assert_true(r1.order_hash != r3.order_hash);
}

static void test_slot_bound(void **state)
{
    (void)state;
    /* a long delay and no rate limit: only max_packets can be in flight */
    ParkeChannel *ch = open_spec("delay=10s,packets=8,queue=0");
    uint8_t pkt[64] = { 0 };
    int accepted = 0;
    for (int i = 0; i < 100; i++)
        accepted += parke_channel_send(ch, i, pkt, sizeof(pkt)) == 0;
    assert_int_equal(accepted, 8);
    assert_int_equal(parke_channel_pending(ch), 8);
    assert_int_equal(parke_channel_stats(ch)->dropped_full, 92);
    assert_int_equal(parke_channel_next(ch), 10000000);
    uint8_t got[64];
    assert_int_equal(parke_channel_recv(ch, 9999999, got, sizeof(got), NULL), 0);
    assert_int_equal(parke_channel_recv(ch, 10000000, got, sizeof(got), NULL), 64);
    assert_int_equal(parke_channel_send(ch, 200, pkt, 0), PARKE_ERR(EINVAL));
    assert_int_equal(parke_channel_send(ch, 200, pkt, PARKE_CHANNEL_MAX_PACKET + 1), PARKE_ERR(EINVAL));
    parke_channel_close(&ch);
    assert_null(ch);
}

static void test_parse(void **state)
{
    (void)state;
    ParkeChannelSettings s;
    char err[256];
    parke_channel_default_settings(&s);
    assert_int_equal(parke_channel_parse(&s, "rate=4.8k,delay=0.15s,jitter=20,loss=10%,"
                                         "burst=1%/50%,bloss=0.8,dup=1%,outage=5s+2s,seed=3,"
                                         "queue=3000,reorder", err, sizeof(err)), 0);
    assert_int_equal(s.rate_bps, 4800);
    assert_int_equal(s.delay_us, 150000);
    assert_int_equal(s.jitter_us, 20000);
    assert_true(fabs(s.loss - 0.1) < 1e-12 && fabs(s.ge_p - 0.01) < 1e-12 && fabs(s.ge_r - 0.5) < 1e-12);
    assert_true(fabs(s.ge_loss_bad - 0.8) < 1e-12 && fabs(s.duplicate - 0.01) < 1e-12);
    assert_int_equal(s.outage_start_us, 5000000);
    assert_int_equal(s.outage_us, 2000000);
    assert_int_equal(s.seed, 3);
    assert_int_equal(s.queue_bytes, 3000);
    assert_int_equal(s.reorder, 1);
    const char *bad[] = { "rate=fast", "loss=110%", "delay=-1ms", "burst=1%", "burst=1%/0",
                          "colour=red", "loss", ",,", "outage=5s", "delay=3ms5" };
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        parke_channel_default_settings(&s);
        err[0] = 0;
        assert_int_equal(parke_channel_parse(&s, bad[i], err, sizeof(err)), PARKE_ERR(EINVAL));
        assert_true(err[0] != 0);
    }
    parke_channel_default_settings(&s);
    s.loss = 2;
    ParkeChannel *ch;
    assert_int_equal(parke_channel_open(&ch, &s), PARKE_ERR(EINVAL));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_loss_rate),
        cmocka_unit_test(test_burst_loss),
        cmocka_unit_test(test_rate_and_queue),
        cmocka_unit_test(test_delay_jitter_reorder),
        cmocka_unit_test(test_duplication_and_outage),
        cmocka_unit_test(test_determinism),
        cmocka_unit_test(test_slot_bound),
        cmocka_unit_test(test_parse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
