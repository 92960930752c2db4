/* The in-memory transport (see ufm/can_mem.h). One allocation holds the wire, its ports and the
 * receive queues of all of them; each queue is a ring of frames sorted by stamp (the sender's
 * clock at send), filled by insertion from the tail so that equal stamps keep their send order.
 * A handle's state points to its port: the port belongs to the wire, the handle only uses it. */
#include "ufm/can_mem.h"

#include "can_bus_ops.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CAN_SFF_MAX 0x7FFu

/* One handle's place on the wire. */
typedef struct ufm_can_mem_port ufm_can_mem_port_t;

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

/* A mem handle's state. */
typedef struct {
    ufm_can_mem_port_t *port;
} mem_handle_t;

ufm_can_mem_t *ufm_can_mem_create(size_t queue_frames, char *err, size_t err_len)
{
    const size_t max_frames = (SIZE_MAX - sizeof(ufm_can_mem_t)) / sizeof(ufm_can_frame_t);
    if (queue_frames == 0 || queue_frames > max_frames / UFM_CAN_MEM_MAX_HANDLES) {
        ufm_can_say_(err, err_len, UFM_BUS_E_SPEC, "mem: queue of %zu frames: need 1 .. %zu",
                     queue_frames, max_frames / UFM_CAN_MEM_MAX_HANDLES);
        return NULL;
    }
    const size_t n = queue_frames * UFM_CAN_MEM_MAX_HANDLES;
    ufm_can_mem_t *w = calloc(1, sizeof *w + n * sizeof(ufm_can_frame_t));
    if (!w) {
        ufm_can_say_(err, err_len, UFM_BUS_E_SYS, "mem: out of memory for %zu frames", n);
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

/* ---- the handle's operations --------------------------------------------------------------- */

static ufm_can_mem_port_t *port_of(void *state) { return ((mem_handle_t *)state)->port; }

static const ufm_can_mem_port_t *cport_of(const void *state)
{
    return ((const mem_handle_t *)state)->port;
}

/* Take the port off the wire, for the next handle to open. */
static void mem_close(void *state)
{
    ufm_can_mem_port_t *p = port_of(state);
    p->open = 0;
    p->len = 0;
}

static int mem_fd(const void *state)
{
    (void)state;
    return -1; /* nothing to poll: frames are there or not at the handle's virtual time */
}

static const char *mem_name(const void *state) { return cport_of(state)->name; }

static ufm_can_bus_stats_t mem_stats(const void *state) { return cport_of(state)->stats; }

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

static ufm_bus_status_t mem_send(void *state, const ufm_can_frame_t *f)
{
    ufm_can_mem_port_t *p = port_of(state);
    if (f->dlc > 8 || f->id > CAN_SFF_MAX) {
        p->stats.tx_failed++;
        return UFM_BUS_E_FRAME;
    }
    ufm_can_mem_t *w = p->wire;
    const int64_t t = ufm_clock_now(p->clock);
    const int down = outage_at(w, t);
    if (down >= 0) {
        /* A SocketCAN write takes the socket's pending down too (can_ifdown_probe): a send in
         * the outage takes the down the receive would have reported. */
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
        if (r == p || !r->open || !ufm_can_filter_passes_(r->filter, r->n_filter, c.id))
            continue;
        if (enqueue(r, &c) < 0)
            r->stats.rx_dropped++;
    }
    p->stats.tx++;
    return UFM_BUS_OK;
}

static ufm_bus_status_t mem_recv(void *state, ufm_can_frame_t *f, int64_t timeout_ns)
{
    (void)timeout_ns; /* nothing can arrive while this node waits: the others run after it */
    ufm_can_mem_port_t *p = port_of(state);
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

static const ufm_can_bus_ops_t mem_ops = {
    .send = mem_send, .recv = mem_recv, .fd = mem_fd,
    .name = mem_name, .stats = mem_stats, .close = mem_close,
};

/* ---- open ---------------------------------------------------------------------------------- */

/* A free port on @p w for a handle with the filter @p ids / @p n_ids, or NULL and the reason
 * (every one a UFM_BUS_E_SPEC). */
static ufm_can_mem_port_t *free_port(ufm_can_mem_t *w, ufm_clock_t *clock, const uint32_t *ids,
                                     size_t n_ids, char *err, size_t err_len)
{
    if (!w || !clock) {
        ufm_can_say_(err, err_len, UFM_BUS_E_SPEC, "mem: %s is NULL", !w ? "the wire" : "the clock");
        return NULL;
    }
    if (n_ids > UFM_CAN_MEM_MAX_FILTER || (n_ids > 0 && !ids)) {
        ufm_can_say_(err, err_len, UFM_BUS_E_SPEC, "mem: filter of %zu ids: at most %d, and not NULL", n_ids,
                     UFM_CAN_MEM_MAX_FILTER);
        return NULL;
    }
    for (int i = 0; i < UFM_CAN_MEM_MAX_HANDLES; ++i)
        if (!w->port[i].open)
            return &w->port[i];
    ufm_can_say_(err, err_len, UFM_BUS_E_SPEC, "mem: the wire has %d handles open already: close one first",
                 UFM_CAN_MEM_MAX_HANDLES);
    return NULL;
}

/* @p p, fresh, for a handle at the clock's time now. */
static void port_open(ufm_can_mem_port_t *p, ufm_clock_t *clock, const char *name,
                      const uint32_t *ids, size_t n_ids)
{
    ufm_can_mem_t *w = p->wire;
    ufm_can_frame_t *q = p->q;
    memset(p, 0, sizeof *p);
    p->wire = w;
    p->q = q;
    p->clock = clock;
    snprintf(p->name, sizeof p->name, "%s", name ? name : "mem0");
    if (n_ids > 0) /* memcpy from NULL is undefined even for 0 bytes */
        memcpy(p->filter, ids, n_ids * sizeof *ids);
    p->n_filter = n_ids;
    /* Outages over before the handle existed were no transition it could see. */
    const int64_t now = ufm_clock_now(clock);
    for (int i = 0; i < w->n_outage; ++i)
        if (w->up_ns[i] <= now)
            p->down_seen |= 1u << i;
    p->open = 1;
}

ufm_bus_status_t ufm_can_bus_open_mem(ufm_can_mem_t *w, ufm_clock_t *clock, const char *name,
                                      const uint32_t *ids, size_t n_ids, ufm_can_bus_t **bus,
                                      char *err, size_t err_len)
{
    if (!bus)
        return ufm_can_say_(err, err_len, UFM_BUS_E_SPEC, "mem: no handle to open into");
    *bus = NULL;
    ufm_can_mem_port_t *p = free_port(w, clock, ids, n_ids, err, err_len);
    if (!p)
        return UFM_BUS_E_SPEC;
    ufm_can_bus_t *b = ufm_can_bus_new_(&mem_ops, sizeof(mem_handle_t));
    if (!b)
        return ufm_can_say_(err, err_len, UFM_BUS_E_SYS, "mem: out of memory");
    ((mem_handle_t *)ufm_can_bus_state_(b))->port = p;
    port_open(p, clock, name, ids, n_ids);
    *bus = b;
    return UFM_BUS_OK;
}
