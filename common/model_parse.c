/*
 * Parser of the head-model text format (docs/model-format.md).  Sections come
 * in a fixed order; every count is checked against the limits of model.h
 * before anything is allocated, and every record is checked as it is read.
 */
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "model_lex.h"
#include "parke/common.h"

#define MAX_MM 10000          /* |coordinate| and |displacement| in mm */
#define MAX_INTENSITY 16      /* |unit intensity| */

static const char *const keywords[] = {
    "parke-model", "name", "version", "vertices", "v", "triangles", "t", "landmarks",
    "l", "ring", "r", "units", "unit", "d", "end",
};

static const char *const materials[PARKE_MAT_COUNT] = {
    "skin", "lip", "eye", "teeth", "mouth", "hair",
};

/* Read the next line, which must start with `want`. */
static int expect(ParkeLex *lx, const char *want)
{
    int ret = parke_lex_next(lx);
    if (ret < 0)
        return ret;
    if (ret == 0) {
        lx->line++;
        return parke_lex_fail(lx, PARKE_ERR_DATA, "unexpected end of file, expected '%s'", want);
    }
    if (parke_lex_is(lx, 0, want))
        return 0;
    for (size_t i = 0; i < sizeof(keywords) / sizeof(keywords[0]); i++)
        if (parke_lex_is(lx, 0, keywords[i]))
            return parke_lex_fail(lx, PARKE_ERR_DATA, "'%s' where '%s' was expected",
                                  keywords[i], want);
    return parke_lex_fail(lx, PARKE_ERR_DATA, "unknown keyword '%.*s' (expected '%s')",
                          (int)lx->flen[0], lx->f[0], want);
}

/* A record "want INDEX ..." with n fields and INDEX == idx. */
static int expect_record(ParkeLex *lx, const char *want, int n, uint32_t idx)
{
    uint32_t i;
    int ret = expect(lx, want);
    if (ret >= 0)
        ret = parke_lex_fields(lx, n);
    if (ret >= 0)
        ret = parke_lex_uint(lx, 1, UINT32_MAX - 1, &i, "index");
    if (ret >= 0 && i != idx)
        ret = parke_lex_fail(lx, PARKE_ERR_DATA, "%s %u out of order (expected %s %u)",
                             want, i, want, idx);
    return ret;
}

/* A section header "want COUNT" with min <= COUNT <= max. */
static int section(ParkeLex *lx, const char *want, uint32_t min, uint32_t max, uint32_t *count)
{
    int ret = expect(lx, want);
    if (ret >= 0)
        ret = parke_lex_fields(lx, 2);
    if (ret >= 0)
        ret = parke_lex_uint(lx, 1, max, count, want);
    if (ret >= 0 && *count < min)
        ret = parke_lex_fail(lx, PARKE_ERR_DATA, "'%s' needs at least %u entries", want, min);
    return ret;
}

static int parse_header(ParkeLex *lx, ParkeModel *m)
{
    uint32_t fmt;
    int ret = parke_lex_next(lx);
    if (ret == 0 || (ret > 0 && !parke_lex_is(lx, 0, "parke-model")))
        return parke_lex_fail(lx, PARKE_ERR_DATA, "not a parke model (expected 'parke-model 1')");
    lx->pos = 0, lx->line = 0;   /* read the record again below */
    ret = ret < 0 ? ret : expect(lx, "parke-model");
    if (ret >= 0)
        ret = parke_lex_fields(lx, 2);
    if (ret >= 0)
        ret = parke_lex_uint(lx, 1, UINT32_MAX - 1, &fmt, "format version");
    if (ret >= 0 && fmt != 1)
        ret = parke_lex_fail(lx, PARKE_ERR_UNSUPPORTED, "format version %u is not supported"
                             " (this reader knows version 1)", fmt);
    if (ret >= 0)
        ret = expect(lx, "name");
    if (ret >= 0)
        ret = parke_lex_fields(lx, 2);
    if (ret >= 0)
        ret = parke_lex_word(lx, 1, m->name, sizeof(m->name), "name");
    if (ret >= 0)
        ret = expect(lx, "version");
    if (ret >= 0)
        ret = parke_lex_fields(lx, 2);
    if (ret >= 0)
        ret = parke_lex_uint(lx, 1, UINT32_MAX - 1, &m->version, "model version");
    return ret;
}

