/* The composite controller: one fixed sequence of stages for every law (see ctl.h). */
#include "ufm/ctl/ctl.h"

#include <math.h>
#include <string.h>

#include "ufm/ctl/numeric.h"
#include "ufm/ctl/surface.h"

_Static_assert(sizeof(ufm_slow_terms_t) % sizeof(double) == 0,
               "ufm_slow_terms_t is checked as an array of doubles");

const char *ufm_ctl_law_name(int law)
{
    switch (law) {
    case UFM_CTL_ANFSMC: return "ANFSMC";
    case UFM_CTL_NFTSMC: return "NFTSMC";
    case UFM_CTL_IFTSMC: return "IFTSMC";
    case UFM_CTL_NFSMC: return "NFSMC";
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
    /* NFSMC has no adaptive gain; K1 stays 0 there so telemetry does not show a stale value. */
    const double K1 = p->law == UFM_CTL_NFSMC ? 0.0 : p->sta.K1_0;
    for (int i = 0; i < 2; ++i) {
        x->sta[i].K1 = K1;
        x->sta[i].w = 0.0;
    }
    x->initialised = 1;
    return UFM_CTL_OK;
}

/* All fields of the model terms must be finite (a NaN from the model must not reach the bus). */
static int slow_terms_ok(const ufm_slow_terms_t *st)
{
    const double *d = (const double *)(const void *)st;
    int ok = 1;
    for (size_t i = 0; i < sizeof *st / sizeof(double); ++i)
        ok &= isfinite(d[i]) != 0;
    return ok && st->eps > 0.0 && st->K_q[0] > 0.0 && st->K_q[1] > 0.0;
}

static int finite2(const double v[2])
{
    return isfinite(v[0]) && isfinite(v[1]);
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

/* The slow observer's input, eq. (46): the joint acceleration the model gives under torque tau,
 * M^-1 (-C_r + tau + F_theta). */
static void model_accel(const double Minv[2][2], const ufm_slow_terms_t *st, const double tau[2],
                        double u[2])
{
    double rhs[2];
    for (int i = 0; i < 2; ++i)
        rhs[i] = -st->C_r[i] + tau[i] + st->F_theta[i];
    ufm_mul2(Minv, rhs, u);
}

/* The model acceleration of the command of that age: older than any step since init, none
 * (u_none, zero torque); older than the history, the oldest kept. */
static const double *u_of_age(const ufm_ctl_state_t *x, int age, const double u_none[2])
{
    if (age < x->n_hist)
        return x->u_hist[age];
    return x->n_hist == UFM_CTL_HIST ? x->u_hist[UFM_CTL_HIST - 1] : u_none;
}

/* One period of the slow observer, both joints: corrected by the samples f (the Livne-Levant
 * step) or, f NULL, the model alone. */
static void obs_period(const ufm_hosm_gains_t *g, const ufm_hosm_limits_t *lim, ufm_hosm_t z[2], double dt,
                       const double *f, const double u[2])
{
    for (int i = 0; i < 2; ++i) {
        if (f)
            ufm_hosm_step(g, lim, &z[i], dt, f[i], u[i]);
        else
            ufm_hosm_predict(lim, &z[i], dt, u[i]);
    }
}

static ufm_ctl_status_t fail(ufm_ctl_output_t *out, ufm_ctl_status_t st)
{
    out->tau[0] = out->tau[1] = 0.0;
    out->status = (int)st;
    return st;
}

ufm_ctl_status_t ufm_ctl_step(const ufm_ctl_params_t *p, ufm_ctl_state_t *x,
                              const ufm_ctl_input_t *in, ufm_ctl_output_t *out)
{
    if (!out)
        return UFM_CTL_E_NULL;
    memset(out, 0, sizeof *out);
    if (!p || !x || !in || !in->slow)
        return fail(out, UFM_CTL_E_NULL);
    if (!x->initialised)
        return fail(out, UFM_CTL_E_NOT_INIT);

    /* ---- stage 1: inputs ---- */
    if (!isfinite(in->t) || !finite2(in->theta) || !finite2(in->q))
        return fail(out, UFM_CTL_E_INPUT);
    const ufm_slow_terms_t *st = in->slow;
    if (!slow_terms_ok(st))
        return fail(out, UFM_CTL_E_SLOW_TERMS);
    if (in->ref && !(finite2(in->ref->theta) && finite2(in->ref->dtheta) &&
                     finite2(in->ref->ddtheta)))
        return fail(out, UFM_CTL_E_INPUT);
    double Minv[2][2];
    if (ufm_inv2(st->M_thth, Minv, p->det_tol) != 0)
        return fail(out, UFM_CTL_E_SINGULAR);

    ufm_ctl_state_t n = *x; /* worked on, committed at the end */
    const double dt = p->dt;
    const ufm_hosm_limits_t lim = {p->obs.x2_max, p->obs.x3_max};

    /* ---- stage 2: reference ---- */
    ufm_ref_t ref;
    if (in->ref)
        ref = *in->ref;
    else
        ufm_reference(&p->ref, in->t, &ref);

    /* ---- stage 3: estimates (prior of the slow observer, eq. 46) ---- */
    /* The loop has delays on both sides: a sample comes 0-2 periods late, and a command acts
     * over a period some periods after its step (1 in real time: the plant's period starts
     * before the command arrives). The observer estimates the arm at the newest sample's time,
     * propagated with the torques that really acted - the plant's echo says which, for the
     * period before each sample; the usual delay (the commonest shift) stands in for periods no
     * echo covered. The law gets that estimate predicted with the commands still on their way
     * up to the period its own command will act over. Measured on the AMM plant with frames
     * 0-2 periods late on both sides (tools/closedloop --lag 1 --jitter 2): an estimate that
     * took every sample for fresh and the torques for acting at once ran up to 0.13 rad from
     * the arm, E_XY 0.004-0.028 m (0.0008 without the jitter). */
    ufm_hosm_gains_t g;
    ufm_hosm_gains(p->obs.L, &g);
    const double zero2[2] = {0.0, 0.0};
    double u_none[2]; /* before the first command: the plant applied none */
    model_accel(Minv, st, zero2, u_none);
    const int predicts = ufm_ctl_predicts(&n, in);
    const int periods = 1 + (in->delay.skipped > 0 ? (in->delay.skipped < UFM_CTL_MAX_SKIP ? in->delay.skipped : UFM_CTL_MAX_SKIP) : 0);
    if (in->delay.skipped > 0)
        n.n_shifts = 0;
    n.since = n.since + periods < UFM_CTL_MAX_SKIP ? n.since + periods : UFM_CTL_MAX_SKIP;
    if (!n.primed) {
        for (int i = 0; i < 2; ++i) {
            n.obs[i].z0 = in->theta[i];
            n.obs[i].z1 = 0.0;
            n.obs[i].z2 = 0.0;
            n.theta_s[i] = in->theta[i];
        }
        n.since = 0;
    } else if (!in->theta_stale) {
        int a = -1;
        if (in->delay.skipped == 0 && in->delay.applied_lag >= 0 && in->delay.applied_lag < UFM_CTL_LAG_MAX) {
            n.shifts[n.shift_next] = in->delay.echo_shift;
            n.shift_next = (n.shift_next + 1) % UFM_CTL_LAG_WINDOW;
            if (n.n_shifts < UFM_CTL_LAG_WINDOW)
                n.n_shifts++;
            /* The usual shift: the commonest of the window (the later on a tie), counted in bins
             * around this one; one further off than the echo's range is not counted. */
            int count[2 * UFM_CTL_LAG_MAX + 1] = {0};
            for (int k = 0; k < n.n_shifts; ++k) {
                const long long v = n.shifts[(n.shift_next - 1 - k + UFM_CTL_LAG_WINDOW) % UFM_CTL_LAG_WINDOW] -
                                    in->delay.echo_shift + UFM_CTL_LAG_MAX;
                if (v >= 0 && v <= 2 * UFM_CTL_LAG_MAX)
                    count[v]++;
            }
            int best = UFM_CTL_LAG_MAX;
            for (int v = 0; v <= 2 * UFM_CTL_LAG_MAX; ++v)
                if (count[v] >= count[best])
                    best = v;
            /* shift - usual periods more than usual from the command that acted to this sample:
             * an older command held (lost on its way, or late), or a sample late by as many */
            a = in->delay.applied_lag;
            const int b = a + (best - UFM_CTL_LAG_MAX);
            n.base = b < 0 ? 0 : (b < UFM_CTL_HIST - 1 ? b : UFM_CTL_HIST - 1);
        }
        /* From the last sample to this one, period by period: the correction by the last
         * sample, then the model. Counted back from this sample, period r had the command of
         * age base + r, the period before the sample (r = 0) the echo's. An echo j periods
         * older than usual is a command the plant held since its usual period: it acted over
         * the j periods before too (the commands after it lost, or the plant's own stall made
         * up under it - measured: taking the usual ones there left the observer 2-4 mrad off
         * after each stall of 5 periods, 0.03 rad after 40). After `skipped` releases without
         * a command the plant held the newest over the periods whose usual command would have
         * come from them: age base + r - skipped, at least 0. */
        const int held_for = periods - 1;
        n.lag = a >= 0 ? a : (n.base > held_for ? n.base - held_for : 0);
        const int held_j = n.lag - n.base;
        int gap = in->delay.sample_gap > 0 ? in->delay.sample_gap : n.since;
        if (gap > UFM_CTL_MAX_SKIP)
            gap = UFM_CTL_MAX_SKIP;
        for (int r = gap - 1; r >= 0; --r) {
            const int age = r <= held_j || r == 0 ? n.lag : (n.base + r > held_for ? n.base + r - held_for : 0);
            obs_period(&g, &lim, n.obs, dt, r == gap - 1 ? n.theta_s : NULL, u_of_age(&n, age, u_none));
        }
        n.theta_s[0] = in->theta[0];
        n.theta_s[1] = in->theta[1];
        n.since = 0;
    }
    /* The prediction for the law: from the sample's time over the periods up to the one this
     * step's command will act over, each under the command of age h - 1 - r counted from its
     * start. Held by the brakes or not yet warm: the estimate at the sample's time. */
    int horizon = predicts ? n.base + n.since : 0;
    if (horizon > UFM_CTL_MAX_SKIP)
        horizon = UFM_CTL_MAX_SKIP;
    ufm_hosm_t pr[2] = {n.obs[0], n.obs[1]};
    for (int r = 0; r < horizon; ++r)
        obs_period(&g, &lim, pr, dt, r == 0 ? n.theta_s : NULL, u_of_age(&n, horizon - 1 - r, u_none));
    double x1h[2], x2h[2], x3h[2], e[2], ed[2], x2n[2];
    for (int i = 0; i < 2; ++i) {
        x1h[i] = pr[i].z0;
        x2h[i] = pr[i].z1; /* joint rates are not measured: the observer's estimate */
        x3h[i] = pr[i].z2; /* lumped disturbance M^-1 F_L + F_o */
        /* A stale sample is older than the observer's prediction of now. */
        e[i] = (p->obs.e_from_x1_hat || (in->theta_stale && predicts) ? x1h[i] : in->theta[i]) - ref.theta[i];
        ed[i] = x2h[i] - ref.dtheta[i];
    }

    /* ---- stage 4: slow law -> s, acceleration command a = a_eq + a_re ---- */
    double s[2], a[2], tau0[2] = {0.0, 0.0}, zi[2] = {0.0, 0.0};
    const int uses_sta = p->law != UFM_CTL_NFSMC;
    switch (p->law) {
    case UFM_CTL_ANFSMC:
    case UFM_CTL_NFSMC: {
        ufm_fts_consts_t c;
        ufm_fts_consts(p->anfsmc.sigma, &c);
        const double G3 = p->anfsmc.Gamma3;
        for (int i = 0; i < 2; ++i) {
            double f, h, sg3, pg3;
            ufm_fts_terms(&c, G3, e[i], &f, &h, &sg3, &pg3);
            const double C1 = p->anfsmc.C1[i], C2 = p->anfsmc.C2[i];
            s[i] = ed[i] + C1 * f + C2 * sg3; /* eq. (41) */
            /* eq. (48) with the corrected sdot of eq. (42): Gamma3 C2 |e|^(Gamma3-1) edot */
            a[i] = ref.ddtheta[i] - C1 * h * ed[i] - G3 * C2 * pg3 * ed[i] - x3h[i];
        }
        if (p->law == UFM_CTL_NFSMC) {
            /* eq. (89) */
            for (int i = 0; i < 2; ++i) {
                const double r = -p->nfsmc.C10[i] * ufm_sig(s[i], p->nfsmc.Gamma8) -
                                 p->nfsmc.C11[i] * ufm_sig(s[i], p->nfsmc.Gamma9);
                if (p->nfsmc.M_scaled)
                    a[i] += r;
                else
                    tau0[i] = r;
            }
        }
        break;
    }
    case UFM_CTL_NFTSMC: {
        const double G4 = p->nftsmc.Gamma4, G5 = p->nftsmc.Gamma5;
        for (int i = 0; i < 2; ++i) {
            const double C5 = p->nftsmc.C5[i], C6 = p->nftsmc.C6[i];
            /* eq. (81), read with sig^Gamma5(edot) (SPEC section 5) */
            s[i] = e[i] + C5 * ufm_sig(e[i], G4) + C6 * ufm_sig(ed[i], G5);
            /* eq. (83): the edd that makes sdot of eq. (82) zero,
             * edd = -(Gamma5 C6)^-1 (1 + Gamma4 C5 |e|^(Gamma4-1)) sig^(2-Gamma5)(edot) */
            a[i] = ref.ddtheta[i] +
                   (-1.0 - G4 * C5 * ufm_abspow(e[i], G4 - 1.0)) / (G5 * C6) *
                       ufm_sig(ed[i], 2.0 - G5) -
                   x3h[i];
        }
        break;
    }
    case UFM_CTL_IFTSMC:
    default: {
        const double G6 = p->iftsmc.Gamma6, G7 = p->iftsmc.Gamma7;
        for (int i = 0; i < 2; ++i) {
            const double C7 = p->iftsmc.C7[i], C8 = p->iftsmc.C8[i], C9 = p->iftsmc.C9[i];
            zi[i] = ed[i] + C9 * e[i];                             /* eq. (84) */
            s[i] = zi[i] + C7 * n.I6[i] + C8 * n.I7[i];           /* eq. (84) */
            /* eq. (86) as derived from eq. (85): sdot = edd + C9 edot + C7 sig^G6(z) + C8 sig^G7(z) */
            a[i] = ref.ddtheta[i] - C9 * ed[i] - C7 * ufm_sig(zi[i], G6) -
                   C8 * ufm_sig(zi[i], G7) - x3h[i];
        }
        break;
    }
    }
    if (uses_sta)
        for (int i = 0; i < 2; ++i)
            a[i] += ufm_sta_u(&n.sta[i], s[i]); /* tau_re of eq. (48) */

    double tau_slow[2];
    ufm_mul2(st->M_thth, a, tau_slow);
    for (int i = 0; i < 2; ++i)
        tau_slow[i] += st->C_r[i] - st->F_theta[i] + tau0[i]; /* eq. (48) */

    /* ---- stage 5: fast law (eqs. 33, 50, 52, 54) ---- */
    double tau_f[2] = {0.0, 0.0}, zeta1[2] = {0.0, 0.0}, xi_bar[2] = {0.0, 0.0};
    double sf[2] = {0.0, 0.0};
    double Nqq_inv[2][2], Nqth_inv[2][2], NK[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
    const double eps = st->eps, eps2 = eps * eps;
    if (p->fast.enabled) {
        if (ufm_inv2(st->N_qq, Nqq_inv, p->det_tol) != 0)
            return fail(out, UFM_CTL_E_SINGULAR);
        const double Kt[2] = {eps2 * st->K_q[0], eps2 * st->K_q[1]}; /* K~_q = eps^2 K_q */
        /* eq. (33): xi_bar = -K~^-1 [N_qq^-1 N_qth (C_r - tau_slow - F_th) + C_f - F_q] */
        const double r[2] = {st->C_r[0] - tau_slow[0] - st->F_theta[0],
                             st->C_r[1] - tau_slow[1] - st->F_theta[1]};
        double t1[2], t2[2];
        ufm_mul2(st->N_qth, r, t1);
        ufm_mul2(Nqq_inv, t1, t2);
        for (int i = 0; i < 2; ++i) {
            xi_bar[i] = -(t2[i] + st->C_f[i] - st->F_q[i]) / Kt[i];
            zeta1[i] = in->q[i] / eps2 - xi_bar[i]; /* eq. (34), xi = q / eps^2 */
            for (int j = 0; j < 2; ++j)
                NK[i][j] = st->N_qq[i][j] * Kt[j];
        }
        if (in->q_stale && n.primed)
            for (int i = 0; i < 2; ++i)
                zeta1[i] = n.fobs[i].z0; /* the prediction is newer than the held sample */
        if (!n.primed)
            for (int i = 0; i < 2; ++i) {
                n.fobs[i].z0 = zeta1[i];
                n.fobs[i].z1 = 0.0;
                n.fobs[i].z2 = 0.0;
            }
        /* eq. (54) corrected (SPEC): v = N_qq K~ zeta1 - C3 zeta2_hat - C4 sgn(s_f) */
        double nkz[2], v[2];
        ufm_mul2(NK, zeta1, nkz);
        for (int i = 0; i < 2; ++i) {
            sf[i] = n.fobs[i].z1 + p->fast.C3[i] * zeta1[i]; /* eq. (50), e_f = zeta1 */
            v[i] = nkz[i] - p->fast.C3[i] * n.fobs[i].z1 - p->fast.C4[i] * ufm_sgn(sf[i]);
        }
        if (p->fast.n_modes == 2) {
            if (ufm_inv2(st->N_qth, Nqth_inv, p->det_tol) != 0)
                return fail(out, UFM_CTL_E_SINGULAR);
            ufm_mul2(Nqth_inv, v, tau_f);
        } else {
            /* mode 1 only: minimum-norm torque with (N_qth tau_f)_1 = v_1 */
            const double r0 = st->N_qth[0][0], r1 = st->N_qth[0][1];
            const double nn = r0 * r0 + r1 * r1;
            const double m = fmax(fmax(fabs(st->N_qth[0][0]), fabs(st->N_qth[0][1])),
                                  fmax(fabs(st->N_qth[1][0]), fabs(st->N_qth[1][1])));
            if (!(nn > p->det_tol * m * m))
                return fail(out, UFM_CTL_E_SINGULAR);
            tau_f[0] = r0 * v[0] / nn;
            tau_f[1] = r1 * v[0] / nn;
        }
        for (int i = 0; i < 2; ++i)
            tau_f[i] = ufm_clamp_sym(tau_f[i], p->fast.tau_max);
    }

    /* ---- stage 6: guard: saturation ---- */
    double tau_cmd[2], tau[2], dsat[2];
    int any_sat = 0;
    for (int i = 0; i < 2; ++i) {
        tau_cmd[i] = tau_slow[i] + tau_f[i];
        tau[i] = ufm_clamp_sym(tau_cmd[i], p->tau_max[i]);
        out->sat[i] = fabs(tau_cmd[i]) > p->tau_max[i];
        dsat[i] = out->sat[i] ? ufm_sgn(tau_cmd[i]) : 0.0;
        any_sat |= out->sat[i];
    }

    /* ---- stage 7: state updates ---- */
    if (uses_sta && !in->held)
        for (int i = 0; i < 2; ++i) {
            /* Conditional integration (the windup at 500 N m, SPEC section 5). w_i moves tau_j by
             * M_ji dw_i: an increment that pushes a saturated joint further out is blocked; and
             * while any joint is saturated the commanded acceleration vector is not realised, so
             * the surface of an unsaturated joint does not follow the law either (measured: w_2
             * wound up at full rate while only joint 1 saturated): |w| may then only shrink. */
            const double dir = -ufm_sgn(s[i]);
            int block = any_sat && dir * n.sta[i].w >= 0.0;
            for (int j = 0; j < 2; ++j)
                block |= dsat[j] * st->M_thth[j][i] * dir > 0.0;
            out->aw_w[i] = block;
            out->aw_K1[i] = any_sat;
            ufm_sta_update(&p->sta, &n.sta[i], s[i], dt, block ? (int)dir : 0, any_sat);
        }
    if (p->law == UFM_CTL_IFTSMC)
        for (int i = 0; i < 2; ++i)
            if (!any_sat && !in->held) {
                n.I6[i] = ufm_clamp_sym(n.I6[i] + dt * ufm_sig(zi[i], p->iftsmc.Gamma6),
                                        p->iftsmc.I_max);
                n.I7[i] = ufm_clamp_sym(n.I7[i] + dt * ufm_sig(zi[i], p->iftsmc.Gamma7),
                                        p->iftsmc.I_max);
            }

    /* The slow observer's input is the applied torque (fast part included): x3_hat then holds
     * no saturation error, and the slow law does not fight tau_fast through -x3_hat. Measured on
     * the flexible test arm: feeding tau - tau_fast instead let the joints run away. It is kept
     * by age and used when the period this torque acts over is propagated (stage 3). */
    double u[2];
    model_accel(Minv, st, tau, u);
    ufm_hosm_t nx[2] = {pr[0], pr[1]};
    obs_period(&g, &lim, nx, dt, horizon == 0 ? n.theta_s : NULL, u);
    x2n[0] = nx[0].z1;
    x2n[1] = nx[1].z1;

    double zh[3][2] = {{0.0, 0.0}, {0.0, 0.0}, {0.0, 0.0}};
    if (p->fast.enabled) {
        for (int i = 0; i < 2; ++i) {
            zh[0][i] = n.fobs[i].z0;
            zh[1][i] = n.fobs[i].z1;
            zh[2][i] = n.fobs[i].z2;
        }
        /* eq. (52) in fast time with the stiffness on zeta1 (SPEC): input -N_qq K~ zeta1 +
         * N_qth tau_f, tau_f the part of the applied torque beyond the slow law */
        ufm_hosm_gains_t gf;
        ufm_hosm_gains(p->fast.L, &gf);
        const ufm_hosm_limits_t limf = {p->fast.zeta2_max, p->fast.zeta3_max};
        const double tf_app[2] = {tau[0] - tau_slow[0], tau[1] - tau_slow[1]};
        double nkz[2], nt[2];
        ufm_mul2(NK, zeta1, nkz);
        ufm_mul2(st->N_qth, tf_app, nt);
        for (int i = 0; i < 2; ++i) {
            if (in->q_stale && n.primed)
                ufm_hosm_predict(&limf, &n.fobs[i], dt / eps, -nkz[i] + nt[i]);
            else
                ufm_hosm_step(&gf, &limf, &n.fobs[i], dt / eps, zeta1[i], -nkz[i] + nt[i]);
        }
    }
    n.primed = 1;
    if (!in->theta_stale && !in->held && n.corrected < UFM_CTL_WARMUP)
        n.corrected++;

    /* ---- stage 8: finite check, outputs, commit ---- */
    if (!finite2(tau) || !finite2(tau_cmd) || !state_ok(&n))
        return fail(out, UFM_CTL_E_NONFINITE);

    out->ref = ref;
    for (int i = 0; i < 2; ++i) {
        out->tau[i] = tau[i];
        out->tau_cmd[i] = tau_cmd[i];
        out->tau_slow[i] = tau_slow[i];
        out->tau_fast[i] = tau_f[i];
        out->e[i] = e[i];
        out->edot[i] = ed[i];
        out->s[i] = s[i];
        out->K1[i] = n.sta[i].K1;
        out->K2[i] = uses_sta ? ufm_sta_K2(&p->sta, n.sta[i].K1) : 0.0;
        out->w[i] = n.sta[i].w;
        out->x1_hat[i] = x1h[i];
        out->x2_hat[i] = x2h[i];
        out->x3_hat[i] = x3h[i];
        out->x2_hat_next[i] = x2n[i];
        out->x1_hat_s[i] = n.obs[i].z0;
        out->zeta1[i] = zeta1[i];
        out->xi_bar[i] = xi_bar[i];
        out->zeta1_hat[i] = zh[0][i];
        out->zeta2_hat[i] = zh[1][i];
        out->zeta3_hat[i] = zh[2][i];
        out->s_f[i] = sf[i];
    }
    out->lag = n.lag;
    out->horizon = horizon;
    memmove(n.u_hist[1], n.u_hist[0], sizeof n.u_hist - sizeof n.u_hist[0]);
    n.u_hist[0][0] = u[0];
    n.u_hist[0][1] = u[1];
    if (n.n_hist < UFM_CTL_HIST)
        n.n_hist++;
    n.n_steps++;
    *x = n;
    out->status = UFM_CTL_OK;
    return UFM_CTL_OK;
}
