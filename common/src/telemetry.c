#define _GNU_SOURCE
#include "ufm/telemetry.h"

#include <lcm/lcm.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ufm/ring.h"
#include "ufm/rt.h"

typedef enum { REC_CTRL, REC_TRUTH, REC_TIMING, REC_EVENT, REC_BUS } rec_kind_t;

enum { NODE_LEN = 32, TEXT_LEN = 160, IFACE_LEN = 32 };

/* One ring slot. Strings live inside the record; the LCM struct's pointers are set at publish. */
typedef struct {
    rec_kind_t kind;
    union {
        ufm_ctrl_state_t ctrl;
        ufm_plant_truth_t truth;
        ufm_loop_timing_t timing;
        struct {
            ufm_event_t m;
            char text[TEXT_LEN];
        } event;
        struct {
            ufm_bus_stats_t m;
            char iface[IFACE_LEN];
        } bus;
    } u;
} rec_t;

struct ufm_tel {
    lcm_t *lcm;
    ufm_ring_t ring;
    unsigned char *buf;
    pthread_t thread;
    _Atomic int running;
    char node[NODE_LEN];
    char timing_channel[32];
    int64_t seq[5];          /* per record kind: producer side only */
    int wait_when_full;      /* producer side only: ufm_tel_wait_when_full */
    uint64_t reported_drops; /* producer side only */
    _Atomic uint64_t published, publish_errors;
    unsigned char enc[4096]; /* consumer side only */
};

static void publish(ufm_tel_t *t, rec_t *r)
{
    int n = -1;
    const char *ch = NULL;
    switch (r->kind) {
    case REC_CTRL:
        ch = UFM_CH_CTRL_STATE;
        n = ufm_ctrl_state_t_encode(t->enc, 0, (int)sizeof t->enc, &r->u.ctrl);
        break;
    case REC_TRUTH:
        ch = UFM_CH_PLANT_TRUTH;
        n = ufm_plant_truth_t_encode(t->enc, 0, (int)sizeof t->enc, &r->u.truth);
        break;
    case REC_TIMING:
        ch = t->timing_channel;
        n = ufm_loop_timing_t_encode(t->enc, 0, (int)sizeof t->enc, &r->u.timing);
        break;
    case REC_EVENT:
        ch = UFM_CH_EVENTS;
        /* The one place events reach a human's terminal: off the real-time path. A warning or an
         * error says so, so that a clean log is one without "warning:" and "error:". */
        fprintf(stderr, "%s: [t=%.3f] %s%s\n", t->node, r->u.event.m.header.t_sim,
                r->u.event.m.severity >= UFM_EVENT_T_SEV_ERROR ? "error: "
                : r->u.event.m.severity == UFM_EVENT_T_SEV_WARN ? "warning: " : "",
                r->u.event.text);
        r->u.event.m.node = t->node;
        r->u.event.m.text = r->u.event.text;
        n = ufm_event_t_encode(t->enc, 0, (int)sizeof t->enc, &r->u.event.m);
        break;
    case REC_BUS:
        ch = UFM_CH_BUS_STATS;
        r->u.bus.m.node = t->node;
        r->u.bus.m.iface = r->u.bus.iface;
        n = ufm_bus_stats_t_encode(t->enc, 0, (int)sizeof t->enc, &r->u.bus.m);
        break;
    }
    if (n < 0 || lcm_publish(t->lcm, ch, t->enc, (unsigned)n) != 0)
        atomic_fetch_add(&t->publish_errors, 1);
    else
        atomic_fetch_add(&t->published, 1);
}

static void *publisher(void *arg)
{
    ufm_tel_t *t = arg;
    rec_t r;
    for (;;) {
        int got = 0;
        while (ufm_ring_pop(&t->ring, &r)) {
            publish(t, &r);
            got = 1;
        }
        if (!atomic_load(&t->running) && !got)
            break; /* drained after stop */
        if (!got) {
            /* 1 ms: the ring holds seconds of records, and a slower poll leaves the CPU to the
             * loops and to lcm-logger, which drops messages when it is starved. */
            struct timespec ts = {0, 1000000};
            nanosleep(&ts, NULL);
        }
    }
    return NULL;
}

