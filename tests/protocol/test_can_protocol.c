/* The codec's guarantees: round trips within one quantum, no NaN or infinity ever encoded,
 * out-of-range values clamped (not wrapped), malformed frames refused with a reason, every
 * single-bit corruption of a CRC-protected frame detected, rolling counters accounted. */
#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ufm/can_mailbox.h"
#include "ufm/can_protocol.h"
#include "ufm_check.h"

START_TEST(test_crc8_check_value)
{
    ck_assert_uint_eq(ufm_can_crc8((const uint8_t *)"123456789", 9), 0x4B); /* CRC-8/SAE-J1850 */
}
END_TEST

START_TEST(test_torque_round_trip)
{
    ufm_can_frame_t f;
    for (int i = -50; i <= 50; ++i) {
        ufm_msg_torque_t in = {{i * 123.4567, -i * 7.891}, UFM_TORQUE_MODE_RUN}, out;
        uint8_t c = 0xFF;
        ck_assert_int_eq(ufm_can_encode_torque(&in, (uint8_t)i, &f), UFM_CAN_OK);
        ck_assert_uint_eq(f.id, UFM_CAN_ID_TORQUE_CMD);
        ck_assert_uint_eq(f.dlc, 8);
        ck_assert_int_eq(ufm_can_decode_torque(&f, &out, &c), UFM_CAN_OK);
        ck_assert_double_eq_tol(out.tau[0], in.tau[0], 0.0005 + 1e-9); /* half a quantum */
        ck_assert_double_eq_tol(out.tau[1], in.tau[1], 0.0005 + 1e-9);
        ck_assert_uint_eq(out.mode, UFM_TORQUE_MODE_RUN);
        ck_assert_uint_eq(c, (uint8_t)i & 0x0F);
    }
}
END_TEST

START_TEST(test_sensor_round_trips)
{
    ufm_can_frame_t f;
    uint8_t c;
    ufm_msg_joints_t j = {{3.4033920413889427, -1.2345678}, 11}, jo;
    ck_assert_int_eq(ufm_can_encode_joints(&j, 5, &f), UFM_CAN_OK);
    ck_assert_int_eq(ufm_can_decode_joints(&f, &jo, &c), UFM_CAN_OK);
    ck_assert_double_eq_tol(jo.theta[0], j.theta[0], 4e-7 + 1e-12); /* half of 8e-7 rad */
    ck_assert_double_eq_tol(jo.theta[1], j.theta[1], 4e-7 + 1e-12);
    ck_assert_uint_eq(jo.applied, 11);
    ck_assert_uint_eq(c, 5);

    ufm_msg_strain_t s = {{2.4e-5, -7.3e-4}, 3}, so;
    ck_assert_int_eq(ufm_can_encode_strain(&s, 15, &f), UFM_CAN_OK);
    ck_assert_int_eq(ufm_can_decode_strain(&f, &so, &c), UFM_CAN_OK);
    ck_assert_double_eq_tol(so.strain[0], s.strain[0], 5e-10 + 1e-15);
    ck_assert_double_eq_tol(so.strain[1], s.strain[1], 5e-10 + 1e-15);
    ck_assert_uint_eq(so.valid_mask, 3);

    ufm_msg_carrier_pose_t p = {-0.6283, 0.0628, 0.1257, 1}, po;
    ck_assert_int_eq(ufm_can_encode_carrier_pose(&p, 1, &f), UFM_CAN_OK);
    ck_assert_int_eq(ufm_can_decode_carrier_pose(&f, &po, &c), UFM_CAN_OK);
    ck_assert_double_eq_tol(po.x0, p.x0, 5e-4);
    ck_assert_double_eq_tol(po.alpha, p.alpha, 5e-5);

    ufm_msg_carrier_rate_t r = {-0.1, 0.01 + 0.02, 0.02, 1}, ro;
    ck_assert_int_eq(ufm_can_encode_carrier_rate(&r, 2, &f), UFM_CAN_OK);
    ck_assert_int_eq(ufm_can_decode_carrier_rate(&f, &ro, &c), UFM_CAN_OK);
    ck_assert_double_eq_tol(ro.vy, r.vy, 5e-5);
    ck_assert_double_eq_tol(ro.valpha, r.valpha, 5e-6);

    ufm_msg_plant_status_t ps = {UFM_NODE_RUN, 1, 0, 6.283}, pso;
    ck_assert_int_eq(ufm_can_encode_plant_status(&ps, 3, &f), UFM_CAN_OK);
    ck_assert_int_eq(ufm_can_decode_plant_status(&f, &pso, &c), UFM_CAN_OK);
    {
        /* reserved bits 48..51 set (CRC resealed): refused, no encoder writes them (fuzz finding) */
        ufm_can_frame_t rs = f;
        rs.data[6] |= 0x01;
        rs.data[7] = ufm_can_crc8(rs.data, 7);
        ck_assert_int_eq(ufm_can_decode_plant_status(&rs, &pso, &c), UFM_CAN_E_RANGE);
    }
    ck_assert_double_eq_tol(pso.sim_time, 6.283, 5e-4);

    ufm_msg_ctrl_status_t cs = {UFM_NODE_SAFE, 2, 17, 70000, 0x1234567}, cso;
    ck_assert_int_eq(ufm_can_encode_ctrl_status(&cs, 4, &f), UFM_CAN_CLAMPED); /* misses saturate */
    ck_assert_int_eq(ufm_can_decode_ctrl_status(&f, &cso, &c), UFM_CAN_OK);
    ck_assert_uint_eq(cso.misses, 65535);
    ck_assert_uint_eq(cso.cycle, 0x234567);
    ck_assert_uint_eq(cso.fault, 17);
}
END_TEST

