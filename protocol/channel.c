/* The channel simulator (channel.h): a bounded pool of packets in flight,
 * each with the time it is due. */
#include <stdlib.h>
#include <string.h>

#include "channel.h"
#include "parke/common.h"

typedef struct Slot {
    int64_t due, offered_at;
    uint64_t serial;            /* offer order, for the reordering count */
    size_t size;
    uint8_t data[PARKE_CHANNEL_MAX_PACKET];
} Slot;

struct ParkeChannel {
    ParkeChannelSettings s;
    ParkeChannelStats st;
    uint64_t rng;
    Slot *slots;
    int *live, nlive;           /* indices of slots in flight */
    int *free_list, nfree;
    int64_t link_free_us;       /* when the link has sent everything accepted */
    int64_t last_due;           /* latest due time handed out (no-reorder mode) */
    int64_t last_now;
    uint64_t serial, max_serial_out;
    int any_out;
    int ge_bad;
};

void parke_channel_default_settings(ParkeChannelSettings *s)
{
    memset(s, 0, sizeof(*s));
    s->queue_bytes = 16384;
    s->ge_loss_bad = 1.0;
    s->seed = 1;
    s->max_packets = 512;
}

static int prob_ok(double p)
{
    return p >= 0 && p <= 1;
}

static int check_settings(const ParkeChannelSettings *s)
{
    if (s->rate_bps < 0 || s->queue_bytes < 0 || s->delay_us < 0 || s->jitter_us < 0 ||
        s->outage_start_us < 0 || s->outage_us < 0 || !prob_ok(s->loss) || !prob_ok(s->ge_p) ||
        !prob_ok(s->ge_r) || !prob_ok(s->ge_loss_bad) || !prob_ok(s->duplicate) ||
        s->max_packets < 1 || s->max_packets > 65536 || s->delay_us > 3600000000LL ||
        s->jitter_us > 3600000000LL || (s->ge_p > 0 && s->ge_r <= 0))
        return PARKE_ERR(EINVAL);
    return 0;
}

int parke_channel_open(ParkeChannel **out, const ParkeChannelSettings *s)
{
    if (!out || !s)
        return PARKE_ERR(EINVAL);
    *out = NULL;
    if (check_settings(s) < 0)
        return PARKE_ERR(EINVAL);
    ParkeChannel *ch = calloc(1, sizeof(*ch));
    if (!ch)
        return PARKE_ERR(ENOMEM);
    ch->s = *s;
    ch->slots = malloc(sizeof(Slot) * (size_t)s->max_packets);
    ch->live = malloc(sizeof(int) * (size_t)s->max_packets);
    ch->free_list = malloc(sizeof(int) * (size_t)s->max_packets);
    if (!ch->slots || !ch->live || !ch->free_list) {
        parke_channel_close(&ch);
        return PARKE_ERR(ENOMEM);
    }
    for (int i = 0; i < s->max_packets; i++)
        ch->free_list[i] = s->max_packets - 1 - i;
    ch->nfree = s->max_packets;
    /* the seed is hashed, so that seeds n and n + 1 start far apart in the
     * generator's sequence (a plain offset would shift one stream into the
     * other by a few packets) */
    uint64_t z = s->seed ^ 0x6A09E667F3BCC909ull;
    for (int i = 0; i < 2; i++) {
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        z ^= z >> 31;
    }
    ch->rng = z;
    ch->st.delay_min_us = INT64_MAX;
    *out = ch;
    return 0;
}

void parke_channel_close(ParkeChannel **ch)
{
    if (!ch || !*ch)
        return;
    free((*ch)->slots);
    free((*ch)->live);
    free((*ch)->free_list);
    free(*ch);
    *ch = NULL;
}

