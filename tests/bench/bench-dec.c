/*
 * Decoder speed (issue 5: >= 1000 frames/s at 360x288 on one core): two
 * streams decoded end to end, a Markdown table on stdout.
 *   (a) the test face, parke-enc --testface --script bitrate-talk-30s.txt
 *   (b) fgnet_franck's first 60 s through parke-enc (skipped without
 *       ../shared/data or ffmpeg)
 * Both are made once by this build's parke-enc and cached beside bin/.
 * Per stream: decode -> pictures in this process (no output), the same with
 * y4m written to /dev/null, and parke-dec as a child process (`-o -` to
 * /dev/null, start-up included); then the drawn frames' parameters are
 * replayed on the decoder's renderer to split the time.  CPU time
 * (user + sys), best of N runs.
 * Usage: bench-dec [DATA_DIR] [--runs N] [--split]   (--split: only the
 * renderer replay, for quick comparisons)
 */
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "container.h"
#include "dec_internal.h"
#include "exe_dir.h"
#include "picture_io.h"
#include "project.h"
#include "render_internal.h"

typedef struct Stream {
    uint8_t *data;
    size_t size;
} Stream;

/* One drawn frame's renderer input, for the replay. */
typedef struct Params {
    ParkePose pose;
    int32_t au[PARKE_MAX_UNITS];
} Params;

typedef struct Times {
    double cpu, wall;
} Times;

static double cpu_now(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

static double wall_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void keep_best(Times *best, double cpu0, double wall0)
{
    double c = cpu_now() - cpu0, w = wall_now() - wall0;
    if (c < best->cpu)
        *best = (Times){ c, w };
}

static int load(const char *path, Stream *s)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    s->data = n > 0 ? malloc((size_t)n) : NULL;
    s->size = s->data ? fread(s->data, 1, (size_t)n, f) : 0;
    fclose(f);
    return s->size == (size_t)n && n > 0 ? 0 : -1;
}

/* The cached stream at path, made by `cmd` (sh -c) when it is missing. */
/* The stream at path, made by cmd when it is missing or older than the
 * encoder enc (a stream of an older model version would not decode). */
static int cached(const char *path, const char *enc, const char *cmd, Stream *s)
{
    struct stat st, est;
    if (stat(path, &st) != 0 || (stat(enc, &est) == 0 && est.st_mtime >= st.st_mtime)) {
        fprintf(stderr, "bench-dec: making %s\n", path);
        if (system(cmd) != 0) {
            remove(path);
            return -1;
        }
    }
    return load(path, s);
}

/* What decode() does with every output frame. */
typedef struct Sink {
    ParkeDecoder *d;
    ParkeY4mWriter **y4m;      /* NULL: no output */
    Params *rec;               /* NULL: no recording */
    long cap, nrec, frames;
    int err;
    int nodraw;                /* the renderer draws neither head nor warp */
} Sink;

static void take(Sink *k, const ParkePicture *pic, const ParkeFrameInfo *fi)
{
    k->frames++;
    if (k->y4m && !*k->y4m &&
        parke_y4m_open(k->y4m, "-", pic->w, pic->h, fi->rate_num, fi->rate_den, NULL, 0) < 0)
        k->err = 1;
    if (k->y4m && *k->y4m && parke_y4m_write(*k->y4m, pic) < 0)
        k->err = 1;
    if (!k->rec || k->nrec == k->cap || fi->kind > PARKE_FRAME_INTERPOLATED)
        return;
    /* what dec_output.c's draw() hands the renderer */
    Params *p = &k->rec[k->nrec++];
    int32_t au[PARKE_MAX_AUS];
    memset(p, 0, sizeof(*p));
    parke_dequantise(&k->d->sh, &k->d->shown, &p->pose, au);
    for (int j = 0; j < k->d->sh.num_aus; j++)
        if (k->d->sh.au_unit[j] < PARKE_MAX_UNITS)
            p->au[k->d->sh.au_unit[j]] = au[j];
}

static void drain(Sink *k)
{
    ParkePicture pic;
    ParkeFrameInfo fi;
    while (parke_decoder_receive_frame(k->d, &pic, &fi) == 0)
        take(k, &pic, &fi);
}

/* Decode the whole stream into k (k->d is opened and closed here, or kept
 * open when keep is set).  Returns frames output or -1. */
static long decode_sink(const Stream *s, Sink *k, int keep)
{
    ParkeContainerReader *cr;
    ParkeDecoderSettings ds;
    parke_decoder_default_settings(&ds);
    if (parke_container_reader_open_mem(&cr, s->data, s->size) < 0)
        return -1;
    if (parke_decoder_open(&k->d, &ds) < 0) {
        parke_container_reader_close(&cr);
        return -1;
    }
    ParkePacketHeader h;
    const uint8_t *pkt;
    int size;
    while ((size = parke_container_read(cr, &h, &pkt)) != PARKE_ERR_EOF) {
        if (size < 0)
            continue;
        while (parke_decoder_send_packet(k->d, pkt, (size_t)size) == PARKE_ERR(EAGAIN))
            drain(k);
        if (k->nodraw && k->d->renderer)
            k->d->renderer->s.draw_head = k->d->renderer->s.draw_warp = 0;
        drain(k);
    }
    parke_decoder_drain(k->d);
    drain(k);
    parke_container_reader_close(&cr);
    if (!keep)
        parke_decoder_close(&k->d);
    return k->err ? -1 : k->frames;
}

