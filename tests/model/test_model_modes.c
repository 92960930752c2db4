/* Mode shapes of link 2 (SPEC section 3) and the frequencies of link 2 with the joints held,
 * against SPEC section 2's check figures. */
#include "model_test_util.h"
#include "ufm_check.h"

static double hz(double omega) { return omega / (2.0 * UT_PI); }

START_TEST(test_roots_without_tip_mass)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.m_tip = 0.0;
    ufm_modes_t md;
    ck_assert_int_eq(ufm_modes_init(&p, &md), UFM_MODEL_OK);
    /* the classical clamped-free roots 1.87510407, 4.69409113 */
    printf("modes m=0: betaL = %.9f %.9f\n", md.betaL[0], md.betaL[1]);
    ck_assert_double_eq_tol(md.betaL[0], 1.875104069, 1e-8);
    ck_assert_double_eq_tol(md.betaL[1], 4.694091133, 1e-8);
    for (int i = 0; i < UFM_N_MODES; ++i)
        ck_assert_double_lt(fabs(ufm_modes_freq_eq(md.betaL[i], md.mu, NULL)), 1e-13);
}
END_TEST

/* Boundary conditions: phi(0) = phi'(0) = 0, phi''(L) = 0, phi(L) = 1, and the shear condition
 * EI phi'''(L) = -m omega^2 phi(L)... checked through phi'' by a central difference. */
START_TEST(test_boundary_conditions)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_modes_t md;
    ck_assert_int_eq(ufm_modes_init(&p, &md), UFM_MODEL_OK);
    for (int i = 0; i < UFM_N_MODES; ++i) {
        double f0[3], fL[3], a[3], b[3];
        ufm_mode_shape(&md, i, 0.0, f0);
        ufm_mode_shape(&md, i, p.l2, fL);
        const double hh = 1e-4;
        ufm_mode_shape(&md, i, p.l2 - hh, a);
        ufm_mode_shape(&md, i, p.l2 - 2 * hh, b);
        const double d3 = (3 * fL[2] - 4 * a[2] + b[2]) / (2 * hh);   /* one-sided, O(h^2) */
        const double shear = p.EI * d3, inertia = -p.m_tip * md.omega_air[i] * md.omega_air[i] * fL[0];
        printf("mode %d: phi(0)=%.1e phi'(0)=%.1e phi''(L)=%.1e phi(L)=%.15f EI phi'''(L)=%.6g "
               "-m w^2 phi(L)=%.6g\n", i + 1, f0[0], f0[1], fL[2], fL[0], shear, inertia);
        ck_assert_double_lt(fabs(f0[0]), 1e-12);
        ck_assert_double_lt(fabs(f0[1]), 1e-11);
        ck_assert_double_lt(fabs(fL[2]), 1e-9 * md.beta[i] * md.beta[i]);
        ck_assert_double_eq_tol(fL[0], 1.0, 1e-13);
        ck_assert_double_lt(ut_rel(shear, inertia), 1e-4);
    }
}
END_TEST

/* Orthogonality: M34 = 0 (A9) and K_q diagonal (A11, A12), K_ii = omega_i^2 M_ii. */
START_TEST(test_orthogonality)
{
    const double masses[2] = {2.0, 0.0};
    for (int c = 0; c < 2; ++c) {
        ufm_arm_params_t p = ufm_spec_arm_params();
        p.m_tip = masses[c];
        ufm_modes_t md;
        ck_assert_int_eq(ufm_modes_init(&p, &md), UFM_MODEL_OK);
        const double m34 = md.Mq[0][1] / sqrt(md.Mq[0][0] * md.Mq[1][1]);
        const double k12 = md.K[0][1] / sqrt(md.K[0][0] * md.K[1][1]);
        printf("m=%.0f: Mq = [%.12g %.3g; . %.12g] kg, K = [%.12g %.3g; . %.12g] N/m, "
               "M34/sqrt(M33 M44) = %.2e, K12/sqrt(K11 K22) = %.2e\n", masses[c], md.Mq[0][0],
               md.Mq[0][1], md.Mq[1][1], md.K[0][0], md.K[0][1], md.K[1][1], m34, k12);
        ck_assert_double_lt(fabs(m34), 1e-12);
        ck_assert_double_lt(fabs(k12), 1e-12);
        for (int i = 0; i < UFM_N_MODES; ++i) {
            const double w2 = md.omega_air[i] * md.omega_air[i];
            ck_assert_double_lt(ut_rel(md.K[i][i], w2 * md.Mq[i][i]), 1e-11);
        }
    }
}
END_TEST

/* Frequencies of link 2 with the joints held: from the modal matrices, and from the full 4x4
 * model's M_qq block at several joint angles, in air and in water. */
