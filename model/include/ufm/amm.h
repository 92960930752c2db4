/* The AMM model of the moving-base underwater flexible manipulator: eq. (19) from the symbolic
 * derivation (model/derive/derive_amm.py), Morison hydrodynamics and buoyancy per unit (SPEC
 * sections 2-4), modal structural damping, and a fixed-step integrator.
 *
 *   (M + M_added) qdd + h + D qd = [tau; 0] + Q_hydro,   h = [C_r; K_q q + C_f]      eq. (19)
 *
 * Generalized coordinates x = (theta1, theta2, q1, q2) [rad, rad, m, m], rates v = dx/dt.
 * The model struct is filled once (ufm_amm_init) and only read afterwards; the caller owns every
 * struct; nothing here allocates or keeps global state. */
#ifndef UFM_AMM_H
#define UFM_AMM_H

#include "ufm/carrier.h"
#include "ufm/model_status.h"
#include "ufm/modes.h"
#include "ufm/params.h"
#include "ufm/slow_terms.h"
#include "ufm_amm_gen.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Number of generalized coordinates (2 joints + UFM_N_MODES modes). */
#define UFM_NDOF (2 + UFM_N_MODES)

/** Constant model data, derived from the parameters once. */
typedef struct {
    ufm_arm_params_t p;                       /**< copy of the validated parameters */
    ufm_modes_t modes;                        /**< mode shapes and integrals of link 2 */
    ufm_gen_const_t k;                        /**< constants of the generated eq. (19) code */
    double D[UFM_N_MODES];                    /**< modal damping 2 zeta_i omega_i Mq_ii [N s/m] */
    double dx[2];                             /**< unit length on link 1, link 2 [m] */
    double xu[2][UFM_MAX_UNITS];              /**< unit midpoints along each link [m] */
    double phi_u[UFM_MAX_UNITS][UFM_N_MODES]; /**< phi_i at link-2 midpoints [-] */
    double dphi_u[UFM_MAX_UNITS][UFM_N_MODES];/**< phi_i' at link-2 midpoints [1/m] */
} ufm_amm_model_t;

/** Input held constant over one step. */
typedef struct {
    double tau[2];   /**< joint torques [N m] */
    int lock[2];     /**< non-zero: the joint is held (its rate stays as it is, normally 0) */
    double f_tip[2]; /**< external force at the tip, inertial frame [N]: its generalized force
                          J_tip^T f_tip at the start of the step (an impulse spread over it) */
} ufm_amm_input_t;

/** Hydrodynamic terms (SPEC sections 2-4), summed over the units of each link. Index [0] is
 *  link 1, [1] link 2; each is a generalized force on (theta1, theta2, q1, q2) [N m, N m, N, N]. */
typedef struct {
    double M_added[UFM_NDOF][UFM_NDOF];   /**< added mass sum dx rho_f C_M A_d J_n^T J_n */
    double Q_drag[2][UFM_NDOF];           /**< drag -1/2 rho_f C_D D vn|vn| sqrt(1+w'^2) */
    double Q_buoy[2][UFM_NDOF];           /**< buoyancy rho_f g A_d per metre, upward */
    double Q_am[2][UFM_NDOF];             /**< added-mass force at zero generalized
                                               acceleration, -rho_f C_M A_d b_n */
    double Q[UFM_NDOF];                   /**< total hydrodynamic generalized force */
} ufm_hydro_t;

/** Mutable state of the AMM plant. Zero it (memset) before setting the coordinates. */
typedef struct {
    double t;                  /**< time [s] */
    double theta[2];           /**< joint angles [rad] */
    double q[UFM_N_MODES];     /**< modal coordinates of link 2 (tip deflections, phi(l2) = 1) [m] */
    double dtheta[2];          /**< joint rates [rad/s] */
    double dq[UFM_N_MODES];    /**< modal rates [m/s] */
    ufm_hydro_t water_prev;    /**< integrator memory: the water terms of the last step's midpoint,
                                    the predictor's guess (a stale or zero value costs accuracy in
                                    one step only, never stability or the order of the method) */
} ufm_amm_state_t;

/** All terms of eq. (19) at one state. */
typedef struct {
    double M[UFM_NDOF][UFM_NDOF];       /**< structural mass matrix (A1-A10 + hubs)
                                             [kg m^2 | kg m | kg by block] */
    double h[UFM_NDOF];                 /**< [C_r; K_q q + C_f] (A11-A16) [N m, N m, N, N] */
    double Dv[UFM_NDOF];                /**< structural damping force [0, 0, D qd] [N] */
    ufm_hydro_t hydro;                  /**< zero when p.water == 0 */
    double M_tot[UFM_NDOF][UFM_NDOF];   /**< M + hydro.M_added */
} ufm_amm_terms_t;

