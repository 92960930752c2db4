/* The C API's contract and the output frames: invalid inputs are refused with a status, and the
 * pose outputs follow ufm/params.h (paper eqs. 9-15, SPEC section 3) on a carrier that is
 * displaced and turned. */
#include <check.h>
#include <stddef.h>
#include <stdlib.h>

#include "plant_test_util.h"
#include "ufm_check.h"

#ifndef UFM_SANITIZED /* the sanitizers own malloc; the allocation test is left out there */
/* Allocation counter: this executable's malloc/calloc/realloc interpose glibc's for every library
 * (Bullet's btAlignedAlloc and operator new end in malloc), forwarding to glibc's own entry points. */
extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t m);
extern void *__libc_realloc(void *p, size_t n);
static volatile long g_allocs = 0;
void *malloc(size_t n)
{
    ++g_allocs;
    return __libc_malloc(n);
}
void *calloc(size_t n, size_t m)
{
    ++g_allocs;
    return __libc_calloc(n, m);
}
void *realloc(void *p, size_t n)
{
    ++g_allocs;
    return __libc_realloc(p, n);
}
#endif

START_TEST(rejects_invalid_inputs)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_bullet_options_t o;
    ufm_bullet_default_options(&o);
    ufm_bullet_init_t init = {{0, 0}, {0, 0}, pt_carrier_rest()};
    ufm_bullet_t *h = (ufm_bullet_t *)&p; /* must be reset to NULL on failure */
    ufm_arm_params_t bad = p;
    bad.EI = -1.0;
    ck_assert_int_eq(ufm_bullet_create(&bad, &o, &init, &h), UFM_BULLET_EINVAL);
    ck_assert_ptr_null(h);
    bad = p;
    bad.l2 = NAN;
    ck_assert_int_eq(ufm_bullet_create(&bad, &o, &init, &h), UFM_BULLET_EINVAL);
    bad = p;
    bad.n_units = UFM_MAX_UNITS + 1;
    ck_assert_int_eq(ufm_bullet_create(&bad, &o, &init, &h), UFM_BULLET_EINVAL);
    ufm_bullet_options_t ob = o;
    ob.n_elements = 1;
    ck_assert_int_eq(ufm_bullet_create(&p, &ob, &init, &h), UFM_BULLET_EINVAL);
    ob = o;
    ob.dt = 0.0;
    ck_assert_int_eq(ufm_bullet_create(&p, &ob, &init, &h), UFM_BULLET_EINVAL);
    ufm_bullet_init_t ib = init;
    ib.carrier.dalpha = INFINITY;
    ck_assert_int_eq(ufm_bullet_create(&p, &o, &ib, &h), UFM_BULLET_EINVAL);

    ck_assert_int_eq(ufm_bullet_create(&p, &o, &init, &h), UFM_BULLET_OK);
    ck_assert_ptr_nonnull(h);
    ufm_bullet_input_t in = {{NAN, 0}, {0, 0}, {0, 0}, pt_carrier_rest(), {0, 0}};
    ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_EINVAL);
    double ang[3] = {0, 0, 0};
    ck_assert_int_eq(ufm_bullet_set_elastic(h, ang, NULL, 3), UFM_BULLET_EINVAL);
    ck_assert_int_eq(ufm_bullet_curvature(h, 1.5, NULL, NULL), UFM_BULLET_EINVAL);
    /* A refused step changed nothing. */
    ufm_bullet_state_t st;
    ufm_bullet_get_state(h, &st);
    ck_assert_double_eq(st.t, 0.0);
    ck_assert_str_eq(ufm_bullet_strerror(UFM_BULLET_ENONFINITE), "state became non-finite");
    ufm_bullet_destroy(h);
    ufm_bullet_destroy(NULL);
}
END_TEST

/* Carrier at (x0, y0, alpha) = (0.3, -0.2, 0.4), arm undeformed, theta = (pi + 0.1, -0.1): the
 * tip is at joint1 + l1 l1hat + l2 l2hat in the inertial frame (eqs. 9-15) and at
 * (0, 0.6) + l1 [cos th1, sin th1] + l2 [cos(th1 + th2), sin(th1 + th2)] in the task frame; then
 * the sign of tau2. */
