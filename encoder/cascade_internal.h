/*
 * The in-memory layout of a loaded cascade, shared by the XML reader
 * (cascade_xml.c) and the detector (cascade.c).  Not a public header.
 */
#ifndef PARKE_CASCADE_INTERNAL_H
#define PARKE_CASCADE_INTERNAL_H

#include <stdint.h>

#include "cascade.h"

/* Limits on what a cascade file may declare (the Debian files are far below). */
#define PARKE_CASCADE_MAX_WINDOW   256
#define PARKE_CASCADE_MAX_STAGES   1000
#define PARKE_CASCADE_MAX_WEAK     100000  /* weak classifiers in all stages */
#define PARKE_CASCADE_MAX_NODES    64      /* internal nodes per tree */
#define PARKE_CASCADE_MAX_FEATURES 100000
#define PARKE_CASCADE_MAX_HITS     16384   /* raw windows before grouping (O(n^2)) */

typedef struct ParkeCascadeNode {
    int16_t left, right;   /* > 0: node index in this tree; <= 0: -leaf index */
    int32_t feature;
    float threshold;       /* Haar: feature < threshold goes left */
    uint32_t subset[8];    /* LBP: bit c set goes left */
} ParkeCascadeNode;

typedef struct ParkeCascadeTree {
    int32_t node0, leaf0;  /* first node / leaf in the cascade's arrays */
} ParkeCascadeTree;

typedef struct ParkeCascadeStage {
    int32_t tree0, ntrees;
    float threshold;       /* stageThreshold - 1e-5 */
} ParkeCascadeStage;

/* LBP: one rect (x, y, w, h) of a 3x3 block grid.  Haar: up to 3 weighted rects. */
typedef struct ParkeCascadeFeature {
    int nrects;
    int16_t r[3][4];
    float weight[3];
} ParkeCascadeFeature;

/* A tree of one node, flattened for the fast path (all Debian LBP cascades). */
typedef struct ParkeCascadeStump {
    int32_t feature;
    float leaf[2];         /* [0]: bit set / below threshold, [1]: otherwise */
    float threshold;
    uint32_t subset[8];
} ParkeCascadeStump;

struct ParkeCascade {
    int is_lbp;
    int all_stumps;        /* every tree is a stump: `stumps` holds them, one per tree */
    int win_w, win_h;
    int nstages, ntrees, nnodes, nleaves, nfeatures;
    ParkeCascadeStage *stages;
    ParkeCascadeTree *trees;
    ParkeCascadeNode *nodes;
    float *leaves;
    ParkeCascadeFeature *features;
    ParkeCascadeStump *stumps;
};

#endif
