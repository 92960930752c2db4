/* Derivation of the closed form (see reference.h for the result).
 *
 * r = |p - J|: r^2 = |d + R u|^2 = D^2 + R^2 + 2 R D cos(psi - beta) = (D + R)^2 - 4 R D sin^2 chi.
 * The elbow: cos th2 = (r^2 - l1^2 - l2^2) / (2 l1 l2), so
 *   sin^2(th2/2) = (1 - cos th2)/2 = ((l1 + l2)^2 - r^2) / (4 l1 l2) = a^2 + b^2 sin^2 chi.
 * SPEC check: D = 1.775, R = 0.2, l1 = 0.975, l2 = 1: D + R = l1 + l2, a = 0, b^2 = 71/195, and
 * beta = pi, psi = pi + 2t give chi = t.
 * Direction of p - J: gamma = beta + atan2(R sin phi, D + R cos phi), phi = psi - beta,
 *   gamma'  = R w (R + D cos phi) / r^2,
 *   gamma'' = R D w^2 sin phi (R^2 - D^2) / r^4           (w = rate).
 * Link-2 offset: delta = atan2(l2 sin th2, l1 + l2 cos th2), delta' = k(th2) th2',
 *   k = l2 (l2 + l1 cos th2) / rho,  dk/dth2 = l1 l2 (l2^2 - l1^2) sin th2 / rho^2,
 *   rho = l1^2 + l2^2 + 2 l1 l2 cos th2 (= r^2),  delta'' = k th2'' + dk/dth2 th2'^2.
 * th2 = 2 asin g: th2' = 2 g' / sqrt(1 - g^2), th2'' = 2 (g'' / sqrt(1 - g^2) + g g'^2 / (1 - g^2)^1.5).
 */
#include "ufm/reference.h"

#include <math.h>

static const double k_pi = 3.14159265358979323846;

static double beta_of(const ufm_ref_params_t *p)
{
    double beta = atan2(p->cy - p->y_joint1, p->cx);
    /* (-pi, pi]: a centre straight along -X gives pi whatever the sign of the zero. */
    if (beta <= -k_pi)
        beta += 2.0 * k_pi;
    return beta;
}

ufm_ref_status_t ufm_ref_check(const ufm_ref_params_t *p)
{
    const double v[] = {p->y_joint1, p->cx, p->cy, p->radius, p->rate, p->phase, p->l1, p->l2};
    for (unsigned i = 0; i < sizeof v / sizeof v[0]; ++i)
        if (!isfinite(v[i]))
            return UFM_REF_BAD_VALUE;
    if (!(p->radius > 0.0) || !(p->l1 > 0.0) || !(p->l2 > 0.0) ||
        !(p->elbow == 1.0 || p->elbow == -1.0))
        return UFM_REF_BAD_VALUE;
    const double D = hypot(p->cx, p->cy - p->y_joint1);
    if (!(D > p->radius))
        return UFM_REF_ENCLOSES;
    const double gap = p->l1 + p->l2 - (D + p->radius);
    if (gap < -UFM_REF_TOUCH_TOL)
        return UFM_REF_UNREACHABLE;
    if (gap > UFM_REF_TOUCH_TOL && gap < UFM_REF_NEAR_GAP)
        return UFM_REF_NEAR_TOUCH;
    if (!(fabs(D - p->radius) > fabs(p->l1 - p->l2)))
        return UFM_REF_INNER;
    return UFM_REF_OK;
}

void ufm_reference(const ufm_ref_params_t *p, double t, ufm_ref_t *ref)
{
    const double R = p->radius, w = p->rate, l1 = p->l1, l2 = p->l2;
    const double dx = p->cx, dy = p->cy - p->y_joint1;
    const double D = hypot(dx, dy);
    const double beta = beta_of(p);
    const double phi = p->phase + w * t - beta; /* psi - beta */
    const double chi = 0.5 * phi, dchi = 0.5 * w;
    const double sc = sin(chi), cc = cos(chi);
    const double b2 = R * D / (l1 * l2);
    const double gap = l1 + l2 - (D + R);
    const double a2 = gap * (l1 + l2 + D + R) / (4.0 * l1 * l2);

    /* g = sin(th2 / 2) and its two time derivatives */
    double g, dg, ddg;
    if (gap <= UFM_REF_TOUCH_TOL) {
        /* touching the boundary: the analytic continuation through the stretched points */
        const double b = sqrt(b2);
        g = p->elbow * b * sc;
        dg = p->elbow * b * dchi * cc;
        ddg = -p->elbow * b * dchi * dchi * sc;
    } else {
        const double G = a2 + b2 * sc * sc;
        const double dG = b2 * dchi * sin(phi);            /* d/dt sin^2 chi = sin(2 chi) chi' */
        const double ddG = b2 * 2.0 * dchi * dchi * cos(phi);
        const double sG = sqrt(G);
        g = p->elbow * sG;
        dg = p->elbow * dG / (2.0 * sG);
        ddg = p->elbow * (ddG / (2.0 * sG) - dG * dG / (4.0 * G * sG));
    }
    const double one_g2 = 1.0 - g * g;
    const double rt = sqrt(one_g2);
    const double th2 = 2.0 * asin(g);
    const double dth2 = 2.0 * dg / rt;
    const double ddth2 = 2.0 * (ddg / rt + g * dg * dg / (one_g2 * rt));

    /* gamma: direction of p - J */
    const double sp = sin(phi), cp = cos(phi);
    const double r2 = D * D + R * R + 2.0 * R * D * cp;
    const double gam = beta + atan2(R * sp, D + R * cp);
    const double dgam = R * w * (R + D * cp) / r2;
    const double ddgam = R * D * w * w * sp * (R * R - D * D) / (r2 * r2);

    /* delta: angle of the tip seen from joint 1, relative to link 1 */
    const double s2 = sin(th2), c2 = cos(th2);
    const double rho = l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * c2;
    const double del = atan2(l2 * s2, l1 + l2 * c2);
    const double k = l2 * (l2 + l1 * c2) / rho;
    const double dk = l1 * l2 * (l2 * l2 - l1 * l1) * s2 / (rho * rho);
    const double ddel = k * dth2;
    const double dddel = k * ddth2 + dk * dth2 * dth2;

    ref->theta[0] = gam - del;
    ref->theta[1] = th2;
    ref->dtheta[0] = dgam - ddel;
    ref->dtheta[1] = dth2;
    ref->ddtheta[0] = ddgam - dddel;
    ref->ddtheta[1] = ddth2;
}

void ufm_fk(double y_joint1, double l1, double l2, const double theta[2], double xy[2])
{
    const double a = theta[0], b = theta[0] + theta[1];
    xy[0] = l1 * cos(a) + l2 * cos(b);
    xy[1] = y_joint1 + l1 * sin(a) + l2 * sin(b);
}

void ufm_ref_start(const ufm_ref_params_t *p, const double offset[2], double theta0[2])
{
    ufm_ref_t r0;
    ufm_reference(p, 0.0, &r0);
    theta0[0] = r0.theta[0] + offset[0];
    theta0[1] = r0.theta[1] + offset[1];
}
