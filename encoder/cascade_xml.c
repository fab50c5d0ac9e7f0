/*
 * Reader of OpenCV traincascade XML files (FACE-DATA-FORMATS.md (b)) into
 * the layout of cascade_internal.h.  libxml2 parses the document (with its
 * own error printing switched off, the library never prints); every count,
 * index and rectangle is checked against the window and the limits before
 * it is used, so a malformed file gives PARKE_ERR_DATA and a reason.
 */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <libxml/parser.h>
#include <libxml/tree.h>

#include "cascade_internal.h"

#define MAX_FILE_BYTES (64u << 20)
#define MAX_NUMBERS (PARKE_CASCADE_MAX_NODES * 11)

typedef struct Reader {
    ParkeCascade *c;
    int cap_trees, cap_nodes, cap_leaves;
    int node_step;
    char *err;
    size_t errlen;
    double num[MAX_NUMBERS];
} Reader;

static int fail(Reader *r, int code, const char *fmt, ...)
{
    if (r->err && r->errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(r->err, r->errlen, fmt, ap);
        va_end(ap);
    }
    return code;
}

static xmlNode *child(const xmlNode *n, const char *name)
{
    for (xmlNode *k = n ? n->children : NULL; k; k = k->next)
        if (k->type == XML_ELEMENT_NODE && !strcmp((const char *)k->name, name))
            return k;
    return NULL;
}

static xmlNode *next_item(xmlNode *k)
{
    for (; k; k = k->next)
        if (k->type == XML_ELEMENT_NODE && !strcmp((const char *)k->name, "_"))
            return k;
    return NULL;
}

/* Parse the whitespace-separated numbers of an element into r->num[0..max). */
static int numbers(Reader *r, const xmlNode *n, int max, int *count)
{
    *count = 0;
    if (!n)
        return -1;
    xmlChar *text = xmlNodeGetContent(n);
    if (!text)
        return -1;
    const char *p = (const char *)text;
    int ret = 0;
    for (;;) {
        while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
            p++;
        if (!*p)
            break;
        char *end;
        double v = strtod(p, &end);
        if (end == p || *count >= max || v != v) {
            ret = -1;
            break;
        }
        r->num[(*count)++] = v;
        p = end;
    }
    xmlFree(text);
    return ret;
}

static int int_field(Reader *r, const xmlNode *parent, const char *name, int lo, int hi,
                     int *v)
{
    int n;
    if (numbers(r, child(parent, name), 1, &n) || n != 1 || r->num[0] != (int)r->num[0] ||
        r->num[0] < lo || r->num[0] > hi)
        return fail(r, PARKE_ERR_DATA, "cascade: <%s> missing or not in %d..%d", name, lo, hi);
    *v = (int)r->num[0];
    return 0;
}

static int grow(void **p, int *cap, int need, size_t size, int limit)
{
    if (need <= *cap)
        return 0;
    if (need > limit)
        return PARKE_ERR_LIMIT;
    int cap2 = *cap ? *cap : 64;
    while (cap2 < need)
        cap2 = cap2 > limit / 2 ? limit : 2 * cap2;
    void *q = realloc(*p, (size_t)cap2 * size);
    if (!q)
        return PARKE_ERR(ENOMEM);
    *p = q;
    *cap = cap2;
    return 0;
}

/* One node's numbers (left right feature subset[8] | threshold) at num[k..]. */
static int read_node(Reader *r, ParkeCascadeNode *nd, const double *v, int self, int nnodes,
                     int nleaves)
{
    ParkeCascade *c = r->c;
    for (int s = 0; s < 2; s++) {
        double ch = v[s];
        if (ch != (int)ch || (ch > 0 && (ch <= self || ch >= nnodes)) || (ch <= 0 && -ch >= nleaves))
            return -1;
    }
    if (v[2] != (int)v[2] || v[2] < 0 || v[2] >= PARKE_CASCADE_MAX_FEATURES)
        return -1;
    nd->left = (int16_t)v[0];
    nd->right = (int16_t)v[1];
    nd->feature = (int32_t)v[2];
    nd->threshold = 0;
    memset(nd->subset, 0, sizeof(nd->subset));
    if (c->is_lbp) {
        for (int i = 0; i < 8; i++) {
            double w = v[3 + i];
            if (w != (double)(int64_t)w || w < -2147483648.0 || w > 4294967295.0)
                return -1;
            nd->subset[i] = (uint32_t)(int64_t)w; /* signed decimal, reinterpreted */
        }
    } else {
        nd->threshold = (float)v[3];
    }
    return 0;
}

