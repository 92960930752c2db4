/* The plant's departures from nominal ([truth], ufm/plant/truth.h): loading, and each departure
 * against what it must do physically.
 *  - load: [arm]/[water] keys replace the plant's values only, the others default to zero, the
 *    run names what departs, and bad keys, values or combinations are refused by name;
 *  - friction and torque error, both plant models: the arm in air without gravity, the carrier
 *    still, a constant torque on joint 1 against viscous friction b and Coulomb level c reaches
 *    the rate where (1 + e) tau = c tanh(w / w_s) + b w (stated: within 0.1 %), joint 2 settling
 *    (below 1 % of it: the spinning arm's straight pose is only weakly stable, so the rate
 *    decays slowly); below the Coulomb level the joint creeps at w_s atanh((1 + e) tau / c);
 *  - encoder bias: readings minus truth within the noise bound of the bias;
 *  - a steady current U across the arm held straight: the brake torque at joint 1 changes by the
 *    drag moment 1/2 rho_f C_D D U^2 (l1 + l2)^2 / 2 (within 1 %); an oscillating current
 *    a sin(w t): by the inertia moment rho_f (1 + C_M) A_d a w (l1 + l2)^2 / 2 in phase with
 *    cos(w t) (within 3 %: the flexible link's own response at w/omega_1 = 0.12 adds ~1.5 %);
 *  - the catch: a chain built with tip mass m plus dm caught is the chain built with m + dm
 *    (the same bodies, within 1e-12 of themselves) and, without dampers, moves as it does
 *    (1e-12 rad over 0.2 s under joint torques). */
#define _DEFAULT_SOURCE /* mkstemp, fdopen */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "plant_test_util.h"
#include "ufm/plant/plant.h"
#include "ufm/plant/truth.h"
#include "ufm_check.h"

static char path[64];

/* config/ufm.ini with @p extra appended (a [truth] section, or lines of it). */
static const char *config_with(const char *extra)
{
    FILE *in = fopen(UFM_CONFIG_FILE, "r");
    ck_assert_ptr_nonnull(in);
    snprintf(path, sizeof path, "/tmp/ufm_truth_XXXXXX");
    int fd = mkstemp(path);
    ck_assert_int_ge(fd, 0);
    FILE *out = fdopen(fd, "w");
    ck_assert_ptr_nonnull(out);
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0)
        ck_assert_uint_eq(fwrite(buf, 1, n, out), n);
    fprintf(out, "\n[truth]\n%s\n", extra);
    fclose(in);
    fclose(out);
    return path;
}

static ufm_cfg_status_t load(const char *extra, ufm_plant_config_t *c, char *err, size_t len)
{
    ufm_cfg_status_t st = ufm_plant_config_load(config_with(extra), c, err, len);
    unlink(path);
    return st;
}

START_TEST(nominal_has_no_departures)
{
    static ufm_plant_config_t c;
    char err[512];
    ck_assert_msg(ufm_plant_config_load(UFM_CONFIG_FILE, &c, err, sizeof err) == UFM_CFG_OK, "%s", err);
    ck_assert_int_eq(c.truth.n_departures, 0);
    ck_assert_str_eq(c.truth.departures, "none");
    ck_assert_int_eq(memcmp(&c.arm, &c.nominal_arm, sizeof c.arm), 0);
    ck_assert_int_eq(ufm_truth_has_friction(&c.truth), 0);
    ck_assert_int_eq(ufm_truth_has_current(&c.truth), 0);
}
END_TEST

START_TEST(departures_replace_for_the_plant_only)
{
    static ufm_plant_config_t c;
    char err[512];
    ck_assert_msg(load("m_tip = 3.0\nC_D = 1.43\nrho2 = 12.363\nfriction_coulomb1 = 5\nencoder_bias2 = 0.01",
                       &c, err, sizeof err) == UFM_CFG_OK, "%s", err);
    ck_assert_double_eq(c.arm.m_tip, 3.0);
    ck_assert_double_eq(c.nominal_arm.m_tip, 2.0);
    ck_assert_double_eq(c.arm.C_D, 1.43);
    ck_assert_double_eq(c.arm.EI, c.nominal_arm.EI);
    ck_assert_double_eq(c.truth.friction_coulomb[0], 5.0);
    ck_assert_double_eq(c.truth.friction_coulomb[1], 0.0);
    ck_assert_double_eq(c.sensors.encoder_bias[1], 0.01);
    /* rho2 given at its nominal value is no departure */
    ck_assert_int_eq(c.truth.n_departures, 4);
    ck_assert_str_eq(c.truth.departures,
                     "m_tip 3 (nominal 2), C_D 1.43 (nominal 1.1), friction_coulomb1 5, encoder_bias2 0.01");
}
END_TEST

