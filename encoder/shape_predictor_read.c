/*
 * Reader of dlib's serialized shape_predictor (FACE-DATA-FORMATS.md a.1-a.4).
 * The file is one stream of variable-length integers and floats with no
 * header; a byte cursor walks it with a sticky error.  No count is trusted:
 * each is checked against a limit and against the bytes that are left (every
 * element takes at least a known number of bytes) before anything is
 * allocated, so a corrupt 10-byte file cannot ask for gigabytes.
 */
#include <fcntl.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "shape_predictor_internal.h"

#define MAX_FILE_BYTES ((size_t)1 << 30)
#define MIN_FLOAT_BYTES 4 /* mantissa 1+1, exponent 1+1 */

typedef struct Cur {
    const uint8_t *p;
    size_t pos, size;
    int ret;
    char *err;
    size_t errlen;
} Cur;

static int bad(Cur *c, int code, const char *what, int64_t value)
{
    if (!c->ret) {
        c->ret = code;
        if (c->err && c->errlen)
            snprintf(c->err, c->errlen, "shape predictor: %s (value %" PRId64 ") at byte offset %zu",
                     what, value, c->pos);
    }
    return c->ret;
}

static int truncated(Cur *c, const char *what)
{
    if (!c->ret) {
        c->ret = PARKE_ERR_DATA;
        if (c->err && c->errlen)
            snprintf(c->err, c->errlen,
                     "shape predictor: file truncated at byte offset %zu (reading %s)", c->pos, what);
    }
    return c->ret;
}

/* a.1: control byte (sign 0x80, length 1..8 in the low nibble), then |value| LE. */
static inline int get_int(Cur *c, int64_t *v, const char *what)
{
    *v = 0; /* defined on every error path too (gcc -O3 cannot see that callers stop there) */
    if (c->ret)
        return c->ret;
    if (c->pos >= c->size)
        return truncated(c, what);
    unsigned ctl = c->p[c->pos], n = ctl & 0x0f;
    if ((ctl & 0x70) || n == 0 || n > 8)
        return bad(c, PARKE_ERR_DATA, "bad integer control byte", ctl);
    if (c->size - c->pos - 1 < n)
        return truncated(c, what);
    const uint8_t *q = c->p + c->pos + 1;
    uint64_t u = 0;
    for (unsigned i = 0; i < n; i++)
        u |= (uint64_t)q[i] << (8 * i);
    if (u > INT64_MAX)
        return bad(c, PARKE_ERR_DATA, "integer out of range", 0);
    *v = (ctl & 0x80) ? -(int64_t)u : (int64_t)u;
    c->pos += 1 + n;
    return 0;
}

/* The longest float: two integers of a control byte and 8 bytes. */
#define MAX_FLOAT_BYTES 18

/* m * 2^e as ldexp gives it: for e in the normal range a product with the
 * exact power of two (one rounding, the same as ldexp's); else ldexp. */
static inline double scale2(int64_t m, int e)
{
    if (e < -1022 || e > 1023)
        return ldexp((double)m, e);
    union { uint64_t u; double d; } p = { .u = (uint64_t)(e + 1023) << 52 };
    return (double)m * p.d;
}

/* a.2: mantissa (int64), exponent (int16); value = m * 2^e, must be finite. */
static inline int get_float(Cur *c, float *f, const char *what)
{
    int64_t m, e;
    if (get_int(c, &m, what) || get_int(c, &e, what))
        return c->ret;
    if (e < -32768 || e > 32767)
        return bad(c, PARKE_ERR_DATA, "float exponent out of range", e);
    if (e >= 32000)
        return bad(c, PARKE_ERR_DATA, "non-finite float in the model", e);
    double d = scale2(m, (int)e);
    if (!(fabs(d) <= 3.0e38))
        return bad(c, PARKE_ERR_DATA, "float out of range", e);
    *f = (float)d;
    return 0;
}

