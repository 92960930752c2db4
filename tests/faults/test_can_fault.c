/* The fault: transport, end to end through the mailbox: a plain loopback node sends a stream of
 * JointAngles frames (counter i % 16, theta1 = i * 1e-4 rad so that the index survives), a
 * fault:...:loopback node receives them into a mailbox, and each fault's stated effect is
 * checked against the wrapper's own counters (protocol/include/ufm/can_fault.h):
 *   loss     the mailbox's lost count is exactly the dropped frames (less any dropped at the end,
 *            which no later counter can reveal); bursts are burst frames long
 *   corrupt  every corrupted frame is refused as a CRC error, and only those
 *   counter  every rewritten counter shows in the counters (lost, repeated or late), and costs
 *            at most 1 + UFM_CAN_SEQ_LATE_WINDOW real frames
 *   dup      every duplicate is refused as a repeat; nothing is lost
 *   reorder  of a swapped pair the newer frame is used and the older one refused as late (it
 *            must not overwrite newer data): late = reordered, nothing lost, values in order
 *   unknown  every inserted frame is refused as an unknown id, the stream is untouched
 *   flood    every flood frame is refused as an unknown id, and every valid frame still arrives
 *   delay    every frame arrives at least delay - jitter late, in order (upper bound generous)
 * and the same seed gives the same faults, a bad spec is refused, sending passes through.
 * Runs in a private network namespace (NETNS); timing bounds are generous on purpose. */
#define _GNU_SOURCE
#include <check.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "ufm/can_bus.h"
#include "ufm/can_fault.h"
#include "ufm/can_mailbox.h"
#include "ufm_check.h"

static char inner[64];

static void setup(void)
{
    unsigned port = 20000u + (unsigned)getpid() % 20000u;
    snprintf(inner, sizeof inner, "loopback:239.255.76.83:%u", port);
}

static int64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static ufm_can_bus_t *open_ok(const char *spec)
{
    ufm_can_bus_t *b = NULL;
    char err[256];
    ufm_bus_status_t st = ufm_can_bus_open(spec, NULL, 0, &b, err, sizeof err);
    ck_assert_msg(st == UFM_BUS_OK, "%s: %s", spec, err);
    return b;
}

static void joint_frame(int i, ufm_can_frame_t *f)
{
    ufm_msg_joints_t m = {{i * 1e-4, -0.5}, 0};
    ck_assert_int_eq(ufm_can_encode_joints(&m, (uint8_t)(i & 15), f), UFM_CAN_OK);
}

static int index_of(const ufm_msg_joints_t *m) { return (int)lround(m->theta[0] / 1e-4); }

typedef struct {
    ufm_can_mailbox_t mb;
    ufm_can_fault_stats_t fs;
    int accepted, last_index, in_order;
    int foreign; /* accepted frames that are not one of ours (a forged frame that passed the CRC) */
    uint64_t digest; /* of the sequence of frames handed out */
    int64_t min_late_ns, max_late_ns;
} run_t;

/* Send n joint frames from a plain node to a fault:<faults>:<inner> node, one at a time
 * (pace_ns apart), receiving into a mailbox as they come; then drain until quiet. */