/* splitmix64: small, fast and good enough for a simulator. */
static double uniform(ParkeChannel *ch)
{
    uint64_t z = (ch->rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

/* Which loss, if any, strikes a packet leaving the link at `depart`.  The
 * random draws happen in a fixed order whatever the outcome, so a change of
 * one probability does not reshuffle the others. */
static int lost_on_link(ParkeChannel *ch, int64_t depart)
{
    double u_loss = uniform(ch), u_ge = uniform(ch), u_bad = uniform(ch);
    if (ch->s.ge_p > 0)
        ch->ge_bad = ch->ge_bad ? u_ge >= ch->s.ge_r : u_ge < ch->s.ge_p;
    if (ch->s.outage_us > 0 && depart >= ch->s.outage_start_us &&
        depart < ch->s.outage_start_us + ch->s.outage_us) {
        ch->st.lost_outage++;
        return 1;
    }
    if (ch->s.ge_p > 0 && ch->ge_bad && u_bad < ch->s.ge_loss_bad) {
        ch->st.lost_burst++;
        return 1;
    }
    if (u_loss < ch->s.loss) {
        ch->st.lost_random++;
        return 1;
    }
    return 0;
}

static void put_copy(ParkeChannel *ch, int64_t now, int64_t arrive, const uint8_t *data,
                     size_t size)
{
    int64_t due = arrive;
    if (ch->s.jitter_us > 0)
        due += (int64_t)(uniform(ch) * (double)(ch->s.jitter_us + 1));
    if (!ch->s.reorder) {
        if (due < ch->last_due)
            due = ch->last_due;
        ch->last_due = due;
    }
    if (ch->nfree == 0) {
        ch->st.dropped_full++;
        return;
    }
    int i = ch->free_list[--ch->nfree];
    Slot *sl = &ch->slots[i];
    sl->due = due;
    sl->offered_at = now;
    sl->serial = ch->serial;
    sl->size = size;
    memcpy(sl->data, data, size);
    ch->live[ch->nlive++] = i;
}

/* Bytes still waiting for the link at time now. */
static int64_t backlog_bytes(const ParkeChannel *ch, int64_t now)
{
    if (ch->s.rate_bps <= 0 || ch->link_free_us <= now)
        return 0;
    return (ch->link_free_us - now) * ch->s.rate_bps / 8000000;
}

int parke_channel_send(ParkeChannel *ch, int64_t now_us, const uint8_t *data, size_t size)
{
    if (!ch || !data || size == 0 || size > PARKE_CHANNEL_MAX_PACKET)
        return PARKE_ERR(EINVAL);
    if (now_us < ch->last_now)
        now_us = ch->last_now;      /* the clock does not run backwards */
    ch->last_now = now_us;
    ch->st.offered++;
    ch->st.offered_bytes += size;
    int64_t backlog = backlog_bytes(ch, now_us);
    if ((ch->s.queue_bytes > 0 && backlog + (int64_t)size > ch->s.queue_bytes) ||
        ch->nfree == 0) {
        if (ch->nfree == 0)
            ch->st.dropped_full++;
        else
            ch->st.dropped_queue++;
        return 1;
    }
    if (backlog + (int64_t)size > ch->st.max_backlog_bytes)
        ch->st.max_backlog_bytes = backlog + (int64_t)size;
    int64_t depart = now_us;
    if (ch->s.rate_bps > 0) {
        int64_t start = ch->link_free_us > now_us ? ch->link_free_us : now_us;
        depart = start + ((int64_t)size * 8000000 + ch->s.rate_bps - 1) / ch->s.rate_bps;
        ch->link_free_us = depart;
    }
    ch->serial++;
    double u_dup = uniform(ch);
    if (lost_on_link(ch, depart))
        return 0;
    put_copy(ch, now_us, depart + ch->s.delay_us, data, size);
    if (u_dup < ch->s.duplicate) {
        ch->st.duplicated++;
        put_copy(ch, now_us, depart + ch->s.delay_us, data, size);
    }
    return 0;
}

/* Index in live[] of the copy due first (ties: offer order), or -1. */
static int first_due(const ParkeChannel *ch)
{
    int best = -1;
    for (int k = 0; k < ch->nlive; k++) {
        const Slot *a = &ch->slots[ch->live[k]];
        if (best < 0) {
            best = k;
            continue;
        }
        const Slot *b = &ch->slots[ch->live[best]];
        if (a->due < b->due || (a->due == b->due && a->serial < b->serial))
            best = k;
    }
    return best;
}

int64_t parke_channel_next(const ParkeChannel *ch)
{
    int k = ch ? first_due(ch) : -1;
    return k < 0 ? INT64_MAX : ch->slots[ch->live[k]].due;
}

int parke_channel_pending(const ParkeChannel *ch)
{
    return ch ? ch->nlive : 0;
}

int parke_channel_recv(ParkeChannel *ch, int64_t now_us, uint8_t *buf, size_t cap, int64_t *when)
{
    if (!ch || !buf)
        return PARKE_ERR(EINVAL);
    int k = first_due(ch);
    if (k < 0 || ch->slots[ch->live[k]].due > now_us)
        return 0;
    int i = ch->live[k];
    Slot *sl = &ch->slots[i];
    if (sl->size > cap)
        return PARKE_ERR(EINVAL);
    memcpy(buf, sl->data, sl->size);
    if (when)
        *when = sl->due;
    ch->live[k] = ch->live[--ch->nlive];
    ch->free_list[ch->nfree++] = i;
    ParkeChannelStats *st = &ch->st;
    st->delivered++;
    st->delivered_bytes += sl->size;
    int64_t d = sl->due - sl->offered_at;
    st->delay_sum_us += d;
    st->delay_min_us = d < st->delay_min_us ? d : st->delay_min_us;
    st->delay_max_us = d > st->delay_max_us ? d : st->delay_max_us;
    if (ch->any_out && sl->serial < ch->max_serial_out)
        st->reordered++;
    if (!ch->any_out || sl->serial > ch->max_serial_out)
        ch->max_serial_out = sl->serial;
    ch->any_out = 1;
    return (int)sl->size;
}

const ParkeChannelStats *parke_channel_stats(const ParkeChannel *ch)
{
    return ch ? &ch->st : NULL;
}
