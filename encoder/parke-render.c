/*
 * parke-render: novel views of the person in one photograph.
 *
 *   parke-render PHOTO --landmarks FILE.pts [--yaw DEG] [--pitch DEG] [--roll DEG]
 *                [--au AU26=0.8 ...] -o OUT.png
 *   parke-render PHOTO --landmarks FILE.pts --script FILE -o OUT.y4m | -
 *   parke-render PHOTO --landmarks FILE.pts --sheet -o SHEET.png
 *
 * The photograph's landmarks fit parke's generic head (pose, shape units,
 * action units); the specific model is built by the spring frame; every frame
 * is drawn by the bit-exact renderer that the decoder uses.
 */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "media.h"
#include "photo_fit.h"
#include "picture_io.h"
#include "project.h"
#include "pts.h"
#include "render.h"
#include "script.h"
#include "testface.h"

#define MAX_ASSIGN 64

typedef struct Options {
    const char *photo, *landmarks, *script, *out, *model_path;
    const char *save_photo, *save_landmarks;
    int testface, verbose;
    const char *assign[MAX_ASSIGN];
    int nassign;
    int rate_num, rate_den;
    int sheet;
    int interp;
} Options;

typedef struct Job {
    const ParkeModel *generic;
    ParkeModel *loaded;
    ParkePicture photo;
    ParkePhotoFit pf;
    ParkeRenderer *renderer;
} Job;

static void usage(FILE *f)
{
    fprintf(f,
        "usage: parke-render PHOTO --landmarks FILE.pts [options] -o OUT\n"
        "Draws the person of PHOTO (PNG, JPEG, PPM, ...) turned, nodding, smiling, talking.\n"
        "  --landmarks FILE  the photo's 68 iBUG landmarks (.pts, 1-based pixels)\n"
        "  --yaw/--pitch/--roll DEG  head direction (absolute; default: the photo's)\n"
        "  --au NAME=V       an action unit intensity, e.g. --au AU26=0.8 (repeatable)\n"
        "  --script FILE     one frame per line (docs/script-format.md); OUT is .y4m or -\n"
        "  --rate N[/D]      frame rate of the y4m output (default 25)\n"
        "  --sheet           OUT.png: the photo and 9 views (yaw 0, -15, 15, -30, 30;\n"
        "                    jaw open; smile; eyes closed; nod) in a 5x2 grid\n"
        "  --interp spring|delaunay  how minor vertices follow the landmarks (default spring)\n"
        "  --model FILE      a head model file instead of the built-in one\n"
        "  --testface        instead of PHOTO and --landmarks: a 360x288 face that parke\n"
        "                    draws itself from the head model\n"
        "  --save-photo F.png, --save-landmarks F.pts  write the input photo and landmarks\n"
        "                    (with --testface: the generated ones)\n"
        "  -v, --verbose     print the fitted pose and fit error\n"
        "  -o OUT            .png (one frame), .y4m, or - (y4m on stdout)\n");
}

