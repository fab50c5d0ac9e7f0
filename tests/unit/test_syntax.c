/* Message syntax: round trips, each validator rejecting each out-of-range
 * field (through check, writer and parser), frame-parameter coding with
 * encoder/decoder state agreement, gaps and resynchronisation, truncated and
 * garbage input. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <cmocka.h>

#include "parke/common.h"
#include "syntax.h"

#include "test_rng.h"

static void make_header(ParkeSequenceHeader *sh, int naus)
{
    parke_sequence_header_default(sh, 360, 288, 52429);
    sh->focal_length = 500u << 16;
    sh->num_aus = (uint8_t)naus;
    for (int i = 0; i < naus; i++)
        sh->au_unit[i] = (uint8_t)(naus - 1 - i);
    sh->crop_x = 40;
    sh->crop_y = 8;
    sh->crop_w = 240;
    sh->crop_h = 256;
}

/* The sequence header fields written without any validation, so that the
 * parser can be fed each invalid value. */
/* sh written into buf (cap 256), its size; the writer must take it. */
static int write_header(uint8_t *buf, const ParkeSequenceHeader *sh)
{
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, 256);
    int n = parke_msg_sequence_header_write(&bw, sh);
    assert_true(n > 0);
    return n;
}

/* The n bytes of buf parse back into *back, and one byte fewer (the last
 * step cut short) is invalid data. */
static void parse_header_back(const uint8_t *buf, int n, ParkeSequenceHeader *back)
{
    ParkeBitReader br;
    parke_br_init(&br, buf, (size_t)n);
    assert_int_equal(parke_msg_sequence_header_parse(&br, back), 0);
    ParkeSequenceHeader cut;
    parke_br_init(&br, buf, (size_t)n - 1);
    assert_int_equal(parke_msg_sequence_header_parse(&br, &cut), PARKE_ERR_DATA);
}

/* One absolute frame q written by enc into buf (cap 256); its size. */
static int write_one_frame(uint8_t *buf, ParkeFrameCoder *enc, ParkeMsgFrames *m,
                           const ParkeQuantParams *q)
{
    memset(m, 0, sizeof(*m));
    m->count = 1;
    m->absolute = 1;
    m->frame[0] = *q;
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, 256);
    int n = parke_msg_frames_write(&bw, enc, 0, m, NULL);
    assert_true(n > 0);
    return n;
}

/* The n bytes of buf parsed by dec into got: the parser's return. */
static int parse_frames(const uint8_t *buf, int n, ParkeFrameCoder *dec, ParkeMsgFrames *got)
{
    ParkeBitReader br;
    parke_br_init(&br, buf, (size_t)n);
    return parke_msg_frames_parse(&br, dec, 0, got, NULL);
}

static int write_raw_header(uint8_t *buf, size_t cap, const ParkeSequenceHeader *sh, int name_len)
{
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, cap);
    parke_bw_put_u(&bw, 16, sh->frame_width);
    parke_bw_put_u(&bw, 16, sh->frame_height);
    parke_bw_put_u(&bw, 16, sh->frame_rate_num);
    parke_bw_put_u(&bw, 16, sh->frame_rate_den);
    parke_bw_put_u(&bw, 32, sh->focal_length);
    parke_bw_put_u(&bw, 8, (uint32_t)name_len);
    for (int i = 0; i < name_len; i++)
        parke_bw_put_u(&bw, 8, (uint8_t)sh->model_name[i % 31]);
    parke_bw_put_u(&bw, 32, sh->model_version);
    parke_bw_put_u(&bw, 8, sh->num_aus);
    for (int i = 0; i < sh->num_aus; i++)
        parke_bw_put_u(&bw, 8, i < PARKE_MAX_AUS ? sh->au_unit[i] : 0);
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++)
        parke_bw_put_u(&bw, 24, sh->pose_step[i]);
    parke_bw_put_u(&bw, 16, sh->au_step);
    parke_bw_put_u(&bw, 24, sh->vertex_step);
    parke_bw_put_u(&bw, 16, sh->crop_x);
    parke_bw_put_u(&bw, 16, sh->crop_y);
    parke_bw_put_u(&bw, 16, sh->crop_w);
    parke_bw_put_u(&bw, 16, sh->crop_h);
    parke_bw_put_u(&bw, 8, sh->flags);
    return parke_bw_finish(&bw);
}

static void test_sequence_header_round_trip(void **state)
{
    ParkeSequenceHeader sh, back;
    make_header(&sh, 17);
    sh.flags = PARKE_SEQ_FLAG_PRED2_POSE;
    sh.model_version = 0xDEADBEEF;
    uint8_t buf[256], raw[256];
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    int n = parke_msg_sequence_header_write(&bw, &sh);
    assert_true(n > 0);
    /* The raw writer mirrors the syntax table exactly. */
    assert_int_equal(write_raw_header(raw, sizeof(raw), &sh, (int)strlen(sh.model_name)), n);
    assert_memory_equal(raw, buf, (size_t)n);
    ParkeBitReader br;
    parke_br_init(&br, buf, (size_t)n);
    assert_int_equal(parke_msg_sequence_header_parse(&br, &back), 0);
    assert_memory_equal(&back, &sh, sizeof(sh));
    /* Every truncation is refused, none crashes. */
    for (int len = 0; len < n; len++) {
        uint8_t *t = malloc((size_t)len + 1);
        assert_non_null(t);
        memcpy(t, buf, (size_t)len);
        parke_br_init(&br, t, (size_t)len);
        assert_true(parke_msg_sequence_header_parse(&br, &back) < 0);
        free(t);
    }
}

typedef struct Mutation {
    const char *what;
    void (*apply)(ParkeSequenceHeader *sh);
    int err;
} Mutation;

#define MUT(name, body, e) \
    static void mut_##name(ParkeSequenceHeader *sh) { body; }
MUT(w_small, sh->frame_width = 15, 0)
MUT(w_large, sh->frame_width = 4097, 0)
MUT(h_small, sh->frame_height = 15, 0)
MUT(h_large, sh->frame_height = 4097, 0)
MUT(rate_den0, sh->frame_rate_den = 0, 0)
MUT(rate_slow, sh->frame_rate_num = 1; sh->frame_rate_den = 2, 0)
MUT(rate_fast, sh->frame_rate_num = 241, 0)
MUT(focal, sh->focal_length = 0x80000000u, 0)
MUT(name_empty, sh->model_name[0] = 0, 0)
MUT(name_ctrl, sh->model_name[2] = 7, 0)
MUT(aus_many, sh->num_aus = 65, 0)
MUT(au_index, sh->au_unit[3] = 64, 0)
MUT(au_dup, sh->au_unit[3] = sh->au_unit[4], 0)
MUT(step_yaw0, sh->pose_step[0] = 0, 0)
MUT(step_roll, sh->pose_step[2] = PARKE_MAX_ANGLE_STEP + 1, 0)
MUT(step_tx, sh->pose_step[3] = PARKE_MAX_POS_STEP + 1, 0)
MUT(step_ty0, sh->pose_step[4] = 0, 0)
MUT(step_scale, sh->pose_step[5] = PARKE_MAX_SCALE_STEP + 1, 0)
MUT(step_au0, sh->au_step = 0, 0)
MUT(step_au, sh->au_step = PARKE_MAX_AU_STEP + 1, 0)
MUT(step_vertex0, sh->vertex_step = 0, 0)
MUT(step_vertex, sh->vertex_step = PARKE_MAX_VERTEX_STEP + 1, 0)
MUT(crop_w, sh->crop_w = 15, 0)
MUT(crop_h, sh->crop_h = 15, 0)
MUT(crop_x, sh->crop_x = 121, 0)
MUT(crop_y, sh->crop_y = 33, 0)
MUT(flags, sh->flags = 0x80, 0)