START_TEST(bad_truth_is_refused_by_name)
{
    static ufm_plant_config_t c;
    char err[512];
    ck_assert_int_eq(load("enabled = 0", &c, err, sizeof err), UFM_CFG_E_UNKNOWN);
    ck_assert_ptr_nonnull(strstr(err, "[truth] has no key 'enabled'"));
    ck_assert_int_eq(load("m_tip = -1", &c, err, sizeof err), UFM_CFG_E_RANGE);
    ck_assert_ptr_nonnull(strstr(err, "m_tip"));
    ck_assert_int_eq(load("EI = 1e5\nEI = 2e5", &c, err, sizeof err), UFM_CFG_E_DUPLICATE);
    ck_assert_int_eq(load("friction_viscous2 = nan", &c, err, sizeof err), UFM_CFG_E_VALUE);
    ck_assert_int_eq(load("capture_mass = 5", &c, err, sizeof err), UFM_CFG_E_VALUE);
    ck_assert_ptr_nonnull(strstr(err, "impulse_t"));
}
END_TEST

START_TEST(amm_refuses_what_it_cannot_model)
{
    static ufm_plant_config_t c;
    char err[512];
    ck_assert_msg(load("current_y = 0.1", &c, err, sizeof err) == UFM_CFG_OK, "%s", err);
    c.plant.model = UFM_PLANT_AMM;
    double th0[2];
    ck_assert_int_eq(ufm_plant_initial_pose(&c, th0, err, sizeof err), 0);
    ck_assert_ptr_null(ufm_plant_create(&c, th0, err, sizeof err));
    ck_assert_ptr_nonnull(strstr(err, "model = bullet"));
}
END_TEST

START_TEST(friction_law)
{
    ufm_truth_t t;
    memset(&t, 0, sizeof t);
    t.friction_coulomb[0] = 4.0;
    t.friction_viscous[0] = 2.0;
    ck_assert_int_eq(ufm_truth_has_friction(&t), 1);
    ck_assert_double_eq_tol(ufm_truth_friction(&t, 0, 1.0), -4.0 - 2.0, 1e-12);
    ck_assert_double_eq_tol(ufm_truth_friction(&t, 0, -1.0), 4.0 + 2.0, 1e-12);
    ck_assert_double_eq(ufm_truth_friction(&t, 0, 0.0), 0.0);
    ck_assert_double_eq_tol(ufm_truth_friction(&t, 0, UFM_TRUTH_STICTION_RATE), -4.0 * tanh(1.0) - 0.02, 1e-12);
    ck_assert_double_eq(ufm_truth_friction(&t, 1, 3.0), 0.0);
    t.current[1] = 0.1;
    t.current_amp[0] = 0.2;
    t.current_freq = 2.0;
    double u[2], du[2];
    ufm_truth_current(&t, 0.25, u, du);
    ck_assert_double_eq_tol(u[0], 0.2 * sin(0.5), 1e-15);
    ck_assert_double_eq_tol(u[1], 0.1, 1e-15);
    ck_assert_double_eq_tol(du[0], 0.4 * cos(0.5), 1e-15);
    ck_assert_double_eq(du[1], 0.0);
}
END_TEST

/* The arm in air without gravity, the carrier still, the scenario's start pose. */
static ufm_plant_t *free_arm(int model, const ufm_truth_t *tr)
{
    static ufm_plant_config_t pc;
    char err[512];
    pt_config_still(&pc, model, 0);
    pc.arm.g = 0.0;
    pc.truth = *tr;
    double th0[2];
    ck_assert_int_eq(ufm_plant_initial_pose(&pc, th0, err, sizeof err), 0);
    ufm_plant_t *p = ufm_plant_create(&pc, th0, err, sizeof err);
    ck_assert_msg(p != NULL, "%s", err);
    return p;
}

/* Joint rates after T s of the constant torque tau1 on joint 1. */
static void spin(int model, const ufm_truth_t *tr, double tau1, double T, double w[2], double *tau_applied)
{
    ufm_plant_t *p = free_arm(model, tr);
    char err[256];
    const double tau[2] = {tau1, 0.0};
    for (int k = 0; k < (int)lround(T / 1e-3); ++k)
        ck_assert_msg(ufm_plant_advance(p, tau, 0, 1e-3, err, sizeof err) == 0, "%s", err);
    ufm_plant_truth_state_t s;
    ufm_plant_truth(p, &s);
    w[0] = s.dtheta[0];
    w[1] = s.dtheta[1];
    *tau_applied = s.tau_applied[0];
    ufm_plant_destroy(p);
}

