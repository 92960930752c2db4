/* A frame's bits on a classic CAN wire (ufm/can_wire.h) against a reference written here another
 * way: the frame as a string of '0' and '1', its CRC-15 by long division of the message followed
 * by 15 zeros by the generator 1100010110011001, the stuff bits by scanning the string for five
 * equal characters. Random frames of every length, the edges (all-zero and all-one data, ids 0
 * and 0x7FF), 8-byte frames within 111..135 bits, and the time at 1 Mbit/s and 500 kbit/s. */
#include <check.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "ufm/can_wire.h"
#include "ufm_check.h"

static void put_bits(char *s, int *n, uint32_t v, int width)
{
    for (int b = width - 1; b >= 0; --b)
        s[(*n)++] = (char)('0' + ((v >> b) & 1u));
}

/* The reference: bits from SOF to the CRC's end, stuffed, plus the 13 fixed ones. */
static int reference_bits(const ufm_can_frame_t *f, int *stuff_out)
{
    char s[256];
    int n = 0;
    put_bits(s, &n, 0, 1);
    put_bits(s, &n, f->id, 11);
    put_bits(s, &n, 0, 3); /* RTR, IDE, r0 */
    put_bits(s, &n, f->dlc, 4);
    for (int i = 0; i < f->dlc; ++i)
        put_bits(s, &n, f->data[i], 8);
    /* CRC: remainder of s * x^15 by the generator, by long division on the string */
    char r[256];
    memcpy(r, s, (size_t)n);
    memset(r + n, '0', 15);
    const char *g = "1100010110011001";
    for (int i = 0; i < n; ++i)
        if (r[i] == '1')
            for (int k = 0; k < 16; ++k)
                r[i + k] = r[i + k] == g[k] ? '0' : '1';
    memcpy(s + n, r + n, 15);
    n += 15;
    int stuff = 0, run = 0;
    char prev = 'x';
    for (int i = 0; i < n; ++i) {
        run = s[i] == prev ? run + 1 : 1;
        prev = s[i];
        if (run == 5) { /* the stuff bit: the complement, the first of the next run */
            stuff++;
            prev = prev == '0' ? '1' : '0';
            run = 1;
        }
    }
    *stuff_out = stuff;
    return n + stuff + 13;
}

static uint64_t rng = 0x243F6A8885A308D3ull;
static uint32_t next32(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 16);
}

START_TEST(test_against_the_reference)
{
    int lo = 1000, hi = 0;
    for (int k = 0; k < 20000; ++k) {
        ufm_can_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = next32() & 0x7FF;
        f.dlc = (uint8_t)(k % 9);
        const int pattern = k % 4; /* random, all 0, all 1, alternating runs */
        for (int i = 0; i < f.dlc; ++i)
            f.data[i] = pattern == 0 ? (uint8_t)next32() : pattern == 1 ? 0x00 : pattern == 2 ? 0xFF : 0xF0;
        int stuff = 0;
        const int want = reference_bits(&f, &stuff);
        ck_assert_msg(ufm_can_frame_bits(&f) == want, "id %03x dlc %u: %d bits, reference %d", f.id, f.dlc,
                      ufm_can_frame_bits(&f), want);
        ck_assert_int_eq(ufm_can_frame_stuff_bits(&f), stuff);
        if (f.dlc == 8) {
            lo = want < lo ? want : lo;
            hi = want > hi ? want : hi;
            ck_assert_int_ge(want, 111);
            ck_assert_int_le(want, 135);
        }
    }
    printf("8-byte frames: %d to %d bits\n", lo, hi);
    /* the edges */
    static const struct { uint32_t id; uint8_t dlc; uint8_t byte; } edge[] = {
        {0x000, 8, 0x00}, {0x7FF, 8, 0xFF}, {0x000, 0, 0}, {0x7FF, 0, 0}, {0x555, 8, 0x55}, {0x080, 8, 0x00}};
    for (size_t i = 0; i < sizeof edge / sizeof *edge; ++i) {
        ufm_can_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = edge[i].id;
        f.dlc = edge[i].dlc;
        memset(f.data, edge[i].byte, f.dlc);
        int stuff;
        ck_assert_int_eq(ufm_can_frame_bits(&f), reference_bits(&f, &stuff));
    }
}
END_TEST

