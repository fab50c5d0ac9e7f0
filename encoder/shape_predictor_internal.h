/*
 * In-memory layout of a loaded shape predictor, shared by the reader
 * (shape_predictor_read.c) and the inference (shape_predictor.c).
 */
#ifndef PARKE_SHAPE_PREDICTOR_INTERNAL_H
#define PARKE_SHAPE_PREDICTOR_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "shape_predictor.h"

#define PARKE_SP_COORDS     (2 * PARKE_SHAPE_POINTS)
#define PARKE_SP_MAX_LEVELS 64
#define PARKE_SP_MAX_TREES  8192    /* per level */
#define PARKE_SP_MAX_DEPTH  8
#define PARKE_SP_MAX_PIXELS 4096    /* feature pixels per level */

typedef struct ParkeSpSplit {
    uint16_t idx1, idx2;   /* feature pixels compared */
    float thresh;          /* go left when pixel[idx1] - pixel[idx2] > thresh */
} ParkeSpSplit;

typedef struct ParkeSpLevel {
    int ntrees, npixels;
    ParkeSpSplit *splits;  /* ntrees x nsplits, breadth-first within a tree */
    float *leaves;         /* ntrees x nleaves x PARKE_SP_COORDS */
    uint16_t *anchor;      /* npixels landmark indices */
    float *delta;          /* npixels x 2 offsets in box units */
} ParkeSpLevel;

struct ParkeShapePredictor {
    int nlevels, depth, nsplits, nleaves;
    float initial[PARKE_SP_COORDS];     /* the mean shape, box-normalised */
    float init_centred[PARKE_SP_COORDS];
    float init_mean[2], init_norm;      /* mean and sum of squares of init_centred */
    ParkeSpLevel level[PARKE_SP_MAX_LEVELS];
    float *leaf_block;     /* every level's leaves in one allocation (the cache's
                            * reader), or NULL: each level's its own */
};

/* Memory for the leaves (2 MB pages where the kernel gives them; free()). */
void *parke_sp_alloc_huge(size_t bytes);
/* The mean shape's centred copy, mean and norm from sp->initial. */
void parke_sp_prepare(ParkeShapePredictor *sp);

#endif
