/* The reference (eq. 80, SPEC section 3): forward kinematics on the circle, SPEC's closed form,
 * theta1d(0) = pi without wrapping, continuity through the stretched points t = 0, pi, 2 pi, and
 * analytic derivatives against central finite differences; a circle strictly inside the
 * workspace exercises the other branch. */
#include <check.h>
#include <math.h>
#include <stdio.h>

#include "ufm/reference.h"
#include "ufm_check.h"

static const double PI = 3.14159265358979323846;

/* SPEC section 3: the paper's circle (eq. 80) on the SPEC arm */
static ufm_ref_params_t spec_ref(void)
{
    return (ufm_ref_params_t){.y_joint1 = 0.6, .cx = -1.775, .cy = 0.6, .radius = 0.2,
                              .rate = 2.0, .phase = PI, .l1 = 0.975, .l2 = 1.0, .elbow = 1.0};
}

static double on_circle_err(const ufm_ref_params_t *r, double t)
{
    ufm_ref_t ref;
    ufm_reference(r, t, &ref);
    double xy[2];
    ufm_fk(r->y_joint1, r->l1, r->l2, ref.theta, xy);
    const double psi = r->phase + r->rate * t;
    return hypot(xy[0] - (r->cx + r->radius * cos(psi)), xy[1] - (r->cy + r->radius * sin(psi)));
}

START_TEST(test_fk_on_circle)
{
    const ufm_ref_params_t r = spec_ref();
    ck_assert_int_eq(ufm_ref_check(&r), UFM_REF_OK);
    double worst = 0.0;
    for (int k = 0; k <= 20000; ++k)
        worst = fmax(worst, on_circle_err(&r, k * 2.0 * PI / 20000.0));
    /* also exactly at the stretched points */
    for (int k = 0; k <= 2; ++k)
        worst = fmax(worst, on_circle_err(&r, k * PI));
    printf("reference: max distance of FK from the circle over [0, 2 pi] = %.3e m\n", worst);
    ck_assert_double_lt(worst, 1e-9);
}
END_TEST

START_TEST(test_spec_closed_form)
{
    const ufm_ref_params_t r = spec_ref();
    double worst = 0.0;
    for (int k = 0; k <= 2000; ++k) {
        const double t = k * 2.0 * PI / 2000.0;
        ufm_ref_t ref;
        ufm_reference(&r, t, &ref);
        worst = fmax(worst, fabs(ref.theta[1] - 2.0 * asin(sqrt(71.0 / 195.0) * sin(t))));
    }
    printf("reference: max |theta2d - 2 asin(sqrt(71/195) sin t)| = %.3e rad\n", worst);
    ck_assert_double_lt(worst, 1e-12);
    ufm_ref_t r0;
    ufm_reference(&r, 0.0, &r0);
    ck_assert_double_eq_tol(r0.theta[0], PI, 1e-12); /* link 1 along -X */
    ck_assert_double_eq_tol(r0.theta[1], 0.0, 1e-12);
}
END_TEST

/* One-sided limits at tk from both sides must agree for angle, rate and acceleration, and theta1d
 * may not jump by 2 pi anywhere. */
START_TEST(test_continuity)
{
    const ufm_ref_params_t r = spec_ref();
    const double tks[] = {0.0, PI, 2.0 * PI};
    for (size_t k = 0; k < 3; ++k) {
        ufm_ref_t a, b;
        const double d = 1e-7;
        ufm_reference(&r, tks[k] - d, &a);
        ufm_reference(&r, tks[k] + d, &b);
        for (int i = 0; i < 2; ++i) {
            ck_assert_double_eq_tol(a.theta[i], b.theta[i], 1e-5);
            ck_assert_double_eq_tol(a.dtheta[i], b.dtheta[i], 1e-5);
            ck_assert_double_eq_tol(a.ddtheta[i], b.ddtheta[i], 1e-5);
        }
    }
    double prev = 0.0, maxstep = 0.0;
    for (int k = 0; k <= 100000; ++k) {
        ufm_ref_t a;
        ufm_reference(&r, -0.5 + k * (2.0 * PI + 1.0) / 100000.0, &a);
        if (k)
            maxstep = fmax(maxstep, fabs(a.theta[0] - prev));
        prev = a.theta[0];
    }
    printf("reference: largest theta1d change between samples 6.8e-5 s apart = %.3e rad\n",
           maxstep);
    ck_assert_double_lt(maxstep, 1e-3);
}
END_TEST

