/* sequence_header() (docs/bitstream.md, 5.2) and the quantisation rules of
 * the frame parameters (5.5). */
#include <string.h>

#include "parke/common.h"
#include "fixed.h"
#include "render.h"
#include "syntax.h"

_Static_assert(PARKE_MAX_BODY_KNOTS == PARKE_MAX_KNOTS, "the bitstream's knots are the renderer's");

static int check_steps(const ParkeSequenceHeader *sh)
{
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++) {
        uint32_t max = i <= PARKE_POSE_ROLL ? PARKE_MAX_ANGLE_STEP :
                       i <= PARKE_POSE_TY ? PARKE_MAX_POS_STEP : PARKE_MAX_SCALE_STEP;
        if (sh->pose_step[i] < 1 || sh->pose_step[i] > max)
            return PARKE_ERR_LIMIT;
    }
    if (sh->au_step < 1 || sh->au_step > PARKE_MAX_AU_STEP)
        return PARKE_ERR_LIMIT;
    if (sh->vertex_step < 1 || sh->vertex_step > PARKE_MAX_VERTEX_STEP)
        return PARKE_ERR_LIMIT;
    return 0;
}

static int check_model_fields(const ParkeSequenceHeader *sh)
{
    size_t len = strnlen(sh->model_name, sizeof(sh->model_name));
    if (len < 1 || len > PARKE_MODEL_NAME_MAX)
        return PARKE_ERR_DATA;
    for (size_t i = 0; i < len; i++)
        if (sh->model_name[i] < 0x20 || sh->model_name[i] > 0x7E)
            return PARKE_ERR_DATA;
    if (sh->num_aus > PARKE_MAX_AUS)
        return PARKE_ERR_LIMIT;
    uint64_t seen = 0;
    for (int i = 0; i < sh->num_aus; i++) {
        if (sh->au_unit[i] >= PARKE_MAX_UNITS)
            return PARKE_ERR_LIMIT;
        if (seen >> sh->au_unit[i] & 1)
            return PARKE_ERR_DATA;
        seen |= (uint64_t)1 << sh->au_unit[i];
    }
    return 0;
}

/* The range of shading component i (the renderer's), which also bounds its step. */
static int32_t shade_max(int i)
{
    return i == 0 ? PARKE_SHADE_MAX_GAIN : i < 3 ? PARKE_SHADE_MAX_SLOPE : PARKE_SHADE_MAX_OFFSET;
}

