/* The in-memory wire (ufm/can_mem.h), on virtual clocks: handles exchange frames and count them,
 * a node never hears itself, the receive filter holds, a frame stamped in the receiver's future
 * waits for its clock, out-of-order appends come out in stamp order (stable for ties), a full
 * queue drops and counts only what did not fit, an outage refuses sends and is reported once per
 * handle, a handle opened later gets no earlier frames, and two stepped node loops exchange the
 * same frames on every run. */
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ufm/can_fault.h"
#include "ufm/can_mailbox.h"
#include "ufm/can_mem.h"
#include "ufm_check.h"

static ufm_can_frame_t frame(uint32_t id, uint8_t tag)
{
    ufm_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.dlc = 2;
    f.data[0] = tag;
    f.data[1] = (uint8_t)~tag;
    f.t_ns = -12345; /* ignored by send */
    return f;
}

static ufm_can_mem_t *wire(size_t queue_frames)
{
    char err[128] = "";
    ufm_can_mem_t *w = ufm_can_mem_create(queue_frames, err, sizeof err);
    ck_assert_msg(w != NULL, "create: %s", err);
    return w;
}

static ufm_can_bus_t *node(ufm_can_mem_t *w, ufm_vclock_t *vc, const char *name,
                           const uint32_t *ids, size_t n_ids)
{
    char err[128] = "";
    ufm_can_bus_t *b = NULL;
    ck_assert_msg(ufm_can_bus_open_mem(w, &vc->base, name, ids, n_ids, &b, err, sizeof err) == UFM_BUS_OK,
                  "open: %s", err);
    ck_assert_ptr_nonnull(b);
    return b;
}

static void send_ok(ufm_can_bus_t *b, uint32_t id, uint8_t tag)
{
    ufm_can_frame_t f = frame(id, tag);
    ck_assert_int_eq(ufm_can_bus_send(b, &f), UFM_BUS_OK);
}

/* The next frame must be @p id / @p tag stamped @p t_ns. */
static void recv_is(ufm_can_bus_t *b, uint32_t id, uint8_t tag, int64_t t_ns)
{
    ufm_can_frame_t f;
    memset(&f, 0xAB, sizeof f);
    ck_assert_int_eq(ufm_can_bus_recv(b, &f, 0), UFM_BUS_OK);
    ck_assert_uint_eq(f.id, id);
    ck_assert_uint_eq(f.dlc, 2);
    ck_assert_uint_eq(f.data[0], tag);
    ck_assert_uint_eq(f.data[1], (uint8_t)~tag);
    for (int i = 2; i < 8; ++i)
        ck_assert_uint_eq(f.data[i], 0);
    ck_assert_int_eq(f.t_ns, t_ns);
}

static void recv_nothing(ufm_can_bus_t *b)
{
    ufm_can_frame_t f;
    ck_assert_int_eq(ufm_can_bus_recv(b, &f, 0), UFM_BUS_TIMEOUT);
}

static void stats_are(ufm_can_bus_t *b, uint64_t tx, uint64_t tx_failed, uint64_t tx_down, uint64_t rx,
                      uint64_t rx_dropped, uint64_t rx_down)
{
    ufm_can_bus_stats_t s = ufm_can_bus_stats(b);
    ck_assert_uint_eq(s.tx, tx);
    ck_assert_uint_eq(s.tx_failed, tx_failed);
    ck_assert_uint_eq(s.tx_down, tx_down);
    ck_assert_uint_eq(s.rx, rx);
    ck_assert_uint_eq(s.rx_dropped, rx_dropped);
    ck_assert_uint_eq(s.rx_down, rx_down);
    ck_assert_uint_eq(s.rx_error_frames, 0);
    ck_assert_uint_eq(s.rx_malformed, 0);
}

