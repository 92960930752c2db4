/* The scenario of a run: duration, reference circle, initial offset and the carrier's motion,
 * split into the nominal part the controller knows and the disturbance only the plant applies
 * (paper section 5: X = -0.1 t, Y = 0.01 t, alpha = 0.02 t known; Y_L = 0.02 sin t unknown). */
#ifndef UFM_SCENARIO_H
#define UFM_SCENARIO_H

#include <stddef.h>

#include "ufm/carrier.h"
#include "ufm/config.h"
#include "ufm/params.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Everything in [scenario], [carrier] and [disturbance]. */
/** A kick at the tip, unknown to the controller ([disturbance] impulse_*): the plant applies
 *  the impulse J in the direction angle (inertial frame, 0 = +X0, pi/2 = +Y0) as a constant force
 *  over the round(width / h) of its steps h (at least one) from the one that holds time t. */
typedef struct {
    double t;      /**< [s]; negative: none */
    double J;      /**< [N s] */
    double angle;  /**< [rad] */
    double width;  /**< the pulse's duration [s] */
} ufm_tip_impulse_t;

typedef struct {
    double duration;        /**< [s] */
    double window_start;    /**< start of the metrics window [s] */
    double task_y_joint1;   /**< joint 1 at (0, this) in the task frame [m] */
    double circle_x, circle_y, circle_r; /**< reference circle in the task frame [m] (eq. 80) */
    double circle_rate;     /**< [rad/s] */
    double circle_phase;    /**< [rad] */
    double theta0_offset[2];/**< initial joint angles minus the reference's [rad] */
    ufm_carrier_motion_t carrier;
    ufm_tip_impulse_t impulse;
} ufm_scenario_t;

/** Keys of [scenario], [carrier] and [disturbance]. */
#define UFM_SCENARIO_N_KEYS 26

/** The keys of those sections into @p keys, pointing into @p s: what ufm_scenario_load reads
 *  (tools/config_ref prints them for docs/configuration.md). */
void ufm_scenario_keys(ufm_scenario_t *s, ufm_cfg_key_t keys[UFM_SCENARIO_N_KEYS]);

/** Load and validate the scenario sections from @p path (see ufm_cfg_load for errors). */
ufm_cfg_status_t ufm_scenario_load(const char *path, ufm_scenario_t *s, char *err, size_t err_len);

#ifdef __cplusplus
}
#endif
#endif
