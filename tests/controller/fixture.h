/* Shared pieces of the controller tests: the SPEC section 5 starting gains, a closed-form rigid
 * two-link arm (carrier fixed) that plays both the nominal model and, with other masses, the
 * plant, a seeded noise source, and a closed-loop runner. The arm is the textbook one (uniform
 * rods plus a tip mass, gravity along -Y of the task frame), which is an honest, independent
 * plant for laws that only consume M_thth, C_r and F_theta. */
#ifndef UFM_TEST_CTL_FIXTURE_H
#define UFM_TEST_CTL_FIXTURE_H

#include <stdint.h>

#include "ufm/ctl/ctl.h"

/** SPEC section 5 starting gains for `law`, with K_m and delta raised to satisfy condition (67)
 *  (SPEC's K_m = 0.5 is below the bound 25/8 at delta = 0). */
void fx_params(ufm_ctl_params_t *p, int law);

/** Rigid two-link arm: uniform rods (m1 = rho1 l1, m2 = rho2 l2), tip mass, hub inertias. */
typedef struct {
    double l1, l2, m1, m2, mt, J1, J2, g, y_joint1;
} fx_arm_t;

/** The arm of SPEC section 2 (in air, no water terms). */
fx_arm_t fx_arm_nominal(void);

/** Mass matrix, and C + G (Coriolis, centrifugal, gravity) at (th, dth). */
void fx_arm_terms(const fx_arm_t *a, const double th[2], const double dth[2], double M[2][2],
                  double cg[2]);

/** Fill slow terms for the rigid model (F_theta = 0, fast blocks benign). */
void fx_slow_terms(const fx_arm_t *a, const double th[2], const double dth[2],
                   ufm_slow_terms_t *st);

/** xorshift64* uniform in [-1, 1). */
double fx_uniform(uint64_t *s);

/** Result of a closed-loop run. */
typedef struct {
    double rmse[2];     /**< RMS joint error over [0.3, T] [rad] */
    double max_late[2]; /**< max |joint error| over [1, T] [rad] */
    double rmse_xy;     /**< RMS tip position error over [0.3, T] [m] */
    double tau_peak[2]; /**< max |tau| [N m] */
    double dtau_rms;    /**< RMS torque change per step over [0.3, T] [N m] */
    double K1_max, w_max_abs; /**< max K1 and max |w| over the run */
    double K1_max_early, w_max_early; /**< the same over [0, t_switch) */
    double e_max_early;  /**< max |joint error| over [0, t_switch) [rad] */
    double K1_end[2];
    int sat_steps;      /**< steps with any joint saturated */
    int sat_steps_late; /**< ... of them after t = 0.3 s */
    double t_last_sat;  /**< time of the last saturated step [s] (-1: none) */
    int status;         /**< first non-OK status, or 0 */
    double final_abs_e[2];
    double x2_err_rms;  /**< RMS of x2_hat - true joint rate over [0.3, T], both joints [rad/s] */
    int lost;           /**< encoder samples lost */
    double innov_after_skip; /**< max |x1_hat - theta| (true) over the steps right after a skip [rad] */
    double x1_err_max;  /**< max |x1_hat - theta| (true) from 0.05 s on [rad] */
    int cmd_lost;       /**< torque commands lost on their way to the plant */
} fx_run_t;

/** Options of a run. */
typedef struct {
    double T;             /**< duration [s] */
    double noise;         /**< encoder noise half-width [rad] (uniform) */
    uint64_t seed;
    double dist_amp;      /**< amplitude of the external joint torque disturbance [N m] */
    double mass_err;      /**< relative error of the plant's masses against the model */
    double tau_limit_early; /**< if > 0: tau_max is this for t < t_switch, p's after */
    double t_switch;        /**< [s] */
    double late_from;       /**< max_late is taken over [late_from, T] (0: 1 s) */
    double loss;            /**< probability that a period's encoder sample is lost */
    int loss_burst;         /**< a loss lasts this many periods (0: 1) */
    int skip_every, skip_len; /**< every skip_every periods, from period skip_every on, the law
                                   does not run for skip_len periods (the process skipped
                                   releases; the plant holds the torque) */
    int skip_tell;          /**< 1: the next step is told (ufm_ctl_input_t.skipped) */
    int loss_hold;          /**< 1: a lost sample is handed over as the last one marked fresh
                                 (no prediction), for comparison */
    int cmd_lag;            /**< the plant applies each command this many periods after its step */
    double cmd_loss;        /**< probability that a torque command is lost (the plant keeps the
                                 last one it got) ... */
    int cmd_burst;          /**< ... for this many commands in a row (0: 1) */
    int echo;               /**< 1: the law is told which command acted (ufm_ctl_input_t.
                                 applied_lag); 0: -1 when cmd_lag or cmd_loss is set */
} fx_opts_t;

/** Run law p on the rigid arm from theta_d(0) + (pi/12, pi/12) at rest. */
fx_run_t fx_run(const ufm_ctl_params_t *p, const fx_opts_t *o);

/** One malloc and one free whose pointer escapes (proves a heap-call counter sees calls). */
void fx_heap_probe(void);

#endif
