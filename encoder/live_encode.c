#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "container.h"
#include "live_encode.h"
#include "live_patch.h"
#include "syntax.h"

/* At most LID_EVENTS lid jumps in LID_WINDOW frames force coding: a blink
 * is two (shut, open); a lid that flickers (akiyo reading, her eyes 10
 * pixels wide) would otherwise code nearly every frame past the rate
 * control (207 of 276 face frames, 1.4 kbit/s of parameters). */
#define LID_EVENTS 2
#define LID_WINDOW 50

struct ParkeLiveEncoder {
    ParkeLive *lv;
    ParkeStreamWriter *w;
    ParkeLiveEncodeStats st;
    uint64_t au_mask;           /* units sent */
    ParkeRateControl *rc;       /* NULL: none */
    int64_t coded_n;            /* frames given to the writer */
    ParkeLivePatch patch;       /* the mouth's texture patch (live_patch.h) */
    int32_t lid[2];             /* AU45L/R of the last face frame given, -1: none */
    int64_t lid_forced[LID_EVENTS];  /* coded_n of the last lid jumps that forced coding */
    int body;                   /* the stream carries a body motion (seq_flags BODY) */
    int shade;                  /* and the head's shading (seq_flags SHADE) */
    int neck;                   /* and a neck-base offset (seq_flags NECK) */
    int knots;                  /* and body knots (seq_flags KNOTS) */
    const volatile sig_atomic_t *stop;
};

int parke_live_encoder_open(ParkeLiveEncoder **out, const char *input, const char *rate,
                            const ParkeLiveSettings *ls, char *err, size_t errlen)
{
    *out = NULL;
    ParkeLiveSettings s;
    if (ls)
        s = *ls;
    else
        parke_live_default_settings(&s);
    ParkeLiveEncoder *e = calloc(1, sizeof(*e));
    if (!e) {
        snprintf(err, errlen, "out of memory");
        return PARKE_ERR(ENOMEM);
    }
    int ret = parke_live_open(&e->lv, input, rate, &s, err, errlen);
    if (ret < 0) {
        free(e);
        return ret;
    }
    e->st.key_index = -1;
    e->lid[0] = e->lid[1] = -1;
    for (int i = 0; i < LID_EVENTS; i++)
        e->lid_forced[i] = -LID_WINDOW;
    e->au_mask = ~(uint64_t)0;
    const ParkeMediaInfo *mi = parke_live_info(e->lv);
    parke_live_patch_init(&e->patch, PARKE_LIVE_PATCH_BYTES,
                          mi->rate_den ? (double)mi->rate_num / mi->rate_den : 25);
    *out = e;
    return 0;
}

const ParkeMediaInfo *parke_live_encoder_info(const ParkeLiveEncoder *e)
{
    return parke_live_info(e->lv);
}

static void keyframe_input(const ParkeLiveEncoder *e, ParkeStreamInput *in)
{
    const ParkeLiveKeyframe *k = parke_live_keyframe(e->lv);
    const ParkeMediaInfo *mi = parke_live_info(e->lv);
    *in = (ParkeStreamInput){ .generic = k->generic, .specific = k->specific, .keyframe = k->pic,
                              .key_pose = k->pose, .key_au = k->au, .rate_num = mi->rate_num,
                              .rate_den = mi->rate_den };
}

static void count_keyframe(ParkeLiveEncoder *e)
{
    const ParkeLiveKeyframe *k = parke_live_keyframe(e->lv);
    if (e->st.keyframes < PARKE_LIVE_MAX_KEYS_LISTED) {
        e->st.key_list[e->st.keyframes] = k->index;
        e->st.key_reason[e->st.keyframes] = k->reason;
    }
    e->st.keyframes++;
}

static int open_writer(ParkeLiveEncoder *e, const ParkeStreamSettings *ss, ParkePacketFn packet,
                       void *opaque, char *err, size_t errlen)
{
    const ParkeLiveKeyframe *k = parke_live_keyframe(e->lv);
    ParkeStreamInput in;
    keyframe_input(e, &in);
    e->st.key_index = k->index;
    e->st.key_score = k->score;
    count_keyframe(e);
    e->body = (ss->seq_flags & PARKE_SEQ_FLAG_BODY) != 0;
    e->shade = (ss->seq_flags & PARKE_SEQ_FLAG_SHADE) != 0;
    e->neck = (ss->seq_flags & PARKE_SEQ_FLAG_NECK) != 0;
    e->knots = (ss->seq_flags & PARKE_SEQ_FLAG_KNOTS) != 0;
    return parke_stream_writer_open(&e->w, ss, &in, packet, opaque, err, errlen);
}

