/*
 * parke-model-gen: writes parke's generic head model (docs/model-format.md)
 * to stdout.  Its output is committed as common/models/parke-head.pmodel; the
 * library only ever reads that text, so the floating point here never reaches
 * the decoder.
 *
 * Facts it is built from: the 68-point mean shape inside dlib's
 * shape_predictor_68_face_landmarks.dat (the frontal layout of the features),
 * scaled so that the outer eye corners are 90 mm apart, and textbook adult
 * anthropometry for depth (head breadth ~150 mm, head length ~195 mm,
 * bizygomatic ~140 mm, nose tip ~23 mm in front of the inner eye corners,
 * ear canals ~95 mm behind the nose bridge).
 *
 * Construction: the head is one chart (theta, y): theta the angle around the
 * vertical axis through the ear canals (0 = straight ahead, +90 degrees = the
 * subject's left ear, x > 0), y the height.  The front half (|theta| <= 90)
 * holds the face: its points are laid out from the frontal mean shape and
 * triangulated with parke_delaunay() in (75 mm * theta, y); the eye openings
 * and the slit between the lips are holes.  The back half is a regular grid,
 * closed by fans at the crown and at the neck cut.  Eyeballs, the mouth
 * cavity, the two rows of teeth and the ears are separate parts.  A base
 * shape (horizontal sections: a superellipse in front, an ellipse behind; a
 * head part above the jaw line blended into a neck part below it) plus a
 * relief (nose, orbits, brows, cheekbones, lips, chin) gives every chart
 * point its 3-D position; the lids are kept in front of the eyeballs.
 *
 * Model frame (common/model.h): mm, x to the subject's left, y down, z away
 * from the camera, origin on the line between the ear canals, mid-sagittal.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "delaunay.h"
#include "model.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)
#define R0 75.0                /* mm per radian of theta in the layout */
#define MAXV 4096
#define MAXT 8192
#define Y_CAP (-105.0)         /* top row of the chart; the crown is a fan */
#define Y_BOTTOM 195.0         /* the neck cut */
#define NROWS 23               /* rows of the frame columns and of the back */
#define COL_STEP 15.0          /* degrees, for the back and the caps */

/* dlib's mean shape (box-normalised), x0 y0 ... x67 y67. */
static const double mean_shape[68][2] = {
    {0.029446, 0.321950},
    {0.032626, 0.446431},
    {0.045943, 0.570428},
    {0.071791, 0.692023},
    {0.120274, 0.804951},
    {0.194731, 0.902886},
    {0.285819, 0.984597},
    {0.386310, 1.050212},
    {0.500003, 1.069708},
    {0.613697, 1.050210},
    {0.714190, 0.984596},
    {0.805277, 0.902887},
    {0.879741, 0.804952},
    {0.928229, 0.692024},
    {0.954078, 0.570430},
    {0.967397, 0.446431},
    {0.970579, 0.321947},
    {0.119182, 0.230909},
    {0.177509, 0.178388},
    {0.259835, 0.162735},
    {0.345086, 0.174880},
    {0.424904, 0.208063},
    {0.575140, 0.208059},
    {0.654959, 0.174876},
    {0.740211, 0.162732},
    {0.822538, 0.178384},
    {0.880866, 0.230908},
    {0.500021, 0.305547},
    {0.500017, 0.385739},
    {0.500015, 0.465222},
    {0.500011, 0.547027},
    {0.404506, 0.602343},
    {0.450375, 0.619234},
    {0.500013, 0.633663},
    {0.549654, 0.619236},
    {0.595526, 0.602348},
    {0.213870, 0.315571},
    {0.264750, 0.286316},
    {0.325858, 0.287176},
    {0.379375, 0.327564},
    {0.322083, 0.337778},
    {0.261248, 0.336975},
    {0.620667, 0.327560},
    {0.674184, 0.287173},
    {0.735291, 0.286312},
    {0.786169, 0.315570},
    {0.738790, 0.336972},
    {0.677958, 0.337776},
    {0.317107, 0.751117},
    {0.384429, 0.724204},
    {0.452547, 0.710256},
    {0.500013, 0.721995},
    {0.547484, 0.710262},
    {0.615600, 0.724211},
    {0.682923, 0.751117},
    {0.617772, 0.816892},
    {0.551586, 0.846004},
    {0.500013, 0.851504},
    {0.448439, 0.846000},
    {0.382257, 0.816887},
    {0.345192, 0.754674},
    {0.451943, 0.749935},
    {0.500013, 0.755041},
    {0.548087, 0.749940},
    {0.654835, 0.754675},
    {0.549021, 0.785685},
    {0.500015, 0.791599},
    {0.451010, 0.785681}
};

enum {                          /* vertex roles, for units and overrides */
    F_LID_UP = 1 << 0,          /* upper lid inner contour */
    F_LID_LO = 1 << 1,
    F_LID_RING = 1 << 2,        /* lid skin outside the contour */
    F_LIP_UP = 1 << 3,          /* inner lip line, upper lip */
    F_LIP_LO = 1 << 4,
    F_CORNER = 1 << 5,          /* inner mouth corners (shared) */
    F_BROW = 1 << 6,
    F_NECK = 1 << 7,            /* chart point of the neck part */
    F_EYEBALL = 1 << 8,
    F_CAVITY = 1 << 9,
    F_TEETH_UP = 1 << 10,
    F_TEETH_LO = 1 << 11,
    F_CHART = 1 << 12,
    F_LOWER = 1 << 13,          /* inner parts moving with the jaw */
    F_UPSIDE = 1 << 14,         /* lid skin of the upper lid */
    F_RING3 = 1 << 15,          /* the second ring around an eye */
    F_EAR = 1 << 16,
};

typedef struct Vert {
    double th, y;               /* chart (radians, mm); chart points only */
    double p[3];                /* model position, mm */
    int flags;
    int side;                   /* -1 right (x < 0), +1 left, 0 middle */
    double y3;                  /* height in 3-D when not the chart's y (closed lips) */
    double t;                   /* parameter along a contour, 0..1 */
    int peer;                   /* lids: the matching vertex on the other lid */
    double jw;                  /* jaw weight of the inner parts (AU26) */
} Vert;

typedef struct Tri {
    int v[3];
    int mat;
} Tri;

static Vert V[MAXV];
static int nv;
static Tri T[MAXT];
static int nt;
static double lm[68][2];        /* frontal landmark layout, mm */
static int lmv[68];             /* landmark -> vertex */
static int col_right[NROWS], col_left[NROWS];   /* theta = +90, -90 columns */
static int back[NROWS][13];     /* back grid columns 90..270 degrees */
static int crown, neck_centre;
static double eye_c[2][3];      /* eyeball centres: [0] right, [1] left */
static const double eye_ax[3] = { 15.0, 11.5, 12.0 };

static void die(const char *msg)
{
    fprintf(stderr, "parke-model-gen: %s\n", msg);
    exit(1);
}

static int add_vert(double th, double y, int flags)
{
    if (nv >= MAXV)
        die("too many vertices");
    Vert *v = &V[nv];
    memset(v, 0, sizeof(*v));
    v->th = th, v->y = y, v->y3 = y, v->flags = flags, v->peer = -1;
    return nv++;
}

static void add_tri(int a, int b, int c, int mat)
{
    if (nt >= MAXT)
        die("too many triangles");
    T[nt].v[0] = a, T[nt].v[1] = b, T[nt].v[2] = c, T[nt].mat = mat;
    nt++;
}

static double clampd(double x, double lo, double hi)
{
    return x < lo ? lo : x > hi ? hi : x;
}

