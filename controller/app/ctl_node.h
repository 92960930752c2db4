/* The controller node: everything the controller process does in a cycle, on the bus, the
 * telemetry and the clock it is given - read frames -> supervise (watchdog, mode) -> the law
 * (ufm_ctl_core_step) -> guard -> send the torque frame -> hand telemetry to the ring.
 * The process (controller_main.c) gives it the real clock and a CAN transport; the virtual-time
 * harness (tools/src/vstack.c) a virtual clock and an in-memory bus, so that its deadline and
 * fault policy run exactly and reproducibly there. Allocates once, in create. */
#ifndef UFM_CTL_NODE_H
#define UFM_CTL_NODE_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "ctl_config.h"
#include "ufm/can_bus.h"
#include "ufm/clock.h"
#include "ufm/node.h"
#include "ufm/telemetry.h"

#ifdef __cplusplus
extern "C" {
#endif

/** How the process runs the node (its command line). */
typedef struct {
    int lockstep;         /**< one cycle per sensor set from the plant, not per period */
    double duration;      /**< stop at this mission time [s]; <= 0: [scenario] duration */
    long stall_cycle;     /**< test hook: from this cycle on (-1: off) ... */
    double stall_periods; /**< ... be busy this many periods inside the control path ... */
    long stall_count;     /**< ... in this many consecutive cycles */
    int max_misses;       /**< consecutive deadline misses that force the safe state */
} ufm_ctl_node_opts_t;

/** Defaults: real time, [scenario] duration, no stall, max_misses 10. */
void ufm_ctl_node_opts_default(ufm_ctl_node_opts_t *o);

typedef struct ufm_ctl_node ufm_ctl_node_t;


/**
 * A node on @p bus, @p tel and @p clock (all borrowed; they must outlive it), with the loaded
 * configuration @p cfg. NULL with @p err on failure.
 */
ufm_ctl_node_t *ufm_ctl_node_create(const ufm_ctl_config_t *cfg, const ufm_ctl_node_opts_t *o,
                                    ufm_can_bus_t *bus, ufm_tel_t *tel, ufm_clock_t *clock,
                                    char *err, size_t err_len);

/** Start the schedule, before the first cycle: the first release is @p start_ns on the node's
 *  clock. */
void ufm_ctl_node_start(ufm_ctl_node_t *n, int64_t start_ns);

/** The release the next cycle waits for (real time). */
int64_t ufm_ctl_node_next_release(const ufm_ctl_node_t *n);

/**
 * One cycle: wait for the release (real time) or the plant's next sensor set (lockstep), then
 * the stages. @p stop: set by a signal; lockstep's wait gives up when it is.
 */
ufm_node_status_t ufm_ctl_node_cycle(ufm_ctl_node_t *n, volatile sig_atomic_t *stop);

/** The end of a run: a last zero-torque SAFE command, the last fault counts, EV_STOPPED. */
void ufm_ctl_node_finish(ufm_ctl_node_t *n, int by_signal);

void ufm_ctl_node_destroy(ufm_ctl_node_t *n);

/** Replay hook: the next cycle's work lasts until @p t_ns on the node's clock (the send time a
 *  recorded log shows), so that its deadline policy sees the overrun the recorded cycle had.
 *  Real time only; the torque it computes does not depend on it. */
void ufm_ctl_node_work_until(ufm_ctl_node_t *n, int64_t t_ns);

/** @p src's whole state (its law, observers, mailbox, supervisor, schedule) into @p dst, which
 *  keeps its own bus, telemetry and clock: a replay tries a cycle on a copy before it commits to
 *  it (tools/src/replay.c). Both must come from ufm_ctl_node_create with the same configuration. */
void ufm_ctl_node_copy(ufm_ctl_node_t *dst, const ufm_ctl_node_t *src);

#ifdef __cplusplus
}
#endif
#endif
