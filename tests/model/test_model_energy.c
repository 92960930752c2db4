/* Energy conservation of the AMM model and its integrator (water and damping off, no torque,
 * carrier fixed), from a state with a real joint swing and flexible vibration of both modes. */
#include "model_test_util.h"
#include "ufm_check.h"

static int still(const void *ctx, double t, ufm_carrier_t *out)
{
    (void)t;
    *out = *(const ufm_carrier_t *)ctx;
    return 0;
}

static ufm_amm_state_t swing_state(void)
{
    ufm_amm_state_t s;
    memset(&s, 0, sizeof s);
    s.theta[0] = UT_PI + 0.3;   /* arm along -X (SPEC section 3), raised */
    s.theta[1] = -0.4;
    s.dtheta[0] = 1.2;
    s.dtheta[1] = -1.5;
    s.q[0] = 2.0e-3;
    s.q[1] = -2.0e-4;
    s.dq[1] = 0.1;
    return s;
}

/* Runs 5 s at dt; returns max |E - E0| / (T0 + U_strain0) and prints the figures. */
static double drift(double dt, int print)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    p.zeta[0] = p.zeta[1] = 0.0;
    ufm_amm_model_t md;
    ut_init(&p, &md);
    ufm_carrier_t c = ut_carrier_still(1.0, -2.0, 0.1);
    ufm_carrier_src_t src = {still, &c};
    ufm_amm_state_t s = swing_state();
    ufm_amm_input_t u;
    memset(&u, 0, sizeof u);
    double T0, U0;
    ck_assert_int_eq(ufm_amm_energy(&md, &s, &c, &T0, &U0), UFM_MODEL_OK);
    double us0 = 0.0;
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) us0 += 0.5 * md.modes.K[i][j] * s.q[i] * s.q[j];
    const double E0 = T0 + U0, scale = T0 + us0;
    const int n = (int)lround(5.0 / dt);
    double emax = 0.0, th1min = 1e9, th1max = -1e9, qmax = 0.0;
    for (int k = 0; k < n; ++k) {
        ck_assert_int_eq(ufm_amm_step(&md, &s, &u, &src, dt), UFM_MODEL_OK);
        double T, U;
        ufm_amm_energy(&md, &s, &c, &T, &U);
        emax = fmax(emax, fabs(T + U - E0));
        th1min = fmin(th1min, s.theta[0]);
        th1max = fmax(th1max, s.theta[0]);
        qmax = fmax(qmax, fabs(s.q[1]));
    }
    if (print)
        printf("dt = %.1e s: T0 = %.4f J, strain0 = %.4f J (mode 2 %.4f J), max|E - E0| over 5 s = "
               "%.3e J = %.4f %% of T0 + strain0; theta1 in [%.3f, %.3f] rad, max|q2| = %.2e m\n",
               dt, T0, us0, 0.5 * md.modes.K[1][1] * 4.0e-8,   /* q2(0) = -2e-4 m */
               emax, 100.0 * emax / scale, th1min, th1max, qmax);
    return emax / scale;
}

/* 0.1 % over 5 s at the benchmark's step (5e-4 s) and at half of it. */
START_TEST(test_energy_conserved)
{
    ck_assert_double_lt(drift(5e-4, 1), 1e-3);
    ck_assert_double_lt(drift(2.5e-4, 1), 1e-3);
}
END_TEST

/* The error is the integrator's, not the model's: it shrinks with the step (about second order). */
START_TEST(test_energy_error_converges)
{
    const double d1 = drift(5e-4, 0), d2 = drift(2.5e-4, 0), d3 = drift(1.25e-4, 1);
    printf("energy error ratio 5e-4 -> 2.5e-4: %.2f, 2.5e-4 -> 1.25e-4: %.2f\n", d1 / d2, d2 / d3);
    ck_assert_double_gt(d1 / d2, 2.0);
    ck_assert_double_gt(d2 / d3, 2.0);
}
END_TEST

/* Free vibration of link 2 with the joints locked (gravity, water, damping off): the integrator
 * reproduces each clamped mode; its frequency is the trapezoidal rule's (2/dt) atan(omega dt/2),
 * i.e. mode 2 (193.6 Hz) runs 2.9 % slow at dt = 5e-4 s and 0.75 % at 2.5e-4 s. */
