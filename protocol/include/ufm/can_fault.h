/* A fault-injecting CAN transport: a wrapper around any other transport, selected by the same
 * --can spec as the others (ufm_can_bus_open):
 *
 *   fault:<key>=<value>[,<key>=<value>...]:<inner spec>
 *   e.g. fault:loss=0.05,burst=3,dup=0.01,reorder=0.01,corrupt=0.001,delay_ms=2,jitter_ms=1,seed=7:loopback
 *        fault::socketcan:vcan0            (no faults: a pass-through, for comparison runs)
 *
 * The parameters end at the first ':'; everything after it is the inner spec, opened with
 * ufm_can_bus_open (it may contain ':' itself, and may be another fault: spec).
 *
 * Faults are injected on RECEIVE: frames this node reads from the inner transport pass through
 * the faults below, in this order, before ufm_can_bus_recv hands them out. Sending passes straight
 * to the inner transport (wrap the other node to disturb what it receives). Every fault is drawn
 * from one seeded generator, one decision per frame and fault in a fixed order, so the same seed
 * and the same received frame sequence give the same faults (only reorder's hold_ms time-out
 * depends on timing).
 *
 *   loss=P       probability that a loss event starts at a frame; the event drops that frame
 *   burst=N      and the N-1 after it (default 1)                                [counter: lost]
 *   counter=P    rewrite the 4-bit rolling counter of a protocol frame to another value and
 *                reseal its CRC, as a buggy sender would                  [counter_corrupted]
 *   corrupt=P    XOR one payload byte (random index < dlc) with a random non-zero mask, CRC not
 *                resealed: CRC-8 detects every such error on the CRC'd frames     [corrupted]
 *   unknown=P    insert, before the frame, one frame with a random 11-bit id the protocol does
 *                not use (random dlc and data)                                      [unknown]
 *   dup=P        hand the frame out twice in a row (same timestamp)             [duplicated]
 *   reorder=P    hold the frame back and hand it out right after the next frame (if none comes
 *   hold_ms=T    within T ms, default 10, it is released in place, not counted)  [reordered]
 *   delay_ms=D   delay every frame by D ms plus a uniform jitter in [-J, +J] ms (never below 0);
 *   jitter_ms=J  order is kept (a frame is never released before the one ahead of it). The
 *                frame's t_ns becomes its receive time plus the delay applied       [delayed]
 *   flood=N      after every frame, N frames of id flood_id (default 0x000, the highest
 *   flood_id=ID  priority: a babbling node), dlc 8, random data (N <= 64)              [flood]
 *   seed=S       the generator's seed (default 1)
 *
 * Injected frames (unknown, flood) bypass the receive filter given to open: they stand for what a
 * wrong filter or a misbehaving node lets through. Delayed frames wait in a fixed-size queue
 * allocated at open (no allocation afterwards); when it is full the wrapper stops reading the
 * inner transport until the queue drains (back-pressure, counted in queue_full), so nothing is
 * dropped that the fault list did not drop. ufm_can_bus_fd is an epoll descriptor over the inner
 * transport's and a timer set to the next due frame: it polls readable when a frame may be due.
 * ufm_can_bus_stats gives the inner transport's counters, with rx = frames handed out.
 */
#ifndef UFM_CAN_FAULT_H
#define UFM_CAN_FAULT_H

#include <stdint.h>

#include "ufm/can_bus.h"
#include "ufm/clock.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Counters of the faults one fault: handle injected, since it was opened. */
typedef struct {
    uint64_t in;                /**< frames read from the inner transport */
    uint64_t out;               /**< frames handed out (real, duplicated and injected ones) */
    uint64_t lost;              /**< frames dropped by loss */
    uint64_t loss_events;       /**< loss events (each drops up to burst frames) */
    uint64_t counter_corrupted; /**< frames whose rolling counter was rewritten */
    uint64_t corrupted;         /**< frames with a payload byte changed */
    uint64_t unknown;           /**< unknown-id frames inserted */
    uint64_t duplicated;        /**< extra copies handed out */
    uint64_t reordered;         /**< frames handed out after their successor */
    uint64_t delayed;           /**< frames given a delay > 0 */
    uint64_t flood;             /**< flood frames inserted */
    uint64_t queue_full;        /**< times the queue was too full to read the inner transport */
} ufm_can_fault_stats_t;

/**
 * Wrap the open handle @p *bus (any transport; owned by the wrapper from now on) in the faults
 * @p params ("key=value,..." as in a fault: spec, "" for none), on @p clock: the virtual-time
 * harness's way to fault a node's in-memory bus. Delays and the reorder time-out then run on that
 * clock, the handle has no descriptor (ufm_can_bus_fd is -1) and a receive never waits. With
 * @p clock NULL the handle is a fault: spec's, on the real clocks with its descriptor. On
 * failure @p *bus is left as it was, with the reason in @p err.
 */
ufm_bus_status_t ufm_can_bus_wrap_fault(const char *params, ufm_clock_t *clock, ufm_can_bus_t **bus,
                                        char *err, size_t err_len);

/**
 * The fault counters of @p bus into @p out. Returns 0, or -1 (and *out zeroed) if @p bus is not
 * a fault: transport.
 */
int ufm_can_fault_stats(const ufm_can_bus_t *bus, ufm_can_fault_stats_t *out);

#ifdef __cplusplus
}
#endif
#endif
