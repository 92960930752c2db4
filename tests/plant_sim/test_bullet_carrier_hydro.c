/* The carrier's motion is felt, and the Morison loads are what they should be:
 *  - joints held, carrier accelerating along X: the holding torques and the push on the carrier
 *    against the closed form for the rigid-equivalent arm, tau_j = sum m (r - r_j) x (a - g);
 *  - joints held, carrier turning at a constant rate about its axis: the same closed form with
 *    the centripetal acceleration a = -alphadot^2 (r - r0);
 *  - link 1 driven at a constant rate in still water (gravity off), joint 2 held: the driving
 *    torques against the discrete midpoint Morison sum over the 2 x 10 units.
 * Each prescribed motion starts with a half-cosine ramp, so link 2 is not set ringing. */
#include <check.h>
#include <stdlib.h>

#include "plant_test_util.h"
#include "ufm_check.h"

/* A straight uniform rod from p along u, length l, density rho; tip point mass m at its end. */
typedef struct {
    double px, py, ux, uy, l, rho, m_end;
} rod_t;

/* Moment about (jx, jy) of the d'Alembert load sum m (r - r_j) x (a(r) - g), a(r) = a0 + W (r - r0)
 * with W = -Omega^2 (rigid rotation at constant rate), by Simpson's rule, exact for a quadratic
 * integrand. */
static double cf_moment(const rod_t *rods, int n, double jx, double jy, double ax, double ay,
                        double W, double r0x, double r0y, double g)
{
    double M = 0.0;
    for (int i = 0; i < n; ++i) {
        const rod_t *r = &rods[i];
        const double s[3] = {0.0, 0.5 * r->l, r->l}, w[3] = {1.0 / 6, 4.0 / 6, 1.0 / 6};
        for (int k = 0; k < 3; ++k) {
            const double x = r->px + s[k] * r->ux, y = r->py + s[k] * r->uy;
            const double fx = ax + W * (x - r0x), fy = ay + W * (y - r0y) + g;
            double dm = r->rho * r->l * w[k];
            if (k == 2) dm += r->m_end;
            M += dm * ((x - jx) * fy - (y - jy) * fx);
        }
    }
    return M;
}

/* Rigid-equivalent arm on a carrier at pose (x0, y0, alpha) with held joint angles: the rods and
 * the joint positions. */
static void arm_geometry(const ufm_arm_params_t *p, double x0, double y0, double a, double th1,
                         double th2, rod_t rods[2], double j1[2], double j2[2])
{
    j1[0] = x0 + p->l0 * sin(a);
    j1[1] = y0 + p->l0 * cos(a);
    const double u1x = cos(th1 - a), u1y = sin(th1 - a);
    const double u2x = cos(th1 + th2 - a), u2y = sin(th1 + th2 - a);
    j2[0] = j1[0] + p->l1 * u1x;
    j2[1] = j1[1] + p->l1 * u1y;
    rods[0] = (rod_t){j1[0], j1[1], u1x, u1y, p->l1, p->rho1, 0.0};
    rods[1] = (rod_t){j2[0], j2[1], u2x, u2y, p->l2, p->rho2, p->m_tip};
}

/* Carrier displacement along one axis for an acceleration ramped to a0 over T. */
static void ramped_motion(double t, double T, double a0, double *x, double *v, double *a)
{
    const double w = PT_PI / T;
    if (t < T) {
        *a = a0 * (0.5 - 0.5 * cos(w * t));
        *v = a0 * (0.5 * t - 0.5 * sin(w * t) / w);
        *x = a0 * (0.25 * t * t + 0.5 * (cos(w * t) - 1.0) / (w * w));
    } else {
        const double xT = a0 * (0.25 * T * T - 1.0 / (w * w)), vT = a0 * 0.5 * T, d = t - T;
        *a = a0;
        *v = vT + a0 * d;
        *x = xT + vT * d + 0.5 * a0 * d * d;
    }
}

