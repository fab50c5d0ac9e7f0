/*
 * bench-rd: parke against the codecs a call would use (real-time libaom AV1,
 * libvpx VP9, x264 zerolatency) on the shared clips, through parke-rd (next
 * to this program).  Each codec runs a ladder of target rates upwards and
 * stops at the first one it reaches within 15 % (parke-rd --lowest): the
 * rows show both the lowest rate it can be held to and, for the targets it
 * misses, the floor it cannot go under.
 *
 * Clips: fgnet_franck (first 60 s), every GRID clip, akiyo, foreman (first
 * 230 frames, before it pans away from the face; raw .264 at 30000/1001),
 * webcam_talking.  Markdown on stdout; plots and rd.csv in docs/results/.
 *
 * Then the ablation (parke-rd --ablate all): parke with each part turned off
 * beside full parke at the default rate (1000 bit/s) on fgnet_franck's first
 * 60 s and two GRID clips; its table, ablation.csv and the fgnet_franck
 * ablation plot and strip (CLIP-ablation-psnr.png, -strip.png) go to the same
 * places.
 *
 * Usage: bench-rd [DATA_DIR] [--out DIR] [--rates LIST] [--codecs LIST]
 *                 [--ablation-only | --no-ablation]
 */
#include <errno.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "exe_dir.h"

extern char **environ;

typedef struct Group {
    const char *title;
    const char *clips[7];
    const char *limit_opt, *limit; /* --seconds 60, --frames 230 */
    const char *rate;
} Group;

static const Group groups[] = {
    { "fgnet_franck, first 60 s", { "video/fgnet_franck.webm" }, "--seconds", "60", NULL },
    { "GRID", { "video/grid_bbaf2n.mpg", "video/grid_brbk7n.mpg", "video/grid_lbax4n.mpg",
                "video/grid_lrwp9a.mpg", "video/grid_pwij3p.mpg", "video/grid_sbwe5n.mpg" },
      NULL, NULL, NULL },
    { "akiyo", { "video/akiyo_qcif.mp4" }, NULL, NULL, NULL },
    { "foreman, first 230 frames", { "video/foreman_cif.264" }, "--frames", "230", "30000/1001" },
    { "webcam_talking", { "video/webcam_talking.mp4" }, NULL, NULL, NULL },
};

/* The ablation's clips: one parke-rd run, --seconds 60 cuts only fgnet_franck. */
static const char *ablation_clips[] = { "video/fgnet_franck.webm", "video/grid_bbaf2n.mpg",
                                        "video/grid_sbwe5n.mpg" };
#define NABLATION (int)(sizeof(ablation_clips) / sizeof(ablation_clips[0]))

static int run(char *const argv[])
{
    pid_t pid;
    int status;
    if (posix_spawn(&pid, argv[0], NULL, NULL, argv, environ) != 0)
        return -1;
    if (waitpid(pid, &status, 0) < 0)
        return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/* Append the lines of path to out, leaving off the first `skip` lines. */
static void append(FILE *out, const char *path, int skip)
{
    char line[4096];
    FILE *f = fopen(path, "r");
    for (int n = 0; f && fgets(line, sizeof(line), f); n++)
        if (n >= skip)
            fputs(line, out);
    if (f)
        fclose(f);
}

static int copy_file(const char *from, const char *to)
{
    FILE *a = fopen(from, "rb"), *b = a ? fopen(to, "wb") : NULL;
    char buf[65536];
    size_t n;
    int ret = a && b ? 0 : -1;
    while (!ret && (n = fread(buf, 1, sizeof(buf), a)) > 0)
        if (fwrite(buf, 1, n, b) != n)
            ret = -1;
    if (a)
        fclose(a);
    if (b && fclose(b))
        ret = -1;
    return ret;
}

static void clip_base(const char *path, char *name, size_t len)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    snprintf(name, len, "%.*s", (int)strcspn(b, "."), b);
}

/* The plots of each clip from the run folder into out (as CLIP-INFIXkind.png;
 * only those of `keep` clips, the first ones, the others are removed). */
static void keep_plots(const char *const *clips, int n, int keep, const char *infix,
                       const char *tmp, const char *out)
{
    static const char *kinds[] = { "psnr", "ssim", "strip", "sheet" };
    char name[128], from[4200], to[4200];
    for (int c = 0; c < n && clips[c]; c++) {
        clip_base(clips[c], name, sizeof(name));
        for (int k = 0; k < 4; k++) {
            snprintf(from, sizeof(from), "%s/%s-%s.png", tmp, name, kinds[k]);
            snprintf(to, sizeof(to), "%s/%s-%s%s.png", out, name, infix, kinds[k]);
            if (c < keep && access(from, R_OK) == 0 && copy_file(from, to) < 0)
                fprintf(stderr, "bench-rd: cannot write %s\n", to);
            unlink(from);
        }
    }
}

