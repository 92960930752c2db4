/* The tip impulse ([disturbance] impulse_*), on both plant models, against the work-energy
 * theorem. The arm in air, at rest in its static deflection with both joints braked, the
 * carrier still; an impulse J in direction u is a constant force J/h over the model's one step
 * h that holds impulse_t. Over that step the force does the work W = (J/h) u . dp_tip, and
 * gravity and the springs, at their equilibrium, do work of second order only, so the energy
 * the kicked plant has above the unkicked one must equal W (stated: within 1 %). The tip must
 * move along u, by what the same work says for both models alike (their effective tip masses,
 * 2 kg of payload and the flexible link, agree within 10 %). A kick at a time on a step
 * boundary belongs to the step it starts; it happens once. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "plant_test_util.h"
#include "ufm/plant/plant.h"
#include "ufm_check.h"

static const double PI = 3.14159265358979323846;
static const double WIDTH = 1e-3; /* the pulse [s]: a whole number of steps of both models */

typedef struct {
    double dE, W, along, across, h, later;
} kick_t;

static ufm_plant_t *still_arm(int model, double t_imp, double J, double angle, double *h)
{
    static ufm_plant_config_t pc;
    char err[512];
    pt_config_still(&pc, model, 0);
    pc.plant.static_start = 1;
    pc.arm.zeta[0] = pc.arm.zeta[1] = 0.0; /* no damper to take a share of the work */
    pc.scenario.impulse = (ufm_tip_impulse_t){t_imp, J, angle, WIDTH};
    *h = model == UFM_PLANT_AMM ? pc.plant.dt_amm : pc.plant.dt_bullet;
    const double th0[2] = {0.6, -1.775};
    ufm_plant_t *p = ufm_plant_create(&pc, th0, err, sizeof err);
    ck_assert_msg(p != NULL, "%s", err);
    return p;
}

static void advance(ufm_plant_t *p, double duration)
{
    char err[256];
    const double tau[2] = {0.0, 0.0};
    ck_assert_msg(ufm_plant_advance(p, tau, 1, duration, err, sizeof err) == 0, "%s", err);
}

/* Both plants to t0 (the kick from t0 + 0.3 h on), then over the pulse. */
static kick_t kick(int model, double J, double angle)
{
    double h;
    const double t0 = 0.01;
    ufm_plant_t *a = still_arm(model, -1.0, 0.0, 0.0, &h);
    ufm_plant_t *b = still_arm(model, t0 + 0.3 * h, J, angle, &h);
    ufm_plant_truth_state_t a0, b0, a1, b1;
    advance(a, t0);
    advance(b, t0);
    ufm_plant_truth(a, &a0);
    ufm_plant_truth(b, &b0);
    ck_assert_double_eq(a0.energy, b0.energy); /* nothing before the kick */
    advance(a, WIDTH);
    advance(b, WIDTH);
    ufm_plant_truth(a, &a1);
    ufm_plant_truth(b, &b1);
    const double u[2] = {cos(angle), sin(angle)};
    const double dp[2] = {(b1.ee_world[0] - b0.ee_world[0]) - (a1.ee_world[0] - a0.ee_world[0]),
                          (b1.ee_world[1] - b0.ee_world[1]) - (a1.ee_world[1] - a0.ee_world[1])};
    kick_t k = {b1.energy - a1.energy, J / WIDTH * (u[0] * dp[0] + u[1] * dp[1]), u[0] * dp[0] + u[1] * dp[1],
                -u[1] * dp[0] + u[0] * dp[1], h, 0.0};
    /* once: over the next steps the kicked plant gains nothing more (its dampers only take) */
    advance(a, 10 * h);
    advance(b, 10 * h);
    ufm_plant_truth(a, &a1);
    ufm_plant_truth(b, &b1);
    k.later = b1.energy - a1.energy;
    ck_assert_double_le(k.later, k.dE * (1.0 + 1e-3));
    ufm_plant_destroy(a);
    ufm_plant_destroy(b);
    return k;
}

START_TEST(test_work_energy)
{
    const double J = 0.5;
    kick_t k[2][2];
    const int models[2] = {UFM_PLANT_AMM, UFM_PLANT_BULLET};
    const double angles[2] = {PI / 2, -0.3};
    for (int m = 0; m < 2; ++m)
        for (int d = 0; d < 2; ++d) {
            k[m][d] = kick(models[m], J, angles[d]);
            printf("tip impulse %.1f N s at %.2f rad, %s (step %.2e s): energy gained %.6g J, work F u.dp %.6g J "
                   "(%.3f %%); tip moved %.4g m along, %.3g m across; 10 steps later %.6g J\n",
                   J, angles[d], m ? "Bullet" : "AMM", k[m][d].h, k[m][d].dE, k[m][d].W,
                   100.0 * (k[m][d].dE - k[m][d].W) / k[m][d].W, k[m][d].along, k[m][d].across, k[m][d].later);
            ck_assert_double_gt(k[m][d].W, 0.0);
            ck_assert_double_le(fabs(k[m][d].dE - k[m][d].W), 0.01 * k[m][d].W);
        }
    /* the same arm: the energy an impulse gives it, J^2 / 2 m_eff, agrees between the models */
    for (int d = 0; d < 2; ++d) {
        const double m_amm = J * J / (2 * k[0][d].dE), m_bullet = J * J / (2 * k[1][d].dE);
        printf("effective tip mass at %.2f rad: AMM %.4g kg, Bullet %.4g kg\n", angles[d], m_amm, m_bullet);
        ck_assert_double_le(fabs(m_amm - m_bullet), 0.10 * m_amm);
    }
}
END_TEST

START_TEST(test_no_impulse_when_off)
{
    double h;
    ufm_plant_t *a = still_arm(UFM_PLANT_AMM, -1.0, 5.0, 0.0, &h);
    ufm_plant_t *b = still_arm(UFM_PLANT_AMM, 0.005, 0.0, 0.0, &h); /* J = 0 */
    ufm_plant_t *c = still_arm(UFM_PLANT_AMM, -1.0, 0.0, 0.0, &h);
    advance(a, 0.02);
    advance(b, 0.02);
    advance(c, 0.02);
    ufm_plant_truth_state_t ta, tb, tc;
    ufm_plant_truth(a, &ta);
    ufm_plant_truth(b, &tb);
    ufm_plant_truth(c, &tc);
    /* a negative time or a zero impulse: the run of no impulse, bit for bit */
    ck_assert(memcmp(&ta, &tc, sizeof ta) == 0);
    ck_assert(memcmp(&tb, &tc, sizeof tb) == 0);
    ufm_plant_destroy(a);
    ufm_plant_destroy(b);
    ufm_plant_destroy(c);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("tip_impulse");
    TCase *tc = tcase_create("impulse");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, test_work_energy);
    tcase_add_test(tc, test_no_impulse_when_off);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
