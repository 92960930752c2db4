#include "ufm/carrier.h"

#include <math.h>
#include <stddef.h>

int ufm_carrier_quad_eval(const void *ctx, double t, ufm_carrier_t *out)
{
    const ufm_carrier_quad_t *q = (const ufm_carrier_quad_t *)ctx;
    if (!q || !out) return 1;
    double pose[3], rate[3];
    for (int i = 0; i < 3; ++i) {
        pose[i] = q->p0[i] + t * (q->v0[i] + 0.5 * t * q->a0[i]);
        rate[i] = q->v0[i] + t * q->a0[i];
    }
    ufm_carrier_set(out, pose, rate, q->a0);
    return 0;
}

void ufm_carrier_nominal(const ufm_carrier_motion_t *m, double t, ufm_carrier_t *out)
{
    double p[3], v[3], a[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < 3; ++i) {
        p[i] = m->pose0[i] + m->rate[i] * t;
        v[i] = m->rate[i];
    }
    ufm_carrier_set(out, p, v, a);
}

void ufm_carrier_actual(const ufm_carrier_motion_t *m, double t, ufm_carrier_t *out)
{
    double p[3], v[3], a[3];
    for (int i = 0; i < 3; ++i) {
        const double A = m->dist_amp[i], w = m->dist_freq[i];
        p[i] = m->pose0[i] + m->rate[i] * t + A * sin(w * t);
        v[i] = m->rate[i] + A * w * cos(w * t);
        a[i] = -A * w * w * sin(w * t);
    }
    ufm_carrier_set(out, p, v, a);
}
