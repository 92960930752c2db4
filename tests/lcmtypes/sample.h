/* A deterministic loop-timing record with values at the edges of each field's range, shared by
 * the C round-trip test and the C-to-Python agreement test. */
#ifndef UFM_TEST_LCM_SAMPLE_H
#define UFM_TEST_LCM_SAMPLE_H
#include <stdint.h>
#include "ufm_loop_timing_t.h"

static inline ufm_loop_timing_t ufm_test_sample_timing(void)
{
    ufm_loop_timing_t m = {0};
    m.header.seq = INT64_C(9007199254740993); /* 2^53 + 1: not representable as a double */
    m.header.t_mono_ns = INT64_C(-1234567890123);
    m.header.t_sim = 6.283185307179586;
    m.cycle = INT64_C(6283);
    m.period_ns = 1000000;
    m.wakeup_latency_ns = INT32_MAX;
    m.exec_ns = 2345;
    m.skipped = -7;
    m.miss_cause = UFM_LOOP_TIMING_T_MISS_EXEC;
    m.misses_wakeup = INT64_MIN;
    m.misses_exec = INT64_MAX;
    return m;
}
#endif