START_TEST(output_frames)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.g = 0.0;
    p.water = 0;
    ufm_carrier_t c = pt_carrier_rest();
    c.x0 = 0.3;
    c.y0 = -0.2;
    c.alpha = 0.4;
    const double th1 = PT_PI + 0.1, th2 = -0.1;
    ufm_bullet_t *h = pt_make(&p, NULL, th1, th2, c);
    ck_assert_ptr_nonnull(h);
    ufm_bullet_state_t st;
    ufm_bullet_get_state(h, &st);
    const double a = c.alpha;
    const double j1x = c.x0 + p.l0 * sin(a), j1y = c.y0 + p.l0 * cos(a); /* eq. 12 */
    const double ex = j1x + p.l1 * cos(th1 - a) + p.l2 * cos(th1 + th2 - a); /* eqs. 9, 10, 15 */
    const double ey = j1y + p.l1 * sin(th1 - a) + p.l2 * sin(th1 + th2 - a);
    /* Task frame: joint 1 at (0, 0.6), axes X0, Y0 of the carrier. */
    const double tx = p.l1 * cos(th1) + p.l2 * cos(th1 + th2), ty = 0.6 + p.l1 * sin(th1) + p.l2 * sin(th1 + th2);
    printf("frames: ee inertial Bullet (%.6f, %.6f) expected (%.6f, %.6f); task (%.6f, %.6f) "
           "expected (%.6f, %.6f); theta (%.4f, %.4f)\n",
           st.ee_inertial[0], st.ee_inertial[1], ex, ey, st.ee_task[0], st.ee_task[1], tx, ty,
           st.theta[0], st.theta[1]);
    ck_assert_double_eq_tol(st.ee_inertial[0], ex, 1e-12);
    ck_assert_double_eq_tol(st.ee_inertial[1], ey, 1e-12);
    ck_assert_double_eq_tol(st.ee_task[0], tx, 1e-12);
    ck_assert_double_eq_tol(st.ee_task[1], ty, 1e-12);
    ck_assert_double_eq_tol(st.tip_deflection, 0.0, 1e-12);
    /* A positive tau2 turns link 2 counter-clockwise relative to link 1 (theta2 grows). */
    ufm_bullet_input_t in = {{0, 10.0}, {1, 0}, {0, 0}, c, {0, 0}};
    for (int k = 0; k < 100; ++k) ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_OK);
    ufm_bullet_get_state(h, &st);
    printf("after 10 ms of tau2 = +10 N m with joint 1 held: theta2 %.6f (from %.6f), rate %.4f "
           "rad/s, tip deflection %.3e m\n",
           st.theta[1], th2, st.dtheta[1], st.tip_deflection);
    ck_assert_double_gt(st.dtheta[1], 0.0);
    ck_assert_double_gt(st.theta[1], th2);
    ufm_bullet_destroy(h);
}
END_TEST

/* RMS difference between dq and the central difference of q over two steps, relative to it, for
 * each mode, on a ringing arm (a uniform curvature released in water, joint 1 turning under a
 * torque, the carrier moving) stepped at dt for 0.3 s. */
static void modal_rate_error(double dt, double rel[2])
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_bullet_options_t o;
    ufm_bullet_default_options(&o);
    o.dt = dt;
    ufm_carrier_t c = pt_carrier_rest();
    ufm_bullet_t *h = pt_make(&p, &o, PT_PI - 0.3, 0.4, c);
    ck_assert_ptr_nonnull(h);
    double ang[10], rate[10];
    for (int e = 0; e < 10; ++e) {
        ang[e] = 3e-4; /* mostly mode 1 */
        rate[e] = 0.0;
    }
    ck_assert_int_eq(ufm_bullet_set_elastic(h, ang, rate, 10), UFM_BULLET_OK);
    ufm_bullet_input_t in = {{30.0, -5.0}, {0, 0}, {0, 0}, c, {0, 0}};
    const int n = (int)lround(0.3 / dt);
    double qm[2][2] = {{0, 0}, {0, 0}}, dqm[2] = {0, 0}; /* q two and one steps back, dq one back */
    double e2[2] = {0, 0}, r2[2] = {0, 0};
    for (int k = 0; k < n; ++k) {
        const double t = (k + 1) * dt;
        in.carrier.x0 = -0.1 * t;
        in.carrier.alpha = 0.05 * t;
        in.carrier.dx0 = -0.1;
        in.carrier.dalpha = 0.05;
        ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_OK);
        ufm_bullet_state_t st;
        ufm_bullet_get_state(h, &st);
        for (int m = 0; m < 2; ++m) {
            if (k >= 2) {
                const double cd = (st.q[m] - qm[0][m]) / (2.0 * dt);
                e2[m] += (dqm[m] - cd) * (dqm[m] - cd);
                r2[m] += cd * cd;
            }
            qm[0][m] = qm[1][m];
            qm[1][m] = st.q[m];
            dqm[m] = st.dq[m];
        }
    }
    for (int m = 0; m < 2; ++m) {
        ck_assert_double_gt(r2[m], 0.0);
        rel[m] = sqrt(e2[m] / r2[m]);
    }
    ufm_bullet_destroy(h);
}

