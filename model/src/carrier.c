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
    out->x0 = pose[0];
    out->y0 = pose[1];
    out->alpha = pose[2];
    out->dx0 = rate[0];
    out->dy0 = rate[1];
    out->dalpha = rate[2];
    out->ddx0 = q->a0[0];
    out->ddy0 = q->a0[1];
    out->ddalpha = q->a0[2];
    return 0;
}
