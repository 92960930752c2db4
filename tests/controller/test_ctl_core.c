/* The controller's per-cycle core (ufm/ctl/core.h) against its contract, on the shipped
 * configuration: each step is ufm_ctl_step on the input the header states - q from the gauge
 * inverse, the model's slow terms at the measured pose (at the observer's when the sample is
 * stale and the law predicts) and the observer's rates (zero on the first step after a start),
 * the carrier's nominal motion, the flags' bits - bit for bit, whatever the flags; the gauge
 * inverse is the inverse of the gauges' model; a failed step leaves zero torque; a restart is a
 * fresh start; gauges that cannot separate the modes and parameters the law refuses are refused. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ctl_config.h"
#include "ufm/ctl/core.h"
#include "ufm_check.h"

static ufm_ctl_config_t cc;
static ufm_ctl_core_cfg_t ccfg;

static void setup(void)
{
    char err[512];
    ck_assert_msg(ufm_ctl_config_load(UFM_CONFIG_FILE, &cc, err, sizeof err) == UFM_CFG_OK, "%s", err);
    ufm_ctl_core_cfg_of(&cc, &ccfg);
}

/* A plausible measurement at step k: the arm near its start pose, a vibration on link 2. */
static void measure(const ufm_ctl_core_t *c, int k, double theta[2], double strain[2])
{
    theta[0] = 3.4 + 0.01 * sin(0.01 * k);
    theta[1] = 0.3 - 0.02 * sin(0.013 * k);
    const double q[2] = {2e-3 * sin(0.3 * k), 1e-4 * cos(0.7 * k)};
    /* the gauges' model: strain_s = (D/2) sum_i phi_i''(x_s) q_i */
    for (int s = 0; s < 2; ++s) {
        strain[s] = 0.0;
        for (int i = 0; i < 2; ++i) {
            double sh[3];
            ufm_mode_shape(&c->model.modes, i, c->cfg.strain_x[s], sh);
            strain[s] += 0.5 * c->cfg.arm.D * sh[2] * q[i];
        }
    }
}

/* The gauges' rule for "cannot separate the modes": |det A| <= 1e-6 (|A11 A22| + |A12 A21|),
 * A_si = (D/2) phi_i''(x_s) the gauges' model. */
static int separable(const ufm_ctl_core_t *shape, double x1, double x2)
{
    const double x[2] = {x1, x2};
    double A[2][2];
    for (int s = 0; s < 2; ++s)
        for (int i = 0; i < 2; ++i) {
            double sh[3];
            ufm_mode_shape(&shape->model.modes, i, x[s], sh);
            A[s][i] = 0.5 * shape->cfg.arm.D * sh[2];
        }
    return fabs(A[0][0] * A[1][1] - A[0][1] * A[1][0]) > 1e-6 * (fabs(A[0][0] * A[1][1]) + fabs(A[0][1] * A[1][0]));
}

START_TEST(test_gauge_inverse)
{
    static ufm_ctl_core_t c;
    char err[256];
    ck_assert_int_eq(ufm_ctl_core_init(&c, &ccfg, err, sizeof err), 0);
    for (int k = 0; k < 50; ++k) {
        double theta[2], strain[2], q[2];
        measure(&c, k, theta, strain);
        ufm_ctl_core_q(&c, strain, q);
        const double want[2] = {2e-3 * sin(0.3 * k), 1e-4 * cos(0.7 * k)};
        for (int i = 0; i < 2; ++i)
            ck_assert_msg(fabs(q[i] - want[i]) <= 1e-12 + 1e-9 * fabs(want[i]), "k %d: q%d = %.6e, want %.6e", k,
                          i + 1, q[i], want[i]);
    }
    /* gauges at one station, or so close that the modes cannot be told apart: refused */
    ufm_ctl_core_cfg_t bad = ccfg;
    bad.strain_x[1] = bad.strain_x[0];
    ck_assert_int_eq(ufm_ctl_core_init(&c, &bad, err, sizeof err), -1);
    ck_assert_ptr_nonnull(strstr(err, "cannot separate the two modes (singular)"));
    /* a gauge at the free end sees no curvature of either mode; the message names both stations */
    bad.strain_x[1] = bad.arm.l2;
    ck_assert_int_eq(ufm_ctl_core_init(&c, &bad, err, sizeof err), -1);
    char want[128];
    snprintf(want, sizeof want, "x1 = %g, x2 = %g cannot", bad.strain_x[0], bad.strain_x[1]);
    ck_assert_msg(strstr(err, want) != NULL, "%s", err);
    bad.strain_x[1] = bad.strain_x[0] + 1e-9;
    ck_assert_int_eq(ufm_ctl_core_init(&c, &bad, err, sizeof err), -1);
    /* the rule, across its edge: the second station 1e-12 to 1e-2 m from the first, either side,
     * 50 a decade */
    static ufm_ctl_core_t shape;
    ck_assert_int_eq(ufm_ctl_core_init(&shape, &ccfg, err, sizeof err), 0);
    int refused = 0, taken = 0;
    for (int side = -1; side <= 1; side += 2)
        for (int k = 0; k <= 500; ++k) {
            bad.strain_x[1] = bad.strain_x[0] + side * pow(10.0, -12.0 + k / 50.0);
            const int want_ok = separable(&shape, bad.strain_x[0], bad.strain_x[1]);
            const int got = ufm_ctl_core_init(&c, &bad, err, sizeof err);
            ck_assert_msg(got == (want_ok ? 0 : -1), "x2 - x1 = %.3g: %s (want %s)", bad.strain_x[1] - bad.strain_x[0],
                          got ? err : "taken", want_ok ? "taken" : "refused");
            refused += !want_ok;
            taken += want_ok;
        }
    ck_assert_int_gt(refused, 50);
    ck_assert_int_gt(taken, 50);
    /* parameters the law refuses */
    bad = ccfg;
    bad.ctl.dt = -1.0;
    ck_assert_int_eq(ufm_ctl_core_init(&c, &bad, err, sizeof err), -1);
    ck_assert_ptr_nonnull(strstr(err, "controller init refused the parameters"));
    /* a model that does not evaluate */
    bad = ccfg;
    bad.arm.l2 = -1.0;
    ck_assert_int_eq(ufm_ctl_core_init(&c, &bad, err, sizeof err), -1);
    ck_assert_ptr_nonnull(strstr(err, "model: "));
}
END_TEST

