/* The slow HOSM observer (eq. 46) through the loop's delays: its input is the joint
 * acceleration the model gives under the torque that acted, kept by age (u_hist). Between two
 * samples it runs period by period - corrected by the older sample, then the model alone - so
 * that it estimates the arm at the newest sample's time. */
#include "step.h"
#include "ufm/ctl/numeric.h"

void ufm_model_accel(const double Minv[2][2], const ufm_slow_terms_t *st, const double tau[2], double u[2])
{
    double rhs[2];
    for (int i = 0; i < 2; ++i)
        rhs[i] = -st->C_r[i] + tau[i] + st->F_theta[i]; /* M^-1 (-C_r + tau + F_theta) */
    ufm_mul2(Minv, rhs, u);
}

/* The slot of the histories (u_hist, f_hist) that holds the command of age @p age: older than
 * the history, the oldest kept; -1 when older than any step since init. */
int ufm_hist_slot(const ufm_ctl_state_t *x, int age)
{
    if (age < x->n_hist)
        return age;
    return x->n_hist == UFM_CTL_HIST ? UFM_CTL_HIST - 1 : -1;
}

/* Older than any step since init: none (u_none, zero torque). */
const double *ufm_u_of_age(const ufm_ctl_state_t *x, int age, const double u_none[2])
{
    const int k = ufm_hist_slot(x, age);
    return k >= 0 ? x->u_hist[k] : u_none;
}

/* eq. (46)'s L, from k_acq L at priming down to L over t_acq (acquisition) */
double ufm_obs_L(const ufm_ctl_obs_params_t *o, double age)
{
    if (!(o->t_acq > 0.0) || age >= o->t_acq)
        return o->L;
    return o->L * (1.0 + (o->k_acq - 1.0) * (1.0 - (age > 0.0 ? age : 0.0) / o->t_acq));
}

/* Both joints, one period: corrected by the samples f (the Livne-Levant step) or, f NULL, the
 * model alone. */
void ufm_obs_period(const ufm_hosm_gains_t *g, const ufm_hosm_limits_t *lim, ufm_hosm_t z[2], double dt,
                    const double *f, const double u[2])
{
    for (int i = 0; i < 2; ++i) {
        if (f)
            ufm_hosm_step(g, lim, &z[i], dt, f[i], u[i]);
        else
            ufm_hosm_predict(lim, &z[i], dt, u[i]);
    }
}

/* Counted back from this step's sample, period r had the command of age base + r, the period
 * before the sample (r = 0) the echo's; an echo held_j periods older than usual acted over the
 * held_j periods before too; over skipped releases the plant held the newest command. */
int ufm_age_before_sample(const ufm_ctl_state_t *n, const ufm_step_t *w, int r)
{
    const int held_for = w->periods - 1;
    return r <= w->held_j || r == 0 ? n->lag : (n->base + r > held_for ? n->base + r - held_for : 0);
}

/* Seeded by the first sample; with each fresh one, run from the last sample to it (w->gap
 * periods, each under the command of its age). */
void ufm_step_correct(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in, ufm_step_t *w)
{
    w->gap = 0;
    if (!n->primed) {
        n->t_primed = in->t;
        for (int i = 0; i < 2; ++i) {
            n->obs[i].z0 = in->theta[i];
            n->obs[i].z1 = 0.0;
            n->obs[i].z2 = 0.0;
            n->theta_s[i] = in->theta[i];
        }
        n->since = 0;
        return;
    }
    if (in->theta_stale)
        return;
    int gap = in->delay.sample_gap > 0 ? in->delay.sample_gap : n->since;
    if (gap > UFM_CTL_MAX_SKIP)
        gap = UFM_CTL_MAX_SKIP;
    for (int r = gap - 1; r >= 0; --r)
        ufm_obs_period(&w->g, &w->lim, n->obs, p->dt, r == gap - 1 ? n->theta_s : NULL,
                       ufm_u_of_age(n, ufm_age_before_sample(n, w, r), w->u_none));
    w->gap = gap;
    n->theta_s[0] = in->theta[0];
    n->theta_s[1] = in->theta[1];
    n->since = 0;
}

/* The prior for the next step: the law's estimate one period on, under the torque applied now
 * (fast part included, so that x3_hat holds no saturation error and the slow law does not fight
 * tau_fast through -x3_hat); the torque is kept by age for the periods it acts over. */
void ufm_step_advance(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, ufm_step_t *w)
{
    ufm_model_accel(w->Minv, w->st, w->tau, w->u);
    ufm_hosm_t nx[2] = {w->pr[0], w->pr[1]};
    ufm_obs_period(&w->g, &w->lim, nx, p->dt, w->horizon == 0 ? n->theta_s : NULL, w->u);
    w->x2n[0] = nx[0].z1;
    w->x2n[1] = nx[1].z1;
}
