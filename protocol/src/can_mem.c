/* The in-memory transport (see ufm/can_mem.h). One allocation holds the wire, its ports and the
 * receive queues of all of them; each queue is a ring of frames sorted by stamp (the sender's
 * clock at send), filled by insertion from the tail so that equal stamps keep their send order. */
#include "can_mem_impl.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CAN_SFF_MAX 0x7FFu

struct ufm_can_mem_port {
    ufm_can_mem_t *wire;
    int open;
    ufm_clock_t *clock;
    char name[32];
    uint32_t filter[UFM_CAN_MEM_MAX_FILTER];
    size_t n_filter;
    ufm_can_bus_stats_t stats;
    uint32_t down_seen;  /* bit i: outage i has been reported to this handle (or is not its) */
    ufm_can_frame_t *q;  /* wire->cap frames, in wire->frames */
    size_t head, len;
};

struct ufm_can_mem {
    size_t cap;          /* frames per receive queue */
    ufm_can_mem_port_t port[UFM_CAN_MEM_MAX_HANDLES];
    int n_outage;        /* in the order they were added: bit i of down_seen is outage i */
    int64_t down_ns[UFM_CAN_MEM_MAX_OUTAGES], up_ns[UFM_CAN_MEM_MAX_OUTAGES];
    ufm_can_frame_t frames[]; /* UFM_CAN_MEM_MAX_HANDLES * cap */
};

_Static_assert(UFM_CAN_MEM_MAX_OUTAGES <= 32, "down_seen is a 32-bit mask");

static void say(char *err, size_t len, const char *fmt, ...)
{
    if (err && len) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, len, fmt, ap);
        va_end(ap);
    }
}

ufm_can_mem_t *ufm_can_mem_create(size_t queue_frames, char *err, size_t err_len)
{
    const size_t max_frames = (SIZE_MAX - sizeof(ufm_can_mem_t)) / sizeof(ufm_can_frame_t);
    if (queue_frames == 0 || queue_frames > max_frames / UFM_CAN_MEM_MAX_HANDLES) {
        say(err, err_len, "mem: queue of %zu frames: need 1 .. %zu", queue_frames,
            max_frames / UFM_CAN_MEM_MAX_HANDLES);
        return NULL;
    }
    const size_t n = queue_frames * UFM_CAN_MEM_MAX_HANDLES;
    ufm_can_mem_t *w = calloc(1, sizeof *w + n * sizeof(ufm_can_frame_t));
    if (!w) {
        say(err, err_len, "mem: out of memory for %zu frames", n);
        return NULL;
    }
    w->cap = queue_frames;
    for (int i = 0; i < UFM_CAN_MEM_MAX_HANDLES; ++i) {
        w->port[i].wire = w;
        w->port[i].q = w->frames + (size_t)i * queue_frames;
    }
    return w;
}

void ufm_can_mem_destroy(ufm_can_mem_t *w) { free(w); }

int ufm_can_mem_outage(ufm_can_mem_t *w, int64_t t_down_ns, int64_t t_up_ns)
{
    if (!w || t_up_ns <= t_down_ns || w->n_outage >= UFM_CAN_MEM_MAX_OUTAGES)
        return -1;
    for (int i = 0; i < w->n_outage; ++i)
        if (t_down_ns < w->up_ns[i] && w->down_ns[i] < t_up_ns)
            return -1;
    w->down_ns[w->n_outage] = t_down_ns;
    w->up_ns[w->n_outage] = t_up_ns;
    w->n_outage++;
    return 0;
}

/* The outage covering t, or -1. */
static int outage_at(const ufm_can_mem_t *w, int64_t t)
{
    for (int i = 0; i < w->n_outage; ++i)
        if (w->down_ns[i] <= t && t < w->up_ns[i])
            return i;
    return -1;
}

