/* The plant's echo (ufm_ctl_input_t.applied_lag): which command acted over the last period. On
 * the closed-form arm of test_ctl_laws (noise +-0.006 rad, mass errors, disturbance), ANFSMC at
 * 1 kHz, with the plant applying each command 0 or 1 periods after its step (lockstep, real
 * time) and losing some on the way (it keeps applying the last one it got):
 *   - a steady lag, nothing lost: in lockstep the echo changes nothing, bit for bit; one period
 *     behind, the estimate predicted over the delay tracks within 1.2x of lockstep;
 *   - by hand: the observer at the sample's time propagated with the echo's command, the usual
 *     one for a period no echo covered, and the law's estimate predicted from there over the
 *     commands on their way, through a held command, a late sample and the one after it, and
 *     releases the process skipped;
 *   - commands lost at random and in bursts of 5 and 15: told, the observer stays as close to
 *     the arm and tracking as close to the reference as without losses. This arm's torques
 *     change slowly, so the untold runs differ little (asserted: they differ, and stay near); on
 *     the AMM plant, whose reaching phase changes the command by 1000 N m in 5 ms, they differ
 *     by more (closed_loop_command_loss).
 * The figures are printed; the bounds are the measured ones with margin. */
#include <check.h>
#include <math.h>
#include <stdio.h>

#include "fixture.h"
#include "ufm/ctl/hosm.h"
#include "ufm_check.h"

static const double TWO_PI = 6.283185307179586;

static fx_run_t run(int lag, double loss, int burst, int echo)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    fx_opts_t o = {.T = TWO_PI, .noise = 0.006, .seed = 12345, .dist_amp = 5.0, .mass_err = 0.05,
                   .cmd_lag = lag, .cmd_loss = loss, .cmd_burst = burst, .echo = echo};
    fx_run_t r = fx_run(&p, &o);
    printf("lag %d, commands lost %4.1f %% x %2d (%4d lost), %-7s rmse = (%.5f, %.5f) rad, "
           "rmse_xy = %.5f m, max |x1_hat - theta| %.4f rad\n", lag, loss * 100, burst, r.cmd_lost,
           echo ? "told:" : "untold:", r.rmse[0], r.rmse[1], r.rmse_xy, r.x1_err_max);
    fflush(stdout);
    ck_assert_int_eq(r.status, 0);
    return r;
}

START_TEST(test_steady_lag)
{
    const fx_run_t told0 = run(0, 0.0, 1, 1), untold0 = run(0, 0.0, 1, 0);
    /* lockstep: the usual command is the last one, so the echo changes nothing, bit for bit */
    ck_assert_double_eq(told0.rmse_xy, untold0.rmse_xy);
    ck_assert_double_eq(told0.x1_err_max, untold0.x1_err_max);
    /* one period behind: predicted over it, the law tracks as it does in lockstep */
    const fx_run_t told1 = run(1, 0.0, 1, 1);
    ck_assert_double_lt(told1.rmse_xy, 1.2 * told0.rmse_xy);
}
END_TEST

/* Periods by hand from z: the first corrected by the sample f, the rest the model alone, each
 * under the command of the given age in x0's history. */
static void walk(const ufm_ctl_params_t *p, const ufm_ctl_state_t *x0, int i, ufm_hosm_t *z, double f,
                 const int *ages, int n)
{
    ufm_hosm_gains_t g;
    ufm_hosm_gains(p->obs.L, &g);
    const ufm_hosm_limits_t lim = {p->obs.x2_max, p->obs.x3_max};
    for (int j = 0; j < n; ++j) {
        if (j == 0)
            ufm_hosm_step(&g, &lim, z, p->dt, f, x0->u_hist[ages[j]][i]);
        else
            ufm_hosm_predict(&lim, z, p->dt, x0->u_hist[ages[j]][i]);
    }
}

/* By hand, at lag 1 (shift 2): the observer at the sample's time is propagated with the torques
 * that acted - the echo's for the period before the sample, the usual one's for a period no echo
 * covered - and the law's estimate predicted from there up to the period its command acts over. */