START_TEST(test_frequencies)
{
    const double masses[2] = {2.0, 0.0};
    const double spec[2][2] = {{28.5, 193.6}, {36.7, 229.9}};
    unsigned long long seed = 42;
    for (int c = 0; c < 2; ++c) {
        ufm_arm_params_t p = ufm_spec_arm_params();
        p.m_tip = masses[c];
        p.water = 0;
        ufm_amm_model_t md;
        ut_init(&p, &md);
        double lam[2];
        ut_eig2((const double (*)[2])md.modes.K, (const double (*)[2])md.modes.Mq, lam);
        const double f_air[2] = {hz(sqrt(lam[0])), hz(sqrt(lam[1]))};
        printf("m=%.0f in air: f1 = %.3f Hz (SPEC %.1f), f2 = %.3f Hz (SPEC %.1f)\n", masses[c],
               f_air[0], spec[c][0], f_air[1], spec[c][1]);
        ck_assert_double_eq_tol(f_air[0], spec[c][0], 0.06);
        ck_assert_double_eq_tol(f_air[1], spec[c][1], 0.06);
        ck_assert_double_lt(ut_rel(f_air[0], hz(md.modes.omega_air[0])), 1e-12);

        ufm_arm_params_t pw = p;
        pw.water = 1;
        ufm_amm_model_t mw;
        ut_init(&pw, &mw);
        for (int trial = 0; trial < 5; ++trial) {
            const double x[4] = {ut_rand(&seed, -UT_PI, UT_PI), ut_rand(&seed, -2.5, 2.5), 0, 0};
            const double v[4] = {0};
            ufm_carrier_t car = ut_carrier_still(0.3, -0.2, ut_rand(&seed, -1, 1));
            ufm_amm_terms_t ta, tw;
            ck_assert_int_eq(ufm_amm_eval(&md, x, v, &car, &ta), UFM_MODEL_OK);
            ck_assert_int_eq(ufm_amm_eval(&mw, x, v, &car, &tw), UFM_MODEL_OK);
            double Ma[2][2], Mw[2][2], la[2], lw[2];
            for (int i = 0; i < 2; ++i)
                for (int j = 0; j < 2; ++j) {
                    Ma[i][j] = ta.M_tot[2 + i][2 + j];
                    Mw[i][j] = tw.M_tot[2 + i][2 + j];
                }
            ut_eig2((const double (*)[2])md.modes.K, (const double (*)[2])Ma, la);
            ut_eig2((const double (*)[2])mw.modes.K, (const double (*)[2])Mw, lw);
            const double fa1 = hz(sqrt(la[0])), fa2 = hz(sqrt(la[1]));
            const double fw1 = hz(sqrt(lw[0])), fw2 = hz(sqrt(lw[1]));
            const double d1 = 100.0 * (1.0 - fw1 / fa1), d2 = 100.0 * (1.0 - fw2 / fa2);
            if (trial == 0)
                printf("m=%.0f 4x4 model, joints held: air %.3f / %.3f Hz, wet %.3f / %.3f Hz "
                       "(lowered %.2f %% / %.2f %%)\n", masses[c], fa1, fa2, fw1, fw2, d1, d2);
            ck_assert_double_lt(ut_rel(fa1, f_air[0]), 1e-10);
            ck_assert_double_lt(ut_rel(fa2, f_air[1]), 1e-10);
            /* Independent prediction from the continuous modal integral (the model sums over
             * unit midpoints, an O(dx^2) difference): f_wet / f_air = sqrt(M_ii / (M_ii + ma Ipp_ii))
             * for each (decoupled) mode. */
            const double ma = pw.rho_f * pw.C_M * pw.A_d;
            double pred[2];
            for (int i = 0; i < 2; ++i)
                pred[i] = 100.0 * (1.0 - sqrt(md.modes.Mq[i][i]
                                              / (md.modes.Mq[i][i] + ma * md.modes.Ipp[i][i])));
            if (trial == 0)
                printf("m=%.0f continuous-integral prediction: lowered %.2f %% / %.2f %%\n",
                       masses[c], pred[0], pred[1]);
            ck_assert_double_eq_tol(d1, pred[0], 0.25);
            ck_assert_double_eq_tol(d2, pred[1], 0.25);
            /* exact: the added modal mass is ma sum_k dx phi_i phi_j at the unit midpoints */
            for (int i = 0; i < 2; ++i)
                for (int j = 0; j < 2; ++j) {
                    double sum = 0.0;
                    const double dx = pw.l2 / pw.n_units;
                    for (int k = 0; k < pw.n_units; ++k) {
                        double fi[3], fj[3];
                        ufm_mode_shape(&mw.modes, i, (k + 0.5) * dx, fi);
                        ufm_mode_shape(&mw.modes, j, (k + 0.5) * dx, fj);
                        sum += dx * fi[0] * fj[0];
                    }
                    ck_assert_double_lt(fabs(tw.hydro.M_added[2 + i][2 + j] - ma * sum), 1e-12);
                }
            /* SPEC: "added mass lowers them by 5-7 %"; from SPEC's own parameters mode 1 with the
             * 2 kg (unwetted) tip mass comes out at 4.5 % and m = 0 at 7.3 %: bracket [4, 8] % */
            ck_assert_double_gt(d1, 4.0);
            ck_assert_double_lt(d1, 8.0);
            ck_assert_double_gt(d2, 4.0);
            ck_assert_double_lt(d2, 8.0);
        }
    }
}
END_TEST

START_TEST(test_bad_params)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_modes_t md;
    p.EI = -1.0;
    ck_assert_int_eq(ufm_modes_init(&p, &md), UFM_MODEL_EINVAL);
    p = ufm_spec_arm_params();
    p.l2 = NAN;
    ck_assert_int_eq(ufm_modes_init(&p, &md), UFM_MODEL_EINVAL);
    p = ufm_spec_arm_params();
    p.n_units = UFM_MAX_UNITS + 1;
    ufm_amm_model_t am;
    ck_assert_int_eq(ufm_amm_init(&p, &am), UFM_MODEL_EINVAL);
    ck_assert_str_ne(ufm_model_strerror(UFM_MODEL_ENOROOT), "");
}
END_TEST

int main(void)
{
    Suite *s = suite_create("model_modes");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_roots_without_tip_mass);
    tcase_add_test(tc, test_boundary_conditions);
    tcase_add_test(tc, test_orthogonality);
    tcase_add_test(tc, test_frequencies);
    tcase_add_test(tc, test_bad_params);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
