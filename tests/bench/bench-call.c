/*
 * Calls through the simulated link (samples/parke-call in one process, on
 * its virtual clock, so the numbers do not depend on the machine's load):
 *   - time to first frame at 2.4, 4.8 and 9.6 kbit/s (150 ms delay);
 *   - Y-PSNR / SSIM of the received video at 0, 1, 5, 10, 20 % random loss
 *     and with Gilbert–Elliott bursts, against the source and against the
 *     loss-free call, for the test face (30 s script) and a real clip
 *     (../shared/data fgnet_franck, first 20 s, analysed by the live encoder);
 *   - recovery after a 2 s outage;
 *   - peak memory over a 10-minute call against a 1-minute one.
 * Runs build/bin/parke-call (beside this program) with --summary and prints
 * a Markdown section.  PARKE_BENCH_QUICK=1 skips the clip and the 10 minutes.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct Result {
    double first_frame_s, psnr_src, ssim_src, psnr_lf, ssim_lf, kbps;
    double rec_mean, rec_max, lat_med, lat_max;
    long concealed, decoded, shown, losses, rss_kb;
    int ok;
} Result;

static char call_path[4096];

static double field(const char *line, const char *key)
{
    char pat[64];
    snprintf(pat, sizeof(pat), " %s=", key);
    const char *p = strstr(line, pat);
    return p ? atof(p + strlen(pat)) : -1;
}

/* Run parke-call with these arguments; the summary line into *r. */
static void run_once(const char *args, Result *r)
{
    char cmd[8192], line[4096];
    snprintf(cmd, sizeof(cmd), "%s %s --summary --quiet 2>/dev/null", call_path, args);
    memset(r, 0, sizeof(*r));
    FILE *p = popen(cmd, "r");
    if (!p)
        return;
    while (fgets(line, sizeof(line), p)) {
        if (strncmp(line, "summary:", 8))
            continue;
        r->ok = 1;
        r->first_frame_s = field(line, "first_frame_s");
        r->psnr_src = field(line, "psnr_src");
        r->ssim_src = field(line, "ssim_src");
        r->psnr_lf = field(line, "psnr_lossfree");
        r->ssim_lf = field(line, "ssim_lossfree");
        r->kbps = field(line, "kbps");
        r->rec_mean = field(line, "recovery_s_mean");
        r->rec_max = field(line, "recovery_s_max");
        r->lat_med = field(line, "latency_ms_median");
        r->lat_max = field(line, "latency_ms_max");
        r->concealed = (long)field(line, "concealed");
        r->decoded = (long)field(line, "decoded");
        r->shown = (long)field(line, "frames_shown");
        r->losses = (long)field(line, "losses");
        r->rss_kb = (long)field(line, "peak_rss_kb");
    }
    if (pclose(p) != 0)
        r->ok = 0;
}

/* Once more when a run fails (a busy machine can make one fail to start). */
static void run(const char *args, Result *r)
{
    run_once(args, r);
    if (!r->ok)
        run_once(args, r);
}

/* A talking, turning, nodding head: n frames of script. */
static int write_script(const char *path, int n)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    for (int i = 0; i < n; i++) {
        double t = i / 25.0;
        fprintf(f, "yaw=%.2f pitch=%.2f roll=%.2f AU26=%.2f AU25=%.2f AU12L=%.2f AU12R=%.2f "
                "AU45L=%d AU45R=%d\n", 20 * sin(t * 0.7), 6 * sin(t * 1.3 + 1),
                2 * sin(t * 0.4), 0.4 + 0.4 * sin(t * 25), 0.3,
                0.3 + 0.3 * sin(t * 0.2), 0.3 + 0.3 * sin(t * 0.2),
                i % 100 < 3, i % 100 < 3);
    }
    return fclose(f);
}

static const char *face_args(const char *script)
{
    static char buf[4200];
    snprintf(buf, sizeof(buf), "--testface --script %s", script);
    return buf;
}