int parke_sequence_header_check(const ParkeSequenceHeader *sh)
{
    if (!sh)
        return PARKE_ERR(EINVAL);
    if (sh->frame_width < PARKE_MIN_FRAME_SIZE || sh->frame_width > PARKE_MAX_FRAME_SIZE ||
        sh->frame_height < PARKE_MIN_FRAME_SIZE || sh->frame_height > PARKE_MAX_FRAME_SIZE)
        return PARKE_ERR_LIMIT;
    /* 1 <= num / den <= 240 frames per second */
    if (sh->frame_rate_den < 1 || sh->frame_rate_num < sh->frame_rate_den ||
        sh->frame_rate_num > (uint32_t)PARKE_MAX_FRAME_RATE * sh->frame_rate_den)
        return PARKE_ERR_LIMIT;
    if (sh->focal_length > PARKE_MAX_FOCAL)
        return PARKE_ERR_LIMIT;
    int ret = check_model_fields(sh);
    if (ret < 0)
        return ret;
    if ((ret = check_steps(sh)) < 0)
        return ret;
    if (sh->crop_w < PARKE_MIN_FRAME_SIZE || sh->crop_h < PARKE_MIN_FRAME_SIZE ||
        (uint32_t)sh->crop_x + sh->crop_w > sh->frame_width ||
        (uint32_t)sh->crop_y + sh->crop_h > sh->frame_height)
        return PARKE_ERR_LIMIT;
    if (sh->flags & ~PARKE_SEQ_FLAGS_KNOWN)
        return PARKE_ERR_UNSUPPORTED;
    if ((sh->flags & PARKE_SEQ_FLAG_BODY) &&
        (sh->body_step[0] < 1 || sh->body_step[0] > PARKE_MAX_BODY_POS_STEP ||
         sh->body_step[1] < 1 || sh->body_step[1] > PARKE_MAX_BODY_POS_STEP ||
         sh->body_step[2] < 1 || sh->body_step[2] > PARKE_MAX_BODY_SCALE_STEP))
        return PARKE_ERR_LIMIT;
    if (sh->flags & PARKE_SEQ_FLAG_NECK) {
        if (!(sh->flags & PARKE_SEQ_FLAG_BODY))
            return PARKE_ERR_DATA;   /* the neck offset moves the body's neck base */
        for (int i = PARKE_BODY_COMPONENTS; i < PARKE_BODY_PARAMS; i++)
            if (sh->body_step[i] < 1 || sh->body_step[i] > PARKE_MAX_BODY_POS_STEP)
                return PARKE_ERR_LIMIT;
    }
    for (int i = 0; (sh->flags & PARKE_SEQ_FLAG_SHADE) && i < PARKE_SHADE_PARAMS; i++)
        if (sh->shade_step[i] < 1 || sh->shade_step[i] > (uint32_t)shade_max(i))
            return PARKE_ERR_LIMIT;
    if (sh->flags & PARKE_SEQ_FLAG_KNOTS) {
        if (!(sh->flags & PARKE_SEQ_FLAG_BODY))
            return PARKE_ERR_DATA;   /* the knots move the body's points */
        if (sh->knot_count < 2 || sh->knot_count > PARKE_MAX_BODY_KNOTS || sh->knot_step < 1 ||
            sh->knot_step > PARKE_MAX_BODY_POS_STEP)
            return PARKE_ERR_LIMIT;
    }
    return 0;
}

int parke_sequence_header_check_model(const ParkeSequenceHeader *sh, const ParkeModel *m)
{
    if (!sh || !m)
        return PARKE_ERR(EINVAL);
    if (strncmp(sh->model_name, m->name, sizeof(sh->model_name)) ||
        sh->model_version != m->version)
        return PARKE_ERR_UNSUPPORTED;
    for (int i = 0; i < sh->num_aus; i++)
        if (sh->au_unit[i] >= m->nunits || m->units[sh->au_unit[i]].kind != PARKE_UNIT_AU)
            return PARKE_ERR_DATA;
    return 0;
}

void parke_sequence_header_default(ParkeSequenceHeader *sh, int width, int height,
                                   int32_t scale)
{
    memset(sh, 0, sizeof(*sh));
    sh->frame_width = (uint16_t)width;
    sh->frame_height = (uint16_t)height;
    sh->frame_rate_num = 25;
    sh->frame_rate_den = 1;
    memcpy(sh->model_name, "parke-head", 11);
    sh->model_version = 1;
    /* 0.25 degree = 65536 / 1440 turns, rounded to 46 (0.2527 degree). */
    for (int i = PARKE_POSE_YAW; i <= PARKE_POSE_ROLL; i++)
        sh->pose_step[i] = 46;
    sh->pose_step[PARKE_POSE_TX] = sh->pose_step[PARKE_POSE_TY] = 1 << 14; /* 0.25 px */
    int64_t s = parke_round_div((int64_t)(scale > 0 ? scale : 65536) * 2, 1000);
    sh->pose_step[PARKE_POSE_SCALE] = (uint32_t)parke_clamp((int32_t)s, 1, PARKE_MAX_SCALE_STEP);
    sh->au_step = 4096 / 32;
    sh->vertex_step = 1 << 14;     /* 0.25 mm */
    sh->crop_w = (uint16_t)width;
    sh->crop_h = (uint16_t)height;
}

