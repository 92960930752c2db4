/* The composite controller: one fixed sequence of stages for every law (ctl.h, step.h). */
#include "ufm/ctl/ctl.h"

#include <string.h>

#include "step.h"
#include "ufm/ctl/sta.h"

int ufm_ctl_fast_on(const ufm_ctl_params_t *p)
{
    return p->fast.enabled == 1 && p->law >= 0 && p->law < UFM_CTL_N_LAWS && ((p->fast.laws >> p->law) & 1);
}

const char *ufm_ctl_law_name(int law)
{
    switch (law) {
    case UFM_CTL_ANFSMC: return "ANFSMC";
    case UFM_CTL_NFTSMC: return "NFTSMC";
    case UFM_CTL_IFTSMC: return "IFTSMC";
    case UFM_CTL_NFSMC: return "NFSMC";
    case UFM_CTL_CTPD: return "CTPD";
    default: return "?";
    }
}

ufm_ctl_status_t ufm_ctl_init(const ufm_ctl_params_t *p, ufm_ctl_state_t *x)
{
    if (!p || !x)
        return UFM_CTL_E_NULL;
    memset(x, 0, sizeof *x);
    /* validation is the gate; init refuses what it would refuse, so a step never runs on it */
    if (ufm_ctl_params_validate(p, NULL, 0) != UFM_CTL_OK)
        return UFM_CTL_E_PARAMS;
    /* NFSMC and CTPD have no adaptive gain; K1 stays 0 there so telemetry shows no stale value. */
    const double K1 = ufm_law_uses_sta(p->law) ? p->sta.K1_0 : 0.0;
    for (int i = 0; i < 2; ++i)
        x->sta[i].K1 = K1; /* w, the observers, the histories: zero from the memset */
    x->initialised = 1;
    return UFM_CTL_OK;
}

/* out is all zero from the step's start: a failed step commands no torque and shows no stale value */
static ufm_ctl_status_t fail(ufm_ctl_output_t *out, ufm_ctl_status_t st)
{
    out->status = (int)st;
    return st;
}

static void outputs(const ufm_ctl_params_t *p, const ufm_ctl_state_t *n, const ufm_step_t *w,
                    ufm_ctl_output_t *out)
{
    const int uses_sta = ufm_law_uses_sta(p->law);
    out->ref = w->ref;
    for (int i = 0; i < 2; ++i) {
        out->tau[i] = w->tau[i];
        out->tau_cmd[i] = w->tau_cmd[i];
        out->tau_slow[i] = w->tau_slow[i];
        out->tau_fast[i] = w->tau_f[i];
        out->e[i] = w->e[i];
        out->edot[i] = w->ed[i];
        out->s[i] = w->s[i];
        out->K1[i] = n->sta[i].K1;
        out->K2[i] = uses_sta ? ufm_sta_K2(&p->sta, n->sta[i].K1) : 0.0;
        out->w[i] = n->sta[i].w;
        out->x1_hat[i] = w->x1h[i];
        out->x2_hat[i] = w->x2h[i];
        out->x3_hat[i] = w->x3h[i];
        out->x2_hat_next[i] = w->x2n[i];
        out->x1_hat_s[i] = n->obs[i].z0;
        out->zeta1[i] = w->zeta1[i];
        out->xi_bar[i] = w->xi_bar[i];
        out->zeta1_hat[i] = w->zh[0][i];
        out->zeta2_hat[i] = w->zh[1][i];
        out->zeta3_hat[i] = w->zh[2][i];
        out->s_f[i] = w->sf[i];
    }
    out->lag = n->lag;
    out->horizon = w->horizon;
    out->status = UFM_CTL_OK;
}

/* The applied torque's model acceleration joins the history, newest first. */
static void commit(ufm_ctl_state_t *n, const ufm_step_t *w)
{
    memmove(n->u_hist[1], n->u_hist[0], sizeof n->u_hist - sizeof n->u_hist[0]);
    n->u_hist[0][0] = w->u[0];
    n->u_hist[0][1] = w->u[1];
    memmove(n->f_hist + 1, n->f_hist, sizeof n->f_hist - sizeof n->f_hist[0]);
    n->f_hist[0] = w->f_mode;
    if (n->n_hist < UFM_CTL_HIST)
        n->n_hist++;
    n->n_steps++;
}

ufm_ctl_status_t ufm_ctl_step(const ufm_ctl_params_t *p, ufm_ctl_state_t *x, const ufm_ctl_input_t *in,
                              ufm_ctl_output_t *out)
{
    if (!out)
        return UFM_CTL_E_NULL;
    memset(out, 0, sizeof *out);
    ufm_step_t w;
    ufm_ctl_status_t st = ufm_step_inputs(p, x, in, &w); /* checks, M^-1, the reference */
    if (st != UFM_CTL_OK)
        return fail(out, st);
    ufm_ctl_state_t n = *x;         /* worked on, committed at the end */
    ufm_step_delays(p, &n, in, &w);  /* the loop's delays from the echo */
    ufm_step_correct(p, &n, in, &w); /* slow observer at the newest sample (eq. 46) */
    ufm_step_predict(p, &n, in, &w); /* ... predicted to the period the command acts over */
    ufm_step_slow(p, &n, &w);        /* slow law: s, a, tau_slow (eqs. 41-48, 81-89) */
    if ((st = ufm_step_fast(p, &n, in, &w)) != UFM_CTL_OK) /* fast law (eqs. 33, 50, 54) */
        return fail(out, st);
    ufm_step_saturate(p, &w, out);
    ufm_step_adapt(p, &n, in, &w, out);      /* STA gains, w, IFTSMC integrals */
    ufm_step_advance(p, &n, &w);             /* slow observer's prior for the next step */
    ufm_step_fast_observe(p, &n, in, &w);    /* fast observer (eq. 52) */
    n.primed = 1;
    if (!in->theta_stale && !in->held && n.corrected < UFM_CTL_WARMUP)
        n.corrected++;
    if (!ufm_step_finite(&w, &n))
        return fail(out, UFM_CTL_E_NONFINITE);
    outputs(p, &n, &w, out);
    commit(&n, &w);
    *x = n;
    return UFM_CTL_OK;
}