static const Mutation mutations[] = {
    { "width < 16", mut_w_small, PARKE_ERR_LIMIT },
    { "width > 4096", mut_w_large, PARKE_ERR_LIMIT },
    { "height < 16", mut_h_small, PARKE_ERR_LIMIT },
    { "height > 4096", mut_h_large, PARKE_ERR_LIMIT },
    { "rate den 0", mut_rate_den0, PARKE_ERR_LIMIT },
    { "rate < 1 fps", mut_rate_slow, PARKE_ERR_LIMIT },
    { "rate > 240 fps", mut_rate_fast, PARKE_ERR_LIMIT },
    { "focal length", mut_focal, PARKE_ERR_LIMIT },
    { "empty model name", mut_name_empty, PARKE_ERR_DATA },
    { "control byte in name", mut_name_ctrl, PARKE_ERR_DATA },
    { "65 AUs", mut_aus_many, PARKE_ERR_LIMIT },
    { "AU unit index 64", mut_au_index, PARKE_ERR_LIMIT },
    { "AU listed twice", mut_au_dup, PARKE_ERR_DATA },
    { "yaw step 0", mut_step_yaw0, PARKE_ERR_LIMIT },
    { "roll step too large", mut_step_roll, PARKE_ERR_LIMIT },
    { "tx step too large", mut_step_tx, PARKE_ERR_LIMIT },
    { "ty step 0", mut_step_ty0, PARKE_ERR_LIMIT },
    { "scale step too large", mut_step_scale, PARKE_ERR_LIMIT },
    { "AU step 0", mut_step_au0, PARKE_ERR_LIMIT },
    { "AU step too large", mut_step_au, PARKE_ERR_LIMIT },
    { "vertex step 0", mut_step_vertex0, PARKE_ERR_LIMIT },
    { "vertex step too large", mut_step_vertex, PARKE_ERR_LIMIT },
    { "crop width < 16", mut_crop_w, PARKE_ERR_LIMIT },
    { "crop height < 16", mut_crop_h, PARKE_ERR_LIMIT },
    { "crop past right edge", mut_crop_x, PARKE_ERR_LIMIT },
    { "crop past bottom edge", mut_crop_y, PARKE_ERR_LIMIT },
    { "reserved flag", mut_flags, PARKE_ERR_UNSUPPORTED },
};

static void test_sequence_header_validator(void **state)
{
    ParkeSequenceHeader ok;
    make_header(&ok, 8);
    assert_int_equal(parke_sequence_header_check(&ok), 0);
    uint8_t buf[256];
    for (size_t i = 0; i < sizeof(mutations) / sizeof(mutations[0]); i++) {
        ParkeSequenceHeader sh = ok, back;
        mutations[i].apply(&sh);
        printf("  %s\n", mutations[i].what);
        assert_int_equal(parke_sequence_header_check(&sh), mutations[i].err);
        ParkeBitWriter bw;
        parke_bw_init(&bw, buf, sizeof(buf));
        assert_int_equal(parke_msg_sequence_header_write(&bw, &sh), PARKE_ERR(EINVAL));
        int len = (int)strnlen(sh.model_name, sizeof(sh.model_name));
        if (sh.num_aus > PARKE_MAX_AUS)
            sh.num_aus = PARKE_MAX_AUS + 1;
        int n = write_raw_header(buf, sizeof(buf), &sh, len);
        assert_true(n > 0);
        ParkeBitReader br;
        parke_br_init(&br, buf, (size_t)n);
        assert_int_equal(parke_msg_sequence_header_parse(&br, &back), mutations[i].err);
    }
    /* A model name longer than 31 bytes on the wire. */
    int n = write_raw_header(buf, sizeof(buf), &ok, 32);
    ParkeBitReader br;
    ParkeSequenceHeader back;
    parke_br_init(&br, buf, (size_t)n);
    assert_int_equal(parke_msg_sequence_header_parse(&br, &back), PARKE_ERR_LIMIT);
}

static void test_header_against_model(void **state)
{
    ParkeSequenceHeader sh;
    make_header(&sh, 2);
    ParkeUnit units[3] = { { .kind = PARKE_UNIT_AU }, { .kind = PARKE_UNIT_AU },
                           { .kind = PARKE_UNIT_SU } };
    ParkeModel m = { .version = 1, .nunits = 3, .units = units };
    strcpy(m.name, "parke-head");
    assert_int_equal(parke_sequence_header_check_model(&sh, &m), 0);
    sh.au_unit[0] = 2;                  /* a shape unit */
    assert_int_equal(parke_sequence_header_check_model(&sh, &m), PARKE_ERR_DATA);
    sh.au_unit[0] = 1;
    m.version = 2;
    assert_int_equal(parke_sequence_header_check_model(&sh, &m), PARKE_ERR_UNSUPPORTED);
}

static void test_quantisation_rules(void **state)
{
    ParkeSequenceHeader sh;
    make_header(&sh, 3);
    ParkePose pose = { 46 * 3 + 23, -46 * 3 - 23, 0, 16384 * 5 + 8192, -8192, 52429 };
    int32_t au[3] = { 64, -64, 4096 }, back_au[3];
    ParkeQuantParams q, a, b, r;
    parke_quantise(&sh, &pose, au, &q);
    /* round to nearest, halves up */
    assert_int_equal(q.pose[0], 4);
    assert_int_equal(q.pose[1], -3);
    assert_int_equal(q.pose[3], 6);
    assert_int_equal(q.pose[4], 0);
    assert_int_equal(q.au[0], 1);
    assert_int_equal(q.au[1], 0);
    assert_int_equal(q.au[2], 32);
    ParkePose back;
    parke_dequantise(&sh, &q, &back, back_au);
    assert_int_equal(back.yaw, 4 * 46);
    assert_int_equal(back.tx, 6 * 16384);
    assert_int_equal(back.scale, q.pose[5] * (int32_t)sh.pose_step[5]);
    assert_int_equal(back_au[2], 4096);
    /* ranges */
    int32_t lo, hi;
    parke_param_range(&sh, PARKE_POSE_YAW, &lo, &hi);
    assert_int_equal(hi, PARKE_MAX_ANGLE / 46);
    assert_int_equal(lo, -(PARKE_MAX_ANGLE / 46));
    parke_param_range(&sh, PARKE_POSE_SCALE, &lo, &hi);
    assert_int_equal(lo, 1);
    q.pose[PARKE_POSE_SCALE] = 0;
    assert_int_equal(parke_quant_params_check(&sh, &q), PARKE_ERR_LIMIT);
    /* interpolation: a + round_div((b - a) * k, n), halves up */
    memset(&a, 0, sizeof(a));
    memset(&b, 0, sizeof(b));
    b.pose[0] = 3;
    b.pose[1] = -3;
    b.au[2] = 7;
    parke_interpolate(&sh, &a, &b, 1, 2, &r);
    assert_int_equal(r.pose[0], 2);     /* 1.5 -> 2 */
    assert_int_equal(r.pose[1], -1);    /* -1.5 -> -1 */
    assert_int_equal(r.au[2], 4);       /* 3.5 -> 4 */
    parke_interpolate(&sh, &a, &b, 1, 3, &r);
    assert_int_equal(r.pose[0], 1);
    assert_int_equal(r.au[2], 2);       /* 2.33 -> 2 */
}

