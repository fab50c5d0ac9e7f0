/*
 * Helpers shared by the face tests (header-only, static): locating the
 * shared data and the reference results, reading 8-bit PGM files, and a
 * minimal reader for reference.json (the fixed layout written by the
 * reference implementation of shared/formats/FACE-DATA-FORMATS.md).
 */
#ifndef PARKE_FACE_TEST_UTIL_H
#define PARKE_FACE_TEST_UTIL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define REF_MAX_CASES 8
#define REF_MAX_FITS 4

typedef struct RefFit {
    float box[4];
    float pts[68][2];
} RefFit;

typedef struct RefCase {
    char image[64];
    int w, h;
    int ndet;
    int det[8][4];
    int nfits;
    RefFit fits[REF_MAX_FITS];
} RefCase;

static inline const char *shared_data(void)
{
    const char *d = getenv("PARKE_SHARED_DATA");
    return d && *d && access(d, R_OK) == 0 ? d : NULL;
}

static inline int file_exists(const char *path)
{
    return access(path, R_OK) == 0;
}

/* ../shared/formats/reference beside the data folder, or NULL. */
static inline const char *reference_dir(char *buf, size_t n)
{
    const char *d = shared_data();
    if (!d)
        return NULL;
    snprintf(buf, n, "%s/../formats/reference", d);
    char json[1200];
    snprintf(json, sizeof(json), "%s/reference.json", buf);
    return file_exists(json) ? buf : NULL;
}

static inline uint8_t *read_pgm(const char *path, int *w, int *h)
{
    FILE *f = fopen(path, "rb");
    int maxv;
    if (!f)
        return NULL;
    if (fscanf(f, "P5 %d %d %d", w, h, &maxv) != 3 || maxv != 255 || *w < 1 || *h < 1 ||
        *w > 8192 || *h > 8192 || fgetc(f) == EOF) {
        fclose(f);
        return NULL;
    }
    uint8_t *buf = malloc((size_t)*w * *h);
    if (buf && fread(buf, 1, (size_t)*w * *h, f) != (size_t)*w * *h) {
        free(buf);
        buf = NULL;
    }
    fclose(f);
    return buf;
}

static inline char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        buf = NULL;
    }
    if (buf)
        buf[n] = 0;
    if (len)
        *len = (size_t)n;
    fclose(f);
    return buf;
}

/* Read up to max numbers from the bracketed list starting at p ('['); returns the end. */
static inline const char *ref_numbers(const char *p, double *out, int max, int *n)
{
    int depth = 0;
    *n = 0;
    for (; *p; p++) {
        if (*p == '[')
            depth++;
        else if (*p == ']') {
            if (--depth == 0)
                return p + 1;
        } else if (strchr("-0123456789", *p) && depth > 0) {
            char *end;
            double v = strtod(p, &end);
            if (*n < max)
                out[(*n)++] = v;
            p = end - 1;
        }
    }
    return p;
}

/* Parse reference.json; returns the number of cases (0 on failure). */
static inline int read_reference(const char *dir, RefCase *cases, int max)
{
    char path[1200];
    snprintf(path, sizeof(path), "%s/reference.json", dir);
    char *text = slurp(path, NULL);
    int nc = 0;
    double num[200];
    const char *p = text ? strstr(text, "\"cases\"") : NULL;
    while (p && nc < max && (p = strstr(p, "\"image\": \""))) {
        RefCase *c = &cases[nc];
        memset(c, 0, sizeof(*c));
        p += 10;
        const char *q = strchr(p, '"');
        if (!q || q - p >= (long)sizeof(c->image))
            break;
        memcpy(c->image, p, (size_t)(q - p));
        int n;
        c->w = atoi(strstr(q, "\"width\":") + 8);
        c->h = atoi(strstr(q, "\"height\":") + 9);
        p = ref_numbers(strchr(strstr(q, "\"detections\":"), '['), num, 32, &n);
        c->ndet = n / 4 < 8 ? n / 4 : 8;
        for (int i = 0; i < c->ndet * 4; i++)
            c->det[i / 4][i % 4] = (int)num[i];
        const char *next = strstr(p, "\"image\": \"");
        const char *fb;
        while (c->nfits < REF_MAX_FITS && (fb = strstr(p, "\"box\":")) && (!next || fb < next)) {
            RefFit *f = &c->fits[c->nfits++];
            p = ref_numbers(strchr(fb, '['), num, 4, &n);
            for (int i = 0; i < 4; i++)
                f->box[i] = (float)num[i];
            p = ref_numbers(strchr(strstr(p, "\"points\":"), '['), num, 136, &n);
            for (int i = 0; i < 136; i++)
                f->pts[i / 2][i % 2] = (float)num[i];
        }
        nc++;
    }
    free(text);
    return nc;
}

static inline double rect_iou(int ax, int ay, int aw, int ah, int bx, int by, int bw, int bh)
{
    int iw = (ax + aw < bx + bw ? ax + aw : bx + bw) - (ax > bx ? ax : bx);
    int ih = (ay + ah < by + bh ? ay + ah : by + bh) - (ay > by ? ay : by);
    if (iw <= 0 || ih <= 0)
        return 0;
    double i = (double)iw * ih;
    return i / ((double)aw * ah + (double)bw * bh - i);
}

#endif
