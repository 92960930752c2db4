/* The plant's echo (ufm_ctl_input_t.applied_lag): which command acted over the last period. On
 * the closed-form arm of test_ctl_laws (noise +-0.006 rad, mass errors, disturbance), ANFSMC at
 * 1 kHz, with the plant applying each command 0 or 1 periods after its step (lockstep, real
 * time) and losing some on the way (it keeps applying the last one it got):
 *   - a steady lag, nothing lost: the echo changes nothing, bit for bit (the estimate runs the
 *     lag ahead of the encoders, as without the echo);
 *   - the usual lag is the commonest echo; an echo off it corrects the estimate by the open-loop
 *     error of one period under the other torque (checked against the formula);
 *   - commands lost at random and in bursts of 5 and 15: told, the observer stays as close to
 *     the arm and tracking as close to the reference as without losses. This arm's torques
 *     change slowly, so the untold runs (printed) differ little; on the AMM plant, whose reaching
 *     phase changes the command by 1000 N m in 5 ms, they do (closed_loop_command_loss).
 * The figures are printed; the bounds are the measured ones with margin. */
#include <check.h>
#include <math.h>
#include <stdio.h>

#include "fixture.h"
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

START_TEST(test_steady_lag_changes_nothing)
{
    for (int lag = 0; lag <= 1; ++lag) {
        const fx_run_t told = run(lag, 0.0, 1, 1), untold = run(lag, 0.0, 1, 0);
        ck_assert_double_eq(told.rmse_xy, untold.rmse_xy);
        ck_assert_double_eq(told.x1_err_max, untold.x1_err_max);
    }
}
END_TEST

/* By hand: echoes at lag 1 with samples 0-2 periods late change nothing; then one 2 above the
 * usual shift (the plant held an older command) corrects by the formula. */
START_TEST(test_correction_formula)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    ufm_ctl_state_t x;
    ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
    const fx_arm_t arm = fx_arm_nominal();
    const double zero[2] = {0.0, 0.0};
    ufm_slow_terms_t st;
    ufm_ctl_output_t out;
    /* on the reference but for a small offset: the torque is not saturated and changes */
    double th[2];
    ufm_ctl_ref_t ref;
    for (int k = 0; k < 40; ++k) {
        ufm_ctl_reference(&p.ref, k * p.dt, &ref);
        th[0] = ref.theta[0] + 0.01 * sin(300.0 * k * p.dt);
        th[1] = ref.theta[1] - 0.01;
        fx_slow_terms(&arm, th, zero, &st);
        /* lag 1, the samples 0-2 periods late (the age moves, the shift does not) */
        const int late = k % 3;
        const ufm_ctl_input_t in = {.t = k * p.dt, .theta = {th[0], th[1]}, .slow = &st,
                                    .applied_lag = k < 3 ? -1 : 1 + late, .echo_shift = 2};
        ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
        ck_assert_double_eq(out.echo_du[0], 0.0);
        ck_assert_double_eq(out.echo_du[1], 0.0);
        if (k >= 3)
            ck_assert_int_eq(out.lag, 1 + late);
    }
    ufm_ctl_state_t a = x, b = x;
    ufm_ctl_output_t oa, ob;
    fx_slow_terms(&arm, th, zero, &st);
    ufm_ctl_input_t in = {.t = 40 * p.dt, .theta = {th[0], th[1]}, .slow = &st, .applied_lag = 1, .echo_shift = 2};
    ck_assert_int_eq(ufm_ctl_step(&p, &a, &in, &oa), UFM_CTL_OK);
    ck_assert_double_eq(oa.echo_du[0], 0.0);
    /* the plant held the command two before the usual one for that period */
    in.applied_lag = 3;
    in.echo_shift = 4;
    ck_assert_int_eq(ufm_ctl_step(&p, &b, &in, &ob), UFM_CTL_OK);
    ck_assert_int_eq(ob.lag, 1);
    double M[2][2], Minv[2][2];
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
            M[i][j] = st.M_thth[i][j];
    const double det = M[0][0] * M[1][1] - M[0][1] * M[1][0];
    Minv[0][0] = M[1][1] / det, Minv[0][1] = -M[0][1] / det, Minv[1][0] = -M[1][0] / det, Minv[1][1] = M[0][0] / det;
    const double dt = p.dt;
    for (int i = 0; i < 2; ++i) {
        double du = 0.0;
        for (int j = 0; j < 2; ++j)
            du += Minv[i][j] * (x.tau_hist[3][j] - x.tau_hist[1][j]);
        ck_assert_double_eq_tol(ob.echo_du[i], du, 1e-9 * (1.0 + fabs(du)));
        /* the prior this step used: z0 + dt^2 (d + 1/2) du, z1 + dt du with d = 1 */
        ck_assert_double_eq_tol(ob.x1_hat[i] - oa.x1_hat[i], 1.5 * dt * dt * du, 1e-12);
        ck_assert_double_eq_tol(ob.x2_hat[i] - oa.x2_hat[i], dt * du, 1e-12);
    }
    ck_assert_double_gt(fabs(ob.echo_du[0]) + fabs(ob.echo_du[1]), 0.0);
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
            (void)untold; /* printed: this arm's torques change slowly, so it tells them apart
                             little; closed_loop_command_loss does, on the AMM plant */
        }
    }
}
END_TEST

int main(void)
{
    Suite *s = suite_create("ctl_echo");
    TCase *tc = tcase_create("echo");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_steady_lag_changes_nothing);
    tcase_add_test(tc, test_correction_formula);
    tcase_add_test(tc, test_lost_commands);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
