/* MuJoCo's model of the truth chain (plant_sim/bench/mjcf_chain.c) is the same chain: its bodies
 * and joints, its clamped first frequency against ours and beam theory, and its energy error of
 * a first-order integrator (halving with the step) - so that bench_plant_vs_mujoco compares the
 * engines on one chain. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "chain_compare.h"
#include "ufm_check.h"

static ufm_plant_config_t cfg;
static ufm_bullet_chain_t chain;
static ufm_bullet_info_t info;
static ufm_arm_params_t dry;
static double theta0[2];

static void setup(void)
{
    char err[256];
    ck_assert_msg(ufm_plant_config_load(UFM_CONFIG_FILE, &cfg, err, sizeof err) == UFM_CFG_OK, "%s", err);
    ck_assert_msg(ufm_plant_initial_pose(&cfg, theta0, err, sizeof err) == 0, "%s", err);
    dry = cfg.arm;
    dry.water = 0;
    ufm_bullet_t *h = ufm_cmp_ours_create(&cfg, &dry, 1e-4, theta0);
    ck_assert_ptr_nonnull(h);
    ufm_bullet_get_chain(h, &chain);
    ufm_bullet_get_info(h, &info);
    ufm_bullet_destroy(h);
}

static ufm_mjcf_options_t options(double dt, int clamped)
{
    const ufm_mjcf_options_t o = {dt, cfg.arm.g, clamped, 1, "implicitfast"};
    return o;
}

START_TEST(writer_refuses_what_does_not_fit)
{
    const ufm_mjcf_options_t o = options(1e-4, 0);
    char small[64];
    ck_assert_int_eq(ufm_mjcf_chain(&chain, &o, small, sizeof small), -1);
    ck_assert_int_eq(ufm_mjcf_chain(NULL, &o, small, sizeof small), -1);
    ufm_bullet_chain_t none = chain;
    none.n_bodies = 2;
    char big[65536];
    ck_assert_int_eq(ufm_mjcf_chain(&none, &o, big, sizeof big), -1);
    ck_assert_int_gt(ufm_mjcf_chain(&chain, &o, big, sizeof big), 0);
}
END_TEST

START_TEST(same_bodies_and_joints)
{
    for (int clamped = 0; clamped <= 1; ++clamped) {
        const ufm_mjcf_options_t o = options(1e-4, clamped);
        mjModel *m = ufm_cmp_mj_model(&chain, &o);
        ck_assert_ptr_nonnull(m);
        double mass = 0.0, ours = 0.0;
        for (int b = 1; b < m->nbody; ++b) mass += m->body_mass[b];
        for (int b = 0; b < chain.n_bodies; ++b) ours += chain.mass[b];
        printf("clamped %d: %d bodies, %d joints, mass %.12g kg (ours %.12g)\n", clamped, (int)m->nbody - 1,
               (int)m->njnt, mass, ours);
        ck_assert_int_eq(m->nbody - 1, chain.n_bodies);
        ck_assert_int_eq(m->njnt, chain.n_bodies - (clamped ? 2 : 0));
        ck_assert_double_eq_tol(mass, ours, 1e-12 * ours);
        mj_deleteModel(m);
    }
}
END_TEST

/* Measured: ours 28.5658 Hz, MuJoCo 28.5643 Hz (5e-5 apart), beam theory 28.5147 Hz. */
START_TEST(first_frequency_agrees)
{
    const ufm_mjcf_options_t o = options(1e-4, 0);
    const double f_ours = ufm_cmp_ours_f1(&cfg, &dry, 1e-4), f_mj = ufm_cmp_mujoco_f1(&chain, &o);
    const double f_beam = info.beam_freq[0];
    printf("f1: ours %.5f Hz, MuJoCo %.5f Hz, beam theory %.5f Hz\n", f_ours, f_mj, f_beam);
    ck_assert_double_eq_tol(f_mj, f_ours, 3e-4 * f_ours);
    ck_assert_double_eq_tol(f_ours, f_beam, 0.01 * f_beam);
}
END_TEST

/* A first-order integrator's energy error halves with the step (measured 0.0945 J and 0.189 J over
 * 2 s at 1e-4 s and 2e-4 s); ours, second order, stays far below (1.1e-5 J at 1e-4 s). */
START_TEST(energy_errors_scale_as_their_orders)
{
    const double T = 2.0;
    ufm_mjcf_options_t o1 = options(1e-4, 0), o2 = options(2e-4, 0);
    const double e1 = ufm_cmp_mujoco_energy_drift(&chain, &o1, T, theta0);
    const double e2 = ufm_cmp_mujoco_energy_drift(&chain, &o2, T, theta0);
    const double ours = ufm_cmp_ours_energy_drift(&cfg, &dry, 1e-4, T, theta0);
    printf("energy-balance error over %.0f s: MuJoCo %.4g J (1e-4 s), %.4g J (2e-4 s), ratio %.3f; ours %.3g J\n",
           T, e1, e2, e2 / e1, ours);
    ck_assert(e2 / e1 > 1.7 && e2 / e1 < 2.3);
    ck_assert(ours < 3.0 * 1.1e-5);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("mujoco_chain");
    TCase *tc = tcase_create("chain");
    tcase_add_unchecked_fixture(tc, setup, NULL);
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, writer_refuses_what_does_not_fit);
    tcase_add_test(tc, same_bodies_and_joints);
    tcase_add_test(tc, first_frequency_agrees);
    tcase_add_test(tc, energy_errors_scale_as_their_orders);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_NORMAL, CK_FORK_GETENV);
}
