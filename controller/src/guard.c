/* Guards of the step: what goes in (finite, the model invertible), what comes out (saturation,
 * finite torque and state). A NaN from the model or the state must never reach the bus. */
#include <math.h>

#include "step.h"
#include "ufm/ctl/numeric.h"

_Static_assert(sizeof(ufm_slow_terms_t) % sizeof(double) == 0,
               "ufm_slow_terms_t is checked as an array of doubles");

static int finite2(const double v[2]) { return isfinite(v[0]) && isfinite(v[1]); }

/* All fields of the model terms finite; eps and the modal stiffnesses positive. */
static int slow_terms_ok(const ufm_slow_terms_t *st)
{
    const double *d = (const double *)(const void *)st;
    int ok = 1;
    for (size_t i = 0; i < sizeof *st / sizeof(double); ++i)
        ok &= isfinite(d[i]) != 0;
    return ok && st->eps > 0.0 && st->K_q[0] > 0.0 && st->K_q[1] > 0.0;
}

static int state_ok(const ufm_ctl_state_t *x)
{
    int ok = 1;
    for (int i = 0; i < 2; ++i) {
        ok &= isfinite(x->obs[i].z0) && isfinite(x->obs[i].z1) && isfinite(x->obs[i].z2);
        ok &= isfinite(x->fobs[i].z0) && isfinite(x->fobs[i].z1) && isfinite(x->fobs[i].z2);
        ok &= isfinite(x->sta[i].K1) && isfinite(x->sta[i].w);
        ok &= isfinite(x->I6[i]) && isfinite(x->I7[i]);
    }
    return ok;
}

ufm_ctl_status_t ufm_step_inputs(const ufm_ctl_params_t *p, const ufm_ctl_state_t *x, const ufm_ctl_input_t *in,
                                 ufm_step_t *w)
{
    if (!p || !x || !in || !in->slow)
        return UFM_CTL_E_NULL;
    if (!x->initialised)
        return UFM_CTL_E_NOT_INIT;
    if (!isfinite(in->t) || !finite2(in->theta) || !finite2(in->q))
        return UFM_CTL_E_INPUT;
    if (in->delay.skipped < 0 || in->delay.sample_gap < 0) /* counts; applied_lag -1 means not known */
        return UFM_CTL_E_INPUT;
    if (!slow_terms_ok(in->slow))
        return UFM_CTL_E_SLOW_TERMS;
    if (in->ref && !(finite2(in->ref->theta) && finite2(in->ref->dtheta) && finite2(in->ref->ddtheta)))
        return UFM_CTL_E_INPUT;
    if (ufm_inv2(in->slow->M_thth, w->Minv, p->det_tol) != 0)
        return UFM_CTL_E_SINGULAR;
    w->st = in->slow;
    if (in->ref)
        w->ref = *in->ref;
    else
        ufm_reference(&p->ref, in->t, &w->ref);
    ufm_hosm_gains(ufm_obs_L(&p->obs, x->primed ? in->t - x->t_primed : 0.0), &w->g); /* eq. (46) */
    w->lim = (ufm_hosm_limits_t){p->obs.x2_max, p->obs.x3_max};
    const double zero2[2] = {0.0, 0.0};
    ufm_model_accel(w->Minv, w->st, zero2, w->u_none);
    return UFM_CTL_OK;
}

void ufm_step_saturate(const ufm_ctl_params_t *p, ufm_step_t *w, ufm_ctl_output_t *out)
{
    w->any_sat = 0;
    for (int i = 0; i < 2; ++i) {
        w->tau_cmd[i] = w->tau_slow[i] + w->tau_f[i];
        w->tau[i] = ufm_clamp_sym(w->tau_cmd[i], p->tau_max[i]);
        out->sat[i] = fabs(w->tau_cmd[i]) > p->tau_max[i];
        w->dsat[i] = out->sat[i] ? ufm_sgn(w->tau_cmd[i]) : 0.0;
        w->any_sat |= out->sat[i];
    }
}

int ufm_step_finite(const ufm_step_t *w, const ufm_ctl_state_t *n)
{
    return finite2(w->tau) && finite2(w->tau_cmd) && state_ok(n);
}
