/* Every law on the closed-form rigid two-link arm (carrier fixed, 1 kHz, RK4 plant at 10 kHz):
 * plant masses 5 % (tip 10 %) above the model's, a joint torque disturbance (5 sin t, 3 cos 2t) N m,
 * uniform seeded encoder noise of +-0.006 rad, start at theta_d(0) + (pi/12, pi/12) at rest.
 * Each law must track the circle within the bounds below (stated from the measured figures with
 * margin); the 1500 N m limit may only be met in the reaching phase (t < 0.3 s), and the torque
 * chatter (RMS change per step) of every law but NFSMC must stay below 60 N m. */
#include <check.h>
#include <math.h>
#include <stdio.h>

#include "fixture.h"
#include "step.h" /* the private acquisition schedule, ufm_obs_L */
#include "ufm_check.h"

static const double TWO_PI = 6.283185307179586;

/* Bounds per law: RMS joint error on [0.3, 2 pi] [rad], max |e| on [1, 2 pi] [rad],
 * RMS tip error [m]. */
typedef struct {
    double rmse, max_late, rmse_xy;
} bound_t;

static const bound_t k_bounds[UFM_CTL_N_LAWS] = {
    [UFM_CTL_ANFSMC] = {0.004, 0.010, 0.006},
    [UFM_CTL_NFTSMC] = {0.015, 0.040, 0.020},
    [UFM_CTL_IFTSMC] = {0.015, 0.015, 0.012},
    [UFM_CTL_NFSMC] = {0.010, 0.010, 0.012},
    [UFM_CTL_CTPD] = {0.010, 0.015, 0.010}, /* measured 0.0074, 0.0094, 0.0051 at Kp 400, Kd 40 */
};

static fx_run_t run_law(int law, double noise, double dist, double mass_err)
{
    ufm_ctl_params_t p;
    fx_params(&p, law);
    char msg[256];
    ck_assert_msg(ufm_ctl_params_validate(&p, msg, sizeof msg) == UFM_CTL_OK, "%s", msg);
    fx_opts_t o = {.T = TWO_PI, .noise = noise, .seed = 12345, .dist_amp = dist,
                   .mass_err = mass_err};
    return fx_run(&p, &o);
}

START_TEST(test_law_tracks)
{
    const int law = _i;
    fx_run_t r = run_law(law, 0.006, 5.0, 0.05);
    printf("%-7s noisy: rmse = (%.5f, %.5f) rad, max|e|[1,2pi] = (%.5f, %.5f) rad, "
           "rmse_xy = %.5f m, peak tau = (%.0f, %.0f) N m, dtau_rms = %.2f N m, K1 max %.2f "
           "end (%.2f, %.2f), |w| max %.1f, sat steps %d (last at %.3f s)\n",
           ufm_ctl_law_name(law), r.rmse[0], r.rmse[1], r.max_late[0], r.max_late[1], r.rmse_xy,
           r.tau_peak[0], r.tau_peak[1], r.dtau_rms, r.K1_max, r.K1_end[0], r.K1_end[1],
           r.w_max_abs, r.sat_steps, r.t_last_sat);
    fflush(stdout);
    ck_assert_int_eq(r.status, 0);
    const bound_t b = k_bounds[law];
    for (int i = 0; i < 2; ++i) {
        ck_assert_double_lt(r.rmse[i], b.rmse);
        ck_assert_double_lt(r.max_late[i], b.max_late);
    }
    ck_assert_double_lt(r.rmse_xy, b.rmse_xy);
    ck_assert_int_eq(r.sat_steps_late, 0);
    if (law != UFM_CTL_NFSMC)
        ck_assert_double_lt(r.dtau_rms, 60.0);
}
END_TEST

START_TEST(test_law_tracks_clean)
{
    const int law = _i;
    fx_run_t r = run_law(law, 0.0, 5.0, 0.05);
    printf("%-7s clean: rmse = (%.6f, %.6f) rad, max|e|[1,2pi] = (%.6f, %.6f) rad, "
           "rmse_xy = %.6f m, peak tau = (%.0f, %.0f) N m\n",
           ufm_ctl_law_name(law), r.rmse[0], r.rmse[1], r.max_late[0], r.max_late[1], r.rmse_xy,
           r.tau_peak[0], r.tau_peak[1]);
    fflush(stdout);
    ck_assert_int_eq(r.status, 0);
    /* without noise the only floor is the observer's O(L tau^2) and the disturbance rate */
    ck_assert_double_lt(fmax(r.max_late[0], r.max_late[1]), 1e-3);
}
END_TEST

/* The alternative the parameters offer, e from the raw encoder (the paper's e = x1 - x1d): noise
 * in s of C1 K_b 0.006 = 0.17 rad/s, far above alpha_a, so K1 climbs and the torque chatters.
 * Asserted: it still tracks (bounded), and K1 ends well above the filtered run's. */
