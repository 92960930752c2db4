/* Lost encoder samples (ufm_ctl_input_t.theta_stale): the slow observer predicts through a
 * missing sample instead of correcting towards the last, older one. On the closed-form arm of
 * test_ctl_laws (noise +-0.006 rad, mass errors, disturbance), ANFSMC at 1 kHz:
 *   - one step of prediction is the model's Taylor step: checked against the closed form;
 *   - with 5 % and 20 % of the samples lost at random, and with every other sample lost,
 *     tracking stays within a stated factor of the run without losses (rides through);
 *   - in losses of 8 and 16 periods in a row, prediction tracks better than handing the law the
 *     stale sample as if fresh (the behaviour before prediction): smaller worst joint error and
 *     smaller observer rate error. For single losses the two are within the noise of each other
 *     (measured: x2 error 0.0238 vs 0.0233 rad/s at 20 %): a 1 ms old sample is off by about
 *     1 mrad, well inside the encoder's 6 mrad, so only longer gaps tell them apart.
 *   - just primed, the observer does not predict (UFM_CTL_WARMUP): a stale sample is used as it
 *     is and skipped periods are not made up until it has had that many fresh samples.
 * The figures are printed; the bounds are the measured ones with margin. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fixture.h"
#include "step.h" /* ufm_hist_slot, ufm_u_of_age, ufm_obs_L */
#include "ufm/ctl/hosm.h"
#include "ufm/ctl/numeric.h"
#include "ufm_check.h"

static const double TWO_PI = 6.283185307179586;

START_TEST(test_predict_is_the_model_step)
{
    const ufm_hosm_limits_t lim = {100.0, 100.0};
    ufm_hosm_t x = {0.3, -1.2, 4.0};
    ufm_hosm_predict(&lim, &x, 1e-3, 2.0);
    ck_assert_double_eq_tol(x.z0, 0.3 - 1.2e-3 + 0.5e-6 * 6.0, 1e-15);
    ck_assert_double_eq_tol(x.z1, -1.2 + 6.0e-3, 1e-15);
    ck_assert_double_eq(x.z2, 4.0);
    const ufm_hosm_limits_t tight = {1.0, 100.0};
    ufm_hosm_predict(&tight, &x, 1e-3, 2.0);
    ck_assert_double_le(fabs(x.z1), 1.0);
}
END_TEST

/* Just primed, the rate estimate is 0 and the real plant still holds its brakes until our first
 * command reaches it: the law gets the estimate at the sample's time, predicted over nothing,
 * until UFM_CTL_WARMUP fresh samples have corrected it. The observer itself follows the samples'
 * time from the start (held back one period per sample, it started 0.7 rad/s and more off the
 * arm whenever samples came late, which its gain sheds only in seconds). */
START_TEST(test_warmup)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    ufm_ctl_state_t x;
    ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
    const fx_arm_t arm = fx_arm_nominal();
    const double th[2] = {0.4, 0.3}, zero[2] = {0.0, 0.0};
    ufm_slow_terms_t st;
    fx_slow_terms(&arm, th, zero, &st);
    ufm_ctl_output_t out;
    int fresh = 0;
    for (int k = 0; k < 3 * UFM_CTL_WARMUP; ++k) {
        /* every third sample stale, every fifth step after skipped releases */
        ufm_ctl_input_t in = {.t = k * p.dt, .theta = {th[0], th[1]}, .slow = &st, .theta_stale = k % 3 == 1,
                              .delay.skipped = k % 5 == 4 ? 5 : 0, .delay.applied_lag = -1};
        const int warm = fresh >= UFM_CTL_WARMUP;
        ck_assert_int_eq(ufm_ctl_predicts(&x, &in), warm);
        ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
        if (!warm) {
            ck_assert_int_eq(out.horizon, 0);
            ck_assert_double_eq(out.x1_hat[0], x.obs[0].z0);
            ck_assert_double_eq(out.x2_hat[1], x.obs[1].z1);
        } else if (in.theta_stale) {
            ck_assert_int_ge(out.horizon, 1); /* predicted over the periods since the sample */
        }
        fresh += !in.theta_stale;
    }
    const ufm_ctl_input_t free_arm = {.held = 0}, braked = {.held = 1};
    ck_assert(ufm_ctl_predicts(&x, &free_arm));
    ck_assert(!ufm_ctl_predicts(&x, &braked)); /* nothing is predicted against the brakes */
    ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
    ck_assert(!ufm_ctl_predicts(&x, &free_arm)); /* a restart warms up again */
}
END_TEST

