/* Rotation and projection of the fitting, with derivatives (common/pose.h). */
#include <math.h>

#include "fit_internal.h"
#include "parke/common.h"

static void mul3(const double a[9], const double b[9], double c[9])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

void parke_fit_rotation(double yaw, double pitch, double roll, double r[9], double dr[27])
{
    double cy = cos(yaw), sy = sin(yaw), cp = cos(pitch), sp = sin(pitch);
    double cr = cos(roll), sr = sin(roll);
    double ry[9] = {cy, 0, sy, 0, 1, 0, -sy, 0, cy};
    double rx[9] = {1, 0, 0, 0, cp, -sp, 0, sp, cp};
    double rz[9] = {cr, -sr, 0, sr, cr, 0, 0, 0, 1};
    double t[9];
    mul3(rx, ry, t);
    mul3(rz, t, r);
    if (!dr)
        return;
    double dy[9] = {-sy, 0, cy, 0, 0, 0, -cy, 0, -sy};
    double dx[9] = {0, 0, 0, 0, -sp, -cp, 0, cp, -sp};
    double dz[9] = {-sr, -cr, 0, cr, -sr, 0, 0, 0, 0};
    double u[9];
    mul3(rx, dy, u);
    mul3(rz, u, dr);
    mul3(dx, ry, u);
    mul3(rz, u, dr + 9);
    mul3(dz, t, dr + 18);
}

void parke_fit_euler(const double r[9], double *yaw, double *pitch, double *roll)
{
    /* third row is (-cos p sin y, sin p, cos p cos y); R01 = -sin r cos p,
     * R11 = cos r cos p */
    double s = r[7] > 1 ? 1 : r[7] < -1 ? -1 : r[7];
    *pitch = asin(s);
    *yaw = atan2(-r[6], r[8]);
    *roll = atan2(-r[1], r[4]);
}

int parke_fit_project(const ParkePosef *pose, double focal, const double p[3], double uv[2],
                      double jac[12], double dp[6])
{
    double r[9], dr[27], c[3], du[6];
    double s = pose->scale;
    parke_fit_rotation(pose->yaw, pose->pitch, pose->roll, r, jac ? dr : NULL);
    for (int i = 0; i < 3; i++)
        c[i] = r[3 * i] * p[0] + r[3 * i + 1] * p[1] + r[3 * i + 2] * p[2];
    if (focal > 0) {
        double d = focal / s + c[2];
        if (!(d > 1e-9 * focal / s))
            return PARKE_ERR(EDOM);
        uv[0] = pose->tx + focal * c[0] / d;
        uv[1] = pose->ty + focal * c[1] / d;
        double du0[6] = {focal / d, 0, -focal * c[0] / (d * d),
                         0, focal / d, -focal * c[1] / (d * d)};
        for (int i = 0; i < 6; i++)
            du[i] = du0[i];
        if (jac) {
            jac[10] = focal * focal * c[0] / (s * d * d);
            jac[11] = focal * focal * c[1] / (s * d * d);
        }
    } else {
        uv[0] = pose->tx + s * c[0];
        uv[1] = pose->ty + s * c[1];
        double du0[6] = {s, 0, 0, 0, s, 0};
        for (int i = 0; i < 6; i++)
            du[i] = du0[i];
        if (jac) {
            jac[10] = s * c[0];
            jac[11] = s * c[1];
        }
    }
    if (jac) {
        for (int a = 0; a < 3; a++) {
            const double *m = dr + 9 * a;
            double dc[3];
            for (int i = 0; i < 3; i++)
                dc[i] = m[3 * i] * p[0] + m[3 * i + 1] * p[1] + m[3 * i + 2] * p[2];
            jac[2 * a] = du[0] * dc[0] + du[1] * dc[1] + du[2] * dc[2];
            jac[2 * a + 1] = du[3] * dc[0] + du[4] * dc[1] + du[5] * dc[2];
        }
        jac[6] = 1, jac[7] = 0, jac[8] = 0, jac[9] = 1;
    }
    for (int row = 0; dp && row < 2; row++)
        for (int j = 0; j < 3; j++)
            dp[3 * row + j] = du[3 * row] * r[j] + du[3 * row + 1] * r[3 + j] +
                              du[3 * row + 2] * r[6 + j];
    return 0;
}
