/* The [arm] and [water] sections of the configuration file, into ufm_arm_params_t. */
#ifndef UFM_ARM_CONFIG_H
#define UFM_ARM_CONFIG_H

#include <stddef.h>

#include "ufm/config.h"
#include "ufm/params.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Keys of ufm_arm_params_t: the [arm] ones. */
#define UFM_ARM_N_KEYS 19

/** The key table of @p p with the [arm] keys in section @p arm and the [water] ones in @p water
 *  (a section of departures, such as [truth], names them as [arm] and [water] do). */
void ufm_arm_param_keys(ufm_arm_params_t *p, const char *arm, const char *water,
                        ufm_cfg_key_t keys[UFM_ARM_N_KEYS]);

/** Load and validate the arm and water parameters from @p path (see ufm_cfg_load for errors). */
ufm_cfg_status_t ufm_arm_params_load(const char *path, ufm_arm_params_t *p, char *err,
                                     size_t err_len);

#ifdef __cplusplus
}
#endif
#endif
