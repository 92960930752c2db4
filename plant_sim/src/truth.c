#include "ufm/plant/truth.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ufm/arm_config.h"

/* [water] enabled and n_units are a model switch and a discretisation, not properties the real
 * water could have otherwise: [truth] does not take them. */
static int is_departure_key(const char *key)
{
    return strcmp(key, "enabled") != 0 && strcmp(key, "n_units") != 0;
}

/* Appends "key value" or "key value (nominal v0)" to the departure list. */
static void note(ufm_truth_t *t, const char *key, double v, const double *nominal)
{
    size_t len = strlen(t->departures);
    if (len + 1 >= sizeof t->departures)
        return;
    char *at = t->departures + len;
    size_t room = sizeof t->departures - len;
    const char *sep = t->n_departures ? ", " : "";
    if (nominal)
        snprintf(at, room, "%s%s %g (nominal %g)", sep, key, v, *nominal);
    else
        snprintf(at, room, "%s%s %g", sep, key, v);
    ++t->n_departures;
}

ufm_cfg_status_t ufm_truth_load(const char *path, const ufm_arm_params_t *nominal,
                                ufm_arm_params_t *arm, ufm_truth_t *t, char *err, size_t err_len)
{
    memset(t, 0, sizeof *t);
    *arm = *nominal;
    ufm_cfg_key_t arm_keys[UFM_ARM_N_KEYS];
    ufm_arm_param_keys(arm, "truth", "truth", arm_keys);
    /* The ranges: what the models take, and friction an explicit step holds (UFM_TRUTH_STICTION_RATE). */
    const ufm_cfg_key_t own[] = {
        {"truth", "current_x", UFM_CFG_DOUBLE, &t->current[0], -10.0, 10.0},
        {"truth", "current_y", UFM_CFG_DOUBLE, &t->current[1], -10.0, 10.0},
        {"truth", "current_amp_x", UFM_CFG_DOUBLE, &t->current_amp[0], -10.0, 10.0},
        {"truth", "current_amp_y", UFM_CFG_DOUBLE, &t->current_amp[1], -10.0, 10.0},
        {"truth", "current_freq", UFM_CFG_DOUBLE, &t->current_freq, 0.0, 100.0},
        {"truth", "friction_coulomb1", UFM_CFG_DOUBLE, &t->friction_coulomb[0], 0.0, 200.0},
        {"truth", "friction_coulomb2", UFM_CFG_DOUBLE, &t->friction_coulomb[1], 0.0, 200.0},
        {"truth", "friction_viscous1", UFM_CFG_DOUBLE, &t->friction_viscous[0], 0.0, 200.0},
        {"truth", "friction_viscous2", UFM_CFG_DOUBLE, &t->friction_viscous[1], 0.0, 200.0},
        {"truth", "torque_error1", UFM_CFG_DOUBLE, &t->torque_error[0], -0.9, 1.0},
        {"truth", "torque_error2", UFM_CFG_DOUBLE, &t->torque_error[1], -0.9, 1.0},
        {"truth", "encoder_bias1", UFM_CFG_DOUBLE, &t->encoder_bias[0], -0.5, 0.5},
        {"truth", "encoder_bias2", UFM_CFG_DOUBLE, &t->encoder_bias[1], -0.5, 0.5},
        {"truth", "capture_mass", UFM_CFG_DOUBLE, &t->capture_mass, 0.0, 1e3},
    };
    enum { N_OWN = sizeof own / sizeof *own };
    ufm_cfg_key_t keys[UFM_ARM_N_KEYS + N_OWN];
    size_t n = 0;
    for (size_t i = 0; i < UFM_ARM_N_KEYS; ++i)
        if (is_departure_key(arm_keys[i].key))
            keys[n++] = arm_keys[i];
    const size_t n_arm = n;
    for (size_t i = 0; i < N_OWN; ++i)
        keys[n++] = own[i];
    unsigned char present[UFM_ARM_N_KEYS + N_OWN];
    ufm_cfg_status_t st = ufm_cfg_load_optional(path, keys, n, present, err, err_len);
    if (st != UFM_CFG_OK)
        return st;
    /* Every key [truth] takes is a double (enabled and n_units are not among them). The nominal
     * value of an [arm]/[water] key: the same offset in *nominal as in *arm. */
    for (size_t i = 0; i < n; ++i) {
        if (!present[i])
            continue;
        const double v = *(const double *)keys[i].dst;
        if (i < n_arm) {
            const size_t off = (size_t)((const char *)keys[i].dst - (const char *)arm);
            const double v0 = *(const double *)((const char *)nominal + off);
            if (v != v0)
                note(t, keys[i].key, v, &v0);
        } else if (v != 0.0) {
            note(t, keys[i].key, v, NULL);
        }
    }
    if (!t->n_departures)
        snprintf(t->departures, sizeof t->departures, "none");
    return UFM_CFG_OK;
}

int ufm_truth_has_friction(const ufm_truth_t *t)
{
    for (int j = 0; j < 2; ++j)
        if (t->friction_coulomb[j] != 0.0 || t->friction_viscous[j] != 0.0)
            return 1;
    return 0;
}

double ufm_truth_friction(const ufm_truth_t *t, int j, double rate)
{
    return -t->friction_coulomb[j] * tanh(rate / UFM_TRUTH_STICTION_RATE) - t->friction_viscous[j] * rate;
}

int ufm_truth_has_current(const ufm_truth_t *t)
{
    for (int i = 0; i < 2; ++i)
        if (t->current[i] != 0.0 || (t->current_amp[i] != 0.0 && t->current_freq != 0.0))
            return 1;
    return 0;
}

void ufm_truth_current(const ufm_truth_t *t, double time, double u[2], double du[2])
{
    const double s = sin(t->current_freq * time), c = cos(t->current_freq * time);
    for (int i = 0; i < 2; ++i) {
        u[i] = t->current[i] + t->current_amp[i] * s;
        du[i] = t->current_amp[i] * t->current_freq * c;
    }
}
