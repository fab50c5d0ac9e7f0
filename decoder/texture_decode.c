/*
 * Keyframe texture decoding with libdav1d (AV1) and libpng (PNG) directly.
 * Through libavcodec the decoder pulled in about 90 shared libraries, whose
 * loading and relocation cost parke-dec about 45 ms of CPU at every start
 * (docs/renderer.md §12), more than a second's worth of frames' drawing on a
 * short clip; AV1 and PNG decode exactly by their standards, so the bytes are
 * those libavcodec gave (it used libdav1d too).
 */
#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <dav1d/dav1d.h>

#include "texture.h"

static void copy_plane(uint8_t *dst, ptrdiff_t ds, const uint8_t *src, ptrdiff_t ss, int w, int h)
{
    for (int y = 0; y < h; y++)
        memcpy(dst + y * ds, src + y * ss, w);
}

static int check_size(int pw, int ph, int w, int h, char *err, size_t errlen)
{
    if (pw == w && ph == h)
        return 0;
    snprintf(err, errlen, "texture is %dx%d, the header says %dx%d", pw, ph, w, h);
    return PARKE_ERR_DATA;
}

/* The first picture of data; returns 0 with pic set, or a negative DAV1D_ERR. */
static int dav1d_first_picture(Dav1dContext *c, const uint8_t *data, size_t size, Dav1dPicture *pic)
{
    Dav1dData in;
    uint8_t *buf = dav1d_data_create(&in, size);
    if (!buf)
        return DAV1D_ERR(ENOMEM);
    memcpy(buf, data, size);
    int ret;
    do {
        ret = dav1d_send_data(c, &in);
        if (ret < 0 && ret != DAV1D_ERR(EAGAIN))
            break;
        ret = dav1d_get_picture(c, pic);
        if (ret != DAV1D_ERR(EAGAIN))
            break;
    } while (in.sz > 0);
    /* everything sent: what the decoder still holds (one frame delay) */
    while (ret == DAV1D_ERR(EAGAIN) && in.sz == 0) {
        ret = dav1d_get_picture(c, pic);
        if (ret == DAV1D_ERR(EAGAIN))
            break;
    }
    dav1d_data_unref(&in);
    return ret == DAV1D_ERR(EAGAIN) ? DAV1D_ERR(EINVAL) : ret;
}

static int decode_av1(const uint8_t *data, size_t size, int w, int h, ParkePicture *out, char *err,
                      size_t errlen)
{
    Dav1dSettings s;
    dav1d_default_settings(&s);
    s.n_threads = 1;
    s.max_frame_delay = 1;
    s.all_layers = 0;               /* as libavcodec's libdav1d wrapper */
    s.logger.callback = NULL;       /* the library never prints */
    /* a hostile payload must not make the codec allocate for a larger picture */
    s.frame_size_limit = (unsigned)((w + 128) * (h + 128));
    Dav1dContext *c = NULL;
    if (dav1d_open(&c, &s) < 0) {
        snprintf(err, errlen, "cannot open the dav1d decoder");
        return PARKE_ERR_UNSUPPORTED;
    }
    Dav1dPicture pic;
    memset(&pic, 0, sizeof(pic));
    int ret = dav1d_first_picture(c, data, size, &pic);
    if (ret == DAV1D_ERR(ENOMEM)) {
        ret = PARKE_ERR(ENOMEM);
    } else if (ret < 0) {
        snprintf(err, errlen, "dav1d cannot decode the texture");
        ret = PARKE_ERR_DATA;
    } else if ((ret = check_size(pic.p.w, pic.p.h, w, h, err, errlen)) == 0) {
        if (pic.p.layout != DAV1D_PIXEL_LAYOUT_I420 || pic.p.bpc != 8) {
            snprintf(err, errlen, "texture is not 8-bit 4:2:0");
            ret = PARKE_ERR_UNSUPPORTED;
        } else if ((ret = parke_picture_alloc(out, w, h)) == 0) {
            int cw = (w + 1) / 2, ch = (h + 1) / 2;
            copy_plane(out->data[0], out->stride[0], pic.data[0], pic.stride[0], w, h);
            copy_plane(out->data[1], out->stride[1], pic.data[1], pic.stride[1], cw, ch);
            copy_plane(out->data[2], out->stride[2], pic.data[2], pic.stride[1], cw, ch);
        }
    }
    dav1d_picture_unref(&pic);
    dav1d_close(&c);
    return ret;
}

