/*
 * Delaunay interpolation of scattered points (thesis §5.3.1, the
 * distortion of ch. 2): the piecewise-affine map that takes control points
 * "before" to "after", for moving the minor vertices of a model with its
 * major vertices.  Encoder side, floating point (the triangulation itself is
 * the exact integer parke_delaunay()).
 */
#ifndef PARKE_DELAUNAY_INTERP_H
#define PARKE_DELAUNAY_INTERP_H

typedef struct ParkeDelaunayInterpStats {
    int ntris;         /* triangles over the control points */
    int flipped;       /* of them, turned over (or flat) in the before positions */
    int inside;        /* points inside some before triangle */
    int in_flipped;    /* of them, inside flipped triangles only */
} ParkeDelaunayInterpStats;

/*
 * after[] (2 * nctrl: the photo's major points) is triangulated by
 * parke_delaunay() on a grid of 1/quantum units (coordinates rounded to
 * nearest; |coordinate * quantum| < PARKE_DELAUNAY_MAX_COORD); the same
 * triangles are laid on before[].  Each point of in[] (x, y at in[stride*i],
 * in[stride*i+1]) inside a before triangle goes to the point with the same
 * barycentric coordinates in the after triangle (a triangle that is not
 * flipped is preferred where several contain it); points outside every
 * before triangle are copied unchanged.  out may equal in; only its x, y are
 * written.  3 <= nctrl <= 65536, npts >= 0, stride >= 2.  st may be NULL.
 * Returns 0, PARKE_ERR(EINVAL) (bad arguments, non-finite coordinates),
 * PARKE_ERR_LIMIT, PARKE_ERR_DATA (control points all on one line) or
 * PARKE_ERR(ENOMEM).
 */
int parke_delaunay_interp(const double *before, const double *after, int nctrl,
                          double quantum, const double *in, double *out, int npts,
                          int stride, ParkeDelaunayInterpStats *st);

#endif
