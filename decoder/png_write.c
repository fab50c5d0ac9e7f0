#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "picture_io.h"
#include "render.h"

static int write_rows(FILE *f, const uint8_t *pixels, int w, int h, ptrdiff_t stride, int channels)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    if (!png)
        return PARKE_ERR(ENOMEM);
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, NULL);
        return PARKE_ERR(ENOMEM);
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return PARKE_ERR(EIO);
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, w, h, 8, channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < h; y++)
        png_write_row(png, (png_const_bytep)(pixels + y * stride));
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    return 0;
}

int parke_png_write(const char *path, const uint8_t *pixels, int w, int h,
                    ptrdiff_t stride, int channels, char *err, size_t errlen)
{
    if (w < 1 || h < 1 || (channels != 1 && channels != 3))
        return PARKE_ERR(EINVAL);
    size_t n = strlen(path);
    char *tmp = malloc(n + 10);
    if (!tmp)
        return PARKE_ERR(ENOMEM);
    snprintf(tmp, n + 10, "%s.partial", path);
    FILE *f = fopen(tmp, "wb");
    int ret;
    if (!f) {
        ret = PARKE_ERR(errno ? errno : EIO);
    } else {
        ret = write_rows(f, pixels, w, h, stride, channels);
        if (fclose(f) != 0 && !ret)
            ret = PARKE_ERR(EIO);
        if (!ret && rename(tmp, path) != 0)
            ret = PARKE_ERR(errno);
        if (ret)
            remove(tmp);
    }
    if (ret && err && errlen)
        snprintf(err, errlen, "%s: cannot write PNG: %s", path, parke_strerror(ret));
    free(tmp);
    return ret;
}

int parke_png_write_picture(const char *path, const ParkePicture *pic, char *err, size_t errlen)
{
    uint8_t *rgb = malloc((size_t)pic->w * pic->h * 3);
    if (!rgb)
        return PARKE_ERR(ENOMEM);
    parke_picture_to_rgb24(pic, rgb, (ptrdiff_t)pic->w * 3);
    int ret = parke_png_write(path, rgb, pic->w, pic->h, (ptrdiff_t)pic->w * 3, 3, err, errlen);
    free(rgb);
    return ret;
}
