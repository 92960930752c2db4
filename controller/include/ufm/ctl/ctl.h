/* UFM-HIL control library: the composite controller of the paper (slow law + fast law) behind
 * one interface, in the style of OSQP / MuJoCo:
 *
 *   ufm_ctl_params_t p;  (filled, then ufm_ctl_params_validate(&p, msg, len) == UFM_CTL_OK)
 *   ufm_ctl_state_t  x;  ufm_ctl_init(&p, &x);
 *   every period:        st = ufm_ctl_step(&p, &x, &in, &out);  if (st) -> safe state
 *
 * Pure: no clock (time and dt are inputs), no I/O, no allocation, no globals. The step is a fixed
 * sequence: check inputs -> reference -> estimates -> slow law -> fast law -> guard (saturation,
 * finite check) -> commit state. On any error the output torque is zero, out.status says why,
 * and the state is left as it was before the call (the step works on a copy and commits last).
 *
 * The reference is computed inside the step from p->ref and in->t unless in->ref is given: the
 * reference is configuration, its analytic derivatives must match the geometry the metrics use,
 * and the process then has nothing to get wrong; the override serves tests and other trajectories.
 */
#ifndef UFM_CTL_CTL_H
#define UFM_CTL_CTL_H

#include "ufm/ctl/echo.h"
#include "ufm/ctl/hosm.h"
#include "ufm/ctl/params.h"
#include "ufm/reference.h"
#include "ufm/ctl/sta.h"
#include "ufm/slow_terms.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Commands (their model accelerations) kept for the slow observer and its prediction. */
#define UFM_CTL_HIST 32

/** Echoes over which the usual shift is the commonest one (longer than a burst of lost
 *  commands can last before the plant's watchdog brakes). */
#define UFM_CTL_LAG_WINDOW 64

/** Mutable state of the controller (caller-owned, fixed size). */
typedef struct {
    int initialised;      /**< set by ufm_ctl_init */
    int primed;           /**< observers seeded from the first measurement */
    int corrected;        /**< fresh encoder samples since priming (counts to UFM_CTL_WARMUP) */
    long long n_steps;    /**< successful steps since init */
    ufm_hosm_t obs[2];    /**< slow observer per joint: x1_hat, x2_hat, x3_hat (eq. 46) */
    ufm_hosm_t fobs[2];   /**< fast observer per mode: zeta1_hat, zeta2_hat, zeta3_hat (eq. 52) */
    ufm_sta_t sta[2];     /**< adaptive STA per joint: K1, w (eqs. 43-44) */
    double I6[2], I7[2];  /**< IFTSMC integrals of sig^Gamma6(z), sig^Gamma7(z) (eq. 84) */
    double u_hist[UFM_CTL_HIST][2]; /**< the model acceleration of each step's torque (eq. 46's
                                         input), newest first [rad/s^2] */
    int n_hist;           /**< entries of u_hist set since init */
    double f_hist[UFM_CTL_HIST]; /**< damping form: the fast mode's forcing lambda eta_bar +
                                      row . tau_f of each step's torque, newest first (fast_mode.c) */
    double q_s[2];        /**< the gauges' modal coordinates at theta_s's time; fobs[0] is the
                               mode's estimate then, before it is corrected by them [m] */
    int q_s_fresh;        /**< 0: the gauges had no new sample with theta_s */
    int unsteady;         /**< fresh echoes to go, each with a window of one shift, before the
                               delay counts as steady again (0: steady; the damping form acts) */
    double theta_s[2];    /**< the newest encoder sample; obs is the estimate at its time, before
                               it is corrected by it [rad] */
    int since;            /**< periods since that sample */
    int base;             /**< the command age of the period before that sample, if the usual
                               delay held: the estimate for the law is predicted base + since
                               periods ahead of obs */
    long long shifts[UFM_CTL_LAG_WINDOW]; /**< the last echoes' shifts (ufm_ctl_delay_t.echo_shift), a ring */
    int n_shifts;         /**< entries of shifts set since init or the last skip */
    int shift_next;       /**< next slot of shifts */
    int lag;              /**< age of the command that acted over the period before the newest
                               sample (the echo's; base where it gave none) */
    double t_primed;      /**< run time at which the observers were primed [s] */
} ufm_ctl_state_t;

/** Inputs of one step. */
typedef struct {
    double t;          /**< time since the start of the run [s] (reference time) */
    double theta[2];   /**< measured joint angles [rad] (encoders; rates are not measured) */
    double q[2];       /**< modal coordinates of link 2 from the strain gauges [m] */
    const ufm_slow_terms_t *slow; /**< model terms at q = 0 (C_r at the rates the caller chose,
                                       normally the previous output's x2_hat) */
    const ufm_ref_t *ref;     /**< NULL: computed from p->ref at t; else used as given */
    int theta_stale;   /**< 1: no new encoder sample this period (frame lost or late); theta is
                            the last one. The slow observer then predicts instead of correcting
                            and e is taken from x1_hat: rides through isolated losses */
    int q_stale;       /**< 1: no new gauge sample this period; the fast observer predicts */
    int held;          /**< 1: the plant's brakes hold the joints (it has not applied our torque
                            yet, or stopped): the adaptive gain, w and the IFTSMC integrals are
                            not integrated - nothing winds up against an arm that cannot move -
                            and the law gets the slow observer's estimate at the sample's time,
                            predicted over nothing. The observer still follows the samples with
                            the commands the echo names: the news of the brakes comes a period or
                            two late (docs/delay-compensation.md) */
    ufm_ctl_delay_t delay; /**< the loop's delays, from the echo module (echo.h): the slow observer
                            estimates the arm at the newest sample's time, propagated with the
                            torques that acted (the echo's for the period before the sample, the
                            usual delay's for periods it did not cover), and the law gets that
                            estimate predicted up to the period its command will act over. With
                            no echo (applied_lag -1 throughout) every command is taken for acting
                            at once. A step with skipped releases forgets the usual delay (the
                            commands stopped while the samples went on) */
} ufm_ctl_input_t;