START_TEST(carrier_acceleration_x)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    const double th1 = PT_PI - 0.3, th2 = 0.5, a0 = 3.0, Tr = 0.3;
    ufm_bullet_t *h = pt_make(&p, NULL, th1, th2, pt_carrier_rest());
    ck_assert_ptr_nonnull(h);
    ufm_bullet_set_static_deflection(h);
    ufm_bullet_input_t in = {{0, 0}, {1, 1}, {0, 0}, pt_carrier_rest(), {0, 0}};
    ufm_bullet_state_t st;
    rod_t rods[2];
    double j1[2], j2[2];
    arm_geometry(&p, 0, 0, 0, th1, th2, rods, j1, j2);
    const double t2_g = cf_moment(&rods[1], 1, j2[0], j2[1], 0, 0, 0, 0, 0, p.g);
    const double t1_g = cf_moment(rods, 2, j1[0], j1[1], 0, 0, 0, 0, 0, p.g);
    const double t2_a = cf_moment(&rods[1], 1, j2[0], j2[1], a0, 0, 0, 0, 0, p.g);
    const double t1_a = cf_moment(rods, 2, j1[0], j1[1], a0, 0, 0, 0, 0, p.g);
    const double M = p.rho1 * p.l1 + p.rho2 * p.l2 + p.m_tip;
    double e1 = 0, e2 = 0, ef = 0, m1 = 0, m2 = 0, fx = 0, fy = 0;
    int n = 0;
    const double dt = 1e-4;
    for (int k = 1; k <= 10000; ++k) {
        const double t = k * dt;
        double x, v, a;
        ramped_motion(t, Tr, a0, &x, &v, &a);
        in.carrier.x0 = x;
        in.carrier.dx0 = v;
        ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_OK);
        if (t < 0.5) continue;
        ufm_bullet_get_state(h, &st);
        e1 = fmax(e1, fabs(st.tau_joint[0] - t1_a));
        e2 = fmax(e2, fabs(st.tau_joint[1] - t2_a));
        ef = fmax(ef, fmax(fabs(st.carrier_force[0] + M * a0), fabs(st.carrier_force[1] + M * p.g)));
        m1 += st.tau_joint[0];
        m2 += st.tau_joint[1];
        fx += st.carrier_force[0];
        fy += st.carrier_force[1];
        ++n;
    }
    m1 /= n;
    m2 /= n;
    printf("carrier ddx0 = %.1f m/s^2, joints held, t in [0.5, 1] s:\n"
           "  tau1: Bullet mean %.4f N m, closed form %.4f (at rest %.4f, acceleration part "
           "%.4f vs Bullet %.4f), max error %.4f N m\n"
           "  tau2: Bullet mean %.4f N m, closed form %.4f (at rest %.4f, acceleration part "
           "%.4f vs Bullet %.4f), max error %.4f N m\n"
           "  push on carrier: Bullet (%.3f, %.3f) N, closed form -M (a, g) = (%.3f, %.3f) N, "
           "max error %.2e N\n",
           a0, m1, t1_a, t1_g, t1_a - t1_g, m1 - t1_g, e1, m2, t2_a, t2_g, t2_a - t2_g,
           m2 - t2_g, e2, fx / n, fy / n, -M * a0, -M * p.g, ef);
    ck_assert_double_gt(fabs(t2_a - t2_g), 1.0);
    ck_assert_double_lt(e1, 0.005 * fabs(t1_a - t1_g));
    ck_assert_double_lt(e2, 0.005 * fabs(t2_a - t2_g));
    ck_assert_double_lt(ef, 1e-3 * M * p.g);
    ufm_bullet_destroy(h);
}
END_TEST