START_TEST(test_anfsmc_raw_encoder)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    fx_opts_t o = {.T = TWO_PI, .noise = 0.006, .seed = 12345, .dist_amp = 5.0, .mass_err = 0.05};
    const fx_run_t f = fx_run(&p, &o);
    p.obs.e_from_x1_hat = 0;
    const fx_run_t r = fx_run(&p, &o);
    printf("ANFSMC, e from the raw encoder: rmse = (%.5f, %.5f) rad, dtau_rms = %.1f N m, K1 max "
           "%.1f, sat steps %d; from x1_hat: dtau_rms = %.1f N m, K1 max %.1f\n",
           r.rmse[0], r.rmse[1], r.dtau_rms, r.K1_max, r.sat_steps, f.dtau_rms, f.K1_max);
    fflush(stdout);
    ck_assert_int_eq(r.status, 0);
    ck_assert_double_lt(fmax(r.rmse[0], r.rmse[1]), 0.01);
    ck_assert_double_gt(r.K1_max, 2.0 * f.K1_max);
}
END_TEST

/* The observer's acquisition gain (obs.k_acq, obs.t_acq): k_acq L at priming, linear to L at
 * t_acq, L after, counted from the priming step's time (a restart acquires again). */
START_TEST(test_acquisition_schedule)
{
    const ufm_ctl_obs_params_t o = {.L = 2.0, .k_acq = 11.0, .t_acq = 0.4, .x2_max = 1, .x3_max = 1};
    ck_assert_double_eq_tol(ufm_obs_L(&o, 0.0), 22.0, 1e-12);
    ck_assert_double_eq_tol(ufm_obs_L(&o, -1.0), 22.0, 1e-12);
    ck_assert_double_eq_tol(ufm_obs_L(&o, 0.1), 2.0 * (1.0 + 10.0 * 0.75), 1e-12);
    ck_assert_double_eq_tol(ufm_obs_L(&o, 0.3999), 2.0 * (1.0 + 10.0 * 0.00025), 1e-9);
    ck_assert_double_eq(ufm_obs_L(&o, 0.4), 2.0);
    ck_assert_double_eq(ufm_obs_L(&o, 7.0), 2.0);
    const ufm_ctl_obs_params_t off = {.L = 2.0, .k_acq = 11.0, .t_acq = 0.0, .x2_max = 1, .x3_max = 1};
    ck_assert_double_eq(ufm_obs_L(&off, 0.0), 2.0);
    /* the schedule's clock starts at the priming step's time */
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    ufm_ctl_state_t x;
    ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
    const fx_arm_t a = fx_arm_nominal();
    const double th[2] = {-2.0, 1.0}, dth[2] = {0.0, 0.0};
    ufm_slow_terms_t st;
    fx_slow_terms(&a, th, dth, &st);
    ufm_ctl_input_t in = {.t = 2.5, .theta = {th[0], th[1]}, .slow = &st};
    in.delay.applied_lag = -1;
    ufm_ctl_output_t out;
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    ck_assert_double_eq(x.t_primed, 2.5);
}
END_TEST

/* On a plant heavier than the model (rods 1.25x, tip 1.5x) the reaching phase moves the lumped
 * disturbance faster than L lets x3_hat follow; a higher gain while it lasts (15 L over 0.5 s)
 * must cut the tracking error, most of which the transient makes, and leave the error after it
 * as it was. Measured: rmse_xy 0.0167 m without, 0.0037 m with; max |e| after 1.5 s 0.0027-0.0035
 * rad either way. */
START_TEST(test_acquisition_heavy)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    /* the robust tuning's set before the acquisition was searched (docs/robustness.md) */
    p.anfsmc.C1[0] = p.anfsmc.C1[1] = 12.89;
    p.anfsmc.C2[0] = p.anfsmc.C2[1] = 13.86;
    p.anfsmc.sigma = 0.3481;
    p.anfsmc.Gamma3 = 1.92;
    p.sta.K1_0 = 17.35;
    p.sta.k1 = 13.4;
    p.sta.alpha_a = 0.006587;
    p.obs.L = 19.5;
    fx_opts_t o = {.T = 3.0, .noise = 0.006, .seed = 12345, .dist_amp = 5.0, .mass_err = 0.25, .late_from = 1.5};
    const fx_run_t off = fx_run(&p, &o);
    p.obs.k_acq = 15.0;
    p.obs.t_acq = 0.5;
    const fx_run_t on = fx_run(&p, &o);
    printf("acquisition, plant 1.25x heavier: rmse_xy %.5f m without, %.5f m with; max|e| after 1.5 s (%.5f, "
           "%.5f), (%.5f, %.5f) rad; dtau_rms %.1f, %.1f N m\n",
           off.rmse_xy, on.rmse_xy, off.max_late[0], off.max_late[1], on.max_late[0], on.max_late[1],
           off.dtau_rms, on.dtau_rms);
    fflush(stdout);
    ck_assert_int_eq(off.status, 0);
    ck_assert_int_eq(on.status, 0);
    ck_assert_double_lt(on.rmse_xy, 0.4 * off.rmse_xy);
    for (int i = 0; i < 2; ++i)
        ck_assert_double_lt(on.max_late[i], 1.5 * fmax(off.max_late[0], off.max_late[1]));
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("ctl_laws");
    TCase *tc = tcase_create("laws");
    tcase_set_timeout(tc, 60);
    tcase_add_loop_test(tc, test_law_tracks, 0, UFM_CTL_N_LAWS);
    tcase_add_loop_test(tc, test_law_tracks_clean, 0, UFM_CTL_N_LAWS);
    tcase_add_test(tc, test_anfsmc_raw_encoder);
    tcase_add_test(tc, test_acquisition_schedule);
    tcase_add_test(tc, test_acquisition_heavy);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ufm_check_run(suite(), CK_NORMAL, CK_FORK_GETENV);
}