START_TEST(test_exchange)
{
    ufm_can_mem_t *w = wire(8);
    ufm_vclock_t ca, cb;
    ufm_vclock_init(&ca, 1000);
    ufm_vclock_init(&cb, 1000);
    ufm_can_bus_t *a = node(w, &ca, "ctl", NULL, 0);
    ufm_can_bus_t *b = node(w, &cb, NULL, NULL, 0);
    ck_assert_str_eq(ufm_can_bus_name(a), "ctl");
    ck_assert_str_eq(ufm_can_bus_name(b), "mem0");
    ck_assert_int_eq(ufm_can_bus_fd(a), -1);
    ck_assert_int_eq(ufm_can_bus_fd(b), -1);

    send_ok(a, 0x100, 1);
    cb.now_ns = 1200;
    send_ok(b, 0x200, 2);
    send_ok(b, 0x201, 3);
    recv_is(b, 0x100, 1, 1000);
    recv_nothing(b);
    ca.now_ns = 1200;
    recv_is(a, 0x200, 2, 1200);
    recv_is(a, 0x201, 3, 1200);
    /* nothing more: at once, whatever the timeout (nothing arrives while a node waits) */
    ufm_can_frame_t f;
    ck_assert_int_eq(ufm_can_bus_recv(a, &f, 1000000000), UFM_BUS_TIMEOUT);
    ck_assert_int_eq(ufm_can_bus_recv(a, &f, -1), UFM_BUS_TIMEOUT);
    ck_assert_int_eq(ca.now_ns, 1200); /* and no time passed */
    stats_are(a, 1, 0, 0, 2, 0, 0);
    stats_are(b, 2, 0, 0, 1, 0, 0);

    /* malformed frames are refused, counted, and go nowhere */
    ufm_can_frame_t bad = frame(0x100, 9);
    bad.dlc = 9;
    ck_assert_int_eq(ufm_can_bus_send(a, &bad), UFM_BUS_E_FRAME);
    bad = frame(0x800, 9);
    ck_assert_int_eq(ufm_can_bus_send(a, &bad), UFM_BUS_E_FRAME);
    cb.now_ns = 5000;
    recv_nothing(b);
    stats_are(a, 1, 2, 0, 2, 0, 0);
    stats_are(b, 2, 0, 0, 1, 0, 0);

    /* the highest id and an empty frame are fine */
    ufm_can_frame_t edge;
    memset(&edge, 0, sizeof edge);
    edge.id = 0x7FF;
    edge.dlc = 0;
    ck_assert_int_eq(ufm_can_bus_send(a, &edge), UFM_BUS_OK);
    ck_assert_int_eq(ufm_can_bus_recv(b, &f, 0), UFM_BUS_OK);
    ck_assert_uint_eq(f.id, 0x7FF);
    ck_assert_uint_eq(f.dlc, 0);
    ck_assert_int_eq(f.t_ns, 1200);
    ufm_can_bus_close(a);
    ufm_can_bus_close(b);
    ufm_can_mem_destroy(w);
}
END_TEST

/* A flood cannot hold a node's cycle: one drain takes at most UFM_CAN_DRAIN_MAX frames, and the
 * rest wait for the next (each counted once, here as unknown ids). */
START_TEST(test_drain_is_bounded)
{
    ufm_can_mem_t *w = wire(512);
    ufm_vclock_t ca, cb;
    ufm_vclock_init(&ca, 100);
    ufm_vclock_init(&cb, 100);
    ufm_can_bus_t *a = node(w, &ca, "flood", NULL, 0);
    ufm_can_bus_t *b = node(w, &cb, "node", NULL, 0);
    for (int i = 0; i < 200; ++i)
        send_ok(a, 0x000, (uint8_t)i);
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS), 0);
    int64_t seen[UFM_MSG_COUNT] = {0};
    const int want[] = {UFM_CAN_DRAIN_MAX, UFM_CAN_DRAIN_MAX, UFM_CAN_DRAIN_MAX, 200 - 3 * UFM_CAN_DRAIN_MAX, 0};
    for (size_t k = 0; k < sizeof want / sizeof *want; ++k)
        ck_assert_int_eq(ufm_can_mailbox_drain(&mb, b, &cb.base, 0, seen), want[k]);
    ck_assert_uint_eq(mb.unknown_id, 200);
    /* an accepted frame stamps its slot with the receiver's clock (slot 0, TorqueCmd, too); a
     * refused one stamps nothing */
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_TORQUE) | UFM_MSG_BIT(UFM_MSG_JOINTS), 0);
    struct { int64_t before, seen[UFM_MSG_COUNT], after; } g;
    memset(&g, 0, sizeof g);
    const ufm_msg_torque_t tq = {{1.0, 2.0}, UFM_TORQUE_MODE_RUN};
    ufm_can_frame_t f;
    ufm_can_encode_torque(&tq, 1, &f);
    ca.now_ns = 5000;
    ck_assert_int_eq(ufm_can_bus_send(a, &f), UFM_BUS_OK);
    send_ok(a, 0x000, 1);
    cb.now_ns = 7000;
    ck_assert_int_eq(ufm_can_mailbox_drain(&mb, b, &cb.base, 0, g.seen), 2);
    ck_assert_int_eq(g.seen[UFM_MSG_TORQUE], 7000);
    for (int k = 1; k < UFM_MSG_COUNT; ++k)
        ck_assert_int_eq(g.seen[k], 0);
    ck_assert_int_eq(g.before, 0);
    ck_assert_int_eq(g.after, 0);
    ufm_can_bus_close(a);
    ufm_can_bus_close(b);
    ufm_can_mem_destroy(w);
}
END_TEST

START_TEST(test_no_echo)
{
    ufm_can_mem_t *w = wire(8);
    ufm_vclock_t ca, cb, cc;
    ufm_vclock_init(&ca, 10);
    ufm_vclock_init(&cb, 10);
    ufm_vclock_init(&cc, 10);
    ufm_can_bus_t *a = node(w, &ca, "a", NULL, 0);
    ufm_can_bus_t *b = node(w, &cb, "b", NULL, 0);
    ufm_can_bus_t *c = node(w, &cc, "c", NULL, 0);
    send_ok(a, 0x123, 7);
    send_ok(a, 0x124, 8);
    recv_nothing(a);
    ca.now_ns = 1000000;
    recv_nothing(a); /* not later either */
    recv_is(b, 0x123, 7, 10);
    recv_is(b, 0x124, 8, 10);
    recv_nothing(b);
    recv_is(c, 0x123, 7, 10);
    recv_is(c, 0x124, 8, 10);
    recv_nothing(c);
    stats_are(a, 2, 0, 0, 0, 0, 0);
    stats_are(b, 0, 0, 0, 2, 0, 0);
    stats_are(c, 0, 0, 0, 2, 0, 0);
    ufm_can_bus_close(c);
    ufm_can_bus_close(b);
    ufm_can_bus_close(a);
    ufm_can_mem_destroy(w);
}
END_TEST

