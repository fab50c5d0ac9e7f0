/*
 * bench-face: speed, memory, accuracy and temporal stability of the face
 * analysis (cascade.h, shape_predictor.h, face_tracker.h, landmark_filter.h)
 * on ../shared/data.  Prints a Markdown table.  Times are wall clock on one
 * thread, minimum over repeats where it says so.
 *
 *   bench-face [--data DIR] [--min-cutoff HZ] [--beta B] [--d-cutoff HZ] [--floor F]
 *              [--face-floor F] [--frames N]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "face_models.h"
#include "face_tracker.h"
#include "media.h"
#include "pts.h"

#define NP PARKE_SHAPE_POINTS
#define MAX_FRAMES 5000

typedef struct Track {
    int n;                  /* frames */
    int found[MAX_FRAMES];
    float raw[MAX_FRAMES][NP][2], filt[MAX_FRAMES][NP][2];
    int detections, losses;
    double seconds;         /* tracker time, decoding excluded */
} Track;

static const char *data_dir = PARKE_SOURCE_DIR "/../shared/data";
static ParkeLandmarkFilterSettings fset;
static long max_frames = 1000;

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

static long vm_rss_kb(void)
{
    char line[256];
    long kb = -1;
    FILE *f = fopen("/proc/self/status", "r");
    while (f && fgets(line, sizeof(line), f))
        if (!strncmp(line, "VmRSS:", 6))
            kb = atol(line + 6);
    if (f)
        fclose(f);
    return kb;
}

static uint8_t *grey_of(const ParkePicture *p)
{
    uint8_t *g = malloc((size_t)p->w * p->h);
    if (g)
        parke_face_grey_from_luma(p->data[0], p->stride[0], p->w, p->h, g, p->w);
    return g;
}

static uint8_t *load_grey(const char *name, int *w, int *h)
{
    char path[1024], err[512];
    ParkePicture pic;
    snprintf(path, sizeof(path), "%s/%s", data_dir, name);
    if (parke_image_load(path, &pic, err, sizeof(err))) {
        fprintf(stderr, "bench-face: %s\n", err);
        return NULL;
    }
    uint8_t *g = grey_of(&pic);
    *w = pic.w, *h = pic.h;
    parke_picture_free(&pic);
    return g;
}

/* Run the tracker over a clip; keeps raw and filtered points of every frame. */
static int track_clip(const ParkeCascade *c, const ParkeShapePredictor *sp, const char *name,
                      const char *rate, long limit, Track *t)
{
    char path[1024], err[512];
    ParkeMediaIn *m;
    const ParkePicture *pic;
    ParkeFaceTracker *tr;
    ParkeFaceTrackerSettings s;
    ParkeFaceResult r;
    snprintf(path, sizeof(path), "%s/video/%s", data_dir, name);
    parke_face_tracker_default_settings(&s);
    s.filter_settings = fset;
    if (parke_media_open(&m, path, rate, err, sizeof(err))) {
        fprintf(stderr, "bench-face: %s\n", err);
        return -1;
    }
    const ParkeMediaInfo *info = parke_media_info(m);
    if (info->rate_num > 0 && info->rate_den > 0)
        s.filter_settings.rate = (double)info->rate_num / info->rate_den;
    if (parke_face_tracker_new(&tr, c, sp, &s)) {
        parke_media_close(&m);
        return -1;
    }
    memset(t, 0, sizeof(*t));
    uint8_t *g = NULL;
    while (t->n < limit && t->n < MAX_FRAMES && parke_media_read(m, &pic, err, sizeof(err)) == 0) {
        free(g);
        if (!(g = grey_of(pic)))
            break;
        double t0 = now();
        if (parke_face_tracker_process(tr, g, pic->w, pic->h, pic->w, &r))
            break;
        t->seconds += now() - t0;
        t->found[t->n] = r.found;
        t->detections += r.detected;
        t->losses += r.lost;
        memcpy(t->raw[t->n], r.raw, sizeof(r.raw));
        memcpy(t->filt[t->n], r.pts, sizeof(r.pts));
        t->n++;
    }
    free(g);
    parke_face_tracker_free(&tr);
    parke_media_close(&m);
    return 0;
}

static void centre(const float p[NP][2], double c[2])
{
    c[0] = c[1] = 0;
    for (int i = 0; i < NP; i++)
        c[0] += p[i][0] / NP, c[1] += p[i][1] / NP;
}

