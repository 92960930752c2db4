/* The controller's slow terms (slow_terms.h) are the AMM model's terms at q = 0, qd = 0:
 * the same numbers, bit for bit, and their inverse N is the inverse of the 4x4 mass matrix. */
#include "model_test_util.h"
#include "ufm_check.h"

START_TEST(test_slow_equals_amm_at_q0)
{
    const ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_amm_model_t md;
    ut_init(&p, &md);
    unsigned long long seed = 77;
    double worst_inv = 0.0, worst_acc = 0.0;
    for (int trial = 0; trial < 100; ++trial) {
        const double th[2] = {ut_rand(&seed, -3.5, 3.5), ut_rand(&seed, -3, 3)};
        const double dth[2] = {ut_rand(&seed, -2, 2), ut_rand(&seed, -2, 2)};
        ufm_carrier_t c = ut_carrier_still(ut_rand(&seed, -1, 1), ut_rand(&seed, -1, 1),
                                           ut_rand(&seed, -0.5, 0.5));
        c.dx0 = -0.1;
        c.dy0 = 0.01;
        c.dalpha = 0.02;
        c.ddy0 = ut_rand(&seed, -0.1, 0.1);
        ufm_slow_terms_t sl;
        ck_assert_int_eq(ufm_slow_terms_fill(&md, th, dth, &c, &sl), UFM_MODEL_OK);
        const double x[4] = {th[0], th[1], 0, 0}, v[4] = {dth[0], dth[1], 0, 0};
        ufm_amm_terms_t tm;
        ck_assert_int_eq(ufm_amm_eval(&md, x, v, &c, &tm), UFM_MODEL_OK);
        for (int i = 0; i < 2; ++i) {
            for (int j = 0; j < 2; ++j) {
                ck_assert(sl.M_thth[i][j] == tm.M_tot[i][j]);
                ck_assert(sl.M_thq[i][j] == tm.M_tot[i][2 + j]);
                ck_assert(sl.M_qq[i][j] == tm.M_tot[2 + i][2 + j]);
            }
            ck_assert(sl.C_r[i] == tm.h[i]);
            ck_assert(sl.C_f[i] == tm.h[2 + i]);
            ck_assert(sl.F_theta[i] == tm.hydro.Q[i]);
            ck_assert(sl.F_q[i] == tm.hydro.Q[2 + i]);
            ck_assert(sl.K_q[i] == md.modes.K[i][i]);
        }
        /* N M = I */
        double N[4][4];
        for (int i = 0; i < 2; ++i)
            for (int j = 0; j < 2; ++j) {
                N[i][j] = sl.N_thth[i][j];
                N[i][2 + j] = sl.N_thq[i][j];
                N[2 + i][j] = sl.N_qth[i][j];
                N[2 + i][2 + j] = sl.N_qq[i][j];
            }
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) {
                double s = 0;
                for (int k = 0; k < 4; ++k) s += N[i][k] * tm.M_tot[k][j];
                worst_inv = fmax(worst_inv, fabs(s - (i == j)));
            }
        /* the slow model's accelerations N ([tau; 0] + F - C) equal the plant's at q = 0, qd = 0
         * with zero damping force (qd = 0) */
        ufm_amm_state_t s = {0};
        s.theta[0] = th[0];
        s.theta[1] = th[1];
        s.dtheta[0] = dth[0];
        s.dtheta[1] = dth[1];
        ufm_amm_input_t u = {{ut_rand(&seed, -100, 100), ut_rand(&seed, -100, 100)}, {0, 0}, {0, 0}};
        double a[4];
        ck_assert_int_eq(ufm_amm_accel(&md, &s, &u, &c, a, NULL), UFM_MODEL_OK);
        const double f[4] = {u.tau[0] + sl.F_theta[0] - sl.C_r[0], u.tau[1] + sl.F_theta[1] - sl.C_r[1],
                             sl.F_q[0] - sl.C_f[0], sl.F_q[1] - sl.C_f[1]};
        for (int i = 0; i < 4; ++i) {
            double ai = 0;
            for (int k = 0; k < 4; ++k) ai += N[i][k] * f[k];
            worst_acc = fmax(worst_acc, fabs(ai - a[i]) / (1.0 + fabs(a[i])));
        }
        const double kmin = fmin(sl.K_q[0], sl.K_q[1]);
        ck_assert_double_lt(fabs(sl.eps * sl.eps * kmin - 1.0), 1e-14);
    }
    ufm_slow_terms_t sl;
    const double th[2] = {3.4, 0.26}, dth[2] = {0, 0};
    ufm_carrier_t c = ut_carrier_still(0, 0, 0);
    ufm_slow_terms_fill(&md, th, dth, &c, &sl);
    printf("slow terms == AMM terms at q = 0 (bitwise, 100 states); max |N M - I| = %.1e; max slow "
           "vs plant acceleration difference %.1e; K_q = (%.6g, %.6g) N/m, eps = %.6e\n",
           worst_inv, worst_acc, sl.K_q[0], sl.K_q[1], sl.eps);
    ck_assert_double_lt(worst_inv, 1e-12);
    ck_assert_double_lt(worst_acc, 1e-10);
}
END_TEST

START_TEST(test_slow_bad_args)
{
    const ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_amm_model_t md;
    ut_init(&p, &md);
    const double th[2] = {0, 0};
    ufm_carrier_t c = ut_carrier_still(0, 0, 0);
    ck_assert_int_eq(ufm_slow_terms_fill(&md, th, th, &c, NULL), UFM_MODEL_EINVAL);
    ck_assert_int_eq(ufm_slow_terms_fill(NULL, th, th, &c, NULL), UFM_MODEL_EINVAL);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("model_slow");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_slow_equals_amm_at_q0);
    tcase_add_test(tc, test_slow_bad_args);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
