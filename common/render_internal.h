/*
 * Renderer internals shared by render*.c (not a public header).
 */
#ifndef PARKE_RENDER_INTERNAL_H
#define PARKE_RENDER_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "fixed.h"
#include "project.h"
#include "raster.h"
#include "render.h"

#define PARKE_TEX_FRAC 12        /* luma texture coordinates: Q4 -> Q16 texels */
#define PARKE_DEPTH_FRAC 1       /* luma depth planes: Q16 mm -> Q17 mm */
#define PARKE_FILL_FRAC 16       /* fill colour planes */
#define PARKE_DEPTH_LIMIT (1 << 30)
#define PARKE_DEPTH_EMPTY INT32_MAX   /* texture depth map: no surface */
#define PARKE_DEPTH_OUTSIDE INT32_MIN /* border of the 3x3 maximum map */

/* A texture plane with one replicated column right and one row below, so
 * that the bilinear sampler reads [i, i+1] x [j, j+1] without clamping. */
typedef struct ParkeTexPlane {
    uint8_t *data;
    ptrdiff_t stride;
    int w, h;
} ParkeTexPlane;

/* A copy of a w x h plane with one replicated column and row, for the
 * bilinear taps at the edge (the keyframe's planes, a patch's). */
int parke_tex_plane_copy(ParkeTexPlane *t, const uint8_t *src, ptrdiff_t stride, int w, int h);

/* Bilinear sample at (u, v), Q16 texels of this plane (texel i has its
 * centre at i + 0.5): weights in 1/16 steps (docs/renderer.md §6). */
static inline uint8_t parke_sample_bilinear(const ParkeTexPlane *t, int64_t u, int64_t v)
{
    int64_t s = u - 32768, r = v - 32768;
    int64_t smax = (int64_t)(t->w - 1) << 16, rmax = (int64_t)(t->h - 1) << 16;
    s = s < 0 ? 0 : s > smax ? smax : s;
    r = r < 0 ? 0 : r > rmax ? rmax : r;
    int fx = (int)(s >> 12) & 15, fy = (int)(r >> 12) & 15;
    const uint8_t *p = t->data + (r >> 16) * t->stride + (s >> 16);
    int a = p[0] * (16 - fx) + p[1] * fx;
    int b = p[t->stride] * (16 - fx) + p[t->stride + 1] * fx;
    return (uint8_t)((a * (16 - fy) + b * fy + 128) >> 8);
}

/* Bilinear sample without clamping, for (s, r) = (u, v) - 1/2 texel known to
 * be inside [0, (w-1) << 16] x [0, (h-1) << 16]; equals parke_sample_bilinear. */
static inline uint8_t parke_sample_inside(const uint8_t *tex, ptrdiff_t stride, int64_t s, int64_t r)
{
    const uint8_t *p = tex + (r >> 16) * stride + (s >> 16);
    int fx = (int)(s >> 12) & 15, fy = (int)(r >> 12) & 15;
    int a = (p[0] << 4) + (p[1] - p[0]) * fx;
    int b = (p[stride] << 4) + (p[stride + 1] - p[stride]) * fx;
    return (uint8_t)(((a << 4) + (b - a) * fy + 128) >> 8);
}

/* parke_sample_inside for s, r < 2^31 (the texture at most 16384 wide). */
static inline uint8_t parke_sample_inside32(const uint8_t *tex, ptrdiff_t stride, uint32_t s,
                                            uint32_t r)
{
    const uint8_t *p = tex + (ptrdiff_t)(r >> 16) * stride + (s >> 16);
    int fx = (int)(s >> 12) & 15, fy = (int)(r >> 12) & 15;
    int a = (p[0] << 4) + (p[1] - p[0]) * fx;
    int b = (p[stride] << 4) + (p[stride + 1] - p[stride]) * fx;
    return (uint8_t)(((a << 4) + (b - a) * fy + 128) >> 8);
}

/* Both ends of the span sample inside the texture (the coordinates are
 * affine along the span, so every pixel between does too). */
static inline int parke_span_inside(const ParkeTexPlane *t, int64_t u0, int64_t v0, int64_t gu, int64_t gv,
                       int n)
{
    int64_t u1 = u0 + gu * (n - 1), v1 = v0 + gv * (n - 1);
    int64_t hu = ((int64_t)(t->w - 1) << 16) + 32768, hv = ((int64_t)(t->h - 1) << 16) + 32768;
    return u0 >= 32768 && u1 >= 32768 && u0 <= hu && u1 <= hu &&
           v0 >= 32768 && v1 >= 32768 && v0 <= hv && v1 <= hv;
}

