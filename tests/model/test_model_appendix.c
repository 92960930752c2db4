/* The generated eq. (19) against the paper's appendix (A1)-(A16), numerically, where the OCR is
 * legible. J_hub = 0 here (the paper has no hub inertias).
 *
 * Confirmed (to rounding, at random states and carrier motions):
 *   A1 M11, A2 M12, A3 M13, A4 M14, A6 M23, A7 M24, A8 M33, A9 M34 = 0, A10 M44;
 *   A5 M22: only its legible tip-mass part "(l2^2 + sum phi_i(l2)^2 q_i^2) m" can be read; the
 *     rest is taken as rho2 int x^2 + rho2 sum int phi_i^2 q_i^2 (the pattern of A2);
 *   A15 C_f1 and A16 C_f2 completely, with two corrections: the gravity term has the opposite
 *     sign (see below), and A16's centrifugal term reads q_1 where q_2 belongs;
 *   A14 C_r2 completely, with q_i qddot_i read as q_i qdot_i (OCR) and the same gravity sign;
 *   A13 C_r1 at q = 0, qdot = 0 only (its middle is garbled), and only for states with
 *     alphadot * theta1dot = 0: the appendix has a term
 *     -1/2 rho1 l0 l1^2 alphadot theta1dot cos(theta1) that the Lagrange equations do not give
 *     (link 1's joint moves with the carrier point, whose acceleration holds alphadot^2 only), and
 *     its "l0 alphadot cos theta1" inside the first bracket is read as l0 alphadot^2 cos theta1;
 *     its "l0 l2^2 alphadot^2 cos(theta1 + theta2)" is dimensionally l0 l2 (l2 = 1 m here).
 * Not confirmed: the gravity sign. Every gravity term of A13-A16 has the opposite sign to the
 *   derivation from eq. (17) with gravity along -Y (SPEC section 3), e.g. A15's
 *   "-2 g cos(theta1 + theta2 - alpha)(...)" where dU/dq1 = +g cos(theta1 + theta2 - alpha)(...).
 *   The derivation's sign is the physical one: test_model_statics sees link 2 sag downward and
 *   test_model_energy conserves T + U with it. The garbled part of A13 (terms in q_i) and the A5
 *   head could not be checked at all. A13's legible qdot term
 *   2 l1 sum(...) qdot_i sin(th2) (2 alphadot - 2 th1dot - th2dot) differs from the derivation's
 *   -2 l1 sum(...) qdot_i sin(th2) (th1dot + th2dot - alphadot) (the missing -l1 sin th2 th2dot
 *   sum(...) qdot_i may sit in the garbled part); the derivation's is the one that conserves
 *   energy (test_model_energy). */
#include "model_test_util.h"
#include "ufm_check.h"

typedef struct {
    double th1, th2, q[2], dth1, dth2, dq[2];
    ufm_carrier_t c;
} st_t;

static st_t rand_state(unsigned long long *seed, int q_zero)
{
    st_t s;
    s.th1 = ut_rand(seed, -UT_PI, UT_PI);
    s.th2 = ut_rand(seed, -UT_PI, UT_PI);
    s.dth1 = ut_rand(seed, -2, 2);
    s.dth2 = ut_rand(seed, -2, 2);
    for (int i = 0; i < 2; ++i) {
        s.q[i] = q_zero ? 0.0 : ut_rand(seed, -0.02, 0.02);
        s.dq[i] = ut_rand(seed, -0.5, 0.5);
    }
    s.c.x0 = ut_rand(seed, -3, 3);
    s.c.y0 = ut_rand(seed, -3, 3);
    s.c.alpha = ut_rand(seed, -1, 1);
    s.c.dx0 = ut_rand(seed, -1, 1);
    s.c.dy0 = ut_rand(seed, -1, 1);
    s.c.dalpha = ut_rand(seed, -0.5, 0.5);
    s.c.ddx0 = ut_rand(seed, -2, 2);
    s.c.ddy0 = ut_rand(seed, -2, 2);
    s.c.ddalpha = ut_rand(seed, -1, 1);
    return s;
}

