#include "ufm/can_protocol.h"

#include <math.h>
#include <string.h>

#include "ufm_can.h"        /* generated from protocol/ufm.dbc by cantools */
#include "ufm_can_limits.h" /* generated from protocol/ufm.dbc by gen_can_limits.py */

/* The identifiers in our header must be the DBC's. */
_Static_assert(UFM_CAN_ID_TORQUE_CMD == UFM_CAN_TORQUE_CMD_FRAME_ID, "DBC id");
_Static_assert(UFM_CAN_ID_JOINT_ANGLES == UFM_CAN_JOINT_ANGLES_FRAME_ID, "DBC id");
_Static_assert(UFM_CAN_ID_STRAIN == UFM_CAN_STRAIN_FRAME_ID, "DBC id");
_Static_assert(UFM_CAN_ID_CARRIER_POSE == UFM_CAN_CARRIER_POSE_FRAME_ID, "DBC id");
_Static_assert(UFM_CAN_ID_CARRIER_RATE == UFM_CAN_CARRIER_RATE_FRAME_ID, "DBC id");
_Static_assert(UFM_CAN_ID_CTRL_STATUS == UFM_CAN_CTRL_STATUS_FRAME_ID, "DBC id");
_Static_assert(UFM_CAN_ID_PLANT_STATUS == UFM_CAN_PLANT_STATUS_FRAME_ID, "DBC id");

const char *ufm_can_strerror(ufm_can_status_t st)
{
    switch (st) {
    case UFM_CAN_OK: return "ok";
    case UFM_CAN_CLAMPED: return "value clamped to its signal range";
    case UFM_CAN_E_NONFINITE: return "non-finite value refused";
    case UFM_CAN_E_ID: return "unexpected identifier";
    case UFM_CAN_E_DLC: return "wrong data length";
    case UFM_CAN_E_CRC: return "CRC mismatch";
    case UFM_CAN_E_RANGE: return "raw value out of range";
    case UFM_CAN_E_ARG: return "bad argument";
    }
    return "unknown status";
}

uint8_t ufm_can_crc8(const uint8_t *data, int n)
{
    uint8_t crc = 0xFF;
    for (int i = 0; i < n; ++i) {
        crc ^= data[i];
        for (int b = 0; b < 8; ++b)
            crc = (uint8_t)((crc & 0x80) ? (crc << 1) ^ 0x1D : crc << 1);
    }
    return (uint8_t)(crc ^ 0xFF);
}

/* Clamp @p v into [lo, hi], noting in @p clamped whether it had to. NaN never reaches here. */
static double clamp(double v, double lo, double hi, int *clamped)
{
    if (v < lo) { *clamped = 1; return lo; }
    if (v > hi) { *clamped = 1; return hi; }
    return v;
}

/* Encode signal SIG of message MSG (generated names msg / MSG) from the double value V. */
#define ENC(msg, MSG, sig, SIG, V) \
    raw.sig = ufm_can_##msg##_##sig##_encode(clamp((V), UFM_CAN_##MSG##_##SIG##_MIN, UFM_CAN_##MSG##_##SIG##_MAX, &clamped))
#define IN_RANGE(msg, sig) ufm_can_##msg##_##sig##_is_in_range(raw.sig)
#define DEC(msg, sig) ufm_can_##msg##_##sig##_decode(raw.sig)

static ufm_can_status_t finish(ufm_can_frame_t *f, uint32_t id, int packed, int with_crc, int clamped)
{
    if (packed != 8)
        return UFM_CAN_E_ARG;
    if (with_crc)
        f->data[7] = ufm_can_crc8(f->data, 7);
    f->id = id;
    f->dlc = 8;
    return clamped ? UFM_CAN_CLAMPED : UFM_CAN_OK;
}

static ufm_can_status_t check(const ufm_can_frame_t *f, uint32_t id, int with_crc)
{
    if (!f)
        return UFM_CAN_E_ARG;
    if (f->id != id)
        return UFM_CAN_E_ID;
    if (f->dlc != 8)
        return UFM_CAN_E_DLC;
    if (with_crc && f->data[7] != ufm_can_crc8(f->data, 7))
        return UFM_CAN_E_CRC;
    return UFM_CAN_OK;
}

ufm_can_status_t ufm_can_encode_torque(const ufm_msg_torque_t *m, uint8_t counter, ufm_can_frame_t *f)
{
    if (!m || !f)
        return UFM_CAN_E_ARG;
    if (!isfinite(m->tau[0]) || !isfinite(m->tau[1]))
        return UFM_CAN_E_NONFINITE;
    struct ufm_can_torque_cmd_t raw = {0};
    int clamped = 0;
    ENC(torque_cmd, TORQUE_CMD, tau1, TAU1, m->tau[0]);
    ENC(torque_cmd, TORQUE_CMD, tau2, TAU2, m->tau[1]);
    ENC(torque_cmd, TORQUE_CMD, mode, MODE, (double)m->mode);
    raw.counter = counter & 0x0F;
    return finish(f, UFM_CAN_ID_TORQUE_CMD, ufm_can_torque_cmd_pack(f->data, &raw, 8), 1, clamped);
}

