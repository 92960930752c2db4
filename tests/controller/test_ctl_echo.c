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
#include "ufm/ctl/echo.h"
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

/* The bookkeeping itself (ufm/ctl/echo.h), frame by frame: the sample gap from 4-bit counters
 * taken modulo 16 as near the cycles since as the slack allows, the cycles instead where the
 * counters cannot explain them (a repeat, a jump), capped at UFM_CTL_MAX_SKIP; the sample index
 * as the sum of the gaps; the echo's command and its lag; "commands arrive" after two moves. */
START_TEST(test_frame_gaps)
{
    static const struct {
        long long cycle; uint8_t counter; int slack; int gap;
    } seq[] = {
        {10, 3, 2, 1},  /* first frame: gap 1 */
        {11, 4, 2, 1},  /* the next counter, the next cycle */
        {12, 4, 2, 1},  /* the same counter again: the cycles count (1) */
        {15, 7, 2, 3},  /* 3 counters in 3 cycles */
        {16, 15, 2, 1}, /* 8 counters in 1 cycle, beyond the slack: the cycles (1) */
        {16, 1, 1, 1},  /* 2 counters in the same cycle, beyond the slack: at least 1 */
        {18, 4, 2, 3},  /* 3 counters in 2 cycles: within the slack, the counters */
        {28, 5, 8, 17}, /* 1 counter (or 17) in 10 cycles, slack 8: 17 is nearer */
        {38, 6, 2, 10}, /* the same, slack 2: neither fits, the cycles (10) */
        {49, 8, 8, 18}, /* 2 counters (or 18) in 11 cycles, slack 8: 18 is nearer */
        {58, 9, 8, 1},  /* 1 counter (or 17) in 9 cycles, slack 8: a tie, the fewer */
        {158, 10, 2, UFM_CTL_MAX_SKIP}, /* 100 cycles: capped */
    };
    ufm_echo_t e;
    ufm_echo_init(&e, 1);
    long long index = 0;
    for (size_t k = 0; k < sizeof seq / sizeof *seq; ++k) {
        ufm_echo_cycle(&e, 0);
        ufm_echo_frame(&e, seq[k].cycle, seq[k].counter, 0, seq[k].slack);
        ck_assert_msg(e.gap == seq[k].gap, "frame %zu: gap %d, want %d", k, e.gap, seq[k].gap);
        index += seq[k].gap;
        ck_assert_int_eq(e.sample, index);
        ck_assert_int_eq(ufm_echo_delay(&e).sample_gap, seq[k].gap);
    }
}
END_TEST

/* ufm_echo_sample: the gap is the indices' difference, 0 (not known) for the very first. */
START_TEST(test_sample_by_index)
{
    ufm_echo_t e;
    ufm_echo_init(&e, 1);
    ufm_echo_cycle(&e, 0);
    ufm_echo_sample(&e, 7, UFM_ECHO_NONE);
    ck_assert_int_eq(e.gap, 0);
    ck_assert_int_eq(ufm_echo_delay(&e).sample_gap, 0);
    ufm_echo_cycle(&e, 0);
    ufm_echo_sample(&e, 10, UFM_ECHO_NONE);
    ck_assert_int_eq(e.gap, 3);
    ck_assert_int_eq(e.sample, 10);
    ufm_echo_cycle(&e, 0);
    ufm_echo_sample(&e, 11, UFM_ECHO_NONE);
    ck_assert_int_eq(ufm_echo_delay(&e).sample_gap, 1);
}
END_TEST

