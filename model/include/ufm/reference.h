/* The desired trajectory (eq. 80) as a smooth joint-space reference, SPEC section 3.
 *
 * Task frame: carrier-fixed, origin below joint 1 along the carrier's Y0 axis, joint 1 at
 * J = (0, y_joint1). In this frame link 1 points along (cos th1, sin th1) and link 2 along
 * (cos(th1 + th2), sin(th1 + th2)) (model/include/ufm/params.h, eq. 9 with alpha removed).
 * The circle: p(t) = c + R (cos psi, sin psi), psi = phase + rate t (eq. 80: c = (-1.775, 0.6),
 * R = 0.2, rate = 2, phase = pi).
 *
 * Closed form (derived in reference.c). With d = c - J, D = |d|, beta = arg d, chi = (psi - beta)/2,
 *   sin^2(th2/2) = a^2 + b^2 sin^2 chi,  a^2 = ((l1 + l2)^2 - (D + R)^2) / (4 l1 l2),
 *                                        b^2 = R D / (l1 l2).
 * If the circle touches the workspace boundary (D + R = l1 + l2, the paper's case: a = 0) the
 * analytic branch is th2 = 2 elbow asin(b sin chi), which crosses 0 smoothly at the stretched
 * points; for SPEC's numbers b^2 = 0.355 / 0.975 = 71/195 and chi = t, i.e. SPEC's
 * th2d = 2 asin(sqrt(71/195) sin t). If the circle lies strictly inside (a > 0) the elbow never
 * straightens and th2 = 2 elbow asin(sqrt(a^2 + b^2 sin^2 chi)) keeps one branch.
 * th1 = beta + atan2(R sin(psi - beta), D + R cos(psi - beta)) - atan2(l2 sin th2, l1 + l2 cos th2):
 * both atan2 arguments stay in the right half plane (D > R; |th2| < pi), so th1 never wraps
 * (beta is taken in (-pi, pi], giving th1(0) = pi for the paper's circle). Rates and accelerations
 * are analytic.
 */
#ifndef UFM_REFERENCE_H
#define UFM_REFERENCE_H

#ifdef __cplusplus
extern "C" {
#endif

/** The circle and the arm it is drawn with; all in the task frame, SI. */
typedef struct {
    double y_joint1; /**< joint 1 at (0, y_joint1) [m] */
    double cx, cy;   /**< circle centre [m] */
    double radius;   /**< circle radius R [m] */
    double rate;     /**< angular rate of the circle [rad/s] */
    double phase;    /**< angle on the circle at t = 0 [rad] */
    double l1, l2;   /**< link lengths used by the inverse kinematics [m] */
    double elbow;    /**< elbow branch, +1 or -1 (sign of th2 just after a stretched point) */
} ufm_ref_params_t;

/** Joint-space reference at one instant. */
typedef struct {
    double theta[2];   /**< th1d, th2d [rad] */
    double dtheta[2];  /**< [rad/s] */
    double ddtheta[2]; /**< [rad/s^2] */
} ufm_ref_t;

/** Validation outcome of the reference geometry (see ufm_ref_check). */
typedef enum {
    UFM_REF_OK = 0,
    UFM_REF_BAD_VALUE,   /**< non-finite or non-positive length / radius, elbow not +-1 */
    UFM_REF_UNREACHABLE, /**< D + R > l1 + l2: part of the circle lies outside the workspace */
    UFM_REF_INNER,       /**< |D - R| <= |l1 - l2|: the circle enters the inner dead zone */
    UFM_REF_ENCLOSES,    /**< D <= R: the circle winds around joint 1 (th1 unbounded) */
    UFM_REF_NEAR_TOUCH   /**< 0 < l1 + l2 - (D + R) < UFM_REF_NEAR_GAP: the elbow almost
                                  straightens on one branch, with huge accelerations */
} ufm_ref_status_t;

/** Gap l1 + l2 - (D + R) under which the circle counts as touching the boundary [m]. */
#define UFM_REF_TOUCH_TOL 1e-12
/** Smallest accepted gap of a circle strictly inside the workspace [m]. */
#define UFM_REF_NEAR_GAP 1e-4

/** Check that the circle is drawable by the closed form. Returns UFM_REF_OK or the reason. */
ufm_ref_status_t ufm_ref_check(const ufm_ref_params_t *p);

/** Reference at time t [s] with analytic derivatives. p must have passed ufm_ref_check. */
void ufm_reference(const ufm_ref_params_t *p, double t, ufm_ref_t *ref);

/** The arm's start: the reference's joint angles at t = 0 plus @p offset [rad] (the scenario's
 *  initial offsets). p must have passed ufm_ref_check. */
void ufm_ref_start(const ufm_ref_params_t *p, const double offset[2], double theta0[2]);

/**
 * Forward kinematics of the rigid arm in the task frame: tip position xy [m] for joint angles
 * theta [rad], joint 1 at (0, y_joint1), links l1, l2 [m].
 */
void ufm_fk(double y_joint1, double l1, double l2, const double theta[2], double xy[2]);

#ifdef __cplusplus
}
#endif
#endif
