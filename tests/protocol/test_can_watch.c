/* Fault reports (ufm/can_watch.h): every faulty frame lands in some report's count, a kind is
 * reported at most once per interval however fast it grows, a report is due as soon as the
 * interval has passed, and a count that shrinks (a lost frame found late) is not reported as
 * negative growth. */
#include <check.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "ufm/can_watch.h"
#include "ufm_check.h"

static void joints(ufm_can_mailbox_t *mb, uint8_t counter)
{
    ufm_msg_joints_t m = {{0.1, 0.2}, 0};
    ufm_can_frame_t f;
    ufm_can_encode_joints(&m, counter, &f);
    ufm_can_mailbox_put(mb, &f);
}

START_TEST(test_quiet_stream_reports_nothing)
{
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS), 0);
    ufm_can_watch_t w;
    ufm_can_watch_init(&w, 100);
    ufm_can_report_t r[UFM_WATCH_COUNT];
    ufm_can_bus_stats_t bs = {.tx = 50, .rx = 50};
    for (int i = 0; i < 50; ++i) {
        joints(&mb, (uint8_t)i);
        ck_assert_int_eq(ufm_can_watch_poll(&w, &mb, &bs, i * 10, r), 0);
    }
}
END_TEST

START_TEST(test_batched_not_lost)
{
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS), 0);
    ufm_can_watch_t w;
    ufm_can_watch_init(&w, 100);
    ufm_can_report_t r[UFM_WATCH_COUNT];
    ufm_can_bus_stats_t bs = {0};
    uint64_t unknown_reported = 0, tx_reported = 0;
    int reports = 0;
    ufm_can_frame_t bad = {.id = 0x555, .dlc = 8};
    for (int64_t t = 0; t < 1000; ++t) {
        /* 3 unknown frames and a failed send every tick, for 1000 ticks */
        for (int k = 0; k < 3; ++k)
            ufm_can_mailbox_put(&mb, &bad);
        bs.tx_failed++;
        int n = ufm_can_watch_poll(&w, &mb, &bs, t, r);
        for (int i = 0; i < n; ++i) {
            ++reports;
            ck_assert_uint_eq(r[i].total, r[i].kind == UFM_WATCH_UNKNOWN_ID ? mb.unknown_id : bs.tx_failed);
            if (r[i].kind == UFM_WATCH_UNKNOWN_ID)
                unknown_reported += r[i].since;
            else if (r[i].kind == UFM_WATCH_TX_FAILED)
                tx_reported += r[i].since;
            else
                ck_abort_msg("unexpected kind %d", (int)r[i].kind);
        }
    }
    /* the first report at once, then one per 100 ticks: 10 per kind */
    ck_assert_int_eq(reports, 20);
    /* what the last interval added is reported when it is due: with interval 0 now */
    w.min_interval_ns = 0;
    int n = ufm_can_watch_poll(&w, &mb, &bs, 1000, r);
    for (int i = 0; i < n; ++i)
        *(r[i].kind == UFM_WATCH_UNKNOWN_ID ? &unknown_reported : &tx_reported) += r[i].since;
    ck_assert_uint_eq(unknown_reported, 3000);
    ck_assert_uint_eq(tx_reported, 1000);
}
END_TEST