ufm_can_status_t ufm_can_decode_torque(const ufm_can_frame_t *f, ufm_msg_torque_t *m, uint8_t *counter)
{
    ufm_can_status_t st = check(f, UFM_CAN_ID_TORQUE_CMD, 1);
    if (st != UFM_CAN_OK)
        return st;
    struct ufm_can_torque_cmd_t raw;
    if (!m || !counter || ufm_can_torque_cmd_unpack(&raw, f->data, f->dlc) != 0)
        return UFM_CAN_E_ARG;
    if (!IN_RANGE(torque_cmd, tau1) || !IN_RANGE(torque_cmd, tau2) || !IN_RANGE(torque_cmd, mode))
        return UFM_CAN_E_RANGE;
    m->tau[0] = DEC(torque_cmd, tau1);
    m->tau[1] = DEC(torque_cmd, tau2);
    m->mode = raw.mode;
    *counter = raw.counter;
    return UFM_CAN_OK;
}

ufm_can_status_t ufm_can_encode_joints(const ufm_msg_joints_t *m, uint8_t counter, ufm_can_frame_t *f)
{
    if (!m || !f)
        return UFM_CAN_E_ARG;
    if (!isfinite(m->theta[0]) || !isfinite(m->theta[1]))
        return UFM_CAN_E_NONFINITE;
    struct ufm_can_joint_angles_t raw = {0};
    int clamped = 0;
    ENC(joint_angles, JOINT_ANGLES, theta1, THETA1, m->theta[0]);
    ENC(joint_angles, JOINT_ANGLES, theta2, THETA2, m->theta[1]);
    raw.applied = m->applied & 0x0F;
    raw.counter = counter & 0x0F;
    return finish(f, UFM_CAN_ID_JOINT_ANGLES, ufm_can_joint_angles_pack(f->data, &raw, 8), 1, clamped);
}

ufm_can_status_t ufm_can_decode_joints(const ufm_can_frame_t *f, ufm_msg_joints_t *m, uint8_t *counter)
{
    ufm_can_status_t st = check(f, UFM_CAN_ID_JOINT_ANGLES, 1);
    if (st != UFM_CAN_OK)
        return st;
    struct ufm_can_joint_angles_t raw;
    if (!m || !counter || ufm_can_joint_angles_unpack(&raw, f->data, f->dlc) != 0)
        return UFM_CAN_E_ARG;
    if (!IN_RANGE(joint_angles, theta1) || !IN_RANGE(joint_angles, theta2))
        return UFM_CAN_E_RANGE;
    m->theta[0] = DEC(joint_angles, theta1);
    m->theta[1] = DEC(joint_angles, theta2);
    m->applied = raw.applied;
    *counter = raw.counter;
    return UFM_CAN_OK;
}

ufm_can_status_t ufm_can_encode_strain(const ufm_msg_strain_t *m, uint8_t counter, ufm_can_frame_t *f)
{
    if (!m || !f)
        return UFM_CAN_E_ARG;
    if (!isfinite(m->strain[0]) || !isfinite(m->strain[1]))
        return UFM_CAN_E_NONFINITE;
    struct ufm_can_strain_t raw = {0};
    int clamped = 0;
    ENC(strain, STRAIN, strain1, STRAIN1, m->strain[0]);
    ENC(strain, STRAIN, strain2, STRAIN2, m->strain[1]);
    raw.status = m->valid_mask & 0x0F;
    raw.counter = counter & 0x0F;
    return finish(f, UFM_CAN_ID_STRAIN, ufm_can_strain_pack(f->data, &raw, 8), 1, clamped);
}

ufm_can_status_t ufm_can_decode_strain(const ufm_can_frame_t *f, ufm_msg_strain_t *m, uint8_t *counter)
{
    ufm_can_status_t st = check(f, UFM_CAN_ID_STRAIN, 1);
    if (st != UFM_CAN_OK)
        return st;
    struct ufm_can_strain_t raw;
    if (!m || !counter || ufm_can_strain_unpack(&raw, f->data, f->dlc) != 0)
        return UFM_CAN_E_ARG;
    if (!IN_RANGE(strain, strain1) || !IN_RANGE(strain, strain2))
        return UFM_CAN_E_RANGE;
    m->strain[0] = DEC(strain, strain1);
    m->strain[1] = DEC(strain, strain2);
    m->valid_mask = raw.status;
    *counter = raw.counter;
    return UFM_CAN_OK;
}

