/* Reads "<message> <counter> <values...>" lines on stdin and prints the frames our codec encodes as
 * "<id hex> <status> <data hex>"; a line "decode <id hex> <data hex>" is decoded instead, printed
 * as "<status> <counter> <values...>" in the order of encoding (%.17g: exact). For
 * test_can_dbc_agreement.py. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ufm/can_protocol.h"

/* One frame through the decoder of its id. */
static int decode(void)
{
    unsigned id;
    char hex[20];
    if (scanf("%x %19s", &id, hex) != 2)
        return 2;
    ufm_can_frame_t f = {.id = id, .dlc = (uint8_t)(strlen(hex) / 2)};
    for (int i = 0; i < f.dlc && i < 8; ++i) {
        unsigned b;
        if (sscanf(hex + 2 * i, "%2x", &b) != 1)
            return 2;
        f.data[i] = (uint8_t)b;
    }
    uint8_t c = 0;
    ufm_can_status_t st;
    switch (id) {
    case UFM_CAN_ID_TORQUE_CMD: {
        ufm_msg_torque_t m = {0};
        st = ufm_can_decode_torque(&f, &m, &c);
        printf("%d %u %.17g %.17g %u\n", (int)st, c, m.tau[0], m.tau[1], m.mode);
        break;
    }
    case UFM_CAN_ID_JOINT_ANGLES: {
        ufm_msg_joints_t m = {0};
        st = ufm_can_decode_joints(&f, &m, &c);
        printf("%d %u %.17g %.17g %u\n", (int)st, c, m.theta[0], m.theta[1], m.applied);
        break;
    }
    case UFM_CAN_ID_STRAIN: {
        ufm_msg_strain_t m = {0};
        st = ufm_can_decode_strain(&f, &m, &c);
        printf("%d %u %.17g %.17g %u\n", (int)st, c, m.strain[0], m.strain[1], m.valid_mask);
        break;
    }
    case UFM_CAN_ID_CARRIER_POSE: {
        ufm_msg_carrier_pose_t m = {0};
        st = ufm_can_decode_carrier_pose(&f, &m, &c);
        printf("%d %u %.17g %.17g %.17g %u\n", (int)st, c, m.x0, m.y0, m.alpha, m.status);
        break;
    }
    case UFM_CAN_ID_CARRIER_RATE: {
        ufm_msg_carrier_rate_t m = {0};
        st = ufm_can_decode_carrier_rate(&f, &m, &c);
        printf("%d %u %.17g %.17g %.17g %u\n", (int)st, c, m.vx, m.vy, m.valpha, m.status);
        break;
    }
    case UFM_CAN_ID_CTRL_STATUS: {
        ufm_msg_ctrl_status_t m = {0};
        st = ufm_can_decode_ctrl_status(&f, &m, &c);
        printf("%d %u %u %u %u %u %u\n", (int)st, c, m.state, m.law, m.fault, m.misses, m.cycle);
        break;
    }
    case UFM_CAN_ID_PLANT_STATUS: {
        ufm_msg_plant_status_t m = {0};
        st = ufm_can_decode_plant_status(&f, &m, &c);
        printf("%d %u %u %u %u %.17g\n", (int)st, c, m.state, m.mode, m.fault, m.sim_time);
        break;
    }
    default: {
        ufm_msg_torque_t m = {0};
        printf("%d\n", (int)ufm_can_decode_torque(&f, &m, &c)); /* an id no decoder takes */
    }
    }
    return 0;
}

int main(void)
{
    char name[32];
    unsigned counter;
    while (scanf("%31s", name) == 1) {
        if (strcmp(name, "decode") == 0) {
            if (decode() != 0)
                return 2;
            continue;
        }
        if (scanf("%u", &counter) != 1)
            return 2;
        ufm_can_frame_t f = {0};
        ufm_can_status_t st;
        double v[4] = {0};
        if (strcmp(name, "TorqueCmd") == 0) {
            unsigned mode;
            if (scanf("%lf %lf %u", &v[0], &v[1], &mode) != 3) return 2;
            ufm_msg_torque_t m = {{v[0], v[1]}, (uint8_t)mode};
            st = ufm_can_encode_torque(&m, (uint8_t)counter, &f);
        } else if (strcmp(name, "JointAngles") == 0) {
            unsigned applied;
            if (scanf("%lf %lf %u", &v[0], &v[1], &applied) != 3) return 2;
            ufm_msg_joints_t m = {{v[0], v[1]}, (uint8_t)applied};
            st = ufm_can_encode_joints(&m, (uint8_t)counter, &f);
        } else if (strcmp(name, "Strain") == 0) {
            unsigned mask;
            if (scanf("%lf %lf %u", &v[0], &v[1], &mask) != 3) return 2;
            ufm_msg_strain_t m = {{v[0], v[1]}, (uint8_t)mask};
            st = ufm_can_encode_strain(&m, (uint8_t)counter, &f);
        } else if (strcmp(name, "CarrierPose") == 0) {
            unsigned status;
            if (scanf("%lf %lf %lf %u", &v[0], &v[1], &v[2], &status) != 4) return 2;
            ufm_msg_carrier_pose_t m = {v[0], v[1], v[2], (uint8_t)status};
            st = ufm_can_encode_carrier_pose(&m, (uint8_t)counter, &f);
        } else if (strcmp(name, "CarrierRate") == 0) {
            unsigned status;
            if (scanf("%lf %lf %lf %u", &v[0], &v[1], &v[2], &status) != 4) return 2;
            ufm_msg_carrier_rate_t m = {v[0], v[1], v[2], (uint8_t)status};
            st = ufm_can_encode_carrier_rate(&m, (uint8_t)counter, &f);
        } else if (strcmp(name, "CtrlStatus") == 0) {
            unsigned state, law, fault, misses, cycle;
            if (scanf("%u %u %u %u %u", &state, &law, &fault, &misses, &cycle) != 5) return 2;
            ufm_msg_ctrl_status_t m = {(uint8_t)state, (uint8_t)law, (uint8_t)fault, misses, cycle};
            st = ufm_can_encode_ctrl_status(&m, (uint8_t)counter, &f);
        } else if (strcmp(name, "PlantStatus") == 0) {
            unsigned state, mode, fault;
            if (scanf("%u %u %u %lf", &state, &mode, &fault, &v[0]) != 4) return 2;
            ufm_msg_plant_status_t m = {(uint8_t)state, (uint8_t)mode, (uint8_t)fault, v[0]};
            st = ufm_can_encode_plant_status(&m, (uint8_t)counter, &f);
        } else {
            fprintf(stderr, "unknown message %s\n", name);
            return 2;
        }
        printf("%03X %d ", (unsigned)f.id, (int)st);
        for (int i = 0; i < f.dlc; ++i)
            printf("%02X", f.data[i]);
        printf("\n");
    }
    return 0;
}
