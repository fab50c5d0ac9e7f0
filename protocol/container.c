#include <stdlib.h>
#include <string.h>

#include "parke/common.h"
#include "container.h"

/* Room for a whole packet behind a resynchronisation candidate. */
#define WINDOW (4 * PARKE_PACKET_MAX)

struct ParkeContainerReader {
    ParkeReadFn read;
    void *opaque;
    const uint8_t *mem;         /* memory reader */
    size_t mem_size, mem_pos;
    uint8_t buf[WINDOW];
    size_t start, end;          /* unread bytes are buf[start..end) */
    uint64_t base;              /* file offset of buf[0] */
    int eof;
    int resync;
    uint64_t err_offset;
    const char *err_text;
    ParkeContainerStats stats;
};

struct ParkeContainerWriter {
    ParkeWriteFn write;
    void *opaque;
};

void parke_container_header(uint8_t out[PARKE_CONTAINER_HEADER])
{
    memcpy(out, PARKE_CONTAINER_MAGIC, 5);
    out[5] = PARKE_CONTAINER_VERSION;
    out[6] = 0;
    out[7] = 0;
}

static int source(ParkeContainerReader *r, uint8_t *dst, size_t n)
{
    if (r->read)
        return r->read(r->opaque, dst, n);
    size_t left = r->mem_size - r->mem_pos;
    if (n > left)
        n = left;
    if (n)
        memcpy(dst, r->mem + r->mem_pos, n);
    r->mem_pos += n;
    return (int)n;
}

/* Keep at least `want` unread bytes in the window unless the file ends. */
static int fill(ParkeContainerReader *r, size_t want)
{
    if (r->end - r->start >= want || r->eof)
        return 0;
    memmove(r->buf, r->buf + r->start, r->end - r->start);
    r->base += r->start;
    r->end -= r->start;
    r->start = 0;
    while (r->end < want && !r->eof) {
        int n = source(r, r->buf + r->end, WINDOW - r->end);
        if (n < 0)
            return n;
        if ((size_t)n > WINDOW - r->end)
            return PARKE_ERR(EIO);      /* the callback broke its contract */
        if (n == 0)
            r->eof = 1;
        r->end += (size_t)n;
    }
    return 0;
}

static int fail(ParkeContainerReader *r, uint64_t offset, const char *text, int err)
{
    r->err_offset = offset;
    r->err_text = text;
    r->stats.errors++;
    return err;
}

static int open_common(ParkeContainerReader *r)
{
    int ret = fill(r, PARKE_CONTAINER_HEADER);
    if (ret < 0)
        return fail(r, 0, "read error", ret);
    if (r->end < PARKE_CONTAINER_HEADER || memcmp(r->buf, PARKE_CONTAINER_MAGIC, 5))
        return fail(r, 0, "not a parke file (bad magic)", PARKE_ERR_DATA);
    if (r->buf[5] != PARKE_CONTAINER_VERSION)
        return fail(r, 5, "unsupported container version", PARKE_ERR_UNSUPPORTED);
    r->start = PARKE_CONTAINER_HEADER;
    return 0;
}

static int open_reader(ParkeContainerReader **out, ParkeReadFn read, void *opaque,
                       const uint8_t *data, size_t size)
{
    if (!out)
        return PARKE_ERR(EINVAL);
    *out = NULL;
    ParkeContainerReader *r = calloc(1, sizeof(*r));
    if (!r)
        return PARKE_ERR(ENOMEM);
    r->read = read;
    r->opaque = opaque;
    r->mem = data;
    r->mem_size = data ? size : 0;
    r->err_text = "no error";
    int ret = open_common(r);
    if (ret < 0) {
        free(r);
        return ret;
    }
    *out = r;
    return 0;
}

int parke_container_reader_open(ParkeContainerReader **out, ParkeReadFn read, void *opaque)
{
    if (!read)
        return PARKE_ERR(EINVAL);
    return open_reader(out, read, opaque, NULL, 0);
}

int parke_container_reader_open_mem(ParkeContainerReader **out, const uint8_t *data, size_t size)
{
    if (!data && size)
        return PARKE_ERR(EINVAL);
    return open_reader(out, NULL, NULL, data, size);
}

void parke_container_reader_close(ParkeContainerReader **r)
{
    if (r) {
        free(*r);
        *r = NULL;
    }
}

/* Skip to the next offset where a whole valid packet starts (a sync word,
 * a valid header and a matching CRC).  Returns 1 when one was found, 0 at
 * the end of the file. */
