/*
 * OpenCV's groupRectangles (FACE-DATA-FORMATS.md b.4): similar rectangles
 * are joined transitively, each class is replaced by its average, small
 * classes are dropped, and so are classes lying inside a stronger one.
 */
#include <math.h>
#include <stdlib.h>

#include "cascade.h"

static int find(int *parent, int i)
{
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

static int similar(const ParkeRect *a, const ParkeRect *b, double eps)
{
    double delta = eps * ((a->w < b->w ? a->w : b->w) + (a->h < b->h ? a->h : b->h)) * 0.5;
    return abs(a->x - b->x) <= delta && abs(a->y - b->y) <= delta &&
           abs(a->x + a->w - b->x - b->w) <= delta && abs(a->y + a->h - b->y - b->h) <= delta;
}

/* Is class i (rect r1, n1 members) inside the stronger class r2 (n2 members)? */
static int swallowed(const ParkeRect *r1, int n1, const ParkeRect *r2, int n2, double eps)
{
    int dx = (int)lrintf((float)(r2->w * eps)), dy = (int)lrintf((float)(r2->h * eps));
    return r1->x >= r2->x - dx && r1->y >= r2->y - dy && r1->x + r1->w <= r2->x + r2->w + dx &&
           r1->y + r1->h <= r2->y + r2->h + dy && (n2 > (n1 > 3 ? n1 : 3) || n1 < 3);
}

int parke_group_rectangles(ParkeRect *rects, int n, int min_neighbors, double eps, int *weights)
{
    if (n <= 0)
        return 0;
    int *parent = malloc(sizeof(int) * (size_t)n * 2);
    long *acc = calloc((size_t)n, sizeof(long) * 5);
    if (!parent || !acc) {
        free(parent);
        free(acc);
        return PARKE_ERR(ENOMEM);
    }
    int *label = parent + n;
    for (int i = 0; i < n; i++)
        parent[i] = i;
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++)
            if (similar(&rects[i], &rects[j], eps)) {
                int a = find(parent, i), b = find(parent, j);
                if (a != b)
                    parent[b] = a;
            }
    /* classes numbered in order of first appearance, as OpenCV's partition() does */
    int ncls = 0;
    for (int i = 0; i < n; i++)
        label[i] = -1;
    for (int i = 0; i < n; i++) {
        int root = find(parent, i);
        if (label[root] < 0)
            label[root] = ncls++;
        long *a = acc + 5 * label[root];
        a[0] += rects[i].x, a[1] += rects[i].y, a[2] += rects[i].w, a[3] += rects[i].h, a[4]++;
    }
    int nout = 0;
    ParkeRect *cls = malloc(sizeof(ParkeRect) * (size_t)ncls);
    if (!cls) {
        free(parent);
        free(acc);
        return PARKE_ERR(ENOMEM);
    }
    for (int k = 0; k < ncls; k++) {
        const long *a = acc + 5 * k;
        float s = 1.f / (float)a[4];
        cls[k] = (ParkeRect){ (int)lrintf((float)a[0] * s), (int)lrintf((float)a[1] * s),
                              (int)lrintf((float)a[2] * s), (int)lrintf((float)a[3] * s) };
    }
    for (int i = 0; i < ncls; i++) {
        int n1 = (int)acc[5 * i + 4], j;
        if (n1 <= min_neighbors)
            continue;
        for (j = 0; j < ncls; j++) {
            int n2 = (int)acc[5 * j + 4];
            if (j != i && n2 > min_neighbors && swallowed(&cls[i], n1, &cls[j], n2, eps))
                break;
        }
        if (j == ncls) {
            if (weights)
                weights[nout] = n1;
            rects[nout++] = cls[i];
        }
    }
    free(cls);
    free(parent);
    free(acc);
    return nout;
}
