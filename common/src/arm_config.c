#include "ufm/arm_config.h"

#include <string.h>

void ufm_arm_param_keys(ufm_arm_params_t *p, const char *arm, const char *water,
                        ufm_cfg_key_t keys[UFM_ARM_N_KEYS])
{
    /* The ranges reject what is unphysical or would break the models (zero lengths, negative
     * masses, damping at or above critical); they are not tuning limits. */
    const ufm_cfg_key_t k[UFM_ARM_N_KEYS] = {
        {arm, "l0", UFM_CFG_DOUBLE, &p->l0, 0.0, 100.0},
        {arm, "l1", UFM_CFG_DOUBLE, &p->l1, 1e-3, 100.0},
        {arm, "l2", UFM_CFG_DOUBLE, &p->l2, 1e-3, 100.0},
        {arm, "rho1", UFM_CFG_DOUBLE, &p->rho1, 1e-6, 1e6},
        {arm, "rho2", UFM_CFG_DOUBLE, &p->rho2, 1e-6, 1e6},
        {arm, "EI", UFM_CFG_DOUBLE, &p->EI, 1e-6, 1e12},
        {arm, "m_tip", UFM_CFG_DOUBLE, &p->m_tip, 0.0, 1e6},
        {arm, "g", UFM_CFG_DOUBLE, &p->g, 0.0, 100.0},
        {arm, "zeta1", UFM_CFG_DOUBLE, &p->zeta[0], 0.0, 0.99},
        {arm, "zeta2", UFM_CFG_DOUBLE, &p->zeta[1], 0.0, 0.99},
        {arm, "J_hub1", UFM_CFG_DOUBLE, &p->J_hub[0], 0.0, 1e6},
        {arm, "J_hub2", UFM_CFG_DOUBLE, &p->J_hub[1], 0.0, 1e6},
        {water, "enabled", UFM_CFG_BOOL, &p->water, 0, 1},
        {water, "rho_f", UFM_CFG_DOUBLE, &p->rho_f, 0.0, 2e4},
        {water, "C_D", UFM_CFG_DOUBLE, &p->C_D, 0.0, 10.0},
        {water, "C_M", UFM_CFG_DOUBLE, &p->C_M, 0.0, 10.0},
        {water, "D", UFM_CFG_DOUBLE, &p->D, 1e-6, 10.0},
        {water, "A_d", UFM_CFG_DOUBLE, &p->A_d, 0.0, 100.0},
        {water, "n_units", UFM_CFG_INT, &p->n_units, 1, UFM_MAX_UNITS},
    };
    memcpy(keys, k, sizeof k);
}

ufm_cfg_status_t ufm_arm_params_load(const char *path, ufm_arm_params_t *p, char *err,
                                     size_t err_len)
{
    ufm_cfg_key_t keys[UFM_ARM_N_KEYS];
    memset(p, 0, sizeof *p);
    ufm_arm_param_keys(p, "arm", "water", keys);
    return ufm_cfg_load(path, keys, UFM_ARM_N_KEYS, err, err_len);
}