static int read_tree(Reader *r, const xmlNode *item, int si, int wi)
{
    ParkeCascade *c = r->c;
    int nn, nl, ret;
    if (numbers(r, child(item, "leafValues"), MAX_NUMBERS, &nl) || nl < 2 ||
        nl > PARKE_CASCADE_MAX_NODES + 1)
        return fail(r, PARKE_ERR_DATA, "cascade: stage %d tree %d: bad <leafValues>", si, wi);
    if ((ret = grow((void **)&c->leaves, &r->cap_leaves, c->nleaves + nl, sizeof(float),
                    PARKE_CASCADE_MAX_WEAK * (PARKE_CASCADE_MAX_NODES + 1))))
        return fail(r, ret, "cascade: too many leaves");
    for (int i = 0; i < nl; i++)
        c->leaves[c->nleaves + i] = (float)r->num[i];
    if (numbers(r, child(item, "internalNodes"), MAX_NUMBERS, &nn) || nn == 0 ||
        nn % r->node_step)
        return fail(r, PARKE_ERR_DATA, "cascade: stage %d tree %d: bad <internalNodes>", si, wi);
    nn /= r->node_step;
    if ((ret = grow((void **)&c->nodes, &r->cap_nodes, c->nnodes + nn, sizeof(ParkeCascadeNode),
                    PARKE_CASCADE_MAX_WEAK * 4)) ||
        (ret = grow((void **)&c->trees, &r->cap_trees, c->ntrees + 1, sizeof(ParkeCascadeTree),
                    PARKE_CASCADE_MAX_WEAK)))
        return fail(r, ret, "cascade: too many trees or nodes");
    for (int i = 0; i < nn; i++)
        if (read_node(r, &c->nodes[c->nnodes + i], r->num + i * r->node_step, i, nn, nl))
            return fail(r, PARKE_ERR_DATA, "cascade: stage %d tree %d node %d: bad values",
                        si, wi, i);
    c->trees[c->ntrees].node0 = c->nnodes;
    c->trees[c->ntrees].leaf0 = c->nleaves;
    c->ntrees++;
    c->nnodes += nn;
    c->nleaves += nl;
    return 0;
}

static int read_stages(Reader *r, const xmlNode *cas)
{
    ParkeCascade *c = r->c;
    int nstages, ret;
    if ((ret = int_field(r, cas, "stageNum", 1, PARKE_CASCADE_MAX_STAGES, &nstages)))
        return ret;
    c->stages = calloc((size_t)nstages, sizeof(*c->stages));
    if (!c->stages)
        return fail(r, PARKE_ERR(ENOMEM), "cascade: out of memory");
    xmlNode *st = next_item(child(child(cas, "stages"), "_"));
    for (int si = 0; si < nstages; si++, st = next_item(st->next)) {
        int nweak, n;
        if (!st)
            return fail(r, PARKE_ERR_DATA, "cascade: %d stages declared, %d found", nstages, si);
        if ((ret = int_field(r, st, "maxWeakCount", 1, PARKE_CASCADE_MAX_WEAK, &nweak)))
            return ret;
        if (numbers(r, child(st, "stageThreshold"), 1, &n) || n != 1)
            return fail(r, PARKE_ERR_DATA, "cascade: stage %d: bad <stageThreshold>", si);
        c->stages[si].threshold = (float)r->num[0] - 1e-5f;
        c->stages[si].tree0 = c->ntrees;
        xmlNode *wk = next_item(child(child(st, "weakClassifiers"), "_"));
        for (int wi = 0; wi < nweak; wi++, wk = next_item(wk->next)) {
            if (!wk)
                return fail(r, PARKE_ERR_DATA, "cascade: stage %d: %d trees declared, %d found",
                            si, nweak, wi);
            if ((ret = read_tree(r, wk, si, wi)))
                return ret;
        }
        c->stages[si].ntrees = nweak;
        c->nstages = si + 1;
    }
    if (st)
        return fail(r, PARKE_ERR_DATA, "cascade: more stages than <stageNum> %d", nstages);
    return 0;
}