/* State of one head triangle while its spans are drawn. */
typedef struct ParkeHeadSpan {
    ParkePlane u, v, z, zk;
    ParkePlane fill[3];          /* Y (luma pass) or Cb, Cr (chroma pass) */
    int fill_ready;
    const ParkeRasterTri *tri;
    int row0, nrows;             /* the pass's rows and their spans (parke_raster_spans) */
    const int32_t *xs, *xe;
    const uint8_t *corner_fill;  /* [corner][component], 9 bytes */
    int seen_possible;           /* the keyframe saw the triangle's front */
    int all_seen;                /* with seen_possible: every pixel passes the
                                  * depth-map test (render_head.c, seen_mode) */
    int plain;                   /* no span of this pass needs a clamp */
    int chroma;
    uint8_t *dst[2];
    ptrdiff_t dst_stride;
    int32_t *zbuf;
    ptrdiff_t zstride;
    const ParkeTexPlane *tex[2];
    const int32_t *dmax;         /* 3x3 maximum of the texture depth map, padded */
    ptrdiff_t dstride;
    int dw, dh;                  /* luma texture size */
    int64_t tol;                 /* Q17 mm */
} ParkeHeadSpan;

/* One background warp triangle. */
typedef struct ParkeWarpSpan {
    ParkePlane u, v;
    int nplanes;                 /* 1 luma, 2 chroma */
    uint8_t *dst[2];
    ptrdiff_t dst_stride;
    const ParkeTexPlane *tex[2];
    /* the head, drawn first: pixels it wrote (zbuf != INT32_MAX inside
     * box, x0, y0, x1, y1 inclusive) are left alone; zbuf NULL: no head */
    const int32_t *zbuf;
    ptrdiff_t zstride;
    const int *box;
    ParkeSpanFn kernel;          /* the warp kernel for the pixels drawn */
    int inside;                  /* every pixel of the pass samples inside the texture */
} ParkeWarpSpan;

/* Hot kernels, filled by parke_render_dsp_init: the C versions, or SIMD
 * ones that must give the same bytes (test_raster compares them). */
typedef struct ParkeRenderDSP {
    ParkeSpanFn warp_span;       /* ctx: ParkeWarpSpan */
    /* every span of one head triangle pass (c->xs, c->xe) */
    void (*head_luma)(ParkeHeadSpan *c);
    void (*head_chroma)(ParkeHeadSpan *c);
} ParkeRenderDSP;

void parke_render_dsp_init(ParkeRenderDSP *dsp);      /* the best for this CPU */
void parke_render_dsp_init_c(ParkeRenderDSP *dsp);    /* plain C */
void parke_render_warp_span_c(void *ctx, int y, int x0, int x1);
void parke_render_warp_span_sse2(void *ctx, int y, int x0, int x1);
void parke_head_fill_init(ParkeHeadSpan *c);

/* The least and the greatest of a[3]. */
static inline void parke_vertex_range(const int32_t a[3], int64_t r[2])
{
    r[0] = r[1] = a[0];
    for (int k = 1; k < 3; k++) {
        r[0] = a[k] < r[0] ? a[k] : r[0];
        r[1] = a[k] > r[1] ? a[k] : r[1];
    }
}

/* The planes of t are less than this many units from the exact
 * interpolation at every pixel centre inside t, ((W + H) >> (sub + 1)) + 2
 * (W, H its extent in sub-pixel units), when their gradients are not
 * clamped (docs/renderer.md §12; test_raster checks it at every pixel). */
static inline int64_t parke_plane_error(const ParkeRasterTri *t)
{
    const int32_t *b = t->box;   /* set up, so the box is known */
    return ((((int64_t)b[1] - b[0]) + ((int64_t)b[3] - b[2])) >> (t->sub + 1)) + 2;
}

/* Every value at a pixel centre inside the triangle of a plane of vertex
 * values in range r (fraction f, at most m units off the exact
 * interpolation, which lies between the vertex values) is in [lo, hi]. */
static inline int parke_range_inside(const int64_t r[2], int f, int64_t m, int64_t lo, int64_t hi)
{
    return r[0] * ((int64_t)1 << f) - m >= lo && r[1] * ((int64_t)1 << f) + m <= hi;
}

