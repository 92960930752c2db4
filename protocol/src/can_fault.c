/* The fault: transport (see ufm/can_fault.h for the spec and what each fault does): a provider
 * whose state owns an inner handle, reached through the public bus calls only.
 *
 * Receive path, per frame read from the inner transport: loss -> counter -> corrupt -> unknown
 * -> delay (due time) -> reorder -> enqueue (+ duplicate) -> flood. The queue is a ring of
 * frames with non-decreasing due times, allocated with the handle; recv hands out its head
 * when due. */
#define _GNU_SOURCE
#include "ufm/can_fault.h"

#include "can_bus_ops.h"

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include "ufm_can.h" /* generated from protocol/ufm.dbc: where each message keeps its counter */

#define QCAP 1024       /* queued frames; a power of two */
#define FLOOD_MAX 64
#define PARAMS_LEN 256  /* the longest parameter list, with its terminating NUL */
/* The most one inner frame can put in the queue (unknown, itself, its copy, a held frame and its
 * copy, its flood), with a margin for a held frame released on time-out. */
#define ROOM_NEEDED (8 + FLOOD_MAX)

typedef struct {
    ufm_can_frame_t f;
    int64_t due; /* CLOCK_MONOTONIC [ns] */
} slot_t;

typedef struct {
    double loss, counter, corrupt, unknown, dup, reorder;
    unsigned burst, flood;
    uint32_t flood_id;
    int64_t delay_ns, jitter_ns, hold_ns;
    uint64_t seed;
} params_t;

typedef struct ufm_can_fault ufm_can_fault_t;

struct ufm_can_fault {
    params_t p;
    ufm_can_bus_t *inner;
    ufm_clock_t *clock; /* NULL: the real clocks, a timer and epoll; else this (virtual) clock */
    int epfd, tfd;
    int64_t armed; /* expiry the timer is set to (-1: disarmed) */
    char name[96];
    uint64_t rng;
    unsigned burst_left;
    slot_t q[QCAP];
    size_t head, len;
    int64_t last_due;
    /* reorder: one frame held back until the next one has been queued */
    int have_held, held_dup;
    slot_t held;
    int64_t held_deadline;
    ufm_can_fault_stats_t st;
};

