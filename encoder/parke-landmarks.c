/*
 * parke-landmarks: detect faces and fit 68 landmarks in images and videos.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <png.h>

#include "face_models.h"
#include "face_tracker.h"
#include "media.h"
#include "pts.h"

static const char usage[] =
    "usage: parke-landmarks [options] INPUT...\n"
    "Detect the face (OpenCV cascade, Debian opencv-data) and fit 68 landmarks\n"
    "(dlib ERT model, Debian libdlib-data) in images (PNG, JPEG, PPM, PGM) and\n"
    "videos (anything libavformat opens; '-' reads y4m from stdin).\n"
    "With several faces the largest is used and the count is reported.\n"
    "\n"
    "  --json              one JSON object per image/frame on stdout:\n"
    "                      {\"input\", \"frame\", \"width\", \"height\", \"face_count\",\n"
    "                       \"detected\", [with --track: \"lost\", \"drift\", \"follow\"],\n"
    "                       \"faces\": [{\"box\": [x,y,w,h],\n"
    "                       \"fit_box\": [l,t,r,b], \"points\": [[x,y] x 68]}]}\n"
    "                      points: pixels, (0,0) = centre of the top-left pixel\n"
    "                      (dlib); fit_box: the dlib-style inclusive box of the fit;\n"
    "                      box: the cascade detection (on tracked frames without a\n"
    "                      detection: the cascade-style box equivalent to fit_box)\n"
    "  --pts               write iBUG .pts files (1-based coordinates): next to the\n"
    "                      overlay (OUT.png -> OUT.pts) or else as INPUT.pts; for\n"
    "                      videos with the frame number (INPUT.000012.pts)\n"
    "  --overlay OUT.png   write a PNG with the boxes and points drawn; for videos\n"
    "                      OUT may hold a %%d (frame counter over all inputs),\n"
    "                      otherwise only the first frame is drawn\n"
    "  --box L,T,R,B       skip detection: fit once from this dlib-style box\n"
    "  --haar              Haar cascade instead of LBP\n"
    "  --cascade PATH      cascade XML (default " PARKE_CASCADE_LBP_PATH ")\n"
    "  --landmark-model PATH  dlib model (default " PARKE_SHAPE_PREDICTOR_PATH ")\n"
    "  --min-face N        smallest face to detect, in pixels (default: any)\n"
    "  --track             video: detect once, then follow the landmarks\n"
    "  --filter            video: temporal landmark filter (implies --track)\n"
    "  --rate R            frame rate for raw streams (e.g. 30000/1001)\n"
    "  --frames N          at most N frames per input\n"
    "  -h, --help          this text\n"
    "Exit status: 0 ok, 1 error, 2 an input had no face in any frame.\n";

typedef struct Opts {
    int json, pts, haar, track, filter, have_box, min_face;
    int ninputs;
    char **inputs;          /* the non-option arguments, in order (points into argv) */
    long max_frames;
    float box[4];
    const char *overlay, *cascade, *model, *rate;
} Opts;

typedef struct Ctx {
    Opts o;
    ParkeCascade *cascade;
    ParkeShapePredictor *sp;
    ParkeFaceTracker *tracker;
    ParkeDetectSettings detect;
    int is_lbp;
    uint8_t *grey;
    size_t grey_size;
    long overlay_count;
    int overlay_done;
} Ctx;

typedef struct Frame {
    const char *input;
    long index;
    int multi;  /* the input has more than one frame */
    int w, h;
    ParkeFaceResult r;
} Frame;

static void die(const char *msg)
{
    fprintf(stderr, "parke-landmarks: %s\n", msg);
    exit(1);
}

static int parse_box(const char *s, float box[4])
{
    char *end;
    for (int i = 0; i < 4; i++) {
        box[i] = strtof(s, &end);
        if (end == s || (i < 3 && *end != ',') || (i == 3 && *end))
            return -1;
        s = end + 1;
    }
    return box[2] > box[0] && box[3] > box[1] ? 0 : -1;
}

