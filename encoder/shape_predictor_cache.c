/*
 * A cache of the parsed shape predictor.  dlib's file is 100 MB of
 * variable-length numbers: parsing it takes 0.25-0.45 s, most of a short
 * clip's start-up.  The parsed arrays (65 MB, nearly all leaves) are written
 * once to a file of their own and read back with read() into 2 MB pages
 * (all levels' leaves in one block), about ten times faster.
 *
 * The cache is only an accelerator: a missing, stale (the source's size,
 * mtime, inode or sampled bytes differ), truncated or corrupt (a checksum
 * over the header and every array) cache file is ignored and the source
 * parsed; the cache is then written again through a temporary file and
 * rename(), so readers never see a half-written file.  A cache directory that
 * cannot be created or written only means no cache.
 */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "shape_predictor_internal.h"

#define CACHE_MAGIC "parkesp\n"
#define CACHE_VERSION 1          /* bump with any change of the arrays' layout */
#define CACHE_ENDIAN 0x01020304u /* the file is in the writer's byte order */
#define SAMPLE_BYTES ((size_t)64 << 10)

/* Fixed-size fields in an order without padding. */
typedef struct CacheHeader {
    char magic[8];
    uint32_t version, endian, coords, split_bytes;
    uint64_t src_size, src_ino;
    int64_t src_mtime_sec, src_mtime_nsec;
    uint64_t src_sample;         /* checksum of the source's first and last 64 KB */
    uint64_t payload_bytes, payload_sum;
    int32_t nlevels, depth, nsplits, nleaves;
    float initial[PARKE_SP_COORDS];
    int32_t ntrees[PARKE_SP_MAX_LEVELS], npixels[PARKE_SP_MAX_LEVELS];
    uint64_t header_sum;         /* of everything above */
} CacheHeader;

/*
 * A checksum at memory speed (the leaves' 65 MB in about 10 ms): four lanes
 * of Fletcher-style sums of 8-byte words (a += w, b += a, modulo 2^64), then
 * mixed into h.  It catches flipped, lost, zeroed and swapped words; it is not
 * a defence against a forged file, only against a damaged one.
 */
static uint64_t checksum(uint64_t h, const void *data, size_t n)
{
    const uint8_t *q = data;
    uint64_t a[4] = { 0 }, b[4] = { 0 };
    size_t i = 0;
    for (; i + 32 <= n; i += 32)
        for (int k = 0; k < 4; k++) {
            uint64_t w;
            memcpy(&w, q + i + 8 * k, 8);
            a[k] += w;
            b[k] += a[k];
        }
    for (; i < n; i += 8) {
        uint64_t w = 0;
        memcpy(&w, q + i, n - i < 8 ? n - i : 8);
        a[0] += w;
        b[0] += a[0];
    }
    const uint64_t prime = 0x100000001b3ull;
    h = (h ^ n) * prime;
    for (int k = 0; k < 4; k++)
        h = (((h ^ a[k]) * prime) ^ b[k]) * prime;
    return h;
}

/* The per-level arrays in file order: splits, leaves, anchors, deltas. */
static size_t array_bytes(const ParkeShapePredictor *sp, int l, int which)
{
    const ParkeSpLevel *lv = &sp->level[l];
    switch (which) {
    case 0: return sizeof(ParkeSpSplit) * (size_t)lv->ntrees * sp->nsplits;
    case 1: return sizeof(float) * PARKE_SP_COORDS * (size_t)lv->ntrees * sp->nleaves;
    case 2: return sizeof(uint16_t) * (size_t)lv->npixels;
    default: return sizeof(float) * 2 * (size_t)lv->npixels;
    }
}

static void *array_ptr(const ParkeSpLevel *lv, int which)
{
    return which == 0 ? (void *)lv->splits : which == 1 ? (void *)lv->leaves
           : which == 2 ? (void *)lv->anchor : (void *)lv->delta;
}

/* Everything the cache must agree on with the source file. */
static int source_key(int fd, const struct stat *st, CacheHeader *h)
{
    uint8_t *buf = malloc(SAMPLE_BYTES);
    if (!buf)
        return PARKE_ERR(ENOMEM);
    size_t size = (size_t)st->st_size, n = size < SAMPLE_BYTES ? size : SAMPLE_BYTES;
    uint64_t sum = 0;
    int ret = 0;
    for (int end = 0; end < 2 && !ret; end++) {
        if (pread(fd, buf, n, end ? (off_t)(size - n) : 0) != (ssize_t)n)
            ret = PARKE_ERR(EIO);
        sum = checksum(sum, buf, n);
    }
    free(buf);
    h->src_size = size;
    h->src_ino = (uint64_t)st->st_ino;
    h->src_mtime_sec = (int64_t)st->st_mtim.tv_sec;
    h->src_mtime_nsec = (int64_t)st->st_mtim.tv_nsec;
    h->src_sample = sum;
    return ret;
}