/* An unsigned count in lo..hi whose elements take at least `elem` bytes each. */
static int get_count(Cur *c, int64_t lo, int64_t hi, size_t elem, const char *what, int *out)
{
    int64_t v;
    size_t at = c->pos;
    if (get_int(c, &v, what))
        return c->ret;
    if (v < lo || v > hi) {
        c->pos = at;
        return bad(c, PARKE_ERR_DATA, what, v);
    }
    if ((uint64_t)v * elem > c->size - c->pos) {
        c->pos = at;
        return bad(c, PARKE_ERR_DATA, "count larger than the rest of the file (truncated or corrupt)", v);
    }
    *out = (int)v;
    return 0;
}

/* Eight bytes as a little-endian integer. */
static inline uint64_t load_le64(const uint8_t *q)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    uint64_t u;
    memcpy(&u, q, sizeof(u));
    return u;
#else
    uint64_t u = 0;
    for (int i = 0; i < 8; i++)
        u |= (uint64_t)q[i] << (8 * i);
    return u;
#endif
}

/* One integer of a.1 with 9 bytes known to be there (the control byte and
 * 8 more): all 8 read at once and the n <= 8 of the value kept, instead of a
 * loop of n byte loads (most of the model's read time was that loop).
 * 0 or -1 for a bad control byte or a value past INT64_MAX. */
static inline int int_inside(const uint8_t *restrict q, size_t *pos, int64_t *v)
{
    unsigned ctl = q[*pos], n = ctl & 0x0f;
    if ((ctl & 0x70) || n == 0 || n > 8)
        return -1;
    uint64_t u = load_le64(q + *pos + 1);
    if (n < 8)
        u &= ((uint64_t)1 << (8 * n)) - 1;
    if (u > INT64_MAX)
        return -1;
    *v = (ctl & 0x80) ? -(int64_t)u : (int64_t)u;
    *pos += 1 + n;
    return 0;
}

/* Up to n floats with at least n * MAX_FLOAT_BYTES bytes left: no bounds
 * test per value (most of the model is leaf vectors of 136 floats), and each
 * integer has the 9 bytes int_inside reads (a float takes at most 18).
 * Returns how many were read; at the first value it refuses, c->pos is
 * left there for the checked reader (which says what is wrong). */
static int floats_inside(Cur *c, float *out, int n)
{
    size_t pos = c->pos;
    int i = 0;
    for (; i < n; i++) {
        size_t at = pos;
        int64_t m, e;
        double d;
        if (int_inside(c->p, &pos, &m) || int_inside(c->p, &pos, &e) || e < -32768 ||
            e >= 32000 || !(fabs(d = scale2(m, (int)e)) <= 3.0e38)) {
            pos = at;
            break;
        }
        out[i] = (float)d;
    }
    c->pos = pos;
    return i;
}

/* a.3: matrix<float,0,1> of exactly n values. */
static int get_vector(Cur *c, float *out, int n, const char *what)
{
    int64_t nr, nc;
    size_t at = c->pos;
    if (get_int(c, &nr, what) || get_int(c, &nc, what))
        return c->ret;
    if (nr < 0 && nc < 0)
        nr = -nr, nc = -nc;
    if (nr < 0 || nc < 0 || nr * nc != n || (nr != 1 && nc != 1)) {
        c->pos = at;
        return bad(c, PARKE_ERR_DATA, "unexpected matrix size", nr * nc);
    }
    if ((uint64_t)n * MIN_FLOAT_BYTES > c->size - c->pos)
        return truncated(c, what);
    int i = (uint64_t)n * MAX_FLOAT_BYTES <= c->size - c->pos ? floats_inside(c, out, n) : 0;
    /* near the end, or a bad value: the checked reader from there */
    for (; i < n && !c->ret; i++)
        get_float(c, &out[i], what);
    return c->ret;
}

