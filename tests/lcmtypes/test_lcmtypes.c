/* Round trip of the generated C LCM types: every field survives encode/decode, the encoded size is
 * what the type promises, and a truncated or corrupted buffer is refused instead of read past. */
#include <check.h>
#include <stdlib.h>
#include <string.h>

#include "sample.h"
#include "ufm_check.h"

START_TEST(test_timing_round_trip)
{
    ufm_loop_timing_t in = ufm_test_sample_timing(), out;
    uint8_t buf[256];
    int n = ufm_loop_timing_t_encoded_size(&in);
    ck_assert_int_gt(n, 0);
    ck_assert_int_le(n, (int)sizeof buf);
    ck_assert_int_eq(ufm_loop_timing_t_encode(buf, 0, (int)sizeof buf, &in), n);

    memset(&out, 0xA5, sizeof out);
    ck_assert_int_eq(ufm_loop_timing_t_decode(buf, 0, n, &out), n);
    ck_assert_int_eq(out.header.seq, in.header.seq);
    ck_assert_int_eq(out.header.t_mono_ns, in.header.t_mono_ns);
    ck_assert(out.header.t_sim == in.header.t_sim); /* bit-exact, not approximately */
    ck_assert_int_eq(out.cycle, in.cycle);
    ck_assert_int_eq(out.period_ns, in.period_ns);
    ck_assert_int_eq(out.wakeup_latency_ns, in.wakeup_latency_ns);
    ck_assert_int_eq(out.exec_ns, in.exec_ns);
    ck_assert_int_eq(out.skipped, in.skipped);
    ck_assert_int_eq(out.miss_cause, in.miss_cause);
    ck_assert_int_eq(out.misses_wakeup, in.misses_wakeup);
    ck_assert_int_eq(out.misses_exec, in.misses_exec);
    ufm_loop_timing_t_decode_cleanup(&out);
}
END_TEST

START_TEST(test_timing_truncated_is_refused)
{
    ufm_loop_timing_t in = ufm_test_sample_timing(), out;
    uint8_t buf[256];
    int n = ufm_loop_timing_t_encode(buf, 0, (int)sizeof buf, &in);
    ck_assert_int_gt(n, 0);
    for (int len = 0; len < n; ++len)
        ck_assert_int_lt(ufm_loop_timing_t_decode(buf, 0, len, &out), 0);
    /* An encoder given too small a buffer must fail, not write past it. */
    ck_assert_int_lt(ufm_loop_timing_t_encode(buf, 0, n - 1, &in), 0);
}
END_TEST

START_TEST(test_timing_wrong_type_is_refused)
{
    /* The 8-byte fingerprint at the front identifies the type: a header_t is not a loop_timing_t. */
    ufm_header_t h = {.seq = 1, .t_mono_ns = 2, .t_sim = 3.0};
    uint8_t buf[256];
    int n = ufm_header_t_encode(buf, 0, (int)sizeof buf, &h);
    ck_assert_int_gt(n, 0);
    ufm_loop_timing_t out;
    ck_assert_int_lt(ufm_loop_timing_t_decode(buf, 0, n, &out), 0);

    ufm_loop_timing_t in = ufm_test_sample_timing();
    n = ufm_loop_timing_t_encode(buf, 0, (int)sizeof buf, &in);
    buf[3] ^= 0x10; /* flip one fingerprint bit */
    ck_assert_int_lt(ufm_loop_timing_t_decode(buf, 0, n, &out), 0);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("lcmtypes");
    TCase *tc = tcase_create("loop_timing_t");
    tcase_add_test(tc, test_timing_round_trip);
    tcase_add_test(tc, test_timing_truncated_is_refused);
    tcase_add_test(tc, test_timing_wrong_type_is_refused);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_ENV, CK_FORK_GETENV);
}