static int check_rect(const ParkeCascade *c, const double *v, int span)
{
    for (int i = 0; i < 4; i++)
        if (v[i] != (int)v[i] || v[i] < 0 || v[i] > PARKE_CASCADE_MAX_WINDOW)
            return -1;
    return v[2] < 1 || v[3] < 1 || v[0] + span * v[2] > c->win_w ||
           v[1] + span * v[3] > c->win_h;
}

static int read_feature(Reader *r, const xmlNode *item, ParkeCascadeFeature *f, int fi)
{
    ParkeCascade *c = r->c;
    int n;
    if (c->is_lbp) {
        if (numbers(r, child(item, "rect"), 4, &n) || n != 4 || check_rect(c, r->num, 3))
            return fail(r, PARKE_ERR_DATA, "cascade: feature %d: bad LBP <rect>", fi);
        f->nrects = 1;
        for (int i = 0; i < 4; i++)
            f->r[0][i] = (int16_t)r->num[i];
        return 0;
    }
    if (numbers(r, child(item, "tilted"), 1, &n) == 0 && n == 1 && r->num[0] != 0)
        return fail(r, PARKE_ERR_UNSUPPORTED, "cascade: feature %d: tilted Haar features", fi);
    f->nrects = 0;
    for (xmlNode *k = next_item(child(child(item, "rects"), "_")); k; k = next_item(k->next)) {
        if (f->nrects == 3 || numbers(r, k, 5, &n) || n != 5 || check_rect(c, r->num, 1))
            return fail(r, PARKE_ERR_DATA, "cascade: feature %d: bad Haar <rects>", fi);
        for (int i = 0; i < 4; i++)
            f->r[f->nrects][i] = (int16_t)r->num[i];
        f->weight[f->nrects++] = (float)r->num[4];
    }
    if (f->nrects == 0)
        return fail(r, PARKE_ERR_DATA, "cascade: feature %d: no rects", fi);
    return 0;
}

static int read_features(Reader *r, const xmlNode *cas)
{
    ParkeCascade *c = r->c;
    int n = 0, ret;
    const xmlNode *list = child(cas, "features");
    for (xmlNode *k = next_item(child(list, "_")); k; k = next_item(k->next))
        if (++n > PARKE_CASCADE_MAX_FEATURES)
            return fail(r, PARKE_ERR_LIMIT, "cascade: too many features");
    if (n == 0)
        return fail(r, PARKE_ERR_DATA, "cascade: no <features>");
    c->features = calloc((size_t)n, sizeof(*c->features));
    if (!c->features)
        return fail(r, PARKE_ERR(ENOMEM), "cascade: out of memory");
    int fi = 0;
    for (xmlNode *k = next_item(child(list, "_")); k; k = next_item(k->next), fi++)
        if ((ret = read_feature(r, k, &c->features[fi], fi)))
            return ret;
    c->nfeatures = n;
    for (int i = 0; i < c->nnodes; i++)
        if (c->nodes[i].feature >= n)
            return fail(r, PARKE_ERR_DATA, "cascade: node uses feature %d of %d",
                        c->nodes[i].feature, n);
    return 0;
}

/* When every tree is a single node, keep a flat copy for the detector's fast path. */
static int flatten_stumps(ParkeCascade *c)
{
    if (c->nnodes != c->ntrees)
        return 0;
    if (!(c->stumps = malloc(sizeof(*c->stumps) * (size_t)c->ntrees)))
        return -1;
    for (int t = 0; t < c->ntrees; t++) {
        const ParkeCascadeNode *nd = &c->nodes[c->trees[t].node0];
        ParkeCascadeStump *s = &c->stumps[t];
        s->feature = nd->feature;
        s->leaf[0] = c->leaves[c->trees[t].leaf0 - nd->left];
        s->leaf[1] = c->leaves[c->trees[t].leaf0 - nd->right];
        s->threshold = nd->threshold;
        memcpy(s->subset, nd->subset, sizeof(s->subset));
    }
    c->all_stumps = 1;
    return 0;
}

