/*
 * Plots of parke-rd with cairo: rate-quality curves (log rate axis, every
 * codec of a clip on one chart, legend), a strip of decoded frames and a
 * contact sheet of several (the face region of each, scaled to one tile size,
 * so that they stay small).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rd.h"

#ifdef PARKE_HAVE_CAIRO
#include <cairo.h>
#ifdef PARKE_HAVE_FONTCONFIG
#include <fontconfig/fontconfig.h>
#endif

#include "render.h"

enum { W = 800, H = 440, ML = 70, MR = 220, MT = 40, MB = 56 };

/* Twelve colours that stay apart; parke's variants (parke-...) get squares. */
static const double palette[][3] = {
    { 0.85, 0.10, 0.10 }, { 0.10, 0.35, 0.80 }, { 0.10, 0.60, 0.20 }, { 0.90, 0.55, 0.00 },
    { 0.50, 0.20, 0.70 }, { 0.20, 0.65, 0.70 }, { 0.45, 0.45, 0.45 }, { 0.75, 0.40, 0.60 },
    { 0.55, 0.35, 0.15 }, { 0.65, 0.65, 0.10 }, { 0.00, 0.20, 0.40 }, { 0.95, 0.40, 0.85 },
};
#define NCOLOURS (int)(sizeof(palette) / sizeof(palette[0]))

static void marker(cairo_t *cr, double x, double y, int square, int filled)
{
    if (square)
        cairo_rectangle(cr, x - 4, y - 4, 8, 8);
    else
        cairo_arc(cr, x, y, 4, 0, 2 * M_PI);
    if (filled)
        cairo_fill(cr);
    else
        cairo_stroke(cr);
}

typedef struct Axes {
    double x0, x1, y0, y1; /* x in log10(kbit/s) */
} Axes;

static double px(const Axes *a, double kbps)
{
    return ML + (log10(kbps) - a->x0) / (a->x1 - a->x0) * (W - ML - MR);
}

static double py(const Axes *a, double v)
{
    return H - MB - (v - a->y0) / (a->y1 - a->y0) * (H - MT - MB);
}

static double metric(const RdRow *r, int ssim)
{
    return ssim ? r->ssim : r->psnr_y;
}

static int find_range(const RdRow *rows, size_t n, const char *clip, int ssim, Axes *a)
{
    double lo = 1e30, hi = -1e30, vlo = 1e30, vhi = -1e30;
    for (size_t i = 0; i < n; i++) {
        if (!rows[i].ok || strcmp(rows[i].clip, clip) || rows[i].actual <= 0)
            continue;
        double k = rows[i].actual / 1000, v = metric(&rows[i], ssim);
        lo = fmin(lo, k), hi = fmax(hi, k), vlo = fmin(vlo, v), vhi = fmax(vhi, v);
    }
    if (lo > hi)
        return -1;
    a->x0 = floor(log10(lo) * 4) / 4 - 0.05;
    a->x1 = ceil(log10(hi) * 4) / 4 + 0.05;
    double step = ssim ? 0.02 : 1.0;
    a->y0 = floor(vlo / step) * step - step;
    a->y1 = ceil(vhi / step) * step + step;
    if (ssim && a->y1 > 1.0)
        a->y1 = 1.0;
    return 0;
}

static void text(cairo_t *cr, double x, double y, const char *s, double align)
{
    cairo_text_extents_t e;
    cairo_text_extents(cr, s, &e);
    cairo_move_to(cr, x - e.width * align, y);
    cairo_show_text(cr, s);
}

