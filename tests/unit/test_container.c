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
#include "syntax.h"

#include "test_rng.h"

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

/* ---- the whole stack: messages -> packets -> file -> packets -> messages ---- */

#define NGROUPS 40
#define GROUP 5

typedef struct Stack {
    ParkeSequenceHeader sh;
    ParkeMsgSpecificModel model;
    uint8_t texture[5000];
    ParkeQuantParams track[NGROUPS * GROUP];
    uint8_t file[200000];
    size_t size, frames_at;     /* bytes, offset of the first frames packet */
} Stack;

static void send_message(ParkeContainerWriter *w, uint8_t type, uint32_t ts, uint16_t *seq,
                         const uint8_t *msg, size_t size, int drop_every)
{
    ParkeFragmenter f;
    uint8_t pkt[PARKE_PACKET_MAX];
    assert_true(parke_fragmenter_init(&f, type, 1, ts, seq, msg, size) > 0);
    int n;
    while ((n = parke_fragmenter_next(&f, pkt, sizeof(pkt))) > 0)
        if (!drop_every || (f.h.seq % drop_every) != 0)
            assert_int_equal(parke_container_write(w, pkt, (size_t)n), 0);
    assert_int_equal(n, 0);
}

static void write_stream(Stack *st, int drop_every)
{
    static uint8_t msg[1 << 16];
    Mem m = { st->file, 0, sizeof(st->file), 0, 0 };
    ParkeContainerWriter *w;
    assert_int_equal(parke_container_writer_open(&w, mem_write, &m), 0);
    uint16_t seq = 0;
    ParkeBitWriter bw;
    parke_bw_init(&bw, msg, sizeof(msg));
    int n = parke_msg_sequence_header_write(&bw, &st->sh);
    assert_true(n > 0);
    send_message(w, PARKE_PKT_SEQUENCE_HEADER, 0, &seq, msg, (size_t)n, 0);
    parke_bw_init(&bw, msg, sizeof(msg));
    n = parke_msg_specific_model_write(&bw, &st->model, &st->sh, st->model.num_vertices);
    assert_true(n > PARKE_PACKET_MAX_PAYLOAD);       /* fragmented */
    send_message(w, PARKE_PKT_SPECIFIC_MODEL, 0, &seq, msg, (size_t)n, 0);
    ParkeMsgKeyframeTexture tex = { PARKE_TEXTURE_PNG, st->sh.crop_w, st->sh.crop_h,
                                    st->texture, sizeof(st->texture) };
    parke_bw_init(&bw, msg, sizeof(msg));
    n = parke_msg_keyframe_texture_write(&bw, &tex, &st->sh);
    send_message(w, PARKE_PKT_KEYFRAME_TEXTURE, 0, &seq, msg, (size_t)n, 0);
    send_message(w, 200, 0, &seq, msg, 10, 0);        /* a reserved type */
    ParkeFrameCoder enc;
    assert_int_equal(parke_frame_coder_init(&enc, &st->sh, &st->model.keyframe), 0);
    st->frames_at = m.size;
    static ParkeMsgFrames fr;
    for (int g = 0; g < NGROUPS; g++) {
        memset(&fr, 0, sizeof(fr));
        fr.absolute = g % 5 == 0;
        fr.count = GROUP;
        for (int k = 0; k < GROUP; k++)
            fr.frame[k] = st->track[g * GROUP + k];
        parke_bw_init(&bw, msg, PARKE_PACKET_MAX_PAYLOAD);
        n = parke_msg_frames_write(&bw, &enc, (uint32_t)(g * GROUP), &fr, NULL);
        assert_true(n > 0);
        send_message(w, PARKE_PKT_FRAMES, (uint32_t)(g * GROUP), &seq, msg, (size_t)n,
                     drop_every);
    }
    send_message(w, PARKE_PKT_END_OF_STREAM, NGROUPS * GROUP, &seq, msg, 0, 0);
    parke_container_writer_close(&w);
    st->size = m.size;
}

