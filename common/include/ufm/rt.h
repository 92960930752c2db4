/* Real-time scaffolding for the fixed-rate processes: absolute-deadline periodic waits with an
 * explicit skip policy and per-cycle timing, and best-effort real-time set-up (SCHED_FIFO, CPU
 * affinity, mlockall) that says clearly what it could not do. No allocation after set-up. */
#ifndef UFM_RT_H
#define UFM_RT_H

#include <stddef.h>
#include <stdint.h>

#include "ufm/clock.h"

#ifdef __cplusplus
extern "C" {
#endif

/** CLOCK_MONOTONIC now [ns]. */
int64_t ufm_mono_ns(void);

/** CLOCK_REALTIME now [ns] (the clock CAN receive timestamps use). */
int64_t ufm_real_ns(void);

/** What to ask of the scheduler for the calling thread. */
typedef struct {
    int fifo_priority; /**< 1..99 for SCHED_FIFO; 0 keeps the default scheduler */
    int cpu;           /**< pin to this CPU; -1 leaves the affinity alone */
    int lock_memory;   /**< 1: mlockall(MCL_CURRENT | MCL_FUTURE) and prefault the stack */
} ufm_rt_request_t;

/** Bits of what ufm_rt_setup achieved. */
enum { UFM_RT_FIFO = 1, UFM_RT_AFFINITY = 2, UFM_RT_MLOCK = 4 };

/**
 * Apply @p req to the calling thread. Never fails hard: returns the UFM_RT_* bits that took
 * effect and writes one warning line per request that did not (e.g. not root) into @p warn.
 */
int ufm_rt_setup(const ufm_rt_request_t *req, char *warn, size_t warn_len);

/** Why a cycle missed its deadline. */
typedef enum {
    UFM_MISS_NONE = 0,
    UFM_MISS_WAKEUP = 1, /**< we woke so late that the work spilled past the next deadline */
    UFM_MISS_EXEC = 2    /**< our own execution took longer than a period */
} ufm_miss_cause_t;

/** A fixed-rate schedule on absolute deadlines start + k * period of its clock. */
typedef struct {
    ufm_clock_t *clock;    /**< the real clock in the processes, a virtual one in tests */
    int64_t period_ns;
    int64_t start_ns;
    int64_t cycle;         /**< index of the current cycle */
    int64_t wake_ns;       /**< when the current cycle woke */
    int64_t wake_cpu_ns;   /**< the thread's CPU time then (ufm_clock_cpu) */
    int64_t misses_wakeup; /**< running counts by cause */
    int64_t misses_exec;
    int64_t skipped_total; /**< periods skipped by the skip policy */
} ufm_period_t;

/** Per-cycle timing, as published in ufm.loop_timing_t. */
typedef struct {
    int64_t cycle;
    int64_t deadline_ns;   /**< scheduled release of this cycle */
    int64_t latency_ns;    /**< wake-up minus deadline */
    int64_t exec_ns;       /**< wake-up to ufm_period_end, wall time */
    int64_t exec_cpu_ns;   /**< CPU time the thread used in that span (preemption excluded) */
    int32_t skipped;       /**< periods skipped right before this cycle */
    ufm_miss_cause_t miss;
} ufm_cycle_info_t;

/** Start a schedule on @p clock whose first release is @p start_ns (e.g. now + period). */
void ufm_period_init(ufm_period_t *p, ufm_clock_t *clock, int64_t period_ns, int64_t start_ns);

/**
 * Sleep until the next release and fill @p info's cycle, deadline, latency and skipped.
 * Skip policy: if the next release is already past by more than a full period, the releases
 * that can no longer be met are skipped (counted, never run late in a burst) and the cycle
 * index jumps to the latest past release, so the loop stays phase-locked to start + k * period.
 */
void ufm_period_wait(ufm_period_t *p, ufm_cycle_info_t *info);

/**
 * Close the current cycle: fills exec_ns, exec_cpu_ns and miss. A cycle misses when its work ends
 * after the next release. The cause is EXEC when the thread's own CPU time in the cycle exceeds
 * the period (our execution alone would have missed); otherwise WAKEUP: a late wake-up or a
 * preemption, both the operating system's doing.
 */
void ufm_period_end(ufm_period_t *p, ufm_cycle_info_t *info);

#ifdef __cplusplus
}
#endif
#endif
