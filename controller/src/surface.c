#include "ufm/ctl/surface.h"

#include <math.h>

#include "ufm/ctl/numeric.h"

void ufm_fts_consts(double sigma, ufm_fts_consts_t *c)
{
    const double ls = log(sigma);
    const double Gamma2 = 1.0 - sigma;
    const double den = Gamma2 - sigma * ls;
    c->sigma = sigma;
    c->ln_sigma = ls;
    c->Gamma2 = Gamma2;
    c->Gamma1 = Gamma2 + 1.0;
    c->K_a = (-1.0 - ls) / den;                    /* eq. (39) */
    c->K_b = exp(-2.0 * sigma * ls) / den;         /* eq. (39): sigma^(-2 sigma) / den */
}

void ufm_fts_terms(const ufm_fts_consts_t *c, double Gamma3, double e, double *f, double *h,
                   double *sig_g3, double *abs_g3m1)
{
    const double ax = fabs(e);
    const int nz = ax > 0.0;
    const double lg = log(nz ? ax : 1.0);
    const double p2 = nz ? exp(c->Gamma2 * lg) : 0.0;          /* |e|^Gamma2 */
    const double sx = exp(ax * c->ln_sigma);                    /* sigma^|e| */
    const double pg = nz ? exp((Gamma3 - 1.0) * lg) : 0.0;     /* |e|^(Gamma3 - 1) */
    const double sg = ufm_sgn(e);

    /* eq. (38): |e|^Gamma1 = |e| |e|^Gamma2 because Gamma1 = Gamma2 + 1 */
    const double f_in = sg * (c->K_a * ax * p2 + c->K_b * sx * ax);
    const double f_out = sg * p2;
    /* eq. (40): Gamma1 |e|^(Gamma1 - 1) = Gamma1 |e|^Gamma2; outer Gamma2 |e|^(Gamma2 - 1) with
     * |e| >= sigma > 0, so the division cannot blow up (the guard only matters when inner). */
    const double h_in = c->K_a * c->Gamma1 * p2 + c->K_b * (ax * c->ln_sigma + 1.0) * sx;
    const double h_out = c->Gamma2 * p2 / (nz ? ax : 1.0);
    const int inner = ax < c->sigma;
    *f = inner ? f_in : f_out;
    *h = inner ? h_in : h_out;
    *sig_g3 = sg * ax * pg;
    *abs_g3m1 = pg;
}

double ufm_fts_f(const ufm_fts_consts_t *c, double x)
{
    double f, h, a, b;
    ufm_fts_terms(c, 2.0, x, &f, &h, &a, &b);
    return f;
}

double ufm_fts_h(const ufm_fts_consts_t *c, double x)
{
    double f, h, a, b;
    ufm_fts_terms(c, 2.0, x, &f, &h, &a, &b);
    return h;
}