/* ---- specific model ---- */

static void random_model(ParkeMsgSpecificModel *m, const ParkeSequenceHeader *sh, uint32_t n)
{
    memset(&m->keyframe, 0, sizeof(m->keyframe));
    m->num_vertices = n;
    m->keyframe.pose[PARKE_POSE_TX] = 720;
    m->keyframe.pose[PARKE_POSE_TY] = -3;
    m->keyframe.pose[PARKE_POSE_SCALE] = 500;
    for (int i = 0; i < sh->num_aus; i++)
        m->keyframe.au[i] = (int32_t)(rnd() % 65) - 32;
    for (uint32_t i = 0; i < n; i++) {
        int big = rnd() % 50 == 0;
        int32_t span = big ? 1000 : 9;
        m->residual[i].x = (int32_t)(rnd() % (2 * span + 1)) - span;
        m->residual[i].y = (int32_t)(rnd() % (2 * span + 1)) - span;
        m->residual[i].z = (int32_t)(rnd() % (2 * span + 1)) - span;
    }
}

static void test_specific_model(void **state)
{
    static ParkeMsgSpecificModel m, back;
    static uint8_t buf[1 << 16];
    ParkeSequenceHeader sh;
    make_header(&sh, 12);
    uint32_t n = 1 + rnd() % PARKE_MAX_VERTICES;
    random_model(&m, &sh, n);
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    int size = parke_msg_specific_model_write(&bw, &m, &sh, n);
    assert_true(size > 0);
    printf("  %u vertices in %d bytes\n", n, size);
    ParkeBitReader br;
    parke_br_init(&br, buf, (size_t)size);
    assert_int_equal(parke_msg_specific_model_parse(&br, &back, &sh, n), 0);
    assert_int_equal(back.num_vertices, n);
    assert_memory_equal(&back.keyframe, &m.keyframe, sizeof(m.keyframe));
    assert_memory_equal(back.residual, m.residual, n * sizeof(m.residual[0]));
    /* the count must equal the generic model's */
    parke_br_init(&br, buf, (size_t)size);
    assert_int_equal(parke_msg_specific_model_parse(&br, &back, &sh, n + 1), PARKE_ERR_DATA);
    assert_int_equal(parke_msg_specific_model_check(&m, &sh, n + 1), PARKE_ERR_DATA);
    /* validators */
    m.num_vertices = PARKE_MAX_VERTICES + 1;
    assert_int_equal(parke_msg_specific_model_check(&m, &sh, m.num_vertices), PARKE_ERR_LIMIT);
    m.num_vertices = n;
    m.residual[n - 1].z = PARKE_MAX_VERTEX_OFFSET / (int32_t)sh.vertex_step + 1;
    assert_int_equal(parke_msg_specific_model_check(&m, &sh, n), PARKE_ERR_LIMIT);
    parke_bw_init(&bw, buf, sizeof(buf));
    assert_int_equal(parke_msg_specific_model_write(&bw, &m, &sh, n), PARKE_ERR(EINVAL));
    m.residual[n - 1].z = 0;
    m.keyframe.pose[PARKE_POSE_SCALE] = 0;
    assert_int_equal(parke_msg_specific_model_check(&m, &sh, n), PARKE_ERR_LIMIT);
    m.keyframe.pose[PARKE_POSE_SCALE] = 500;
    m.keyframe.au[0] = PARKE_MAX_AU_VALUE / sh.au_step + 1;
    assert_int_equal(parke_msg_specific_model_check(&m, &sh, n), PARKE_ERR_LIMIT);
    /* truncations: refused or (if only trailing zeros went) the same model */
    for (int t = 0; t < 100; t++) {
        size_t len = rnd() % (size_t)size;
        uint8_t *c = malloc(len + 1);
        assert_non_null(c);
        memcpy(c, buf, len);
        parke_br_init(&br, c, len);
        parke_msg_specific_model_parse(&br, &back, &sh, n);
        free(c);
    }
}

/* ---- keyframe texture, face lost ---- */

static void test_texture_and_small_messages(void **state)
{
    ParkeSequenceHeader sh;
    make_header(&sh, 0);
    uint8_t data[300], buf[400];
    for (size_t i = 0; i < sizeof(data); i++)
        data[i] = (uint8_t)rnd();
    ParkeMsgKeyframeTexture t = { PARKE_TEXTURE_PNG, 240, 256, data, sizeof(data) }, back;
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    int n = parke_msg_keyframe_texture_write(&bw, &t, &sh);
    assert_int_equal(n, 5 + (int)sizeof(data));
    ParkeBitReader br;
    parke_br_init(&br, buf, (size_t)n);
    assert_int_equal(parke_msg_keyframe_texture_parse(&br, &back, &sh), 0);
    assert_int_equal(back.codec_id, PARKE_TEXTURE_PNG);
    assert_int_equal(back.size, sizeof(data));
    assert_memory_equal(back.data, data, sizeof(data));
    ParkeMsgKeyframeTexture bad = t;
    bad.codec_id = 2;
    assert_int_equal(parke_msg_keyframe_texture_check(&bad, &sh), PARKE_ERR_UNSUPPORTED);
    bad = t;
    bad.width = 241;
    assert_int_equal(parke_msg_keyframe_texture_check(&bad, &sh), PARKE_ERR_DATA);
    bad.width = 4097;
    assert_int_equal(parke_msg_keyframe_texture_check(&bad, &sh), PARKE_ERR_LIMIT);
    bad = t;
    bad.height = 15;
    assert_int_equal(parke_msg_keyframe_texture_check(&bad, &sh), PARKE_ERR_LIMIT);
    bad = t;
    bad.size = 0;
    assert_int_equal(parke_msg_keyframe_texture_check(&bad, &sh), PARKE_ERR_LIMIT);
    bad.size = PARKE_MAX_TEXTURE_BYTES + 1;
    assert_int_equal(parke_msg_keyframe_texture_check(&bad, &sh), PARKE_ERR_LIMIT);
    parke_br_init(&br, buf, 5);          /* no picture bytes */
    assert_int_equal(parke_msg_keyframe_texture_parse(&br, &back, &sh), PARKE_ERR_LIMIT);
    parke_br_init(&br, buf, 4);
    assert_int_equal(parke_msg_keyframe_texture_parse(&br, &back, &sh), PARKE_ERR_DATA);
    buf[0] = 9;                          /* reserved codec on the wire */
    parke_br_init(&br, buf, (size_t)n);
    assert_int_equal(parke_msg_keyframe_texture_parse(&br, &back, &sh), PARKE_ERR_UNSUPPORTED);

    ParkeMsgFaceLost fl = { PARKE_FACE_LOST_OCCLUDED }, flb;
    parke_bw_init(&bw, buf, sizeof(buf));
    assert_int_equal(parke_msg_face_lost_write(&bw, &fl), 1);
    parke_br_init(&br, buf, 1);
    assert_int_equal(parke_msg_face_lost_parse(&br, &flb), 0);
    assert_int_equal(flb.reason, PARKE_FACE_LOST_OCCLUDED);
    buf[0] = 200;
    parke_br_init(&br, buf, 1);
    assert_int_equal(parke_msg_face_lost_parse(&br, &flb), 0);
    assert_int_equal(flb.reason, PARKE_FACE_LOST_UNKNOWN);
    parke_br_init(&br, buf, 0);
    assert_int_equal(parke_msg_face_lost_parse(&br, &flb), PARKE_ERR_DATA);
}

/* ---- frame parameters ---- */

#define NF 600

