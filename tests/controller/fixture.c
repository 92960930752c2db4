#include "fixture.h"

#include "ufm/ctl/numeric.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

void fx_params(ufm_ctl_params_t *p, int law)
{
    ufm_ctl_params_clear(p);
    p->law = law;
    p->dt = 1e-3;
    p->tau_max[0] = p->tau_max[1] = 1500.0;
    p->det_tol = 1e-12;
    p->ref = (ufm_ref_params_t){.y_joint1 = 0.6, .cx = -1.775, .cy = 0.6, .radius = 0.2,
                                    .rate = 2.0, .phase = PI, .l1 = 0.975, .l2 = 1.0,
                                    .elbow = 1.0};
    p->anfsmc.sigma = 0.1;
    p->anfsmc.Gamma3 = 1.5;
    p->anfsmc.C1[0] = p->anfsmc.C1[1] = 20.0;
    p->anfsmc.C2[0] = p->anfsmc.C2[1] = 10.0;
    p->nftsmc.C5[0] = p->nftsmc.C5[1] = 5.0;
    p->nftsmc.C6[0] = p->nftsmc.C6[1] = 0.1;
    p->nftsmc.Gamma4 = 2.0;
    p->nftsmc.Gamma5 = 5.0 / 3.0;
    p->iftsmc.C9[0] = p->iftsmc.C9[1] = 10.0;
    p->iftsmc.C7[0] = p->iftsmc.C7[1] = 5.0;
    p->iftsmc.C8[0] = p->iftsmc.C8[1] = 5.0;
    p->iftsmc.Gamma6 = 1.5;
    p->iftsmc.Gamma7 = 0.5;
    p->iftsmc.I_max = 10.0;
    p->nfsmc.C10[0] = p->nfsmc.C10[1] = 10.0;
    p->nfsmc.C11[0] = p->nfsmc.C11[1] = 30.0;
    p->nfsmc.Gamma8 = 1.5;
    p->nfsmc.Gamma9 = 0.5;
    p->nfsmc.M_scaled = 1;
    p->ctpd.Kp[0] = p->ctpd.Kp[1] = 400.0;
    p->ctpd.Kd[0] = p->ctpd.Kd[1] = 40.0;
    p->sta = (ufm_ctl_sta_params_t){.k1 = 20.0, .gamma1 = 2.0, .alpha_a = 0.02, .beta_a = 1.0,
                                    .K_m = 4.0, .K_max = 200.0, .K1_0 = 30.0, .kappa = 1.0,
                                    .mu = 1.0, .delta = 0.2, .w_max = 500.0,
                                    .K2_form = UFM_CTL_K2_PROOF};
    /* e from x1_hat: with e from the raw encoder, C1 h(0) 0.006 rad = 0.17 rad/s of noise in s
     * sits far above alpha_a and K1 climbs to ~115 with saturating chatter (measured). */
    p->obs = (ufm_ctl_obs_params_t){.L = 10.0, .k_acq = 1.0, .t_acq = 0.0, .x2_max = 100.0, .x3_max = 1e4,
                                    .e_from_x1_hat = 1};
    p->fast = (ufm_ctl_fast_params_t){.enabled = 0, .laws = (1 << UFM_CTL_N_LAWS) - 1, .form = UFM_FAST_DAMPING, .n_modes = 1,
                                      .Kd = {0.2, 0.2}, .Kp = {0.0, 0.0}, .obs_pole = 0.7,
                                      .C3 = {1.0, 1.0},
                                      .C4 = {0.05, 0.05}, .L = 1.0, .zeta2_max = 1e6,
                                      .zeta3_max = 1e6, .tau_max = 200.0};
}

fx_arm_t fx_arm_nominal(void)
{
    return (fx_arm_t){.l1 = 0.975, .l2 = 1.0, .m1 = 13.507 * 0.975, .m2 = 12.363, .mt = 2.0,
                      .J1 = 0.01, .J2 = 0.01, .g = 9.81, .y_joint1 = 0.6};
}

