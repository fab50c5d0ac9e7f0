/*
 * Rate control (encoder/rate_control.h): targets outside the range are
 * refused; the open-loop level gets dearer with the target and fits under
 * it; the closed loop moves down after a second more than 15 % over, up
 * after one more than 15 % under, and stays within the tolerance; resync
 * only at group starts and the group's first and last frames never skipped;
 * AUs are rounded to the level's step.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include <cmocka.h>

#include "rate_control.h"
#include "stream_writer.h"

static ParkeRateControl *open_at(double bps)
{
    ParkeRateSettings s;
    parke_rate_default_settings(&s);
    s.bits_per_second = bps;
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

static void test_frame_flags(void **state)
{
    (void)state;
    ParkeRateControl *rc = open_at(500);    /* skips frames (code-every > 1) */
    const ParkeRateLevel *l = parke_rate_control_level(rc);
    int g = parke_rate_control_group(rc), skipped = 0, resyncs = 0;
    assert_true(l->code_every > 1);
    for (int64_t n = 0; n < 10 * g; n++) {
        unsigned f = parke_rate_control_frame(rc, n);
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_targets),
        cmocka_unit_test(test_open_loop),
        cmocka_unit_test(test_closed_loop),
        cmocka_unit_test(test_frame_flags),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
