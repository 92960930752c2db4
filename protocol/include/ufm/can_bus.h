/* CAN transports behind one small interface, selected by a spec string as given to --can:
 *
 *   socketcan:<ifname>          Linux SocketCAN raw socket (e.g. socketcan:vcan0): filters, error
 *                               frames, kernel receive timestamps, the kernel's drop counter.
 *   loopback[:<group>:<port>]   for kernels without CAN: the same frames as UDP datagrams on a
 *                               multicast group bound to 127.0.0.1 with TTL 0 (nothing leaves the
 *                               host, no multicast route needed). Bus semantics as SocketCAN's
 *                               default: every other node on the same group sees every frame, in
 *                               order; a node does not receive its own frames.
 *   wire:<bitrate>[:<group>:<port>]  a loopback bus (its own port, 7682) with wire time: the
 *                               nodes ask to send, and a bus process (tools/can_wire_bus, which
 *                               tools/run starts) models classic CAN at the bit rate - bit
 *                               stuffing, arbitration by identifier, a queue per node, error
 *                               frames, bus-off (ufm/can_wire.h) - and puts each frame on the
 *                               bus at its end on the wire; a received frame's t_ns is that end
 *   fault:<faults>:<inner spec> a wrapper that injects loss, delay, duplicates, reordering,
 *                               corruption and foreign frames into what the inner transport
 *                               receives, seeded (ufm/can_fault.h; ufm_can_fault_stats)
 *
 * Opening allocates (once); send and receive do not, and never block longer than asked.
 */
#ifndef UFM_CAN_BUS_H
#define UFM_CAN_BUS_H

#include <stddef.h>
#include <stdint.h>

#include "ufm/can_protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ufm_can_bus ufm_can_bus_t;

typedef enum {
    UFM_BUS_OK = 0,
    UFM_BUS_TIMEOUT,      /**< nothing received within the timeout */
    UFM_BUS_E_SPEC,       /**< the --can spec is malformed or names an unknown transport */
    UFM_BUS_E_NOCAN,      /**< the kernel has no CAN support (EAFNOSUPPORT) */
    UFM_BUS_E_IFACE,      /**< no such interface (at open), or it was deleted since (the
                               kernel unbinds the handle for good: reopen it) */
    UFM_BUS_E_SYS,        /**< another system call failed (errno in the message) */
    UFM_BUS_E_AGAIN,      /**< send would block: the transmit queue is full; frame not sent */
    UFM_BUS_E_FRAME,      /**< the frame to send is malformed (dlc > 8, id > 0x7FF) */
    UFM_BUS_E_DOWN        /**< the interface is down (ENETDOWN); the handle stays valid and
                               works again once it is up: see send and recv */
} ufm_bus_status_t;

/** Counters of one bus handle, since it was opened. */
typedef struct {
    uint64_t tx, tx_failed;     /**< frames sent / refused by the transport */
    uint64_t rx;                /**< frames received and handed out */
    uint64_t rx_dropped;        /**< frames the kernel dropped for us (SO_RXQ_OVFL) */
    uint64_t rx_error_frames;   /**< CAN error frames (SocketCAN) */
    uint64_t rx_malformed;      /**< datagrams or frames that are not valid CAN frames */
    uint64_t tx_down;           /**< sends refused with UFM_BUS_E_DOWN (also in tx_failed) */
    uint64_t rx_down;           /**< receives that returned UFM_BUS_E_DOWN: one per down
                                     transition that a receive saw first (a send may see it) */
} ufm_can_bus_stats_t;

/** Short text for a status code. */
const char *ufm_bus_strerror(ufm_bus_status_t st);

/**
 * Open the transport named by @p spec. @p ids / @p n_ids: receive filter (exact 11-bit ids);
 * n_ids = 0 receives everything. On failure *bus is NULL and @p err says why, with the fix.
 * A SocketCAN interface that exists but is down opens fine (the bus may come up later); the
 * first send or receive then says UFM_BUS_E_DOWN.
 */