static void run(const char *faults, int n, int64_t pace_ns, run_t *r)
{
    char spec[256];
    snprintf(spec, sizeof spec, "fault:%s:%s", faults, inner);
    ufm_can_bus_t *rx = open_ok(spec), *tx = open_ok(inner);
    memset(r, 0, sizeof *r);
    ufm_can_mailbox_init(&r->mb, UFM_MSG_BIT(UFM_MSG_JOINTS), 0);
    r->last_index = -1;
    r->in_order = 1;
    r->digest = 1469598103934665603ull;
    r->min_late_ns = INT64_MAX;
    static int64_t sent_at[4096];
    ck_assert_int_le(n, 4096);
    ufm_can_frame_t f;
    int i = 0;
    for (;;) {
        if (i < n) {
            joint_frame(i, &f);
            sent_at[i] = mono_ns();
            ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
            ++i;
        }
        int64_t t_end = mono_ns() + pace_ns;
        for (;;) {
            int64_t left = t_end - mono_ns();
            if (i == n)
                left = 300000000; /* drain: until 300 ms pass without a frame */
            if (left < 0)
                left = 0;
            ufm_bus_status_t st = ufm_can_bus_recv(rx, &f, left);
            if (st == UFM_BUS_TIMEOUT)
                break;
            ck_assert_int_eq(st, UFM_BUS_OK);
            for (int k = 0; k < 8; ++k)
                r->digest = (r->digest ^ f.data[k] ^ (f.id << 8)) * 1099511628211ull;
            int s = ufm_can_mailbox_put(&r->mb, &f);
            if (s == UFM_MSG_JOINTS) {
                int idx = index_of(&r->mb.joints);
                if (idx < 0 || idx >= n || r->mb.joints.theta[1] != -0.5) {
                    r->foreign++;
                    continue;
                }
                if (idx < r->last_index)
                    r->in_order = 0;
                r->last_index = idx;
                r->accepted++;
                int64_t late = mono_ns() - sent_at[idx];
                if (late < r->min_late_ns)
                    r->min_late_ns = late;
                if (late > r->max_late_ns)
                    r->max_late_ns = late;
            }
        }
        if (i == n)
            break;
    }
    ck_assert_int_eq(ufm_can_fault_stats(rx, &r->fs), 0);
    ufm_can_bus_stats_t bs = ufm_can_bus_stats(rx);
    ck_assert_uint_eq(bs.rx, r->fs.out);
    ck_assert_uint_eq(bs.rx_dropped, 0);
    ck_assert_uint_eq(r->fs.in, (uint64_t)n); /* every sent frame reached the wrapper */
    ck_assert_uint_eq(r->fs.queue_full, 0);
    ufm_can_bus_close(rx);
    ufm_can_bus_close(tx);
}

enum { N = 2000, PACE = 20000 /* 20 us: fast, but never more than the socket buffer holds */ };

START_TEST(test_passthrough)
{
    run_t r;
    run("", N, PACE, &r);
    ck_assert_int_eq(r.accepted, N);
    ck_assert_int_eq(r.foreign, 0);
    ck_assert(r.in_order);
    ck_assert_uint_eq(ufm_can_mailbox_lost(&r.mb), 0);
    ck_assert_uint_eq(r.fs.out, N);
    ck_assert_uint_eq(r.fs.lost + r.fs.corrupted + r.fs.duplicated + r.fs.reordered + r.fs.unknown + r.fs.flood +
                          r.fs.delayed + r.fs.counter_corrupted, 0);
}
END_TEST

START_TEST(test_loss_bursts)
{
    run_t r;
    run("loss=0.05,burst=3,seed=7", N, PACE, &r);
    ck_assert_uint_gt(r.fs.loss_events, 10);
    /* Each event drops burst frames, except perhaps the last one cut short by the end. */
    ck_assert_uint_le(r.fs.lost, 3 * r.fs.loss_events);
    ck_assert_uint_gt(r.fs.lost, 3 * (r.fs.loss_events - 1));
    uint64_t trailing = (uint64_t)(N - 1 - r.last_index);
    ck_assert_uint_eq(ufm_can_mailbox_lost(&r.mb), r.fs.lost - trailing);
    ck_assert_int_eq(r.accepted, N - (int)r.fs.lost);
    ck_assert_uint_eq(r.mb.bad_crc + r.mb.unknown_id + ufm_can_mailbox_repeated(&r.mb), 0);
}
END_TEST

START_TEST(test_corrupt_is_crc_error)
{
    run_t r;
    run("corrupt=0.05,seed=3", N, PACE, &r);
    ck_assert_uint_gt(r.fs.corrupted, 50);
    ck_assert_uint_eq(r.mb.bad_crc, r.fs.corrupted);
    ck_assert_uint_eq(r.mb.bad_range + r.mb.bad_dlc + r.mb.unknown_id, 0);
    ck_assert_int_eq(r.accepted, N - (int)r.fs.corrupted);
}
END_TEST

