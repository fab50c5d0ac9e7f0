/*
 * A test face that parke draws itself: the generic head, shaded, with eyes,
 * brows, lips and a background, as a "photograph" with exact landmarks.  It
 * stands in for a real photo where ../shared/data is absent (make demo) and
 * is the material of the conformance vectors, which must not use shared data.
 * Floating-point shading; deterministic on one machine, not normative.
 */
#ifndef PARKE_TESTFACE_H
#define PARKE_TESTFACE_H

#include "model.h"
#include "parke/common.h"
#include "pose.h"

/*
 * Draw model m (normally the generic one) as a w x h picture (64..4096 each)
 * at pose `pose` (NULL: frontal, centred, eyes 30 % of the width apart) into
 * pic (allocated here), and its 68 landmarks in the frame of common/pose.h.
 */
int parke_testface_draw(const ParkeModel *m, int w, int h, const ParkePosef *pose,
                        ParkePicture *pic, float lm[PARKE_NUM_LANDMARKS][2]);
/* The same with the face's expression: AU intensities au_q12 (Q12, by model
 * unit, nau entries; the mouth opened by AU25/AU26 shows teeth and cavity). */
int parke_testface_draw_au(const ParkeModel *m, int w, int h, const ParkePosef *pose,
                           const int32_t *au_q12, int nau, ParkePicture *pic,
                           float lm[PARKE_NUM_LANDMARKS][2]);

#endif
