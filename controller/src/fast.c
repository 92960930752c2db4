/* The fast-subsystem law and its HOSM observer (eqs. 33, 50, 52, 54, corrected as in SPEC): the
 * flexible coordinates measured from the gauges against the quasi-steady deflection xi_bar the
 * slow torque implies. Two forms of the law: damping of that deviation (the composite control of
 * the singular perturbation approach, Siciliano and Book 1988), and the paper's eq. (54). */
#include <math.h>

#include "step.h"
#include "ufm/ctl/numeric.h"

/* What the fast observer tracks, less zeta1: the damping form observes the beam itself,
 * q / eps^2 = zeta1 + xi_bar, whose rate is the beam's (xi_bar follows the slow torque step by
 * step and would swamp it); the paper's form observes zeta1 (eq. 52). */
static double observed_base(const ufm_ctl_fast_params_t *f, const ufm_step_t *w, int i)
{
    return f->form == UFM_FAST_DAMPING ? w->xi_bar[i] : 0.0;
}

/* eq. (33): xi_bar = -K~^-1 [N_qq^-1 N_qth (C_r - tau_slow - F_th) + C_f - F_q]; eq. (34):
 * zeta1 = q / eps^2 - xi_bar (a held sample: the observer's prediction, newer than it). */
static void boundary_layer(const ufm_ctl_fast_params_t *f, const ufm_ctl_state_t *n, const ufm_ctl_input_t *in,
                           const double Nqq_inv[2][2], ufm_step_t *w)
{
    const ufm_slow_terms_t *st = w->st;
    const double eps2 = st->eps * st->eps;
    const double Kt[2] = {eps2 * st->K_q[0], eps2 * st->K_q[1]}; /* K~_q = eps^2 K_q */
    const double r[2] = {st->C_r[0] - w->tau_slow[0] - st->F_theta[0], st->C_r[1] - w->tau_slow[1] - st->F_theta[1]};
    double t1[2], t2[2];
    ufm_mul2(st->N_qth, r, t1);
    ufm_mul2(Nqq_inv, t1, t2);
    for (int i = 0; i < 2; ++i) {
        w->xi_bar[i] = -(t2[i] + st->C_f[i] - st->F_q[i]) / Kt[i];
        w->zeta1[i] = in->q[i] / eps2 - w->xi_bar[i];
        for (int j = 0; j < 2; ++j)
            w->NK[i][j] = st->N_qq[i][j] * Kt[j];
    }
    if (in->q_stale && n->primed)
        for (int i = 0; i < 2; ++i)
            w->zeta1[i] = n->fobs[i].z0 - observed_base(f, w, i);
}

/* The torque that realises the modal command v: both modes through N_qth^-1, or mode 1 alone
 * with the minimum-norm torque giving (N_qth tau_f)_1 = v_1. */
static ufm_ctl_status_t modal_torque(const ufm_ctl_params_t *p, const ufm_slow_terms_t *st, const double v[2],
                                     double tau_f[2])
{
    if (p->fast.n_modes == 2) {
        double Nqth_inv[2][2];
        if (ufm_inv2(st->N_qth, Nqth_inv, p->det_tol) != 0)
            return UFM_CTL_E_SINGULAR;
        ufm_mul2(Nqth_inv, v, tau_f);
        return UFM_CTL_OK;
    }
    const double r0 = st->N_qth[0][0], r1 = st->N_qth[0][1];
    const double nn = r0 * r0 + r1 * r1;
    const double m = fmax(fmax(fabs(st->N_qth[0][0]), fabs(st->N_qth[0][1])),
                          fmax(fabs(st->N_qth[1][0]), fabs(st->N_qth[1][1])));
    if (!(nn > p->det_tol * m * m))
        return UFM_CTL_E_SINGULAR;
    tau_f[0] = r0 * v[0] / nn;
    tau_f[1] = r1 * v[0] / nn;
    return UFM_CTL_OK;
}