/* Face centre of the raw points averaged over frames f-2..f+2 (all tracked). */
static int smooth_centre(const Track *t, int f, double c[2])
{
    c[0] = c[1] = 0;
    for (int k = f - 2; k <= f + 2; k++) {
        double a[2];
        if (k < 0 || k >= t->n || !t->found[k])
            return 0;
        centre(t->raw[k], a);
        c[0] += a[0] / 5, c[1] += a[1] / 5;
    }
    return 1;
}

/*
 * Jitter: RMS frame-to-frame motion of the outer eye corners (36, 45) over
 * still frames: frames f for which the smoothed face centre (smooth_centre:
 * independent of the filter under test) moves less than 0.3 px per frame
 * everywhere in f-3..f+3.
 */
static void jitter(const Track *t, double *raw, double *filt, int *nstill)
{
    double sr = 0, sf = 0;
    int n = 0;
    for (int f = 1; f < t->n; f++) {
        int still = 1;
        for (int k = f - 3; k < f + 3 && still; k++) {
            double a[2], b[2];
            still = smooth_centre(t, k, a) && smooth_centre(t, k + 1, b) &&
                    hypot(a[0] - b[0], a[1] - b[1]) < 0.3;
        }
        if (!still)
            continue;
        for (int e = 0; e < 2; e++) {
            int i = e ? 45 : 36;
            sr += pow(t->raw[f][i][0] - t->raw[f - 1][i][0], 2) +
                  pow(t->raw[f][i][1] - t->raw[f - 1][i][1], 2);
            sf += pow(t->filt[f][i][0] - t->filt[f - 1][i][0], 2) +
                  pow(t->filt[f][i][1] - t->filt[f - 1][i][1], 2);
            n++;
        }
    }
    *raw = n ? sqrt(sr / n) : NAN;
    *filt = n ? sqrt(sf / n) : NAN;
    *nstill = n / 2;
}

/*
 * Lag of the filter: the shift (frames, sub-frame by a parabola through the
 * peak) that maximises the correlation of the filtered and raw frame-to-frame
 * x motion of the nose tip (30), over the longest tracked run.
 */
static double lag(const Track *t)
{
    int best0 = 0, bestn = 0;
    for (int f = 0; f < t->n;) {
        int g = f;
        while (g < t->n && t->found[g])
            g++;
        if (g - f > bestn)
            best0 = f, bestn = g - f;
        f = g + 1;
    }
    if (bestn < 30)
        return NAN;
    double cc[11];
    for (int s = -5; s <= 5; s++) {
        double sum = 0;
        for (int f = best0 + 6; f < best0 + bestn - 6; f++) {
            double vr = t->raw[f][30][0] - t->raw[f - 1][30][0];
            double vf = t->filt[f + s][30][0] - t->filt[f + s - 1][30][0];
            sum += vr * vf;
        }
        cc[s + 5] = sum;
    }
    int k = 0;
    for (int i = 1; i < 11; i++)
        if (cc[i] > cc[k])
            k = i;
    double off = 0;
    if (k > 0 && k < 10) {
        double den = cc[k - 1] - 2 * cc[k] + cc[k + 1];
        off = den < 0 ? 0.5 * (cc[k - 1] - cc[k + 1]) / den : 0;
    }
    return k - 5 + off;
}

/* RMS distance filtered - raw of the nose tip on frames where it moves > 2 px/frame. */
static double fast_offset(const Track *t, int *nfast)
{
    double s = 0;
    int n = 0;
    for (int f = 1; f < t->n; f++) {
        if (!t->found[f] || !t->found[f - 1] ||
            hypot(t->raw[f][30][0] - t->raw[f - 1][30][0], t->raw[f][30][1] - t->raw[f - 1][30][1]) <= 2)
            continue;
        s += pow(t->filt[f][30][0] - t->raw[f][30][0], 2) + pow(t->filt[f][30][1] - t->raw[f][30][1], 2);
        n++;
    }
    *nfast = n;
    return n ? sqrt(s / n) : NAN;
}

static double nme(const float p[NP][2], const float gt[NP][2])
{
    double e = 0, d = hypot(gt[36][0] - gt[45][0], gt[36][1] - gt[45][1]);
    for (int i = 0; i < NP; i++)
        e += hypot(p[i][0] - gt[i][0], p[i][1] - gt[i][1]);
    return e / NP / d;
}