/* The CRC against the catalogue's check value, and its algebra: the CRC of a message followed by
 * its own CRC is zero. */
START_TEST(test_crc15_residue)
{
    /* the catalogue's check value of CRC-15/CAN (RevEng): "123456789", most significant bit first */
    uint8_t msg[72];
    for (int i = 0; i < 9; ++i)
        for (int b = 7; b >= 0; --b)
            msg[8 * i + 7 - b] = (uint8_t)((("123456789"[i]) >> b) & 1);
    ck_assert_uint_eq(ufm_can_crc15(msg, 72), 0x059E);
    for (int k = 0; k < 2000; ++k) {
        uint8_t bits[128];
        const int n = 19 + (int)(next32() % 64);
        for (int i = 0; i < n; ++i)
            bits[i] = (uint8_t)(next32() & 1u);
        const uint16_t crc = ufm_can_crc15(bits, n);
        ck_assert_uint_le(crc, 0x7FFF);
        for (int b = 14; b >= 0; --b)
            bits[n + 14 - b] = (uint8_t)((crc >> b) & 1u);
        ck_assert_uint_eq(ufm_can_crc15(bits, n + 15), 0);
    }
}
END_TEST

START_TEST(test_time_at_a_bit_rate)
{
    ufm_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = 0x110;
    f.dlc = 8;
    const int bits = ufm_can_frame_bits(&f);
    ck_assert_int_eq(ufm_can_frame_ns(&f, 1000000), bits * 1000LL);
    ck_assert_int_eq(ufm_can_frame_ns(&f, 500000), bits * 2000LL);
    ck_assert_int_eq(ufm_can_frame_ns(&f, 3), (bits * 1000000000LL + 2) / 3); /* rounded up */
    ck_assert_int_eq(ufm_can_frame_ns(&f, 0), -1);
    ck_assert_int_eq(ufm_can_frame_ns(&f, -5), -1);
    f.dlc = 12; /* a frame claiming more than 8 bytes carries 8 */
    ck_assert_int_eq(ufm_can_frame_bits(&f), bits);
}
END_TEST

/* ---- the bus ------------------------------------------------------------------------------- */

static ufm_can_frame_t fr(uint32_t id, uint8_t fill)
{
    ufm_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.dlc = 8;
    memset(f.data, fill, 8);
    return f;
}

/* One period's frames by hand at 1 Mbit/s (a bit is 1 us): the plant queues its status, then
 * JointAngles and Strain at 0; the controller its TorqueCmd at 50 us. The plant's queue is in
 * order, so its status goes first although 0x110 outranks it; at its end the TorqueCmd, ready by
 * then, outranks JointAngles; then JointAngles and Strain. Each ends its own bits after it starts. */