static int parse_args(int argc, char **argv, Options *o)
{
    static const struct option longopts[] = {
        { "landmarks", 1, 0, 'l' }, { "yaw", 1, 0, 'Y' }, { "pitch", 1, 0, 'P' },
        { "roll", 1, 0, 'R' }, { "au", 1, 0, 'a' }, { "script", 1, 0, 's' },
        { "rate", 1, 0, 'r' }, { "sheet", 0, 0, 'S' }, { "interp", 1, 0, 'i' },
        { "model", 1, 0, 'm' }, { "help", 0, 0, 'h' }, { "testface", 0, 0, 'T' }, { "verbose", 0, 0, 'v' },
        { "save-photo", 1, 0, 'W' }, { "save-landmarks", 1, 0, 'L' }, { 0, 0, 0, 0 }
    };
    static char angles[3][48];
    memset(o, 0, sizeof(*o));
    o->rate_num = 25;
    o->rate_den = 1;
    int c;
    while ((c = getopt_long(argc, argv, "o:hv", longopts, NULL)) != -1) {
        switch (c) {
        case 'l': o->landmarks = optarg; break;
        case 's': o->script = optarg; break;
        case 'o': o->out = optarg; break;
        case 'm': o->model_path = optarg; break;
        case 'S': o->sheet = 1; break;
        case 'T': o->testface = 1; break;
        case 'v': o->verbose = 1; break;
        case 'W': o->save_photo = optarg; break;
        case 'L': o->save_landmarks = optarg; break;
        case 'h': usage(stdout); exit(0);
        case 'i':
            if (!strcmp(optarg, "spring")) o->interp = PARKE_FIT_INTERP_SPRING;
            else if (!strcmp(optarg, "delaunay")) o->interp = PARKE_FIT_INTERP_DELAUNAY;
            else { fprintf(stderr, "parke-render: --interp: expected spring or delaunay\n"); return -1; }
            break;
        case 'r':
            if (sscanf(optarg, "%d/%d", &o->rate_num, &o->rate_den) < 1 || o->rate_num < 1 ||
                o->rate_num > 1000 || o->rate_den < 1 || o->rate_den > 1001) {
                fprintf(stderr, "parke-render: --rate: expected N or N/D, got '%s'\n", optarg);
                return -1;
            }
            break;
        case 'Y': case 'P': case 'R': case 'a': {
            if (o->nassign == MAX_ASSIGN) {
                fprintf(stderr, "parke-render: too many --au/--yaw options\n");
                return -1;
            }
            const char *v = optarg;
            if (c != 'a') {
                char *buf = angles[c == 'Y' ? 0 : c == 'P' ? 1 : 2];
                snprintf(buf, 48, "%s=%.30s", c == 'Y' ? "yaw" : c == 'P' ? "pitch" : "roll", optarg);
                v = buf;
            }
            o->assign[o->nassign++] = v;
            break;
        }
        default: usage(stderr); return -1;
        }
    }
    if (o->testface ? optind != argc : optind + 1 != argc || !o->landmarks) {
        fprintf(stderr, "parke-render: need one PHOTO and --landmarks FILE, or --testface (--help)\n");
        return -1;
    }
    if (!o->out && !o->save_photo) {
        fprintf(stderr, "parke-render: need -o OUT (--help)\n");
        return -1;
    }
    o->photo = o->testface ? "testface" : argv[optind];
    if (o->script && o->sheet) {
        fprintf(stderr, "parke-render: --script and --sheet exclude each other\n");
        return -1;
    }
    return 0;
}

static int write_png(const char *path, const ParkePicture *pic)
{
    char err[512];
    int ret = parke_png_write_picture(path, pic, err, sizeof(err));
    if (ret < 0)
        fprintf(stderr, "parke-render: %s\n", err);
    return ret;
}

static int prepare(const Options *o, Job *job)
{
    char err[512];
    float lm[68][2];
    int ret;
    job->generic = parke_model_builtin();
    if (o->model_path) {
        if ((ret = parke_model_load(o->model_path, &job->loaded, err, sizeof(err))) < 0) {
            fprintf(stderr, "parke-render: %s\n", err);
            return ret;
        }
        job->generic = job->loaded;
    }
    if (!job->generic) {
        fprintf(stderr, "parke-render: the built-in head model does not load\n");
        return PARKE_ERR_DATA;
    }
    if (o->testface) {
        if ((ret = parke_testface_draw(job->generic, 360, 288, NULL, &job->photo, lm)) < 0) {
            fprintf(stderr, "parke-render: cannot draw the test face: %s\n", parke_strerror(ret));
            return ret;
        }
    } else if ((ret = parke_pts_load(o->landmarks, lm, err, sizeof(err))) < 0 ||
               (ret = parke_image_load(o->photo, &job->photo, err, sizeof(err))) < 0) {
        fprintf(stderr, "parke-render: %s\n", err);
        return ret;
    }
    if ((o->save_photo && write_png(o->save_photo, &job->photo) < 0) ||
        (o->save_landmarks && parke_pts_write(o->save_landmarks, lm, err, sizeof(err)) < 0)) {
        fprintf(stderr, "parke-render: cannot save the inputs\n");
        return PARKE_ERR(EIO);
    }
    if (job->photo.w > 4096 || job->photo.h > 4096) {
        fprintf(stderr, "parke-render: %s: %dx%d is larger than the renderer's 4096x4096\n",
                o->photo, job->photo.w, job->photo.h);
        return PARKE_ERR_LIMIT;
    }
    if ((ret = parke_photo_fit(job->generic, job->photo.w, job->photo.h, lm, o->interp, 0,
                               &job->pf, err, sizeof(err))) < 0) {
        fprintf(stderr, "parke-render: %s: %s\n", o->landmarks ? o->landmarks : o->photo, err);
        return ret;
    }
    const ParkeFitResult *fit = &job->pf.fit;
    if (o->verbose)
        fprintf(stderr, "parke-render: fit: yaw %.1f pitch %.1f roll %.1f deg, error %.3f of the eye distance\n",
            fit->pose.yaw * 180 / M_PI, fit->pose.pitch * 180 / M_PI,
            fit->pose.roll * 180 / M_PI, fit->mean_norm);
    ParkeRenderSettings rs;
    parke_render_default_settings(&rs);
    if ((ret = parke_renderer_create(&rs, &job->renderer)) < 0 ||
        (ret = parke_renderer_set_keyframe(job->renderer, job->pf.specific, &job->photo, &job->pf.pose,
                                           job->pf.au, job->pf.nau, 0)) < 0) {
        fprintf(stderr, "parke-render: cannot set up the renderer: %s\n", parke_strerror(ret));
        return ret;
    }
    return 0;
}

