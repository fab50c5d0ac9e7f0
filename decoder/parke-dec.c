/*
 * parke-dec: decode a parke file.
 *
 *   parke-dec IN.parke -o OUT.y4m | -o 'out%04d.png' | -o -
 *   parke-dec IN.parke --md5                  one line per frame on stdout
 *   parke-dec IN.parke --verify REF.md5       exit 1 at the first mismatch
 *
 * File reading, output files and MD5 lines live here, not in the library
 * (decoder/include/parke/decoder.h).  docs/conformance.md describes the MD5
 * format.
 */
#include <getopt.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "container.h"
#include "md5.h"
#include "parke/decoder.h"
#include "picture_io.h"
#include "render.h"

typedef struct Options {
    const char *in, *out, *verify;
    int md5, strict, verbose;
} Options;

typedef struct Run {
    const Options *o;
    FILE *in;
    uint64_t offset;            /* file offset of the packet being decoded */
    uint64_t errors;
    uint64_t frames;
    ParkeY4mWriter *y4m;
    int png_count;
    FILE *ref;
    int ref_line;
    int failed;                 /* verify mismatch, output error */
    char last_hex[33];          /* MD5 of the last output picture */
} Run;

static void usage(FILE *f)
{
    fprintf(f,
        "usage: parke-dec IN.parke [-o OUT] [--md5] [--verify REF.md5] [--strict]\n"
        "Decodes a parke stream (IN may be - for stdin).\n"
        "  -o OUT          .y4m file, - (y4m on stdout), or a PNG pattern such as out%%04d.png\n"
        "  --md5           print 'frame, N, MD5' for every output frame (docs/conformance.md)\n"
        "  --verify REF    compare every frame's MD5 with the lines of REF; exit 1 at the\n"
        "                  first mismatch, naming the frame\n"
        "  --strict        exit 1 when any packet or message was damaged or refused\n"
        "  -v, --verbose   report stream events (joined, lost, resynced, face lost/found)\n"
        "Exit status: 0 decoded; 1 the stream is unusable (not a parke file, nothing\n"
        "decodable), an output error, or a verify mismatch; 2 bad arguments.\n");
}

static int parse_args(int argc, char **argv, Options *o)
{
    static const struct option longopts[] = {
        { "md5", 0, 0, 'm' }, { "verify", 1, 0, 'V' }, { "strict", 0, 0, 's' },
        { "verbose", 0, 0, 'v' }, { "help", 0, 0, 'h' }, { 0, 0, 0, 0 }
    };
    memset(o, 0, sizeof(*o));
    int c;
    while ((c = getopt_long(argc, argv, "o:vh", longopts, NULL)) != -1) {
        switch (c) {
        case 'o': o->out = optarg; break;
        case 'm': o->md5 = 1; break;
        case 'V': o->verify = optarg; break;
        case 's': o->strict = 1; break;
        case 'v': o->verbose = 1; break;
        case 'h': usage(stdout); exit(0);
        default: usage(stderr); return -1;
        }
    }
    if (optind + 1 != argc) {
        fprintf(stderr, "parke-dec: need one input file (--help)\n");
        return -1;
    }
    o->in = argv[optind];
    if (o->md5 && o->out && !strcmp(o->out, "-")) {
        fprintf(stderr, "parke-dec: --md5 and -o - both want stdout\n");
        return -1;
    }
    return 0;
}

static void log_cb(void *opaque, int level, const char *msg)
{
    Run *run = opaque;
    if (level <= PARKE_LOG_WARNING || (run->o->verbose && level <= PARKE_LOG_INFO))
        fprintf(stderr, "parke-dec: %s: offset %" PRIu64 ": %s\n", run->o->in, run->offset, msg);
    if (level <= PARKE_LOG_WARNING)
        run->errors++;
}

static int read_cb(void *opaque, uint8_t *buf, size_t n)
{
    FILE *f = opaque;
    size_t got = fread(buf, 1, n, f);
    return got == 0 && ferror(f) ? PARKE_ERR(EIO) : (int)got;
}

static int is_y4m(const char *path)
{
    size_t n = strlen(path);
    return !strcmp(path, "-") || (n > 4 && !strcmp(path + n - 4, ".y4m"));
}

static int write_png(Run *run, const ParkePicture *pic)
{
    char path[4096], err[512];
    snprintf(path, sizeof(path), run->o->out, run->png_count);
    int ret = parke_png_write_picture(path, pic, err, sizeof(err));
    if (ret < 0)
        fprintf(stderr, "parke-dec: %s\n", err);
    else
        run->png_count++;
    return ret;
}

