/* The controller's per-cycle computation, between the frames and the torque: q from the strain
 * gauges, the model's slow terms at the measured pose and the observer's rates, the law's step.
 * Shared by the controller process and the in-process closed loop (tools/closedloop), so that
 * both compute exactly the same torque from the same measurements. No I/O, no clock, no
 * allocation. */
#ifndef UFM_CTL_CORE_H
#define UFM_CTL_CORE_H

#include <stddef.h>

#include "ctl_config.h"
#include "ufm/amm.h"
#include "ufm/ctl/ctl.h"

typedef struct {
    ufm_ctl_config_t cfg;
    ufm_amm_model_t model;
    ufm_ctl_state_t x;
    ufm_ctl_output_t out;
    double q_of_strain[2][2]; /**< q = this * strain: inverse of (D/2) phi_i''(x_s) */
    long long n_steps;        /**< steps since the last (re)start */
    int skipped;              /**< for the next step: periods skipped before it */
    int applied_lag;          /**< for the next step: the plant's echo (-1: none) ... */
    long long echo_shift;     /**< ... and its shift (ufm_ctl_input_t) */
    int sample_gap;           /**< for the next step: periods since the sample before (0: not known) */
} ufm_ctl_core_t;

/** Set up from a loaded configuration. -1 with @p err on failure (e.g. gauges that cannot
 *  separate the modes). */
int ufm_ctl_core_init(ufm_ctl_core_t *c, const ufm_ctl_config_t *cfg, char *err, size_t err_len);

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
 * One control step at run time @p t [s] from the encoder angles and gauge readings (the last
 * ones received; @p flags says which of them are not new this period - the observers then
 * predict, and the model terms are taken at the predicted pose - and whether the plant's brakes
 * hold the joints).
 * Returns UFM_CTL_OK with the torque in @p tau, or the law's status (then tau is zero and
 * c->out.status says why); UFM_CTL_E_SLOW_TERMS if the model could not be evaluated.
 */
ufm_ctl_status_t ufm_ctl_core_step(ufm_ctl_core_t *c, double t, const double theta[2],
                                   const double strain[2], unsigned flags, double tau[2]);

/** Periods skipped before the next step (ufm_ctl_input_t.skipped); reset by each step. */
void ufm_ctl_core_skipped(ufm_ctl_core_t *c, int n);

/** The plant's echo for the next step (ufm_ctl_input_t.applied_lag and echo_shift: the torque
 *  that acted over the period before the sample was the one of the step @p lag steps before
 *  the last; -1: not known; @p shift: the sample's index minus that command's). Reset to -1 by
 *  each step. */
void ufm_ctl_core_applied(ufm_ctl_core_t *c, int lag, long long shift);

/** Periods between the next step's sample and the one before, from their counters
 *  (ufm_ctl_input_t.sample_gap; 0: not known). Reset by each step. */
void ufm_ctl_core_gap(ufm_ctl_core_t *c, int gap);

#endif
