/* Behaviour (never absolute latency) of the periodic schedule, on a virtual clock: a stall of 3.5
 * periods is one miss caused by execution and two skipped releases, a late wake-up or a
 * preemption is the OS's miss, exactly; the loop stays phase-locked; on the real clock only what
 * no stall of the machine can change. The SPSC ring hands over a million records in order across
 * threads and counts what it refuses when full. */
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

/* The schedule on a virtual clock (ufm/clock.h): the loop's own code takes no time, a stall is
 * ufm_clock_busy, the host's preemptions are scheduled on the clock - every figure exact. */
enum { P = 1000000, T0 = 1000000000 };

static void vperiod(ufm_vclock_t *vc, ufm_period_t *p)
{
    ufm_vclock_init(vc, T0);
    ufm_period_init(p, &vc->base, P, T0 + P);
}

START_TEST(test_stall_is_counted_and_skipped)
{
    ufm_vclock_t vc;
    ufm_period_t p;
    vperiod(&vc, &p);
    ufm_cycle_info_t c;
    const int64_t want_cycles[8] = {0, 1, 2, 5, 6, 7, 8, 9};
    for (int i = 0; i < 8; ++i) {
        ufm_period_wait(&p, &c);
        ck_assert_int_eq(c.cycle, want_cycles[i]);
        ck_assert_int_eq(c.deadline_ns, p.start_ns + c.cycle * P); /* phase-locked */
        /* The cycle after the stall wakes at once, 0.5 periods into release 5. */
        ck_assert_int_eq(c.latency_ns, i == 3 ? P / 2 : 0);
        ck_assert_int_eq(c.skipped, i == 3 ? 2 : 0);
        if (i == 2)
            ufm_clock_busy(&vc.base, 7 * P / 2); /* the injected stall */
        ufm_period_end(&p, &c);
        ck_assert_int_eq(c.exec_ns, i == 2 ? 7 * P / 2 : 0);
        ck_assert_int_eq(c.exec_cpu_ns, i == 2 ? 7 * P / 2 : 0);
        ck_assert_int_eq(c.miss, i == 2 ? UFM_MISS_EXEC : UFM_MISS_NONE);
    }
    ck_assert_int_eq(p.misses_exec, 1);
    ck_assert_int_eq(p.misses_wakeup, 0);
    ck_assert_int_eq(p.skipped_total, 2);
}
END_TEST

START_TEST(test_late_wakeup_is_not_blamed_on_exec)
{
    /* Off the CPU from release 1 for 0.9 periods, then 0.2 periods of work: the OS's miss. */
    ufm_vclock_t vc;
    ufm_period_t p;
    vperiod(&vc, &p);
    ck_assert_int_eq(ufm_vclock_preempt(&vc, T0 + 2 * P, 9 * P / 10), 0);
    ufm_cycle_info_t c;
    ufm_period_wait(&p, &c);
    ufm_period_end(&p, &c);
    ufm_period_wait(&p, &c);
    ck_assert_int_eq(c.cycle, 1);
    ck_assert_int_eq(c.skipped, 0);
    ck_assert_int_eq(c.latency_ns, 9 * P / 10);
    ufm_clock_busy(&vc.base, P / 5);
    ufm_period_end(&p, &c);
    ck_assert_int_eq(c.miss, UFM_MISS_WAKEUP);
    ck_assert_int_eq(p.misses_wakeup, 1);
    ck_assert_int_eq(p.misses_exec, 0);
    ufm_period_wait(&p, &c); /* release 2 was 0.1 periods ago: run it, late, skip nothing */
    ck_assert_int_eq(c.cycle, 2);
    ck_assert_int_eq(c.latency_ns, P / 10);
    ck_assert_int_eq(c.skipped, 0);
}
END_TEST