/* The modal rates are the modal coordinates' time derivative: their difference from q's central
 * difference is a few per cent of the rate and shrinks with the step (the difference's own error,
 * (omega dt)^2 / 6 on the chain's higher modes, and the implicit spring step's). */
START_TEST(modal_rate_is_the_derivative)
{
    double coarse[2], fine[2];
    modal_rate_error(1e-4, coarse);
    modal_rate_error(5e-5, fine);
    for (int m = 0; m < 2; ++m)
        printf("mode %d: dq against q's central difference: %.3g of it at dt = 1e-4 s, %.3g at 5e-5 s\n",
               m + 1, coarse[m], fine[m]);
    for (int m = 0; m < 2; ++m) {
        ck_assert_double_lt(coarse[m], 0.05);
        ck_assert_double_lt(fine[m], 0.6 * coarse[m]);
    }
}
END_TEST

#ifndef UFM_SANITIZED
/* Only ufm_bullet_create allocates: a scenario-like run (water on, moving carrier, torques, a held
 * joint switching on and off) makes no allocation in step or get_state. */
START_TEST(no_allocation_in_step)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    ufm_carrier_t c = pt_carrier_rest();
    const long at_start = g_allocs;
    ufm_bullet_t *h = pt_make(&p, NULL, PT_PI, 0.2, c);
    ck_assert_ptr_nonnull(h);
    const long in_create = g_allocs - at_start;
    ck_assert_int_gt(in_create, 0); /* the counter sees the library's allocations */
    ufm_bullet_input_t in = {{50.0, -20.0}, {0, 0}, {0, 0}, c, {0, 0}};
    ufm_bullet_state_t st;
    double kap;
    const long before = g_allocs;
    for (int k = 1; k <= 2000; ++k) {
        const double t = k * 1e-4;
        in.carrier.x0 = -0.1 * t;
        in.carrier.y0 = 0.01 * t;
        in.carrier.alpha = 0.02 * t;
        in.carrier.dx0 = -0.1;
        in.carrier.dy0 = 0.01;
        in.carrier.dalpha = 0.02;
        in.prescribe[1] = (k / 500) % 2;
        if (ufm_bullet_step(h, &in) != UFM_BULLET_OK) break;
        ufm_bullet_get_state(h, &st);
        ufm_bullet_curvature(h, 0.3, &kap, NULL);
    }
    const long during = g_allocs - before;
    printf("allocations: %ld in create, %ld during 2000 steps\n", in_create, during);
    ck_assert_int_eq(during, 0);
    ck_assert_double_eq_tol(st.t, 0.2, 1e-12);
    ufm_bullet_destroy(h);
}
END_TEST
#endif

int main(void)
{
    Suite *s = suite_create("bullet_api");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, rejects_invalid_inputs);
    tcase_add_test(tc, output_frames);
    tcase_add_test(tc, modal_rate_is_the_derivative);
#ifndef UFM_SANITIZED
    tcase_add_test(tc, no_allocation_in_step);
#else
    printf("no_allocation_in_step: not built under the sanitizers (they replace malloc)\n");
#endif
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_VERBOSE, CK_FORK_GETENV);
}
