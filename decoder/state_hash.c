#include <string.h>

#include "state_hash.h"

typedef struct Hash {
    uint64_t h;
} Hash;

static void put_bytes(Hash *h, const void *p, size_t n)
{
    const uint8_t *b = p;
    for (size_t i = 0; i < n; i++) {
        h->h ^= b[i];
        h->h *= 0x100000001b3ull;
    }
}

/* Fields go in little-endian byte order whatever the machine's. */
static void put32(Hash *h, uint32_t v)
{
    uint8_t b[4] = { (uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24) };
    put_bytes(h, b, 4);
}

static void put_header(Hash *h, const ParkeSequenceHeader *sh)
{
    put32(h, sh->frame_width);
    put32(h, sh->frame_height);
    put32(h, sh->frame_rate_num);
    put32(h, sh->frame_rate_den);
    put32(h, sh->focal_length);
    put_bytes(h, sh->model_name, strnlen(sh->model_name, sizeof(sh->model_name)));
    put32(h, sh->model_version);
    put32(h, sh->num_aus);
    put_bytes(h, sh->au_unit, sh->num_aus);
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++)
        put32(h, sh->pose_step[i]);
    put32(h, sh->au_step);
    put32(h, sh->vertex_step);
    put32(h, sh->crop_x);
    put32(h, sh->crop_y);
    put32(h, sh->crop_w);
    put32(h, sh->crop_h);
    put32(h, sh->flags);
}

static void put_params(Hash *h, const ParkeQuantParams *q, int nau)
{
    for (int i = 0; i < PARKE_POSE_COMPONENTS; i++)
        put32(h, (uint32_t)q->pose[i]);
    for (int i = 0; i < nau; i++)
        put32(h, (uint32_t)q->au[i]);
}

static void put_sint_ctx(Hash *h, const ParkeSintCtx *c)
{
    for (int i = 0; i < 2; i++)
        put32(h, c->zero[i]);
    for (int i = 0; i < 3; i++)
        put32(h, c->sign[i]);
    for (int i = 0; i < PARKE_SINT_PREFIX_CTX; i++)
        put32(h, c->prefix[i]);
}

static void put_coder(Hash *h, const ParkeFrameCoder *fc)
{
    put_params(h, &fc->key, fc->sh.num_aus);
    put32(h, (uint32_t)fc->nparams);
    put32(h, (uint32_t)fc->synced);
    put32(h, fc->next_timestamp);
    put32(h, (uint32_t)fc->ncoded);
    for (int i = 0; i < fc->nparams && i < PARKE_MAX_PARAMS; i++) {
        put32(h, (uint32_t)fc->prev[i]);
        put32(h, (uint32_t)fc->prev2[i]);
        put32(h, (uint32_t)fc->last_res[i]);
        put_sint_ctx(h, &fc->ctx[i]);
    }
    put32(h, fc->skip_ctx[0]);
    put32(h, fc->skip_ctx[1]);
    put32(h, (uint32_t)fc->last_skipped);
}

uint64_t parke_receiver_state_hash(const ParkeReceiverState *st)
{
    Hash h = { 0xcbf29ce484222325ull };
    if (!st || !st->sh || !st->specific || !st->fc)
        return 0;
    put_header(&h, st->sh);
    put32(&h, st->specific->nverts);
    for (uint32_t v = 0; v < st->specific->nverts; v++) {
        put32(&h, (uint32_t)st->specific->verts[v].x);
        put32(&h, (uint32_t)st->specific->verts[v].y);
        put32(&h, (uint32_t)st->specific->verts[v].z);
    }
    if (st->keyframe_md5)
        put_bytes(&h, st->keyframe_md5, 16);
    put_coder(&h, st->fc);
    if (st->shown)
        put_params(&h, st->shown, st->sh->num_aus);
    put32(&h, st->rc_state);
    return h.h ? h.h : 1;
}
