/*
 * Renderer speed: frames per second at 360x288 and 640x480 with the head
 * about a third of the picture height, a Markdown table on stdout; the
 * built-in generic model (when the library has one) and a synthetic head.
 * Usage: bench-render [frames]   (default 1000; best of 3 runs)
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "../unit/synth_head.h"
#include "model.h"
#include "render.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* Seconds per frame, best of three runs of n frames of a moving head. */
static double run(ParkeRenderer *r, const ParkePose *kp, int n, ParkePicture *out)
{
    double best = 1e30;
    for (int rep = 0; rep < 3; rep++) {
        double t0 = now();
        for (int i = 0; i < n; i++) {
            ParkePose p = *kp;
            double ph = i * 0.05;
            p.yaw = (int32_t)(3641 * sin(ph));             /* +-20 degrees */
            p.pitch = (int32_t)(1500 * sin(ph * 0.7));
            p.roll = (int32_t)(800 * sin(ph * 0.3));
            p.tx += (int32_t)(6 * 65536 * sin(ph * 0.5));
            int32_t au = (int32_t)(2048 + 2048 * sin(ph * 1.3));
            if (parke_renderer_draw(r, &p, &au, 1, out) < 0) {
                fprintf(stderr, "bench-render: draw failed\n");
                exit(1);
            }
        }
        double t = (now() - t0) / n;
        best = t < best ? t : best;
    }
    return best;
}

/* Head height in mm (for the scale that makes it a third of the picture). */
static double model_height(const ParkeModel *m)
{
    int32_t lo = INT32_MAX, hi = INT32_MIN;
    for (uint32_t v = 0; v < m->nverts; v++) {
        lo = m->verts[v].y < lo ? m->verts[v].y : lo;
        hi = m->verts[v].y > hi ? m->verts[v].y : hi;
    }
    return (hi - lo) / 65536.0;
}

static int bench_model(const ParkeModel *m, const char *mname, int n)
{
    static const int sizes[2][2] = { { 360, 288 }, { 640, 480 } };
    static const char *name[3] = { "all", "warp only", "head only" };
    double mh = model_height(m);
    for (int s = 0; s < 2; s++) {
        int w = sizes[s][0], h = sizes[s][1];
        ParkePicture key, out;
        if (parke_picture_alloc(&key, w, h) || parke_picture_alloc(&out, w, h))
            return 1;
        synth_texture(&key);
        ParkePose kp = { 0, 0, 0, (w / 2) << 16, (h / 2) << 16, (int32_t)(h / 3.0 / mh * 65536) };
        for (int mode = 0; mode < 3; mode++) {
            ParkeRenderSettings st;
            parke_render_default_settings(&st);
            st.draw_head = mode != 1;
            st.draw_warp = mode != 2;
            ParkeRenderer *r;
            if (parke_renderer_create(&st, &r) ||
                parke_renderer_set_keyframe(r, m, &key, &kp, NULL, 0, 600 << 16))
                return 1;
            double t = run(r, &kp, n, &out);
            printf("| %s (%u tris) | %dx%d | %s | %.3f | %.0f |\n", mname, m->ntris, w, h,
                   name[mode], t * 1e3, 1 / t);
            parke_renderer_free(&r);
        }
        parke_picture_free(&key);
        parke_picture_free(&out);
    }
    return 0;
}

int main(int argc, char **argv)
{
    int n = argc > 1 ? atoi(argv[1]) : 1000;
    ParkeModel *m = synth_head();
    const ParkeModel *b = parke_model_builtin();
    printf("## Renderer speed (bench-render)\n\n");
    printf("%d frames of a moving head (yaw +-20 deg, pitch, roll, jaw), best of 3;\n"
           "head a third of the picture height, perspective f = 600 px\n\n", n);
    printf("| model | size | passes | ms/frame | frames/s |\n|---|---|---|---|---|\n");
    int err = (b && bench_model(b, "built-in", n)) || bench_model(m, "synthetic", n);
    synth_head_free(m);
    return err;
}