/* The step of the contract, built here from the public pieces. */
static ufm_ctl_status_t reference_step(const ufm_ctl_core_t *shape, ufm_ctl_state_t *x, ufm_ctl_output_t *out,
                                       int first, double t, const double theta[2], const double strain[2],
                                       unsigned flags, const ufm_ctl_delay_t *delay)
{
    ufm_ctl_input_t in;
    memset(&in, 0, sizeof in);
    in.t = t;
    in.theta[0] = theta[0];
    in.theta[1] = theta[1];
    ufm_ctl_core_q(shape, strain, in.q);
    in.delay = *delay;
    in.theta_stale = (flags & UFM_CTL_CORE_THETA_STALE) ? 1 : 0;
    in.q_stale = (flags & UFM_CTL_CORE_Q_STALE) ? 1 : 0;
    in.held = (flags & UFM_CTL_CORE_HELD) ? 1 : 0;
    const double predicted[2] = {x->obs[0].z0, x->obs[1].z0};
    const double *pose = in.theta_stale && ufm_ctl_predicts(x, &in) ? predicted : theta;
    ufm_carrier_t car;
    ufm_carrier_nominal(&shape->cfg.carrier, t, &car);
    const double zero[2] = {0.0, 0.0};
    ufm_slow_terms_t slow;
    ck_assert_int_eq(ufm_slow_terms_fill(&shape->model, pose, first ? zero : out->x2_hat_next, &car, &slow),
                     UFM_MODEL_OK);
    in.slow = &slow;
    return ufm_ctl_step(&shape->cfg.ctl, x, &in, out);
}

START_TEST(test_step_is_the_contract)
{
    static ufm_ctl_core_t c;
    static ufm_ctl_state_t x;
    static ufm_ctl_output_t out;
    char err[256];
    ck_assert_int_eq(ufm_ctl_core_init(&c, &ccfg, err, sizeof err), 0);
    ck_assert_int_eq(ufm_ctl_init(&ccfg.ctl, &x), UFM_CTL_OK);
    memset(&out, 0, sizeof out);
    const unsigned pattern[] = {0, 0, 0, UFM_CTL_CORE_Q_STALE, 0, UFM_CTL_CORE_THETA_STALE,
                                UFM_CTL_CORE_THETA_STALE | UFM_CTL_CORE_Q_STALE, 0, UFM_CTL_CORE_HELD, 0};
    int stale_steps = 0, differ = 0;
    for (int k = 0; k < 600; ++k) {
        const double t = k * ccfg.ctl.dt;
        double theta[2], strain[2], tau[2] = {7.0, 7.0};
        measure(&c, k, theta, strain);
        const unsigned flags = k < 300 ? 0 : pattern[k % 10];
        ufm_ctl_delay_t d = {0, flags & UFM_CTL_CORE_THETA_STALE ? 0 : 1, -1, 0};
        ufm_ctl_status_t st = ufm_ctl_core_step(&c, t, theta, strain, flags, &d, tau);
        ufm_ctl_status_t want = reference_step(&c, &x, &out, k == 0, t, theta, strain, flags, &d);
        ck_assert_int_eq(st, want);
        ck_assert_int_eq(st, UFM_CTL_OK);
        ck_assert_msg(tau[0] == out.tau[0] && tau[1] == out.tau[1], "step %d (flags %u): (%.17g, %.17g) vs (%.17g, %.17g)",
                      k, flags, tau[0], tau[1], out.tau[0], out.tau[1]);
        ck_assert(memcmp(&c.out, &out, sizeof out) == 0);
        ck_assert_int_eq(c.n_steps, k + 1);
        stale_steps += flags != 0;
        differ += tau[0] != tau[1];
    }
    ck_assert_int_gt(stale_steps, 100);
    ck_assert_int_gt(differ, 500); /* the joints' torques are their own */
}
END_TEST

