/* File container: writer/reader round trip, error offsets, resynchronisation
 * after garbage, corruption and truncation; garbage files never crash. */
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
#include "container.h"

static uint64_t rng;

static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 16);
}

static void seed_rng(void)
{
    const char *s = getenv("PARKE_SEED");
    uint64_t seed = s ? strtoull(s, NULL, 0) : (uint64_t)time(NULL);
    printf("PARKE_SEED=%llu\n", (unsigned long long)seed);
    rng = seed * 2654435761u + 1;
}

typedef struct Mem {
    uint8_t *b;
    size_t size, cap, pos;
    int chunk;          /* reader: at most this many bytes per call */
} Mem;

static int mem_write(void *opaque, const uint8_t *buf, size_t n)
{
    Mem *m = opaque;
    if (m->size + n > m->cap)
        return PARKE_ERR(ENOSPC);
    memcpy(m->b + m->size, buf, n);
    m->size += n;
    return 0;
}

static int mem_read(void *opaque, uint8_t *buf, size_t n)
{
    Mem *m = opaque;
    size_t left = m->size - m->pos;
    if (n > left)
        n = left;
    if (m->chunk && n > (size_t)m->chunk)
        n = 1 + rnd() % (unsigned)m->chunk;
    memcpy(buf, m->b + m->pos, n);
    m->pos += n;
    return (int)n;
}

#define NPKT 60

static size_t offsets[NPKT], sizes[NPKT];
static uint8_t file[NPKT * PARKE_PACKET_MAX + 64];

/* A file of NPKT random packets; offsets[] say where each starts. */
static size_t make_file(void)
{
    Mem m = { file, 0, sizeof(file), 0, 0 };
    ParkeContainerWriter *w;
    assert_int_equal(parke_container_writer_open(&w, mem_write, &m), 0);
    uint8_t payload[PARKE_PACKET_MAX], pkt[PARKE_PACKET_MAX];
    for (int i = 0; i < NPKT; i++) {
        ParkePacketHeader h = { .version = 1, .type = PARKE_PKT_FRAMES, .seq = (uint16_t)i,
                                .timestamp = (uint32_t)i * 10 };
        h.payload_length = (uint16_t)(rnd() % (i % 7 ? 40 : PARKE_PACKET_MAX_PAYLOAD));
        for (int k = 0; k < h.payload_length; k++)
            payload[k] = (uint8_t)(rnd() % 3 ? rnd() : 0x70);   /* false sync bytes */
        int size = parke_packet_write(pkt, sizeof(pkt), &h, payload);
        assert_true(size > 0);
        offsets[i] = m.size;
        sizes[i] = (size_t)size;
        assert_int_equal(parke_container_write(w, pkt, (size_t)size), 0);
    }
    /* The writer refuses a packet that does not check. */
    uint8_t bad[PARKE_PACKET_MIN] = { 0x70, 0x6B, 0x10 };
    assert_true(parke_container_write(w, bad, sizeof(bad)) < 0);
    parke_container_writer_close(&w);
    return m.size;
}

static void test_round_trip(void **state)
{
    size_t size = make_file();
    assert_memory_equal(file, "PARKE\x01\x00\x00", 8);
    for (int chunked = 0; chunked < 2; chunked++) {
        Mem m = { file, size, size, 0, chunked ? 7 : 0 };
        ParkeContainerReader *r;
        assert_int_equal(parke_container_reader_open(&r, mem_read, &m), 0);
        ParkePacketHeader h;
        const uint8_t *p;
        for (int i = 0; i < NPKT; i++) {
            assert_int_equal(parke_container_read(r, &h, &p), (int)sizes[i]);
            assert_int_equal(h.seq, i);
            assert_memory_equal(p, file + offsets[i], sizes[i]);
        }
        assert_int_equal(parke_container_read(r, &h, &p), PARKE_ERR_EOF);
        assert_int_equal(parke_container_stats(r)->errors, 0);
        parke_container_reader_close(&r);
        assert_null(r);
    }
}