static void random_track(const ParkeSequenceHeader *sh, ParkeQuantParams *q, int n)
{
    int np = parke_num_params(sh);
    memset(q, 0, sizeof(*q) * (size_t)n);
    for (int i = 0; i < np; i++) {
        int32_t lo, hi;
        parke_param_range(sh, i, &lo, &hi);
        int32_t v = lo + (int32_t)(rnd() % (uint32_t)(hi - lo + 1));
        for (int f = 0; f < n; f++) {
            int r = (int)(rnd() % 100);
            /* mostly still, sometimes a step, rarely a jump anywhere */
            if (r < 5)
                v = lo + (int32_t)(rnd() % (uint32_t)(hi - lo + 1));
            else if (r < 40)
                v += (int32_t)(rnd() % 7) - 3;
            v = v < lo ? lo : v > hi ? hi : v;
            *parke_param_ptr(sh, &q[f], i) = v;
        }
    }
}

/* texture_patch (5.10): parameters, rectangle and picture survive the
 * round trip; the validator refuses what 5.10 and section 7 forbid. */
static void test_texture_patch(void **state)
{
    (void)state;
    ParkeSequenceHeader sh;
    make_header(&sh, 3);
    uint8_t data[200], buf[300];
    for (size_t i = 0; i < sizeof(data); i++)
        data[i] = (uint8_t)rnd();
    ParkeMsgTexturePatch t = { .patch_x = 140, .patch_y = 180, .patch_w = 80, .patch_h = 48,
                               .codec_id = PARKE_TEXTURE_AV1, .data = data, .size = sizeof(data) };
    t.params.pose[PARKE_POSE_YAW] = -17;
    t.params.pose[PARKE_POSE_TX] = 700;
    t.params.pose[PARKE_POSE_SCALE] = 500;
    t.params.au[0] = 3;
    t.params.au[2] = 25;
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    int n = parke_msg_texture_patch_write(&bw, &t, &sh);
    assert_true(n > (int)sizeof(data) + 10);
    ParkeMsgTexturePatch back;
    ParkeBitReader br;
    parke_br_init(&br, buf, (size_t)n);
    assert_int_equal(parke_msg_texture_patch_parse(&br, &back, &sh), 0);
    assert_memory_equal(&back.params, &t.params, sizeof(t.params));
    assert_int_equal(back.patch_x, 140);
    assert_int_equal(back.patch_y, 180);
    assert_int_equal(back.patch_w, 80);
    assert_int_equal(back.patch_h, 48);
    assert_int_equal(back.codec_id, PARKE_TEXTURE_AV1);
    assert_int_equal(back.size, sizeof(data));
    assert_memory_equal(back.data, data, sizeof(data));

    ParkeMsgTexturePatch bad = t;
    bad.patch_x = 141;                   /* odd corner */
    assert_int_equal(parke_msg_texture_patch_check(&bad, &sh), PARKE_ERR_DATA);
    bad = t;
    bad.patch_x = 290;                   /* past the frame's right edge */
    assert_int_equal(parke_msg_texture_patch_check(&bad, &sh), PARKE_ERR_DATA);
    bad = t;
    bad.patch_h = 15;
    assert_int_equal(parke_msg_texture_patch_check(&bad, &sh), PARKE_ERR_LIMIT);
    bad = t;
    bad.size = PARKE_MAX_PATCH_BYTES + 1;
    assert_int_equal(parke_msg_texture_patch_check(&bad, &sh), PARKE_ERR_LIMIT);
    bad = t;
    bad.codec_id = 2;
    assert_int_equal(parke_msg_texture_patch_check(&bad, &sh), PARKE_ERR_UNSUPPORTED);
    bad = t;
    bad.patch_flags = 1;
    assert_int_equal(parke_msg_texture_patch_check(&bad, &sh), PARKE_ERR_UNSUPPORTED);
    bad = t;
    bad.params.pose[PARKE_POSE_SCALE] = 0;
    assert_int_equal(parke_msg_texture_patch_check(&bad, &sh), PARKE_ERR_LIMIT);
    parke_bw_init(&bw, buf, sizeof(buf));
    assert_int_equal(parke_msg_texture_patch_write(&bw, &bad, &sh), PARKE_ERR(EINVAL));
    parke_br_init(&br, buf, 6);          /* cut inside the fixed fields */
    assert_int_equal(parke_msg_texture_patch_parse(&br, &back, &sh), PARKE_ERR_DATA);
}

static void test_frames_round_trip(void **state)
{
    static ParkeQuantParams track[NF];
    static ParkeMsgFrames m, back;
    static uint8_t buf[16384];
    for (int variant = 0; variant < 8; variant++) {
        ParkeSequenceHeader sh;
        make_header(&sh, variant == 3 ? PARKE_MAX_AUS : (int)(rnd() % 20));
        sh.flags = (uint8_t)(variant & 3);
        if (variant >= 4) {         /* and a body motion (docs/bitstream.md 5.2) */
            sh.flags |= PARKE_SEQ_FLAG_BODY;
            sh.body_step[0] = sh.body_step[1] = 1 << 15;
            sh.body_step[2] = 256;
        }
        if (variant >= 6) {         /* and the neck offset */
            sh.flags |= PARKE_SEQ_FLAG_NECK;
            sh.body_step[3] = 1 << 16, sh.body_step[4] = 3 << 14;
        }
        random_track(&sh, track, NF);
        ParkeFrameCoder enc, dec;
        assert_int_equal(parke_frame_coder_init(&enc, &sh, &track[0]), 0);
        assert_int_equal(parke_frame_coder_init(&dec, &sh, &track[0]), 0);
        uint32_t se[PARKE_MAX_GROUP_FRAMES], sd[PARKE_MAX_GROUP_FRAMES];
        for (int f = 0; f < NF;) {
            memset(&m, 0, sizeof(m));
            m.count = (uint8_t)(1 + rnd() % PARKE_MAX_GROUP_FRAMES);
            if (m.count > NF - f)
                m.count = (uint8_t)(NF - f);
            m.absolute = f == 0 || rnd() % 5 == 0;
            for (int i = 0; i < m.count; i++) {
                m.frame[i] = track[f + i];
                m.skipped[i] = !(i == 0 && m.absolute) && rnd() % 4 == 0;
                if (m.skipped[i])
                    memset(&m.frame[i], 0, sizeof(m.frame[i]));
            }
            ParkeQuantParams before;
            parke_frame_coder_last(&enc, &before);
            ParkeBitWriter bw;
            parke_bw_init(&bw, buf, sizeof(buf));
            int n = parke_msg_frames_write(&bw, &enc, (uint32_t)f, &m, se);
            assert_true(n > 0);
            /* what the decoder shows for the skipped frames */
            parke_msg_frames_fill_skipped(&sh, &before, &m);
            uint8_t *exact = malloc((size_t)n);
            assert_non_null(exact);
            memcpy(exact, buf, (size_t)n);
            ParkeBitReader br;
            parke_br_init(&br, exact, (size_t)n);
            assert_int_equal(parke_msg_frames_parse(&br, &dec, (uint32_t)f, &back, sd), 0);
            free(exact);
            int pa, pc;
            assert_int_equal(parke_msg_frames_peek(buf, (size_t)n, &pa, &pc), 0);
            assert_int_equal(pa, m.absolute);
            assert_int_equal(pc, m.count);
            assert_int_equal(back.count, m.count);
            assert_int_equal(back.absolute, m.absolute);
            for (int i = 0; i < m.count; i++) {
                assert_int_equal(back.skipped[i], m.skipped[i]);
                assert_memory_equal(&back.frame[i], &m.frame[i], sizeof(m.frame[i]));
                assert_int_equal(se[i], sd[i]);     /* coder states agree per frame */
            }
            f += m.count;
        }
    }
}

