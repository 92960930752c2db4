/* The time a loop runs on, behind one small interface: the real CLOCK_MONOTONIC in the
 * processes, a virtual clock in tests. Everything a loop does with time - read it, sleep to a
 * deadline, spend CPU in an overrun, read its own CPU time - goes through a ufm_clock_t, so a
 * late wake-up, an overrun, a stall of N periods or a preemption of the host is reproduced
 * exactly, at the same cycle on every run, on a virtual clock.
 *
 * Virtual time moves only when the loop sleeps or spends CPU (ufm_clock_busy): the loop's own
 * code takes no time. Host events (a preemption: wall time passes, no CPU for the thread) are
 * scheduled on the virtual clock in advance with ufm_vclock_preempt. No allocation. */
#ifndef UFM_CLOCK_H
#define UFM_CLOCK_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ufm_clock ufm_clock_t;

/** What a clock does; every call takes the clock itself. */
typedef struct {
    int64_t (*now_ns)(ufm_clock_t *c);                /**< monotonic time [ns] */
    int64_t (*cpu_ns)(ufm_clock_t *c);                /**< the calling thread's CPU time [ns] */
    void (*sleep_until)(ufm_clock_t *c, int64_t t_ns); /**< absolute; returns at once if past */
    void (*busy)(ufm_clock_t *c, int64_t ns);          /**< spend ns of the clock, on the CPU */
} ufm_clock_ops_t;

struct ufm_clock {
    const ufm_clock_ops_t *ops;
};

/** The process's real clock: CLOCK_MONOTONIC, CLOCK_THREAD_CPUTIME_ID, clock_nanosleep. */
ufm_clock_t *ufm_clock_real(void);

static inline int64_t ufm_clock_now(ufm_clock_t *c) { return c->ops->now_ns(c); }
static inline int64_t ufm_clock_cpu(ufm_clock_t *c) { return c->ops->cpu_ns(c); }
static inline void ufm_clock_sleep_until(ufm_clock_t *c, int64_t t_ns) { c->ops->sleep_until(c, t_ns); }
/** Busy for @p ns inside the loop, as an overrun of its work would be (the stall test hooks). */
static inline void ufm_clock_busy(ufm_clock_t *c, int64_t ns) { c->ops->busy(c, ns); }

/** Preemptions a virtual clock can hold (host stalls scheduled for one run). */
#define UFM_VCLOCK_MAX_PREEMPT 32

/** A virtual clock: time and CPU time advance only by sleep_until, busy and preemptions. */
typedef struct {
    ufm_clock_t base; /**< first member: &vc->base is the ufm_clock_t to hand to a loop */
    int64_t now_ns;
    int64_t cpu_ns;
    int n_preempt;
    int64_t preempt_at[UFM_VCLOCK_MAX_PREEMPT];  /**< the thread loses the CPU at this time ... */
    int64_t preempt_len[UFM_VCLOCK_MAX_PREEMPT]; /**< ... for this long (sorted by time) */
} ufm_vclock_t;

/** A virtual clock at @p t0_ns with no preemptions. */
void ufm_vclock_init(ufm_vclock_t *vc, int64_t t0_ns);

/**
 * The thread is off the CPU from @p at_ns for @p len_ns of wall time: a wake-up due in that span
 * happens at its end, work running into it finishes @p len_ns later. Kept sorted; returns 0, or
 * -1 if the table is full or the span overlaps another.
 */
int ufm_vclock_preempt(ufm_vclock_t *vc, int64_t at_ns, int64_t len_ns);

/** When a sleep until @p t_ns from now would wake on @p vc (after any preemption covering it). */
int64_t ufm_vclock_wake(const ufm_vclock_t *vc, int64_t t_ns);

#ifdef __cplusplus
}
#endif
#endif
