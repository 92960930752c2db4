/* The supervisor (ufm/ctl/supervisor.h) cycle by cycle: when it runs, when it enters the safe
 * state and why, when it leaves it, and the events it says - on the [controller] values of
 * config/ufm.ini (dt 1 ms, sensor_timeout 20 ms, recover_frames 10, innovation 0.1 rad for 100
 * cycles, 10 misses). */
#include <check.h>
#include <stdint.h>
#include <string.h>

#include "ufm/ctl/supervisor.h"
#include "ufm_check.h"

static const ufm_sup_params_t PRM = {1e-3, 0.020, 10, 0.1, 100, 10, 0};

/* A cycle whose joint frame came @p age_ms ago (fresh when 0), the plant's clock known. */
static ufm_sup_frames_t frames(double age_ms, int commands_arrive)
{
    return (ufm_sup_frames_t){.fresh_set = age_ms == 0.0, .joints_age_ns = (int64_t)(age_ms * 1e6),
                              .have_strain = 1, .have_clock = 1, .commands_arrive = commands_arrive};
}

static ufm_sup_t running(void)
{
    ufm_sup_t s;
    ufm_sup_init(&s, &PRM);
    ufm_sup_frames_t f = frames(0.0, 0);
    ufm_sup_frames(&s, &f);
    ck_assert_int_eq(s.mode, UFM_SUP_RUN);
    ck_assert_int_eq(s.n_events, 1);
    ck_assert_int_eq(s.ev[0].code, UFM_SUP_EV_STARTED);
    ck_assert(s.ev[0].value == 0.0); /* no figure goes with it */
    s.n_events = 0;
    ufm_sup_plant_status(&s, 0); /* brakes off */
    ck_assert_int_eq(ufm_sup_held(&s), 0);
    return s;
}

static void assert_entered(const ufm_sup_t *s, ufm_sup_event_code_t why, const char *text)
{
    ck_assert_int_eq(s->mode, UFM_SUP_SAFE);
    ck_assert_int_eq(s->n_events, 2);
    ck_assert_int_eq(s->ev[0].code, why);
    ck_assert_int_eq(s->ev[0].severity, UFM_SUP_ERROR);
    ck_assert_str_eq(s->ev[0].text, text);
    ck_assert_int_eq(s->ev[1].code, UFM_SUP_EV_SAFE_ENTERED);
    ck_assert_int_eq(s->ev[1].severity, UFM_SUP_WARN);
    ck_assert(s->ev[0].value == 0.0 && s->ev[1].value == 0.0); /* no figure goes with them */
    ck_assert_int_eq(ufm_sup_held(s), 1); /* the plant brakes now */
}

START_TEST(test_starts_with_joints_gauges_and_clock)
{
    ufm_sup_t s;
    ufm_sup_init(&s, &PRM);
    ufm_sup_frames_t f = frames(0.0, 0);
    f.have_clock = 0;
    ufm_sup_frames(&s, &f);
    f.have_clock = 1;
    f.have_strain = 0;
    ufm_sup_frames(&s, &f);
    f = frames(25.0, 0); /* only an old joint frame */
    ufm_sup_frames(&s, &f);
    ck_assert_int_eq(s.mode, UFM_SUP_INIT);
    ck_assert_int_eq(s.n_events, 0);
    ck_assert_int_eq(ufm_sup_held(&s), 1);
    f = frames(0.0, 0);
    ufm_sup_frames(&s, &f);
    ck_assert_int_eq(s.mode, UFM_SUP_RUN);
    ck_assert_str_eq(s.ev[0].text, "first sensor frames: running");
}
END_TEST

START_TEST(test_sensor_timeout)
{
    ufm_sup_t s = running();
    ufm_sup_frames_t f = frames(20.0, 1); /* at the timeout: not beyond it */
    ufm_sup_frames(&s, &f);
    ck_assert_int_eq(s.mode, UFM_SUP_RUN);
    f = frames(20.5, 1);
    ufm_sup_frames(&s, &f);
    assert_entered(&s, UFM_SUP_EV_SENSOR_TIMEOUT, "no joint frame for 20.5 ms: sensor timeout");
    s.n_events = 0;
    ufm_sup_frames(&s, &f); /* already safe: nothing more */
    ck_assert_int_eq(s.n_events, 0);
}
END_TEST

START_TEST(test_lockstep_stale_is_a_missing_set)
{
    ufm_sup_params_t prm = PRM;
    prm.lockstep = 1;
    ufm_sup_t s;
    ufm_sup_init(&s, &prm);
    ufm_sup_frames_t f = frames(0.0, 0);
    f.joints_age_ns = INT64_MAX / 2; /* wall time does not count in lockstep */
    ufm_sup_frames(&s, &f);
    ck_assert_int_eq(s.mode, UFM_SUP_RUN);
    s.n_events = 0;
    f.fresh_set = 0;
    ufm_sup_frames(&s, &f);
    ck_assert_int_eq(s.mode, UFM_SUP_SAFE);
    ck_assert_int_eq(s.ev[0].code, UFM_SUP_EV_SENSOR_TIMEOUT);
}
END_TEST

