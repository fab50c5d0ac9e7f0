/*
 * Ablations of parke in an experiment (parke-rd --ablate): each variant is
 * parke with some parts turned off, run and measured like parke itself, one
 * "codec" of its own (parke-no-refine, parke-no-mouth+no-eyes, ...), and
 * a table of every variant beside full parke with the differences.
 *
 * A variant is switches joined by '+'; the AU switches (no-mouth, no-brows,
 * no-eyes, no-aus) become one parke-enc --aus list of the groups left.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rd.h"

/* The single-part variants of "--ablate all". */
static const char all_variants[] =
    "no-refine,no-filter,no-interp,no-patch,no-body,no-mouth,no-brows,no-eyes,no-aus";

enum { AU_MOUTH = 1, AU_BROWS = 2, AU_EYES = 4, AU_ALL = 7 };

/* The plain switches: the name in a variant and parke-enc's option. */
static const struct {
    const char *name, *option;
    int aus;                  /* AU groups it drops (then option is NULL) */
} switches[] = {
    { "no-refine", "--no-refine", 0 },
    { "no-filter", "--no-filter", 0 },
    { "no-interp", "--no-interp", 0 },
    { "no-patch", "--no-patch", 0 },
    { "no-body", "--no-body", 0 },
    { "no-mouth", NULL, AU_MOUTH },
    { "no-brows", NULL, AU_BROWS },
    { "no-eyes", NULL, AU_EYES },
    { "no-aus", NULL, AU_ALL },
};

static int add_arg(RdVariant *v, const char *arg)
{
    if (v->nargs >= RD_VARIANT_ARGS)
        return -1;
    v->args[v->nargs++] = arg;
    v->args[v->nargs] = NULL;
    return 0;
}

/* "refine-every=N": N in 1..1000 into v->every. */
static int parse_every(RdVariant *v, const char *s, size_t len)
{
    static const char key[] = "refine-every=";
    char *end;
    if (len <= sizeof(key) - 1 || strncmp(s, key, sizeof(key) - 1))
        return -1;
    long n = strtol(s + sizeof(key) - 1, &end, 10);
    if (end != s + len || n < 1 || n > 1000)
        return -1;
    snprintf(v->every, sizeof(v->every), "%ld", n);
    return add_arg(v, "--refine-every") < 0 || add_arg(v, v->every) < 0 ? -1 : 0;
}

/* The --aus list of the groups a variant keeps. */
static void aus_list(RdVariant *v, int dropped)
{
    static const char *names[] = { "mouth", "brows", "eyes" };
    v->aus[0] = 0;
    for (int g = 0; g < 3; g++)
        if (!(dropped & 1 << g))
            snprintf(v->aus + strlen(v->aus), sizeof(v->aus) - strlen(v->aus), "%s%s",
                     v->aus[0] ? "," : "", names[g]);
    if (!v->aus[0])
        snprintf(v->aus, sizeof(v->aus), "none");
}

/* One variant "a+b+c" of length len. */
static int parse_variant(RdVariant *v, const char *s, size_t len, char *err, size_t errlen)
{
    int dropped = 0;
    memset(v, 0, sizeof(*v));
    snprintf(v->codec, sizeof(v->codec), "parke-%.*s", (int)len, s);
    if (len + 6 >= sizeof(v->codec)) {
        snprintf(err, errlen, "--ablate: variant '%.*s' is too long", (int)(len < 60 ? len : 60), s);
        return -1;
    }
    if (len == 0 || s[0] == '+' || s[len - 1] == '+') {
        snprintf(err, errlen, "--ablate: empty variant or switch in '%.*s'", (int)(len < 60 ? len : 60), s);
        return -1;
    }
    for (const char *p = s, *e = s + len; p < e;) {
        size_t n = strcspn(p, "+");
        n = p + n > e ? (size_t)(e - p) : n;
        size_t k = 0;
        while (k < sizeof(switches) / sizeof(switches[0]) &&
               (strlen(switches[k].name) != n || strncmp(switches[k].name, p, n)))
            k++;
        int bad = 0;
        if (k < sizeof(switches) / sizeof(switches[0])) {
            dropped |= switches[k].aus;
            bad = switches[k].option && add_arg(v, switches[k].option) < 0;
        } else {
            bad = parse_every(v, p, n) < 0;
        }
        if (bad || n == 0) {
            snprintf(err, errlen, "--ablate: unknown variant '%.*s' (no-refine, no-filter, "
                     "no-interp, no-patch, no-body, no-mouth, no-brows, no-eyes, no-aus, refine-every=N, joined by +; "
                     "or all)", (int)(n < 40 ? n : 40), p);
            return -1;
        }
        p += n + 1;
    }
    if (dropped) {
        aus_list(v, dropped);
        if (add_arg(v, "--aus") < 0 || add_arg(v, v->aus) < 0) {
            snprintf(err, errlen, "--ablate: variant '%.*s' has too many switches", (int)len, s);
            return -1;
        }
    }
    return 0;
}