static int run_group(const Group *g, const char *rd, const char *data, const char *tmp,
                     const char *rates, const char *codecs)
{
    char paths[7][4096];
    char *argv[32];
    int a = 0;
    argv[a++] = (char *)rd;
    for (int c = 0; c < 7 && g->clips[c]; c++) {
        snprintf(paths[c], sizeof(paths[c]), "%s/%s", data, g->clips[c]);
        argv[a++] = paths[c];
    }
    argv[a++] = "--lowest";
    argv[a++] = "--rates";
    argv[a++] = (char *)rates;
    argv[a++] = "--codecs";
    argv[a++] = (char *)codecs;
    if (g->limit_opt) {
        argv[a++] = (char *)g->limit_opt;
        argv[a++] = (char *)g->limit;
    }
    if (g->rate) {
        argv[a++] = "--rate";
        argv[a++] = (char *)g->rate;
    }
    argv[a++] = "-o";
    argv[a++] = (char *)tmp;
    argv[a] = NULL;
    fprintf(stderr, "bench-rd: %s\n", g->title);
    return run(argv);
}

static void print_intro(const char *rates)
{
    printf("## Rate and quality: parke against real-time AV1, VP9 and x264 (bench-rd)\n\n"
           "`parke-rd --lowest --rates %s`: each codec tries the target rates upwards and stops at\n"
           "the first it reaches within 15 %%; a missed target shows the lowest rate the codec\n"
           "reached. AV1 = libaom usage=realtime cpu-used=8, VP9 = libvpx deadline=realtime\n"
           "cpu-used=8, both CBR without look-ahead; x264 = veryfast, tune=zerolatency, VBV of\n"
           "one second; one keyframe, one thread. Bitrate = all bytes (headers and first frame\n"
           "included) over the clip's duration. Y-PSNR from the summed MSE and SSIM (All) as\n"
           "ffmpeg's psnr/ssim filters; face = the first frame's face detection box. Speeds are\n"
           "frames per CPU second; parke's include the start-up of parke-enc/parke-dec\n"
           "(model loading) and y4m input/output. Full data: [results/rd.csv](results/rd.csv).\n\n",
           rates);
}

/* The comparison: every group, its table on stdout, rd.csv and plots into out. */
static int comparison(const char *rd, const char *data, const char *tmp, const char *out,
                      const char *rates, const char *codecs)
{
    /* rd.csv replaces the committed one only when every group ran */
    char path[4200], line[4096], partial[4200];
    snprintf(partial, sizeof(partial), "%s/rd.csv.partial", out);
    snprintf(path, sizeof(path), "%s", partial);
    FILE *csv = fopen(path, "w");
    FILE *md = tmpfile();
    if (!csv || !md) {
        fprintf(stderr, "bench-rd: cannot write %s\n", path);
        if (csv)
            fclose(csv);
        if (md)
            fclose(md);
        return 1;
    }
    int failed = 0;
    for (size_t g = 0; g < sizeof(groups) / sizeof(groups[0]); g++) {
        int ret = run_group(&groups[g], rd, data, tmp, rates, codecs);
        if (ret != 0) {
            fprintf(stderr, "bench-rd: parke-rd on %s: exit %d\n", groups[g].title, ret);
            failed = 1;
        }
        snprintf(path, sizeof(path), "%s/rd.csv", tmp);
        append(csv, path, g == 0 ? 0 : 1);
        unlink(path);
        snprintf(path, sizeof(path), "%s/rd.md", tmp);
        append(md, path, g == 0 ? 0 : 2);
        unlink(path);
        keep_plots(groups[g].clips, 7, 7, "", tmp, out);
    }
    fclose(csv);
    snprintf(path, sizeof(path), "%s/rd.csv", out);
    if (failed || rename(partial, path) < 0) {
        unlink(partial);
        fprintf(stderr, "bench-rd: %s left as it was\n", path);
        failed = 1;
    }
    print_intro(rates);
    rewind(md);
    while (fgets(line, sizeof(line), md))
        fputs(line, stdout);
    fclose(md);
    printf("\n");
    for (size_t g = 0; g < sizeof(groups) / sizeof(groups[0]); g++)
        for (int c = 0; c < 7 && groups[g].clips[c]; c++) {
            char name[128];
            clip_base(groups[g].clips[c], name, sizeof(name));
            printf("%s:\n\n![%s Y-PSNR](results/%s-psnr.png) ![%s SSIM](results/%s-ssim.png)\n"
                   "![%s frames](results/%s-strip.png)\n\n"
                   "Contact sheet (source, then each codec at the lowest target):\n\n"
                   "![%s contact sheet](results/%s-sheet.png)\n\n",
                   name, name, name, name, name, name, name, name, name);
        }
    return failed;
}

