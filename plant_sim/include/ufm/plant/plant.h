/* The plant as the plant process and the open-loop runner see it: one of the two physics models
 * (Bullet truth or the AMM model of eq. 19), driven through the scenario's actual carrier motion
 * (nominal plus disturbance), with the sensor models on top. Physics only: no clock, no CAN,
 * no LCM. Allocation happens in ufm_plant_create only. */
#ifndef UFM_PLANT_PLANT_H
#define UFM_PLANT_PLANT_H

#include <stddef.h>

#include "ufm/config.h"
#include "ufm/params.h"
#include "ufm/plant/sensors.h"
#include "ufm/plant/truth.h"
#include "ufm/scenario.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { UFM_PLANT_BULLET = 0, UFM_PLANT_AMM = 1 } ufm_plant_model_t;

/** The [plant] section of the configuration. */
typedef struct {
    int model;          /**< ufm_plant_model_t */
    double dt_bullet;   /**< Bullet's fixed step [s] */
    double dt_amm;      /**< the AMM integrator's fixed step [s] */
    int n_elements;     /**< springs along link 2 in the Bullet model */
    int static_start;   /**< 1: start with link 2 in its static deflection (no release transient) */
} ufm_plant_options_t;

/** Everything a plant needs, as loaded from the configuration file. */
typedef struct {
    ufm_arm_params_t arm;          /**< the plant's arm and water: [arm], [water], then [truth] */
    ufm_arm_params_t nominal_arm;  /**< [arm] and [water] alone: what the controller assumes */
    ufm_truth_t truth;             /**< [truth]: the departures from nominal */
    ufm_scenario_t scenario;
    ufm_sensor_params_t sensors;
    ufm_plant_options_t plant;
    double elbow;       /**< [ref] elbow: the reference's elbow branch, which fixes the start pose */
} ufm_plant_config_t;

/** Load [arm], [water], [truth], [scenario], [carrier], [disturbance], [sensors] and [plant]. */
ufm_cfg_status_t ufm_plant_config_load(const char *path, ufm_plant_config_t *c, char *err,
                                       size_t err_len);

/** The scenario's start pose (SPEC section 3): the reference at t = 0 plus the configured offset.
 *  -1 with @p err if the circle is not reachable by the arm. */
int ufm_plant_initial_pose(const ufm_plant_config_t *c, double theta0[2], char *err, size_t err_len);

/** Parse "bullet" / "amm" into *model; 0 on success, -1 otherwise. */
int ufm_plant_model_parse(const char *s, int *model);

/** The true state after a step, as published in ufm.plant_truth_t. */
typedef struct {
    double t;               /**< simulated time [s] */
    double theta[2], dtheta[2];  /**< [rad], [rad/s] */
    double q[2], dq[2];     /**< modal coordinates [m], rates [m/s] */
    double w_tip;           /**< w(l2) [m] */
    double w_qs;            /**< w(l2) of the quasi-steady deflection for this joint state, torque
                                 and carrier (eq. 33 of the AMM model with the applied torque; the
                                 static one with the joints braked) [m]: w_tip - w_qs is the
                                 boundary layer's, the vibration */
    double ee_task[2];      /**< end effector in the carrier-fixed task frame [m] */
    double ee_world[2];     /**< end effector in the inertial frame [m] */
    double carrier[3], carrier_rate[3];
    double tau_applied[2];  /**< joint torque in the last step: the command, or the brakes' [N m] */
    int brakes;             /**< 1 while the brakes hold the joints */
    double strain[2];       /**< true strain (D/2) w''(x) at the gauge stations [m/m] */
    double energy;          /**< T + U [J] */
} ufm_plant_truth_state_t;

/** What the sensors report for the current state. */
typedef struct {
    double theta[2];     /**< encoder readings [rad] */
    double strain[2];    /**< gauge readings [m/m] */
    double pose[3];      /**< navigation: x0, y0 [m], alpha [rad] */
    double rate[3];      /**< navigation rates [m/s, m/s, rad/s] */
} ufm_plant_sensed_t;

typedef struct ufm_plant ufm_plant_t;

/**
 * Build the configured model at the scenario's initial state: joints at @p theta0 [rad] at rest
 * relative to the carrier. NULL on failure with the reason in @p err.
 */
ufm_plant_t *ufm_plant_create(const ufm_plant_config_t *c, const double theta0[2], char *err,
                              size_t err_len);

void ufm_plant_destroy(ufm_plant_t *p);

/**
 * Apply @p tau [N m] for @p duration [s] (a whole number of the model's steps, rounded to the
 * nearest). With @p brakes set, both joints are held at rest relative to the carrier instead
 * (the plant's safe state) and tau is ignored. Returns 0, or -1 if the model failed (non-finite
 * state); the plant then refuses further steps and @p err says why.
 */
int ufm_plant_advance(ufm_plant_t *p, const double tau[2], int brakes, double duration, char *err,
                      size_t err_len);

/** The current true state. */
void ufm_plant_truth(const ufm_plant_t *p, ufm_plant_truth_state_t *out);

/** Sample the sensors (advances the error sequences). */
void ufm_plant_sense(ufm_plant_t *p, ufm_plant_sensed_t *out);

#ifdef __cplusplus
}
#endif
#endif