static int read_tree(Cur *c, ParkeShapePredictor *sp, ParkeSpLevel *lv, int t)
{
    int nsplits, nleaves;
    int64_t a, b;
    if (get_count(c, 1, (1 << PARKE_SP_MAX_DEPTH) - 1, 8, "number of splits", &nsplits))
        return c->ret;
    if (nsplits != sp->nsplits)
        return bad(c, PARKE_ERR_DATA, "trees of different depths", nsplits);
    ParkeSpSplit *s = lv->splits + (size_t)t * nsplits;
    for (int i = 0; i < nsplits; i++) {
        if (get_int(c, &a, "split") || get_int(c, &b, "split") ||
            get_float(c, &s[i].thresh, "split threshold"))
            return c->ret;
        if (a < 0 || b < 0 || a >= PARKE_SP_MAX_PIXELS || b >= PARKE_SP_MAX_PIXELS)
            return bad(c, PARKE_ERR_DATA, "split pixel index out of range", a < 0 ? a : b);
        s[i].idx1 = (uint16_t)a;
        s[i].idx2 = (uint16_t)b;
    }
    if (get_count(c, nsplits + 1, nsplits + 1, 4 + PARKE_SP_COORDS * MIN_FLOAT_BYTES,
                  "number of leaves", &nleaves))
        return c->ret;
    float *leaf = lv->leaves + (size_t)t * nleaves * PARKE_SP_COORDS;
    for (int i = 0; i < nleaves && !c->ret; i++)
        get_vector(c, leaf + (size_t)i * PARKE_SP_COORDS, PARKE_SP_COORDS, "leaf values");
    return c->ret;
}

/* The leaves (most of the model's 100 MB, read at random by every fit) in
 * 2 MB pages where the kernel gives them: 512 times fewer page faults
 * while they are filled and fewer TLB misses in the fits.  free() as any. */
void *parke_sp_alloc_huge(size_t bytes)
{
#ifdef MADV_HUGEPAGE
    const size_t huge = (size_t)2 << 20;
    void *p = NULL;
    if (bytes >= huge && posix_memalign(&p, huge, (bytes + huge - 1) / huge * huge) == 0) {
        madvise(p, (bytes + huge - 1) / huge * huge, MADV_HUGEPAGE);
        return p;
    }
#endif
    return malloc(bytes);
}

/* The first tree fixes the depth; then the level's arrays can be sized safely. */
static int read_level(Cur *c, ParkeShapePredictor *sp, ParkeSpLevel *lv)
{
    if (get_count(c, 1, PARKE_SP_MAX_TREES, 4, "number of trees", &lv->ntrees))
        return c->ret;
    if (!sp->nsplits) {
        int64_t n;
        size_t at = c->pos;
        if (get_int(c, &n, "number of splits"))
            return c->ret;
        c->pos = at;
        if (n < 1 || n >= (1 << PARKE_SP_MAX_DEPTH) || ((n + 1) & n))
            return bad(c, PARKE_ERR_DATA, "splits per tree not 2^depth - 1", n);
        sp->nsplits = (int)n;
        sp->nleaves = (int)n + 1;
        for (sp->depth = 0; (1 << sp->depth) < sp->nleaves; sp->depth++)
            ;
    }
    size_t tree_bytes = 4 + (size_t)sp->nsplits * 8 +
                        (size_t)sp->nleaves * (4 + PARKE_SP_COORDS * MIN_FLOAT_BYTES);
    if ((uint64_t)lv->ntrees * tree_bytes > c->size - c->pos)
        return bad(c, PARKE_ERR_DATA, "number of trees larger than the rest of the file (truncated or corrupt)",
                   lv->ntrees);
    lv->splits = malloc(sizeof(ParkeSpSplit) * (size_t)lv->ntrees * sp->nsplits);
    lv->leaves = parke_sp_alloc_huge(sizeof(float) * PARKE_SP_COORDS * (size_t)lv->ntrees * sp->nleaves);
    if (!lv->splits || !lv->leaves)
        return bad(c, PARKE_ERR(ENOMEM), "out of memory", 0);
    for (int t = 0; t < lv->ntrees && !c->ret; t++)
        read_tree(c, sp, lv, t);
    return c->ret;
}

