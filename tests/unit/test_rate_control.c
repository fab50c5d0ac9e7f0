/*
 * Rate control (encoder/rate_control.h): targets outside the range are
 * refused; the open-loop level gets dearer with the target and fits under
 * it; the closed loop moves down after a second more than 15 % over, up
 * after one more than 15 % under, and stays within the tolerance; resync
 * only at group starts and the group's first and last frames never skipped;
 * AUs are rounded to the level's step.  The target is all bytes: the setup
 * is repaid over a file's duration (a clip dearer or cheaper than the table
 * still ends within 5 % of the target) or, live, over the horizon, after
 * which the parameters get the whole target; a setup over the budget leaves
 * half the target to the parameters (min_share), and the texture and the
 * patch are sized to the setup's room; no_skip keeps to levels that code
 * every frame.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include <cmocka.h>

#include "rate_control.h"
#include "stream_writer.h"

/* A controller at bps with no setup to repay (the parameters get it all). */
static ParkeRateControl *open_at(double bps)
{
    ParkeRateSettings s;
    parke_rate_default_settings(&s);
    s.bits_per_second = bps;
    s.setup_bytes = 0;
    ParkeRateControl *rc;
    assert_int_equal(parke_rate_control_new(&rc, &s), 0);
    return rc;
}

static void test_bad_targets(void **state)
{
    (void)state;
    const double bad[] = { 0, -5, 99, 1e7, 1e300 };
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        ParkeRateSettings s;
        parke_rate_default_settings(&s);
        s.bits_per_second = bad[i];
        ParkeRateControl *rc = (ParkeRateControl *)&s;
        assert_int_equal(parke_rate_control_new(&rc, &s), PARKE_ERR(EINVAL));
        assert_null(rc);
    }
    ParkeRateSettings s;
    parke_rate_default_settings(&s);
    s.fps = 0;
    ParkeRateControl *rc;
    assert_int_equal(parke_rate_control_new(&rc, &s), PARKE_ERR(EINVAL));
    parke_rate_default_settings(&s);
    s.horizon = 0;
    assert_int_equal(parke_rate_control_new(&rc, &s), PARKE_ERR(EINVAL));
    parke_rate_default_settings(&s);
    s.duration = -1;
    assert_int_equal(parke_rate_control_new(&rc, &s), PARKE_ERR(EINVAL));
    parke_rate_default_settings(&s);
    s.setup_bytes = -1;
    assert_int_equal(parke_rate_control_new(&rc, &s), PARKE_ERR(EINVAL));
    parke_rate_default_settings(&s);
    s.min_share = 1.5;
    assert_int_equal(parke_rate_control_new(&rc, &s), PARKE_ERR(EINVAL));
}

static void test_open_loop(void **state)
{
    (void)state;
    double prev = 0;
    const double targets[] = { 400, 500, 800, 1000, 1500, 2000, 5000 };
    for (size_t i = 0; i < sizeof(targets) / sizeof(targets[0]); i++) {
        ParkeRateControl *rc = open_at(targets[i]);
        const ParkeRateLevel *l = parke_rate_control_level(rc);
        assert_true(l->bits_per_frame * 25 <= targets[i]);
        assert_true(l->bits_per_frame >= prev);
        assert_false(parke_rate_control_stats(rc)->below_table);
        prev = l->bits_per_frame;
        parke_rate_control_free(&rc);
    }
    ParkeRateControl *rc = open_at(100);
    assert_true(parke_rate_control_stats(rc)->below_table);
    parke_rate_control_free(&rc);
    assert_null(rc);
}

/* One second (25 frames) at `bps`, on top of the counters so far. */
static void second(ParkeRateControl *rc, double bps, uint64_t *bytes, uint64_t *frames)
{
    *bytes += (uint64_t)(bps / 8);
    *frames += 25;
    parke_rate_control_update(rc, *bytes, *frames);
}

