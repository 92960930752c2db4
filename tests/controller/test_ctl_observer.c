/* The HOSM observer (eq. 46, Livne-Levant discretisation of SPEC section 5) on a known signal
 * x(t) = 0.8 sin(1.3 t) + 0.3 cos(2.1 t) with known input u = xdd - d and an unknown bounded
 * disturbance d(t) = 1.5 sin(4 t) + 0.5 cos(7 t) (|d'| <= 9.5 <= L = 10). After convergence the
 * errors must be of the orders the discrete scheme promises: position O(L tau^3), velocity
 * O(L tau^2), disturbance O(L tau) (constants stated below), and the velocity error must shrink
 * about 4x when tau halves. A local copy of the scheme without the tau^2/2 term shows why the
 * term is there. */
#include <check.h>
#include <math.h>
#include <stdio.h>

#include "ufm/ctl/hosm.h"
#include "ufm/ctl/numeric.h"
#include "ufm_check.h"

static double sx(double t) { return 0.8 * sin(1.3 * t) + 0.3 * cos(2.1 * t); }
static double sv(double t) { return 0.8 * 1.3 * cos(1.3 * t) - 0.3 * 2.1 * sin(2.1 * t); }
static double sa(double t) { return -0.8 * 1.69 * sin(1.3 * t) - 0.3 * 4.41 * cos(2.1 * t); }
static double sd(double t) { return 1.5 * sin(4.0 * t) + 0.5 * cos(7.0 * t); }

typedef struct {
    double e0, e1, e2; /* max errors over [5, 20] s */
} errs_t;

/* The scheme without the Taylor term (first-order Euler), for comparison only. */
static void euler_step(const ufm_hosm_gains_t *g, ufm_hosm_t *x, double tau, double f, double u)
{
    const double e = x->z0 - f;
    const double c = ufm_sig_third(e);
    const double z0 = x->z0 + tau * (-g->phi1 * c * fabs(c) + x->z1);
    const double z1 = x->z1 + tau * (-g->phi2 * c + x->z2 + u);
    x->z2 -= tau * g->phi3 * ufm_sgn(e);
    x->z0 = z0;
    x->z1 = z1;
}

static errs_t run(double tau, double L, int taylor)
{
    ufm_hosm_gains_t g;
    ufm_hosm_gains(L, &g);
    const ufm_hosm_limits_t lim = {1e3, 1e3};
    ufm_hosm_t x = {sx(0.0) + 0.05, 0.0, 0.0};
    errs_t r = {0, 0, 0};
    const long n = lround(20.0 / tau);
    for (long k = 0; k < n; ++k) {
        const double t = k * tau;
        /* the prior state at t estimates x(t), xdot(t), d(t) */
        if (t >= 5.0) {
            r.e0 = fmax(r.e0, fabs(x.z0 - sx(t)));
            r.e1 = fmax(r.e1, fabs(x.z1 - sv(t)));
            r.e2 = fmax(r.e2, fabs(x.z2 - sd(t)));
        }
        const double u = sa(t) - sd(t); /* the model's acceleration; d is unknown */
        if (taylor)
            ufm_hosm_step(&g, &lim, &x, tau, sx(t), u);
        else
            euler_step(&g, &x, tau, sx(t), u);
    }
    return r;
}

START_TEST(test_gains)
{
    ufm_hosm_gains_t g;
    ufm_hosm_gains(8.0, &g);
    ck_assert_double_eq_tol(g.phi1, 4.0, 1e-14);
    ck_assert_double_eq_tol(g.phi2, 2.12 * 4.0, 1e-13);
    ck_assert_double_eq_tol(g.phi3, 8.8, 1e-14);
}
END_TEST

START_TEST(test_orders)
{
    const double L = 10.0;
    const double taus[] = {2e-3, 1e-3, 5e-4, 2.5e-4};
    errs_t e[4];
    for (int i = 0; i < 4; ++i) {
        const double tau = taus[i];
        e[i] = run(tau, L, 1);
        printf("observer tau = %.2e s: |x1 err| = %.3e (%.2f L tau^3), |x2 err| = %.3e "
               "(%.2f L tau^2), |x3 err| = %.3e (%.2f L tau)\n",
               tau, e[i].e0, e[i].e0 / (L * tau * tau * tau), e[i].e1, e[i].e1 / (L * tau * tau),
               e[i].e2, e[i].e2 / (L * tau));
        /* the orders of the discrete scheme, with the constants this scheme shows */
        ck_assert_double_lt(e[i].e0, 12.0 * L * tau * tau * tau);
        ck_assert_double_lt(e[i].e1, 10.0 * L * tau * tau);
        ck_assert_double_lt(e[i].e2, 7.0 * L * tau);
    }
    for (int i = 0; i + 1 < 4; ++i) {
        const double ratio = e[i].e1 / e[i + 1].e1;
        printf("observer: velocity error ratio tau %.2e -> %.2e: %.2f (ideal 4)\n", taus[i],
               taus[i + 1], ratio);
        ck_assert_double_gt(ratio, 3.0);
        ck_assert_double_lt(ratio, 5.3);
    }
    const errs_t eu = run(1e-3, L, 0);
    printf("observer tau = 1e-3 without the tau^2/2 term: |x2 err| = %.3e, %.0fx the Livne-Levant "
           "form\n", eu.e1, eu.e1 / e[1].e1);
    ck_assert_double_gt(eu.e1, 5.0 * e[1].e1);
}
END_TEST

START_TEST(test_clamps)
{
    ufm_hosm_gains_t g;
    ufm_hosm_gains(10.0, &g);
    const ufm_hosm_limits_t lim = {2.0, 3.0};
    ufm_hosm_t x = {0.0, 0.0, 0.0};
    ufm_hosm_step(&g, &lim, &x, 1e-3, 1e6, 0.0); /* z0 1e6 away: held at f - 2 pi exactly */
    ck_assert(x.z0 == 1e6 - 6.283185307179586);
    x = (ufm_hosm_t){0.0, 0.0, 0.0};
    ufm_hosm_step(&g, &lim, &x, 1e-3, -1e6, 0.0);
    ck_assert(x.z0 == -1e6 + 6.283185307179586);
    x = (ufm_hosm_t){0.0, 0.0, 0.0};
    for (int k = 0; k < 100000; ++k)
        ufm_hosm_step(&g, &lim, &x, 1e-3, 1e6, 1e6); /* absurd inputs */
    ck_assert(fabs(x.z1) <= 2.0 && fabs(x.z2) <= 3.0 && isfinite(x.z0));
    ck_assert(fabs(x.z0 - 1e6) <= 6.3);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("ctl_observer");
    TCase *tc = tcase_create("observer");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_gains);
    tcase_add_test(tc, test_orders);
    tcase_add_test(tc, test_clamps);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ufm_check_run(suite(), CK_NORMAL, CK_FORK_GETENV);
}
