/* Prescribed carrier motion as a function of time (the step needs it inside the step). */
#ifndef UFM_CARRIER_H
#define UFM_CARRIER_H

#include "ufm/params.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Carrier motion at time t [s]: fills *out, returns 0 on success, non-zero on failure. */
typedef int (*ufm_carrier_fn)(const void *ctx, double t, ufm_carrier_t *out);

/** A carrier-motion source: the callback and its (caller-owned) context. */
typedef struct {
    ufm_carrier_fn fn;
    const void *ctx;
} ufm_carrier_src_t;

/** Quadratic carrier motion pose(t) = p0 + v0 t + a0 t^2 / 2 per coordinate (x0, y0, alpha).
 *  The paper's scenario is X = -0.1 t, Y = 0.01 t, alpha = 0.02 t (a0 = 0). */
typedef struct {
    double p0[3];   /**< pose at t = 0 [m, m, rad] */
    double v0[3];   /**< rates [m/s, m/s, rad/s] */
    double a0[3];   /**< accelerations [m/s^2, m/s^2, rad/s^2] */
} ufm_carrier_quad_t;

/** The carrier state from pose p, rates v and accelerations a, each (x0, y0, alpha). */
static inline void ufm_carrier_set(ufm_carrier_t *out, const double p[3], const double v[3], const double a[3])
{
    out->x0 = p[0];
    out->y0 = p[1];
    out->alpha = p[2];
    out->dx0 = v[0];
    out->dy0 = v[1];
    out->dalpha = v[2];
    out->ddx0 = a[0];
    out->ddy0 = a[1];
    out->ddalpha = a[2];
}

/** ufm_carrier_fn for ctx = const ufm_carrier_quad_t *. Returns 0, or 1 for a NULL argument. */
int ufm_carrier_quad_eval(const void *ctx, double t, ufm_carrier_t *out);

/** Carrier pose as pose0 + rate t (nominal) plus amp sin(freq t) per axis (disturbance). */
typedef struct {
    double pose0[3];     /**< x0 [m], y0 [m], alpha0 [rad] */
    double rate[3];      /**< [m/s, m/s, rad/s] */
    double dist_amp[3];  /**< [m, m, rad] */
    double dist_freq[3]; /**< [rad/s] */
} ufm_carrier_motion_t;

/** The carrier's motion at time @p t as the controller knows it (no disturbance). */
void ufm_carrier_nominal(const ufm_carrier_motion_t *m, double t, ufm_carrier_t *out);

/** The carrier's actual motion at time @p t: nominal plus the disturbance, with exact derivatives. */
void ufm_carrier_actual(const ufm_carrier_motion_t *m, double t, ufm_carrier_t *out);

#ifdef __cplusplus
}
#endif
#endif