static fx_run_t run_b(double loss, int burst, int hold)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    fx_opts_t o = {.T = TWO_PI, .noise = 0.006, .seed = 12345, .dist_amp = 5.0, .mass_err = 0.05,
                   .loss = loss, .loss_burst = burst, .loss_hold = hold};
    fx_run_t r = fx_run(&p, &o);
    printf("loss %4.1f %% x %d (%4d lost), %-10s rmse = (%.5f, %.5f) rad, max|e|[1,2pi] = (%.5f, %.5f), "
           "rmse_xy = %.5f m, x2 error rms %.4f rad/s\n", loss * 100, burst, r.lost, hold ? "held:" : "predicted:",
           r.rmse[0], r.rmse[1], r.max_late[0], r.max_late[1], r.rmse_xy, r.x2_err_rms);
    fflush(stdout);
    ck_assert_int_eq(r.status, 0);
    return r;
}

static fx_run_t run(double loss, int hold) { return run_b(loss, 1, hold); }

START_TEST(test_bursts)
{
    for (int b = 8; b <= 16; b *= 2) {
        const fx_run_t pr = run_b(0.02, b, 0), ho = run_b(0.02, b, 1);
        ck_assert_double_lt(fmax(pr.max_late[0], pr.max_late[1]), fmax(ho.max_late[0], ho.max_late[1]));
        ck_assert_double_lt(pr.x2_err_rms, ho.x2_err_rms);
    }
}
END_TEST

/* Skipped periods (the process missed releases: the plant held the torque). Told how many, the
 * observer predicts through them and its prior is for now; untold, it is a period per step
 * behind the arm. 20 periods every 500, as a 20 ms host stall would do. */
START_TEST(test_skipped_periods)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    fx_opts_t o = {.T = TWO_PI, .noise = 0.006, .seed = 12345, .dist_amp = 5.0, .mass_err = 0.05,
                   .skip_every = 500, .skip_len = 20, .skip_tell = 1};
    const fx_run_t told = fx_run(&p, &o);
    o.skip_tell = 0;
    const fx_run_t untold = fx_run(&p, &o);
    printf("20 of every 500 periods skipped: max |x1_hat - theta| right after a skip %.4f rad told, %.4f rad "
           "untold; max|e|[1,2pi] %.4f / %.4f rad\n", told.innov_after_skip, untold.innov_after_skip,
           fmax(told.max_late[0], told.max_late[1]), fmax(untold.max_late[0], untold.max_late[1]));
    fflush(stdout);
    ck_assert_int_eq(told.status, 0);
    ck_assert_int_eq(untold.status, 0);
    ck_assert_double_lt(told.innov_after_skip, 0.5 * untold.innov_after_skip);
    ck_assert_double_lt(told.innov_after_skip, 0.05);
}
END_TEST

START_TEST(test_random_losses)
{
    const fx_run_t clean = run(0.0, 0);
    for (int k = 0; k < 2; ++k) {
        const double loss = k == 0 ? 0.05 : 0.20;
        const fx_run_t pr = run(loss, 0);
        run(loss, 1); /* printed for comparison */
        ck_assert_int_gt(pr.lost, (int)(0.5 * loss * 6283));
        ck_assert_double_lt(pr.rmse_xy, 1.5 * clean.rmse_xy);
        ck_assert_double_lt(fmax(pr.max_late[0], pr.max_late[1]),
                            1.5 * fmax(clean.max_late[0], clean.max_late[1]));
    }
}
END_TEST

START_TEST(test_every_other_sample)
{
    const fx_run_t clean = run(0.0, 0), pr = run(0.5, 0);
    ck_assert_double_lt(pr.rmse_xy, 3.0 * clean.rmse_xy);
}
END_TEST