static void test_closed_loop(void **state)
{
    (void)state;
    ParkeRateControl *rc = open_at(1000);
    uint64_t bytes = 0, frames = 0;
    double start = parke_rate_control_level(rc)->bits_per_frame;
    second(rc, 1100, &bytes, &frames);     /* within 15 %: stays */
    assert_true(parke_rate_control_level(rc)->bits_per_frame == start);
    second(rc, 1300, &bytes, &frames);     /* 30 % over: cheaper */
    assert_true(parke_rate_control_level(rc)->bits_per_frame < start);
    assert_int_equal(parke_rate_control_stats(rc)->moves_down, 1);
    double low = parke_rate_control_level(rc)->bits_per_frame;
    second(rc, 600, &bytes, &frames);      /* 40 % under: dearer */
    assert_true(parke_rate_control_level(rc)->bits_per_frame > low);
    assert_int_equal(parke_rate_control_stats(rc)->moves_up, 1);
    assert_int_equal(parke_rate_control_stats(rc)->seconds, 3);
    /* less than a second of flushed frames decides nothing */
    parke_rate_control_update(rc, bytes + 1000, frames + 10);
    assert_int_equal(parke_rate_control_stats(rc)->seconds, 3);
    /* the group never changes */
    for (int i = 0; i < 20; i++)
        second(rc, 9000, &bytes, &frames);
    assert_int_equal(parke_rate_control_level(rc)->group, parke_rate_control_group(rc));
    parke_rate_control_free(&rc);
}

/*
 * A clip whose parameters cost `factor` times the table: `secs` seconds,
 * the setup coded first.  Returns all bytes.
 */
static uint64_t run_clip(ParkeRateControl *rc, uint64_t setup, double factor, int secs)
{
    uint64_t bytes = setup, frames = 0;
    parke_rate_control_set_setup(rc, setup);
    for (int i = 0; i < secs; i++)
        second(rc, factor * parke_rate_control_level(rc)->bits_per_frame * 25, &bytes, &frames);
    return bytes;
}

static void test_setup_repaid_file(void **state)
{
    (void)state;
    const double factors[] = { 0.8, 1.0, 1.25 };
    for (size_t i = 0; i < sizeof(factors) / sizeof(factors[0]); i++) {
        ParkeRateSettings s;
        parke_rate_default_settings(&s);
        s.duration = 60;
        ParkeRateControl *rc;
        assert_int_equal(parke_rate_control_new(&rc, &s), 0);
        /* the open loop plans with the estimate: under 1000 - 8 * 3700 / 60 */
        assert_true(parke_rate_control_level(rc)->bits_per_frame * 25 <= 1000 - 8 * 3700 / 60.0);
        uint64_t all = run_clip(rc, 3627, factors[i], 60);
        double bps = 8.0 * (double)all / 60;
        assert_true(bps <= 1000 * 1.05 && bps >= 1000 * 0.95);
        assert_true(fabs(parke_rate_control_stats(rc)->param_bps - (1000 - 8 * 3627 / 60.0)) < 1e-6);
        assert_false(parke_rate_control_stats(rc)->below_table);
        parke_rate_control_free(&rc);
    }
}

static void test_setup_repaid_live(void **state)
{
    (void)state;
    ParkeRateSettings s;
    parke_rate_default_settings(&s);
    s.bits_per_second = 1200;   /* duration unknown: the setup is repaid over 60 s */
    ParkeRateControl *rc;
    assert_int_equal(parke_rate_control_new(&rc, &s), 0);
    uint64_t all = run_clip(rc, 3000, 1.0, 59);
    assert_true(fabs(parke_rate_control_stats(rc)->param_bps - (1200 - 8 * 3000 / 60.0)) < 1e-6);
    int before = parke_rate_control_stats(rc)->highest;
    uint64_t frames = 59 * 25;
    second(rc, parke_rate_control_level(rc)->bits_per_frame * 25, &all, &frames);
    double bps = 8.0 * (double)all / 60;
    assert_true(bps <= 1200 && bps >= 1200 * 0.95);
    /* past the horizon the parameters get the whole target, and the level
     * rises above any used while the setup was repaid */
    assert_true(parke_rate_control_stats(rc)->param_bps == 1200);
    for (int i = 0; i < 5; i++)
        second(rc, parke_rate_control_level(rc)->bits_per_frame * 25, &all, &frames);
    assert_true(parke_rate_control_stats(rc)->highest > before);
    parke_rate_control_free(&rc);
}

