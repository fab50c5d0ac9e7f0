/*
 * Shape predictor: a small synthetic model written here in dlib's format
 * (known answers for the tree walk and the box maps), corrupt and truncated
 * files, agreement with reference.json, and NME on the annotated photos.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <dirent.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>

#include <cmocka.h>

#include "cascade.h"
#include "media.h"
#include "pts.h"
#include "shape_predictor.h"
#include "shape_predictor_internal.h"
#include "face_test_util.h"

/* ---- a writer for dlib's serialization (FACE-DATA-FORMATS.md a.1, a.2) ---- */

typedef struct Buf {
    uint8_t d[64 * 1024];
    size_t n;
} Buf;

static void put_int(Buf *b, int64_t v)
{
    uint64_t u = v < 0 ? (uint64_t)-v : (uint64_t)v;
    uint8_t bytes[8];
    int n = 0;
    do {
        bytes[n++] = (uint8_t)(u & 0xff);
        u >>= 8;
    } while (u);
    b->d[b->n++] = (uint8_t)(n | (v < 0 ? 0x80 : 0));
    memcpy(b->d + b->n, bytes, (size_t)n);
    b->n += (size_t)n;
}

static void put_float(Buf *b, float v)
{
    int e;
    double m = frexp(v, &e);
    int64_t mi = (int64_t)(m * (1 << 24));
    e -= 24;
    for (int i = 0; i < 8 && mi && !(mi & 0xff); i++)
        mi /= 256, e += 8;
    put_int(b, mi);
    put_int(b, e);
}

static void put_shape(Buf *b, const float *v)
{
    put_int(b, -136);
    put_int(b, -1);
    for (int i = 0; i < 136; i++)
        put_float(b, v[i]);
}

/* Offsets of some fields, for the corruption tests. */
typedef struct Layout {
    size_t version, nlevels, ntrees0, nsplits0, idx0, anchors, anchor0, trailer;
} Layout;

/*
 * 2 levels x 2 trees of depth 2 (3 splits, 4 leaves), 4 feature pixels.
 * thresh decides the walk: +1e6 always goes right (leaf 3), -1e6 left (leaf 0).
 * Leaf k of tree t adds (k + 1) * 0.001 * (t + 1) to every coordinate.
 */
static void synth_model(Buf *b, float thresh, Layout *lay)
{
    float init[136], leaf[136];
    b->n = 0;
    for (int i = 0; i < 68; i++) {
        init[2 * i] = 0.1f + 0.8f * (float)(i % 9) / 8;
        init[2 * i + 1] = 0.2f + 0.8f * (float)(i / 9) / 7;
    }
    lay->version = b->n;
    put_int(b, 1);
    put_shape(b, init);
    lay->nlevels = b->n;
    put_int(b, 2);
    for (int l = 0; l < 2; l++) {
        if (l == 0)
            lay->ntrees0 = b->n;
        put_int(b, 2);
        for (int t = 0; t < 2; t++) {
            if (l == 0 && t == 0)
                lay->nsplits0 = b->n;
            put_int(b, 3);
            for (int s = 0; s < 3; s++) {
                if (l == 0 && t == 0 && s == 0)
                    lay->idx0 = b->n;
                put_int(b, s);
                put_int(b, 3 - s);
                put_float(b, thresh);
            }
            put_int(b, 4);
            for (int k = 0; k < 4; k++) {
                for (int i = 0; i < 136; i++)
                    leaf[i] = (float)(k + 1) * 0.001f * (float)(t + 1);
                put_shape(b, leaf);
            }
        }
    }
    lay->anchors = b->n;
    put_int(b, 2);
    for (int l = 0; l < 2; l++) {
        put_int(b, 4);
        for (int k = 0; k < 4; k++) {
            if (l == 0 && k == 0)
                lay->anchor0 = b->n;
            put_int(b, k * 10);
        }
    }
    put_int(b, 2);
    for (int l = 0; l < 2; l++) {
        put_int(b, 4);
        for (int k = 0; k < 8; k++)
            put_float(b, 0.01f * (float)k - 0.03f);
    }
    lay->trailer = b->n;
}