START_TEST(test_nonfinite_refused)
{
    const double bad[] = {NAN, INFINITY, -INFINITY};
    /* every value of every message on its own */
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 2; ++k) {
            ufm_can_frame_t f;
            ufm_msg_torque_t t = {{1.0, 1.0}, 1};
            t.tau[k] = bad[i];
            ck_assert_int_eq(ufm_can_encode_torque(&t, 0, &f), UFM_CAN_E_NONFINITE);
            ufm_msg_joints_t j = {{0.1, 0.1}, 0};
            j.theta[k] = bad[i];
            ck_assert_int_eq(ufm_can_encode_joints(&j, 0, &f), UFM_CAN_E_NONFINITE);
            ufm_msg_strain_t s = {{0.0, 0.0}, 3};
            s.strain[k] = bad[i];
            ck_assert_int_eq(ufm_can_encode_strain(&s, 0, &f), UFM_CAN_E_NONFINITE);
        }
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) {
            ufm_can_frame_t f;
            ufm_msg_carrier_pose_t p = {0.0, 0.0, 0.0, 0};
            *(k == 0 ? &p.x0 : k == 1 ? &p.y0 : &p.alpha) = bad[i];
            ck_assert_int_eq(ufm_can_encode_carrier_pose(&p, 0, &f), UFM_CAN_E_NONFINITE);
            ufm_msg_carrier_rate_t r = {0.0, 0.0, 0.0, 0};
            *(k == 0 ? &r.vx : k == 1 ? &r.vy : &r.valpha) = bad[i];
            ck_assert_int_eq(ufm_can_encode_carrier_rate(&r, 0, &f), UFM_CAN_E_NONFINITE);
        }
    /* every status its own text */
    for (int a = UFM_CAN_OK; a <= UFM_CAN_E_ARG; ++a) {
        const char *t = ufm_can_strerror((ufm_can_status_t)a);
        ck_assert_msg(strlen(t) > 1 && strcmp(t, "unknown status") != 0, "status %d", a);
        for (int b = UFM_CAN_OK; b < a; ++b)
            ck_assert_str_ne(t, ufm_can_strerror((ufm_can_status_t)b));
    }
    ck_assert_str_eq(ufm_can_strerror(UFM_CAN_OK), "ok");
    ck_assert_str_eq(ufm_can_strerror((ufm_can_status_t)77), "unknown status");
    for (int i = 0; i < 3; ++i) {
        ufm_can_frame_t f;
        memset(&f, 0x5A, sizeof f);
        ufm_msg_torque_t t = {{1.0, bad[i]}, 1};
        ck_assert_int_eq(ufm_can_encode_torque(&t, 0, &f), UFM_CAN_E_NONFINITE);
        ufm_msg_joints_t j = {{bad[i], 0.0}, 0};
        ck_assert_int_eq(ufm_can_encode_joints(&j, 0, &f), UFM_CAN_E_NONFINITE);
        ufm_msg_strain_t s = {{0.0, bad[i]}, 3};
        ck_assert_int_eq(ufm_can_encode_strain(&s, 0, &f), UFM_CAN_E_NONFINITE);
        ufm_msg_carrier_pose_t p = {0, bad[i], 0, 0};
        ck_assert_int_eq(ufm_can_encode_carrier_pose(&p, 0, &f), UFM_CAN_E_NONFINITE);
        ufm_msg_carrier_rate_t r = {0, 0, bad[i], 0};
        ck_assert_int_eq(ufm_can_encode_carrier_rate(&r, 0, &f), UFM_CAN_E_NONFINITE);
        ufm_msg_plant_status_t ps = {0, 0, 0, bad[i]};
        ck_assert_int_eq(ufm_can_encode_plant_status(&ps, 0, &f), UFM_CAN_E_NONFINITE);
    }
}
END_TEST

