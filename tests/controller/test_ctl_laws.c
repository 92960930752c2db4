/* Every law on the closed-form rigid two-link arm (carrier fixed, 1 kHz, RK4 plant at 10 kHz):
 * plant masses 5 % (tip 10 %) above the model's, a joint torque disturbance (5 sin t, 3 cos 2t) N m,
 * uniform seeded encoder noise of +-0.006 rad, start at theta_d(0) + (pi/12, pi/12) at rest.
 * Each law must track the circle within the bounds below (stated from the measured figures with
 * margin); the 1500 N m limit may only be met in the reaching phase (t < 0.3 s), and the torque
 * chatter (RMS change per step) of every law but NFSMC must stay below 60 N m. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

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
    const ufm_ctl_obs_params_t brief = {.L = 2.0, .k_acq = 11.0, .t_acq = 0.05, .x2_max = 1, .x3_max = 1};
    ck_assert_double_eq_tol(ufm_obs_L(&brief, 0.0), 22.0, 1e-12); /* however short the acquisition */
    ck_assert_double_eq_tol(ufm_obs_L(&brief, 0.025), 12.0, 1e-12);
    /* a law out of range runs as IFTSMC (with the STA term); validation refuses it first */
    ck_assert_int_eq(ufm_law_uses_sta(-1), ufm_law_uses_sta(UFM_CTL_IFTSMC));
    ck_assert_int_eq(ufm_law_uses_sta(UFM_CTL_N_LAWS), ufm_law_uses_sta(UFM_CTL_IFTSMC));
    ck_assert(ufm_law_uses_sta(UFM_CTL_IFTSMC) && !ufm_law_uses_sta(UFM_CTL_CTPD));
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

static double sig(double x, double g) { return x == 0.0 ? 0.0 : copysign(pow(fabs(x), g), x); }

/* The slow laws' equations, step by step from the estimates each step reports (e, edot, x3_hat)
 * and the state before it, fast law off, on the rigid arm's terms at a moving pose:
 *   CTPD    s = edot + Kp/Kd e,  a = thdd_d - Kd edot - Kp e - x3_hat
 *   NFTSMC  eq. (81) s = e + C5 sig^G4(e) + C6 sig^G5(edot), eq. (83) a, + the STA term
 *   IFTSMC  eq. (84) s = z + C7 I6 + C8 I7 (z = edot + C9 e), eq. (86) a, + the STA term
 *   NFSMC   eq. (89): r = -C10 sig^G8(s) - C11 sig^G9(s) in a (M_scaled) or added as torque:
 *           the two differ by exactly (I - M) r
 *   all     tau_slow = M a + C_r - F_theta (+ r), eq. (48). */
