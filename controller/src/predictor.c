/* The loop's delays for the slow observer: the usual age of a command at the period before a
 * sample (the commonest echo shift of a window), and the law's estimate predicted from the newest
 * sample up to the period this step's command will act over. */
#include "step.h"

/* The usual shift: the commonest of the window (the later on a tie), counted in bins around this
 * one; one further off than the echo's range is not counted. Returns its bin, UFM_CTL_LAG_MAX
 * being this shift; *all: every shift of the window is it. */
static int usual_shift(const ufm_ctl_state_t *n, long long shift, int *all)
{
    int count[2 * UFM_CTL_LAG_MAX + 1] = {0};
    for (int k = 0; k < n->n_shifts; ++k) {
        const long long v =
            n->shifts[(n->shift_next - 1 - k + UFM_CTL_LAG_WINDOW) % UFM_CTL_LAG_WINDOW] - shift + UFM_CTL_LAG_MAX;
        if (v >= 0 && v <= 2 * UFM_CTL_LAG_MAX)
            count[v]++;
    }
    int best = UFM_CTL_LAG_MAX;
    for (int v = 0; v <= 2 * UFM_CTL_LAG_MAX; ++v)
        if (count[v] >= count[best])
            best = v;
    *all = count[best] == n->n_shifts;
    return best;
}

/* With a fresh sample's echo (no releases skipped): its shift into the window and the usual age
 * base; the age lag of the command that acted over the period before the sample - the echo's, or
 * where it gave none the usual one less the releases the plant held the newest command over. */
void ufm_step_delays(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in, ufm_step_t *w)
{
    (void)p;
    const ufm_ctl_delay_t *d = &in->delay;
    w->predicts = ufm_ctl_predicts(n, in);
    w->periods = 1 + (d->skipped > 0 ? (d->skipped < UFM_CTL_MAX_SKIP ? d->skipped : UFM_CTL_MAX_SKIP) : 0);
    if (d->skipped > 0) {
        n->n_shifts = 0; /* the commands stopped while the samples went on */
        n->unsteady = UFM_CTL_STEADY_MIN;
    }
    n->since = n->since + w->periods < UFM_CTL_MAX_SKIP ? n->since + w->periods : UFM_CTL_MAX_SKIP;
    if (!n->primed || in->theta_stale)
        return;
    int a = -1;
    if (d->skipped == 0 && d->applied_lag >= 0 && d->applied_lag < UFM_CTL_LAG_MAX) {
        n->shifts[n->shift_next] = d->echo_shift;
        n->shift_next = (n->shift_next + 1) % UFM_CTL_LAG_WINDOW;
        if (n->n_shifts < UFM_CTL_LAG_WINDOW)
            n->n_shifts++;
        int all = 0;
        const int best = usual_shift(n, d->echo_shift, &all);
        n->unsteady = !all ? UFM_CTL_STEADY_MIN : (n->unsteady > 0 ? n->unsteady - 1 : 0);
        /* shift - usual periods more than usual from the command that acted to this sample: an
         * older command held (lost on its way, or late), or a sample late by as many */
        a = d->applied_lag;
        const int b = a + (best - UFM_CTL_LAG_MAX);
        n->base = b < 0 ? 0 : (b < UFM_CTL_HIST - 1 ? b : UFM_CTL_HIST - 1);
    }
    const int held_for = w->periods - 1;
    n->lag = a >= 0 ? a : (n->base > held_for ? n->base - held_for : 0);
    w->held_j = n->lag - n->base;
}

/* From the sample's time over the periods up to the one this step's command will act over, each
 * under the command of age h - 1 - r counted from its start. Held by the brakes or not yet warm:
 * the estimate at the sample's time. A stale sample is older than the prediction of now. */
void ufm_step_predict(const ufm_ctl_params_t *p, const ufm_ctl_state_t *n, const ufm_ctl_input_t *in,
                      ufm_step_t *w)
{
    int horizon = w->predicts ? n->base + n->since : 0;
    if (horizon > UFM_CTL_MAX_SKIP)
        horizon = UFM_CTL_MAX_SKIP;
    w->horizon = horizon;
    w->pr[0] = n->obs[0];
    w->pr[1] = n->obs[1];
    for (int r = 0; r < horizon; ++r)
        ufm_obs_period(&w->g, &w->lim, w->pr, p->dt, r == 0 ? n->theta_s : NULL,
                       ufm_u_of_age(n, horizon - 1 - r, w->u_none));
    for (int i = 0; i < 2; ++i) {
        w->x1h[i] = w->pr[i].z0;
        w->x2h[i] = w->pr[i].z1; /* joint rates are not measured: the observer's estimate */
        w->x3h[i] = w->pr[i].z2; /* lumped disturbance M^-1 F_L + F_o */
        w->e[i] = (p->obs.e_from_x1_hat || (in->theta_stale && w->predicts) ? w->x1h[i] : in->theta[i]) - w->ref.theta[i];
        w->ed[i] = w->x2h[i] - w->ref.dtheta[i];
    }
}