START_TEST(test_out_of_range_clamped_not_wrapped)
{
    ufm_can_frame_t f;
    uint8_t c;
    ufm_msg_torque_t t = {{1e7, -123456.0}, 1}, to;
    ck_assert_int_eq(ufm_can_encode_torque(&t, 0, &f), UFM_CAN_CLAMPED);
    ck_assert_int_eq(ufm_can_decode_torque(&f, &to, &c), UFM_CAN_OK);
    ck_assert_double_eq_tol(to.tau[0], 8000.0, 1e-9);
    ck_assert_double_eq_tol(to.tau[1], -8000.0, 1e-9);
    ufm_msg_joints_t j = {{100.0, -7.0}, 0}, jo;
    ck_assert_int_eq(ufm_can_encode_joints(&j, 0, &f), UFM_CAN_CLAMPED);
    ck_assert_int_eq(ufm_can_decode_joints(&f, &jo, &c), UFM_CAN_OK);
    ck_assert_double_eq_tol(jo.theta[0], 6.7, 1e-6);
    ck_assert_double_eq_tol(jo.theta[1], -6.7, 1e-6);
    ufm_msg_torque_t m = {{0, 0}, 9}; /* no such mode: clamped to the last valid one */
    ck_assert_int_eq(ufm_can_encode_torque(&m, 0, &f), UFM_CAN_CLAMPED);
    ck_assert_int_eq(ufm_can_decode_torque(&f, &to, &c), UFM_CAN_OK);
    ck_assert_uint_eq(to.mode, UFM_TORQUE_MODE_END);
}
END_TEST

