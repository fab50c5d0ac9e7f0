/*
 * Decoder fuzz target: the input is a parke file (container + packets).
 * Every packet goes through parke_decoder_send_packet and every frame is
 * received (and so rendered), with the limits tightened so that one input
 * stays cheap.  Built with -fsanitize=fuzzer (PARKE_LIBFUZZER) it is a
 * libFuzzer target; otherwise it is a plain program:
 *
 *   fuzz_decoder FILE|DIR...            run each file once (ctest: the corpus)
 *   fuzz_decoder --expect ERR FILE...   each file must end with error ERR:
 *                                       data, limit, unsupported or none
 *                                       (ctest: tests/crashers/NAME.ERR.parke)
 * The input's last byte picks the mode: odd, the packets' CRCs are
 * recomputed (so that mutations reach the message parsers); >= 0x80, about
 * every 8th packet is dropped (concealment), the same way every time.
 */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "container.h"
#include "crc32.h"
#include "parke/decoder.h"

#define MAX_FRAMES 4096     /* output frames per input: bounds the run time */

static int plain;           /* --expect: the file as it is, no CRC repair, no loss */

typedef struct Run {
    ParkeDecoder *dec;
    int first;          /* the first error seen */
    int frames, npkt;
    uint32_t drop;      /* loss pattern, from the input's last byte */
} Run;

static void note(Run *r, int err)
{
    if (err < 0 && !r->first)
        r->first = err;
}

/* One packet in, every ready frame out; 1 when the frame budget is spent. */
static int feed(Run *r, const uint8_t *pkt, size_t n)
{
    int lost = r->drop >= 0x80 && ((uint32_t)r->npkt++ * 2654435761u + r->drop) % 8 == 7;
    ParkePicture pic;
    ParkeFrameInfo fi;
    int ret;
    while ((ret = parke_decoder_send_packet(r->dec, lost ? NULL : pkt, lost ? 0 : n)) ==
           PARKE_ERR(EAGAIN))
        while (parke_decoder_receive_frame(r->dec, &pic, &fi) == 0)
            r->frames++;
    note(r, ret);
    while (r->frames < MAX_FRAMES && parke_decoder_receive_frame(r->dec, &pic, &fi) == 0)
        r->frames++;
    return r->frames >= MAX_FRAMES;
}

/* The input as a file, through the container reader. */
static void run_container(Run *r, const uint8_t *data, size_t size)
{
    ParkeContainerReader *cr;
    int ret = parke_container_reader_open_mem(&cr, data, size);
    note(r, ret);
    for (int stop = ret < 0; !stop;) {
        ParkePacketHeader h;
        const uint8_t *pkt;
        int n = parke_container_read(cr, &h, &pkt);
        if (n == PARKE_ERR_EOF)
            break;
        note(r, n);
        if (n > 0)
            stop = feed(r, pkt, (size_t)n);
    }
    parke_container_reader_close(&cr);
}

/* The input as packets whose CRC is recomputed, so that mutations reach the
 * message parsers instead of dying at the CRC check. */
static void run_fixed_crc(Run *r, const uint8_t *data, size_t size)
{
    uint8_t buf[PARKE_PACKET_MAX];
    size_t pos = size >= PARKE_CONTAINER_HEADER ? PARKE_CONTAINER_HEADER : size;
    while (pos < size) {
        ParkePacketHeader h;
        int n = parke_packet_peek(data + pos, size - pos, &h);
        if (n < PARKE_PACKET_MIN || (size_t)n > size - pos) {
            pos++;
            continue;
        }
        memcpy(buf, data + pos, (size_t)n);
        uint32_t crc = parke_crc32(0, buf, (size_t)n - 4);
        for (int i = 0; i < 4; i++)
            buf[n - 4 + i] = (uint8_t)(crc >> (24 - 8 * i));
        pos += (size_t)n;
        if (feed(r, buf, (size_t)n))
            break;
    }
}

/* The first error the stream caused (container or decoder), 0 when none. */
static int run_one(const uint8_t *data, size_t size)
{
    ParkeDecoderSettings s;
    parke_decoder_default_settings(&s);
    s.max_frame_width = 384;
    s.max_frame_height = 384;
    s.max_message_size = 256 << 10;
    s.max_gap_frames = 256;
    Run r = { .drop = size && !plain ? data[size - 1] : 0 };
    if (parke_decoder_open(&r.dec, &s) < 0)
        abort();    /* the defaults must open */
    if (size && !plain && (data[size - 1] & 1))
        run_fixed_crc(&r, data, size);
    else
        run_container(&r, data, size);
    parke_decoder_drain(r.dec);
    ParkePicture pic;
    while (r.frames < MAX_FRAMES && parke_decoder_receive_frame(r.dec, &pic, NULL) == 0)
        r.frames++;
    (void)parke_decoder_state_hash(r.dec);
    parke_decoder_close(&r.dec);
    return r.first;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    run_one(data, size);
    return 0;
}

#ifndef PARKE_LIBFUZZER
static int read_file(const char *path, uint8_t **data, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    size_t cap = 1 << 16, n = 0;
    uint8_t *buf = malloc(cap);
    size_t got;
    while (buf && (got = fread(buf + n, 1, cap - n, f)) > 0) {
        n += got;
        if (n < cap)
            continue;
        uint8_t *nb = cap < (64u << 20) ? realloc(buf, cap * 2) : NULL;
        if (!nb)
            free(buf);
        buf = nb;
        cap *= 2;
    }
    fclose(f);
    *data = buf;
    *size = n;
    return buf ? 0 : -1;
}

static const char *err_name(int err)
{
    return err == 0 ? "none" : err == PARKE_ERR_DATA ? "data" : err == PARKE_ERR_LIMIT ? "limit"
         : err == PARKE_ERR_UNSUPPORTED ? "unsupported" : parke_strerror(err);
}

static int run_path(const char *path, const char *expect);

static int run_dir(const char *path, const char *expect)
{
    DIR *d = opendir(path);
    if (!d)
        return 1;
    struct dirent *e;
    int bad = 0, n = 0;
    char full[4096];
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        snprintf(full, sizeof(full), "%s/%s", path, e->d_name);
        bad |= run_path(full, expect);
        n++;
    }
    closedir(d);
    printf("%s: %d inputs\n", path, n);
    return bad;
}

static int run_path(const char *path, const char *expect)
{
    struct stat st;
    if (stat(path, &st) == 0 && S_ISDIR(st.st_mode))
        return run_dir(path, expect);
    uint8_t *data;
    size_t size;
    if (read_file(path, &data, &size) < 0) {
        fprintf(stderr, "fuzz_decoder: cannot read %s\n", path);
        return 1;
    }
    int err = run_one(data, size);
    free(data);
    if (expect && strcmp(expect, err_name(err))) {
        fprintf(stderr, "fuzz_decoder: %s: first error '%s', expected '%s'\n", path, err_name(err), expect);
        return 1;
    }
    if (expect)
        printf("%s: refused as expected (%s)\n", path, err_name(err));
    return 0;
}

int main(int argc, char **argv)
{
    const char *expect = NULL;
    int first = 1, bad = 0;
    if (argc > 2 && !strcmp(argv[1], "--expect")) {
        expect = argv[2];
        first = 3;
        plain = 1;
    }
    if (first >= argc) {
        fprintf(stderr, "usage: fuzz_decoder [--expect data|limit|unsupported|none] FILE|DIR...\n");
        return 2;
    }
    for (int i = first; i < argc; i++)
        bad |= run_path(argv[i], expect);
    return bad;
}
#endif