static long parse_long(const char *s, long lo, long hi, const char *what)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || end == s || *end || v < lo || v > hi) {
        fprintf(stderr, "parke-landmarks: bad %s '%s'\n", what, s);
        exit(1);
    }
    return v;
}

static void value_option(Opts *o, const char *a, const char *v)
{
    if (!strcmp(a, "--overlay")) {
        o->overlay = v;
    } else if (!strcmp(a, "--box")) {
        if (parse_box(v, o->box))
            die("--box wants L,T,R,B with R > L and B > T");
        o->have_box = 1;
    } else if (!strcmp(a, "--cascade")) {
        o->cascade = v;
    } else if (!strcmp(a, "--landmark-model")) {
        o->model = v;
    } else if (!strcmp(a, "--min-face")) {
        o->min_face = (int)parse_long(v, 0, 16384, "--min-face");
    } else if (!strcmp(a, "--rate")) {
        o->rate = v;
    } else {
        o->max_frames = parse_long(v, 1, 1L << 30, "--frames");
    }
}

/* Options may come before, between and after the inputs; "--" ends them. */
static void parse_args(int argc, char **argv, Opts *o)
{
    int i, dashdash = 0;
    memset(o, 0, sizeof(*o));
    o->inputs = argv; /* compacted in place: argv[0..ninputs) */
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        int takes = 1;
        if (dashdash || a[0] != '-' || !a[1]) {
            o->inputs[o->ninputs++] = argv[i];
            continue;
        } else if (!strcmp(a, "--")) {
            dashdash = 1;
            continue;
        } else if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            fputs(usage, stdout);
            exit(0);
        } else if (!strcmp(a, "--json")) {
            o->json = 1, takes = 0;
        } else if (!strcmp(a, "--pts")) {
            o->pts = 1, takes = 0;
        } else if (!strcmp(a, "--haar")) {
            o->haar = 1, takes = 0;
        } else if (!strcmp(a, "--track")) {
            o->track = 1, takes = 0;
        } else if (!strcmp(a, "--filter")) {
            o->filter = o->track = 1, takes = 0;
        } else if (!strcmp(a, "--overlay") || !strcmp(a, "--box") || !strcmp(a, "--cascade") ||
                   !strcmp(a, "--landmark-model") || !strcmp(a, "--min-face") ||
                   !strcmp(a, "--rate") || !strcmp(a, "--frames")) {
            if (!v) {
                fprintf(stderr, "parke-landmarks: %s needs a value (see --help)\n", a);
                exit(1);
            }
            value_option(o, a, v);
        } else {
            fprintf(stderr, "parke-landmarks: unknown option %s (see --help)\n", a);
            exit(1);
        }
        i += takes;
    }
    if (!o->ninputs)
        die("no INPUT (see --help)");
}

/* ---- outputs ---------------------------------------------------------- */

static void json_string(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\')
            printf("\\%c", ch);
        else if (ch < 0x20)
            printf("\\u%04x", ch);
        else
            putchar(ch);
    }
    putchar('"');
}

/* The cascade-style box that the a.6 map would turn into fit_box. */
static ParkeRect cascade_box(const float fb[4], int is_lbp)
{
    float size = fb[2] - fb[0], k = is_lbp ? 1.31f : 0.92f;
    float w = size / k, dx = is_lbp ? -0.16f : 0.02f, dy = is_lbp ? -0.17f : 0.10f;
    return (ParkeRect){ (int)lrintf(fb[0] - dx * w), (int)lrintf(fb[1] - dy * w), (int)lrintf(w),
                        (int)lrintf(w) };
}

