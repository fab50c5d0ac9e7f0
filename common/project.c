/*
 * Deform, rotate and project (docs/renderer.md §3).  The fixed-point path is
 * normative; the float path mirrors it for the encoder.
 */
#include "project.h"

#include <math.h>

#include "fixed.h"
#include "parke/common.h"
#include "trig.h"

#define PARKE_PI 3.14159265358979323846

int parke_model_num_aus(const ParkeModel *m)
{
    uint32_t n = 0;
    while (n < m->nunits && m->units[n].kind == PARKE_UNIT_AU)
        n++;
    return (int)n;
}

/* rshift_round(a*b + c*d, 30) for Q30 factors */
static int32_t mul2_q30(int64_t a, int64_t b, int64_t c, int64_t d)
{
    return (int32_t)parke_rshift_round(a * b + c * d, 30);
}

void parke_rotation_q30(const ParkePose *pose, int32_t r[9])
{
    int32_t sy, cy, sp, cp, sr, cr;
    parke_sincos_q30(pose->yaw, &sy, &cy);
    parke_sincos_q30(pose->pitch, &sp, &cp);
    parke_sincos_q30(pose->roll, &sr, &cr);
    /* M = Rx(pitch) Ry(yaw), each product rounded to Q30 */
    int32_t m[9] = {
        cy, 0, sy,
        mul2_q30(sp, sy, 0, 0), cp, mul2_q30(-(int64_t)sp, cy, 0, 0),
        mul2_q30(-(int64_t)cp, sy, 0, 0), sp, mul2_q30(cp, cy, 0, 0),
    };
    /* R = Rz(roll) M: rows 0 and 1 mix with one rounding per entry */
    for (int j = 0; j < 3; j++) {
        r[j] = mul2_q30(cr, m[j], -(int64_t)sr, m[3 + j]);
        r[3 + j] = mul2_q30(sr, m[j], cr, m[3 + j]);
        r[6 + j] = m[6 + j];
    }
}

static int32_t clamp_coord(int64_t v)
{
    return (int32_t)(v < -PARKE_COORD_LIMIT ? -PARKE_COORD_LIMIT
                     : v > PARKE_COORD_LIMIT ? PARKE_COORD_LIMIT : v);
}

void parke_deform(const ParkeModel *m, const int32_t *au_q12, int nau, ParkeVec3i *out)
{
    int na = parke_model_num_aus(m);
    for (uint32_t i = 0; i < m->nverts; i++) {
        out[i].x = clamp_coord(m->verts[i].x);
        out[i].y = clamp_coord(m->verts[i].y);
        out[i].z = clamp_coord(m->verts[i].z);
    }
    if (!au_q12)
        return;
    for (int u = 0; u < na && u < nau; u++) {
        const ParkeUnit *unit = &m->units[u];
        int64_t a = parke_clamp(au_q12[u], unit->min, unit->max);
        if (!a)
            continue;
        for (uint32_t k = 0; k < unit->count; k++) {
            const ParkeDisplacement *d = &unit->d[k];
            if (d->vertex >= m->nverts)
                continue;
            /* per term: rshift_round(a * d, 12), added, then clamped */
            ParkeVec3i *o = &out[d->vertex];
            o->x = clamp_coord(o->x + parke_rshift_round(a * d->dx, PARKE_UNIT_FRAC));
            o->y = clamp_coord(o->y + parke_rshift_round(a * d->dy, PARKE_UNIT_FRAC));
            o->z = clamp_coord(o->z + parke_rshift_round(a * d->dz, PARKE_UNIT_FRAC));
        }
    }
}

static int32_t clamp_screen(int64_t v)
{
    return (int32_t)(v < -PARKE_SCREEN_LIMIT ? -PARKE_SCREEN_LIMIT
                     : v > PARKE_SCREEN_LIMIT ? PARKE_SCREEN_LIMIT : v);
}

int parke_project(const ParkeVec3i *p, int n, const ParkePose *pose, int32_t focal,
                  ParkeScreenVertex *out)
{
    if (pose->scale <= 0 || focal < 0)
        return PARKE_ERR(EINVAL);
    int32_t r[9];
    parke_rotation_q30(pose, r);
    /* d0 = focal / scale in Q16 mm, clamped to [1, 2^30] */
    int64_t d0 = focal ? parke_round_div((int64_t)focal << 16, pose->scale) : 0;
    d0 = d0 < 1 ? 1 : d0 > (1 << 30) ? (1 << 30) : d0;
    int64_t dmin = d0 >> 3 > 1 ? d0 >> 3 : 1;
    for (int i = 0; i < n; i++) {
        int64_t x = clamp_coord(p[i].x), y = clamp_coord(p[i].y), z = clamp_coord(p[i].z);
        int64_t px = parke_rshift_round(r[0] * x + r[1] * y + r[2] * z, 30);
        int64_t py = parke_rshift_round(r[3] * x + r[4] * y + r[5] * z, 30);
        int64_t pz = parke_rshift_round(r[6] * x + r[7] * y + r[8] * z, 30);
        if (!focal) {
            out[i].x = clamp_screen(parke_rshift_round((int64_t)pose->tx * 65536 + pose->scale * px, 28));
            out[i].y = clamp_screen(parke_rshift_round((int64_t)pose->ty * 65536 + pose->scale * py, 28));
        } else {
            int64_t den = d0 + pz;
            den = den < dmin ? dmin : den;
            out[i].x = clamp_screen(parke_round_div(pose->tx * den + (int64_t)focal * px, den << 12));
            out[i].y = clamp_screen(parke_round_div(pose->ty * den + (int64_t)focal * py, den << 12));
        }
        out[i].z = (int32_t)pz;
    }
    return 0;
}