START_TEST(test_stall_beyond_the_timeout)
{
    ufm_sup_t s = running();
    ufm_sup_frames_t f = frames(0.0, 1);
    f.skipped = 19; /* 20 periods away: at the timeout */
    ufm_sup_frames(&s, &f);
    ck_assert_int_eq(s.mode, UFM_SUP_RUN);
    f.skipped = 20; /* the joint frame is fresh, but the loop was away 21 ms */
    ufm_sup_frames(&s, &f);
    assert_entered(&s, UFM_SUP_EV_DEADLINE_MISS,
                   "control loop stalled: 20 releases skipped (21.0 ms), beyond sensor_timeout");
}
END_TEST

/* recover_frames good sets in a row, once the echo says our commands arrive; the law restarts
 * in the cycle that leaves, and only then. */
START_TEST(test_recovery)
{
    ufm_sup_t s = running();
    ufm_sup_frames_t f = frames(30.0, 1);
    ufm_sup_frames(&s, &f);
    s.n_events = 0;
    f = frames(0.0, 1);
    for (int k = 0; k < 9; ++k) {
        ufm_sup_frames(&s, &f);
        ck_assert_int_eq(s.mode, UFM_SUP_SAFE);
    }
    ufm_sup_frames_t late = frames(1.0, 1); /* a set missing: start again */
    ufm_sup_frames(&s, &late);
    for (int k = 0; k < 9; ++k)
        ufm_sup_frames(&s, &f);
    ck_assert_int_eq(s.mode, UFM_SUP_SAFE);
    ufm_sup_frames_t no_echo = frames(0.0, 0); /* the 10th good set, but our commands are lost */
    ufm_sup_frames(&s, &no_echo);
    ck_assert_int_eq(s.mode, UFM_SUP_SAFE);
    ck_assert_int_eq(s.restart, 0);
    ck_assert_int_eq(s.n_events, 0);
    ufm_sup_frames(&s, &f);
    ck_assert_int_eq(s.mode, UFM_SUP_RUN);
    ck_assert_int_eq(s.restart, 1);
    ck_assert_int_eq(s.n_events, 1);
    ck_assert_int_eq(s.ev[0].code, UFM_SUP_EV_SAFE_LEFT);
    ck_assert_str_eq(s.ev[0].text, "sensors back: running again");
    ck_assert(s.ev[0].value == 0.0);
    ufm_sup_frames(&s, &f);
    ck_assert_int_eq(s.restart, 0);
    ck_assert_int_eq(ufm_sup_held(&s), 1); /* until the plant says brakes off again */
    /* the next safe state counts its good sets afresh */
    ufm_sup_frames_t gone = frames(30.0, 1);
    ufm_sup_frames(&s, &gone);
    ck_assert_int_eq(s.mode, UFM_SUP_SAFE);
    for (int k = 0; k < 9; ++k) {
        ufm_sup_frames(&s, &f);
        ck_assert_int_eq(s.mode, UFM_SUP_SAFE);
    }
    ufm_sup_frames(&s, &f);
    ck_assert_int_eq(s.mode, UFM_SUP_RUN);
}
END_TEST

START_TEST(test_plant_braked_by_itself)
{
    ufm_sup_t s;
    ufm_sup_init(&s, &PRM);
    ufm_sup_plant_status(&s, 0); /* not running: not taken */
    ck_assert_int_eq(ufm_sup_held(&s), 1);
    ufm_sup_frames_t f = frames(0.0, 0);
    ufm_sup_frames(&s, &f);
    s.n_events = 0;
    ufm_sup_plant_status(&s, 1); /* braked before it ever let go: the start, not a fault */
    ck_assert_int_eq(s.mode, UFM_SUP_RUN);
    ufm_sup_plant_status(&s, 0);
    ck_assert_int_eq(s.n_events, 0);
    ufm_sup_plant_status(&s, 1);
    assert_entered(&s, UFM_SUP_EV_PLANT_BRAKED, "the plant put its brakes on by itself (command watchdog)");
}
END_TEST

