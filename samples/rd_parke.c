/*
 * The parke codec in an experiment: parke-enc and parke-dec (next to
 * parke-rd) as subprocesses.  The clip goes to parke-enc as y4m on a pipe
 * (so --frames/--seconds cut it like every other codec's input), the
 * stream is decoded by parke-dec to a y4m file, which is measured against
 * the clip.  Encoder and decoder speed are the children's CPU time
 * (wait4), start-up (model loading) included.
 */
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "exe_dir.h"
#include "media.h"
#include "rd.h"

/* Run argv with stdout captured into a malloc'd string (stderr discarded). */
static char *capture(char *const argv[])
{
    int fd[2];
    if (pipe(fd) < 0)
        return NULL;
    pid_t pid = fork();
    if (pid == 0) {
        int null = open("/dev/null", O_WRONLY);
        dup2(fd[1], 1);
        dup2(null, 2);
        close(fd[0]);
        execv(argv[0], argv);
        _exit(127);
    }
    close(fd[1]);
    size_t len = 0, cap = 0;
    char *s = NULL;
    for (;;) {
        if (len + 4096 + 1 > cap) {
            char *t = realloc(s, cap = cap * 2 + 8192);
            if (!t)
                break;
            s = t;
        }
        ssize_t r = read(fd[0], s + len, 4096);
        if (r <= 0)
            break;
        len += (size_t)r;
    }
    close(fd[0]);
    if (pid > 0)
        waitpid(pid, NULL, 0);
    if (s)
        s[len] = 0;
    return s;
}

void rd_parke_probe(RdParke *p)
{
    char dir[4000];
    memset(p, 0, sizeof(*p));
    if (parke_exe_dir(dir, sizeof(dir)) < 0) {
        snprintf(p->why, sizeof(p->why), "cannot find the program folder");
        return;
    }
    snprintf(p->enc, sizeof(p->enc), "%s/parke-enc", dir);
    snprintf(p->dec, sizeof(p->dec), "%s/parke-dec", dir);
    if (access(p->enc, X_OK) || access(p->dec, X_OK)) {
        snprintf(p->why, sizeof(p->why), "not available in this build (no parke-enc/parke-dec next to parke-rd)");
        return;
    }
    char *argv[] = { p->enc, "--help", NULL };
    p->enc_help = capture(argv);
    if (!p->enc_help || !strstr(p->enc_help, "video mode")) {
        snprintf(p->why, sizeof(p->why), "not available in this build (parke-enc has no video mode)");
        return;
    }
    p->available = 1;
    p->has_bitrate = rd_parke_accepts(p, "bitrate");
    p->has_horizon = rd_parke_accepts(p, "setup-horizon");
}

void rd_parke_free(RdParke *p)
{
    free(p->enc_help);
    p->enc_help = NULL;
}

int rd_parke_accepts(const RdParke *p, const char *option)
{
    char key[64];
    snprintf(key, sizeof(key), "--%s", option);
    const char *s = p->enc_help;
    size_t n = strlen(key);
    while (s && (s = strstr(s, key))) {
        char c = s[n];
        if (!(c == '-' || (c >= 'a' && c <= 'z')))
            return 1;
        s += n;
    }
    return 0;
}

const char *rd_parke_manual(const char *const *args)
{
    static const char *manual[] = { "--group", "--code-every", "--absolute-interval",
                                    "--resync-interval" };
    for (int i = 0; args && args[i]; i++)
        for (size_t k = 0; k < sizeof(manual) / sizeof(manual[0]); k++) {
            size_t n = strlen(manual[k]);
            if (!strncmp(args[i], manual[k], n) && (!args[i][n] || args[i][n] == '='))
                return manual[k];
        }
    return NULL;
}

static int write_all(int fd, const uint8_t *b, size_t n)
{
    while (n) {
        ssize_t w = write(fd, b, n);
        if (w <= 0)
            return -1;
        b += w;
        n -= (size_t)w;
    }
    return 0;
}

static int write_y4m_frame(int fd, const ParkePicture *pic)
{
    if (write_all(fd, (const uint8_t *)"FRAME\n", 6) < 0)
        return -1;
    for (int p = 0; p < 3; p++) {
        int w = p ? (pic->w + 1) / 2 : pic->w, h = p ? (pic->h + 1) / 2 : pic->h;
        for (int y = 0; y < h; y++)
            if (write_all(fd, pic->data[p] + y * pic->stride[p], (size_t)w) < 0)
                return -1;
    }
    return 0;
}