START_TEST(test_counter_corruption_detected)
{
    run_t r;
    run("counter=0.005,seed=11", N, PACE, &r);
    ck_assert_uint_gt(r.fs.counter_corrupted, 4);
    ck_assert_uint_eq(r.mb.bad_crc, 0); /* resealed: only the counters can tell */
    uint64_t lost = ufm_can_mailbox_lost(&r.mb), rep = ufm_can_mailbox_repeated(&r.mb),
             late = ufm_can_mailbox_late(&r.mb);
    /* Each rewrite is seen: the frame itself comes early (a gap), again or late, and none of
     * these happen on the clean stream. */
    ck_assert_uint_ge(lost + rep + late, r.fs.counter_corrupted);
    ck_assert_int_ge(r.accepted, N - (int)((1 + UFM_CAN_SEQ_LATE_WINDOW) * r.fs.counter_corrupted));
}
END_TEST

START_TEST(test_duplicates_refused)
{
    run_t r;
    run("dup=0.05,seed=5", N, PACE, &r);
    ck_assert_uint_gt(r.fs.duplicated, 50);
    ck_assert_uint_eq(ufm_can_mailbox_repeated(&r.mb), r.fs.duplicated);
    ck_assert_uint_eq(ufm_can_mailbox_lost(&r.mb), 0);
    ck_assert_int_eq(r.accepted, N);
    ck_assert_uint_eq(r.fs.out, N + r.fs.duplicated);
}
END_TEST

START_TEST(test_reorder_swaps)
{
    run_t r;
    run("reorder=0.02,seed=9", N, PACE, &r);
    ck_assert_uint_gt(r.fs.reordered, 10);
    ck_assert(r.in_order); /* the mailbox never went back to older data */
    ck_assert_int_eq(r.accepted, N - (int)r.fs.reordered);
    ck_assert_uint_eq(ufm_can_mailbox_late(&r.mb), r.fs.reordered);
    ck_assert_uint_eq(ufm_can_mailbox_lost(&r.mb), 0);
    ck_assert_uint_eq(ufm_can_mailbox_repeated(&r.mb), 0);
}
END_TEST

START_TEST(test_unknown_ids_counted)
{
    run_t r;
    run("unknown=0.05,seed=13", N, PACE, &r);
    ck_assert_uint_gt(r.fs.unknown, 50);
    ck_assert_uint_eq(r.mb.unknown_id, r.fs.unknown);
    ck_assert_int_eq(r.accepted, N);
    ck_assert_uint_eq(ufm_can_mailbox_lost(&r.mb), 0);
}
END_TEST

START_TEST(test_flood_does_not_starve)
{
    run_t r;
    run("flood=16,seed=17", 500, 200000, &r);
    ck_assert_uint_eq(r.fs.flood, 16u * 500u);
    ck_assert_uint_eq(r.mb.unknown_id, r.fs.flood);
    ck_assert_int_eq(r.accepted, 500); /* every valid frame, in order, none lost */
    ck_assert(r.in_order);
    ck_assert_uint_eq(ufm_can_mailbox_lost(&r.mb), 0);
    /* Flooding with a protocol id: random payloads fail the CRC, valid frames still all arrive. */
    run("flood=8,flood_id=0x110,seed=19", 300, 200000, &r);
    ck_assert_uint_eq(r.fs.flood, 8u * 300u);
    ck_assert_uint_ge(r.mb.bad_crc, 8u * 300u * 97u / 100u); /* CRC-8 lets about 1 in 256 through */
    /* A forged frame that passes the CRC is accepted (and may make the next real one look like
     * a repeat): a limit of an 8-bit CRC, stated here, not hidden. */
    ck_assert_int_ge(r.accepted, 300 - 2 * r.foreign - 2);
    ck_assert_int_le(r.foreign, 40);
}
END_TEST

START_TEST(test_delay_and_jitter)
{
    run_t r;
    /* 1 kHz like the real stream, 20 +- 5 ms: never earlier than 15 ms after the send. */
    run("delay_ms=20,jitter_ms=5,seed=23", 300, 1000000, &r);
    ck_assert_int_eq(r.accepted, 300);
    ck_assert(r.in_order);
    ck_assert_uint_eq(r.fs.delayed, 300);
    ck_assert_int_ge(r.min_late_ns, 14000000); /* 15 ms, less 1 ms for mapping kernel timestamps */
    ck_assert_int_lt(r.max_late_ns, 1000000000); /* generous: a loaded machine is slow, not wrong */
    ck_assert_uint_eq(ufm_can_mailbox_lost(&r.mb), 0);
}
END_TEST

