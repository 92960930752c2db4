/* The fault: transport's draws, exactly, against an independent reference: frames sent on the
 * in-memory wire (ufm/can_mem.h) reach a fault-wrapped handle on a virtual clock, and what it
 * hands out - which frames, which bytes, in what order, at what time - must be what
 * ufm/can_fault.h says each fault does with "one decision per frame and fault in a fixed order"
 * from one seeded generator. The generator itself is checked against splitmix64's published
 * sequence (seed 1234567), through the flood payloads, which are raw draws. No real clock, no
 * sockets: every result is deterministic, so the checks are equalities. */
#include <check.h>
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "ufm/can_fault.h"
#include "ufm/can_mem.h"
#include "ufm_check.h"

enum { MS = 1000000, T0 = 1000 * MS };

/* ---- the reference generator and draws (ufm/can_fault.h) ------------------------------------ */

typedef struct { uint64_t s; } ref_t;

static uint64_t ref_next(ref_t *g)
{
    uint64_t z = (g->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double ref_u(ref_t *g) { return (double)(ref_next(g) >> 11) * 0x1.0p-53; }

/* A fault that is off takes no draw. */
static int ref_chance(ref_t *g, double p) { return p > 0.0 && ref_u(g) < p; }

/* ---- a sender and a faulted receiver on one wire -------------------------------------------- */

typedef struct {
    ufm_can_mem_t *w;
    ufm_vclock_t ca, cb;
    ufm_can_bus_t *tx, *rx;
} rig_t;

static void rig_open(rig_t *r, const char *faults)
{
    char err[256] = "";
    r->w = ufm_can_mem_create(4096, err, sizeof err);
    ck_assert_msg(r->w != NULL, "%s", err);
    ufm_vclock_init(&r->ca, T0);
    ufm_vclock_init(&r->cb, T0);
    ck_assert_int_eq(ufm_can_bus_open_mem(r->w, &r->ca.base, "a", NULL, 0, &r->tx, err, sizeof err), UFM_BUS_OK);
    ck_assert_int_eq(ufm_can_bus_open_mem(r->w, &r->cb.base, "b", NULL, 0, &r->rx, err, sizeof err), UFM_BUS_OK);
    ck_assert_msg(ufm_can_bus_wrap_fault(faults, &r->cb.base, &r->rx, err, sizeof err) == UFM_BUS_OK, "%s: %s",
                  faults, err);
}

static ufm_can_fault_stats_t rig_close(rig_t *r)
{
    ufm_can_fault_stats_t fs;
    ck_assert_int_eq(ufm_can_fault_stats(r->rx, &fs), 0);
    ck_assert_uint_eq(ufm_can_bus_stats(r->rx).rx, fs.out); /* rx is what the wrapper handed out */
    ufm_can_bus_close(r->rx);
    ufm_can_bus_close(r->tx);
    ufm_can_mem_destroy(r->w);
    return fs;
}

/* A frame of a non-protocol id with a recognisable payload: byte 0..1 = i, the rest 0xA0 + k. */
static ufm_can_frame_t tagged(int i, uint8_t dlc)
{
    ufm_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = 0x123;
    f.dlc = dlc;
    for (int k = 0; k < 8; ++k)
        f.data[k] = k < dlc ? (uint8_t)(0xA0 + k) : 0;
    if (dlc > 0)
        f.data[0] = (uint8_t)i;
    if (dlc > 1)
        f.data[1] = (uint8_t)(i >> 8);
    return f;
}

/* Send @p n frames from the sender, 1 ms apart from T0 (frame i stamped T0 + i ms). */
static void send_all(rig_t *r, const ufm_can_frame_t *f, int n)
{
    for (int i = 0; i < n; ++i) {
        r->ca.now_ns = T0 + (int64_t)i * MS;
        ck_assert_int_eq(ufm_can_bus_send(r->tx, &f[i]), UFM_BUS_OK);
    }
}

/* Everything the receiver hands out by @p t_ns, in order; the count. */
static int drain(rig_t *r, int64_t t_ns, ufm_can_frame_t *out, int cap)
{
    r->cb.now_ns = t_ns;
    int n = 0;
    ufm_can_frame_t f;
    while (ufm_can_bus_recv(r->rx, &f, 0) == UFM_BUS_OK) {
        ck_assert_int_lt(n, cap);
        out[n++] = f;
    }
    return n;
}

static void frame_eq(const ufm_can_frame_t *a, const ufm_can_frame_t *b, int k)
{
    ck_assert_msg(a->id == b->id && a->dlc == b->dlc && memcmp(a->data, b->data, 8) == 0 && a->t_ns == b->t_ns,
                  "frame %d: got id %03x dlc %u t %lld, want id %03x dlc %u t %lld", k, a->id, a->dlc,
                  (long long)a->t_ns, b->id, b->dlc, (long long)b->t_ns);
}

/* The random frame the wrapper makes from one draw r (unknown, flood). */
static ufm_can_frame_t ref_random_frame(uint64_t r, uint32_t id, uint8_t dlc, int64_t t_ns)
{
    ufm_can_frame_t g;
    memset(&g, 0, sizeof g);
    g.id = id;
    g.dlc = dlc;
    for (int i = 0; i < dlc; ++i)
        g.data[i] = (uint8_t)(r >> (8 * i));
    g.t_ns = t_ns;
    return g;
}

/* ---- the generator ------------------------------------------------------------------------- */

/* Flood payloads are raw draws, in order: splitmix64's published first outputs for seed 1234567,
 * the flood frames due with their frame and after it, of id flood_id (0x000 by default). */
START_TEST(test_generator_is_splitmix64)
{
    static const uint64_t published[5] = {6457827717110365317ull, 3203168211198807973ull, 9817491932198370423ull,
                                          4593380528125082431ull, 16408922859458223821ull};
    rig_t r;
    rig_open(&r, "flood=5,seed=1234567");
    ufm_can_frame_t f = tagged(7, 3), out[8];
    send_all(&r, &f, 1);
    ck_assert_int_eq(drain(&r, T0, out, 8), 6);
    f.t_ns = T0;
    frame_eq(&out[0], &f, 0);
    for (int k = 0; k < 5; ++k) {
        ufm_can_frame_t g = ref_random_frame(published[k], 0x000, 8, T0);
        frame_eq(&out[1 + k], &g, 1 + k);
    }
    ufm_can_fault_stats_t fs = rig_close(&r);
    ck_assert_uint_eq(fs.flood, 5);
    ck_assert_uint_eq(fs.in, 1);
    ck_assert_uint_eq(fs.out, 6);
    /* The same with another id: flood_id, up to 0x7FF, and 64 frames at most. */
    rig_open(&r, "flood=64,flood_id=0x7FF,seed=1234567");
    send_all(&r, &f, 1);
    ufm_can_frame_t many[80];
    ck_assert_int_eq(drain(&r, T0, many, 80), 65);
    ck_assert_uint_eq(many[64].id, 0x7FF);
    ufm_can_frame_t g = ref_random_frame(published[0], 0x7FF, 8, T0);
    frame_eq(&many[1], &g, 1);
    rig_close(&r);
}
END_TEST

/* ---- one fault at a time, against the reference draws ------------------------------------- */

enum { NF = 300 };

/* loss=P,burst=B: a draw per frame outside a burst, none inside; a hit drops B frames. */
START_TEST(test_loss_draws)
{
    static const struct { const char *spec; double p; unsigned burst; uint64_t seed; } cases[] = {
        {"loss=0.3,seed=77", 0.3, 1, 77}, {"loss=0.1,burst=4,seed=5", 0.1, 4, 5}, {"loss=1", 1.0, 1, 1},
        {"loss=0,burst=1000", 0.0, 1000, 1}};
    for (size_t c = 0; c < sizeof cases / sizeof *cases; ++c) {
        ufm_can_frame_t in[NF], out[NF], want[NF];
        for (int i = 0; i < NF; ++i)
            in[i] = tagged(i, 8);
        rig_t r;
        rig_open(&r, cases[c].spec);
        send_all(&r, in, NF);
        int n = drain(&r, T0 + NF * MS, out, NF);
        ref_t g = {cases[c].seed};
        unsigned left = 0;
        int m = 0;
        uint64_t lost = 0, events = 0;
        for (int i = 0; i < NF; ++i) {
            if (left > 0) {
                left--, lost++;
                continue;
            }
            if (ref_chance(&g, cases[c].p)) {
                events++, lost++;
                left = cases[c].burst - 1;
                continue;
            }
            want[m] = in[i];
            want[m].t_ns = T0 + (int64_t)i * MS;
            m++;
        }
        ck_assert_int_eq(n, m);
        for (int k = 0; k < n; ++k)
            frame_eq(&out[k], &want[k], k);
        ufm_can_fault_stats_t fs = rig_close(&r);
        ck_assert_uint_eq(fs.lost, lost);
        ck_assert_uint_eq(fs.loss_events, events);
        ck_assert_uint_eq(fs.in, NF);
        ck_assert_uint_eq(fs.out, (uint64_t)m);
    }
}
END_TEST

/* corrupt=P: a draw per frame; a hit takes one more draw r and XORs byte r % dlc with
 * 1 + (r >> 8) % 255 (never 0); a frame of no data is left alone and not counted. */
START_TEST(test_corrupt_draws)
{
    ufm_can_frame_t in[NF], out[NF];
    for (int i = 0; i < NF; ++i)
        in[i] = tagged(i, (uint8_t)(i % 9));
    rig_t r;
    rig_open(&r, "corrupt=0.4,seed=31");
    send_all(&r, in, NF);
    ck_assert_int_eq(drain(&r, T0 + NF * MS, out, NF), NF);
    ref_t g = {31};
    uint64_t corrupted = 0;
    for (int i = 0; i < NF; ++i) {
        ufm_can_frame_t w = in[i];
        w.t_ns = T0 + (int64_t)i * MS;
        if (ref_chance(&g, 0.4) && w.dlc > 0) {
            uint64_t x = ref_next(&g);
            w.data[x % w.dlc] ^= (uint8_t)(1u + (x >> 8) % 255u);
            corrupted++;
        }
        frame_eq(&out[i], &w, i);
    }
    ck_assert_uint_gt(corrupted, 80);
    ufm_can_fault_stats_t fs = rig_close(&r);
    ck_assert_uint_eq(fs.corrupted, corrupted);
}
END_TEST

/* counter=P: a draw per frame, and on a hit one more r whatever the frame; a protocol frame of
 * 8 bytes gets counter + 1 + r % 15 (mod 16: never its own), its CRC resealed where the DBC has
 * one, so that it still decodes; any other frame is left alone and not counted. */
typedef ufm_can_status_t (*decode_counter_fn)(const ufm_can_frame_t *f, uint8_t *counter);
#define DECODER(msg, type)                                                                   \
    static ufm_can_status_t counter_of_##msg(const ufm_can_frame_t *f, uint8_t *c)           \
    {                                                                                        \
        type m;                                                                              \
        return ufm_can_decode_##msg(f, &m, c);                                               \
    }
DECODER(torque, ufm_msg_torque_t)
DECODER(joints, ufm_msg_joints_t)
DECODER(strain, ufm_msg_strain_t)
DECODER(carrier_pose, ufm_msg_carrier_pose_t)
DECODER(carrier_rate, ufm_msg_carrier_rate_t)
DECODER(ctrl_status, ufm_msg_ctrl_status_t)
DECODER(plant_status, ufm_msg_plant_status_t)

static const ufm_msg_torque_t tq = {{1.5, -2.0}, UFM_TORQUE_MODE_RUN};
static const ufm_msg_joints_t jo = {{0.3, -0.2}, 3};
static const ufm_msg_strain_t sg = {{1e-5, -2e-5}, 3};
static const ufm_msg_carrier_pose_t cp = {1.0, -0.5, 0.1, 0};
static const ufm_msg_carrier_rate_t cr = {0.2, 0.1, 0.01, 0};
static const ufm_msg_ctrl_status_t cs = {1, 2, 0, 5, 1234};
static const ufm_msg_plant_status_t ps = {1, 0, 0, 12.5};

/* The k-th protocol message above with counter c. */
static void encode_k(int k, uint8_t c, ufm_can_frame_t *f)
{
    switch (k) {
    case 0: ufm_can_encode_torque(&tq, c, f); break;
    case 1: ufm_can_encode_joints(&jo, c, f); break;
    case 2: ufm_can_encode_strain(&sg, c, f); break;
    case 3: ufm_can_encode_carrier_pose(&cp, c, f); break;
    case 4: ufm_can_encode_carrier_rate(&cr, c, f); break;
    case 5: ufm_can_encode_ctrl_status(&cs, c, f); break;
    default: ufm_can_encode_plant_status(&ps, c, f); break;
    }
}

START_TEST(test_counter_draws)
{
    enum { K = 7, REPS = 20 };
    ufm_can_frame_t proto[K];
    for (int k = 0; k < K; ++k)
        encode_k(k, 0, &proto[k]);
    static const decode_counter_fn dec[K] = {counter_of_torque, counter_of_joints, counter_of_strain,
                                             counter_of_carrier_pose, counter_of_carrier_rate,
                                             counter_of_ctrl_status, counter_of_plant_status};
    /* per repetition: the 7 protocol frames with counter rep % 16, one non-protocol frame and
     * one protocol id with 7 bytes (neither can be rewritten) */
    enum { NPER = K + 2, NT = REPS * NPER };
    ufm_can_frame_t in[NT], out[NT];
    uint8_t sent_counter[NT];
    for (int rep = 0; rep < REPS; ++rep) {
        for (int k = 0; k < K; ++k) {
            const uint8_t c = (uint8_t)(rep % 16);
            ufm_can_frame_t f;
            encode_k(k, c, &f);
            in[rep * NPER + k] = f;
            sent_counter[rep * NPER + k] = c;
        }
        in[rep * NPER + K] = tagged(rep, 8);
        in[rep * NPER + K + 1] = proto[rep % K];
        in[rep * NPER + K + 1].dlc = 7;
        in[rep * NPER + K + 1].data[7] = 0; /* a frame carries dlc bytes */
    }
    rig_t r;
    rig_open(&r, "counter=0.7,seed=3");
    send_all(&r, in, NT);
    ck_assert_int_eq(drain(&r, T0 + NT * MS, out, NT), NT);
    ref_t g = {3};
    uint64_t rewritten = 0;
    for (int i = 0; i < NT; ++i) {
        const int k = i % NPER;
        const int hit = ref_chance(&g, 0.7);
        const unsigned add = hit ? 1u + (unsigned)(ref_next(&g) % 15u) : 0u;
        if (k < K) {
            uint8_t c = 0xFF;
            ck_assert_msg(dec[k](&out[i], &c) == UFM_CAN_OK, "frame %d (id %03x) no longer decodes", i, out[i].id);
            ck_assert_msg(c == ((sent_counter[i] + add) & 15u), "frame %d (id %03x): counter %u, want %u", i,
                          out[i].id, c, (sent_counter[i] + add) & 15u);
            /* and nothing else changed: the frame is the message encoded with that counter */
            ufm_can_frame_t w;
            encode_k(k, (uint8_t)c, &w);
            ck_assert_msg(memcmp(w.data, out[i].data, 8) == 0, "frame %d (id %03x): bytes beyond the counter changed", i,
                          out[i].id);
            rewritten += hit;
        } else {
            ufm_can_frame_t w = in[i];
            w.t_ns = T0 + (int64_t)i * MS;
            frame_eq(&out[i], &w, i);
        }
    }
    ck_assert_uint_gt(rewritten, 60);
    ufm_can_fault_stats_t fs = rig_close(&r);
    ck_assert_uint_eq(fs.counter_corrupted, rewritten);
}
END_TEST

/* delay_ms=D,jitter_ms=J: a draw u per frame when J > 0; the frame is due at its arrival (its
 * stamp) + D + (2u - 1) J, never before it, never before the frame ahead; it is not handed out a
 * nanosecond earlier, and its t_ns moves by the delay drawn. delayed counts delays > 0. */
START_TEST(test_delay_draws)
{
    static const struct { const char *spec; double d_ms, j_ms; uint64_t seed; } cases[] = {
        {"delay_ms=2,jitter_ms=1.5,seed=41", 2, 1.5, 41}, {"delay_ms=0.5,jitter_ms=2,seed=8", 0.5, 2, 8},
        {"delay_ms=3", 3, 0, 1}, {"jitter_ms=0.25,seed=99", 0, 0.25, 99}};
    enum { N = 60 };
    for (size_t c = 0; c < sizeof cases / sizeof *cases; ++c) {
        ufm_can_frame_t in[N];
        int64_t due[N], stamp[N], last = 0;
        ref_t g = {cases[c].seed};
        uint64_t delayed = 0;
        for (int i = 0; i < N; ++i) {
            in[i] = tagged(i, 4);
            int64_t d = (int64_t)(cases[c].d_ms * MS);
            if (cases[c].j_ms > 0)
                d += (int64_t)((ref_u(&g) * 2.0 - 1.0) * (double)(int64_t)(cases[c].j_ms * MS));
            if (d < 0)
                d = 0;
            delayed += d > 0;
            stamp[i] = T0 + (int64_t)i * MS + d;
            due[i] = stamp[i] > last ? stamp[i] : last;
            last = due[i];
        }
        rig_t r;
        rig_open(&r, cases[c].spec);
        send_all(&r, in, N);
        /* step the receiver's clock to each due time: nothing at due - 1 ns, the frame at due */
        int got = 0;
        for (int i = 0; i < N; ++i) {
            ufm_can_frame_t out[N];
            if (i == 0 || due[i] > due[i - 1])
                ck_assert_int_eq(drain(&r, due[i] - 1, out, N), 0);
            int n = drain(&r, due[i], out, N);
            for (int k = 0; k < n; ++k) {
                ufm_can_frame_t w = in[got];
                w.t_ns = stamp[got];
                ck_assert_int_eq(due[got], due[i]);
                frame_eq(&out[k], &w, got);
                got++;
            }
        }
        ck_assert_int_eq(got, N);
        ufm_can_fault_stats_t fs = rig_close(&r);
        ck_assert_uint_eq(fs.delayed, delayed);
    }
}
END_TEST

/* unknown=P: a draw per frame; a hit draws ids (r & 0x7FF) until one the protocol does not
 * use, then dlc r % 9, then the payload, and inserts that frame before the frame, due with it. */
static int is_protocol(uint32_t id)
{
    return id == 0x080 || id == 0x110 || id == 0x120 || id == 0x130 || id == 0x131 || id == 0x701 || id == 0x702;
}

START_TEST(test_unknown_draws)
{
    ufm_can_frame_t in[NF], out[2 * NF];
    for (int i = 0; i < NF; ++i)
        in[i] = tagged(i, 6);
    rig_t r;
    rig_open(&r, "unknown=0.5,delay_ms=1,seed=2024");
    send_all(&r, in, NF);
    int n = drain(&r, T0 + (NF + 1) * MS, out, 2 * NF);
    ref_t g = {2024};
    int m = 0;
    uint64_t inserted = 0;
    for (int i = 0; i < NF; ++i) {
        const int64_t t = T0 + (int64_t)(i + 1) * MS;
        if (ref_chance(&g, 0.5)) {
            uint32_t id;
            do
                id = (uint32_t)(ref_next(&g) & 0x7FF);
            while (is_protocol(id));
            const uint8_t dlc = (uint8_t)(ref_next(&g) % 9u);
            ufm_can_frame_t u = ref_random_frame(ref_next(&g), id, dlc, t);
            ck_assert_int_lt(m, n);
            frame_eq(&out[m], &u, m);
            m++, inserted++;
        }
        ufm_can_frame_t w = in[i];
        w.t_ns = t;
        ck_assert_int_lt(m, n);
        frame_eq(&out[m], &w, m);
        m++;
    }
    ck_assert_int_eq(n, m);
    ck_assert_uint_gt(inserted, 100);
    ufm_can_fault_stats_t fs = rig_close(&r);
    ck_assert_uint_eq(fs.unknown, inserted);
    /* over 20000 inserts every id is drawn: none of them is one the protocol uses */
    rig_open(&r, "unknown=1,seed=9");
    int seen[2048] = {0};
    for (int chunk = 0; chunk < 20; ++chunk) {
        for (int i = 0; i < 1000; ++i) {
            r.ca.now_ns = T0 + (int64_t)(chunk * 1000 + i) * 1000;
            ufm_can_frame_t f = tagged(i, 1);
            ck_assert_int_eq(ufm_can_bus_send(r.tx, &f), UFM_BUS_OK);
        }
        ufm_can_frame_t o[2000];
        const int k = drain(&r, r.ca.now_ns, o, 2000);
        ck_assert_int_eq(k, 2000);
        for (int i = 0; i < k; i += 2) {
            ck_assert_msg(!is_protocol(o[i].id), "inserted id %03x is the protocol's", o[i].id);
            seen[o[i].id] = 1;
        }
    }
    int distinct = 0;
    for (int id = 0; id < 2048; ++id)
        distinct += seen[id];
    ck_assert_int_eq(distinct, 2048 - 7); /* every other id */
    rig_close(&r);
}
END_TEST

/* dup=P then reorder=Q: a dup draw per frame, then a reorder draw when no frame is held; a
 * reordered frame (with its copy) is handed out right after the next frame (and its copy). */
START_TEST(test_dup_reorder_draws)
{
    ufm_can_frame_t in[NF], out[3 * NF], want[3 * NF];
    for (int i = 0; i < NF; ++i)
        in[i] = tagged(i, 8);
    rig_t r;
    rig_open(&r, "dup=0.2,reorder=0.25,hold_ms=1000,seed=12");
    send_all(&r, in, NF);
    int n = drain(&r, T0 + NF * MS, out, 3 * NF);
    ref_t g = {12};
    int m = 0, held = -1, held_dup = 0;
    uint64_t dups = 0, reordered = 0;
    for (int i = 0; i < NF; ++i) {
        ufm_can_frame_t w = in[i];
        w.t_ns = T0 + (int64_t)i * MS;
        const int dup = ref_chance(&g, 0.2);
        if (held < 0 && ref_chance(&g, 0.25)) {
            held = i, held_dup = dup;
            dups += dup;
            continue;
        }
        want[m++] = w;
        if (dup)
            want[m++] = w, dups++;
        if (held >= 0) {
            ufm_can_frame_t h = in[held];
            h.t_ns = T0 + (int64_t)held * MS;
            want[m++] = h;
            if (held_dup)
                want[m++] = h;
            held = -1;
            reordered++;
        }
    }
    ck_assert_int_eq(n, m); /* a frame still held at the end is not out yet (hold_ms=1000) */
    for (int k = 0; k < n; ++k)
        frame_eq(&out[k], &want[k], k);
    ck_assert_uint_gt(reordered, 30);
    ck_assert_uint_gt(dups, 30);
    ufm_can_fault_stats_t fs = rig_close(&r);
    ck_assert_uint_eq(fs.duplicated, dups);
    ck_assert_uint_eq(fs.reordered, reordered);
    ck_assert_uint_eq(fs.out, (uint64_t)m);
}
END_TEST

/* A held frame with no successor is released in place at its arrival + hold_ms, not counted as
 * reordered; the next frame is held again (reorder=1). */
START_TEST(test_hold_times_out)
{
    static const struct { const char *spec; int64_t hold; } cases[] = {{"reorder=1,hold_ms=3", 3 * MS},
                                                                        {"reorder=1", 10 * MS},
                                                                        {"reorder=1,hold_ms=0", 0}};
    for (size_t c = 0; c < sizeof cases / sizeof *cases; ++c) {
        rig_t r;
        rig_open(&r, cases[c].spec);
        ufm_can_frame_t in[2] = {tagged(0, 2), tagged(1, 2)}, out[4];
        send_all(&r, in, 1); /* at T0 */
        if (cases[c].hold > 0)
            ck_assert_int_eq(drain(&r, T0 + cases[c].hold - 1, out, 4), 0);
        ck_assert_int_eq(drain(&r, T0 + cases[c].hold, out, 4), 1);
        in[0].t_ns = T0;
        frame_eq(&out[0], &in[0], 0);
        ufm_can_fault_stats_t fs;
        ck_assert_int_eq(ufm_can_fault_stats(r.rx, &fs), 0);
        ck_assert_uint_eq(fs.reordered, 0);
        /* the next one is held too, and a third frame releases it after itself */
        r.ca.now_ns = T0 + cases[c].hold + MS;
        ck_assert_int_eq(ufm_can_bus_send(r.tx, &in[1]), UFM_BUS_OK);
        ufm_can_frame_t third = tagged(2, 2);
        r.ca.now_ns += 100;
        ck_assert_int_eq(ufm_can_bus_send(r.tx, &third), UFM_BUS_OK);
        ck_assert_int_eq(drain(&r, r.ca.now_ns, out, 4), 2);
        ck_assert_uint_eq(out[0].data[0], 2);
        ck_assert_uint_eq(out[1].data[0], 1);
        fs = rig_close(&r);
        ck_assert_uint_eq(fs.reordered, 1);
    }
}
END_TEST

/* More delayed frames than the queue holds: the wrapper stops reading (queue_full), drops
 * nothing, and hands every frame out in order once they are due. */
START_TEST(test_queue_back_pressure)
{
    enum { N = 2500 };
    static ufm_can_frame_t in[N], out[N];
    for (int i = 0; i < N; ++i)
        in[i] = tagged(i, 2);
    rig_t r;
    rig_open(&r, "delay_ms=5000");
    for (int i = 0; i < N; ++i) { /* all within 1 s: the arrival is each frame's stamp */
        r.ca.now_ns = T0 + (int64_t)i * 100000;
        ck_assert_int_eq(ufm_can_bus_send(r.tx, &in[i]), UFM_BUS_OK);
    }
    ck_assert_int_eq(drain(&r, T0 + 300 * MS, out, N), 0);
    ufm_can_fault_stats_t fs;
    ck_assert_int_eq(ufm_can_fault_stats(r.rx, &fs), 0);
    ck_assert_uint_eq(fs.queue_full, 1);
    ck_assert_uint_lt(fs.in, N);
    ck_assert_uint_ge(fs.in, 1024 - 72);
    int got = 0;
    for (int64_t t = T0 + 5000LL * MS; got < N; t += 10 * MS) {
        int n = drain(&r, t, out + got, N - got);
        ck_assert_int_le(t, T0 + 20000LL * MS);
        got += n;
    }
    for (int i = 0; i < N; ++i)
        ck_assert_uint_eq(out[i].data[0] | (out[i].data[1] << 8), (unsigned)i);
    fs = rig_close(&r);
    ck_assert_uint_eq(fs.in, N);
    ck_assert_uint_eq(fs.out, N);
    ck_assert_uint_gt(fs.queue_full, 1);
}
END_TEST

/* ---- the parameter list -------------------------------------------------------------------- */

START_TEST(test_params_edges)
{
    static const char *good[] = {"", "loss=0", "loss=1", "counter=1", "corrupt=1", "unknown=1", "dup=1",
                                 "reorder=1", "burst=1", "burst=1000", "flood=0", "flood=64", "flood_id=0",
                                 "flood_id=0x7FF", "flood_id=2047", "delay_ms=0", "delay_ms=10000",
                                 "jitter_ms=10000", "hold_ms=0", "hold_ms=10000", "seed=0",
                                 "seed=0xFFFFFFFFFFFFFFFF", "seed=+3", "loss=0.5,burst=2,seed=3"};
    static const char *bad[] = {"loss=1.0001", "loss=-0.1", "counter=2", "corrupt=-1", "unknown=1.5",
                                "dup=1.0000001", "reorder=2", "burst=0", "burst=1001", "burst=1.5",
                                "flood=65", "flood=2.5", "flood=-1", "flood_id=0x800", "flood_id=",
                                "flood_id=1x", "delay_ms=10000.5", "jitter_ms=-1", "hold_ms=-0.1",
                                "hold_ms=10001", "seed=", "seed=1x", "seed=-1", "seed=0x1FFFFFFFFFFFFFFFF",
                                "flood_id=99999999999999999999999", "loss=1e-999", "loss=0.1\xff",
                                "loss=0.1, dup=0.1",
                                "zzz=1", "aaa=1", "seeds=1", "loss", "loss=", "loss=nan", "loss=1e999"};
    char err[256];
    ufm_can_mem_t *w = ufm_can_mem_create(4, err, sizeof err);
    ufm_vclock_t vc;
    ufm_vclock_init(&vc, 0);
    for (size_t i = 0; i < sizeof good / sizeof *good; ++i) {
        ufm_can_bus_t *b = NULL;
        ck_assert_int_eq(ufm_can_bus_open_mem(w, &vc.base, "m", NULL, 0, &b, err, sizeof err), UFM_BUS_OK);
        ck_assert_msg(ufm_can_bus_wrap_fault(good[i], &vc.base, &b, err, sizeof err) == UFM_BUS_OK, "'%s': %s",
                      good[i], err);
        ck_assert_str_eq(ufm_can_bus_name(b), "fault:m");
        ufm_can_bus_close(b);
    }
    for (size_t i = 0; i < sizeof bad / sizeof *bad; ++i) {
        ufm_can_bus_t *b = NULL, *inner;
        ck_assert_int_eq(ufm_can_bus_open_mem(w, &vc.base, "m", NULL, 0, &b, err, sizeof err), UFM_BUS_OK);
        inner = b;
        err[0] = '\0';
        ck_assert_msg(ufm_can_bus_wrap_fault(bad[i], &vc.base, &b, err, sizeof err) == UFM_BUS_E_SPEC, "'%s' taken",
                      bad[i]);
        ck_assert_ptr_eq(b, inner); /* left as it was */
        ck_assert_msg(strstr(err, "fault:") == err, "'%s': '%s'", bad[i], err);
        ufm_can_bus_close(b);
    }
    /* an errno left over from before does not refuse a good value */
    {
        ufm_can_bus_t *b = NULL;
        ck_assert_int_eq(ufm_can_bus_open_mem(w, &vc.base, "m", NULL, 0, &b, err, sizeof err), UFM_BUS_OK);
        errno = ERANGE;
        ck_assert_msg(ufm_can_bus_wrap_fault("loss=0.1,delay_ms=2", &vc.base, &b, err, sizeof err) == UFM_BUS_OK, "%s", err);
        ufm_can_bus_close(b);
    }
    /* the messages name the value and the ranges, or the unknown key */
    ufm_can_bus_t *b = NULL;
    ck_assert_int_eq(ufm_can_bus_open_mem(w, &vc.base, "m", NULL, 0, &b, err, sizeof err), UFM_BUS_OK);
    ck_assert_int_eq(ufm_can_bus_wrap_fault("dup=3", &vc.base, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_ptr_nonnull(strstr(err, "'3' for dup"));
    ck_assert_ptr_nonnull(strstr(err, "probabilities 0..1"));
    ck_assert_ptr_nonnull(strstr(err, "flood 0..64"));
    ck_assert_int_eq(ufm_can_bus_wrap_fault("zzz=1", &vc.base, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_ptr_nonnull(strstr(err, "unknown parameter 'zzz'"));
    ck_assert_int_eq(ufm_can_bus_wrap_fault("loss", &vc.base, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_ptr_nonnull(strstr(err, "'loss' is not key=value"));
    /* 255 characters of parameters are fine, 256 are not */
    char longp[300];
    memset(longp, 0, sizeof longp);
    strcpy(longp, "seed=");
    memset(longp + 5, '0', 249);
    strcat(longp, "7");
    ck_assert_uint_eq(strlen(longp), 255);
    ck_assert_msg(ufm_can_bus_wrap_fault(longp, &vc.base, &b, err, sizeof err) == UFM_BUS_OK, "%s", err);
    ufm_can_bus_close(b);
    ck_assert_int_eq(ufm_can_bus_open_mem(w, &vc.base, "m", NULL, 0, &b, err, sizeof err), UFM_BUS_OK);
    strcat(longp, "0");
    ck_assert_int_eq(ufm_can_bus_wrap_fault(longp, &vc.base, &b, err, sizeof err), UFM_BUS_E_SPEC);
    ck_assert_ptr_nonnull(strstr(err, "longer than 255"));
    /* the fault counters of a handle that is not a fault: one */
    ufm_can_fault_stats_t fs;
    memset(&fs, 0xFF, sizeof fs);
    ck_assert_int_eq(ufm_can_fault_stats(b, &fs), -1);
    ck_assert_uint_eq(fs.in + fs.out + fs.lost + fs.queue_full, 0);
    ck_assert_int_eq(ufm_can_fault_stats(NULL, NULL), -1);
    ufm_can_bus_close(b);
    ufm_can_mem_destroy(w);
}
END_TEST

/* A seed of 0 and one given in hex are the generator's start; the default is seed 1. */
START_TEST(test_seed_forms)
{
    static const struct { const char *spec; uint64_t seed; } cases[] = {
        {"flood=2", 1}, {"flood=2,seed=0", 0}, {"flood=2,seed=0x10", 16}, {"flood=2,seed=18446744073709551615", UINT64_MAX}};
    for (size_t c = 0; c < sizeof cases / sizeof *cases; ++c) {
        rig_t r;
        rig_open(&r, cases[c].spec);
        ufm_can_frame_t f = tagged(0, 1), out[3];
        send_all(&r, &f, 1);
        ck_assert_int_eq(drain(&r, T0, out, 3), 3);
        ref_t g = {cases[c].seed};
        for (int k = 1; k < 3; ++k) {
            ufm_can_frame_t want = ref_random_frame(ref_next(&g), 0, 8, T0);
            frame_eq(&out[k], &want, k);
        }
        rig_close(&r);
    }
}
END_TEST

/* The inner transport's error comes through (here the wire's outage, reported once), and the
 * wrapper goes on after it; its counters can be read without a destination. */
START_TEST(test_inner_error_passes)
{
    rig_t r;
    rig_open(&r, "delay_ms=1");
    ck_assert_int_eq(ufm_can_mem_outage(r.w, T0 + 5 * MS, T0 + 6 * MS), 0);
    ufm_can_frame_t f = tagged(1, 2), out[4];
    send_all(&r, &f, 1);
    r.cb.now_ns = T0 + 5 * MS + 10;
    ufm_can_frame_t g;
    ck_assert_int_eq(ufm_can_bus_recv(r.rx, &g, 0), UFM_BUS_E_DOWN);
    ck_assert_int_eq(drain(&r, T0 + 7 * MS, out, 4), 1); /* the frame read before the outage */
    f.t_ns = T0 + MS;
    frame_eq(&out[0], &f, 0);
    ck_assert_int_eq(ufm_can_fault_stats(r.rx, NULL), 0);
    rig_close(&r);
}
END_TEST

/* The most one inner frame can add to the queue - an unknown frame, itself and its copy, the
 * held frame it releases and that one's copy, a flood of 64 - still fits when the wrapper stops
 * reading for back-pressure: with every fault at its worst and the queue filling up, every
 * frame comes out, none dropped for room. */
START_TEST(test_worst_frame_fits)
{
    enum { N = 200, PER = 1 + 1 + 1 + 64 };
    rig_t r;
    rig_open(&r, "delay_ms=100,flood=64,unknown=1,dup=1,reorder=1,hold_ms=10000");
    for (int i = 0; i < N; ++i) {
        r.ca.now_ns = T0 + (int64_t)i * 1000000;
        ufm_can_frame_t f = tagged(i, 2);
        ck_assert_int_eq(ufm_can_bus_send(r.tx, &f), UFM_BUS_OK);
    }
    static ufm_can_frame_t out[N * PER + 16];
    int got = 0;
    for (int64_t t = T0; t <= T0 + 30000LL * MS && got < N * PER; t += MS)
        got += drain(&r, t, out + got, N * PER + 16 - got);
    ufm_can_fault_stats_t fs = rig_close(&r);
    ck_assert_int_eq(got, N * PER);
    ck_assert_uint_gt(fs.queue_full, 0);
    ck_assert_uint_eq(fs.in, N);
    ck_assert_uint_eq(fs.reordered, N / 2);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("can_fault_model");
    TCase *tc = tcase_create("draws");
    tcase_add_test(tc, test_generator_is_splitmix64);
    tcase_add_test(tc, test_loss_draws);
    tcase_add_test(tc, test_corrupt_draws);
    tcase_add_test(tc, test_counter_draws);
    tcase_add_test(tc, test_delay_draws);
    tcase_add_test(tc, test_unknown_draws);
    tcase_add_test(tc, test_dup_reorder_draws);
    tcase_add_test(tc, test_hold_times_out);
    tcase_add_test(tc, test_queue_back_pressure);
    tcase_add_test(tc, test_params_edges);
    tcase_add_test(tc, test_seed_forms);
    tcase_add_test(tc, test_inner_error_passes);
    tcase_add_test(tc, test_worst_frame_fits);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_ENV, CK_FORK_GETENV);
}
