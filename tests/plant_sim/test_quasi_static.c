/* The plant truth's quasi-steady tip deflection w_qs (eq. 33 of the AMM model with the applied
 * torque; the static one with the joints braked) against a state whose quasi-steady deflection
 * is known: an arm at rest in its static deflection, joints braked, has w_qs = w_tip, in air and
 * in water. Stated: AMM (the same model) within 1e-9 relative; Bullet (its chain's own sag against
 * the two-mode model's) within 1 %. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "plant_test_util.h"
#include "ufm/plant/plant.h"
#include "ufm_check.h"

static ufm_plant_t *braked_arm(int model, int water)
{
    static ufm_plant_config_t pc;
    char err[512];
    pt_config_still(&pc, model, water);
    pc.plant.static_start = 1;
    const double th0[2] = {0.6, -1.775};
    ufm_plant_t *p = ufm_plant_create(&pc, th0, err, sizeof err);
    ck_assert_msg(p != NULL, "%s", err);
    const double tau[2] = {0.0, 0.0};
    ck_assert_msg(ufm_plant_advance(p, tau, 1, 0.01, err, sizeof err) == 0, "%s", err);
    return p;
}

START_TEST(test_at_rest_w_qs_is_the_sag)
{
    const char *names[2] = {"Bullet", "AMM"};
    for (int model = 0; model < 2; ++model)
        for (int water = 0; water < 2; ++water) {
            ufm_plant_t *p = braked_arm(model, water);
            ufm_plant_truth_state_t tr;
            ufm_plant_truth(p, &tr);
            const double rel = fabs(tr.w_qs - tr.w_tip) / fabs(tr.w_tip);
            printf("%s %s, braked at rest: w_tip %.6e m, w_qs %.6e m (%.2e relative)\n", names[model],
                   water ? "in water" : "in air", tr.w_tip, tr.w_qs, rel);
            ck_assert(isfinite(tr.w_qs));
            ck_assert_double_le(rel, model == UFM_PLANT_AMM ? 1e-9 : 0.01);
            ufm_plant_destroy(p);
        }
}
END_TEST

int main(void)
{
    Suite *su = suite_create("quasi_static");
    TCase *tc = tcase_create("w_qs");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, test_at_rest_w_qs_is_the_sag);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
