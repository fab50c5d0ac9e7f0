/* The jitter buffer (jitter.h): held packets in a small slot array, the
 * history of seq values as a ring indexed by seq. */
#include <stdlib.h>
#include <string.h>

#include "jitter.h"
#include "parke/common.h"

#define LATE_MAX 8

typedef struct Held {
    uint16_t seq;
    int64_t arrived;
    size_t size;
    uint8_t data[PARKE_PACKET_MAX];
} Held;

struct ParkeJitter {
    ParkeJitterSettings s;
    ParkeJitterStats st;
    Held *held;
    int nheld;
    Held late[LATE_MAX];        /* late copies to hand out first */
    int nlate;
    int started;
    int pass_setup;
    uint16_t next_seq;          /* the seq to hand out next */
    uint16_t hist_seq[PARKE_JITTER_HISTORY];
    uint8_t hist_have[PARKE_JITTER_HISTORY];   /* 1: seq hist_seq arrived */
};

void parke_jitter_default_settings(ParkeJitterSettings *s)
{
    s->wait_us = 100000;
    s->max_packets = 64;
}

int parke_jitter_open(ParkeJitter **out, const ParkeJitterSettings *s)
{
    if (!out || !s || s->wait_us < 0 || s->wait_us > 10000000 || s->max_packets < 2 ||
        s->max_packets > 1024)
        return PARKE_ERR(EINVAL);
    ParkeJitter *j = calloc(1, sizeof(*j));
    if (!j || !(j->held = malloc(sizeof(Held) * (size_t)s->max_packets))) {
        free(j);
        *out = NULL;
        return PARKE_ERR(ENOMEM);
    }
    j->s = *s;
    *out = j;
    return 0;
}

void parke_jitter_close(ParkeJitter **j)
{
    if (!j || !*j)
        return;
    free((*j)->held);
    free(*j);
    *j = NULL;
}

static int16_t seq_diff(uint16_t a, uint16_t b)
{
    return (int16_t)(uint16_t)(a - b);
}

static int seen(const ParkeJitter *j, uint16_t seq)
{
    int i = seq % PARKE_JITTER_HISTORY;
    return j->hist_have[i] && j->hist_seq[i] == seq;
}

static void remember(ParkeJitter *j, uint16_t seq)
{
    int i = seq % PARKE_JITTER_HISTORY;
    j->hist_seq[i] = seq;
    j->hist_have[i] = 1;
}

static void store(Held *h, uint16_t seq, int64_t now, const uint8_t *p, size_t n)
{
    h->seq = seq;
    h->arrived = now;
    h->size = n;
    memcpy(h->data, p, n);
}

/* A packet whose seq was already given up. */
static int push_late(ParkeJitter *j, const ParkePacketHeader *h, int64_t now,
                     const uint8_t *p, size_t n)
{
    if (h->type == PARKE_PKT_FRAMES || j->nlate == LATE_MAX) {
        j->st.late_dropped += h->type == PARKE_PKT_FRAMES;
        j->st.overflow += h->type != PARKE_PKT_FRAMES;
        return 1;
    }
    remember(j, h->seq);
    store(&j->late[j->nlate++], h->seq, now, p, n);
    j->st.late++;
    return 0;
}

int parke_jitter_push(ParkeJitter *j, int64_t now_us, const uint8_t *packet, size_t size)
{
    if (!j || !packet)
        return PARKE_ERR(EINVAL);
    j->st.pushed++;
    ParkePacketHeader h;
    int n = parke_packet_peek(packet, size, &h);
    if (n < 0 || (size_t)n != size) {
        j->st.invalid++;
        return PARKE_ERR_DATA;
    }
    if (!j->started) {
        j->started = 1;
        j->next_seq = h.seq;
    }
    int setup = h.type >= PARKE_PKT_SEQUENCE_HEADER && h.type <= PARKE_PKT_KEYFRAME_TEXTURE;
    if (seen(j, h.seq) && !(setup && j->pass_setup && seq_diff(h.seq, j->next_seq) < 0)) {
        j->st.duplicates++;
        return 1;
    }
    if (seq_diff(h.seq, j->next_seq) < 0)
        return push_late(j, &h, now_us, packet, size);
    if (j->nheld == j->s.max_packets) {
        j->st.overflow++;
        return 1;
    }
    remember(j, h.seq);
    store(&j->held[j->nheld++], h.seq, now_us, packet, size);
    return 0;
}

/* Index of the held packet with the lowest seq (relative to next_seq). */
static int lowest(const ParkeJitter *j)
{
    int best = -1;
    for (int i = 0; i < j->nheld; i++)
        if (best < 0 || seq_diff(j->held[i].seq, j->held[best].seq) < 0)
            best = i;
    return best;
}

static int64_t gap_deadline(const ParkeJitter *j)
{
    int64_t first = INT64_MAX;
    for (int i = 0; i < j->nheld; i++)
        if (j->held[i].arrived < first)
            first = j->held[i].arrived;
    return first == INT64_MAX ? first : first + j->s.wait_us;
}

static int hand_out(ParkeJitter *j, Held *h, uint8_t *buf)
{
    size_t n = h->size;
    memcpy(buf, h->data, n);
    j->st.released++;
    return (int)n;
}

int parke_jitter_pop(ParkeJitter *j, int64_t now_us, uint8_t *buf, size_t cap, int *lost)
{
    if (!j || !buf || !lost || cap < PARKE_PACKET_MAX)
        return PARKE_ERR(EINVAL);
    *lost = 0;
    if (j->nlate) {
        int n = hand_out(j, &j->late[0], buf);
        memmove(&j->late[0], &j->late[1], sizeof(Held) * (size_t)--j->nlate);
        return n;
    }
    int k = lowest(j);
    if (k < 0)
        return 0;
    Held *h = &j->held[k];
    if (h->seq != j->next_seq) {
        if (now_us < gap_deadline(j))
            return 0;
        *lost = seq_diff(h->seq, j->next_seq);
        j->st.lost += (uint64_t)*lost;
        j->next_seq = h->seq;
        return 0;
    }
    int n = hand_out(j, h, buf);
    /* it is the lowest seq held: any held packet that arrived earlier overtook it */
    for (int i = 0; i < j->nheld; i++) {
        if (i != k && j->held[i].arrived < h->arrived) {
            j->st.reordered++;
            break;
        }
    }
    j->next_seq++;
    j->held[k] = j->held[--j->nheld];
    return n;
}

int64_t parke_jitter_next(const ParkeJitter *j)
{
    if (!j)
        return INT64_MAX;
    if (j->nlate)
        return INT64_MIN;
    int k = lowest(j);
    if (k < 0)
        return INT64_MAX;
    return j->held[k].seq == j->next_seq ? INT64_MIN : gap_deadline(j);
}

int parke_jitter_gap(const ParkeJitter *j)
{
    int k = j ? lowest(j) : -1;
    return k >= 0 && j->held[k].seq != j->next_seq;
}

void parke_jitter_pass_setup(ParkeJitter *j, int on)
{
    if (j)
        j->pass_setup = on != 0;
}

const ParkeJitterStats *parke_jitter_stats(const ParkeJitter *j)
{
    return j ? &j->st : NULL;
}