ufm_bus_status_t ufm_can_bus_open_mem(ufm_can_mem_t *w, ufm_clock_t *clock, const char *name,
                                      const uint32_t *ids, size_t n_ids, ufm_can_bus_t **bus,
                                      char *err, size_t err_len)
{
    if (!bus) {
        say(err, err_len, "mem: no handle to open into");
        return UFM_BUS_E_SPEC;
    }
    *bus = NULL;
    if (!w || !clock) {
        say(err, err_len, "mem: %s is NULL", !w ? "the wire" : "the clock");
        return UFM_BUS_E_SPEC;
    }
    if (n_ids > UFM_CAN_MEM_MAX_FILTER || (n_ids > 0 && !ids)) {
        say(err, err_len, "mem: filter of %zu ids: at most %d, and not NULL", n_ids,
            UFM_CAN_MEM_MAX_FILTER);
        return UFM_BUS_E_SPEC;
    }
    ufm_can_mem_port_t *p = NULL;
    for (int i = 0; i < UFM_CAN_MEM_MAX_HANDLES && !p; ++i)
        if (!w->port[i].open)
            p = &w->port[i];
    if (!p) {
        say(err, err_len, "mem: the wire has %d handles open already: close one first",
            UFM_CAN_MEM_MAX_HANDLES);
        return UFM_BUS_E_SPEC;
    }
    ufm_can_bus_t *b = ufm_can_bus_wrap_mem_(p);
    if (!b) {
        say(err, err_len, "mem: out of memory");
        return UFM_BUS_E_SYS;
    }
    ufm_can_frame_t *q = p->q;
    memset(p, 0, sizeof *p);
    p->wire = w;
    p->q = q;
    p->clock = clock;
    snprintf(p->name, sizeof p->name, "%s", name ? name : "mem0");
    if (n_ids > 0) /* memcpy from NULL is undefined even for 0 bytes (UBSan) */
        memcpy(p->filter, ids, n_ids * sizeof *ids);
    p->n_filter = n_ids;
    /* Outages over before the handle existed were no transition it could see. */
    const int64_t now = ufm_clock_now(clock);
    for (int i = 0; i < w->n_outage; ++i)
        if (w->up_ns[i] <= now)
            p->down_seen |= 1u << i;
    p->open = 1;
    *bus = b;
    return UFM_BUS_OK;
}

void ufm_can_mem_close_(ufm_can_mem_port_t *p)
{
    if (p) {
        p->open = 0;
        p->len = 0;
    }
}

const char *ufm_can_mem_name_(const ufm_can_mem_port_t *p) { return p->name; }

ufm_can_bus_stats_t ufm_can_mem_bus_stats_(const ufm_can_mem_port_t *p) { return p->stats; }

static int passes_filter(const ufm_can_mem_port_t *p, uint32_t id)
{
    if (p->n_filter == 0)
        return 1;
    for (size_t i = 0; i < p->n_filter; ++i)
        if (p->filter[i] == id)
            return 1;
    return 0;
}

/* Queue @p f at @p p after every frame with stamp <= f->t_ns; 0, or -1 if the queue is full. */
static int enqueue(ufm_can_mem_port_t *p, const ufm_can_frame_t *f)
{
    const size_t cap = p->wire->cap;
    if (p->len == cap)
        return -1;
    size_t k = p->len;
    while (k > 0 && p->q[(p->head + k - 1) % cap].t_ns > f->t_ns) {
        p->q[(p->head + k) % cap] = p->q[(p->head + k - 1) % cap];
        --k;
    }
    p->q[(p->head + k) % cap] = *f;
    p->len++;
    return 0;
}

ufm_bus_status_t ufm_can_mem_send_(ufm_can_mem_port_t *p, const ufm_can_frame_t *f)
{
    if (f->dlc > 8 || f->id > CAN_SFF_MAX) {
        p->stats.tx_failed++;
        return UFM_BUS_E_FRAME;
    }
    ufm_can_mem_t *w = p->wire;
    const int64_t t = ufm_clock_now(p->clock);
    const int down = outage_at(w, t);
    if (down >= 0) {
        /* The kernel's write reads the socket's pending error too (can_ifdown_probe): a send
         * in the outage takes the down the receive would have reported. */
        p->down_seen |= 1u << down;
        p->stats.tx_failed++;
        p->stats.tx_down++;
        return UFM_BUS_E_DOWN;
    }
    ufm_can_frame_t c;
    memset(&c, 0, sizeof c);
    c.id = f->id;
    c.dlc = f->dlc;
    memcpy(c.data, f->data, f->dlc);
    c.t_ns = t;
    for (int i = 0; i < UFM_CAN_MEM_MAX_HANDLES; ++i) {
        ufm_can_mem_port_t *r = &w->port[i];
        if (r == p || !r->open || !passes_filter(r, c.id))
            continue;
        if (enqueue(r, &c) < 0)
            r->stats.rx_dropped++;
    }
    p->stats.tx++;
    return UFM_BUS_OK;
}

ufm_bus_status_t ufm_can_mem_recv_(ufm_can_mem_port_t *p, ufm_can_frame_t *f, int64_t timeout_ns)
{
    (void)timeout_ns; /* nothing can arrive while this node waits: the others run after it */
    const ufm_can_mem_t *w = p->wire;
    const int64_t now = ufm_clock_now(p->clock);
    int first = -1; /* the earliest outage begun and not reported yet */
    for (int i = 0; i < w->n_outage; ++i)
        if (!(p->down_seen & (1u << i)) && w->down_ns[i] <= now &&
            (first < 0 || w->down_ns[i] < w->down_ns[first]))
            first = i;
    if (first >= 0) {
        p->down_seen |= 1u << first;
        p->stats.rx_down++;
        return UFM_BUS_E_DOWN;
    }
    if (p->len > 0 && p->q[p->head].t_ns <= now) {
        *f = p->q[p->head];
        p->head = (p->head + 1) % w->cap;
        p->len--;
        p->stats.rx++;
        return UFM_BUS_OK;
    }
    return UFM_BUS_TIMEOUT;
}
