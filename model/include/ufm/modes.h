/* Assumed modes of link 2: clamped-free Euler-Bernoulli beam with a point mass at the tip
 * (SPEC section 3), normalised phi_i(l2) = 1, and their modal integrals (paper eq. 18, A8-A12). */
#ifndef UFM_MODES_H
#define UFM_MODES_H

#include "ufm/model_status.h"
#include "ufm/params.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Mode shapes and modal constants of link 2; filled once by ufm_modes_init. */
typedef struct {
    double L;                            /**< link length l2 [m] */
    double mu;                           /**< tip-mass ratio m / (rho2 L) [-] */
    double betaL[UFM_N_MODES];           /**< roots of the frequency equation, beta_i L [-] */
    double beta[UFM_N_MODES];            /**< wave numbers beta_i [1/m] */
    double sigma[UFM_N_MODES];           /**< (cosh bL + cos bL) / (sinh bL + sin bL) [-] */
    double scale[UFM_N_MODES];           /**< 1 / raw phi_i(L), so that phi_i(L) = 1 [-] */
    double omega_air[UFM_N_MODES];       /**< clamped in-air natural frequencies
                                              (beta_i L)^2 sqrt(EI / (rho2 L^4)) [rad/s] */
    double Iphi[UFM_N_MODES];            /**< int_0^L phi_i dx [m] */
    double Ixphi[UFM_N_MODES];           /**< int_0^L x phi_i dx [m^2] */
    double Ipp[UFM_N_MODES][UFM_N_MODES];  /**< int_0^L phi_i phi_j dx [m] */
    double Idd[UFM_N_MODES][UFM_N_MODES];  /**< int_0^L phi_i'' phi_j'' dx [1/m^3] */
    double phiL[UFM_N_MODES];            /**< phi_i(L) (1 up to rounding) [-] */
    double Mq[UFM_N_MODES][UFM_N_MODES];   /**< rho2 Ipp + m phiL phiL^T, in-air modal mass
                                              (A8-A10) [kg] */
    double K[UFM_N_MODES][UFM_N_MODES];    /**< EI Idd, modal stiffness (A11, A12) [N/m] */
} ufm_modes_t;

/** The frequency equation divided by cosh z (bounded for large z):
 *  G(z) = sech z + cos z + mu z (cos z tanh z - sin z), z = beta L, mu = m / (rho2 L).
 *  Returns G; writes dG/dz to *dG when dG is not NULL. */
double ufm_modes_freq_eq(double z, double mu, double *dG);

/** Finds the first UFM_N_MODES roots (bounded bracketing scan, then safeguarded Newton) and the
 *  modal integrals (fixed-order composite Gauss-Legendre). p: l2, rho2, EI, m_tip are used.
 *  Returns UFM_MODEL_EINVAL for non-positive or non-finite values, UFM_MODEL_ENOROOT if a root
 *  is not bracketed. */
ufm_model_status_t ufm_modes_init(const ufm_arm_params_t *p, ufm_modes_t *modes);

/** phi_i(x), phi_i'(x), phi_i''(x) of mode i (0-based) at x in [0, L] [m]:
 *  out[0] [-], out[1] [1/m], out[2] [1/m^2]. */
void ufm_mode_shape(const ufm_modes_t *modes, int i, double x, double out[3]);

#ifdef __cplusplus
}
#endif
#endif
