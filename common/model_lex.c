/*
 * Line reader and exact number conversion of the model text format.
 */
#include "model_lex.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "parke/common.h"

int parke_lex_fail(ParkeLex *lx, int code, const char *fmt, ...)
{
    if (lx->err && lx->errlen) {
        int n = snprintf(lx->err, lx->errlen, "%s:%u: ", lx->filename, lx->line);
        if (n >= 0 && (size_t)n < lx->errlen) {
            va_list ap;
            va_start(ap, fmt);
            vsnprintf(lx->err + n, lx->errlen - (size_t)n, fmt, ap);
            va_end(ap);
        }
    }
    return code;
}

static int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r';
}

/* Split the line [s, e) into fields, stopping at '#'. */
static int split(ParkeLex *lx, const char *s, const char *e)
{
    lx->nf = 0;
    while (s < e && *s != '#') {
        if (is_space(*s)) {
            s++;
            continue;
        }
        if (lx->nf == PARKE_LEX_MAX_FIELDS)
            return parke_lex_fail(lx, PARKE_ERR_DATA, "too many fields (at most %d)",
                                  PARKE_LEX_MAX_FIELDS);
        const char *b = s;
        while (s < e && !is_space(*s) && *s != '#')
            s++;
        lx->f[lx->nf] = b;
        lx->flen[lx->nf++] = (size_t)(s - b);
    }
    return 0;
}

int parke_lex_next(ParkeLex *lx)
{
    while (lx->pos < lx->len) {
        const char *s = lx->text + lx->pos;
        const char *nl = memchr(s, '\n', lx->len - lx->pos);
        const char *e = nl ? nl : lx->text + lx->len;
        lx->line++;
        lx->pos = (size_t)(e - lx->text) + (nl != NULL);
        if (e - s > PARKE_LEX_MAX_LINE)
            return parke_lex_fail(lx, PARKE_ERR_DATA, "line longer than %d characters",
                                  PARKE_LEX_MAX_LINE);
        if (memchr(s, '\0', (size_t)(e - s)))
            return parke_lex_fail(lx, PARKE_ERR_DATA, "NUL byte in the text");
        int ret = split(lx, s, e);
        if (ret < 0)
            return ret;
        if (lx->nf > 0)
            return 1;
    }
    lx->nf = 0;
    return 0;
}

int parke_lex_is(const ParkeLex *lx, int i, const char *word)
{
    return i < lx->nf && lx->flen[i] == strlen(word) && !memcmp(lx->f[i], word, lx->flen[i]);
}

int parke_lex_fields(ParkeLex *lx, int n)
{
    if (lx->nf == n)
        return 0;
    return parke_lex_fail(lx, PARKE_ERR_DATA, "'%.*s' needs %d fields, found %d",
                          (int)lx->flen[0], lx->f[0], n, lx->nf);
}

int parke_lex_word(ParkeLex *lx, int i, char *buf, size_t bufsize, const char *what)
{
    if (lx->flen[i] + 1 > bufsize)
        return parke_lex_fail(lx, PARKE_ERR_DATA, "%s '%.*s' is longer than %zu characters",
                              what, (int)lx->flen[i], lx->f[i], bufsize - 1);
    memcpy(buf, lx->f[i], lx->flen[i]);
    buf[lx->flen[i]] = '\0';
    return 0;
}

static int is_digit(char c)
{
    return c >= '0' && c <= '9';
}

int parke_lex_uint(ParkeLex *lx, int i, uint32_t max, uint32_t *out, const char *what)
{
    const char *s = lx->f[i];
    const size_t n = lx->flen[i];
    uint64_t v = 0;
    for (size_t k = 0; k < n; k++) {
        if (!is_digit(s[k]))
            return parke_lex_fail(lx, PARKE_ERR_DATA, "%s '%.*s' is not an unsigned integer",
                                  what, (int)n, s);
        v = v * 10 + (uint64_t)(s[k] - '0');
        if (v > max)
            return parke_lex_fail(lx, PARKE_ERR_LIMIT, "%s %.*s is past the limit %u",
                                  what, (int)n, s, max);
    }
    *out = (uint32_t)v;
    return 0;
}

/* Digits [s, e) as an integer, stopping early once it passes cap. */
static uint64_t digits(const char *s, const char *e, uint64_t cap)
{
    uint64_t v = 0;
    for (; s < e && v <= cap; s++)
        v = v * 10 + (uint64_t)(*s - '0');
    return v;
}

int parke_lex_fixed(ParkeLex *lx, int i, int frac, int32_t maxabs, int32_t *out,
                    const char *what)
{
    const char *s = lx->f[i], *e = s + lx->flen[i];
    const int neg = s < e && *s == '-';
    s += s < e && (*s == '-' || *s == '+');
    const char *ip = s;
    while (s < e && is_digit(*s))
        s++;
    const char *ie = s, *fp = s, *fe = s;
    if (s < e && *s == '.') {
        fp = ++s;
        while (s < e && is_digit(*s))
            s++;
        fe = s;
        if (fe == fp)
            ie = ip;   /* "1." is not allowed */
    }
    if (ie == ip || s != e)
        return parke_lex_fail(lx, PARKE_ERR_DATA, "%s '%.*s' is not a decimal number",
                              what, (int)lx->flen[i], lx->f[i]);
    if (fe - fp > 9)
        return parke_lex_fail(lx, PARKE_ERR_DATA, "%s '%.*s' has more than 9 decimals",
                              what, (int)lx->flen[i], lx->f[i]);
    const uint64_t ipart = digits(ip, ie, (uint64_t)maxabs), fpart = digits(fp, fe, ~0ull);
    if (ipart > (uint64_t)maxabs || (ipart == (uint64_t)maxabs && fpart > 0))
        return parke_lex_fail(lx, PARKE_ERR_DATA, "%s %.*s is out of range (at most %d)",
                              what, (int)lx->flen[i], lx->f[i], (int)maxabs);
    uint64_t pow10 = 1;
    for (const char *k = fp; k < fe; k++)
        pow10 *= 10;
    /* floor(|v| * 2^(frac+1)), then round half away from zero. */
    const uint64_t twice = (ipart << (frac + 1)) + (fpart << (frac + 1)) / pow10;
    const int64_t q = (int64_t)((twice + 1) >> 1);
    *out = (int32_t)(neg ? -q : q);
    return 0;
}
