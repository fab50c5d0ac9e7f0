/* parke-rd internals: results, measurement, the parke runs and the plots. */
#ifndef PARKE_RD_H
#define PARKE_RD_H

#include <stddef.h>
#include <stdint.h>

#include "cascade.h"
#include "parke/common.h"

#define RD_MAX_CODECS 24       /* codecs and parke variants of one experiment */
#define RD_CODEC_LEN 48
#define RD_VARIANT_ARGS 8
#define RD_SHEET_MAX 12        /* rows (frames) of a contact sheet */

/* One clip x codec x rate. */
typedef struct RdRow {
    char clip[64], codec[RD_CODEC_LEN];
    int64_t target;           /* bit/s */
    int ok;                   /* 0: the run failed (note says why) */
    int reached;              /* actual <= 1.15 x target */
    int64_t frames;
    uint64_t bytes;
    double actual;            /* bit/s, all bytes over the duration */
    double psnr_y, ssim, ssim_y, face_psnr_y;
    double enc_fps, dec_fps;
    char note[160];
} RdRow;

/* Quality of a run, accumulated frame by frame. */
typedef struct RdMeasure {
    ParkeRect face;           /* face region (Y) */
    uint64_t sse_y, sse_face, n_y, n_face;
    double ssim_sum, ssim_y_sum;
    int64_t frames;
    int64_t strip_index;      /* copy the picture shown for this frame into strip */
    ParkePicture *strip;      /* allocated by the callback when it copies; may be NULL */
    const int64_t *sheet_index; /* the contact sheet's frames, nsheet of them */
    int nsheet;
    ParkePicture *sheet;      /* nsheet decoded pictures of this run, or NULL */
    ParkePicture *sheet_src;  /* the same frames of the source, kept once */
    int64_t total;            /* for the progress bar; 0 = unknown */
    const char *label;        /* progress bar text */
    int quiet;
} RdMeasure;

/* The ParkeCompareFrameCallback of compare_codec.h. */
int rd_measure_frame(void *opaque, int64_t index, const ParkePicture *src, const ParkePicture *dec);
/* PSNR / SSIM of the run into row. */
void rd_measure_finish(const RdMeasure *m, RdRow *row);
void rd_progress(const char *label, int64_t done, int64_t total, int quiet);

/* The parke codec through build/bin/parke-enc and parke-dec. */
typedef struct RdParke {
    char enc[4096], dec[4096];
    char *enc_help;           /* parke-enc --help, to see which options it takes */
    int available;            /* parke-enc has a video mode */
    int has_bitrate;          /* ... and takes --bitrate (else: one run at its own rate) */
    int has_horizon;          /* ... and --setup-horizon (the seconds its setup is repaid over) */
    char why[256];            /* when not available */
} RdParke;

typedef struct RdClip {
    const char *path, *rate;  /* rate: --rate for raw streams, may be NULL */
    int64_t max_frames;       /* 0 = all */
    int64_t frames;           /* frames that will be coded (the clip cut to max_frames) */
    int w, h, rate_num, rate_den;
} RdClip;

void rd_parke_probe(RdParke *p);
void rd_parke_free(RdParke *p);
/* Whether parke-enc accepts the option (the text "--NAME" in its help). */
int rd_parke_accepts(const RdParke *p, const char *option);
/* The first of args that sets parke-enc's writer by hand (--group,
 * --code-every, ...), which turns its rate control off; NULL when there is none. */
const char *rd_parke_manual(const char *const *args);
/* Code the clip with parke at the target rate, decode it, measure into m and row. */
/* bitrate 0: no --bitrate (parke-enc's own rate). */
int rd_parke_run(const RdParke *p, const RdClip *clip, int64_t bitrate, const char *const *extra,
                 const char *tmp_dir, RdMeasure *m, RdRow *row, char *err, size_t errlen);

/* A parke variant of an ablation experiment (parke-rd --ablate). */
typedef struct RdVariant {
    char codec[RD_CODEC_LEN];  /* "parke-" + the variant, e.g. parke-no-refine+no-eyes */
    const char *args[RD_VARIANT_ARGS + 1]; /* its parke-enc switches, NULL-terminated */
    int nargs;
    char aus[32], every[16];   /* storage of the --aus and --refine-every values */
} RdVariant;

/* Append the variants of a comma list ("no-refine,no-mouth+no-eyes", "all")
 * to v[*n..max); -1 with a one-line message in err for an unknown one. */
int rd_variants_parse(const char *list, RdVariant *v, int max, int *n, char *err, size_t errlen);
/* The ablation table (Markdown): per clip and target, full parke, then every
 * variant with its difference to it. */
int rd_write_ablation(const char *path, const RdRow *rows, size_t n);

/* Plots (cairo).  Return 0 or a negative error with the reason in err. */
int rd_plot_curves(const char *path, const char *title, const RdRow *rows, size_t n,
                   const char *clip, int ssim, char *err, size_t errlen);
/* Free the drawing library's process-wide caches (at exit, for leak checkers). */
void rd_plot_shutdown(void);
/* crop: the region of each picture shown (the face, with a margin). */
int rd_plot_strip(const char *path, const ParkePicture *pics, const char *const *labels, int n,
                  ParkeRect crop, char *err, size_t errlen);
/* A contact sheet: a row per frame (frames[r] is its number), a column per
 * picture set (cols[c][r]; column 0 the source), labels per column. */
int rd_plot_sheet(const char *path, const ParkePicture (*cols)[RD_SHEET_MAX],
                  const char *const *labels,
                  int ncols, const int64_t *frames, int nrows, ParkeRect crop, char *err,
                  size_t errlen);

#endif