/* Feed the clip (cut to max_frames) as y4m into fd; returns frames or < 0.
 * The pipe holds less than a frame, so what is fed is what parke-enc has
 * taken: the progress bar shows the encoding. */
static int64_t feed_clip(int fd, const RdClip *clip, const RdMeasure *meas, char *err,
                         size_t errlen)
{
    char label[128];
    snprintf(label, sizeof(label), "%s: coding", meas->label ? meas->label : "parke");
    ParkeMediaIn *m;
    const ParkePicture *pic;
    int64_t n = 0;
    int ret = parke_media_open(&m, clip->path, clip->rate, err, errlen);
    if (ret < 0)
        return ret;
    char head[128];
    int len = snprintf(head, sizeof(head), "YUV4MPEG2 W%d H%d F%d:%d Ip A1:1 C420jpeg\n",
                       clip->w, clip->h, clip->rate_num, clip->rate_den);
    ret = write_all(fd, (const uint8_t *)head, (size_t)len) < 0 ? PARKE_ERR(EPIPE) : 0;
    while (ret >= 0 && (!clip->max_frames || n < clip->max_frames)) {
        if ((ret = parke_media_read(m, &pic, err, errlen)) < 0)
            break;
        if (write_y4m_frame(fd, pic) < 0) {
            snprintf(err, errlen, "parke-enc stopped reading its input");
            ret = PARKE_ERR(EPIPE);
            break;
        }
        if ((++n & 15) == 0)
            rd_progress(label, n, meas->total, meas->quiet);
    }
    parke_media_close(&m);
    return ret == PARKE_ERR_EOF || ret >= 0 ? n : ret;
}

/* Wait for pid; CPU seconds of the child into *cpu; 0 when it exited 0. */
static int wait_child(pid_t pid, double *cpu)
{
    int status;
    struct rusage ru;
    if (wait4(pid, &status, 0, &ru) < 0)
        return -1;
    *cpu = (double)ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 +
           (double)ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
    return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : -1;
}

/* in_fd becomes the child's stdin; close_fd (our end of its pipe) is closed
 * in the child, or its stdin would never see the end. */
static pid_t spawn(char *const argv[], int in_fd, int close_fd, const char *log)
{
    pid_t pid = fork();
    if (pid == 0) {
        if (close_fd >= 0)
            close(close_fd);
        int lf = open(log, O_WRONLY | O_CREAT | O_APPEND, 0644);
        if (in_fd >= 0)
            dup2(in_fd, 0);
        if (lf >= 0) {
            dup2(lf, 1);
            dup2(lf, 2);
        }
        execv(argv[0], argv);
        _exit(127);
    }
    return pid;
}

/* parke-enc - -o OUT [--bitrate R [--setup-horizon S]] [extra...], the clip on
 * its stdin (R 0: its own rate).  On a pipe parke-enc does not know the
 * clip's duration, which its rate control repays the setup over: S says it. */
static int encode(const RdParke *p, const RdClip *clip, int64_t bitrate, const char *const *extra,
                  const char *out, const char *log, const RdMeasure *m, int64_t *frames,
                  double *cpu, char *err, size_t errlen)
{
    char rate[32], horizon[32], *argv[48];
    int a = 0, fd[2];
    snprintf(rate, sizeof(rate), "%lld", (long long)bitrate);
    argv[a++] = (char *)p->enc;
    argv[a++] = "-";
    argv[a++] = "-o";
    argv[a++] = (char *)out;
    if (bitrate > 0) {
        argv[a++] = "--bitrate";
        argv[a++] = rate;
        if (p->has_horizon && clip->frames > 0) {
            int64_t s = (clip->frames * clip->rate_den + clip->rate_num - 1) / clip->rate_num;
            snprintf(horizon, sizeof(horizon), "%lld", (long long)(s > 0 ? s : 1));
            argv[a++] = "--setup-horizon";
            argv[a++] = horizon;
        }
    }
    for (int i = 0; extra && extra[i] && a < 46; i++)
        argv[a++] = (char *)extra[i];
    argv[a] = NULL;
    if (pipe(fd) < 0)
        return PARKE_ERR(errno);
    pid_t pid = spawn(argv, fd[0], fd[1], log);
    close(fd[0]);
    if (pid < 0) {
        close(fd[1]);
        return PARKE_ERR(errno);
    }
    *frames = feed_clip(fd[1], clip, m, err, errlen);
    close(fd[1]);
    if (wait_child(pid, cpu) < 0) {
        snprintf(err, errlen, "parke-enc failed (see %s)", log);
        return PARKE_ERR_DATA;
    }
    return *frames < 0 ? (int)*frames : 0;
}

