/* The controller's per-cycle computation, between the frames and the torque: q from the strain
 * gauges, the model's slow terms at the pose the observer trusts, the law's step. The controller
 * process and the in-process closed loop (tools/closedloop) both run it, so that both compute the
 * same torque from the same measurements. Pure: no clock, no I/O, no allocation after init. */
#ifndef UFM_CTL_CORE_H
#define UFM_CTL_CORE_H

#include <stddef.h>

#include "ufm/amm.h"
#include "ufm/carrier.h"
#include "ufm/ctl/ctl.h"
#include "ufm/params.h"

#ifdef __cplusplus
extern "C" {
#endif

/** What the core is built from. */
typedef struct {
    ufm_ctl_params_t ctl;         /**< the law (validated) */
    ufm_arm_params_t arm;         /**< the nominal model of the arm and the water */
    double strain_x[2];           /**< gauge stations along link 2 [m] */
    ufm_carrier_motion_t carrier; /**< the carrier's motion: its nominal part is known (paper
                                       section 5), its disturbance is not */
} ufm_ctl_core_cfg_t;

typedef struct {
    ufm_ctl_core_cfg_t cfg;
    ufm_amm_model_t model;
    ufm_ctl_state_t x;
    ufm_ctl_output_t out;
    double q_of_strain[2][2]; /**< q = this * strain: inverse of (D/2) phi_i''(x_s) */
    long long n_steps;        /**< steps since the last (re)start */
} ufm_ctl_core_t;

/** Set up. -1 with @p err on failure (a model that does not evaluate, gauges that cannot
 *  separate the modes, parameters the law refuses). */
int ufm_ctl_core_init(ufm_ctl_core_t *c, const ufm_ctl_core_cfg_t *cfg, char *err, size_t err_len);

/** Restart the law (observers re-primed from the next measurement). */
void ufm_ctl_core_restart(ufm_ctl_core_t *c);

/** The modal coordinates the gauges' readings @p strain [m/m] imply [m]. */
void ufm_ctl_core_q(const ufm_ctl_core_t *c, const double strain[2], double q[2]);

/** Bits of ufm_ctl_core_step's @p flags: no new sample of that sensor this period; the plant's
 *  brakes hold the joints (ufm_ctl_input_t.held). */
#define UFM_CTL_CORE_THETA_STALE 1u
#define UFM_CTL_CORE_Q_STALE 2u
#define UFM_CTL_CORE_HELD 4u

/**
 * One control step at run time @p t [s] from the last encoder angles and gauge readings received
 * (@p flags: which are not new this period - the observers then predict, and the model terms are
 * taken at the predicted pose - and whether the brakes hold), with the loop's delays @p delay
 * from the echo module. Returns UFM_CTL_OK with the torque in @p tau, or the law's status (tau
 * zero, c->out.status says why); UFM_CTL_E_SLOW_TERMS if the model could not be evaluated.
 */
ufm_ctl_status_t ufm_ctl_core_step(ufm_ctl_core_t *c, double t, const double theta[2], const double strain[2],
                                   unsigned flags, const ufm_ctl_delay_t *delay, double tau[2]);

#ifdef __cplusplus
}
#endif
#endif
