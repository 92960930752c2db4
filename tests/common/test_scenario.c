/* The scenario of the shipped configuration is the paper's, and the carrier motion's derivatives
 * are exact (they enter the models' inertial terms, so an error here is a wrong force there). */
#define _POSIX_C_SOURCE 200809L
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ufm/scenario.h"
#include "ufm_check.h"

START_TEST(test_paper_scenario)
{
    ufm_scenario_t s;
    char err[256];
    ck_assert_msg(ufm_scenario_load(UFM_CONFIG_FILE, &s, err, sizeof err) == UFM_CFG_OK, "%s", err);
    const double pi = 3.14159265358979323846;
    ck_assert_double_eq_tol(s.duration, 2 * pi, 1e-15);
    ck_assert_double_eq_tol(s.theta0_offset[0], pi / 12, 1e-15);
    ck_assert_double_eq_tol(s.theta0_offset[1], pi / 12, 1e-15);
    /* eq. (80) at t = 0 is the fully stretched pose: l1 + l2 = 1.975 m from joint 1. */
    double x = s.circle_x + s.circle_r * cos(s.circle_phase);
    double y = s.circle_y + s.circle_r * sin(s.circle_phase) - s.task_y_joint1;
    ck_assert_double_eq_tol(hypot(x, y), 1.975, 1e-12);

    ufm_carrier_t nom, act;
    ufm_carrier_nominal(&s.carrier, 2.0, &nom);
    ufm_carrier_actual(&s.carrier, 2.0, &act);
    ck_assert_double_eq_tol(nom.x0, -0.2, 1e-15);
    ck_assert_double_eq_tol(nom.y0, 0.02, 1e-15);
    ck_assert_double_eq_tol(nom.alpha, 0.04, 1e-15);
    ck_assert_double_eq_tol(act.y0 - nom.y0, 0.02 * sin(2.0), 1e-15); /* Y_L = 0.02 sin t */
    ck_assert_double_eq_tol(act.x0, nom.x0, 1e-15);
    ck_assert_double_eq_tol(act.alpha, nom.alpha, 1e-15);
}
END_TEST

START_TEST(test_derivatives_exact)
{
    ufm_carrier_motion_t m = {.pose0 = {1, 2, 0.1}, .rate = {-0.1, 0.01, 0.02},
                              .dist_amp = {0.03, 0.02, 0.01}, .dist_freq = {2.0, 1.0, 3.0}};
    const double h = 1e-5;
    for (double t = 0.0; t < 6.3; t += 0.37) {
        ufm_carrier_t a, b, c;
        ufm_carrier_actual(&m, t - h, &a);
        ufm_carrier_actual(&m, t, &b);
        ufm_carrier_actual(&m, t + h, &c);
        const double *pa = &a.x0, *pb = &b.x0, *pc = &c.x0; /* x0, y0, alpha, d..., dd... */
        for (int i = 0; i < 3; ++i) {
            double v_fd = (pc[i] - pa[i]) / (2 * h);
            double a_fd = (pc[i] - 2 * pb[i] + pa[i]) / (h * h);
            ck_assert_double_eq_tol(pb[3 + i], v_fd, 1e-9);
            ck_assert_double_eq_tol(pb[6 + i], a_fd, 1e-4);
        }
    }
}
END_TEST

START_TEST(test_window_after_end_refused)
{
    { /* a file the loader refuses keeps the loader's message: the window is not judged */
        char path[] = "/tmp/ufm_scn_XXXXXX", err[256];
        int fd = mkstemp(path);
        FILE *f = fdopen(fd, "w");
        fprintf(f, "[scenario]\nwindow_start = 0\n");
        fclose(f);
        ufm_scenario_t s;
        ck_assert_int_eq(ufm_scenario_load(path, &s, err, sizeof err), UFM_CFG_E_MISSING);
        ck_assert_msg(strstr(err, "is missing") && !strstr(err, "must be below"), "%s", err);
        unlink(path);
    }
    for (int at = 0; at < 2; ++at) { /* window_start after the end, and at it */
    char path[] = "/tmp/ufm_scn_XXXXXX", err[256];
    int fd = mkstemp(path);
    FILE *f = fdopen(fd, "w");
    fprintf(f, "[scenario]\nduration = 1\nwindow_start = %d\ntask_y_joint1 = 0.6\ncircle_x = 0\n"
               "circle_y = 0\ncircle_r = 0.1\ncircle_rate = 1\ncircle_phase = 0\n"
               "theta0_offset1 = 0\ntheta0_offset2 = 0\n[carrier]\nx0 = 0\ny0 = 0\nalpha0 = 0\n"
               "vx = 0\nvy = 0\nvalpha = 0\n[disturbance]\nx_amp = 0\nx_freq = 0\ny_amp = 0\n"
               "y_freq = 0\nalpha_amp = 0\nalpha_freq = 0\nimpulse_t = -1\nimpulse_Ns = 0\nimpulse_angle = 0\nimpulse_width = 0.001\n",
            2 - at);
    fclose(f);
    ufm_scenario_t s;
    ck_assert_int_eq(ufm_scenario_load(path, &s, err, sizeof err), UFM_CFG_E_RANGE);
    ck_assert_ptr_nonnull(strstr(err, "window_start"));
    unlink(path);
    }
}
END_TEST