static int read_anchors(Cur *c, ParkeShapePredictor *sp)
{
    int n, np;
    int64_t v;
    if (get_count(c, sp->nlevels, sp->nlevels, 2, "number of anchor lists", &n))
        return c->ret;
    for (int l = 0; l < sp->nlevels; l++) {
        ParkeSpLevel *lv = &sp->level[l];
        if (get_count(c, 1, PARKE_SP_MAX_PIXELS, 2, "number of feature pixels", &np))
            return c->ret;
        lv->npixels = np;
        lv->anchor = malloc(sizeof(uint16_t) * (size_t)np);
        lv->delta = malloc(sizeof(float) * 2 * (size_t)np);
        if (!lv->anchor || !lv->delta)
            return bad(c, PARKE_ERR(ENOMEM), "out of memory", 0);
        for (int k = 0; k < np; k++) {
            if (get_int(c, &v, "anchor index"))
                return c->ret;
            if (v < 0 || v >= PARKE_SHAPE_POINTS)
                return bad(c, PARKE_ERR_DATA, "anchor index out of range", v);
            lv->anchor[k] = (uint16_t)v;
        }
    }
    return 0;
}

static int read_deltas(Cur *c, ParkeShapePredictor *sp)
{
    int n, np;
    if (get_count(c, sp->nlevels, sp->nlevels, 2, "number of delta lists", &n))
        return c->ret;
    for (int l = 0; l < sp->nlevels; l++) {
        ParkeSpLevel *lv = &sp->level[l];
        if (get_count(c, lv->npixels, lv->npixels, 2 * MIN_FLOAT_BYTES,
                      "number of deltas (must match the anchors)", &np))
            return c->ret;
        for (int k = 0; k < 2 * np && !c->ret; k++)
            get_float(c, &lv->delta[k], "delta");
        if (c->ret)
            return c->ret;
        /* splits were read before the level's pixel count was known */
        for (size_t i = 0; i < (size_t)lv->ntrees * sp->nsplits; i++)
            if (lv->splits[i].idx1 >= np || lv->splits[i].idx2 >= np)
                return bad(c, PARKE_ERR_DATA, "split uses a feature pixel past the level's count",
                           lv->splits[i].idx1 > lv->splits[i].idx2 ? lv->splits[i].idx1
                                                                   : lv->splits[i].idx2);
    }
    return 0;
}

void parke_sp_prepare(ParkeShapePredictor *sp)
{
    double mx = 0, my = 0, ss = 0;
    for (int i = 0; i < PARKE_SHAPE_POINTS; i++)
        mx += sp->initial[2 * i], my += sp->initial[2 * i + 1];
    mx /= PARKE_SHAPE_POINTS;
    my /= PARKE_SHAPE_POINTS;
    for (int i = 0; i < PARKE_SHAPE_POINTS; i++) {
        float x = sp->initial[2 * i] - (float)mx, y = sp->initial[2 * i + 1] - (float)my;
        sp->init_centred[2 * i] = x;
        sp->init_centred[2 * i + 1] = y;
        ss += (double)x * x + (double)y * y;
    }
    sp->init_mean[0] = (float)mx;
    sp->init_mean[1] = (float)my;
    sp->init_norm = (float)ss;
}