START_TEST(test_innovation_watch)
{
    ufm_sup_t s = running();
    for (int k = 0; k < 99; ++k)
        ck_assert_int_eq(ufm_sup_innovation(&s, 0.15), 0);
    ck_assert_int_eq(ufm_sup_innovation(&s, 0.1), 0); /* at the bound: not beyond it, counts again */
    for (int k = 0; k < 99; ++k)
        ck_assert_int_eq(ufm_sup_innovation(&s, 0.2), 0);
    ck_assert_int_eq(s.mode, UFM_SUP_RUN);
    ck_assert_int_eq(ufm_sup_innovation(&s, 0.2), 1);
    assert_entered(&s, UFM_SUP_EV_ESTIMATE,
                   "observer 0.200 rad from the encoders for 100 cycles (bound 0.100): estimate diverged");
    ck_assert_int_eq(s.innovation_run, 0);
    /* an innovation of any size: its message fills the event's text as far as it goes */
    s = running();
    for (int k = 0; k < 100; ++k)
        ufm_sup_innovation(&s, 1e200);
    ck_assert_int_eq(s.mode, UFM_SUP_SAFE);
    ck_assert_int_eq((int)strlen(s.ev[0].text), (int)sizeof s.ev[0].text - 1);
    ck_assert(strncmp(s.ev[0].text, "observer 99999999999999", 23) == 0);
    /* within the bound, however long: nothing counts */
    s = running();
    for (int k = 0; k < 300; ++k) {
        ck_assert_int_eq(ufm_sup_innovation(&s, k % 2 ? 0.05 : 0.0), 0);
        ck_assert_int_eq(s.innovation_run, 0);
    }
    ck_assert_int_eq(s.mode, UFM_SUP_RUN);
}
END_TEST

START_TEST(test_deadline_misses)
{
    ufm_sup_t s = running();
    for (int k = 0; k < 9; ++k) {
        ufm_sup_deadline(&s, 1, 100 + k, 250000);
        ck_assert_int_eq(s.n_events, 1); /* the caller takes them after each call */
        if (k < 8)
            s.n_events = 0;
    }
    ck_assert_int_eq(s.ev[0].code, UFM_SUP_EV_DEADLINE_MISS);
    ck_assert_int_eq(s.ev[0].severity, UFM_SUP_WARN);
    ck_assert_double_eq(s.ev[0].value, 250000.0);
    ck_assert_str_eq(s.ev[0].text, "deadline miss at cycle 108 (late wake-up, exec 0.250 ms)");
    s.n_events = 0;
    ufm_sup_deadline(&s, 0, 109, 1000); /* on time: the count starts again */
    for (int k = 0; k < 9; ++k) {
        ufm_sup_deadline(&s, 2, 110 + k, 1500000);
        s.n_events = 0;
    }
    ck_assert_int_eq(s.mode, UFM_SUP_RUN);
    s.n_events = 0;
    ufm_sup_deadline(&s, 2, 119, 1500000);
    ck_assert_int_eq(s.n_events, 3);
    ck_assert_str_eq(s.ev[0].text, "deadline miss at cycle 119 (execution, exec 1.500 ms)");
    ck_assert_int_eq(s.mode, UFM_SUP_SAFE);
    ck_assert_int_eq(s.ev[1].code, UFM_SUP_EV_DEADLINE_MISS);
    ck_assert_str_eq(s.ev[1].text, "repeated deadline misses");
    ck_assert_int_eq(s.ev[2].code, UFM_SUP_EV_SAFE_ENTERED);
}
END_TEST

/* A caller that does not take the events loses the newest, never memory past the queue. */
START_TEST(test_event_queue_bounded)
{
    ufm_sup_t s = running();
    for (int k = 0; k < 2 * UFM_SUP_MAX_EVENTS; ++k)
        ufm_sup_deadline(&s, 1, k, 0);
    ck_assert_int_eq(s.n_events, UFM_SUP_MAX_EVENTS);
    ck_assert_str_eq(s.ev[UFM_SUP_MAX_EVENTS - 1].text, "deadline miss at cycle 3 (late wake-up, exec 0.000 ms)");
}
END_TEST

START_TEST(test_law_error)
{
    ufm_sup_t s = running();
    ufm_sup_law_error(&s, "non-finite value");
    assert_entered(&s, UFM_SUP_EV_LAW_ERROR, "control law: non-finite value");
    /* already safe: a second error says nothing more and the mode stays */
    s.n_events = 0;
    ufm_sup_law_error(&s, "again");
    ck_assert_int_eq(s.n_events, 0);
    ck_assert_int_eq(s.mode, UFM_SUP_SAFE);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("supervisor");
    TCase *tc = tcase_create("supervisor");
    tcase_add_test(tc, test_starts_with_joints_gauges_and_clock);
    tcase_add_test(tc, test_sensor_timeout);
    tcase_add_test(tc, test_lockstep_stale_is_a_missing_set);
    tcase_add_test(tc, test_stall_beyond_the_timeout);
    tcase_add_test(tc, test_recovery);
    tcase_add_test(tc, test_plant_braked_by_itself);
    tcase_add_test(tc, test_innovation_watch);
    tcase_add_test(tc, test_deadline_misses);
    tcase_add_test(tc, test_event_queue_bounded);
    tcase_add_test(tc, test_law_error);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
