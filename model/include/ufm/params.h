/* Physical parameters and carrier motion of the moving-base underwater flexible manipulator.
 *
 * Frames (SPEC section 3, paper eqs. 9-15). Planar motion in the inertial XY plane, gravity along
 * -Y. The carrier's pose is (x0, y0, alpha): r0 = (x0, y0) is the carrier's rotation axis and
 * alpha its rotation, positive clockwise (the paper's convention: the carrier-fixed axis Y0 is
 * [sin a, cos a], X0 is [cos a, -sin a]). Joint 1 sits at r0 + l0 * Y0 (eq. 12, beta = 0).
 * Joint angles are relative to the carrier: link 1 points along
 *   l1hat = [cos(th1 - a), sin(th1 - a)]                       (eq. 9)
 * and link 2 along l2hat = [cos(th1 + th2 - a), sin(th1 + th2 - a)], with normal
 *   l3hat = [-sin(th1 + th2 - a), cos(th1 + th2 - a)]         (eqs. 10, 11).
 * A point at x along link 2 is at joint2 + x l2hat + w(x, t) l3hat, w = sum_i phi_i(x) q_i
 * (eqs. 15, 18), phi_i clamped-free with the tip mass, normalised phi_i(l2) = 1.
 *
 * The paper's circle (eq. 80) is given in the carrier-fixed frame whose origin is "task_origin"
 * below joint 1 along Y0: joint 1 sits at (0, task_y_joint1) = (0, 0.6) there.
 * All values are SI. Every field is set from the configuration file; no defaults live in code.
 */
#ifndef UFM_PARAMS_H
#define UFM_PARAMS_H

#ifdef __cplusplus
extern "C" {
#endif

/** Number of assumed modes of link 2 in the AMM model (the paper's choice). */
#define UFM_N_MODES 2
/** Maximum number of hydrodynamic units per link (the paper uses 10). */
#define UFM_MAX_UNITS 32

/** The arm and the water it moves in. */
typedef struct {
    double l0;          /**< carrier axis to joint 1 [m] */
    double l1, l2;      /**< link lengths [m] */
    double rho1, rho2;  /**< linear densities of link 1 and link 2 [kg/m] */
    double EI;          /**< bending stiffness of link 2 [N m^2] */
    double m_tip;       /**< end load, a point mass at the tip of link 2 [kg] */
    double g;           /**< gravitational acceleration, acting along -Y [m/s^2] */
    double zeta[UFM_N_MODES]; /**< modal structural damping ratios of link 2 [-] */
    double J_hub[2];    /**< rotational inertia rigidly attached to the driven link at joints 1, 2
                             (motor rotor and hub) [kg m^2] */

    int    water;       /**< 0: in air (no drag, added mass or buoyancy); 1: submerged */
    double rho_f;       /**< water density [kg/m^3] */
    double C_D, C_M;    /**< Morison drag and inertia (added-mass) coefficients [-] */
    double D;           /**< link diameter, both links [m] */
    double A_d;         /**< added-mass area per unit length [m^2] (pi D^2 / 4) */
    int    n_units;     /**< hydrodynamic units per link, loads at unit midpoints */
} ufm_arm_params_t;

/** Prescribed carrier motion at one instant: pose and its first two derivatives. */
typedef struct {
    double x0, y0, alpha;        /**< [m, m, rad] */
    double dx0, dy0, dalpha;     /**< [m/s, m/s, rad/s] */
    double ddx0, ddy0, ddalpha;  /**< [m/s^2, m/s^2, rad/s^2] */
} ufm_carrier_t;

#ifdef __cplusplus
}
#endif
#endif