static void model_terms(const ufm_amm_model_t *md, const st_t *s, ufm_amm_terms_t *tm)
{
    const double x[4] = {s->th1, s->th2, s->q[0], s->q[1]};
    const double v[4] = {s->dth1, s->dth2, s->dq[0], s->dq[1]};
    ck_assert_int_eq(ufm_amm_eval(md, x, v, &s->c, tm), UFM_MODEL_OK);
}

static ufm_arm_params_t paper_params(void)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    p.J_hub[0] = p.J_hub[1] = 0.0;
    return p;
}

START_TEST(test_mass_matrix_A1_A10)
{
    const ufm_arm_params_t p = paper_params();
    ufm_amm_model_t md;
    ut_init(&p, &md);
    const ufm_modes_t *mo = &md.modes;
    const double r1 = p.rho1, r2 = p.rho2, l1 = p.l1, l2 = p.l2, m = p.m_tip;
    const double *pl = mo->phiL;
    unsigned long long seed = 1;
    double worst = 0.0;
    for (int trial = 0; trial < 200; ++trial) {
        const st_t s = rand_state(&seed, 0);
        ufm_amm_terms_t tm;
        model_terms(&md, &s, &tm);
        const double c2 = cos(s.th2), s2 = sin(s.th2);
        double sqq = 0, sqqL = 0, sq = 0, sqL = 0;
        for (int i = 0; i < 2; ++i) {
            sqq += mo->Ipp[i][i] * s.q[i] * s.q[i];
            sqqL += pl[i] * pl[i] * s.q[i] * s.q[i];
            sq += mo->Iphi[i] * s.q[i];
            sqL += pl[i] * s.q[i];
        }
        double A[4][4];
        A[0][0] = r1 * l1 * l1 * l1 / 3 + r2 * (l1 * l1 * l2 + l2 * l2 * l2 / 3) + r2 * sqq
                  + 2 * r2 * l1 * c2 * l2 * l2 / 2 - 2 * r2 * l1 * s2 * sq
                  + (l1 * l1 + l2 * l2 + 2 * l1 * l2 * c2 + sqqL) * m - 2 * l1 * s2 * sqL * m; /* A1 */
        A[0][1] = r2 * l2 * l2 * l2 / 3 + r2 * sqq + r2 * l1 * c2 * l2 * l2 / 2 - r2 * l1 * s2 * sq
                  + (l2 * l2 + l1 * l2 * c2 + sqqL - l1 * s2 * sqL) * m;                     /* A2 */
        for (int i = 0; i < 2; ++i) {
            A[0][2 + i] = r2 * l1 * mo->Iphi[i] * c2 + r2 * mo->Ixphi[i]
                          + (l1 * pl[i] * c2 + l2 * pl[i]) * m;                              /* A3, A4 */
            A[1][2 + i] = r2 * mo->Ixphi[i] + l2 * pl[i] * m;                                /* A6, A7 */
            A[2 + i][2 + i] = r2 * mo->Ipp[i][i] + pl[i] * pl[i] * m;                        /* A8, A10 */
        }
        A[1][1] = r2 * l2 * l2 * l2 / 3 + r2 * sqq + (l2 * l2 + sqqL) * m;                    /* A5 */
        A[2][3] = 0.0;                                                                        /* A9 */
        for (int i = 0; i < 4; ++i)
            for (int j = i; j < 4; ++j) {
                const double d = fabs(tm.M[i][j] - A[i][j]);
                worst = fmax(worst, d);
                ck_assert_msg(d < 1e-11 * (1.0 + fabs(A[i][j])), "M%d%d: model %.15g appendix %.15g",
                              i + 1, j + 1, tm.M[i][j], A[i][j]);
                ck_assert(tm.M[i][j] == tm.M[j][i]);
            }
    }
    printf("A1-A10: max |M_model - M_appendix| over 200 random states = %.2e\n", worst);
}
END_TEST