ufm_can_status_t ufm_can_encode_carrier_pose(const ufm_msg_carrier_pose_t *m, uint8_t counter, ufm_can_frame_t *f)
{
    if (!m || !f)
        return UFM_CAN_E_ARG;
    if (!isfinite(m->x0) || !isfinite(m->y0) || !isfinite(m->alpha))
        return UFM_CAN_E_NONFINITE;
    struct ufm_can_carrier_pose_t raw = {0};
    int clamped = 0;
    ENC(carrier_pose, CARRIER_POSE, x0, X0, m->x0);
    ENC(carrier_pose, CARRIER_POSE, y0, Y0, m->y0);
    ENC(carrier_pose, CARRIER_POSE, alpha, ALPHA, m->alpha);
    raw.status = m->status & 0x0F;
    raw.counter = counter & 0x0F;
    return finish(f, UFM_CAN_ID_CARRIER_POSE, ufm_can_carrier_pose_pack(f->data, &raw, 8), 0, clamped);
}

ufm_can_status_t ufm_can_decode_carrier_pose(const ufm_can_frame_t *f, ufm_msg_carrier_pose_t *m, uint8_t *counter)
{
    ufm_can_status_t st = check(f, UFM_CAN_ID_CARRIER_POSE, 0);
    if (st != UFM_CAN_OK)
        return st;
    struct ufm_can_carrier_pose_t raw;
    if (!m || !counter || ufm_can_carrier_pose_unpack(&raw, f->data, f->dlc) != 0)
        return UFM_CAN_E_ARG;
    if (!IN_RANGE(carrier_pose, x0) || !IN_RANGE(carrier_pose, y0) || !IN_RANGE(carrier_pose, alpha))
        return UFM_CAN_E_RANGE;
    m->x0 = DEC(carrier_pose, x0);
    m->y0 = DEC(carrier_pose, y0);
    m->alpha = DEC(carrier_pose, alpha);
    m->status = raw.status;
    *counter = raw.counter;
    return UFM_CAN_OK;
}

ufm_can_status_t ufm_can_encode_carrier_rate(const ufm_msg_carrier_rate_t *m, uint8_t counter, ufm_can_frame_t *f)
{
    if (!m || !f)
        return UFM_CAN_E_ARG;
    if (!isfinite(m->vx) || !isfinite(m->vy) || !isfinite(m->valpha))
        return UFM_CAN_E_NONFINITE;
    struct ufm_can_carrier_rate_t raw = {0};
    int clamped = 0;
    ENC(carrier_rate, CARRIER_RATE, vx, VX, m->vx);
    ENC(carrier_rate, CARRIER_RATE, vy, VY, m->vy);
    ENC(carrier_rate, CARRIER_RATE, valpha, VALPHA, m->valpha);
    raw.status = m->status & 0x0F;
    raw.counter = counter & 0x0F;
    return finish(f, UFM_CAN_ID_CARRIER_RATE, ufm_can_carrier_rate_pack(f->data, &raw, 8), 0, clamped);
}

ufm_can_status_t ufm_can_decode_carrier_rate(const ufm_can_frame_t *f, ufm_msg_carrier_rate_t *m, uint8_t *counter)
{
    ufm_can_status_t st = check(f, UFM_CAN_ID_CARRIER_RATE, 0);
    if (st != UFM_CAN_OK)
        return st;
    struct ufm_can_carrier_rate_t raw;
    if (!m || !counter || ufm_can_carrier_rate_unpack(&raw, f->data, f->dlc) != 0)
        return UFM_CAN_E_ARG;
    if (!IN_RANGE(carrier_rate, vx) || !IN_RANGE(carrier_rate, vy) || !IN_RANGE(carrier_rate, valpha))
        return UFM_CAN_E_RANGE;
    m->vx = DEC(carrier_rate, vx);
    m->vy = DEC(carrier_rate, vy);
    m->valpha = DEC(carrier_rate, valpha);
    m->status = raw.status;
    *counter = raw.counter;
    return UFM_CAN_OK;
}

ufm_can_status_t ufm_can_encode_ctrl_status(const ufm_msg_ctrl_status_t *m, uint8_t counter, ufm_can_frame_t *f)
{
    if (!m || !f)
        return UFM_CAN_E_ARG;
    struct ufm_can_ctrl_status_t raw = {0};
    int clamped = 0;
    ENC(ctrl_status, CTRL_STATUS, state, STATE, (double)m->state);
    ENC(ctrl_status, CTRL_STATUS, law, LAW, (double)m->law);
    ENC(ctrl_status, CTRL_STATUS, fault, FAULT, (double)m->fault);
    ENC(ctrl_status, CTRL_STATUS, misses, MISSES, (double)m->misses); /* saturates */
    raw.cycle = m->cycle & 0xFFFFFFu; /* a rolling cycle identifier, modulo 2^24 by definition */
    raw.counter = counter & 0x0F;
    return finish(f, UFM_CAN_ID_CTRL_STATUS, ufm_can_ctrl_status_pack(f->data, &raw, 8), 0, clamped);
}