static int draw(Job *job, const ParkeScriptFrame *f, ParkePicture *out)
{
    ParkePose p;
    int32_t au[PARKE_MAX_UNITS];
    parke_photo_fit_params(&job->pf, f, &p, au);
    return parke_renderer_draw(job->renderer, &p, au, job->pf.nau, out);
}

static int is_y4m(const char *path)
{
    size_t n = strlen(path);
    return !strcmp(path, "-") || (n > 4 && !strcmp(path + n - 4, ".y4m"));
}

static int run_frames(Job *job, const ParkeScript *s, const Options *o)
{
    char err[512];
    ParkeY4mWriter *y;
    ParkePicture pic;
    int ret = parke_picture_alloc(&pic, job->photo.w, job->photo.h);
    if (ret < 0)
        return ret;
    if ((ret = parke_y4m_open(&y, o->out, pic.w, pic.h, o->rate_num, o->rate_den, err, sizeof(err))) < 0) {
        fprintf(stderr, "parke-render: %s\n", err);
        parke_picture_free(&pic);
        return ret;
    }
    for (size_t i = 0; i < s->nframes && ret == 0; i++)
        if ((ret = draw(job, &s->frames[i], &pic)) == 0)
            ret = parke_y4m_write(y, &pic);
    int cret = parke_y4m_close(&y, ret == 0);
    if (ret == 0)
        ret = cret;
    if (ret < 0)
        fprintf(stderr, "parke-render: %s: %s\n", o->out, parke_strerror(ret));
    else if (strcmp(o->out, "-"))
        fprintf(stderr, "parke-render: wrote %zu frames to %s\n", s->nframes, o->out);
    parke_picture_free(&pic);
    return ret;
}

/* The face's square crop (centre of the landmarks, 2.4x their extent). */
static void face_crop(const Job *job, int *x0, int *y0, int *side)
{
    const ParkePosef *p = &job->pf.fit.pose;
    double half = 0.5 * 1.6 * 150 * p->scale;   /* the head is about 150 mm wide */
    int s = (int)fmin(2 * half, fmin(job->photo.w, job->photo.h));
    s &= ~1;
    *side = s;
    *x0 = (int)fmax(0, fmin(job->photo.w - s, p->tx - s / 2));
    *y0 = (int)fmax(0, fmin(job->photo.h - s, p->ty - s / 2));
    *x0 &= ~1;
    *y0 &= ~1;
}