ufm_tel_t *ufm_tel_start(const char *node, const char *lcm_url, size_t n_slots, char *err,
                         size_t err_len)
{
    ufm_tel_t *t = calloc(1, sizeof *t);
    if (!t) {
        snprintf(err, err_len, "telemetry: out of memory");
        return NULL;
    }
    snprintf(t->node, sizeof t->node, "%s", node);
    snprintf(t->timing_channel, sizeof t->timing_channel, "%s",
             strcmp(node, "plant") == 0 ? UFM_CH_TIMING_PLANT : UFM_CH_TIMING_CTRL);
    t->buf = calloc(n_slots, sizeof(rec_t));
    if (!t->buf || ufm_ring_init(&t->ring, t->buf, sizeof(rec_t), n_slots) != 0) {
        snprintf(err, err_len, "telemetry: cannot make a ring of %zu records (power of two >= 2)",
                 n_slots);
        free(t->buf);
        free(t);
        return NULL;
    }
    t->lcm = lcm_create(lcm_url);
    if (!t->lcm) {
        snprintf(err, err_len,
                 "telemetry: lcm_create(%s) failed; on a host without a multicast route use "
                 "'udpm://239.255.76.67:7667?ttl=0' or run inside tools/run's namespace",
                 lcm_url ? lcm_url : "default");
        free(t->buf);
        free(t);
        return NULL;
    }
    atomic_store(&t->running, 1);
    if (pthread_create(&t->thread, NULL, publisher, t) != 0) {
        snprintf(err, err_len, "telemetry: cannot start the publisher thread");
        lcm_destroy(t->lcm);
        free(t->buf);
        free(t);
        return NULL;
    }
    return t;
}

void ufm_tel_stop(ufm_tel_t *t)
{
    if (!t)
        return;
    atomic_store(&t->running, 0);
    pthread_join(t->thread, NULL);
    fprintf(stderr, "%s: telemetry: %llu published, %llu refused by the full ring, %llu publish errors\n",
            t->node, (unsigned long long)atomic_load(&t->published),
            (unsigned long long)ufm_ring_dropped(&t->ring), (unsigned long long)atomic_load(&t->publish_errors));
    lcm_destroy(t->lcm);
    free(t->buf);
    free(t);
}

void ufm_tel_wait_when_full(ufm_tel_t *t, int on) { t->wait_when_full = on; }

static ufm_header_t *header_of(rec_t *r)
{
    switch (r->kind) {
    case REC_CTRL: return &r->u.ctrl.header;
    case REC_TRUTH: return &r->u.truth.header;
    case REC_TIMING: return &r->u.timing.header;
    case REC_EVENT: return &r->u.event.m.header;
    case REC_BUS: return &r->u.bus.m.header;
    }
    return NULL;
}

static int push(ufm_tel_t *t, rec_t *r)
{
    ufm_header_t *h = header_of(r);
    h->seq = t->seq[r->kind]++;
    while (t->wait_when_full && ufm_ring_full(&t->ring))
        sched_yield();
    int ok = ufm_ring_push(&t->ring, r, sizeof *r);
    /* Say once there is room again that records were lost, so the log explains its gaps. */
    uint64_t dropped = ufm_ring_dropped(&t->ring);
    if (ok && dropped > t->reported_drops && r->kind != REC_EVENT) {
        char text[96];
        snprintf(text, sizeof text, "telemetry ring was full: %llu records not published",
                 (unsigned long long)(dropped - t->reported_drops));
        t->reported_drops = dropped;
        ufm_tel_event(t, h->t_mono_ns, h->t_sim, UFM_EVENT_T_SEV_WARN, UFM_EVENT_T_EV_TELEMETRY_DROP,
                      (int64_t)dropped, (double)dropped, text);
    }
    return ok;
}

int ufm_tel_ctrl_state(ufm_tel_t *t, ufm_ctrl_state_t *m)
{
    rec_t r = {.kind = REC_CTRL};
    r.u.ctrl = *m;
    return push(t, &r);
}

int ufm_tel_plant_truth(ufm_tel_t *t, ufm_plant_truth_t *m)
{
    rec_t r = {.kind = REC_TRUTH};
    r.u.truth = *m;
    return push(t, &r);
}

int ufm_tel_timing(ufm_tel_t *t, ufm_loop_timing_t *m)
{
    rec_t r = {.kind = REC_TIMING};
    r.u.timing = *m;
    return push(t, &r);
}

