/* The non-singular fixed-time sliding function of the ANFSMC, eqs. (38)-(41), SPEC section 5.
 *
 *   f(x) = K_a sig^Gamma1(x) + K_b sigma^|x| x    for |x| <  sigma      (eq. 38)
 *        = sig^Gamma2(x)                          for |x| >= sigma
 *   h(x) = df/dx                                                        (eq. 40)
 * with Gamma2 = 1 - sigma, Gamma1 = Gamma2 + 1, 0 < sigma < 1/e and K_a, K_b from eq. (39) as
 * corrected in SPEC: the two conditions f and h continuous at |x| = sigma fix them, and h(0) = K_b
 * > 0, so the surface's derivative never divides by |e|.
 */
#ifndef UFM_CTL_SURFACE_H
#define UFM_CTL_SURFACE_H

#ifdef __cplusplus
extern "C" {
#endif

/** Constants of f and h derived from sigma (dimensionless; x is in rad). */
typedef struct {
    double sigma;    /**< switching half-width (0, 1/e) [rad] */
    double ln_sigma; /**< log(sigma) */
    double Gamma1;   /**< 2 - sigma */
    double Gamma2;   /**< 1 - sigma */
    double K_a;      /**< eq. (39) */
    double K_b;      /**< eq. (39) */
} ufm_fts_consts_t;

/** Derive Gamma1, Gamma2, K_a, K_b from sigma (eq. 39). Valid for 0 < sigma < 1/e. */
void ufm_fts_consts(double sigma, ufm_fts_consts_t *c);

/** f(x) of eq. (38). x [rad]. */
double ufm_fts_f(const ufm_fts_consts_t *c, double x);

/** h(x) = f'(x) of eq. (40), finite everywhere (h(0) = K_b). */
double ufm_fts_h(const ufm_fts_consts_t *c, double x);

/**
 * All the per-joint terms of eqs. (41)-(42) from one logarithm of |e|:
 * f(e), h(e), sig^Gamma3(e) and |e|^(Gamma3 - 1). Both branches of f and h are evaluated and one
 * is selected, so the cost does not depend on e.
 */
void ufm_fts_terms(const ufm_fts_consts_t *c, double Gamma3, double e, double *f, double *h,
                   double *sig_g3, double *abs_g3m1);

#ifdef __cplusplus
}
#endif
#endif