/*
 * The writer's flushes: a group of the level's size at a time (50 frames,
 * 2 s, at 1 kbit/s), each at `factor` times the table, the factor turning
 * by `swing` (+, -, +, ...) from group to group.  Returns all bytes.
 */
static uint64_t run_groups(ParkeRateControl *rc, uint64_t setup, double factor, double swing,
                           int secs)
{
    uint64_t bytes = setup, frames = 0;
    parke_rate_control_set_setup(rc, setup);
    int g = parke_rate_control_group(rc);
    for (int k = 0; frames < (uint64_t)secs * 25; k++) {
        double f = factor * (1 + (k % 2 ? -swing : swing));
        bytes += (uint64_t)(f * parke_rate_control_level(rc)->bits_per_frame * g / 8);
        frames += (uint64_t)g;
        parke_rate_control_update(rc, bytes, frames);
    }
    return bytes;
}

/*
 * The end of the budget: a 60 s file whose parameters cost 0.85 to 1.15
 * times the table (the clips' spread about it), flushed in 2 s groups whose rate swings by a third, ends at or
 * under the target with all its bytes (within 4 % under it): the debt of
 * the last seconds is repaid over the time left, and the setup, 14 bytes
 * over its room (3750 bytes: the texture and patch encoders miss their
 * targets by a little), is repaid in full, not only down to min_share.
 */
static void test_end_of_budget(void **state)
{
    (void)state;
    const double factors[] = { 0.85, 1.0, 1.05, 1.15 };
    for (size_t i = 0; i < sizeof(factors) / sizeof(factors[0]); i++) {
        for (int swing = 0; swing < 2; swing++) {
            ParkeRateSettings s;
            parke_rate_default_settings(&s);
            s.duration = 60;
            ParkeRateControl *rc;
            assert_int_equal(parke_rate_control_new(&rc, &s), 0);
            uint64_t all = run_groups(rc, 3764, factors[i], swing / 3.0, 60);
            double bps = 8.0 * (double)all / 60;
            assert_true(bps <= 1000 && bps >= 960);
            assert_true(fabs(parke_rate_control_stats(rc)->param_bps - (1000 - 8 * 3764 / 60.0)) <
                        1e-6);
            parke_rate_control_free(&rc);
        }
    }
}

static void test_setup_over_budget(void **state)
{
    (void)state;
    ParkeRateSettings s;
    parke_rate_default_settings(&s);
    s.duration = 3;     /* a 3 s clip: 3.6 KB of setup is ten times the budget */
    ParkeRateControl *rc;
    assert_int_equal(parke_rate_control_new(&rc, &s), 0);
    parke_rate_control_set_setup(rc, 3600);
    /* the parameters keep half the target, not the cheapest level */
    assert_true(parke_rate_control_stats(rc)->param_bps == 500);
    const ParkeRateLevel *l = parke_rate_control_level(rc);
    assert_true(l->bits_per_frame * 25 <= 500 && l->code_every < 12);
    /* and the loop aims at that share, not at repaying the setup */
    uint64_t bytes = 3600, frames = 0;
    for (int i = 0; i < 3; i++)
        second(rc, l->bits_per_frame * 25, &bytes, &frames);
    assert_true(parke_rate_control_level(rc) == l);
    parke_rate_control_free(&rc);
    /* min_share 0: the cheapest level */
    s.min_share = 0;
    assert_int_equal(parke_rate_control_new(&rc, &s), 0);
    parke_rate_control_set_setup(rc, 3600);
    assert_true(parke_rate_control_stats(rc)->below_table);
    assert_true(parke_rate_control_level(rc)->code_every >= 12);
    parke_rate_control_free(&rc);
}