START_TEST(test_one_period_by_hand)
{
    ufm_can_wire_t w;
    ck_assert_int_eq(ufm_can_wire_init(&w, 1000000, 0), 0);
    const ufm_can_frame_t st = fr(0x702, 0x11), ja = fr(0x110, 0x22), sg = fr(0x120, 0x33), tq = fr(0x080, 0x44);
    ck_assert_int_eq(ufm_can_wire_queue(&w, 1, &st, 0), 0);
    ck_assert_int_eq(ufm_can_wire_queue(&w, 1, &ja, 0), 0);
    ck_assert_int_eq(ufm_can_wire_queue(&w, 1, &sg, 0), 0);
    ck_assert_int_eq(ufm_can_wire_queue(&w, 0, &tq, 50000), 0);
    const int b_st = ufm_can_frame_bits(&st), b_tq = ufm_can_frame_bits(&tq), b_ja = ufm_can_frame_bits(&ja),
              b_sg = ufm_can_frame_bits(&sg);
    printf("one period: status %d, torque %d, joints %d, strain %d bits\n", b_st, b_tq, b_ja, b_sg);
    ck_assert_int_gt(b_st, 50); /* the torque frame is ready before the status ends */
    const struct { uint32_t id; int node; int64_t queued, start, end; } want[] = {
        {0x702, 1, 0, 0, 1000LL * b_st},
        {0x080, 0, 50000, 1000LL * b_st, 1000LL * (b_st + b_tq)},
        {0x110, 1, 0, 1000LL * (b_st + b_tq), 1000LL * (b_st + b_tq + b_ja)},
        {0x120, 1, 0, 1000LL * (b_st + b_tq + b_ja), 1000LL * (b_st + b_tq + b_ja + b_sg)},
    };
    ufm_can_wire_tx_t tx;
    ck_assert_int_eq(ufm_can_wire_next(&w, 1000LL * b_st - 1, &tx), 0); /* not yet complete */
    for (size_t k = 0; k < sizeof want / sizeof *want; ++k) {
        ck_assert_int_eq(ufm_can_wire_next(&w, 1000000000, &tx), 1);
        ck_assert_uint_eq(tx.f.id, want[k].id);
        ck_assert_int_eq(tx.node, want[k].node);
        ck_assert_int_eq(tx.queued_ns, want[k].queued);
        ck_assert_int_eq(tx.start_ns, want[k].start);
        ck_assert_int_eq(tx.end_ns, want[k].end);
    }
    ck_assert_int_eq(ufm_can_wire_next(&w, 1000000000, &tx), 0);
    ck_assert_uint_eq(w.busy_ns, (uint64_t)want[3].end);
    /* an idle bus: a frame queued later starts when it is queued */
    ck_assert_int_eq(ufm_can_wire_queue(&w, 0, &tq, 2000000), 0);
    ck_assert_int_eq(ufm_can_wire_next(&w, 3000000, &tx), 1);
    ck_assert_int_eq(tx.start_ns, 2000000);
    ck_assert_int_eq(tx.end_ns, 2000000 + 1000LL * b_tq);
}
END_TEST

/* A babbling node with identifier 0 holds the bus as long as it has frames: the TorqueCmd queued
 * with them waits for every one, as arbitration says it must, and goes right after. */
START_TEST(test_flood_starves_torque)
{
    ufm_can_wire_t w;
    ufm_can_wire_init(&w, 1000000, 0);
    const ufm_can_frame_t flood = fr(0x000, 0x00), tq = fr(0x080, 0x44);
    for (int i = 0; i < UFM_CAN_WIRE_QUEUE; ++i)
        ck_assert_int_eq(ufm_can_wire_queue(&w, 2, &flood, 0), 0);
    ck_assert_int_eq(ufm_can_wire_queue(&w, 2, &flood, 0), -1); /* full: dropped, counted */
    ck_assert_uint_eq(w.node[2].dropped, 1);
    ck_assert_int_eq(ufm_can_wire_queue(&w, 0, &tq, 0), 0);
    ufm_can_wire_tx_t tx;
    int64_t t_end = 0;
    for (int i = 0; i < UFM_CAN_WIRE_QUEUE; ++i) {
        ck_assert_int_eq(ufm_can_wire_next(&w, INT64_MAX, &tx), 1);
        ck_assert_uint_eq(tx.f.id, 0x000);
        t_end = tx.end_ns;
    }
    ck_assert_int_eq(ufm_can_wire_next(&w, INT64_MAX, &tx), 1);
    ck_assert_uint_eq(tx.f.id, 0x080);
    ck_assert_int_eq(tx.start_ns, t_end);
    ck_assert_int_eq(tx.end_ns - tx.queued_ns, UFM_CAN_WIRE_QUEUE * 1000LL * ufm_can_frame_bits(&flood) + 1000LL * ufm_can_frame_bits(&tq));
    printf("flood: the torque frame waited %.1f us behind %d frames of id 0\n", (tx.start_ns - tx.queued_ns) / 1e3,
           UFM_CAN_WIRE_QUEUE);
}
END_TEST

/* An error destroys the frame on the wire: an error frame, the frame again (its counter +8, -1
 * when it goes through); 32 errors in a row put its node off the bus, its queue dropped. */