/* The next MD5 of the reference file, skipping comments; 0 at its end. */
static int next_ref(Run *run, char *md5, uint32_t *number)
{
    char line[256];
    while (fgets(line, sizeof(line), run->ref)) {
        run->ref_line++;
        if (line[0] == '#' || line[0] == '\n')
            continue;
        if (sscanf(line, "frame, %" SCNu32 ", %32s", number, md5) == 2)
            return 1;
        fprintf(stderr, "parke-dec: %s:%d: not a 'frame, N, MD5' line\n", run->o->verify, run->ref_line);
        return -1;
    }
    return 0;
}

static int check_frame(Run *run, uint32_t number, const char *hex)
{
    char want[40];
    uint32_t ref_number;
    int r = next_ref(run, want, &ref_number);
    if (r == 0)
        fprintf(stderr, "parke-dec: frame %" PRIu32 ": decoded, but %s ends after %" PRIu64 " frames\n",
                number, run->o->verify, run->frames);
    else if (r > 0 && (ref_number != number || strcmp(want, hex)))
        fprintf(stderr, "parke-dec: frame %" PRIu32 ": MD5 %s, but %s:%d expects frame %" PRIu32 " MD5 %s\n",
                number, hex, run->o->verify, run->ref_line, ref_number, want);
    else if (r > 0)
        return 0;
    run->failed = 1;
    return PARKE_ERR_DATA;
}

static void report_events(const Run *run, const ParkeFrameInfo *fi)
{
    static const char *names[] = { "joined", "state lost (concealing)", "resynced", "face lost",
                                   "face found", "new sequence" };
    for (int b = 0; b < 6; b++)
        if (fi->events & (1u << b))
            fprintf(stderr, "parke-dec: frame %" PRIu32 ": %s\n", fi->frame_number, names[b]);
}

static int output_frame(Run *run, const ParkePicture *pic, const ParkeFrameInfo *fi)
{
    char err[512], hex[33];
    uint8_t digest[16];
    int ret = 0;
    if (run->o->verbose)
        report_events(run, fi);
    if (run->o->md5 || run->o->verify) {
        /* a repeated frame is the last picture again: its MD5 too */
        int repeat = run->frames && (fi->kind == PARKE_FRAME_CONCEALED ||
                                     fi->kind == PARKE_FRAME_FACE_ABSENT);
        if (!repeat) {
            parke_md5_picture(pic, digest);
            parke_md5_hex(digest, run->last_hex);
        }
        memcpy(hex, run->last_hex, sizeof(hex));
        if (run->o->md5)
            printf("frame, %" PRIu32 ", %s\n", fi->frame_number, hex);
        if (run->o->verify && (ret = check_frame(run, fi->frame_number, hex)) < 0)
            return ret;
    }
    if (run->o->out && is_y4m(run->o->out)) {
        if (!run->y4m && (ret = parke_y4m_open(&run->y4m, run->o->out, pic->w, pic->h, fi->rate_num,
                                               fi->rate_den, err, sizeof(err))) < 0) {
            fprintf(stderr, "parke-dec: %s\n", err);
            run->failed = 1;
            return ret;
        }
        ret = parke_y4m_write(run->y4m, pic);
    } else if (run->o->out) {
        ret = write_png(run, pic);
    }
    if (ret < 0)
        run->failed = 1;
    run->frames++;
    return ret;
}

/* Receive every frame that is ready. */
static int drain_frames(Run *run, ParkeDecoder *dec)
{
    ParkePicture pic;
    ParkeFrameInfo fi;
    int ret;
    while ((ret = parke_decoder_receive_frame(dec, &pic, &fi)) == 0)
        if ((ret = output_frame(run, &pic, &fi)) < 0)
            return ret;
    return ret == PARKE_ERR(EAGAIN) || ret == PARKE_ERR_EOF ? 0 : ret;
}

static int decode_packet(Run *run, ParkeDecoder *dec, const uint8_t *pkt, size_t size)
{
    int ret;
    while ((ret = parke_decoder_send_packet(dec, pkt, size)) == PARKE_ERR(EAGAIN))
        if ((ret = drain_frames(run, dec)) < 0)
            return ret;
    /* a refused packet was reported through the log callback; go on */
    return drain_frames(run, dec);
}

