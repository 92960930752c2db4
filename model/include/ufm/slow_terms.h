/* The terms of the model (eq. 19) that the controller's laws consume, evaluated at q = 0, qdot = 0
 * (the slow subsystem at eps = 0, eqs. 32-35). The model library fills this struct from the same
 * derivation as the plant's AMM model; the control library only reads it, so the laws stay pure. */
#ifndef UFM_SLOW_TERMS_H
#define UFM_SLOW_TERMS_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    /* Blocks of the 4x4 mass matrix of eq. (19) at q = 0, with the added mass of the water folded
     * in when the model is submerged (so F_theta, F_q below hold no acceleration term). */
    double M_thth[2][2];
    double M_thq[2][2];
    double M_qq[2][2];
    /* Blocks of the inverse of that 4x4 matrix (eq. 33). */
    double N_thth[2][2], N_thq[2][2], N_qth[2][2], N_qq[2][2];
    /* Coriolis, centrifugal, gravity and carrier-motion terms at q = 0, qdot = 0 with the joint
     * rates given (C_r: joint rows, C_f: modal rows) [N m] and [N m]. */
    double C_r[2], C_f[2];
    /* Nominal hydrodynamic generalized forces (drag, buoyancy, velocity part of added mass) [N m]. */
    double F_theta[2], F_q[2];
    double K_q[2];   /* modal stiffness of link 2, diagonal (A11, A12) [N/m] */
    double eps;      /* singular perturbation parameter, eps^2 = 1 / min(K_q) */
} ufm_slow_terms_t;

#ifdef __cplusplus
}
#endif
#endif