START_TEST(test_by_hand)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    ufm_ctl_state_t x;
    ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
    const fx_arm_t arm = fx_arm_nominal();
    const double zero[2] = {0.0, 0.0};
    ufm_slow_terms_t st;
    ufm_ctl_output_t out;
    double th[2];
    ufm_ref_t ref;
    int k = 0;
    for (; k < 40; ++k) { /* near the reference: the torque is not saturated and changes */
        ufm_reference(&p.ref, k * p.dt, &ref);
        th[0] = ref.theta[0] + 0.01 * sin(300.0 * k * p.dt);
        th[1] = ref.theta[1] - 0.01;
        fx_slow_terms(&arm, th, zero, &st);
        const ufm_ctl_input_t in = {.t = k * p.dt, .theta = {th[0], th[1]}, .slow = &st, .delay.sample_gap = 1,
                                    .delay.applied_lag = k < 2 ? -1 : 1, .delay.echo_shift = 2};
        ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    }
    ck_assert_int_eq(out.lag, 1);
    ck_assert_int_eq(out.horizon, 1);

    /* the plant held the command two older than usual over the period before the sample */
    ufm_ctl_state_t x0 = x;
    th[0] += 1e-3;
    ufm_ctl_input_t in = {.t = k * p.dt, .theta = {th[0], th[1]}, .slow = &st, .delay.sample_gap = 1,
                          .delay.applied_lag = 3, .delay.echo_shift = 4};
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    ck_assert_int_eq(out.lag, 3);
    ck_assert_int_eq(out.horizon, 1);
    for (int i = 0; i < 2; ++i) {
        ufm_hosm_t z = x0.obs[i];
        walk(&p, &x0, i, &z, x0.theta_s[i], (const int[]){3}, 1);
        ck_assert_double_eq(out.x1_hat_s[i], z.z0);
        walk(&p, &x0, i, &z, th[i], (const int[]){0}, 1);
        ck_assert_double_eq(out.x1_hat[i], z.z0);
        ck_assert_double_eq(out.x2_hat[i], z.z1);
    }

    /* no sample in the next period (late): predicted one period further */
    ++k;
    x0 = x;
    in = (ufm_ctl_input_t){.t = k * p.dt, .theta = {th[0], th[1]}, .slow = &st, .theta_stale = 1,
                           .delay.applied_lag = -1};
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    ck_assert_int_eq(out.horizon, 2);
    for (int i = 0; i < 2; ++i) {
        ufm_hosm_t z = x0.obs[i];
        walk(&p, &x0, i, &z, x0.theta_s[i], (const int[]){1, 0}, 2);
        ck_assert_double_eq(out.x1_hat[i], z.z0);
    }

    /* it comes with the next one, two periods after the one before: the period it skipped had
     * the usual command (age base + 1), the one before the new sample the echo's */
    ++k;
    x0 = x;
    const double th_new[2] = {th[0] + 2e-3, th[1] - 1e-3};
    in = (ufm_ctl_input_t){.t = k * p.dt, .theta = {th_new[0], th_new[1]}, .slow = &st, .delay.sample_gap = 2,
                           .delay.applied_lag = 1, .delay.echo_shift = 2};
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    ck_assert_int_eq(out.horizon, 1);
    for (int i = 0; i < 2; ++i) {
        ufm_hosm_t z = x0.obs[i];
        walk(&p, &x0, i, &z, x0.theta_s[i], (const int[]){2, 1}, 2);
        ck_assert_double_eq(out.x1_hat_s[i], z.z0);
        walk(&p, &x0, i, &z, th_new[i], (const int[]){0}, 1);
        ck_assert_double_eq(out.x1_hat[i], z.z0);
    }

    /* three releases skipped (no commands): the first period after the last sample had the
     * usual command, the plant held the newest over the rest */
    k += 4;
    x0 = x;
    const double th_skip[2] = {th_new[0] + 4e-3, th_new[1] - 2e-3};
    in = (ufm_ctl_input_t){.t = k * p.dt, .theta = {th_skip[0], th_skip[1]}, .slow = &st, .delay.sample_gap = 4,
                           .delay.skipped = 3, .delay.applied_lag = 0, .delay.echo_shift = 5};
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    ck_assert_int_eq(out.horizon, 1);
    ck_assert_int_eq(out.lag, 0);
    for (int i = 0; i < 2; ++i) {
        ufm_hosm_t z = x0.obs[i];
        walk(&p, &x0, i, &z, x0.theta_s[i], (const int[]){1, 0, 0, 0}, 4);
        ck_assert_double_eq(out.x1_hat_s[i], z.z0);
        walk(&p, &x0, i, &z, th_skip[i], (const int[]){0}, 1);
        ck_assert_double_eq(out.x1_hat[i], z.z0);
    }
}
END_TEST

START_TEST(test_lost_commands)
{
    for (int lag = 0; lag <= 1; ++lag) {
        const fx_run_t clean = run(lag, 0.0, 1, 1);
        const int bursts[3] = {1, 5, 15};
        const double rates[3] = {0.05, 0.02, 0.01};
        for (int b = 0; b < 3; ++b) {
            const fx_run_t told = run(lag, rates[b], bursts[b], 1), untold = run(lag, rates[b], bursts[b], 0);
            ck_assert_int_gt(told.cmd_lost, 100);
            ck_assert_double_lt(told.rmse_xy, 1.5 * clean.rmse_xy);
            ck_assert_double_lt(told.x1_err_max, 1.5 * clean.x1_err_max);
            /* The echo is used: told and untold runs part once commands are lost (without losses
             * they are bit-identical, test_steady_lag). By how much is the AMM plant's to show
             * (closed_loop_command_loss): this arm's torques change slowly. */
            ck_assert(told.rmse_xy != untold.rmse_xy || told.x1_err_max != untold.x1_err_max);
            ck_assert_double_lt(untold.rmse_xy, 1.5 * clean.rmse_xy);
        }
    }
}
END_TEST

int main(void)
{
    Suite *s = suite_create("ctl_echo");
    TCase *tc = tcase_create("echo");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_steady_lag);
    tcase_add_test(tc, test_by_hand);
    tcase_add_test(tc, test_lost_commands);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