static void rotation_ref(const ParkePosef *pose, double r[9])
{
    double sy = sin(pose->yaw), cy = cos(pose->yaw), sp = sin(pose->pitch), cp = cos(pose->pitch);
    double sr = sin(pose->roll), cr = cos(pose->roll);
    double m[9] = { cy, 0, sy, sp * sy, cp, -sp * cy, -cp * sy, sp, cp * cy };
    for (int j = 0; j < 3; j++) {
        r[j] = cr * m[j] - sr * m[3 + j];
        r[3 + j] = sr * m[j] + cr * m[3 + j];
        r[6 + j] = m[6 + j];
    }
}

static void project_one_ref(const double r[9], const double p[3], const ParkePosef *pose,
                            double focal, double out[3])
{
    double px = r[0] * p[0] + r[1] * p[1] + r[2] * p[2];
    double py = r[3] * p[0] + r[4] * p[1] + r[5] * p[2];
    double pz = r[6] * p[0] + r[7] * p[1] + r[8] * p[2];
    double k = pose->scale;
    if (focal > 0) {
        double d0 = focal / pose->scale;
        k = focal / (d0 + pz);
    }
    out[0] = pose->tx + k * px;
    out[1] = pose->ty + k * py;
    out[2] = pz;
}

void parke_project_point_ref(const double p[3], const ParkePosef *pose, double focal,
                             double out[3])
{
    double r[9];
    rotation_ref(pose, r);
    project_one_ref(r, p, pose, focal, out);
}

void parke_project_ref(const ParkeModel *m, const double *au, int nau,
                       const ParkePosef *pose, double focal, double *out)
{
    const double q = 1.0 / 65536;
    int na = parke_model_num_aus(m);
    double r[9];
    rotation_ref(pose, r);
    for (uint32_t i = 0; i < m->nverts; i++) {
        out[3 * i] = m->verts[i].x * q;
        out[3 * i + 1] = m->verts[i].y * q;
        out[3 * i + 2] = m->verts[i].z * q;
    }
    for (int u = 0; au && u < na && u < nau; u++) {
        const ParkeUnit *unit = &m->units[u];
        double a = au[u], lo = unit->min / 4096.0, hi = unit->max / 4096.0;
        a = a < lo ? lo : a > hi ? hi : a;
        for (uint32_t k = 0; k < unit->count; k++) {
            const ParkeDisplacement *d = &unit->d[k];
            if (d->vertex >= m->nverts)
                continue;
            out[3 * d->vertex] += a * d->dx * q;
            out[3 * d->vertex + 1] += a * d->dy * q;
            out[3 * d->vertex + 2] += a * d->dz * q;
        }
    }
    for (uint32_t i = 0; i < m->nverts; i++) {
        double p[3] = { out[3 * i], out[3 * i + 1], out[3 * i + 2] };
        project_one_ref(r, p, pose, focal, &out[3 * i]);
    }
}

static int32_t quant(double v, double unit)
{
    double q = floor(v * unit + 0.5);
    return (int32_t)(q < -2147483647.0 ? -2147483647.0 : q > 2147483647.0 ? 2147483647.0 : q);
}

void parke_pose_quantise(const ParkePosef *in, ParkePose *out)
{
    const double turn = 65536.0 / (2 * PARKE_PI);
    out->yaw = quant(in->yaw, turn);
    out->pitch = quant(in->pitch, turn);
    out->roll = quant(in->roll, turn);
    out->tx = quant(in->tx, 65536.0);
    out->ty = quant(in->ty, 65536.0);
    out->scale = quant(in->scale, 65536.0);
}

void parke_pose_dequantise(const ParkePose *in, ParkePosef *out)
{
    const double turn = 2 * PARKE_PI / 65536.0;
    out->yaw = in->yaw * turn;
    out->pitch = in->pitch * turn;
    out->roll = in->roll * turn;
    out->tx = in->tx / 65536.0;
    out->ty = in->ty / 65536.0;
    out->scale = in->scale / 65536.0;
}