/* Read everything, recording the sequence numbers seen and the errors. */
static int read_all(const uint8_t *data, size_t size, int *seen, uint64_t *err_off,
                    int max_err)
{
    ParkeContainerReader *r;
    assert_int_equal(parke_container_reader_open_mem(&r, data, size), 0);
    ParkePacketHeader h;
    const uint8_t *p;
    int nerr = 0, ret;
    memset(seen, 0, NPKT * sizeof(*seen));
    for (int guard = 0; guard < 10 * NPKT + 10000; guard++) {
        ret = parke_container_read(r, &h, &p);
        if (ret == PARKE_ERR_EOF)
            break;
        if (ret < 0) {
            if (nerr < max_err)
                err_off[nerr] = parke_container_error_offset(r);
            nerr++;
            assert_non_null(parke_container_error_text(r));
            continue;
        }
        if (h.seq < NPKT)
            seen[h.seq]++;
    }
    assert_int_equal(ret, PARKE_ERR_EOF);
    parke_container_reader_close(&r);
    return nerr;
}

static void test_garbage_between_packets(void **state)
{
    size_t size = make_file();
    static uint8_t bad[sizeof(file) + 4000];
    int k = 10 + (int)(rnd() % 40), seen[NPKT];
    size_t glen = 1 + rnd() % 3000, at = offsets[k];
    memcpy(bad, file, at);
    for (size_t i = 0; i < glen; i++)
        bad[at + i] = (uint8_t)(i % 5 ? rnd() : 0x70);
    memcpy(bad + at + glen, file + at, size - at);
    uint64_t off[4];
    int nerr = read_all(bad, size + glen, seen, off, 4);
    assert_int_equal(nerr, 1);
    assert_int_equal(off[0], at);            /* the problem's offset is named */
    for (int i = 0; i < NPKT; i++)
        assert_int_equal(seen[i], 1);        /* every packet recovered */
}

static void test_corrupt_packet(void **state)
{
    size_t size = make_file();
    static uint8_t bad[sizeof(file)];
    int k = 5 + (int)(rnd() % 50), seen[NPKT];
    memcpy(bad, file, size);
    bad[offsets[k] + 3 + rnd() % (sizes[k] - 3)] ^= (uint8_t)(1 + rnd() % 255);
    uint64_t off[4];
    int nerr = read_all(bad, size, seen, off, 4);
    assert_int_equal(nerr, 1);
    assert_int_equal(off[0], offsets[k]);
    for (int i = 0; i < NPKT; i++)
        assert_int_equal(seen[i], i != k);
}

static void test_truncated_file(void **state)
{
    size_t size = make_file();
    int seen[NPKT];
    size_t cut = offsets[NPKT - 1] + 1 + rnd() % (sizes[NPKT - 1] - 1);
    uint64_t off[4];
    int nerr = read_all(file, cut, seen, off, 4);
    assert_int_equal(nerr, 1);
    assert_int_equal(off[0], offsets[NPKT - 1]);
    for (int i = 0; i < NPKT; i++)
        assert_int_equal(seen[i], i != NPKT - 1);
    (void)size;
}

static void test_file_header(void **state)
{
    ParkeContainerReader *r;
    uint8_t h[8];
    parke_container_header(h);
    assert_int_equal(parke_container_reader_open_mem(&r, h, 8), 0);
    ParkePacketHeader ph;
    const uint8_t *p;
    assert_int_equal(parke_container_read(r, &ph, &p), PARKE_ERR_EOF);
    parke_container_reader_close(&r);
    assert_int_equal(parke_container_reader_open_mem(&r, h, 7), PARKE_ERR_DATA);
    assert_null(r);
    h[5] = 2;
    assert_int_equal(parke_container_reader_open_mem(&r, h, 8), PARKE_ERR_UNSUPPORTED);
    h[5] = 1;
    h[0] = 'p';
    assert_int_equal(parke_container_reader_open_mem(&r, h, 8), PARKE_ERR_DATA);
}

static void test_random_files_never_crash(void **state)
{
    for (int t = 0; t < 200; t++) {
        size_t n = 8 + rnd() % 6000;
        uint8_t *g = malloc(n);
        assert_non_null(g);
        parke_container_header(g);
        for (size_t i = 8; i < n; i++)
            g[i] = (uint8_t)(rnd() % 4 ? rnd() : rnd() % 2 ? 0x70 : 0x6B);
        int seen[NPKT];
        uint64_t off[1];
        read_all(g, n, seen, off, 1);
        free(g);
    }
}

int main(void)
{
    seed_rng();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_garbage_between_packets),
        cmocka_unit_test(test_corrupt_packet),
        cmocka_unit_test(test_truncated_file),
        cmocka_unit_test(test_file_header),
        cmocka_unit_test(test_random_files_never_crash),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