/** Validates p and fills the model: modes, modal integrals, damping, unit tables.
 *  Returns UFM_MODEL_EINVAL on a bad parameter (e.g. n_units outside 1..UFM_MAX_UNITS). */
ufm_model_status_t ufm_amm_init(const ufm_arm_params_t *p, ufm_amm_model_t *model);

/** The terms of eq. (19) at coordinates x, rates v and carrier c (all generated code). */
ufm_model_status_t ufm_amm_eval(const ufm_amm_model_t *model, const double x[UFM_NDOF],
                                const double v[UFM_NDOF], const ufm_carrier_t *c,
                                ufm_amm_terms_t *terms);

/** Hydrodynamic terms only (drag, buoyancy, added mass) at x, v, c; zero in air. */
ufm_model_status_t ufm_hydro_eval(const ufm_amm_model_t *model, const double x[UFM_NDOF],
                                  const double v[UFM_NDOF], const ufm_carrier_t *c,
                                  ufm_hydro_t *hydro);

/** Generalized accelerations a [rad/s^2, m/s^2] of state s under input u and carrier c; locked
 *  joints get a = 0 and reaction (if not NULL) receives the torque each lock applies on top of
 *  u->tau (0 for a free joint) [N m]. */
ufm_model_status_t ufm_amm_accel(const ufm_amm_model_t *model, const ufm_amm_state_t *s,
                                 const ufm_amm_input_t *u, const ufm_carrier_t *c,
                                 double a[UFM_NDOF], double reaction[2]);

/** One fixed step of dt [s] with the torque held: the implicit midpoint rule on eq. (19), the
 *  modal stiffness and damping exactly implicit (trapezoidal: unconditionally stable, energy-
 *  conserving for the linear part), the rest by fixed-point sweeps from an explicit predictor
 *  (3 evaluations of M and h, 1 of the water terms: the predictor takes them from the last step). dt = 5e-4 s conserves energy to 0.07 % over
 *  5 s and runs above 200x real time; mode 2 then runs 2.9 % slow ((2/dt) atan(omega dt/2)),
 *  0.76 % at 2.5e-4 s. The carrier is sampled at t and t + dt/2. The state is unchanged when an
 *  error is returned. */
ufm_model_status_t ufm_amm_step(const ufm_amm_model_t *model, ufm_amm_state_t *s,
                                const ufm_amm_input_t *u, const ufm_carrier_src_t *carrier,
                                double dt);

/** Kinetic energy T (carrier motion included) and potential U (gravity + strain) [J]. */
ufm_model_status_t ufm_amm_energy(const ufm_amm_model_t *model, const ufm_amm_state_t *s,
                                  const ufm_carrier_t *c, double *T, double *U);

/** End effector: the tip of link 2 including w(l2). */
typedef struct {
    double p[2];       /**< inertial position [m] */
    double v[2];       /**< inertial velocity [m/s] */
    double p_task[2];  /**< position in the carrier-fixed task frame (eq. 80) [m] */
    double v_task[2];  /**< rate of p_task (velocity relative to the carrier frame) [m/s] */
    double w_tip;      /**< flexible displacement of the tip, sum phi_i(l2) q_i [m] */
} ufm_tip_t;

/** The end effector of state s; task_y_joint1 [m] is joint 1's height over the task-frame origin
 *  along Y0 (0.6 for the paper's circle, SPEC section 3). */
ufm_model_status_t ufm_amm_tip(const ufm_amm_model_t *model, const ufm_amm_state_t *s,
                               const ufm_carrier_t *c, double task_y_joint1, ufm_tip_t *tip);

/** The generalized force J_tip(s)^T @p f of a force @p f [N] (inertial frame) at the tip. */
void ufm_amm_tip_force(const ufm_amm_model_t *model, const ufm_amm_state_t *s, const ufm_carrier_t *c,
                       const double f[2], double Q[UFM_NDOF]);

/** The controller's slow terms (slow_terms.h) at q = 0, qd = 0 for joint angles theta [rad],
 *  rates dtheta [rad/s] and carrier c, by the same code as ufm_amm_eval. */
ufm_model_status_t ufm_slow_terms_fill(const ufm_amm_model_t *model, const double theta[2],
                                       const double dtheta[2], const ufm_carrier_t *c,
                                       ufm_slow_terms_t *out);

/** Cholesky solve of the n x n SPD system A x = b (n <= UFM_NDOF, row stride UFM_NDOF).
 *  Returns UFM_MODEL_ESINGULAR if A is not positive definite. */
ufm_model_status_t ufm_spd_solve(int n, const double A[UFM_NDOF][UFM_NDOF], const double *b,
                                 double *x);

#ifdef __cplusplus
}
#endif
#endif