static double iou(const float a[4], const float b[4])
{
    double iw = fmin(a[2], b[2]) - fmax(a[0], b[0]), ih = fmin(a[3], b[3]) - fmax(a[1], b[1]);
    if (iw <= 0 || ih <= 0)
        return 0;
    double u = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - iw * ih;
    return iw * ih / u;
}

/* The detection whose mapped box overlaps the ground truth's box best (IoU > 0.3), or -1. */
static int nearest(const ParkeRect *r, int n, const float gbox[4], int is_lbp)
{
    int best = -1;
    double bi = 0.3;
    for (int i = 0; i < n; i++) {
        float b[4];
        parke_shape_box_from_detection(&r[i], is_lbp, b);
        if (iou(b, gbox) > bi)
            bi = iou(b, gbox), best = i;
    }
    return best;
}

static void bench_nme(const ParkeCascade *lbp, const ParkeCascade *haar,
                      const ParkeShapePredictor *sp)
{
    static const char *img[] = { "takeo.ppm", "einstein.jpg", "breakingbad.jpg" };
    for (int i = 0; i < 3; i++) {
        char path[1024], err[512], name[256];
        float gt[NP][2], p[NP][2], box[4];
        int w, h;
        snprintf(name, sizeof(name), "images/%s", img[i]);
        uint8_t *g = load_grey(name, &w, &h);
        snprintf(path, sizeof(path), "%s/images/%.*s.pts", data_dir,
                 (int)(strrchr(img[i], '.') - img[i]), img[i]);
        if (!g || parke_pts_load(path, gt, err, sizeof(err))) {
            free(g);
            continue;
        }
        for (int k = 0; k < NP; k++)
            gt[k][0] -= 0.5f, gt[k][1] -= 0.5f; /* pixel-corner frame -> dlib */
        printf("| NME %s |", img[i]);
        float gbox[4];
        parke_shape_implied_box(sp, gt, gbox);
        for (int d = 0; d < 2; d++) {
            ParkeRect r[8];
            int n = 0, k;
            parke_cascade_detect(d ? haar : lbp, g, w, h, w, NULL, r, 8, &n);
            k = nearest(r, n < 8 ? n : 8, gbox, !d);
            if (k >= 0 && !parke_shape_predictor_fit_detection(sp, g, w, h, w, &r[k], !d, 1, p, box))
                printf(" %s %.4f", d ? "Haar" : "LBP", nme(p, gt));
            else
                printf(" %s: no face (%d elsewhere)", d ? "Haar" : "LBP", n);
            printf(d ? ";" : ",");
        }
        memcpy(box, gbox, sizeof(box));
        parke_shape_predictor_fit(sp, g, w, h, w, box, p);
        printf(" box from ground truth %.4f | rebox 1 |\n", nme(p, gt));
        free(g);
    }
}

static void bench_speed(const ParkeCascade *lbp, const ParkeShapePredictor *sp)
{
    int w, h, n;
    ParkeRect r;
    float p[NP][2], box[4];
    ParkeDetectSettings s;
    uint8_t *g = load_grey("images/astronaut.png", &w, &h);
    if (g) {
        parke_cascade_detect(lbp, g, w, h, w, NULL, &r, 1, &n);
        parke_shape_box_from_detection(&r, 1, box);
        double best = 1e9;
        for (int k = 0; k < 20; k++) {
            double t0 = now();
            for (int j = 0; j < 50; j++)
                parke_shape_predictor_fit(sp, g, w, h, w, box, p);
            best = fmin(best, (now() - t0) / 50);
        }
        printf("| landmarks per face (one fit) | %.3f ms | min of 20 x 50 fits |\n", best * 1e3);
        free(g);
    }
    char path[1024], err[512];
    ParkeMediaIn *m;
    const ParkePicture *pic;
    snprintf(path, sizeof(path), "%s/video/fgnet_franck.webm", data_dir);
    if (parke_media_open(&m, path, NULL, err, sizeof(err)) == 0) {
        if (parke_media_read(m, &pic, err, sizeof(err)) == 0 && (g = grey_of(pic))) {
            int sizes[3] = { 0, 60, 80 };
            for (int k = 0; k < 3; k++) {
                parke_detect_default_settings(&s);
                s.min_size = sizes[k];
                double best = 1e9;
                for (int j = 0; j < 15; j++) {
                    double t0 = now();
                    parke_cascade_detect(lbp, g, pic->w, pic->h, pic->w, &s, &r, 1, &n);
                    best = fmin(best, now() - t0);
                }
                printf("| LBP detection, %dx%d frame, min face %d | %.2f ms | min of 15, %d face%s |\n",
                       pic->w, pic->h, sizes[k], best * 1e3, n, n == 1 ? "" : "s");
            }
            free(g);
        }
        parke_media_close(&m);
    }
}

