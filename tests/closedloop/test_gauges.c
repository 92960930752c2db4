/* From the plant's gauges to the controller's q: the strain the plant reports at the [gauges]
 * stations, solved by the controller's core, gives back the modal coordinates. Exact for the
 * AMM plant (the same two modes); for the Bullet chain, whose deflection is not a sum of two
 * modes, each coordinate agrees with the chain's mass-weighted projection relative to its own
 * size: q1 within 5 % (measured 1.5-2.8 %), q2, twenty to forty times smaller, within 15 %
 * (measured 2.8-8.7 %), so that a q2 of zero or of the wrong sign fails. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "ctl_config.h"
#include "ufm/ctl/core.h"
#include "ufm/plant/plant.h"
#include "ufm_check.h"

static void round_trip(int model, double tol_q1, double tol_q2)
{
    static ufm_ctl_config_t cc;
    static ufm_plant_config_t pc;
    static ufm_ctl_core_t core;
    char err[512];
    ck_assert_msg(ufm_ctl_config_load(UFM_CONFIG_FILE, &cc, err, sizeof err) == UFM_CFG_OK, "%s", err);
    ck_assert_msg(ufm_plant_config_load(UFM_CONFIG_FILE, &pc, err, sizeof err) == UFM_CFG_OK, "%s", err);
    pc.plant.model = model;
    pc.plant.static_start = 1;
    ufm_ctl_core_cfg_t ccc;
    ufm_ctl_core_cfg_of(&cc, &ccc);
    ck_assert_int_eq(ufm_ctl_core_init(&core, &ccc, err, sizeof err), 0);
    const double th0[2] = {3.4, 0.3};
    ufm_plant_t *p = ufm_plant_create(&pc, th0, err, sizeof err);
    ck_assert_msg(p != NULL, "%s", err);
    for (int k = 0; k < 3; ++k) {
        ufm_plant_truth_state_t tr;
        ufm_plant_truth(p, &tr);
        double q[2];
        ufm_ctl_core_q(&core, tr.strain, q);
        printf("%s t=%.3f: q true (%.4e, %.4e) from gauges (%.4e, %.4e)\n", model ? "amm" : "bullet", tr.t,
               tr.q[0], tr.q[1], q[0], q[1]);
        ck_assert_double_le(fabs(q[0] - tr.q[0]), tol_q1 * fabs(tr.q[0]) + 1e-12);
        ck_assert_double_le(fabs(q[1] - tr.q[1]), tol_q2 * fabs(tr.q[1]) + 1e-12);
        const double tau[2] = {200.0 * (k + 1), -100.0};
        ck_assert_int_eq(ufm_plant_advance(p, tau, 0, 0.01, err, sizeof err), 0);
    }
    ufm_plant_destroy(p);
}

START_TEST(test_amm_exact) { round_trip(UFM_PLANT_AMM, 1e-9, 1e-9); }
END_TEST

START_TEST(test_bullet_close) { round_trip(UFM_PLANT_BULLET, 0.05, 0.15); }
END_TEST

int main(void)
{
    Suite *su = suite_create("gauges");
    TCase *tc = tcase_create("gauges");
    tcase_add_test(tc, test_amm_exact);
    tcase_add_test(tc, test_bullet_close);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
