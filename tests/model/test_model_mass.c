/* The mass matrix of eq. (19): symmetric positive definite over the workspace (dry and with the
 * added mass), independent of theta1 and of the carrier, and the Hessian of the generated kinetic
 * energy (T = 1/2 v^T M v with the carrier at rest). */
#include "model_test_util.h"
#include "ufm_check.h"

START_TEST(test_spd_over_workspace)
{
    for (int wet = 0; wet < 2; ++wet) {
        ufm_arm_params_t p = ufm_spec_arm_params();
        p.water = wet;
        ufm_amm_model_t md;
        ut_init(&p, &md);
        double min_pivot = 1e30, max_asym = 0.0;
        int n = 0;
        const double qs[3] = {-0.02, 0.0, 0.02};
        for (int a = 0; a <= 72; ++a)
            for (int b = 0; b < 9; ++b) {
                const double x[4] = {0.3, -UT_PI + a * UT_PI / 36, qs[b % 3], qs[b / 3] * 0.2};
                const double v[4] = {0.5, -0.5, 0.1, 0.1};
                ufm_carrier_t c = ut_carrier_still(0, 0, 0.2);
                ufm_amm_terms_t tm;
                ck_assert_int_eq(ufm_amm_eval(&md, x, v, &c, &tm), UFM_MODEL_OK);
                /* smallest Cholesky pivot (squared) as a positivity margin */
                double L[4][4] = {{0}};
                for (int j = 0; j < 4; ++j) {
                    double d = tm.M_tot[j][j];
                    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
                    ck_assert_msg(d > 0.0, "not positive definite at th2 = %g", x[1]);
                    min_pivot = fmin(min_pivot, d);
                    L[j][j] = sqrt(d);
                    for (int i = j + 1; i < 4; ++i) {
                        double s = tm.M_tot[i][j];
                        for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
                        L[i][j] = s / L[j][j];
                    }
                }
                for (int i = 0; i < 4; ++i)
                    for (int j = 0; j < 4; ++j)
                        max_asym = fmax(max_asym, fabs(tm.M_tot[i][j] - tm.M_tot[j][i]));
                ++n;
            }
        printf("%s: M%s SPD at %d configurations (theta2 in [-pi, pi], |q| <= 0.02 m), smallest "
               "Cholesky pivot %.4f, max |M - M^T| = %.1e\n", wet ? "wet" : "dry",
               wet ? " + M_added" : "", n, min_pivot, max_asym);
        ck_assert_double_eq(max_asym, 0.0);
    }
}
END_TEST

START_TEST(test_mass_is_hessian_of_T)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    ufm_amm_model_t md;
    ut_init(&p, &md);
    unsigned long long seed = 9;
    double worst = 0;
    for (int trial = 0; trial < 100; ++trial) {
        ufm_amm_state_t s = {0};
        s.theta[0] = ut_rand(&seed, -3, 3);
        s.theta[1] = ut_rand(&seed, -3, 3);
        s.q[0] = ut_rand(&seed, -0.02, 0.02);
        s.q[1] = ut_rand(&seed, -0.02, 0.02);
        s.dtheta[0] = ut_rand(&seed, -2, 2);
        s.dtheta[1] = ut_rand(&seed, -2, 2);
        s.dq[0] = ut_rand(&seed, -1, 1);
        s.dq[1] = ut_rand(&seed, -1, 1);
        ufm_carrier_t c = ut_carrier_still(ut_rand(&seed, -3, 3), ut_rand(&seed, -3, 3),
                                           ut_rand(&seed, -1, 1));
        const double x[4] = {s.theta[0], s.theta[1], s.q[0], s.q[1]};
        const double v[4] = {s.dtheta[0], s.dtheta[1], s.dq[0], s.dq[1]};
        ufm_amm_terms_t tm, tm2;
        ck_assert_int_eq(ufm_amm_eval(&md, x, v, &c, &tm), UFM_MODEL_OK);
        double T, U, vMv = 0;
        ufm_amm_energy(&md, &s, &c, &T, &U);
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) vMv += v[i] * tm.M[i][j] * v[j];
        worst = fmax(worst, fabs(T - 0.5 * vMv) / T);
        ck_assert_double_lt(fabs(T - 0.5 * vMv), 1e-12 * T);
        /* M(theta, q) does not depend on theta1 or the carrier pose */
        const double x2[4] = {x[0] + 1.0, x[1], x[2], x[3]};
        ufm_carrier_t c2 = ut_carrier_still(1, 2, 0.5);
        ck_assert_int_eq(ufm_amm_eval(&md, x2, v, &c2, &tm2), UFM_MODEL_OK);
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) ck_assert(tm.M[i][j] == tm2.M[i][j]);
    }
    printf("max |T - 1/2 v^T M v| / T = %.1e over 100 random states\n", worst);
}
END_TEST

/* The generated T and U against a brute-force evaluation of eqs. (16)-(17) written here by hand:
 * velocities of the points of both links from the vector kinematics, integrated by 64-point
 * Gauss-Legendre over the mode shapes themselves (not the modal constants), plus the tip mass
 * and the hubs. Carrier moving, all rates non-zero. */