/* The gap between samples as told (ufm_ctl_delay_t.sample_gap) overrides the steps counted since
 * the last fresh one, and is capped at UFM_CTL_MAX_SKIP periods (a step's time is bounded); in
 * lockstep the next step's rates (x2_hat_next) are the observer run one period on from the
 * law's estimate, corrected by this sample, under the torque applied (eq. 46 with the model's
 * acceleration M^-1 (-C_r + tau + F_theta)). The slots of the command history: the command of
 * an age beyond it is the oldest kept, or none while the history fills. */
static void steps(const ufm_ctl_params_t *p, ufm_ctl_state_t *x, ufm_slow_terms_t *st, int k0, int n, int stale,
                  int gap, ufm_ctl_output_t *out)
{
    const fx_arm_t arm = fx_arm_nominal();
    for (int k = k0; k < k0 + n; ++k) {
        const double th[2] = {0.4 + 0.001 * k, 0.3 - 0.002 * k}, zero[2] = {0.0, 0.0};
        fx_slow_terms(&arm, th, zero, st);
        ufm_ctl_input_t in = {.t = k * p->dt, .theta = {th[0], th[1]}, .slow = st, .theta_stale = stale,
                              .delay.sample_gap = gap, .delay.applied_lag = -1};
        ck_assert_int_eq(ufm_ctl_step(p, x, &in, out), UFM_CTL_OK);
    }
}

START_TEST(test_sample_gap_told)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    ufm_ctl_state_t a, b, c, d;
    ufm_slow_terms_t st;
    ufm_ctl_output_t oa, ob, oc, od;
    ck_assert_int_eq(ufm_ctl_init(&p, &a), UFM_CTL_OK);
    steps(&p, &a, &st, 0, 2 * UFM_CTL_WARMUP, 0, 0, &oa);
    b = c = d = a;
    /* three stale steps, then a fresh sample told 1, 3 or not at all (the count: 4) */
    steps(&p, &a, &st, 100, 3, 1, 0, &oa);
    b = c = d = a;
    steps(&p, &a, &st, 103, 1, 0, 1, &oa);
    steps(&p, &b, &st, 103, 1, 0, 3, &ob);
    steps(&p, &c, &st, 103, 1, 0, 0, &oc);
    steps(&p, &d, &st, 103, 1, 0, 4, &od);
    ck_assert(oa.x1_hat_s[0] != ob.x1_hat_s[0]);
    ck_assert(ob.x1_hat_s[0] != oc.x1_hat_s[0]);
    ck_assert(memcmp(&c.obs, &d.obs, sizeof c.obs) == 0); /* untold: the 4 steps since */
    /* a gap beyond the cap runs as the cap */
    ufm_ctl_state_t e = a, f = a;
    ufm_ctl_output_t oe, of;
    steps(&p, &e, &st, 104, 1, 0, 100000, &oe);
    steps(&p, &f, &st, 104, 1, 0, UFM_CTL_MAX_SKIP, &of);
    ck_assert(memcmp(&e.obs, &f.obs, sizeof e.obs) == 0);
    ck_assert(memcmp(&oe.x2_hat_next, &of.x2_hat_next, sizeof oe.x2_hat_next) == 0);
}
END_TEST

