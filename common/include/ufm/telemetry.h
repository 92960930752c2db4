/* Telemetry off the real-time path: the loop pushes fixed-size records into a lock-free ring
 * (ufm/ring.h) and a publisher thread of its own encodes them and publishes them on LCM.
 * The loop never blocks on, allocates for, or waits for LCM. Sequence numbers are assigned
 * when a record is pushed, per channel, so a record the ring had to refuse shows up as a gap
 * in the log, and the refusals are counted and reported as an event once there is room.
 * Everything is allocated in ufm_tel_start; push does not allocate. */
#ifndef UFM_TELEMETRY_H
#define UFM_TELEMETRY_H

#include <stddef.h>
#include <stdint.h>

#include "ufm/can_bus.h"
#include "ufm/can_mailbox.h"
#include "ufm/can_watch.h"
#include "ufm_bus_stats_t.h"
#include "ufm_ctrl_state_t.h"
#include "ufm_event_t.h"
#include "ufm_loop_timing_t.h"
#include "ufm_plant_truth_t.h"

#ifdef __cplusplus
extern "C" {
#endif

/** LCM channel names. */
#define UFM_CH_CTRL_STATE "UFM_CTRL_STATE"
#define UFM_CH_PLANT_TRUTH "UFM_PLANT_TRUTH"
#define UFM_CH_EVENTS "UFM_EVENTS"
#define UFM_CH_BUS_STATS "UFM_BUS_STATS"
#define UFM_CH_TIMING_CTRL "UFM_TIMING_CTRL"
#define UFM_CH_TIMING_PLANT "UFM_TIMING_PLANT"

typedef struct ufm_tel ufm_tel_t;

/**
 * Start telemetry for node @p node ("controller", "plant") on LCM URL @p lcm_url (NULL: LCM's
 * default or $LCM_DEFAULT_URL), with a ring of @p n_slots records (a power of two; 8192 holds
 * about 2 s of everything a 1 kHz loop publishes). NULL on failure, with the reason in @p err.
 */
ufm_tel_t *ufm_tel_start(const char *node, const char *lcm_url, size_t n_slots, char *err,
                         size_t err_len);

/**
 * Offline runs only (virtual time, where the loop is not real-time and may outrun the
 * publisher): with @p on, a push waits for room instead of refusing the record, so the log has
 * every record whatever the machine's speed. Off by default: a real-time loop never waits.
 */
void ufm_tel_wait_when_full(ufm_tel_t *t, int on);
/** Publish what is still queued, stop the thread, free everything. NULL is fine. */
void ufm_tel_stop(ufm_tel_t *t);

/* Push one record; header.seq is assigned here, header times must be set by the caller.
 * Return 1, or 0 if the ring was full (counted). Safe from one real-time thread only. */
int ufm_tel_ctrl_state(ufm_tel_t *t, ufm_ctrl_state_t *m);
int ufm_tel_plant_truth(ufm_tel_t *t, ufm_plant_truth_t *m);
int ufm_tel_timing(ufm_tel_t *t, ufm_loop_timing_t *m);

/** Push an event; @p text is copied (truncated to 159 characters). */
int ufm_tel_event(ufm_tel_t *t, int64_t t_mono_ns, double t_sim, int8_t severity, int32_t code,
                  int64_t count, double value, const char *text);

/** Push the counters of a node's CAN interface (transport and receive path); @p iface is copied. */
int ufm_tel_can_stats(ufm_tel_t *t, int64_t t_mono_ns, double t_sim, const char *iface,
                      const ufm_can_bus_stats_t *bus, const ufm_can_mailbox_t *mb);

/** Poll @p w (ufm_can_watch_poll) with the node's mailbox and bus counters at @p t_mono_ns and
 *  push one event per report: EV_FRAME_LOST, EV_FRAME_LATE, EV_FRAME_REPEATED, EV_BAD_FRAME or
 *  EV_BUS_ERROR, count = the kind's total, value = since its last report. Returns the number
 *  pushed. */
int ufm_tel_report_faults(ufm_tel_t *t, ufm_can_watch_t *w, const ufm_can_mailbox_t *mb,
                          const ufm_can_bus_stats_t *bus, int64_t t_mono_ns, double t_sim);

/** Records refused so far because the ring was full. */
uint64_t ufm_tel_dropped(const ufm_tel_t *t);

/** Records published so far, and publish calls LCM failed. */
uint64_t ufm_tel_published(const ufm_tel_t *t);

/** Records queued and not yet taken by the publisher (a snapshot). */
uint64_t ufm_tel_pending(const ufm_tel_t *t);
uint64_t ufm_tel_publish_errors(const ufm_tel_t *t);

#ifdef __cplusplus
}
#endif
#endif
