/* End effector (tip of link 2 with w(l2)) in the inertial and the carrier-fixed task frame. */
#include "model_test_util.h"
#include "ufm_check.h"

START_TEST(test_task_frame)
{
    const ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_amm_model_t md;
    ut_init(&p, &md);
    /* stretched along -X: the farthest point of the paper's circle, l1 + l2 from (0, 0.6) */
    ufm_amm_state_t s;
    memset(&s, 0, sizeof s);
    s.theta[0] = UT_PI;
    ufm_carrier_t c = ut_carrier_still(5.0, -3.0, 0.4);
    c.dx0 = -0.1;
    c.dy0 = 0.01;
    c.dalpha = 0.02;
    ufm_tip_t tip;
    ck_assert_int_eq(ufm_amm_tip(&md, &s, &c, 0.6, &tip), UFM_MODEL_OK);
    printf("stretched arm: task frame tip (%.12f, %.12f) m (paper's circle: x_d(0) = -1.975, "
           "y_d = 0.6); task-frame velocity of the held arm (%.1e, %.1e) m/s\n", tip.p_task[0],
           tip.p_task[1], tip.v_task[0], tip.v_task[1]);
    ck_assert_double_lt(fabs(tip.p_task[0] + (p.l1 + p.l2)), 1e-14);
    ck_assert_double_lt(fabs(tip.p_task[1] - 0.6), 1e-14);
    ck_assert_double_lt(fabs(tip.v_task[0]) + fabs(tip.v_task[1]), 1e-15);
    /* inertial: r0 + l0 Y0 + R(alpha)^T p_task-ish: check against the carrier axes directly */
    const double X0[2] = {cos(c.alpha), -sin(c.alpha)}, Y0[2] = {sin(c.alpha), cos(c.alpha)};
    const double o[2] = {c.x0 + (p.l0 - 0.6) * Y0[0], c.y0 + (p.l0 - 0.6) * Y0[1]};
    for (int k = 0; k < 2; ++k)
        ck_assert_double_lt(fabs(tip.p[k] - (o[k] + tip.p_task[0] * X0[k] + tip.p_task[1] * Y0[k])),
                            1e-13);
    /* held arm on a moving carrier: v = (dx0, dy0) - alphadot k x (p - r0); at joint 1 this is
     * eq. (20)'s [xdot0 + l0 adot cos a, ydot0 - l0 adot sin a], whose sign of the second
     * component the paper's A_2 gets wrong (SPEC section 3) */
    const double rx = tip.p[0] - c.x0, ry = tip.p[1] - c.y0;
    const double vx = c.dx0 + c.dalpha * ry, vy = c.dy0 - c.dalpha * rx;
    ck_assert_double_lt(fabs(tip.v[0] - vx) + fabs(tip.v[1] - vy), 1e-15);
    /* flexible deflection moves the tip along link 2's normal, in both frames */
    s.q[0] = 1e-3;
    s.q[1] = -4e-4;
    ufm_tip_t t2;
    ck_assert_int_eq(ufm_amm_tip(&md, &s, &c, 0.6, &t2), UFM_MODEL_OK);
    const double w = t2.w_tip;
    printf("w(l2) = %.3e m: task-frame shift (%.3e, %.3e) m\n", w, t2.p_task[0] - tip.p_task[0],
           t2.p_task[1] - tip.p_task[1]);
    ck_assert_double_lt(fabs(w - 6e-4), 1e-15);
    /* normal of link 2 along -X in the task frame is (-sin th12, cos th12) = (0, -1) */
    ck_assert_double_lt(fabs(t2.p_task[0] - tip.p_task[0]), 1e-15);
    ck_assert_double_lt(fabs(t2.p_task[1] - tip.p_task[1] + w), 1e-15);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("model_tip");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_task_frame);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