typedef struct PngSrc {
    const uint8_t *data;
    size_t size, pos;
} PngSrc;

static void png_read_mem(png_structp png, png_bytep dst, size_t n)
{
    PngSrc *s = png_get_io_ptr(png);
    if (n > s->size - s->pos)
        png_error(png, "truncated");
    memcpy(dst, s->data + s->pos, n);
    s->pos += n;
}

static void png_quiet(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg;
}

static void png_fail(png_structp png, png_const_charp msg)
{
    (void)msg;
    png_longjmp(png, 1);
}

/* One 8-bit grey image of w x (h + 2 ch) (texture.h) into rows, that many
 * rows of w bytes (ptrs: one pointer per row). */
static int decode_png_rows(png_structp png, png_infop info, int w, int h, uint8_t *rows,
                           png_bytep *ptrs, char *err, size_t errlen)
{
    png_uint_32 pw, ph;
    int depth, type, interlace;
    png_read_info(png, info);
    png_get_IHDR(png, info, &pw, &ph, &depth, &type, &interlace, NULL, NULL);
    int want_h = h + 2 * ((h + 1) / 2);
    int ret = check_size((int)pw, (int)ph, w, want_h, err, errlen);
    if (ret < 0)
        return ret;
    /* what libavcodec decoded as 8-bit grey (others were refused): no
     * palette, no transparency, no 16-bit or packed samples */
    if (type != PNG_COLOR_TYPE_GRAY || depth != 8 || png_get_valid(png, info, PNG_INFO_tRNS)) {
        snprintf(err, errlen, "texture PNG is not 8-bit grey");
        return PARKE_ERR_UNSUPPORTED;
    }
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    for (int y = 0; y < want_h; y++)
        ptrs[y] = rows + (size_t)y * w;
    png_read_image(png, ptrs);
    return 0;
}

static int decode_png(const uint8_t *data, size_t size, int w, int h, ParkePicture *out, char *err,
                      size_t errlen)
{
    int cw = (w + 1) / 2, ch = (h + 1) / 2, want_h = h + 2 * ch;
    uint8_t *rows = malloc((size_t)w * want_h);
    png_bytep *ptrs = malloc((size_t)want_h * sizeof(*ptrs));
    if (!rows || !ptrs) {
        free(rows);
        free(ptrs);
        return PARKE_ERR(ENOMEM);
    }
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, png_fail, png_quiet);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    PngSrc src = { data, size, 0 };
    /* volatile: changed between setjmp and a longjmp back to it */
    volatile int ret = PARKE_ERR(ENOMEM);
    if (png && info) {
        if (setjmp(png_jmpbuf(png))) {
            snprintf(err, errlen, "png cannot decode the texture");
            ret = PARKE_ERR_DATA;
        } else {
            /* libavcodec did not check the chunk CRCs either */
            png_set_crc_action(png, PNG_CRC_QUIET_USE, PNG_CRC_QUIET_USE);
            png_set_read_fn(png, &src, png_read_mem);
            ret = decode_png_rows(png, info, w, h, rows, ptrs, err, errlen);
        }
    }
    png_destroy_read_struct(png ? &png : NULL, info ? &info : NULL, NULL);
    if (ret == 0 && (ret = parke_picture_alloc(out, w, h)) == 0) {
        copy_plane(out->data[0], out->stride[0], rows, w, w, h);
        copy_plane(out->data[1], out->stride[1], rows + (size_t)h * w, w, cw, ch);
        copy_plane(out->data[2], out->stride[2], rows + (size_t)(h + ch) * w, w, cw, ch);
    }
    free(rows);
    free(ptrs);
    return ret;
}

int parke_texture_decode(int codec, const uint8_t *data, size_t size, int w, int h,
                         ParkePicture *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof(*out));
    if (codec != PARKE_TEXTURE_AV1 && codec != PARKE_TEXTURE_PNG) {
        snprintf(err, errlen, "unknown texture codec %d", codec);
        return PARKE_ERR_UNSUPPORTED;
    }
    if (!data || size == 0 || size > PARKE_TEXTURE_MAX_BYTES || w < 1 || h < 1 || w > 4096 || h > 4096) {
        snprintf(err, errlen, "texture of %zu bytes, %dx%d: outside the limits", size, w, h);
        return PARKE_ERR_LIMIT;
    }
    return codec == PARKE_TEXTURE_PNG ? decode_png(data, size, w, h, out, err, errlen)
                                      : decode_av1(data, size, w, h, out, err, errlen);
}