static void print_frame(const Ctx *c, const Frame *f)
{
    const ParkeFaceResult *r = &f->r;
    ParkeRect b = r->detected || c->o.have_box ? r->det : cascade_box(r->fit_box, c->is_lbp);
    if (!c->o.json) {
        printf("%s frame %ld: %d face%s", f->input, f->index, r->faces, r->faces == 1 ? "" : "s");
        if (r->found)
            printf(", box %d,%d,%d,%d fit_box %.1f,%.1f,%.1f,%.1f", b.x, b.y, b.w, b.h,
                   r->fit_box[0], r->fit_box[1], r->fit_box[2], r->fit_box[3]);
        putchar('\n');
        return;
    }
    printf("{\"input\": ");
    json_string(f->input);
    printf(", \"frame\": %ld, \"width\": %d, \"height\": %d, \"face_count\": %d, "
           "\"detected\": %s, ", f->index, f->w, f->h, r->faces, r->detected ? "true" : "false");
    if (c->tracker)
        printf("\"lost\": %s, \"drift\": %.4f, \"follow\": %.4f, ", r->lost ? "true" : "false",
               r->drift, r->follow);
    printf("\"faces\": [");
    if (r->found) {
        printf("{\"box\": [%d, %d, %d, %d], \"fit_box\": [%.3f, %.3f, %.3f, %.3f], \"points\": [",
               b.x, b.y, b.w, b.h, r->fit_box[0], r->fit_box[1], r->fit_box[2], r->fit_box[3]);
        for (int i = 0; i < PARKE_SHAPE_POINTS; i++)
            printf("%s[%.3f, %.3f]", i ? ", " : "", r->pts[i][0], r->pts[i][1]);
        printf("]}");
    }
    printf("]}\n");
}

/* OUT.png -> OUT.pts, or INPUT -> INPUT.pts; frame number for videos. */
static int pts_name(const Ctx *c, const Frame *f, char *name, size_t n)
{
    char base[4096];
    if (c->o.overlay) {
        snprintf(base, sizeof(base), c->o.overlay, c->overlay_count);
        char *dot = strrchr(base, '.'), *slash = strrchr(base, '/');
        if (dot && (!slash || dot > slash))
            *dot = 0;
    } else {
        snprintf(base, sizeof(base), "%s", !strcmp(f->input, "-") ? "stdin" : f->input);
    }
    int len = f->multi && !(c->o.overlay && strchr(c->o.overlay, '%'))
                  ? snprintf(name, n, "%s.%06ld.pts", base, f->index)
                  : snprintf(name, n, "%s.pts", base);
    return len < 0 || (size_t)len >= n ? -1 : 0;
}

static int write_pts(const Ctx *c, const Frame *f)
{
    char name[4200], err[512];
    float p[PARKE_SHAPE_POINTS][2];
    if (pts_name(c, f, name, sizeof(name)))
        return PARKE_ERR(ENAMETOOLONG);
    /* parke_pts_write takes pixel-corner coordinates (centre of pixel 0 = 0.5) */
    for (int i = 0; i < PARKE_SHAPE_POINTS; i++)
        p[i][0] = f->r.pts[i][0] + 0.5f, p[i][1] = f->r.pts[i][1] + 0.5f;
    int ret = parke_pts_write(name, (const float(*)[2])p, err, sizeof(err));
    if (ret)
        fprintf(stderr, "parke-landmarks: %s\n", err);
    return ret;
}

static void put(uint8_t *rgb, int w, int h, int x, int y, const uint8_t col[3])
{
    if (x >= 0 && y >= 0 && x < w && y < h)
        memcpy(rgb + ((size_t)y * w + x) * 3, col, 3);
}

static void draw_box(uint8_t *rgb, int w, int h, const float b[4], const uint8_t col[3])
{
    int l = (int)lrintf(b[0]), t = (int)lrintf(b[1]), r = (int)lrintf(b[2]), d = (int)lrintf(b[3]);
    for (int x = l; x <= r && r - l < 65536; x++)
        put(rgb, w, h, x, t, col), put(rgb, w, h, x, d, col);
    for (int y = t; y <= d && d - t < 65536; y++)
        put(rgb, w, h, l, y, col), put(rgb, w, h, r, y, col);
}

