/*
 * The bit-exact renderer: from model parameters to a 4:2:0 picture
 * (docs/renderer.md is normative; DESIGN.md §2).
 *
 *   ParkeRenderSettings s;
 *   parke_render_default_settings(&s);
 *   ParkeRenderer *r;
 *   parke_renderer_create(&s, &r);
 *   parke_renderer_set_keyframe(r, model, &keyframe, &key_pose, key_au, nau, focal);
 *   for each frame: parke_renderer_draw(r, &pose, au, nau, &out);
 *   parke_renderer_free(&r);
 *
 * The renderer keeps a copy of the keyframe picture and a reference to the
 * model: the model must stay valid and unchanged until the next
 * set_keyframe or free.
 */
#ifndef PARKE_RENDER_H
#define PARKE_RENDER_H

#include <stdint.h>

#include "model.h"
#include "parke/common.h"
#include "pose.h"

typedef struct ParkeRenderer ParkeRenderer;

/* Every field changes pixels, so a conforming decoder uses the defaults
 * unless the bitstream says otherwise. */
typedef struct ParkeRenderSettings {
    int32_t depth_tolerance;   /* texture depth test tolerance, Q16 mm; default 1048576 (16 mm) */
    int32_t ring_scale;        /* inner warp ring about its centroid, Q16; default 98304 (1.5) */
    int32_t outer_scale;       /* outer (half-moving) ring, Q16; default 104858 (1.6) */
    int border_nx, border_ny;  /* border control points: segments per edge; default 8, 6 */
    int border_band;           /* rows and columns at each picture edge the warp leaves
                                * as the keyframe (chroma: (band + 1) / 2); default 2 */
    int stretch_limit;         /* a keyframe-front triangle drawn at more than this many
                                * times its keyframe area (the pose's change of scale
                                * taken out) takes the fill colour; default 3 */
    int draw_warp;             /* 0: background is the plain keyframe; default 1 */
    int draw_head;             /* 0: no head pass (debug); default 1 */
    int body;                  /* 1: body control points and body motion (docs/renderer.md
                                * §8.5; the sequence header's BODY flag); default 0 */
} ParkeRenderSettings;

void parke_render_default_settings(ParkeRenderSettings *s);
/* Returns 0, PARKE_ERR(EINVAL) for bad settings, PARKE_ERR(ENOMEM). */
int parke_renderer_create(const ParkeRenderSettings *s, ParkeRenderer **out);
void parke_renderer_free(ParkeRenderer **r);

/*
 * Set the keyframe: model (the specific model), the keyframe picture, the
 * pose and AU intensities (Q12, nau entries, NULL = neutral) at which the
 * model's vertices project onto the picture, focal length Q16 pixels (0 =
 * orthographic).  Computes texture positions, the texture depth map, the
 * fill colours and the warp mesh.  Returns 0 or a negative error
 * (PARKE_ERR(EINVAL), PARKE_ERR_DATA for a model with bad indices,
 * PARKE_ERR(ENOMEM)); on error the renderer has no keyframe.
 */
int parke_renderer_set_keyframe(ParkeRenderer *r, const ParkeModel *model,
                                const ParkePicture *keyframe, const ParkePose *pose,
                                const int32_t *au_q12, int nau, int32_t focal);

/*
 * Draw one frame at pose / au_q12 into out (allocated by the caller, the
 * keyframe's size).  Returns 0, PARKE_ERR(EINVAL) (no keyframe, size
 * mismatch, scale <= 0).  No allocation.
 */
int parke_renderer_draw(ParkeRenderer *r, const ParkePose *pose, const int32_t *au_q12,
                        int nau, ParkePicture *out);

/*
 * A second texture (docs/renderer.md §13): patch is the picture of the
 * rectangle at (px, py) (even) of a frame taken at pose / au_q12; the lip,
 * teeth and mouth triangles sample it in frames whose mouth is nearer the
 * patch's than the keyframe's.  Replaces an earlier patch; set_keyframe
 * drops it.  Returns 0, PARKE_ERR(EINVAL) (no keyframe, rectangle outside
 * the frame), PARKE_ERR(ENOMEM) (then the renderer has no patch).
 */