static long decode(const Stream *s, ParkeY4mWriter **y4m)
{
    Sink k = { .y4m = y4m };
    return decode_sink(s, &k, 0);
}

/* decode() with y4m on stdout, which points at /dev/null meanwhile. */
static long decode_y4m(const Stream *s)
{
    fflush(stdout);
    int saved = dup(1), null = open("/dev/null", O_WRONLY);
    if (saved < 0 || null < 0)
        return -1;
    dup2(null, 1);
    close(null);
    ParkeY4mWriter *y = NULL;
    long n = decode(s, &y);
    if (parke_y4m_close(&y, 1) < 0)
        n = -1;
    dup2(saved, 1);
    close(saved);
    return n;
}

/* parke-dec STREAM -o - > /dev/null as a child: its CPU time. */
static int run_child(const char *dec, const char *path, Times *t)
{
    double w0 = wall_now();
    pid_t pid = fork();
    if (pid == 0) {
        int null = open("/dev/null", O_WRONLY);
        dup2(null, 1);
        dup2(null, 2);
        execl(dec, dec, path, "-o", "-", (char *)NULL);
        _exit(127);
    }
    int status;
    struct rusage ru;
    if (pid < 0 || wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) ||
        WEXITSTATUS(status) != 0)
        return -1;
    t->cpu = ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
    t->wall = wall_now() - w0;
    return 0;
}

/* Renderer passes: 0 deform + project only, 1 + keyframe copy, 2 + warp,
 * 3 + head (no warp), 4 all. */
static double replay(ParkeRenderer *r, const Params *p, long n, int mode, ParkePicture *out,
                     int runs)
{
    Times best = { 1e30, 0 };
    ParkeRenderSettings keep = r->s;
    r->s.draw_warp = mode == 2 || mode == 4;
    r->s.draw_head = mode >= 3;
    for (int k = 0; k < runs; k++) {
        double c0 = cpu_now(), w0 = wall_now();
        for (long i = 0; i < n; i++) {
            if (mode == 0) {
                parke_deform(r->model, p[i].au, r->nau, r->def);
                parke_project(r->def, (int)r->model->nverts, &p[i].pose, r->focal, r->cur);
            } else {
                parke_renderer_draw(r, &p[i].pose, p[i].au, r->nau, out);
            }
        }
        keep_best(&best, c0, w0);
    }
    r->s = keep;
    return best.cpu;
}

typedef struct Row {
    const char *name;
    long frames, drawn;
    Times e2e, y4m, child, nodraw;
    double params, copy, warp, head, all;
} Row;

static int split_only;

static int measure(const char *name, const char *path, const char *dec, const Stream *s, int runs,
                   Row *row)
{
    memset(row, 0, sizeof(*row));
    row->name = name;
    row->e2e.cpu = row->y4m.cpu = row->child.cpu = row->nodraw.cpu = 1e30;
    /* one decode that records the parameters and keeps the decoder */
    Sink k = { .cap = 1 << 15 };
    k.rec = malloc((size_t)k.cap * sizeof(*k.rec));
    if (!k.rec || (row->frames = decode_sink(s, &k, 1)) <= 0)
        return -1;
    row->drawn = k.nrec;
    for (int i = 0; i < runs && !split_only; i++) {
        double c0 = cpu_now(), w0 = wall_now();
        if (decode(s, NULL) != row->frames)
            return -1;
        keep_best(&row->e2e, c0, w0);
        c0 = cpu_now(), w0 = wall_now();
        if (decode_y4m(s) != row->frames)
            return -1;
        keep_best(&row->y4m, c0, w0);
        Times t;
        if (run_child(dec, path, &t) < 0)
            return -1;
        if (t.cpu < row->child.cpu)
            row->child = t;
        Sink nd = { .nodraw = 1 };
        c0 = cpu_now(), w0 = wall_now();
        if (decode_sink(s, &nd, 0) != row->frames)
            return -1;
        keep_best(&row->nodraw, c0, w0);
    }
    ParkeDecoder *d = k.d;
    ParkePicture out;
    if (!d || !d->ready || parke_picture_alloc(&out, d->sh.frame_width, d->sh.frame_height) < 0)
        return -1;
    double t[5];
    for (int mode = 0; mode < 5; mode++)
        t[mode] = replay(d->renderer, k.rec, row->drawn, mode, &out, runs);
    row->params = t[0];
    row->copy = t[1] - t[0];
    row->warp = t[2] - t[1];
    row->head = t[3] - t[1];
    row->all = t[4];
    parke_picture_free(&out);
    parke_decoder_close(&d);
    free(k.rec);
    return 0;
}