START_TEST(test_next_rates_one_period_on)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    ufm_ctl_state_t x;
    ufm_slow_terms_t st;
    ufm_ctl_output_t out;
    ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
    const fx_arm_t arm = fx_arm_nominal();
    for (int k = 0; k < 300; ++k) {
        const double th[2] = {0.4 + 0.1 * sin(0.01 * k), 0.3 - 0.05 * sin(0.02 * k)}, zero[2] = {0.0, 0.0};
        fx_slow_terms(&arm, th, zero, &st);
        st.F_theta[0] = 0.3; /* every term of the model's acceleration present */
        st.F_theta[1] = -0.2;
        ufm_ctl_input_t in = {.t = k * p.dt, .theta = {th[0], th[1]}, .slow = &st, .delay.sample_gap = 1,
                              .delay.applied_lag = 0};
        ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
        ck_assert_int_eq(out.horizon, 0);
        double Minv[2][2], rhs[2], u[2];
        ck_assert_int_eq(ufm_inv2(st.M_thth, Minv, 1e-12), 0);
        for (int i = 0; i < 2; ++i)
            rhs[i] = -st.C_r[i] + out.tau[i] + st.F_theta[i];
        ufm_mul2(Minv, rhs, u);
        ufm_hosm_gains_t g;
        ufm_hosm_gains(ufm_obs_L(&p.obs, in.t - x.t_primed), &g);
        const ufm_hosm_limits_t lim = {p.obs.x2_max, p.obs.x3_max};
        for (int i = 0; i < 2; ++i) {
            ufm_hosm_t z = {out.x1_hat[i], out.x2_hat[i], out.x3_hat[i]};
            ufm_hosm_step(&g, &lim, &z, p.dt, th[i], u[i]);
            ck_assert_msg(fabs(out.x2_hat_next[i] - z.z1) <= 1e-12 * (1 + fabs(z.z1)), "step %d joint %d: %.15g vs %.15g", k,
                          i + 1, out.x2_hat_next[i], z.z1);
        }
    }
}
END_TEST

START_TEST(test_history_slots)
{
    ufm_ctl_state_t x;
    memset(&x, 0, sizeof x);
    x.n_hist = 3;
    ck_assert_int_eq(ufm_hist_slot(&x, 0), 0);
    ck_assert_int_eq(ufm_hist_slot(&x, 2), 2);
    ck_assert_int_eq(ufm_hist_slot(&x, 3), -1); /* older than any step since init */
    ck_assert_int_eq(ufm_hist_slot(&x, 1000), -1);
    x.n_hist = UFM_CTL_HIST;
    ck_assert_int_eq(ufm_hist_slot(&x, UFM_CTL_HIST - 1), UFM_CTL_HIST - 1);
    ck_assert_int_eq(ufm_hist_slot(&x, UFM_CTL_HIST + 5), UFM_CTL_HIST - 1); /* the oldest kept */
    const double none[2] = {7.0, 8.0};
    x.n_hist = 1;
    x.u_hist[0][0] = 1.0;
    ck_assert(ufm_u_of_age(&x, 0, none) == x.u_hist[0]);
    ck_assert(ufm_u_of_age(&x, 1, none) == none);
    /* eq. (46)'s L through the acquisition */
    const ufm_ctl_obs_params_t o = {.L = 10.0, .k_acq = 3.0, .t_acq = 0.5};
    ck_assert_double_eq_tol(ufm_obs_L(&o, 0.0), 30.0, 1e-12);
    ck_assert_double_eq_tol(ufm_obs_L(&o, -1.0), 30.0, 1e-12);
    ck_assert_double_eq_tol(ufm_obs_L(&o, 0.25), 20.0, 1e-12);
    ck_assert_double_eq(ufm_obs_L(&o, 0.5), 10.0);
    const ufm_ctl_obs_params_t none_acq = {.L = 10.0, .k_acq = 3.0, .t_acq = 0.0};
    ck_assert_double_eq(ufm_obs_L(&none_acq, 0.0), 10.0);
    /* through a run: the history fills up to its size and stays there; the first step's echo
     * (a sample that only seeds the observer) is not taken into the window of shifts */
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    ufm_ctl_state_t s;
    ck_assert_int_eq(ufm_ctl_init(&p, &s), UFM_CTL_OK);
    const fx_arm_t arm = fx_arm_nominal();
    const double th[2] = {0.4, 0.3}, zero[2] = {0.0, 0.0};
    ufm_slow_terms_t st;
    fx_slow_terms(&arm, th, zero, &st);
    ufm_ctl_output_t out;
    for (int k = 0; k < UFM_CTL_HIST + 10; ++k) {
        ufm_ctl_input_t in = {.t = k * p.dt, .theta = {th[0], th[1]}, .slow = &st, .delay.sample_gap = 1,
                              .delay.applied_lag = 0, .delay.echo_shift = 7};
        ck_assert_int_eq(ufm_ctl_step(&p, &s, &in, &out), UFM_CTL_OK);
        if (k == 0)
            ck_assert_int_eq(s.n_shifts, 0);
        ck_assert_int_eq(s.n_hist, k + 1 < UFM_CTL_HIST ? k + 1 : UFM_CTL_HIST);
    }
    /* an echo the window does not take: none (-1), or one UFM_CTL_LAG_MAX or more steps old */
    const int n0 = s.n_shifts, next0 = s.shift_next;
    const int lags[] = {-1, UFM_CTL_LAG_MAX, UFM_CTL_LAG_MAX + 4};
    for (size_t i = 0; i < sizeof lags / sizeof *lags; ++i) {
        ufm_ctl_input_t in = {.t = 1.0 + (double)i * p.dt, .theta = {th[0], th[1]}, .slow = &st,
                              .delay.sample_gap = 1, .delay.applied_lag = lags[i], .delay.echo_shift = 7};
        ck_assert_int_eq(ufm_ctl_step(&p, &s, &in, &out), UFM_CTL_OK);
        ck_assert_int_eq(s.n_shifts, n0);
        ck_assert_int_eq(s.shift_next, next0);
    }
    /* an echo shifted below the usual one by more than its lag: the usual age is not negative */
    for (int k = 0; k < 3; ++k) {
        ufm_ctl_input_t in = {.t = 2.0 + k * p.dt, .theta = {th[0], th[1]}, .slow = &st, .delay.sample_gap = 1,
                              .delay.applied_lag = 0, .delay.echo_shift = 3};
        ck_assert_int_eq(ufm_ctl_step(&p, &s, &in, &out), UFM_CTL_OK);
        ck_assert_int_ge(s.base, 0);
        ck_assert_int_eq(s.lag, 0); /* the echo says: the last step's own command */
    }
}
END_TEST

