/*
 * Bits per frame of the frame-parameter coding (docs/bitstream.md, 5.5) on a
 * synthetic but realistic parameter track: 25 fps, 30 s, slow head motion,
 * nods, blinks (AU45 pulses), talking (AU25/AU26 at about 4 Hz with a
 * syllable rhythm), brow raises and occasional smiles (AU12 with AU6), plus
 * the residual jitter of a temporally filtered tracker.  Every stream is
 * decoded again and checked (values and coder states) before it is counted.
 * Prints a Markdown section.  PARKE_SEED changes the track (default 1).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "parke/common.h"
#include "packet.h"
#include "syntax.h"

#define PI 3.14159265358979323846
#define FPS 25
#define SECONDS 30
#define NFRAMES (FPS * SECONDS)

static const char *const au_names[] = {
    "AU1", "AU2", "AU4", "AU5", "AU6", "AU7", "AU9", "AU10",
    "AU12", "AU15", "AU17", "AU20", "AU23", "AU25", "AU26", "AU45",
};
#define NAUS ((int)(sizeof(au_names) / sizeof(au_names[0])))
enum { I_AU1, I_AU2, I_AU4, I_AU5, I_AU6, I_AU7, I_AU9, I_AU10, I_AU12, I_AU15,
       I_AU17, I_AU20, I_AU23, I_AU25, I_AU26, I_AU45 };

static uint64_t rng;

static double uniform(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (double)(rng >> 11) / 9007199254740992.0;
}

static double gauss(void)
{
    double u = uniform() + 1e-12, v = uniform();
    return sqrt(-2 * log(u)) * cos(2 * PI * v);
}

/* Smooth 0..1..0 pulse: rise over `up` s, hold `hold` s, fall over `down` s. */
static double pulse(double t, double t0, double up, double hold, double down)
{
    double x = t - t0;
    if (x < 0 || x > up + hold + down)
        return 0;
    if (x < up)
        return 0.5 - 0.5 * cos(PI * x / up);
    if (x < up + hold)
        return 1;
    return 0.5 + 0.5 * cos(PI * (x - up - hold) / down);
}

typedef struct Track {
    ParkePosef pose[NFRAMES];       /* degrees, pixels, px/mm */
    double au[NFRAMES][NAUS];
} Track;

/* Event times: blinks every 2.5-6 s, nods, smiles, talking turns. */
static void generate(Track *tr)
{
    double blink[64], nod[16], smile[8], brow[32];
    int nb = 0, nn = 0, ns = 0, nw = 0;
    for (double t = 1 + 2 * uniform(); t < SECONDS && nb < 64; t += 2.5 + 3.5 * uniform())
        blink[nb++] = t;
    for (double t = 3 + 3 * uniform(); t < SECONDS && nn < 16; t += 5 + 5 * uniform())
        nod[nn++] = t;
    for (double t = 4 + 4 * uniform(); t < SECONDS && ns < 8; t += 8 + 6 * uniform())
        smile[ns++] = t;
    for (double t = 2 + 2 * uniform(); t < SECONDS && nw < 32; t += 3 + 4 * uniform())
        brow[nw++] = t;
    double ph[6];
    for (int i = 0; i < 6; i++)
        ph[i] = 2 * PI * uniform();
    double syll = 0, amp = 0.3;
    for (int f = 0; f < NFRAMES; f++) {
        double t = (double)f / FPS, *a = tr->au[f];
        ParkePosef *p = &tr->pose[f];
        double nodv = 0;
        for (int i = 0; i < nn; i++)
            nodv += 6 * sin(2 * PI * 2 * (t - nod[i])) * pulse(t, nod[i], 0.15, 0.7, 0.15);
        p->yaw = 9 * sin(2 * PI * t / 7.3 + ph[0]) + 3 * sin(2 * PI * t / 2.1 + ph[1]);
        p->pitch = 2 * sin(2 * PI * t / 9.1 + ph[2]) + nodv;
        p->roll = 2.5 * sin(2 * PI * t / 11.7 + ph[3]);
        p->tx = 180 + 12 * sin(2 * PI * t / 8.3 + ph[4]) + 0.8 * p->yaw;
        p->ty = 130 + 4 * sin(2 * PI * t / 10.1 + ph[5]) + 0.6 * p->pitch;
        p->scale = 0.8 * (1 + 0.03 * sin(2 * PI * t / 13.0 + ph[0]));
        /* filtered tracker jitter */
        p->yaw += 0.04 * gauss();
        p->pitch += 0.04 * gauss();
        p->roll += 0.03 * gauss();
        p->tx += 0.06 * gauss();
        p->ty += 0.06 * gauss();
        p->scale *= 1 + 0.0004 * gauss();
        memset(a, 0, NAUS * sizeof(*a));
        /* talking turns: 0-8 s, 11-19 s, 23-30 s, syllables near 4 Hz */
        int talking = t < 8 || (t > 11 && t < 19) || t > 23;
        syll += 2 * PI * (3.5 + 1.0 * uniform()) / FPS;
        if (uniform() < 0.05)
            amp = 0.15 + 0.35 * uniform();
        if (talking) {
            double open = amp * (0.5 + 0.5 * sin(syll));
            a[I_AU26] = open;
            a[I_AU25] = fmin(1, 1.4 * open + 0.05);
            a[I_AU10] = 0.1 * open;
        }
        for (int i = 0; i < nb; i++)
            a[I_AU45] += pulse(t, blink[i], 0.06, 0.04, 0.10);
        for (int i = 0; i < ns; i++) {
            double s = pulse(t, smile[i], 0.5, 2.0, 0.7);
            a[I_AU12] += 0.7 * s;
            a[I_AU6] += 0.4 * s;
        }
        for (int i = 0; i < nw; i++) {
            double b = talking ? pulse(t, brow[i], 0.2, 0.4, 0.3) : 0;
            a[I_AU1] += 0.5 * b;
            a[I_AU2] += 0.4 * b;
        }
        for (int i = 0; i < NAUS; i++)
            a[i] += 0.004 * gauss();
    }
}