static int64_t now_ns(clockid_t c)
{
    struct timespec ts;
    clock_gettime(c, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

/* The handle's monotonic time, and the time frames are stamped in (the same on a given clock:
 * the in-memory transport stamps frames with its clock). */
static int64_t mono_of(const ufm_can_fault_t *fl) { return fl->clock ? ufm_clock_now(fl->clock) : now_ns(CLOCK_MONOTONIC); }
static int64_t real_of(const ufm_can_fault_t *fl) { return fl->clock ? ufm_clock_now(fl->clock) : now_ns(CLOCK_REALTIME); }

/* splitmix64: small, fast, and the same sequence everywhere for a seed. */
static uint64_t rnd(ufm_can_fault_t *fl)
{
    uint64_t z = (fl->rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double urand(ufm_can_fault_t *fl) { return (double)(rnd(fl) >> 11) * 0x1.0p-53; }

/* One Bernoulli draw; no draw at all for a fault that is off. */
static int chance(ufm_can_fault_t *fl, double p) { return p > 0.0 && urand(fl) < p; }

static int is_protocol_id(uint32_t id)
{
    switch (id) {
    case UFM_CAN_ID_TORQUE_CMD: case UFM_CAN_ID_JOINT_ANGLES: case UFM_CAN_ID_STRAIN:
    case UFM_CAN_ID_CARRIER_POSE: case UFM_CAN_ID_CARRIER_RATE: case UFM_CAN_ID_CTRL_STATUS:
    case UFM_CAN_ID_PLANT_STATUS:
        return 1;
    }
    return 0;
}

/* Rewrite the rolling counter of a protocol frame with the generated codec (the DBC says where
 * it is), resealing the CRC of the messages that have one. Returns 0 if f is not such a frame. */
#define SET_COUNTER(ID, msg, with_crc)                                                   \
    case ID: {                                                                           \
        struct ufm_can_##msg##_t r;                                                      \
        if (ufm_can_##msg##_unpack(&r, f->data, 8) != 0)                                 \
            return 0;                                                                    \
        r.counter = (uint8_t)((r.counter + add) & 0x0F);                                 \
        if (ufm_can_##msg##_pack(f->data, &r, 8) != 8)                                   \
            return 0;                                                                    \
        if (with_crc)                                                                    \
            f->data[7] = ufm_can_crc8(f->data, 7);                                       \
        return 1;                                                                        \
    }

static int bump_counter(ufm_can_frame_t *f, unsigned add)
{
    if (f->dlc != 8)
        return 0;
    switch (f->id) {
    SET_COUNTER(UFM_CAN_ID_TORQUE_CMD, torque_cmd, 1)
    SET_COUNTER(UFM_CAN_ID_JOINT_ANGLES, joint_angles, 1)
    SET_COUNTER(UFM_CAN_ID_STRAIN, strain, 1)
    SET_COUNTER(UFM_CAN_ID_CARRIER_POSE, carrier_pose, 0)
    SET_COUNTER(UFM_CAN_ID_CARRIER_RATE, carrier_rate, 0)
    SET_COUNTER(UFM_CAN_ID_CTRL_STATUS, ctrl_status, 0)
    SET_COUNTER(UFM_CAN_ID_PLANT_STATUS, plant_status, 1)
    }
    return 0;
}

/* ---- spec ---------------------------------------------------------------------------------- */

static int parse_num(const char *v, double lo, double hi, double *out)
{
    char *end = NULL;
    errno = 0;
    double x = strtod(v, &end);
    if (end == v || *end != '\0' || errno == ERANGE || !(x >= lo && x <= hi))
        return 0;
    *out = x;
    return 1;
}

static ufm_bus_status_t parse_params(char *s, params_t *p, char *err, size_t len)
{
    for (char *save = NULL, *kv = strtok_r(s, ",", &save); kv; kv = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(kv, '=');
        if (!eq)
            return ufm_can_say_(err, len, UFM_BUS_E_SPEC, "fault: '%s' is not key=value", kv);
        *eq = '\0';
        const char *k = kv, *v = eq + 1;
        double x = 0.0;
        int ok = 1;
        if (strcmp(k, "loss") == 0) ok = parse_num(v, 0, 1, &p->loss);
        else if (strcmp(k, "counter") == 0) ok = parse_num(v, 0, 1, &p->counter);
        else if (strcmp(k, "corrupt") == 0) ok = parse_num(v, 0, 1, &p->corrupt);
        else if (strcmp(k, "unknown") == 0) ok = parse_num(v, 0, 1, &p->unknown);
        else if (strcmp(k, "dup") == 0) ok = parse_num(v, 0, 1, &p->dup);
        else if (strcmp(k, "reorder") == 0) ok = parse_num(v, 0, 1, &p->reorder);
        else if (strcmp(k, "burst") == 0) { ok = parse_num(v, 1, 1000, &x) && x == (unsigned)x; p->burst = (unsigned)x; }
        else if (strcmp(k, "flood") == 0) { ok = parse_num(v, 0, FLOOD_MAX, &x) && x == (unsigned)x; p->flood = (unsigned)x; }
        else if (strcmp(k, "flood_id") == 0) {
            char *end = NULL;
            errno = 0;
            unsigned long id = strtoul(v, &end, 0);
            ok = end != v && *end == '\0' && errno == 0 && id <= 0x7FF;
            p->flood_id = (uint32_t)id;
        }
        else if (strcmp(k, "delay_ms") == 0) { ok = parse_num(v, 0, 10000, &x); p->delay_ns = (int64_t)(x * 1e6); }
        else if (strcmp(k, "jitter_ms") == 0) { ok = parse_num(v, 0, 10000, &x); p->jitter_ns = (int64_t)(x * 1e6); }
        else if (strcmp(k, "hold_ms") == 0) { ok = parse_num(v, 0, 10000, &x); p->hold_ns = (int64_t)(x * 1e6); }
        else if (strcmp(k, "seed") == 0) {
            char *end = NULL;
            errno = 0;
            unsigned long long sd = strtoull(v, &end, 0);
            ok = end != v && *end == '\0' && errno == 0 && v[0] != '-';
            p->seed = sd;
        } else
            return ufm_can_say_(err, len, UFM_BUS_E_SPEC,
                                "fault: unknown parameter '%s' (loss, burst, counter, corrupt, unknown, "
                                "dup, reorder, hold_ms, delay_ms, jitter_ms, flood, flood_id, seed)", k);
        if (!ok)
            return ufm_can_say_(err, len, UFM_BUS_E_SPEC,
                                "fault: bad value '%s' for %s (probabilities 0..1, burst 1..1000, "
                                "flood 0..%d, flood_id 0..0x7FF, times 0..10000 ms)", v, k, FLOOD_MAX);
    }
    return UFM_BUS_OK;
}

/* ---- queue --------------------------------------------------------------------------------- */

/* Append with a due time no earlier than the frame ahead (order is kept). Room is checked by the
 * caller before reading the inner transport (ROOM_NEEDED). */
static void push(ufm_can_fault_t *fl, const ufm_can_frame_t *f, int64_t due)
{
    if (fl->len == QCAP)
        return; /* cannot happen: reads stop ROOM_NEEDED short of full */
    if (fl->len > 0 && due < fl->last_due)
        due = fl->last_due;
    slot_t *s = &fl->q[(fl->head + fl->len) & (QCAP - 1)];
    s->f = *f;
    s->due = due;
    fl->last_due = due;
    fl->len++;
}

static void push_held(ufm_can_fault_t *fl)
{
    push(fl, &fl->held.f, fl->held.due);
    if (fl->held_dup)
        push(fl, &fl->held.f, fl->held.due);
    fl->have_held = 0;
}

static void random_frame(ufm_can_fault_t *fl, ufm_can_frame_t *g, uint32_t id, uint8_t dlc, int64_t t_ns)
{
    uint64_t r = rnd(fl);
    g->id = id;
    g->dlc = dlc;
    memset(g->data, 0, sizeof g->data);
    for (int i = 0; i < dlc; ++i)
        g->data[i] = (uint8_t)(r >> (8 * i));
    g->t_ns = t_ns;
}

/* The flood that follows one frame: n frames of flood_id with random payloads, due with it. */
static void flood(ufm_can_fault_t *fl, const ufm_can_frame_t *f, int64_t due)
{
    for (unsigned i = 0; i < fl->p.flood; ++i) {
        ufm_can_frame_t g;
        random_frame(fl, &g, fl->p.flood_id, 8, f->t_ns);
        push(fl, &g, due);
    }
    fl->st.flood += fl->p.flood;
}

/* ---- the faults, per frame in the order of ufm/can_fault.h ---------------------------------- */

/* Whether loss drops the frame: the rest of a burst, or the start of a new one. */
static int lose(ufm_can_fault_t *fl)
{
    if (fl->burst_left > 0) {
        fl->burst_left--;
        fl->st.lost++;
        return 1;
    }
    if (chance(fl, fl->p.loss)) {
        fl->st.loss_events++;
        fl->st.lost++;
        fl->burst_left = fl->p.burst - 1;
        return 1;
    }
    return 0;
}

/* A wrong counter (CRC resealed), then a corrupt byte (CRC not resealed). */
static void damage(ufm_can_fault_t *fl, ufm_can_frame_t *f)
{
    if (chance(fl, fl->p.counter) && bump_counter(f, 1u + (unsigned)(rnd(fl) % 15u)))
        fl->st.counter_corrupted++;
    if (chance(fl, fl->p.corrupt) && f->dlc > 0) {
        uint64_t r = rnd(fl);
        f->data[r % f->dlc] ^= (uint8_t)(1u + (r >> 8) % 255u);
        fl->st.corrupted++;
    }
}

/* The delay drawn for one frame [ns], never below 0. */
static int64_t delay(ufm_can_fault_t *fl)
{
    int64_t d = fl->p.delay_ns;
    if (fl->p.jitter_ns > 0)
        d += (int64_t)((urand(fl) * 2.0 - 1.0) * (double)fl->p.jitter_ns);
    if (d < 0)
        d = 0;
    if (d > 0)
        fl->st.delayed++;
    return d;
}

/* Maybe one frame of a random id the protocol does not use, due with the frame after it. */
static void insert_unknown(ufm_can_fault_t *fl, int64_t t_ns, int64_t due)
{
    if (!chance(fl, fl->p.unknown))
        return;
    ufm_can_frame_t u;
    uint32_t id;
    do
        id = (uint32_t)(rnd(fl) & 0x7FF);
    while (is_protocol_id(id));
    random_frame(fl, &u, id, (uint8_t)(rnd(fl) % 9u), t_ns);
    push(fl, &u, due);
    fl->st.unknown++;
}

/* Hold @p f back (with its duplicate, if any) until the next frame has been queued. */
static void hold(ufm_can_fault_t *fl, const ufm_can_frame_t *f, int64_t due, int64_t arrival, int dup)
{
    fl->have_held = 1;
    fl->held_dup = dup;
    fl->held.f = *f;
    fl->held.due = due;
    fl->held_deadline = arrival + fl->p.hold_ns;
    if (dup)
        fl->st.duplicated++;
}

/* One frame from the inner transport through the faults into the queue. */
static void take(ufm_can_fault_t *fl, ufm_can_frame_t f, int64_t mono, int64_t real)
{
    fl->st.in++;
    if (lose(fl))
        return;
    damage(fl, &f);
    /* The wire delay counts from when the frame reached the inner transport (its timestamp). */
    int64_t age = real - f.t_ns;
    int64_t arrival = mono - (age > 0 && age < 1000000000 ? age : 0);
    int64_t d = delay(fl);
    int64_t due = arrival + d;
    f.t_ns += d;
    insert_unknown(fl, f.t_ns, due);
    int dup = chance(fl, fl->p.dup);
    if (!fl->have_held && chance(fl, fl->p.reorder)) {
        hold(fl, &f, due, arrival, dup);
        flood(fl, &f, due); /* the flood goes on while the frame is held back */
        return;             /* handed out after the next frame */
    }
    push(fl, &f, due);
    if (dup) {
        push(fl, &f, due);
        fl->st.duplicated++;
    }
    if (fl->have_held) {
        push_held(fl);
        fl->st.reordered++;
    }
    flood(fl, &f, due);
}

/* ---- receive ------------------------------------------------------------------------------- */

/* The timer fires at the next time a frame becomes due (head of the queue or the held frame).
 * Its expirations are never read: timerfd_settime clears them, so the descriptor stays readable
 * from the due time until the next re-arm or disarm, as "a frame may be due" wants. A re-arm is
 * costly (docs/can-transport.md), so it is skipped when the timer already says the right thing:
 * set to this time, or fired already and the next frame is due already too. */
static void arm_timer(ufm_can_fault_t *fl)
{
    int64_t t = -1;
    if (fl->len > 0)
        t = fl->q[fl->head].due;
    if (fl->have_held && (t < 0 || fl->held_deadline < t))
        t = fl->held_deadline;
    if (t >= 0 && t < 1)
        t = 1; /* 0 would disarm it; any past time fires at once */
    if (fl->tfd < 0 || t == fl->armed)
        return; /* no timer on a given clock: nothing polls it */
    if (t >= 0 && fl->armed >= 0) {
        const int64_t now = mono_of(fl);
        if (t <= now && fl->armed <= now)
            return;
    }
    struct itimerspec its;
    memset(&its, 0, sizeof its);
    if (t >= 0) {
        its.it_value.tv_sec = (time_t)(t / 1000000000);
        its.it_value.tv_nsec = (long)(t % 1000000000);
    }
    (void)timerfd_settime(fl->tfd, TFD_TIMER_ABSTIME, &its, NULL);
    fl->armed = t;
}

/* Whether the queue can take what one more inner frame may add. */
static int has_room(const ufm_can_fault_t *fl) { return QCAP - fl->len >= ROOM_NEEDED; }

/* Read everything the inner transport has now, while the queue has room: UFM_BUS_OK, or the
 * inner transport's error. */
static ufm_bus_status_t fill(ufm_can_fault_t *fl)
{
    for (;;) {
        if (!has_room(fl)) {
            fl->st.queue_full++;
            return UFM_BUS_OK;
        }
        ufm_can_frame_t g;
        ufm_bus_status_t st = ufm_can_bus_recv(fl->inner, &g, 0);
        if (st == UFM_BUS_TIMEOUT)
            return UFM_BUS_OK;
        if (st != UFM_BUS_OK)
            return st;
        take(fl, g, mono_of(fl), real_of(fl));
    }
}

/* The head of the queue into *f if it is due at @p mono: 1, else 0. */
static int pop_due(ufm_can_fault_t *fl, ufm_can_frame_t *f, int64_t mono)
{
    if (fl->len == 0 || fl->q[fl->head].due > mono)
        return 0;
    *f = fl->q[fl->head].f;
    fl->head = (fl->head + 1) & (QCAP - 1);
    fl->len--;
    fl->st.out++;
    return 1;
}

/* Wait for the inner transport, the next due frame or @p wake (-1: no deadline), whichever comes
 * first. 0, or -1 if the wait failed. */
static int wait_next(ufm_can_fault_t *fl, int64_t wake, int64_t mono)
{
    if (fl->len > 0 && (wake < 0 || fl->q[fl->head].due < wake))
        wake = fl->q[fl->head].due;
    if (fl->have_held && (wake < 0 || fl->held_deadline < wake))
        wake = fl->held_deadline;
    struct timespec ts, *tsp = NULL;
    if (wake >= 0) {
        int64_t left = wake - mono;
        if (left < 0)
            left = 0;
        ts.tv_sec = (time_t)(left / 1000000000);
        ts.tv_nsec = (long)(left % 1000000000);
        tsp = &ts;
    }
    /* With a full queue the inner descriptor stays readable: wait for the head only. */
    struct pollfd pfd = {.fd = has_room(fl) ? ufm_can_bus_fd(fl->inner) : -1, .events = POLLIN};
    return ppoll(&pfd, 1, tsp, NULL) < 0 && errno != EINTR ? -1 : 0;
}

/* A held frame whose successor did not come by its deadline is released in place. */
static void release_expired(ufm_can_fault_t *fl)
{
    if (fl->have_held && mono_of(fl) >= fl->held_deadline)
        push_held(fl);
}

static ufm_bus_status_t fault_recv(void *state, ufm_can_frame_t *f, int64_t timeout_ns)
{
    ufm_can_fault_t *fl = state;
    const int64_t deadline = timeout_ns > 0 ? mono_of(fl) + timeout_ns : 0;
    ufm_bus_status_t st;
    for (;;) {
        release_expired(fl); /* before reading: a successor that comes after the deadline is late */
        st = fill(fl);
        if (st != UFM_BUS_OK)
            break;
        release_expired(fl); /* a frame held in this fill may be due already (hold_ms=0) */
        const int64_t mono = mono_of(fl);
        if (pop_due(fl, f, mono))
            break;
        /* On a given clock nothing arrives while the caller waits (it is the one that moves). */
        if (timeout_ns == 0 || (timeout_ns > 0 && mono >= deadline) || fl->clock) {
            st = UFM_BUS_TIMEOUT;
            break;
        }
        if (wait_next(fl, timeout_ns > 0 ? deadline : -1, mono) < 0) {
            st = UFM_BUS_E_SYS;
            break;
        }
    }
    arm_timer(fl);
    return st;
}

/* ---- the handle's other operations --------------------------------------------------------- */

/* Sending passes straight to the inner transport: faults are injected on receive only. */
static ufm_bus_status_t fault_send(void *state, const ufm_can_frame_t *f)
{
    return ufm_can_bus_send(((ufm_can_fault_t *)state)->inner, f);
}

static int fault_fd(const void *state) { return ((const ufm_can_fault_t *)state)->epfd; }

static const char *fault_name(const void *state) { return ((const ufm_can_fault_t *)state)->name; }

/* The inner transport's counters, with rx = the frames handed out. */
static ufm_can_bus_stats_t fault_stats(const void *state)
{
    const ufm_can_fault_t *fl = state;
    ufm_can_bus_stats_t s = ufm_can_bus_stats(fl->inner);
    s.rx = fl->st.out;
    return s;
}

static void fault_close(void *state)
{
    ufm_can_fault_t *fl = state;
    ufm_can_bus_close(fl->inner);
    if (fl->tfd >= 0)
        close(fl->tfd);
    if (fl->epfd >= 0)
        close(fl->epfd);
}

static const ufm_can_bus_ops_t fault_ops = {
    .send = fault_send, .recv = fault_recv, .fd = fault_fd,
    .name = fault_name, .stats = fault_stats, .close = fault_close,
};

/* ---- open ---------------------------------------------------------------------------------- */

/* A fault: handle with the @p plen characters of parameters at @p params ("key=value,..."),
 * around no transport yet. */
static ufm_bus_status_t fault_new(const char *params, size_t plen, ufm_can_bus_t **out, char *err,
                                  size_t err_len)
{
    if (plen >= PARAMS_LEN)
        return ufm_can_say_(err, err_len, UFM_BUS_E_SPEC,
                            "fault: parameter list longer than %d characters", PARAMS_LEN - 1);
    ufm_can_bus_t *b = ufm_can_bus_new_(&fault_ops, sizeof(ufm_can_fault_t));
    if (!b)
        return ufm_can_say_(err, err_len, UFM_BUS_E_SYS, "fault: out of memory");
    ufm_can_fault_t *fl = ufm_can_bus_state_(b);
    fl->epfd = fl->tfd = -1;
    fl->armed = -1;
    fl->p.burst = 1;
    fl->p.hold_ns = 10000000;
    fl->p.seed = 1;
    char buf[PARAMS_LEN];
    memcpy(buf, params, plen);
    buf[plen] = '\0';
    ufm_bus_status_t st = parse_params(buf, &fl->p, err, err_len);
    if (st != UFM_BUS_OK) {
        ufm_can_bus_close(b);
        return st;
    }
    fl->rng = fl->p.seed;
    *out = b;
    return UFM_BUS_OK;
}

/* The descriptor of a handle on the real clocks: epoll over the inner transport's and the timer. */
static ufm_bus_status_t open_poll(ufm_can_fault_t *fl, char *err, size_t err_len)
{
    fl->tfd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
    fl->epfd = epoll_create1(EPOLL_CLOEXEC);
    struct epoll_event a = {.events = EPOLLIN, .data.fd = ufm_can_bus_fd(fl->inner)};
    struct epoll_event b = {.events = EPOLLIN, .data.fd = fl->tfd};
    if (fl->tfd < 0 || fl->epfd < 0 || epoll_ctl(fl->epfd, EPOLL_CTL_ADD, a.data.fd, &a) < 0 ||
        epoll_ctl(fl->epfd, EPOLL_CTL_ADD, fl->tfd, &b) < 0)
        return ufm_can_say_(err, err_len, UFM_BUS_E_SYS, "fault: timerfd/epoll: %s", strerror(errno));
    return UFM_BUS_OK;
}

/* "<params>:<inner spec>": the parameters end at the first ':', the rest is opened as it is. */
ufm_bus_status_t ufm_can_fault_open_(const char *args, const uint32_t *ids, size_t n_ids,
                                     ufm_can_bus_t **bus, char *err, size_t err_len)
{
    const char *colon = strchr(args, ':');
    if (!colon || colon[1] == '\0')
        return ufm_can_say_(err, err_len, UFM_BUS_E_SPEC,
                            "fault: expected fault:<key=value,...>:<inner spec>, e.g. "
                            "fault:loss=0.05,seed=7:loopback, got 'fault:%s'", args);
    ufm_can_bus_t *b;
    ufm_bus_status_t st = fault_new(args, (size_t)(colon - args), &b, err, err_len);
    if (st != UFM_BUS_OK)
        return st;
    ufm_can_fault_t *fl = ufm_can_bus_state_(b);
    st = ufm_can_bus_open(colon + 1, ids, n_ids, &fl->inner, err, err_len);
    if (st == UFM_BUS_OK)
        st = open_poll(fl, err, err_len);
    if (st != UFM_BUS_OK) {
        ufm_can_bus_close(b);
        return st;
    }
    snprintf(fl->name, sizeof fl->name, "fault:%s", ufm_can_bus_name(fl->inner));
    *bus = b;
    return UFM_BUS_OK;
}

ufm_bus_status_t ufm_can_bus_wrap_fault(const char *params, ufm_clock_t *clock, ufm_can_bus_t **bus,
                                        char *err, size_t err_len)
{
    ufm_can_bus_t *b;
    ufm_bus_status_t st = fault_new(params, strlen(params), &b, err, err_len);
    if (st != UFM_BUS_OK)
        return st;
    ufm_can_fault_t *fl = ufm_can_bus_state_(b);
    fl->inner = *bus;
    fl->clock = clock;
    if (!clock && (st = open_poll(fl, err, err_len)) != UFM_BUS_OK) {
        fl->inner = NULL; /* still the caller's */
        ufm_can_bus_close(b);
        return st;
    }
    snprintf(fl->name, sizeof fl->name, "fault:%s", ufm_can_bus_name(fl->inner));
    *bus = b;
    return UFM_BUS_OK;
}

int ufm_can_fault_stats(const ufm_can_bus_t *bus, ufm_can_fault_stats_t *out)
{
    const ufm_can_fault_t *fl = bus ? ufm_can_bus_state_of_(bus, &fault_ops) : NULL;
    if (!fl) {
        if (out)
            memset(out, 0, sizeof *out);
        return -1;
    }
    if (out)
        *out = fl->st;
    return 0;
}