/* The loop's delays for the slow observer (predictor.c), case by case, worked by hand:
 * the usual shift is the commonest of the window, the larger on a tie; base = the echo's lag
 * less (usual - this shift), at least 0; without an echo the lag is base less the skipped
 * releases (the plant held the newest command over them); a stale sample changes nothing. */
static void delays_state(ufm_ctl_params_t *p, ufm_ctl_state_t *n)
{
    fx_params(p, UFM_CTL_ANFSMC);
    ck_assert_int_eq(ufm_ctl_init(p, n), UFM_CTL_OK);
    n->primed = 1;
    n->corrected = UFM_CTL_WARMUP;
}

static void echo_step(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, ufm_step_t *w, int skipped, int lag, long long shift,
                      int stale)
{
    ufm_ctl_input_t in;
    memset(&in, 0, sizeof in);
    in.theta_stale = stale;
    in.delay = (ufm_ctl_delay_t){skipped, 1, lag, shift};
    ufm_step_delays(p, n, &in, w);
}

START_TEST(test_step_delays)
{
    ufm_ctl_params_t p;
    ufm_ctl_state_t n;
    ufm_step_t w;
    /* steady: ten echoes of shift 100, lag 2 */
    delays_state(&p, &n);
    for (int k = 0; k < 10; ++k)
        echo_step(&p, &n, &w, 0, 2, 100, 0);
    ck_assert_int_eq(n.n_shifts, 10);
    ck_assert_int_eq(n.base, 2);
    ck_assert_int_eq(n.lag, 2);
    ck_assert_int_eq(w.held_j, 0);
    ck_assert_int_eq(w.periods, 1);
    ck_assert_int_eq(n.unsteady, 0); /* every shift the same since init */
    echo_step(&p, &n, &w, 0, 2, 100, 0);
    ck_assert_int_eq(n.unsteady, 0); /* and stays 0 */
    /* the usual shift LAG_MAX above this one (twice, this once): base = lag + LAG_MAX */
    delays_state(&p, &n);
    echo_step(&p, &n, &w, 0, 2, 100 + UFM_CTL_LAG_MAX, 0);
    echo_step(&p, &n, &w, 0, 2, 100 + UFM_CTL_LAG_MAX, 0);
    echo_step(&p, &n, &w, 0, 2, 100, 0);
    ck_assert_int_eq(n.base, 2 + UFM_CTL_LAG_MAX);
    /* ... with lag 15: base 31, the oldest command the history holds (UFM_CTL_HIST - 1) */
    echo_step(&p, &n, &w, 0, 15, 100, 0);
    ck_assert_int_eq(n.base, UFM_CTL_HIST - 1);
    /* one shift further off than the echo's range is not counted: the usual one is this */
    delays_state(&p, &n);
    echo_step(&p, &n, &w, 0, 2, 101 + UFM_CTL_LAG_MAX, 0);
    echo_step(&p, &n, &w, 0, 2, 101 + UFM_CTL_LAG_MAX, 0);
    echo_step(&p, &n, &w, 0, 2, 100, 0);
    ck_assert_int_eq(n.base, 2);
    /* a tie between shifts 84 and 100 (LAG_MAX apart): the larger, this one; base = lag */
    delays_state(&p, &n);
    echo_step(&p, &n, &w, 0, 2, 100 - UFM_CTL_LAG_MAX, 0);
    echo_step(&p, &n, &w, 0, 2, 100, 0);
    ck_assert_int_eq(n.base, 2);
    ck_assert_int_eq(n.unsteady, UFM_CTL_STEADY_MIN);
    /* usual 84 (LAG_MAX below) three times, this one 100 with lag 5: base 5 - 16, at least 0 */
    delays_state(&p, &n);
    for (int k = 0; k < 3; ++k)
        echo_step(&p, &n, &w, 0, 5, 100 - UFM_CTL_LAG_MAX, 0);
    echo_step(&p, &n, &w, 0, 5, 100, 0);
    ck_assert_int_eq(n.base, 0);
    /* usual 99 twice, this one 100 with lag 0: base 0 - 1, at least 0 */
    delays_state(&p, &n);
    echo_step(&p, &n, &w, 0, 0, 99, 0);
    echo_step(&p, &n, &w, 0, 0, 99, 0);
    echo_step(&p, &n, &w, 0, 0, 100, 0);
    ck_assert_int_eq(n.base, 0);
    ck_assert_int_eq(n.lag, 0);
    ck_assert_int_eq(w.held_j, 0);
    /* usual 100, this one 103 with lag 5: three periods late, base 2, held 3 periods */
    delays_state(&p, &n);
    for (int k = 0; k < 5; ++k)
        echo_step(&p, &n, &w, 0, 5, 100, 0);
    echo_step(&p, &n, &w, 0, 5, 103, 0);
    ck_assert_int_eq(n.base, 2);
    ck_assert_int_eq(n.lag, 5);
    ck_assert_int_eq(w.held_j, 3);
    /* three releases skipped, no echo: the lag is base 5 less 3; the window restarts */
    delays_state(&p, &n);
    for (int k = 0; k < 5; ++k)
        echo_step(&p, &n, &w, 0, 5, 100, 0);
    echo_step(&p, &n, &w, 3, -1, 0, 0);
    ck_assert_int_eq(w.periods, 4);
    ck_assert_int_eq(n.n_shifts, 0);
    ck_assert_int_eq(n.base, 5);
    ck_assert_int_eq(n.lag, 2);
    ck_assert_int_eq(w.held_j, -3);
    ck_assert_int_eq(n.unsteady, UFM_CTL_STEADY_MIN);
    /* skipped releases beyond UFM_CTL_MAX_SKIP count as that many */
    echo_step(&p, &n, &w, 100, -1, 0, 0);
    ck_assert_int_eq(w.periods, 1 + UFM_CTL_MAX_SKIP);
    /* a stale sample: the window, base and lag as they were */
    delays_state(&p, &n);
    for (int k = 0; k < 5; ++k)
        echo_step(&p, &n, &w, 0, 2, 100, 0);
    const ufm_ctl_state_t before = n;
    echo_step(&p, &n, &w, 0, 7, 130, 1);
    ck_assert_int_eq(n.n_shifts, before.n_shifts);
    ck_assert_int_eq(n.shift_next, before.shift_next);
    ck_assert_int_eq(n.base, before.base);
    ck_assert_int_eq(n.lag, before.lag);
    ck_assert_int_eq(n.since, before.since + 1);
}
END_TEST

