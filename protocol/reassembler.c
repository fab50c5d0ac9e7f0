/*
 * Reassembly of fragmented messages.  A message is named by its stream,
 * type and the sequence number of its first fragment (seq - frag_index), so
 * fragments may arrive in any order and interleaved with other packets.
 * Memory is bounded by max_partials * max_message_size: a new message that
 * finds every slot taken evicts the one that has waited longest, and any
 * partial that received nothing during the last max_age pushes is dropped.
 * Age counts pushed packets, not sequence numbers, because sequence numbers
 * of different streams are unrelated.
 */
#include <stdlib.h>
#include <string.h>

#include "parke/common.h"
#include "packet.h"

#define RECENT 16

typedef struct Partial {
    int used;
    uint8_t type, stream_id;
    uint16_t first_seq;
    uint64_t newest;        /* push counter at its newest fragment */
    uint16_t count, received;
    uint32_t timestamp;
    size_t last_len;
    uint8_t *have;          /* one byte per fragment */
    uint8_t *data;          /* count * PARKE_FRAG_MAX_PAYLOAD bytes */
} Partial;

typedef struct Recent {
    int used;
    uint8_t type, stream_id;
    uint16_t first_seq, count;
} Recent;

struct ParkeReassembler {
    ParkeReassemblerSettings s;
    Partial *part;
    Recent recent[RECENT];
    int next_recent;
    uint8_t *out;           /* the last complete message handed out */
    uint64_t pushes;
    ParkeReassemblerStats stats;
};

void parke_reassembler_default_settings(ParkeReassemblerSettings *s)
{
    s->max_message_size = 1u << 20;
    s->max_partials = 4;
    s->max_age = 2048;
}

int parke_reassembler_open(ParkeReassembler **out, const ParkeReassemblerSettings *s)
{
    ParkeReassemblerSettings def;
    if (!out)
        return PARKE_ERR(EINVAL);
    *out = NULL;
    if (!s) {
        parke_reassembler_default_settings(&def);
        s = &def;
    }
    if (s->max_message_size < 1 || s->max_message_size > PARKE_REASM_MAX_MESSAGE ||
        s->max_partials < 1 || s->max_partials > PARKE_REASM_MAX_PARTIALS ||
        s->max_age < 1 || s->max_age > 32767)
        return PARKE_ERR(EINVAL);
    ParkeReassembler *r = calloc(1, sizeof(*r));
    if (!r)
        return PARKE_ERR(ENOMEM);
    r->s = *s;
    r->part = calloc((size_t)s->max_partials, sizeof(*r->part));
    if (!r->part) {
        free(r);
        return PARKE_ERR(ENOMEM);
    }
    *out = r;
    return 0;
}

static void drop(Partial *p)
{
    free(p->have);
    free(p->data);
    memset(p, 0, sizeof(*p));
}

void parke_reassembler_close(ParkeReassembler **pr)
{
    if (!pr || !*pr)
        return;
    ParkeReassembler *r = *pr;
    for (int i = 0; i < r->s.max_partials; i++)
        drop(&r->part[i]);
    free(r->part);
    free(r->out);
    free(r);
    *pr = NULL;
}

int parke_reassembler_partials(const ParkeReassembler *r)
{
    int n = 0;
    for (int i = 0; i < r->s.max_partials; i++)
        n += r->part[i].used;
    return n;
}

const ParkeReassemblerStats *parke_reassembler_stats(const ParkeReassembler *r)
{
    return &r->stats;
}

static void evict_stale(ParkeReassembler *r)
{
    for (int i = 0; i < r->s.max_partials; i++) {
        Partial *p = &r->part[i];
        if (p->used && r->pushes - p->newest > (uint64_t)r->s.max_age) {
            drop(p);
            r->stats.evicted++;
        }
    }
}

static int is_recent(const ParkeReassembler *r, const ParkePacketHeader *h, uint16_t first)
{
    for (int i = 0; i < RECENT; i++) {
        const Recent *c = &r->recent[i];
        if (c->used && c->type == h->type && c->stream_id == h->stream_id &&
            c->first_seq == first && c->count == h->frag_count)
            return 1;
    }
    return 0;
}

static Partial *find(ParkeReassembler *r, const ParkePacketHeader *h, uint16_t first)
{
    for (int i = 0; i < r->s.max_partials; i++) {
        Partial *p = &r->part[i];
        if (p->used && p->type == h->type && p->stream_id == h->stream_id &&
            p->first_seq == first)
            return p;
    }
    return NULL;
}