START_TEST(test_malformed_refused)
{
    ufm_can_frame_t f, g;
    uint8_t c = 7;
    ufm_msg_torque_t t = {{10.0, -20.0}, 1}, to = {{-1, -1}, 0};
    ck_assert_int_eq(ufm_can_encode_torque(&t, 3, &f), UFM_CAN_OK);
    g = f;
    g.dlc = 7;
    ck_assert_int_eq(ufm_can_decode_torque(&g, &to, &c), UFM_CAN_E_DLC);
    g = f;
    g.id = UFM_CAN_ID_JOINT_ANGLES;
    ck_assert_int_eq(ufm_can_decode_torque(&g, &to, &c), UFM_CAN_E_ID);
    /* Every single-bit error in a CRC-protected frame is caught. */
    for (int bit = 0; bit < 64; ++bit) {
        g = f;
        g.data[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        ck_assert_int_eq(ufm_can_decode_torque(&g, &to, &c), UFM_CAN_E_CRC);
    }
    /* A frame with a valid CRC but a raw value no encoder produces (mode 15) is refused. */
    g = f;
    g.data[6] |= 0x0F;
    g.data[7] = ufm_can_crc8(g.data, 7);
    ck_assert_int_eq(ufm_can_decode_torque(&g, &to, &c), UFM_CAN_E_RANGE);
    /* Failed decodes leave the outputs alone. */
    ck_assert_double_eq(to.tau[0], -1);
    ck_assert_uint_eq(c, 7);
    ck_assert_int_eq(ufm_can_decode_torque(NULL, &to, &c), UFM_CAN_E_ARG);
}
END_TEST

/* Every codec, through one table: a NULL argument is refused (E_ARG) and a decode leaves its
 * outputs alone; the wrong id, the wrong length and (where the DBC has a CRC) any damaged byte
 * are refused; the counter is taken mod 16 (a counter of 0x13 goes out as 3), and the 4-bit
 * status fields are masked the same way. */
typedef struct {
    const char *name;
    uint32_t id;
    int crc;
    ufm_can_status_t (*enc)(const void *m, uint8_t c, ufm_can_frame_t *f);
    ufm_can_status_t (*dec)(const ufm_can_frame_t *f, void *m, uint8_t *c);
    const void *msg;
    size_t size;
} codec_t;

#define CODEC(msg, type)                                                                           \
    static ufm_can_status_t enc_##msg(const void *m, uint8_t c, ufm_can_frame_t *f)                \
    {                                                                                              \
        return ufm_can_encode_##msg((const type *)m, c, f);                                        \
    }                                                                                              \
    static ufm_can_status_t dec_##msg(const ufm_can_frame_t *f, void *m, uint8_t *c)               \
    {                                                                                              \
        return ufm_can_decode_##msg(f, (type *)m, c);                                              \
    }
CODEC(torque, ufm_msg_torque_t)
CODEC(joints, ufm_msg_joints_t)
CODEC(strain, ufm_msg_strain_t)
CODEC(carrier_pose, ufm_msg_carrier_pose_t)
CODEC(carrier_rate, ufm_msg_carrier_rate_t)
CODEC(ctrl_status, ufm_msg_ctrl_status_t)
CODEC(plant_status, ufm_msg_plant_status_t)

static const ufm_msg_torque_t e_tq = {{12.5, -3.25}, UFM_TORQUE_MODE_HOLD};
static const ufm_msg_joints_t e_jo = {{0.5, -1.25}, 9};
static const ufm_msg_strain_t e_sg = {{2e-4, -1e-4}, 0x1A};       /* status masked to 0xA */
static const ufm_msg_carrier_pose_t e_cp = {10.5, -2.25, 0.5, 0x17}; /* status masked to 7 */
static const ufm_msg_carrier_rate_t e_cr = {0.5, -0.25, 0.05, 0x12};
static const ufm_msg_ctrl_status_t e_cs = {2, 4, 0x81, 700, 0x123456};
static const ufm_msg_plant_status_t e_ps = {3, 1, 0x42, 1234.5};

static const codec_t codecs[] = {
    {"torque", UFM_CAN_ID_TORQUE_CMD, 1, enc_torque, dec_torque, &e_tq, sizeof e_tq},
    {"joints", UFM_CAN_ID_JOINT_ANGLES, 1, enc_joints, dec_joints, &e_jo, sizeof e_jo},
    {"strain", UFM_CAN_ID_STRAIN, 1, enc_strain, dec_strain, &e_sg, sizeof e_sg},
    {"carrier_pose", UFM_CAN_ID_CARRIER_POSE, 0, enc_carrier_pose, dec_carrier_pose, &e_cp, sizeof e_cp},
    {"carrier_rate", UFM_CAN_ID_CARRIER_RATE, 0, enc_carrier_rate, dec_carrier_rate, &e_cr, sizeof e_cr},
    {"ctrl_status", UFM_CAN_ID_CTRL_STATUS, 0, enc_ctrl_status, dec_ctrl_status, &e_cs, sizeof e_cs},
    {"plant_status", UFM_CAN_ID_PLANT_STATUS, 1, enc_plant_status, dec_plant_status, &e_ps, sizeof e_ps},
};

START_TEST(test_every_codec_edges)
{
    for (size_t k = 0; k < sizeof codecs / sizeof *codecs; ++k) {
        const codec_t *cd = &codecs[k];
        ufm_can_frame_t f, g, h;
        uint8_t out[64], ref[64], c = 0xEE;
        ck_assert_msg(cd->enc(cd->msg, 0x13, &f) == UFM_CAN_OK, "%s", cd->name);
        ck_assert_uint_eq(f.id, cd->id);
        ck_assert_uint_eq(f.dlc, 8);
        ck_assert_msg(cd->enc(cd->msg, 3, &g) == UFM_CAN_OK && memcmp(f.data, g.data, 8) == 0,
                      "%s: counter 0x13 is not sent as 3", cd->name);
        memset(out, 0, sizeof out);
        ck_assert_int_eq(cd->dec(&f, out, &c), UFM_CAN_OK);
        ck_assert_msg(c == 3, "%s: counter %u", cd->name, c);
        /* decode(encode(decode(f))) is f: every field (and mask) survives the round trip */
        ck_assert_int_eq(cd->enc(out, c, &h), UFM_CAN_OK);
        ck_assert_msg(memcmp(h.data, f.data, 8) == 0, "%s: no round trip", cd->name);
        /* NULL arguments */
        ck_assert_int_eq(cd->enc(NULL, 0, &g), UFM_CAN_E_ARG);
        ck_assert_int_eq(cd->enc(cd->msg, 0, NULL), UFM_CAN_E_ARG);
        memset(ref, 0x5A, sizeof ref);
        memcpy(out, ref, sizeof out);
        c = 0xEE;
        ck_assert_int_eq(cd->dec(NULL, out, &c), UFM_CAN_E_ARG);
        ck_assert_int_eq(cd->dec(&f, NULL, &c), UFM_CAN_E_ARG);
        ck_assert_int_eq(cd->dec(&f, out, NULL), UFM_CAN_E_ARG);
        /* the wrong id, the wrong length, a damaged byte */
        g = f;
        g.id = cd->id ^ 0x400;
        ck_assert_int_eq(cd->dec(&g, out, &c), UFM_CAN_E_ID);
        for (uint8_t dlc = 0; dlc < 8; ++dlc) {
            g = f;
            g.dlc = dlc;
            ck_assert_int_eq(cd->dec(&g, out, &c), UFM_CAN_E_DLC);
        }
        if (cd->crc)
            for (int b = 0; b < 8; ++b) {
                g = f;
                g.data[b] ^= 0x81;
                ck_assert_msg(cd->dec(&g, out, &c) == UFM_CAN_E_CRC, "%s: byte %d", cd->name, b);
            }
        ck_assert_msg(memcmp(out, ref, sizeof out) == 0 && c == 0xEE, "%s: a refused frame wrote its outputs",
                      cd->name);
    }
    ufm_msg_strain_t s;
    ufm_can_frame_t f;
    uint8_t c;
    ufm_can_encode_strain(&e_sg, 0, &f);
    ck_assert_int_eq(ufm_can_decode_strain(&f, &s, &c), UFM_CAN_OK);
    ck_assert_uint_eq(s.valid_mask, 0xA);
    ufm_msg_carrier_pose_t p;
    ufm_can_encode_carrier_pose(&e_cp, 0, &f);
    ck_assert_int_eq(ufm_can_decode_carrier_pose(&f, &p, &c), UFM_CAN_OK);
    ck_assert_uint_eq(p.status, 7);
    ufm_msg_ctrl_status_t cs;
    ufm_can_encode_ctrl_status(&e_cs, 0, &f);
    ck_assert_int_eq(ufm_can_decode_ctrl_status(&f, &cs, &c), UFM_CAN_OK);
    ck_assert_uint_eq(cs.cycle, 0x123456);
    ck_assert_uint_eq(cs.fault, 0x81);
    ck_assert_uint_eq(cs.misses, 700);
}
END_TEST

/* Raw values no encoder produces, each on its own (the others valid), with a valid CRC where
 * there is one, are refused: the status fields' enums and PlantStatus's reserved bits. */
START_TEST(test_status_raw_ranges)
{
    ufm_can_frame_t f, g;
    uint8_t c = 0;
    ufm_msg_plant_status_t ps;
    const ufm_msg_plant_status_t ps0 = {0, 0, 0, 1.0};
    ck_assert_int_eq(ufm_can_encode_plant_status(&ps0, 1, &f), UFM_CAN_OK);
    static const struct { uint8_t byte0, byte6_or; } bad_ps[] = {{0x04, 0}, {0x0F, 0}, {0x20, 0}, {0xF0, 0},
                                                                 {0x00, 0x01}, {0x00, 0x08}};
    for (size_t i = 0; i < sizeof bad_ps / sizeof *bad_ps; ++i) {
        g = f;
        g.data[0] = bad_ps[i].byte0;
        g.data[6] |= bad_ps[i].byte6_or;
        g.data[7] = ufm_can_crc8(g.data, 7);
        ck_assert_msg(ufm_can_decode_plant_status(&g, &ps, &c) == UFM_CAN_E_RANGE, "plant status case %zu", i);
    }
    g = f;
    g.data[0] = 0x13; /* state 3, mode 1: the largest valid */
    g.data[7] = ufm_can_crc8(g.data, 7);
    ck_assert_int_eq(ufm_can_decode_plant_status(&g, &ps, &c), UFM_CAN_OK);
    ck_assert_uint_eq(ps.state, 3);
    ck_assert_uint_eq(ps.mode, 1);
    ufm_msg_ctrl_status_t cs;
    const ufm_msg_ctrl_status_t cs0 = {0, 0, 0, 0, 0};
    ck_assert_int_eq(ufm_can_encode_ctrl_status(&cs0, 1, &f), UFM_CAN_OK);
    static const uint8_t bad_cs[] = {0x04, 0x0F, 0x50, 0xF0};
    for (size_t i = 0; i < sizeof bad_cs; ++i) {
        g = f;
        g.data[0] = bad_cs[i];
        ck_assert_msg(ufm_can_decode_ctrl_status(&g, &cs, &c) == UFM_CAN_E_RANGE, "ctrl status case %zu", i);
    }
    g = f;
    g.data[0] = 0x43; /* state 3, law 4 */
    ck_assert_int_eq(ufm_can_decode_ctrl_status(&g, &cs, &c), UFM_CAN_OK);
    ck_assert_uint_eq(cs.law, 4);
}
END_TEST

START_TEST(test_rolling_counter)
{
    ufm_can_seq_t s = {0};
    ck_assert_int_eq(ufm_can_seq_update(&s, 14), 0);
    ck_assert_int_eq(ufm_can_seq_update(&s, 15 + 16), 0); /* taken mod 16 */
    ck_assert_int_eq(ufm_can_seq_update(&s, 0), 0);  /* wraps */
    ck_assert_int_eq(ufm_can_seq_update(&s, 0), -1); /* duplicate */
    ck_assert_int_eq(ufm_can_seq_update(&s, 3), 2);  /* 1 and 2 lost ... */
    ck_assert_uint_eq(s.lost, 2);
    ck_assert_int_eq(ufm_can_seq_update(&s, 2), -2); /* ... then 2 comes late: refused, not lost */
    ck_assert_uint_eq(s.lost, 1);
    ck_assert_int_eq(ufm_can_seq_update(&s, 2), -2); /* again: still late, no longer "found" */
    ck_assert_uint_eq(s.lost, 1);
    ck_assert_int_eq(ufm_can_seq_update(&s, 4), 0);
    ck_assert_int_eq(ufm_can_seq_update(&s, 1), -2); /* 3 behind: late; it was counted lost */
    ck_assert_uint_eq(s.lost, 0);
    ck_assert_int_eq(ufm_can_seq_update(&s, 0), 11); /* 4 behind: a new lap after 11 lost */
    ck_assert_uint_eq(s.received, 6);
    ck_assert_uint_eq(s.lost, 11);
    ck_assert_uint_eq(s.repeated, 1);
    ck_assert_uint_eq(s.late, 3);
    /* A swapped pair: the newer frame is used, the older one refused, nothing counted lost. */
    ufm_can_seq_t r = {0};
    const uint8_t order[] = {0, 1, 3, 2, 4, 6, 5, 7};
    int used = 0;
    for (size_t i = 0; i < sizeof order; ++i)
        used += ufm_can_seq_update(&r, order[i]) >= 0;
    ck_assert_int_eq(used, 6);
    ck_assert_uint_eq(r.lost, 0);
    ck_assert_uint_eq(r.late, 2);
    /* Counted-lost marks older than the window are forgotten: 8 - 3 is 5 behind, a new lap. */
    ufm_can_seq_t w = {0};
    ufm_can_seq_update(&w, 0);
    ck_assert_int_eq(ufm_can_seq_update(&w, 4), 3); /* 1, 2, 3 lost */
    ck_assert_int_eq(ufm_can_seq_update(&w, 8), 3); /* 5, 6, 7 lost */
    ck_assert_int_eq(ufm_can_seq_update(&w, 3), 10); /* not late: 3 is 5 behind 8 */
    ck_assert_uint_eq(w.late, 0);
    ck_assert_uint_eq(w.lost, 16);
    /* The first frame marks nothing missing: a frame behind it is late, and nothing was lost. */
    ufm_can_seq_t v;
    memset(&v, 0, sizeof v);
    v.missing = 0xFFFF; /* whatever the struct held before */
    ufm_can_seq_update(&v, 5);
    ck_assert_int_eq(ufm_can_seq_update(&v, 3), -2);
    ck_assert_uint_eq(v.lost, 0);
    /* ... whichever counter that was: 1, 2, then a 0 never sent before them */
    memset(&v, 0, sizeof v);
    ufm_can_seq_update(&v, 1);
    ufm_can_seq_update(&v, 2);
    ck_assert_int_eq(ufm_can_seq_update(&v, 0), -2);
    ck_assert_uint_eq(v.lost, 0);
}
END_TEST

/* The counter bookkeeping against a model that knows each frame's true sequence number: a
 * seeded stream with losses (bursts up to 6), duplicates, frames held back 1-3 places and old
 * frames repeated within the late window, across many wraps of the 4-bit counter. The model
 * keeps the lost numbers in a set; the tracker sees counters mod 16 and must agree with it frame
 * by frame - return value and every count. */
START_TEST(test_rolling_counter_model)
{
    uint64_t rng = 0x9E3779B97F4A7C15ull;
#define RND() (rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17, rng)
    enum { N = 20000 };
    static long long arrivals[2 * N];
    int n_arr = 0;
    long long held = -1; /* a frame held back, let out after `held_for` more */
    int held_for = 0;
    long long seq = 0, newest_sent = -1;
    while (n_arr < 2 * N - 8 && seq < N) {
        const unsigned r = (unsigned)(RND() % 100);
        /* a burst lost; none while a frame is held (it stays in the window), and the newest frames
         * at most 12 apart (13 apart is 3 behind mod 16: late, by design) */
        const long long burst = 1 + (long long)(RND() % 6);
        if (r < 8 && held < 0 && seq + burst - newest_sent <= 12) {
            seq += burst;
            continue;
        }
        long long a = seq++;
        if (r < 13 && held < 0 && newest_sent >= 0) { /* held back */
            held = a;
            held_for = 1 + (int)(RND() % 3);
            continue;
        }
        arrivals[n_arr++] = a;
        newest_sent = a;
        if (r >= 13 && r < 17)
            arrivals[n_arr++] = a; /* duplicate */
        if (r >= 17 && r < 20 && a >= 3)
            arrivals[n_arr++] = a - 1 - (long long)(RND() % 3); /* an old one again, within the window */
        if (held >= 0 && --held_for == 0) {
            arrivals[n_arr++] = held;
            held = -1;
        }
    }
#undef RND
    ufm_can_seq_t s = {0};
    long long newest = -1;
    uint64_t received = 0, lost = 0, repeated = 0, late = 0;
    static unsigned char missing[N + 64];
    int late_found = 0, wraps = 0;
    for (int i = 0; i < n_arr; ++i) {
        const long long a = arrivals[i];
        int want;
        if (newest < 0) {
            newest = a;
            received++;
            want = 0;
        } else if (a == newest) {
            repeated++;
            want = -1;
        } else if (a < newest) {
            ck_assert_msg(newest - a <= UFM_CAN_SEQ_LATE_WINDOW, "the stream put %lld %lld behind", a, newest - a);
            late++;
            if (missing[a]) {
                missing[a] = 0;
                lost--;
                late_found++;
            }
            want = -2;
        } else {
            ck_assert_msg(a - newest <= 12, "the stream skipped %lld", a - newest - 1);
            want = (int)(a - newest - 1);
            for (long long k = newest + 1; k < a; ++k)
                missing[k] = 1;
            for (long long k = newest - UFM_CAN_SEQ_LATE_WINDOW; k <= a - 1 - UFM_CAN_SEQ_LATE_WINDOW; ++k)
                if (k >= 0)
                    missing[k] = 0; /* behind the window of the new newest: never late now */
            lost += (uint64_t)want;
            received++;
            wraps += (a & 0x0F) < (newest & 0x0F);
            newest = a;
        }
        const int got = ufm_can_seq_update(&s, (uint8_t)(a & 0xFF));
        ck_assert_msg(got == want, "frame %d (sequence %lld, counter %lld): %d, want %d", i, a, a & 0x0F, got, want);
        ck_assert_msg(s.received == received && s.lost == lost && s.repeated == repeated && s.late == late,
                      "frame %d: received %llu lost %llu repeated %llu late %llu, want %llu %llu %llu %llu", i,
                      (unsigned long long)s.received, (unsigned long long)s.lost, (unsigned long long)s.repeated,
                      (unsigned long long)s.late, (unsigned long long)received, (unsigned long long)lost,
                      (unsigned long long)repeated, (unsigned long long)late);
    }
    printf("rolling counter: %d frames, %llu lost, %d of them late, %llu late, %llu repeated, %d wraps\n", n_arr,
           (unsigned long long)lost, late_found, (unsigned long long)late, (unsigned long long)repeated, wraps);
    ck_assert_int_gt(late_found, 100);
    ck_assert_int_gt(wraps, 1000);
}
END_TEST

START_TEST(test_mailbox_classifies)
{
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS) | UFM_MSG_BIT(UFM_MSG_STRAIN), 0);
    ufm_can_frame_t f, g;
    ufm_msg_torque_t t = {{1, 2}, 1};
    ufm_can_encode_torque(&t, 0, &f);
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), -1); /* valid, but not for this node */
    f.id = 0x555;
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), -1);
    ck_assert_uint_eq(mb.unknown_id, 2);

    ufm_msg_joints_t j = {{3.1, 0.2}, 0};
    ufm_can_encode_joints(&j, 4, &f);
    f.t_ns = 123;
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), UFM_MSG_JOINTS);
    ck_assert_uint_eq(mb.fresh, UFM_MSG_BIT(UFM_MSG_JOINTS));
    ck_assert_int_eq(mb.t_ns[UFM_MSG_JOINTS], 123);
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), -1); /* duplicate counter */
    g = f;
    g.data[0] ^= 1;
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &g), -1);
    g = f;
    g.dlc = 6;
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &g), -1);
    ck_assert_uint_eq(mb.bad_crc, 1);
    ck_assert_uint_eq(mb.bad_dlc, 1);
    ck_assert_double_eq_tol(mb.joints.theta[0], 3.1, 1e-6); /* refused frames changed nothing */

    j.theta[0] = 3.3;
    ufm_can_encode_joints(&j, 7, &f); /* counters 5 and 6 lost */
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), UFM_MSG_JOINTS);
    ck_assert_double_eq_tol(mb.joints.theta[0], 3.3, 1e-6);
    ck_assert_uint_eq(ufm_can_mailbox_lost(&mb), 2);
    ck_assert_uint_eq(ufm_can_mailbox_repeated(&mb), 1);
    /* Counter 6 arrives after 7: older data, refused; the value stays 7's, 6 is no longer lost. */
    j.theta[0] = 3.2;
    ufm_can_encode_joints(&j, 6, &f);
    mb.fresh = 0;
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), -1);
    ck_assert_double_eq_tol(mb.joints.theta[0], 3.3, 1e-6);
    ck_assert_uint_eq(mb.fresh, 0);
    ck_assert_uint_eq(ufm_can_mailbox_late(&mb), 1);
    ck_assert_uint_eq(ufm_can_mailbox_lost(&mb), 1);

    /* every message of the protocol to a node that takes them all: each in its own slot */
    ufm_can_mailbox_t all;
    ufm_can_mailbox_init(&all, (1u << UFM_MSG_COUNT) - 1, 0);
    ufm_msg_strain_t sg = {{1e-4, -2e-5}, 0};
    ufm_msg_carrier_pose_t cp = {0.1, -0.2, 0.03, 0};
    ufm_msg_carrier_rate_t cr = {0.01, 0.02, -0.003, 0};
    ufm_msg_ctrl_status_t cs = {UFM_NODE_RUN, 0, 0, 1, 2};
    ufm_msg_plant_status_t ps = {UFM_NODE_RUN, 0, 0, 1.5};
    ufm_can_frame_t fs[UFM_MSG_COUNT];
    ck_assert_int_eq(ufm_can_encode_torque(&t, 1, &fs[UFM_MSG_TORQUE]), UFM_CAN_OK);
    ck_assert_int_eq(ufm_can_encode_joints(&j, 1, &fs[UFM_MSG_JOINTS]), UFM_CAN_OK);
    ck_assert_int_eq(ufm_can_encode_strain(&sg, 1, &fs[UFM_MSG_STRAIN]), UFM_CAN_OK);
    ck_assert_int_eq(ufm_can_encode_carrier_pose(&cp, 1, &fs[UFM_MSG_CARRIER_POSE]), UFM_CAN_OK);
    ck_assert_int_eq(ufm_can_encode_carrier_rate(&cr, 1, &fs[UFM_MSG_CARRIER_RATE]), UFM_CAN_OK);
    ck_assert_int_eq(ufm_can_encode_ctrl_status(&cs, 1, &fs[UFM_MSG_CTRL_STATUS]), UFM_CAN_OK);
    ck_assert_int_eq(ufm_can_encode_plant_status(&ps, 1, &fs[UFM_MSG_PLANT_STATUS]), UFM_CAN_OK);
    for (int k = 0; k < UFM_MSG_COUNT; ++k)
        ck_assert_int_eq(ufm_can_mailbox_put(&all, &fs[k]), k);
    ck_assert_uint_eq(all.unknown_id, 0);
    ck_assert_uint_eq(all.fresh, (1u << UFM_MSG_COUNT) - 1);
    ck_assert_double_eq_tol(all.plant_status.sim_time, 1.5, 1e-3);
}
END_TEST