static Track track;

static void bench_clip(const ParkeCascade *c, const ParkeShapePredictor *sp, const char *name,
                       const char *rate, long limit)
{
    double jr, jf;
    int still;
    if (track_clip(c, sp, name, rate, limit, &track))
        return;
    int found = 0;
    for (int i = 0; i < track.n; i++)
        found += track.found[i];
    jitter(&track, &jr, &jf, &still);
    printf("| %s (%d frames) | %.0f frames/s | tracked %d/%d, detector runs %d, losses %d |\n", name,
           track.n, track.n / track.seconds, found, track.n, track.detections, track.losses);
    int nfast;
    double off = fast_offset(&track, &nfast);
    printf("| %s jitter (eye corners, %d still frames) | raw %.3f px, filtered %.3f px | "
           "lag %.2f frames (nose x); filtered-raw %.2f px RMS on %d fast frames |\n", name, still,
           jr, jf, lag(&track), off, nfast);
}

int main(int argc, char **argv)
{
    char err[1024];
    ParkeCascade *lbp = NULL, *haar = NULL;
    ParkeShapePredictor *sp = NULL;
    parke_landmark_filter_default_settings(&fset);
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--data"))
            data_dir = argv[i + 1];
        else if (!strcmp(argv[i], "--min-cutoff"))
            fset.min_cutoff = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--d-cutoff"))
            fset.d_cutoff = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--floor"))
            fset.own_floor = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--face-floor"))
            fset.face_floor = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--beta"))
            fset.beta = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--frames"))
            max_frames = atol(argv[i + 1]);
    }
    long rss0 = vm_rss_kb();
    double t0 = now();
    if (parke_face_landmarks_open(&sp, NULL, err, sizeof(err))) {
        fprintf(stderr, "bench-face: %s\n", err);
        return 1;
    }
    double t1 = now();
    long rss1 = vm_rss_kb();
    if (parke_face_cascade_open(&lbp, NULL, 0, err, sizeof(err)) ||
        parke_face_cascade_open(&haar, NULL, 1, err, sizeof(err))) {
        fprintf(stderr, "bench-face: %s\n", err);
        return 1;
    }
    double t2 = now();
    printf("| measure | value | notes |\n|---|---|---|\n");
    printf("| landmark model load | %.3f s | RSS +%.1f MB (VmRSS %ld -> %ld kB) |\n", t1 - t0,
           (rss1 - rss0) / 1024.0, rss0, rss1);
    printf("| LBP + Haar cascade load | %.1f ms | |\n", (t2 - t1) * 1e3);
    if (!getenv("BENCH_FACE_CLIPS_ONLY")) {
        bench_speed(lbp, sp);
        bench_nme(lbp, haar, sp);
    }
    printf("| filter settings | min_cutoff %.2f Hz, beta %.1f, d_cutoff %.1f Hz, "
           "floors %.2f (point) %.2f (face) | |\n",
           fset.min_cutoff, fset.beta, fset.d_cutoff, fset.own_floor, fset.face_floor);
    bench_clip(lbp, sp, "fgnet_franck.webm", NULL, max_frames);
    bench_clip(lbp, sp, "foreman_cif.264", "30000/1001", 300);
    static const char *grid[] = { "grid_bbaf2n.mpg", "grid_brbk7n.mpg", "grid_lbax4n.mpg",
                                  "grid_lrwp9a.mpg", "grid_pwij3p.mpg", "grid_sbwe5n.mpg" };
    for (int i = 0; i < 6; i++)
        bench_clip(lbp, sp, grid[i], NULL, 75);
    parke_cascade_free(&lbp);
    parke_cascade_free(&haar);
    parke_shape_predictor_free(&sp);
    return 0;
}