START_TEST(test_fd_polls_when_due)
{
    char spec[256];
    snprintf(spec, sizeof spec, "fault:delay_ms=50:%s", inner);
    ufm_can_bus_t *rx = open_ok(spec), *tx = open_ok(inner);
    ufm_can_frame_t f;
    joint_frame(0, &f);
    int64_t t0 = mono_ns();
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
    struct pollfd p = {.fd = ufm_can_bus_fd(rx), .events = POLLIN};
    /* Readable at once (the inner socket has it), but the frame is not due yet. */
    ck_assert_int_eq(poll(&p, 1, 1000), 1);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_TIMEOUT);
    /* Now only the timer can wake us: at the due time, not before. */
    ck_assert_int_eq(poll(&p, 1, 2000), 1);
    ck_assert_int_ge(mono_ns() - t0, 49000000);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_OK);
    ck_assert_uint_eq(f.id, UFM_CAN_ID_JOINT_ANGLES);
    ufm_can_bus_close(rx);
    ufm_can_bus_close(tx);
}
END_TEST

static int64_t cpu_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int readable_now(ufm_can_bus_t *b)
{
    struct pollfd p = {.fd = ufm_can_bus_fd(b), .events = POLLIN};
    return poll(&p, 1, 0);
}

/* The descriptor says "a frame may be due" and nothing else: quiet while the queue holds only
 * frames due later (after the timer fired for an earlier one, and once the queue is empty),
 * readable from the due time on. Each "quiet" check comes right after what it follows, at least
 * 1 s before the next frame is due (a margin no scheduler of a working host eats); each
 * "readable" one waits for it, never with an upper bound. */
START_TEST(test_fd_quiet_until_due)
{
    char spec[256];
    snprintf(spec, sizeof spec, "fault:delay_ms=2500:%s", inner);
    ufm_can_bus_t *rx = open_ok(spec), *tx = open_ok(inner);
    ufm_can_frame_t f;
    joint_frame(1, &f);
    const int64_t t0 = mono_ns();
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
    struct pollfd p = {.fd = ufm_can_bus_fd(rx), .events = POLLIN};
    ck_assert_int_eq(poll(&p, 1, 1000), 1);                      /* the inner socket has it */
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_TIMEOUT); /* taken, not due */
    ck_assert_int_eq(readable_now(rx), 0);
    ck_assert_int_eq(poll(&p, 1, 10000), 1);                     /* the timer, at the due time */
    ck_assert_int_ge(mono_ns() - t0, 2490000000LL);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_OK);
    ck_assert_int_eq(readable_now(rx), 0);                       /* empty: the timer is off */
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_TIMEOUT);
    /* two frames 1 s apart: once the first is out, the descriptor is quiet for the second */
    joint_frame(2, &f);
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
    ck_assert_int_eq(poll(&p, 1, 1000), 1);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_TIMEOUT);
    usleep(1000000);
    joint_frame(3, &f);
    const int64_t t3 = mono_ns();
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
    ck_assert_int_eq(poll(&p, 1, 10000), 1);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_TIMEOUT); /* the third, taken, not due */
    ck_assert_int_eq(poll(&p, 1, 10000), 1);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_OK);   /* the second */
    ck_assert_int_lt(mono_ns() - t3, 2500000000LL);              /* ... came before the third was due */
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS), 0);
    ck_assert_int_eq(ufm_can_mailbox_put(&mb, &f), UFM_MSG_JOINTS);
    ck_assert_int_eq(index_of(&mb.joints), 2);
    ck_assert_int_eq(readable_now(rx), 0);                       /* the third is due about 1 s later */
    ck_assert_int_eq(poll(&p, 1, 10000), 1);
    ck_assert_int_ge(mono_ns() - t3, 2490000000LL);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_OK);
    ufm_can_bus_close(rx);
    ufm_can_bus_close(tx);
}
END_TEST

