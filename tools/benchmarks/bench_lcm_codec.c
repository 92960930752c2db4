/* Cost of encoding and decoding one loop-timing record: the telemetry thread does this once per
 * control cycle, so it bounds how much telemetry a 1 kHz loop can afford. Prints one JSON line. */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <stdio.h>
#include <time.h>

#include "ufm_loop_timing_t.h"

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

int main(void)
{
    enum { N = 2000000 };
    uint8_t buf[256];
    ufm_loop_timing_t m = {.period_ns = 1000000}, out;
    volatile int64_t sink = 0;
    int n = 0;

    int64_t t0 = now_ns();
    for (int i = 0; i < N; ++i) {
        m.header.seq = i;
        m.cycle = i;
        n = ufm_loop_timing_t_encode(buf, 0, (int)sizeof buf, &m);
        sink += buf[n - 1];
    }
    int64_t t1 = now_ns();
    for (int i = 0; i < N; ++i) {
        buf[20] = (uint8_t)i;
        ufm_loop_timing_t_decode(buf, 0, n, &out);
        sink += out.cycle;
    }
    int64_t t2 = now_ns();
    printf("{\"bench\": \"lcm_codec\", \"type\": \"ufm.loop_timing_t\", \"bytes\": %d, "
           "\"ns_encode\": %.1f, \"ns_decode\": %.1f}\n",
           n, (double)(t1 - t0) / N, (double)(t2 - t1) / N);
    return sink == 42 ? 1 : 0; /* keeps the loops from being optimised away */
}