static int parse_vertices(ParkeLex *lx, ParkeModel *m)
{
    int ret = section(lx, "vertices", 3, PARKE_MAX_VERTICES, &m->nverts);
    if (ret < 0)
        return ret;
    m->verts = calloc(m->nverts, sizeof(*m->verts));
    if (!m->verts)
        return PARKE_ERR(ENOMEM);
    for (uint32_t i = 0; i < m->nverts && ret >= 0; i++) {
        ParkeVec3i *v = &m->verts[i];
        ret = expect_record(lx, "v", 5, i);
        if (ret >= 0)
            ret = parke_lex_fixed(lx, 2, PARKE_MODEL_FRAC, MAX_MM, &v->x, "x");
        if (ret >= 0)
            ret = parke_lex_fixed(lx, 3, PARKE_MODEL_FRAC, MAX_MM, &v->y, "y");
        if (ret >= 0)
            ret = parke_lex_fixed(lx, 4, PARKE_MODEL_FRAC, MAX_MM, &v->z, "z");
    }
    return ret;
}

/* Zero area in 3-D: all three components of the edge cross product vanish. */
static int degenerate(const ParkeModel *m, const ParkeTriangle *t)
{
    const ParkeVec3i *a = &m->verts[t->v[0]], *b = &m->verts[t->v[1]], *c = &m->verts[t->v[2]];
    const int64_t ux = (int64_t)b->x - a->x, uy = (int64_t)b->y - a->y, uz = (int64_t)b->z - a->z;
    const int64_t wx = (int64_t)c->x - a->x, wy = (int64_t)c->y - a->y, wz = (int64_t)c->z - a->z;
    return uy * wz == uz * wy && uz * wx == ux * wz && ux * wy == uy * wx;
}

static int parse_triangle(ParkeLex *lx, ParkeModel *m, uint32_t i)
{
    ParkeTriangle *t = &m->tris[i];
    int ret = expect_record(lx, "t", 6, i);
    for (int k = 0; k < 3 && ret >= 0; k++) {
        uint32_t v;
        ret = parke_lex_uint(lx, 2 + k, UINT32_MAX - 1, &v, "vertex");
        if (ret >= 0 && v >= m->nverts)
            ret = parke_lex_fail(lx, PARKE_ERR_DATA, "triangle %u uses vertex %u but there"
                                 " are %u vertices", i, v, m->nverts);
        t->v[k] = (uint16_t)v;
    }
    if (ret < 0)
        return ret;
    int mat = -1;
    for (int k = 0; k < PARKE_MAT_COUNT; k++)
        if (parke_lex_is(lx, 5, materials[k]))
            mat = k;
    if (mat < 0)
        return parke_lex_fail(lx, PARKE_ERR_DATA, "unknown material '%.*s'",
                              (int)lx->flen[5], lx->f[5]);
    t->material = (uint8_t)mat;
    if (t->v[0] == t->v[1] || t->v[1] == t->v[2] || t->v[0] == t->v[2] || degenerate(m, t))
        return parke_lex_fail(lx, PARKE_ERR_DATA, "triangle %u is degenerate", i);
    return 0;
}

static int parse_triangles(ParkeLex *lx, ParkeModel *m)
{
    int ret = section(lx, "triangles", 1, PARKE_MAX_TRIANGLES, &m->ntris);
    if (ret < 0)
        return ret;
    m->tris = calloc(m->ntris, sizeof(*m->tris));
    if (!m->tris)
        return PARKE_ERR(ENOMEM);
    for (uint32_t i = 0; i < m->ntris && ret >= 0; i++)
        ret = parse_triangle(lx, m, i);
    return ret;
}

/* A vertex index field that must name an existing vertex. */
static int vertex_field(ParkeLex *lx, const ParkeModel *m, int f, uint16_t *out)
{
    uint32_t v;
    int ret = parke_lex_uint(lx, f, UINT32_MAX - 1, &v, "vertex");
    if (ret >= 0 && v >= m->nverts)
        ret = parke_lex_fail(lx, PARKE_ERR_DATA, "vertex %u but there are %u vertices",
                             v, m->nverts);
    *out = (uint16_t)v;
    return ret;
}

