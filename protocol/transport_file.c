/* File transport: the container of docs/bitstream.md section 6.  Listen mode
 * reads a file ("-": stdin), connect mode writes one ("-": stdout). */
#define _GNU_SOURCE 1 /* accept4, SOCK_NONBLOCK, MSG_NOSIGNAL */
#include <string.h>

#include "parke/common.h"
#include "transport_internal.h"

static int read_cb(void *opaque, uint8_t *buf, size_t n)
{
    FILE *f = opaque;
    size_t got = fread(buf, 1, n, f);
    if (got < n && ferror(f))
        return PARKE_ERR(EIO);
    return (int)got;
}

static int write_cb(void *opaque, const uint8_t *buf, size_t n)
{
    return fwrite(buf, 1, n, (FILE *)opaque) == n ? 0 : PARKE_ERR(EIO);
}

int parke_transport_file_open(ParkeTransport *t, const char *path)
{
    int reading = t->mode == PARKE_TRANSPORT_LISTEN;
    if (!strcmp(path, "-")) {
        t->f = reading ? stdin : stdout;
    } else {
        if (!(t->f = fopen(path, reading ? "rb" : "wb")))
            return PARKE_ERR(errno ? errno : EIO);
        t->own_file = 1;
    }
    if (reading)
        return parke_container_reader_open(&t->cr, read_cb, t->f);
    return parke_container_writer_open(&t->cw, write_cb, t->f);
}

void parke_transport_file_close(ParkeTransport *t)
{
    parke_container_reader_close(&t->cr);
    parke_container_writer_close(&t->cw);
    if (t->f && t->own_file)
        fclose(t->f);
    else if (t->f)
        fflush(t->f);
    t->f = NULL;
}

int parke_transport_file_send(ParkeTransport *t, const uint8_t *p, size_t n)
{
    if (!t->cw)
        return PARKE_ERR(EINVAL);
    int ret = parke_container_write(t->cw, p, n);
    if (ret == PARKE_ERR_DATA || ret == PARKE_ERR_UNSUPPORTED || ret == PARKE_ERR_LIMIT) {
        t->st.dropped_send++;       /* not a valid packet: a file only holds valid ones */
        return 1;
    }
    if (ret < 0)
        return PARKE_ERR(EIO);
    t->st.sent++;
    t->st.sent_bytes += n;
    return 0;
}

/* The container reader resynchronises after damage; each problem counts as
 * an invalid packet. */
int parke_transport_file_recv(ParkeTransport *t, uint8_t *buf, size_t cap)
{
    if (!t->cr)
        return PARKE_ERR(EINVAL);
    for (;;) {
        ParkePacketHeader h;
        const uint8_t *pkt;
        int n = parke_container_read(t->cr, &h, &pkt);
        if (n == PARKE_ERR_EOF)
            return n;
        if (n == PARKE_ERR_DATA || n == PARKE_ERR_UNSUPPORTED) {
            t->st.dropped_invalid++;
            continue;
        }
        if (n < 0)
            return n;
        if ((size_t)n > cap)
            return PARKE_ERR(EINVAL);
        if (t->s.stream_id >= 0 && h.stream_id != t->s.stream_id) {
            t->st.dropped_stranger++;
            continue;
        }
        memcpy(buf, pkt, (size_t)n);
        t->st.received++;
        t->st.received_bytes += (uint64_t)n;
        return n;
    }
}
