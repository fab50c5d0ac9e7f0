/* Parameter scripts and .pts files: good input parses to the right values,
 * bad input is refused with file:line. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "parke/common.h"
#include "pts.h"
#include "script.h"

static ParkeUnit units[3] = {
    { .name = "AU26", .kind = PARKE_UNIT_AU, .min = 0, .max = 4096 },
    { .name = "AU12L", .kind = PARKE_UNIT_AU, .min = 0, .max = 4096 },
    { .name = "SU_face_width", .kind = PARKE_UNIT_SU, .min = -4096, .max = 4096 },
};
static ParkeModel model = { .nunits = 3, .units = units };

/* parke_model_find_unit is the model library's; scripts only need names. */
static int parse(const char *text, ParkeScript *s, char *err)
{
    ParkeScriptFrame start = { .zoom = 1.0 };
    return parke_script_parse(text, strlen(text), "t.txt", &model, &start, s, err, 256);
}

static void values_carry_over(void **state)
{
    (void)state;
    ParkeScript s;
    char err[256];
    assert_int_equal(parse("# comment\n\nyaw=10 AU26=0.5\npitch=-3\n  \nlost AU12L=1 # smile\n", &s, err), 0);
    assert_int_equal(s.nframes, 3);
    assert_true(s.frames[0].yaw == 10 && s.frames[0].au[0] == 0.5);
    assert_true(s.frames[1].yaw == 10 && s.frames[1].pitch == -3 && s.frames[1].au[0] == 0.5);
    assert_int_equal(s.frames[1].event, PARKE_SCRIPT_EVENT_NONE);
    assert_int_equal(s.frames[2].event, PARKE_SCRIPT_EVENT_LOST);
    assert_true(s.frames[2].au[1] == 1.0 && s.frames[2].zoom == 1.0);
    parke_script_free(&s);
}

static void expect_error(const char *text, const char *needle)
{
    ParkeScript s;
    char err[256] = "";
    assert_true(parse(text, &s, err) < 0);
    if (!strstr(err, needle))
        fail_msg("error '%s' does not contain '%s'", err, needle);
    assert_null(s.frames);
}

static void bad_scripts(void **state)
{
    (void)state;
    expect_error("yaw=0\nyaw=120\n", "t.txt:2: yaw=120 is outside");
    expect_error("yaw=nan\n", "t.txt:1: 'yaw' needs a finite number");
    expect_error("pitch=1e999\n", "t.txt:1:");
    expect_error("yaw=inf\n", "t.txt:1:");
    expect_error("\n\nAU99=1\n", "t.txt:3: unknown key 'AU99'");
    expect_error("SU_face_width=1\n", "unknown key");     /* shape units are not animated */
    expect_error("AU26=2\n", "AU26=2 is outside [0, 1]");
    expect_error("yaw\n", "expected key=value");
    expect_error("yaw=3x\n", "finite number");
    expect_error("# nothing\n", "no frames");
    expect_error("", "no frames");
    char big[5000];
    memset(big, 'a', sizeof(big) - 1);
    big[sizeof(big) - 1] = 0;
    expect_error(big, "line too long");
    ParkeScript s;
    char err[256];
    assert_true(parke_script_parse("yaw=1\0yaw=2\n", 12, "t.txt", &model,
                                   &(ParkeScriptFrame){ .zoom = 1 }, &s, err, sizeof(err)) < 0);
    assert_non_null(strstr(err, "NUL"));
}

static char *write_temp(const char *text)
{
    static char path[64];
    snprintf(path, sizeof(path), "/tmp/parke-test-%d.pts", (int)getpid());
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return path;
}

static void pts_round_trip(void **state)
{
    (void)state;
    float pts[68][2], back[68][2];
    for (int i = 0; i < 68; i++) {
        pts[i][0] = 10.25f + i;
        pts[i][1] = 200.5f - i;
    }
    char err[256], path[64];
    snprintf(path, sizeof(path), "/tmp/parke-test-rt-%d.pts", (int)getpid());
    assert_int_equal(parke_pts_write(path, pts, err, sizeof(err)), 0);
    assert_int_equal(parke_pts_load(path, back, err, sizeof(err)), 0);
    for (int i = 0; i < 68; i++)
        assert_true(back[i][0] == pts[i][0] && back[i][1] == pts[i][1]);
    /* 1-based on disk: the first point is stored as x + 0.5 */
    FILE *f = fopen(path, "r");
    char line[64];
    for (int i = 0; i < 4; i++)
        assert_non_null(fgets(line, sizeof(line), f));
    fclose(f);
    assert_string_equal(line, "10.750 201.000\n");
    remove(path);
}

static void pts_bad(void **state)
{
    (void)state;
    float pts[68][2];
    char err[256];
    assert_true(parke_pts_load("/nonexistent/x.pts", pts, err, sizeof(err)) < 0);
    char *p = write_temp("version: 1\nn_points: 5\n{\n1 2\n}\n");
    assert_int_equal(parke_pts_load(p, pts, err, sizeof(err)), PARKE_ERR_DATA);
    assert_non_null(strstr(err, ":2: wrong point count"));
    char text[4096] = "version: 1\nn_points: 68\n{\n";
    for (int i = 0; i < 67; i++)
        strcat(text, "1 2\n");
    strcat(text, "nan 3\n}\n");
    p = write_temp(text);
    assert_int_equal(parke_pts_load(p, pts, err, sizeof(err)), PARKE_ERR_DATA);
    assert_non_null(strstr(err, ":71: coordinate not finite"));
    p = write_temp("version: 1\nn_points: 68\n{\n1 2\n");
    assert_int_equal(parke_pts_load(p, pts, err, sizeof(err)), PARKE_ERR_DATA);
    remove(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(values_carry_over),
        cmocka_unit_test(bad_scripts),
        cmocka_unit_test(pts_round_trip),
        cmocka_unit_test(pts_bad),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