START_TEST(test_echo_names_the_command)
{
    ufm_echo_t e;
    ufm_echo_init(&e, 1);
    ck_assert_int_eq(e.acted, UFM_ECHO_UNKNOWN);
    /* an echo of any counter before a command was sent names none */
    for (int c = 0; c < 16; ++c) {
        ufm_echo_t none = e;
        ufm_echo_cycle(&none, 0);
        ufm_echo_frame(&none, 1, 0, (uint8_t)c, 2);
        ck_assert_int_eq(none.acted, UFM_ECHO_UNKNOWN);
    }
    for (int i = 0; i < 5; ++i)
        ufm_echo_sent(&e, (uint8_t)(i + 16)); /* counters taken mod 16: 0..4 */
    /* the very first command is command 0, not unknown */
    ufm_echo_t first = e;
    ufm_echo_cycle(&first, 0);
    ufm_echo_frame(&first, 1, 0, 0, 2);
    ck_assert_int_eq(first.acted, 0);
    /* a cycle without a frame: no fresh sample, its gap not known */
    ufm_echo_cycle(&first, 0);
    ck_assert_int_eq(first.fresh, 0);
    ck_assert_int_eq(first.gap, 0);
    ck_assert_int_eq(first.acted, UFM_ECHO_UNKNOWN);
    /* the echo is a 4-bit counter too: its high bits name nothing */
    ufm_echo_t high = e;
    ufm_echo_cycle(&high, 0);
    ufm_echo_frame(&high, 1, 0, 0x12, 2);
    ck_assert_int_eq(high.acted, 2);
    /* the plant says command 2 acted: 3 commands sent after it... */
    ufm_echo_cycle(&e, 0);
    ufm_echo_frame(&e, 1, 0, 2, 2);
    ck_assert_int_eq(e.acted, 2);
    ufm_ctl_delay_t d = ufm_echo_delay(&e);
    ck_assert_int_eq(d.applied_lag, 2); /* 4 is the last: 2 is two steps before it */
    ck_assert_int_eq(d.echo_shift, e.sample - 2);
    /* ... a counter never sent: unknown; an echo that stands still twice: commands do not arrive */
    ufm_echo_cycle(&e, 0);
    ufm_echo_frame(&e, 2, 1, 9, 2);
    ck_assert_int_eq(e.acted, UFM_ECHO_UNKNOWN);
    ck_assert_int_eq(ufm_echo_delay(&e).applied_lag, -1);
    ck_assert_int_eq(e.echo_moves, 2); /* 0 -> 2 -> 9 */
    ck_assert(ufm_echo_commands_arrive(&e));
    ufm_echo_cycle(&e, 0);
    ufm_echo_frame(&e, 3, 2, 9, 2); /* the echo stands still */
    ck_assert_int_eq(e.echo_moves, 0);
    ck_assert(!ufm_echo_commands_arrive(&e));
    ufm_echo_cycle(&e, 0);
    ufm_echo_frame(&e, 4, 3, 10, 2);
    ck_assert(!ufm_echo_commands_arrive(&e)); /* one move is not yet two */
    ufm_echo_cycle(&e, 0);
    ufm_echo_frame(&e, 5, 4, 11, 2);
    ck_assert(ufm_echo_commands_arrive(&e));
    /* use_echo 0: every echo unknown */
    ufm_echo_t off;
    ufm_echo_init(&off, 0);
    ufm_echo_sent(&off, 0);
    ufm_echo_cycle(&off, 3);
    ufm_echo_frame(&off, 1, 0, 0, 2);
    d = ufm_echo_delay(&off);
    ck_assert_int_eq(d.applied_lag, -1);
    ck_assert_int_eq(d.skipped, 3);
    /* a command from before the run counts as the one before the run's first */
    ufm_echo_t r;
    ufm_echo_init(&r, 1);
    for (int i = 0; i < 6; ++i)
        ufm_echo_sent(&r, (uint8_t)i);
    ufm_echo_run(&r); /* the run starts with command 6 */
    ufm_echo_sent(&r, 6);
    ufm_echo_sent(&r, 7);
    ufm_echo_cycle(&r, 0);
    ufm_echo_frame(&r, 1, 0, 1, 2); /* command 1 acted: before the run */
    ck_assert_int_eq(ufm_echo_delay(&r).applied_lag, 7 - 5);
    /* too old: UFM_CTL_LAG_MAX steps or more */
    for (int i = 0; i < UFM_CTL_LAG_MAX - 3; ++i)
        ufm_echo_sent(&r, 0); /* command 5 is now 15 steps old: still known */
    ufm_echo_cycle(&r, 0);
    ufm_echo_frame(&r, 2, 1, 5, 2);
    ck_assert_int_eq(ufm_echo_delay(&r).applied_lag, UFM_CTL_LAG_MAX - 1);
    ufm_echo_sent(&r, 0); /* 16 steps: not any more */
    ufm_echo_cycle(&r, 0);
    ufm_echo_frame(&r, 3, 2, 5, 2);
    ck_assert_int_eq(ufm_echo_delay(&r).applied_lag, -1);
    /* no fresh sample this cycle: nothing known */
    ufm_echo_cycle(&r, 0);
    d = ufm_echo_delay(&r);
    ck_assert_int_eq(d.applied_lag, -1);
    ck_assert_int_eq(d.sample_gap, 0);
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
    tcase_add_test(tc, test_frame_gaps);
    tcase_add_test(tc, test_sample_by_index);
    tcase_add_test(tc, test_echo_names_the_command);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