START_TEST(friction_and_torque_error_set_the_terminal_rate)
{
    const int model = _i; /* UFM_PLANT_BULLET, UFM_PLANT_AMM */
    ufm_truth_t tr;
    memset(&tr, 0, sizeof tr);
    tr.friction_viscous[0] = 100.0; /* time constant about 0.4 s */
    tr.friction_viscous[1] = 50.0;
    tr.friction_coulomb[0] = 4.0;
    tr.torque_error[0] = 0.1;
    const double tau1 = 10.0, ws = UFM_TRUTH_STICTION_RATE;
    double w[2], ta;
    spin(model, &tr, tau1, 6.0, w, &ta);
    /* (1 + e) tau = c tanh(w / ws) + b w, by bisection */
    double lo = 0.0, hi = 1.0;
    for (int it = 0; it < 200; ++it) {
        const double m = 0.5 * (lo + hi);
        *(1.1 * tau1 - 4.0 * tanh(m / ws) - 100.0 * m > 0.0 ? &lo : &hi) = m;
    }
    printf("model %d: terminal rates %.6f, %.2e rad/s, expected %.6f (%+.3f %%); delivered torque %.3f N m\n",
           model, w[0], w[1], lo, 100.0 * (w[0] - lo) / lo, ta);
    ck_assert_double_eq_tol(ta, 11.0, 1e-12);
    ck_assert_double_lt(fabs(w[0] - lo) / lo, 1e-3);
    ck_assert_double_lt(fabs(w[1]), 1e-2 * lo);
    /* below the Coulomb level: the regularised law's creep */
    tr.friction_viscous[0] = 0.0;
    tr.torque_error[0] = 0.0;
    spin(model, &tr, 3.0, 6.0, w, &ta);
    const double creep = ws * atanh(3.0 / 4.0);
    printf("model %d: 3 N m against 4 N m of Coulomb friction: %.6f rad/s, expected creep %.6f\n", model, w[0], creep);
    ck_assert_double_lt(fabs(w[0] - creep) / creep, 1e-2);
}
END_TEST

START_TEST(encoder_bias_offsets_the_readings)
{
    static ufm_plant_config_t pc;
    char err[512];
    ck_assert_msg(load("encoder_bias1 = 0.02\nencoder_bias2 = -0.03", &pc, err, sizeof err) == UFM_CFG_OK, "%s", err);
    double th0[2];
    ck_assert_int_eq(ufm_plant_initial_pose(&pc, th0, err, sizeof err), 0);
    ufm_plant_t *p = ufm_plant_create(&pc, th0, err, sizeof err);
    ck_assert_msg(p != NULL, "%s", err);
    double mean[2] = {0.0, 0.0};
    const int n = 2000;
    for (int k = 0; k < n; ++k) {
        ufm_plant_truth_state_t s;
        ufm_plant_sensed_t m;
        ufm_plant_truth(p, &s);
        ufm_plant_sense(p, &m);
        const double bias[2] = {0.02, -0.03};
        for (int j = 0; j < 2; ++j) {
            ck_assert_double_le(fabs(m.theta[j] - s.theta[j] - bias[j]), pc.sensors.encoder_noise + 1e-12);
            mean[j] += (m.theta[j] - s.theta[j]) / n;
        }
    }
    printf("encoder error means %.5f, %.5f rad (bias 0.02, -0.03; noise bound %.3f)\n", mean[0], mean[1],
           pc.sensors.encoder_noise);
    ck_assert_double_lt(fabs(mean[0] - 0.02), 5e-4);
    ck_assert_double_lt(fabs(mean[1] + 0.03), 5e-4);
    ufm_plant_destroy(p);
}
END_TEST

/* The arm held straight along +X (both joints prescribed at rate 0, link 2 in its static sag),
 * water on, carrier at rest, the current of @p o; the brake torques over [t0, t0 + T], projected
 * on 1 (mean) or on cos(w t) (2 x the mean of tau cos(w t)). */