int parke_msg_sequence_header_write(ParkeBitWriter *bw, const ParkeSequenceHeader *sh)
{
    if (!bw || !sh || parke_sequence_header_check(sh) < 0)
        return PARKE_ERR(EINVAL);
    size_t len = strlen(sh->model_name);
    parke_bw_put_u(bw, 16, sh->frame_width);
    parke_bw_put_u(bw, 16, sh->frame_height);
    parke_bw_put_u(bw, 16, sh->frame_rate_num);
    parke_bw_put_u(bw, 16, sh->frame_rate_den);
    parke_bw_put_u(bw, 32, sh->focal_length);
    parke_bw_put_u(bw, 8, (uint32_t)len);
    for (size_t i = 0; i < len; i++)
        parke_bw_put_u(bw, 8, (uint8_t)sh->model_name[i]);
    parke_bw_put_u(bw, 32, sh->model_version);
    parke_bw_put_u(bw, 8, sh->num_aus);
    for (int i = 0; i < sh->num_aus; i++)
        parke_bw_put_u(bw, 8, sh->au_unit[i]);
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++)
        parke_bw_put_u(bw, 24, sh->pose_step[i]);
    parke_bw_put_u(bw, 16, sh->au_step);
    parke_bw_put_u(bw, 24, sh->vertex_step);
    parke_bw_put_u(bw, 16, sh->crop_x);
    parke_bw_put_u(bw, 16, sh->crop_y);
    parke_bw_put_u(bw, 16, sh->crop_w);
    parke_bw_put_u(bw, 16, sh->crop_h);
    parke_bw_put_u(bw, 8, sh->flags);
    for (int i = 0; i < parke_num_body_params(sh); i++)
        parke_bw_put_u(bw, 24, sh->body_step[i]);
    if (sh->flags & PARKE_SEQ_FLAG_SHADE)
        for (int i = 0; i < PARKE_SHADE_PARAMS; i++)
            parke_bw_put_u(bw, 16, sh->shade_step[i]);
    if (sh->flags & PARKE_SEQ_FLAG_KNOTS) {
        parke_bw_put_u(bw, 8, sh->knot_count);
        parke_bw_put_u(bw, 24, sh->knot_step);
    }
    return parke_bw_finish(bw);
}

int parke_msg_sequence_header_parse(ParkeBitReader *br, ParkeSequenceHeader *sh)
{
    if (!br || !sh)
        return PARKE_ERR(EINVAL);
    memset(sh, 0, sizeof(*sh));
    sh->frame_width = (uint16_t)parke_br_get_u(br, 16);
    sh->frame_height = (uint16_t)parke_br_get_u(br, 16);
    sh->frame_rate_num = (uint16_t)parke_br_get_u(br, 16);
    sh->frame_rate_den = (uint16_t)parke_br_get_u(br, 16);
    sh->focal_length = parke_br_get_u(br, 32);
    uint32_t len = parke_br_get_u(br, 8);
    if (parke_br_status(br) < 0 || len < 1)
        return PARKE_ERR_DATA;
    if (len > PARKE_MODEL_NAME_MAX)
        return PARKE_ERR_LIMIT;
    for (uint32_t i = 0; i < len; i++)
        sh->model_name[i] = (char)parke_br_get_u(br, 8);
    sh->model_version = parke_br_get_u(br, 32);
    sh->num_aus = (uint8_t)parke_br_get_u(br, 8);
    if (sh->num_aus > PARKE_MAX_AUS)
        return parke_br_status(br) < 0 ? PARKE_ERR_DATA : PARKE_ERR_LIMIT;
    for (int i = 0; i < sh->num_aus; i++)
        sh->au_unit[i] = (uint8_t)parke_br_get_u(br, 8);
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++)
        sh->pose_step[i] = parke_br_get_u(br, 24);
    sh->au_step = (uint16_t)parke_br_get_u(br, 16);
    sh->vertex_step = parke_br_get_u(br, 24);
    sh->crop_x = (uint16_t)parke_br_get_u(br, 16);
    sh->crop_y = (uint16_t)parke_br_get_u(br, 16);
    sh->crop_w = (uint16_t)parke_br_get_u(br, 16);
    sh->crop_h = (uint16_t)parke_br_get_u(br, 16);
    sh->flags = (uint8_t)parke_br_get_u(br, 8);
    for (int i = 0; i < parke_num_body_params(sh); i++)
        sh->body_step[i] = parke_br_get_u(br, 24);
    if (sh->flags & PARKE_SEQ_FLAG_SHADE)
        for (int i = 0; i < PARKE_SHADE_PARAMS; i++)
            sh->shade_step[i] = parke_br_get_u(br, 16);
    if (sh->flags & PARKE_SEQ_FLAG_KNOTS) {
        sh->knot_count = (uint8_t)parke_br_get_u(br, 8);
        sh->knot_step = parke_br_get_u(br, 24);
    }
    if (parke_br_status(br) < 0)
        return PARKE_ERR_DATA;
    return parke_sequence_header_check(sh);
}