START_TEST(test_filter)
{
    ufm_can_mem_t *w = wire(8);
    ufm_vclock_t ca, cb, cc;
    ufm_vclock_init(&ca, 0);
    ufm_vclock_init(&cb, 0);
    ufm_vclock_init(&cc, 0);
    const uint32_t ids[] = {0x100, 0x300};
    ufm_can_bus_t *a = node(w, &ca, "a", NULL, 0);
    ufm_can_bus_t *b = node(w, &cb, "b", ids, 2);
    ufm_can_bus_t *c = node(w, &cc, "c", NULL, 0);
    send_ok(a, 0x100, 1);
    send_ok(a, 0x200, 2);
    send_ok(a, 0x300, 3);
    send_ok(a, 0x301, 4);
    recv_is(b, 0x100, 1, 0);
    recv_is(b, 0x300, 3, 0);
    recv_nothing(b);
    recv_is(c, 0x100, 1, 0);
    recv_is(c, 0x200, 2, 0);
    recv_is(c, 0x300, 3, 0);
    recv_is(c, 0x301, 4, 0);
    recv_nothing(c);
    stats_are(a, 4, 0, 0, 0, 0, 0);
    stats_are(b, 0, 0, 0, 2, 0, 0); /* filtered frames are not drops */
    stats_are(c, 0, 0, 0, 4, 0, 0);
    ufm_can_bus_close(a);
    ufm_can_bus_close(b);
    ufm_can_bus_close(c);
    ufm_can_mem_destroy(w);
}
END_TEST

START_TEST(test_future_stamp_waits)
{
    ufm_can_mem_t *w = wire(8);
    ufm_vclock_t ca, cb;
    ufm_vclock_init(&ca, 5000);
    ufm_vclock_init(&cb, 1000);
    ufm_can_bus_t *a = node(w, &ca, "a", NULL, 0);
    ufm_can_bus_t *b = node(w, &cb, "b", NULL, 0);
    send_ok(a, 0x10, 1); /* at 5000: in b's future */
    recv_nothing(b);
    cb.now_ns = 4999;
    recv_nothing(b);
    stats_are(b, 0, 0, 0, 0, 0, 0);
    ufm_clock_sleep_until(&cb.base, 5000); /* as a loop would move it */
    recv_is(b, 0x10, 1, 5000);
    recv_nothing(b);
    stats_are(b, 0, 0, 0, 1, 0, 0);
    /* a frame behind a future one waits too, even if it is due: the queue is in stamp order */
    send_ok(a, 0x11, 2);       /* 5000 */
    ca.now_ns = 7000;
    send_ok(a, 0x12, 3);       /* 7000 */
    cb.now_ns = 6000;
    recv_is(b, 0x11, 2, 5000);
    recv_nothing(b);
    cb.now_ns = 7000;
    recv_is(b, 0x12, 3, 7000);
    recv_nothing(b);
    ufm_can_bus_close(a);
    ufm_can_bus_close(b);
    ufm_can_mem_destroy(w);
}
END_TEST

START_TEST(test_out_of_order_appends)
{
    ufm_can_mem_t *w = wire(16);
    ufm_vclock_t ca, cb, cc;
    ufm_vclock_init(&ca, 300);
    ufm_vclock_init(&cb, 0);
    ufm_vclock_init(&cc, 100);
    ufm_can_bus_t *a = node(w, &ca, "a", NULL, 0);
    ufm_can_bus_t *b = node(w, &cb, "b", NULL, 0);
    ufm_can_bus_t *c = node(w, &cc, "c", NULL, 0);
    /* a's cycle runs as a whole first (300 .. 500), then c's (100 .. 300): appended out of order */
    send_ok(a, 0x101, 1); /* 300 */
    send_ok(a, 0x102, 2); /* 300 */
    ca.now_ns = 500;
    send_ok(a, 0x103, 3); /* 500 */
    send_ok(c, 0x201, 4); /* 100 */
    cc.now_ns = 300;
    send_ok(c, 0x202, 5); /* 300: after a's two at 300 (sent before it) */
    send_ok(c, 0x203, 6); /* 300 */
    cc.now_ns = 500;
    send_ok(c, 0x204, 7); /* 500: after a's at 500 */
    cc.now_ns = 200;      /* (a clock never goes back; the wire does not care) */
    send_ok(c, 0x205, 8); /* 200 */
    cb.now_ns = 300;
    recv_is(b, 0x201, 4, 100);
    recv_is(b, 0x205, 8, 200);
    recv_is(b, 0x101, 1, 300);
    recv_is(b, 0x102, 2, 300);
    recv_is(b, 0x202, 5, 300);
    recv_is(b, 0x203, 6, 300);
    recv_nothing(b);
    cb.now_ns = 500;
    recv_is(b, 0x103, 3, 500);
    recv_is(b, 0x204, 7, 500);
    recv_nothing(b);
    stats_are(b, 0, 0, 0, 8, 0, 0);
    /* a got c's, in stamp order */
    ca.now_ns = 1000;
    recv_is(a, 0x201, 4, 100);
    recv_is(a, 0x205, 8, 200);
    recv_is(a, 0x202, 5, 300);
    recv_is(a, 0x203, 6, 300);
    recv_is(a, 0x204, 7, 500);
    recv_nothing(a);
    ufm_can_bus_close(a);
    ufm_can_bus_close(b);
    ufm_can_bus_close(c);
    ufm_can_mem_destroy(w);
}
END_TEST

