/* Bullet multibody (Featherstone) "truth" model of the moving-base underwater flexible manipulator.
 *
 * The body tree, in Bullet's 3-D world with all motion in the XY plane and every revolute axis
 * along Z (SPEC section 4):
 *   fixed world root - prismatic X - prismatic Y - revolute alpha (about -Z, so the coordinate is
 *   the paper's clockwise alpha) = the carrier, virtual joints whose coordinates are prescribed
 *   exactly each step (see ufm_bullet_step) - joint 1 (theta1) - rigid link 1 - joint 2 (theta2)
 *   - root element of link 2 - N elastic joints with springs k = EI/dx - ... - tip element + m_tip.
 * Driving the carrier's coordinates, rather than moving a kinematic base, is what makes the arm
 * feel the carrier's acceleration and rotation (SPEC section 4); the drive forces give the
 * reaction on the carrier.
 * Link 2 is a chain of "rigid finite elements": N springs at the element midpoints
 * x_j = (j + 1/2) dx, dx = l2/N, so the root and tip bodies are dx/2 long and the N - 1 inner
 * bodies dx long. Frames and signs are those of ufm/params.h (paper eqs. 9-15).
 *
 * All quantities are SI. The handle owns every allocation; only ufm_bullet_create allocates.
 * The functions are not thread-safe on one handle; distinct handles are independent.
 */
#ifndef UFM_PLANT_BULLET_PLANT_H
#define UFM_PLANT_BULLET_PLANT_H

#include "ufm/params.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Largest number of elastic joints (springs) along link 2. */
#define UFM_BULLET_MAX_ELEMENTS 64

/** Status codes; ufm_bullet_strerror() gives the text. */
typedef enum {
    UFM_BULLET_OK = 0,          /**< success */
    UFM_BULLET_EINVAL = 1,      /**< a parameter or option is out of range or not finite */
    UFM_BULLET_ENOMEM = 2,      /**< allocation failed in ufm_bullet_create */
    UFM_BULLET_ENONFINITE = 3,  /**< the state became non-finite; the handle refuses further steps */
    UFM_BULLET_ESINGULAR = 4    /**< the step's constraint/implicit system was singular */
} ufm_bullet_status_t;

/** How the spring and damper torques of link 2 enter the step. */
typedef enum {
    /** Newmark average acceleration (beta = 1/4, gamma = 1/2) on the spring/damper terms,
        solved together with the prescribed coordinates: unconditionally stable for the linear
        spring/damper part, no numerical damping (validated at 1e-4 s). */
    UFM_BULLET_SPRINGS_IMPLICIT = 0,
    /** Explicit torques at the half-step position (leapfrog): stable only for dt < 2/omega_max
        of the chain (about 3.4e-5 s for N = 10 without damping); for comparison. */
    UFM_BULLET_SPRINGS_EXPLICIT = 1
} ufm_bullet_spring_mode_t;

/** How the Morison added-mass force -rho_f C_M A_d vdot_n (paper eqs. 28, 30) enters the step. */
typedef enum {
    /** In the step's mass matrix, along each unit's normal (as the AMM model folds it into eq. 19):
        no algebraic loop and no lag. */
    UFM_BULLET_ADDED_MASS_IMPLICIT = 0,
    /** As a force from the last step's mean acceleration: stable while added/structural mass < 1
        (0.16 here), but the lag damps each mode by about (m_a/m) omega dt/2; for comparison. */
    UFM_BULLET_ADDED_MASS_LAGGED = 1
} ufm_bullet_added_mass_mode_t;

/** Options of the numerical model (not physics: that is ufm_arm_params_t). */
typedef struct {
    int    n_elements;     /**< springs along link 2, 2..UFM_BULLET_MAX_ELEMENTS [-] (10) */
    double dt;             /**< fixed step of ufm_bullet_step [s] (1e-4) */
    int    spring_mode;    /**< a ufm_bullet_spring_mode_t (implicit) */
    int    added_mass;     /**< a ufm_bullet_added_mass_mode_t (implicit) */
    double task_y_joint1;  /**< ordinate of joint 1 in the carrier-fixed task frame [m] (0.6,
                                SPEC section 3: the paper's circle, eq. 80, is given there) */
    double current[2];     /**< water current, inertial X, Y: current + current_amp
                                sin(current_freq t) [m/s] (0: still water) */
    double current_amp[2]; /**< [m/s] */
    double current_freq;   /**< [rad/s] */
} ufm_bullet_options_t;