START_TEST(test_lost_found_late)
{
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS), 0);
    ufm_can_watch_t w;
    ufm_can_watch_init(&w, 0);
    ufm_can_report_t r[UFM_WATCH_COUNT];
    joints(&mb, 0);
    joints(&mb, 2); /* 1 lost */
    ck_assert_int_eq(ufm_can_watch_poll(&w, &mb, NULL, 1, r), 1);
    ck_assert_int_eq(r[0].kind, UFM_WATCH_LOST);
    ck_assert_uint_eq(r[0].since, 1);
    joints(&mb, 1); /* ... it was only late: lost back to 0, late 1 */
    ck_assert_int_eq(ufm_can_watch_poll(&w, &mb, NULL, 2, r), 1);
    ck_assert_int_eq(r[0].kind, UFM_WATCH_LATE);
    joints(&mb, 4); /* 3 lost: the lost count is back at 1, which was reported already */
    ck_assert_int_eq(ufm_can_watch_poll(&w, &mb, NULL, 3, r), 0);
    joints(&mb, 6); /* 5 lost: 2, one more than reported */
    ck_assert_int_eq(ufm_can_watch_poll(&w, &mb, NULL, 4, r), 1);
    ck_assert_uint_eq(r[0].since, 1);
    ck_assert_uint_eq(r[0].total, 2);
    ck_assert_str_eq(ufm_can_watch_what(UFM_WATCH_LOST), "frames lost (rolling-counter gaps)");
    ck_assert_str_eq(ufm_can_watch_what(UFM_WATCH_COUNT), "?");
}
END_TEST

/* Each transport counter lands in its own kind (a send refused while down counts as down, not
 * as failed), and every kind has its own description. */
START_TEST(test_bus_counters_by_kind)
{
    static const struct { size_t offset, also; uint64_t by; ufm_can_watch_kind_t kind; } cases[] = {
        {offsetof(ufm_can_bus_stats_t, rx_malformed), 0, 3, UFM_WATCH_MALFORMED},
        {offsetof(ufm_can_bus_stats_t, rx_error_frames), 0, 4, UFM_WATCH_ERROR_FRAMES},
        {offsetof(ufm_can_bus_stats_t, rx_dropped), 0, 5, UFM_WATCH_RX_DROPPED},
        {offsetof(ufm_can_bus_stats_t, tx_failed), 0, 6, UFM_WATCH_TX_FAILED},
        {offsetof(ufm_can_bus_stats_t, rx_down), 0, 7, UFM_WATCH_DOWN},
        /* sends refused while down: down reports, no failures */
        {offsetof(ufm_can_bus_stats_t, tx_failed), offsetof(ufm_can_bus_stats_t, tx_down), 2, UFM_WATCH_DOWN},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; ++i) {
        ufm_can_mailbox_t mb;
        ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS), 0);
        ufm_can_watch_t w;
        ufm_can_watch_init(&w, 1000);
        ufm_can_bus_stats_t bus;
        memset(&bus, 0, sizeof bus);
        *(uint64_t *)((char *)&bus + cases[i].offset) = cases[i].by;
        if (cases[i].also)
            *(uint64_t *)((char *)&bus + cases[i].also) = cases[i].by;
        ufm_can_report_t out[UFM_WATCH_COUNT];
        ck_assert_int_eq(ufm_can_watch_poll(&w, &mb, &bus, 0, out), 1);
        ck_assert_int_eq(out[0].kind, cases[i].kind);
        ck_assert_uint_eq(out[0].total, cases[i].by);
        ck_assert_uint_eq(out[0].since, cases[i].by);
    }
    for (int a = 0; a < UFM_WATCH_COUNT; ++a) {
        const char *wa = ufm_can_watch_what((ufm_can_watch_kind_t)a);
        ck_assert_msg(strcmp(wa, "?") != 0 && strlen(wa) > 8, "kind %d has no description: '%s'", a, wa);
        for (int b = 0; b < a; ++b)
            ck_assert_str_ne(wa, ufm_can_watch_what((ufm_can_watch_kind_t)b));
    }
    ck_assert_str_eq(ufm_can_watch_what(UFM_WATCH_COUNT), "?");
}
END_TEST

int main(void)
{
    Suite *s = suite_create("can_watch");
    TCase *tc = tcase_create("watch");
    tcase_add_test(tc, test_quiet_stream_reports_nothing);
    tcase_add_test(tc, test_batched_not_lost);
    tcase_add_test(tc, test_lost_found_late);
    tcase_add_test(tc, test_bus_counters_by_kind);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_ENV, CK_FORK_GETENV);
}