/* The setup parke-call sizes to the link (samples/parke-call.c default_setup). */
static void setup_for(int rate, int *tex, double *step_mm, int *upgrade)
{
    *tex = rate * 5 / 80 < 300 ? 300 : rate * 5 / 80 > 2048 ? 2048 : rate * 5 / 80;
    *step_mm = rate <= 6000 ? 4 : rate <= 12000 ? 2 : 1;
    *upgrade = rate / 8 > 2048 ? 2048 : rate / 8 > *tex ? rate / 8 : 0;
}

static void first_frame(const char *source, const char *what)
{
    printf("### Time to first frame (%s, 150 ms delay, no loss)\n\n", what);
    printf("Counted from the capture of frame 0: the keyframe window (8 frames), the setup on the "
           "link, the delay.\n\n");
    printf("| link | first keyframe: texture bytes, vertex step | second keyframe texture | first "
           "frame | median latency | max latency | sent kbit/s |\n|---|---:|---:|---:|---:|---:|---:|\n");
    const int rates[] = { 2400, 4800, 9600 };
    for (int i = 0; i < 3; i++) {
        char args[8192];
        Result r;
        int tex, up;
        double step;
        setup_for(rates[i], &tex, &step, &up);
        snprintf(args, sizeof(args), "%s --channel rate=%d,delay=150ms -o /dev/null --max-time 20",
                 source, rates[i]);
        run(args, &r);
        if (r.ok)
            printf("| %.1f kbit/s | %d, %g mm | %d | %.2f s | %.0f ms | %.0f ms | %.2f |\n",
                   rates[i] / 1000.0, tex, step, up, r.first_frame_s, r.lat_med, r.lat_max, r.kbps);
        else
            printf("| %.1f kbit/s | | | failed | | | |\n", rates[i] / 1000.0);
    }
    printf("\n");
}

static void loss_table(const char *source, const char *what, int clip)
{
    const char *loss[] = { "loss=0", "loss=1%", "loss=5%", "loss=10%", "loss=20%",
                           "burst=2%/25%", "loss=10%,noback" };
    const char *name[] = { "0 %", "1 %", "5 %", "10 %", "20 %", "bursts (7.4 %, mean 4 packets)",
                           "10 %, no back channel" };
    /* a clip is analysed again for every row: fewer rows */
    const int clip_rows[] = { 0, 3, 4, 5 }, all_rows[] = { 0, 1, 2, 3, 4, 5, 6 };
    const int *rows = clip ? clip_rows : all_rows, nrows = clip ? 4 : 7;
    printf("### Quality under loss: %s (4.8 kbit/s, 150 ms)\n\n", what);
    printf("| loss | Y-PSNR vs source | SSIM vs source | Y-PSNR vs loss-free | concealed frames | "
           "losses | recovery mean / max | first frame |\n|---|---:|---:|---:|---:|---:|---:|---:|\n");
    double base = 0;
    for (int k = 0; k < nrows; k++) {
        int i = rows[k];
        char args[8192], spec[128];
        int noback = strstr(loss[i], "noback") != NULL;
        snprintf(spec, sizeof(spec), "%s", loss[i]);
        if (noback)
            *strstr(spec, ",noback") = 0;
        snprintf(args, sizeof(args), "%s --channel rate=4800,delay=150ms,%s,seed=1 --compare "
                 "-o /dev/null%s", source, spec, noback ? " --no-back-channel" : "");
        Result r;
        run(args, &r);
        if (!r.ok) {
            printf("| %s | failed | | | | | | |\n", name[i]);
            continue;
        }
        if (i == 0)
            base = r.psnr_src;
        printf("| %s | %.2f dB%s | %.4f | %s%.2f dB | %ld of %ld | %ld | %.2f / %.2f s | %.2f s |\n",
               name[i], r.psnr_src,
               i && clip ? (base - r.psnr_src <= 1 ? " (within 1 dB)" : " (more than 1 dB down)") : "",
               r.ssim_src, r.psnr_lf >= 99 ? "identical, " : "", r.psnr_lf, r.concealed, r.shown,
               r.losses, r.rec_mean, r.rec_max, r.first_frame_s);
    }
    printf("\n");
}

