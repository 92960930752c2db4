/* An in-memory CAN transport ("the wire") for virtual-time tests: nodes that run in ONE process,
 * each on its own virtual clock (ufm/clock.h), exchange frames through it deterministically.
 *
 * A test harness steps the node loops, always the node whose clock is earliest next, but runs a
 * node's cycle as a whole, so frames are not appended in time order across nodes. The wire
 * therefore stamps every frame with the sender's clock at send and keeps each receiver's queue
 * sorted by stamp; a receiver gets a frame only once its own clock has reached the stamp.
 *
 * Semantics are SocketCAN's, in virtual time (all times are on the nodes' clocks, in ns):
 *   - every other open handle whose receive filter passes the id gets a copy; never the sender;
 *   - a full receive queue drops the arriving frame for that receiver and counts rx_dropped
 *     there (as the kernel's SO_RXQ_OVFL);
 *   - while the interface is down (ufm_can_mem_outage) a send fails with UFM_BUS_E_DOWN and the
 *     frame is dropped; a receive reports each outage once per handle with UFM_BUS_E_DOWN;
 *   - a handle sees only frames sent after it was opened; closing it removes it from the wire.
 *
 * The handle is an ordinary ufm_can_bus_t: ufm_can_bus_send / recv / stats / name / close / fd
 * work on it. ufm_can_bus_fd returns -1 (nothing to poll). Received frames' t_ns is the stamp on
 * the SENDER's virtual clock, not CLOCK_REALTIME.
 *
 * Allocation only in ufm_can_mem_create and ufm_can_bus_open_mem; no globals, no randomness and
 * no real clock: the same calls in the same order give the same results. Not thread-safe (one
 * process, one harness thread).
 */
#ifndef UFM_CAN_MEM_H
#define UFM_CAN_MEM_H

#include <stddef.h>
#include <stdint.h>

#include "ufm/can_bus.h"
#include "ufm/clock.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Handles open on one wire at once. */
#define UFM_CAN_MEM_MAX_HANDLES 8
/** Outages one wire can hold. */
#define UFM_CAN_MEM_MAX_OUTAGES 16
/** Ids in one handle's receive filter (as the other transports). */
#define UFM_CAN_MEM_MAX_FILTER 64

/** The wire, shared by the handles on it. */
typedef struct ufm_can_mem ufm_can_mem_t;

/**
 * A wire whose handles each queue up to @p queue_frames (>= 1) received frames. Allocates, once,
 * the queues of all UFM_CAN_MEM_MAX_HANDLES handles. NULL and @p err on failure.
 */
ufm_can_mem_t *ufm_can_mem_create(size_t queue_frames, char *err, size_t err_len);

/** Free the wire, after every handle on it is closed (ufm_can_bus_close); NULL is fine. */
void ufm_can_mem_destroy(ufm_can_mem_t *w);

/**
 * The interface is down from @p t_down_ns (inclusive) to @p t_up_ns (exclusive), on the nodes'
 * clocks [ns]. At most UFM_CAN_MEM_MAX_OUTAGES outages per wire, pairwise non-overlapping
 * (touching is fine), t_up_ns > t_down_ns. Returns 0, or -1 (nothing changed) if one of these
 * does not hold or @p w is NULL. An outage added while handles are open counts for them too.
 */
int ufm_can_mem_outage(ufm_can_mem_t *w, int64_t t_down_ns, int64_t t_up_ns);

/**
 * Open a node's handle on the wire @p w. The node's time is read from @p clock, which must
 * outlive the handle. @p name is what ufm_can_bus_name returns ("mem0" if NULL; truncated to 31
 * characters). @p ids / @p n_ids: receive filter of exact 11-bit ids as ufm_can_bus_open, n_ids =
 * 0 receives everything (at most UFM_CAN_MEM_MAX_FILTER ids). At most UFM_CAN_MEM_MAX_HANDLES
 * handles per wire at once. Close with ufm_can_bus_close (before ufm_can_mem_destroy).
 * Outages that ended (t_up <= the clock's time) before the handle was opened are never reported
 * to it; one in progress at open is (the first receive says UFM_BUS_E_DOWN).
 * On failure *bus is NULL and @p err says why: UFM_BUS_E_SPEC for bad arguments or a full wire,
 * UFM_BUS_E_SYS if out of memory.
 */
ufm_bus_status_t ufm_can_bus_open_mem(ufm_can_mem_t *w, ufm_clock_t *clock, const char *name,
                                      const uint32_t *ids, size_t n_ids, ufm_can_bus_t **bus,
                                      char *err, size_t err_len);

/*
 * On a mem handle, at t = ufm_clock_now(its clock):
 *
 * ufm_can_bus_send: a malformed frame (dlc > 8 or id > 0x7FF) -> UFM_BUS_E_FRAME, tx_failed++.
 *   t inside an outage [t_down, t_up) -> UFM_BUS_E_DOWN, tx_failed++ and tx_down++, the frame is
 *   dropped, and the outage counts as reported to this handle (a SocketCAN write takes the
 *   socket's pending ENETDOWN, as tests/vcan/can_ifdown_probe.c finds). Otherwise tx++ and a copy stamped t_ns = t is queued at every other open handle
 *   whose filter passes the id, after every frame queued there with stamp <= t (the queue stays
 *   sorted by stamp, stable for equal stamps); UFM_BUS_OK even if some receiver's queue was full.
 *
 * ufm_can_bus_recv: first, if t has reached the start of an outage this handle has not reported
 *   yet (t >= t_down), it is reported: UFM_BUS_E_DOWN, rx_down++ (once per outage and handle,
 *   the earliest first, unless a send of the handle's saw it first). Then, if the queue's head
 *   has stamp <= t it is popped into *f (f->t_ns = its stamp), rx++, UFM_BUS_OK; frames queued
 *   before an outage are delivered normally, during and after it. Otherwise UFM_BUS_TIMEOUT at
 *   once, WHATEVER @p timeout_ns (even < 0): in virtual time nothing can arrive while the caller
 *   waits, since the other nodes only run when this one returns. Frames with stamp > t stay
 *   queued until the clock reaches them.
 */

#ifdef __cplusplus
}
#endif
#endif
