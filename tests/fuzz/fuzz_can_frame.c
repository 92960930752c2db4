/* libFuzzer target: the receive path of the CAN protocol.
 *
 * The input is a sequence of 11-byte records, each one frame: id selector (2 bytes), dlc (1 byte,
 * 0..15 so that lengths the transports never hand out are tried too), data (8 bytes). The first
 * byte is the mailbox's accept mask. Every frame goes through every ufm_can_decode_* and through
 * one ufm_can_mailbox_put of a mailbox that lives for the whole input (so counters and duplicates
 * are exercised). Properties checked, abort() on any violation:
 *   - a decoder that refuses leaves its outputs untouched; one that accepts gives finite values
 *     inside the DBC's signal ranges and enumerations inside theirs, and a counter 0..15;
 *   - round trip: encode(decode(f)) with the decoded counter returns UFM_CAN_OK (no clamping) and
 *     gives back every byte of f that a signal covers (unused bits encode as 0);
 *   - the mailbox refuses exactly what the decoder refuses (plus repeats and unexpected ids),
 *     counts every refusal in exactly one counter, and a refused frame changes no value, time,
 *     counter or fresh bit; an accepted one stores exactly the decoded message. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ufm/can_mailbox.h"
#include "ufm/can_protocol.h"
#include "ufm_can_limits.h" /* generated from protocol/ufm.dbc */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define REQUIRE(c)                                                                       \
    do {                                                                                 \
        if (!(c)) {                                                                      \
            fprintf(stderr, "fuzz_can_frame: property failed: %s (line %d)\n", #c, __LINE__); \
            abort();                                                                     \
        }                                                                                \
    } while (0)

static const uint32_t k_ids[] = {UFM_CAN_ID_TORQUE_CMD,   UFM_CAN_ID_JOINT_ANGLES, UFM_CAN_ID_STRAIN,
                                 UFM_CAN_ID_CARRIER_POSE, UFM_CAN_ID_CARRIER_RATE, UFM_CAN_ID_CTRL_STATUS,
                                 UFM_CAN_ID_PLANT_STATUS};

/* Bits of the 8 data bytes that some signal covers, per message (from protocol/ufm.dbc). */
static const uint64_t k_used[] = {
    ~0ull,                  /* TorqueCmd: 24+24+4+4+8 */
    ~0ull,                  /* JointAngles: 26+26+4+8 */
    ~0ull,                  /* Strain: 24+24+4+4+8 */
    ~0ull,                  /* CarrierPose: 20+20+16+4+4 */
    (1ull << 56) - 1,       /* CarrierRate: bits 0..55 */
    (1ull << 60) - 1,       /* CtrlStatus: bits 0..59 */
    ((1ull << 48) - 1) | (0xFFFull << 52), /* PlantStatus: bits 0..47, counter 52..55, CRC */
};

static uint64_t le64(const uint8_t *d)
{
    uint64_t v = 0;
    for (int i = 7; i >= 0; --i)
        v = v << 8 | d[i];
    return v;
}

static int in(double v, double lo, double hi) { return isfinite(v) && v >= lo && v <= hi; }

#define SENTINEL 0xA5

/* Decode @p f as every message; check the decoder properties. Returns the status of the decoder
 * that matches f->id (UFM_CAN_E_ID if none) and leaves its message in *out. */
typedef union {
    ufm_msg_torque_t torque;
    ufm_msg_joints_t joints;
    ufm_msg_strain_t strain;
    ufm_msg_carrier_pose_t pose;
    ufm_msg_carrier_rate_t rate;
    ufm_msg_ctrl_status_t cs;
    ufm_msg_plant_status_t ps;
} msg_t;

static void check_roundtrip(const ufm_can_frame_t *f, int k, ufm_can_status_t enc, const ufm_can_frame_t *g)
{
    REQUIRE(enc == UFM_CAN_OK);
    REQUIRE(g->id == f->id && g->dlc == 8);
    REQUIRE((le64(g->data) & k_used[k]) == (le64(f->data) & k_used[k]));
    REQUIRE((le64(g->data) & ~k_used[k]) == 0);
}

static ufm_can_status_t decode_all(const ufm_can_frame_t *f, msg_t *out)
{
    ufm_can_status_t match = UFM_CAN_E_ID;
    for (int k = 0; k < 7; ++k) {
        msg_t m, before;
        memset(&m, SENTINEL, sizeof m);
        before = m;
        uint8_t c = SENTINEL;
        ufm_can_frame_t g;
        memset(&g, 0, sizeof g);
        ufm_can_status_t st = UFM_CAN_E_ARG;
        switch (k) {
        case 0:
            st = ufm_can_decode_torque(f, &m.torque, &c);
            if (st == UFM_CAN_OK) {
                REQUIRE(in(m.torque.tau[0], UFM_CAN_TORQUE_CMD_TAU1_MIN, UFM_CAN_TORQUE_CMD_TAU1_MAX));
                REQUIRE(in(m.torque.tau[1], UFM_CAN_TORQUE_CMD_TAU2_MIN, UFM_CAN_TORQUE_CMD_TAU2_MAX));
                REQUIRE(m.torque.mode <= UFM_TORQUE_MODE_END);
                check_roundtrip(f, k, ufm_can_encode_torque(&m.torque, c, &g), &g);
            }
            break;
        case 1:
            st = ufm_can_decode_joints(f, &m.joints, &c);
            if (st == UFM_CAN_OK) {
                REQUIRE(in(m.joints.theta[0], UFM_CAN_JOINT_ANGLES_THETA1_MIN, UFM_CAN_JOINT_ANGLES_THETA1_MAX));
                REQUIRE(in(m.joints.theta[1], UFM_CAN_JOINT_ANGLES_THETA2_MIN, UFM_CAN_JOINT_ANGLES_THETA2_MAX));
                check_roundtrip(f, k, ufm_can_encode_joints(&m.joints, c, &g), &g);
            }
            break;
        case 2:
            st = ufm_can_decode_strain(f, &m.strain, &c);
            if (st == UFM_CAN_OK) {
                REQUIRE(in(m.strain.strain[0], UFM_CAN_STRAIN_STRAIN1_MIN, UFM_CAN_STRAIN_STRAIN1_MAX));
                REQUIRE(in(m.strain.strain[1], UFM_CAN_STRAIN_STRAIN2_MIN, UFM_CAN_STRAIN_STRAIN2_MAX));
                REQUIRE(m.strain.valid_mask <= 15);
                check_roundtrip(f, k, ufm_can_encode_strain(&m.strain, c, &g), &g);
            }
            break;
        case 3:
            st = ufm_can_decode_carrier_pose(f, &m.pose, &c);
            if (st == UFM_CAN_OK) {
                REQUIRE(in(m.pose.x0, UFM_CAN_CARRIER_POSE_X0_MIN, UFM_CAN_CARRIER_POSE_X0_MAX));
                REQUIRE(in(m.pose.y0, UFM_CAN_CARRIER_POSE_Y0_MIN, UFM_CAN_CARRIER_POSE_Y0_MAX));
                REQUIRE(in(m.pose.alpha, UFM_CAN_CARRIER_POSE_ALPHA_MIN, UFM_CAN_CARRIER_POSE_ALPHA_MAX));
                REQUIRE(m.pose.status <= 15);
                check_roundtrip(f, k, ufm_can_encode_carrier_pose(&m.pose, c, &g), &g);
            }
            break;
        case 4:
            st = ufm_can_decode_carrier_rate(f, &m.rate, &c);
            if (st == UFM_CAN_OK) {
                REQUIRE(in(m.rate.vx, UFM_CAN_CARRIER_RATE_VX_MIN, UFM_CAN_CARRIER_RATE_VX_MAX));
                REQUIRE(in(m.rate.vy, UFM_CAN_CARRIER_RATE_VY_MIN, UFM_CAN_CARRIER_RATE_VY_MAX));
                REQUIRE(in(m.rate.valpha, UFM_CAN_CARRIER_RATE_VALPHA_MIN, UFM_CAN_CARRIER_RATE_VALPHA_MAX));
                REQUIRE(m.rate.status <= 15);
                check_roundtrip(f, k, ufm_can_encode_carrier_rate(&m.rate, c, &g), &g);
            }
            break;
        case 5:
            st = ufm_can_decode_ctrl_status(f, &m.cs, &c);
            if (st == UFM_CAN_OK) {
                REQUIRE(m.cs.state <= UFM_CAN_CTRL_STATUS_STATE_MAX && m.cs.law <= UFM_CAN_CTRL_STATUS_LAW_MAX);
                REQUIRE(m.cs.misses <= UFM_CAN_CTRL_STATUS_MISSES_MAX && m.cs.cycle <= UFM_CAN_CTRL_STATUS_CYCLE_MAX);
                check_roundtrip(f, k, ufm_can_encode_ctrl_status(&m.cs, c, &g), &g);
            }
            break;
        case 6:
            st = ufm_can_decode_plant_status(f, &m.ps, &c);
            if (st == UFM_CAN_OK) {
                REQUIRE(m.ps.state <= UFM_CAN_PLANT_STATUS_STATE_MAX && m.ps.mode <= UFM_CAN_PLANT_STATUS_MODE_MAX);
                REQUIRE(in(m.ps.sim_time, UFM_CAN_PLANT_STATUS_SIM_TIME_MIN, UFM_CAN_PLANT_STATUS_SIM_TIME_MAX));
                check_roundtrip(f, k, ufm_can_encode_plant_status(&m.ps, c, &g), &g);
            }
            break;
        }
        if (st == UFM_CAN_OK) {
            REQUIRE(c <= 15);
            REQUIRE(f->id == k_ids[k]);
        } else {
            /* Refused: outputs untouched, and a frame of another id is refused as an id error. */
            REQUIRE(memcmp(&m, &before, sizeof m) == 0 && c == SENTINEL);
            REQUIRE(f->id == k_ids[k] || st == UFM_CAN_E_ID);
            REQUIRE(st == UFM_CAN_E_ID || st == UFM_CAN_E_DLC || st == UFM_CAN_E_CRC || st == UFM_CAN_E_RANGE);
        }
        if (f->id == k_ids[k]) {
            match = st;
            *out = m;
        }
    }
    return match;
}

/* The parts of a mailbox that a refused frame must not change. */
typedef struct {
    ufm_msg_torque_t torque;
    ufm_msg_joints_t joints;
    ufm_msg_strain_t strain;
    ufm_msg_carrier_pose_t carrier_pose;
    ufm_msg_carrier_rate_t carrier_rate;
    ufm_msg_ctrl_status_t ctrl_status;
    ufm_msg_plant_status_t plant_status;
    int64_t t_ns[UFM_MSG_COUNT];
    uint8_t counter[UFM_MSG_COUNT];
    uint64_t fresh;
} values_t;

static void values_of(const ufm_can_mailbox_t *mb, values_t *v)
{
    memset(v, 0, sizeof *v); /* padding too, so that memcmp compares only values */
    memcpy(&v->torque, &mb->torque, sizeof v->torque);
    memcpy(&v->joints, &mb->joints, sizeof v->joints);
    memcpy(&v->strain, &mb->strain, sizeof v->strain);
    memcpy(&v->carrier_pose, &mb->carrier_pose, sizeof v->carrier_pose);
    memcpy(&v->carrier_rate, &mb->carrier_rate, sizeof v->carrier_rate);
    memcpy(&v->ctrl_status, &mb->ctrl_status, sizeof v->ctrl_status);
    memcpy(&v->plant_status, &mb->plant_status, sizeof v->plant_status);
    memcpy(v->t_ns, mb->t_ns, sizeof v->t_ns);
    memcpy(v->counter, mb->counter, sizeof v->counter);
    v->fresh = mb->fresh;
}

static uint64_t refusals(const ufm_can_mailbox_t *mb)
{
    return mb->unknown_id + mb->bad_dlc + mb->bad_crc + mb->bad_range + ufm_can_mailbox_repeated(mb) +
           ufm_can_mailbox_late(mb);
}

/* Whether slot @p s of the mailbox holds exactly the message @p m (field by field). */
static int stored_equals(const ufm_can_mailbox_t *mb, int s, const msg_t *m)
{
    switch (s) {
    case UFM_MSG_TORQUE:
        return mb->torque.tau[0] == m->torque.tau[0] && mb->torque.tau[1] == m->torque.tau[1] &&
               mb->torque.mode == m->torque.mode;
    case UFM_MSG_JOINTS:
        return mb->joints.theta[0] == m->joints.theta[0] && mb->joints.theta[1] == m->joints.theta[1] &&
               mb->joints.applied == m->joints.applied;
    case UFM_MSG_STRAIN:
        return mb->strain.strain[0] == m->strain.strain[0] && mb->strain.strain[1] == m->strain.strain[1] &&
               mb->strain.valid_mask == m->strain.valid_mask;
    case UFM_MSG_CARRIER_POSE:
        return mb->carrier_pose.x0 == m->pose.x0 && mb->carrier_pose.y0 == m->pose.y0 &&
               mb->carrier_pose.alpha == m->pose.alpha && mb->carrier_pose.status == m->pose.status;
    case UFM_MSG_CARRIER_RATE:
        return mb->carrier_rate.vx == m->rate.vx && mb->carrier_rate.vy == m->rate.vy &&
               mb->carrier_rate.valpha == m->rate.valpha && mb->carrier_rate.status == m->rate.status;
    case UFM_MSG_CTRL_STATUS:
        return mb->ctrl_status.state == m->cs.state && mb->ctrl_status.law == m->cs.law &&
               mb->ctrl_status.fault == m->cs.fault && mb->ctrl_status.misses == m->cs.misses &&
               mb->ctrl_status.cycle == m->cs.cycle;
    case UFM_MSG_PLANT_STATUS:
        return mb->plant_status.state == m->ps.state && mb->plant_status.mode == m->ps.mode &&
               mb->plant_status.fault == m->ps.fault && mb->plant_status.sim_time == m->ps.sim_time;
    }
    return 0;
}

/* The decoder of slot @p s alone (for the counter the mailbox must have stored). */
static ufm_can_status_t decode_one(const ufm_can_frame_t *f, int s, msg_t *m, uint8_t *c)
{
    switch (s) {
    case UFM_MSG_TORQUE: return ufm_can_decode_torque(f, &m->torque, c);
    case UFM_MSG_JOINTS: return ufm_can_decode_joints(f, &m->joints, c);
    case UFM_MSG_STRAIN: return ufm_can_decode_strain(f, &m->strain, c);
    case UFM_MSG_CARRIER_POSE: return ufm_can_decode_carrier_pose(f, &m->pose, c);
    case UFM_MSG_CARRIER_RATE: return ufm_can_decode_carrier_rate(f, &m->rate, c);
    case UFM_MSG_CTRL_STATUS: return ufm_can_decode_ctrl_status(f, &m->cs, c);
    case UFM_MSG_PLANT_STATUS: return ufm_can_decode_plant_status(f, &m->ps, c);
    }
    return UFM_CAN_E_ARG;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, data[0] & ((1u << UFM_MSG_COUNT) - 1), 0);
    /* Sentinel values in the slots, so that a refused frame's write would show. */
    mb.joints.theta[0] = 1.5;
    mb.torque.tau[1] = -2.5;
    mb.plant_status.sim_time = 3.25;
    ++data;
    --size;
    int64_t t = 1;
    for (; size >= 11; data += 11, size -= 11) {
        ufm_can_frame_t f;
        uint16_t sel = (uint16_t)(data[0] | data[1] << 8);
        /* Mostly protocol ids (the interesting decoders), sometimes any 11-bit id. */
        f.id = (sel & 0x8000) ? (uint32_t)(sel & 0x7FF) : k_ids[(sel & 0xFF) % 7];
        f.dlc = data[2] & 0x0F;
        memcpy(f.data, data + 3, 8);
        f.t_ns = t++;

        msg_t m;
        ufm_can_status_t st = decode_all(&f, &m);

        values_t before, after;
        values_of(&mb, &before);
        uint64_t ref0 = refusals(&mb);
        const ufm_can_mailbox_t mb0 = mb;
        int s = ufm_can_mailbox_put(&mb, &f);
        values_of(&mb, &after);
        if (s < 0) {
            REQUIRE(memcmp(&before, &after, sizeof before) == 0);
            REQUIRE(refusals(&mb) == ref0 + 1);
            /* ... and in the counter that names the reason */
            int expected = -1;
            for (int k = 0; k < UFM_MSG_COUNT; ++k)
                if (f.id == k_ids[k])
                    expected = k;
            if (expected < 0 || !(mb.accept & UFM_MSG_BIT(expected)))
                REQUIRE(mb.unknown_id == mb0.unknown_id + 1);
            else if (st == UFM_CAN_E_DLC)
                REQUIRE(mb.bad_dlc == mb0.bad_dlc + 1);
            else if (st == UFM_CAN_E_CRC)
                REQUIRE(mb.bad_crc == mb0.bad_crc + 1);
            else if (st == UFM_CAN_E_RANGE)
                REQUIRE(mb.bad_range == mb0.bad_range + 1);
            else
                /* a valid frame with the newest counter again, or with an older one (late) */
                REQUIRE(st == UFM_CAN_OK &&
                        ufm_can_mailbox_repeated(&mb) + ufm_can_mailbox_late(&mb) ==
                            ufm_can_mailbox_repeated(&mb0) + ufm_can_mailbox_late(&mb0) + 1);
        } else {
            REQUIRE(s < UFM_MSG_COUNT && f.id == k_ids[s] && (mb.accept & UFM_MSG_BIT(s)));
            REQUIRE(st == UFM_CAN_OK);
            REQUIRE(refusals(&mb) == ref0);
            REQUIRE(mb.t_ns[s] == f.t_ns && (mb.fresh & UFM_MSG_BIT(s)));
            REQUIRE(stored_equals(&mb, s, &m));
            uint8_t c2 = SENTINEL;
            msg_t again;
            REQUIRE(decode_one(&f, s, &again, &c2) == UFM_CAN_OK);
            REQUIRE(mb.counter[s] == c2);
        }
        if (st != UFM_CAN_OK)
            REQUIRE(s < 0); /* the mailbox never takes what the decoder refuses */
    }
    return 0;
}