static int write_overlay(Ctx *c, const Frame *f)
{
    static const uint8_t green[3] = { 0, 230, 0 }, blue[3] = { 40, 120, 255 }, red[3] = { 255, 0, 0 };
    char name[4096];
    if (!strchr(c->o.overlay, '%') && c->overlay_done)
        return 0;
    snprintf(name, sizeof(name), c->o.overlay, c->overlay_count);
    uint8_t *rgb = malloc((size_t)f->w * f->h * 3);
    if (!rgb)
        return PARKE_ERR(ENOMEM);
    for (size_t i = 0; i < (size_t)f->w * f->h; i++)
        rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = c->grey[i];
    if (f->r.found) {
        const ParkeRect *d = &f->r.det;
        float db[4] = { (float)d->x, (float)d->y, (float)(d->x + d->w - 1), (float)(d->y + d->h - 1) };
        if (f->r.detected)
            draw_box(rgb, f->w, f->h, db, blue);
        draw_box(rgb, f->w, f->h, f->r.fit_box, green);
        int rad = (int)((f->r.fit_box[2] - f->r.fit_box[0]) / 80);
        for (int i = 0; i < PARKE_SHAPE_POINTS; i++)
            for (int dy = -rad; dy <= rad; dy++)
                for (int dx = -rad; dx <= rad; dx++)
                    put(rgb, f->w, f->h, (int)lrintf(f->r.pts[i][0]) + dx,
                        (int)lrintf(f->r.pts[i][1]) + dy, red);
    }
    png_image img;
    memset(&img, 0, sizeof(img));
    img.version = PNG_IMAGE_VERSION;
    img.width = (png_uint_32)f->w;
    img.height = (png_uint_32)f->h;
    img.format = PNG_FORMAT_RGB;
    int ok = png_image_write_to_file(&img, name, 0, rgb, f->w * 3, NULL);
    free(rgb);
    if (!ok) {
        fprintf(stderr, "parke-landmarks: %s: %s\n", name, img.message);
        return PARKE_ERR(EIO);
    }
    c->overlay_done = 1;
    return 0;
}

/* ---- processing ------------------------------------------------------- */

static int analyse(Ctx *c, Frame *f)
{
    ParkeFaceResult *r = &f->r;
    memset(r, 0, sizeof(*r));
    if (c->o.have_box) {
        memcpy(r->fit_box, c->o.box, sizeof(r->fit_box));
        int ret = parke_shape_predictor_fit(c->sp, c->grey, f->w, f->h, f->w, r->fit_box, r->raw);
        if (ret)
            return ret;
        r->det = cascade_box(r->fit_box, c->is_lbp);
        r->found = r->faces = 1;
        memcpy(r->pts, r->raw, sizeof(r->pts));
        return 0;
    }
    if (c->tracker)
        return parke_face_tracker_process(c->tracker, c->grey, f->w, f->h, f->w, r);
    ParkeRect faces[1];
    int ret = parke_cascade_detect(c->cascade, c->grey, f->w, f->h, f->w, &c->detect, faces, 1,
                                   &r->faces);
    r->detected = 1;
    if (ret || r->faces == 0)
        return ret;
    r->det = faces[0];
    ret = parke_shape_predictor_fit_detection(c->sp, c->grey, f->w, f->h, f->w, &faces[0],
                                              c->is_lbp, 1, r->raw, r->fit_box);
    memcpy(r->pts, r->raw, sizeof(r->pts));
    r->found = !ret;
    return ret;
}

static int grey_frame(Ctx *c, const ParkePicture *pic)
{
    size_t need = (size_t)pic->w * pic->h;
    if (need > c->grey_size) {
        uint8_t *g = realloc(c->grey, need);
        if (!g)
            return PARKE_ERR(ENOMEM);
        c->grey = g;
        c->grey_size = need;
    }
    parke_face_grey_from_luma(pic->data[0], pic->stride[0], pic->w, pic->h, c->grey, pic->w);
    return 0;
}

static int output(Ctx *c, Frame *f)
{
    int ret = 0;
    print_frame(c, f);
    if (c->o.pts && f->r.found)
        ret = write_pts(c, f);
    if (!ret && c->o.overlay)
        ret = write_overlay(c, f);
    c->overlay_count++;
    return ret;
}

