/* HOSM extended state observer (eqs. 46, 52): Levant's non-recursive second-order differentiator
 * with a known input, discretised as Livne-Levant (SPEC section 5). For one channel
 *   xdot0 = x1, xdot1 = x2 + u, xdot2 = d'(t) with |d'| <= L (x2 is the unknown disturbance),
 * and e = z0 - f computed once from the old state (f the measurement):
 *   z0+ = z0 + tau (-phi1 sig^(2/3)(e) + z1) + tau^2/2 (z2 + u)
 *   z1+ = z1 + tau (-phi2 sig^(1/3)(e) + z2 + u)
 *   z2+ = z2 - tau phi3 sgn(e)
 * phi1 = 2 L^(1/3), phi2 = 2.12 L^(2/3), phi3 = 1.1 L. The tau^2/2 term is the Taylor term that
 * makes the velocity error O(L tau^2) instead of O(tau). The same code serves the slow observer
 * (time t, tau = dt) and the fast one (time t_eps = t/eps, tau = dt/eps).
 */
#ifndef UFM_CTL_HOSM_H
#define UFM_CTL_HOSM_H

#ifdef __cplusplus
extern "C" {
#endif

/** Gains of one channel (units follow the signal: L in [signal]/[time]^3). */
typedef struct {
    double phi1, phi2, phi3;
} ufm_hosm_gains_t;

/** State of one channel: estimates of the signal, its rate and the disturbance. */
typedef struct {
    double z0; /**< signal estimate, e.g. x1_hat [rad] */
    double z1; /**< rate estimate, e.g. x2_hat [rad/s] */
    double z2; /**< disturbance estimate, e.g. x3_hat [rad/s^2] */
} ufm_hosm_t;

/** Bounds every state is clamped to after a step (SPEC: every integrator state clamped). */
typedef struct {
    double z1_max; /**< |z1| bound */
    double z2_max; /**< |z2| bound */
} ufm_hosm_limits_t;

/** Levant's gains for a disturbance-rate bound L > 0. */
void ufm_hosm_gains(double L, ufm_hosm_gains_t *g);

/**
 * One Livne-Levant step of length tau (> 0) with measurement f and known input u (the model's
 * acceleration). z0 is clamped to f +- 2 pi: an observer that far from the measurement is broken
 * anyway, and the clamp keeps it finite.
 */
void ufm_hosm_step(const ufm_hosm_gains_t *g, const ufm_hosm_limits_t *lim, ufm_hosm_t *x,
                   double tau, double f, double u);

/**
 * One step of length tau without a measurement (the sample was lost or is late): the model
 * alone, z0+ = z0 + tau z1 + tau^2/2 (z2 + u), z1+ = z1 + tau (z2 + u), z2 held - the
 * correction terms are what a missing sample cannot give. z1 and z2 are clamped as in a step.
 */
void ufm_hosm_predict(const ufm_hosm_limits_t *lim, ufm_hosm_t *x, double tau, double u);

#ifdef __cplusplus
}
#endif
#endif