static int load_buf(const Buf *b, size_t n, char *err)
{
    ParkeShapePredictor *sp = NULL;
    err[0] = 0;
    int ret = parke_shape_predictor_load_memory(&sp, b->d, n, err, 256);
    if (ret == 0)
        parke_shape_predictor_free(&sp);
    else
        assert_null(sp);
    return ret;
}

static Buf buf, buf2;

static void test_synthetic_model(void **state)
{
    Layout lay;
    char err[256];
    ParkeShapePredictor *sp;
    float pts[68][2], box[4] = { 10, 20, 109, 119 }, ib[4];
    uint8_t img[64 * 64];
    memset(img, 100, sizeof(img));
    for (int side = 0; side < 2; side++) {
        synth_model(&buf, side ? -1e6f : 1e6f, &lay);
        assert_int_equal(parke_shape_predictor_load_memory(&sp, buf.d, buf.n, err, sizeof(err)), 0);
        int l, t, d, p;
        parke_shape_predictor_layout(sp, &l, &t, &d, &p);
        assert_true(l == 2 && t == 2 && d == 2 && p == 4);
        assert_int_equal(parke_shape_predictor_fit(sp, img, 64, 64, 64, box, pts), 0);
        /* right: leaf 3 adds 0.004 and 0.008 per level; left: leaf 0, 0.001 and 0.002 */
        float add = side ? 2 * 0.003f : 2 * 0.012f;
        for (int i = 0; i < 68; i++) {
            float x0 = 0.1f + 0.8f * (float)(i % 9) / 8, y0 = 0.2f + 0.8f * (float)(i / 9) / 7;
            assert_float_equal(pts[i][0], 10 + (x0 + add) * 99, 1e-3);
            assert_float_equal(pts[i][1], 20 + (y0 + add) * 99, 1e-3);
        }
        /* the implied box of the mean shape placed in a box is that box */
        for (int i = 0; i < 68; i++) {
            pts[i][0] = 10 + (0.1f + 0.8f * (float)(i % 9) / 8) * 99;
            pts[i][1] = 20 + (0.2f + 0.8f * (float)(i / 9) / 7) * 99;
        }
        parke_shape_implied_box(sp, pts, ib);
        for (int i = 0; i < 4; i++)
            assert_float_equal(ib[i], box[i], 1e-2);
        parke_shape_predictor_free(&sp);
    }
}

/* (c) every truncation of the small model is a clean error naming the offset. */
static void test_truncated_synthetic(void **state)
{
    Layout lay;
    char err[256];
    synth_model(&buf, 0, &lay);
    for (size_t n = 0; n < buf.n; n++) {
        int ret = load_buf(&buf, n, err);
        if (ret != PARKE_ERR_DATA)
            fail_msg("truncated at %zu of %zu: got %d (%s)", n, buf.n, ret, err);
        if (n > 0)
            assert_non_null(strstr(err, "offset"));
    }
    buf.d[buf.n] = 0x01;
    assert_int_equal(load_buf(&buf, buf.n + 1, err), PARKE_ERR_DATA); /* trailing byte */
    assert_non_null(strstr(err, "trailing"));
}

static int corrupt(const Layout *lay, size_t at, const uint8_t *bytes, size_t n, size_t drop,
                   char *err)
{
    (void)lay;
    memcpy(buf2.d, buf.d, at);
    memcpy(buf2.d + at, bytes, n);
    memcpy(buf2.d + at + n, buf.d + at + drop, buf.n - at - drop);
    buf2.n = buf.n + n - drop;
    ParkeShapePredictor *sp = NULL;
    err[0] = 0;
    int ret = parke_shape_predictor_load_memory(&sp, buf2.d, buf2.n, err, 256);
    parke_shape_predictor_free(&sp);
    return ret;
}