/* A fresh tracker per input, its filter at the input's frame rate. */
static int new_tracker(Ctx *c, const ParkeMediaInfo *info)
{
    ParkeFaceTrackerSettings s;
    parke_face_tracker_free(&c->tracker);
    if (!c->o.track || c->o.have_box)
        return 0;
    parke_face_tracker_default_settings(&s);
    s.detect = c->detect;
    s.filter = c->o.filter;
    if (info && info->rate_num > 0 && info->rate_den > 0)
        s.filter_settings.rate = (double)info->rate_num / info->rate_den;
    return parke_face_tracker_new(&c->tracker, c->cascade, c->sp, &s);
}

/* Frames are converted to grey one ahead, so that we know whether there are more. */
static int process_input(Ctx *c, const char *input, int *any_face)
{
    char err[1024];
    ParkeMediaIn *m = NULL;
    const ParkePicture *pic = NULL;
    Frame f = { .input = input };
    int ret = parke_media_open(&m, input, c->o.rate, err, sizeof(err));
    if (!ret && (ret = parke_media_read(m, &pic, err, sizeof(err))) == PARKE_ERR_EOF)
        snprintf(err, sizeof(err), "%s: no picture in the file", input);
    if (!ret && (ret = new_tracker(c, parke_media_info(m))))
        snprintf(err, sizeof(err), "%s: cannot set up the tracker: %s", input, parke_strerror(ret));
    for (; !ret; f.index++) {
        if ((ret = grey_frame(c, pic)) < 0)
            break;
        f.w = pic->w, f.h = pic->h;
        int more = c->o.max_frames && f.index + 1 >= c->o.max_frames
                       ? PARKE_ERR_EOF : parke_media_read(m, &pic, err, sizeof(err));
        f.multi |= more == 0 || f.index > 0;
        if ((ret = analyse(c, &f)) < 0) {
            snprintf(err, sizeof(err), "%s frame %ld: %s", input, f.index, parke_strerror(ret));
            break;
        }
        *any_face |= f.r.found;
        if (!f.multi && f.r.faces > 1 && !c->o.have_box)
            fprintf(stderr, "parke-landmarks: %s: %d faces, using the largest\n", input, f.r.faces);
        if ((ret = output(c, &f)) < 0) {
            snprintf(err, sizeof(err), "%s: cannot write the outputs", input);
            break;
        }
        ret = more;
    }
    if (m)
        parke_media_close(&m);
    if (ret == PARKE_ERR_EOF && f.index > 0)
        return 0;
    fprintf(stderr, "parke-landmarks: %s\n", err);
    return ret;
}

static void setup(Ctx *c)
{
    char err[1024];
    int ww, wh;
    if (!c->o.have_box &&
        parke_face_cascade_open(&c->cascade, c->o.cascade, c->o.haar, err, sizeof(err))) {
        fprintf(stderr, "parke-landmarks: %s%s\n", err, c->o.cascade ? "" : " or pass --cascade PATH");
        exit(1);
    }
    if (parke_face_landmarks_open(&c->sp, c->o.model, err, sizeof(err))) {
        fprintf(stderr, "parke-landmarks: %s%s\n", err, c->o.model ? "" : " or pass --landmark-model PATH");
        exit(1);
    }
    parke_detect_default_settings(&c->detect);
    c->detect.min_size = c->o.min_face;
    if (c->cascade)
        parke_cascade_window(c->cascade, &ww, &wh, &c->is_lbp);
    else
        c->is_lbp = !c->o.haar;
}

int main(int argc, char **argv)
{
    Ctx c;
    memset(&c, 0, sizeof(c));
    parse_args(argc, argv, &c.o);
    setup(&c);
    int status = 0;
    for (int i = 0; i < c.o.ninputs && status != 1; i++) {
        int any = 0;
        fflush(stdout);
        if (process_input(&c, c.o.inputs[i], &any) < 0)
            status = 1;
        else if (!any) {
            fflush(stdout);
            fprintf(stderr, "parke-landmarks: %s: no face found\n", c.o.inputs[i]);
            status = 2;
        }
    }
    fflush(stdout);
    parke_face_tracker_free(&c.tracker);
    parke_cascade_free(&c.cascade);
    parke_shape_predictor_free(&c.sp);
    free(c.grey);
    return status;
}