/* no_skip: every level used codes every frame, whatever the target and the loop do. */
/* max_group (a call): no level of more frames to a packet, in the open loop
 * or when the closed loop moves; none under the table's smallest group. */
static void test_max_group(void **state)
{
    (void)state;
    const double targets[] = { 500, 1200, 2000, 5000 };
    for (size_t i = 0; i < sizeof(targets) / sizeof(targets[0]); i++) {
        ParkeRateSettings s;
        parke_rate_default_settings(&s);
        s.bits_per_second = targets[i];
        s.setup_bytes = 0;
        s.max_group = 10;
        ParkeRateControl *rc;
        assert_int_equal(parke_rate_control_new(&rc, &s), 0);
        assert_true(parke_rate_control_group(rc) <= 10);
        /* 500 bit/s is under every such level (the cheapest is 48.1 bits/frame) */
        assert_int_equal(parke_rate_control_stats(rc)->below_table, targets[i] < 48.1 * 25);
        uint64_t bytes = 0, frames = 0;
        for (int k = 0; k < 10; k++) {
            second(rc, k % 2 ? 3 * targets[i] : targets[i] / 3, &bytes, &frames);
            assert_true(parke_rate_control_level(rc)->group <= 10);
        }
        parke_rate_control_free(&rc);
    }
    ParkeRateControl *rc = open_at(1000);
    assert_true(parke_rate_control_group(rc) > 10);     /* without it, 1 kbit/s takes 25 */
    parke_rate_control_free(&rc);
    ParkeRateSettings s;
    parke_rate_default_settings(&s);
    s.max_group = 4;
    assert_int_equal(parke_rate_control_new(&rc, &s), PARKE_ERR(EINVAL));
    s.max_group = -1;
    assert_int_equal(parke_rate_control_new(&rc, &s), PARKE_ERR(EINVAL));
}

static void test_no_skip(void **state)
{
    (void)state;
    const double targets[] = { 500, 1000, 1500, 3000 };
    for (size_t i = 0; i < sizeof(targets) / sizeof(targets[0]); i++) {
        ParkeRateSettings s;
        parke_rate_default_settings(&s);
        s.bits_per_second = targets[i];
        s.setup_bytes = 0;
        s.no_skip = 1;
        ParkeRateControl *rc;
        assert_int_equal(parke_rate_control_new(&rc, &s), 0);
        const ParkeRateLevel *l = parke_rate_control_level(rc);
        assert_int_equal(l->code_every, 1);
        /* under the cheapest such level (38.4 bits/frame) the controller says so */
        assert_int_equal(parke_rate_control_stats(rc)->below_table, targets[i] < 38.4 * 25);
        uint64_t bytes = 0, frames = 0;
        for (int k = 0; k < 10; k++) {
            second(rc, k % 2 ? 3 * targets[i] : targets[i] / 3, &bytes, &frames);
            assert_int_equal(parke_rate_control_level(rc)->code_every, 1);
        }
        for (int64_t n = 0; n < 200; n++)
            assert_false(parke_rate_control_frame(rc, n) & PARKE_STREAM_SKIP);
        parke_rate_control_free(&rc);
    }
}