/* Every key lands in its own field: a file giving each its own value (key i: 0.01 (i + 1), the
 * duration 0.5) comes back field by field; without a message buffer a refusal still refuses. */
START_TEST(test_each_key_its_field)
{
    ufm_scenario_t probe;
    ufm_cfg_key_t keys[UFM_SCENARIO_N_KEYS];
    ufm_scenario_keys(&probe, keys);
    char path[] = "/tmp/ufm_scn_XXXXXX";
    int fd = mkstemp(path);
    FILE *f = fdopen(fd, "w");
    const char *section = "";
    for (int i = 0; i < UFM_SCENARIO_N_KEYS; ++i) {
        if (strcmp(section, keys[i].section) != 0)
            fprintf(f, "[%s]\n", section = keys[i].section);
        fprintf(f, "%s = %.2f\n", keys[i].key, i == 0 ? 0.5 : 0.01 * (i + 1));
    }
    fclose(f);
    ufm_scenario_t s;
    char err[256];
    ck_assert_msg(ufm_scenario_load(path, &s, err, sizeof err) == UFM_CFG_OK, "%s", err);
    const double got[UFM_SCENARIO_N_KEYS] = {
        s.duration, s.window_start, s.task_y_joint1, s.circle_x, s.circle_y, s.circle_r, s.circle_rate,
        s.circle_phase, s.theta0_offset[0], s.theta0_offset[1], s.carrier.pose0[0], s.carrier.pose0[1],
        s.carrier.pose0[2], s.carrier.rate[0], s.carrier.rate[1], s.carrier.rate[2], s.carrier.dist_amp[0],
        s.carrier.dist_freq[0], s.carrier.dist_amp[1], s.carrier.dist_freq[1], s.carrier.dist_amp[2],
        s.carrier.dist_freq[2], s.impulse.t, s.impulse.J, s.impulse.angle, s.impulse.width};
    for (int i = 0; i < UFM_SCENARIO_N_KEYS; ++i)
        ck_assert_msg(fabs(got[i] - (i == 0 ? 0.5 : 0.01 * (i + 1))) < 1e-12, "[%s] %s read as %g", keys[i].section,
                      keys[i].key, got[i]);
    unlink(path);
    /* window_start past the end, no message buffer */
    fd = mkstemp(strcpy(path, "/tmp/ufm_scn_XXXXXX"));
    f = fdopen(fd, "w");
    section = "";
    for (int i = 0; i < UFM_SCENARIO_N_KEYS; ++i) {
        if (strcmp(section, keys[i].section) != 0)
            fprintf(f, "[%s]\n", section = keys[i].section);
        fprintf(f, "%s = %.2f\n", keys[i].key, i == 1 ? 0.9 : i == 0 ? 0.5 : 0.01 * (i + 1));
    }
    fclose(f);
    ck_assert_int_eq(ufm_scenario_load(path, &s, NULL, 0), UFM_CFG_E_RANGE);
    ck_assert_int_eq(ufm_scenario_load(path, &s, err, 0), UFM_CFG_E_RANGE);
    unlink(path);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("scenario");
    TCase *tc = tcase_create("scenario");
    tcase_add_test(tc, test_paper_scenario);
    tcase_add_test(tc, test_derivatives_exact);
    tcase_add_test(tc, test_window_after_end_refused);
    tcase_add_test(tc, test_each_key_its_field);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