/* The appendix's C_f (A15, A16) with the corrections stated at the top; returns C_f_i. */
static double appendix_Cf(const ufm_amm_model_t *md, const st_t *s, int i)
{
    const ufm_arm_params_t *p = &md->p;
    const ufm_modes_t *mo = &md->modes;
    const double r2 = p->rho2, l0 = p->l0, l1 = p->l1, l2 = p->l2, m = p->m_tip, g = p->g;
    const ufm_carrier_t *c = &s->c;
    const double psi2 = s->th1 + s->th2 - c->alpha, w2 = s->dth1 + s->dth2 - c->dalpha;
    const double B = r2 * mo->Iphi[i] + mo->phiL[i] * m;
    const double gravity_sign = +1.0;   /* the appendix has -1 (see top) */
    return 0.5 * (2 * B * (-c->ddx0 * sin(psi2) + c->ddy0 * cos(psi2))
                  - 2 * c->ddalpha * l0 * B * sin(s->th1 + s->th2)
                  - 2 * l1 * B * c->ddalpha * cos(s->th2)
                  - 2 * c->ddalpha * (r2 * mo->Ixphi[i] + l2 * mo->phiL[i] * m)
                  - 2 * (r2 * mo->Ipp[i][i] + mo->phiL[i] * mo->phiL[i] * m) * s->q[i] * w2 * w2
                  - 2 * c->dalpha * c->dalpha * l0 * B * cos(s->th1 + s->th2)
                  + 2 * l1 * (c->dalpha - s->dth1) * (c->dalpha - s->dth1) * B * sin(s->th2)
                  + gravity_sign * 2 * g * cos(psi2) * B);
}

static double appendix_Cr2(const ufm_amm_model_t *md, const st_t *s)
{
    const ufm_arm_params_t *p = &md->p;
    const ufm_modes_t *mo = &md->modes;
    const double r2 = p->rho2, l0 = p->l0, l1 = p->l1, l2 = p->l2, m = p->m_tip, g = p->g;
    const ufm_carrier_t *c = &s->c;
    const double psi2 = s->th1 + s->th2 - c->alpha, w2 = s->dth1 + s->dth2 - c->dalpha;
    const double h2 = 0.5 * r2 * l2 + m, d1 = c->dalpha - s->dth1;
    double Sqq = 0, Sqdq = 0, Sq = 0;
    for (int i = 0; i < 2; ++i) {
        const double Mi = r2 * mo->Ipp[i][i] + mo->phiL[i] * mo->phiL[i] * m;
        const double Bi = r2 * mo->Iphi[i] + mo->phiL[i] * m;
        Sqq += Mi * s->q[i] * s->q[i];
        Sqdq += Mi * s->q[i] * s->dq[i];
        Sq += Bi * s->q[i];
    }
    const double inertial = 0.5 * (
        -2 * (r2 * l2 / 3 + m) * l2 * l2 * c->ddalpha - 2 * Sqq * c->ddalpha + 4 * Sqdq * w2
        - 2 * h2 * l1 * l2 * c->ddalpha * cos(s->th2)
        - 2 * h2 * l0 * l2 * c->ddalpha * sin(s->th1 + s->th2)
        + 2 * h2 * l2 * (-c->ddx0 * sin(psi2) + c->ddy0 * cos(psi2))
        - 2 * Sq * (c->ddx0 * cos(psi2) + c->ddy0 * sin(psi2))
        - 2 * l0 * Sq * c->ddalpha * cos(s->th1 + s->th2)
        + 2 * l1 * Sq * sin(s->th2) * c->ddalpha
        + 2 * h2 * l1 * l2 * d1 * d1 * sin(s->th2)
        - 2 * h2 * c->dalpha * c->dalpha * l0 * l2 * cos(s->th1 + s->th2)
        + 2 * c->dalpha * c->dalpha * l0 * Sq * sin(s->th1 + s->th2)
        + 2 * l1 * d1 * d1 * Sq * cos(s->th2));
    const double grav = h2 * g * l2 * cos(psi2) - g * sin(psi2) * Sq;
    return inertial + grav;   /* appendix: inertial - grav; sign corrected (see top) */
}