/* Returns the number of frames decoded; checks every decoded value. */
static int read_stream(Stack *st, const uint8_t *data, size_t size)
{
    static ParkeMsgSpecificModel model;
    static ParkeMsgFrames fr;
    ParkeContainerReader *r;
    ParkeReassembler *ra;
    assert_int_equal(parke_container_reader_open_mem(&r, data, size), 0);
    assert_int_equal(parke_reassembler_open(&ra, NULL), 0);
    ParkeSequenceHeader sh;
    ParkeFrameCoder dec;
    int have_sh = 0, have_model = 0, have_tex = 0, frames = 0, eos = 0, ret;
    ParkePacketHeader h;
    const uint8_t *pkt;
    while ((ret = parke_container_read(r, &h, &pkt)) != PARKE_ERR_EOF) {
        ParkeMessage m;
        if (ret < 0 || parke_reassembler_push(ra, &h, pkt + parke_packet_header_size(&h), &m) != 1)
            continue;
        ParkeBitReader br;
        parke_br_init(&br, m.data, m.size);
        switch (m.type) {
        case PARKE_PKT_SEQUENCE_HEADER:
            have_sh = parke_msg_sequence_header_parse(&br, &sh) == 0;
            break;
        case PARKE_PKT_SPECIFIC_MODEL:
            have_model = have_sh && parke_msg_specific_model_parse(&br, &model, &sh,
                                                                   st->model.num_vertices) == 0;
            if (have_model)
                assert_int_equal(parke_frame_coder_init(&dec, &sh, &model.keyframe), 0);
            break;
        case PARKE_PKT_KEYFRAME_TEXTURE: {
            ParkeMsgKeyframeTexture t;
            have_tex = have_sh && parke_msg_keyframe_texture_parse(&br, &t, &sh) == 0;
            if (have_tex)
                assert_memory_equal(t.data, st->texture, sizeof(st->texture));
            break;
        }
        case PARKE_PKT_FRAMES:
            if (!have_tex || !have_model ||
                parke_msg_frames_parse(&br, &dec, m.timestamp, &fr, NULL) < 0)
                break;
            for (int k = 0; k < fr.count; k++)
                assert_memory_equal(&fr.frame[k], &st->track[m.timestamp + k],
                                    sizeof(fr.frame[k]));
            frames += fr.count;
            break;
        case PARKE_PKT_END_OF_STREAM:
            eos = 1;
            break;
        default:
            assert_false(parke_packet_type_known(m.type));   /* skipped */
        }
    }
    assert_true(eos);
    parke_reassembler_close(&ra);
    parke_container_reader_close(&r);
    return frames;
}

static void test_whole_stack(void **state)
{
    static Stack st;
    parke_sequence_header_default(&st.sh, 360, 288, 52429);
    st.sh.num_aus = 6;
    for (int i = 0; i < 6; i++)
        st.sh.au_unit[i] = (uint8_t)i;
    st.sh.crop_w = 200;
    st.sh.crop_h = 240;
    memset(&st.model, 0, sizeof(st.model));
    st.model.num_vertices = 900;
    st.model.keyframe.pose[PARKE_POSE_TX] = 700;
    st.model.keyframe.pose[PARKE_POSE_SCALE] = 500;
    for (uint32_t v = 0; v < st.model.num_vertices; v++)
        st.model.residual[v] = (ParkeVec3i){ (int32_t)(rnd() % 41) - 20,
                                             (int32_t)(rnd() % 41) - 20, (int32_t)(rnd() % 9) - 4 };
    for (size_t i = 0; i < sizeof(st.texture); i++)
        st.texture[i] = (uint8_t)rnd();
    ParkeQuantParams q = st.model.keyframe;
    for (int f = 0; f < NGROUPS * GROUP; f++) {
        q.pose[PARKE_POSE_YAW] += (int32_t)(rnd() % 3) - 1;
        q.au[f % 6] = (int32_t)(rnd() % 9);
        st.track[f] = q;
    }
    write_stream(&st, 0);
    assert_int_equal(read_stream(&st, st.file, st.size), NGROUPS * GROUP);
    /* Garbage spliced in the middle and a damaged byte: some groups are lost,
     * decoding resumes at the next absolute group, every decoded value is right. */
    static uint8_t bad[sizeof(st.file) + 600];
    size_t span = st.size - st.frames_at, at = st.frames_at + span / 3;
    memcpy(bad, st.file, at);
    for (int i = 0; i < 500; i++)
        bad[at + i] = (uint8_t)rnd();
    memcpy(bad + at + 500, st.file + at, st.size - at);
    bad[st.frames_at + span * 3 / 4 + 500] ^= 0x10;
    int frames = read_stream(&st, bad, st.size + 500);
    printf("  %d of %d frames decoded from the damaged file\n", frames, NGROUPS * GROUP);
    assert_true(frames >= NGROUPS * GROUP / 2 && frames < NGROUPS * GROUP);
    /* Lost frames packets: groups after a loss wait for the next absolute group. */
    write_stream(&st, 7);
    frames = read_stream(&st, st.file, st.size);
    printf("  %d of %d frames decoded with every 7th packet lost\n", frames, NGROUPS * GROUP);
    assert_true(frames > 0 && frames < NGROUPS * GROUP);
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
        cmocka_unit_test(test_whole_stack),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