static int decode_file(Run *run, ParkeContainerReader *cr, ParkeDecoder *dec)
{
    uint64_t consumed = PARKE_CONTAINER_HEADER;
    for (;;) {
        ParkePacketHeader h;
        const uint8_t *pkt;
        int size = parke_container_read(cr, &h, &pkt);
        if (size == PARKE_ERR_EOF)
            break;
        if (size < 0) {
            run->errors++;
            fprintf(stderr, "parke-dec: %s: offset %" PRIu64 ": %s: skipped\n", run->o->in,
                    parke_container_error_offset(cr), parke_container_error_text(cr));
            if (size != PARKE_ERR_DATA && size != PARKE_ERR_UNSUPPORTED)
                return size;    /* a read error */
            continue;
        }
        run->offset = consumed + parke_container_stats(cr)->skipped_bytes;
        consumed += (uint64_t)size;
        int ret = decode_packet(run, dec, pkt, (size_t)size);
        if (ret < 0 && run->failed)
            return ret;
    }
    parke_decoder_drain(dec);
    return drain_frames(run, dec);
}

static int finish(Run *run, int ret)
{
    if (ret == 0 && run->o->verify) {
        char want[40];
        uint32_t n;
        int r = next_ref(run, want, &n);
        if (r != 0) {
            fprintf(stderr, "parke-dec: decoded %" PRIu64 " frames, but %s continues with frame %" PRIu32 "\n",
                    run->frames, run->o->verify, n);
            run->failed = 1;
        }
    }
    if (ret == 0 && run->frames == 0) {
        fprintf(stderr, "parke-dec: %s: no decodable frame in the stream\n", run->o->in);
        ret = PARKE_ERR_DATA;
    }
    if (ret == 0 && run->o->strict && run->errors) {
        fprintf(stderr, "parke-dec: %s: %" PRIu64 " errors (--strict)\n", run->o->in, run->errors);
        ret = PARKE_ERR_DATA;
    }
    int ok = ret == 0 && !run->failed;
    if (run->y4m && parke_y4m_close(&run->y4m, ok) < 0 && ok) {
        fprintf(stderr, "parke-dec: %s: write error\n", run->o->out);
        ok = 0;
    }
    if (!ok && run->png_count) {
        char path[4096];
        for (int i = 0; i < run->png_count; i++) {   /* no half-finished output */
            snprintf(path, sizeof(path), run->o->out, i);
            remove(path);
        }
    }
    return ok ? 0 : 1;
}

static int check_pattern(const char *out)
{
    if (!out || is_y4m(out))
        return 0;
    const char *p = strchr(out, '%');
    size_t n = strlen(out);
    if (n < 5 || strcmp(out + n - 4, ".png") || !p || strchr(p + 1, '%') ||
        strspn(p + 1, "0123456789") + 1 + (size_t)(p - out) >= n || p[1 + strspn(p + 1, "0123456789")] != 'd') {
        fprintf(stderr, "parke-dec: -o %s: expected .y4m, -, or a PNG pattern with one %%d (out%%04d.png)\n", out);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    Options o;
    if (parse_args(argc, argv, &o) < 0 || check_pattern(o.out) < 0)
        return 2;
    Run run = { .o = &o };
    run.in = strcmp(o.in, "-") ? fopen(o.in, "rb") : stdin;
    if (!run.in) {
        fprintf(stderr, "parke-dec: cannot open %s\n", o.in);
        return 1;
    }
    if (o.verify && !(run.ref = fopen(o.verify, "r"))) {
        fprintf(stderr, "parke-dec: cannot open %s\n", o.verify);
        return 1;
    }
    ParkeContainerReader *cr = NULL;
    ParkeDecoder *dec = NULL;
    ParkeDecoderSettings s;
    parke_decoder_default_settings(&s);
    s.log = log_cb;
    s.log_opaque = &run;
    int ret = parke_container_reader_open(&cr, read_cb, run.in);
    if (ret < 0)
        fprintf(stderr, "parke-dec: %s: %s\n", o.in,
                ret == PARKE_ERR_UNSUPPORTED ? "unsupported container version" : "not a parke file (bad magic or too short)");
    else if ((ret = parke_decoder_open(&dec, &s)) < 0)
        fprintf(stderr, "parke-dec: cannot start the decoder: %s\n", parke_strerror(ret));
    else
        ret = decode_file(&run, cr, dec);
    int status = finish(&run, ret);
    if (o.verify && status == 0)
        fprintf(stderr, "parke-dec: %s: %" PRIu64 " frames match %s\n", o.in, run.frames, o.verify);
    parke_decoder_close(&dec);
    parke_container_reader_close(&cr);
    if (run.in != stdin)
        fclose(run.in);
    if (run.ref)
        fclose(run.ref);
    return status;
}