static double smooth(double e0, double e1, double x)   /* smoothstep */
{
    double t = clampd((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

static double bump(double s)    /* 1 at 0, 0 beyond |s| >= 1, C1 */
{
    s = fabs(s);
    return s >= 1.0 ? 0.0 : (1.0 - s * s) * (1.0 - s * s);
}

/* Catmull-Rom through a table sampled every 20 mm from y = -110. */
static double table(const double *t, int n, double y)
{
    double f = (y + 110.0) / 20.0;
    int i = (int)floor(f);
    if (i < 0)
        return t[0];
    if (i >= n - 1)
        return t[n - 1];
    const double u = f - i;
    const double p0 = t[i > 0 ? i - 1 : 0], p1 = t[i], p2 = t[i + 1];
    const double p3 = t[i + 2 < n ? i + 2 : n - 1];
    return 0.5 * (2 * p1 + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u * u
                  + (-p0 + 3 * p1 - 3 * p2 + p3) * u * u * u);
}

/*            y = -110 -90 -70 -50 -30 -10  10  30  50  70  90 110 130 150 170 190 210 */
static const double head_a[] = { 47, 61, 69, 73, 75, 76, 76, 75, 72, 68, 65, 63, 62, 62, 62, 62, 62 };
static const double head_f[] = { 50, 70, 84, 92, 95, 95, 94, 93, 92, 90, 88, 85, 80, 80, 80, 80, 80 };
static const double head_k[] = { 55, 76, 91, 100, 103, 100, 93, 82, 70, 63, 59, 58, 58, 58, 58, 60, 62 };
static const double neck_a[] = { 56, 56, 56, 56, 56, 56, 56, 56, 56, 56, 55, 54, 54, 56, 60, 66, 70 };
static const double neck_f[] = { 52, 52, 52, 52, 52, 52, 52, 52, 53, 53, 52, 50, 50, 52, 56, 62, 66 };
static const double neck_k[] = { 58, 58, 58, 58, 58, 58, 58, 58, 58, 58, 57, 56, 56, 57, 60, 63, 66 };
#define NTAB 17

/* The jaw line in the chart: piecewise linear through (theta, y) knots. */
static double jaw_th[40], jaw_y[40];
static int njaw;

static double jaw_line(double th)
{
    const double a = fabs(th);
    if (a >= 90 * DEG)
        return 68.0 + (25.0 - 68.0) * (a - 90 * DEG) / (90 * DEG);
    for (int i = 0; i + 1 < njaw; i++)
        if (a <= jaw_th[i + 1]) {
            const double u = (a - jaw_th[i]) / (jaw_th[i + 1] - jaw_th[i]);
            return jaw_y[i] + u * (jaw_y[i + 1] - jaw_y[i]);
        }
    return jaw_y[njaw - 1];
}

/* Head (0) to neck (1) blend at a chart point: below the jaw line, over 3 mm
 * under the chin, over 19 mm under the ears, wider still at the nape. */
static double neck_blend(double th, double y)
{
    const double a = fabs(th);
    const double band = a <= 90 * DEG ? 1.5 + 8.0 * smooth(20 * DEG, 70 * DEG, a)
                                      : 9.5 + 18.0 * (a - 90 * DEG) / (90 * DEG);
    const double y0 = jaw_line(th);
    return smooth(y0, y0 + 2 * band, y);
}

static double half_width(double th, double y)
{
    const double t = neck_blend(th, y);
    return (1 - t) * table(head_a, NTAB, y) + t * table(neck_a, NTAB, y);
}

/* Horizontal sections: in front a superellipse |x/a|^n + |z/f|^n = 1 with
 * n = FRONT_N (a face is flatter than an ellipse), behind an ellipse. */
#define FRONT_N 2.3

static double spow(double v, double e)   /* sign-preserving power */
{
    return v < 0 ? -pow(-v, e) : pow(v, e);
}

/* Chart angle of the front point at x on a section of half-width a. */
static double theta_front(double x, double a)
{
    return asin(spow(clampd(x / a, -0.999, 0.999), FRONT_N / 2));
}

/* The base shape at a chart point. */
static void base_point(double th, double y, double p[3])
{
    const double t = neck_blend(th, y);
    const double a = (1 - t) * table(head_a, NTAB, y) + t * table(neck_a, NTAB, y);
    const double f = (1 - t) * table(head_f, NTAB, y) + t * table(neck_f, NTAB, y);
    const double k = (1 - t) * table(head_k, NTAB, y) + t * table(neck_k, NTAB, y);
    const double c = cos(th);
    p[0] = c >= 0 ? a * spow(sin(th), 2 / FRONT_N) : a * sin(th);
    p[1] = y;
    p[2] = c >= 0 ? -f * pow(c, 2 / FRONT_N) : -k * c;
}

/* Piecewise linear through (x, y) knots, x ascending. */
static double pwl(const double (*k)[2], int n, double x)
{
    if (x <= k[0][0])
        return k[0][1];
    for (int i = 0; i + 1 < n; i++)
        if (x <= k[i + 1][0])
            return k[i][1] + (x - k[i][0]) / (k[i + 1][0] - k[i][0]) * (k[i + 1][1] - k[i][1]);
    return k[n - 1][1];
}

static double ellipse_bump(double x, double y, double cx, double cy, double rx, double ry)
{
    return bump(sqrt((x - cx) * (x - cx) / (rx * rx) + (y - cy) * (y - cy) / (ry * ry)));
}

/* How far the face stands out of the base shape (mm towards the camera). */
static double relief(double x, double y)
{
    static const double nose_p[][2] = {
        { -24, 0 }, { -12.5, 2.5 }, { 0, 4.5 }, { 12.6, 9.5 }, { 21, 15.5 }, { 25.5, 19 },
        { 29, 18 }, { 33, 12 }, { 37, 6 }, { 39.5, 3 }, { 43, 0 },
    };
    static const double nose_w[][2] = {
        { -24, 12 }, { -12.5, 11 }, { 0, 9 }, { 12.6, 10 }, { 25.5, 13 }, { 33, 14 }, { 43, 10 },
    };
    const double ax = fabs(x);
    double r = pwl(nose_p, 11, y) * bump(x / pwl(nose_w, 7, y));
    r += 7.0 * ellipse_bump(ax, y, 14.0, 33.5, 7.5, 6.5);                 /* alae */
    r -= 6.0 * ellipse_bump(ax, y, 32.0, -11.0, 21.0, 13.0);              /* orbits */
    r -= 7.0 * ellipse_bump(ax, y, 19.5, -9.5, 7.0, 6.0);                 /* inner canthi */
    const double brow_y = pwl((const double[][2]){ { 0, -24 }, { 12, -26 }, { 38, -31 },
                                                   { 60, -22 } }, 4, ax);
    r += 6.5 * bump((y - brow_y) / 12.0) * bump(ax / 64.0);               /* brow ridge */
    r += 4.0 * ellipse_bump(ax, y, 44.0, 14.0, 20.0, 18.0);               /* cheekbones */
    r += 5.0 * ellipse_bump(ax, y, 0.0, 62.0, 32.0, 20.0);                /* muzzle */
    r += 1.5 * ellipse_bump(ax, y, 0.0, 56.0, 22.0, 5.0);                 /* upper lip */
    r += 1.5 * ellipse_bump(ax, y, 0.0, 66.5, 20.0, 6.0);                 /* lower lip */
    r -= 2.5 * ellipse_bump(ax, y, 0.0, 78.0, 18.0, 5.0);                 /* labiomental */
    r += 4.0 * ellipse_bump(ax, y, 0.0, 92.0, 22.0, 13.0);                /* chin */
    return r;
}

/* Surface point of the chart: base shape plus the relief on the face. */
static void chart_point(double th, double y, double p[3])
{
    base_point(th, y, p);
    const double w = smooth(85 * DEG, 55 * DEG, fabs(th)) * (1 - neck_blend(th, y));
    p[2] -= w * relief(p[0], y);
}

/* Chart angle of a frontal point (x, y) of the head part. */
static double theta_of(double x, double y)
{
    double th = 0;
    for (int it = 0; it < 40; it++) {   /* half_width depends on theta near the jaw */
        const double a = half_width(th, y);
        th = theta_front(x, a);
    }
    return th;
}

static int add_front(double x, double y, int flags)
{
    return add_vert(theta_of(x, y), y, flags | F_CHART);
}

/* The mean shape scaled to mm (outer eye corners 90 mm apart), centred
 * between the eyes, eye line at y = -10, and made symmetric. */
static void layout_landmarks(void)
{
    double raw[68][2];
    const double dx = mean_shape[45][0] - mean_shape[36][0];
    const double dy = mean_shape[45][1] - mean_shape[36][1];
    const double s = 90.0 / sqrt(dx * dx + dy * dy);
    const double cx = (mean_shape[39][0] + mean_shape[42][0]) / 2;
    const double cy = (mean_shape[36][1] + mean_shape[39][1] + mean_shape[42][1]
                       + mean_shape[45][1]) / 4;
    for (int i = 0; i < 68; i++) {
        raw[i][0] = (mean_shape[i][0] - cx) * s;
        raw[i][1] = (mean_shape[i][1] - cy) * s - 10.0;
    }
    /* iBUG mirror pairs. */
    static const int mirror[68] = {
        16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0,
        26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 27, 28, 29, 30, 35, 34, 33, 32, 31,
        45, 44, 43, 42, 47, 46, 39, 38, 37, 36, 41, 40,
        54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55, 64, 63, 62, 61, 60, 67, 66, 65,
    };
    for (int i = 0; i < 68; i++) {
        const int j = mirror[i];
        lm[i][0] = (raw[i][0] - raw[j][0]) / 2;
        lm[i][1] = (raw[i][1] + raw[j][1]) / 2;
    }
    /* Close the mouth: the inner lip lines meet on their mean. */
    static const int up[3] = { 61, 62, 63 }, lo[3] = { 67, 66, 65 };
    for (int k = 0; k < 3; k++) {
        const double m = (lm[up[k]][1] + lm[lo[k]][1]) / 2;
        lm[up[k]][1] = lm[lo[k]][1] = m;
    }
}

/* Catmull-Rom through landmarks ids[0..n), k points between neighbours. */
static int contour(const int *ids, int n, int closed, int k, double (*out)[2], int *lm_of)
{
    int m = 0;
    const int segs = closed ? n : n - 1;
    for (int i = 0; i < segs; i++) {
        const int i0 = closed ? (i + n - 1) % n : (i > 0 ? i - 1 : 0);
        const int i2 = (i + 1) % n, i3 = closed ? (i + 2) % n : (i + 2 < n ? i + 2 : n - 1);
        const double *p0 = lm[ids[i0]], *p1 = lm[ids[i]], *p2 = lm[ids[i2]], *p3 = lm[ids[i3]];
        for (int j = 0; j <= k; j++, m++) {
            const double u = (double)j / (k + 1);
            for (int c = 0; c < 2; c++)
                out[m][c] = 0.5 * (2 * p1[c] + (-p0[c] + p2[c]) * u
                                   + (2 * p0[c] - 5 * p1[c] + 4 * p2[c] - p3[c]) * u * u
                                   + (-p0[c] + 3 * p1[c] - 3 * p2[c] + p3[c]) * u * u * u);
            lm_of[m] = j == 0 ? ids[i] : -1;
        }
    }
    if (!closed) {
        out[m][0] = lm[ids[n - 1]][0], out[m][1] = lm[ids[n - 1]][1];
        lm_of[m++] = ids[n - 1];
    }
    return m;
}

/* Points offset by d along the outward normal of a closed loop. */
static void offset_loop(double (*p)[2], int n, double d, double (*out)[2])
{
    double cx = 0, cy = 0;
    for (int i = 0; i < n; i++)
        cx += p[i][0] / n, cy += p[i][1] / n;
    for (int i = 0; i < n; i++) {
        const double *a = p[(i + n - 1) % n], *b = p[(i + 1) % n];
        double nx = b[1] - a[1], ny = -(b[0] - a[0]);
        const double l = sqrt(nx * nx + ny * ny);
        nx /= l, ny /= l;
        if (nx * (p[i][0] - cx) + ny * (p[i][1] - cy) < 0)
            nx = -nx, ny = -ny;
        out[i][0] = p[i][0] + d * nx;
        out[i][1] = p[i][1] + d * ny;
    }
}

/* Polygons in the chart (u = R0 * theta, y) for holes and materials. */
typedef struct Poly {
    int n;
    int v[64];
} Poly;

static Poly eye_hole[2], lip_slit, lip_outer;

static double chart_u(int v)
{
    return R0 * V[v].th;
}

static int in_poly(const Poly *pg, double u, double y)
{
    int in = 0;
    for (int i = 0, j = pg->n - 1; i < pg->n; j = i++) {
        const double ui = chart_u(pg->v[i]), yi = V[pg->v[i]].y;
        const double uj = chart_u(pg->v[j]), yj = V[pg->v[j]].y;
        if ((yi > y) != (yj > y) && u < (uj - ui) * (y - yi) / (yj - yi) + ui)
            in = !in;
    }
    return in;
}

static void build_eye(int s)
{
    static const int ids[2][6] = { { 36, 37, 38, 39, 40, 41 }, { 45, 44, 43, 42, 47, 46 } };
    double c[18][2], r2[18][2], r3[18][2], r4[18][2];
    int lmo[18];
    const int n = contour(ids[s], 6, 1, 2, c, lmo);   /* outer corner first */
    offset_loop(c, n, 3.5, r2);
    offset_loop(c, n, 8.0, r3);
    offset_loop(c, n, 13.0, r4);
    const int first = nv;
    for (int i = 0; i < n; i++) {
        const int up = i > 0 && i < 9, lo = i > 9;
        const int v = add_front(c[i][0], c[i][1], up ? F_LID_UP : lo ? F_LID_LO : 0);
        V[v].side = s ? 1 : -1;
        V[v].t = i <= 9 ? i / 9.0 : (18 - i) / 9.0;
        if (lmo[i] >= 0)
            lmv[lmo[i]] = v;
        eye_hole[s].v[eye_hole[s].n++] = v;
    }
    for (int i = 1; i < 9; i++) {
        V[first + i].peer = first + 18 - i;
        V[first + 18 - i].peer = first + i;
    }
    for (int i = 0; i < n; i++) {
        const int upside = i > 0 && i < 9 ? F_UPSIDE : 0;
        const int a = add_front(r2[i][0], r2[i][1], F_LID_RING | upside);
        const int b = add_front(r3[i][0], r3[i][1], F_RING3 | upside);
        V[a].side = V[b].side = s ? 1 : -1;
        V[a].t = V[b].t = V[first + i].t;
    }
    for (int i = 0; i < n; i += 2)
        add_front(r4[i][0], r4[i][1], 0);
}

static void build_brows(void)
{
    static const int ids[2][5] = { { 17, 18, 19, 20, 21 }, { 22, 23, 24, 25, 26 } };
    for (int s = 0; s < 2; s++) {
        double c[12][2];
        int lmo[12];
        const int n = contour(ids[s], 5, 0, 1, c, lmo);
        for (int i = 0; i < n; i++) {
            const int v = add_front(c[i][0], c[i][1], F_BROW);
            if (lmo[i] >= 0)
                lmv[lmo[i]] = v;
            add_front(c[i][0], c[i][1] - 5.5, F_BROW);
            add_front(c[i][0] * 1.02, c[i][1] + 5.0, F_BROW);
        }
    }
}

static void add_pair(double x, double y, int flags)   /* a point and its mirror */
{
    add_front(x, y, flags);
    if (x != 0)
        add_front(-x, y, flags);
}

static void build_nose(void)
{
    for (int i = 27; i <= 35; i++)
        lmv[i] = add_front(lm[i][0], lm[i][1], 0);
    for (int i = 27; i < 30; i++)
        add_front(0, (lm[i][1] + lm[i + 1][1]) / 2, 0);
    for (int i = 31; i < 35; i++)
        add_front((lm[i][0] + lm[i + 1][0]) / 2, (lm[i][1] + lm[i + 1][1]) / 2 + 0.8, 0);
    static const double side[][3] = {   /* y, x inner, x outer */
        { -8, 5, 10 }, { 0.1, 4.5, 10 }, { 6.3, 4.5, 10.5 }, { 12.6, 5, 11 },
        { 19, 5.5, 12 }, { 25.5, 6, 13 },
    };
    for (int i = 0; i < 6; i++) {
        add_pair(side[i][1], side[i][0], 0);
        add_pair(side[i][2], side[i][0], 0);
    }
    add_pair(3.5, 31.0, 0);
    for (int a = 0; a < 360; a += 60) {   /* alae */
        const double x = 14.5 + 7.5 * cos(a * DEG), y = 33.0 - 6.5 * sin(a * DEG);
        if (a != 240 && a != 300)
            add_pair(x, y, 0);
    }
    static const double fold[][2] = { { 21, 44 }, { 27, 52 }, { 33, 62 }, { 36, 74 } };
    for (int i = 0; i < 4; i++)
        add_pair(fold[i][0], fold[i][1], 0);
}

/* Gap between the inner lip lines in the chart only (the 3-D lips close). */
static double slit_gap(double x)
{
    const double xc = lm[64][0];
    return 0.9 * (1 - (x / xc) * (x / xc));
}

static void build_mouth(void)
{
    static const int outer[12] = { 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59 };
    static const int up[5] = { 60, 61, 62, 63, 64 }, lo[5] = { 64, 65, 66, 67, 60 };
    double c[30][2], r[30][2];
    int lmo[30];
    int n = contour(outer, 12, 1, 1, c, lmo);
    for (int i = 0; i < n; i++) {
        const int v = add_front(c[i][0], c[i][1], 0);
        if (lmo[i] >= 0)
            lmv[lmo[i]] = v;
        lip_outer.v[lip_outer.n++] = v;
    }
    offset_loop(c, n, 5.0, r);
    for (int i = 0; i < n; i++)
        add_front(r[i][0], r[i][1], 0);
    offset_loop(c, n, 11.0, r);
    for (int i = 0; i < n; i += 2)
        add_front(r[i][0], r[i][1], 0);
    n = contour(up, 5, 0, 1, c, lmo);
    for (int i = 0; i < n; i++) {
        const int corner = i == 0 || i == n - 1;
        const int v = add_front(c[i][0], c[i][1] - (corner ? 0 : slit_gap(c[i][0])),
                                corner ? F_CORNER : F_LIP_UP);
        V[v].y3 = c[i][1];
        if (lmo[i] >= 0)
            lmv[lmo[i]] = v;
        lip_slit.v[lip_slit.n++] = v;
    }
    n = contour(lo, 5, 0, 1, c, lmo);
    for (int i = 1; i + 1 < n; i++) {
        const int v = add_front(c[i][0], c[i][1] + slit_gap(c[i][0]), F_LIP_LO);
        V[v].y3 = c[i][1];
        if (lmo[i] >= 0)
            lmv[lmo[i]] = v;
        lip_slit.v[lip_slit.n++] = v;
    }
}

/* The face outline, the jaw line knots, and a row of the neck under it. */
static void build_jaw(void)
{
    static const int ids[17] = { 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16 };
    double c[40][2], in[40][2];
    int lmo[40];
    const int n = contour(ids, 17, 0, 1, c, lmo);   /* 33 points, 8 -> index 16 */
    for (int i = 16; i >= 8; i--) {   /* knots from the chin (theta 0) outwards */
        const double x = -c[i][0], y = c[i][1];
        jaw_th[njaw] = theta_front(x, table(head_a, NTAB, y));
        jaw_y[njaw++] = y;
    }
    jaw_th[njaw] = 90 * DEG, jaw_y[njaw++] = 68.0;
    for (int i = 0; i < n; i++) {
        const int v = add_front(c[i][0], c[i][1], 0);
        if (lmo[i] >= 0)
            lmv[lmo[i]] = v;
        if (i >= 8 && i <= 24)
            add_vert(V[v].th, c[i][1] + 3.0, F_CHART | F_NECK);
    }
    for (int k = 1; k <= 3; k++) {   /* on to the ear: the jaw line and under it */
        const double th = jaw_th[njaw - 2] + k * (90 * DEG - jaw_th[njaw - 2]) / 4;
        for (int s = -1; s <= 1; s += 2) {
            add_vert(s * th, jaw_line(th), F_CHART);
            add_vert(s * th, jaw_line(th) + 3.0, F_CHART | F_NECK);
        }
    }
    for (int i = 0; i < n; i++) {   /* inward row, towards the centre of the face */
        const double cx = 0, cy = 20;
        const double dx = cx - c[i][0], dy = cy - c[i][1], l = sqrt(dx * dx + dy * dy);
        in[i][0] = c[i][0] + 9.0 * dx / l, in[i][1] = c[i][1] + 9.0 * dy / l;
    }
    for (int i = 3; i < n - 3; i += 2)
        add_front(in[i][0], in[i][1], 0);
}

/* Rows from the top of the chart to the neck cut; 68 and 71 bracket the
 * step from the jaw to the neck under the ear (jaw_line(90 degrees) = 68). */
static double row_y(int k)
{
    static const double rows[NROWS] = {
        Y_CAP, -90, -75, -60, -45, -30, -15, 0, 15, 30, 45, 57, 68, 71, 83, 97, 111, 125,
        140, 155, 167, 181, Y_BOTTOM,
    };
    return rows[k];
}

/* The chart's frame: the theta = +-90 columns, the top and bottom rows. */
static void build_frame(void)
{
    for (int k = 0; k < NROWS; k++) {
        const int flags = F_CHART | (row_y(k) > 69 ? F_NECK : 0);
        col_right[k] = add_vert(-90 * DEG, row_y(k), flags);
        col_left[k] = add_vert(90 * DEG, row_y(k), flags);
    }
    for (int j = 1; j < 12; j++) {
        add_vert((-90 + COL_STEP * j) * DEG, Y_CAP, F_CHART);
        add_vert((-90 + COL_STEP * j) * DEG, Y_BOTTOM, F_CHART | F_NECK);
    }
}

static double nearest(double u, double y, int upto)
{
    double best = 1e9;
    for (int i = 0; i < upto; i++) {
        if (!(V[i].flags & F_CHART))
            continue;
        const double du = chart_u(i) - u, dy = V[i].y - y;
        const double d = du * du + dy * dy;
        best = d < best ? d : best;
    }
    return sqrt(best);
}

/* Regular points wherever the features left room: fine on the face, coarse
 * elsewhere. */
static void fill_pass(double step, int face_only)
{
    const double umax = R0 * PI / 2;
    for (double y = Y_CAP + step / 2; y < Y_BOTTOM - step / 2; y += step) {
        for (double u = -umax + step / 2; u < umax - step / 2; u += step) {
            const double th = u / R0;
            double p[3];
            base_point(th, y, p);
            if (face_only && !(fabs(p[0]) < 64 && y > -80 && y < 112))
                continue;
            if (fabs(y - jaw_line(th) - 1.5) < 4.5)
                continue;
            if (in_poly(&eye_hole[0], u, y) || in_poly(&eye_hole[1], u, y)
                || in_poly(&lip_outer, u, y))
                continue;
            if (nearest(u, y, nv) < 0.7 * step)
                continue;
            add_vert(th, y, F_CHART | (y > jaw_line(th) + 1.5 ? F_NECK : 0));
        }
    }
}

static int has_edge(int a, int b)
{
    for (int i = 0; i < nt; i++)
        for (int k = 0; k < 3; k++) {
            const int p = T[i].v[k], q = T[i].v[(k + 1) % 3];
            if ((p == a && q == b) || (p == b && q == a))
                return 1;
        }
    return 0;
}

static int uses_edge(int a, int b)   /* some triangle has the directed edge a -> b */
{
    for (int i = 0; i < nt; i++)
        for (int k = 0; k < 3; k++)
            if (T[i].v[k] == a && T[i].v[(k + 1) % 3] == b)
                return 1;
    return 0;
}

static void check_loop(const Poly *pg, const char *what)
{
    for (int i = 0; i < pg->n; i++)
        if (!has_edge(pg->v[i], pg->v[(i + 1) % pg->n])) {
            fprintf(stderr, "parke-model-gen: %s edge %d-%d is not in the mesh\n", what,
                    pg->v[i], pg->v[(i + 1) % pg->n]);
            exit(1);
        }
}

static int is_hair(double th, double y)
{
    const double a = fabs(th) / (90 * DEG);
    return y < -78 + 30 * a * a || (a > 0.88 && y < -2);
}

/* Delaunay over the front half of the chart, minus the holes. */
static void triangulate_front(void)
{
    static int32_t pts[2 * MAXV];
    static int idx[MAXV];
    static uint16_t tri[3 * 2 * MAXV];
    int n = 0;
    for (int i = 0; i < nv; i++)
        if (V[i].flags & F_CHART) {
            pts[2 * n] = (int32_t)lround(chart_u(i) * 64);
            pts[2 * n + 1] = (int32_t)lround(V[i].y * 64);
            idx[n++] = i;
        }
    const int m = parke_delaunay(pts, n, tri, 2 * MAXV);
    if (m < 0)
        die("delaunay failed");
    for (int i = 0; i < m; i++) {
        const int a = idx[tri[3 * i]], b = idx[tri[3 * i + 1]], c = idx[tri[3 * i + 2]];
        const double u = (chart_u(a) + chart_u(b) + chart_u(c)) / 3;
        const double y = (V[a].y + V[b].y + V[c].y) / 3;
        if (in_poly(&eye_hole[0], u, y) || in_poly(&eye_hole[1], u, y)
            || in_poly(&lip_slit, u, y))
            continue;
        const int mat = in_poly(&lip_outer, u, y) ? PARKE_MAT_LIP
                      : is_hair(u / R0, y) ? PARKE_MAT_HAIR : PARKE_MAT_SKIN;
        add_tri(a, b, c, mat);
    }
    check_loop(&eye_hole[0], "right eye");
    check_loop(&eye_hole[1], "left eye");
    check_loop(&lip_slit, "inner lip");
    check_loop(&lip_outer, "outer lip");
}

/* The back half: a grid from theta = 90 to 270 degrees, sharing the frame
 * columns, then the fans at the crown and at the neck cut. */
static void build_back(void)
{
    for (int k = 0; k < NROWS; k++) {
        back[k][0] = col_left[k];
        back[k][12] = col_right[k];
        for (int j = 1; j < 12; j++)
            back[k][j] = add_vert((90 + COL_STEP * j) * DEG, row_y(k), 0);
    }
    for (int k = 0; k + 1 < NROWS; k++)
        for (int j = 0; j < 12; j++) {
            const double th = (90 + COL_STEP * (j + 0.5)) * DEG, y = (row_y(k) + row_y(k + 1)) / 2;
            const int mat = y < jaw_line(th) + 15 ? PARKE_MAT_HAIR : PARKE_MAT_SKIN;
            add_tri(back[k][j], back[k][j + 1], back[k + 1][j + 1], mat);
            add_tri(back[k][j], back[k + 1][j + 1], back[k + 1][j], mat);
        }
}

/* Vertices of a chart row in increasing theta, all the way round. */
static int ring_row(double y, int *out)
{
    int n = 0;
    for (int j = 0; j <= 12; j++) {   /* front: -90 .. 90 */
        const double th = (-90 + COL_STEP * j) * DEG;
        for (int i = 0; i < nv; i++)
            if ((V[i].flags & F_CHART) && V[i].y == y && fabs(V[i].th - th) < 1e-9)
                out[n++] = i;
    }
    const int k = y == Y_CAP ? 0 : NROWS - 1;
    for (int j = 1; j < 12; j++)
        out[n++] = back[k][j];
    return n;
}

/* The crown: two rings of a dome over the top row, then a fan; the neck cut:
 * a fan.  Dome rings are placed later, from the top row's 3-D positions. */
#define DOME_RINGS 2
static int dome[DOME_RINGS][32], dome_base[32], ndome;

static void build_caps(void)
{
    int r[32];
    int n = ring_row(Y_CAP, r);
    ndome = n;
    for (int i = 0; i < n; i++)
        dome_base[i] = r[i];
    for (int k = 0; k < DOME_RINGS; k++)
        for (int i = 0; i < n; i++)
            dome[k][i] = add_vert(0, Y_CAP, 0);
    crown = add_vert(0, -128, 0);
    const int *lo = r;
    for (int k = 0; k < DOME_RINGS; k++) {
        for (int i = 0; i < n; i++) {
            const int j = (i + 1) % n;
            add_tri(lo[j], lo[i], dome[k][i], PARKE_MAT_HAIR);
            add_tri(lo[j], dome[k][i], dome[k][j], PARKE_MAT_HAIR);
        }
        lo = dome[k];
    }
    for (int i = 0; i < n; i++)
        add_tri(lo[(i + 1) % n], lo[i], crown, PARKE_MAT_HAIR);
    neck_centre = add_vert(0, Y_BOTTOM, 0);
    n = ring_row(Y_BOTTOM, r);
    for (int i = 0; i < n; i++)
        add_tri(r[i], r[(i + 1) % n], neck_centre, PARKE_MAT_SKIN);
}

/* An ellipsoidal dome from the top row (y = Y_CAP) to the crown. */
static void place_dome(void)
{
    const double *c = V[crown].p;
    for (int k = 0; k < DOME_RINGS; k++) {
        const double phi = (k + 1) * 90.0 / (DOME_RINGS + 1) * DEG;
        for (int i = 0; i < ndome; i++) {
            const double *b = V[dome_base[i]].p;
            double *p = V[dome[k][i]].p;
            p[0] = c[0] + (b[0] - c[0]) * cos(phi);
            p[2] = c[2] + (b[2] - c[2]) * cos(phi);
            p[1] = Y_CAP + (c[1] - Y_CAP) * sin(phi);
        }
    }
}

static void cross3(const double *a, const double *b, const double *c, double *n)
{
    const double u[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] };
    const double w[3] = { c[0] - a[0], c[1] - a[1], c[2] - a[2] };
    n[0] = u[1] * w[2] - u[2] * w[1];
    n[1] = u[2] * w[0] - u[0] * w[2];
    n[2] = u[0] * w[1] - u[1] * w[0];
}

/* Add a triangle of a separate part, wound so that its front faces `ref`
 * (a point in the space it is seen from): (b - a) x (c - a) points away. */
static void add_tri_facing(int a, int b, int c, int mat, const double *ref)
{
    double n[3], g[3];
    cross3(V[a].p, V[b].p, V[c].p, n);
    for (int k = 0; k < 3; k++)
        g[k] = ref[k] - (V[a].p[k] + V[b].p[k] + V[c].p[k]) / 3;
    if (n[0] * g[0] + n[1] * g[1] + n[2] * g[2] > 0)
        add_tri(a, c, b, mat);
    else
        add_tri(a, b, c, mat);
}

static double eyeball_front(int s, double x, double y)   /* z, or +inf outside */
{
    const double *c = eye_c[s];
    const double u = (x - c[0]) / eye_ax[0], w = (y - c[1]) / eye_ax[1];
    return u * u + w * w >= 1 ? 1e9 : c[2] - eye_ax[2] * sqrt(1 - u * u - w * w);
}

/* 3-D positions of the chart points, with the lids kept in front of the
 * eyeballs. */
static void place_chart(void)
{
    for (int s = 0; s < 2; s++) {
        double ex = 0, ey = 0;
        for (int i = 0; i < 6; i++)
            ex += lm[(s ? 42 : 36) + i][0] / 6, ey += lm[(s ? 42 : 36) + i][1] / 6;
        double p[3];
        chart_point(0, lm[27][1], p);   /* the nose bridge */
        eye_c[s][0] = ex + (s ? -1.5 : 1.5), eye_c[s][1] = ey;
        eye_c[s][2] = p[2] + 10.0 + eye_ax[2];   /* cornea 10 mm behind the bridge */
    }
    for (int i = 0; i < nv; i++) {
        if (!(V[i].flags & F_CHART))
            continue;
        chart_point(V[i].th, V[i].y3, V[i].p);
        if (V[i].flags & (F_LID_UP | F_LID_LO | F_LID_RING)) {
            const int s = V[i].side > 0;
            /* 2 mm at the margin, so that the straight path of AU45 stays in front */
            const double gap = V[i].flags & F_LID_RING ? 1.0 : 2.0;
            const double zb = eyeball_front(s, V[i].p[0], V[i].p[1]) - gap;
            V[i].p[2] = V[i].p[2] < zb ? V[i].p[2] : zb;
        }
    }
    for (int i = 0; i < nv; i++)
        if (!(V[i].flags & F_CHART) && V[i].th != 0)
            base_point(V[i].th, V[i].y, V[i].p);
    V[crown].p[0] = 0, V[crown].p[1] = -128, V[crown].p[2] = 6;
    place_dome();
    V[neck_centre].p[0] = 0, V[neck_centre].p[1] = Y_BOTTOM, V[neck_centre].p[2] = 2;
}

static int add_part_vert(double x, double y, double z, int flags, double jw)
{
    const int v = add_vert(0, y, flags);
    V[v].p[0] = x, V[v].p[1] = y, V[v].p[2] = z;
    V[v].jw = jw;
    return v;
}

static void build_eyeballs(void)
{
    for (int s = 0; s < 2; s++) {
        const double *c = eye_c[s];
        int ring[6][12];
        const int apex = add_part_vert(c[0], c[1], c[2] - eye_ax[2], F_EYEBALL, 0);
        for (int r = 1; r <= 5; r++)
            for (int j = 0; j < 12; j++) {
                const double a = r * 18 * DEG, f = j * 30 * DEG;
                ring[r][j] = add_part_vert(c[0] + eye_ax[0] * sin(a) * cos(f),
                                           c[1] + eye_ax[1] * sin(a) * sin(f),
                                           c[2] - eye_ax[2] * cos(a), F_EYEBALL, 0);
            }
        /* Seen from outside: the front faces away from the centre. */
        double far[3];
        for (int j = 0; j < 12; j++) {
            const int j1 = (j + 1) % 12;
            for (int k = 0; k < 3; k++)
                far[k] = 2 * V[ring[1][j]].p[k] - c[k];
            add_tri_facing(apex, ring[1][j], ring[1][j1], PARKE_MAT_EYE, far);
            for (int r = 1; r < 5; r++) {
                for (int k = 0; k < 3; k++)
                    far[k] = 2 * (V[ring[r][j]].p[k] + V[ring[r + 1][j1]].p[k]) / 2 - c[k];
                add_tri_facing(ring[r][j], ring[r + 1][j], ring[r + 1][j1], PARKE_MAT_EYE, far);
                add_tri_facing(ring[r][j], ring[r + 1][j1], ring[r][j1], PARKE_MAT_EYE, far);
            }
        }
    }
}

/* Half-width of the head's horizontal section at height y, depth z (an
 * ellipse; behind the ear canal the back depth, in front the front one). */
static double head_side_x(double y, double z)
{
    const double d = z > 0 ? table(head_k, NTAB, y) : table(head_f, NTAB, y);
    const double u = clampd(z / d, -0.95, 0.95);
    return table(head_a, NTAB, y) * sqrt(1 - u * u);
}

/* An ear: a closed thin shell standing out from the side of the head, its
 * front (lateral) face a shallow cone from the concha to the rim.  ear_rim
 * keeps the rim vertices for the ring. */
#define EAR_RIM 16
static int ear_rim[2][EAR_RIM];

static void build_ear(int s)
{
    const double sx = s ? 1 : -1, zc = 11, yc = -2;
    int root[EAR_RIM];
    for (int k = 0; k < EAR_RIM; k++) {
        const double t = (-90 + 360.0 * k / EAR_RIM) * DEG;   /* k = 0: the top */
        const double z0 = (sin(t) > 0 ? 11 : 15) * cos(t), y0 = 32 * sin(t);   /* narrow lobe */
        const double z = zc + z0 - 0.25 * y0, y = yc + y0;
        const double off = 5 + 13 * clampd((z0 + 15) / 30, 0, 1);
        ear_rim[s][k] = add_part_vert(sx * (head_side_x(y, z) + off), y, z, F_EAR, 0);
        const double rz = zc - 3 + 0.75 * (z - zc + 3), ry = 0.75 * y + 0.25 * yc;
        root[k] = add_part_vert(sx * (head_side_x(ry, rz) - 2), ry, rz, F_EAR, 0);
    }
    const int concha = add_part_vert(sx * (head_side_x(0, zc - 3) + 3), 0, zc - 3, F_EAR, 0);
    const int base = add_part_vert(sx * (head_side_x(0, zc - 3) - 4), 0, zc - 3, F_EAR, 0);
    const double out[3] = { sx * 400, 0, zc }, in[3] = { 0, yc, zc };
    for (int k = 0; k < EAR_RIM; k++) {
        const int j = (k + 1) % EAR_RIM;
        add_tri_facing(concha, ear_rim[s][k], ear_rim[s][j], PARKE_MAT_SKIN, out);
        add_tri_facing(ear_rim[s][k], root[k], root[j], PARKE_MAT_SKIN, in);
        add_tri_facing(ear_rim[s][k], root[j], ear_rim[s][j], PARKE_MAT_SKIN, in);
        add_tri_facing(base, root[j], root[k], PARKE_MAT_SKIN, in);
    }
}

/* The inner mouth: a bag behind the inner lip line, and the teeth. */
static void build_mouth_inside(void)
{
    const int n = lip_slit.n;
    const double *mid = V[lmv[62]].p;
    int r1[32], r2[32];
    for (int i = 0; i < n; i++) {
        const Vert *v = &V[lip_slit.v[i]];
        const double up = v->flags & F_LIP_UP ? -1 : v->flags & F_LIP_LO ? 1 : 0;
        const double jw = up > 0 ? 1.0 : up < 0 ? 0.0 : 0.5;
        const int fl = F_CAVITY | (up > 0 ? F_LOWER : 0);
        r1[i] = add_part_vert(v->p[0] * 0.92, v->p[1] + 9 * up, v->p[2] + 4, fl, jw);
        /* The floor of the bag rises in the middle: the tongue. */
        const double tongue = up > 0 ? 7.0 * bump(v->p[0] / 20.0) : 0.0;
        r2[i] = add_part_vert(v->p[0] * 0.8, mid[1] + 14 * up - tongue,
                              mid[2] + 20 + 0.01 * v->p[0] * v->p[0], fl, jw);
    }
    const int back_v = add_part_vert(0, mid[1] + 3, mid[2] + 42, F_CAVITY, 0.4);
    /* The bag continues the lip surface, so it uses each inner lip edge in
     * the direction opposite to the lips' triangles. */
    const int fwd = uses_edge(lip_slit.v[0], lip_slit.v[1]);
    for (int i = 0; i < n; i++) {
        const int j = (i + 1) % n;
        const int a = fwd ? j : i, b = fwd ? i : j;   /* the bag uses a -> b */
        if (uses_edge(lip_slit.v[a], lip_slit.v[b]))
            die("the inner lip loop is not consistently wound");
        add_tri(lip_slit.v[a], lip_slit.v[b], r1[b], PARKE_MAT_MOUTH);
        add_tri(lip_slit.v[a], r1[b], r1[a], PARKE_MAT_MOUTH);
        add_tri(r1[a], r1[b], r2[b], PARKE_MAT_MOUTH);
        add_tri(r1[a], r2[b], r2[a], PARKE_MAT_MOUTH);
        add_tri(r2[a], r2[b], back_v, PARKE_MAT_MOUTH);
    }
    for (int row = 0; row < 2; row++) {   /* upper teeth, then lower */
        const double y0 = row ? mid[1] + 0.8 : mid[1] - 9.5, y1 = row ? mid[1] + 9.5 : mid[1] + 0.3;
        const double z0 = mid[2] + 6 + 2.0 * row;
        const int fl = row ? F_TEETH_LO | F_LOWER : F_TEETH_UP;
        int top[9], bot[9];
        for (int j = 0; j < 9; j++) {
            const double x = -22 + 5.5 * j, z = z0 + 0.02 * x * x;
            top[j] = add_part_vert(x, y0, z, fl, row);
            bot[j] = add_part_vert(x, y1, z, fl, row);
        }
        const double front[3] = { 0, mid[1], -1000 };
        for (int j = 0; j < 8; j++) {
            add_tri_facing(top[j], top[j + 1], bot[j + 1], PARKE_MAT_TEETH, front);
            add_tri_facing(top[j], bot[j + 1], bot[j], PARKE_MAT_TEETH, front);
        }
    }
}

/* ---- action and shape units ---- */

static double y_mouth_mid(void)
{
    return V[lmv[62]].p[1];
}

/* Height of the closed inner lip line at x, extended outwards up the cheek
 * towards the jaw hinge: the line above which the jaw does not pull. */
static double lip_cut(double x)
{
    const double xc = lm[64][0], ax = fabs(x);
    const double yc = lm[64][1], ym = lm[62][1];
    if (ax <= xc)
        return ym + (yc - ym) * (ax / xc) * (ax / xc);
    return yc - (ax - xc) * 0.9;
}

static double jaw_weight(int i)
{
    const Vert *v = &V[i];
    if (!(v->flags & F_CHART))
        return v->flags & (F_EYEBALL) || v->th != 0 || i == crown ? 0.0 : v->jw;
    if (v->flags & F_LIP_UP)
        return 0.0;
    if (v->flags & F_LIP_LO)
        return 1.0;
    if (v->flags & F_CORNER)
        return 0.5;
    const double yj = jaw_line(v->th) + 1.5;
    if (v->y > yj)
        return (1 - smooth(yj, yj + 45, v->y)) * smooth(80 * DEG, 40 * DEG, fabs(v->th));
    const double x = v->p[0], xc = lm[64][0];
    const double b = 1.0 + 0.5 * fmax(0.0, fabs(x) - (xc - 4));
    return smooth(lip_cut(x) - b, lip_cut(x) + b, v->p[1]) * smooth(88 * DEG, 70 * DEG, fabs(v->th));
}

/* Jaw rotation by `deg` degrees about the hinge, weighted. */
static void jaw_rotation(int i, double deg, double *d)
{
    const double w = jaw_weight(i), a = deg * DEG;
    const double hy = 8.0, hz = -12.0;
    const double y = V[i].p[1] - hy, z = V[i].p[2] - hz;
    d[0] = 0;
    d[1] = w * (cos(a) * y - sin(a) * z - y);
    d[2] = w * (sin(a) * y + cos(a) * z - z);
}

static int lower_side(int i)   /* below the mouth line (lower lip, jaw) */
{
    if (V[i].flags & (F_LIP_LO | F_LOWER))
        return 1;
    if (V[i].flags & (F_LIP_UP | F_CORNER | F_TEETH_UP | F_EYEBALL))
        return 0;
    if (V[i].flags & F_CAVITY)
        return 0;
    return V[i].p[1] > lip_cut(V[i].p[0]);
}

static double gauss(double dx, double dy, double s)
{
    return exp(-(dx * dx + dy * dy) / (s * s));
}

static int is_face(int i)   /* skin and inner parts of the front */
{
    return (V[i].flags & (F_CHART | F_EYEBALL | F_CAVITY | F_TEETH_UP | F_TEETH_LO)) != 0;
}

/* Lower lid point under an upper lid point, for the eye closure. */
static void lid_close(int i, int side, double *d)
{
    const Vert *v = &V[i];
    d[0] = d[1] = d[2] = 0;
    if (v->side != side || !(v->flags & (F_LID_UP | F_UPSIDE)))
        return;
    double scale = v->flags & F_LID_UP ? 1.0 : v->flags & F_LID_RING ? 0.55 : 0.15;
    int c = i;
    if (!(v->flags & F_LID_UP))
        for (c = 0; c < nv; c++)
            if ((V[c].flags & F_LID_UP) && V[c].side == side && fabs(V[c].t - v->t) < 1e-9)
                break;
    if (c >= nv || V[c].peer < 0)
        return;
    for (int k = 0; k < 3; k++)
        d[k] = scale * (V[V[c].peer].p[k] - V[c].p[k]);
    /* The lid skin slides down over the eyeball: keep it 1 mm in front. */
    const double zb = eyeball_front(side > 0, v->p[0] + d[0], v->p[1] + d[1]) - 1.0;
    if (!(v->flags & F_LID_UP) && v->p[2] + d[2] > zb)
        d[2] = zb - v->p[2];
}

/* Where a vertex is for the falloffs: the eyeballs move as one piece. */
static void anchor(int i, double *x, double *y)
{
    *x = V[i].p[0], *y = V[i].p[1];
    if (V[i].flags & F_EYEBALL) {
        const int s = V[i].p[0] > 0;
        *x = eye_c[s][0], *y = eye_c[s][1];
    }
}

static double brow_band(double y)   /* 1 over the brows, fading to the lids and hairline */
{
    return smooth(-9, -24, y) * smooth(-110, -55, y);
}

/* The mouth corner (subject's left), between the outer and inner corners. */
static double corner_x(void)
{
    return (lm[54][0] + lm[64][0]) / 2;
}

static double corner_y(void)
{
    return (lm[54][1] + lm[64][1]) / 2;
}

/* 1 inside the ellipse of radius r0 (in units of the ellipse u^2 + w^2 = 1),
 * falling smoothly to 0 at r1. */
static double plateau(double u, double w, double r0, double r1)
{
    return 1.0 - smooth(r0, r1, sqrt(u * u + w * w));
}

/* AU1, AU2, AU4, AU5: brows and upper lids. */
static void upper_face_disp(int u, int i, double *d)
{
    double x, y;
    anchor(i, &x, &y);
    const double ax = fabs(x), sx = x < 0 ? -1 : 1;
    const int chart_front = (V[i].flags & F_CHART) != 0;
    switch (u) {
    case 0:   /* AU1 inner brow raiser */
        if (chart_front)
            d[1] = -6.0 * gauss(ax - 16, 0, 14) * brow_band(y);
        break;
    case 1:   /* AU2 outer brow raiser */
        if (chart_front)
            d[1] = -6.0 * gauss(ax - 45, 0, 14) * brow_band(y);
        break;
    case 2: { /* AU4 brow lowerer */
        const double w = chart_front ? gauss(ax - 17, 0, 16) * brow_band(y) : 0;
        d[0] = -sx * 3.0 * w, d[1] = 4.0 * w, d[2] = -1.0 * w;
        break;
    }
    case 3:   /* AU5 upper lid raiser */
        if (V[i].flags & (F_LID_UP | F_UPSIDE)) {
            const double s = V[i].flags & F_LID_UP ? 1 : V[i].flags & F_LID_RING ? 0.6 : 0.2;
            d[1] = -2.5 * s, d[2] = 0.6 * s;
        }
        break;
    }
}

/* AU10 ... AU27: lips, mouth and jaw. */
static void lower_face_disp(int u, int i, double *d)
{
    double x, y;
    anchor(i, &x, &y);
    const double ax = fabs(x), sx = x < 0 ? -1 : 1, ym = y_mouth_mid(), xc = lm[64][0];
    const int face = is_face(i), eyeball = V[i].flags & F_EYEBALL;
    const double lips = plateau(x / (xc + 8), (y - ym) / 16, 0.75, 1.3);   /* 0.8 at the corners */
    switch (u) {
    case 4:   /* AU10 upper lip raiser */
        if (face && !eyeball && !lower_side(i) && !(V[i].flags & F_TEETH_UP))
            d[1] = -4.0 * bump(x / 30) * bump((y - (lip_cut(x) - 6)) / 16), d[2] = 0.3 * d[1];
        break;
    case 5: case 6: { /* AU12L, AU12R lip corner puller (L: the subject's left, x > 0) */
        const double s = u == 5 ? 1 : -1;
        if (face && !eyeball && !(V[i].flags & (F_TEETH_UP | F_TEETH_LO)) && x * s > 0) {
            const double w = gauss(ax - corner_x(), y - corner_y(), 15), c = gauss(ax - 40, y - 14, 18);
            d[0] = s * 6.5 * w, d[1] = -5.5 * w - 2.0 * c, d[2] = 2.0 * w - 1.5 * c;
        }
        break;
    }
    case 7:   /* AU15 lip corner depressor */
        if (face && !eyeball && !(V[i].flags & (F_TEETH_UP | F_TEETH_LO))) {
            const double w = gauss(ax - corner_x(), y - corner_y(), 14);
            d[0] = sx * 1.0 * w, d[1] = 4.5 * w;
        }
        break;
    case 8:   /* AU16 lower lip depressor */
        if (face && !eyeball && lower_side(i) && !(V[i].flags & F_TEETH_LO)) {
            const double w = bump(x / 28) * bump((y - (lip_cut(x) + 4)) / 16);
            d[1] = 4.0 * w, d[2] = -1.5 * w;
        }
        break;
    case 9: { /* AU17 chin raiser */
        if (face && !eyeball && lower_side(i) && !(V[i].flags & F_TEETH_LO)) {
            const double w = ellipse_bump(x, y, 0, 92, 26, 18);
            const double l = bump(x / 26) * bump((y - (lip_cut(x) + 5)) / 10);
            d[1] = -3.5 * w - 2.0 * l, d[2] = -1.5 * w - 1.0 * l;
        }
        break;
    }
    case 10:  /* AU18 lip pucker */
        if (face && !eyeball && !(V[i].flags & (F_TEETH_UP | F_TEETH_LO)))
            d[0] = -0.35 * x * lips, d[2] = -6.0 * lips;
        break;
    case 11:  /* AU20 lip stretcher */
        if (face && !eyeball && !(V[i].flags & (F_TEETH_UP | F_TEETH_LO)))
            d[0] = 0.25 * x * lips, d[1] = 1.0 * lips, d[2] = 1.5 * lips;
        break;
    case 12: { /* AU25 lips part */
        const int up = V[i].flags & F_LIP_UP || ((V[i].flags & F_CAVITY) && !(V[i].flags & F_LOWER)
                                                  && V[i].jw == 0);
        const int lo = V[i].flags & F_LIP_LO || ((V[i].flags & F_CAVITY) && (V[i].flags & F_LOWER));
        if (up || lo) {
            d[1] = (lo ? 2.5 : -2.5) * (1 - (ax / (xc + 1)) * (ax / (xc + 1)));
        } else if ((V[i].flags & F_CHART) && !(V[i].flags & F_CORNER)) {
            const double dist = fabs(y - lip_cut(x));
            d[1] = (lower_side(i) ? 2.5 : -2.5) * bump(dist / 12) * bump(x / (xc + 6)) * 0.8;
        }
        break;
    }
    case 13:  /* AU26 jaw drop */
        jaw_rotation(i, 11.0, d);
        break;
    case 14:  /* AU27 mouth stretch */
        jaw_rotation(i, 21.0, d);
        if (face && !eyeball && !(V[i].flags & (F_TEETH_UP | F_TEETH_LO)))
            d[0] += -0.12 * x * lips;
        break;
    }
}

static void unit_disp(int u, int i, double *d)
{
    d[0] = d[1] = d[2] = 0;
    if (u <= 3)
        upper_face_disp(u, i, d);
    else if (u <= 14)
        lower_face_disp(u, i, d);
    else
        lid_close(i, u == 15 ? 1 : -1, d);   /* AU45L (x > 0), AU45R */
}

static double nose_relief(double x, double y)
{
    static const double nose_p[][2] = {
        { -24, 0 }, { -12.5, 2.5 }, { 0, 4.5 }, { 12.6, 9.5 }, { 21, 15.5 }, { 25.5, 19 },
        { 29, 18 }, { 33, 12 }, { 37, 6 }, { 39.5, 3 }, { 43, 0 },
    };
    return pwl(nose_p, 11, y) * bump(x / 16.0) + 7.0 * ellipse_bump(fabs(x), y, 14.0, 33.5, 7.5, 6.5);
}

/* 1 over the eye opening and the lids next to it, falling to 0 at the brow
 * and the cheek. */
static double eye_region(double x, double y)
{
    const double u = (fabs(x) - 32.0) / 24.0, w = (y + 11.0) / 16.0;
    return 1.0 - smooth(0.65, 1.15, sqrt(u * u + w * w));
}

static void shape_disp(int u, int i, double *d)
{
    double x, y;
    anchor(i, &x, &y);
    const double z = V[i].p[2], ym = y_mouth_mid();
    const int front = is_face(i) || V[i].p[2] < 0;
    d[0] = d[1] = d[2] = 0;
    switch (u) {
    case 0:   /* SU_face_width */
        d[0] = 0.04 * V[i].p[0];
        break;
    case 1:   /* SU_face_height: below the eyes 5 %, above 2 % */
        d[1] = y > -10 ? 0.05 * (fmin(y, 108) + 10) : 0.02 * (y + 10);
        break;
    case 2:   /* SU_jaw_width */
        if (front)
            d[0] = 0.08 * V[i].p[0] * smooth(30, 85, y) * (1 - smooth(110, 150, y));
        break;
    case 3:   /* SU_chin_height */
        if (front)
            d[1] = 4.0 * smooth(70, 95, y) * (1 - smooth(125, 170, y));
        break;
    case 4:   /* SU_nose_length */
        d[1] = 3.0 * smooth(-12, 25, y) * (1 - smooth(36, 46, y)) * bump(x / 22);
        break;
    case 5:   /* SU_nose_width */
        d[0] = 0.1 * x * plateau(x / 25, (y - 30) / 15, 0.5, 1.1);
        break;
    case 6:   /* SU_nose_depth */
        if (V[i].flags & F_CHART)
            d[2] = -0.16 * nose_relief(x, y);
        break;
    case 7:   /* SU_eye_spacing: the eye, its lids and its eyeball as one piece */
        d[0] = (x < 0 ? -2.0 : 2.0) * eye_region(x, y);
        break;
    case 8:   /* SU_eye_height */
        d[1] = 3.0 * eye_region(x, y);
        break;
    case 9:   /* SU_mouth_width */
        d[0] = 0.075 * x * plateau(x / 40, (y - ym) / 22, 0.75, 1.25);
        break;
    case 10:  /* SU_mouth_height */
        d[1] = 3.0 * ellipse_bump(x, y, 0, ym, 42, 24);
        break;
    case 11:  /* SU_brow_height */
        if (front)
            d[1] = -3.0 * bump((y + 30) / 16) * bump(x / 70);
        break;
    case 12:  /* SU_head_depth */
        d[2] = z > 0 ? 0.045 * z : 0;
        break;
    }
}

static const char *const au_names[17] = {
    "AU1", "AU2", "AU4", "AU5", "AU10", "AU12L", "AU12R", "AU15", "AU16", "AU17", "AU18",
    "AU20", "AU25", "AU26", "AU27", "AU45L", "AU45R",
};
static const char *const su_names[13] = {
    "SU_face_width", "SU_face_height", "SU_jaw_width", "SU_chin_height", "SU_nose_length",
    "SU_nose_width", "SU_nose_depth", "SU_eye_spacing", "SU_eye_height", "SU_mouth_width",
    "SU_mouth_height", "SU_brow_height", "SU_head_depth",
};

static int nonzero(const double *d)
{
    return fabs(d[0]) >= 5e-5 || fabs(d[1]) >= 5e-5 || fabs(d[2]) >= 5e-5;
}

static void print_unit(const char *name, int su, int u)
{
    static double d[MAXV][3];
    int n = 0;
    for (int i = 0; i < nv; i++) {
        if (su)
            shape_disp(u, i, d[i]);
        else
            unit_disp(u, i, d[i]);
        n += nonzero(d[i]);
    }
    /* AU45 below 0 opens the lids past the generic gap: a person's eye is up to
     * 1.24 of it (GRID), and the encoder moves the specific model's lids so
     * that 1 shuts them (encoder/live_eyes.c) */
    const char *lo = su ? "-3" : u >= 15 ? "-0.5" : "0";
    printf("unit %s %s %s %s %d\n", name, su ? "su" : "au", lo, su ? "3" : "1", n);
    for (int i = 0; i < nv; i++)
        if (nonzero(d[i]))
            printf("d %d %.4f %.4f %.4f\n", i, d[i][0], d[i][1], d[i][2]);
}

static void print_model(void)
{
    static const char *const mat[PARKE_MAT_COUNT] = { "skin", "lip", "eye", "teeth", "mouth", "hair" };
    printf("# parke generic head model, written by common/parke-model-gen.c: do not edit.\n"
           "# Millimetres; x to the subject's left, y down, z away from the camera; origin\n"
           "# mid-sagittal on the line through the ear canals (docs/model-format.md).\n");
    printf("parke-model 1\nname parke-head\nversion 2\n");
    printf("vertices %d\n", nv);
    const int chart = getenv("PARKE_GEN_CHART") != NULL;   /* debugging: the layout */
    for (int i = 0; i < nv; i++)
        printf("v %d %.4f %.4f %.4f\n", i, chart ? chart_u(i) : V[i].p[0], V[i].p[1],
               chart ? 0.0 : V[i].p[2]);
    printf("triangles %d\n", nt);
    for (int i = 0, k = 0; i < nt; i++)
        if (!chart || ((V[T[i].v[0]].flags & V[T[i].v[1]].flags & V[T[i].v[2]].flags) & F_CHART))
            printf("t %d %d %d %d %s\n", k++, T[i].v[0], T[i].v[1], T[i].v[2], mat[T[i].mat]);
    printf("landmarks 68\n");
    for (int i = 0; i < 68; i++)
        printf("l %d v %d\n", i, lmv[i]);
    /* The ring: crown, down the dome and the theta = +90 column (x > 0), the
     * centre of the neck cut, up the -90 column and the dome. */
    int nring = 2 + 2 * DOME_RINGS + 2 * (EAR_RIM / 2 + 1);
    for (int k = 0; k < NROWS; k++)
        nring += 2 * (row_y(k) < -40 || row_y(k) > 40);
    printf("ring %d\n", nring);
    printf("r %d\n", crown);
    for (int k = DOME_RINGS - 1; k >= 0; k--)
        printf("r %d\n", dome[k][12]);
    for (int k = 0; k < NROWS; k++)   /* down the left side; the ear hides -30..30 */
        if (row_y(k) < -40 || row_y(k) > 40)
            printf("r %d\n", col_left[k]);
        else if (row_y(k) == 0)
            for (int e = 0; e <= EAR_RIM / 2; e++)   /* rim from the top round the back */
                printf("r %d\n", ear_rim[1][e]);
    printf("r %d\n", neck_centre);
    for (int k = NROWS - 1; k >= 0; k--)
        if (row_y(k) < -40 || row_y(k) > 40)
            printf("r %d\n", col_right[k]);
        else if (row_y(k) == 0)
            for (int e = EAR_RIM / 2; e >= 0; e--)
                printf("r %d\n", ear_rim[0][e]);
    for (int k = 0; k < DOME_RINGS; k++)
        printf("r %d\n", dome[k][0]);
    printf("units %d\n", 17 + 13);
    for (int u = 0; u < 17; u++)
        print_unit(au_names[u], 0, u);
    for (int u = 0; u < 13; u++)
        print_unit(su_names[u], 1, u);
    printf("end\n");
}

/* Winding check: chart triangles must have (b - a) x (c - a) pointing into
 * the head (front-facing = positive area in the y-down image). */
static void check_winding(void)
{
    int bad = 0, front = 0;
    for (int i = 0; i < nt; i++) {
        const Tri *t = &T[i];
        if (t->mat == PARKE_MAT_EYE || t->mat == PARKE_MAT_TEETH || t->mat == PARKE_MAT_MOUTH
            || (V[t->v[0]].flags & F_EAR))
            continue;
        double n[3], c[3];
        cross3(V[t->v[0]].p, V[t->v[1]].p, V[t->v[2]].p, n);
        for (int k = 0; k < 3; k++)
            c[k] = (V[t->v[0]].p[k] + V[t->v[1]].p[k] + V[t->v[2]].p[k]) / 3;
        bad += n[0] * c[0] + n[2] * c[2] > 0;
        front += n[2] > 0;
    }
    fprintf(stderr, "parke-model-gen: %d vertices, %d triangles, %d facing the camera,"
            " %d wound against the axis\n", nv, nt, front, bad);
}

int main(int argc, char **argv)
{
    if (argc > 1) {
        const int help = !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h");
        fprintf(help ? stdout : stderr,
                "usage: parke-model-gen > common/models/parke-head.pmodel\n"
                "Writes parke's generic head model (docs/model-format.md) to stdout.\n"
                "With PARKE_GEN_CHART=1 in the environment it writes the flat layout of\n"
                "the face chart instead (x = 75 mm * theta, z = 0), to look at.\n");
        return help ? 0 : 2;
    }
    layout_landmarks();
    build_jaw();
    build_frame();
    build_eye(0);
    build_eye(1);
    build_brows();
    build_nose();
    build_mouth();
    fill_pass(9.5, 1);
    fill_pass(17.0, 0);
    triangulate_front();
    build_back();
    build_caps();
    place_chart();
    build_eyeballs();
    build_ear(0);
    build_ear(1);
    build_mouth_inside();
    check_winding();
    print_model();
    return 0;
}
