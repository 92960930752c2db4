/* The fast-subsystem law and its observer (eqs. 33, 50, 52, 54, corrected as in SPEC): the
 * flexible coordinates measured from the gauges against the quasi-steady deflection xi_bar the
 * slow torque implies. Two forms ([fast] form):
 *   damping - the composite control of the singular perturbation approach (Siciliano and Book
 *     1988): damping of the boundary layer's first mode (fast_mode.c), observed by a linear
 *     observer of its exact discretisation; its state is fobs[0] = (eta, eta', d);
 *   paper - eq. (54) with the HOSM observer of eq. (52) per modal coordinate (fobs[i] = zeta1,
 *     zeta2, zeta3 of mode i), which cancels the beam's stiffness. */
#include <math.h>

#include "step.h"
#include "ufm/ctl/numeric.h"

/* eq. (33): xi_bar = -K~^-1 [N_qq^-1 N_qth (C_r - tau_slow - F_th) + C_f - F_q]; eq. (34):
 * zeta1 = q / eps^2 - xi_bar (the paper's form with a held sample: its observer's prediction,
 * newer than the sample). */
static void boundary_layer(const ufm_ctl_params_t *p, const ufm_ctl_state_t *n, const ufm_ctl_input_t *in,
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
    if (p->fast.form == UFM_FAST_PAPER && in->q_stale && n->primed)
        for (int i = 0; i < 2; ++i)
            w->zeta1[i] = n->fobs[i].z0;
}

/* The minimum-norm torque tau with row . tau = v; UFM_CTL_E_SINGULAR if row vanishes against
 * the scale @p m of the matrix it came from. */
static ufm_ctl_status_t min_norm(const ufm_ctl_params_t *p, const double row[2], double m, double v, double tau[2])
{
    const double nn = row[0] * row[0] + row[1] * row[1];
    if (!(nn > p->det_tol * m * m))
        return UFM_CTL_E_SINGULAR;
    tau[0] = row[0] * v / nn;
    tau[1] = row[1] * v / nn;
    return UFM_CTL_OK;
}

static double max_abs(const double a[2][2])
{
    return fmax(fmax(fabs(a[0][0]), fabs(a[0][1])), fmax(fabs(a[1][0]), fabs(a[1][1])));
}

/* The mode's forcing under the command of age @p age: older than any step, this step's
 * quasi-steady one (the fast law's torque then was zero). */
static double f_of_age(const ufm_ctl_state_t *n, int age, double f_none)
{
    const int k = ufm_hist_slot(n, age);
    return k >= 0 ? n->f_hist[k] : f_none;
}

/* The filter-form correction x += K (y - eta) by the gauges' q (y = l . q / eps^2). */
static void mode_correct(const ufm_fast_mode_t *m, double eps2, const double q[2], double x[3])
{
    const double innov = (m->l[0] * q[0] + m->l[1] * q[1]) / eps2 - x[0];
    for (int k = 0; k < 3; ++k)
        x[k] += m->K[k] * innov;
}

/* Damping: the mode's observer keeps its estimate at the newest sample's time, as the slow
 * observer does (observer.c): with each fresh encoder sample it runs over the same periods under
 * the forcing of the same commands, corrected by the gauges of the sample before at the first;
 * then, corrected by this sample's gauges, it is predicted over the periods before the torque
 * acts (the step's horizon), v = -Kd eta'_mean - Kp (eta - eta_bar), and tau_f the minimum-norm
 * torque with row . tau_f = v. eta'_mean is the free motion's mean rate over the period the
 * torque is held: the rate at its start lags by half a period, 22 degrees at 125 Hz and 1 kHz
 * (docs/fast-subsystem.md). */
__attribute__((noinline)) /* GCC 12 with ASan inlined it into a false -Wstringop-overflow */
static ufm_ctl_status_t damping_torque(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in,
                                       ufm_step_t *w)
{
    const ufm_slow_terms_t *st = w->st;
    ufm_fast_mode_t *m = &w->fm;
    if (ufm_fast_mode(w->NK, st->N_qth, p->dt / st->eps, p->fast.obs_pole, m) != 0)
        return UFM_CTL_E_SINGULAR;
    const double eps2 = st->eps * st->eps;
    w->eta_bar = m->l[0] * w->xi_bar[0] + m->l[1] * w->xi_bar[1];
    const double f_none = m->lambda * w->eta_bar;
    double x[3] = {n->fobs[0].z0, n->fobs[0].z1, n->fobs[0].z2};
    if (!n->primed) {
        x[0] = (m->l[0] * in->q[0] + m->l[1] * in->q[1]) / eps2;
        x[1] = x[2] = 0.0;
    }
    for (int r = w->gap - 1; r >= 0; --r) {
        if (r == w->gap - 1 && n->q_s_fresh)
            mode_correct(m, eps2, n->q_s, x);
        ufm_fast_mode_predict(m, x, f_of_age(n, ufm_age_before_sample(n, w, r), f_none));
    }
    if (!n->primed || w->gap > 0) {
        n->q_s[0] = in->q[0];
        n->q_s[1] = in->q[1];
        n->q_s_fresh = !in->q_stale;
    }
    n->fobs[0] = (ufm_hosm_t){x[0], ufm_clamp_sym(x[1], p->fast.zeta2_max), ufm_clamp_sym(x[2], p->fast.zeta3_max)};
    double xp[3] = {n->fobs[0].z0, n->fobs[0].z1, n->fobs[0].z2};
    if (n->q_s_fresh)
        mode_correct(m, eps2, n->q_s, xp);
    for (int k = 0; k < 3; ++k)
        w->zh[k][0] = xp[k]; /* the estimate at the sample's time */
    for (int r = 0; r < w->horizon; ++r)
        ufm_fast_mode_predict(m, xp, f_of_age(n, w->horizon - 1 - r, f_none));
    double x1[3] = {xp[0], xp[1], xp[2]};
    ufm_fast_mode_predict(m, x1, f_none);
    w->sf[0] = (x1[0] - xp[0]) / (p->dt / st->eps); /* eta'_mean */
    if (n->unsteady > 0)
        return UFM_CTL_OK; /* tau_f = 0; the observer runs on */
    const double v = -p->fast.Kd[0] * w->sf[0] - p->fast.Kp[0] * (xp[0] - w->eta_bar);
    return min_norm(p, m->row, max_abs(st->N_qth), v, w->tau_f);
}