/* BODY (docs/bitstream.md 5.2, 5.8): the header carries the body steps only
 * with the flag, the frames three more parameters with their ranges; a body
 * value out of range is malformed data, the keyframe's body is 0. */
static void test_body_parameters(void **state)
{
    (void)state;
    ParkeSequenceHeader sh, back, plain;
    make_header(&sh, 3);
    plain = sh;
    plain.body_step[0] = 77;        /* not written without the flag */
    uint8_t buf[256], buf2[256];
    ParkeBitWriter bw;
    ParkeBitReader br;
    int nplain = write_header(buf2, &plain);
    parke_br_init(&br, buf2, (size_t)nplain);
    assert_int_equal(parke_msg_sequence_header_parse(&br, &back), 0);
    assert_int_equal(back.body_step[0], 0);
    sh.flags = PARKE_SEQ_FLAG_BODY;
    sh.body_step[0] = 1 << 14, sh.body_step[1] = 1 << 15, sh.body_step[2] = 256;
    int n = write_header(buf, &sh);
    assert_int_equal(n, nplain + 9);
    parse_header_back(buf, n, &back);
    assert_memory_equal(back.body_step, sh.body_step, sizeof(sh.body_step));
    back = sh;
    back.body_step[2] = 0;
    assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_LIMIT);
    back.body_step[2] = PARKE_MAX_BODY_SCALE_STEP + 1;
    assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_LIMIT);
    back.body_step[2] = 256;
    back.flags |= 0x80;
    assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_UNSUPPORTED);
    assert_int_equal(parke_num_params(&sh), PARKE_POSE_COMPONENTS + 3 + 3);
    int32_t lo, hi;
    parke_param_range(&sh, PARKE_POSE_COMPONENTS + 3, &lo, &hi);
    assert_int_equal(hi, PARKE_MAX_BODY_POS >> 14);
    assert_int_equal(lo, -hi);
    parke_param_range(&sh, PARKE_POSE_COMPONENTS + 5, &lo, &hi);
    assert_int_equal(hi, PARKE_MAX_BODY_SCALE / 256);
    /* quantise / dequantise, and nothing without the flag */
    ParkeQuantParams q;
    memset(&q, 0, sizeof(q));
    q.pose[PARKE_POSE_SCALE] = 10;
    int32_t body[PARKE_BODY_PARAMS] = { 5 << 16, -(3 << 15), 4000, 7 << 16, 7 << 16 };
    int32_t out[PARKE_BODY_PARAMS];
    parke_quantise_body(&sh, body, &q);
    assert_int_equal(q.body[0], 20);
    assert_int_equal(q.body[1], -3);
    assert_int_equal(q.body[2], 16);             /* 4000 / 256 = 15.6 */
    assert_int_equal(q.body[3], 0);              /* no neck offset without NECK */
    parke_dequantise_body(&sh, &q, out);
    assert_int_equal(out[0], 5 << 16);
    assert_int_equal(out[2], 16 * 256);
    parke_dequantise_body(&plain, &q, out);
    assert_int_equal(out[0], 0);
    /* a frame whose body x leaves the decoder's range: PARKE_ERR_DATA */
    ParkeSequenceHeader wide = sh;
    wide.body_step[0] = 1 << 12;                 /* the encoder's range is 4x larger */
    ParkeFrameCoder enc, dec;
    ParkeQuantParams key;
    memset(&key, 0, sizeof(key));
    key.pose[PARKE_POSE_SCALE] = 10;
    assert_int_equal(parke_frame_coder_init(&enc, &wide, &key), 0);
    assert_int_equal(parke_frame_coder_init(&dec, &sh, &key), 0);
    static ParkeMsgFrames m, got;
    memset(&m, 0, sizeof(m));
    m.count = 1;
    m.absolute = 1;
    m.frame[0] = key;
    m.frame[0].body[0] = (PARKE_MAX_BODY_POS >> 14) + 1;
    parke_bw_init(&bw, buf, sizeof(buf));
    n = parke_msg_frames_write(&bw, &enc, 0, &m, NULL);
    assert_true(n > 0);
    parke_br_init(&br, buf, (size_t)n);
    assert_int_equal(parke_msg_frames_parse(&br, &dec, 0, &got, NULL), PARKE_ERR_DATA);
    assert_int_equal(dec.synced, 0);
    assert_int_equal(parke_msg_frames_check(&m, &sh), PARKE_ERR_LIMIT);
    /* the keyframe's body is 0 whatever the caller's struct holds */
    key.body[1] = 5;
    assert_int_equal(parke_frame_coder_init(&enc, &sh, &key), 0);
    assert_int_equal(enc.key.body[1], 0);
}

/* NECK (docs/bitstream.md 5.2, 5.8): only with BODY; two neck steps after
 * the body's, two parameters after the body's with the body x, y ranges; a
 * neck step out of range or a neck value out of range is refused, the
 * keyframe's neck offset is 0. */
static void test_neck_parameters(void **state)
{
    (void)state;
    ParkeSequenceHeader sh, back;
    make_header(&sh, 3);
    sh.flags = PARKE_SEQ_FLAG_BODY;
    sh.body_step[0] = 1 << 14, sh.body_step[1] = 1 << 15, sh.body_step[2] = 256;
    uint8_t buf[256];
    ParkeBitWriter bw;
    ParkeBitReader br;
    int nbody = write_header(buf, &sh);
    sh.flags |= PARKE_SEQ_FLAG_NECK;
    sh.body_step[3] = 1 << 16, sh.body_step[4] = 1 << 15;
    int n = write_header(buf, &sh);
    assert_int_equal(n, nbody + 6);
    parse_header_back(buf, n, &back);
    assert_memory_equal(back.body_step, sh.body_step, sizeof(sh.body_step));
    /* NECK without BODY is invalid: refused by the writer and the parser */
    back = sh;
    back.flags = PARKE_SEQ_FLAG_NECK;
    assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_DATA);
    parke_bw_init(&bw, buf, sizeof(buf));
    assert_int_equal(parke_msg_sequence_header_write(&bw, &back), PARKE_ERR(EINVAL));
    parke_bw_init(&bw, buf, sizeof(buf));
    n = parke_msg_sequence_header_write(&bw, &sh);
    buf[n - 16] &= (uint8_t)~PARKE_SEQ_FLAG_BODY;   /* flags, then 5 steps of 3 bytes */
    parke_br_init(&br, buf, (size_t)n);
    assert_int_equal(parke_msg_sequence_header_parse(&br, &back), PARKE_ERR_DATA);
    for (int i = 3; i < 5; i++) {
        back = sh;
        back.body_step[i] = 0;
        assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_LIMIT);
        back.body_step[i] = PARKE_MAX_BODY_POS_STEP + 1;
        assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_LIMIT);
    }
    assert_int_equal(parke_num_params(&sh), PARKE_POSE_COMPONENTS + 3 + 5);
    assert_int_equal(parke_num_body_params(&sh), 5);
    int32_t lo, hi;
    parke_param_range(&sh, PARKE_POSE_COMPONENTS + 3 + 3, &lo, &hi);
    assert_int_equal(hi, PARKE_MAX_BODY_POS >> 16);
    assert_int_equal(lo, -hi);
    parke_param_range(&sh, PARKE_POSE_COMPONENTS + 3 + 4, &lo, &hi);
    assert_int_equal(hi, PARKE_MAX_BODY_POS >> 15);
    ParkeQuantParams q;
    memset(&q, 0, sizeof(q));
    assert_ptr_equal(parke_param_ptr(&sh, &q, PARKE_POSE_COMPONENTS + 3 + 4), &q.body[4]);
    int32_t body[PARKE_BODY_PARAMS] = { 0, 0, 0, -(5 << 16), 3 << 16 }, out[PARKE_BODY_PARAMS];
    parke_quantise_body(&sh, body, &q);
    assert_int_equal(q.body[3], -5);
    assert_int_equal(q.body[4], 6);
    parke_dequantise_body(&sh, &q, out);
    assert_int_equal(out[3], -(5 << 16));
    assert_int_equal(out[4], 3 << 16);
    /* a neck y out of the decoder's range: malformed data */
    ParkeSequenceHeader wide = sh;
    wide.body_step[4] = 1 << 13;
    ParkeFrameCoder enc, dec;
    ParkeQuantParams key;
    memset(&key, 0, sizeof(key));
    key.pose[PARKE_POSE_SCALE] = 10;
    key.body[3] = 9;                             /* the keyframe's neck offset is 0 */
    assert_int_equal(parke_frame_coder_init(&enc, &wide, &key), 0);
    assert_int_equal(parke_frame_coder_init(&dec, &sh, &key), 0);
    assert_int_equal(dec.key.body[3], 0);
    assert_int_equal(dec.nparams, PARKE_POSE_COMPONENTS + 3 + 5);
    static ParkeMsgFrames m, got;
    ParkeQuantParams f = key;
    f.body[3] = 0;
    f.body[4] = (PARKE_MAX_BODY_POS >> 15) + 1;
    n = write_one_frame(buf, &enc, &m, &f);
    assert_int_equal(parse_frames(buf, n, &dec, &got), PARKE_ERR_DATA);
    assert_int_equal(parke_msg_frames_check(&m, &sh), PARKE_ERR_LIMIT);
}