/* A receive with a long timeout hands a delayed frame out when it is due, not at its timeout;
 * one with nothing coming waits its whole timeout; a held (reordered) frame whose successor
 * never comes is handed out at its hold deadline. Lower bounds exact, upper bounds generous.
 * A wait sleeps: its thread's CPU time stays under 30 ms (a few system calls take
 * microseconds; a wait that spins takes what the scheduler gives it). */
START_TEST(test_recv_waits_for_due)
{
    char spec[256];
    snprintf(spec, sizeof spec, "fault:delay_ms=200:%s", inner);
    ufm_can_bus_t *rx = open_ok(spec), *tx = open_ok(inner);
    ufm_can_frame_t f;
    joint_frame(4, &f);
    int64_t t0 = mono_ns(), c0 = cpu_ns();
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 8000000000LL), UFM_BUS_OK);
    int64_t dt = mono_ns() - t0;
    ck_assert_int_ge(dt, 199000000);
    ck_assert_int_lt(dt, 4000000000LL);
    ck_assert_int_lt(cpu_ns() - c0, 30000000);
    t0 = mono_ns();
    c0 = cpu_ns();
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 300000000), UFM_BUS_TIMEOUT);
    ck_assert_int_ge(mono_ns() - t0, 300000000);
    ck_assert_int_lt(cpu_ns() - c0, 30000000);
    c0 = cpu_ns();
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 250000000), UFM_BUS_TIMEOUT);
    ck_assert_int_lt(cpu_ns() - c0, 30000000);
    ufm_can_bus_close(rx);
    snprintf(spec, sizeof spec, "fault:reorder=1,hold_ms=250,seed=5:%s", inner);
    rx = open_ok(spec);
    joint_frame(5, &f);
    t0 = mono_ns();
    c0 = cpu_ns();
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 8000000000LL), UFM_BUS_OK);
    dt = mono_ns() - t0;
    ck_assert_int_ge(dt, 249000000);
    ck_assert_int_lt(dt, 4000000000LL);
    ck_assert_int_lt(cpu_ns() - c0, 30000000);
    ufm_can_bus_close(rx);
    ufm_can_bus_close(tx);
}
END_TEST

typedef struct {
    ufm_can_bus_t *tx;
    int64_t after_ns;
} later_t;

static void *send_later(void *arg)
{
    const later_t *l = arg;
    struct timespec ts = {(time_t)(l->after_ns / 1000000000), (long)(l->after_ns % 1000000000)};
    nanosleep(&ts, NULL);
    ufm_can_frame_t f;
    joint_frame(6, &f);
    ufm_can_bus_send(l->tx, &f);
    return NULL;
}

/* A receive without a deadline (or a long one) sleeps until a frame comes - from another thread's
 * send 300 ms later - and hands it out: the wake-up by the inner transport is no error, and the
 * wait spins no CPU. One with a short timeout ends at it, though a delayed frame is due long
 * after. */
START_TEST(test_recv_wakes_for_frames)
{
    char spec[256];
    snprintf(spec, sizeof spec, "fault::%s", inner);
    for (int forever = 0; forever < 2; ++forever) {
        ufm_can_bus_t *rx = open_ok(spec), *tx = open_ok(inner);
        later_t l = {tx, 300000000};
        pthread_t th;
        const int64_t t0 = mono_ns(), c0 = cpu_ns();
        ck_assert_int_eq(pthread_create(&th, NULL, send_later, &l), 0);
        ufm_can_frame_t f;
        ck_assert_int_eq(ufm_can_bus_recv(rx, &f, forever ? -1 : 8000000000LL), UFM_BUS_OK);
        ck_assert_uint_eq(f.id, UFM_CAN_ID_JOINT_ANGLES);
        ck_assert_int_ge(mono_ns() - t0, 299000000);
        ck_assert_int_lt(cpu_ns() - c0, 30000000);
        pthread_join(th, NULL);
        ufm_can_bus_close(rx);
        ufm_can_bus_close(tx);
    }
    /* without a deadline, a delayed frame already taken in: handed out at its due time */
    snprintf(spec, sizeof spec, "fault:delay_ms=200:%s", inner);
    {
        ufm_can_bus_t *rx = open_ok(spec), *tx = open_ok(inner);
        ufm_can_frame_t f;
        joint_frame(14, &f);
        const int64_t t0 = mono_ns();
        ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
        struct pollfd p = {.fd = ufm_can_bus_fd(rx), .events = POLLIN};
        ck_assert_int_eq(poll(&p, 1, 1000), 1);
        ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_TIMEOUT); /* taken, not due */
        ck_assert_int_eq(ufm_can_bus_recv(rx, &f, -1), UFM_BUS_OK);
        ck_assert_int_ge(mono_ns() - t0, 199000000);
        ufm_can_bus_close(rx);
        ufm_can_bus_close(tx);
    }
    snprintf(spec, sizeof spec, "fault:delay_ms=5000:%s", inner);
    ufm_can_bus_t *rx = open_ok(spec), *tx = open_ok(inner);
    ufm_can_frame_t f;
    joint_frame(7, &f);
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
    const int64_t t0 = mono_ns();
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 100000000), UFM_BUS_TIMEOUT);
    const int64_t dt = mono_ns() - t0;
    ck_assert_int_ge(dt, 100000000);
    ck_assert_int_lt(dt, 2500000000LL); /* not at the frame's due time, 5 s on */
    ufm_can_bus_close(rx);
    ufm_can_bus_close(tx);
}
END_TEST