/* Another person or another scene: the writer sends the new keyframe before
 * this frame (its next group is absolute). */
static int new_keyframe(ParkeLiveEncoder *e, char *err, size_t errlen)
{
    ParkeStreamInput in;
    keyframe_input(e, &in);
    count_keyframe(e);
    parke_live_patch_restart(&e->patch);
    e->lid[0] = e->lid[1] = -1;   /* the next AUs are another model's */
    return parke_stream_writer_new_keyframe(e->w, &in, NULL, err, errlen);
}

/* Every byte of the stream so far, as a file (container header included):
 * what --bitrate counts. */
static uint64_t stream_bytes(const ParkeStreamWriter *w)
{
    const ParkeStreamStats *st = parke_stream_writer_stats(w);
    return PARKE_CONTAINER_HEADER + st->setup_bytes + st->frames_packet_bytes + st->other_bytes;
}

/* A blink lasts 3-5 frames: when a lid jumps (AU45 by a quarter or more
 * between two frames, across half shut) both frames are coded, so that the
 * decoder's interpolation between coded frames neither starts nor ends it
 * early (with every 6th frame coded, grid_bbaf2n's lids went half down two
 * frames before its blink); within the LID_EVENTS budget.  Returns 1 when
 * this frame must be coded. */
static int lid_jump(ParkeLiveEncoder *e, const int32_t *au, int nau)
{
    const int *unit = parke_live_keyframe(e->lv)->eye_unit;
    int jump = 0;
    for (int k = 0; k < 2; k++) {
        int u = unit[k];
        int32_t v = au && u >= 0 && u < nau ? au[u] : -1;
        /* a lid that crosses half shut by a quarter or more */
        jump |= v >= 0 && e->lid[k] >= 0 && abs(v - e->lid[k]) >= 4096 / 4 &&
                (v >= 2048) != (e->lid[k] >= 2048);
        e->lid[k] = v;
    }
    if (!jump || e->coded_n - e->lid_forced[0] < LID_WINDOW)
        return 0;
    memmove(e->lid_forced, e->lid_forced + 1, (LID_EVENTS - 1) * sizeof(e->lid_forced[0]));
    e->lid_forced[LID_EVENTS - 1] = e->coded_n;
    parke_stream_writer_unskip_last(e->w);
    return 1;
}

/* One frame to the writer: pose NULL = no face; body (3), neck (2), shade, knot NULL = 0. */
static int write_frame(ParkeLiveEncoder *e, const ParkePose *pose, const int32_t *au_in, int nau,
                       const int32_t *body, const int32_t *neck, const int32_t *shade,
                       const int32_t *knot)
{
    int32_t au[PARKE_MAX_UNITS] = { 0 };
    for (int u = 0; u < nau && u < PARKE_MAX_UNITS; u++)
        au[u] = !((e->au_mask >> u) & 1) ? 0 : e->rc ? parke_rate_control_au(e->rc, au_in[u])
                                                     : au_in[u];
    ParkeStreamFrame sf = { .au = au };
    if (e->rc)
        sf.flags = parke_rate_control_frame(e->rc, e->coded_n);
    if (lid_jump(e, pose ? au : NULL, pose ? nau : 0))
        sf.flags &= ~(unsigned)PARKE_STREAM_SKIP;
    e->coded_n++;
    if (pose) {
        sf.pose = *pose;
        if (body && e->body)
            memcpy(sf.body, body, PARKE_BODY_COMPONENTS * sizeof(sf.body[0]));
        if (neck && e->neck)
            memcpy(sf.body + PARKE_BODY_COMPONENTS, neck, PARKE_NECK_COMPONENTS * sizeof(sf.body[0]));
        if (shade && e->shade)
            memcpy(sf.shade, shade, sizeof(sf.shade));
        if (knot && e->knots)
            memcpy(sf.knot, knot, sizeof(sf.knot));
    } else {
        sf.flags = PARKE_STREAM_FACE_ABSENT | (sf.flags & PARKE_STREAM_RESYNC);
        sf.lost_reason = PARKE_FACE_LOST_NO_FACE;
    }
    int ret = parke_stream_writer_frame(e->w, &sf);
    if (ret >= 0 && e->rc) {
        const ParkeStreamStats *st = parke_stream_writer_stats(e->w);
        parke_rate_control_update(e->rc, stream_bytes(e->w), st->coded + st->skipped + st->absent);
    }
    return ret;
}