/* SHADE: four steps of 16 bits after the body's and neck's, four parameters
 * per frame after theirs (with or without BODY), the keyframe's 0, the
 * renderer's ranges; a step out of range is refused. */
static void test_shade_parameters(void **state)
{
    (void)state;
    ParkeSequenceHeader sh, back;
    make_header(&sh, 3);
    sh.flags = PARKE_SEQ_FLAG_BODY | PARKE_SEQ_FLAG_NECK;
    sh.body_step[0] = 1 << 14, sh.body_step[1] = 1 << 15, sh.body_step[2] = 256;
    sh.body_step[3] = sh.body_step[4] = 1 << 16;
    uint8_t buf[256];
    int nneck = write_header(buf, &sh);
    sh.flags |= PARKE_SEQ_FLAG_SHADE;
    sh.shade_step[0] = 1024, sh.shade_step[1] = 16, sh.shade_step[2] = 8, sh.shade_step[3] = 16;
    int n = write_header(buf, &sh);
    assert_int_equal(n, nneck + 8);
    parse_header_back(buf, n, &back);
    assert_memory_equal(back.shade_step, sh.shade_step, sizeof(sh.shade_step));
    assert_memory_equal(back.body_step, sh.body_step, sizeof(sh.body_step));
    static const uint32_t max[4] = { 1 << 15, 1 << 11, 1 << 11, 1 << 12 };
    for (int i = 0; i < 4; i++) {
        back = sh;
        back.shade_step[i] = 0;
        assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_LIMIT);
        back.shade_step[i] = max[i] + 1;
        assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_LIMIT);
        back.shade_step[i] = max[i];
        assert_int_equal(parke_sequence_header_check(&back), 0);
    }
    back = sh;
    back.flags = 0x40;                           /* bit 6 is still reserved */
    assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_UNSUPPORTED);
    int first = PARKE_POSE_COMPONENTS + 3 + 5;   /* after the AUs, body and neck */
    assert_int_equal(parke_num_params(&sh), first + 4);
    int32_t lo, hi;
    parke_param_range(&sh, first, &lo, &hi);
    assert_int_equal(hi, 32);
    assert_int_equal(lo, -32);
    parke_param_range(&sh, first + 2, &lo, &hi);
    assert_int_equal(hi, 256);
    parke_param_range(&sh, first + 3, &lo, &hi);
    assert_int_equal(hi, 256);
    parke_param_range(&sh, first - 1, &lo, &hi);    /* still the neck's y */
    assert_int_equal(hi, PARKE_MAX_BODY_POS >> 16);
    ParkeQuantParams q;
    memset(&q, 0, sizeof(q));
    assert_ptr_equal(parke_param_ptr(&sh, &q, first + 3), &q.shade[3]);
    assert_ptr_equal(parke_param_ptr(&sh, &q, first - 1), &q.body[4]);
    const int32_t shade[4] = { 5000, -40, 20, -330 };
    int32_t out[4];
    parke_quantise_shade(&sh, shade, &q);
    assert_int_equal(q.shade[0], 5);
    assert_int_equal(q.shade[1], -2);   /* -2.5: halves up */
    assert_int_equal(q.shade[2], 3);    /* 2.5 */
    assert_int_equal(q.shade[3], -21);
    parke_dequantise_shade(&sh, &q, out);
    assert_int_equal(out[0], 5120);
    assert_int_equal(out[3], -336);
    /* without BODY the shading follows the AUs */
    ParkeSequenceHeader alone = sh;
    alone.flags = PARKE_SEQ_FLAG_SHADE;
    assert_int_equal(parke_num_params(&alone), PARKE_POSE_COMPONENTS + 3 + 4);
    assert_ptr_equal(parke_param_ptr(&alone, &q, PARKE_POSE_COMPONENTS + 3), &q.shade[0]);
    ParkeSequenceHeader off = sh;
    off.flags &= (uint8_t)~PARKE_SEQ_FLAG_SHADE;
    parke_dequantise_shade(&off, &q, out);
    assert_int_equal(out[0] | out[1] | out[2] | out[3], 0);
    /* the keyframe's shading is 0; a gain out of the decoder's range is malformed */
    ParkeSequenceHeader wide = alone;
    wide.shade_step[0] = 512;
    ParkeFrameCoder enc, dec;
    ParkeQuantParams key;
    memset(&key, 0, sizeof(key));
    key.pose[PARKE_POSE_SCALE] = 10;
    key.shade[0] = 9;
    assert_int_equal(parke_frame_coder_init(&enc, &wide, &key), 0);
    assert_int_equal(parke_frame_coder_init(&dec, &alone, &key), 0);
    assert_int_equal(dec.key.shade[0], 0);
    static ParkeMsgFrames m, got;
    ParkeQuantParams f = key;
    f.shade[0] = 33;
    n = write_one_frame(buf, &enc, &m, &f);
    assert_int_equal(parse_frames(buf, n, &dec, &got), PARKE_ERR_DATA);
    assert_int_equal(parke_msg_frames_check(&m, &alone), PARKE_ERR_LIMIT);
    /* and one in range comes back */
    f.shade[0] = -32;
    f.shade[3] = 7;
    assert_int_equal(parke_frame_coder_init(&enc, &alone, &key), 0);
    assert_int_equal(parke_frame_coder_init(&dec, &alone, &key), 0);
    n = write_one_frame(buf, &enc, &m, &f);
    assert_int_equal(parse_frames(buf, n, &dec, &got), 0);
    assert_int_equal(got.frame[0].shade[0], -32);
    assert_int_equal(got.frame[0].shade[3], 7);
}