static void gl64(double a, double b, double x[64], double w[64])
{
    /* 4 panels of the 16-point rule, nodes by Newton on P_16 */
    for (int i = 0; i < 16; ++i) {
        double z = cos(UT_PI * (i + 0.75) / 16.5), dp = 1;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1, p1 = z;
            for (int k = 2; k <= 16; ++k) {
                const double p2 = ((2.0 * k - 1) * z * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = 16 * (z * p1 - p0) / (z * z - 1);
            z -= p1 / dp;
        }
        for (int pn = 0; pn < 4; ++pn) {
            const double h = (b - a) / 4;
            x[pn * 16 + i] = a + h * (pn + 0.5 * (z + 1));
            w[pn * 16 + i] = 0.5 * h * 2.0 / ((1 - z * z) * dp * dp);
        }
    }
}

START_TEST(test_energy_brute_force)
{
    const ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_amm_model_t md;
    ut_init(&p, &md);
    unsigned long long seed = 21;
    double worstT = 0, worstU = 0;
    for (int trial = 0; trial < 20; ++trial) {
        ufm_amm_state_t s = {0};
        s.theta[0] = ut_rand(&seed, -3, 3);
        s.theta[1] = ut_rand(&seed, -3, 3);
        s.q[0] = ut_rand(&seed, -0.02, 0.02);
        s.q[1] = ut_rand(&seed, -0.02, 0.02);
        s.dtheta[0] = ut_rand(&seed, -2, 2);
        s.dtheta[1] = ut_rand(&seed, -2, 2);
        s.dq[0] = ut_rand(&seed, -1, 1);
        s.dq[1] = ut_rand(&seed, -1, 1);
        ufm_carrier_t c = ut_carrier_still(ut_rand(&seed, -3, 3), ut_rand(&seed, -3, 3),
                                           ut_rand(&seed, -1, 1));
        c.dx0 = ut_rand(&seed, -1, 1);
        c.dy0 = ut_rand(&seed, -1, 1);
        c.dalpha = ut_rand(&seed, -1, 1);
        double Tg, Ug;
        ufm_amm_energy(&md, &s, &c, &Tg, &Ug);

        const double a = c.alpha, w1 = s.dtheta[0] - c.dalpha, w2 = s.dtheta[0] + s.dtheta[1] - c.dalpha;
        const double ps1 = s.theta[0] - a, ps2 = s.theta[0] + s.theta[1] - a;
        const double J1[2] = {c.x0 + p.l0 * sin(a), c.y0 + p.l0 * cos(a)};
        const double vJ1[2] = {c.dx0 + p.l0 * c.dalpha * cos(a), c.dy0 - p.l0 * c.dalpha * sin(a)};
        const double e1[2] = {cos(ps1), sin(ps1)}, n1[2] = {-sin(ps1), cos(ps1)};
        const double e2[2] = {cos(ps2), sin(ps2)}, n2[2] = {-sin(ps2), cos(ps2)};
        double xs[64], ws[64], T = 0, U = 0;
        gl64(0, p.l1, xs, ws);
        for (int k = 0; k < 64; ++k) {
            const double v[2] = {vJ1[0] + xs[k] * w1 * n1[0], vJ1[1] + xs[k] * w1 * n1[1]};
            T += 0.5 * p.rho1 * ws[k] * (v[0] * v[0] + v[1] * v[1]);
            U += p.rho1 * p.g * ws[k] * (J1[1] + xs[k] * e1[1]);
        }
        gl64(0, p.l2, xs, ws);
        for (int k = 0; k <= 64; ++k) {   /* k = 64: the tip */
            const double x = k < 64 ? xs[k] : p.l2;
            double wv = 0, wd = 0, f[3];
            for (int i = 0; i < 2; ++i) {
                ufm_mode_shape(&md.modes, i, x, f);
                wv += f[0] * s.q[i];
                wd += f[0] * s.dq[i];
            }
            double r[2], v[2];
            for (int j = 0; j < 2; ++j) {
                r[j] = J1[j] + p.l1 * e1[j] + x * e2[j] + wv * n2[j];
                v[j] = vJ1[j] + p.l1 * w1 * n1[j] + x * w2 * n2[j] + wd * n2[j] - wv * w2 * e2[j];
            }
            const double mass = k < 64 ? p.rho2 * ws[k] : p.m_tip;
            T += 0.5 * mass * (v[0] * v[0] + v[1] * v[1]);
            U += mass * p.g * r[1];
        }
        T += 0.5 * p.J_hub[0] * w1 * w1 + 0.5 * p.J_hub[1] * w2 * w2;
        for (int i = 0; i < 2; ++i)
            for (int j = 0; j < 2; ++j) U += 0.5 * md.modes.K[i][j] * s.q[i] * s.q[j];
        worstT = fmax(worstT, fabs(Tg - T) / T);
        worstU = fmax(worstU, fabs(Ug - U) / (1 + fabs(U)));
        ck_assert_msg(fabs(Tg - T) < 1e-12 * T, "T: %.15g vs %.15g", Tg, T);
        ck_assert_msg(fabs(Ug - U) < 1e-12 * (1 + fabs(U)), "U: %.15g vs %.15g", Ug, U);
    }
    printf("generated T, U vs brute-force quadrature of eqs. (16)-(17): max relative difference "
           "%.1e (T), %.1e (U)\n", worstT, worstU);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("model_mass");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_spd_over_workspace);
    tcase_add_test(tc, test_mass_is_hessian_of_T);
    tcase_add_test(tc, test_energy_brute_force);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