START_TEST(test_overflow)
{
    ufm_can_mem_t *w = wire(4);
    ufm_vclock_t ca, cb, cc;
    ufm_vclock_init(&ca, 10);
    ufm_vclock_init(&cb, 0);
    ufm_vclock_init(&cc, 0);
    const uint32_t only[] = {0x105};
    ufm_can_bus_t *a = node(w, &ca, "a", NULL, 0);
    ufm_can_bus_t *b = node(w, &cb, "b", NULL, 0);
    ufm_can_bus_t *c = node(w, &cc, "c", only, 1);
    for (uint8_t i = 0; i < 6; ++i) { /* ids 0x100 .. 0x105 at 10 .. 15 */
        ca.now_ns = 10 + i;
        send_ok(a, 0x100u + i, i);
    }
    /* a frame stamped before everything queued does not fit either: the arriving one is lost */
    ca.now_ns = 1;
    send_ok(a, 0x105, 99);
    stats_are(a, 7, 0, 0, 0, 0, 0);
    ck_assert_uint_eq(ufm_can_bus_stats(b).rx_dropped, 3);
    cb.now_ns = 100;
    for (uint8_t i = 0; i < 4; ++i)
        recv_is(b, 0x100u + i, i, 10 + i);
    recv_nothing(b);
    stats_are(b, 0, 0, 0, 4, 3, 0);
    /* c's queue had room: it lost nothing */
    cc.now_ns = 100;
    recv_is(c, 0x105, 99, 1);
    recv_is(c, 0x105, 5, 15);
    recv_nothing(c);
    stats_are(c, 0, 0, 0, 2, 0, 0);
    /* drained, b takes frames again, a whole queue of them */
    ca.now_ns = 20;
    for (uint8_t i = 0; i < 4; ++i)
        send_ok(a, 0x110u + i, (uint8_t)(20 + i));
    for (uint8_t i = 0; i < 4; ++i)
        recv_is(b, 0x110u + i, (uint8_t)(20 + i), 20);
    recv_nothing(b);
    stats_are(b, 0, 0, 0, 8, 3, 0);
    stats_are(a, 11, 0, 0, 0, 0, 0);
    ufm_can_bus_close(a);
    ufm_can_bus_close(b);
    ufm_can_bus_close(c);
    ufm_can_mem_destroy(w);
}
END_TEST