/** Initial state. Elastic deflection starts at zero unless set with ufm_bullet_set_elastic. */
typedef struct {
    double theta[2];        /**< joint angles relative to the carrier [rad] */
    double dtheta[2];       /**< joint rates [rad/s] */
    ufm_carrier_t carrier;  /**< carrier pose and rates at t = 0 (accelerations unused) */
} ufm_bullet_init_t;

/** Input of one step. */
typedef struct {
    double tau[2];          /**< joint torques at joints 1 and 2 [N m]; tau2 acts between link 1
                                 and the root element of link 2; ignored for a prescribed joint */
    int    prescribe[2];    /**< 1: joint j follows rate[j] exactly (a brake when rate = 0, or a
                                 test drive); its torque is then an output (ufm_bullet_state_t) */
    double rate[2];         /**< prescribed joint rates at the end of the step [rad/s] */
    ufm_carrier_t carrier;  /**< carrier pose and rates at the END of the step (t + dt) [m, rad,
                                 m/s, rad/s]; the accelerations are not used: the path within the
                                 step is the cubic Hermite through both ends */
    double f_tip[2];        /**< external force at the tip (the end of link 2), inertial frame,
                                 over this step [N]: an impulse spread over it */
} ufm_bullet_input_t;

/** Outputs after a step (or after create). */
typedef struct {
    double t;                   /**< simulated time [s] */
    double theta[2];            /**< theta1, theta2 (paper's convention: theta2 is the angle of
                                     link 2's clamped root tangent relative to link 1) [rad] */
    double dtheta[2];           /**< their rates [rad/s] */
    double tau_joint[2];        /**< torque applied at joints 1, 2 in the last step: the input, or
                                     for a prescribed joint the torque that kept it on its rate,
                                     averaged over the step [N m] */
    double carrier_force[2];    /**< force the arm exerts on the carrier at joint 1, inertial X, Y [N] */
    double carrier_torque;      /**< moment the arm exerts on the carrier about its axis r0,
                                     positive in the sense of alpha (clockwise) [N m] */
    double tip_deflection;      /**< w(l2): tip offset from the root tangent line along its normal
                                     l3hat (eq. 11; the sag under gravity is negative when link 2
                                     points along +X) [m] */
    double q[UFM_N_MODES];      /**< modal coordinates: mass-weighted least-squares projection of the
                                     deflection onto the clamped-free-with-tip-mass mode shapes,
                                     phi_i(l2) = 1 (SPEC section 3) [m] */
    double dq[UFM_N_MODES];     /**< their rates, the same projection of the points' velocities [m/s] */
    double ee_inertial[2];      /**< end effector (tip of link 2) in the inertial frame [m] */
    double ee_task[2];          /**< end effector in the carrier-fixed task frame [m] */
    double energy_kinetic;      /**< kinetic energy of the arm in the inertial frame [J] */
    double energy_gravity;      /**< gravitational potential sum m g y (no buoyancy) [J] */
    double energy_elastic;      /**< spring energy of link 2 [J] */
    double energy_total;        /**< the sum of the three [J] */
} ufm_bullet_state_t;

/** Derived figures of the model, fixed at create. */
typedef struct {
    int    n_elements;                  /**< springs along link 2 [-] */
    double dx;                          /**< element length l2/N [m] */
    double k_spring;                    /**< spring constant EI/dx of every elastic joint [N m/rad] */
    double damper_beta, damper_gamma;   /**< damper c_j = k (beta + gamma x_j/l2) [s, s] */
    double chain_freq[UFM_N_MODES];     /**< first clamped natural frequencies of the discrete
                                             chain (joints 1, 2 held, in air) [Hz] */
    double chain_zeta[UFM_N_MODES];     /**< damping ratios of those modes with the dampers [-] */
    double beam_freq[UFM_N_MODES];      /**< Euler-Bernoulli clamped-free values with the tip
                                             mass, in air (SPEC section 3) [Hz] */
    double beam_bl[UFM_N_MODES];        /**< roots beta_i l2 of the frequency equation [-] */
} ufm_bullet_info_t;

/** The bodies and joints as built, for a reference model of the same chain in another engine
    (plant_sim/bench: MuJoCo). Body 0 is link 1, bodies 1..n_bodies-1 link 2's elements from the
    root (half an element) to the tip (half an element and the tip mass); each turns about +Z at
    its pivot, the far end of its parent; joint 1's pivot is l0 from the carrier's axis along its
    Y. Spring e (0..n_bodies-3) joins bodies e+1 and e+2. */
