/* The plant's departures from the nominal model: the [truth] section of the configuration.
 *
 * [arm] and [water] state what the controller assumes. The plant reads them and then [truth],
 * what the arm and the water really are: a key named as in [arm] or [water] replaces the nominal
 * value for the plant only, and the keys of ufm_truth_t model what has no nominal counterpart.
 * Every key is optional and an absent section is the nominal plant. The controller never reads
 * [truth]. Pure C, start-up only. */
#ifndef UFM_PLANT_TRUTH_H
#define UFM_PLANT_TRUTH_H

#include <stddef.h>

#include "ufm/config.h"
#include "ufm/params.h"

#ifdef __cplusplus
extern "C" {
#endif

#define UFM_TRUTH_TEXT 768

/** Coulomb friction is tanh(rate / UFM_TRUTH_STICTION_RATE) times its level: a regularised sign
 *  (stiff enough to hold a joint that the controller holds, smooth enough for an explicit step). */
#define UFM_TRUTH_STICTION_RATE 0.01 /* [rad/s] */

typedef struct {
    double current[2];          /**< steady water current, inertial X, Y [m/s] */
    double current_amp[2];      /**< its oscillating part: current_amp sin(current_freq t) [m/s] */
    double current_freq;        /**< [rad/s] */
    double friction_coulomb[2]; /**< joint Coulomb friction levels [N m] */
    double friction_viscous[2]; /**< joint viscous friction [N m s/rad] */
    double torque_error[2];     /**< actuator torque-constant error: the joint gets (1 + e) tau [-] */
    double encoder_bias[2];     /**< constant offset of the encoder readings [rad] */
    double capture_mass;        /**< the caught AUV's mass, added to the tip at [disturbance]
                                     impulse_t, with its kick if impulse_Ns > 0 [kg] */
    int n_departures;           /**< keys of [truth] that differ from nominal */
    char departures[UFM_TRUTH_TEXT]; /**< them, "m_tip 3 (nominal 2), friction_coulomb1 5", or "none" */
} ufm_truth_t;

/**
 * Load [truth] from @p path over the nominal @p nominal: @p arm gets the plant's arm and water
 * (nominal where [truth] is silent), @p t the other departures (zero where silent). Errors as
 * ufm_cfg_load's (unknown key, bad or out-of-range value, a key given twice).
 */
ufm_cfg_status_t ufm_truth_load(const char *path, const ufm_arm_params_t *nominal,
                                ufm_arm_params_t *arm, ufm_truth_t *t, char *err, size_t err_len);

/** Whether any joint friction is set (the plant then applies it step by step). */
int ufm_truth_has_friction(const ufm_truth_t *t);

/** Friction torque on joint @p j (0, 1) turning at @p rate [rad/s]: opposes it [N m]. */
double ufm_truth_friction(const ufm_truth_t *t, int j, double rate);

/** Whether a water current is set. */
int ufm_truth_has_current(const ufm_truth_t *t);

/** The water's velocity @p u [m/s] and acceleration @p du [m/s^2] at time @p time [s]. */
void ufm_truth_current(const ufm_truth_t *t, double time, double u[2], double du[2]);

#ifdef __cplusplus
}
#endif
#endif