/* A free slot, or the one whose newest fragment is oldest. */
static Partial *take_slot(ParkeReassembler *r)
{
    Partial *oldest = NULL;
    for (int i = 0; i < r->s.max_partials; i++) {
        Partial *p = &r->part[i];
        if (!p->used)
            return p;
        if (!oldest || p->newest < oldest->newest)
            oldest = p;
    }
    drop(oldest);
    r->stats.evicted++;
    return oldest;
}

static int start(ParkeReassembler *r, Partial *p, const ParkePacketHeader *h, uint16_t first)
{
    p->have = calloc(h->frag_count, 1);
    p->data = malloc((size_t)h->frag_count * PARKE_FRAG_MAX_PAYLOAD);
    if (!p->have || !p->data) {
        drop(p);
        return PARKE_ERR(ENOMEM);
    }
    p->used = 1;
    p->type = h->type;
    p->stream_id = h->stream_id;
    p->first_seq = first;
    p->newest = r->pushes;
    p->count = h->frag_count;
    p->timestamp = h->timestamp;
    return 0;
}

static void complete(ParkeReassembler *r, Partial *p, ParkeMessage *out)
{
    Recent *c = &r->recent[r->next_recent];
    r->next_recent = (r->next_recent + 1) % RECENT;
    *c = (Recent){ 1, p->type, p->stream_id, p->first_seq, p->count };
    out->type = p->type;
    out->stream_id = p->stream_id;
    out->seq = p->first_seq;
    out->timestamp = p->timestamp;
    out->size = (size_t)(p->count - 1) * PARKE_FRAG_MAX_PAYLOAD + p->last_len;
    r->out = p->data;
    out->data = r->out;
    p->data = NULL;
    drop(p);
    r->stats.messages++;
}

static int push_fragment(ParkeReassembler *r, const ParkePacketHeader *h,
                         const uint8_t *payload, ParkeMessage *out)
{
    uint16_t first = (uint16_t)(h->seq - h->frag_index);
    size_t min_size = (size_t)(h->frag_count - 1) * PARKE_FRAG_MAX_PAYLOAD + 1;
    if (min_size > r->s.max_message_size) {
        r->stats.rejected++;
        return PARKE_ERR_LIMIT;
    }
    if (is_recent(r, h, first)) {
        r->stats.duplicates++;
        return 0;
    }
    Partial *p = find(r, h, first);
    if (p && (p->count != h->frag_count || p->timestamp != h->timestamp)) {
        drop(p);
        r->stats.rejected++;
        return PARKE_ERR_DATA;
    }
    if (!p) {
        p = take_slot(r);
        int ret = start(r, p, h, first);
        if (ret < 0)
            return ret;
    }
    if (p->have[h->frag_index]) {
        r->stats.duplicates++;
        return 0;
    }
    p->have[h->frag_index] = 1;
    p->received++;
    p->newest = r->pushes;
    memcpy(p->data + (size_t)h->frag_index * PARKE_FRAG_MAX_PAYLOAD, payload,
           h->payload_length);
    if (h->frag_index + 1 == h->frag_count)
        p->last_len = h->payload_length;
    r->stats.fragments++;
    if (p->received < p->count)
        return 0;
    if ((size_t)(p->count - 1) * PARKE_FRAG_MAX_PAYLOAD + p->last_len > r->s.max_message_size) {
        drop(p);
        r->stats.rejected++;
        return PARKE_ERR_LIMIT;
    }
    complete(r, p, out);
    return 1;
}

int parke_reassembler_push(ParkeReassembler *r, const ParkePacketHeader *h,
                           const uint8_t *payload, ParkeMessage *out)
{
    if (!r || !h || !out || (h->payload_length && !payload))
        return PARKE_ERR(EINVAL);
    int ret = parke_packet_header_check(h);
    if (ret < 0)
        return ret;
    free(r->out);
    r->out = NULL;
    r->pushes++;
    evict_stale(r);
    if (!(h->flags & PARKE_PKT_FLAG_FRAG)) {
        if (h->payload_length > r->s.max_message_size) {
            r->stats.rejected++;
            return PARKE_ERR_LIMIT;
        }
        out->type = h->type;
        out->stream_id = h->stream_id;
        out->seq = h->seq;
        out->timestamp = h->timestamp;
        out->data = payload;
        out->size = h->payload_length;
        r->stats.messages++;
        return 1;
    }
    return push_fragment(r, h, payload, out);
}
