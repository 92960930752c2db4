/* Behaviour (never absolute latency) of the periodic schedule and the SPSC ring: a stall of 3.5
 * periods is one miss caused by execution and two skipped releases, exactly; the loop stays
 * phase-locked; the ring hands over a million records in order across threads and counts what
 * it refuses when full. */
#define _GNU_SOURCE
#include <check.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ufm/ring.h"
#include "ufm/rt.h"
#include "ufm_check.h"

/* Burn CPU until t: a stall of our own execution (a sleep would be the OS's, not ours). */
static void busy_until(int64_t t)
{
    while (ufm_mono_ns() < t) {
    }
}

static void sleep_until(int64_t t)
{
    struct timespec ts = {.tv_sec = (time_t)(t / 1000000000), .tv_nsec = (long)(t % 1000000000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) != 0) {
    }
}

START_TEST(test_stall_is_counted_and_skipped)
{
    /* 20 ms periods: the counts below hold unless the OS wakes us more than 10 ms late. */
    const int64_t P = 20000000;
    ufm_period_t p;
    ufm_period_init(&p, P, ufm_mono_ns() + P);
    ufm_cycle_info_t c;
    int64_t cycles[8];
    int32_t skipped[8];
    ufm_miss_cause_t miss[8];
    for (int i = 0; i < 8; ++i) {
        ufm_period_wait(&p, &c);
        if (i == 2)
            busy_until(c.deadline_ns + 7 * P / 2); /* the injected stall */
        ufm_period_end(&p, &c);
        cycles[i] = c.cycle;
        skipped[i] = c.skipped;
        miss[i] = c.miss;
        ck_assert_int_eq(c.deadline_ns, p.start_ns + c.cycle * P); /* phase-locked */
        ck_assert_int_ge(c.latency_ns, 0);
    }
    const int64_t want_cycles[8] = {0, 1, 2, 5, 6, 7, 8, 9};
    for (int i = 0; i < 8; ++i)
        ck_assert_int_eq(cycles[i], want_cycles[i]);
    ck_assert_int_eq(miss[2], UFM_MISS_EXEC);
    ck_assert_int_eq(skipped[3], 2);
    for (int i = 0; i < 8; ++i)
        if (i != 2)
            ck_assert_int_eq(miss[i], UFM_MISS_NONE);
    ck_assert_int_eq(p.misses_exec, 1);
    ck_assert_int_eq(p.misses_wakeup, 0);
    ck_assert_int_eq(p.skipped_total, 2);
}
END_TEST

START_TEST(test_late_wakeup_is_not_blamed_on_exec)
{
    /* A cycle that starts 0.9 periods late and works 0.2 periods overruns by the OS's fault. */
    const int64_t P = 20000000;
    ufm_period_t p;
    ufm_period_init(&p, P, ufm_mono_ns() + P);
    ufm_cycle_info_t c;
    ufm_period_wait(&p, &c);
    ufm_period_end(&p, &c);
    sleep_until(p.start_ns + P + 9 * P / 10); /* we come back to wait 0.9 P after release 1 */
    ufm_period_wait(&p, &c);                  /* release 1 is past, not by a full period */
    ck_assert_int_eq(c.cycle, 1);
    ck_assert_int_eq(c.skipped, 0);
    ck_assert_int_ge(c.latency_ns, 9 * P / 10);
    busy_until(p.wake_ns + P / 5);
    ufm_period_end(&p, &c);
    ck_assert_int_eq(c.miss, UFM_MISS_WAKEUP);
    ck_assert_int_eq(p.misses_wakeup, 1);
    ck_assert_int_eq(p.misses_exec, 0);
}
END_TEST

enum { N_REC = 1000000 };
typedef struct { uint64_t seq; double payload[7]; } rec_t;
static ufm_ring_t ring;

static void *producer(void *arg)
{
    (void)arg;
    for (uint64_t i = 0; i < N_REC; ++i) {
        rec_t r = {.seq = i};
        r.payload[6] = (double)i * 0.5;
        while (!ufm_ring_push(&ring, &r, sizeof r)) {
        } /* the test waits; the real-time producer never does */
    }
    return NULL;
}

START_TEST(test_preemption_is_not_blamed_on_exec)
{
    /* A cycle that sleeps (as if preempted) for 1.5 periods used almost no CPU: the OS's miss. */
    const int64_t P = 20000000;
    ufm_period_t p;
    ufm_period_init(&p, P, ufm_mono_ns() + P);
    ufm_cycle_info_t c;
    ufm_period_wait(&p, &c);
    sleep_until(c.deadline_ns + 3 * P / 2);
    ufm_period_end(&p, &c);
    ck_assert_int_eq(c.miss, UFM_MISS_WAKEUP);
    ck_assert_int_ge(c.exec_ns, P);
    ck_assert_int_lt(c.exec_cpu_ns, P / 2);
}
END_TEST

START_TEST(test_ring_threads_in_order)
{
    static unsigned char buf[sizeof(rec_t) * 1024];
    ck_assert_int_eq(ufm_ring_init(&ring, buf, sizeof(rec_t), 1024), 0);
    pthread_t th;
    pthread_create(&th, NULL, producer, NULL);
    uint64_t next = 0;
    rec_t r;
    while (next < N_REC) {
        if (!ufm_ring_pop(&ring, &r))
            continue;
        if (r.seq != next || r.payload[6] != (double)next * 0.5)
            ck_abort_msg("record %llu out of order or torn (got %llu)", (unsigned long long)next,
                         (unsigned long long)r.seq);
        ++next;
    }
    pthread_join(th, NULL);
    ck_assert_int_eq(ufm_ring_pop(&ring, &r), 0);
}
END_TEST

START_TEST(test_ring_full_counts_drops)
{
    unsigned char buf[16 * 8];
    ufm_ring_t q;
    ck_assert_int_eq(ufm_ring_init(&q, buf, 16, 6), -1); /* not a power of two */
    ck_assert_int_eq(ufm_ring_init(&q, buf, 16, 8), 0);
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i)
        ck_assert_int_eq(ufm_ring_push(&q, &v, sizeof v), 1);
    for (int i = 0; i < 5; ++i)
        ck_assert_int_eq(ufm_ring_push(&q, &v, sizeof v), 0);
    ck_assert_uint_eq(ufm_ring_dropped(&q), 5);
    unsigned char big[17] = {0};
    uint64_t out[2];
    ck_assert_int_eq(ufm_ring_pop(&q, out), 1);
    ck_assert_int_eq(ufm_ring_push(&q, big, sizeof big), 0); /* larger than a slot */
    ck_assert_uint_eq(ufm_ring_dropped(&q), 6);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("rt");
    TCase *tc = tcase_create("rt");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_stall_is_counted_and_skipped);
    tcase_add_test(tc, test_late_wakeup_is_not_blamed_on_exec);
    tcase_add_test(tc, test_preemption_is_not_blamed_on_exec);
    tcase_add_test(tc, test_ring_threads_in_order);
    tcase_add_test(tc, test_ring_full_counts_drops);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