static void test_frame_flags(void **state)
{
    (void)state;
    ParkeRateControl *rc = open_at(500);    /* skips frames (code-every > 1) */
    const ParkeRateLevel *l = parke_rate_control_level(rc);
    int g = parke_rate_control_group(rc), skipped = 0, resyncs = 0;
    assert_true(l->code_every > 1);
    for (int64_t n = 0; n < 10 * g; n++) {
        int codes = parke_rate_control_codes(rc, n);
        unsigned f = parke_rate_control_frame(rc, n);
        assert_int_equal(codes, !(f & PARKE_STREAM_SKIP));
        if (f & PARKE_STREAM_RESYNC) {
            assert_int_equal(n % g, 0);
            resyncs++;
        }
        if (f & PARKE_STREAM_SKIP) {
            assert_true(n % g != 0 && n % g != g - 1 && n % l->code_every != 0);
            skipped++;
        }
    }
    assert_true(skipped > 0);
    assert_int_equal(resyncs, (10 * g + l->absolute_interval - 1) / l->absolute_interval);
    assert_int_equal(parke_rate_control_au(rc, l->au_step / 2 + 1), l->au_step);
    assert_int_equal(parke_rate_control_au(rc, l->au_step / 2 - 1), 0);
    assert_int_equal(parke_rate_control_au(rc, -3 * l->au_step), -3 * l->au_step);
    parke_rate_control_free(&rc);
}

/* The setup sized to its room, (1 - min_share) * B * T / 8 = 3750 bytes for
 * 1000 bit/s over 60 s: the texture shrinks to leave the patch its bytes,
 * not under 1 KB, and is 1 KB when even that cannot fit (out of reach: as
 * near the target as it can); the patch takes what the coded setup has
 * left, none out of reach. */
static void test_setup_sizing(void **state)
{
    (void)state;
    const struct { double duration; int bps, texture; } cases[] = {
        { 60, 1000, 3750 - (3700 - 2048) - 500 },  /* over: shrinks to fit */
        { 120, 1000, 2048 },                        /* fits */
        { 50, 1000, 1024 },                         /* over: not under 1 KB */
        { 3, 1000, 1024 },                          /* out of reach: the least */
        /* 3 s at 16 kbit/s: half of it would leave a room of 3000 bytes and
         * a 1 KB texture, but the parameters spend at most about 2 kbit/s */
        { 3, 16000, 2048 },
        /* 4 s at 8 kbit/s: a room of (8000 - 2061) * 4 / 8 = 2969 bytes, so
         * the target is in reach with a 1 KB texture (half of it: 2000, out
         * of reach, the texture stayed) */
        { 4, 8000, 1024 },
    };
    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        ParkeRateSettings s;
        parke_rate_default_settings(&s);
        s.duration = cases[i].duration;
        s.bits_per_second = cases[i].bps;
        assert_int_equal(parke_rate_texture_bytes(&s, 2048, 500), cases[i].texture);
        assert_true(fabs(s.setup_bytes - (3700 - 2048 + cases[i].texture)) < 1e-9);
    }
    ParkeRateSettings s;
    parke_rate_default_settings(&s);
    s.duration = 60;
    ParkeRateControl *rc;
    assert_int_equal(parke_rate_control_new(&rc, &s), 0);
    const struct { uint64_t setup; int patch; } coded[] = {
        { 3000, 500 }, { 3400, 350 }, { 3600, 0 }, { 3750 + 1025, 0 },
    };
    for (size_t i = 0; i < sizeof(coded) / sizeof(coded[0]); i++) {
        parke_rate_control_set_setup(rc, coded[i].setup);
        assert_int_equal(parke_rate_control_patch_bytes(rc, 500), coded[i].patch);
    }
    parke_rate_control_free(&rc);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_targets),
        cmocka_unit_test(test_open_loop),
        cmocka_unit_test(test_closed_loop),
        cmocka_unit_test(test_frame_flags),
        cmocka_unit_test(test_no_skip),
        cmocka_unit_test(test_max_group),
        cmocka_unit_test(test_setup_repaid_file),
        cmocka_unit_test(test_setup_repaid_live),
        cmocka_unit_test(test_setup_over_budget),
        cmocka_unit_test(test_end_of_budget),
        cmocka_unit_test(test_setup_sizing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
