/*
 * 68-point face landmarks with dlib's ensemble of regression trees
 * (Kazemi & Sullivan 2014), read from dlib's own model file
 * (Debian libdlib-data: shape_predictor_68_face_landmarks.dat).  The file
 * format and the inference are in shared/formats/FACE-DATA-FORMATS.md (a).
 *
 * Coordinates are dlib's: pixels, (0, 0) the centre of the top-left pixel.
 * Boxes are dlib rectangles as floats {left, top, right, bottom}, inclusive
 * (right = left + width - 1); they need not be integers.
 */
#ifndef PARKE_SHAPE_PREDICTOR_H
#define PARKE_SHAPE_PREDICTOR_H

#include <stddef.h>
#include <stdint.h>

#include "parke/common.h"
#include "cascade.h"

#define PARKE_SHAPE_PREDICTOR_PATH "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"
#define PARKE_SHAPE_PREDICTOR_PACKAGE "libdlib-data"
#define PARKE_SHAPE_POINTS 68

typedef struct ParkeShapePredictor ParkeShapePredictor;

/*
 * Load a dlib shape_predictor file (68 parts; any number of cascade levels,
 * trees, tree depth and feature pixels within fixed limits).  Every count is
 * checked against the limits and the bytes left in the file before anything
 * is allocated.  Errors: a negative errno (missing file), PARKE_ERR_DATA
 * (truncated or corrupt: the reason and byte offset go to err),
 * PARKE_ERR_UNSUPPORTED (other version or number of parts), PARKE_ERR_LIMIT.
 */
int parke_shape_predictor_load(ParkeShapePredictor **out, const char *path, char *err,
                               size_t errlen);
/* The same from a file image in memory (for tests; `data` is not kept). */
int parke_shape_predictor_load_memory(ParkeShapePredictor **out, const uint8_t *data,
                                      size_t size, char *err, size_t errlen);
void parke_shape_predictor_free(ParkeShapePredictor **sp);

/*
 * parke_shape_predictor_load through a cache of the parsed arrays in
 * cache_dir (created if missing; NULL or "": no cache), about ten times
 * faster than parsing dlib's file.  The cache file is used only when the
 * source's size, mtime, inode and first and last 64 KB match and its
 * checksums are right; otherwise the source is parsed and the cache written
 * again (temporary file + rename).  A cache that cannot be written is not an
 * error.  *from_cache (may be NULL): 1 when the model came from the cache.
 */
int parke_shape_predictor_load_cached(ParkeShapePredictor **out, const char *path,
                                      const char *cache_dir, int *from_cache, char *err,
                                      size_t errlen);
/* parke's cache directory: $XDG_CACHE_HOME/parke, else $HOME/.cache/parke
 * (absolute paths only); PARKE_ERR(ENOENT) when neither is set. */
int parke_cache_dir(char *buf, size_t len);

/* Cascade levels, trees per level, tree depth, feature pixels per level. */
void parke_shape_predictor_layout(const ParkeShapePredictor *sp, int *levels, int *trees,
                                  int *depth, int *pixels);

/*
 * Fit the 68 points from a dlib-style box, one pass, exactly as dlib does it
 * (in float).  No allocation.  Returns 0, or PARKE_ERR(EINVAL) for a bad
 * argument (NULL, w or h < 1, a non-finite box).
 */
int parke_shape_predictor_fit(const ParkeShapePredictor *sp, const uint8_t *grey, int w, int h,
                              ptrdiff_t stride, const float box[4],
                              float pts[PARKE_SHAPE_POINTS][2]);

/*
 * The implied dlib box of a shape (a.6): the box from which the mean shape,
 * moved by the best similarity transform, best matches pts.
 */
void parke_shape_implied_box(const ParkeShapePredictor *sp,
                             const float pts[PARKE_SHAPE_POINTS][2], float box[4]);

/* The dlib-style box for an OpenCV cascade detection (the fixed map of a.6). */
void parke_shape_box_from_detection(const ParkeRect *det, int is_lbp, float box[4]);

/*
 * Detection box -> fixed map -> fit -> `rebox` times: implied box, fit again.
 * fit_box receives the box of the last fit.  rebox = 1 is the recommended
 * setting; 0 fits once from the mapped box.
 */
int parke_shape_predictor_fit_detection(const ParkeShapePredictor *sp, const uint8_t *grey,
                                        int w, int h, ptrdiff_t stride, const ParkeRect *det,
                                        int is_lbp, int rebox,
                                        float pts[PARKE_SHAPE_POINTS][2], float fit_box[4]);

#endif