static void held_torque(const ufm_bullet_options_t *o, double w, double t0, double T, double out[2])
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_bullet_t *h = pt_make(&p, o, 0.0, 0.0, pt_carrier_rest());
    ck_assert_ptr_nonnull(h);
    ck_assert_int_eq(ufm_bullet_set_static_deflection(h), UFM_BULLET_OK);
    ufm_bullet_input_t in;
    memset(&in, 0, sizeof in);
    in.prescribe[0] = in.prescribe[1] = 1;
    in.carrier = pt_carrier_rest();
    const int n0 = (int)lround(t0 / o->dt), n = (int)lround(T / o->dt);
    out[0] = out[1] = 0.0;
    for (int k = 0; k < n0 + n; ++k) {
        ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_OK);
        if (k < n0) continue;
        ufm_bullet_state_t s;
        ufm_bullet_get_state(h, &s);
        const double tm = (k + 0.5) * o->dt; /* the step's torque is its average */
        out[0] += s.tau_joint[0] / n;
        out[1] += 2.0 * s.tau_joint[0] * cos(w * tm) / n;
    }
    ufm_bullet_destroy(h);
}

START_TEST(current_loads_the_held_arm)
{
    const ufm_arm_params_t p = ufm_spec_arm_params();
    const double L = p.l1 + p.l2, U = 0.1, a = 0.01, w = 20.0;
    ufm_bullet_options_t o;
    ufm_bullet_default_options(&o);
    double still[2], steady[2], osc[2];
    held_torque(&o, w, 0.5, 2.0 * PT_PI / w * 6, still);
    o.current[1] = U;
    held_torque(&o, w, 0.5, 2.0 * PT_PI / w * 6, steady);
    o.current[1] = 0.0;
    o.current_amp[1] = a;
    o.current_freq = w;
    held_torque(&o, w, 0.5, 2.0 * PT_PI / w * 6, osc);
    /* the joint holds the arm against the water's moment: the brake torque is its negative */
    const double drag = 0.5 * p.rho_f * p.C_D * p.D * U * U * L * L / 2.0;
    const double inertia = p.rho_f * (1.0 + p.C_M) * p.A_d * a * w * L * L / 2.0;
    const double d_steady = still[0] - steady[0], d_osc = still[1] - osc[1];
    printf("held arm, steady current %.2f m/s across it: brake torque change %.5f N m, drag moment %.5f "
           "(%+.2f %%); oscillating %.3f m/s at %.0f rad/s: in-phase part %.5f N m, inertia moment %.5f (%+.2f %%)\n",
           U, d_steady, drag, 100.0 * (d_steady - drag) / drag, a, w, d_osc, inertia,
           100.0 * (d_osc - inertia) / inertia);
    ck_assert_double_lt(fabs(d_steady - drag) / drag, 0.01);
    ck_assert_double_lt(fabs(d_osc - inertia) / inertia, 0.03);
}
END_TEST

START_TEST(catch_makes_the_heavier_chain)
{
    /* Without structural damping: the dampers are designed from the chain as built (its modes)
     * and stay when a payload is caught, so the chains differ there by design. */
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.zeta[0] = p.zeta[1] = 0.0;
    ufm_arm_params_t p3 = p;
    p3.m_tip += 1.5;
    ufm_bullet_t *a = pt_make(&p, NULL, 0.3, 0.2, pt_carrier_rest());
    ufm_bullet_t *b = pt_make(&p3, NULL, 0.3, 0.2, pt_carrier_rest());
    ck_assert_ptr_nonnull(a);
    ck_assert_ptr_nonnull(b);
    ck_assert_int_eq(ufm_bullet_add_tip_mass(a, 0.0), UFM_BULLET_EINVAL);
    ck_assert_int_eq(ufm_bullet_add_tip_mass(a, 1.5), UFM_BULLET_OK);
    static ufm_bullet_chain_t ca, cb;
    ufm_bullet_get_chain(a, &ca);
    ufm_bullet_get_chain(b, &cb);
    ck_assert_int_eq(ca.n_bodies, cb.n_bodies);
    for (int i = 0; i < ca.n_bodies; ++i) {
        ck_assert_double_eq_tol(ca.mass[i], cb.mass[i], 1e-12 * cb.mass[i]);
        ck_assert_double_eq_tol(ca.com[i], cb.com[i], 1e-12);
        ck_assert_double_eq_tol(ca.inertia[i], cb.inertia[i], 1e-12 * cb.inertia[i]);
        ck_assert_double_eq_tol(ca.inertia_axial[i], cb.inertia_axial[i], 1e-12 * cb.inertia_axial[i] + 1e-300);
    }
    ufm_bullet_input_t in;
    memset(&in, 0, sizeof in);
    in.carrier = pt_carrier_rest();
    in.tau[0] = 50.0;
    in.tau[1] = -20.0;
    double d = 0.0;
    for (int k = 0; k < 2000; ++k) {
        ck_assert_int_eq(ufm_bullet_step(a, &in), UFM_BULLET_OK);
        ck_assert_int_eq(ufm_bullet_step(b, &in), UFM_BULLET_OK);
    }
    ufm_bullet_state_t sa, sb;
    ufm_bullet_get_state(a, &sa);
    ufm_bullet_get_state(b, &sb);
    for (int j = 0; j < 2; ++j) d = fmax(d, fabs(sa.theta[j] - sb.theta[j]));
    printf("caught 1.5 kg vs built with it: joint angles %.2e rad apart after 0.2 s (moved %.3f, %.3f rad), tip "
           "deflection %.4e vs %.4e m\n", d, sb.theta[0] - 0.3, sb.theta[1] - 0.2, sa.tip_deflection, sb.tip_deflection);
    ck_assert_double_lt(d, 1e-12);
    ck_assert_double_gt(fabs(sb.theta[0] - 0.3), 1e-3);
    ufm_bullet_destroy(a);
    ufm_bullet_destroy(b);
}
END_TEST

