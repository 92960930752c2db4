/* Telemetry published through the ring arrives on LCM complete: every record of a 1 kHz-like
 * burst, per-channel sequence numbers without gaps, strings of events intact. The publisher
 * writes to LCM's file provider and the test reads the log back: what the ring, the publisher
 * thread and the encoding do is exact; a UDP socket's drops on a loaded host are the kernel's
 * (tools/soak measures them). */
#define _GNU_SOURCE
#include <check.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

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

/* The log's messages to the handlers, as lcm_handle would hand them over. */
static void read_back(const char *path, seen_t *s)
{
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    ck_assert_ptr_nonnull(log);
    for (lcm_eventlog_event_t *ev; (ev = lcm_eventlog_read_next_event(log)) != NULL; lcm_eventlog_free_event(ev)) {
        lcm_recv_buf_t rb = {.data = ev->data, .data_size = (uint32_t)ev->datalen, .recv_utime = ev->timestamp};
        if (strcmp(ev->channel, UFM_CH_CTRL_STATE) == 0)
            on_ctrl(&rb, ev->channel, s);
        else if (strcmp(ev->channel, UFM_CH_TIMING_CTRL) == 0)
            on_timing(&rb, ev->channel, s);
        else if (strcmp(ev->channel, UFM_CH_EVENTS) == 0)
            on_event(&rb, ev->channel, s);
        else
            s->bad++;
    }
    lcm_eventlog_destroy(log);
}

START_TEST(test_burst_arrives_without_gaps)
{
    seen_t s = {0};
    char dir[] = "/tmp/ufm_tel_XXXXXX", path[64], url[96];
    ck_assert_ptr_nonnull(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/tel.lcmlog", dir);
    snprintf(url, sizeof url, "file://%s?mode=w", path);
    char err[256];
    ufm_tel_t *t = ufm_tel_start("controller", url, 8192, err, sizeof err);
    ck_assert_msg(t != NULL, "%s", err);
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
    read_back(path, &s);
    unlink(path);
    rmdir(dir);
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
