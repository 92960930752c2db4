#include "ufm/plant/sensors.h"

#include <math.h>

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

static uint64_t next(ufm_sensor_state_t *st)
{
    uint64_t *s = st->s;
    uint64_t result = rotl(s[1] * 5, 7) * 9;
    uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

void ufm_sensors_init(const ufm_sensor_params_t *p, ufm_sensor_state_t *st)
{
    uint64_t x = p->seed;
    for (int i = 0; i < 4; ++i)
        st->s[i] = splitmix64(&x);
}

double ufm_sensors_uniform(ufm_sensor_state_t *st)
{
    return (double)(next(st) >> 11) * 0x1.0p-52 - 1.0;
}

/* Round to the nearest multiple of q (q = 0: unchanged). */
static double quantise(double v, double q)
{
    return q > 0.0 ? q * nearbyint(v / q) : v;
}

/* The bound b is the paper's "maximum measurement error": the uniform part is narrowed by half a
 * quantum so that error plus rounding never exceeds it. */
static double reading(ufm_sensor_state_t *st, double v, double b, double q)
{
    double a = b - 0.5 * q;
    return quantise(v + (a > 0.0 ? a : 0.0) * ufm_sensors_uniform(st), q);
}

void ufm_sensors_encoders(const ufm_sensor_params_t *p, ufm_sensor_state_t *st,
                          const double theta[2], double out[2])
{
    for (int j = 0; j < 2; ++j)
        out[j] = reading(st, theta[j] + p->encoder_bias[j], p->encoder_noise, p->encoder_resolution);
}

void ufm_sensors_strain(const ufm_sensor_params_t *p, ufm_sensor_state_t *st,
                        const double strain[2], double out[2])
{
    for (int j = 0; j < 2; ++j)
        out[j] = reading(st, strain[j], p->strain_noise, p->strain_resolution);
}

void ufm_sensors_nav(const ufm_sensor_params_t *p, ufm_sensor_state_t *st, const double pose[3],
                     double out[3])
{
    out[0] = pose[0] + p->nav_pos_noise * ufm_sensors_uniform(st);
    out[1] = pose[1] + p->nav_pos_noise * ufm_sensors_uniform(st);
    out[2] = pose[2] + p->nav_angle_noise * ufm_sensors_uniform(st);
}