/* Lockstep: a repeat on a resend slot is the peer's retry (resent), elsewhere a fault (repeated). */
START_TEST(test_mailbox_resend)
{
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS) | UFM_MSG_BIT(UFM_MSG_STRAIN),
                         UFM_MSG_BIT(UFM_MSG_JOINTS) | UFM_MSG_BIT(UFM_MSG_TORQUE));
    ck_assert_uint_eq(mb.resend, UFM_MSG_BIT(UFM_MSG_JOINTS)); /* only accepted slots */
    ufm_can_frame_t f, g;
    ufm_msg_joints_t j = {{1.0, 0.5}, 0};
    ufm_can_encode_joints(&j, 3, &f);
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), UFM_MSG_JOINTS);
    for (int i = 0; i < 5; ++i)
        ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), -1);
    ck_assert_uint_eq(mb.resent[UFM_MSG_JOINTS], 5);
    ck_assert_uint_eq(ufm_can_mailbox_resent(&mb), 5);
    ck_assert_uint_eq(ufm_can_mailbox_repeated(&mb), 0);
    /* the next counter is new data again; an older one is still late */
    j.theta[0] = 1.1;
    ufm_can_encode_joints(&j, 4, &g);
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &g), UFM_MSG_JOINTS);
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), -1);
    ck_assert_uint_eq(ufm_can_mailbox_late(&mb), 1);
    ck_assert_double_eq_tol(mb.joints.theta[0], 1.1, 1e-6);
    /* strain is accepted but not a resend slot: its repeat is a fault */
    ufm_msg_strain_t st = {{1e-4, -2e-4}, 3};
    ufm_can_encode_strain(&st, 9, &f);
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), UFM_MSG_STRAIN);
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), -1);
    ck_assert_uint_eq(ufm_can_mailbox_repeated(&mb), 1);
    ck_assert_uint_eq(ufm_can_mailbox_resent(&mb), 5);
}
END_TEST

