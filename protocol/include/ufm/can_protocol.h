/* The UFM-HIL CAN protocol in physical units, over the pack/unpack code that the build generates
 * from protocol/ufm.dbc with cantools (the single definition that the processes, the tools and
 * the tests share). This layer adds what a generated codec does not do: it never encodes a
 * non-finite value, clamps out-of-range values to the signal range instead of wrapping them,
 * maintains rolling counters and CRC-8, and classifies every received frame.
 * No allocation, no I/O: transports move ufm_can_frame_t, this file only interprets bytes. */
#ifndef UFM_CAN_PROTOCOL_H
#define UFM_CAN_PROTOCOL_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Message identifiers (11-bit standard IDs; lower is higher priority on the bus). */
enum {
    UFM_CAN_ID_TORQUE_CMD = 0x080,
    UFM_CAN_ID_JOINT_ANGLES = 0x110,
    UFM_CAN_ID_STRAIN = 0x120,
    UFM_CAN_ID_CARRIER_POSE = 0x130,
    UFM_CAN_ID_CARRIER_RATE = 0x131,
    UFM_CAN_ID_CTRL_STATUS = 0x701,
    UFM_CAN_ID_PLANT_STATUS = 0x702
};

/** A classic CAN frame as the transports carry it. */
typedef struct {
    uint32_t id;      /**< 11-bit identifier */
    uint8_t dlc;      /**< data length, 0..8 */
    uint8_t data[8];
    int64_t t_ns;     /**< receive (or send) timestamp, CLOCK_REALTIME [ns]; 0 if unknown */
} ufm_can_frame_t;

/** TorqueCmd mode; END: the controller's last command of a run (brakes on, and silence after it
 *  is no fault). */
typedef enum {
    UFM_TORQUE_MODE_SAFE = 0,
    UFM_TORQUE_MODE_RUN = 1,
    UFM_TORQUE_MODE_HOLD = 2,
    UFM_TORQUE_MODE_END = 3
} ufm_torque_mode_t;
typedef enum { UFM_NODE_INIT = 0, UFM_NODE_RUN = 1, UFM_NODE_SAFE = 2, UFM_NODE_FAULT = 3 } ufm_node_state_t;

typedef struct { double tau[2]; uint8_t mode; } ufm_msg_torque_t;        /**< [N m] */
/** theta [rad]; applied: counter of the torque command applied over the period before the sample */
typedef struct { double theta[2]; uint8_t applied; } ufm_msg_joints_t;
typedef struct { double strain[2]; uint8_t valid_mask; } ufm_msg_strain_t; /**< [m/m] */
typedef struct { double x0, y0, alpha; uint8_t status; } ufm_msg_carrier_pose_t;    /**< [m, m, rad] */
typedef struct { double vx, vy, valpha; uint8_t status; } ufm_msg_carrier_rate_t;   /**< [m/s, m/s, rad/s] */
typedef struct { uint8_t state, law, fault; uint32_t misses, cycle; } ufm_msg_ctrl_status_t;
typedef struct { uint8_t state, mode, fault; double sim_time; } ufm_msg_plant_status_t; /**< sim_time [s] */

/** Outcome of encoding or decoding one frame. */
typedef enum {
    UFM_CAN_OK = 0,
    UFM_CAN_CLAMPED,       /**< encoded, but at least one value was clamped to its range */
    UFM_CAN_E_NONFINITE,   /**< refused to encode: a value is NaN or infinite */
    UFM_CAN_E_ID,          /**< frame has an unknown or unexpected identifier */
    UFM_CAN_E_DLC,         /**< frame has the wrong length */
    UFM_CAN_E_CRC,         /**< CRC-8 mismatch */
    UFM_CAN_E_RANGE,       /**< a raw value outside its signal range (corrupt frame) */
    UFM_CAN_E_ARG          /**< a NULL pointer or similar programming error */
} ufm_can_status_t;

/** Short text for a status code. */
const char *ufm_can_strerror(ufm_can_status_t st);

/** CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xorout 0xFF) over @p n bytes. */
uint8_t ufm_can_crc8(const uint8_t *data, int n);

/* Encoders: fill @p f (id, dlc, data; t_ns untouched) with the message and the 4-bit @p counter.
 * Return UFM_CAN_OK, UFM_CAN_CLAMPED, or an error (then @p f is not a valid frame to send). */
