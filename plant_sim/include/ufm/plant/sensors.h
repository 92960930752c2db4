/* Sensor models of the plant (SPEC section 4): joint encoders with the paper's bounded
 * measurement error and a stated resolution, strain gauges at two stations of link 2, carrier
 * navigation. Seeded and reproducible: the same seed gives the same error sequence on every
 * machine (xoshiro256** seeded through splitmix64, no libc rand). Pure C, no allocation. */
#ifndef UFM_PLANT_SENSORS_H
#define UFM_PLANT_SENSORS_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double encoder_noise;     /**< bound b of the encoder error [rad] (paper: 0.006): uniform noise
                                   plus rounding to the resolution never exceeds it */
    double encoder_resolution;/**< quantum of the encoder reading [rad] (0: none) */
    double encoder_bias[2];   /**< constant offset of each reading ([truth] encoder_bias*) [rad] */
    double strain_x[2];       /**< gauge stations along link 2 from joint 2 [m] */
    double strain_noise;      /**< bound of the gauge error, noise plus rounding [m/m] */
    double strain_resolution; /**< quantum of the gauge reading [m/m] (0: none) */
    double nav_pos_noise;     /**< bound of the navigation position error [m] */
    double nav_angle_noise;   /**< bound of the navigation heading error [rad] */
    uint64_t seed;            /**< seed of the error sequences */
} ufm_sensor_params_t;

typedef struct {
    uint64_t s[4]; /**< xoshiro256** state */
} ufm_sensor_state_t;

/** Seed the error generator. */
void ufm_sensors_init(const ufm_sensor_params_t *p, ufm_sensor_state_t *st);

/** A uniform number in [-1, 1) from the generator (exposed for tests). */
double ufm_sensors_uniform(ufm_sensor_state_t *st);

/** Encoder readings of the true joint angles @p theta [rad]: bias and error, then quantisation. */
void ufm_sensors_encoders(const ufm_sensor_params_t *p, ufm_sensor_state_t *st,
                          const double theta[2], double out[2]);

/** Gauge readings of the true strains @p strain [m/m] at the two stations. */
void ufm_sensors_strain(const ufm_sensor_params_t *p, ufm_sensor_state_t *st,
                        const double strain[2], double out[2]);

/** Navigation readings of the true carrier pose (x0, y0, alpha). */
void ufm_sensors_nav(const ufm_sensor_params_t *p, ufm_sensor_state_t *st, const double pose[3],
                     double out[3]);

#ifdef __cplusplus
}
#endif
#endif