static int parse(Cur *c, ParkeShapePredictor *sp)
{
    int64_t version, nr, nc;
    if (get_int(c, &version, "version"))
        return c->ret;
    if (version != 1)
        return bad(c, PARKE_ERR_UNSUPPORTED, "unsupported version", version);
    size_t at = c->pos;
    if (get_int(c, &nr, "initial shape") || get_int(c, &nc, "initial shape"))
        return c->ret;
    c->pos = at;
    if (llabs(nr) > PARKE_SP_COORDS || llabs(nc) > PARKE_SP_COORDS ||
        llabs(nr) * llabs(nc) != PARKE_SP_COORDS)
        return bad(c, PARKE_ERR_UNSUPPORTED, "not a 68-point model: shape size",
                   llabs(nr) * llabs(nc));
    if (get_vector(c, sp->initial, PARKE_SP_COORDS, "initial shape"))
        return c->ret;
    if (get_count(c, 1, PARKE_SP_MAX_LEVELS, 2, "number of cascade levels", &sp->nlevels))
        return c->ret;
    for (int l = 0; l < sp->nlevels; l++)
        if (read_level(c, sp, &sp->level[l]))
            return c->ret;
    if (read_anchors(c, sp) || read_deltas(c, sp))
        return c->ret;
    if (c->pos != c->size)
        return bad(c, PARKE_ERR_DATA, "trailing bytes after the model", (int64_t)(c->size - c->pos));
    parke_sp_prepare(sp);
    return 0;
}

int parke_shape_predictor_load_memory(ParkeShapePredictor **out, const uint8_t *data,
                                      size_t size, char *err, size_t errlen)
{
    Cur c = { data, 0, size, 0, err, errlen };
    *out = NULL;
    if (!data && size)
        return PARKE_ERR(EINVAL);
    ParkeShapePredictor *sp = calloc(1, sizeof(*sp));
    if (!sp)
        return PARKE_ERR(ENOMEM);
    int ret = parse(&c, sp);
    if (ret)
        parke_shape_predictor_free(&sp);
    *out = sp;
    return ret;
}

int parke_shape_predictor_load(ParkeShapePredictor **out, const char *path, char *err,
                               size_t errlen)
{
    struct stat st;
    *out = NULL;
    int fd = open(path, O_RDONLY);
    if (fd < 0) {
        int e = errno;
        if (err && errlen)
            snprintf(err, errlen, "%s: %s", path, strerror(e));
        return PARKE_ERR(e);
    }
    if (fstat(fd, &st) || !S_ISREG(st.st_mode) || st.st_size <= 0 ||
        (uint64_t)st.st_size > MAX_FILE_BYTES) {
        close(fd);
        if (err && errlen)
            snprintf(err, errlen, "%s: empty, not a regular file, or larger than 1 GB", path);
        return PARKE_ERR_DATA;
    }
    size_t size = (size_t)st.st_size;
    void *map = mmap(NULL, size, PROT_READ, MAP_PRIVATE, fd, 0);
    close(fd);
    if (map == MAP_FAILED) {
        if (err && errlen)
            snprintf(err, errlen, "%s: cannot map: %s", path, strerror(errno));
        return PARKE_ERR(EIO);
    }
    posix_madvise(map, size, POSIX_MADV_SEQUENTIAL);
    int ret = parke_shape_predictor_load_memory(out, map, size, err, errlen);
    munmap(map, size);
    if (ret && err && errlen) {
        char msg[512];
        snprintf(msg, sizeof(msg), "%s", err);
        snprintf(err, errlen, "%s: %s", path, msg);
    }
    return ret;
}

void parke_shape_predictor_free(ParkeShapePredictor **sp)
{
    if (!sp || !*sp)
        return;
    for (int l = 0; l < PARKE_SP_MAX_LEVELS; l++) {
        free((*sp)->level[l].splits);
        if (!(*sp)->leaf_block)
            free((*sp)->level[l].leaves);
        free((*sp)->level[l].anchor);
        free((*sp)->level[l].delta);
    }
    free((*sp)->leaf_block);
    free(*sp);
    *sp = NULL;
}

void parke_shape_predictor_layout(const ParkeShapePredictor *sp, int *levels, int *trees,
                                  int *depth, int *pixels)
{
    *levels = sp->nlevels;
    *trees = sp->level[0].ntrees;
    *depth = sp->depth;
    *pixels = sp->level[0].npixels;
}
