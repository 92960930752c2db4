#define _POSIX_C_SOURCE 200809L
#include "ufm/can_mailbox.h"

#include <string.h>
#include <time.h>

void ufm_can_mailbox_init(ufm_can_mailbox_t *mb, uint32_t accept, uint32_t resend)
{
    memset(mb, 0, sizeof *mb);
    mb->accept = accept;
    mb->resend = resend & accept;
}

static int slot_of(uint32_t id)
{
    switch (id) {
    case UFM_CAN_ID_TORQUE_CMD: return UFM_MSG_TORQUE;
    case UFM_CAN_ID_JOINT_ANGLES: return UFM_MSG_JOINTS;
    case UFM_CAN_ID_STRAIN: return UFM_MSG_STRAIN;
    case UFM_CAN_ID_CARRIER_POSE: return UFM_MSG_CARRIER_POSE;
    case UFM_CAN_ID_CARRIER_RATE: return UFM_MSG_CARRIER_RATE;
    case UFM_CAN_ID_CTRL_STATUS: return UFM_MSG_CTRL_STATUS;
    case UFM_CAN_ID_PLANT_STATUS: return UFM_MSG_PLANT_STATUS;
    }
    return -1;
}

int ufm_can_mailbox_put(ufm_can_mailbox_t *mb, const ufm_can_frame_t *f)
{
    int s = slot_of(f->id);
    if (s < 0 || !(mb->accept & UFM_MSG_BIT(s))) {
        mb->unknown_id++;
        return -1;
    }
    /* Decode into a scratch copy: a refused frame must not touch the latest good value. */
    union {
        ufm_msg_torque_t torque;
        ufm_msg_joints_t joints;
        ufm_msg_strain_t strain;
        ufm_msg_carrier_pose_t pose;
        ufm_msg_carrier_rate_t rate;
        ufm_msg_ctrl_status_t cs;
        ufm_msg_plant_status_t ps;
    } m;
    uint8_t c = 0;
    ufm_can_status_t st = UFM_CAN_E_ID;
    switch (s) {
    case UFM_MSG_TORQUE: st = ufm_can_decode_torque(f, &m.torque, &c); break;
    case UFM_MSG_JOINTS: st = ufm_can_decode_joints(f, &m.joints, &c); break;
    case UFM_MSG_STRAIN: st = ufm_can_decode_strain(f, &m.strain, &c); break;
    case UFM_MSG_CARRIER_POSE: st = ufm_can_decode_carrier_pose(f, &m.pose, &c); break;
    case UFM_MSG_CARRIER_RATE: st = ufm_can_decode_carrier_rate(f, &m.rate, &c); break;
    case UFM_MSG_CTRL_STATUS: st = ufm_can_decode_ctrl_status(f, &m.cs, &c); break;
    case UFM_MSG_PLANT_STATUS: st = ufm_can_decode_plant_status(f, &m.ps, &c); break;
    }
    switch (st) {
    case UFM_CAN_OK: break;
    case UFM_CAN_E_DLC: mb->bad_dlc++; return -1;
    case UFM_CAN_E_CRC: mb->bad_crc++; return -1;
    case UFM_CAN_E_RANGE: mb->bad_range++; return -1;
    default: mb->unknown_id++; return -1;
    }
    if ((mb->resend & UFM_MSG_BIT(s)) && mb->seq[s].have && (c & 0x0F) == mb->seq[s].last) {
        mb->resent[s]++;
        return -1; /* the peer's retry of what we have: counted apart from the faults */
    }
    if (ufm_can_seq_update(&mb->seq[s], c) < 0)
        return -1; /* a repeat of the frame we already have, or older data than it (late) */
    switch (s) {
    case UFM_MSG_TORQUE: mb->torque = m.torque; break;
    case UFM_MSG_JOINTS: mb->joints = m.joints; break;
    case UFM_MSG_STRAIN: mb->strain = m.strain; break;
    case UFM_MSG_CARRIER_POSE: mb->carrier_pose = m.pose; break;
    case UFM_MSG_CARRIER_RATE: mb->carrier_rate = m.rate; break;
    case UFM_MSG_CTRL_STATUS: mb->ctrl_status = m.cs; break;
    case UFM_MSG_PLANT_STATUS: mb->plant_status = m.ps; break;
    }
    mb->t_ns[s] = f->t_ns;
    mb->counter[s] = c;
    mb->fresh |= UFM_MSG_BIT(s);
    return s;
}

/* The sum over the slots of one per-slot counter. */
#define SUM_OVER_SLOTS(mb, field)                                                                  \
    uint64_t n = 0;                                                                                \
    for (int s = 0; s < UFM_MSG_COUNT; ++s)                                                        \
        n += (mb)->field;                                                                          \
    return n

uint64_t ufm_can_mailbox_lost(const ufm_can_mailbox_t *mb) { SUM_OVER_SLOTS(mb, seq[s].lost); }

uint64_t ufm_can_mailbox_late(const ufm_can_mailbox_t *mb) { SUM_OVER_SLOTS(mb, seq[s].late); }

uint64_t ufm_can_mailbox_repeated(const ufm_can_mailbox_t *mb) { SUM_OVER_SLOTS(mb, seq[s].repeated); }

uint64_t ufm_can_mailbox_resent(const ufm_can_mailbox_t *mb) { SUM_OVER_SLOTS(mb, resent[s]); }

uint64_t ufm_can_mailbox_accepted(const ufm_can_mailbox_t *mb) { SUM_OVER_SLOTS(mb, seq[s].received); }

uint64_t ufm_can_mailbox_refused(const ufm_can_mailbox_t *mb)
{
    return ufm_can_mailbox_resent(mb) + ufm_can_mailbox_repeated(mb) + ufm_can_mailbox_late(mb) +
           mb->unknown_id + mb->bad_dlc + mb->bad_crc + mb->bad_range;
}

int ufm_can_mailbox_drain(ufm_can_mailbox_t *mb, ufm_can_bus_t *bus, ufm_clock_t *clock,
                          int64_t timeout_ns, int64_t seen_ns[UFM_MSG_COUNT])
{
    int n = 0;
    ufm_can_frame_t f;
    while (n < UFM_CAN_DRAIN_MAX && ufm_can_bus_recv(bus, &f, n == 0 ? timeout_ns : 0) == UFM_BUS_OK) {
        const int slot = ufm_can_mailbox_put(mb, &f);
        if (slot >= 0)
            seen_ns[slot] = ufm_clock_now(clock);
        ++n;
    }
    return n;
}