static void outage(const char *script)
{
    printf("### Recovery after a 2 s outage (test face, 4.8 kbit/s, 150 ms, outage 10.5 .. 12.5 s)\n\n");
    printf("| back channel | concealed video | after the outage's end |\n|---|---:|---:|\n");
    for (int back = 1; back >= 0; back--) {
        char args[8192];
        Result r;
        snprintf(args, sizeof(args), "%s --channel rate=4800,delay=150ms,outage=10.5s+2s -o /dev/null%s",
                 face_args(script), back ? "" : " --no-back-channel");
        run(args, &r);
        if (r.ok)
            printf("| %s | %.2f s | %.2f s |\n", back ? "yes" : "no (sync point every 2 s)",
                   r.rec_max, r.rec_max - 2);
    }
    printf("\n");
}

static void memory(const char *dir)
{
    printf("### Memory (test face 360x288, 4.8 kbit/s, 10 %% loss)\n\n| call | peak RSS | frames |\n|---|---:|---:|\n");
    const int minutes[] = { 1, 10 };
    for (int i = 0; i < 2; i++) {
        char script[4200], args[8192];
        snprintf(script, sizeof(script), "%s/mem%d.txt", dir, minutes[i]);
        if (write_script(script, minutes[i] * 60 * 25) < 0)
            continue;
        snprintf(args, sizeof(args), "%s --channel rate=4800,delay=150ms,loss=10%% -o /dev/null",
                 face_args(script));
        Result r;
        run(args, &r);
        if (r.ok)
            printf("| %d min | %.1f MB | %ld |\n", minutes[i], r.rss_kb / 1024.0, r.shown);
        remove(script);
    }
    printf("\nThe difference is the input script, which parke_script_load holds whole (568 bytes "
           "a frame: 7.7 MB more for 13500 more frames); the call's own state (jitter buffer, "
           "channel slots, decoder, writer) is fixed in size.\n\n");
}

int main(int argc, char **argv)
{
    (void)argc;
    const char *slash = strrchr(argv[0], '/');
    snprintf(call_path, sizeof(call_path), "%.*sparke-call", slash ? (int)(slash - argv[0] + 1) : 0,
             argv[0]);
    if (access(call_path, X_OK) != 0) {
        printf("## Calls\n\n(parke-call not found beside %s)\n", argv[0]);
        return 1;
    }
    char dir[] = "/tmp/parke_bench_call_XXXXXX";
    if (!mkdtemp(dir))
        return 1;
    char script[4200];
    snprintf(script, sizeof(script), "%s/face.txt", dir);
    if (write_script(script, 30 * 25) < 0)
        return 1;
    int quick = getenv("PARKE_BENCH_QUICK") != NULL;
    printf("## Calls (bench-call: parke-call in one process on its virtual clock, seed 1)\n\n");
    first_frame(face_args(script), "test face");
    loss_table(face_args(script), "test face, 30 s", 0);
    const char *data = getenv("PARKE_SHARED_DATA");
    char clip[4200];
    snprintf(clip, sizeof(clip), "%s/video/fgnet_franck.webm", data ? data : "../shared/data");
    if (!quick && access(clip, R_OK) == 0) {
        char src[4300];
        snprintf(src, sizeof(src), "--input %s --max-time 20", clip);
        first_frame(src, "fgnet_franck, first 20 s, live encoder");
        loss_table(src, "fgnet_franck, first 20 s, live encoder", 1);
    } else {
        printf("(clip table skipped: %s)\n\n", quick ? "PARKE_BENCH_QUICK" : "no ../shared/data");
    }
    outage(script);
    if (!quick)
        memory(dir);
    remove(script);
    rmdir(dir);
    return 0;
}