static int run_sheet(Job *job, const Options *o)
{
    static const char *views[9][4] = {
        { "yaw=0" }, { "yaw=-15" }, { "yaw=15" }, { "yaw=-30" }, { "yaw=30" },
        { "yaw=0", "AU26=1", "AU25=1" }, { "yaw=0", "AU12L=1", "AU12R=1" },
        { "yaw=0", "AU45L=1", "AU45R=1" }, { "yaw=0", "pitch=12" },
    };
    int x0, y0, s, ret;
    face_crop(job, &x0, &y0, &s);
    int W = 5 * s, H = 2 * s;
    uint8_t *sheet = calloc((size_t)W * H, 3), *rgb = malloc((size_t)job->photo.w * job->photo.h * 3);
    ParkePicture pic;
    if (!sheet || !rgb || (ret = parke_picture_alloc(&pic, job->photo.w, job->photo.h)) < 0) {
        free(sheet);
        free(rgb);
        return PARKE_ERR(ENOMEM);
    }
    for (int cell = 0; cell < 10; cell++) {
        const ParkePicture *src = &job->photo;
        if (cell > 0) {
            ParkeScriptFrame f;
            parke_photo_fit_start(&job->pf, &f);
            f.pitch = 0;
            f.roll = 0;
            char err[256];
            for (int k = 0; k < 4 && views[cell - 1][k]; k++)
                if (parke_script_assign(&f, job->pf.specific, views[cell - 1][k], err, sizeof(err)) < 0) {
                    fprintf(stderr, "parke-render: sheet view %d: %s\n", cell, err);
                }
            if ((ret = draw(job, &f, &pic)) < 0)
                break;
            src = &pic;
        }
        parke_picture_to_rgb24(src, rgb, (ptrdiff_t)src->w * 3);
        int cx = (cell % 5) * s, cy = (cell / 5) * s;
        for (int y = 0; y < s; y++)
            memcpy(sheet + ((size_t)(cy + y) * W + cx) * 3, rgb + ((size_t)(y0 + y) * src->w + x0) * 3,
                   (size_t)s * 3);
    }
    char err[512];
    if (ret == 0 && (ret = parke_png_write(o->out, sheet, W, H, (ptrdiff_t)W * 3, 3, err, sizeof(err))) < 0)
        fprintf(stderr, "parke-render: %s\n", err);
    if (ret == 0)
        fprintf(stderr, "parke-render: wrote %s: photo, yaw 0, -15, 15, -30, 30 / jaw open, smile, "
                        "eyes closed, nod\n", o->out);
    free(sheet);
    free(rgb);
    parke_picture_free(&pic);
    return ret;
}

static int run(const Options *o, Job *job)
{
    char err[512];
    ParkeScriptFrame f;
    parke_photo_fit_start(&job->pf, &f);
    if (o->sheet)
        return run_sheet(job, o);
    ParkeScript s = { 0 };
    int ret;
    if (o->script) {
        if ((ret = parke_script_load(o->script, job->pf.specific, &f, &s, err, sizeof(err))) < 0) {
            fprintf(stderr, "parke-render: %s\n", err);
            return ret;
        }
    } else {
        for (int i = 0; i < o->nassign; i++)
            if ((ret = parke_script_assign(&f, job->pf.specific, o->assign[i], err, sizeof(err))) < 0) {
                fprintf(stderr, "parke-render: %s\n", err);
                return ret;
            }
        s.frames = &f;
        s.nframes = 1;
    }
    if (is_y4m(o->out)) {
        ret = run_frames(job, &s, o);
    } else if (s.nframes != 1) {
        fprintf(stderr, "parke-render: %s: a script needs a .y4m output or -\n", o->out);
        ret = PARKE_ERR(EINVAL);
    } else {
        ParkePicture pic;
        if ((ret = parke_picture_alloc(&pic, job->photo.w, job->photo.h)) == 0 &&
            (ret = draw(job, &f, &pic)) == 0 && (ret = write_png(o->out, &pic)) == 0)
            fprintf(stderr, "parke-render: wrote %s\n", o->out);
        parke_picture_free(&pic);
    }
    if (o->script)
        parke_script_free(&s);
    return ret;
}

int main(int argc, char **argv)
{
    Options o;
    if (parse_args(argc, argv, &o) < 0)
        return 2;
    Job job = { 0 };
    int ret = prepare(&o, &job);
    if (ret == 0 && o.out)
        ret = run(&o, &job);
    parke_renderer_free(&job.renderer);
    parke_photo_fit_free(&job.pf);
    parke_model_free(&job.loaded);
    parke_picture_free(&job.photo);
    return ret < 0 ? 1 : 0;
}