/* The braked arm in air, static start, tip mass m_tip, a catch of dm at t_catch (no kick):
 * the mean tip deflection over [t0, t0 + T] (whole periods of mode 1 wash out). */
static double braked_sag(double m_tip, double dm, double t_catch, double t0, double T)
{
    static ufm_plant_config_t pc;
    char err[256];
    pt_config_still(&pc, UFM_PLANT_BULLET, 0);
    pc.plant.static_start = 1;
    pc.arm.m_tip = m_tip;
    pc.truth.capture_mass = dm;
    pc.scenario.impulse = (ufm_tip_impulse_t){t_catch, 0.0, 0.0, 1e-3};
    const double th0[2] = {0.0, 0.0};
    ufm_plant_t *p = ufm_plant_create(&pc, th0, err, sizeof err);
    ck_assert_msg(p != NULL, "%s", err);
    const double tau[2] = {0.0, 0.0};
    double mean = 0.0;
    const int n0 = (int)lround(t0 / 1e-3), n = (int)lround(T / 1e-3);
    for (int k = 0; k < n0 + n; ++k) {
        ck_assert_msg(ufm_plant_advance(p, tau, 1, 1e-3, err, sizeof err) == 0, "%s", err);
        if (k >= n0) {
            ufm_plant_truth_state_t s;
            ufm_plant_truth(p, &s);
            mean += s.w_tip / n;
        }
    }
    ufm_plant_destroy(p);
    return mean;
}

/* A catch without a kick (impulse_Ns = 0) still happens, at its time: the braked arm swings about
 * the heavier chain's static sag (within 2 %: mode 1 averaged over 1 s, zeta 1 %). */
START_TEST(catch_without_kick_joins_at_its_time)
{
    const double before = braked_sag(2.0, 1.0, 0.5, 0.0, 0.4);
    const double after = braked_sag(2.0, 1.0, 0.5, 1.0, 1.0), heavy = braked_sag(3.0, 0.0, -1.0, 1.0, 1.0);
    const double light = braked_sag(2.0, 0.0, -1.0, 1.0, 1.0);
    printf("braked arm, 1 kg caught at 0.5 s without a kick: mean tip deflection %.4e m before, %.4e m "
           "after; the 3 kg chain's %.4e m (%+.2f %%), the 2 kg chain's %.4e m\n",
           before, after, heavy, 100.0 * (after - heavy) / heavy, light);
    ck_assert_double_lt(fabs(before - light) / fabs(light), 0.02);
    ck_assert_double_lt(fabs(after - heavy) / fabs(heavy), 0.02);
    ck_assert_double_gt(fabs(heavy - light) / fabs(light), 0.1);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("truth");
    TCase *load_tc = tcase_create("load");
    tcase_add_test(load_tc, nominal_has_no_departures);
    tcase_add_test(load_tc, departures_replace_for_the_plant_only);
    tcase_add_test(load_tc, bad_truth_is_refused_by_name);
    tcase_add_test(load_tc, amm_refuses_what_it_cannot_model);
    tcase_add_test(load_tc, friction_law);
    suite_add_tcase(s, load_tc);
    TCase *phys = tcase_create("physics");
    tcase_add_loop_test(phys, friction_and_torque_error_set_the_terminal_rate, UFM_PLANT_BULLET, UFM_PLANT_AMM + 1);
    tcase_add_test(phys, encoder_bias_offsets_the_readings);
    tcase_add_test(phys, current_loads_the_held_arm);
    tcase_add_test(phys, catch_makes_the_heavier_chain);
    tcase_add_test(phys, catch_without_kick_joins_at_its_time);
    suite_add_tcase(s, phys);
    return s;
}

int main(void)
{
    return ufm_check_run(suite(), CK_NORMAL, CK_FORK_GETENV);
}