START_TEST(test_reproducible)
{
    const char *faults = "loss=0.03,burst=2,counter=0.01,corrupt=0.02,unknown=0.02,dup=0.02,seed=42";
    run_t a, b, c;
    run(faults, N, PACE, &a);
    run(faults, N, PACE, &b);
    ck_assert_mem_eq(&a.fs, &b.fs, sizeof a.fs);
    ck_assert_uint_eq(a.digest, b.digest);
    ck_assert_uint_eq(ufm_can_mailbox_lost(&a.mb), ufm_can_mailbox_lost(&b.mb));
    run("loss=0.03,burst=2,counter=0.01,corrupt=0.02,unknown=0.02,dup=0.02,seed=43", N, PACE, &c);
    ck_assert_uint_ne(a.digest, c.digest);
}
END_TEST

START_TEST(test_send_passes_through)
{
    char spec[256];
    snprintf(spec, sizeof spec, "fault:loss=1:%s", inner);
    ufm_can_bus_t *fb = open_ok(spec), *plain = open_ok(inner);
    ufm_can_frame_t f, g;
    joint_frame(1, &f);
    ck_assert_int_eq(ufm_can_bus_send(fb, &f), UFM_BUS_OK); /* faults are on receive only */
    ck_assert_int_eq(ufm_can_bus_recv(plain, &g, 1000000000), UFM_BUS_OK);
    ck_assert_mem_eq(g.data, f.data, 8);
    ck_assert_int_eq(ufm_can_bus_send(plain, &f), UFM_BUS_OK);
    ck_assert_int_eq(ufm_can_bus_recv(fb, &g, 100000000), UFM_BUS_TIMEOUT); /* loss=1 */
    ck_assert(strncmp(ufm_can_bus_name(fb), "fault:lo:", 9) == 0);
    ufm_can_fault_stats_t fs;
    ck_assert_int_eq(ufm_can_fault_stats(plain, &fs), -1);
    ck_assert_int_eq(ufm_can_fault_stats(fb, &fs), 0);
    ck_assert_uint_eq(fs.lost, 1);
    ufm_can_bus_close(fb);
    ufm_can_bus_close(plain);
}
END_TEST

/* A held frame (reorder) whose successor never comes: the descriptor turns readable at its hold
 * deadline, not before (the timer is armed for the held frame too). */
START_TEST(test_fd_polls_for_a_held_frame)
{
    char spec[256];
    snprintf(spec, sizeof spec, "fault:reorder=1,hold_ms=300,seed=5:%s", inner);
    ufm_can_bus_t *rx = open_ok(spec), *tx = open_ok(inner);
    ufm_can_frame_t f;
    joint_frame(8, &f);
    const int64_t t0 = mono_ns();
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
    struct pollfd p = {.fd = ufm_can_bus_fd(rx), .events = POLLIN};
    ck_assert_int_eq(poll(&p, 1, 1000), 1);                         /* the inner socket has it */
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_TIMEOUT); /* held */
    ck_assert_int_eq(poll(&p, 1, 10000), 1);
    ck_assert_int_ge(mono_ns() - t0, 299000000);
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_OK);
    ufm_can_bus_close(rx);
    ufm_can_bus_close(tx);
}
END_TEST