static void print_ablation_intro(void)
{
    printf("## Ablations: what each part of parke is worth (bench-rd)\n\n"
           "`parke-rd --rates 1000 --codecs parke --ablate all --seconds 60` on fgnet_franck's\n"
           "first 60 s and two GRID clips (3 s each): full parke at the default rate beside parke\n"
           "with one part turned off, measured the same way (all bytes, Y-PSNR, SSIM, face-box\n"
           "Y-PSNR, encoder frames per CPU second with start-up), the difference to full parke in\n"
           "brackets. no-refine: no analysis-by-synthesis refinement (landmark fit only);\n"
           "no-filter: no temporal filter on the fitted parameters; no-interp: every frame coded,\n"
           "none interpolated by the decoder, the rate control held to the same target with its\n"
           "levels that skip nothing; no-mouth / no-brows / no-eyes / no-aus: those groups\n"
           "of action units sent as 0; no-patch: no texture patch of the open mouth (the mouth\n"
           "interior comes from the mouth-closed keyframe). On the 3 s GRID clips the setup (model,\n"
           "keyframe and patch, about 4.2 KB) is most of the bytes. Encoder speeds are CPU time but still move with the machine's load:\n"
           "variants that do the same work as parke (no-filter, the AU groups) show the noise.\n"
           "Full data: [results/ablation.csv](results/ablation.csv).\n\n");
}

/* The ablation: one parke-rd run, its table on stdout, ablation.csv and the
 * first clip's plots into out. */
static int ablation(const char *rd, const char *data, const char *tmp, const char *out)
{
    char paths[NABLATION][4096], from[4200], to[4200];
    char *argv[16 + NABLATION];
    int a = 0;
    argv[a++] = (char *)rd;
    for (int c = 0; c < NABLATION; c++) {
        snprintf(paths[c], sizeof(paths[c]), "%s/%s", data, ablation_clips[c]);
        argv[a++] = paths[c];
    }
    char *opts[] = { "--rates", "1000", "--codecs", "parke", "--ablate", "all",
                     "--seconds", "60", "--sheet-rows", "0", "-o", (char *)tmp, NULL };
    for (int i = 0; opts[i]; i++)
        argv[a++] = opts[i];
    argv[a] = NULL;
    fprintf(stderr, "bench-rd: ablation\n");
    int ret = run(argv);
    if (ret != 0)
        fprintf(stderr, "bench-rd: parke-rd --ablate: exit %d\n", ret);
    snprintf(from, sizeof(from), "%s/rd.csv", tmp);
    snprintf(to, sizeof(to), "%s/ablation.csv", out);
    if (ret != 0)
        fprintf(stderr, "bench-rd: %s left as it was\n", to);
    else if (copy_file(from, to) < 0)
        fprintf(stderr, "bench-rd: cannot write %s\n", to);
    unlink(from);
    snprintf(from, sizeof(from), "%s/rd.md", tmp);
    unlink(from);
    keep_plots(ablation_clips, NABLATION, 1, "ablation-", tmp, out);
    print_ablation_intro();
    snprintf(from, sizeof(from), "%s/ablation.md", tmp);
    append(stdout, from, 0);
    unlink(from);
    printf("\nfgnet_franck:\n\n![fgnet_franck ablation Y-PSNR](results/fgnet_franck-ablation-psnr.png)\n"
           "![fgnet_franck ablation frames](results/fgnet_franck-ablation-strip.png)\n\n");
    return ret != 0;
}

int main(int argc, char **argv)
{
    const char *data = getenv("PARKE_SHARED_DATA"), *out = PARKE_SOURCE_DIR "/docs/results";
    const char *rates = "1k,2k,4k,8k,12k,16k,24k,32k,48k,64k", *codecs = "parke,av1,vp9,x264";
    char rd[4096], tmp[] = "/tmp/bench-rd-XXXXXX";
    int do_comparison = 1, do_ablation = 1;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--out") && i + 1 < argc)
            out = argv[++i];
        else if (!strcmp(argv[i], "--rates") && i + 1 < argc)
            rates = argv[++i];
        else if (!strcmp(argv[i], "--codecs") && i + 1 < argc)
            codecs = argv[++i];
        else if (!strcmp(argv[i], "--ablation-only"))
            do_comparison = 0;
        else if (!strcmp(argv[i], "--no-ablation"))
            do_ablation = 0;
        else
            data = argv[i];
    }
    if (!data)
        data = PARKE_SOURCE_DIR "/../shared/data";
    if (parke_exe_dir(rd, sizeof(rd) - 16) < 0 || !mkdtemp(tmp)) {
        fprintf(stderr, "bench-rd: cannot find parke-rd or make a temporary folder\n");
        return 1;
    }
    strcat(rd, "/parke-rd");
    if (mkdir(out, 0755) < 0 && errno != EEXIST) {
        fprintf(stderr, "bench-rd: cannot create %s\n", out);
        return 1;
    }
    int failed = 0;
    if (do_comparison)
        failed |= comparison(rd, data, tmp, out, rates, codecs);
    if (do_ablation)
        failed |= ablation(rd, data, tmp, out);
    rmdir(tmp);
    return failed;
}