START_TEST(test_free_vibration_frequency)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    p.g = 0.0;
    p.zeta[0] = p.zeta[1] = 0.0;
    ufm_amm_model_t md;
    ut_init(&p, &md);
    ufm_carrier_t c = ut_carrier_still(0, 0, 0);
    ufm_carrier_src_t src = {still, &c};
    const double dts[2] = {5e-4, 2.5e-4};
    for (int mode = 0; mode < 2; ++mode)
        for (int k = 0; k < 2; ++k) {
            const double dt = dts[k];
            ufm_amm_state_t s;
            memset(&s, 0, sizeof s);
            s.theta[0] = 2.9;
            s.theta[1] = 0.3;
            s.q[mode] = 1e-3;
            ufm_amm_input_t u = {{0, 0}, {1, 1}, {0, 0}};
            double prev = s.q[mode], t_first = -1, t_last = -1;
            int crossings = 0;
            const int n = (int)lround(1.0 / dt);
            for (int i = 0; i < n; ++i) {
                ck_assert_int_eq(ufm_amm_step(&md, &s, &u, &src, dt), UFM_MODEL_OK);
                const double cur = s.q[mode];
                if (prev > 0.0 && cur <= 0.0) {   /* downward zero crossing, interpolated */
                    const double tc = s.t - dt * cur / (cur - prev);
                    if (t_first < 0) t_first = tc;
                    t_last = tc;
                    ++crossings;
                }
                prev = cur;
                ck_assert_double_lt(fabs(s.q[1 - mode]), 1e-12);   /* modes stay decoupled */
            }
            const double f_sim = (crossings - 1) / (t_last - t_first);
            const double w = md.modes.omega_air[mode];
            const double f_trap = 2.0 / dt * atan(0.5 * w * dt) / (2 * UT_PI);
            const double f_exact = w / (2 * UT_PI);
            printf("mode %d free vibration, dt = %.1e s: simulated %.3f Hz, trapezoidal %.3f Hz, "
                   "exact %.3f Hz (%.2f %%)\n", mode + 1, dt, f_sim, f_trap, f_exact,
                   100.0 * (f_sim / f_exact - 1.0));
            ck_assert_double_lt(fabs(f_sim / f_trap - 1.0), 2e-3);
        }
}
END_TEST

/* With water on, the carrier moving (X = -0.1 t, Y = 0.01 t, alpha = 0.02 t), damping on and a
 * constant torque, the step converges at second order: the error of theta and q at t = 1 s
 * against a 1/16 smaller step shrinks about 4x per halving. */
static void water_run(double dt, double out[4])
{
    const ufm_arm_params_t p = ufm_spec_arm_params();
    static ufm_amm_model_t md;
    ut_init(&p, &md);
    const ufm_carrier_quad_t car = {{0, 0, 0}, {-0.1, 0.01, 0.02}, {0, 0, 0}};
    ufm_carrier_src_t src = {ufm_carrier_quad_eval, &car};
    ufm_amm_state_t s;
    memset(&s, 0, sizeof s);
    s.theta[0] = UT_PI + 0.26;
    s.theta[1] = 0.26;
    s.dtheta[0] = 1.0;
    s.q[0] = 1e-3;
    ufm_amm_input_t u = {{150.0, -40.0}, {0, 0}, {0, 0}};
    const int n = (int)lround(1.0 / dt);
    for (int k = 0; k < n; ++k) ck_assert_int_eq(ufm_amm_step(&md, &s, &u, &src, dt), UFM_MODEL_OK);
    out[0] = s.theta[0];
    out[1] = s.theta[1];
    out[2] = s.q[0];
    out[3] = s.q[1];
}

START_TEST(test_water_second_order)
{
    double ref[4], r[3][4], err[3];
    water_run(3.125e-5, ref);
    const double dts[3] = {5e-4, 2.5e-4, 1.25e-4};
    for (int k = 0; k < 3; ++k) {
        water_run(dts[k], r[k]);
        err[k] = fabs(r[k][0] - ref[0]) + fabs(r[k][1] - ref[1]);
    }
    printf("water on, carrier moving: |theta error| at t = 1 s: %.3e (5e-4 s), %.3e (2.5e-4 s), "
           "%.3e (1.25e-4 s) rad; ratios %.2f, %.2f\n", err[0], err[1], err[2], err[0] / err[1],
           err[1] / err[2]);
    ck_assert_double_gt(err[0] / err[1], 3.0);
    ck_assert_double_gt(err[1] / err[2], 3.0);
    ck_assert_double_lt(err[0], 1e-5);
}
END_TEST