START_TEST(carrier_constant_rotation)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    const double th1 = PT_PI - 0.3, th2 = 0.5, W = 1.0, Tr = 0.3;
    p.zeta[0] = p.zeta[1] = 0.2; /* settles the vibration the spin-up excites (quasi-static test) */
    ufm_bullet_t *h = pt_make(&p, NULL, th1, th2, pt_carrier_rest());
    ck_assert_ptr_nonnull(h);
    ufm_bullet_set_static_deflection(h);
    ufm_bullet_input_t in = {{0, 0}, {1, 1}, {0, 0}, pt_carrier_rest(), {0, 0}};
    ufm_bullet_state_t st;
    double e1 = 0, e2 = 0, d1 = 0, d2 = 0, et = 0;
    const double dt = 1e-4;
    for (int k = 1; k <= 15000; ++k) {
        const double t = k * dt;
        /* alphadot = W s(t), s the half-cosine ramp; alpha its integral. */
        double s, ds, dds;
        pt_ramp(t, Tr, &s, &ds, &dds);
        const double w = PT_PI / Tr;
        const double alpha = t < Tr ? W * (0.5 * t - 0.5 * sin(w * t) / w) : W * (0.5 * Tr + (t - Tr));
        in.carrier.alpha = alpha;
        in.carrier.dalpha = W * s;
        ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_OK);
        if (t < 0.5) continue;
        ufm_bullet_get_state(h, &st);
        rod_t rods[2];
        double j1[2], j2[2];
        arm_geometry(&p, 0, 0, alpha, th1, th2, rods, j1, j2);
        const double c1 = cf_moment(rods, 2, j1[0], j1[1], 0, 0, -W * W, 0, 0, p.g);
        const double c2 = cf_moment(&rods[1], 1, j2[0], j2[1], 0, 0, -W * W, 0, 0, p.g);
        const double g1 = cf_moment(rods, 2, j1[0], j1[1], 0, 0, 0, 0, 0, p.g);
        const double g2 = cf_moment(&rods[1], 1, j2[0], j2[1], 0, 0, 0, 0, 0, p.g);
        e1 = fmax(e1, fabs(st.tau_joint[0] - c1));
        e2 = fmax(e2, fabs(st.tau_joint[1] - c2));
        d1 = fmax(d1, fabs(c1 - g1));
        d2 = fmax(d2, fabs(c2 - g2));
        /* The carrier's drive torque about its axis balances the arm's gravity moment about it
           (constant rate, no angular momentum change of the rigid arm). */
        const double ga = cf_moment(rods, 2, 0, 0, 0, 0, 0, 0, 0, p.g);
        /* moment about r0 in the +Z sense; carrier_torque is in the alpha (clockwise) sense */
        et = fmax(et, fabs(-st.carrier_torque - (-ga)));
        if (k % 2500 == 0)
            printf("alphadot %.1f rad/s, t %.2f s: tau1 Bullet %.4f closed form %.4f (gravity "
                   "only %.4f); tau2 Bullet %.4f closed form %.4f (gravity only %.4f) N m; "
                   "torque on carrier %.3f vs %.3f N m\n",
                   W, t, st.tau_joint[0], c1, g1, st.tau_joint[1], c2, g2, st.carrier_torque, ga);
    }
    printf("constant carrier rate: max error tau1 %.4f, tau2 %.4f N m against centripetal parts "
           "up to %.3f, %.3f N m; carrier torque max error %.4f N m\n",
           e1, e2, d1, d2, et);
    ck_assert_double_gt(d2, 1.0);
    ck_assert_double_lt(e1, 0.005 * d1);
    ck_assert_double_lt(e2, 0.005 * d2);
    ck_assert_double_lt(et, 0.1);
    ufm_bullet_destroy(h);
}
END_TEST

START_TEST(drag_torque_spinning_link1)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.g = 0.0; /* no weight, no buoyancy: only the Morison loads remain */
    /* Heavy structural damping settles the link-2 vibration the start-up excites (zeta1 0.01
       leaves +-1 N m at 28 Hz in the window); the comparison is quasi-static. */
    p.zeta[0] = p.zeta[1] = 0.2;
    const double W = 1.5, Tr = 0.5;
    ufm_bullet_t *h = pt_make(&p, NULL, 0.0, 0.0, pt_carrier_rest());
    ck_assert_ptr_nonnull(h);
    ufm_bullet_input_t in = {{0, 0}, {1, 1}, {0, 0}, pt_carrier_rest(), {0, 0}};
    ufm_bullet_state_t st;
    /* Discrete midpoint sum (paper section 5): unit length ds, normal speed W r at the midpoint,
       force 1/2 rho_f C_D D v^2 ds, moment arm r about the joint. */
    const int n = p.n_units;
    const double cd = 0.5 * p.rho_f * p.C_D * p.D;
    double T1 = 0.0, T2 = 0.0;
    for (int u = 0; u < n; ++u) {
        const double s1 = (u + 0.5) * p.l1 / n, ds1 = p.l1 / n;
        T1 += cd * (W * s1) * (W * s1) * ds1 * s1;
        const double s2 = (u + 0.5) * p.l2 / n, ds2 = p.l2 / n, r = p.l1 + s2;
        T1 += cd * (W * r) * (W * r) * ds2 * r;
        T2 += cd * (W * r) * (W * r) * ds2 * s2;
    }
    double e1 = 0, e2 = 0, m1 = 0, m2 = 0;
    int cnt = 0;
    for (int k = 1; k <= 15000; ++k) {
        const double t = k * 1e-4;
        double s, ds, dds;
        pt_ramp(t, Tr, &s, &ds, &dds);
        in.rate[0] = W * s;
        ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_OK);
        if (t < 0.8) continue;
        ufm_bullet_get_state(h, &st);
        e1 = fmax(e1, fabs(st.tau_joint[0] - T1));
        e2 = fmax(e2, fabs(st.tau_joint[1] - T2));
        m1 += st.tau_joint[0];
        m2 += st.tau_joint[1];
        ++cnt;
    }
    printf("link 1 at %.1f rad/s in still water, joint 2 held, t in [0.8, 1.5] s: tau1 Bullet "
           "mean %.4f, midpoint Morison sum %.4f, max error %.4f N m (%.3f %%); tau2 Bullet mean "
           "%.4f, sum %.4f, max error %.4f N m (%.3f %%); tip deflection %.2e m\n",
           W, m1 / cnt, T1, e1, 100 * e1 / T1, m2 / cnt, T2, e2, 100 * e2 / T2, st.tip_deflection);
    ck_assert_double_lt(e1 / T1, 1e-3);
    ck_assert_double_lt(e2 / T2, 1e-3);
    ufm_bullet_destroy(h);
}
END_TEST

