/* Telemetry published through the ring arrives on LCM complete: every record of a 1 kHz-like
 * burst, per-channel sequence numbers without gaps, strings of events intact. */
#define _GNU_SOURCE
#include <check.h>
#include <lcm/lcm.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ufm/rt.h"
#include "ufm/telemetry.h"
#include "ufm_check.h"

#define URL "udpm://239.255.76.91:7691?ttl=0"

typedef struct {
    int64_t next_ctrl, next_timing, n_events, bad;
    char last_text[200];
} seen_t;

static void on_ctrl(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
    (void)ch;
    seen_t *s = user;
    ufm_ctrl_state_t m;
    if (ufm_ctrl_state_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0 || m.header.seq != s->next_ctrl ||
        m.tau_cmd[1] != (double)m.header.seq * 0.25)
        s->bad++;
    s->next_ctrl = m.header.seq + 1;
    ufm_ctrl_state_t_decode_cleanup(&m);
}

static void on_timing(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
    (void)ch;
    seen_t *s = user;
    ufm_loop_timing_t m;
    if (ufm_loop_timing_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0 || m.header.seq != s->next_timing)
        s->bad++;
    s->next_timing = m.header.seq + 1;
}

static void on_event(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
    (void)ch;
    seen_t *s = user;
    ufm_event_t m;
    if (ufm_event_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0 || strcmp(m.node, "controller") != 0)
        s->bad++;
    else
        snprintf(s->last_text, sizeof s->last_text, "%s", m.text);
    s->n_events++;
    ufm_event_t_decode_cleanup(&m);
}

static _Atomic int rx_run;

static void *receiver(void *arg)
{
    while (atomic_load(&rx_run))
        lcm_handle_timeout(arg, 10);
    return NULL;
}

START_TEST(test_burst_arrives_without_gaps)
{
    seen_t s = {0};
    lcm_t *rx = lcm_create(URL);
    ck_assert_ptr_nonnull(rx);
    lcm_subscribe(rx, UFM_CH_CTRL_STATE, on_ctrl, &s);
    lcm_subscribe(rx, UFM_CH_TIMING_CTRL, on_timing, &s);
    lcm_subscribe(rx, UFM_CH_EVENTS, on_event, &s);
    char err[256];
    ufm_tel_t *t = ufm_tel_start("controller", URL, 8192, err, sizeof err);
    ck_assert_msg(t != NULL, "%s", err);
    atomic_store(&rx_run, 1);
    pthread_t th;
    pthread_create(&th, NULL, receiver, rx);
    enum { N = 2000 };
    for (int i = 0; i < N; ++i) {
        ufm_ctrl_state_t c = {0};
        c.header.t_mono_ns = ufm_mono_ns();
        c.tau_cmd[1] = i * 0.25;
        ck_assert_int_eq(ufm_tel_ctrl_state(t, &c), 1);
        ufm_loop_timing_t l = {0};
        l.cycle = i;
        ck_assert_int_eq(ufm_tel_timing(t, &l), 1);
        if (i % 1000 == 0)
            ufm_tel_event(t, ufm_mono_ns(), i * 1e-3, UFM_EVENT_T_SEV_INFO, UFM_EVENT_T_EV_STARTED, i, 0.0,
                          "a string that must arrive intact");
        /* At about 4 kHz, as a loop would publish, not as fast as memcpy allows. */
        struct timespec ts = {0, 250000};
        nanosleep(&ts, NULL);
    }
    ufm_tel_stop(t); /* publishes what is still queued */
    int64_t t_end = ufm_mono_ns() + 2000000000LL;
    while ((s.next_ctrl < N || s.next_timing < N || s.n_events < 2) && ufm_mono_ns() < t_end) {
        struct timespec ts = {0, 10000000};
        nanosleep(&ts, NULL);
    }
    atomic_store(&rx_run, 0);
    pthread_join(th, NULL);
    lcm_destroy(rx);
    ck_assert_int_eq(s.bad, 0);
    ck_assert_int_eq(s.next_ctrl, N);
    ck_assert_int_eq(s.next_timing, N);
    ck_assert_int_eq(s.n_events, 2);
    ck_assert_str_eq(s.last_text, "a string that must arrive intact");
}
END_TEST

START_TEST(test_bad_url_is_refused)
{
    char err[256];
    ck_assert_ptr_null(ufm_tel_start("controller", "nosuchprovider://x", 64, err, sizeof err));
    ck_assert_ptr_nonnull(strstr(err, "lcm_create"));
    ck_assert_ptr_null(ufm_tel_start("controller", URL, 100, err, sizeof err)); /* not 2^k */
}
END_TEST

int main(void)
{
    Suite *su = suite_create("telemetry");
    TCase *tc = tcase_create("telemetry");
    tcase_set_timeout(tc, 30);
    tcase_add_test(tc, test_burst_arrives_without_gaps);
    tcase_add_test(tc, test_bad_url_is_refused);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
