/*
 * The line reader of the model text format (docs/model-format.md): lines of
 * whitespace-separated fields, '#' comments, and exact decimal-to-fixed-point
 * conversion.  Every failure writes "file:line: message".
 */
#ifndef PARKE_MODEL_LEX_H
#define PARKE_MODEL_LEX_H

#include <stddef.h>
#include <stdint.h>

#define PARKE_LEX_MAX_FIELDS 10
#define PARKE_LEX_MAX_LINE 512

typedef struct ParkeLex {
    const char *text;
    size_t len, pos;
    const char *filename;
    unsigned line;                      /* 1-based number of the current line */
    int nf;                             /* fields on the current line */
    const char *f[PARKE_LEX_MAX_FIELDS];
    size_t flen[PARKE_LEX_MAX_FIELDS];
    char *err;
    size_t errlen;
} ParkeLex;

/* Move to the next line with fields.  Returns 1, 0 at the end of the text,
 * or a negative error (over-long line, too many fields, a NUL byte). */
int parke_lex_next(ParkeLex *lx);
/* Write "file:line: message" and return code. */
int parke_lex_fail(ParkeLex *lx, int code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Field i equals word? */
int parke_lex_is(const ParkeLex *lx, int i, const char *word);
/* Copy field i into buf (bufsize bytes with the terminator); error if longer. */
int parke_lex_word(ParkeLex *lx, int i, char *buf, size_t bufsize, const char *what);
/* Field i as an unsigned decimal integer <= max. */
int parke_lex_uint(ParkeLex *lx, int i, uint32_t max, uint32_t *out, const char *what);
/* Field i as a decimal number with |value| <= maxabs (an integer), converted
 * to fixed point with `frac` fractional bits by the exact rule of the doc. */
int parke_lex_fixed(ParkeLex *lx, int i, int frac, int32_t maxabs, int32_t *out,
                    const char *what);
/* Require exactly n fields on the current line (err names the record). */
int parke_lex_fields(ParkeLex *lx, int n);

#endif