ufm_can_status_t ufm_can_decode_ctrl_status(const ufm_can_frame_t *f, ufm_msg_ctrl_status_t *m, uint8_t *counter)
{
    ufm_can_status_t st = check(f, UFM_CAN_ID_CTRL_STATUS, 0);
    if (st != UFM_CAN_OK)
        return st;
    struct ufm_can_ctrl_status_t raw;
    if (!m || !counter || ufm_can_ctrl_status_unpack(&raw, f->data, f->dlc) != 0)
        return UFM_CAN_E_ARG;
    if (!IN_RANGE(ctrl_status, state) || !IN_RANGE(ctrl_status, law))
        return UFM_CAN_E_RANGE;
    m->state = raw.state;
    m->law = raw.law;
    m->fault = raw.fault;
    m->misses = raw.misses;
    m->cycle = raw.cycle;
    *counter = raw.counter;
    return UFM_CAN_OK;
}

ufm_can_status_t ufm_can_encode_plant_status(const ufm_msg_plant_status_t *m, uint8_t counter, ufm_can_frame_t *f)
{
    if (!m || !f)
        return UFM_CAN_E_ARG;
    if (!isfinite(m->sim_time))
        return UFM_CAN_E_NONFINITE;
    struct ufm_can_plant_status_t raw = {0};
    int clamped = 0;
    ENC(plant_status, PLANT_STATUS, state, STATE, (double)m->state);
    ENC(plant_status, PLANT_STATUS, mode, MODE, (double)m->mode);
    ENC(plant_status, PLANT_STATUS, fault, FAULT, (double)m->fault);
    ENC(plant_status, PLANT_STATUS, sim_time, SIM_TIME, m->sim_time);
    raw.counter = counter & 0x0F;
    /* CRC'd: its sim_time is the controller's mission clock */
    return finish(f, UFM_CAN_ID_PLANT_STATUS, ufm_can_plant_status_pack(f->data, &raw, 8), 1, clamped);
}

ufm_can_status_t ufm_can_decode_plant_status(const ufm_can_frame_t *f, ufm_msg_plant_status_t *m, uint8_t *counter)
{
    ufm_can_status_t st = check(f, UFM_CAN_ID_PLANT_STATUS, 1);
    if (st != UFM_CAN_OK)
        return st;
    struct ufm_can_plant_status_t raw;
    if (!m || !counter || ufm_can_plant_status_unpack(&raw, f->data, f->dlc) != 0)
        return UFM_CAN_E_ARG;
    /* bits 48..51 are reserved: inside the CRC, so a frame with them set would not come back
     * from encode(decode(f)); no encoder sets them */
    if (!IN_RANGE(plant_status, state) || !IN_RANGE(plant_status, mode) || (f->data[6] & 0x0F))
        return UFM_CAN_E_RANGE;
    m->state = raw.state;
    m->mode = raw.mode;
    m->fault = raw.fault;
    m->sim_time = DEC(plant_status, sim_time);
    *counter = raw.counter;
    return UFM_CAN_OK;
}

int ufm_can_seq_update(ufm_can_seq_t *s, uint8_t c)
{
    c &= 0x0F;
    if (!s->have) {
        s->have = 1;
        s->last = c;
        s->missing = 0;
        s->received++;
        return 0;
    }
    if (c == s->last) {
        s->repeated++;
        return -1;
    }
    const int behind = (s->last - c) & 0x0F;
    if (behind <= UFM_CAN_SEQ_LATE_WINDOW) {
        s->late++;
        if (s->missing & (1u << c)) {
            s->missing &= (uint16_t)~(1u << c);
            s->lost--;
        }
        return -2;
    }
    /* A 4-bit counter cannot tell 16 lost frames from none: watchdogs on time cover that. */
    const int gap = (c - s->last - 1) & 0x0F;
    for (int k = 1; k <= gap; ++k)
        s->missing |= (uint16_t)(1u << ((s->last + k) & 0x0F));
    s->lost += (uint64_t)gap;
    s->received++;
    s->last = c;
    /* Only the window behind the new newest frame can still come late. */
    uint16_t keep = 0;
    for (int k = 1; k <= UFM_CAN_SEQ_LATE_WINDOW; ++k)
        keep |= (uint16_t)(1u << ((c - k) & 0x0F));
    s->missing &= keep;
    return gap;
}