/* (c) flipped counts and values: each is refused with a reason. */
static void test_corrupt_counts(void **state)
{
    Layout lay;
    char err[256];
    synth_model(&buf, 0, &lay);
    static const struct { int field; uint8_t bytes[4]; size_t n; int ret; } cases[] = {
        { 0, { 0x01, 0x02 }, 2, PARKE_ERR_UNSUPPORTED },       /* version 2 */
        { 0, { 0x81, 0x01 }, 2, PARKE_ERR_UNSUPPORTED },       /* version -1 */
        { 1, { 0x01, 0x3c }, 2, PARKE_ERR_DATA },              /* 60 levels: past the file */
        { 1, { 0x02, 0xff, 0xff }, 3, PARKE_ERR_DATA },        /* 65535 levels: past the limit */
        { 2, { 0x04, 0xff, 0xff, 0xff }, 4, PARKE_ERR_DATA },  /* a huge tree count */
        { 2, { 0x01, 0x00 }, 2, PARKE_ERR_DATA },              /* no trees */
        { 3, { 0x01, 0x04 }, 2, PARKE_ERR_DATA },              /* 4 splits: not 2^d - 1 */
        { 3, { 0x81, 0x03 }, 2, PARKE_ERR_DATA },              /* -3 splits */
        { 4, { 0x01, 0x09 }, 2, PARKE_ERR_DATA },              /* split pixel 9 of 4 */
        { 4, { 0x70, 0x00 }, 2, PARKE_ERR_DATA },              /* bad control byte */
        { 4, { 0x09, 0x00 }, 2, PARKE_ERR_DATA },              /* 9-byte integer */
        { 5, { 0x01, 0x03 }, 2, PARKE_ERR_DATA },              /* anchor lists 3 != 2 */
        { 6, { 0x01, 0x44 }, 2, PARKE_ERR_DATA },              /* anchor 68 */
    };
    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        size_t at[] = { lay.version, lay.nlevels, lay.ntrees0, lay.nsplits0, lay.idx0,
                        lay.anchors, lay.anchor0 };
        /* every replaced field is a small integer written in 2 bytes */
        int ret = corrupt(&lay, at[cases[i].field], cases[i].bytes, cases[i].n, 2, err);
        if (ret != cases[i].ret)
            fail_msg("case %zu: got %d (%s), want %d", i, ret, err, cases[i].ret);
        assert_non_null(strstr(err, "offset"));
    }
    /* a NaN leaf (special exponent 32002) */
    Buf *b = &buf2;
    memcpy(b->d, buf.d, buf.n);
    b->n = lay.idx0 + 4; /* after idx1, idx2 of split 0: its threshold */
    put_int(b, 1);
    put_int(b, 32002);
    size_t old = lay.idx0 + 4;
    /* skip the original threshold (mantissa + exponent) */
    size_t p = old;
    for (int k = 0; k < 2; k++)
        p += 1 + (buf.d[p] & 0x0f);
    memcpy(b->d + b->n, buf.d + p, buf.n - p);
    b->n += buf.n - p;
    ParkeShapePredictor *sp = NULL;
    assert_int_equal(parke_shape_predictor_load_memory(&sp, b->d, b->n, err, sizeof(err)),
                     PARKE_ERR_DATA);
    assert_non_null(strstr(err, "non-finite"));
}

/* Random byte changes (fixed seed): every load ends in success or a clean error. */
static void test_random_corruptions(void **state)
{
    Layout lay;
    char err[256];
    unsigned seed = 777;
    uint8_t img[32 * 32];
    memset(img, 60, sizeof(img));
    synth_model(&buf, 0.5f, &lay);
    print_message("seed %u\n", seed);
    int ok = 0;
    for (int iter = 0; iter < 3000; iter++) {
        memcpy(buf2.d, buf.d, buf.n);
        buf2.n = buf.n;
        int flips = 1 + iter % 3;
        for (int k = 0; k < flips; k++) {
            seed = seed * 1103515245u + 12345u;
            size_t at = (seed >> 8) % buf.n;
            seed = seed * 1103515245u + 12345u;
            buf2.d[at] = (uint8_t)(seed >> 16);
        }
        ParkeShapePredictor *sp = NULL;
        int ret = parke_shape_predictor_load_memory(&sp, buf2.d, buf2.n, err, sizeof(err));
        if (ret == 0) {
            float pts[68][2], box[4] = { 2, 3, 20, 21 };
            assert_int_equal(parke_shape_predictor_fit(sp, img, 32, 32, 32, box, pts), 0);
            ok++;
        } else {
            assert_true(ret == PARKE_ERR_DATA || ret == PARKE_ERR_UNSUPPORTED);
            assert_null(sp);
            assert_true(strlen(err) > 0);
        }
        parke_shape_predictor_free(&sp);
    }
    print_message("%d of 3000 corrupted models still loaded\n", ok);
}