typedef struct {
    int    n_bodies;                                  /**< n_elements + 2 [-] */
    double mass[UFM_BULLET_MAX_ELEMENTS + 2];         /**< [kg] */
    double length[UFM_BULLET_MAX_ELEMENTS + 2];       /**< pivot to the next pivot [m] */
    double com[UFM_BULLET_MAX_ELEMENTS + 2];          /**< COM from the pivot, along the body [m] */
    double inertia[UFM_BULLET_MAX_ELEMENTS + 2];      /**< about the COM, Z, hubs included [kg m^2] */
    double inertia_axial[UFM_BULLET_MAX_ELEMENTS + 2]; /**< about the body's own axis [kg m^2] */
    double k_spring;                                  /**< every spring [N m/rad] */
    double damper[UFM_BULLET_MAX_ELEMENTS];           /**< per spring [N m s/rad] */
    double l0;                                        /**< carrier axis to joint 1 [m] */
} ufm_bullet_chain_t;

/** Opaque model handle. */
typedef struct ufm_bullet ufm_bullet_t;

/** Text for a status code (static storage, never NULL). */
const char *ufm_bullet_strerror(int status);

/** Fills *opt with the defaults noted in ufm_bullet_options_t. */
void ufm_bullet_default_options(ufm_bullet_options_t *opt);

/** Validates the inputs, builds the multibody and every buffer (the only allocation), computes the
    mode shapes and the damper constants, and sets the initial state. *out is NULL on failure.
    params->zeta sets the dampers (0, 0: none); params->water switches all hydrodynamics. */
int ufm_bullet_create(const ufm_arm_params_t *params, const ufm_bullet_options_t *opt,
                      const ufm_bullet_init_t *init, ufm_bullet_t **out);

/** Frees the handle (NULL is allowed). */
void ufm_bullet_destroy(ufm_bullet_t *h);

/** Advances one fixed step opt->dt. Returns UFM_BULLET_ENONFINITE (and keeps refusing) if the
    state stops being finite. */
int ufm_bullet_step(ufm_bullet_t *h, const ufm_bullet_input_t *in);

/** Copies the current outputs. */
void ufm_bullet_get_state(const ufm_bullet_t *h, ufm_bullet_state_t *st);

/** Copies the model's derived figures. */
void ufm_bullet_get_info(const ufm_bullet_t *h, ufm_bullet_info_t *info);

/** Copies the chain's bodies and joints. */
void ufm_bullet_get_chain(const ufm_bullet_t *h, ufm_bullet_chain_t *chain);

/** Elastic joint angles (relative rotations of successive elements, positive counter-clockwise)
    [rad] and rates [rad/s] of link 2; either pointer may be NULL; n must be >= n_elements. */
int ufm_bullet_get_elastic(const ufm_bullet_t *h, double *angle, double *rate, int n);

/** Sets the elastic joint angles [rad] and rates [rad/s] (n = n_elements; rate may be NULL for
    zero), e.g. to excite a mode. The hydrodynamic acceleration memory is reset. */
int ufm_bullet_set_elastic(ufm_bullet_t *h, const double *angle, const double *rate, int n);

/** Sets link 2 to its static deflection under gravity and buoyancy for the current pose, with
    the elastic rates zeroed (a start without a release transient). The carrier is treated as
    unaccelerated. */
int ufm_bullet_set_static_deflection(ufm_bullet_t *h);

/** Adds @p dm [kg] to the tip mass (a payload caught; dm > 0), moving with the tip: the
    velocities stay, the tip element's mass, centre and inertia change. The modal projection of
    the outputs keeps the mode shapes the plant was built with. */
int ufm_bullet_add_tip_mass(ufm_bullet_t *h, double dm);

/** The joint rates theta1', theta2' [rad/s], without the rest of ufm_bullet_get_state. */
void ufm_bullet_joint_rates(const ufm_bullet_t *h, double dtheta[2]);

/** Curvature w'' [1/m] (positive when link 2 bends counter-clockwise) and surface bending strain
    kappa D/2 [-] of link 2 at arc length x (0..l2) from joint 2; the chain's curvature theta_j/dx at the springs, interpolated linearly
    (and extrapolated towards both ends). Either output may be NULL. */
int ufm_bullet_curvature(const ufm_bullet_t *h, double x, double *kappa, double *strain);

/** The clamped-free mode shape phi_i(x) with the tip mass, i = 0 or 1, phi_i(l2) = 1 [-]. */
double ufm_bullet_mode_shape(const ufm_bullet_t *h, int i, double x);

#ifdef __cplusplus
}
#endif
#endif
