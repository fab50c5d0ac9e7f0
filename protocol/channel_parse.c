/* Channel settings from text: "rate=4800,delay=150ms,loss=10%" (channel.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "channel.h"
#include "parke/common.h"

/* "10%" -> 0.1, "0.1" -> 0.1. */
static int parse_prob(const char *v, double *out)
{
    char *end;
    double x = strtod(v, &end);
    if (end == v)
        return -1;
    if (*end == '%') {
        x /= 100;
        end++;
    }
    if (*end || !(x >= 0 && x <= 1))
        return -1;
    *out = x;
    return 0;
}

/* "150ms", "0.15s", "150000us", "150" (ms) -> microseconds. */
static int parse_time(const char *v, int64_t *out)
{
    char *end;
    double x = strtod(v, &end);
    double scale = 1000;
    if (end == v || !(x >= 0 && x <= 3.6e9))
        return -1;
    if (!strcmp(end, "us"))
        scale = 1;
    else if (!strcmp(end, "s"))
        scale = 1e6;
    else if (*end && strcmp(end, "ms"))
        return -1;
    *out = (int64_t)(x * scale + 0.5);
    return 0;
}

/* "4800", "4.8k", "1M" -> bit/s. */
static int parse_rate(const char *v, int64_t *out)
{
    char *end;
    double x = strtod(v, &end);
    if (end == v || !(x >= 0))
        return -1;
    if (*end == 'k' || *end == 'K')
        x *= 1e3, end++;
    else if (*end == 'M')
        x *= 1e6, end++;
    if (!strcmp(end, "bit") || !strcmp(end, "bps"))
        end += strlen(end);
    if (*end || x > 1e10)
        return -1;
    *out = (int64_t)(x + 0.5);
    return 0;
}

static int parse_int64(const char *v, int64_t lo, int64_t hi, int64_t *out)
{
    char *end;
    long long x = strtoll(v, &end, 10);
    if (end == v || *end || x < lo || x > hi)
        return -1;
    *out = x;
    return 0;
}

static int parse_pair(ParkeChannelSettings *s, const char *key, const char *v)
{
    int64_t n;
    if (!strcmp(key, "rate"))
        return parse_rate(v, &s->rate_bps);
    if (!strcmp(key, "queue"))
        return parse_int64(v, 0, 1 << 30, &s->queue_bytes);
    if (!strcmp(key, "delay"))
        return parse_time(v, &s->delay_us);
    if (!strcmp(key, "jitter"))
        return parse_time(v, &s->jitter_us);
    if (!strcmp(key, "loss"))
        return parse_prob(v, &s->loss);
    if (!strcmp(key, "bloss"))
        return parse_prob(v, &s->ge_loss_bad);
    if (!strcmp(key, "dup"))
        return parse_prob(v, &s->duplicate);
    if (!strcmp(key, "reorder")) {
        if (parse_int64(*v ? v : "1", 0, 1, &n) < 0)
            return -1;
        s->reorder = (int)n;
        return 0;
    }
    if (!strcmp(key, "seed")) {
        char *end;
        unsigned long long x = strtoull(v, &end, 0);
        if (end == v || *end)
            return -1;
        s->seed = x;
        return 0;
    }
    if (!strcmp(key, "packets")) {
        if (parse_int64(v, 1, 65536, &n) < 0)
            return -1;
        s->max_packets = (int)n;
        return 0;
    }
    char a[64], b[64];
    const char *sep = !strcmp(key, "burst") ? "/" : !strcmp(key, "outage") ? "+" : NULL;
    const char *mid = sep ? strstr(v, sep) : NULL;
    if (!mid || (size_t)(mid - v) >= sizeof(a) || strlen(mid + 1) >= sizeof(b))
        return -1;
    memcpy(a, v, (size_t)(mid - v));
    a[mid - v] = 0;
    strcpy(b, mid + 1);
    if (*sep == '/')
        return parse_prob(a, &s->ge_p) < 0 || parse_prob(b, &s->ge_r) < 0 ? -1 : 0;
    return parse_time(a, &s->outage_start_us) < 0 || parse_time(b, &s->outage_us) < 0 ? -1 : 0;
}

int parke_channel_parse(ParkeChannelSettings *s, const char *text, char *err, size_t errlen)
{
    if (!s || !text)
        return PARKE_ERR(EINVAL);
    char item[256];
    const char *p = text;
    while (*p) {
        size_t len = strcspn(p, ",");
        if (len == 0 || len >= sizeof(item)) {
            snprintf(err, errlen, "channel: bad item in '%s'", text);
            return PARKE_ERR(EINVAL);
        }
        memcpy(item, p, len);
        item[len] = 0;
        p += len + (p[len] == ',');
        char *eq = strchr(item, '=');
        const char *v = eq ? eq + 1 : "";
        if (eq)
            *eq = 0;
        if ((!eq && strcmp(item, "reorder")) || parse_pair(s, item, v) < 0) {
            snprintf(err, errlen, "channel: bad setting '%s%s%s' (keys: rate queue delay jitter "
                     "reorder loss burst=P/R bloss dup outage=START+LEN seed packets)",
                     item, eq ? "=" : "", v);
            return PARKE_ERR(EINVAL);
        }
    }
    if (s->ge_p > 0 && s->ge_r <= 0) {
        snprintf(err, errlen, "channel: burst=P/R needs R > 0");
        return PARKE_ERR(EINVAL);
    }
    return 0;
}