static void test_bad_arguments(void **state)
{
    Layout lay;
    char err[256];
    ParkeShapePredictor *sp;
    float pts[68][2], box[4] = { 0, 0, 10, 10 };
    uint8_t px = 7;
    synth_model(&buf, 0, &lay);
    assert_int_equal(parke_shape_predictor_load_memory(&sp, buf.d, buf.n, err, sizeof(err)), 0);
    assert_int_equal(parke_shape_predictor_fit(sp, &px, 0, 1, 1, box, pts), PARKE_ERR(EINVAL));
    assert_int_equal(parke_shape_predictor_fit(sp, NULL, 1, 1, 1, box, pts), PARKE_ERR(EINVAL));
    box[2] = NAN;
    assert_int_equal(parke_shape_predictor_fit(sp, &px, 1, 1, 1, box, pts), PARKE_ERR(EINVAL));
    /* a 1x1 image and a box far outside are fine: every sample reads as 0 */
    float far[4] = { 5000, 5000, 5100, 5100 };
    assert_int_equal(parke_shape_predictor_fit(sp, &px, 1, 1, 1, far, pts), 0);
    assert_true(isfinite(pts[0][0]) && pts[0][0] > 4000);
    parke_shape_predictor_free(&sp);
    sp = (ParkeShapePredictor *)1;
    assert_int_equal(parke_shape_predictor_load(&sp, "/nonexistent/x.dat", err, sizeof(err)),
                     PARKE_ERR(ENOENT));
    assert_null(sp);
}

/* ---- the cache of the parsed model (shape_predictor_cache.c) ---- */

/* Every array and field the fit reads, equal. */
static void assert_same_model(const ParkeShapePredictor *a, const ParkeShapePredictor *b)
{
    assert_true(a->nlevels == b->nlevels && a->depth == b->depth && a->nsplits == b->nsplits &&
                a->nleaves == b->nleaves);
    assert_memory_equal(a->initial, b->initial, sizeof(a->initial));
    assert_memory_equal(a->init_centred, b->init_centred, sizeof(a->init_centred));
    assert_memory_equal(a->init_mean, b->init_mean, sizeof(a->init_mean));
    assert_true(a->init_norm == b->init_norm);
    for (int l = 0; l < a->nlevels; l++) {
        const ParkeSpLevel *x = &a->level[l], *y = &b->level[l];
        assert_true(x->ntrees == y->ntrees && x->npixels == y->npixels);
        size_t nt = (size_t)x->ntrees;
        assert_memory_equal(x->splits, y->splits, sizeof(ParkeSpSplit) * nt * a->nsplits);
        assert_memory_equal(x->leaves, y->leaves, sizeof(float) * 136 * nt * a->nleaves);
        assert_memory_equal(x->anchor, y->anchor, sizeof(uint16_t) * (size_t)x->npixels);
        assert_memory_equal(x->delta, y->delta, sizeof(float) * 2 * (size_t)x->npixels);
    }
}

/* The one *.cache file in dir (path into out), or 0 when there is none. */
static int find_cache(const char *dir, char *out, size_t len)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    while (d && (e = readdir(d)))
        if (strlen(e->d_name) > 6 && !strcmp(e->d_name + strlen(e->d_name) - 6, ".cache")) {
            snprintf(out, len, "%s/%s", dir, e->d_name);
            n++;
        }
    if (d)
        closedir(d);
    assert_true(n <= 1);
    return n;
}

