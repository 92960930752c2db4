/* The carrier's motion is felt: with the joints held (theta fixed, rigid arm q = 0, qdd = 0), a
 * prescribed carrier acceleration needs the joint torques tau = h_theta that a hand derivation for
 * the rigid arm predicts. Gravity off (g = 0) to isolate the carrier terms. Every point p of the
 * held arm moves rigidly with the carrier; with a = its acceleration, the torque about a joint is
 * the moment of the inertial forces, tau_j = sum m_k (p_k - J_j) x a_k, plus the hubs' J alpha.
 *   linear acceleration A:       a = A for every point;
 *   angular acceleration addot:  a = -addot k x (p - r0) (alpha is clockwise), so
 *                                (p - J) x a = -addot (p - J).(p - r0), hubs -J addot;
 *   carrier rate adot:           a = -adot^2 (p - r0), (p - J) x a = -adot^2 (p - J) x (J - r0).
 * For uniform rods these sums are integrals of polynomials, written out below. */
#include "model_test_util.h"
#include "ufm_check.h"

typedef struct { double x, y; } v2;
static v2 add(v2 a, v2 b) { return (v2){a.x + b.x, a.y + b.y}; }
static v2 sc(double s, v2 a) { return (v2){s * a.x, s * a.y}; }
static double dot(v2 a, v2 b) { return a.x * b.x + a.y * b.y; }
static double cross(v2 a, v2 b) { return a.x * b.y - a.y * b.x; }

/* closed-form reaction torques of the held rigid arm */
static void closed_form(const ufm_arm_params_t *p, double th1, double th2, const ufm_carrier_t *c,
                        double tau[2])
{
    const double r1 = p->rho1, r2 = p->rho2, l1 = p->l1, l2 = p->l2, m = p->m_tip;
    const v2 e1 = {cos(th1 - c->alpha), sin(th1 - c->alpha)};
    const v2 e2 = {cos(th1 + th2 - c->alpha), sin(th1 + th2 - c->alpha)};
    const v2 d = {p->l0 * sin(c->alpha), p->l0 * cos(c->alpha)};   /* J1 - r0, eq. (12) */
    const v2 A = {c->ddx0, c->ddy0};
    const double bb = c->ddalpha, w2 = c->dalpha * c->dalpha;
    /* first moments about J1 and J2: S1 = sum m (p - J1), S2 = sum_link2 m (p - J2) */
    const v2 S1 = add(add(sc(r1 * l1 * l1 / 2, e1), sc(r2 * l2 * l1, e1)),
                      add(sc(r2 * l2 * l2 / 2, e2), sc(m, add(sc(l1, e1), sc(l2, e2)))));
    const v2 S2 = sc(r2 * l2 * l2 / 2 + m * l2, e2);
    const v2 d2 = add(d, sc(l1, e1));   /* J2 - r0 */
    /* second moments sum m (p - J).(p - r0) = sum m |p - J|^2 + S . (J - r0) */
    const double I1 = r1 * l1 * l1 * l1 / 3
                      + r2 * (l2 * l1 * l1 + l1 * l2 * l2 * dot(e1, e2) + l2 * l2 * l2 / 3)
                      + m * dot(add(sc(l1, e1), sc(l2, e2)), add(sc(l1, e1), sc(l2, e2)));
    const double I2 = r2 * l2 * l2 * l2 / 3 + m * l2 * l2;
    tau[0] = cross(S1, A) - bb * (I1 + dot(S1, d)) - bb * (p->J_hub[0] + p->J_hub[1])
             - w2 * cross(S1, d);
    tau[1] = cross(S2, A) - bb * (I2 + dot(S2, d2)) - bb * p->J_hub[1] - w2 * cross(S2, d2);
}

