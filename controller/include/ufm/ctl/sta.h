/* Adaptive super-twisting reaching law, eqs. (43)-(45) (Shtessel, Taleb, Plestan 2012), per joint:
 *   u = -K1 sig^(1/2)(s) + w,   wdot = -(K2/2) sgn(s)                           (eq. 43)
 *   K1dot = k1 sqrt(gamma1/2) sgn(|s| - alpha_a) if K1 > K_m, else beta_a      (eq. 44)
 *   K2 = 2 kappa K1 + mu + 4 kappa^2 (the form that cancels the cross term of the proof's
 *        Q, eq. 65), or the paper's K2 = 2 kappa K1 (eq. 45) as an option.
 * K1 is clamped to [K_m, K_max] and w to [-w_max, w_max]. Anti-windup: the caller tells the
 * update which increments would drive a saturated actuator deeper into saturation, and those are
 * not integrated (conditional integration).
 */
#ifndef UFM_CTL_STA_H
#define UFM_CTL_STA_H

#ifdef __cplusplus
extern "C" {
#endif

/** Which K2 rule. */
typedef enum {
    UFM_CTL_K2_PROOF = 0, /**< K2 = 2 kappa K1 + mu + 4 kappa^2 (default, proof-consistent) */
    UFM_CTL_K2_PAPER = 1  /**< K2 = 2 kappa K1, eq. (45) */
} ufm_ctl_k2_form_t;

/** Gains of the adaptive STA (u in [rad/s^2], s in [rad/s]). */
typedef struct {
    double k1;      /**< adaptation rate factor of eq. (44) [-] */
    double gamma1;  /**< eq. (44): K1dot = k1 sqrt(gamma1 / 2) [units of K1 per s] */
    double alpha_a; /**< |s| level above which K1 grows [rad/s]; above the noise level of |s| */
    double beta_a;  /**< growth rate of K1 when K1 <= K_m [units of K1 per s] */
    double K_m;     /**< lower bound of K1 [sqrt(rad/s)/s] */
    double K_max;   /**< upper bound of K1 (clamp) */
    double K1_0;    /**< initial K1 */
    double kappa;   /**< eqs. (45), (59) */
    double mu;      /**< eq. (59) */
    double delta;   /**< bound of eta in Assumption 3, used by condition (67) in validation */
    double w_max;   /**< clamp of the integral term |w| [rad/s^2] */
    int K2_form;    /**< ufm_ctl_k2_form_t */
} ufm_ctl_sta_params_t;

/** State of one channel. */
typedef struct {
    double K1; /**< adaptive gain */
    double w;  /**< super-twisting integral, the paper's varpi [rad/s^2] */
} ufm_sta_t;

/** K2 for a given K1 under the configured rule. */
double ufm_sta_K2(const ufm_ctl_sta_params_t *p, double K1);

/** Control term u of eq. (43) for the current state [rad/s^2]. */
double ufm_sta_u(const ufm_sta_t *x, double s);

/**
 * Advance w and K1 by dt [s] at surface value s. freeze_w: +1 blocks positive increments of w,
 * -1 negative ones, 0 none; freeze_K1_up: nonzero blocks growth of K1 (the adaptation's premise,
 * more gain -> smaller |s|, fails while the actuator is saturated).
 */
void ufm_sta_update(const ufm_ctl_sta_params_t *p, ufm_sta_t *x, double s, double dt,
                    int freeze_w, int freeze_K1_up);

#ifdef __cplusplus
}
#endif
#endif
