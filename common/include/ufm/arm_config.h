/* The [arm] and [water] sections of the configuration file, into ufm_arm_params_t. */
#ifndef UFM_ARM_CONFIG_H
#define UFM_ARM_CONFIG_H

#include <stddef.h>

#include "ufm/config.h"
#include "ufm/params.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Load and validate the arm and water parameters from @p path (see ufm_cfg_load for errors). */
ufm_cfg_status_t ufm_arm_params_load(const char *path, ufm_arm_params_t *p, char *err,
                                     size_t err_len);

#ifdef __cplusplus
}
#endif
#endif