/* Ticks at 1, 2, 5 x 10^k kbit/s on x; every step on y. */
static void draw_axes(cairo_t *cr, const Axes *a, int ssim, const char *title)
{
    char s[32];
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, ML, MT, W - ML - MR, H - MT - MB);
    cairo_stroke(cr);
    cairo_set_font_size(cr, 12);
    /* every 1..9 x 10^k gets a tick; labels at 1, 2, 5 unless the range is narrow */
    int narrow = a->x1 - a->x0 < 1.2;
    for (int e = -1; e <= 6; e++)
        for (int m = 1; m <= 9; m++) {
            double k = m * pow(10, e);
            if (log10(k) < a->x0 || log10(k) > a->x1)
                continue;
            double x = px(a, k);
            int label = narrow || m == 1 || m == 2 || m == 5;
            cairo_move_to(cr, x, H - MB);
            cairo_line_to(cr, x, H - MB + (label ? 6 : 3));
            cairo_stroke(cr);
            if (!label)
                continue;
            snprintf(s, sizeof(s), "%g", k);
            text(cr, x, H - MB + 18, s, 0.5);
        }
    double step = ssim ? 0.02 : 1.0;
    if ((a->y1 - a->y0) / step > 12)
        step *= ssim ? 2.5 : 2;
    for (double v = ceil(a->y0 / step) * step; v <= a->y1 + 1e-9; v += step) {
        double y = py(a, v);
        cairo_move_to(cr, ML - 5, y);
        cairo_line_to(cr, ML, y);
        cairo_stroke(cr);
        snprintf(s, sizeof(s), ssim ? "%.2f" : "%.0f", v);
        text(cr, ML - 8, y + 4, s, 1.0);
    }
    text(cr, ML + (W - ML - MR) / 2.0, H - 14, "bitrate (kbit/s, all bytes, log scale)", 0.5);
    cairo_save(cr);
    cairo_move_to(cr, 18, MT + (H - MT - MB) / 2.0);
    cairo_rotate(cr, -M_PI / 2);
    text(cr, 0, 0, ssim ? "SSIM (Y, U, V)" : "Y-PSNR (dB)", 0.5);
    cairo_restore(cr);
    cairo_set_font_size(cr, 14);
    text(cr, ML + (W - ML - MR) / 2.0, 24, title, 0.5);
}

/* One codec's points, by rate, joined; unreached targets drawn hollow. */
static void draw_codec(cairo_t *cr, const Axes *a, const RdRow *rows, size_t n, const char *clip,
                       const char *codec, int ssim, int colour, int legend_row)
{
    const double *c = palette[colour % NCOLOURS];
    int first = 1, square = !strncmp(codec, "parke-", 6);
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_set_line_width(cr, 2);
    for (double last = 0;;) {
        const RdRow *best = NULL;
        for (size_t i = 0; i < n; i++)
            if (rows[i].ok && !strcmp(rows[i].clip, clip) && !strcmp(rows[i].codec, codec) &&
                rows[i].actual > last && (!best || rows[i].actual < best->actual))
                best = &rows[i];
        if (!best)
            break;
        last = best->actual;
        double x = px(a, best->actual / 1000), y = py(a, metric(best, ssim));
        if (first)
            cairo_move_to(cr, x, y);
        else
            cairo_line_to(cr, x, y);
        cairo_stroke(cr);
        marker(cr, x, y, square, best->reached);
        cairo_move_to(cr, x, y);
        first = 0;
    }
    double ly = MT + 16 + 20 * legend_row;
    cairo_move_to(cr, W - MR + 12, ly - 4);
    cairo_line_to(cr, W - MR + 36, ly - 4);
    cairo_stroke(cr);
    marker(cr, W - MR + 24, ly - 4, square, 1);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_font_size(cr, 12);
    text(cr, W - MR + 42, ly, codec, 0);
}

static int write_png(cairo_surface_t *s, cairo_t *cr, const char *path, char *err, size_t errlen)
{
    cairo_status_t st = cairo_surface_write_to_png(s, path);
    cairo_destroy(cr);
    cairo_surface_destroy(s);
    if (st != CAIRO_STATUS_SUCCESS) {
        snprintf(err, errlen, "%s: %s", path, cairo_status_to_string(st));
        return PARKE_ERR(EIO);
    }
    return 0;
}

