/* Static wet sag of link 2: joints held, water on, gravity, link 2 horizontal. Against the
 * Euler-Bernoulli cantilever: distributed load (rho2 - rho_f A_d) g gives q L^4 / (8 EI), the tip
 * load m g gives m g L^3 / (3 EI) (the tip mass is not wetted). */
#include "model_test_util.h"
#include "ufm_check.h"

static int still(const void *ctx, double t, ufm_carrier_t *out)
{
    (void)t;
    *out = *(const ufm_carrier_t *)ctx;
    return 0;
}

START_TEST(test_wet_sag)
{
    const ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_amm_model_t md;
    ut_init(&p, &md);
    /* arm along -X, both links horizontal (theta1 = pi, theta2 = 0, alpha = 0) */
    ufm_carrier_t c = ut_carrier_still(0, 0, 0);
    const double x0[4] = {UT_PI, 0, 0, 0}, v0[4] = {0};
    ufm_amm_terms_t tm;
    ck_assert_int_eq(ufm_amm_eval(&md, x0, v0, &c, &tm), UFM_MODEL_OK);
    /* the modal rows are linear in q at rest: K q = Q_q - h_q(q = 0) */
    double r[2], Kd[4][4] = {{0}}, qs[2];
    for (int i = 0; i < 2; ++i) {
        r[i] = tm.hydro.Q[2 + i] - tm.h[2 + i];
        for (int j = 0; j < 2; ++j) Kd[i][j] = md.modes.K[i][j];
    }
    ck_assert_int_eq(ufm_spd_solve(2, (const double (*)[4])Kd, r, qs), UFM_MODEL_OK);
    const double w_static = qs[0] * md.modes.phiL[0] + qs[1] * md.modes.phiL[1];

    const double L = p.l2, qd = (p.rho2 - p.rho_f * p.A_d) * p.g, P = p.m_tip * p.g;
    const double eb_dist = qd * L * L * L * L / (8 * p.EI), eb_tip = P * L * L * L / (3 * p.EI);
    const double eb = eb_dist + eb_tip;

    /* and dynamically: released from q = 0 with damping on, settled after 4 s */
    ufm_amm_state_t s = {0};
    s.theta[0] = UT_PI;
    ufm_amm_input_t u = {{0, 0}, {1, 1}, {0, 0}};
    ufm_carrier_src_t src = {still, &c};
    for (int k = 0; k < 8000; ++k) ck_assert_int_eq(ufm_amm_step(&md, &s, &u, &src, 5e-4), UFM_MODEL_OK);
    ufm_tip_t tip;
    ufm_amm_tip(&md, &s, &c, 0.6, &tip);
    const double joint1_y = p.l0;   /* alpha = 0: joint 1 at (0, l0) */
    const double sag_dyn = joint1_y - tip.p[1];
    printf("wet sag of link 2 (horizontal, joints held): AMM static %.4e m, AMM settled after 4 s "
           "%.4e m (tip y drop), Euler-Bernoulli %.4e m = %.4e distributed ((rho2 - rho_f A_d) g = "
           "%.2f N/m) + %.4e tip (m g); AMM/EB = %.4f\n", w_static, sag_dyn, eb, eb_dist, qd,
           eb_tip, w_static / eb);
    ck_assert_double_gt(w_static, 0.0);   /* w along n2 = -Y here: downward */
    ck_assert_double_lt(fabs(w_static / eb - 1.0), 0.10);
    ck_assert_double_lt(fabs(sag_dyn / w_static - 1.0), 0.01);
    ck_assert_double_lt(fabs(tip.w_tip - w_static), 0.01 * w_static);

    /* the distributed part alone (SPEC quotes 2.4e-4 m): tip mass off */
    ufm_arm_params_t p0 = p;
    p0.m_tip = 0.0;
    ufm_amm_model_t m0;
    ut_init(&p0, &m0);
    ck_assert_int_eq(ufm_amm_eval(&m0, x0, v0, &c, &tm), UFM_MODEL_OK);
    for (int i = 0; i < 2; ++i) {
        r[i] = tm.hydro.Q[2 + i] - tm.h[2 + i];
        for (int j = 0; j < 2; ++j) Kd[i][j] = m0.modes.K[i][j];
    }
    ck_assert_int_eq(ufm_spd_solve(2, (const double (*)[4])Kd, r, qs), UFM_MODEL_OK);
    const double w0 = qs[0] + qs[1];
    printf("distributed load only (m = 0): AMM %.4e m, Euler-Bernoulli %.4e m (SPEC: about 2.4e-4 "
           "m); AMM/EB = %.4f\n", w0, eb_dist, w0 / eb_dist);
    ck_assert_double_lt(fabs(w0 / eb_dist - 1.0), 0.10);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("model_statics");
    TCase *tc = tcase_create("core");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_wet_sag);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