/* Paper, eq. (54) corrected (SPEC): v = N_qq K~ zeta1 - C3 zeta2_hat - C4 sgn(s_f), sliding on
 * s_f = zeta2_hat + C3 zeta1 (eq. 50, e_f = zeta1); the torque through N_qth^-1 for both modes,
 * or the minimum-norm one giving (N_qth tau_f)_1 = v_1 for mode 1 alone. */
static ufm_ctl_status_t paper_torque(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, ufm_step_t *w)
{
    const ufm_ctl_fast_params_t *f = &p->fast;
    if (!n->primed)
        for (int i = 0; i < 2; ++i) {
            n->fobs[i].z0 = w->zeta1[i];
            n->fobs[i].z1 = 0.0;
            n->fobs[i].z2 = 0.0;
        }
    double nkz[2], v[2];
    ufm_mul2(w->NK, w->zeta1, nkz);
    for (int i = 0; i < 2; ++i) {
        w->sf[i] = n->fobs[i].z1 + f->C3[i] * w->zeta1[i];
        v[i] = nkz[i] - f->C3[i] * n->fobs[i].z1 - f->C4[i] * ufm_sgn(w->sf[i]);
    }
    if (f->n_modes == 2) {
        double Nqth_inv[2][2];
        if (ufm_inv2(w->st->N_qth, Nqth_inv, p->det_tol) != 0)
            return UFM_CTL_E_SINGULAR;
        ufm_mul2(Nqth_inv, v, w->tau_f);
        return UFM_CTL_OK;
    }
    return min_norm(p, w->st->N_qth[0], max_abs(w->st->N_qth), v[0], w->tau_f);
}

ufm_ctl_status_t ufm_step_fast(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in,
                               ufm_step_t *w)
{
    for (int i = 0; i < 2; ++i) {
        w->tau_f[i] = w->zeta1[i] = w->xi_bar[i] = w->sf[i] = 0.0;
        w->NK[i][0] = w->NK[i][1] = 0.0;
        w->zh[0][i] = w->zh[1][i] = w->zh[2][i] = 0.0;
    }
    w->eta_bar = 0.0;
    if (!ufm_ctl_fast_on(p))
        return UFM_CTL_OK;
    double Nqq_inv[2][2];
    if (ufm_inv2(w->st->N_qq, Nqq_inv, p->det_tol) != 0)
        return UFM_CTL_E_SINGULAR;
    boundary_layer(p, n, in, Nqq_inv, w);
    const ufm_ctl_status_t st = p->fast.form == UFM_FAST_DAMPING ? damping_torque(p, n, in, w) : paper_torque(p, n, w);
    if (st != UFM_CTL_OK)
        return st;
    for (int i = 0; i < 2; ++i)
        w->tau_f[i] = ufm_clamp_sym(w->tau_f[i], p->fast.tau_max);
    return UFM_CTL_OK;
}

/* eq. (52) in fast time with the stiffness on zeta1 (SPEC): input -N_qq K~ zeta1 + N_qth tau_f,
 * tau_f the part of the applied torque beyond the slow law; a held gauge sample: predicted. The
 * damping form's observer ran in damping_torque; the forcing of this step's torque,
 * lambda eta_bar + row . tau_f, joins its history. */
void ufm_step_fast_observe(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in,
                           ufm_step_t *w)
{
    w->f_mode = 0.0;
    if (!ufm_ctl_fast_on(p))
        return;
    const double tf_app[2] = {w->tau[0] - w->tau_slow[0], w->tau[1] - w->tau_slow[1]};
    if (p->fast.form == UFM_FAST_DAMPING) {
        w->f_mode = w->fm.lambda * w->eta_bar + w->fm.row[0] * tf_app[0] + w->fm.row[1] * tf_app[1];
        return;
    }
    for (int i = 0; i < 2; ++i) {
        w->zh[0][i] = n->fobs[i].z0;
        w->zh[1][i] = n->fobs[i].z1;
        w->zh[2][i] = n->fobs[i].z2;
    }
    ufm_hosm_gains_t gf;
    ufm_hosm_gains(p->fast.L, &gf);
    const ufm_hosm_limits_t limf = {p->fast.zeta2_max, p->fast.zeta3_max};
    const double dtf = p->dt / w->st->eps;
    double nkz[2], nt[2];
    ufm_mul2(w->NK, w->zeta1, nkz);
    ufm_mul2(w->st->N_qth, tf_app, nt);
    for (int i = 0; i < 2; ++i) {
        if (in->q_stale && n->primed)
            ufm_hosm_predict(&limf, &n->fobs[i], dtf, -nkz[i] + nt[i]);
        else
            ufm_hosm_step(&gf, &limf, &n->fobs[i], dtf, w->zeta1[i], -nkz[i] + nt[i]);
    }
}