void fx_arm_terms(const fx_arm_t *a, const double th[2], const double dth[2], double M[2][2],
                  double cg[2])
{
    const double l1 = a->l1, l2 = a->l2;
    const double a1 = a->m1 * l1 * l1 / 3.0 + (a->m2 + a->mt) * l1 * l1 + a->J1;
    const double a2 = a->m2 * l2 * l2 / 3.0 + a->mt * l2 * l2 + a->J2;
    const double a3 = l1 * (0.5 * a->m2 * l2 + a->mt * l2);
    const double c2 = cos(th[1]), s2 = sin(th[1]);
    M[0][0] = a1 + a2 + 2.0 * a3 * c2;
    M[0][1] = M[1][0] = a2 + a3 * c2;
    M[1][1] = a2;
    const double g1 = a->g * (0.5 * a->m1 * l1 + (a->m2 + a->mt) * l1);
    const double g2 = a->g * (0.5 * a->m2 * l2 + a->mt * l2);
    cg[0] = -a3 * s2 * (2.0 * dth[0] * dth[1] + dth[1] * dth[1]) + g1 * cos(th[0]) +
            g2 * cos(th[0] + th[1]);
    cg[1] = a3 * s2 * dth[0] * dth[0] + g2 * cos(th[0] + th[1]);
}

void fx_slow_terms(const fx_arm_t *a, const double th[2], const double dth[2],
                   ufm_slow_terms_t *st)
{
    memset(st, 0, sizeof *st);
    fx_arm_terms(a, th, dth, st->M_thth, st->C_r);
    /* benign fast blocks: the rigid tests run with the fast part off */
    st->N_qq[0][0] = st->N_qq[1][1] = 1.0;
    st->N_qth[0][0] = st->N_qth[1][1] = 1.0;
    st->K_q[0] = 1.6e5;
    st->K_q[1] = 6.0e6;
    st->eps = 1.0 / sqrt(1.6e5);
}

double fx_uniform(uint64_t *s)
{
    uint64_t x = *s;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *s = x;
    return (double)((x * 2685821657736338717ULL) >> 11) * 0x1.0p-52 - 1.0;
}

/* Plant: M(th) thdd + CG(th, thd) = tau + d(t); RK4 with the torque held over the period. */
static void plant_rhs(const fx_arm_t *a, const double y[4], const double tau[2], double t,
                      double amp, double dy[4])
{
    double M[2][2], cg[2], Mi[2][2] = {{0.0, 0.0}, {0.0, 0.0}}, r[2], acc[2];
    fx_arm_terms(a, y, y + 2, M, cg);
    ufm_inv2(M, Mi, 1e-14);
    r[0] = tau[0] + amp * sin(t) - cg[0];
    r[1] = tau[1] + 0.6 * amp * cos(2.0 * t) - cg[1];
    ufm_mul2(Mi, r, acc);
    dy[0] = y[2];
    dy[1] = y[3];
    dy[2] = acc[0];
    dy[3] = acc[1];
}