static void print_split(const Row *rows, int n)
{
    printf("| stream | deform + project | keyframe copy | warp | head | renderer total |\n"
           "|---|---:|---:|---:|---:|---:|\n");
    for (int i = 0; i < n; i++) {
        const Row *r = &rows[i];
        double f = 1e6 / r->frames;
        printf("| %s | %.0f | %.0f | %.0f | %.0f | %.0f |\n", r->name, r->params * f, r->copy * f,
               r->warp * f, r->head * f, r->all * f);
    }
}

static void print_rows(const Row *rows, int n, int runs)
{
    printf("## Decoder speed (bench-dec)\n\n"
           "360x288, one thread; CPU time (user + sys), best of %d runs; frames/s = output frames "
           "per CPU second (wall-clock in brackets). *pictures*: packets in memory -> decoded "
           "pictures, no output; *y4m*: the same plus y4m to /dev/null; *parke-dec*: the program "
           "as a child, `-o -` to /dev/null, start-up (libraries, model) included.\n\n", runs);
    printf("| stream | frames | pictures fps | y4m fps | parke-dec fps | parke-dec CPU s |\n"
           "|---|---:|---:|---:|---:|---:|\n");
    for (int i = 0; i < n; i++) {
        const Row *r = &rows[i];
        printf("| %s | %ld | %.0f (%.0f) | %.0f (%.0f) | %.0f (%.0f) | %.3f |\n", r->name, r->frames,
               r->frames / r->e2e.cpu, r->frames / r->e2e.wall, r->frames / r->y4m.cpu,
               r->frames / r->y4m.wall, r->frames / r->child.cpu, r->frames / r->child.wall,
               r->child.cpu);
    }
    printf("\nWhere the time goes, microseconds of CPU per output frame: the drawn frames' "
           "parameters replayed on the decoder's renderer (its last keyframe), pass by pass; "
           "*parse + timeline* is the decode with the renderer drawing neither head nor warp "
           "minus the replay's deform, project and keyframe copy (both small, so their noise "
           "is small; pictures minus the whole replay was a difference of two large noisy "
           "numbers, and came out negative), *y4m output* is y4m minus pictures.\n\n"
           "| stream | parse + timeline | deform + project | keyframe copy | warp | head | "
           "renderer total | y4m output | total |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (int i = 0; i < n; i++) {
        const Row *r = &rows[i];
        double f = 1e6 / r->frames;
        printf("| %s | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f |\n", r->name,
               (r->nodraw.cpu - r->params - r->copy) * f, r->params * f, r->copy * f, r->warp * f, r->head * f,
               r->all * f, (r->y4m.cpu - r->e2e.cpu) * f, r->y4m.cpu * f);
    }
}

int main(int argc, char **argv)
{
    const char *data = PARKE_SOURCE_DIR "/../shared/data";
    int runs = 3;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--split"))
            split_only = 1;
        else
            data = argv[i];
    }
    runs = runs < 1 ? 1 : runs;
    char dir[3000], enc[3100], dec[3100], path[2][3100], cmd[12000];
    if (parke_exe_dir(dir, sizeof(dir)) < 0)
        return 1;
    snprintf(enc, sizeof(enc), "%s/parke-enc", dir);
    snprintf(dec, sizeof(dec), "%s/parke-dec", dir);
    snprintf(path[0], sizeof(path[0]), "%s/../bench-dec-talk.parke", dir);
    snprintf(path[1], sizeof(path[1]), "%s/../bench-dec-franck60.parke", dir);
    Row rows[2];
    int n = 0;
    Stream s[2] = { { 0 } };
    snprintf(cmd, sizeof(cmd), "'%s' --testface --script '%s/tests/conformance/bitrate-talk-30s.txt' "
             "-o '%s' 2>/dev/null", enc, PARKE_SOURCE_DIR, path[0]);
    if (cached(path[0], enc, cmd, &s[0]) < 0 || measure("test face, talk 30 s", path[0], dec, &s[0], runs,
                                                   &rows[n++]) < 0) {
        fprintf(stderr, "bench-dec: the test-face stream failed\n");
        return 1;
    }
    char clip[3100];
    snprintf(clip, sizeof(clip), "%s/video/fgnet_franck.webm", data);
    snprintf(cmd, sizeof(cmd), "ffmpeg -v error -t 60 -i '%s' -f yuv4mpegpipe - | '%s' - -o '%s' "
             "2>/dev/null", clip, enc, path[1]);
    if (access(clip, R_OK) != 0)
        fprintf(stderr, "bench-dec: %s missing: franck skipped\n", clip);
    else if (cached(path[1], enc, cmd, &s[1]) < 0 ||
             measure("fgnet_franck 60 s", path[1], dec, &s[1], runs, &rows[n++]) < 0) {
        fprintf(stderr, "bench-dec: the franck stream failed\n");
        return 1;
    }
    if (split_only)
        print_split(rows, n);
    else
        print_rows(rows, n, runs);
    for (int i = 0; i < 2; i++)
        free(s[i].data);
    return 0;
}
