/* Reads "<message> <counter> <values...>" lines on stdin and prints the frames our codec encodes as
 * "<id hex> <status> <data hex>", for test_can_dbc_agreement.py. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ufm/can_protocol.h"

int main(void)
{
    char name[32];
    unsigned counter;
    while (scanf("%31s %u", name, &counter) == 2) {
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
