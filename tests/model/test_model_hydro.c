/* Morison drag, buoyancy and still water (SPEC sections 2-4). */
#include "model_test_util.h"
#include "ufm_check.h"

/* Link 1 spinning at constant rate omega, carrier fixed: the drag torque on joint 1 from link 1's
 * units equals the midpoint sum to 1e-12 relative, and the closed form
 * -1/2 rho C_D D omega|omega| l^4 / 4 within the midpoint rule's error, which for the cubic
 * integrand x^3 is exactly h^2/24 (f'(l) - f'(0)) = l^4 / (8 n^2), i.e. 1/(2 n^2) relative. */
START_TEST(test_drag_torque_link1)
{
    const ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_amm_model_t md;
    ut_init(&p, &md);
    const double omegas[3] = {2.0, -0.7, 5.0};
    for (int k = 0; k < 3; ++k) {
        const double w = omegas[k];
        const double x[4] = {2.5, 0.4, 0, 0}, v[4] = {w, -w, 0, 0};   /* link 2 along for the ride */
        ufm_carrier_t c = ut_carrier_still(0.5, -1.0, 0.3);
        ufm_hydro_t hy;
        ck_assert_int_eq(ufm_hydro_eval(&md, x, v, &c, &hy), UFM_MODEL_OK);
        const int n = p.n_units;
        const double dx = p.l1 / n, kd = 0.5 * p.rho_f * p.C_D * p.D;
        double sum = 0.0;
        for (int i = 0; i < n; ++i) {
            const double xi = (i + 0.5) * dx, vn = xi * w;
            sum += dx * xi * (-kd * vn * fabs(vn));
        }
        const double closed = -kd * w * fabs(w) * pow(p.l1, 4) / 4.0;
        const double rel = (hy.Q_drag[0][0] - closed) / closed;
        printf("omega = %+.1f rad/s: link-1 drag torque %.12g N m, midpoint sum %.12g, closed form "
               "%.12g, relative difference %.6e (midpoint error 1/(2 n^2) = %.6e)\n", w,
               hy.Q_drag[0][0], sum, closed, rel, -0.5 / (n * n));
        ck_assert_double_lt(fabs(hy.Q_drag[0][0] - sum), 1e-12 * fabs(sum));
        ck_assert_double_lt(fabs(rel + 0.5 / (n * n)), 1e-12);
        /* link 1's drag acts on joint 1 only */
        ck_assert_double_eq(hy.Q_drag[0][1], 0.0);
        ck_assert_double_eq(hy.Q_drag[0][2], 0.0);
    }
}
END_TEST

/* Buoyancy rho_f g A_d per metre upward: arm along -X, closed forms (the midpoint rule is exact for
 * the linear lever arms). */
START_TEST(test_buoyancy)
{
    const ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_amm_model_t md;
    ut_init(&p, &md);
    const double x[4] = {UT_PI, 0, 0, 0}, v[4] = {0};
    ufm_carrier_t c = ut_carrier_still(0, 0, 0);
    ufm_hydro_t hy;
    ck_assert_int_eq(ufm_hydro_eval(&md, x, v, &c, &hy), UFM_MODEL_OK);
    const double fb = p.rho_f * p.g * p.A_d;
    const double l1 = p.l1, l2 = p.l2;
    const double th1_l1 = -fb * l1 * l1 / 2, th1_l2 = -fb * (l1 * l2 + l2 * l2 / 2);
    const double th2_l2 = -fb * l2 * l2 / 2;
    printf("buoyancy %.3f N/m: Q_theta1 = %.9f (closed %.9f) + %.9f (closed %.9f), Q_theta2 = %.9f "
           "(closed %.9f) N m\n", fb, hy.Q_buoy[0][0], th1_l1, hy.Q_buoy[1][0], th1_l2,
           hy.Q_buoy[1][1], th2_l2);
    ck_assert_double_lt(fabs(hy.Q_buoy[0][0] - th1_l1), 1e-12 * fabs(th1_l1));
    ck_assert_double_lt(fabs(hy.Q_buoy[1][0] - th1_l2), 1e-12 * fabs(th1_l2));
    ck_assert_double_lt(fabs(hy.Q_buoy[1][1] - th2_l2), 1e-12 * fabs(th2_l2));
    for (int i = 0; i < 2; ++i) {
        double s = 0;
        for (int k = 0; k < p.n_units; ++k) s += md.dx[1] * md.phi_u[k][i];
        ck_assert_double_lt(fabs(hy.Q_buoy[1][2 + i] + fb * s), 1e-12 * fb * fabs(s));
    }
    /* no drag and no added-mass force at rest in still water with the carrier at rest */
    for (int i = 0; i < 4; ++i) ck_assert_double_eq(hy.Q_drag[0][i] + hy.Q_drag[1][i], 0.0);
}
END_TEST

/* The water is at rest in the inertial frame: a carrier translating at V with the arm held feels
 * drag against its normal velocity. Arm along -X, alpha = 0, V = (0, Vy): link 1's normal is
 * n1 = (0, -1), so v_n = -Vy on every unit, and Q_theta1 = -1/2 rho C_D D v_n|v_n| l1^2/2 from
 * link 1 (exact with midpoints). Motion along the links gives no drag. */
START_TEST(test_still_water)
{
    const ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_amm_model_t md;
    ut_init(&p, &md);
    const double x[4] = {UT_PI, 0, 0, 0}, v[4] = {0};
    ufm_carrier_t c = ut_carrier_still(0, 0, 0);
    c.dx0 = 0.7;   /* along the links: no normal velocity */
    ufm_hydro_t hy;
    ck_assert_int_eq(ufm_hydro_eval(&md, x, v, &c, &hy), UFM_MODEL_OK);
    for (int i = 0; i < 4; ++i) ck_assert_double_lt(fabs(hy.Q_drag[0][i] + hy.Q_drag[1][i]), 1e-15);
    c.dx0 = 0.0;
    c.dy0 = 0.4;
    ck_assert_int_eq(ufm_hydro_eval(&md, x, v, &c, &hy), UFM_MODEL_OK);
    const double vn = -0.4, kd = 0.5 * p.rho_f * p.C_D * p.D;
    const double closed = -kd * vn * fabs(vn) * p.l1 * p.l1 / 2;
    printf("carrier at 0.4 m/s across the arm: link-1 drag torque %.12g N m, closed form %.12g\n",
           hy.Q_drag[0][0], closed);
    ck_assert_double_lt(fabs(hy.Q_drag[0][0] - closed), 1e-12 * fabs(closed));
    /* moving up, the arm is pushed down by the water; left of joint 1 that turns it
     * counter-clockwise, i.e. positive theta1 */
    ck_assert_double_gt(hy.Q_drag[0][0], 0.0);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("model_hydro");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_drag_torque_link1);
    tcase_add_test(tc, test_buoyancy);
    tcase_add_test(tc, test_still_water);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