/* <dir>/<source's file name>-<hash of its absolute path>.cache */
static int cache_path(char *out, size_t len, const char *dir, const char *path)
{
    char *abs = realpath(path, NULL);
    const char *p = abs ? abs : path, *base = strrchr(path, '/');
    uint64_t h = checksum(0, p, strlen(p));
    int n = snprintf(out, len, "%s/%s-%016llx.cache", dir, base ? base + 1 : path,
                     (unsigned long long)h);
    free(abs);
    return n > 0 && (size_t)n < len ? 0 : PARKE_ERR(ENAMETOOLONG);
}

static int read_all(int fd, void *p, size_t n)
{
    for (size_t got = 0; got < n;) {
        ssize_t r = read(fd, (char *)p + got, n - got);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            return PARKE_ERR_DATA;
        got += (size_t)r;
    }
    return 0;
}

static int write_all(int fd, const void *p, size_t n)
{
    for (size_t put = 0; put < n;) {
        ssize_t r = write(fd, (const char *)p + put, n - put);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            return PARKE_ERR(EIO);
        put += (size_t)r;
    }
    return 0;
}

/* The header's own sanity: the reader's limits, and the sizes adding up. */
static int header_ok(const CacheHeader *h, const CacheHeader *key, off_t file_size)
{
    if (memcmp(h->magic, CACHE_MAGIC, 8) || h->version != CACHE_VERSION ||
        h->endian != CACHE_ENDIAN || h->coords != PARKE_SP_COORDS ||
        h->split_bytes != sizeof(ParkeSpSplit) ||
        h->header_sum != checksum(0, h, offsetof(CacheHeader, header_sum)))
        return 0;
    if (h->src_size != key->src_size || h->src_ino != key->src_ino ||
        h->src_mtime_sec != key->src_mtime_sec || h->src_mtime_nsec != key->src_mtime_nsec ||
        h->src_sample != key->src_sample)
        return 0;
    if (h->nlevels < 1 || h->nlevels > PARKE_SP_MAX_LEVELS || h->depth < 1 ||
        h->depth > PARKE_SP_MAX_DEPTH || h->nsplits != (1 << h->depth) - 1 ||
        h->nleaves != h->nsplits + 1)
        return 0;
    uint64_t bytes = 0;
    for (int l = 0; l < h->nlevels; l++) {
        if (h->ntrees[l] < 1 || h->ntrees[l] > PARKE_SP_MAX_TREES || h->npixels[l] < 1 ||
            h->npixels[l] > PARKE_SP_MAX_PIXELS)
            return 0;
        bytes += (uint64_t)h->ntrees[l] *
                     (sizeof(ParkeSpSplit) * h->nsplits + sizeof(float) * PARKE_SP_COORDS * h->nleaves) +
                 (uint64_t)h->npixels[l] * (sizeof(uint16_t) + 2 * sizeof(float));
    }
    return bytes == h->payload_bytes && (uint64_t)file_size == sizeof(*h) + bytes;
}

/* The model from the cache file, or NULL when it is missing or not valid. */
static ParkeShapePredictor *cache_read(const char *file, const CacheHeader *key)
{
    int fd = open(file, O_RDONLY);
    if (fd < 0)
        return NULL;
    CacheHeader h;
    struct stat st;
    ParkeShapePredictor *sp = NULL;
    if (fstat(fd, &st) || read_all(fd, &h, sizeof(h)) || !header_ok(&h, key, st.st_size) ||
        !(sp = calloc(1, sizeof(*sp))))
        goto fail;
    sp->nlevels = h.nlevels;
    sp->depth = h.depth;
    sp->nsplits = h.nsplits;
    sp->nleaves = h.nleaves;
    memcpy(sp->initial, h.initial, sizeof(sp->initial));
    /* the leaves in one block: per level, each level's last 2 MB page was
     * mostly unused but cleared by the kernel all the same (90 MB of pages
     * for 65 MB of leaves) */
    size_t leaf_bytes = 0;
    for (int l = 0; l < sp->nlevels; l++) {
        sp->level[l].ntrees = h.ntrees[l];
        sp->level[l].npixels = h.npixels[l];
        leaf_bytes += array_bytes(sp, l, 1);
    }
    if (!(sp->leaf_block = parke_sp_alloc_huge(leaf_bytes)))
        goto fail;
    uint64_t sum = 0;
    float *leaves = sp->leaf_block;
    for (int l = 0; l < sp->nlevels; l++) {
        ParkeSpLevel *lv = &sp->level[l];
        lv->splits = malloc(array_bytes(sp, l, 0));
        lv->leaves = leaves;
        leaves += array_bytes(sp, l, 1) / sizeof(float);
        lv->anchor = malloc(array_bytes(sp, l, 2));
        lv->delta = malloc(array_bytes(sp, l, 3));
        if (!lv->splits || !lv->leaves || !lv->anchor || !lv->delta)
            goto fail;
        for (int a = 0; a < 4; a++) {
            if (read_all(fd, array_ptr(lv, a), array_bytes(sp, l, a)))
                goto fail;
            sum = checksum(sum, array_ptr(lv, a), array_bytes(sp, l, a));
        }
    }
    if (sum != h.payload_sum)
        goto fail;
    /* the indices the fit follows, checked as the parser checks them */
    for (int l = 0; l < sp->nlevels; l++) {
        const ParkeSpLevel *lv = &sp->level[l];
        for (size_t i = 0; i < (size_t)lv->ntrees * sp->nsplits; i++)
            if (lv->splits[i].idx1 >= lv->npixels || lv->splits[i].idx2 >= lv->npixels)
                goto fail;
        for (int k = 0; k < lv->npixels; k++)
            if (lv->anchor[k] >= PARKE_SHAPE_POINTS)
                goto fail;
    }
    close(fd);
    parke_sp_prepare(sp);
    return sp;
fail:
    close(fd);
    parke_shape_predictor_free(&sp);
    return NULL;
}