fx_run_t fx_run(const ufm_ctl_params_t *p0, const fx_opts_t *o)
{
    fx_run_t r;
    memset(&r, 0, sizeof r);
    ufm_ctl_params_t p = *p0;
    const fx_arm_t model = fx_arm_nominal();
    fx_arm_t plant = model;
    plant.m1 *= 1.0 + o->mass_err;
    plant.m2 *= 1.0 + o->mass_err;
    plant.mt *= 1.0 + 2.0 * o->mass_err;

    ufm_ctl_state_t x;
    ufm_ctl_init(&p, &x);
    ufm_ref_t ref0;
    ufm_reference(&p.ref, 0.0, &ref0);
    double y[4] = {ref0.theta[0] + PI / 12.0, ref0.theta[1] + PI / 12.0, 0.0, 0.0};
    uint64_t seed = o->seed ? o->seed : 0x9E3779B97F4A7C15ULL;
    uint64_t loss_seed = seed ^ 0xD1B54A32D192ED03ULL;
    double last_theta[2] = {0.0, 0.0}, sx2 = 0.0;
    int burst_left = 0, pending = 0;
    /* The commands on their way (cmd_lag, cmd_loss): the one acting is the newest that reached
     * the plant; without either, the plant applies each step's torque over the next period. */
    const int cmd_model = o->cmd_lag > 0 || o->cmd_loss > 0.0;
    enum { RING = 32 };
    double cmd[RING][2];
    int delivered[RING];
    long n_cmd = 0, acting = -1;
    int cmd_left = 0;
    uint64_t cmd_seed = seed ^ 0x2545F4914F6CDD1DULL;
    double act[2] = {0.0, 0.0};
    /* The echo the law is told: the command acting (cmd_model), else the last step's own. */
    ufm_echo_t dl;
    ufm_echo_init(&dl, o->echo || !cmd_model);
    long long n_steps = 0;
    ufm_ctl_output_t out;
    memset(&out, 0, sizeof out);
    const int N = (int)lround(o->T / p.dt);
    const int sub = 10;
    const double h = p.dt / sub;
    double x2n[2] = {0.0, 0.0}, se[2] = {0, 0}, sxy = 0.0, sdt = 0.0, tau_last[2] = {0, 0};
    int nw = 0;
    r.K1_max = 0.0;
    r.t_last_sat = -1.0;
    for (int k = 0; k < N; ++k) {
        const double t = k * p.dt;
        const int early = o->tau_limit_early > 0.0 && t < o->t_switch;
        p.tau_max[0] = early ? o->tau_limit_early : p0->tau_max[0];
        p.tau_max[1] = early ? o->tau_limit_early : p0->tau_max[1];
        const int skip_now = o->skip_every > 0 && k >= o->skip_every && (k % o->skip_every) < o->skip_len;
        if (skip_now) {
            pending += o->skip_tell;
            goto plant_step;
        }
        ufm_echo_cycle(&dl, pending);
        ufm_ctl_input_t in = {.t = t};
        for (int i = 0; i < 2; ++i) {
            in.theta[i] = y[i] + o->noise * fx_uniform(&seed);
            in.q[i] = 0.0;
        }
        /* A loss is drawn from its own generator, so that the noise sequence is the same with
         * and without losses. */
        if (o->loss > 0.0 && k > 0 && burst_left == 0 && 0.5 * (fx_uniform(&loss_seed) + 1.0) < o->loss)
            burst_left = o->loss_burst > 0 ? o->loss_burst : 1;
        if (burst_left > 0) {
            burst_left--;
            in.theta[0] = last_theta[0];
            in.theta[1] = last_theta[1];
            in.theta_stale = !o->loss_hold;
            r.lost++;
        }
        last_theta[0] = in.theta[0];
        last_theta[1] = in.theta[1];
        /* sample k: one per period, or, skips untold, one per step; before the first command
         * arrived the plant applied none */
        const long long acted = cmd_model ? acting : dl.n_sent - 1;
        if (!in.theta_stale)
            ufm_echo_sample(&dl, o->skip_every > 0 && !o->skip_tell ? n_steps : k, acted < 0 ? UFM_ECHO_NONE : acted);
        n_steps++;
        in.delay = ufm_echo_delay(&dl);
        ufm_slow_terms_t st;
        fx_slow_terms(&model, in.theta, x2n, &st);
        in.slow = &st;
        const ufm_ctl_status_t s = ufm_ctl_step(&p, &x, &in, &out);
        if (s != UFM_CTL_OK) {
            r.status = (int)s;
            return r;
        }
        if (t >= 0.05)
            for (int i = 0; i < 2; ++i)
                r.x1_err_max = fmax(r.x1_err_max, fabs(out.x1_hat[i] - y[i]));
        act[0] = out.tau[0];
        act[1] = out.tau[1];
        ufm_echo_sent(&dl, (uint8_t)(dl.n_sent & 0x0F));
        if (cmd_model) {
            if (o->cmd_loss > 0.0 && cmd_left == 0 && 0.5 * (fx_uniform(&cmd_seed) + 1.0) < o->cmd_loss)
                cmd_left = o->cmd_burst > 0 ? o->cmd_burst : 1;
            cmd[n_cmd % RING][0] = out.tau[0];
            cmd[n_cmd % RING][1] = out.tau[1];
            delivered[n_cmd % RING] = cmd_left == 0;
            if (cmd_left > 0) {
                cmd_left--;
                r.cmd_lost++;
            }
            n_cmd++;
            const long j = n_cmd - 1 - o->cmd_lag;
            if (j >= 0 && delivered[j % RING])
                acting = j;
            act[0] = acting >= 0 ? cmd[acting % RING][0] : 0.0;
            act[1] = acting >= 0 ? cmd[acting % RING][1] : 0.0;
        }
        if (o->skip_every > 0 && k >= o->skip_every && (k % o->skip_every) == o->skip_len)
            for (int i = 0; i < 2; ++i)
                r.innov_after_skip = fmax(r.innov_after_skip, fabs(out.x1_hat[i] - y[i]));
        pending = 0;
        x2n[0] = out.x2_hat_next[0];
        x2n[1] = out.x2_hat_next[1];
        ufm_ref_t rt;
        ufm_reference(&p.ref, t, &rt);
        double xy[2], xyd[2];
        ufm_fk(plant.y_joint1, plant.l1, plant.l2, y, xy);
        ufm_fk(plant.y_joint1, plant.l1, plant.l2, rt.theta, xyd);
        for (int i = 0; i < 2; ++i) {
            const double ei = y[i] - rt.theta[i];
            if (t >= 0.3)
                se[i] += ei * ei;
            if (early) {
                r.K1_max_early = fmax(r.K1_max_early, out.K1[i]);
                r.w_max_early = fmax(r.w_max_early, fabs(out.w[i]));
                r.e_max_early = fmax(r.e_max_early, fabs(ei));
            }
            if (t >= (o->late_from > 0.0 ? o->late_from : 1.0) && fabs(ei) > r.max_late[i])
                r.max_late[i] = fabs(ei);
            if (fabs(out.tau[i]) > r.tau_peak[i])
                r.tau_peak[i] = fabs(out.tau[i]);
            if (out.K1[i] > r.K1_max)
                r.K1_max = out.K1[i];
            if (fabs(out.w[i]) > r.w_max_abs)
                r.w_max_abs = fabs(out.w[i]);
            r.final_abs_e[i] = fabs(ei);
            r.K1_end[i] = out.K1[i];
        }
        if (t >= 0.3) {
            sx2 += (out.x2_hat[0] - y[2]) * (out.x2_hat[0] - y[2]) + (out.x2_hat[1] - y[3]) * (out.x2_hat[1] - y[3]);
            sxy += (xy[0] - xyd[0]) * (xy[0] - xyd[0]) + (xy[1] - xyd[1]) * (xy[1] - xyd[1]);
            sdt += (out.tau[0] - tau_last[0]) * (out.tau[0] - tau_last[0]) +
                   (out.tau[1] - tau_last[1]) * (out.tau[1] - tau_last[1]);
            ++nw;
        }
        tau_last[0] = out.tau[0];
        tau_last[1] = out.tau[1];
        if (out.sat[0] || out.sat[1]) {
            r.sat_steps++;
            r.sat_steps_late += t >= 0.3;
            r.t_last_sat = t;
        }
    plant_step:
        /* plant over one period */
        for (int j = 0; j < sub; ++j) {
            const double tt = t + j * h;
            double k1[4], k2[4], k3[4], k4[4], yt[4];
            plant_rhs(&plant, y, act, tt, o->dist_amp, k1);
            for (int m = 0; m < 4; ++m) yt[m] = y[m] + 0.5 * h * k1[m];
            plant_rhs(&plant, yt, act, tt + 0.5 * h, o->dist_amp, k2);
            for (int m = 0; m < 4; ++m) yt[m] = y[m] + 0.5 * h * k2[m];
            plant_rhs(&plant, yt, act, tt + 0.5 * h, o->dist_amp, k3);
            for (int m = 0; m < 4; ++m) yt[m] = y[m] + h * k3[m];
            plant_rhs(&plant, yt, act, tt + h, o->dist_amp, k4);
            for (int m = 0; m < 4; ++m) y[m] += h / 6.0 * (k1[m] + 2 * k2[m] + 2 * k3[m] + k4[m]);
        }
        if (!isfinite(y[0]) || !isfinite(y[1]) || fabs(y[2]) > 1e3 || fabs(y[3]) > 1e3) {
            r.status = -1;
            return r;
        }
    }
    for (int i = 0; i < 2; ++i)
        r.rmse[i] = sqrt(se[i] / nw);
    r.rmse_xy = sqrt(sxy / nw);
    r.x2_err_rms = sqrt(sx2 / (2 * nw));
    r.dtau_rms = sqrt(sdt / nw);
    return r;
}

void *volatile fx_heap_sink;

void fx_heap_probe(void)
{
    fx_heap_sink = malloc(64);
    free(fx_heap_sink);
    fx_heap_sink = NULL;
}