ufm_bus_status_t ufm_can_bus_open(const char *spec, const uint32_t *ids, size_t n_ids,
                                  ufm_can_bus_t **bus, char *err, size_t err_len);

/** Close and free; NULL is fine. */
void ufm_can_bus_close(ufm_can_bus_t *bus);

/** A file descriptor that polls readable when a frame may be waiting. */
int ufm_can_bus_fd(const ufm_can_bus_t *bus);

/** The interface name for logs ("vcan0", or "lo0" style name for loopback). */
const char *ufm_can_bus_name(const ufm_can_bus_t *bus);

/**
 * Send one frame without blocking. f->t_ns is ignored.
 * UFM_BUS_E_DOWN: the interface is down now and the frame is dropped (SocketCAN refuses every
 * frame while down, so this repeats until it is up again; nothing is queued for later).
 */
ufm_bus_status_t ufm_can_bus_send(ufm_can_bus_t *bus, const ufm_can_frame_t *f);

/**
 * Receive one frame, waiting at most @p timeout_ns (0: do not wait; < 0: wait forever).
 * f->t_ns is the receive timestamp (kernel's where available) on CLOCK_REALTIME.
 * Error frames and malformed datagrams are counted and skipped, never returned.
 * UFM_BUS_E_DOWN: the interface went down since the last call (the kernel says so once per
 * down transition, at once, even to a receive that is waiting). While it stays down, receives
 * wait and time out as on a silent bus; frames flow again on the same handle once it is up.
 */
ufm_bus_status_t ufm_can_bus_recv(ufm_can_bus_t *bus, ufm_can_frame_t *f, int64_t timeout_ns);

/** A copy of the handle's counters. */
ufm_can_bus_stats_t ufm_can_bus_stats(const ufm_can_bus_t *bus);

/**
 * Format @p f as one line of candump's log format, "(1609779922.655421) vcan0 100#40420F00",
 * without a newline, into @p out. Returns the length, or -1 if @p out_len is too small.
 */
int ufm_can_log_format(const ufm_can_frame_t *f, const char *ifname, char *out, size_t out_len);

/* The bus side of a "wire:" transport (tools/can_wire_bus): the nodes' requests to send in, the
 * frames the bus model lets through out. */

/** A handle of the bus itself on @p spec ("wire:<bitrate>[:<group>:<port>]"), its bit rate in
 *  *bitrate. */
ufm_bus_status_t ufm_can_wire_port_open(const char *spec, ufm_can_bus_t **port, long *bitrate, char *err,
                                        size_t err_len);

/** The next request to send, as ufm_can_bus_recv: f->t_ns its arrival, *sender the node's id. */
ufm_bus_status_t ufm_can_wire_port_take(ufm_can_bus_t *port, ufm_can_frame_t *f, uint32_t *sender,
                                        int64_t timeout_ns);

/** @p f on the bus as @p sender's, f->t_ns the end of the frame on the wire. */
ufm_bus_status_t ufm_can_wire_port_put(ufm_can_bus_t *port, const ufm_can_frame_t *f, uint32_t sender);

/** What ufm_can_log_parse found on a line. */
typedef enum {
    UFM_CAN_LOG_FRAME = 1,  /**< a classic data frame with an 11-bit id: *f holds it */
    UFM_CAN_LOG_OTHER = 0,  /**< a frame of another kind: extended id, error, remote or CAN FD */
    UFM_CAN_LOG_NONE = -1   /**< not a candump log line (or a malformed one) */
} ufm_can_log_kind_t;

/**
 * One line of candump's log format (as ufm_can_log_format writes it, or candump -l) into @p f,
 * its time in f->t_ns. Accepts "(S.U) IFACE III#DD.." with 0-8 data bytes in hex, a trailing
 * newline or spaces; U has up to 9 digits.
 */
ufm_can_log_kind_t ufm_can_log_parse(const char *line, ufm_can_frame_t *f);

#ifdef __cplusplus
}
#endif
#endif