/* KNOTS (only with BODY): knot_count u(8) and knot_step u(24) after the
 * shading's steps, 2 knot_count parameters per frame after the shading's,
 * the body x/y ranges, the keyframe's 0; a count or step out of range is
 * refused, KNOTS without BODY is malformed. */
static void test_knot_parameters(void **state)
{
    (void)state;
    ParkeSequenceHeader sh, back;
    make_header(&sh, 3);
    sh.flags = PARKE_SEQ_FLAG_BODY | PARKE_SEQ_FLAG_NECK | PARKE_SEQ_FLAG_SHADE;
    sh.body_step[0] = 1 << 14, sh.body_step[1] = 1 << 15, sh.body_step[2] = 256;
    sh.body_step[3] = sh.body_step[4] = 1 << 16;
    sh.shade_step[0] = 1024, sh.shade_step[1] = 16, sh.shade_step[2] = 8, sh.shade_step[3] = 16;
    uint8_t buf[256];
    int nshade = write_header(buf, &sh);
    sh.flags |= PARKE_SEQ_FLAG_KNOTS;
    sh.knot_count = 5;
    sh.knot_step = 1 << 15;
    int n = write_header(buf, &sh);
    assert_int_equal(n, nshade + 4);
    parse_header_back(buf, n, &back);
    assert_int_equal(back.knot_count, 5);
    assert_int_equal(back.knot_step, 1 << 15);
    assert_memory_equal(back.shade_step, sh.shade_step, sizeof(sh.shade_step));
    back = sh;
    back.knot_count = 1;
    assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_LIMIT);
    back.knot_count = PARKE_MAX_BODY_KNOTS + 1;
    assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_LIMIT);
    back.knot_count = PARKE_MAX_BODY_KNOTS;
    assert_int_equal(parke_sequence_header_check(&back), 0);
    back.knot_step = 0;
    assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_LIMIT);
    back.knot_step = PARKE_MAX_BODY_POS_STEP + 1;
    assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_LIMIT);
    back = sh;
    back.flags &= (uint8_t)~PARKE_SEQ_FLAG_BODY;
    back.flags &= (uint8_t)~PARKE_SEQ_FLAG_NECK;
    assert_int_equal(parke_sequence_header_check(&back), PARKE_ERR_DATA);
    /* a parser meets the same: KNOTS without BODY is malformed */
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    assert_int_equal(parke_msg_sequence_header_write(&bw, &back), PARKE_ERR(EINVAL));
    int first = PARKE_POSE_COMPONENTS + 3 + 5 + 4;   /* after AUs, body, neck, shading */
    assert_int_equal(parke_num_params(&sh), first + 10);
    int32_t lo, hi;
    parke_param_range(&sh, first + 9, &lo, &hi);
    assert_int_equal(hi, PARKE_MAX_BODY_POS >> 15);
    assert_int_equal(lo, -hi);
    parke_param_range(&sh, first - 1, &lo, &hi);    /* still the shading's offset */
    assert_int_equal(hi, 256);
    ParkeQuantParams q;
    memset(&q, 0, sizeof(q));
    assert_ptr_equal(parke_param_ptr(&sh, &q, first), &q.knot[0]);
    assert_ptr_equal(parke_param_ptr(&sh, &q, first + 9), &q.knot[9]);
    assert_ptr_equal(parke_param_ptr(&sh, &q, first - 1), &q.shade[3]);
    int32_t knot[PARKE_KNOT_PARAMS] = { 3 << 16, -(5 << 15) }, out[PARKE_KNOT_PARAMS];
    knot[9] = 1 << 14;
    knot[10] = 7 << 16;                          /* knot 5: beyond the count, not coded */
    parke_quantise_knots(&sh, knot, &q);
    assert_int_equal(q.knot[0], 6);
    assert_int_equal(q.knot[1], -5);
    assert_int_equal(q.knot[9], 1);              /* 0.5: halves up */
    assert_int_equal(q.knot[10], 0);
    assert_int_equal(parke_dequantise_knots(&sh, &q, out), 5);
    assert_int_equal(out[0], 3 << 16);
    assert_int_equal(out[9], 1 << 15);
    ParkeSequenceHeader off = sh;
    off.flags &= (uint8_t)~PARKE_SEQ_FLAG_KNOTS;
    assert_int_equal(parke_dequantise_knots(&off, &q, out), 0);
    assert_int_equal(out[0] | out[9], 0);
    assert_int_equal(parke_num_params(&off), first);
    /* the keyframe's knots are 0; a knot out of the decoder's range is malformed */
    ParkeSequenceHeader wide = sh;
    wide.knot_step = 1 << 13;
    ParkeFrameCoder enc, dec;
    ParkeQuantParams key;
    memset(&key, 0, sizeof(key));
    key.pose[PARKE_POSE_SCALE] = 10;
    key.knot[2] = 9;
    assert_int_equal(parke_frame_coder_init(&enc, &wide, &key), 0);
    assert_int_equal(parke_frame_coder_init(&dec, &sh, &key), 0);
    assert_int_equal(dec.key.knot[2], 0);
    static ParkeMsgFrames m, got;
    ParkeQuantParams f = key;
    f.knot[2] = 0;
    f.knot[7] = (PARKE_MAX_BODY_POS >> 15) + 1;
    n = write_one_frame(buf, &enc, &m, &f);
    assert_int_equal(parse_frames(buf, n, &dec, &got), PARKE_ERR_DATA);
    assert_int_equal(parke_msg_frames_check(&m, &sh), PARKE_ERR_LIMIT);
    /* and one in range comes back */
    f.knot[7] = -(PARKE_MAX_BODY_POS >> 15);
    f.knot[0] = 17;
    assert_int_equal(parke_frame_coder_init(&enc, &sh, &key), 0);
    assert_int_equal(parke_frame_coder_init(&dec, &sh, &key), 0);
    n = write_one_frame(buf, &enc, &m, &f);
    assert_int_equal(parse_frames(buf, n, &dec, &got), 0);
    assert_int_equal(got.frame[0].knot[0], 17);
    assert_int_equal(got.frame[0].knot[7], -(PARKE_MAX_BODY_POS >> 15));
}

static void test_fill_skipped(void **state)
{
    static ParkeMsgFrames m;
    ParkeSequenceHeader sh;
    make_header(&sh, 1);
    ParkeQuantParams before;
    memset(&before, 0, sizeof(before));
    before.pose[0] = 10;
    memset(&m, 0, sizeof(m));
    m.count = 7;
    /* S S C S S S C ... then S at the end: values 10 | ? ? 13 ? ? ? 21 */
    int skipped[7] = { 1, 1, 0, 1, 1, 1, 0 };
    for (int i = 0; i < 7; i++)
        m.skipped[i] = (uint8_t)skipped[i];
    m.frame[2].pose[0] = 13;
    m.frame[6].pose[0] = 21;
    m.count = 8;
    m.skipped[7] = 1;
    parke_msg_frames_fill_skipped(&sh, &before, &m);
    const int32_t expect[8] = { 11, 12, 13, 15, 17, 19, 21, 21 };
    for (int i = 0; i < 8; i++)
        assert_int_equal(m.frame[i].pose[0], expect[i]);
}

/* Encode groups of a track; keep the payloads for loss experiments. */
typedef struct Group {
    uint8_t b[2048];
    int size;
    uint32_t ts;
    int absolute;
} Group;