static void write_file(const char *path, const uint8_t *d, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(d, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

/* Load path through the cache in dir; returns from_cache. */
static int load_cached(const char *path, const char *dir, ParkeShapePredictor **sp)
{
    char err[256];
    int from = -1;
    parke_shape_predictor_free(sp);
    if (parke_shape_predictor_load_cached(sp, path, dir, &from, err, sizeof(err)))
        fail_msg("%s", err);
    assert_non_null(*sp);
    return from;
}

static void remove_tree(const char *root, const char *model, const char *dir)
{
    char cache[1200];
    while (find_cache(dir, cache, sizeof(cache)))
        unlink(cache);
    rmdir(dir);
    unlink(model);
    rmdir(root);
}

/*
 * A missing cache is written (its directory made), a good one read back as the
 * same model; a corrupt, truncated or stale one is ignored, the source parsed
 * and the cache written again; a cache that cannot be written is no error.
 */
static void test_cache(void **state)
{
    Layout lay;
    char root[256], model[300], dir[300], cache[1200], err[256];
    snprintf(root, sizeof(root), "%s/parke_sp_cache_XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    assert_non_null(mkdtemp(root));
    snprintf(model, sizeof(model), "%s/model.dat", root);
    snprintf(dir, sizeof(dir), "%s/cache/parke", root); /* two levels missing */
    synth_model(&buf, 1e6f, &lay);
    write_file(model, buf.d, buf.n);
    ParkeShapePredictor *ref = NULL, *sp = NULL;
    assert_int_equal(parke_shape_predictor_load(&ref, model, err, sizeof(err)), 0);

    assert_int_equal(load_cached(model, dir, &sp), 0);
    assert_int_equal(find_cache(dir, cache, sizeof(cache)), 1);
    assert_int_equal(load_cached(model, dir, &sp), 1);
    assert_same_model(ref, sp);
    /* from the cache, all levels' leaves are one block, level after level */
    assert_true(sp->nlevels > 1);
    assert_ptr_equal(sp->level[0].leaves, sp->leaf_block);
    for (int l = 1; l < sp->nlevels; l++)
        assert_ptr_equal(sp->level[l].leaves, sp->level[l - 1].leaves + (size_t)sp->level[l - 1].ntrees *
                                                                          sp->nleaves * PARKE_SP_COORDS);
    assert_null(ref->leaf_block);

    /* a flipped bit anywhere (header, a leaf, the last delta), then the file cut */
    struct stat st;
    assert_int_equal(stat(cache, &st), 0);
    off_t size = st.st_size, at[] = { 3, 100, size / 2, size - 1 };
    for (int i = 0; i < 5; i++) {
        int fd = open(cache, O_RDWR);
        assert_true(fd >= 0);
        if (i < 4) {
            uint8_t c;
            assert_int_equal(pread(fd, &c, 1, at[i]), 1);
            c ^= 0x10;
            assert_int_equal(pwrite(fd, &c, 1, at[i]), 1);
        } else {
            assert_int_equal(ftruncate(fd, size - 8), 0);
        }
        close(fd);
        assert_int_equal(load_cached(model, dir, &sp), 0);
        assert_same_model(ref, sp);
        assert_int_equal(load_cached(model, dir, &sp), 1); /* written again */
        assert_same_model(ref, sp);
    }

    /* stale: a new mtime; then other bytes of the same size under the old mtime */
    assert_int_equal(stat(model, &st), 0);
    struct timespec t[2] = { st.st_atim, st.st_mtim };
    t[1].tv_sec += 10;
    assert_int_equal(utimensat(AT_FDCWD, model, t, 0), 0);
    assert_int_equal(load_cached(model, dir, &sp), 0);
    assert_int_equal(load_cached(model, dir, &sp), 1);
    synth_model(&buf2, -1e6f, &lay);
    assert_int_equal(buf2.n, buf.n);
    int fd = open(model, O_WRONLY);
    assert_true(fd >= 0);
    assert_int_equal(pwrite(fd, buf2.d, buf2.n, 0), (ssize_t)buf2.n);
    close(fd);
    assert_int_equal(utimensat(AT_FDCWD, model, t, 0), 0);
    assert_int_equal(load_cached(model, dir, &sp), 0);
    assert_true(sp->level[0].splits[0].thresh == -1e6f);
    assert_int_equal(load_cached(model, dir, &sp), 1);
    assert_true(sp->level[0].splits[0].thresh == -1e6f);

    /* a cache directory that cannot exist (below a regular file), and none */
    char bad[400];
    snprintf(bad, sizeof(bad), "%s/sub", model);
    assert_int_equal(load_cached(model, bad, &sp), 0);
    assert_int_equal(load_cached(model, bad, &sp), 0);
    assert_int_equal(load_cached(model, NULL, &sp), 0);
    assert_int_equal(load_cached(model, "", &sp), 0);
    /* a missing source is the parser's error, cache or not */
    int from = -1;
    parke_shape_predictor_free(&sp);
    assert_int_equal(parke_shape_predictor_load_cached(&sp, "/nonexistent/x.dat", dir, &from, err,
                                                       sizeof(err)),
                     PARKE_ERR(ENOENT));
    assert_null(sp);
    assert_int_equal(from, 0);

    parke_shape_predictor_free(&ref);
    remove_tree(root, model, dir);
    snprintf(cache, sizeof(cache), "%s/cache", root);
    rmdir(cache);
    rmdir(root);
    assert_int_equal(access(root, F_OK), -1);
}

/* parke_cache_dir: XDG_CACHE_HOME if absolute, else HOME/.cache. */
static void test_cache_dir(void **state)
{
    char d[64], *xdg = getenv("XDG_CACHE_HOME"), *home = getenv("HOME");
    char keep_xdg[1024] = "", keep_home[1024] = "";
    if (xdg)
        snprintf(keep_xdg, sizeof(keep_xdg), "%s", xdg);
    if (home)
        snprintf(keep_home, sizeof(keep_home), "%s", home);
    setenv("XDG_CACHE_HOME", "/x/y", 1);
    setenv("HOME", "/h", 1);
    assert_int_equal(parke_cache_dir(d, sizeof(d)), 0);
    assert_string_equal(d, "/x/y/parke");
    setenv("XDG_CACHE_HOME", "relative", 1);
    assert_int_equal(parke_cache_dir(d, sizeof(d)), 0);
    assert_string_equal(d, "/h/.cache/parke");
    unsetenv("XDG_CACHE_HOME");
    assert_int_equal(parke_cache_dir(d, sizeof(d)), 0);
    assert_string_equal(d, "/h/.cache/parke");
    unsetenv("HOME");
    assert_int_equal(parke_cache_dir(d, sizeof(d)), PARKE_ERR(ENOENT));
    setenv("HOME", "/a-long-home-directory-name-that-does-not-fit-the-buffer", 1);
    assert_int_equal(parke_cache_dir(d, sizeof(d)), PARKE_ERR(ENAMETOOLONG));
    if (xdg)
        setenv("XDG_CACHE_HOME", keep_xdg, 1);
    if (home)
        setenv("HOME", keep_home, 1);
    else
        unsetenv("HOME");
}

/* The real model: load, layout, and truncations at a few offsets. */
static const uint8_t *map_model(size_t *size)
{
    int fd = open(PARKE_SHAPE_PREDICTOR_PATH, O_RDONLY);
    struct stat st;
    if (fd < 0 || fstat(fd, &st)) {
        if (fd >= 0)
            close(fd);
        print_message("skipped: %s missing (install the Debian package libdlib-data)\n",
                      PARKE_SHAPE_PREDICTOR_PATH);
        skip();
    }
    void *m = mmap(NULL, (size_t)st.st_size, PROT_READ, MAP_PRIVATE, fd, 0);
    close(fd);
    assert_true(m != MAP_FAILED);
    *size = (size_t)st.st_size;
    return m;
}

static void test_real_model_truncated(void **state)
{
    size_t size;
    const uint8_t *m = map_model(&size);
    char err[256], path[512];
    size_t cuts[] = { 1, 3, 700, 5000, size / 2 };
    for (int i = 0; i < 5; i++) {
        ParkeShapePredictor *sp = NULL;
        assert_int_equal(parke_shape_predictor_load_memory(&sp, m, cuts[i], err, sizeof(err)),
                         PARKE_ERR_DATA);
        assert_null(sp);
        assert_non_null(strstr(err, "offset"));
    }
    /* one truncated copy through the file path */
    snprintf(path, sizeof(path), "%s/parke_test_sp_%d.dat", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp",
             (int)getpid());
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(m, 1, 100000, f), 100000);
    fclose(f);
    ParkeShapePredictor *sp = NULL;
    assert_int_equal(parke_shape_predictor_load(&sp, path, err, sizeof(err)), PARKE_ERR_DATA);
    print_message("%s\n", err);
    assert_non_null(strstr(err, "offset"));
    unlink(path);
    munmap((void *)m, size);
}

static ParkeShapePredictor *real_model;

/* The Debian model through a cache: the same arrays as parsed. */
static void test_real_model_cache(void **state)
{
    char root[256], dir[300], cache[1200], err[256];
    if (!file_exists(PARKE_SHAPE_PREDICTOR_PATH)) {
        print_message("skipped: %s missing (install the Debian package libdlib-data)\n",
                      PARKE_SHAPE_PREDICTOR_PATH);
        skip();
    }
    snprintf(root, sizeof(root), "%s/parke_sp_cache_XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    assert_non_null(mkdtemp(root));
    snprintf(dir, sizeof(dir), "%s/c", root);
    ParkeShapePredictor *ref = NULL, *sp = NULL;
    assert_int_equal(parke_shape_predictor_load(&ref, PARKE_SHAPE_PREDICTOR_PATH, err, sizeof(err)), 0);
    assert_int_equal(load_cached(PARKE_SHAPE_PREDICTOR_PATH, dir, &sp), 0);
    assert_int_equal(load_cached(PARKE_SHAPE_PREDICTOR_PATH, dir, &sp), 1);
    assert_same_model(ref, sp);
    parke_shape_predictor_free(&sp);
    parke_shape_predictor_free(&ref);
    while (find_cache(dir, cache, sizeof(cache)))
        unlink(cache);
    rmdir(dir);
    rmdir(root);
}

static ParkeShapePredictor *model_or_skip(void)
{
    char err[512];
    if (!file_exists(PARKE_SHAPE_PREDICTOR_PATH)) {
        print_message("skipped: %s missing (install the Debian package libdlib-data)\n",
                      PARKE_SHAPE_PREDICTOR_PATH);
        skip();
    }
    if (!real_model && parke_shape_predictor_load(&real_model, PARKE_SHAPE_PREDICTOR_PATH, err,
                                                  sizeof(err)))
        fail_msg("%s", err);
    return real_model;
}

/* (a) from the reference boxes, the reference points within 0.1 px mean. */
static void test_reference_fits(void **state)
{
    char dir[1024], path[1200];
    RefCase cases[REF_MAX_CASES];
    if (!reference_dir(dir, sizeof(dir))) {
        print_message("skipped: ../shared/formats/reference not found\n");
        skip();
    }
    ParkeShapePredictor *sp = model_or_skip();
    int l, t, d, p;
    parke_shape_predictor_layout(sp, &l, &t, &d, &p);
    assert_true(l == 15 && t == 500 && d == 4 && p == 500);
    int n = read_reference(dir, cases, REF_MAX_CASES), nfits = 0;
    for (int i = 0; i < n; i++) {
        int w, h;
        snprintf(path, sizeof(path), "%s/%.63s", dir, cases[i].image);
        uint8_t *g = read_pgm(path, &w, &h);
        assert_non_null(g);
        for (int k = 0; k < cases[i].nfits; k++, nfits++) {
            float pts[68][2];
            const RefFit *f = &cases[i].fits[k];
            assert_int_equal(parke_shape_predictor_fit(sp, g, w, h, w, f->box, pts), 0);
            double e = 0;
            for (int j = 0; j < 68; j++)
                e += hypot(pts[j][0] - f->pts[j][0], pts[j][1] - f->pts[j][1]);
            if (e / 68 > 0.1)
                fail_msg("%s: mean error %.4f px", cases[i].image, e / 68);
        }
        free(g);
    }
    assert_true(nfits >= 4);
}

static double nme(const float p[68][2], const float gt[68][2])
{
    double e = 0, d = hypot(gt[36][0] - gt[45][0], gt[36][1] - gt[45][1]);
    for (int i = 0; i < 68; i++)
        e += hypot(p[i][0] - gt[i][0], p[i][1] - gt[i][1]);
    return e / 68 / d;
}

/* (b) NME against the hand-placed points of the photos. */
static void test_nme_photos(void **state)
{
    static const struct { const char *img, *pts; double from_det, from_gt; } photos[] = {
        { "takeo.ppm", "takeo.pts", 0.08, 0.08 },      /* frontal: detector + re-box */
        { "einstein.jpg", "einstein.pts", -1, 0.10 },  /* the detector misses it */
        { "breakingbad.jpg", "breakingbad.pts", -1, 0.10 }, /* 3/4 profile */
    };
    const char *data = shared_data();
    if (!data) {
        print_message("skipped: ../shared/data not found (PARKE_SHARED_DATA)\n");
        skip();
    }
    ParkeShapePredictor *sp = model_or_skip();
    ParkeCascade *c = NULL;
    char err[512], path[1200];
    if (!file_exists(PARKE_CASCADE_LBP_PATH) ||
        parke_cascade_load(&c, PARKE_CASCADE_LBP_PATH, err, sizeof(err))) {
        print_message("skipped: opencv-data not installed\n");
        skip();
    }
    for (int i = 0; i < 3; i++) {
        ParkePicture pic;
        float gt[68][2], p[68][2], box[4];
        snprintf(path, sizeof(path), "%s/images/%s", data, photos[i].img);
        assert_int_equal(parke_image_load(path, &pic, err, sizeof(err)), 0);
        snprintf(path, sizeof(path), "%s/images/%s", data, photos[i].pts);
        assert_int_equal(parke_pts_load(path, gt, err, sizeof(err)), 0);
        for (int k = 0; k < 68; k++)
            gt[k][0] -= 0.5f, gt[k][1] -= 0.5f; /* pixel-corner frame -> dlib */
        uint8_t *g = malloc((size_t)pic.w * pic.h);
        assert_non_null(g);
        for (int y = 0; y < pic.h; y++)
            for (int x = 0; x < pic.w; x++) {
                int v = (int)lrint((pic.data[0][y * pic.stride[0] + x] - 16) * 255.0 / 219.0);
                g[y * pic.w + x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
            }
        parke_shape_implied_box(sp, gt, box);
        assert_int_equal(parke_shape_predictor_fit(sp, g, pic.w, pic.h, pic.w, box, p), 0);
        double e = nme(p, gt);
        print_message("%s: NME from the ground-truth box %.4f\n", photos[i].img, e);
        assert_true(e < photos[i].from_gt);
        if (photos[i].from_det > 0) {
            ParkeRect r;
            int n;
            assert_int_equal(parke_cascade_detect(c, g, pic.w, pic.h, pic.w, NULL, &r, 1, &n), 0);
            assert_int_equal(n, 1);
            assert_int_equal(parke_shape_predictor_fit_detection(sp, g, pic.w, pic.h, pic.w, &r,
                                                                 1, 1, p, box), 0);
            e = nme(p, gt);
            print_message("%s: NME from the LBP detection + re-box %.4f\n", photos[i].img, e);
            assert_true(e < photos[i].from_det);
        }
        free(g);
        parke_picture_free(&pic);
    }
    parke_cascade_free(&c);
}

static int teardown(void **state)
{
    parke_shape_predictor_free(&real_model);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_synthetic_model),
        cmocka_unit_test(test_truncated_synthetic),
        cmocka_unit_test(test_corrupt_counts),
        cmocka_unit_test(test_random_corruptions),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_real_model_truncated),
        cmocka_unit_test(test_cache),
        cmocka_unit_test(test_cache_dir),
        cmocka_unit_test(test_real_model_cache),
        cmocka_unit_test(test_reference_fits),
        cmocka_unit_test(test_nme_photos),
    };
    return cmocka_run_group_tests(tests, NULL, teardown);
}