static void check_fd(const ufm_ref_params_t *r, const char *name)
{
    const double h = 1e-5;
    double wr = 0.0, wa = 0.0;
    for (int k = 0; k <= 700; ++k) {
        const double t = -0.3 + k * (2.0 * PI + 0.6) / 700.0;
        ufm_ref_t a, b, c;
        ufm_reference(r, t - h, &a);
        ufm_reference(r, t, &b);
        ufm_reference(r, t + h, &c);
        for (int i = 0; i < 2; ++i) {
            wr = fmax(wr, fabs(b.dtheta[i] - (c.theta[i] - a.theta[i]) / (2 * h)));
            wa = fmax(wa, fabs(b.ddtheta[i] - (c.dtheta[i] - a.dtheta[i]) / (2 * h)));
        }
    }
    printf("reference (%s): max |analytic - central FD|: rate %.2e rad/s, accel %.2e rad/s^2\n",
           name, wr, wa);
    ck_assert_double_lt(wr, 1e-7);
    ck_assert_double_lt(wa, 1e-7);
}

START_TEST(test_derivatives_fd)
{
    const ufm_ref_params_t r = spec_ref();
    check_fd(&r, "paper's circle");
    /* a circle strictly inside the workspace (one elbow branch), other phase, rate and joint */
    ufm_ref_params_t q = {.y_joint1 = 0.3, .cx = -1.2, .cy = 0.8, .radius = 0.25,
                              .rate = -1.3, .phase = 0.4, .l1 = 0.975, .l2 = 1.0, .elbow = -1.0};
    ck_assert_int_eq(ufm_ref_check(&q), UFM_REF_OK);
    check_fd(&q, "inner circle");
    double worst = 0.0;
    for (int k = 0; k <= 5000; ++k)
        worst = fmax(worst, on_circle_err(&q, k * 0.002));
    ck_assert_double_lt(worst, 1e-9);
    ufm_ref_t a;
    ufm_reference(&q, 1.0, &a);
    ck_assert(a.theta[1] < 0.0); /* elbow = -1 */
}
END_TEST

START_TEST(test_geometry_check)
{
    ufm_ref_params_t r = spec_ref();
    r.radius = 0.21;
    ck_assert_int_eq(ufm_ref_check(&r), UFM_REF_UNREACHABLE);
    r = spec_ref();
    r.radius = 0.2 - 1e-6;
    ck_assert_int_eq(ufm_ref_check(&r), UFM_REF_NEAR_TOUCH);
    r = spec_ref();
    r.cx = -0.05;
    r.radius = 0.04; /* |D - R| = 0.01 < |l1 - l2| = 0.025 */
    ck_assert_int_eq(ufm_ref_check(&r), UFM_REF_INNER);
    r = spec_ref();
    r.cx = -0.3;
    r.radius = 0.5;
    ck_assert_int_eq(ufm_ref_check(&r), UFM_REF_ENCLOSES);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("reference");
    TCase *tc = tcase_create("reference");
    tcase_add_test(tc, test_fk_on_circle);
    tcase_add_test(tc, test_spec_closed_form);
    tcase_add_test(tc, test_continuity);
    tcase_add_test(tc, test_derivatives_fd);
    tcase_add_test(tc, test_geometry_check);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ufm_check_run(suite(), CK_NORMAL, CK_FORK_GETENV);
}
