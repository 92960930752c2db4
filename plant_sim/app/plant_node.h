/* The plant node: everything the plant process does in an exchange period, on the bus, the
 * telemetry and the clock it is given - send the sensor frames of the current state -> get the
 * torque command -> the command watchdog and brakes -> advance the model one period -> publish
 * the truth. The process (plant_main.cpp) gives it the real clock and a CAN transport; the
 * virtual-time harness (tools/src/vstack.cpp) a virtual clock and an in-memory bus.
 * Allocates once, in create (the physics model among it). */
#ifndef UFM_PLANT_NODE_H
#define UFM_PLANT_NODE_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "ufm/can_bus.h"
#include "ufm/clock.h"
#include "ufm/config.h"
#include "ufm/node.h"
#include "ufm/plant/plant.h"
#include "ufm/telemetry.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The plant process's section of the configuration ([timing] rate_hz, [plant_process]). */
typedef struct {
    double rate_hz;
    char can[UFM_CFG_STRLEN];
    int cpu, priority, lock_memory;
    double torque_timeout;   /**< [s] without a command: brakes on */
    int telemetry_slots;
    double lockstep_max_rtf; /**< lockstep pacing, times real time (0: unpaced) */
} ufm_plant_process_t;

/** Load and validate it from @p path. */
ufm_cfg_status_t ufm_plant_process_load(const char *path, ufm_plant_process_t *p, char *err, size_t len);

/** How the process runs the node (its command line). */
typedef struct {
    int lockstep;            /**< advance one period per torque command */
    double duration;         /**< simulated seconds; <= 0: [scenario] duration */
    long long stall_step;    /**< test hook: from this step on (-1: off) ... */
    double stall_periods;    /**< ... be busy this many periods in the loop ... */
    long long stall_count;   /**< ... this many times ... */
    long long stall_every;   /**< ... one every this many steps */
} ufm_plant_node_opts_t;

/** Defaults: real time, [scenario] duration, no stall. */
void ufm_plant_node_opts_default(ufm_plant_node_opts_t *o);

typedef struct ufm_plant_node ufm_plant_node_t;

/**
 * A node with the physics model of @p cfg (created here), on @p bus, @p tel and @p clock (all
 * borrowed). NULL with @p err on failure.
 */
ufm_plant_node_t *ufm_plant_node_create(const ufm_plant_config_t *cfg, const ufm_plant_process_t *proc,
                                        const ufm_plant_node_opts_t *o, ufm_can_bus_t *bus,
                                        ufm_tel_t *tel, ufm_clock_t *clock, char *err, size_t err_len);

/** The model's name for logs ("Bullet" or "AMM") and the number of periods the run has. */
const char *ufm_plant_node_model_name(const ufm_plant_node_t *n);
long long ufm_plant_node_steps(const ufm_plant_node_t *n);

/** Start the run: EV_STARTED, the initial truth, and (real time) the first release at @p start_ns. */
void ufm_plant_node_start(ufm_plant_node_t *n, int64_t start_ns);

/** The release the next period waits for (real time). */
int64_t ufm_plant_node_next_release(const ufm_plant_node_t *n);


/** One exchange period (real time: wait for its release first). @p stop: set by a signal. */
ufm_node_status_t ufm_plant_node_cycle(ufm_plant_node_t *n, volatile sig_atomic_t *stop);

/** The end of a run: the last fault counts, EV_STOPPED (@p failed: "stopped early"). */
void ufm_plant_node_finish(ufm_plant_node_t *n, int failed);

void ufm_plant_node_destroy(ufm_plant_node_t *n);

#ifdef __cplusplus
}
#endif
#endif