/* A gradient pair at the clamp of parke_plane_grad (so possibly clamped). */
static inline int parke_grad_clamped(int64_t gx, int64_t gy)
{
    return gx <= -PARKE_PLANE_MAX_GRAD || gx >= PARKE_PLANE_MAX_GRAD ||
           gy <= -PARKE_PLANE_MAX_GRAD || gy >= PARKE_PLANE_MAX_GRAD;
}

/* Texture positions in the vertex ranges u, v (fraction f, m as above)
 * sample inside the texture at every pixel (parke_span_inside). */
static inline int parke_uv_inside(const ParkeTexPlane *t, const int64_t u[2], const int64_t v[2],
                                  int f, int64_t m)
{
    return parke_range_inside(u, f, m, 32768, ((int64_t)(t->w - 1) << 16) + 32768) &&
           parke_range_inside(v, f, m, 32768, ((int64_t)(t->h - 1) << 16) + 32768);
}

/* The planes u, v sample inside the texture at every pixel centre of the
 * box of rows [row0, row1) and columns [col0, col1) of t, which holds every
 * pixel the scan of t draws: the planes are affine, so their corners
 * decide.  These are the kernels' values themselves (parke_plane_at), so
 * no error bound is added and a clamped gradient does not matter. */
static inline int parke_box_uv_inside(const ParkeTexPlane *t, const ParkePlane *u,
                                      const ParkePlane *v, const ParkeRasterTri *rt)
{
    int xs[2] = { rt->col0, rt->col1 - 1 }, ys[2] = { rt->row0, rt->row1 - 1 };
    int64_t hu = ((int64_t)(t->w - 1) << 16) + 32768, hv = ((int64_t)(t->h - 1) << 16) + 32768;
    for (int i = 0; i < 4; i++) {
        int64_t a = parke_plane_at(u, xs[i & 1], ys[i >> 1]);
        int64_t b = parke_plane_at(v, xs[i & 1], ys[i >> 1]);
        if (a < 32768 || a > hu || b < 32768 || b > hv)
            return 0;
    }
    return 1;
}

struct ParkeRenderer {
    ParkeRenderSettings s;
    ParkeRenderDSP dsp;
    int have_key;
    const ParkeModel *model;
    int nau;
    int32_t focal;
    int w, h, cw, ch;
    ParkeTexPlane tex[3];
    ParkeScreenVertex *key;      /* texture position and keyframe depth per vertex */
    int32_t key_scale, cur_scale; /* pose scale of the keyframe, of the frame drawn */
    uint8_t *key_front;          /* per triangle */
    uint8_t *corner_fill;        /* per triangle: 3 corners x (Y, Cb, Cr) */
    int64_t *seen_slack;         /* per triangle: [seen, unseen], Q17 mm
                                  * (parke_render_seen_slack) */
    int no_seen_slack;           /* tests: test the depth map at every pixel (set_keyframe clears it) */
    int no_plain;                /* tests: every head pass by the clamping kernels (likewise) */
    int32_t *dmax;               /* (w + 2) x (h + 2), Q17 mm */
    /* per-frame scratch */
    ParkeVec3i *def;             /* the model deformed by def_au (parke_render_deform) */
    int32_t def_au[PARKE_MAX_UNITS];
    int def_nau;                 /* -1: def holds no known deformation */
    ParkeScreenVertex *cur;
    int32_t *zbuf, *zbuf_c;
    int32_t *spans;              /* parke_raster_spans' bounds: luma xs, xe (h each), chroma (ch each) */
    int head_box[4];             /* luma z-buffer area cleared by the last draw */
    int head_box_c[4];           /* the same for chroma */
    int drawn;                   /* a frame was drawn since set_keyframe */
    /* warp mesh */
    int nborder, nwarp, nwtri;
    int nbody;                   /* body points, the last of the warp's (§8.5) */
    int32_t *wkey, *wcur;        /* 2 per point, Q4 luma */
    uint16_t *wtri;
    int32_t body_d[2], body_s;   /* body motion: translation Q4, scale Q16 (65536 = 1) */
    int32_t neck_d[2];           /* the neck base's offset, Q4 (§8.5) */
    int nknots;                  /* body knots (§8.5), 0 = none */
    int32_t knot_d[PARKE_MAX_KNOTS][2];  /* their offsets, Q4 */
    int32_t shade[PARKE_SHADE_COMPONENTS];  /* the head's shading (render_shade.c) */
    int shade_cx, shade_cy;      /* its centre: the pose's translation, whole pixels */
    uint8_t *shade_d;            /* its fade's distances (parke_render_shade_bytes) */
    /* texture patch (render_patch.c) */
    int have_patch, patch_on;    /* patch_on: the frame drawn samples it */
    int patch_x, patch_y;        /* its rectangle's corner in the frame */
    ParkeTexPlane ptex[3];
    int32_t *ppos;               /* 2 per vertex: patch texture position, Q4 from the corner */
    uint8_t *patch_tri;          /* per triangle: samples the patch when patch_on */
    uint8_t mouth_unit[PARKE_MAX_UNITS];  /* the unit moves a mouth triangle's corner */
    int32_t key_au[PARKE_MAX_UNITS], patch_au[PARKE_MAX_UNITS];  /* clamped, Q12 */
};

