/* Repetition of the setup and end_of_stream packets (protect.h).  Waiting
 * copies live in a ring in the order they were scheduled; with a fixed
 * spacing that is the order they fall due, except that a third copy
 * rescheduled by a late poll may wait behind a younger second copy (it
 * then goes out with it, a little late). */
#include <stdlib.h>
#include <string.h>

#include "parke/common.h"
#include "protect.h"
#include "syntax.h"

typedef struct Copy {
    int64_t due;
    int left;                   /* copies still to send after this one */
    size_t size;
    uint8_t data[PARKE_PACKET_MAX];
} Copy;

struct ParkeProtect {
    ParkeProtectSettings s;
    ParkeProtectStats st;
    ParkeProtectOutFn fn;
    void *opaque;
    Copy *ring;
    int head, count;
    int64_t paced_until;        /* the paced copies use the link until then */
};

void parke_protect_default_settings(ParkeProtectSettings *s)
{
    s->copies = 2;
    s->eos_copies = 3;
    s->absolute_copies = 2;
    s->spacing_us = 300000;
    s->max_held = 256;
    s->copy_rate_bps = 0;
}

int parke_protect_open(ParkeProtect **out, const ParkeProtectSettings *s, ParkeProtectOutFn fn,
                       void *opaque)
{
    if (!out || !s || !fn || s->copies < 1 || s->copies > 8 || s->eos_copies < 1 ||
        s->eos_copies > 8 || s->absolute_copies < 1 || s->absolute_copies > 8 || s->spacing_us < 0 || s->spacing_us > 60000000 || s->max_held < 1 ||
        s->max_held > 4096 || s->copy_rate_bps < 0)
        return PARKE_ERR(EINVAL);
    ParkeProtect *p = calloc(1, sizeof(*p));
    if (!p || !(p->ring = malloc(sizeof(Copy) * (size_t)s->max_held))) {
        free(p);
        *out = NULL;
        return PARKE_ERR(ENOMEM);
    }
    p->s = *s;
    p->fn = fn;
    p->opaque = opaque;
    *out = p;
    return 0;
}

void parke_protect_close(ParkeProtect **p)
{
    if (!p || !*p)
        return;
    free((*p)->ring);
    free(*p);
    *p = NULL;
}

static int copies_for(const ParkeProtect *p, unsigned type)
{
    switch (type) {
    case PARKE_PKT_SEQUENCE_HEADER:
    case PARKE_PKT_SPECIFIC_MODEL:
    case PARKE_PKT_KEYFRAME_TEXTURE: return p->s.copies;
    case PARKE_PKT_END_OF_STREAM: return p->s.eos_copies;
    default: return 1;
    }
}

static void schedule(ParkeProtect *p, int64_t due, int left, const uint8_t *packet, size_t size)
{
    if (p->count == p->s.max_held) {
        p->st.dropped++;
        return;
    }
    ParkePacketHeader h;
    if (p->s.copy_rate_bps > 0 && parke_packet_peek(packet, size, &h) > 0 &&
        h.type != PARKE_PKT_END_OF_STREAM) {
        if (due < p->paced_until)
            due = p->paced_until;
        p->paced_until = due + (int64_t)size * 8000000 / p->s.copy_rate_bps;
    }
    Copy *c = &p->ring[(p->head + p->count++) % p->s.max_held];
    c->due = due;
    c->left = left;
    c->size = size;
    memcpy(c->data, packet, size);
}

int parke_protect_packet(ParkeProtect *p, int64_t now_us, const uint8_t *packet, size_t size)
{
    if (!p || !packet)
        return PARKE_ERR(EINVAL);
    ParkePacketHeader h;
    int n = parke_packet_peek(packet, size, &h);
    if (n < 0 || (size_t)n != size)
        return PARKE_ERR_DATA;
    int ret = parke_protect_poll(p, now_us);
    if (ret < 0)
        return ret;
    p->st.packets++;
    int copies = copies_for(p, h.type);
    if (copies > 1)
        schedule(p, now_us + p->s.spacing_us, copies - 2, packet, size);
    ret = p->fn(p->opaque, packet, size);
    int absolute = 0, count;
    if (h.type == PARKE_PKT_FRAMES && !(h.flags & PARKE_PKT_FLAG_FRAG) &&
        parke_msg_frames_peek(packet + PARKE_PACKET_HEADER, h.payload_length, &absolute,
                              &count) < 0)
        absolute = 0;
    for (int k = 1; absolute && k < p->s.absolute_copies && ret >= 0; k++) {
        p->st.repeats++;
        ret = p->fn(p->opaque, packet, size);
    }
    return ret;
}

/* Send the copy at the head; reschedule it when more remain. */
static int send_head(ParkeProtect *p)
{
    Copy c = p->ring[p->head];
    p->head = (p->head + 1) % p->s.max_held;
    p->count--;
    p->st.repeats++;
    if (c.left > 0)
        schedule(p, c.due + p->s.spacing_us, c.left - 1, c.data, c.size);
    return p->fn(p->opaque, c.data, c.size);
}

int parke_protect_poll(ParkeProtect *p, int64_t now_us)
{
    if (!p)
        return PARKE_ERR(EINVAL);
    while (p->count && p->ring[p->head].due <= now_us) {
        int ret = send_head(p);
        if (ret < 0)
            return ret;
    }
    return 0;
}

int64_t parke_protect_next(const ParkeProtect *p)
{
    return p && p->count ? p->ring[p->head].due : INT64_MAX;
}

int parke_protect_flush(ParkeProtect *p)
{
    if (!p)
        return PARKE_ERR(EINVAL);
    while (p->count) {
        int ret = send_head(p);
        if (ret < 0)
            return ret;
    }
    return 0;
}

const ParkeProtectStats *parke_protect_stats(const ParkeProtect *p)
{
    return p ? &p->st : NULL;
}