static void quantise_track(const Track *tr, const ParkeSequenceHeader *sh,
                           ParkeQuantParams *q)
{
    for (int f = 0; f < NFRAMES; f++) {
        const ParkePosef *p = &tr->pose[f];
        ParkePose x = {
            (int32_t)lrint(p->yaw / 360 * 65536), (int32_t)lrint(p->pitch / 360 * 65536),
            (int32_t)lrint(p->roll / 360 * 65536), (int32_t)lrint(p->tx * 65536),
            (int32_t)lrint(p->ty * 65536), (int32_t)lrint(p->scale * 65536) };
        int32_t au[NAUS];
        for (int i = 0; i < NAUS; i++)
            au[i] = (int32_t)lrint(tr->au[f][i] * 4096);
        parke_quantise(sh, &x, au, &q[f]);
    }
}

typedef struct Config {
    const char *name;
    int group;          /* frames per packet */
    int refresh;        /* absolute group every this many frames, 0 = only the first */
    uint8_t flags;      /* PARKE_SEQ_FLAG_PRED2_* */
} Config;

typedef struct Result {
    double param_bits;  /* frames payload bits per frame */
    double packet_bits; /* with packet header and CRC */
    double abs_bits;    /* bits of the absolute groups per absolute frame */
} Result;

static int run(const Config *c, const ParkeQuantParams *q, ParkeSequenceHeader sh, Result *res)
{
    sh.flags = c->flags;
    ParkeFrameCoder enc, dec;
    if (parke_frame_coder_init(&enc, &sh, &q[0]) < 0 || parke_frame_coder_init(&dec, &sh, &q[0]) < 0)
        return -1;
    static ParkeMsgFrames m, back;
    uint8_t buf[PARKE_PACKET_MAX_PAYLOAD];
    uint32_t se[PARKE_MAX_GROUP_FRAMES], sd[PARKE_MAX_GROUP_FRAMES];
    long total = 0, groups = 0, abs_total = 0, abs_groups = 0;
    for (int f = 0; f < NFRAMES; f += c->group) {
        memset(&m, 0, sizeof(m));
        m.count = (uint8_t)(NFRAMES - f < c->group ? NFRAMES - f : c->group);
        m.absolute = f == 0 || (c->refresh && f % c->refresh == 0);
        for (int i = 0; i < m.count; i++)
            m.frame[i] = q[f + i];
        ParkeBitWriter bw;
        parke_bw_init(&bw, buf, sizeof(buf));
        int n = parke_msg_frames_write(&bw, &enc, (uint32_t)f, &m, se);
        ParkeBitReader br;
        parke_br_init(&br, buf, (size_t)(n > 0 ? n : 0));
        if (n < 0 || parke_msg_frames_parse(&br, &dec, (uint32_t)f, &back, sd) < 0)
            return -1;
        for (int i = 0; i < m.count; i++)
            if (se[i] != sd[i] || memcmp(&back.frame[i], &m.frame[i], sizeof(m.frame[i])))
                return -1;
        total += n;
        groups++;
        if (m.absolute && c->group == 1) {
            abs_total += n;
            abs_groups++;
        }
    }
    res->param_bits = 8.0 * total / NFRAMES;
    res->packet_bits = 8.0 * (total + groups * (PARKE_PACKET_HEADER + PARKE_PACKET_CRC)) / NFRAMES;
    res->abs_bits = abs_groups ? 8.0 * abs_total / abs_groups : 0;
    return 0;
}