/* The mouth patch: candidates while the window after a keyframe lasts,
 * then the best one goes out, its bytes counted as setup by the rate
 * control. */
static int offer_patch(ParkeLiveEncoder *e, const ParkeLiveFrame *f)
{
    const ParkeLiveKeyframe *k = parke_live_keyframe(e->lv);
    int32_t au[PARKE_MAX_UNITS] = { 0 }, kau[PARKE_MAX_UNITS] = { 0 };
    for (int u = 0; u < f->nau && u < PARKE_MAX_UNITS; u++)
        au[u] = (e->au_mask >> u) & 1 ? f->au[u] : 0;
    for (int u = 0; u < k->nau && u < PARKE_MAX_UNITS; u++)
        kau[u] = k->au[u];
    int ret = parke_live_patch_offer(&e->patch, k->specific, f->index, f->pic, &f->pose, au, &k->pose, kau);
    if (ret <= 0)
        return ret;
    /* sized to what the setup's room has left (rate_control.h) */
    int want = e->patch.bytes;
    e->patch.bytes = e->rc ? parke_rate_control_patch_bytes(e->rc, want) : want;
    uint64_t before = parke_stream_writer_stats(e->w)->setup_bytes;
    char err[160];
    ret = e->patch.bytes > 0 ? parke_live_patch_send(&e->patch, e->w, k->specific, err, sizeof(err))
                             : 0;
    e->patch.bytes = want;
    if (ret < 0)
        return ret;
    uint64_t added = parke_stream_writer_stats(e->w)->setup_bytes - before;
    if (added) {
        e->st.patches++;
        e->st.patch_index = e->patch.index;
    }
    if (e->rc && added)
        parke_rate_control_add_setup(e->rc, added);
    return 0;
}

/* One analysed frame to the writer. */
static int code_frame(ParkeLiveEncoder *e, const ParkeLiveFrame *f)
{
    if (!(f->flags & PARKE_LIVE_FACE)) {
        e->st.absent++;
        return write_frame(e, NULL, f->au, 0, NULL, NULL, NULL, NULL);
    }
    e->st.faces++;
    e->st.refined += f->refined;
    e->st.renders += f->refined ? f->refine.renders : 0;
    int ret = write_frame(e, &f->pose, f->au, f->nau, f->body, f->neck, f->shade, f->knot);
    return ret < 0 ? ret : offer_patch(e, f);
}

/*
 * The frames before the first face, held back (as counts) until there is a
 * keyframe: the first of them shows the keyframe at its own pose and
 * expression (the receiver joins there), the others are face_lost frames that
 * hold that picture.  So every input frame is a frame of the stream.
 */
static int code_before_face(ParkeLiveEncoder *e)
{
    const ParkeLiveKeyframe *k = parke_live_keyframe(e->lv);
    int ret = 0;
    for (int64_t i = 0; i < e->st.before_face && ret >= 0; i++)
        ret = i == 0 ? write_frame(e, &k->pose, k->au, k->nau, NULL, NULL, NULL, NULL)
                     : write_frame(e, NULL, k->au, 0, NULL, NULL, NULL, NULL);
    return ret;
}

