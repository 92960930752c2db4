#include "ufm/ctl/sta.h"

#include <math.h>

#include "ufm/ctl/numeric.h"

double ufm_sta_K2(const ufm_ctl_sta_params_t *p, double K1)
{
    const double extra = p->K2_form == UFM_CTL_K2_PAPER ? 0.0 : p->mu + 4.0 * p->kappa * p->kappa;
    return 2.0 * p->kappa * K1 + extra;
}

double ufm_sta_u(const ufm_sta_t *x, double s)
{
    return -x->K1 * ufm_sig_half(s) + x->w; /* eq. (43) */
}

void ufm_sta_update(const ufm_ctl_sta_params_t *p, ufm_sta_t *x, double s, double dt,
                    int freeze_w, int freeze_K1_up)
{
    const double K2 = ufm_sta_K2(p, x->K1);
    double dw = -0.5 * K2 * ufm_sgn(s) * dt; /* eq. (43) */
    if ((freeze_w > 0 && dw > 0.0) || (freeze_w < 0 && dw < 0.0))
        dw = 0.0;
    /* eq. (44) */
    double dK1 = x->K1 > p->K_m ? p->k1 * sqrt(0.5 * p->gamma1) * ufm_sgn(fabs(s) - p->alpha_a)
                                : p->beta_a;
    dK1 *= dt;
    if (freeze_K1_up && dK1 > 0.0)
        dK1 = 0.0;
    x->w = ufm_clamp_sym(x->w + dw, p->w_max);
    x->K1 = ufm_clamp(x->K1 + dK1, p->K_m, p->K_max);
}