/* The modal command v in fast time (zeta units), which N_qth tau_f realises.
 * Damping: v = -Kp zeta1 - Kd zeta2_hat. The boundary layer zeta1'' = -N_qq K~ zeta1 + v keeps the
 * beam's own stiffness and gains the damping Kd (zeta_add = Kd / 2 omega_eps per mode): no
 * torque is spent against the stiffness, and zeta2_hat needs no sign. s_f holds zeta2_hat.
 * Paper, eq. (54) corrected (SPEC): v = N_qq K~ zeta1 - C3 zeta2_hat - C4 sgn(s_f), which cancels
 * the stiffness and slides on s_f = zeta2_hat + C3 zeta1 (eq. 50, e_f = zeta1). */
static void modal_command(const ufm_ctl_fast_params_t *f, const ufm_ctl_state_t *n, ufm_step_t *w, double v[2])
{
    if (f->form == UFM_FAST_DAMPING) {
        for (int i = 0; i < 2; ++i) {
            w->sf[i] = n->fobs[i].z1;
            v[i] = -f->Kp[i] * w->zeta1[i] - f->Kd[i] * n->fobs[i].z1;
        }
        return;
    }
    double nkz[2];
    ufm_mul2(w->NK, w->zeta1, nkz);
    for (int i = 0; i < 2; ++i) {
        w->sf[i] = n->fobs[i].z1 + f->C3[i] * w->zeta1[i];
        v[i] = nkz[i] - f->C3[i] * n->fobs[i].z1 - f->C4[i] * ufm_sgn(w->sf[i]);
    }
}

ufm_ctl_status_t ufm_step_fast(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in,
                               ufm_step_t *w)
{
    for (int i = 0; i < 2; ++i) {
        w->tau_f[i] = w->zeta1[i] = w->xi_bar[i] = w->sf[i] = 0.0;
        w->NK[i][0] = w->NK[i][1] = 0.0;
    }
    if (!p->fast.enabled)
        return UFM_CTL_OK;
    double Nqq_inv[2][2];
    if (ufm_inv2(w->st->N_qq, Nqq_inv, p->det_tol) != 0)
        return UFM_CTL_E_SINGULAR;
    boundary_layer(&p->fast, n, in, Nqq_inv, w);
    if (!n->primed)
        for (int i = 0; i < 2; ++i) {
            n->fobs[i].z0 = w->zeta1[i] + observed_base(&p->fast, w, i);
            n->fobs[i].z1 = 0.0;
            n->fobs[i].z2 = 0.0;
        }
    double v[2];
    modal_command(&p->fast, n, w, v);
    const ufm_ctl_status_t st = modal_torque(p, w->st, v, w->tau_f);
    if (st != UFM_CTL_OK)
        return st;
    for (int i = 0; i < 2; ++i)
        w->tau_f[i] = ufm_clamp_sym(w->tau_f[i], p->fast.tau_max);
    return UFM_CTL_OK;
}

/* eq. (52) in fast time with the stiffness on zeta1 (SPEC): input -N_qq K~ zeta1 + N_qth tau_f,
 * tau_f the part of the applied torque beyond the slow law; a held gauge sample: predicted. */
void ufm_step_fast_observe(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in,
                           ufm_step_t *w)
{
    for (int k = 0; k < 3; ++k)
        w->zh[k][0] = w->zh[k][1] = 0.0;
    if (!p->fast.enabled)
        return;
    for (int i = 0; i < 2; ++i) {
        w->zh[0][i] = n->fobs[i].z0;
        w->zh[1][i] = n->fobs[i].z1;
        w->zh[2][i] = n->fobs[i].z2;
    }
    ufm_hosm_gains_t gf;
    ufm_hosm_gains(p->fast.L, &gf);
    const ufm_hosm_limits_t limf = {p->fast.zeta2_max, p->fast.zeta3_max};
    const double tf_app[2] = {w->tau[0] - w->tau_slow[0], w->tau[1] - w->tau_slow[1]};
    const double dtf = p->dt / w->st->eps;
    double nkz[2], nt[2];
    ufm_mul2(w->NK, w->zeta1, nkz);
    ufm_mul2(w->st->N_qth, tf_app, nt);
    for (int i = 0; i < 2; ++i) {
        if (in->q_stale && n->primed)
            ufm_hosm_predict(&limf, &n->fobs[i], dtf, -nkz[i] + nt[i]);
        else
            ufm_hosm_step(&gf, &limf, &n->fobs[i], dtf, w->zeta1[i] + observed_base(&p->fast, w, i), -nkz[i] + nt[i]);
    }
}