/* The told sample gap rules over the cycles counted since the last sample (observer.c): a
 * sample that came 2 cycles after the one before but is told 1 period after it runs the
 * observer over 1 period; told 0 (not known) the cycles count. */
static ufm_ctl_state_t after_a_stale_cycle(int told_gap)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    ufm_ctl_state_t x;
    ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
    const fx_arm_t arm = fx_arm_nominal();
    const ufm_ref_t ref = {{3.0, 0.3}, {0.0, 0.0}, {0.0, 0.0}};
    for (int k = 0; k < 4; ++k) {
        const double th[2] = {3.01 + 0.002 * k, 0.29 - 0.001 * k}, dth[2] = {0.0, 0.0};
        ufm_slow_terms_t st;
        fx_slow_terms(&arm, th, dth, &st);
        ufm_ctl_input_t in;
        memset(&in, 0, sizeof in);
        in.t = k * p.dt;
        in.slow = &st;
        in.ref = &ref;
        in.theta[0] = th[0];
        in.theta[1] = th[1];
        in.theta_stale = k == 2;
        in.delay = (ufm_ctl_delay_t){0, k == 3 ? told_gap : 1, -1, 0};
        ufm_ctl_output_t out;
        ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    }
    return x;
}

START_TEST(test_told_gap_rules)
{
    const ufm_ctl_state_t one = after_a_stale_cycle(1), two = after_a_stale_cycle(2), unknown = after_a_stale_cycle(0);
    for (int i = 0; i < 2; ++i) {
        ck_assert(one.obs[i].z0 != two.obs[i].z0 || one.obs[i].z1 != two.obs[i].z1);
        ck_assert(unknown.obs[i].z0 == two.obs[i].z0 && unknown.obs[i].z1 == two.obs[i].z1 &&
                  unknown.obs[i].z2 == two.obs[i].z2);
    }
}
END_TEST