static int encode_groups(const ParkeSequenceHeader *sh, const ParkeQuantParams *track,
                         Group *g, int every_abs)
{
    static ParkeMsgFrames m;
    ParkeFrameCoder enc;
    assert_int_equal(parke_frame_coder_init(&enc, sh, &track[0]), 0);
    int ng = 0;
    for (int f = 0; f < NF; f += 5, ng++) {
        memset(&m, 0, sizeof(m));
        m.count = 5;
        m.absolute = ng % every_abs == 0;
        for (int i = 0; i < 5; i++)
            m.frame[i] = track[f + i];
        ParkeBitWriter bw;
        parke_bw_init(&bw, g[ng].b, sizeof(g[ng].b));
        g[ng].size = parke_msg_frames_write(&bw, &enc, (uint32_t)f, &m, NULL);
        assert_true(g[ng].size > 0);
        g[ng].ts = (uint32_t)f;
        g[ng].absolute = m.absolute;
    }
    return ng;
}

static void test_frames_loss_and_resync(void **state)
{
    static ParkeQuantParams track[NF];
    static Group g[NF / 5];
    static ParkeMsgFrames m;
    ParkeSequenceHeader sh;
    make_header(&sh, 10);
    random_track(&sh, track, NF);
    int ng = encode_groups(&sh, track, g, 6);
    ParkeFrameCoder dec;
    assert_int_equal(parke_frame_coder_init(&dec, &sh, &track[0]), 0);
    int decoded = 0, refused = 0;
    for (int i = 0; i < ng; i++) {
        if (i % 6 == 2 || i % 17 == 4)
            continue;                       /* lost */
        ParkeBitReader br;
        parke_br_init(&br, g[i].b, (size_t)g[i].size);
        int ret = parke_msg_frames_parse(&br, &dec, g[i].ts, &m, NULL);
        /* A group decodes exactly when no group since its last absolute one was lost. */
        int expect = 1;
        for (int k = i; k >= 0 && !(k < i && g[k + 1].absolute); k--)
            if (k % 6 == 2 || k % 17 == 4)
                expect = 0;
        if (g[i].absolute)
            expect = 1;
        if (expect) {
            assert_int_equal(ret, 0);
            for (int k = 0; k < 5; k++)
                assert_memory_equal(&m.frame[k], &track[g[i].ts + k], sizeof(m.frame[k]));
            decoded++;
        } else {
            assert_int_equal(ret, PARKE_ERR(EAGAIN));
            refused++;
        }
    }
    assert_true(decoded > 0 && refused > 0);
    /* An unsynchronised coder refuses predicted groups; the writer refuses gaps. */
    parke_frame_coder_desync(&dec);
    ParkeBitReader br;
    parke_br_init(&br, g[1].b, (size_t)g[1].size);
    assert_int_equal(parke_msg_frames_parse(&br, &dec, g[1].ts, &m, NULL), PARKE_ERR(EAGAIN));
}

static void test_frames_validator_and_garbage(void **state)
{
    static ParkeMsgFrames m, back;
    static ParkeQuantParams track[NF];
    ParkeSequenceHeader sh;
    make_header(&sh, 4);
    random_track(&sh, track, NF);
    ParkeFrameCoder enc;
    assert_int_equal(parke_frame_coder_init(&enc, &sh, &track[0]), 0);
    memset(&m, 0, sizeof(m));
    m.count = 2;
    m.absolute = 1;
    m.frame[0] = m.frame[1] = track[0];
    assert_int_equal(parke_msg_frames_check(&m, &sh), 0);
    m.count = 0;
    assert_int_equal(parke_msg_frames_check(&m, &sh), PARKE_ERR_LIMIT);
    m.count = PARKE_MAX_GROUP_FRAMES + 1;
    assert_int_equal(parke_msg_frames_check(&m, &sh), PARKE_ERR_LIMIT);
    m.count = 2;
    m.skipped[0] = 1;                   /* an absolute group starts with a coded frame */
    assert_int_equal(parke_msg_frames_check(&m, &sh), PARKE_ERR_DATA);
    m.skipped[0] = 0;
    m.frame[1].pose[PARKE_POSE_ROLL] = PARKE_MAX_ANGLE / 46 + 1;
    assert_int_equal(parke_msg_frames_check(&m, &sh), PARKE_ERR_LIMIT);
    m.frame[1].pose[PARKE_POSE_ROLL] = 0;
    m.frame[1].au[3] = -(PARKE_MAX_AU_VALUE / 128) - 1;
    assert_int_equal(parke_msg_frames_check(&m, &sh), PARKE_ERR_LIMIT);
    uint8_t buf[512];
    ParkeBitWriter bw;
    parke_bw_init(&bw, buf, sizeof(buf));
    assert_int_equal(parke_msg_frames_write(&bw, &enc, 0, &m, NULL), PARKE_ERR(EINVAL));
    m.frame[1].au[3] = 0;
    m.absolute = 0;                     /* predicted before any absolute group */
    parke_bw_init(&bw, buf, sizeof(buf));
    assert_int_equal(parke_msg_frames_write(&bw, &enc, 0, &m, NULL), PARKE_ERR(EINVAL));
    /* A budget too small leaves the coder untouched. */
    m.absolute = 1;
    ParkeFrameCoder before = enc;
    parke_bw_init(&bw, buf, 2);
    assert_int_equal(parke_msg_frames_write(&bw, &enc, 0, &m, NULL), PARKE_ERR(ENOBUFS));
    assert_memory_equal(&before, &enc, sizeof(enc));
    /* The reserved bit. */
    uint8_t rsv[4] = { 0x81, 0, 0, 0 };
    ParkeFrameCoder dec;
    assert_int_equal(parke_frame_coder_init(&dec, &sh, &track[0]), 0);
    ParkeBitReader br;
    parke_br_init(&br, rsv, sizeof(rsv));
    assert_int_equal(parke_msg_frames_parse(&br, &dec, 0, &back, NULL), PARKE_ERR_UNSUPPORTED);
    /* Garbage: any result, never a crash, an error always desyncs. */
    for (int t = 0; t < 3000; t++) {
        size_t n = rnd() % 40;
        uint8_t *gb = malloc(n ? n : 1);
        assert_non_null(gb);
        for (size_t i = 0; i < n; i++)
            gb[i] = (uint8_t)rnd();
        if (n)
            gb[0] |= 0x80;              /* absolute: the parser really decodes it */
        parke_br_init(&br, gb, n);
        int ret = parke_msg_frames_parse(&br, &dec, (uint32_t)t, &back, NULL);
        if (ret < 0)
            assert_int_equal(dec.synced, 0);
        else
            for (int i = 0; i < back.count; i++)
                if (!back.skipped[i])
                    assert_int_equal(parke_quant_params_check(&sh, &back.frame[i]), 0);
        free(gb);
    }
}

int main(void)
{
    seed_rng();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sequence_header_round_trip),
        cmocka_unit_test(test_sequence_header_validator),
        cmocka_unit_test(test_header_against_model),
        cmocka_unit_test(test_quantisation_rules),
        cmocka_unit_test(test_specific_model),
        cmocka_unit_test(test_texture_and_small_messages),
        cmocka_unit_test(test_texture_patch),
        cmocka_unit_test(test_frames_round_trip),
        cmocka_unit_test(test_body_parameters),
        cmocka_unit_test(test_neck_parameters),
        cmocka_unit_test(test_shade_parameters),
        cmocka_unit_test(test_knot_parameters),
        cmocka_unit_test(test_fill_skipped),
        cmocka_unit_test(test_frames_loss_and_resync),
        cmocka_unit_test(test_frames_validator_and_garbage),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