int parke_live_encoder_run(ParkeLiveEncoder *e, const ParkeStreamSettings *ss,
                           ParkePacketFn packet, void *opaque, char *err, size_t errlen)
{
    ParkeLiveFrame f;
    int ret;
    for (;;) {
        /* the frames the decoder interpolates need no analysis by synthesis */
        if (e->rc && e->w)
            parke_live_refine_next(e->lv, parke_rate_control_codes(e->rc, e->coded_n));
        if ((ret = e->stop && *e->stop ? PARKE_ERR_EOF : parke_live_next(e->lv, &f, err, errlen)))
            break;
        e->st.frames++;
        e->st.analysis_s += f.t_track + f.t_fit + f.t_refine + f.t_body + f.t_shade;
        if (!e->w && !(f.flags & PARKE_LIVE_KEYFRAME)) {
            e->st.before_face++;
            continue;
        }
        int opened = !e->w;
        if (opened && (ret = open_writer(e, ss, packet, opaque, err, errlen)) < 0)
            return ret;
        if (!opened && (f.flags & PARKE_LIVE_KEYFRAME) &&
            (ret = new_keyframe(e, err, errlen)) < 0)
            return ret;
        if (e->rc && e->coded_n == 0)
            parke_rate_control_set_setup(e->rc, stream_bytes(e->w));
        if (opened && (ret = code_before_face(e)) < 0) {
            snprintf(err, errlen, "frames before the first face: %s", parke_strerror(ret));
            return ret;
        }
        if ((ret = code_frame(e, &f)) < 0) {
            snprintf(err, errlen, "frame %lld: %s", (long long)f.index, parke_strerror(ret));
            return ret;
        }
    }
    if (ret != PARKE_ERR_EOF)
        return ret;
    if (!e->w) {
        snprintf(err, errlen, "no face in %lld frames", (long long)e->st.frames);
        return PARKE_ERR_NOFACE;
    }
    if ((ret = parke_stream_writer_finish(e->w)) < 0)
        snprintf(err, errlen, "%s", parke_strerror(ret));
    return ret;
}

/* The group of an AU by its FACS number: brows 1-4, eyes 5-7 and 41-46,
 * the rest (9-28) the mouth and jaw. */
static const char *au_group(const char *name)
{
    if (strncmp(name, "AU", 2))
        return "";
    int n = atoi(name + 2);
    return n <= 4 ? "brows" : n <= 7 || (n >= 41 && n <= 46) ? "eyes" : "mouth";
}

int parke_live_au_groups(const ParkeModel *m, const char *groups, uint64_t *mask, char *err,
                         size_t errlen)
{
    *mask = 0;
    const char *p = groups;
    while (*p) {
        size_t n = strcspn(p, ",");
        char g[16];
        snprintf(g, sizeof(g), "%.*s", (int)(n < 15 ? n : 15), p);
        int all = !strcmp(g, "all"), known = all || !strcmp(g, "none");
        for (uint32_t u = 0; u < m->nunits && u < PARKE_MAX_UNITS; u++) {
            int in = all || !strcmp(g, au_group(m->units[u].name));
            known |= in;
            *mask |= in ? (uint64_t)1 << u : 0;
        }
        if (!known || n >= 15) {
            snprintf(err, errlen, "--aus: unknown group '%.*s' (mouth, brows, eyes, all, none)",
                     (int)(n < 40 ? n : 40), p);
            return PARKE_ERR(EINVAL);
        }
        p += n + (p[n] == ',');
    }
    return 0;
}

void parke_live_encoder_set_stop(ParkeLiveEncoder *e, const volatile sig_atomic_t *flag)
{
    e->stop = flag;
}

void parke_live_encoder_set_rate(ParkeLiveEncoder *e, ParkeRateControl *rc)
{
    e->rc = rc;
}

void parke_live_encoder_set_patch(ParkeLiveEncoder *e, int bytes)
{
    int32_t min_open = e->patch.min_open;
    int window = e->patch.window;
    parke_live_patch_free(&e->patch);
    parke_live_patch_init(&e->patch, bytes, 25);
    e->patch.min_open = min_open;
    e->patch.window = window;
}

void parke_live_encoder_set_aus(ParkeLiveEncoder *e, uint64_t mask)
{
    e->au_mask = mask;
}

const ParkeStreamWriter *parke_live_encoder_writer(const ParkeLiveEncoder *e)
{
    return e->w;
}

const ParkeLiveEncodeStats *parke_live_encoder_stats(const ParkeLiveEncoder *e)
{
    return &e->st;
}

void parke_live_encoder_close(ParkeLiveEncoder **pe)
{
    ParkeLiveEncoder *e = *pe;
    if (!e)
        return;
    parke_stream_writer_close(&e->w);
    parke_live_patch_free(&e->patch);
    parke_live_close(&e->lv);
    free(e);
    *pe = NULL;
}