ufm_can_status_t ufm_can_encode_torque(const ufm_msg_torque_t *m, uint8_t counter, ufm_can_frame_t *f);
ufm_can_status_t ufm_can_encode_joints(const ufm_msg_joints_t *m, uint8_t counter, ufm_can_frame_t *f);
ufm_can_status_t ufm_can_encode_strain(const ufm_msg_strain_t *m, uint8_t counter, ufm_can_frame_t *f);
ufm_can_status_t ufm_can_encode_carrier_pose(const ufm_msg_carrier_pose_t *m, uint8_t counter, ufm_can_frame_t *f);
ufm_can_status_t ufm_can_encode_carrier_rate(const ufm_msg_carrier_rate_t *m, uint8_t counter, ufm_can_frame_t *f);
ufm_can_status_t ufm_can_encode_ctrl_status(const ufm_msg_ctrl_status_t *m, uint8_t counter, ufm_can_frame_t *f);
ufm_can_status_t ufm_can_encode_plant_status(const ufm_msg_plant_status_t *m, uint8_t counter, ufm_can_frame_t *f);

/* Decoders: check id, length, CRC (where the message has one) and raw ranges, then convert.
 * On any error @p m and @p counter are left untouched. */
ufm_can_status_t ufm_can_decode_torque(const ufm_can_frame_t *f, ufm_msg_torque_t *m, uint8_t *counter);
ufm_can_status_t ufm_can_decode_joints(const ufm_can_frame_t *f, ufm_msg_joints_t *m, uint8_t *counter);
ufm_can_status_t ufm_can_decode_strain(const ufm_can_frame_t *f, ufm_msg_strain_t *m, uint8_t *counter);
ufm_can_status_t ufm_can_decode_carrier_pose(const ufm_can_frame_t *f, ufm_msg_carrier_pose_t *m, uint8_t *counter);
ufm_can_status_t ufm_can_decode_carrier_rate(const ufm_can_frame_t *f, ufm_msg_carrier_rate_t *m, uint8_t *counter);
ufm_can_status_t ufm_can_decode_ctrl_status(const ufm_can_frame_t *f, ufm_msg_ctrl_status_t *m, uint8_t *counter);
ufm_can_status_t ufm_can_decode_plant_status(const ufm_can_frame_t *f, ufm_msg_plant_status_t *m, uint8_t *counter);

/** Frames at most this many counters behind the newest accepted one are taken as late (reordered
 *  or delayed) rather than as the 13-15 frames a 4-bit counter would otherwise imply were lost.
 *  The fault transport's reorder swaps neighbours and a 2-period jitter moves a frame by at most
 *  2; a real burst of 16 - 3 = 13 to 15 lost frames then costs at most 3 more refused frames. */
#define UFM_CAN_SEQ_LATE_WINDOW 3

/** Lockstep (a sensor set, then the torque command answering its counter): a node gives its peer
 *  up after this many seconds of wall time without its next frame, and after UFM_LOCKSTEP_START_S
 *  without its first (the peer's process may take seconds to start on a loaded machine or in an
 *  emulated VM). */
#define UFM_LOCKSTEP_GIVE_UP_S 2
#define UFM_LOCKSTEP_START_S 30

/** Rolling-counter bookkeeping for one received message stream. */
typedef struct {
    int have;          /**< 0 until the first frame */
    uint8_t last;      /**< counter of the newest accepted frame */
    uint16_t missing;  /**< bit c: counter c was skipped (counted lost) within the late window */
    uint64_t received; /**< frames accepted */
    uint64_t lost;     /**< frames skipped by the counter and not (yet) seen late */
    uint64_t repeated; /**< frames with the newest counter again (duplicates, re-sends) */
    uint64_t late;     /**< frames within UFM_CAN_SEQ_LATE_WINDOW behind the newest: refused */
} ufm_can_seq_t;

/**
 * Account for a frame with counter @p c. Returns the number of frames missing before it (0 for
 * the expected counter) if it is to be used; -1 if it repeats the newest counter (a duplicate);
 * -2 if it is late: 1 to UFM_CAN_SEQ_LATE_WINDOW behind the newest (older data than what the
 * node already has, so it must not overwrite it; a late frame that had been counted lost is
 * moved from lost to late).
 */
int ufm_can_seq_update(ufm_can_seq_t *s, uint8_t c);

#ifdef __cplusplus
}
#endif
#endif
