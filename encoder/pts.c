#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "parke/common.h"
#include "pts.h"

static int next_line(FILE *f, char *line, size_t n, int *lineno)
{
    while (fgets(line, (int)n, f)) {
        (*lineno)++;
        char *p = line;
        while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n')
            p++;
        if (*p)
            return 1;
    }
    return 0;
}

int parke_pts_load(const char *path, float pts[PARKE_NUM_LANDMARKS][2], char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return PARKE_ERR(ENOENT);
    }
    char line[256];
    int lineno = 0, n = -1, ret = PARKE_ERR_DATA;
    const char *what = "expected 'version: 1'";
    if (!next_line(f, line, sizeof(line), &lineno) || strncmp(line, "version:", 8))
        goto fail;
    what = "expected 'n_points: 68'";
    if (!next_line(f, line, sizeof(line), &lineno) || sscanf(line, "n_points: %d", &n) != 1)
        goto fail;
    if (n != PARKE_NUM_LANDMARKS) {
        what = "wrong point count (parke needs the 68 iBUG landmarks)";
        goto fail;
    }
    what = "expected '{'";
    if (!next_line(f, line, sizeof(line), &lineno) || line[strspn(line, " \t")] != '{')
        goto fail;
    for (int i = 0; i < n; i++) {
        double x, y;
        char extra;
        what = "expected two numbers 'x y'";
        if (!next_line(f, line, sizeof(line), &lineno) ||
            sscanf(line, "%lf %lf %c", &x, &y, &extra) != 2)
            goto fail;
        what = "coordinate not finite or outside [-100000, 100000]";
        if (!isfinite(x) || !isfinite(y) || fabs(x) > 1e5 || fabs(y) > 1e5)
            goto fail;
        pts[i][0] = (float)(x - 0.5);
        pts[i][1] = (float)(y - 0.5);
    }
    what = "expected '}' after 68 points";
    if (!next_line(f, line, sizeof(line), &lineno) || line[strspn(line, " \t")] != '}')
        goto fail;
    fclose(f);
    return 0;
fail:
    snprintf(err, errlen, "%s:%d: %s", path, lineno, what);
    fclose(f);
    return ret;
}

int parke_pts_write(const char *path, const float pts[PARKE_NUM_LANDMARKS][2], char *err, size_t errlen)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return PARKE_ERR(errno ? errno : EIO);
    }
    fprintf(f, "version: 1\nn_points: %d\n{\n", PARKE_NUM_LANDMARKS);
    for (int i = 0; i < PARKE_NUM_LANDMARKS; i++)
        fprintf(f, "%.3f %.3f\n", pts[i][0] + 0.5, pts[i][1] + 0.5);
    fprintf(f, "}\n");
    if (fclose(f) != 0) {
        snprintf(err, errlen, "%s: write error", path);
        return PARKE_ERR(EIO);
    }
    return 0;
}