START_TEST(test_outage)
{
    ufm_can_mem_t *w = wire(8);
    ck_assert_int_eq(ufm_can_mem_outage(w, 1000, 2000), 0);
    ck_assert_int_eq(ufm_can_mem_outage(w, 3000, 3500), 0);
    ufm_vclock_t ca, cb;
    ufm_vclock_init(&ca, 900);
    ufm_vclock_init(&cb, 900);
    ufm_can_bus_t *a = node(w, &ca, "a", NULL, 0);
    ufm_can_bus_t *b = node(w, &cb, "b", NULL, 0);
    send_ok(a, 0x100, 1); /* 900: before the outage */
    send_ok(a, 0x100, 2);
    ufm_can_frame_t f = frame(0x100, 3);
    ca.now_ns = 1000;
    ck_assert_int_eq(ufm_can_bus_send(a, &f), UFM_BUS_E_DOWN);
    ca.now_ns = 1999;
    ck_assert_int_eq(ufm_can_bus_send(a, &f), UFM_BUS_E_DOWN); /* refused while down, each time */
    stats_are(a, 2, 2, 2, 0, 0, 0);
    cb.now_ns = 999;
    recv_is(b, 0x100, 1, 900); /* not down yet on b's clock */
    cb.now_ns = 1500;
    ck_assert_int_eq(ufm_can_bus_recv(b, &f, 0), UFM_BUS_E_DOWN); /* once, ahead of queued frames */
    recv_is(b, 0x100, 2, 900);                                    /* queued before: delivered */
    recv_nothing(b);
    recv_nothing(b); /* the down is not reported again */
    cb.now_ns = 1999;
    recv_nothing(b);
    stats_are(b, 0, 0, 0, 2, 0, 1);
    /* up again: frames flow on the same handles */
    ca.now_ns = 2000;
    send_ok(a, 0x100, 4);
    cb.now_ns = 2000;
    recv_is(b, 0x100, 4, 2000);
    recv_nothing(b);
    /* a's refused sends took the down, as a SocketCAN write takes the pending ENETDOWN: its
     * receive does not report it again */
    recv_nothing(a);
    stats_are(a, 3, 2, 2, 0, 0, 0);
    stats_are(b, 0, 0, 0, 3, 0, 1);
    /* a handle opened after the first outage ended never hears of it; the second one it does */
    ufm_vclock_t cc, cd;
    ufm_vclock_init(&cc, 2500);
    ufm_can_bus_t *c = node(w, &cc, "c", NULL, 0);
    recv_nothing(c);
    /* one opened while the interface is down: its first receive says so */
    ufm_vclock_init(&cd, 3200);
    ufm_can_bus_t *d = node(w, &cd, "d", NULL, 0);
    ck_assert_int_eq(ufm_can_bus_recv(d, &f, 0), UFM_BUS_E_DOWN);
    recv_nothing(d);
    stats_are(d, 0, 0, 0, 0, 0, 1);
    /* b skips the whole second outage without a call: it is still reported, once */
    cb.now_ns = 4000;
    ck_assert_int_eq(ufm_can_bus_recv(b, &f, 0), UFM_BUS_E_DOWN);
    recv_nothing(b);
    stats_are(b, 0, 0, 0, 3, 0, 2);
    cc.now_ns = 3000;
    ck_assert_int_eq(ufm_can_bus_recv(c, &f, 0), UFM_BUS_E_DOWN);
    recv_nothing(c);
    stats_are(c, 0, 0, 0, 0, 0, 1);
    /* an outage added later counts for the handles already open */
    ck_assert_int_eq(ufm_can_mem_outage(w, 5000, 6000), 0);
    cb.now_ns = 5000;
    ck_assert_int_eq(ufm_can_bus_recv(b, &f, 0), UFM_BUS_E_DOWN);
    recv_nothing(b);
    stats_are(b, 0, 0, 0, 3, 0, 3);
    ufm_can_bus_close(a);
    ufm_can_bus_close(b);
    ufm_can_bus_close(c);
    ufm_can_bus_close(d);
    ufm_can_mem_destroy(w);
}
END_TEST

START_TEST(test_outage_limits)
{
    ck_assert_int_eq(ufm_can_mem_outage(NULL, 0, 1), -1);
    ufm_can_mem_t *w = wire(1);
    ck_assert_int_eq(ufm_can_mem_outage(w, 100, 100), -1); /* t_up > t_down */
    ck_assert_int_eq(ufm_can_mem_outage(w, 100, 50), -1);
    ck_assert_int_eq(ufm_can_mem_outage(w, 100, 200), 0);
    ck_assert_int_eq(ufm_can_mem_outage(w, 150, 160), -1); /* inside */
    ck_assert_int_eq(ufm_can_mem_outage(w, 50, 101), -1);  /* overlaps the start */
    ck_assert_int_eq(ufm_can_mem_outage(w, 199, 300), -1); /* overlaps the end */
    ck_assert_int_eq(ufm_can_mem_outage(w, 0, 1000), -1);  /* covers it */
    ck_assert_int_eq(ufm_can_mem_outage(w, 200, 300), 0);  /* touching is fine */
    ck_assert_int_eq(ufm_can_mem_outage(w, 0, 100), 0);
    for (int i = 3; i < UFM_CAN_MEM_MAX_OUTAGES; ++i)
        ck_assert_int_eq(ufm_can_mem_outage(w, 1000 * i, 1000 * i + 10), 0);
    ck_assert_int_eq(ufm_can_mem_outage(w, 100000, 100010), -1); /* 17th */
    /* touching outages are two down transitions: both reported, the earlier first */
    ufm_vclock_t ca, cb;
    ufm_vclock_init(&ca, 0);
    ufm_vclock_init(&cb, 0);
    ufm_can_bus_t *a = node(w, &ca, "a", NULL, 0);
    ufm_can_bus_t *b = node(w, &cb, "b", NULL, 0);
    ufm_can_frame_t f = frame(0x1, 1);
    ca.now_ns = 99;
    ck_assert_int_eq(ufm_can_bus_send(a, &f), UFM_BUS_E_DOWN);
    ca.now_ns = 100;
    ck_assert_int_eq(ufm_can_bus_send(a, &f), UFM_BUS_E_DOWN);
    ca.now_ns = 300;
    ck_assert_int_eq(ufm_can_bus_send(a, &f), UFM_BUS_OK);
    cb.now_ns = 250;
    for (int i = 0; i < 3; ++i)
        ck_assert_int_eq(ufm_can_bus_recv(b, &f, 0), UFM_BUS_E_DOWN);
    recv_nothing(b);
    cb.now_ns = 300;
    recv_is(b, 0x1, 1, 300);
    stats_are(a, 1, 2, 2, 0, 0, 0);
    stats_are(b, 0, 0, 0, 1, 0, 3);
    ufm_can_bus_close(a);
    ufm_can_bus_close(b);
    ufm_can_mem_destroy(w);
}
END_TEST

