/*
 * Delaunay triangulation of points with integer coordinates, with exact
 * predicates, so that it is reproducible bit for bit (the decoder uses it for
 * the rubber-sheet warp; docs/renderer.md specifies the algorithm).
 */
#ifndef PARKE_DELAUNAY_H
#define PARKE_DELAUNAY_H

#include <stdint.h>

#define PARKE_DELAUNAY_MAX_COORD (1 << 20)   /* |x|, |y| < 2^20 */

/*
 * Triangulate n points (3 <= n <= 65536) given as pts[2*i], pts[2*i+1].
 * Writes at most max_tris triangles as index triples into tris (3 per
 * triangle), each wound with positive signed area in a y-down frame
 * ((b-a) x (c-a) > 0 with x right, y down, i.e. clockwise on screen).
 * Duplicate points are ignored (they appear in no triangle).
 * Returns the number of triangles, or a negative error: PARKE_ERR(EINVAL) for
 * bad arguments, PARKE_ERR_LIMIT for coordinates past the limit,
 * PARKE_ERR_DATA when all points are collinear, PARKE_ERR(ENOSPC) when
 * max_tris is too small (2n triangles is always enough).
 */
int parke_delaunay(const int32_t *pts, int n, uint16_t *tris, int max_tris);

#endif