/* Two frames taken in one fill, one handed out: the other is due, and the descriptor says so
 * though the inner socket is empty now (the timer, disarmed while the queue was empty, is armed
 * again for a time already past). */
START_TEST(test_fd_readable_for_a_queued_frame)
{
    char spec[256];
    snprintf(spec, sizeof spec, "fault::%s", inner);
    ufm_can_bus_t *rx = open_ok(spec), *tx = open_ok(inner);
    ufm_can_frame_t f;
    struct pollfd p = {.fd = ufm_can_bus_fd(rx), .events = POLLIN};
    for (int round = 0; round < 2; ++round) {
        for (int i = 0; i < 2; ++i) {
            joint_frame(10 + i, &f);
            ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
        }
        ck_assert_int_eq(poll(&p, 1, 1000), 1);
        usleep(100000); /* both in the inner socket */
        ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_OK);
        ck_assert_int_eq(poll(&p, 1, 2000), 1);
        ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_OK);
        ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 0), UFM_BUS_TIMEOUT); /* empty: disarmed */
    }
    ufm_can_bus_close(rx);
    ufm_can_bus_close(tx);
}
END_TEST

/* Descriptor 0 is a descriptor: with stdin closed the wrapper's timer gets it, and the wrapper
 * works as ever (a daemon runs so). */
START_TEST(test_timer_on_descriptor_zero)
{
    ufm_can_bus_t *b = open_ok(inner), *tx = open_ok(inner);
    const int saved = dup(0);
    ck_assert_int_ge(saved, 0);
    close(0);
    char err[256] = "";
    ck_assert_msg(ufm_can_bus_wrap_fault("delay_ms=100", NULL, &b, err, sizeof err) == UFM_BUS_OK, "%s", err);
    ufm_can_frame_t f;
    joint_frame(12, &f);
    const int64_t t0 = mono_ns();
    ck_assert_int_eq(ufm_can_bus_send(tx, &f), UFM_BUS_OK);
    struct pollfd p = {.fd = ufm_can_bus_fd(b), .events = POLLIN};
    ck_assert_int_eq(poll(&p, 1, 1000), 1);
    ck_assert_int_eq(ufm_can_bus_recv(b, &f, 0), UFM_BUS_TIMEOUT);
    ck_assert_int_eq(poll(&p, 1, 10000), 1); /* the timer, on descriptor 0 */
    ck_assert_int_ge(mono_ns() - t0, 99000000);
    ck_assert_int_eq(ufm_can_bus_recv(b, &f, 0), UFM_BUS_OK);
    ufm_can_bus_close(b);
    ufm_can_bus_close(tx);
    ck_assert_int_eq(dup2(saved, 0), 0);
    close(saved);
}
END_TEST

static void on_signal(int sig) { (void)sig; }

typedef struct {
    pthread_t target;
    ufm_can_bus_t *tx;
} interrupter_t;

static void *interrupt_then_send(void *arg)
{
    const interrupter_t *it = arg;
    const struct timespec ms100 = {0, 100000000};
    nanosleep(&ms100, NULL);
    pthread_kill(it->target, SIGUSR1);
    nanosleep(&ms100, NULL);
    ufm_can_frame_t f;
    joint_frame(13, &f);
    ufm_can_bus_send(it->tx, &f);
    return NULL;
}

/* A signal in the middle of a wait is no error: the receive waits on and gets the frame. */
START_TEST(test_wait_survives_a_signal)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal; /* no SA_RESTART: the wait returns EINTR */
    sigaction(SIGUSR1, &sa, NULL);
    char spec[256];
    snprintf(spec, sizeof spec, "fault::%s", inner);
    ufm_can_bus_t *rx = open_ok(spec), *tx = open_ok(inner);
    interrupter_t it = {pthread_self(), tx};
    pthread_t th;
    ck_assert_int_eq(pthread_create(&th, NULL, interrupt_then_send, &it), 0);
    ufm_can_frame_t f;
    ck_assert_int_eq(ufm_can_bus_recv(rx, &f, 8000000000LL), UFM_BUS_OK);
    pthread_join(th, NULL);
    ufm_can_bus_close(rx);
    ufm_can_bus_close(tx);
}
END_TEST

