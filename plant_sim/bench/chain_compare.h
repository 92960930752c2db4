/* The same measurements on our Bullet chain and on MuJoCo's model of it (mjcf_chain.c), for
 * bench_plant_vs_mujoco and tests/plant_sim/test_mujoco_chain: a free swing's real-time factor,
 * its energy balance, the clamped chain's first frequency. */
#ifndef UFM_PLANT_BENCH_CHAIN_COMPARE_H
#define UFM_PLANT_BENCH_CHAIN_COMPARE_H

#include <mujoco/mujoco.h>

#include "mjcf_chain.h"
#include "ufm/plant/bullet_plant.h"
#include "ufm/plant/plant.h"

#ifdef __cplusplus
extern "C" {
#endif

/** CPU time of this process [s]: what one core delivers, whatever else the machine runs. */
double ufm_cpu_s(void);

/** Our chain of configuration c with arm parameters p (water as p says), joints at theta0 at rest. */
ufm_bullet_t *ufm_cmp_ours_create(const ufm_plant_config_t *c, const ufm_arm_params_t *p, double dt,
                                  const double theta0[2]);
/** MuJoCo's model of the chain (NULL, with a message, if it does not load). */
mjModel *ufm_cmp_mj_model(const ufm_bullet_chain_t *chain, const ufm_mjcf_options_t *o);

/** Real-time factor of T s of free swing (no torque) from theta0: simulated over CPU time; NAN
 *  on failure. MuJoCo's runs without its energy computation (ours has none per step). */
double ufm_cmp_ours_rtf(const ufm_plant_config_t *c, const ufm_arm_params_t *p, double dt, double T,
                        const double theta0[2]);
double ufm_cmp_mujoco_rtf(const ufm_bullet_chain_t *chain, const ufm_mjcf_options_t *o, double T,
                          const double theta0[2]);

/** Largest error of the energy balance over that swing [J]: |E(t) + D(t) - E(0)|, D the work the
 *  dampers took out (trapezoidal in the step's end rates). */
double ufm_cmp_ours_energy_drift(const ufm_plant_config_t *c, const ufm_arm_params_t *p, double dt,
                                 double T, const double theta0[2]);
double ufm_cmp_mujoco_energy_drift(const ufm_bullet_chain_t *chain, const ufm_mjcf_options_t *o,
                                   double T, const double theta0[2]);

/** First frequency of the clamped chain (joints 1, 2 held, no gravity), from the zero crossings of
 *  the tip deflection over 1 s after a static tip-load shape [Hz]: the damped frequency, which
 *  zeta1 = 0.01 lowers by 5e-5 of itself. */
double ufm_cmp_ours_f1(const ufm_plant_config_t *c, const ufm_arm_params_t *p, double dt);
double ufm_cmp_mujoco_f1(const ufm_bullet_chain_t *chain, const ufm_mjcf_options_t *o);

#ifdef __cplusplus
}
#endif
#endif