/* Link 1 (with joint 2 held) driven at a constant angular acceleration in still water, gravity
 * and drag off: tau1 = (I_arm + I_added) alpha1_dd, with I_added = sum_u rho_f C_M A_d ds r_u^2
 * over the unit midpoints (discrete, as the plant applies it); the centripetal accelerations lie
 * along the links and add no normal acceleration. For both added-mass modes. */
static void check_added_mass(int mode)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.g = 0.0;
    p.C_D = 0.0; /* drag is tested on its own above; here it would be 15x the added-mass torque */
    p.zeta[0] = p.zeta[1] = 0.2; /* settles the start-up vibration of link 2 */
    ufm_bullet_options_t o;
    ufm_bullet_default_options(&o);
    o.added_mass = mode;
    ufm_bullet_t *h = pt_make(&p, &o, 0.0, 0.0, pt_carrier_rest());
    ck_assert_ptr_nonnull(h);
    const double A = 2.0, l12 = p.l1 + p.l2;
    const double I_arm = p.rho1 * pow(p.l1, 3) / 3.0 + p.J_hub[0] +
                         p.rho2 * (pow(l12, 3) - pow(p.l1, 3)) / 3.0 + p.J_hub[1] +
                         p.m_tip * l12 * l12;
    const int n = p.n_units;
    const double ma = p.rho_f * p.C_M * p.A_d, cd = 0.5 * p.rho_f * p.C_D * p.D;
    double I_add = 0.0;
    for (int u = 0; u < n; ++u) {
        const double r1 = (u + 0.5) * p.l1 / n, r2 = p.l1 + (u + 0.5) * p.l2 / n;
        I_add += ma * (p.l1 / n) * r1 * r1 + ma * (p.l2 / n) * r2 * r2;
    }
    ufm_bullet_input_t in = {{0, 0}, {1, 1}, {0, 0}, pt_carrier_rest(), {0, 0}};
    ufm_bullet_state_t st;
    double emax = 0.0;
    for (int k = 1; k <= 6000; ++k) {
        const double t = k * 1e-4;
        in.rate[0] = A * t;
        ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_OK);
        if (t < 0.3) continue;
        ufm_bullet_get_state(h, &st);
        /* The step's torque is the mean over the step: the drag at the mid-step rate. */
        const double w = A * (t - 0.5e-4);
        double drag = 0.0;
        for (int u = 0; u < n; ++u) {
            const double r1 = (u + 0.5) * p.l1 / n, r2 = p.l1 + (u + 0.5) * p.l2 / n;
            drag += cd * (w * r1) * (w * r1) * (p.l1 / n) * r1 + cd * (w * r2) * (w * r2) * (p.l2 / n) * r2;
        }
        const double cf = (I_arm + I_add) * A + drag;
        emax = fmax(emax, fabs(st.tau_joint[0] - cf));
        if (k == 6000)
            printf("%s added mass, link 1 at %.1f rad/s^2 in water: at t = %.2f s tau1 Bullet %.4f, "
                   "closed form %.4f N m (rigid %.4f + added %.4f + drag %.4f); max error over "
                   "[0.3, 0.6] s %.4f N m = %.2f %% of the added-mass part\n",
                   mode == UFM_BULLET_ADDED_MASS_IMPLICIT ? "implicit" : "lagged", A, t,
                   st.tau_joint[0], cf, I_arm * A, I_add * A, drag, emax, 100 * emax / (I_add * A));
    }
    ck_assert_double_lt(emax, 0.005 * I_add * A);
    ufm_bullet_destroy(h);
}