START_TEST(test_bad_specs)
{
    static const char *bad[] = {"fault:", "fault:loss=0.1", "fault:loss=0.1:", "fault:loss=2:loopback",
                                "fault:bogus=1:loopback", "fault:loss:loopback", "fault:burst=0:loopback",
                                "fault:flood=65:loopback", "fault:flood_id=0x800:loopback",
                                "fault:delay_ms=-1:loopback", "fault:seed=-3:loopback",
                                "fault:loss=0.1:nonsense", "fault:dup=0.1x:loopback",
                                "fault:counter=-0.5:loopback", "fault:corrupt=-0.01:loopback"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; ++i) {
        ufm_can_bus_t *b = (ufm_can_bus_t *)1;
        char err[256] = "";
        ck_assert_int_eq(ufm_can_bus_open(bad[i], NULL, 0, &b, err, sizeof err), UFM_BUS_E_SPEC);
        ck_assert_ptr_null(b);
        ck_assert_msg(err[0] != '\0', "%s: no message", bad[i]);
    }
    /* what the refusals say: no inner spec, a parameter list too long (and nothing past it read) */
    ufm_can_bus_t *b = NULL;
    char err[512] = "";
    ck_assert_int_eq(ufm_can_bus_open("fault:loss=0.1:", NULL, 0, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_msg(strstr(err, "expected fault:<key=value,...>:<inner spec>") != NULL, "%s", err);
    char longspec[1200];
    memset(longspec, 0, sizeof longspec);
    memcpy(longspec, "fault:", 6);
    for (int i = 0; i < 1000; ++i)
        longspec[6 + i] = i % 10 == 9 ? ',' : 'x';
    strcat(longspec, ":loopback");
    ck_assert_int_eq(ufm_can_bus_open(longspec, NULL, 0, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_msg(strstr(err, "parameter list longer than") != NULL, "%s", err);
    /* a value read by strtoull is judged by its own errno, not one left from before */
    char spec[256];
    snprintf(spec, sizeof spec, "fault:seed=5,flood_id=0x10:%s", inner);
    errno = ERANGE;
    ufm_can_bus_close(open_ok(spec));
    /* Nested wrappers and the empty fault list are fine. */
    snprintf(spec, sizeof spec, "fault:dup=0.5:fault::%s", inner);
    ufm_can_bus_close(open_ok(spec));
}
END_TEST

int main(void)
{
    Suite *s = suite_create("can_fault");
    TCase *tc = tcase_create("faults");
    tcase_add_checked_fixture(tc, setup, NULL);
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_passthrough);
    tcase_add_test(tc, test_loss_bursts);
    tcase_add_test(tc, test_corrupt_is_crc_error);
    tcase_add_test(tc, test_counter_corruption_detected);
    tcase_add_test(tc, test_duplicates_refused);
    tcase_add_test(tc, test_reorder_swaps);
    tcase_add_test(tc, test_unknown_ids_counted);
    tcase_add_test(tc, test_flood_does_not_starve);
    tcase_add_test(tc, test_delay_and_jitter);
    tcase_add_test(tc, test_fd_polls_when_due);
    tcase_add_test(tc, test_fd_quiet_until_due);
    tcase_add_test(tc, test_fd_polls_for_a_held_frame);
    tcase_add_test(tc, test_fd_readable_for_a_queued_frame);
    tcase_add_test(tc, test_timer_on_descriptor_zero);
    tcase_add_test(tc, test_wait_survives_a_signal);
    tcase_add_test(tc, test_recv_waits_for_due);
    tcase_add_test(tc, test_recv_wakes_for_frames);
    tcase_add_test(tc, test_reproducible);
    tcase_add_test(tc, test_send_passes_through);
    tcase_add_test(tc, test_bad_specs);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_ENV, CK_FORK_GETENV);
}
