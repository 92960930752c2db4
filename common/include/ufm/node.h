/* What both processes' nodes share: the status of a cycle, and the loop-timing record a real-time
 * cycle publishes. A node is everything a process does in a cycle, on the bus, telemetry and
 * clock its caller gives (controller/app/ctl_node.h, plant_sim/app/plant_node.h); the process's
 * main keeps the command line, the real clock and the transport, tools/vstack runs both nodes on
 * virtual clocks. */
#ifndef UFM_NODE_H
#define UFM_NODE_H

#include <signal.h>

#include "ufm/clock.h"
#include "ufm/rt.h"
#include "ufm/telemetry.h"

#ifdef __cplusplus
extern "C" {
#endif

/** What one call of a node's cycle says. */
typedef enum {
    UFM_NODE_GO = 0,    /**< call again */
    UFM_NODE_DONE = 1,  /**< the run's duration is covered */
    UFM_NODE_LOST = 2,  /**< lockstep: the peer sent nothing within its give-up time */
    UFM_NODE_ERROR = 3  /**< the node cannot go on (the plant's model failed) */
} ufm_node_status_t;

/** The loop-timing record of a real-time cycle @p ci on schedule @p per, at mission time
 *  @p t_sim, with the test hook's injected stall: queued for telemetry. */
void ufm_node_publish_timing(ufm_tel_t *tel, const ufm_period_t *per, const ufm_cycle_info_t *ci, double t_sim,
                             int32_t injected_ns);

/** A process's node as the run loop drives it. */
typedef struct {
    const char *prog;       /**< the process's name, for its messages ("ufm_controller") */
    void *node;
    void (*start)(void *node, int64_t first_release_ns);
    ufm_node_status_t (*cycle)(void *node, volatile sig_atomic_t *stop);
    void (*finish)(void *node, ufm_node_status_t last, int by_signal);
    int64_t period_ns;      /**< the first release is one period after the start */
    const ufm_rt_request_t *rt; /**< SCHED_FIFO, affinity, mlockall to ask for; NULL: none */
    const char *banner;     /**< said on stderr before the start (after the request's warnings) */
} ufm_node_proc_t;

/** The process's run: SIGINT and SIGTERM stop it after the cycle they interrupt, the real-time
 *  request (its warnings to stderr), the start on @p clock, cycles until one is not GO or a
 *  signal came, the finish. Returns the last cycle's status (GO when a signal ended the run). */
ufm_node_status_t ufm_node_proc_run(const ufm_node_proc_t *np, ufm_clock_t *clock);

#ifdef __cplusplus
}
#endif
#endif
