/*
 * Face detection with an OpenCV boosted cascade (the traincascade XML format
 * of the Debian package opencv-data): LBP (default, lbpcascade_frontalface_
 * improved.xml) or Haar (haarcascade_frontalface_default.xml).  The detector
 * follows OpenCV 4's CascadeClassifier::detectMultiScale as written down in
 * shared/formats/FACE-DATA-FORMATS.md (b): a bilinear scale pyramid, integral
 * images, the fixed-size window slid over each level, groupRectangles.
 */
#ifndef PARKE_CASCADE_H
#define PARKE_CASCADE_H

#include <stddef.h>
#include <stdint.h>

#include "parke/common.h"

#define PARKE_CASCADE_LBP_PATH \
    "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml"
#define PARKE_CASCADE_HAAR_PATH \
    "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml"
#define PARKE_CASCADE_PACKAGE "opencv-data"

typedef struct ParkeCascade ParkeCascade;

/* An axis-aligned rectangle in pixels: top-left (x, y), size w x h. */
typedef struct ParkeRect {
    int x, y, w, h;
} ParkeRect;

typedef struct ParkeDetectSettings {
    double scale_factor; /* pyramid step, > 1.0 (1.0001..4); default 1.1 */
    int min_neighbors;   /* a face needs more than this many raw hits; default 3 */
    int min_size;        /* smallest face side in pixels; 0 (default) = the window */
    int max_size;        /* largest face side in pixels; 0 (default) = the image */
} ParkeDetectSettings;

/* Fill s with the defaults above. */
void parke_detect_default_settings(ParkeDetectSettings *s);

/*
 * Load a cascade XML file.  Bad or unsupported files give PARKE_ERR_DATA /
 * PARKE_ERR_UNSUPPORTED / PARKE_ERR_LIMIT, a missing one a negative errno;
 * in every case a one-line reason is written to err (which may be NULL).
 */
int parke_cascade_load(ParkeCascade **out, const char *path, char *err, size_t errlen);
void parke_cascade_free(ParkeCascade **c);

/* Window size (the smallest detectable face) and whether it is an LBP cascade. */
void parke_cascade_window(const ParkeCascade *c, int *w, int *h, int *is_lbp);

/*
 * Detect faces in an 8-bit full-range grey image (w x h, row stride in bytes).
 * Writes up to `max` rectangles to out, largest first, and the number found
 * (which may exceed max) to *count.  Images smaller than the window simply
 * have no face (returns 0, *count = 0).  s may be NULL for the defaults.
 * Allocates one scratch block per call (detection runs only at the start of
 * a track and after a loss).  Returns 0 or a negative error.
 */
int parke_cascade_detect(const ParkeCascade *c, const uint8_t *grey, int w, int h,
                         ptrdiff_t stride, const ParkeDetectSettings *s,
                         ParkeRect *out, int max, int *count);

/*
 * OpenCV's groupRectangles(rects, min_neighbors, eps) as used by the detector
 * (exposed for tests), without the final clipping: it rewrites
 * rects[0..n) in place with the grouped result and returns its length (>= 0)
 * or PARKE_ERR(ENOMEM).  weights (may be NULL) receives each group's size.
 */
int parke_group_rectangles(ParkeRect *rects, int n, int min_neighbors, double eps,
                           int *weights);

#endif
