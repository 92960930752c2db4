/* Morison loads and buoyancy per unit (SPEC sections 2-4, errata of section 3), as generalized
 * forces by virtual work: a force f n per metre at a unit midpoint gives dx f J_n, with J_n the
 * Jacobian of the normal velocity (eqs. 21-30, numerically per unit). */
#include "ufm/amm.h"

#include <math.h>
#include <string.h>

/* Per-link accumulators, kept local so the compiler can hold them in registers. */
typedef struct {
    double Jn_f[UFM_NDOF];   /* sum dx f_d J_n (drag) */
    double Jn_b[UFM_NDOF];   /* sum dx b_n J_n (velocity-product part of the normal acceleration) */
    double Jy[UFM_NDOF];     /* sum dx J_y (buoyancy direction) */
    double JJ[UFM_NDOF][UFM_NDOF];  /* sum dx J_n J_n^T (added mass) */
} link_acc_t;

static inline void add_unit(double drag_coef, double dx, ufm_gen_unit_t un,
                            link_acc_t *restrict acc)
{
    /* drag per length, eq. (27) without the spurious 1/2, on the deformed normal; the factor
     * sqrt(1 + w'^2) turns the length along x into arc length */
    const double f_d = dx * drag_coef * un.vn * fabs(un.vn) * un.s;
    const double b = dx * un.bn;
    for (int i = 0; i < UFM_NDOF; ++i) {
        const double dj = dx * un.Jn[i];
        acc->Jn_f[i] += f_d * un.Jn[i];
        acc->Jn_b[i] += b * un.Jn[i];
        acc->Jy[i] += dx * un.Jy[i];
        for (int j = i; j < UFM_NDOF; ++j) acc->JJ[i][j] += dj * un.Jn[j];
    }
}

ufm_model_status_t ufm_hydro_eval(const ufm_amm_model_t *md, const double x[UFM_NDOF],
                                  const double v[UFM_NDOF], const ufm_carrier_t *c,
                                  ufm_hydro_t *hy)
{
    if (!md || !x || !v || !c || !hy) return UFM_MODEL_EINVAL;
    memset(hy, 0, sizeof *hy);
    if (!md->p.water) return UFM_MODEL_OK;
    const ufm_arm_params_t *p = &md->p;
    const int n = p->n_units;   /* validated at init: 1..UFM_MAX_UNITS */
    const double drag_coef = -0.5 * p->rho_f * p->C_D * p->D;
    /* added mass per length -rho_f C_M A_d vdot_n with vdot_n = J_n qdd + b_n (eqs. 28, 30): the
     * J_n part goes into the mass matrix, so there is no algebraic loop */
    const double ma = p->rho_f * p->C_M * p->A_d;
    /* buoyancy per length of the displaced volume, upward (eq. 31 with rho_m G = rho_f g A_d);
     * the tip mass is not wetted */
    const double f_b = p->rho_f * p->g * p->A_d;
    double pre1[UFM_GEN_UNIT1_NPRE], pre2[UFM_GEN_UNIT2_NPRE];
    ufm_gen_unit1_pre(&md->k, x, v, c, pre1);   /* position-independent part, once */
    ufm_gen_unit2_pre(&md->k, x, v, c, pre2);
    link_acc_t acc[2];
    memset(acc, 0, sizeof acc);
    /* unit kinematics in one loop each (inlined inside the generated file), then the sums */
    ufm_gen_unit_t un1[UFM_MAX_UNITS], un2[UFM_MAX_UNITS];
    ufm_gen_unit1_all(pre1, n, md->xu[0], un1);
    ufm_gen_unit2_all(pre2, n, md->xu[1], (const double (*)[2])md->phi_u,
                      (const double (*)[2])md->dphi_u, un2);
    for (int k = 0; k < n; ++k) {
        add_unit(drag_coef, md->dx[0], un1[k], &acc[0]);
        add_unit(drag_coef, md->dx[1], un2[k], &acc[1]);
    }
    for (int l = 0; l < 2; ++l)
        for (int i = 0; i < UFM_NDOF; ++i) {
            hy->Q_drag[l][i] = acc[l].Jn_f[i];
            hy->Q_am[l][i] = -ma * acc[l].Jn_b[i];
            hy->Q_buoy[l][i] = f_b * acc[l].Jy[i];
            for (int j = i; j < UFM_NDOF; ++j) {   /* symmetric by construction */
                hy->M_added[i][j] += ma * acc[l].JJ[i][j];
                if (j > i) hy->M_added[j][i] = hy->M_added[i][j];
            }
        }
    for (int i = 0; i < UFM_NDOF; ++i)
        hy->Q[i] = hy->Q_drag[0][i] + hy->Q_drag[1][i] + hy->Q_buoy[0][i] + hy->Q_buoy[1][i]
                   + hy->Q_am[0][i] + hy->Q_am[1][i];
    return UFM_MODEL_OK;
}
