/* The shared configuration sections' keys as a Markdown table: section, key, type, the range the
 * loader accepts, and the value in the given file. docs/configuration.md holds its output (test
 * tools_config_ref keeps it so).
 *     config_ref config/ufm.ini */
#include <stdio.h>
#include <string.h>

#include "ufm/arm_config.h"
#include "ufm/scenario.h"

static void value(const ufm_cfg_key_t *k, char *out, size_t len)
{
    switch (k->type) {
    case UFM_CFG_DOUBLE: snprintf(out, len, "%g", *(const double *)k->dst); break;
    case UFM_CFG_INT: snprintf(out, len, "%d", *(const int *)k->dst); break;
    case UFM_CFG_BOOL: snprintf(out, len, "%d", *(const int *)k->dst); break;
    case UFM_CFG_STRING: snprintf(out, len, "%s", (const char *)k->dst); break;
    }
}

static void table(const ufm_cfg_key_t *keys, size_t n)
{
    static const char *const type[] = {"real", "integer", "boolean", "string"};
    for (size_t i = 0; i < n; ++i) {
        const ufm_cfg_key_t *k = &keys[i];
        char range[64] = "", v[64];
        if (k->type == UFM_CFG_DOUBLE || k->type == UFM_CFG_INT)
            snprintf(range, sizeof range, "[%g, %g]", k->min, k->max);
        else if (k->type == UFM_CFG_BOOL)
            snprintf(range, sizeof range, "0/1, yes/no, on/off, true/false");
        value(k, v, sizeof v);
        printf("| [%s] | %s | %s | %s | %s |\n", k->section, k->key, type[k->type], range, v);
    }
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: config_ref CONFIG.ini\n");
        return 2;
    }
    static ufm_arm_params_t arm;
    static ufm_scenario_t sc;
    char err[512];
    if (ufm_arm_params_load(argv[1], &arm, err, sizeof err) != UFM_CFG_OK ||
        ufm_scenario_load(argv[1], &sc, err, sizeof err) != UFM_CFG_OK) {
        fprintf(stderr, "config_ref: %s\n", err);
        return 1;
    }
    ufm_cfg_key_t ka[UFM_ARM_N_KEYS], ks[UFM_SCENARIO_N_KEYS];
    ufm_arm_param_keys(&arm, "arm", "water", ka);
    ufm_scenario_keys(&sc, ks);
    printf("| section | key | type | accepted | %s |\n|---|---|---|---|---|\n", argv[1]);
    table(ka, UFM_ARM_N_KEYS);
    table(ks, UFM_SCENARIO_N_KEYS);
    return 0;
}