/* A failed step: zero torque (whatever tau held), the law's status; the core goes on after. */
START_TEST(test_failed_step_zero_torque)
{
    static ufm_ctl_core_t c;
    char err[256];
    ck_assert_int_eq(ufm_ctl_core_init(&c, &ccfg, err, sizeof err), 0);
    double theta[2], strain[2], tau[2];
    ufm_ctl_delay_t d = {0, 1, -1, 0};
    for (int k = 0; k < 20; ++k) {
        measure(&c, k, theta, strain);
        ck_assert_int_eq(ufm_ctl_core_step(&c, k * ccfg.ctl.dt, theta, strain, 0, &d, tau), UFM_CTL_OK);
    }
    ck_assert(tau[0] != 0.0 && tau[1] != 0.0);
    theta[1] = NAN;
    tau[0] = tau[1] = 7.0;
    ufm_ctl_status_t st = ufm_ctl_core_step(&c, 20 * ccfg.ctl.dt, theta, strain, 0, &d, tau);
    ck_assert_int_ne(st, UFM_CTL_OK);
    ck_assert_int_eq(c.out.status, st);
    ck_assert(tau[0] == 0.0 && tau[1] == 0.0);
    ck_assert_int_eq(c.n_steps, 20);
    /* the law's own refusal (a non-finite gauge reading; the model was fine): its status */
    measure(&c, 20, theta, strain);
    strain[0] = NAN;
    tau[0] = tau[1] = 7.0;
    ck_assert_int_eq(ufm_ctl_core_step(&c, 20 * ccfg.ctl.dt, theta, strain, 0, &d, tau), UFM_CTL_E_INPUT);
    ck_assert(tau[0] == 0.0 && tau[1] == 0.0);
    ck_assert_int_eq(c.n_steps, 20);
    measure(&c, 21, theta, strain);
    tau[0] = tau[1] = 0.0;
    ck_assert_int_eq(ufm_ctl_core_step(&c, 21 * ccfg.ctl.dt, theta, strain, 0, &d, tau), UFM_CTL_OK);
    ck_assert(tau[0] != 0.0 && tau[1] != 0.0);
}
END_TEST

/* After a restart the core steps exactly as a freshly made one (rates from zero again). */
START_TEST(test_restart_is_a_fresh_start)
{
    static ufm_ctl_core_t a, b;
    char err[256];
    ck_assert_int_eq(ufm_ctl_core_init(&a, &ccfg, err, sizeof err), 0);
    ck_assert_int_eq(ufm_ctl_core_init(&b, &ccfg, err, sizeof err), 0);
    ufm_ctl_delay_t d = {0, 1, -1, 0};
    double theta[2], strain[2], ta[2], tb[2];
    for (int k = 0; k < 200; ++k) {
        measure(&a, k + 1000, theta, strain);
        ck_assert_int_eq(ufm_ctl_core_step(&a, k * ccfg.ctl.dt, theta, strain, 0, &d, ta), UFM_CTL_OK);
    }
    ufm_ctl_core_restart(&a);
    ck_assert_int_eq(a.n_steps, 0);
    for (int k = 0; k < 200; ++k) {
        measure(&a, k, theta, strain);
        ck_assert_int_eq(ufm_ctl_core_step(&a, k * ccfg.ctl.dt, theta, strain, 0, &d, ta), UFM_CTL_OK);
        ck_assert_int_eq(ufm_ctl_core_step(&b, k * ccfg.ctl.dt, theta, strain, 0, &d, tb), UFM_CTL_OK);
        ck_assert_msg(ta[0] == tb[0] && ta[1] == tb[1], "step %d after the restart", k);
    }
}
END_TEST

int main(void)
{
    Suite *s = suite_create("ctl_core");
    TCase *tc = tcase_create("core");
    tcase_add_checked_fixture(tc, setup, NULL);
    tcase_add_test(tc, test_gauge_inverse);
    tcase_add_test(tc, test_step_is_the_contract);
    tcase_add_test(tc, test_failed_step_zero_torque);
    tcase_add_test(tc, test_restart_is_a_fresh_start);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_ENV, CK_FORK_GETENV);
}
