/*
 * bench-rate: the table of encoder/rate_control.c.  Each clip is analysed
 * once (live.h defaults); the parameters are then coded by the stream writer
 * at every combination of group size, code_every, absolute interval and AU
 * step, and the frames packets plus face_lost/found bytes per input frame
 * are printed (Markdown: one row per setting, one column per clip, the
 * mean last).  The keyframe is coded as PNG (its bytes are not counted).
 *
 * Usage: bench-rate [DATA_DIR [--low]]   (--low: group 50, code_every 2..12, AU step up to 1/4)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "live.h"
#include "stream_writer.h"

#define MAX_FRAMES 1500
#define NCLIPS 7

static const char *const clips[NCLIPS] = {
    "video/grid_bbaf2n.mpg", "video/grid_brbk7n.mpg", "video/grid_lbax4n.mpg",
    "video/grid_lrwp9a.mpg", "video/grid_pwij3p.mpg", "video/grid_sbwe5n.mpg",
    "video/fgnet_franck.webm",
};

typedef struct Clip {
    ParkeLive *lv;
    const ParkeLiveKeyframe *key;
    int n, rate_num, rate_den;
    unsigned flags[MAX_FRAMES];
    ParkePose pose[MAX_FRAMES];
    int32_t au[MAX_FRAMES][PARKE_MAX_UNITS];
} Clip;

static int analyse(Clip *c, const char *path)
{
    char err[256];
    ParkeLiveSettings s;
    parke_live_default_settings(&s);
    s.identity_check = 0;
    s.scene_frames = 0;
    if (parke_live_open(&c->lv, path, NULL, &s, err, sizeof(err)) < 0) {
        fprintf(stderr, "bench-rate: %s\n", err);
        return -1;
    }
    ParkeLiveFrame f;
    while (c->n < MAX_FRAMES && parke_live_next(c->lv, &f, err, sizeof(err)) == 0) {
        if (!parke_live_keyframe(c->lv))
            continue;
        c->flags[c->n] = f.flags & PARKE_LIVE_FACE ? 0 : PARKE_STREAM_FACE_ABSENT;
        c->pose[c->n] = f.pose;
        memcpy(c->au[c->n], f.au, sizeof(c->au[0]));
        c->n++;
    }
    c->key = parke_live_keyframe(c->lv);
    c->rate_num = parke_live_info(c->lv)->rate_num;
    c->rate_den = parke_live_info(c->lv)->rate_den;
    return c->key ? 0 : -1;
}

static int count_cb(void *opaque, const uint8_t *p, size_t n)
{
    (void)opaque;
    (void)p;
    (void)n;
    return 0;
}

static double code(const Clip *c, int group, int every, int absolute, int step)
{
    ParkeStreamSettings ss;
    parke_stream_writer_default_settings(&ss);
    ss.texture.codec = PARKE_TEXTURE_PNG;
    ss.group_frames = group;
    ss.code_every = every;
    ss.absolute_interval = absolute;
    const ParkeLiveKeyframe *k = c->key;
    ParkeStreamInput in = { .generic = k->generic, .specific = k->specific, .keyframe = k->pic,
                            .key_pose = k->pose, .key_au = k->au, .rate_num = c->rate_num,
                            .rate_den = c->rate_den };
    ParkeStreamWriter *w;
    char err[256];
    if (parke_stream_writer_open(&w, &ss, &in, count_cb, NULL, err, sizeof(err)) < 0)
        return NAN;
    for (int i = 0; i < c->n; i++) {
        int32_t au[PARKE_MAX_UNITS];
        for (int u = 0; u < PARKE_MAX_UNITS; u++)
            au[u] = (int32_t)lround((double)c->au[i][u] / step) * step;
        ParkeStreamFrame f = { .pose = c->pose[i], .au = au, .flags = c->flags[i],
                               .lost_reason = PARKE_FACE_LOST_NO_FACE };
        parke_stream_writer_frame(w, &f);
    }
    parke_stream_writer_finish(w);
    const ParkeStreamStats *st = parke_stream_writer_stats(w);
    double bits = 8.0 * (double)(st->frames_packet_bytes + st->other_bytes) / c->n;
    parke_stream_writer_close(&w);
    return bits;
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "../shared/data";
    static Clip c[NCLIPS];
    int nc = 0;
    for (int i = 0; i < NCLIPS; i++) {
        char path[4096];
        snprintf(path, sizeof(path), "%s/%s", dir, clips[i]);
        if (analyse(&c[nc], path) == 0)
            nc++;
    }
    printf("| group | every | absolute | au step | bits/frame per clip | mean |\n|---|---|---|---|---|---|\n");
    int low = argc > 2 && !strcmp(argv[2], "--low");   /* the cheap end only */
    static const int groups[] = { 5, 10, 25 }, everies[] = { 1, 2, 3, 4, 6 };
    static const int absolutes[] = { 50, 100, 250 }, steps[] = { 128, 256, 512 };
    static const int lgroups[] = { 50, 50, 50 }, leveries[] = { 2, 3, 4, 6, 12 };
    static const int labsolutes[] = { 100, 100, 100 }, lsteps[] = { 256, 512, 1024 };
    for (int g = 0; g < (low ? 1 : 3); g++)
        for (int e = 0; e < 5; e++)
            for (int a = 0; a < (low ? 1 : 3); a++)
                for (int s = 0; s < 3; s++) {
                    double sum = 0;
                    int gr = low ? lgroups[g] : groups[g], ev = low ? leveries[e] : everies[e];
                    int ab = low ? labsolutes[a] : absolutes[a], st = low ? lsteps[s] : steps[s];
                    printf("| %d | %d | %d | %d | ", gr, ev, ab, st);
                    for (int i = 0; i < nc; i++) {
                        double b = code(&c[i], gr, ev, ab, st);
                        printf("%.1f ", b);
                        sum += b;
                    }
                    printf("| %.1f |\n", sum / (nc ? nc : 1));
                    fflush(stdout);
                }
    for (int i = 0; i < nc; i++)
        parke_live_close(&c[i].lv);
    return 0;
}