/* A13 at q = 0 (see top for the terms left out). */
static double appendix_Cr1_q0(const ufm_amm_model_t *md, const st_t *s)
{
    const ufm_arm_params_t *p = &md->p;
    const ufm_modes_t *mo = &md->modes;
    const double r1 = p->rho1, r2 = p->rho2, l0 = p->l0, l1 = p->l1, l2 = p->l2, m = p->m_tip;
    const double g = p->g;
    const ufm_carrier_t *c = &s->c;
    const double psi1 = s->th1 - c->alpha, psi2 = s->th1 + s->th2 - c->alpha;
    const double a = c->dalpha, aa = c->ddalpha;
    const double h1 = r2 * l2 + m, h2 = 0.5 * r2 * l2 + m;
    const double lin1 = c->ddx0 * sin(psi1) - c->ddy0 * cos(psi1);
    double Sdq = 0;
    for (int i = 0; i < 2; ++i) Sdq += (mo->Iphi[i] * r2 + mo->phiL[i] * m) * s->dq[i];
    const double link1 = 0.5 * r1 * (-l1 * l1 * (lin1 + l0 * a * a * cos(s->th1))
                                     - 2 * l1 * l1 * l1 / 3 * aa - l0 * l1 * l1 * aa * sin(s->th1));
    const double rest = 0.5 * (
        -2 * h1 * l1 * l1 * aa - 2 * (r2 * l2 / 3 + m) * l2 * l2 * aa
        - 4 * h2 * l1 * l2 * aa * cos(s->th2)
        - 2 * h2 * l1 * l2 * (2 * s->dth1 + s->dth2 - 2 * a) * s->dth2 * sin(s->th2)
        - 2 * h1 * l1 * lin1 + 2 * h2 * l2 * (-c->ddx0 * sin(psi2) + c->ddy0 * cos(psi2))
        - 2 * h1 * l0 * l1 * aa * sin(s->th1) - 2 * h2 * l0 * l2 * aa * sin(s->th1 + s->th2)
        - 2 * h1 * l0 * l1 * a * a * cos(s->th1)
        + 2 * l1 * Sdq * sin(s->th2) * (2 * a - 2 * s->dth1 - s->dth2)
        - 2 * h2 * l0 * l2 * a * a * cos(s->th1 + s->th2));
    const double grav = 0.5 * r1 * g * l1 * l1 * cos(psi1) + h1 * l1 * g * cos(psi1)
                        + h2 * g * l2 * cos(psi2);
    return link1 + rest + grav;   /* appendix: ... - grav; sign corrected (see top) */
}