/** Fresh encoder samples after priming before the slow observer predicts through stale samples
 *  and skipped periods. Just primed, its rate estimate is 0 and the plant may still hold its
 *  brakes (it releases them on the first RUN command it receives): the prediction would
 *  accelerate the arm under the saturated reaching torque where the arm stood still
 *  (docs/delay-compensation.md). Until then a stale sample is used as it is. */
#define UFM_CTL_WARMUP 10

/** 1 when the slow observer predicts - through stale samples, skipped periods and the delay of
 *  the commands - in the step with input @p in: primed, warm, and the plant's brakes not
 *  holding the joints. Otherwise a stale sample is used as new and the law gets the estimate at
 *  the sample's time. */
static inline int ufm_ctl_predicts(const ufm_ctl_state_t *x, const ufm_ctl_input_t *in)
{
    return x->primed && x->corrected >= UFM_CTL_WARMUP && !in->held;
}

/** Outputs of one step: the torque and everything telemetry wants. */
typedef struct {
    int status;            /**< ufm_ctl_status_t of this step */
    double tau[2];         /**< torque to apply, saturated [N m] (0 on error) */
    double tau_cmd[2];     /**< tau_slow + tau_fast before saturation [N m] */
    double tau_slow[2];    /**< slow law, eq. (48)/(83)/(86)/(89) [N m] */
    double tau_fast[2];    /**< fast law, eq. (54) [N m] */
    int sat[2];            /**< 1 where |tau_cmd| exceeded tau_max */
    int aw_w[2];           /**< 1 where the integration of w was frozen (anti-windup) */
    int aw_K1[2];          /**< 1 where growth of K1 was frozen */
    ufm_ref_t ref;     /**< reference used */
    double e[2];           /**< joint error [rad] */
    double edot[2];        /**< joint error rate from x2_hat [rad/s] */
    double s[2];           /**< sliding variable of the selected law */
    double K1[2], K2[2];   /**< adaptive gains after the step */
    double w[2];           /**< super-twisting integral after the step [rad/s^2] */
    double x1_hat[2], x2_hat[2], x3_hat[2]; /**< slow observer estimates used in this step, for
                                                the period its torque will act over (horizon)
                                                [rad, rad/s, rad/s^2] */
    double x2_hat_next[2]; /**< x2_hat predicted for the next step [rad/s]: the rates at which to
                                evaluate the next step's C_r */
    double x1_hat_s[2];    /**< x1_hat at the time of the newest sample, before its correction:
                                x1_hat_s - theta is the observer's innovation [rad] */
    int lag;               /**< age of the command that acted over the period before the newest
                                sample: 0 in lockstep, mostly 1 in real time (ufm_ctl_state_t.lag) */
    int horizon;           /**< periods x1_hat, x2_hat, x3_hat are predicted ahead of the newest
                                sample (0 in lockstep) */
    double zeta1[2];       /**< measured fast variable xi - xi_bar (eq. 34) */
    double xi_bar[2];      /**< boundary-layer term (eq. 33) */
    double zeta1_hat[2], zeta2_hat[2], zeta3_hat[2]; /**< fast observer estimates used */
    double s_f[2];         /**< fast surface (eq. 50) */
} ufm_ctl_output_t;

/**
 * Reset the state for parameters p: K1 = K1_0, w = 0, observers unprimed (seeded from the first
 * measurement). Returns UFM_CTL_E_PARAMS, leaving x not initialised, if p fails validation.
 */
ufm_ctl_status_t ufm_ctl_init(const ufm_ctl_params_t *p, ufm_ctl_state_t *x);

/**
 * One control period. p must be the validated parameters x was initialised with (tau_max may be
 * changed between steps). Returns the status also stored in out->status; on error every field
 * of out but status is zero (no torque, no stale telemetry) and x is unchanged.
 */
ufm_ctl_status_t ufm_ctl_step(const ufm_ctl_params_t *p, ufm_ctl_state_t *x,
                              const ufm_ctl_input_t *in, ufm_ctl_output_t *out);

/** Display name of a law ("ANFSMC", ...), "?" if out of range. */
const char *ufm_ctl_law_name(int law);

/** 1 if p's law adds the fast law to its slow torque (fast.enabled, and the law in fast.laws). */
int ufm_ctl_fast_on(const ufm_ctl_params_t *p);

#ifdef __cplusplus
}
#endif
#endif
