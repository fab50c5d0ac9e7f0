#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "parke/common.h"
#include "script.h"

static int parse_number(const char *s, double *v)
{
    char *end;
    errno = 0;
    double d = strtod(s, &end);
    if (end == s || *end || errno == ERANGE || !isfinite(d))
        return -1;
    *v = d;
    return 0;
}

int parke_script_assign(ParkeScriptFrame *f, const ParkeModel *model,
                        const char *token, char *err, size_t errlen)
{
    const char *eq = strchr(token, '=');
    if (!strcmp(token, "lost") || !strcmp(token, "found") || !strcmp(token, "resync") ||
        !strcmp(token, "keyframe")) {
        f->event = token[0] == 'l' ? PARKE_SCRIPT_EVENT_LOST :
                   token[0] == 'f' ? PARKE_SCRIPT_EVENT_FOUND :
                   token[0] == 'k' ? PARKE_SCRIPT_EVENT_KEYFRAME : PARKE_SCRIPT_EVENT_RESYNC;
        return 0;
    }
    char key[32];
    double v;
    if (!eq || eq == token || (size_t)(eq - token) >= sizeof(key)) {
        snprintf(err, errlen, "expected key=value, got '%.40s'", token);
        return PARKE_ERR_DATA;
    }
    memcpy(key, token, eq - token);
    key[eq - token] = 0;
    if (parse_number(eq + 1, &v) < 0) {
        snprintf(err, errlen, "'%s' needs a finite number, got '%.40s'", key, eq + 1);
        return PARKE_ERR_DATA;
    }
    struct { const char *name; double *dst; double lo, hi; } keys[] = {
        { "yaw", &f->yaw, -90, 90 }, { "pitch", &f->pitch, -90, 90 },
        { "roll", &f->roll, -90, 90 }, { "dx", &f->dx, -16384, 16384 },
        { "dy", &f->dy, -16384, 16384 }, { "zoom", &f->zoom, 0.1, 10 },
        { "body_dx", &f->body_dx, -64, 64 }, { "body_dy", &f->body_dy, -64, 64 },
        { "body_zoom", &f->body_zoom, 0.75, 1.25 },
        { "neck_dx", &f->neck_dx, -64, 64 }, { "neck_dy", &f->neck_dy, -64, 64 },
        { "shade_gain", &f->shade_gain, 0.5, 1.5 }, { "shade_gx", &f->shade_gx, -3, 3 },
        { "shade_gy", &f->shade_gy, -3, 3 }, { "shade_offset", &f->shade_offset, -255, 255 },
    };
    for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++) {
        if (strcmp(key, keys[i].name))
            continue;
        if (v < keys[i].lo || v > keys[i].hi) {
            snprintf(err, errlen, "%s=%g is outside [%g, %g]", key, v, keys[i].lo, keys[i].hi);
            return PARKE_ERR_LIMIT;
        }
        *keys[i].dst = v;
        return 0;
    }
    int j, n = 0;
    char c;
    if (sscanf(key, "knot%d_d%c%n", &j, &c, &n) == 2 && !key[n] && j >= 0 && j < 16 &&
        (c == 'x' || c == 'y')) {
        if (v < -64 || v > 64) {
            snprintf(err, errlen, "%s=%g is outside [-64, 64]", key, v);
            return PARKE_ERR_LIMIT;
        }
        f->knot[2 * j + (c == 'y')] = v;
        return 0;
    }
    int u = parke_model_find_unit(model, key);
    if (u < 0 || model->units[u].kind != PARKE_UNIT_AU) {
        snprintf(err, errlen, "unknown key '%s' (yaw, pitch, roll, dx, dy, zoom, body_dx, body_dy, body_zoom, neck_dx, neck_dy, shade_gain, shade_gx, shade_gy, shade_offset, knotJ_dx, knotJ_dy or an AU name)", key);
        return PARKE_ERR_DATA;
    }
    double lo = model->units[u].min / 4096.0, hi = model->units[u].max / 4096.0;
    if (v < lo || v > hi) {
        snprintf(err, errlen, "%s=%g is outside [%g, %g]", key, v, lo, hi);
        return PARKE_ERR_LIMIT;
    }
    f->au[u] = v;
    return 0;
}

