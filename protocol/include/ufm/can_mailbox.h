/* Receive side of the protocol for one node: every frame goes through ufm_can_mailbox_put, which
 * decodes it, keeps the latest value of each message with its receive time and counter, and
 * classifies what it refuses (unknown or unexpected id, wrong length, CRC, raw range, duplicate
 * or late counter). A refused frame never changes a value, and a late frame never replaces newer
 * data (ufm_can_seq_update). No allocation, no I/O. */
#ifndef UFM_CAN_MAILBOX_H
#define UFM_CAN_MAILBOX_H

#include <stdint.h>

#include "ufm/can_bus.h"
#include "ufm/can_protocol.h"
#include "ufm/clock.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Message slots of the mailbox, in DBC order. */
typedef enum {
    UFM_MSG_TORQUE = 0,
    UFM_MSG_JOINTS,
    UFM_MSG_STRAIN,
    UFM_MSG_CARRIER_POSE,
    UFM_MSG_CARRIER_RATE,
    UFM_MSG_CTRL_STATUS,
    UFM_MSG_PLANT_STATUS,
    UFM_MSG_COUNT
} ufm_msg_slot_t;

/** Bit for slot s in an accept mask. */
#define UFM_MSG_BIT(s) (1u << (s))

/** Frames one ufm_can_mailbox_drain takes at most: a flood cannot hold a cycle (a clean period
 *  brings at most 6); what it leaves waits in the socket, whose overflow the kernel counts. */
#define UFM_CAN_DRAIN_MAX 64

typedef struct {
    uint32_t accept;            /**< UFM_MSG_BIT of the slots this node expects */
    uint32_t resend;            /**< slots whose repeated counter is the peer's re-send (lockstep) */
    ufm_msg_torque_t torque;
    ufm_msg_joints_t joints;
    ufm_msg_strain_t strain;
    ufm_msg_carrier_pose_t carrier_pose;
    ufm_msg_carrier_rate_t carrier_rate;
    ufm_msg_ctrl_status_t ctrl_status;
    ufm_msg_plant_status_t plant_status;
    int64_t t_ns[UFM_MSG_COUNT];    /**< receive time of the latest accepted frame, 0 = never */
    uint8_t counter[UFM_MSG_COUNT]; /**< its rolling counter */
    uint64_t fresh;                 /**< bit s set when slot s was updated since last cleared */
    ufm_can_seq_t seq[UFM_MSG_COUNT];
    uint64_t resent[UFM_MSG_COUNT]; /**< repeats on a resend slot: the protocol's retry, no fault */
    uint64_t unknown_id, bad_dlc, bad_crc, bad_range;
} ufm_can_mailbox_t;

/** Empty mailbox accepting the slots in @p accept; a repeat on a slot in @p resend is counted
 *  as resent, not repeated (lockstep: the plant says a set again until it is answered). */
void ufm_can_mailbox_init(ufm_can_mailbox_t *mb, uint32_t accept, uint32_t resend);

/**
 * Take one frame. Returns the slot it updated, or -1 if it was refused (and counted):
 * unknown or not-accepted id, wrong length, CRC, raw range, a repeated or a late counter.
 */
int ufm_can_mailbox_put(ufm_can_mailbox_t *mb, const ufm_can_frame_t *f);

/** Frames lost according to the rolling counters, duplicates, late frames, re-sends and frames
 *  taken, summed over all slots. Every frame put is counted once: accepted + resent + repeated +
 *  late + unknown_id + bad_dlc + bad_crc + bad_range (ufm_can_mailbox_refused is all but the
 *  first). */
uint64_t ufm_can_mailbox_lost(const ufm_can_mailbox_t *mb);
uint64_t ufm_can_mailbox_repeated(const ufm_can_mailbox_t *mb);
uint64_t ufm_can_mailbox_late(const ufm_can_mailbox_t *mb);
uint64_t ufm_can_mailbox_resent(const ufm_can_mailbox_t *mb);
uint64_t ufm_can_mailbox_accepted(const ufm_can_mailbox_t *mb);
uint64_t ufm_can_mailbox_refused(const ufm_can_mailbox_t *mb);

/**
 * What @p bus has now into @p mb (at most UFM_CAN_DRAIN_MAX frames), waiting at most
 * @p timeout_ns for the first frame.
 * @p seen_ns[s] gets the time on @p clock (the loop's) slot s last took a frame: the watchdogs'
 * clock (the frames' own stamps are CLOCK_REALTIME, which a clock step would move). Returns the
 * frames read.
 */
int ufm_can_mailbox_drain(ufm_can_mailbox_t *mb, ufm_can_bus_t *bus, ufm_clock_t *clock,
                          int64_t timeout_ns, int64_t seen_ns[UFM_MSG_COUNT]);

#ifdef __cplusplus
}
#endif
#endif