int rd_variants_parse(const char *list, RdVariant *v, int max, int *n, char *err, size_t errlen)
{
    if (!strcmp(list, "all"))
        list = all_variants;
    for (const char *s = list; *s;) {
        size_t len = strcspn(s, ",");
        if (*n >= max) {
            snprintf(err, errlen, "--ablate: more than %d variants", max);
            return -1;
        }
        if (len == 3 && !strncmp(s, "all", 3)) {
            if (rd_variants_parse(all_variants, v, max, n, err, errlen) < 0)
                return -1;
        } else if (parse_variant(&v[*n], s, len, err, errlen) < 0) {
            return -1;
        } else {
            (*n)++;
        }
        s += len + (s[len] == ',');
    }
    if (!*n) {
        snprintf(err, errlen, "--ablate: no variant given");
        return -1;
    }
    return 0;
}

/* ---- the table ---- */

static const RdRow *baseline(const RdRow *rows, size_t n, const RdRow *r)
{
    for (size_t i = 0; i < n; i++)
        if (rows[i].ok && !strcmp(rows[i].codec, "parke") && !strcmp(rows[i].clip, r->clip) &&
            rows[i].target == r->target)
            return &rows[i];
    return NULL;
}

static void cell(FILE *f, double v, const char *fmt, double base, const char *dfmt, int have)
{
    fprintf(f, " ");
    fprintf(f, fmt, v);
    if (have) {
        fprintf(f, " (");
        fprintf(f, dfmt, v - base);
        fprintf(f, ")");
    }
    fprintf(f, " |");
}

static void table_row(FILE *f, const RdRow *r, const RdRow *b, const char *target)
{
    int d = b && b != r;
    fprintf(f, "| %s | %s | %s |", r->clip, r->codec, target);
    if (!r->ok) {
        fprintf(f, " | | | | | %s |\n", r->note);
        return;
    }
    cell(f, r->actual / 1000, "%.3f", d ? b->actual / 1000 : 0, "%+.3f", d);
    cell(f, r->psnr_y, "%.2f", d ? b->psnr_y : 0, "%+.2f", d);
    cell(f, r->ssim, "%.4f", d ? b->ssim : 0, "%+.4f", d);
    cell(f, r->face_psnr_y, "%.2f", d ? b->face_psnr_y : 0, "%+.2f", d);
    fprintf(f, " %.0f", r->enc_fps);
    if (d && b->enc_fps > 0)
        fprintf(f, " (x%.2f)", r->enc_fps / b->enc_fps);
    fprintf(f, " | %s |\n", r->note);
}

/*
 * Per clip and target, full parke and then each variant.  A variant without
 * rate control (target 0) is compared with full parke at every target.
 */
int rd_write_ablation(const char *path, const RdRow *rows, size_t n)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fprintf(f, "| clip | variant | target kbit/s | kbit/s (diff) | Y-PSNR dB (diff) | SSIM (diff) "
               "| face Y-PSNR dB (diff) | enc fps (x parke) | note |\n"
               "|---|---|---:|---:|---:|---:|---:|---:|---|\n");
    for (size_t i = 0; i < n; i++) {
        const RdRow *b = &rows[i];
        if (!b->ok || strcmp(b->codec, "parke") || baseline(rows, i, b))
            continue; /* one block per clip and target */
        char target[32] = "-";
        if (b->target)
            snprintf(target, sizeof(target), "%.2f", b->target / 1000.0);
        table_row(f, b, b, target);
        for (size_t j = 0; j < n; j++) {
            const RdRow *r = &rows[j];
            if (strncmp(r->codec, "parke-", 6) || strcmp(r->clip, b->clip) ||
                (r->target != b->target && r->target != 0))
                continue;
            char t[32] = "-";
            if (r->target)
                snprintf(t, sizeof(t), "%.2f", r->target / 1000.0);
            table_row(f, r, b, t);
        }
    }
    return fclose(f);
}