/* Every frame put moves exactly one counter by one: accepted or one kind of refusal. */
START_TEST(test_mailbox_accounts_every_frame)
{
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS) | UFM_MSG_BIT(UFM_MSG_STRAIN),
                         UFM_MSG_BIT(UFM_MSG_JOINTS));
    uint32_t lcg = 12345;
    uint8_t c = 0;
    uint64_t kinds[8] = {0};
    for (int i = 0; i < 4000; ++i) {
        lcg = lcg * 1664525u + 1013904223u;
        const unsigned r = lcg >> 24;
        ufm_can_frame_t f;
        if (r % 2 == 0) {
            ufm_msg_joints_t j = {{0.1 * (r % 7), -0.2}, 0};
            c = (uint8_t)(r % 8 < 5 ? c + 1 : r % 8 == 5 ? c : c - 2); /* new, repeat or late */
            ufm_can_encode_joints(&j, c, &f);
        } else {
            ufm_msg_strain_t st = {{1e-5 * (r % 5), 0.0}, 3};
            ufm_can_encode_strain(&st, (uint8_t)r, &f);
        }
        switch (r % 11) {
        case 0: f.data[1] ^= 0x10; break;     /* bad CRC */
        case 1: f.dlc = 3; break;             /* bad length */
        case 2: f.id = 0x7FF; break;          /* unknown id */
        case 3: f.id = UFM_CAN_ID_TORQUE_CMD; break; /* known, not ours */
        default: break;
        }
        const uint64_t before = ufm_can_mailbox_accepted(&mb) + ufm_can_mailbox_refused(&mb);
        const int slot = ufm_can_mailbox_put(&mb, &f);
        ck_assert_uint_eq(ufm_can_mailbox_accepted(&mb) + ufm_can_mailbox_refused(&mb), before + 1);
        kinds[slot < 0 ? 0 : 1]++;
    }
    ck_assert_uint_eq(ufm_can_mailbox_accepted(&mb), kinds[1]);
    ck_assert_uint_eq(ufm_can_mailbox_refused(&mb), kinds[0]);
    /* every kind occurred: the walk covered what it claims */
    ck_assert(mb.bad_crc > 0 && mb.bad_dlc > 0 && mb.unknown_id > 0);
    ck_assert(ufm_can_mailbox_resent(&mb) > 0 && ufm_can_mailbox_repeated(&mb) > 0 && ufm_can_mailbox_late(&mb) > 0);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("can_protocol");
    TCase *tc = tcase_create("codec");
    tcase_add_test(tc, test_crc8_check_value);
    tcase_add_test(tc, test_torque_round_trip);
    tcase_add_test(tc, test_sensor_round_trips);
    tcase_add_test(tc, test_nonfinite_refused);
    tcase_add_test(tc, test_out_of_range_clamped_not_wrapped);
    tcase_add_test(tc, test_malformed_refused);
    tcase_add_test(tc, test_every_codec_edges);
    tcase_add_test(tc, test_status_raw_ranges);
    tcase_add_test(tc, test_rolling_counter);
    tcase_add_test(tc, test_rolling_counter_model);
    tcase_add_test(tc, test_mailbox_classifies);
    tcase_add_test(tc, test_mailbox_resend);
    tcase_add_test(tc, test_mailbox_accounts_every_frame);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
