/* The telemetry ring (ufm/ring.h) on one thread, exactly: what init refuses, first in first out
 * across many wrap-arounds, full at n_slots records (ufm_ring_full says so), a push into a full
 * ring or of a record longer than a slot refused and counted, pop of an empty ring nothing.
 * test_rt runs it across two threads under load. */
#include <check.h>
#include <stdint.h>
#include <string.h>

#include "ufm/ring.h"
#include "ufm_check.h"

START_TEST(test_init_refuses)
{
    ufm_ring_t r;
    unsigned char buf[64];
    ck_assert_int_eq(ufm_ring_init(NULL, buf, 8, 8), -1);
    ck_assert_int_eq(ufm_ring_init(&r, NULL, 8, 8), -1);
    ck_assert_int_eq(ufm_ring_init(&r, buf, 0, 8), -1);
    ck_assert_int_eq(ufm_ring_init(&r, buf, 8, 0), -1);
    ck_assert_int_eq(ufm_ring_init(&r, buf, 8, 1), -1);
    ck_assert_int_eq(ufm_ring_init(&r, buf, 8, 3), -1);
    ck_assert_int_eq(ufm_ring_init(&r, buf, 8, 6), -1);
    ck_assert_int_eq(ufm_ring_init(&r, buf, 8, 2), 0);
    ck_assert_int_eq(ufm_ring_init(&r, buf, 8, 8), 0);
    ck_assert_uint_eq(ufm_ring_buffer_size(8, 8), 64);
}
END_TEST

START_TEST(test_fifo_full_dropped)
{
    enum { SLOTS = 4 };
    ufm_ring_t r;
    uint32_t buf[SLOTS * 2];
    ck_assert_int_eq(ufm_ring_init(&r, buf, 2 * sizeof(uint32_t), SLOTS), 0);
    uint32_t next_in = 0, next_out = 0;
    uint64_t dropped = 0;
    for (int round = 0; round < 50; ++round) {
        /* fill past full: SLOTS taken, the rest refused and counted */
        const int tries = 1 + round % (SLOTS + 3);
        for (int k = 0; k < tries; ++k) {
            const uint32_t rec[2] = {next_in, ~next_in};
            const int full = ufm_ring_full(&r);
            const int ok = ufm_ring_push(&r, rec, sizeof rec);
            ck_assert_int_eq(ok, !full);
            if (ok)
                next_in++;
            else
                dropped++;
            ck_assert_uint_eq(ufm_ring_dropped(&r), dropped);
        }
        /* a record longer than a slot: refused whatever the room */
        const uint32_t big[3] = {0, 0, 0};
        ck_assert_int_eq(ufm_ring_push(&r, big, sizeof big), 0);
        ck_assert_uint_eq(ufm_ring_dropped(&r), ++dropped);
        /* take some out, in order */
        const int takes = 1 + round % 3;
        for (int k = 0; k < takes; ++k) {
            uint32_t out[2] = {7, 7};
            const int got = ufm_ring_pop(&r, out);
            ck_assert_int_eq(got, next_out < next_in);
            if (got) {
                ck_assert_uint_eq(out[0], next_out);
                ck_assert_uint_eq(out[1], ~next_out);
                next_out++;
            } else {
                ck_assert_uint_eq(out[0], 7); /* nothing written */
            }
        }
        ck_assert_int_eq(ufm_ring_full(&r), next_in - next_out == SLOTS);
        ck_assert_uint_eq(ufm_ring_count(&r), next_in - next_out);
    }
    ck_assert_uint_gt(next_in, 3 * SLOTS); /* wrapped around many times */
    ck_assert_uint_gt(dropped, 50);
    /* a short record fills the start of its slot */
    ufm_ring_t s;
    unsigned char b2[2 * 8];
    ck_assert_int_eq(ufm_ring_init(&s, b2, 8, 2), 0);
    const unsigned char three[3] = {1, 2, 3};
    ck_assert_int_eq(ufm_ring_push(&s, three, 3), 1);
    unsigned char out[8];
    ck_assert_int_eq(ufm_ring_pop(&s, out), 1);
    ck_assert_mem_eq(out, three, 3);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("ring");
    TCase *tc = tcase_create("ring");
    tcase_add_test(tc, test_init_refuses);
    tcase_add_test(tc, test_fifo_full_dropped);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
