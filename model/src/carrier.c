#include "ufm/carrier.h"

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