int parke_renderer_set_patch(ParkeRenderer *r, const ParkePicture *patch, int px, int py,
                             const ParkePose *pose, const int32_t *au_q12, int nau);
int parke_renderer_clear_patch(ParkeRenderer *r);   /* 0, or PARKE_ERR(EINVAL) for NULL */

/* Where the last parke_renderer_draw drew the head: mask[y * stride + x] =
 * 1 for luma pixels a head triangle wrote, else 0 (w x h bytes), e.g. to
 * weigh the encoder's photometric error.  PARKE_ERR(EINVAL) before the
 * first draw after set_keyframe. */
int parke_renderer_head_mask(const ParkeRenderer *r, uint8_t *mask, ptrdiff_t stride);

/*
 * The body motion of the following draws (settings.body = 1; docs/renderer.md
 * §8.5): body[0], body[1] the translation, Q16 pixels, |.| <= 2^22; body[2]
 * the scale about the picture's bottom centre minus 1, Q16, |.| <= 2^14.
 * set_keyframe resets it to 0 (the keyframe's).  Returns 0 or
 * PARKE_ERR(EINVAL) (out of range, settings.body = 0).
 */
int parke_renderer_set_body(ParkeRenderer *r, const int32_t body[3]);

/*
 * The offset of the head's neck base in the following draws (settings.body =
 * 1; docs/renderer.md §8.5): neck[0], neck[1] Q16 pixels, |.| <= 2^22, added
 * to the body's motion of the neck base.  set_keyframe resets it to 0.
 * Returns 0 or PARKE_ERR(EINVAL) (out of range, settings.body = 0).
 */
int parke_renderer_set_neck(ParkeRenderer *r, const int32_t neck[2]);

/* Body knots (settings.body = 1; docs/renderer.md §8.5): n knots evenly
 * across the picture (2 <= n <= PARKE_MAX_KNOTS, or 0 for none), knot j's
 * offset (d[2j], d[2j + 1]) Q16 pixels, |.| <= 2^22, added to the body's
 * motion of the body points, the bottom edge, the outer ring below the chin
 * and the neck base, linearly between the knots in x.  set_keyframe resets
 * it to none. */
#define PARKE_MAX_KNOTS 16
int parke_renderer_set_knots(ParkeRenderer *r, int n, const int32_t *d);

/*
 * The head's shading of the following draws (docs/renderer.md §8.6; the
 * sequence header's SHADE flag): on every luma pixel the head covers, the
 * gain 1 + (shade[0] + shade[1] (x - cx) + shade[2] (y - cy)) / 65536 about
 * the pose's translation (cx, cy) in whole pixels, then the offset shade[3]
 * (Q4 luma), faded in over 8 pixels from the coverage's edge.  shade[0] Q16 gain - 1, |.| <= PARKE_SHADE_MAX_GAIN; shade[1],
 * shade[2] Q16 gain per pixel, |.| <= PARKE_SHADE_MAX_SLOPE; |shade[3]| <=
 * PARKE_SHADE_MAX_OFFSET.  set_keyframe resets it to 0 (no shading).
 * Returns 0 or PARKE_ERR(EINVAL) (out of range).
 */
#define PARKE_SHADE_COMPONENTS 4
#define PARKE_SHADE_MAX_GAIN (1 << 15)      /* Q16: 0.5 */
#define PARKE_SHADE_MAX_SLOPE (1 << 11)     /* Q16 per pixel: 1/32 */
#define PARKE_SHADE_MAX_OFFSET (1 << 12)    /* Q4 luma: 256 */
int parke_renderer_set_shade(ParkeRenderer *r, const int32_t shade[PARKE_SHADE_COMPONENTS]);

/* 4:2:0 -> packed RGB24 (w*3 bytes per row at rgb_stride): integer BT.601
 * limited range, nearest chroma sample (docs/renderer.md §9). */
void parke_picture_to_rgb24(const ParkePicture *pic, uint8_t *rgb, ptrdiff_t rgb_stride);

#endif