static int parse_binding(ParkeLex *lx, const ParkeModel *m, ParkeBinding *b)
{
    int ret;
    if (parke_lex_is(lx, 2, "v")) {
        if ((ret = parke_lex_fields(lx, 4)) < 0 || (ret = vertex_field(lx, m, 3, &b->v[0])) < 0)
            return ret;
        b->v[1] = b->v[2] = b->v[0];
        b->w[0] = 65536, b->w[1] = b->w[2] = 0;
        return 0;
    }
    if (!parke_lex_is(lx, 2, "b"))
        return parke_lex_fail(lx, PARKE_ERR_DATA, "landmark binding '%.*s' is neither 'v'"
                              " nor 'b'", (int)lx->flen[2], lx->f[2]);
    if ((ret = parke_lex_fields(lx, 9)) < 0)
        return ret;
    int64_t sum = 0;
    for (int k = 0; k < 3; k++) {
        uint32_t w;
        if ((ret = vertex_field(lx, m, 3 + k, &b->v[k])) < 0 ||
            (ret = parke_lex_uint(lx, 6 + k, 65536, &w, "weight")) < 0)
            return ret;
        b->w[k] = (int32_t)w;
        sum += w;
    }
    if (sum != 65536)
        return parke_lex_fail(lx, PARKE_ERR_DATA, "weights sum to %lld, not 65536",
                              (long long)sum);
    return 0;
}

static int parse_landmarks(ParkeLex *lx, ParkeModel *m)
{
    uint32_t n, i;
    int ret = section(lx, "landmarks", 0, 1000, &n);
    if (ret >= 0 && n != PARKE_NUM_LANDMARKS)
        ret = parke_lex_fail(lx, PARKE_ERR_DATA, "%u landmarks, the model needs %d",
                             n, PARKE_NUM_LANDMARKS);
    for (uint32_t k = 0; k < n && ret >= 0; k++) {
        ret = expect(lx, "l");
        if (ret >= 0 && lx->nf < 4)
            ret = parke_lex_fields(lx, 4);
        if (ret >= 0)
            ret = parke_lex_uint(lx, 1, 1000, &i, "landmark");
        if (ret >= 0 && i != k)
            ret = parke_lex_fail(lx, PARKE_ERR_DATA, "landmark %u is missing (found %u)", k, i);
        if (ret >= 0)
            ret = parse_binding(lx, m, &m->landmarks[k]);
    }
    return ret;
}

static int parse_ring(ParkeLex *lx, ParkeModel *m)
{
    int ret = section(lx, "ring", 3, PARKE_MAX_VERTICES, &m->nring);
    if (ret < 0)
        return ret;
    m->ring = calloc(m->nring, sizeof(*m->ring));
    if (!m->ring)
        return PARKE_ERR(ENOMEM);
    for (uint32_t i = 0; i < m->nring && ret >= 0; i++) {
        ret = expect(lx, "r");
        if (ret >= 0)
            ret = parke_lex_fields(lx, 2);
        if (ret >= 0)
            ret = vertex_field(lx, m, 1, &m->ring[i]);
        if (ret >= 0 && i > 0 && m->ring[i] == m->ring[i - 1])
            ret = parke_lex_fail(lx, PARKE_ERR_DATA, "ring vertex %u repeated", m->ring[i]);
    }
    if (ret >= 0 && m->ring[0] == m->ring[m->nring - 1])
        ret = parke_lex_fail(lx, PARKE_ERR_DATA, "the ring is closed implicitly: do not"
                             " repeat its first vertex");
    return ret;
}

static int is_name_char(char c)
{
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
}

/* "unit NAME KIND MIN MAX COUNT"; units [0, k) are already read. */
static int parse_unit_header(ParkeLex *lx, ParkeModel *m, uint32_t k)
{
    ParkeUnit *u = &m->units[k];
    int ret = expect(lx, "unit");
    if (ret >= 0)
        ret = parke_lex_fields(lx, 6);
    if (ret >= 0)
        ret = parke_lex_word(lx, 1, u->name, sizeof(u->name), "unit name");
    if (ret < 0)
        return ret;
    for (const char *c = u->name; *c; c++)
        if (!is_name_char(*c))
            return parke_lex_fail(lx, PARKE_ERR_DATA, "unit name '%s' has a character"
                                  " other than A-Z a-z 0-9 _", u->name);
    for (uint32_t j = 0; j < k; j++)
        if (!strcmp(m->units[j].name, u->name))
            return parke_lex_fail(lx, PARKE_ERR_DATA, "duplicate unit name '%s'", u->name);
    if (parke_lex_is(lx, 2, "au") || parke_lex_is(lx, 2, "su"))
        u->kind = parke_lex_is(lx, 2, "au") ? PARKE_UNIT_AU : PARKE_UNIT_SU;
    else
        return parke_lex_fail(lx, PARKE_ERR_DATA, "unit kind '%.*s' is neither 'au' nor 'su'",
                              (int)lx->flen[2], lx->f[2]);
    if (k > 0 && u->kind == PARKE_UNIT_AU && m->units[k - 1].kind == PARKE_UNIT_SU)
        return parke_lex_fail(lx, PARKE_ERR_DATA, "action unit '%s' after a shape unit", u->name);
    if ((ret = parke_lex_fixed(lx, 3, PARKE_UNIT_FRAC, MAX_INTENSITY, &u->min, "min")) < 0 ||
        (ret = parke_lex_fixed(lx, 4, PARKE_UNIT_FRAC, MAX_INTENSITY, &u->max, "max")) < 0 ||
        (ret = parke_lex_uint(lx, 5, m->nverts, &u->count, "displacement count")) < 0)
        return ret;
    if (u->min > 0 || u->max < 0 || u->min == u->max)
        return parke_lex_fail(lx, PARKE_ERR_DATA, "unit '%s': the range must contain 0 and"
                              " not be empty", u->name);
    return 0;
}

