/* Conservation and statics of the Bullet model:
 *  - total mechanical energy over 5 s of free swing under gravity from an offset pose (water and
 *    damping off, zero joint torques, link 2 vibrating), implicit springs at 1e-4 s and at the
 *    configured step;
 *  - the same swing with the explicit-spring fallback at 2e-5 s follows the implicit one;
 *  - static wet sag of link 2 held horizontal against the Euler-Bernoulli cantilever. */
#include <check.h>
#include <stdlib.h>

#include "plant_test_util.h"
#include "ufm_check.h"

static void swing(int spring_mode, double dt, double T, double *E_drift, double *KE_max,
                  double th_end[2], double *w_rms)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    p.zeta[0] = p.zeta[1] = 0.0;
    ufm_bullet_options_t o;
    ufm_bullet_default_options(&o);
    o.spring_mode = spring_mode;
    o.dt = dt;
    /* Link 1 at 30 degrees below the horizontal, the elbow bent: a large free swing. */
    ufm_bullet_t *h = pt_make(&p, &o, -PT_PI / 6.0, 0.8, pt_carrier_rest());
    ck_assert_ptr_nonnull(h);
    ufm_bullet_state_t st;
    ufm_bullet_get_state(h, &st);
    const double E0 = st.energy_total;
    ufm_bullet_input_t in = {{0, 0}, {0, 0}, {0, 0}, pt_carrier_rest(), {0, 0}};
    const long n = lround(T / dt);
    double drift = 0.0, kmax = 0.0, w2 = 0.0;
    for (long k = 0; k < n; ++k) {
        ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_OK);
        ufm_bullet_get_state(h, &st);
        drift = fmax(drift, fabs(st.energy_total - E0));
        kmax = fmax(kmax, st.energy_kinetic);
        w2 += st.tip_deflection * st.tip_deflection;
    }
    *E_drift = drift;
    *KE_max = kmax;
    th_end[0] = st.theta[0];
    th_end[1] = st.theta[1];
    *w_rms = sqrt(w2 / n);
    ufm_bullet_destroy(h);
}

START_TEST(energy_conserved_free_swing)
{
    const double dts[2] = {1e-4, pt_configured_dt()};
    ck_assert_msg(dts[1] > 0.0, "no [plant] dt_bullet from %s", UFM_CONFIG_FILE);
    for (int s = 0; s < (dts[1] == dts[0] ? 1 : 2); ++s) {
        double drift, kmax, th[2], wrms;
        swing(UFM_BULLET_SPRINGS_IMPLICIT, dts[s], 5.0, &drift, &kmax, th, &wrms);
        printf("energy, implicit springs, dt %.1e s, 5 s free swing: max |E - E0| = %.3e J, max "
               "kinetic energy %.2f J, drift %.2e of it; tip deflection rms %.2e m (link 2 "
               "vibrates); theta(5 s) = (%.4f, %.4f) rad\n",
               dts[s], drift, kmax, drift / kmax, wrms, th[0], th[1]);
        ck_assert_double_gt(kmax, 10.0);
        ck_assert_double_gt(wrms, 1e-5);
        ck_assert_double_lt(drift / kmax, 1e-3);
    }
}
END_TEST

START_TEST(explicit_fallback_agrees)
{
    double d_i, k_i, th_i[2], w_i, d_e, k_e, th_e[2], w_e;
    swing(UFM_BULLET_SPRINGS_IMPLICIT, 1e-4, 1.0, &d_i, &k_i, th_i, &w_i);
    swing(UFM_BULLET_SPRINGS_EXPLICIT, 2e-5, 1.0, &d_e, &k_e, th_e, &w_e);
    printf("implicit 1e-4 s vs explicit 2e-5 s after 1 s: theta1 %.6f / %.6f, theta2 %.6f / "
           "%.6f rad, tip rms %.3e / %.3e m, energy drift %.2e / %.2e J\n",
           th_i[0], th_e[0], th_i[1], th_e[1], w_i, w_e, d_i, d_e);
    ck_assert_double_lt(fabs(th_i[0] - th_e[0]), 1e-3);
    ck_assert_double_lt(fabs(th_i[1] - th_e[1]), 1e-3);
    ck_assert_double_lt(fabs(w_i - w_e) / w_e, 0.05);
}
END_TEST

/* Joints held with link 2 horizontal, water on; the dampers (and the water) settle the
 * vibration started by releasing the undeformed link. */
static void check_sag(double m_tip)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.m_tip = m_tip;
    ufm_bullet_t *h = pt_make(&p, NULL, 0.0, 0.0, pt_carrier_rest());
    ck_assert_ptr_nonnull(h);
    ufm_bullet_input_t in = {{0, 0}, {1, 1}, {0, 0}, pt_carrier_rest(), {0, 0}};
    ufm_bullet_state_t st;
    for (int k = 0; k < 40000; ++k) ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_OK);
    ufm_bullet_get_state(h, &st);
    const double sag = -st.tip_deflection;
    const double L = p.l2, q = (p.rho2 - p.rho_f * p.A_d) * p.g, P = m_tip * p.g;
    const double eb = q * L * L * L * L / (8.0 * p.EI) + P * L * L * L / (3.0 * p.EI);
    double kap0;
    ufm_bullet_curvature(h, 0.0, &kap0, NULL);
    const double M0 = q * L * L / 2.0 + P * L;
    /* The plant's own static solution must be the state the dynamics settled to. */
    ufm_bullet_set_static_deflection(h);
    ufm_bullet_state_t st2;
    ufm_bullet_get_state(h, &st2);
    printf("wet sag, m_tip %.1f kg: Bullet %.4e m after 4 s, static solve %.4e m, "
           "Euler-Bernoulli %.4e m (distributed %.4e + tip %.4e), error %+.2f %%; root "
           "curvature %.4e 1/m vs M0/EI %.4e; q = (%.3e, %.3e) m\n",
           m_tip, sag, -st2.tip_deflection, eb, q * L * L * L * L / (8.0 * p.EI),
           P * L * L * L / (3.0 * p.EI), 100.0 * (sag - eb) / eb, -kap0, M0 / p.EI, st.q[0],
           st.q[1]);
    ck_assert_double_lt(fabs(sag - eb) / eb, 0.10);
    ck_assert_double_lt(fabs(-st2.tip_deflection - sag) / sag, 0.01);
    ck_assert_double_lt(fabs(-kap0 - M0 / p.EI) / (M0 / p.EI), 0.10);
    ufm_bullet_destroy(h);
}

START_TEST(static_wet_sag_tip_2kg) { check_sag(2.0); }
END_TEST

START_TEST(static_wet_sag_no_tip) { check_sag(0.0); }
END_TEST

int main(void)
{
    Suite *s = suite_create("bullet_energy_sag");
    TCase *tc = tcase_create("core");
    tcase_set_timeout(tc, 200);
    tcase_add_test(tc, energy_conserved_free_swing);
    tcase_add_test(tc, explicit_fallback_agrees);
    tcase_add_test(tc, static_wet_sag_tip_2kg);
    tcase_add_test(tc, static_wet_sag_no_tip);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_VERBOSE, CK_FORK_GETENV);
}
