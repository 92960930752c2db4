/* A classic CAN bus's wire time (ISO 11898-1, base frame format, data frames): the bits one frame
 * occupies - start of frame, 11-bit identifier, RTR, IDE, r0, DLC, the data, CRC-15, with the stuff
 * bit the transmitter inserts after five equal bits from the start of frame to the end of the
 * CRC, then the CRC delimiter, the ACK slot and delimiter, seven bits of end of frame and the
 * three of intermission - and their time at a bit rate. 8 data bytes take 111 to 135 bits. */
#ifndef UFM_CAN_WIRE_H
#define UFM_CAN_WIRE_H

#include <stdint.h>

#include "ufm/can_protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Bits of the fixed part after the CRC: delimiter, ACK slot, ACK delimiter, EOF, intermission. */
#define UFM_CAN_WIRE_TAIL_BITS (1 + 1 + 1 + 7 + 3)

/** CRC-15 of CAN (x^15 + x^14 + x^10 + x^8 + x^7 + x^4 + x^3 + 1, zero start) over the @p n bits
 *  of @p bits (one bit per byte, first on the wire first). */
uint16_t ufm_can_crc15(const uint8_t *bits, int n);

/** The bits frame @p f occupies on the wire, stuff bits and intermission included (the data
 *  bytes counted are min(dlc, 8); an id above 0x7FF is taken modulo 2^11). */
int ufm_can_frame_bits(const ufm_can_frame_t *f);

/** ... of which stuff bits. */
int ufm_can_frame_stuff_bits(const ufm_can_frame_t *f);

/** The time those bits take at @p bitrate bits per second [ns], rounded up; -1 if bitrate <= 0. */
int64_t ufm_can_frame_ns(const ufm_can_frame_t *f, long bitrate);

/* ---- the bus: arbitration among the nodes' queues --------------------------------------------
 *
 * Each node queues frames in order (a node's frames never overtake each other, as SocketCAN's
 * FIFO queue). Whenever the bus is idle and at least one node's first frame is ready, the frames
 * ready at that instant arbitrate: the lowest identifier wins and occupies the bus for its
 * ufm_can_frame_ns; a frame that becomes ready while another is on the wire waits for the next
 * arbitration (non-preemptive). An injected error destroys the frame on the wire: an error frame
 * follows (UFM_CAN_WIRE_ERROR_BITS), the frame is sent again, its sender's transmit error counter
 * rises by 8 (and falls by 1 with each frame it completes); above 255 the node is bus-off: its
 * queue is dropped and it queues nothing more. No allocation; no clock: the caller says the time. */

#define UFM_CAN_WIRE_NODES 8
#define UFM_CAN_WIRE_QUEUE 64
/** An error frame's bits: error flag 6, delimiter 8, intermission 3. */
#define UFM_CAN_WIRE_ERROR_BITS (6 + 8 + 3)

typedef struct {
    ufm_can_frame_t f[UFM_CAN_WIRE_QUEUE];
    int64_t ready[UFM_CAN_WIRE_QUEUE]; /**< when each was queued [ns] */
    int head, len;
    int tec;                           /**< transmit error counter */
    int bus_off;
    uint64_t sent, dropped, errors;
} ufm_can_wire_node_t;

typedef struct {
    long bitrate;
    int64_t idle_at;   /**< the bus is free from this time on [ns] */
    int on_wire;       /**< node whose frame is on the wire until idle_at (-1: none) */
    int64_t start_ns;  /**< ... since */
    ufm_can_wire_node_t node[UFM_CAN_WIRE_NODES];
    uint64_t busy_ns;  /**< time the bus carried frames and error frames */
} ufm_can_wire_t;

/** One frame's passage: who sent it, when it was queued, won arbitration and ended. */
typedef struct {
    int node;
    ufm_can_frame_t f;
    int64_t queued_ns, start_ns, end_ns;
} ufm_can_wire_tx_t;

/** An idle bus at @p bitrate bits/s (> 0) from time @p t0_ns. -1 if bitrate <= 0. */
int ufm_can_wire_init(ufm_can_wire_t *w, long bitrate, int64_t t0_ns);

/** Node @p node queues @p f at @p t_ns (not earlier than its last). 0; -1 if its queue is full
 *  (the frame is dropped and counted), -2 if it is bus-off, -3 for a bad node or time. */
int ufm_can_wire_queue(ufm_can_wire_t *w, int node, const ufm_can_frame_t *f, int64_t t_ns);

/** The next frame that completes by @p t_ns, in order of completion: 1 with it in @p out, 0 if
 *  none does (the bus state moves on to @p t_ns only as far as frames complete). */
int ufm_can_wire_next(ufm_can_wire_t *w, int64_t t_ns, ufm_can_wire_tx_t *out);

/** The frame on the wire now or next, with what is queued so far: 1 with it in @p out (its
 *  start and end as they stand), 0 if nothing is queued. The bus of a real-time process sleeps
 *  until its end (or the next request). */
int ufm_can_wire_on_wire(ufm_can_wire_t *w, ufm_can_wire_tx_t *out);

/** An error at @p t_ns: if a frame is on the wire then, it is destroyed and sent again after an
 *  error frame; its node's counter rises by 8 (bus-off above 255). 1 if a frame was hit. Frames
 *  that complete before @p t_ns must have been taken with ufm_can_wire_next first. */
int ufm_can_wire_error(ufm_can_wire_t *w, int64_t t_ns);

#ifdef __cplusplus
}
#endif
#endif
