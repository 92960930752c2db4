#include "ufm/ctl/core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* The gauges measure (D/2) w''(x_s) = (D/2) sum_i phi_i''(x_s) q_i: invert that 2x2 once. */
static int setup_strain_inverse(ufm_ctl_core_t *c, char *err, size_t len)
{
    double A[2][2];
    for (int s = 0; s < 2; ++s)
        for (int i = 0; i < 2; ++i) {
            double sh[3];
            ufm_mode_shape(&c->model.modes, i, c->cfg.strain_x[s], sh);
            A[s][i] = 0.5 * c->cfg.arm.D * sh[2];
        }
    double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    double scale = fabs(A[0][0] * A[1][1]) + fabs(A[0][1] * A[1][0]);
    if (!(fabs(det) > 1e-6 * scale)) {
        snprintf(err, len, "[gauges] x1 = %g, x2 = %g cannot separate the two modes (singular)",
                 c->cfg.strain_x[0], c->cfg.strain_x[1]);
        return -1;
    }
    c->q_of_strain[0][0] = A[1][1] / det;
    c->q_of_strain[0][1] = -A[0][1] / det;
    c->q_of_strain[1][0] = -A[1][0] / det;
    c->q_of_strain[1][1] = A[0][0] / det;
    return 0;
}

int ufm_ctl_core_init(ufm_ctl_core_t *c, const ufm_ctl_core_cfg_t *cfg, char *err, size_t err_len)
{
    memset(c, 0, sizeof *c);
    c->cfg = *cfg;
    ufm_model_status_t ms = ufm_amm_init(&c->cfg.arm, &c->model);
    if (ms != UFM_MODEL_OK) {
        snprintf(err, err_len, "model: %s", ufm_model_strerror(ms));
        return -1;
    }
    if (setup_strain_inverse(c, err, err_len) != 0)
        return -1;
    if (ufm_ctl_init(&c->cfg.ctl, &c->x) != UFM_CTL_OK) {
        snprintf(err, err_len, "controller init refused the parameters");
        return -1;
    }
    return 0;
}

void ufm_ctl_core_restart(ufm_ctl_core_t *c)
{
    ufm_ctl_init(&c->cfg.ctl, &c->x);
    c->n_steps = 0;
}

void ufm_ctl_core_q(const ufm_ctl_core_t *c, const double strain[2], double q[2])
{
    for (int i = 0; i < 2; ++i)
        q[i] = c->q_of_strain[i][0] * strain[0] + c->q_of_strain[i][1] * strain[1];
}

ufm_ctl_status_t ufm_ctl_core_step(ufm_ctl_core_t *c, double t, const double theta[2], const double strain[2],
                                   unsigned flags, const ufm_ctl_delay_t *delay, double tau[2])
{
    tau[0] = tau[1] = 0.0;
    ufm_ctl_input_t in;
    memset(&in, 0, sizeof in);
    in.t = t;
    in.theta[0] = theta[0];
    in.theta[1] = theta[1];
    ufm_ctl_core_q(c, strain, in.q);
    in.delay = *delay;
    in.theta_stale = (flags & UFM_CTL_CORE_THETA_STALE) != 0;
    in.q_stale = (flags & UFM_CTL_CORE_Q_STALE) != 0;
    in.held = (flags & UFM_CTL_CORE_HELD) != 0;
    /* The model at the observer's estimate of the pose (not a held sample) when the sample is old. */
    const double predicted[2] = {c->x.obs[0].z0, c->x.obs[1].z0};
    const double *pose = in.theta_stale && ufm_ctl_predicts(&c->x, &in) ? predicted : in.theta;
    /* The carrier's nominal motion is known (paper section 5); its disturbance is not. */
    ufm_carrier_t car;
    ufm_carrier_nominal(&c->cfg.carrier, t, &car);
    /* C_r at the observer's rates: the joint rates are not measured. */
    const double zero[2] = {0.0, 0.0};
    const double *rates = c->n_steps > 0 ? c->out.x2_hat_next : zero;
    ufm_slow_terms_t slow;
    if (ufm_slow_terms_fill(&c->model, pose, rates, &car, &slow) != UFM_MODEL_OK) {
        c->out.status = UFM_CTL_E_SLOW_TERMS;
        return UFM_CTL_E_SLOW_TERMS;
    }
    in.slow = &slow;
    ufm_ctl_status_t st = ufm_ctl_step(&c->cfg.ctl, &c->x, &in, &c->out);
    if (st != UFM_CTL_OK)
        return st;
    tau[0] = c->out.tau[0];
    tau[1] = c->out.tau[1];
    c->n_steps++;
    return UFM_CTL_OK;
}
