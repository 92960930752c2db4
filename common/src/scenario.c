#include "ufm/scenario.h"

#include "ufm/carrier.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

void ufm_scenario_keys(ufm_scenario_t *s, ufm_cfg_key_t keys[UFM_SCENARIO_N_KEYS])
{
    ufm_carrier_motion_t *c = &s->carrier;
    const ufm_cfg_key_t k[] = {
        {"scenario", "duration", UFM_CFG_DOUBLE, &s->duration, 1e-3, 1e6},
        {"scenario", "window_start", UFM_CFG_DOUBLE, &s->window_start, 0.0, 1e6},
        {"scenario", "task_y_joint1", UFM_CFG_DOUBLE, &s->task_y_joint1, -100.0, 100.0},
        {"scenario", "circle_x", UFM_CFG_DOUBLE, &s->circle_x, -100.0, 100.0},
        {"scenario", "circle_y", UFM_CFG_DOUBLE, &s->circle_y, -100.0, 100.0},
        {"scenario", "circle_r", UFM_CFG_DOUBLE, &s->circle_r, 0.0, 100.0},
        {"scenario", "circle_rate", UFM_CFG_DOUBLE, &s->circle_rate, -100.0, 100.0},
        {"scenario", "circle_phase", UFM_CFG_DOUBLE, &s->circle_phase, -10.0, 10.0},
        {"scenario", "theta0_offset1", UFM_CFG_DOUBLE, &s->theta0_offset[0], -3.2, 3.2},
        {"scenario", "theta0_offset2", UFM_CFG_DOUBLE, &s->theta0_offset[1], -3.2, 3.2},
        {"carrier", "x0", UFM_CFG_DOUBLE, &c->pose0[0], -1e6, 1e6},
        {"carrier", "y0", UFM_CFG_DOUBLE, &c->pose0[1], -1e6, 1e6},
        {"carrier", "alpha0", UFM_CFG_DOUBLE, &c->pose0[2], -10.0, 10.0},
        {"carrier", "vx", UFM_CFG_DOUBLE, &c->rate[0], -100.0, 100.0},
        {"carrier", "vy", UFM_CFG_DOUBLE, &c->rate[1], -100.0, 100.0},
        {"carrier", "valpha", UFM_CFG_DOUBLE, &c->rate[2], -10.0, 10.0},
        {"disturbance", "x_amp", UFM_CFG_DOUBLE, &c->dist_amp[0], 0.0, 100.0},
        {"disturbance", "x_freq", UFM_CFG_DOUBLE, &c->dist_freq[0], 0.0, 1e3},
        {"disturbance", "y_amp", UFM_CFG_DOUBLE, &c->dist_amp[1], 0.0, 100.0},
        {"disturbance", "y_freq", UFM_CFG_DOUBLE, &c->dist_freq[1], 0.0, 1e3},
        {"disturbance", "alpha_amp", UFM_CFG_DOUBLE, &c->dist_amp[2], 0.0, 3.2},
        {"disturbance", "alpha_freq", UFM_CFG_DOUBLE, &c->dist_freq[2], 0.0, 1e3},
        {"disturbance", "impulse_t", UFM_CFG_DOUBLE, &s->impulse.t, -1.0, 1e6},
        {"disturbance", "impulse_Ns", UFM_CFG_DOUBLE, &s->impulse.J, 0.0, 1e4},
        {"disturbance", "impulse_angle", UFM_CFG_DOUBLE, &s->impulse.angle, -10.0, 10.0},
        {"disturbance", "impulse_width", UFM_CFG_DOUBLE, &s->impulse.width, 1e-6, 1.0},
    };
    _Static_assert(sizeof k / sizeof *k == UFM_SCENARIO_N_KEYS, "UFM_SCENARIO_N_KEYS");
    memcpy(keys, k, sizeof k);
}

ufm_cfg_status_t ufm_scenario_load(const char *path, ufm_scenario_t *s, char *err, size_t err_len)
{
    ufm_cfg_key_t keys[UFM_SCENARIO_N_KEYS];
    memset(s, 0, sizeof *s);
    ufm_scenario_keys(s, keys);
    ufm_cfg_status_t st = ufm_cfg_load(path, keys, UFM_SCENARIO_N_KEYS, err, err_len);
    if (st == UFM_CFG_OK && s->window_start >= s->duration) {
        if (err && err_len)
            snprintf(err, err_len, "%s: [scenario] window_start = %g must be below duration = %g",
                     path, s->window_start, s->duration);
        return UFM_CFG_E_RANGE;
    }
    return st;
}