START_TEST(test_preemption_is_not_blamed_on_exec)
{
    /* Preempted inside the cycle's work for 1.5 periods: the wall time is long, the CPU time
     * short, the miss the OS's. */
    ufm_vclock_t vc;
    ufm_period_t p;
    vperiod(&vc, &p);
    ck_assert_int_eq(ufm_vclock_preempt(&vc, T0 + P + P / 10, 3 * P / 2), 0);
    ufm_cycle_info_t c;
    ufm_period_wait(&p, &c);
    ufm_clock_busy(&vc.base, P / 5);
    ufm_period_end(&p, &c);
    ck_assert_int_eq(c.miss, UFM_MISS_WAKEUP);
    ck_assert_int_eq(c.exec_ns, P / 5 + 3 * P / 2);
    ck_assert_int_eq(c.exec_cpu_ns, P / 5);
    ufm_period_wait(&p, &c); /* now 1.7 periods after release 0: release 1 runs 0.7 late */
    ck_assert_int_eq(c.cycle, 1);
    ck_assert_int_eq(c.latency_ns, 7 * P / 10);
}
END_TEST

START_TEST(test_vclock_preemptions)
{
    ufm_vclock_t vc;
    ufm_vclock_init(&vc, 0);
    ck_assert_int_eq(ufm_vclock_preempt(&vc, 100, 50), 0);
    ck_assert_int_eq(ufm_vclock_preempt(&vc, 20, 10), 0);       /* kept sorted */
    ck_assert_int_eq(ufm_vclock_preempt(&vc, 120, 10), -1);     /* overlaps [100, 150) */
    ck_assert_int_eq(ufm_vclock_preempt(&vc, 95, 10), -1);
    ck_assert_int_eq(ufm_vclock_preempt(&vc, 150, 0), -1);      /* empty */
    ck_assert_int_eq(ufm_vclock_wake(&vc, 110), 150);
    ck_assert_int_eq(ufm_vclock_wake(&vc, 99), 99);
    ufm_clock_busy(&vc.base, 30); /* 0..20 work, 20..30 preempted, 30..40 work */
    ck_assert_int_eq(ufm_clock_now(&vc.base), 40);
    ck_assert_int_eq(ufm_clock_cpu(&vc.base), 30);
    ufm_clock_sleep_until(&vc.base, 30); /* past: returns at once */
    ck_assert_int_eq(ufm_clock_now(&vc.base), 40);
    ufm_clock_busy(&vc.base, 100); /* 40..100 work, 100..150 preempted, 150..190 work */
    ck_assert_int_eq(ufm_clock_now(&vc.base), 190);
    ck_assert_int_eq(ufm_clock_cpu(&vc.base), 130);
}
END_TEST

/* The real clock: only what no stall of the machine can change - a busy wait of 3.5 periods ends
 * after the next release (a miss, of whichever cause) and the releases it overran are skipped,
 * not run late; the deadlines stay phase-locked. */
START_TEST(test_real_clock_stall)
{
    const int64_t RP = 2000000;
    ufm_clock_t *clk = ufm_clock_real();
    ufm_period_t p;
    ufm_period_init(&p, clk, RP, ufm_clock_now(clk) + RP);
    ufm_cycle_info_t c;
    ufm_period_wait(&p, &c);
    ufm_clock_busy(clk, 7 * RP / 2);
    ufm_period_end(&p, &c);
    ck_assert_int_ne(c.miss, UFM_MISS_NONE);
    ck_assert_int_ge(c.exec_ns, 7 * RP / 2);
    const int64_t stalled = c.cycle;
    ufm_period_wait(&p, &c);
    ck_assert_int_ge(c.skipped, 2);
    ck_assert_int_eq(c.cycle, stalled + 1 + c.skipped);
    ck_assert_int_eq(c.deadline_ns, p.start_ns + c.cycle * RP);
    ck_assert_int_ge(c.latency_ns, 0);
    ufm_period_end(&p, &c);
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
    tcase_add_test(tc, test_vclock_preemptions);
    tcase_add_test(tc, test_real_clock_stall);
    tcase_add_test(tc, test_ring_threads_in_order);
    tcase_add_test(tc, test_ring_full_counts_drops);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