int ufm_tel_event(ufm_tel_t *t, int64_t t_mono_ns, double t_sim, int8_t severity, int32_t code,
                  int64_t count, double value, const char *text)
{
    rec_t r = {.kind = REC_EVENT};
    r.u.event.m.header.t_mono_ns = t_mono_ns;
    r.u.event.m.header.t_sim = t_sim;
    r.u.event.m.severity = severity;
    r.u.event.m.code = code;
    r.u.event.m.count = count;
    r.u.event.m.value = value;
    snprintf(r.u.event.text, sizeof r.u.event.text, "%s", text ? text : "");
    return push(t, &r);
}

int ufm_tel_can_stats(ufm_tel_t *t, int64_t t_mono_ns, double t_sim, const char *iface,
                      const ufm_can_bus_stats_t *bus, const ufm_can_mailbox_t *mb)
{
    rec_t r = {.kind = REC_BUS};
    ufm_bus_stats_t *m = &r.u.bus.m;
    m->header.t_mono_ns = t_mono_ns;
    m->header.t_sim = t_sim;
    m->tx = (int64_t)bus->tx;
    m->tx_failed = (int64_t)bus->tx_failed;
    m->rx = (int64_t)bus->rx;
    m->rx_dropped = (int64_t)bus->rx_dropped;
    m->rx_error_frames = (int64_t)bus->rx_error_frames;
    m->rx_malformed = (int64_t)bus->rx_malformed;
    m->tx_down = (int64_t)bus->tx_down;
    m->rx_down = (int64_t)bus->rx_down;
    m->rx_unknown_id = (int64_t)mb->unknown_id;
    m->rx_bad_dlc = (int64_t)mb->bad_dlc;
    m->rx_bad_crc = (int64_t)mb->bad_crc;
    m->rx_bad_range = (int64_t)mb->bad_range;
    m->rx_lost = (int64_t)ufm_can_mailbox_lost(mb);
    m->rx_repeated = (int64_t)ufm_can_mailbox_repeated(mb);
    m->rx_late = (int64_t)ufm_can_mailbox_late(mb);
    m->rx_accepted = (int64_t)ufm_can_mailbox_accepted(mb);
    m->rx_resent = (int64_t)ufm_can_mailbox_resent(mb);
    snprintf(r.u.bus.iface, sizeof r.u.bus.iface, "%s", iface ? iface : "");
    return push(t, &r);
}

static int32_t report_code(ufm_can_watch_kind_t k)
{
    switch (k) {
    case UFM_WATCH_LOST: return UFM_EVENT_T_EV_FRAME_LOST;
    case UFM_WATCH_LATE: return UFM_EVENT_T_EV_FRAME_LATE;
    case UFM_WATCH_REPEATED: return UFM_EVENT_T_EV_FRAME_REPEATED;
    case UFM_WATCH_MALFORMED:
    case UFM_WATCH_ERROR_FRAMES:
    case UFM_WATCH_RX_DROPPED:
    case UFM_WATCH_TX_FAILED:
    case UFM_WATCH_DOWN: return UFM_EVENT_T_EV_BUS_ERROR;
    default: return UFM_EVENT_T_EV_BAD_FRAME;
    }
}

int ufm_tel_report_faults(ufm_tel_t *t, ufm_can_watch_t *w, const ufm_can_mailbox_t *mb,
                          const ufm_can_bus_stats_t *bus, int64_t t_mono_ns, double t_sim)
{
    ufm_can_report_t r[UFM_WATCH_COUNT];
    const int n = ufm_can_watch_poll(w, mb, bus, t_mono_ns, r);
    int pushed = 0;
    for (int i = 0; i < n; ++i) {
        char text[128];
        snprintf(text, sizeof text, "%llu %s (%llu so far)", (unsigned long long)r[i].since,
                 ufm_can_watch_what(r[i].kind), (unsigned long long)r[i].total);
        pushed += ufm_tel_event(t, t_mono_ns, t_sim, UFM_EVENT_T_SEV_WARN, report_code(r[i].kind),
                                (int64_t)r[i].total, (double)r[i].since, text);
    }
    return pushed;
}

uint64_t ufm_tel_dropped(const ufm_tel_t *t) { return ufm_ring_dropped(&t->ring); }

uint64_t ufm_tel_published(const ufm_tel_t *t) { return atomic_load(&((ufm_tel_t *)t)->published); }

uint64_t ufm_tel_pending(const ufm_tel_t *t) { return ufm_ring_count(&t->ring); }

uint64_t ufm_tel_publish_errors(const ufm_tel_t *t)
{
    return atomic_load(&((ufm_tel_t *)t)->publish_errors);
}