/* render_keyframe.c */
/* The model deformed by the AUs into r->def; nothing to do when they are
 * the last call's (a refinement's pose-only renders, the neck search). */
void parke_render_deform(ParkeRenderer *r, const int32_t *au_q12, int nau);

int parke_render_depth_map(ParkeRenderer *r);
/* After the depth map: per keyframe-front triangle t, with K the Q17 depth
 * the seen test compares (docs/renderer.md §6.2) and B the texels its
 * texture positions can reach (their box and one texel around it),
 *   seen_slack[2t]     = min over B of Dmax - (max K - 2 tol)
 *   seen_slack[2t + 1] = (min K - 2 tol) - max over B of Dmax
 * (INT64_MIN when B is too large to scan).  A pixel's K and texel come from
 * planes that are within a few units of the exact interpolation
 * (render_head.c, seen_mode), so a slack above that bound settles the test
 * for the whole triangle. */
void parke_render_seen_slack(ParkeRenderer *r);
/* render_fill.c */
int parke_render_fill_colours(ParkeRenderer *r);
/* render_warp.c */
int parke_render_warp_setup(ParkeRenderer *r);
void parke_render_warp_points(const ParkeRenderer *r, const ParkeScreenVertex *sv, int key,
                              int32_t *pts);
/* clip NULL: the whole picture; else the luma inside clip alone (in the
 * picture), after a box draw of the head there (render_region.c), the full
 * draw's bytes inside it. */
void parke_render_warp_draw(ParkeRenderer *r, ParkePicture *out, const int *clip);
/* Body mode: the head's neck vertices in r->cur follow the body (§8.5). */
void parke_render_body_neck(ParkeRenderer *r);
/* render_shade.c: r->shade on the luma of out the head covers inside box
 * (columns [box[0], box[2]), rows [box[1], box[3]), clipped), whose z-buffer
 * the last draw cleared. */
void parke_render_shade(ParkeRenderer *r, ParkePicture *out, const int box[4]);
/* The bytes of r->shade_d for a w x h picture. */
size_t parke_render_shade_bytes(int w, int h);
/* The shading's centre for a frame at pose. */
static inline void parke_render_shade_centre(ParkeRenderer *r, const ParkePose *pose)
{
    r->shade_cx = (int)(pose->tx >> 16);   /* floor */
    r->shade_cy = (int)(pose->ty >> 16);
}
/* render_patch.c */
void parke_render_patch_free(ParkeRenderer *r);
void parke_render_patch_keyframe(ParkeRenderer *r, const int32_t *au_q12, int nau);
/* patch_on for a frame at these AUs (after the projection). */
void parke_render_patch_select(ParkeRenderer *r, const int32_t *au_q12, int nau);
/* One mouth triangle from the patch (same clip and passes as parke_render_head_tri). */
void parke_render_patch_tri(ParkeRenderer *r, uint32_t t, ParkePicture *out, const int clip[4],
                            int chroma);
/* render_head.c */
void parke_render_head_draw(ParkeRenderer *r, ParkePicture *out);
/* One head triangle (r->cur, r->cur_scale set): the luma pass clipped to
 * columns [clip[0], clip[2]) and rows [clip[1], clip[3]), the chroma pass
 * (unclipped) only when chroma; render_region.c draws luma in a box. */
void parke_render_head_tri(ParkeRenderer *r, uint32_t t, ParkePicture *out, const int clip[4],
                           int chroma);

#endif