static cairo_t *white_page(cairo_surface_t *s)
{
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    return cr;
}

int rd_plot_curves(const char *path, const char *title, const RdRow *rows, size_t n,
                   const char *clip, int ssim, char *err, size_t errlen)
{
    Axes a;
    if (find_range(rows, n, clip, ssim, &a) < 0) {
        snprintf(err, errlen, "%s: no results to plot", clip);
        return PARKE_ERR(EINVAL);
    }
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    cairo_t *cr = white_page(s);
    draw_axes(cr, &a, ssim, title);
    const char *seen[RD_MAX_CODECS * 4];
    int ns = 0;
    for (size_t i = 0; i < n && ns < (int)(sizeof(seen) / sizeof(seen[0])); i++) {
        int dup = !rows[i].ok || strcmp(rows[i].clip, clip);
        for (int j = 0; j < ns && !dup; j++)
            dup = !strcmp(seen[j], rows[i].codec);
        if (!dup)
            seen[ns++] = rows[i].codec;
    }
    /* the first codec (parke) last, on top of variants that land next to it */
    for (int j = ns - 1; j >= 0; j--)
        draw_codec(cr, &a, rows, n, clip, seen[j], ssim, j, j);
    cairo_set_font_size(cr, 10);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    text(cr, W - MR + 12, MT + 30 + 20 * ns, "hollow: target", 0);
    text(cr, W - MR + 12, MT + 43 + 20 * ns, "not reached", 0);
    return write_png(s, cr, path, err, errlen);
}

/* The picture as a cairo image (RGB24). */
static cairo_surface_t *picture_surface(const ParkePicture *pic)
{
    cairo_surface_t *img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, pic->w, pic->h);
    uint8_t *rgb = malloc((size_t)pic->w * (size_t)pic->h * 3);
    if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS || !rgb) {
        free(rgb);
        cairo_surface_destroy(img);
        return NULL;
    }
    parke_picture_to_rgb24(pic, rgb, (ptrdiff_t)pic->w * 3);
    cairo_surface_flush(img);
    uint8_t *d = cairo_image_surface_get_data(img);
    int ds = cairo_image_surface_get_stride(img);
    for (int y = 0; y < pic->h; y++)
        for (int x = 0; x < pic->w; x++) {
            const uint8_t *p = rgb + ((size_t)y * pic->w + x) * 3;
            uint32_t v = (uint32_t)p[0] << 16 | (uint32_t)p[1] << 8 | p[2];
            memcpy(d + (size_t)y * ds + (size_t)x * 4, &v, 4);
        }
    cairo_surface_mark_dirty(img);
    free(rgb);
    return img;
}

/* The crop of pic, scaled to a tile x tile square at (x, y). */
static void draw_tile(cairo_t *cr, const ParkePicture *pic, ParkeRect crop, int x, int y, int tile)
{
    cairo_surface_t *img = picture_surface(pic);
    if (!img)
        return;
    cairo_save(cr);
    cairo_rectangle(cr, x, y, tile, tile);
    cairo_clip(cr);
    cairo_translate(cr, x, y);
    cairo_scale(cr, (double)tile / crop.w, (double)tile / crop.h);
    cairo_set_source_surface(cr, img, -crop.x, -crop.y);
    cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_GOOD);
    cairo_paint(cr);
    cairo_restore(cr);
    cairo_surface_destroy(img);
}

/* Up to three lines of label in the w x h box at (x, y), cut at its edge so
 * that long names do not overlap. */
static void draw_label(cairo_t *cr, const char *l, int x, int y, int w, int h)
{
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_font_size(cr, 10);
    cairo_save(cr);
    cairo_rectangle(cr, x, y, w, h);
    cairo_clip(cr);
    for (int line = 0; line < 3 && *l; line++) {
        size_t len = strcspn(l, "\n");
        char line_text[96];
        snprintf(line_text, sizeof(line_text), "%.*s", (int)len, l);
        text(cr, x, y + 12 + 12 * line, line_text, 0);
        l += len + (l[len] == '\n');
    }
    cairo_restore(cr);
}