int parke_num_body_params(const ParkeSequenceHeader *sh)
{
    if (!(sh->flags & PARKE_SEQ_FLAG_BODY))
        return 0;
    return sh->flags & PARKE_SEQ_FLAG_NECK ? PARKE_BODY_PARAMS : PARKE_BODY_COMPONENTS;
}

/* Parameters before the shading's: pose, AUs, body. */
static int num_before_shade(const ParkeSequenceHeader *sh)
{
    return PARKE_POSE_COMPONENTS + sh->num_aus + parke_num_body_params(sh);
}

/* Parameters before the knots': pose, AUs, body, shading. */
static int num_before_knots(const ParkeSequenceHeader *sh)
{
    return num_before_shade(sh) + (sh->flags & PARKE_SEQ_FLAG_SHADE ? PARKE_SHADE_PARAMS : 0);
}

static int num_knot_params(const ParkeSequenceHeader *sh)
{
    return sh->flags & PARKE_SEQ_FLAG_KNOTS ? 2 * sh->knot_count : 0;
}

int parke_num_params(const ParkeSequenceHeader *sh)
{
    return num_before_knots(sh) + num_knot_params(sh);
}

int32_t *parke_param_ptr(const ParkeSequenceHeader *sh, ParkeQuantParams *q, int i)
{
    int k = i - num_before_knots(sh);   /* knot parameter, when >= 0 */
    if (k >= 0 && (sh->flags & PARKE_SEQ_FLAG_KNOTS))
        return &q->knot[k];
    int c = i - num_before_shade(sh);   /* shading component, when >= 0 */
    if (c >= 0 && (sh->flags & PARKE_SEQ_FLAG_SHADE))
        return &q->shade[c];
    if (i < PARKE_POSE_COMPONENTS)
        return &q->pose[i];
    i -= PARKE_POSE_COMPONENTS;
    return i < sh->num_aus ? &q->au[i] : &q->body[i - sh->num_aus];
}

void parke_param_range(const ParkeSequenceHeader *sh, int i, int32_t *lo, int32_t *hi)
{
    int64_t max, min;
    uint32_t step;
    int b = i - PARKE_POSE_COMPONENTS - sh->num_aus;   /* body component, when >= 0 */
    int c = i - num_before_shade(sh);                  /* shading component, when >= 0 */
    if (i >= num_before_knots(sh) && (sh->flags & PARKE_SEQ_FLAG_KNOTS)) {
        step = sh->knot_step;
        max = PARKE_MAX_BODY_POS;
        min = -max;
    } else if (c >= 0 && (sh->flags & PARKE_SEQ_FLAG_SHADE)) {
        step = sh->shade_step[c < PARKE_SHADE_PARAMS ? c : 0];
        max = shade_max(c);
        min = -max;
    } else if (b >= 0) {
        step = sh->body_step[b < PARKE_BODY_PARAMS ? b : 0];
        max = b == 2 ? PARKE_MAX_BODY_SCALE : PARKE_MAX_BODY_POS;   /* scale, else x or y */
        min = -max;
    } else if (i >= PARKE_POSE_COMPONENTS) {
        step = sh->au_step;
        max = PARKE_MAX_AU_VALUE;
        min = -max;
    } else {
        step = sh->pose_step[i];
        max = i <= PARKE_POSE_ROLL ? PARKE_MAX_ANGLE : i <= PARKE_POSE_TY ? PARKE_MAX_POS :
              PARKE_MAX_SCALE;
        min = i == PARKE_POSE_SCALE ? 1 : -max;
    }
    if (step < 1)
        step = 1;
    *lo = (int32_t)parke_ceil_div(min, step);
    *hi = (int32_t)parke_floor_div(max, step);
}