START_TEST(test_late_open_and_close)
{
    ufm_can_mem_t *w = wire(8);
    ufm_vclock_t ca, cb, cc;
    ufm_vclock_init(&ca, 100);
    ufm_vclock_init(&cb, 0);
    ufm_vclock_init(&cc, 0);
    ufm_can_bus_t *a = node(w, &ca, "a", NULL, 0);
    send_ok(a, 0x100, 1); /* nobody else on the wire: sent, heard by none */
    ufm_can_bus_t *b = node(w, &cb, "b", NULL, 0);
    cb.now_ns = 1000;
    recv_nothing(b); /* opened after it was sent, though its stamp is in b's past */
    ca.now_ns = 200;
    send_ok(a, 0x100, 2);
    recv_is(b, 0x100, 2, 200);
    recv_nothing(b);
    /* b closes with a frame queued; its place on the wire starts empty for the next handle */
    send_ok(a, 0x100, 3);
    ufm_can_bus_close(b);
    send_ok(a, 0x100, 4); /* to nobody */
    ufm_can_bus_t *c = node(w, &cc, "c", NULL, 0);
    cc.now_ns = 1000;
    recv_nothing(c);
    stats_are(c, 0, 0, 0, 0, 0, 0);
    send_ok(a, 0x100, 5);
    recv_is(c, 0x100, 5, 200);
    recv_nothing(c);
    stats_are(a, 5, 0, 0, 0, 0, 0);
    ufm_can_bus_close(c);
    ufm_can_bus_close(a);
    ufm_can_mem_destroy(w);
}
END_TEST