static int resynchronise(ParkeContainerReader *r)
{
    ParkePacketHeader h;
    for (;;) {
        int ret = fill(r, PARKE_PACKET_MAX);
        if (ret < 0)
            return ret;
        /* Only look at candidates with a whole packet's room behind them. */
        size_t limit = r->eof ? r->end : r->end - PARKE_PACKET_MAX + 1;
        for (size_t p = r->start; p < limit; p++) {
            if (p + 1 < r->end && r->buf[p] == (PARKE_PACKET_SYNC >> 8) &&
                r->buf[p + 1] == (PARKE_PACKET_SYNC & 0xFF) &&
                parke_packet_parse(r->buf + p, r->end - p, &h, NULL) > 0) {
                r->stats.skipped_bytes += p - r->start;
                r->start = p;
                return 1;
            }
        }
        r->stats.skipped_bytes += limit - r->start;
        r->start = limit;
        if (r->eof)
            return 0;
    }
}

static const char *problem(int size, size_t avail, const uint8_t *p)
{
    if (size == PARKE_ERR(EAGAIN) || (size > 0 && (size_t)size > avail))
        return "truncated packet";
    if (size == PARKE_ERR_UNSUPPORTED)
        return "unsupported packet version or flags";
    if (size == PARKE_ERR_LIMIT)
        return "packet longer than 1200 bytes";
    if (size < 0 && (p[0] != (PARKE_PACKET_SYNC >> 8) || p[1] != (PARKE_PACKET_SYNC & 0xFF)))
        return "no packet sync word (garbage)";
    if (size < 0)
        return "bad packet header";
    return "CRC mismatch";
}

int parke_container_read(ParkeContainerReader *r, ParkePacketHeader *h,
                         const uint8_t **packet)
{
    if (!r || !h || !packet)
        return PARKE_ERR(EINVAL);
    if (r->resync) {
        int found = resynchronise(r);
        if (found < 0)
            return fail(r, r->base + r->end, "read error", found);
        r->resync = 0;
        if (!found)
            return PARKE_ERR_EOF;
    }
    int ret = fill(r, PARKE_PACKET_MAX);
    if (ret < 0)
        return fail(r, r->base + r->end, "read error", ret);
    size_t avail = r->end - r->start;
    if (avail == 0)
        return PARKE_ERR_EOF;
    const uint8_t *p = r->buf + r->start;
    uint64_t at = r->base + r->start;
    int size = avail < 2 ? PARKE_ERR(EAGAIN) : parke_packet_peek(p, avail, h);
    if (size > 0 && (size_t)size <= avail && parke_packet_parse(p, avail, h, NULL) == size) {
        *packet = p;
        r->start += (size_t)size;
        r->stats.packets++;
        return size;
    }
    /* Resynchronisation starts one byte after the problem. */
    const char *text = problem(size, avail, p);
    r->resync = 1;
    r->start++;
    r->stats.skipped_bytes++;
    return fail(r, at, text, size == PARKE_ERR_UNSUPPORTED ? size : PARKE_ERR_DATA);
}

uint64_t parke_container_error_offset(const ParkeContainerReader *r)
{
    return r->err_offset;
}

const char *parke_container_error_text(const ParkeContainerReader *r)
{
    return r->err_text;
}

const ParkeContainerStats *parke_container_stats(const ParkeContainerReader *r)
{
    return &r->stats;
}

int parke_container_writer_open(ParkeContainerWriter **out, ParkeWriteFn write, void *opaque)
{
    if (!out || !write)
        return PARKE_ERR(EINVAL);
    *out = NULL;
    ParkeContainerWriter *w = calloc(1, sizeof(*w));
    if (!w)
        return PARKE_ERR(ENOMEM);
    w->write = write;
    w->opaque = opaque;
    uint8_t hdr[PARKE_CONTAINER_HEADER];
    parke_container_header(hdr);
    int ret = write(opaque, hdr, sizeof(hdr));
    if (ret < 0) {
        free(w);
        return ret;
    }
    *out = w;
    return 0;
}

int parke_container_write(ParkeContainerWriter *w, const uint8_t *packet, size_t size)
{
    ParkePacketHeader h;
    if (!w || !packet)
        return PARKE_ERR(EINVAL);
    int ret = parke_packet_parse(packet, size, &h, NULL);
    if (ret < 0)
        return ret;
    if ((size_t)ret != size)
        return PARKE_ERR(EINVAL);
    return w->write(w->opaque, packet, size);
}

void parke_container_writer_close(ParkeContainerWriter **w)
{
    if (w) {
        free(*w);
        *w = NULL;
    }
}