START_TEST(test_carrier_acceleration_dry)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    p.g = 0.0;
    ufm_amm_model_t md;
    ut_init(&p, &md);
    unsigned long long seed = 5;
    const char *name[4] = {"ddx0 = 1 m/s^2", "ddalpha = 0.5 rad/s^2", "dalpha = 0.3 rad/s",
                           "random mix"};
    for (int k = 0; k < 4; ++k) {
        for (int trial = 0; trial < 20; ++trial) {
            const double th1 = ut_rand(&seed, -3, 3), th2 = ut_rand(&seed, -3, 3);
            ufm_carrier_t c = ut_carrier_still(ut_rand(&seed, -2, 2), ut_rand(&seed, -2, 2),
                                               ut_rand(&seed, -1, 1));
            if (k == 0) c.ddx0 = 1.0;
            if (k == 1) c.ddalpha = 0.5;
            if (k == 2) c.dalpha = 0.3;
            if (k == 3) {
                c.ddx0 = ut_rand(&seed, -1, 1);
                c.ddy0 = ut_rand(&seed, -1, 1);
                c.ddalpha = ut_rand(&seed, -1, 1);
                c.dalpha = ut_rand(&seed, -1, 1);
                c.dx0 = ut_rand(&seed, -1, 1);   /* carrier velocity alone needs no torque */
                c.dy0 = ut_rand(&seed, -1, 1);
            }
            const double x[4] = {th1, th2, 0, 0}, v[4] = {0};
            ufm_amm_terms_t tm;
            ck_assert_int_eq(ufm_amm_eval(&md, x, v, &c, &tm), UFM_MODEL_OK);
            double tau[2];
            closed_form(&p, th1, th2, &c, tau);
            if (trial == 0)
                printf("%s: joint torques model (%.9f, %.9f) N m, closed form (%.9f, %.9f) N m\n",
                       name[k], tm.h[0], tm.h[1], tau[0], tau[1]);
            for (int j = 0; j < 2; ++j)
                ck_assert_msg(fabs(tm.h[j] - tau[j]) < 1e-11 * (1 + fabs(tau[j])),
                              "%s joint %d: %.15g vs %.15g", name[k], j + 1, tm.h[j], tau[j]);
        }
    }
}
END_TEST

/* In water the added mass reacts too: -rho_f C_M A_d (a.n) per metre, whose moment about the
 * joints is linear in x along each link, so the 10-unit midpoint sums are exact:
 * extra tau1 = ma [(A.n1) l1^2/2 + (A.n2)(l2^2/2 + l1 l2 cos th2)], extra tau2 = ma (A.n2) l2^2/2. */
START_TEST(test_carrier_acceleration_added_mass)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.g = 0.0;
    ufm_amm_model_t md;
    ut_init(&p, &md);
    unsigned long long seed = 6;
    for (int trial = 0; trial < 20; ++trial) {
        const double th1 = ut_rand(&seed, -3, 3), th2 = ut_rand(&seed, -3, 3);
        ufm_carrier_t c = ut_carrier_still(0.2, 0.1, ut_rand(&seed, -1, 1));
        c.ddx0 = ut_rand(&seed, -1, 1);
        c.ddy0 = ut_rand(&seed, -1, 1);
        const double x[4] = {th1, th2, 0, 0}, v[4] = {0};
        ufm_amm_terms_t tm;
        ck_assert_int_eq(ufm_amm_eval(&md, x, v, &c, &tm), UFM_MODEL_OK);
        double tau[2];
        closed_form(&p, th1, th2, &c, tau);
        const double ma = p.rho_f * p.C_M * p.A_d;
        const v2 n1 = {-sin(th1 - c.alpha), cos(th1 - c.alpha)};
        const v2 n2 = {-sin(th1 + th2 - c.alpha), cos(th1 + th2 - c.alpha)};
        const v2 A = {c.ddx0, c.ddy0};
        const double l1 = p.l1, l2 = p.l2;
        const double am1 = ma * (dot(A, n1) * l1 * l1 / 2 + dot(A, n2) * (l2 * l2 / 2 + l1 * l2 * cos(th2)));
        const double am2 = ma * dot(A, n2) * l2 * l2 / 2;
        const double need[2] = {tm.h[0] - tm.hydro.Q[0], tm.h[1] - tm.hydro.Q[1]};
        if (trial == 0)
            printf("wet, A = (%.3f, %.3f) m/s^2: joint torques model (%.9f, %.9f), closed form dry "
                   "(%.9f, %.9f) + added mass (%.9f, %.9f) N m\n", A.x, A.y, need[0], need[1],
                   tau[0], tau[1], am1, am2);
        ck_assert_double_lt(fabs(need[0] - tau[0] - am1), 1e-11 * (1 + fabs(tau[0])));
        ck_assert_double_lt(fabs(need[1] - tau[1] - am2), 1e-11 * (1 + fabs(tau[1])));
    }
}
END_TEST

