#include "ufm/ctl/hosm.h"

#include <math.h>

#include "ufm/ctl/numeric.h"

void ufm_hosm_gains(double L, ufm_hosm_gains_t *g)
{
    const double c = cbrt(L);
    g->phi1 = 2.0 * c;        /* 2 L^(1/3) */
    g->phi2 = 2.12 * c * c;   /* 2.12 L^(2/3) */
    g->phi3 = 1.1 * L;        /* 1.1 L */
}

void ufm_hosm_step(const ufm_hosm_gains_t *g, const ufm_hosm_limits_t *lim, ufm_hosm_t *x,
                   double tau, double f, double u)
{
    const double e = x->z0 - f; /* once, from the old state */
    const double c = ufm_sig_third(e);
    const double s23 = c * fabs(c);
    const double z0 = x->z0 + tau * (-g->phi1 * s23 + x->z1) + 0.5 * tau * tau * (x->z2 + u);
    const double z1 = x->z1 + tau * (-g->phi2 * c + x->z2 + u);
    const double z2 = x->z2 - tau * g->phi3 * ufm_sgn(e);
    const double two_pi = 6.283185307179586;
    x->z0 = ufm_clamp(z0, f - two_pi, f + two_pi);
    x->z1 = ufm_clamp_sym(z1, lim->z1_max);
    x->z2 = ufm_clamp_sym(z2, lim->z2_max);
}

void ufm_hosm_predict(const ufm_hosm_limits_t *lim, ufm_hosm_t *x, double tau, double u)
{
    const double a = x->z2 + u;
    x->z0 = x->z0 + tau * x->z1 + 0.5 * tau * tau * a;
    x->z1 = ufm_clamp_sym(x->z1 + tau * a, lim->z1_max);
}