START_TEST(test_slow_law_equations)
{
    const fx_arm_t arm = fx_arm_nominal();
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law) {
        if (law == UFM_CTL_ANFSMC)
            continue; /* its surface: test_ctl_sta, test_ctl_numeric */
        ufm_ctl_params_t p, p0;
        fx_params(&p, law);
        p.fast.enabled = 0;
        p0 = p;
        p0.nfsmc.M_scaled = 0;
        ufm_ctl_state_t x;
        ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
        int checked = 0;
        for (int k = 0; k < 60; ++k) {
            const double t = k * p.dt;
            const double th[2] = {3.0 + 0.05 * sin(3.0 * t) + 0.01 * sin(0.4 * k), 0.3 - 0.04 * cos(2.0 * t)};
            const double dth[2] = {0.1, -0.2};
            ufm_slow_terms_t st;
            fx_slow_terms(&arm, th, dth, &st);
            st.C_r[0] += 4.0;
            st.F_theta[1] = -1.5;
            const ufm_ref_t ref = {{3.02, 0.31}, {0.2, -0.1}, {1.5, -0.7}};
            ufm_ctl_input_t in = {.t = t, .slow = &st, .ref = &ref, .theta = {th[0], th[1]}};
            const ufm_ctl_state_t before = x;
            ufm_ctl_output_t out, out0;
            ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
            ufm_ctl_state_t x0 = before; /* M_scaled off, from the same state */
            ck_assert_int_eq(ufm_ctl_step(&p0, &x0, &in, &out0), UFM_CTL_OK);
            if (law == UFM_CTL_NFSMC || law == UFM_CTL_CTPD) /* no adaptive gain: none shown */
                for (int i = 0; i < 2; ++i)
                    ck_assert(out.K1[i] == 0.0 && out.K2[i] == 0.0 && out.w[i] == 0.0);
            double a[2], s_want[2], r[2] = {0.0, 0.0};
            for (int i = 0; i < 2; ++i) {
                const double e = out.e[i], ed = out.edot[i];
                if (law == UFM_CTL_CTPD) {
                    s_want[i] = ed + p.ctpd.Kp[i] / p.ctpd.Kd[i] * e;
                    a[i] = ref.ddtheta[i] - p.ctpd.Kd[i] * ed - p.ctpd.Kp[i] * e - out.x3_hat[i];
                } else if (law == UFM_CTL_NFTSMC) {
                    const double G4 = p.nftsmc.Gamma4, G5 = p.nftsmc.Gamma5, C5 = p.nftsmc.C5[i], C6 = p.nftsmc.C6[i];
                    s_want[i] = e + C5 * sig(e, G4) + C6 * sig(ed, G5);
                    a[i] = ref.ddtheta[i] - (1.0 + G4 * C5 * pow(fabs(e), G4 - 1.0)) / (G5 * C6) * sig(ed, 2.0 - G5) -
                           out.x3_hat[i] + ufm_sta_u(&before.sta[i], s_want[i]);
                } else if (law == UFM_CTL_IFTSMC) {
                    const double C7 = p.iftsmc.C7[i], C8 = p.iftsmc.C8[i], C9 = p.iftsmc.C9[i], z = ed + C9 * e;
                    s_want[i] = z + C7 * before.I6[i] + C8 * before.I7[i];
                    a[i] = ref.ddtheta[i] - C9 * ed - C7 * sig(z, p.iftsmc.Gamma6) - C8 * sig(z, p.iftsmc.Gamma7) -
                           out.x3_hat[i] + ufm_sta_u(&before.sta[i], s_want[i]);
                } else { /* NFSMC: its surface is ANFSMC's; a from tau_slow, r from s */
                    s_want[i] = out.s[i];
                    r[i] = -p.nfsmc.C10[i] * sig(out.s[i], p.nfsmc.Gamma8) - p.nfsmc.C11[i] * sig(out.s[i], p.nfsmc.Gamma9);
                }
                ck_assert_msg(fabs(out.s[i] - s_want[i]) <= 1e-12 * (1.0 + fabs(s_want[i])), "law %d step %d: s%d %.15g, want %.15g",
                              law, k, i + 1, out.s[i], s_want[i]);
            }
            if (law == UFM_CTL_NFSMC) {
                /* M_scaled: tau = M (a + r) + ..., else M a + ... + r: the difference is (I - M) r;
                 * from the same state, both steps see the same estimates */
                ck_assert(memcmp(out.e, out0.e, sizeof out.e) == 0 && memcmp(out.s, out0.s, sizeof out.s) == 0);
                for (int i = 0; i < 2; ++i) {
                    const double d = r[i] - (st.M_thth[i][0] * r[0] + st.M_thth[i][1] * r[1]);
                    ck_assert_msg(fabs((out0.tau_slow[i] - out.tau_slow[i]) - d) <= 1e-9 * (1.0 + fabs(out.tau_slow[i])),
                                  "NFSMC step %d joint %d: M_scaled 0 - 1 = %.12g, want (I - M) r = %.12g", k, i + 1,
                                  out0.tau_slow[i] - out.tau_slow[i], d);
                }
                checked++;
                continue;
            }
            for (int i = 0; i < 2; ++i) {
                const double tau = st.M_thth[i][0] * a[0] + st.M_thth[i][1] * a[1] + st.C_r[i] - st.F_theta[i];
                ck_assert_msg(fabs(out.tau_slow[i] - tau) <= 1e-9 * (1.0 + fabs(tau)), "law %d step %d: tau_slow%d %.12g, want %.12g",
                              law, k, i + 1, out.tau_slow[i], tau);
            }
            checked++;
        }
        ck_assert_int_eq(checked, 60);
    }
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
    tcase_add_test(tc, test_slow_law_equations);
    tcase_add_test(tc, test_acquisition_schedule);
    tcase_add_test(tc, test_acquisition_heavy);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ufm_check_run(suite(), CK_NORMAL, CK_FORK_GETENV);
}
