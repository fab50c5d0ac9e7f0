/*
 * Spring-frame relaxation of a triangle mesh in the photo plane (thesis
 * §5.3.2), encoder side, floating point.
 *
 * Every mesh edge is a spring of stiffness 1.  Some vertices (the major
 * vertices) are held at target positions; the depth (z) of every vertex is
 * fixed at its rest value and only x, y move.  The free vertices take the
 * equilibrium position.  Two spring laws:
 *
 *  - PARKE_SPRING_LINEAR: the rest state of a spring is its rest *vector*
 *    r_i - r_j, energy  E = sum |(x_i - x_j) - (r_i - r_j)|^2.  Equilibrium is
 *    the sparse SPD system L x = b per axis (L the graph Laplacian restricted
 *    to the free vertices, the held vertices moved to b).
 *  - PARKE_SPRING_HOOKE: the thesis's Hooke springs with rest *lengths*
 *    L_ij = |r_i - r_j| (3-D, with the fixed depth), energy
 *    E = sum (|x_i - x_j| - L_ij)^2, minimised from the linear solution by
 *    Newton's method: exact Hessian, each step by truncated preconditioned
 *    CG (stopped at negative curvature, as compressed springs make the
 *    Hessian indefinite), Armijo backtracking.  The energy never increases.
 *
 * Solvers: conjugate gradient with a Jacobi preconditioner (default; for
 * HOOKE, Newton-CG as above) or the
 * thesis's plain Gauss-Seidel sweeps (the baseline), in the thesis's order
 * (breadth first from the held vertices).
 *
 * Vertices with no path along edges to a held vertex (an eyeball, the teeth)
 * would be singular: each such component follows the similarity transform
 * (rotation, uniform scale, translation) that best maps the rest positions of
 * the nearest solved vertices to their solved positions.
 */
#ifndef PARKE_SPRING_H
#define PARKE_SPRING_H

#include <stdint.h>

#define PARKE_SPRING_MAX_VERTICES 65536

enum ParkeSpringSolver {
    PARKE_SPRING_CG = 0,            /* Jacobi-preconditioned conjugate gradient */
    PARKE_SPRING_GAUSS_SEIDEL = 1,  /* plain sweeps, the thesis's method */
};

enum ParkeSpringLaw {
    PARKE_SPRING_LINEAR = 0,        /* rest vectors: one linear solve */
    PARKE_SPRING_HOOKE = 1,         /* rest lengths: outer fixed-point iterations */
};

typedef struct ParkeSpringSettings {
    int solver;        /* enum ParkeSpringSolver; default PARKE_SPRING_CG */
    int law;           /* enum ParkeSpringLaw; default PARKE_SPRING_LINEAR */
    int align;         /* 1 (default): first map the whole rest mesh by the
                        * similarity transform that best fits the held
                        * vertices to their targets, so that a rigid (or
                        * similarity) motion of the targets moves the mesh
                        * exactly rigidly under both laws; 0: use rest as is */
    int max_iter;      /* CG iterations per linear solve, or Gauss-Seidel
                        * sweeps in all; default 20000, 1..10^7 */
    int max_outer;     /* HOOKE + CG: Newton iterations; default 50, 1..10^5 */
    double tol;        /* stop when the net force norm is below tol times its
                        * value at the start (CG: per linear solve against its
                        * right-hand side); default 1e-10, > 0 */
    double outer_tol;  /* HOOKE: stop when the force norm is below outer_tol
                        * times its start value; default 1e-6, > 0 */
} ParkeSpringSettings;

typedef struct ParkeSpringStats {
    int iterations;    /* CG iterations (all solves) or Gauss-Seidel sweeps */
    int outer;         /* HOOKE + CG: Newton iterations; else 0 */
    double residual0;  /* L2 norm of the net spring force on the free
                        * vertices at the start (rest positions, aligned) */
    double residual;   /* the same at the end */
    double energy;     /* spring energy at the end (of the chosen law) */
    int floating;      /* vertices moved rigidly (no path to a held vertex) */
} ParkeSpringStats;

typedef struct ParkeSpring ParkeSpring;

void parke_spring_default_settings(ParkeSpringSettings *s);

/*
 * Build the spring graph of a mesh: one spring per distinct triangle edge.
 * tris holds 3 vertex indices per triangle.  1 <= nverts <=
 * PARKE_SPRING_MAX_VERTICES, 0 <= ntris <= 4 * nverts.  Returns 0,
 * PARKE_ERR(EINVAL) (bad arguments or an index out of range),
 * PARKE_ERR_LIMIT or PARKE_ERR(ENOMEM).
 */
int parke_spring_create(ParkeSpring **out, int nverts, const uint16_t *tris, int ntris);
void parke_spring_free(ParkeSpring **s);
/* Number of springs (distinct edges). */
int parke_spring_count(const ParkeSpring *s);

/*
 * Solve for the equilibrium.  rest: 3 * nverts coordinates (x, y, depth) of
 * the rest state (the globally transformed model).  held[i] != 0 marks a held
 * vertex, whose target x, y are read from pos[3i], pos[3i+1].  On success pos
 * holds every vertex: held ones at their targets, the others at equilibrium,
 * and all depths equal to rest.  Free vertices start at their (aligned) rest
 * positions, so the result does not depend on pos of free vertices.
 * stats may be NULL.  Returns 0, PARKE_ERR(EINVAL) for bad arguments or a
 * coordinate that is not finite (pos is then unchanged), or
 * PARKE_ERR(EAGAIN) when the iteration limit was reached before the
 * tolerance (pos then holds the last iterate, which is usable).
 */
int parke_spring_solve(ParkeSpring *s, const ParkeSpringSettings *set,
                       const double *rest, const uint8_t *held, double *pos,
                       ParkeSpringStats *stats);

#endif