static int read_header(Reader *r, const xmlNode *cas)
{
    ParkeCascade *c = r->c;
    int cat, ret;
    xmlNode *st = child(cas, "stageType"), *ft = child(cas, "featureType");
    xmlChar *s1 = st ? xmlNodeGetContent(st) : NULL, *s2 = ft ? xmlNodeGetContent(ft) : NULL;
    int boost = s1 && strstr((const char *)s1, "BOOST");
    c->is_lbp = s2 && strstr((const char *)s2, "LBP");
    int haar = s2 && strstr((const char *)s2, "HAAR");
    xmlFree(s1);
    xmlFree(s2);
    if (!boost || (!c->is_lbp && !haar))
        return fail(r, PARKE_ERR_UNSUPPORTED, "cascade: only BOOST stages of LBP or HAAR features");
    if ((ret = int_field(r, cas, "width", 3, PARKE_CASCADE_MAX_WINDOW, &c->win_w)) ||
        (ret = int_field(r, cas, "height", 3, PARKE_CASCADE_MAX_WINDOW, &c->win_h)) ||
        (ret = int_field(r, child(cas, "featureParams"), "maxCatCount", 0, 256, &cat)))
        return ret;
    if (c->is_lbp != (cat == 256))
        return fail(r, PARKE_ERR_UNSUPPORTED, "cascade: maxCatCount %d with %s features", cat,
                    c->is_lbp ? "LBP" : "HAAR");
    r->node_step = 3 + (cat > 0 ? (cat + 31) / 32 : 1);
    return 0;
}

static int read_file(const char *path, char **buf, size_t *len, Reader *r)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return fail(r, PARKE_ERR(errno), "%s: %s", path, strerror(errno));
    struct stat st;
    int ret = 0;
    if (fstat(fileno(f), &st) || st.st_size <= 0 || (uint64_t)st.st_size > MAX_FILE_BYTES)
        ret = fail(r, PARKE_ERR_DATA, "%s: empty, unreadable or larger than 64 MB", path);
    else if (!(*buf = malloc((size_t)st.st_size)))
        ret = fail(r, PARKE_ERR(ENOMEM), "%s: out of memory", path);
    else if (fread(*buf, 1, (size_t)st.st_size, f) != (size_t)st.st_size)
        ret = fail(r, PARKE_ERR(EIO), "%s: read error", path);
    *len = (size_t)st.st_size;
    fclose(f);
    return ret;
}

int parke_cascade_load(ParkeCascade **out, const char *path, char *err, size_t errlen)
{
    Reader *r = calloc(1, sizeof(*r));
    char *buf = NULL;
    size_t len = 0;
    xmlDoc *doc = NULL;
    int ret;
    *out = NULL;
    if (!r)
        return PARKE_ERR(ENOMEM);
    r->err = err;
    r->errlen = errlen;
    if (!(r->c = calloc(1, sizeof(*r->c)))) {
        ret = fail(r, PARKE_ERR(ENOMEM), "cascade: out of memory");
        goto done;
    }
    if ((ret = read_file(path, &buf, &len, r)))
        goto done;
    doc = xmlReadMemory(buf, (int)len, path, NULL,
                        XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING);
    xmlNode *root = doc ? xmlDocGetRootElement(doc) : NULL;
    xmlNode *cas = child(root, "cascade");
    if (!doc || !root) {
        ret = fail(r, PARKE_ERR_DATA, "%s: not well-formed XML", path);
    } else if (!cas) {
        ret = fail(r, PARKE_ERR_UNSUPPORTED, "%s: no <cascade> (old-format or not a cascade)",
                   path);
    } else if (!(ret = read_header(r, cas)) && !(ret = read_stages(r, cas)) &&
               !(ret = read_features(r, cas))) {
        ret = flatten_stumps(r->c) ? fail(r, PARKE_ERR(ENOMEM), "cascade: out of memory") : 0;
    }
    if (ret && buf && err && errlen && strncmp(err, path, strlen(path))) {
        char msg[512];
        snprintf(msg, sizeof(msg), "%s", err);
        snprintf(err, errlen, "%s: %s", path, msg);
    }
done:
    xmlFreeDoc(doc);
    free(buf);
    if (ret)
        parke_cascade_free(&r->c);
    *out = r->c;
    free(r);
    return ret;
}

void parke_cascade_free(ParkeCascade **c)
{
    if (!c || !*c)
        return;
    free((*c)->stages);
    free((*c)->trees);
    free((*c)->nodes);
    free((*c)->leaves);
    free((*c)->features);
    free((*c)->stumps);
    free(*c);
    *c = NULL;
}

void parke_cascade_window(const ParkeCascade *c, int *w, int *h, int *is_lbp)
{
    *w = c->win_w;
    *h = c->win_h;
    *is_lbp = c->is_lbp;
}