/* Modal damping D_ii = 2 zeta_i omega_i M_ii: with the joints locked, in air, the free decay of
 * each mode has the damping ratio zeta_i (log decrement over whole periods). */
START_TEST(test_modal_damping)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    p.g = 0.0;
    ufm_amm_model_t md;
    ut_init(&p, &md);
    ufm_carrier_t c = ut_carrier_still(0, 0, 0);
    ufm_carrier_src_t src = {still, &c};
    for (int mode = 0; mode < 2; ++mode) {
        const double dt = 2.5e-5;
        ufm_amm_state_t s;
        memset(&s, 0, sizeof s);
        s.theta[0] = 3.0;
        s.q[mode] = 1e-3;
        ufm_amm_input_t u = {{0, 0}, {1, 1}, {0, 0}};
        double peaks[64], prev2 = 0, prev1 = s.q[mode];
        int np = 0;
        const int n = (int)lround((mode == 0 ? 0.4 : 0.05) / dt);
        for (int i = 0; i < n && np < 64; ++i) {
            ck_assert_int_eq(ufm_amm_step(&md, &s, &u, &src, dt), UFM_MODEL_OK);
            if (i >= 1 && prev1 > prev2 && prev1 >= s.q[mode]) peaks[np++] = prev1;
            prev2 = prev1;
            prev1 = s.q[mode];
        }
        ck_assert_int_ge(np, 5);
        const int k = np - 1;
        const double delta = log(peaks[0] / peaks[k]) / k;
        const double zeta = delta / sqrt(4 * UT_PI * UT_PI + delta * delta);
        printf("mode %d free decay: %d periods, damping ratio %.5f (configured %.2f)\n", mode + 1,
               k, zeta, p.zeta[mode]);
        ck_assert_double_lt(fabs(zeta / p.zeta[mode] - 1.0), 0.02);
    }
}
END_TEST

/* The predictor's memory cannot poison a step: NaN there gives the same step as zeros. */
START_TEST(test_step_ignores_garbage_memory)
{
    const ufm_arm_params_t p = ufm_spec_arm_params();
    static ufm_amm_model_t md;
    ut_init(&p, &md);
    const ufm_carrier_quad_t car = {{0, 0, 0}, {-0.1, 0.01, 0.02}, {0, 0, 0}};
    ufm_carrier_src_t src = {ufm_carrier_quad_eval, &car};
    ufm_amm_state_t a, b;
    memset(&a, 0, sizeof a);
    a.theta[0] = 3.4;
    a.dtheta[1] = 0.5;
    b = a;
    b.water_prev.Q[1] = NAN;
    b.water_prev.M_added[2][2] = INFINITY;
    ufm_amm_input_t u = {{10, 5}, {0, 0}, {0, 0}};
    ck_assert_int_eq(ufm_amm_step(&md, &a, &u, &src, 5e-4), UFM_MODEL_OK);
    ck_assert_int_eq(ufm_amm_step(&md, &b, &u, &src, 5e-4), UFM_MODEL_OK);
    ck_assert(a.theta[0] == b.theta[0] && a.q[1] == b.q[1] && a.dq[0] == b.dq[0]);
    /* and a bad step leaves the state as it was */
    ufm_amm_state_t c = a;
    ck_assert_int_eq(ufm_amm_step(&md, &c, &u, &src, -1.0), UFM_MODEL_EINVAL);
    ck_assert(memcmp(&c, &a, sizeof c) == 0);
    c.q[0] = NAN;
    ufm_amm_state_t d = c;
    ck_assert_int_eq(ufm_amm_step(&md, &c, &u, &src, 5e-4), UFM_MODEL_ENONFINITE);
    ck_assert(memcmp(&c, &d, sizeof c) == 0);
    c = a;
    u.tau[0] = INFINITY;
    ck_assert_int_eq(ufm_amm_step(&md, &c, &u, &src, 5e-4), UFM_MODEL_ENONFINITE);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("model_energy");
    TCase *tc = tcase_create("core");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_energy_conserved);
    tcase_add_test(tc, test_energy_error_converges);
    tcase_add_test(tc, test_free_vibration_frequency);
    tcase_add_test(tc, test_water_second_order);
    tcase_add_test(tc, test_step_ignores_garbage_memory);
    tcase_add_test(tc, test_modal_damping);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