/* The command that acted over each period back from the sample (observer.c): r = 0 and the
 * held_j periods before it the echo's (lag), older ones base + r, less the releases the plant
 * held the newest command over (periods - 1), at least 0. Worked by hand. */
START_TEST(test_age_before_sample)
{
    ufm_ctl_state_t n;
    ufm_step_t w;
    memset(&n, 0, sizeof n);
    memset(&w, 0, sizeof w);
    n.lag = 3;
    n.base = 2;
    w.periods = 1;
    w.held_j = 2; /* the echo two periods older than usual */
    const int want1[] = {3, 3, 3, 5, 6};
    for (int r = 0; r < 5; ++r)
        ck_assert_msg(ufm_age_before_sample(&n, &w, r) == want1[r], "held 2: r %d: %d, want %d", r,
                      ufm_age_before_sample(&n, &w, r), want1[r]);
    n.lag = 1;
    n.base = 1;
    w.periods = 3; /* two releases skipped */
    w.held_j = 0;
    const int want2[] = {1, 0, 1, 2, 3};
    for (int r = 0; r < 5; ++r)
        ck_assert_msg(ufm_age_before_sample(&n, &w, r) == want2[r], "2 skipped: r %d: %d, want %d", r,
                      ufm_age_before_sample(&n, &w, r), want2[r]);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("ctl_loss");
    TCase *tc = tcase_create("loss");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_predict_is_the_model_step);
    tcase_add_test(tc, test_random_losses);
    tcase_add_test(tc, test_every_other_sample);
    tcase_add_test(tc, test_bursts);
    tcase_add_test(tc, test_skipped_periods);
    tcase_add_test(tc, test_warmup);
    tcase_add_test(tc, test_sample_gap_told);
    tcase_add_test(tc, test_next_rates_one_period_on);
    tcase_add_test(tc, test_history_slots);
    tcase_add_test(tc, test_step_delays);
    tcase_add_test(tc, test_told_gap_rules);
    tcase_add_test(tc, test_age_before_sample);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
