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

/* A log file of the test's own, and the URL that writes LCM's file provider into it. */
typedef struct {
    char dir[32], path[64], url[96];
} logfile_t;

static void logfile_open(logfile_t *l)
{
    snprintf(l->dir, sizeof l->dir, "/tmp/ufm_tel_XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(l->dir));
    snprintf(l->path, sizeof l->path, "%s/tel.lcmlog", l->dir);
    snprintf(l->url, sizeof l->url, "file://%s?mode=w", l->path);
}

static void logfile_remove(const logfile_t *l)
{
    unlink(l->path);
    rmdir(l->dir);
}

START_TEST(test_burst_arrives_without_gaps)
{
    seen_t s = {0};
    logfile_t lf;
    logfile_open(&lf);
    const char *path = lf.path, *url = lf.url;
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
    logfile_remove(&lf);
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

/* ---- every channel, field by field, from a "plant" node ------------------------------------ */

typedef struct {
    int truth, timing, bus, events, other, drop_events;
    ufm_plant_truth_t last_truth;
    ufm_loop_timing_t last_timing;
    int64_t bus_fields[19];
    char bus_node[32], bus_iface[32];
    int32_t codes[64];
    int8_t sev[64];
    int64_t count[64];
    double value[64], t_sim[64];
    char text[64][160];
    int64_t drop_count_last, drop_t_last;
    double drop_sim_last;
    int64_t truth_seq_next, seq_gaps, event_seq_next, event_gaps;
} plant_seen_t;

static void read_plant(const char *path, plant_seen_t *s)
{
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    ck_assert_ptr_nonnull(log);
    for (lcm_eventlog_event_t *ev; (ev = lcm_eventlog_read_next_event(log)) != NULL; lcm_eventlog_free_event(ev)) {
        if (strcmp(ev->channel, UFM_CH_PLANT_TRUTH) == 0) {
            ck_assert_int_ge(ufm_plant_truth_t_decode(ev->data, 0, (int)ev->datalen, &s->last_truth), 0);
            ck_assert_int_ge(s->last_truth.header.seq, s->truth_seq_next); /* per channel, increasing */
            s->seq_gaps += s->last_truth.header.seq - s->truth_seq_next;
            s->truth_seq_next = s->last_truth.header.seq + 1;
            s->truth++;
        } else if (strcmp(ev->channel, UFM_CH_TIMING_PLANT) == 0) {
            ck_assert_int_ge(ufm_loop_timing_t_decode(ev->data, 0, (int)ev->datalen, &s->last_timing), 0);
            s->timing++;
        } else if (strcmp(ev->channel, UFM_CH_BUS_STATS) == 0) {
            ufm_bus_stats_t m;
            ck_assert_int_ge(ufm_bus_stats_t_decode(ev->data, 0, (int)ev->datalen, &m), 0);
            const int64_t f[19] = {m.tx, m.tx_failed, m.tx_down, m.rx, m.rx_dropped, m.rx_error_frames,
                                   m.rx_malformed, m.rx_down, m.rx_unknown_id, m.rx_bad_dlc, m.rx_bad_crc,
                                   m.rx_bad_range, m.rx_lost, m.rx_repeated, m.rx_late, m.rx_accepted,
                                   m.rx_resent, m.header.t_mono_ns, (int64_t)(m.header.t_sim * 1000)};
            memcpy(s->bus_fields, f, sizeof f);
            snprintf(s->bus_node, sizeof s->bus_node, "%s", m.node);
            snprintf(s->bus_iface, sizeof s->bus_iface, "%s", m.iface);
            ufm_bus_stats_t_decode_cleanup(&m);
            s->bus++;
        } else if (strcmp(ev->channel, UFM_CH_EVENTS) == 0) {
            ufm_event_t m;
            ck_assert_int_ge(ufm_event_t_decode(ev->data, 0, (int)ev->datalen, &m), 0);
            ck_assert_str_eq(m.node, "plant");
            ck_assert_int_ge(m.header.seq, s->event_seq_next); /* a refused event leaves a gap too */
            const int after_a_lost_one = m.header.seq != s->event_seq_next;
            s->event_gaps += m.header.seq - s->event_seq_next;
            s->event_seq_next = m.header.seq + 1;
            if (m.code == UFM_EVENT_T_EV_TELEMETRY_DROP) {
                s->drop_events++;
                /* the text says those since the last such event (unless that one was lost),
                 * count and value the total */
                char want[96];
                snprintf(want, sizeof want, "telemetry ring was full: %lld records not published",
                         (long long)(m.count - s->drop_count_last));
                if (after_a_lost_one)
                    ck_assert_ptr_nonnull(strstr(m.text, "telemetry ring was full: "));
                else
                    ck_assert_str_eq(m.text, want);
                s->drop_count_last = m.count;
                ck_assert_double_eq(m.value, (double)m.count);
                ck_assert_int_eq(m.severity, UFM_EVENT_T_SEV_WARN);
                s->drop_t_last = m.header.t_mono_ns;
                s->drop_sim_last = m.header.t_sim;
            } else if (s->events < 64) {
                const int k = s->events++;
                s->codes[k] = m.code;
                s->sev[k] = m.severity;
                s->count[k] = m.count;
                s->value[k] = m.value;
                s->t_sim[k] = m.header.t_sim;
                snprintf(s->text[k], sizeof s->text[k], "%s", m.text);
            }
            ufm_event_t_decode_cleanup(&m);
        } else
            s->other++;
    }
    lcm_eventlog_destroy(log);
}

/* Runs @p body with stderr in a file; the file's text into @p out. */
static void capture_stderr_begin(const char *path, int *saved)
{
    fflush(stderr);
    *saved = dup(2);
    FILE *f = freopen(path, "w", stderr);
    ck_assert_ptr_nonnull(f);
}

static void capture_stderr_end(const char *path, int saved, char *out, size_t len)
{
    fflush(stderr);
    dup2(saved, 2);
    close(saved);
    FILE *f = fopen(path, "r");
    ck_assert_ptr_nonnull(f);
    size_t n = fread(out, 1, len - 1, f);
    out[n] = '\0';
    fclose(f);
}

START_TEST(test_plant_channels_field_by_field)
{
    logfile_t lf;
    logfile_open(&lf);
    const char *path = lf.path, *url = lf.url;
    char errpath[80];
    snprintf(errpath, sizeof errpath, "%s/stderr.txt", lf.dir);
    char err[256], said[8192];
    int saved;
    capture_stderr_begin(errpath, &saved);
    ufm_tel_t *t = ufm_tel_start("plant", url, 64, err, sizeof err);
    ck_assert_msg(t != NULL, "%s", err);
    ufm_tel_wait_when_full(t, 1);
    for (int i = 0; i < 500; ++i) {
        ufm_plant_truth_t m = {0};
        m.theta[0] = 0.5 * i;
        m.w_tip = -1e-3 * i;
        ck_assert_int_eq(ufm_tel_plant_truth(t, &m), 1);
    }
    ufm_loop_timing_t l = {0};
    l.cycle = 42;
    ck_assert_int_eq(ufm_tel_timing(t, &l), 1);
    ufm_can_bus_stats_t bus = {.tx = 1, .tx_failed = 30, .rx = 4, .rx_dropped = 5, .rx_error_frames = 6,
                               .rx_malformed = 7, .tx_down = 3, .rx_down = 8};
    ufm_can_mailbox_t mb;
    ufm_can_mailbox_init(&mb, UFM_MSG_BIT(UFM_MSG_JOINTS), 0);
    mb.unknown_id = 9;
    mb.bad_dlc = 10;
    mb.bad_crc = 11;
    mb.bad_range = 12;
    mb.seq[UFM_MSG_JOINTS].lost = 13;
    mb.seq[UFM_MSG_JOINTS].repeated = 14;
    mb.seq[UFM_MSG_JOINTS].late = 15;
    mb.seq[UFM_MSG_JOINTS].received = 16;
    mb.resent[UFM_MSG_JOINTS] = 17;
    ck_assert_int_eq(ufm_tel_can_stats(t, 1234, 2.5, "vcan0", &bus, &mb), 1);
    /* the faults, one event per kind grown, with its code, total, growth and text */
    ufm_can_watch_t w;
    ufm_can_watch_init(&w, 0);
    ck_assert_int_eq(ufm_tel_report_faults(t, &w, &mb, &bus, 5000, 3.25), 12);
    ck_assert_int_eq(ufm_tel_report_faults(t, &w, &mb, &bus, 6000, 3.5), 0); /* nothing grew */
    ufm_tel_event(t, 1, 4.0, UFM_EVENT_T_SEV_ERROR, UFM_EVENT_T_EV_NONFINITE, 1, 0.0, "an error");
    ufm_tel_event(t, 2, 4.5, UFM_EVENT_T_SEV_INFO, UFM_EVENT_T_EV_STOPPED, 1, 0.0, NULL);
    ufm_tel_stop(t);
    capture_stderr_end(errpath, saved, said, sizeof said);
    plant_seen_t s;
    memset(&s, 0, sizeof s);
    read_plant(path, &s);
    ck_assert_int_eq(s.truth, 500);
    ck_assert_int_eq(s.seq_gaps, 0);
    ck_assert_double_eq(s.last_truth.theta[0], 0.5 * 499);
    ck_assert_double_eq(s.last_truth.w_tip, -1e-3 * 499);
    ck_assert_int_eq(s.timing, 1);
    ck_assert_int_eq(s.last_timing.cycle, 42);
    ck_assert_int_eq(s.bus, 1);
    for (int k = 0; k < 17; ++k)
        ck_assert_msg(s.bus_fields[k] == (k == 1 ? 30 : k + 1), "bus stats field %d: %lld", k, (long long)s.bus_fields[k]);
    ck_assert_int_eq(s.bus_fields[17], 1234);
    ck_assert_int_eq(s.bus_fields[18], 2500);
    ck_assert_str_eq(s.bus_node, "plant");
    ck_assert_str_eq(s.bus_iface, "vcan0");
    ck_assert_int_eq(s.other, 0);
    ck_assert_int_eq(s.drop_events, 0);
    /* the 12 fault kinds in the order of ufm/can_watch.h, then the two events */
    static const int32_t code[12] = {
        UFM_EVENT_T_EV_FRAME_LOST, UFM_EVENT_T_EV_FRAME_LATE, UFM_EVENT_T_EV_FRAME_REPEATED,
        UFM_EVENT_T_EV_BAD_FRAME,  UFM_EVENT_T_EV_BAD_FRAME,  UFM_EVENT_T_EV_BAD_FRAME,
        UFM_EVENT_T_EV_BAD_FRAME,  UFM_EVENT_T_EV_BUS_ERROR,  UFM_EVENT_T_EV_BUS_ERROR,
        UFM_EVENT_T_EV_BUS_ERROR,  UFM_EVENT_T_EV_BUS_ERROR,  UFM_EVENT_T_EV_BUS_ERROR};
    static const int64_t total[12] = {13, 15, 14, 11, 10, 12, 9, 7, 6, 5, 30 - 3, 8 + 3};
    ck_assert_int_eq(s.events, 14);
    for (int k = 0; k < 12; ++k) {
        ck_assert_msg(s.codes[k] == code[k], "report %d: code %d, want %d", k, s.codes[k], code[k]);
        ck_assert_int_eq(s.sev[k], UFM_EVENT_T_SEV_WARN);
        ck_assert_double_eq(s.t_sim[k], 3.25);
        char want[160];
        snprintf(want, sizeof want, "%lld %s (%lld so far)", (long long)s.count[k],
                 ufm_can_watch_what((ufm_can_watch_kind_t)k), (long long)s.count[k]);
        ck_assert_str_eq(s.text[k], want);
        ck_assert_double_eq(s.value[k], (double)s.count[k]); /* all grew from 0 */
        ck_assert_msg(s.count[k] == total[k], "report %d: total %lld, want %lld", k, (long long)s.count[k],
                      (long long)total[k]);
    }
    ck_assert_int_eq(s.codes[12], UFM_EVENT_T_EV_NONFINITE);
    ck_assert_int_eq(s.sev[12], UFM_EVENT_T_SEV_ERROR);
    ck_assert_str_eq(s.text[12], "an error");
    ck_assert_str_eq(s.text[13], "");
    /* what the terminal was told: warnings and errors marked, and the summary at stop */
    ck_assert_ptr_nonnull(strstr(said, "plant: [t=3.250] warning: 13 frames lost"));
    ck_assert_ptr_nonnull(strstr(said, "plant: [t=4.000] error: an error\n"));
    ck_assert_ptr_nonnull(strstr(said, "plant: [t=4.500] \n"));
    char summary[128];
    snprintf(summary, sizeof summary, "plant: telemetry: %d published, 0 refused by the full ring, 0 publish errors\n",
             500 + 1 + 1 + 12 + 2);
    ck_assert_msg(strstr(said, summary) != NULL, "%s", said);
    unlink(errpath);
    logfile_remove(&lf);
}
END_TEST

/* A full ring refuses records (push returns 0) and counts them; the first record that finds room
 * again brings an event saying how many were lost, stamped with that record's times. Every push
 * is either published or counted dropped; whether the publisher thread keeps up is the host's. */
/* An event's text is cut at 159 characters (its record's 160 bytes); every node but the plant
 * times itself on the controller's timing channel, whatever its name. */
START_TEST(test_long_text_and_timing_channel)
{
    char err[256], text[220];
    memset(text, 'x', sizeof text - 1);
    text[sizeof text - 1] = '\0';
    for (int k = 0; k < 2; ++k) {
        seen_t s = {0};
        logfile_t lf;
        logfile_open(&lf);
        ufm_tel_t *t = ufm_tel_start(k == 0 ? "controller" : "zz-replay", lf.url, 16, err, sizeof err);
        ck_assert_msg(t != NULL, "%s", err);
        if (k == 0)
            ck_assert_int_eq(ufm_tel_event(t, 1, 0.0, UFM_EVENT_T_SEV_INFO, UFM_EVENT_T_EV_STARTED, 0, 0.0, text), 1);
        else {
            ufm_loop_timing_t l = {0};
            ck_assert_int_eq(ufm_tel_timing(t, &l), 1);
        }
        ufm_tel_stop(t);
        read_back(lf.path, &s);
        logfile_remove(&lf);
        ck_assert_int_eq(s.bad, 0);
        if (k == 0) {
            ck_assert_int_eq(s.n_events, 1);
            ck_assert_uint_eq(strlen(s.last_text), 159);
        } else
            ck_assert_int_eq(s.next_timing, 1);
    }
}
END_TEST

START_TEST(test_full_ring_says_so)
{
    logfile_t lf;
    logfile_open(&lf);
    const char *path = lf.path, *url = lf.url;
    char err[256];
    ufm_tel_t *t = ufm_tel_start("plant", url, 2, err, sizeof err);
    ck_assert_msg(t != NULL, "%s", err);
    uint64_t taken = 0;
    enum { N = 3000 };
    ufm_plant_truth_t m = {0};
    for (int i = 0; i < N; ++i)
        taken += (uint64_t)ufm_tel_plant_truth(t, &m);
    ck_assert_uint_ge(taken + ufm_tel_dropped(t), N); /* more if a "full" event was refused too */
    /* once the publisher has emptied the ring (it may have said "full" already, as often as the
     * host let it run during the burst), the next record is taken and brings the last word */
    for (int k = 0; k < 20000 && ufm_tel_pending(t) > 0; ++k) { /* at most 20 s */
        struct timespec ts = {0, 1000000};
        nanosleep(&ts, NULL);
    }
    ck_assert_uint_eq(ufm_tel_pending(t), 0);
    const uint64_t dropped = ufm_tel_dropped(t);
    m.header.t_mono_ns = 777;
    m.header.t_sim = 7.5;
    ck_assert_int_eq(ufm_tel_plant_truth(t, &m), 1);
    ufm_tel_stop(t);
    plant_seen_t s;
    memset(&s, 0, sizeof s);
    read_plant(path, &s);
    ck_assert_uint_eq((uint64_t)s.truth, taken + 1);
    /* every refused record left a gap in its channel's numbers (a "full" event too may be refused) */
    ck_assert_int_eq(s.seq_gaps, (int64_t)(N - taken));
    ck_assert_int_eq(s.seq_gaps + s.event_gaps, (int64_t)dropped);
    if (dropped > 0) {
        ck_assert_int_ge(s.drop_events, 1);
        ck_assert_int_eq(s.drop_count_last, (int64_t)dropped); /* the last says the whole count */
        /* stamped with the record that found room: one of the burst's (0) or the last one, when
         * drops were left to say after the burst's own reports */
        ck_assert(s.drop_t_last == 0 || s.drop_t_last == 777);
        ck_assert_double_eq(s.drop_sim_last, s.drop_t_last == 777 ? 7.5 : 0.0);
    }
    printf("full ring: %llu of %d taken, %llu dropped, %d drop events\n", (unsigned long long)taken, N,
           (unsigned long long)dropped, s.drop_events);
    logfile_remove(&lf);
}
END_TEST

/* A provider that cannot publish (a log opened for reading): every record is a publish error. */
START_TEST(test_publish_errors_counted)
{
    logfile_t lf;
    logfile_open(&lf);
    const char *path = lf.path, *url = lf.url;
    char err[256];
    ufm_tel_t *t = ufm_tel_start("plant", url, 8, err, sizeof err);
    ck_assert_ptr_nonnull(t);
    ufm_loop_timing_t first = {0};
    ufm_tel_timing(t, &first);
    ufm_tel_stop(t); /* a log of one message, to read */
    char read_url[96];
    snprintf(read_url, sizeof read_url, "file://%s?mode=r", path);
    t = ufm_tel_start("plant", read_url, 8, err, sizeof err);
    ck_assert_msg(t != NULL, "%s", err);
    ufm_tel_wait_when_full(t, 1);
    for (int i = 0; i < 20; ++i) {
        ufm_loop_timing_t l = {0};
        ck_assert_int_eq(ufm_tel_timing(t, &l), 1);
    }
    for (int k = 0; k < 20000 && ufm_tel_publish_errors(t) < 20; ++k) { /* at most 20 s */
        struct timespec ts = {0, 1000000};
        nanosleep(&ts, NULL);
    }
    ck_assert_uint_eq(ufm_tel_publish_errors(t), 20);
    ck_assert_uint_eq(ufm_tel_published(t), 0);
    ufm_tel_stop(t);
    logfile_remove(&lf);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("telemetry");
    TCase *tc = tcase_create("telemetry");
    tcase_set_timeout(tc, 30);
    tcase_add_test(tc, test_burst_arrives_without_gaps);
    tcase_add_test(tc, test_bad_url_is_refused);
    tcase_add_test(tc, test_plant_channels_field_by_field);
    tcase_add_test(tc, test_long_text_and_timing_channel);
    tcase_add_test(tc, test_full_ring_says_so);
    tcase_add_test(tc, test_publish_errors_counted);
    suite_add_tcase(su, tc);
    return ufm_check_run(su, CK_ENV, CK_FORK_GETENV);
}