static int parse_unit(ParkeLex *lx, ParkeModel *m, uint32_t k)
{
    int ret = parse_unit_header(lx, m, k);
    ParkeUnit *u = &m->units[k];
    if (ret < 0 || u->count == 0)
        return ret;
    u->d = calloc(u->count, sizeof(*u->d));
    if (!u->d)
        return PARKE_ERR(ENOMEM);
    for (uint32_t i = 0; i < u->count && ret >= 0; i++) {
        ParkeDisplacement *d = &u->d[i];
        ret = expect(lx, "d");
        if (ret >= 0)
            ret = parke_lex_fields(lx, 5);
        if (ret >= 0)
            ret = vertex_field(lx, m, 1, &d->vertex);
        if (ret >= 0 && i > 0 && d->vertex <= u->d[i - 1].vertex)
            ret = parke_lex_fail(lx, PARKE_ERR_DATA, "unit '%s': vertex %u after vertex %u"
                                 " (must increase)", u->name, d->vertex, u->d[i - 1].vertex);
        if (ret >= 0)
            ret = parke_lex_fixed(lx, 2, PARKE_MODEL_FRAC, MAX_MM, &d->dx, "dx");
        if (ret >= 0)
            ret = parke_lex_fixed(lx, 3, PARKE_MODEL_FRAC, MAX_MM, &d->dy, "dy");
        if (ret >= 0)
            ret = parke_lex_fixed(lx, 4, PARKE_MODEL_FRAC, MAX_MM, &d->dz, "dz");
    }
    return ret;
}

static int parse_units(ParkeLex *lx, ParkeModel *m)
{
    int ret = section(lx, "units", 0, PARKE_MAX_UNITS, &m->nunits);
    if (ret < 0 || m->nunits == 0)
        return ret;
    m->units = calloc(m->nunits, sizeof(*m->units));
    if (!m->units)
        return PARKE_ERR(ENOMEM);
    for (uint32_t k = 0; k < m->nunits && ret >= 0; k++)
        ret = parse_unit(lx, m, k);
    return ret;
}

static int parse_end(ParkeLex *lx)
{
    int ret = expect(lx, "end");
    if (ret >= 0)
        ret = parke_lex_fields(lx, 1);
    if (ret >= 0)
        ret = parke_lex_next(lx);
    if (ret > 0)
        return parke_lex_fail(lx, PARKE_ERR_DATA, "text after 'end'");
    return ret;
}

int parke_model_parse(const char *text, size_t len, const char *filename,
                      ParkeModel **out, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!out || (!text && len))
        return PARKE_ERR(EINVAL);
    *out = NULL;
    ParkeLex lx = { .text = text, .len = len, .filename = filename ? filename : "<model>",
                    .err = err, .errlen = errlen };
    ParkeModel *m = calloc(1, sizeof(*m));
    if (!m)
        return PARKE_ERR(ENOMEM);
    int ret = parse_header(&lx, m);
    if (ret >= 0)
        ret = parse_vertices(&lx, m);
    if (ret >= 0)
        ret = parse_triangles(&lx, m);
    if (ret >= 0)
        ret = parse_landmarks(&lx, m);
    if (ret >= 0)
        ret = parse_ring(&lx, m);
    if (ret >= 0)
        ret = parse_units(&lx, m);
    if (ret >= 0)
        ret = parse_end(&lx);
    if (ret == PARKE_ERR(ENOMEM))
        parke_lex_fail(&lx, ret, "out of memory");
    if (ret < 0) {
        parke_model_free(&m);
        return ret;
    }
    *out = m;
    return 0;
}