/* Measure the decoded y4m against the clip, frame by frame. */
static int measure(const RdClip *clip, const char *y4m, int64_t frames, RdMeasure *m, char *err,
                   size_t errlen)
{
    ParkeMediaIn *src = NULL, *dec = NULL;
    const ParkePicture *s, *d = NULL;
    ParkePicture held = { 0 };
    int ret = parke_media_open(&src, clip->path, clip->rate, err, errlen);
    if (ret >= 0)
        ret = parke_media_open(&dec, y4m, NULL, err, errlen);
    for (int64_t i = 0; ret >= 0 && i < frames; i++) {
        if ((ret = parke_media_read(src, &s, err, errlen)) < 0)
            break;
        /* a stream shorter than the clip: the receiver keeps showing its last picture */
        if (parke_media_read(dec, &d, err, errlen) >= 0) {
            if (!held.data[0] && parke_picture_alloc(&held, d->w, d->h) < 0) {
                ret = PARKE_ERR(ENOMEM);
                break;
            }
            if (d->w != held.w || d->h != held.h) {
                snprintf(err, errlen, "parke-dec output changes size");
                ret = PARKE_ERR_DATA;
                break;
            }
            parke_picture_copy(&held, d);
        }
        if ((ret = rd_measure_frame(m, i, s, held.data[0] ? &held : NULL)) < 0)
            snprintf(err, errlen, "parke-dec output does not match the clip (size or frames)");
    }
    parke_picture_free(&held);
    parke_media_close(&src);
    parke_media_close(&dec);
    return ret == PARKE_ERR_EOF ? 0 : ret;
}

int rd_parke_run(const RdParke *p, const RdClip *clip, int64_t bitrate, const char *const *extra,
                 const char *tmp_dir, RdMeasure *m, RdRow *row, char *err, size_t errlen)
{
    char stream[4200], y4m[4200], log[4200];
    int64_t frames = 0;
    double enc_cpu = 0, dec_cpu = 0;
    struct stat st;
    snprintf(stream, sizeof(stream), "%s/parke.parke", tmp_dir);
    snprintf(y4m, sizeof(y4m), "%s/parke.y4m", tmp_dir);
    snprintf(log, sizeof(log), "%s/parke.log", tmp_dir);
    signal(SIGPIPE, SIG_IGN);
    unlink(log);
    int ret = encode(p, clip, bitrate, extra, stream, log, m, &frames, &enc_cpu, err, errlen);
    if (ret >= 0 && (stat(stream, &st) < 0 || frames <= 0)) {
        snprintf(err, errlen, "parke-enc wrote no stream");
        ret = PARKE_ERR_DATA;
    }
    if (ret >= 0) {
        char *argv[] = { (char *)p->dec, stream, "-o", y4m, NULL };
        pid_t pid = spawn(argv, -1, -1, log);
        if (pid < 0 || wait_child(pid, &dec_cpu) < 0) {
            snprintf(err, errlen, "parke-dec failed (see %s)", log);
            ret = PARKE_ERR_DATA;
        }
    }
    if (ret >= 0 && (ret = measure(clip, y4m, frames, m, err, errlen)) >= 0) {
        row->bytes = (uint64_t)st.st_size;
        row->actual = (double)row->bytes * 8.0 * clip->rate_num / ((double)frames * clip->rate_den);
        row->enc_fps = enc_cpu > 0 ? (double)frames / enc_cpu : 0;
        row->dec_fps = dec_cpu > 0 ? (double)frames / dec_cpu : 0;
    }
    unlink(stream);
    unlink(y4m);
    if (ret >= 0) /* kept only when it explains a failure */
        unlink(log);
    return ret;
}
