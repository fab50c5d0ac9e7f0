/* Quality measurement per frame, as ffmpeg's psnr and ssim filters define it. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "metrics.h"
#include "rd.h"

void rd_progress(const char *label, int64_t done, int64_t total, int quiet)
{
    /* a bar only for a person watching; logs get the per-run summary lines */
    if (quiet || !isatty(2))
        return;
    enum { WIDTH = 20 };
    int fill = total > 0 ? (int)(WIDTH * (done > total ? total : done) / total) : 0;
    char bar[WIDTH + 1];
    for (int i = 0; i < WIDTH; i++)
        bar[i] = i < fill ? '#' : '.';
    bar[WIDTH] = 0;
    if (total > 0)
        fprintf(stderr, "\r%-44.44s [%s] %lld/%lld ", label, bar, (long long)done, (long long)total);
    else
        fprintf(stderr, "\r%-44.44s %lld frames ", label, (long long)done);
    fflush(stderr);
}

static uint64_t region_sse(const ParkePicture *a, const ParkePicture *b, ParkeRect r)
{
    return parke_plane_sse(a->data[0] + r.y * a->stride[0] + r.x, a->stride[0],
                           b->data[0] + r.y * b->stride[0] + r.x, b->stride[0], r.w, r.h);
}

static int keep(ParkePicture *dst, const ParkePicture *shown)
{
    if (!dst->data[0] && parke_picture_alloc(dst, shown->w, shown->h) < 0)
        return PARKE_ERR(ENOMEM);
    parke_picture_copy(dst, shown);
    return 0;
}

/* The frame's pictures for the contact sheet, when it is one of its rows. */
static int keep_sheet(RdMeasure *m, int64_t index, const ParkePicture *src, const ParkePicture *dec)
{
    for (int k = 0; m->sheet && k < m->nsheet; k++)
        if (index == m->sheet_index[k] &&
            (keep(&m->sheet[k], dec) < 0 || (!m->sheet_src[k].data[0] && keep(&m->sheet_src[k], src) < 0)))
            return PARKE_ERR(ENOMEM);
    return 0;
}

int rd_measure_frame(void *opaque, int64_t index, const ParkePicture *src, const ParkePicture *dec)
{
    RdMeasure *m = opaque;
    if (!dec)
        return PARKE_ERR_DATA; /* nothing to show yet: the codec lost the first frame */
    if (dec->w != src->w || dec->h != src->h)
        return PARKE_ERR_DATA;
    double ssim[4];
    m->sse_y += parke_plane_sse(src->data[0], src->stride[0], dec->data[0], dec->stride[0],
                                src->w, src->h);
    m->n_y += (uint64_t)src->w * (uint64_t)src->h;
    if (m->face.w > 0 && m->face.h > 0) {
        m->sse_face += region_sse(src, dec, m->face);
        m->n_face += (uint64_t)m->face.w * (uint64_t)m->face.h;
    }
    parke_picture_ssim(src, dec, ssim);
    m->ssim_sum += ssim[3];
    m->ssim_y_sum += ssim[0];
    m->frames++;
    if ((m->strip && index == m->strip_index && keep(m->strip, dec) < 0) ||
        keep_sheet(m, index, src, dec) < 0)
        return PARKE_ERR(ENOMEM);
    if ((m->frames & 15) == 0)
        rd_progress(m->label, m->frames, m->total, m->quiet);
    return 0;
}

void rd_measure_finish(const RdMeasure *m, RdRow *row)
{
    row->frames = m->frames;
    row->psnr_y = parke_psnr_from_sse(m->sse_y, m->n_y);
    row->face_psnr_y = m->n_face ? parke_psnr_from_sse(m->sse_face, m->n_face) : 0;
    row->ssim = m->frames ? m->ssim_sum / (double)m->frames : 0;
    row->ssim_y = m->frames ? m->ssim_y_sum / (double)m->frames : 0;
}