int parke_quant_params_check(const ParkeSequenceHeader *sh, const ParkeQuantParams *q)
{
    int32_t lo, hi;
    for (int i = 0; i < parke_num_params(sh); i++) {
        int32_t v = *parke_param_ptr(sh, (ParkeQuantParams *)q, i);
        parke_param_range(sh, i, &lo, &hi);
        if (v < lo || v > hi)
            return PARKE_ERR_LIMIT;
    }
    return 0;
}

void parke_dequantise(const ParkeSequenceHeader *sh, const ParkeQuantParams *q,
                      ParkePose *pose, int32_t *au)
{
    if (pose) {
        pose->yaw = q->pose[PARKE_POSE_YAW] * (int32_t)sh->pose_step[PARKE_POSE_YAW];
        pose->pitch = q->pose[PARKE_POSE_PITCH] * (int32_t)sh->pose_step[PARKE_POSE_PITCH];
        pose->roll = q->pose[PARKE_POSE_ROLL] * (int32_t)sh->pose_step[PARKE_POSE_ROLL];
        pose->tx = q->pose[PARKE_POSE_TX] * (int32_t)sh->pose_step[PARKE_POSE_TX];
        pose->ty = q->pose[PARKE_POSE_TY] * (int32_t)sh->pose_step[PARKE_POSE_TY];
        pose->scale = q->pose[PARKE_POSE_SCALE] * (int32_t)sh->pose_step[PARKE_POSE_SCALE];
    }
    if (au)
        for (int i = 0; i < sh->num_aus; i++)
            au[i] = q->au[i] * (int32_t)sh->au_step;
}

static int32_t quant1(const ParkeSequenceHeader *sh, int i, int32_t v)
{
    int32_t lo, hi;
    int b = i - PARKE_POSE_COMPONENTS - sh->num_aus, c = i - num_before_shade(sh);
    int knot = i >= num_before_knots(sh) && (sh->flags & PARKE_SEQ_FLAG_KNOTS);
    uint32_t step = i < PARKE_POSE_COMPONENTS ? sh->pose_step[i] : b < 0 ? sh->au_step :
                    knot ? sh->knot_step :
                    c >= 0 && (sh->flags & PARKE_SEQ_FLAG_SHADE) ? sh->shade_step[c] :
                    sh->body_step[b];
    parke_param_range(sh, i, &lo, &hi);
    int64_t q = parke_round_div(v, step ? step : 1);
    return q < lo ? lo : q > hi ? hi : (int32_t)q;
}

void parke_quantise(const ParkeSequenceHeader *sh, const ParkePose *pose,
                    const int32_t *au, ParkeQuantParams *q)
{
    const int32_t v[PARKE_POSE_COMPONENTS] = {
        pose->yaw, pose->pitch, pose->roll, pose->tx, pose->ty, pose->scale };
    memset(q, 0, sizeof(*q));
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++)
        q->pose[i] = quant1(sh, i, v[i]);
    for (int i = 0; au && i < sh->num_aus; i++)
        q->au[i] = quant1(sh, PARKE_POSE_COMPONENTS + i, au[i]);
}