START_TEST(test_open_errors)
{
    char err[128] = "";
    ck_assert_ptr_null(ufm_can_mem_create(0, err, sizeof err));
    ck_assert_str_ne(err, "");
    ck_assert_ptr_null(ufm_can_mem_create(SIZE_MAX / 2, NULL, 0));
    /* the largest queue is what the address space holds for 8 handles: one more is refused, that
     * one itself is tried and fails for memory (the message says which) */
    ck_assert_ptr_null(ufm_can_mem_create(SIZE_MAX / 2, err, sizeof err));
    unsigned long long most = 0;
    ck_assert_msg(sscanf(err, "mem: queue of %*u frames: need 1 .. %llu", &most) == 1, "%s", err);
    const size_t per = sizeof(ufm_can_frame_t) * UFM_CAN_MEM_MAX_HANDLES;
    ck_assert_uint_le(most, SIZE_MAX / per);
    ck_assert_uint_ge(most, SIZE_MAX / per - 1000);
    ck_assert_ptr_null(ufm_can_mem_create((size_t)most + 1, err, sizeof err));
    ck_assert_ptr_nonnull(strstr(err, "need 1 .."));
    ck_assert_ptr_null(ufm_can_mem_create((size_t)most, err, sizeof err));
    ck_assert_msg(strstr(err, "mem: out of memory for ") == err, "%s", err);
    ufm_can_mem_destroy(NULL);
    ufm_can_bus_close(NULL);

    ufm_can_mem_t *w = wire(2);
    ufm_vclock_t vc;
    ufm_vclock_init(&vc, 0);
    ufm_can_bus_t *b = (ufm_can_bus_t *)&vc; /* must be set to NULL on failure */
    ck_assert_int_eq(ufm_can_bus_open_mem(NULL, &vc.base, "x", NULL, 0, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_ptr_null(b);
    ck_assert_msg(strstr(err, "mem: the wire is NULL"), "%s", err);
    ck_assert_int_eq(ufm_can_bus_open_mem(w, NULL, "x", NULL, 0, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_msg(strstr(err, "mem: the clock is NULL"), "%s", err);
    ck_assert_int_eq(ufm_can_bus_open_mem(w, &vc.base, "x", NULL, 0, NULL, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_int_eq(ufm_can_bus_open_mem(w, &vc.base, "x", NULL, 1, &b, err, sizeof err), UFM_BUS_E_SPEC);
    uint32_t many[UFM_CAN_MEM_MAX_FILTER + 1] = {0};
    ck_assert_int_eq(ufm_can_bus_open_mem(w, &vc.base, "x", many, UFM_CAN_MEM_MAX_FILTER + 1, &b, NULL, 0),
                     UFM_BUS_E_SPEC);
    ck_assert_ptr_null(b);

    /* a filter of one id passes that id and no other, id 0 included */
    {
        ufm_can_mem_t *w2 = wire(8);
        ufm_vclock_t ca, cb;
        ufm_vclock_init(&ca, 10);
        ufm_vclock_init(&cb, 10);
        const uint32_t ids[2] = {0x100, 0x000}; /* only the first is the filter */
        ufm_can_bus_t *tx = node(w2, &ca, "tx", NULL, 0), *rx = node(w2, &cb, "rx", ids, 1);
        send_ok(tx, 0x000, 1);
        send_ok(tx, 0x101, 2);
        send_ok(tx, 0x100, 3);
        recv_is(rx, 0x100, 3, 10);
        recv_nothing(rx);
        ufm_can_bus_close(tx);
        ufm_can_bus_close(rx);
        ufm_can_mem_destroy(w2);
    }
    /* 8 handles at once, not 9; a closed one makes room */
    ufm_can_bus_t *h[UFM_CAN_MEM_MAX_HANDLES];
    for (int i = 0; i < UFM_CAN_MEM_MAX_HANDLES; ++i)
        h[i] = node(w, &vc, "h", many, UFM_CAN_MEM_MAX_FILTER);
    err[0] = '\0';
    ck_assert_int_eq(ufm_can_bus_open_mem(w, &vc.base, "x", NULL, 0, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_ptr_null(b);
    ck_assert_str_ne(err, "");
    ufm_can_bus_close(h[3]);
    h[3] = node(w, &vc, "a-name-longer-than-thirty-one-characters", NULL, 0);
    ck_assert_str_eq(ufm_can_bus_name(h[3]), "a-name-longer-than-thirty-one-c");
    /* h[3] hears everyone, the others only id 0 */
    send_ok(h[0], 0x0, 1);
    send_ok(h[0], 0x1, 2);
    recv_is(h[3], 0x0, 1, 0);
    recv_is(h[3], 0x1, 2, 0);
    for (int i = 1; i < UFM_CAN_MEM_MAX_HANDLES; ++i)
        if (i != 3) {
            recv_is(h[i], 0x0, 1, 0);
            recv_nothing(h[i]);
        }
    for (int i = 0; i < UFM_CAN_MEM_MAX_HANDLES; ++i)
        ufm_can_bus_close(h[i]);
    ufm_can_mem_destroy(w);
}
END_TEST

/* Two node loops stepped by a harness on their own clocks, as the virtual-time tests run them:
 * the earliest node next, each cycle as a whole (receive what is due, work, send two frames, one
 * at the start and one at the end of its work). Returns a digest of everything received. */
typedef struct {
    ufm_vclock_t vc;
    ufm_can_bus_t *bus;
    int64_t next, period, work;
    uint8_t tx_seq, rx_seq;
    uint64_t n_rx;
} loop_t;

static uint64_t run_loops(void)
{
    ufm_can_mem_t *w = wire(64);
    ck_assert_int_eq(ufm_can_mem_outage(w, 40000000, 45000000), 0);
    loop_t n[2] = {{.period = 1000000, .work = 300000}, {.period = 1300000, .work = 900000}};
    const uint32_t id[2] = {0x100, 0x200};
    for (int i = 0; i < 2; ++i) {
        ufm_vclock_init(&n[i].vc, 0);
        const uint32_t hear = id[1 - i];
        n[i].bus = node(w, &n[i].vc, i ? "plant" : "ctl", &hear, 1);
    }
    uint64_t digest = 1469598103934665603u, downs = 0;
    for (;;) {
        const int k = n[1].next < n[0].next ? 1 : 0;
        loop_t *l = &n[k];
        if (l->next >= 100000000)
            break;
        ufm_clock_sleep_until(&l->vc.base, l->next);
        ufm_can_frame_t f;
        ufm_bus_status_t st;
        while ((st = ufm_can_bus_recv(l->bus, &f, 500000)) != UFM_BUS_TIMEOUT) {
            if (st == UFM_BUS_E_DOWN) {
                ++downs;
                continue;
            }
            ck_assert_int_eq(st, UFM_BUS_OK);
            ck_assert_uint_eq(f.id, id[1 - k]);
            ck_assert_uint_eq(f.data[0], l->rx_seq); /* every frame, in order */
            ck_assert_int_le(f.t_ns, ufm_clock_now(&l->vc.base));
            l->rx_seq++;
            l->n_rx++;
            digest = (digest ^ (uint64_t)f.t_ns ^ ((uint64_t)k << 62)) * 1099511628211u;
        }
        for (int s = 0; s < 2; ++s) {
            ufm_can_frame_t out = frame(id[k], l->tx_seq);
            if (ufm_can_bus_send(l->bus, &out) == UFM_BUS_OK)
                l->tx_seq++; /* a refused frame is sent again next time, with the same number */
            if (s == 0)
                ufm_clock_busy(&l->vc.base, l->work);
        }
        l->next += l->period;
    }
    ck_assert_uint_eq(downs, 2); /* one per node */
    /* what is still in flight is delivered later: nothing was lost */
    for (int i = 0; i < 2; ++i) {
        ufm_can_frame_t f;
        n[i].vc.now_ns = 200000000;
        while (ufm_can_bus_recv(n[i].bus, &f, 0) == UFM_BUS_OK) {
            ck_assert_uint_eq(f.data[0], n[i].rx_seq);
            n[i].rx_seq++;
            n[i].n_rx++;
        }
    }
    for (int i = 0; i < 2; ++i) {
        ufm_can_bus_stats_t s = ufm_can_bus_stats(n[i].bus);
        ck_assert_uint_eq(s.rx_dropped, 0);
        ck_assert_uint_eq(s.rx_down, 1);
        ck_assert_uint_eq(s.rx, n[i].n_rx);
        ck_assert_uint_eq(s.rx, ufm_can_bus_stats(n[1 - i].bus).tx);
    }
    /* ctl: 100 cycles x 2 frames, 10 refused in [40, 45) ms (cycles 40..44, both frames);
     * plant: 77 cycles x 2, 7 refused (starts at 40.3, 41.6, 42.9, 44.2; ends at 41.2, 42.5, 43.8) */
    ck_assert_uint_eq(ufm_can_bus_stats(n[0].bus).tx, 190);
    ck_assert_uint_eq(ufm_can_bus_stats(n[0].bus).tx_down, 10);
    ck_assert_uint_eq(ufm_can_bus_stats(n[1].bus).tx, 147);
    ck_assert_uint_eq(ufm_can_bus_stats(n[1].bus).tx_down, 7);
    printf("loops: ctl tx %llu rx %llu, plant tx %llu rx %llu, digest %016llx\n",
           (unsigned long long)ufm_can_bus_stats(n[0].bus).tx, (unsigned long long)n[0].n_rx,
           (unsigned long long)ufm_can_bus_stats(n[1].bus).tx, (unsigned long long)n[1].n_rx,
           (unsigned long long)digest);
    ufm_can_bus_close(n[0].bus);
    ufm_can_bus_close(n[1].bus);
    ufm_can_mem_destroy(w);
    return digest;
}

/* The fault transport around a mem handle, on the receiver's virtual clock: a delay is exact in
 * virtual time, a receive never waits, and the same seed draws the same faults. */
START_TEST(test_fault_over_mem)
{
    ufm_can_mem_t *w = wire(64);
    ufm_vclock_t ca, cb;
    ufm_vclock_init(&ca, 1000000);
    ufm_vclock_init(&cb, 1000000);
    ufm_can_bus_t *a = node(w, &ca, "a", NULL, 0);
    ufm_can_bus_t *b = node(w, &cb, "b", NULL, 0);
    char err[128] = "";
    ck_assert_int_eq(ufm_can_bus_wrap_fault("bogus=1", &cb.base, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_ptr_nonnull(strstr(err, "bogus"));
    ck_assert_int_eq(ufm_can_bus_wrap_fault("delay_ms=2", &cb.base, &b, err, sizeof err), UFM_BUS_OK);
    ck_assert_int_eq(ufm_can_bus_fd(b), -1);
    send_ok(a, 0x100, 1); /* at 1 ms */
    ca.now_ns = 1500000;
    send_ok(a, 0x100, 2);
    ufm_can_frame_t f;
    cb.now_ns = 2999999;
    ck_assert_int_eq(ufm_can_bus_recv(b, &f, 1000000000), UFM_BUS_TIMEOUT); /* due at 3 ms: no wait */
    ck_assert_int_eq(cb.now_ns, 2999999);
    cb.now_ns = 3000000;
    recv_is(b, 0x100, 1, 3000000); /* its stamp moves by the delay */
    recv_nothing(b);
    cb.now_ns = 3500000;
    recv_is(b, 0x100, 2, 3500000);
    ufm_can_fault_stats_t fs;
    ck_assert_int_eq(ufm_can_fault_stats(b, &fs), 0);
    ck_assert_uint_eq(fs.in, 2);
    ck_assert_uint_eq(fs.out, 2);
    ck_assert_uint_eq(fs.delayed, 2);
    ufm_can_bus_close(b);
    /* the same seed, the same frames: the same losses */
    uint64_t lost[2];
    for (int k = 0; k < 2; ++k) {
        b = node(w, &cb, "b", NULL, 0);
        ck_assert_int_eq(ufm_can_bus_wrap_fault("loss=0.3,seed=5", &cb.base, &b, err, sizeof err), UFM_BUS_OK);
        for (int i = 0; i < 40; ++i)
            send_ok(a, 0x100, (uint8_t)i);
        cb.now_ns = ca.now_ns;
        int got = 0;
        while (ufm_can_bus_recv(b, &f, 0) == UFM_BUS_OK)
            ++got;
        ck_assert_int_eq(ufm_can_fault_stats(b, &fs), 0);
        ck_assert_uint_eq(fs.in, 40);
        ck_assert_uint_eq(fs.lost + (uint64_t)got, 40);
        lost[k] = fs.lost;
        ufm_can_bus_close(b);
    }
    ck_assert_uint_gt(lost[0], 0);
    ck_assert_uint_eq(lost[0], lost[1]);
    ufm_can_bus_close(a);
    ufm_can_mem_destroy(w);
}
END_TEST

START_TEST(test_stepped_loops_deterministic)
{
    ck_assert_uint_eq(run_loops(), run_loops());
}
END_TEST

int main(void)
{
    Suite *s = suite_create("can_mem");
    TCase *tc = tcase_create("wire");
    tcase_add_test(tc, test_exchange);
    tcase_add_test(tc, test_drain_is_bounded);
    tcase_add_test(tc, test_no_echo);
    tcase_add_test(tc, test_filter);
    tcase_add_test(tc, test_future_stamp_waits);
    tcase_add_test(tc, test_out_of_order_appends);
    tcase_add_test(tc, test_overflow);
    tcase_add_test(tc, test_outage);
    tcase_add_test(tc, test_outage_limits);
    tcase_add_test(tc, test_late_open_and_close);
    tcase_add_test(tc, test_open_errors);
    tcase_add_test(tc, test_stepped_loops_deterministic);
    tcase_add_test(tc, test_fault_over_mem);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_ENV, CK_FORK_GETENV);
}