enum { TILE = 120, LH = 46, GAP = 4 };

int rd_plot_strip(const char *path, const ParkePicture *pics, const char *const *labels, int n,
                  ParkeRect crop, char *err, size_t errlen)
{
    if (n <= 0 || !pics[0].data[0] || crop.w <= 0 || crop.h <= 0) {
        snprintf(err, errlen, "no frames for the strip");
        return PARKE_ERR(EINVAL);
    }
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, n * (TILE + GAP) + GAP,
                                                    TILE + LH + GAP);
    cairo_t *cr = white_page(s);
    for (int i = 0; i < n; i++) {
        int x = GAP + i * (TILE + GAP);
        if (pics[i].data[0] && pics[i].w == pics[0].w && pics[i].h == pics[0].h)
            draw_tile(cr, &pics[i], crop, x, LH, TILE);
        draw_label(cr, labels[i], x, 0, TILE, LH);
    }
    return write_png(s, cr, path, err, errlen);
}

int rd_plot_sheet(const char *path, const ParkePicture (*cols)[RD_SHEET_MAX],
                  const char *const *labels,
                  int ncols, const int64_t *frames, int nrows, ParkeRect crop, char *err,
                  size_t errlen)
{
    enum { LW = 64 }; /* the frame numbers */
    if (ncols < 2 || nrows <= 0 || !cols[0][0].data[0] || crop.w <= 0 || crop.h <= 0) {
        snprintf(err, errlen, "no frames for the contact sheet");
        return PARKE_ERR(EINVAL);
    }
    const ParkePicture *ref = &cols[0][0];
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, LW + ncols * (TILE + GAP),
                                                    LH + nrows * (TILE + GAP));
    cairo_t *cr = white_page(s);
    for (int c = 0; c < ncols; c++)
        draw_label(cr, labels[c], LW + c * (TILE + GAP), 0, TILE, LH);
    for (int r = 0; r < nrows; r++) {
        char name[32];
        int y = LH + r * (TILE + GAP);
        snprintf(name, sizeof(name), "frame %lld", (long long)frames[r]);
        draw_label(cr, name, GAP, y + TILE / 2 - 12, LW - GAP, 24);
        for (int c = 0; c < ncols; c++) {
            const ParkePicture *p = &cols[c][r];
            if (p->data[0] && p->w == ref->w && p->h == ref->h)
                draw_tile(cr, p, crop, LW + c * (TILE + GAP), y, TILE);
        }
    }
    return write_png(s, cr, path, err, errlen);
}

void rd_plot_shutdown(void)
{
    cairo_debug_reset_static_data();
#ifdef PARKE_HAVE_FONTCONFIG
    FcFini();
#endif
}

#else

void rd_plot_shutdown(void)
{
}

int rd_plot_curves(const char *path, const char *title, const RdRow *rows, size_t n,
                   const char *clip, int ssim, char *err, size_t errlen)
{
    snprintf(err, errlen, "plots need cairo (libcairo2-dev) at build time");
    return PARKE_ERR_UNSUPPORTED;
}

int rd_plot_strip(const char *path, const ParkePicture *pics, const char *const *labels, int n,
                  ParkeRect crop, char *err, size_t errlen)
{
    snprintf(err, errlen, "plots need cairo (libcairo2-dev) at build time");
    return PARKE_ERR_UNSUPPORTED;
}

int rd_plot_sheet(const char *path, const ParkePicture (*cols)[RD_SHEET_MAX],
                  const char *const *labels,
                  int ncols, const int64_t *frames, int nrows, ParkeRect crop, char *err,
                  size_t errlen)
{
    snprintf(err, errlen, "plots need cairo (libcairo2-dev) at build time");
    return PARKE_ERR_UNSUPPORTED;
}

#endif