void parke_dequantise_body(const ParkeSequenceHeader *sh, const ParkeQuantParams *q,
                           int32_t body[PARKE_BODY_PARAMS])
{
    int on = parke_num_body_params(sh);
    for (int i = 0; i < PARKE_BODY_PARAMS; i++)
        body[i] = i < on ? q->body[i] * (int32_t)sh->body_step[i] : 0;
}

void parke_quantise_body(const ParkeSequenceHeader *sh, const int32_t body[PARKE_BODY_PARAMS],
                         ParkeQuantParams *q)
{
    int on = parke_num_body_params(sh);
    for (int i = 0; i < PARKE_BODY_PARAMS; i++)
        q->body[i] = i < on ? quant1(sh, PARKE_POSE_COMPONENTS + sh->num_aus + i, body[i]) : 0;
}

void parke_dequantise_shade(const ParkeSequenceHeader *sh, const ParkeQuantParams *q,
                            int32_t shade[PARKE_SHADE_PARAMS])
{
    int on = (sh->flags & PARKE_SEQ_FLAG_SHADE) != 0;
    for (int i = 0; i < PARKE_SHADE_PARAMS; i++)
        shade[i] = on ? q->shade[i] * (int32_t)sh->shade_step[i] : 0;
}

void parke_quantise_shade(const ParkeSequenceHeader *sh, const int32_t shade[PARKE_SHADE_PARAMS],
                          ParkeQuantParams *q)
{
    int on = (sh->flags & PARKE_SEQ_FLAG_SHADE) != 0;
    for (int i = 0; i < PARKE_SHADE_PARAMS; i++)
        q->shade[i] = on ? quant1(sh, num_before_shade(sh) + i, shade[i]) : 0;
}

int parke_dequantise_knots(const ParkeSequenceHeader *sh, const ParkeQuantParams *q,
                           int32_t knot[PARKE_KNOT_PARAMS])
{
    int n = num_knot_params(sh);
    for (int i = 0; i < PARKE_KNOT_PARAMS; i++)
        knot[i] = i < n ? q->knot[i] * (int32_t)sh->knot_step : 0;
    return n / 2;
}

void parke_quantise_knots(const ParkeSequenceHeader *sh, const int32_t knot[PARKE_KNOT_PARAMS],
                          ParkeQuantParams *q)
{
    int n = num_knot_params(sh);
    for (int i = 0; i < PARKE_KNOT_PARAMS; i++)
        q->knot[i] = i < n ? quant1(sh, num_before_knots(sh) + i, knot[i]) : 0;
}

void parke_interpolate(const ParkeSequenceHeader *sh, const ParkeQuantParams *a,
                       const ParkeQuantParams *b, int k, int n, ParkeQuantParams *out)
{
    ParkeQuantParams r;
    memset(&r, 0, sizeof(r));
    if (n < 1)
        n = 1;
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++)
        r.pose[i] = a->pose[i] + (int32_t)parke_round_div(
            ((int64_t)b->pose[i] - a->pose[i]) * k, n);
    for (int i = 0; i < sh->num_aus; i++)
        r.au[i] = a->au[i] + (int32_t)parke_round_div(((int64_t)b->au[i] - a->au[i]) * k, n);
    for (int i = 0; i < PARKE_BODY_PARAMS; i++)
        r.body[i] = a->body[i] + (int32_t)parke_round_div(((int64_t)b->body[i] - a->body[i]) * k, n);
    for (int i = 0; i < PARKE_SHADE_PARAMS; i++)
        r.shade[i] = a->shade[i] + (int32_t)parke_round_div(
            ((int64_t)b->shade[i] - a->shade[i]) * k, n);
    for (int i = 0; i < PARKE_KNOT_PARAMS; i++)
        r.knot[i] = a->knot[i] + (int32_t)parke_round_div(((int64_t)b->knot[i] - a->knot[i]) * k, n);
    *out = r;
}