START_TEST(test_errors_and_bus_off)
{
    ufm_can_wire_t w;
    ufm_can_wire_init(&w, 500000, 0); /* a bit is 2 us */
    const ufm_can_frame_t a = fr(0x110, 0x5A), b = fr(0x120, 0x5A);
    ufm_can_wire_queue(&w, 1, &a, 0);
    ufm_can_wire_queue(&w, 3, &b, 0);
    ck_assert_int_eq(ufm_can_wire_error(&w, 10000), 1); /* 0x110 is on the wire */
    ck_assert_int_eq(w.node[1].tec, 8);
    ufm_can_wire_tx_t tx;
    ck_assert_int_eq(ufm_can_wire_next(&w, INT64_MAX, &tx), 1);
    ck_assert_uint_eq(tx.f.id, 0x110); /* again, and it wins again */
    ck_assert_int_eq(tx.start_ns, 10000 + UFM_CAN_WIRE_ERROR_BITS * 2000);
    ck_assert_int_eq(tx.end_ns, tx.start_ns + 2000LL * ufm_can_frame_bits(&a));
    ck_assert_int_eq(w.node[1].tec, 7);
    ck_assert_int_eq(ufm_can_wire_error(&w, tx.end_ns + 5 * 2000), 1); /* now 0x120 is on the wire */
    ck_assert_int_eq(w.node[3].tec, 8);
    ck_assert_int_eq(ufm_can_wire_error(&w, 1), 0); /* before its start: nothing on the wire */
    /* 31 more errors on node 3's frame: bus-off */
    int64_t t = tx.end_ns + 5 * 2000;
    for (int i = 0; i < 31; ++i) {
        t += (UFM_CAN_WIRE_ERROR_BITS + 10) * 2000;
        ck_assert_int_eq(ufm_can_wire_error(&w, t), 1);
    }
    ck_assert_int_eq(w.node[3].bus_off, 1);
    ck_assert_uint_eq(w.node[3].errors, 32);
    ck_assert_uint_eq(w.node[3].dropped, 1);
    ck_assert_int_eq(ufm_can_wire_queue(&w, 3, &b, t), -2);
    ck_assert_int_eq(ufm_can_wire_next(&w, INT64_MAX, &tx), 0);
    /* the rest of the bus goes on */
    ck_assert_int_eq(ufm_can_wire_queue(&w, 1, &a, t), 0);
    ck_assert_int_eq(ufm_can_wire_next(&w, INT64_MAX, &tx), 1);
    ck_assert_int_eq(tx.node, 1);
    /* refusals */
    ck_assert_int_eq(ufm_can_wire_queue(&w, UFM_CAN_WIRE_NODES, &a, t), -3);
    ck_assert_int_eq(ufm_can_wire_queue(&w, -1, &a, t), -3);
    ck_assert_int_eq(ufm_can_wire_queue(&w, 1, &a, t + 10), 0);
    ck_assert_int_eq(ufm_can_wire_queue(&w, 1, &a, t), -3); /* earlier than its last */
    ck_assert_int_eq(ufm_can_wire_init(&w, 0, 0), -1);
    ck_assert_int_eq(ufm_can_wire_init(&w, 1, 0), 0); /* 1 bit/s: slow, but a bus */
    ck_assert_int_eq(ufm_can_frame_ns(&a, 1), 1000000000LL * ufm_can_frame_bits(&a));
    ck_assert_int_eq(ufm_can_frame_ns(&a, 0), -1);
    /* node 0's frame is hit as any other's, up to its last bit; at its end it is through */
    for (int at_end = 0; at_end <= 1; ++at_end) {
        ufm_can_wire_t z;
        ufm_can_wire_init(&z, 500000, 0);
        ck_assert_int_eq(ufm_can_wire_queue(&z, 0, &a, 0), 0);
        ck_assert_int_eq(ufm_can_wire_on_wire(&z, &tx), 1);
        ck_assert_int_eq(tx.node, 0);
        ck_assert_int_eq(ufm_can_wire_error(&z, at_end ? tx.end_ns : tx.end_ns - 1), !at_end);
        ck_assert_int_eq(z.node[0].tec, at_end ? 0 : 8);
    }
}
END_TEST

