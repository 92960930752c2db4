/* can_wire_bus: the bus of a "wire:" transport. It runs classic CAN at a stated bit rate between
 * the nodes on it (ufm/can_wire.h: bit stuffing, arbitration by identifier, a queue per node,
 * error frames, bus-off) in real time. A node's request is queued when it arrives (its kernel
 * stamp); a frame is put on the bus when it ends on the wire, stamped with that end, as a CAN
 * controller stamps a received frame. tools/run starts it for a wire: run (docs/can-transport.md).
 *
 *   can_wire_bus --can wire:<bitrate>[:<group>:<port>] [--trace FILE] [--error-rate P]
 *                [--error-id ID] [--seed S] [--priority P] [--cpu C] [--duration S]
 *
 * --error-rate P: each frame that goes on the wire (of identifier --error-id only, if given) is
 * hit by an error at its middle with probability P. An error frame follows, then the frame again;
 * its node's transmit error counter rises by 8. Above 255 the node is bus-off: its queue is
 * dropped and its requests refused from then on.
 * --trace FILE: one CSV row per frame and error: what, node, id, dlc, bits, queued, start, end,
 * and when this process put it on the bus (later than its end by its own wake-up latency) [ns,
 * CLOCK_REALTIME].
 * stderr at the end: the frames, and per node sent, errors, dropped, bus-off; the bus's load and
 * the longest wait in a queue.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ufm/can_bus.h"
#include "ufm/can_wire.h"
#include "ufm/rt.h"

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

typedef struct {
    const char *spec, *trace;
    double error_rate, duration;
    long error_id; /* -1: any */
    uint64_t seed;
    int priority, cpu;
} opts_t;

typedef struct {
    ufm_can_wire_t w;
    ufm_can_bus_t *port;
    uint32_t sender[UFM_CAN_WIRE_NODES]; /* the node ids behind the queues */
    int n_nodes;
    uint64_t refused_nodes, refused_bus_off, refused_full, frames;
    int64_t longest_wait, last_start, t0;
    int decided;  /* an error was drawn for the frame on the wire since last_start */
    uint64_t rng;
    FILE *trace;
    const opts_t *o;
} bus_t;

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