START_TEST(test_bias_A13_A16)
{
    const ufm_arm_params_t p = paper_params();
    ufm_amm_model_t md;
    ut_init(&p, &md);
    unsigned long long seed = 2;
    double w_cf = 0, w_cr2 = 0, w_cr1 = 0, scale = 0;
    for (int trial = 0; trial < 300; ++trial) {
        st_t s = rand_state(&seed, 0);
        ufm_amm_terms_t tm;
        model_terms(&md, &s, &tm);
        for (int i = 0; i < 2; ++i) {
            double kq = 0;
            for (int j = 0; j < 2; ++j) kq += md.modes.K[i][j] * s.q[j];
            const double cf = tm.h[2 + i] - kq, ref = appendix_Cf(&md, &s, i);
            w_cf = fmax(w_cf, fabs(cf - ref));
            scale = fmax(scale, fabs(ref));
            ck_assert_msg(fabs(cf - ref) < 1e-9 * (1 + fabs(ref)), "C_f%d: %.15g vs %.15g", i + 1,
                          cf, ref);
        }
        const double cr2 = appendix_Cr2(&md, &s);
        w_cr2 = fmax(w_cr2, fabs(tm.h[1] - cr2));
        ck_assert_msg(fabs(tm.h[1] - cr2) < 1e-9 * (1 + fabs(cr2)), "C_r2: %.15g vs %.15g",
                      tm.h[1], cr2);
        /* A13 at q = 0, qdot = 0, with alphadot theta1dot = 0 (alternately one of them zero) */
        st_t s0 = rand_state(&seed, 1);
        s0.dq[0] = s0.dq[1] = 0.0;
        if (trial % 2) s0.c.dalpha = 0.0; else s0.dth1 = 0.0;
        model_terms(&md, &s0, &tm);
        const double cr1 = appendix_Cr1_q0(&md, &s0);
        w_cr1 = fmax(w_cr1, fabs(tm.h[0] - cr1));
        ck_assert_msg(fabs(tm.h[0] - cr1) < 1e-9 * (1 + fabs(cr1)), "C_r1: %.15g vs %.15g",
                      tm.h[0], cr1);
    }
    printf("A15/A16 C_f: max diff %.2e (|C_f| up to %.1f N); A14 C_r2: %.2e N m; "
           "A13 C_r1 (q = 0): %.2e N m\n", w_cf, scale, w_cr2, w_cr1);
}
END_TEST

/* The appendix's extra term -1/2 rho1 l0 l1^2 alphadot theta1dot cos(theta1) is really absent:
 * with both rates non-zero the model and A13 differ by exactly that term. */
START_TEST(test_A13_extra_term)
{
    const ufm_arm_params_t p = paper_params();
    ufm_amm_model_t md;
    ut_init(&p, &md);
    unsigned long long seed = 3;
    st_t s = rand_state(&seed, 1);
    s.c.dalpha = 0.4;
    s.dth1 = 1.3;
    s.dq[0] = s.dq[1] = 0.0;
    ufm_amm_terms_t tm;
    model_terms(&md, &s, &tm);
    const double extra = -0.5 * p.rho1 * p.l0 * p.l1 * p.l1 * s.c.dalpha * s.dth1 * cos(s.th1);
    const double app = appendix_Cr1_q0(&md, &s) + extra;
    printf("A13 with alphadot theta1dot != 0: model %.9f, appendix %.9f, difference %.9f = its "
           "term -1/2 rho1 l0 l1^2 alphadot theta1dot cos th1 = %.9f\n", tm.h[0], app,
           app - tm.h[0], extra);
    ck_assert_double_lt(fabs(tm.h[0] - appendix_Cr1_q0(&md, &s)), 1e-9);
    /* the qdot term: model - appendix = -l1 sin th2 th2dot sum_i (rho2 Iphi_i + m phi_i(l2)) qdot_i */
    s.dq[0] = 0.3;
    s.dq[1] = -0.2;
    model_terms(&md, &s, &tm);
    double Sdq = 0;
    for (int i = 0; i < 2; ++i)
        Sdq += (p.rho2 * md.modes.Iphi[i] + p.m_tip * md.modes.phiL[i]) * s.dq[i];
    const double dq_term = -p.l1 * sin(s.th2) * s.dth2 * Sdq;
    printf("A13 qdot term: model - appendix = %.9f, -l1 sin th2 th2dot sum B_i qdot_i = %.9f\n",
           tm.h[0] - appendix_Cr1_q0(&md, &s), dq_term);
    ck_assert_double_lt(fabs(tm.h[0] - appendix_Cr1_q0(&md, &s) - dq_term), 1e-9);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("model_appendix");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_mass_matrix_A1_A10);
    tcase_add_test(tc, test_bias_A13_A16);
    tcase_add_test(tc, test_A13_extra_term);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