/* The frame on the wire as it stands, node 0's too, and none on an idle bus; arbitration over
 * the whole 11-bit identifier (0x180 beats 0x280, whose low 9 bits are 0x080); a DLC above 8
 * sends 8 bytes and counts as 8; the bus's busy time after an error: the broken part and the
 * error frame. */
START_TEST(test_on_wire_and_arbitration)
{
    ufm_can_wire_t w;
    ufm_can_wire_init(&w, 1000000, 0);
    ufm_can_wire_tx_t tx;
    memset(&tx, 0, sizeof tx);
    ck_assert_int_eq(ufm_can_wire_on_wire(&w, &tx), 0);
    const ufm_can_frame_t hi = fr(0x280, 0x11), lo = fr(0x180, 0x22);
    ufm_can_wire_queue(&w, 0, &hi, 1000);
    ck_assert_int_eq(ufm_can_wire_on_wire(&w, &tx), 1);
    ck_assert_int_eq(tx.node, 0);
    ck_assert_uint_eq(tx.f.id, 0x280);
    ck_assert_int_eq(tx.start_ns, 1000);
    ck_assert_int_eq(tx.end_ns, 1000 + 1000LL * ufm_can_frame_bits(&hi));
    ck_assert_int_eq(ufm_can_wire_next(&w, INT64_MAX, &tx), 1);
    ck_assert_int_eq(ufm_can_wire_on_wire(&w, &tx), 0); /* idle again */
    /* both queued at once: the lower identifier wins, whichever node */
    ufm_can_wire_queue(&w, 0, &hi, 500000);
    ufm_can_wire_queue(&w, 2, &lo, 500000);
    ck_assert_int_eq(ufm_can_wire_next(&w, INT64_MAX, &tx), 1);
    ck_assert_uint_eq(tx.f.id, 0x180);
    ck_assert_int_eq(tx.node, 2);
    ck_assert_int_eq(ufm_can_wire_next(&w, INT64_MAX, &tx), 1);
    ck_assert_uint_eq(tx.f.id, 0x280);
    ufm_can_wire_queue(&w, 0, &lo, 900000);
    ufm_can_wire_queue(&w, 2, &hi, 900000);
    ck_assert_int_eq(ufm_can_wire_next(&w, INT64_MAX, &tx), 1);
    ck_assert_uint_eq(tx.f.id, 0x180);
    ck_assert_int_eq(tx.node, 0);
    ck_assert_int_eq(ufm_can_wire_next(&w, INT64_MAX, &tx), 1);
    /* DLC 9-15: the DLC field and the data of DLC 8 */
    ufm_can_frame_t f8 = fr(0x123, 0x5A), f15 = f8;
    f8.dlc = 8;
    for (int dlc = 9; dlc <= 15; ++dlc) {
        f15.dlc = (uint8_t)dlc;
        ck_assert_int_eq(ufm_can_frame_bits(&f15), ufm_can_frame_bits(&f8));
    }
    /* an error 40 us into a frame: 40 us of it and the error frame were busy, the frame again */
    ufm_can_wire_init(&w, 1000000, 0);
    ufm_can_wire_queue(&w, 1, &lo, 0);
    ck_assert_int_eq(ufm_can_wire_error(&w, 40000), 1);
    ck_assert_uint_eq(w.busy_ns, 40000 + UFM_CAN_WIRE_ERROR_BITS * 1000);
    ck_assert_int_eq(ufm_can_wire_next(&w, INT64_MAX, &tx), 1);
    ck_assert_uint_eq(w.busy_ns, 40000 + UFM_CAN_WIRE_ERROR_BITS * 1000 + 1000ULL * (uint64_t)ufm_can_frame_bits(&lo));
}
END_TEST

int main(void)
{
    Suite *s = suite_create("can_wire");
    TCase *tc = tcase_create("wire");
    tcase_add_test(tc, test_against_the_reference);
    tcase_add_test(tc, test_crc15_residue);
    tcase_add_test(tc, test_time_at_a_bit_rate);
    tcase_add_test(tc, test_one_period_by_hand);
    tcase_add_test(tc, test_flood_starves_torque);
    tcase_add_test(tc, test_errors_and_bus_off);
    tcase_add_test(tc, test_on_wire_and_arbitration);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_ENV, CK_FORK_GETENV);
}
