/* Configuration of the controller process: the [controller] section (process settings) and the
 * control library's parameters from [ctl], [ref], [anfsmc], [nftsmc], [iftsmc], [nfsmc], [sta],
 * [obs], [fast]. The reference circle and the link lengths come from [scenario] and [arm] and
 * dt from rate_hz, so that each value exists once. ufm_ctl_params_validate stays the gate. */
#ifndef UFM_CTL_CONFIG_H
#define UFM_CTL_CONFIG_H

#include <stddef.h>

#include "ufm/config.h"
#include "ufm/ctl/core.h"
#include "ufm/ctl/ctl.h"
#include "ufm/params.h"
#include "ufm/scenario.h"

typedef struct {
    double rate_hz;
    char can[UFM_CFG_STRLEN];
    int cpu, priority, lock_memory;
    double sensor_timeout;     /**< [s] */
    int recover_frames;
    int predict_stale;         /**< 1: a cycle without a new sensor frame is predicted through */
    int torque_echo;           /**< 1: the observer takes the torque the plant says it applied */
    double innovation_max;     /**< |theta - x1_hat| beyond this [rad] ... */
    int innovation_cycles;     /**< ... for this many fresh cycles in a row: estimate diverged */
    int telemetry_slots;
} ufm_ctl_process_t;

typedef struct {
    ufm_arm_params_t arm;
    ufm_scenario_t scenario;
    double strain_x[2];        /**< gauge stations along link 2, from [gauges] [m] */
    ufm_ctl_process_t proc;
    ufm_ctl_params_t ctl;
} ufm_ctl_config_t;

/** Load and validate everything the controller needs from @p path. */
ufm_cfg_status_t ufm_ctl_config_load(const char *path, ufm_ctl_config_t *c, char *err, size_t err_len);

/** Law by name ("ANFSMC", ...; case-insensitive): its ufm_ctl_law_t, or -1. */
int ufm_ctl_law_parse(const char *name);

/** The per-cycle core's part of a loaded configuration. */
void ufm_ctl_core_cfg_of(const ufm_ctl_config_t *c, ufm_ctl_core_cfg_t *out);

#endif
