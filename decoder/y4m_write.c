#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "picture_io.h"

struct ParkeY4mWriter {
    FILE *f;
    int w, h;
    int error;
    char *path, *tmp;      /* NULL for stdout */
    uint8_t *frame;        /* "FRAME\n" and the three planes packed: one write */
    size_t frame_size;
};

static void set_err(char *err, size_t errlen, const char *path, const char *what)
{
    if (err && errlen)
        snprintf(err, errlen, "%s: %s", path, what);
}

int parke_y4m_open(ParkeY4mWriter **out, const char *path, int w, int h,
                   int rate_num, int rate_den, char *err, size_t errlen)
{
    *out = NULL;
    if (w < 1 || h < 1 || w > 16384 || h > 16384 || rate_num <= 0 || rate_den <= 0)
        return PARKE_ERR(EINVAL);
    ParkeY4mWriter *y = calloc(1, sizeof(*y));
    if (!y)
        return PARKE_ERR(ENOMEM);
    y->w = w;
    y->h = h;
    y->frame_size = 6 + (size_t)w * h + 2 * (size_t)((w + 1) / 2) * ((h + 1) / 2);
    y->frame = malloc(y->frame_size);
    if (!y->frame) {
        free(y);
        return PARKE_ERR(ENOMEM);
    }
    memcpy(y->frame, "FRAME\n", 6);
    if (!strcmp(path, "-")) {
        y->f = stdout;
    } else {
        size_t n = strlen(path);
        y->path = malloc(n + 1);
        y->tmp = malloc(n + 10);
        if (!y->path || !y->tmp) {
            free(y->path);
            free(y->tmp);
            free(y->frame);
            free(y);
            return PARKE_ERR(ENOMEM);
        }
        memcpy(y->path, path, n + 1);
        snprintf(y->tmp, n + 10, "%s.partial", path);
        y->f = fopen(y->tmp, "wb");
        if (!y->f) {
            set_err(err, errlen, path, strerror(errno));
            free(y->path);
            free(y->tmp);
            free(y->frame);
            free(y);
            return PARKE_ERR(errno ? errno : EIO);
        }
    }
    if (fprintf(y->f, "YUV4MPEG2 W%d H%d F%d:%d Ip A1:1 C420jpeg\n", w, h, rate_num, rate_den) < 0)
        y->error = PARKE_ERR(EIO);
    *out = y;
    return 0;
}

int parke_y4m_write(ParkeY4mWriter *y, const ParkePicture *pic)
{
    if (pic->w != y->w || pic->h != y->h)
        return PARKE_ERR(EINVAL);
    if (y->error)
        return y->error;
    /* one fwrite of the whole frame: stdio passes it to write() directly
     * instead of a row at a time through its buffer */
    uint8_t *d = y->frame + 6;
    for (int p = 0; p < 3; p++) {
        int w = p ? (y->w + 1) / 2 : y->w, h = p ? (y->h + 1) / 2 : y->h;
        for (int r = 0; r < h; r++, d += w)
            memcpy(d, pic->data[p] + r * pic->stride[p], (size_t)w);
    }
    if (fwrite(y->frame, 1, y->frame_size, y->f) != y->frame_size)
        y->error = PARKE_ERR(EIO);
    return y->error;
}

int parke_y4m_close(ParkeY4mWriter **py, int commit)
{
    ParkeY4mWriter *y = *py;
    if (!y)
        return 0;
    int ret = y->error;
    if (y->f == stdout) {
        if (fflush(stdout) != 0 && !ret)
            ret = PARKE_ERR(EIO);
    } else {
        if (fclose(y->f) != 0 && !ret)
            ret = PARKE_ERR(EIO);
        if (commit && !ret) {
            if (rename(y->tmp, y->path) != 0)
                ret = PARKE_ERR(errno);
        }
        if (!commit || ret)
            remove(y->tmp);
    }
    free(y->path);
    free(y->tmp);
    free(y->frame);
    free(y);
    *py = NULL;
    return ret;
}