/* The same through the integrator: joints locked, carrier accelerating along X; the lock's
 * reaction torque from ufm_amm_accel at q = 0, qd = 0 equals tau above minus M_thq qdd (the modes
 * start to move, so compare with the flexible correction computed from the model's own blocks). */
START_TEST(test_locked_reaction)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    p.g = 0.0;
    ufm_amm_model_t md;
    ut_init(&p, &md);
    ufm_amm_state_t s = {0};
    s.theta[0] = 2.8;
    s.theta[1] = -0.5;
    ufm_carrier_t c = ut_carrier_still(0, 0, 0.1);
    c.ddx0 = 1.0;
    ufm_amm_input_t u = {{0, 0}, {1, 1}, {0, 0}};
    double a[4], reac[2], tau[2];
    ck_assert_int_eq(ufm_amm_accel(&md, &s, &u, &c, a, reac), UFM_MODEL_OK);
    ck_assert_double_eq(a[0], 0.0);
    ck_assert_double_eq(a[1], 0.0);
    const double x[4] = {s.theta[0], s.theta[1], 0, 0}, v[4] = {0};
    ufm_amm_terms_t tm;
    ufm_amm_eval(&md, x, v, &c, &tm);
    closed_form(&p, s.theta[0], s.theta[1], &c, tau);
    for (int j = 0; j < 2; ++j) {
        const double flex = tm.M[j][2] * a[2] + tm.M[j][3] * a[3];
        printf("locked joint %d: reaction %.9f N m = rigid closed form %.9f + modal coupling %.9f\n",
               j + 1, reac[j], tau[j], flex);
        ck_assert_double_lt(fabs(reac[j] - tau[j] - flex), 1e-10 * (1 + fabs(tau[j])));
    }
}
END_TEST

/* Galilean invariance (water off): a carrier translating at constant velocity changes nothing in
 * the joint and modal motion, while an accelerating one does. */
START_TEST(test_constant_velocity_carrier_is_invisible)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    ufm_amm_model_t md;
    ut_init(&p, &md);
    const ufm_carrier_quad_t fixed = {{0.3, -0.2, 0.1}, {0, 0, 0}, {0, 0, 0}};
    const ufm_carrier_quad_t moving = {{0.3, -0.2, 0.1}, {-0.1, 0.01, 0}, {0, 0, 0}};
    const ufm_carrier_quad_t accel = {{0.3, -0.2, 0.1}, {-0.1, 0.01, 0}, {0.05, 0, 0}};
    const ufm_carrier_quad_t *cs[3] = {&fixed, &moving, &accel};
    ufm_amm_state_t s[3];
    for (int k = 0; k < 3; ++k) {
        memset(&s[k], 0, sizeof s[k]);
        s[k].theta[0] = 3.0;
        s[k].theta[1] = 0.4;
        s[k].dtheta[0] = 0.5;
        ufm_carrier_src_t src = {ufm_carrier_quad_eval, cs[k]};
        ufm_amm_input_t u = {{50.0, -20.0}, {0, 0}, {0, 0}};
        for (int i = 0; i < 4000; ++i) ck_assert_int_eq(ufm_amm_step(&md, &s[k], &u, &src, 5e-4), UFM_MODEL_OK);
    }
    const double d_move = fabs(s[1].theta[0] - s[0].theta[0]) + fabs(s[1].theta[1] - s[0].theta[1]);
    const double d_acc = fabs(s[2].theta[0] - s[0].theta[0]) + fabs(s[2].theta[1] - s[0].theta[1]);
    printf("after 2 s: |dtheta| constant-velocity carrier vs fixed %.2e rad, accelerating "
           "(0.05 m/s^2) vs fixed %.2e rad\n", d_move, d_acc);
    ck_assert_double_lt(d_move, 1e-9);
    ck_assert_double_lt(fabs(s[1].q[0] - s[0].q[0]), 1e-12);
    ck_assert_double_gt(d_acc, 1e-4);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("model_carrier");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, test_carrier_acceleration_dry);
    tcase_add_test(tc, test_carrier_acceleration_added_mass);
    tcase_add_test(tc, test_locked_reaction);
    tcase_add_test(tc, test_constant_velocity_carrier_is_invisible);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