/* splitmix64: the error draws, seeded */
static double uniform(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return (double)((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
}

static void usage(FILE *to)
{
    fprintf(to, "usage: can_wire_bus --can wire:<bitrate>[:<group>:<port>] [--trace FILE] [--error-rate P]\n"
                "                    [--error-id ID] [--seed S] [--priority P] [--cpu C] [--duration S]\n");
}

static int parse_cli(int argc, char **argv, opts_t *o)
{
    *o = (opts_t){.error_id = -1, .seed = 1, .cpu = -1, .duration = -1.0};
    static const struct option opts[] = {
        {"can", required_argument, 0, 'c'},      {"trace", required_argument, 0, 't'},
        {"error-rate", required_argument, 0, 'e'}, {"error-id", required_argument, 0, 'i'},
        {"seed", required_argument, 0, 's'},     {"priority", required_argument, 0, 'p'},
        {"cpu", required_argument, 0, 'u'},      {"duration", required_argument, 0, 'd'},
        {"help", no_argument, 0, 'h'},           {0, 0, 0, 0}};
    for (int c; (c = getopt_long(argc, argv, "c:t:e:i:s:p:u:d:h", opts, NULL)) != -1;) {
        char *end = NULL;
        errno = 0;
        switch (c) {
        case 'c': o->spec = optarg; break;
        case 't': o->trace = optarg; break;
        case 'e': o->error_rate = strtod(optarg, &end); break;
        case 'i': o->error_id = strtol(optarg, &end, 0); break;
        case 's': o->seed = strtoull(optarg, &end, 0); break;
        case 'p': o->priority = (int)strtol(optarg, &end, 10); break;
        case 'u': o->cpu = (int)strtol(optarg, &end, 10); break;
        case 'd': o->duration = strtod(optarg, &end); break;
        case 'h': usage(stdout); return 1;
        default: usage(stderr); return 2;
        }
        if (end && (*end || end == optarg || errno)) {
            fprintf(stderr, "can_wire_bus: '%s' is not a number\n", optarg);
            return 2;
        }
    }
    const char *bad = !o->spec                                          ? "--can wire:<bitrate> is required"
                      : !(o->error_rate >= 0 && o->error_rate <= 1)     ? "--error-rate needs a probability 0..1"
                      : o->error_id < -1 || o->error_id > 0x7FF         ? "--error-id needs an 11-bit identifier"
                      : o->priority < 0 || o->priority > 99             ? "--priority needs 0..99"
                      : optind != argc                                  ? "unexpected argument"
                                                                        : NULL;
    if (bad) {
        fprintf(stderr, "can_wire_bus: %s\n", bad);
        usage(stderr);
        return 2;
    }
    return 0;
}

/* The queue of node @p sender, taken on first sight; -1 when all are taken. */
static int queue_of(bus_t *b, uint32_t sender)
{
    for (int i = 0; i < b->n_nodes; ++i)
        if (b->sender[i] == sender)
            return i;
    if (b->n_nodes == UFM_CAN_WIRE_NODES)
        return -1;
    b->sender[b->n_nodes] = sender;
    return b->n_nodes++;
}

static void trace_row(bus_t *b, const char *what, int node, const ufm_can_frame_t *f, int64_t queued, int64_t start,
                      int64_t end, int64_t put)
{
    if (b->trace)
        fprintf(b->trace, "%s,%d,%u,%u,%d,%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 "\n", what, node, f->id, f->dlc,
                ufm_can_frame_bits(f), queued, start, end, put);
}

/* Every request waiting, into its node's queue at its arrival; the first waits up to @p timeout_ns. */
static void take_requests(bus_t *b, int64_t timeout_ns)
{
    ufm_can_frame_t f;
    uint32_t sender;
    for (int64_t wait = timeout_ns; ufm_can_wire_port_take(b->port, &f, &sender, wait) == UFM_BUS_OK; wait = 0) {
        const int q = queue_of(b, sender);
        if (q < 0) {
            if (b->refused_nodes++ == 0)
                fprintf(stderr, "can_wire_bus: more than %d nodes: the others' frames are refused\n", UFM_CAN_WIRE_NODES);
            continue;
        }
        const ufm_can_wire_node_t *n = &b->w.node[q];
        const int64_t last = n->len ? n->ready[(n->head + n->len - 1) % UFM_CAN_WIRE_QUEUE] : 0;
        const int r = ufm_can_wire_queue(&b->w, q, &f, f.t_ns > last ? f.t_ns : last);
        b->refused_bus_off += r == -2;
        b->refused_full += r == -1;
    }
}

/* The frame on the wire: an error drawn for it once; its end, or INT64_MAX when none is queued. */
static int64_t frame_on_wire(bus_t *b)
{
    ufm_can_wire_tx_t on;
    while (ufm_can_wire_on_wire(&b->w, &on)) {
        if (on.start_ns != b->last_start) {
            b->last_start = on.start_ns;
            b->decided = 0;
        }
        if (b->decided || b->o->error_rate <= 0 || (b->o->error_id >= 0 && (long)on.f.id != b->o->error_id))
            return on.end_ns;
        b->decided = 1;
        if (uniform(&b->rng) >= b->o->error_rate)
            return on.end_ns;
        const int64_t at = on.start_ns + (on.end_ns - on.start_ns) / 2;
        ufm_can_wire_error(&b->w, at);
        trace_row(b, "error", on.node, &on.f, on.queued_ns, on.start_ns, at, 0);
    }
    return INT64_MAX;
}

/* The frames that have ended by now, onto the bus. The requests that came meanwhile are taken
 * before each arbitration: one stamped before the bus went idle takes part in it, though this
 * process woke late. */
static void deliver(bus_t *b)
{
    ufm_can_wire_tx_t tx;
    for (;;) {
        take_requests(b, 0);
        frame_on_wire(b);
        if (!ufm_can_wire_next(&b->w, now_ns(), &tx))
            break;
        tx.f.t_ns = tx.end_ns;
        const int64_t put = now_ns(); /* before the send: no node has the frame earlier */
        ufm_can_wire_port_put(b->port, &tx.f, b->sender[tx.node]);
        trace_row(b, "frame", tx.node, &tx.f, tx.queued_ns, tx.start_ns, tx.end_ns, put);
        if (tx.start_ns - tx.queued_ns > b->longest_wait)
            b->longest_wait = tx.start_ns - tx.queued_ns;
        b->frames++;
    }
}

static void summary(const bus_t *b)
{
    const double span = (double)(now_ns() - b->t0);
    fprintf(stderr, "can_wire_bus: %" PRIu64 " frames at %ld bit/s, bus load %.1f %%, longest wait in a queue %.0f us\n",
            b->frames, b->w.bitrate, span > 0 ? 100.0 * (double)b->w.busy_ns / span : 0.0, (double)b->longest_wait * 1e-3);
    for (int i = 0; i < b->n_nodes; ++i) {
        const ufm_can_wire_node_t *n = &b->w.node[i];
        fprintf(stderr, "can_wire_bus: node %d: %" PRIu64 " sent, %" PRIu64 " errors, %" PRIu64 " dropped%s\n", i, n->sent,
                n->errors, n->dropped, n->bus_off ? ", bus-off" : "");
    }
    if (b->refused_nodes || b->refused_bus_off || b->refused_full)
        fprintf(stderr, "can_wire_bus: refused: %" PRIu64 " of nodes beyond %d, %" PRIu64 " of bus-off nodes, %" PRIu64
                        " with a full queue\n", b->refused_nodes, UFM_CAN_WIRE_NODES, b->refused_bus_off, b->refused_full);
}

int main(int argc, char **argv)
{
    static opts_t o;
    int r = parse_cli(argc, argv, &o);
    if (r)
        return r == 1 ? 0 : 2;
    static bus_t b;
    b.o = &o;
    b.rng = o.seed;
    b.last_start = -1;
    char err[256];
    long bitrate = 0;
    if (ufm_can_wire_port_open(o.spec, &b.port, &bitrate, err, sizeof err) != UFM_BUS_OK) {
        fprintf(stderr, "can_wire_bus: %s\n", err);
        return 2;
    }
    if (o.trace && !(b.trace = fopen(o.trace, "w"))) {
        fprintf(stderr, "can_wire_bus: cannot write %s: %s\n", o.trace, strerror(errno));
        ufm_can_bus_close(b.port);
        return 2;
    }
    if (b.trace)
        fprintf(b.trace, "what,node,id,dlc,bits,queued_ns,start_ns,end_ns,put_ns\n");
    const ufm_rt_request_t req = {o.priority, o.cpu, 0};
    char warn[512] = "";
    if (o.priority > 0 || o.cpu >= 0)
        ufm_rt_setup(&req, warn, sizeof warn);
    if (*warn)
        fprintf(stderr, "can_wire_bus: %s", warn);
    struct sigaction sa = {.sa_handler = on_signal};
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    b.t0 = now_ns();
    ufm_can_wire_init(&b.w, bitrate, b.t0);
    const int64_t end = o.duration > 0 ? b.t0 + (int64_t)(o.duration * 1e9) : INT64_MAX;
    while (!stop && now_ns() < end) {
        take_requests(&b, 0);
        const int64_t due = frame_on_wire(&b), left = due == INT64_MAX ? 100000000 : due - now_ns();
        if (left > 0)
            take_requests(&b, left < 100000000 ? left : 100000000);
        deliver(&b);
    }
    summary(&b);
    if (b.trace)
        fclose(b.trace);
    ufm_can_bus_close(b.port);
    return 0;
}