/* mkdir -p: every missing directory of dir, 0700 as XDG asks of its cache. */
static int make_dirs(const char *dir)
{
    char p[4096];
    size_t n = strlen(dir);
    if (n == 0 || n >= sizeof(p))
        return PARKE_ERR(ENAMETOOLONG);
    memcpy(p, dir, n + 1);
    for (size_t i = 1; i <= n; i++)
        if (p[i] == '/' || p[i] == 0) {
            char c = p[i];
            p[i] = 0;
            if (mkdir(p, 0700) && errno != EEXIST)
                return PARKE_ERR(errno);
            p[i] = c;
        }
    return 0;
}

/* Write the cache beside its final name, then rename it over that. */
static int cache_write(const char *dir, const char *file, const ParkeShapePredictor *sp,
                       const CacheHeader *key)
{
    CacheHeader h;
    memset(&h, 0, sizeof(h));
    memcpy(h.magic, CACHE_MAGIC, 8);
    h.version = CACHE_VERSION;
    h.endian = CACHE_ENDIAN;
    h.coords = PARKE_SP_COORDS;
    h.split_bytes = sizeof(ParkeSpSplit);
    h.src_size = key->src_size;
    h.src_ino = key->src_ino;
    h.src_mtime_sec = key->src_mtime_sec;
    h.src_mtime_nsec = key->src_mtime_nsec;
    h.src_sample = key->src_sample;
    h.nlevels = sp->nlevels;
    h.depth = sp->depth;
    h.nsplits = sp->nsplits;
    h.nleaves = sp->nleaves;
    memcpy(h.initial, sp->initial, sizeof(h.initial));
    for (int l = 0; l < sp->nlevels; l++) {
        h.ntrees[l] = sp->level[l].ntrees;
        h.npixels[l] = sp->level[l].npixels;
        for (int a = 0; a < 4; a++) {
            h.payload_bytes += array_bytes(sp, l, a);
            h.payload_sum = checksum(h.payload_sum, array_ptr(&sp->level[l], a), array_bytes(sp, l, a));
        }
    }
    h.header_sum = checksum(0, &h, offsetof(CacheHeader, header_sum));

    char tmp[4200];
    int ret = make_dirs(dir);
    if (ret)
        return ret;
    if (snprintf(tmp, sizeof(tmp), "%s.%ld.tmp", file, (long)getpid()) >= (int)sizeof(tmp))
        return PARKE_ERR(ENAMETOOLONG);
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd < 0)
        return PARKE_ERR(errno);
    ret = write_all(fd, &h, sizeof(h));
    for (int l = 0; l < sp->nlevels && !ret; l++)
        for (int a = 0; a < 4 && !ret; a++)
            ret = write_all(fd, array_ptr(&sp->level[l], a), array_bytes(sp, l, a));
    if (close(fd) && !ret)
        ret = PARKE_ERR(EIO);
    if (!ret && rename(tmp, file))
        ret = PARKE_ERR(errno);
    if (ret)
        unlink(tmp);
    return ret;
}

int parke_shape_predictor_load_cached(ParkeShapePredictor **out, const char *path,
                                      const char *cache_dir, int *from_cache, char *err,
                                      size_t errlen)
{
    char file[4096];
    CacheHeader key;
    struct stat st;
    *out = NULL;
    if (from_cache)
        *from_cache = 0;
    int fd = cache_dir && *cache_dir ? open(path, O_RDONLY) : -1;
    int keyed = fd >= 0 && !fstat(fd, &st) && S_ISREG(st.st_mode) && st.st_size > 0 &&
                !source_key(fd, &st, &key) && !cache_path(file, sizeof(file), cache_dir, path);
    if (fd >= 0)
        close(fd);
    if (keyed && (*out = cache_read(file, &key))) {
        if (from_cache)
            *from_cache = 1;
        return 0;
    }
    int ret = parke_shape_predictor_load(out, path, err, errlen);
    if (!ret && keyed)
        cache_write(cache_dir, file, *out, &key); /* no cache is not an error */
    return ret;
}

int parke_cache_dir(char *buf, size_t len)
{
    const char *xdg = getenv("XDG_CACHE_HOME"), *home = getenv("HOME");
    int n;
    if (xdg && xdg[0] == '/')
        n = snprintf(buf, len, "%s/parke", xdg);
    else if (home && home[0] == '/')
        n = snprintf(buf, len, "%s/.cache/parke", home);
    else
        return PARKE_ERR(ENOENT);
    return n > 0 && (size_t)n < len ? 0 : PARKE_ERR(ENAMETOOLONG);
}