int main(void)
{
    const char *s = getenv("PARKE_SEED");
    unsigned long long seed = s ? strtoull(s, NULL, 0) : 1;
    rng = seed * 2654435761u + 1;
    static Track tr;
    static ParkeQuantParams q[NFRAMES];
    generate(&tr);
    ParkeSequenceHeader sh;
    parke_sequence_header_default(&sh, 360, 288, (int32_t)lrint(0.8 * 65536));
    sh.num_aus = NAUS;
    for (int i = 0; i < NAUS; i++)
        sh.au_unit[i] = (uint8_t)i;
    quantise_track(&tr, &sh, q);
    const Config cfg[] = {
        { "1 frame/packet, order-1 prediction", 1, 0, 0 },
        { "5 frames/packet, order-1", 5, 0, 0 },
        { "5 frames/packet, order-2 pose", 5, 0, PARKE_SEQ_FLAG_PRED2_POSE },
        { "5 frames/packet, order-2 pose+AU", 5, 0, PARKE_SEQ_FLAG_PRED2_POSE | PARKE_SEQ_FLAG_PRED2_AU },
        { "5 frames/packet, order-1, absolute every 1 s", 5, 25, 0 },
        { "5 frames/packet, order-2 pose, absolute every 1 s", 5, 25, PARKE_SEQ_FLAG_PRED2_POSE },
        { "10 frames/packet, order-1, absolute every 2 s", 10, 50, 0 },
        { "25 frames/packet, order-1, absolute every 1 s", 25, 25, 0 },
        { "1 frame/packet, absolute every frame", 1, 1, 0 },
    };
    printf("## Frame-parameter coding (bench-params)\n\n");
    printf("Synthetic track, %d fps, %d s (%d frames), seed %llu: 6 pose components and %d AUs, "
           "steps %.4f degree, 0.25 px, scale %u/65536 px/mm (0.2 %%), AU 1/32.  "
           "\"params\" counts the frames() payload only, \"packets\" adds the %d-byte packet "
           "header and CRC.  MPEG-4 FAPs need about 70 bits/frame; the goal is 40.\n\n",
           FPS, SECONDS, NFRAMES, seed, NAUS, sh.pose_step[0] * 360.0 / 65536,
           sh.pose_step[PARKE_POSE_SCALE], PARKE_PACKET_HEADER + PARKE_PACKET_CRC);
    printf("AUs:");
    for (int i = 0; i < NAUS; i++)
        printf(" %s", au_names[i]);
    printf(".\n\n");
    printf("| configuration | params bits/frame | packets bits/frame | packets kbit/s |\n");
    printf("|---|---:|---:|---:|\n");
    for (size_t i = 0; i < sizeof(cfg) / sizeof(cfg[0]); i++) {
        Result r;
        if (run(&cfg[i], q, sh, &r) < 0) {
            fprintf(stderr, "bench-params: %s: encode/decode mismatch\n", cfg[i].name);
            return 1;
        }
        printf("| %s | %.1f | %.1f | %.2f |\n", cfg[i].name, r.param_bits, r.packet_bits,
               r.packet_bits * FPS / 1000);
    }
    printf("\n");
    return 0;
}