START_TEST(added_mass_accelerating_link1_implicit) { check_added_mass(UFM_BULLET_ADDED_MASS_IMPLICIT); }
END_TEST

START_TEST(added_mass_accelerating_link1_lagged) { check_added_mass(UFM_BULLET_ADDED_MASS_LAGGED); }
END_TEST

/* Energy balance on a moving, turning carrier, in air without damping: the arm's mechanical
 * energy changes by the work of the joint torques plus the work the carrier's drive does on it,
 * W = -sum (F . dr0 + T dalpha) with (F, T) the arm's push on the carrier. The carrier follows the
 * paper's drift plus a swing alpha = 0.02 t + 0.3 sin 2t (angular acceleration up to 1.2 rad/s^2,
 * which a fixed base moved with a gravity offset cannot represent); open-loop torques swing the
 * arm. */
START_TEST(energy_balance_moving_carrier)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    p.zeta[0] = p.zeta[1] = 0.0;
    ufm_carrier_t c = pt_carrier_rest();
    c.dx0 = -0.1;
    c.dy0 = 0.01;
    c.dalpha = 0.02 + 0.6;
    ufm_bullet_t *h = pt_make(&p, NULL, PT_PI + 0.3, 0.3, c);
    ck_assert_ptr_nonnull(h);
    ufm_bullet_state_t st, prev;
    ufm_bullet_get_state(h, &prev);
    const double E0 = prev.energy_total;
    ufm_bullet_input_t in = {{0, 0}, {0, 0}, {0, 0}, c, {0, 0}};
    double W_tau = 0.0, W_car = 0.0, err = 0.0, scale = 0.0;
    const double dt = 1e-4;
    const long n = lround(2.0 * PT_PI / dt);
    for (long k = 1; k <= n; ++k) {
        const double t = k * dt;
        if ((k - 1) % 10 == 0) { /* open-loop torques, held for 1 ms */
            in.tau[0] = 150.0 * sin(2.0 * t);
            in.tau[1] = 30.0 * sin(3.0 * t);
        }
        ufm_carrier_t c1 = pt_carrier_rest();
        c1.x0 = -0.1 * t;
        c1.y0 = 0.01 * t;
        c1.alpha = 0.02 * t + 0.3 * sin(2.0 * t);
        c1.dx0 = -0.1;
        c1.dy0 = 0.01;
        c1.dalpha = 0.02 + 0.6 * cos(2.0 * t);
        const ufm_carrier_t c0 = in.carrier;
        in.carrier = c1;
        ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_OK);
        ufm_bullet_get_state(h, &st);
        for (int j = 0; j < 2; ++j) W_tau += st.tau_joint[j] * (st.theta[j] - prev.theta[j]);
        W_car -= st.carrier_force[0] * (c1.x0 - c0.x0) + st.carrier_force[1] * (c1.y0 - c0.y0) +
                 st.carrier_torque * (c1.alpha - c0.alpha);
        err = fmax(err, fabs(st.energy_total - E0 - W_tau - W_car));
        scale = fmax(scale, fmax(fabs(W_car), fmax(fabs(W_tau), st.energy_kinetic)));
        prev = st;
    }
    printf("moving carrier (alpha = 0.02 t + 0.3 sin 2t), 2 pi s in air: E - E0 = %.4f J, work of "
           "torques %.4f J, work of the carrier %.4f J; max imbalance %.3e J = %.2e of the "
           "largest of those (%.2f J)\n",
           st.energy_total - E0, W_tau, W_car, err, err / scale, scale);
    ck_assert_double_gt(fabs(W_car), 1.0);
    ck_assert_double_lt(err / scale, 1e-3);
    ufm_bullet_destroy(h);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("bullet_carrier_hydro");
    TCase *tc = tcase_create("core");
    tcase_set_timeout(tc, 200);
    tcase_add_test(tc, carrier_acceleration_x);
    tcase_add_test(tc, carrier_constant_rotation);
    tcase_add_test(tc, drag_torque_spinning_link1);
    tcase_add_test(tc, added_mass_accelerating_link1_implicit);
    tcase_add_test(tc, added_mass_accelerating_link1_lagged);
    tcase_add_test(tc, energy_balance_moving_carrier);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_VERBOSE, CK_FORK_GETENV);
}