/* Parse one line into f; returns 1 if the line held a frame, 0 if blank. */
static int parse_line(char *line, ParkeScriptFrame *f, const ParkeModel *model,
                      char *err, size_t errlen)
{
    char *hash = strchr(line, '#');
    if (hash)
        *hash = 0;
    int any = 0;
    f->event = PARKE_SCRIPT_EVENT_NONE;
    for (char *save = NULL, *tok = strtok_r(line, " \t\r", &save); tok;
         tok = strtok_r(NULL, " \t\r", &save)) {
        int ret = parke_script_assign(f, model, tok, err, errlen);
        if (ret < 0)
            return ret;
        any = 1;
    }
    return any;
}

int parke_script_parse(const char *text, size_t len, const char *filename,
                       const ParkeModel *model, const ParkeScriptFrame *start,
                       ParkeScript *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof(*out));
    ParkeScriptFrame cur = *start;
    size_t cap = 0, lineno = 0;
    char msg[200];
    for (size_t pos = 0; pos < len;) {
        size_t end = pos;
        while (end < len && text[end] != '\n')
            end++;
        lineno++;
        if (end - pos > 4096) {
            snprintf(err, errlen, "%s:%zu: line too long", filename, lineno);
            goto fail;
        }
        if (memchr(text + pos, 0, end - pos)) {
            snprintf(err, errlen, "%s:%zu: NUL byte: not a text file", filename, lineno);
            goto fail;
        }
        char line[4097];
        memcpy(line, text + pos, end - pos);
        line[end - pos] = 0;
        pos = end + 1;
        int ret = parse_line(line, &cur, model, msg, sizeof(msg));
        if (ret < 0) {
            snprintf(err, errlen, "%s:%zu: %s", filename, lineno, msg);
            goto fail;
        }
        if (!ret)
            continue;
        if (out->nframes == PARKE_SCRIPT_MAX_FRAMES) {
            snprintf(err, errlen, "%s:%zu: more than %d frames", filename, lineno,
                     PARKE_SCRIPT_MAX_FRAMES);
            goto fail;
        }
        if (out->nframes == cap) {
            size_t ncap = cap ? cap * 2 : 64;
            ParkeScriptFrame *nf = realloc(out->frames, ncap * sizeof(*nf));
            if (!nf) {
                snprintf(err, errlen, "%s: out of memory", filename);
                parke_script_free(out);
                return PARKE_ERR(ENOMEM);
            }
            out->frames = nf;
            cap = ncap;
        }
        out->frames[out->nframes++] = cur;
    }
    if (!out->nframes) {
        snprintf(err, errlen, "%s: no frames in the script", filename);
        goto fail;
    }
    return 0;
fail:
    parke_script_free(out);
    return PARKE_ERR_DATA;
}

int parke_script_load(const char *path, const ParkeModel *model,
                      const ParkeScriptFrame *start, ParkeScript *out,
                      char *err, size_t errlen)
{
    memset(out, 0, sizeof(*out));
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return PARKE_ERR(ENOENT);
    }
    char *buf = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (len == cap) {
            if (cap >= ((size_t)256 << 20)) {
                snprintf(err, errlen, "%s: script larger than 256 MB", path);
                free(buf);
                fclose(f);
                return PARKE_ERR_LIMIT;
            }
            cap = cap ? cap * 2 : 65536;
            char *nb = realloc(buf, cap);
            if (!nb) {
                free(buf);
                fclose(f);
                return PARKE_ERR(ENOMEM);
            }
            buf = nb;
        }
        size_t n = fread(buf + len, 1, cap - len, f);
        len += n;
        if (n == 0)
            break;
    }
    int rerr = ferror(f);
    fclose(f);
    int ret;
    if (rerr) {
        snprintf(err, errlen, "%s: read error", path);
        ret = PARKE_ERR(EIO);
    } else {
        ret = parke_script_parse(buf, len, path, model, start, out, err, errlen);
    }
    free(buf);
    return ret;
}

void parke_script_free(ParkeScript *s)
{
    free(s->frames);
    memset(s, 0, sizeof(*s));
}
