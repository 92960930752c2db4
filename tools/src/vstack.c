/* vstack: the controller node and the plant node in real-time mode, in one process, on virtual
 * clocks and an in-memory CAN bus (ufm/clock.h, ufm/can_mem.h): the deadline policy, the
 * watchdogs, the brakes, the echo, an interface outage and a dead or restarted peer run exactly
 * as in the two processes, and the same flags give the same events at the same cycles on every
 * run, whatever the machine does meanwhile.
 *
 *   vstack --config FILE --out DIR [--model amm|bullet] [--law NAME] [--duration S]
 *          [--controller-duration S] [--max-misses N] [--phase-us U] [--plant-start S]
 *          [--inject-stall C:P[:N]]            controller: from cycle C, N cycles busy P periods
 *          [--plant-stall S:P[:N[:E]]]         plant: from step S, N stalls of P periods, every E
 *          [--preempt NODE:AT:MS]...           NODE (controller|plant|both) off the CPU at AT s for MS ms
 *          [--outage AT:S]...                  the bus down at AT s for S seconds
 *          [--kill NODE:AT[:RESTART]]...       NODE killed (no last frames) at AT s, started again at RESTART s
 *          [--controller-faults K=V,...] [--plant-faults K=V,...]   faults on that node's receive
 *                                              (the parameters of a fault: spec, ufm/can_fault.h)
 *
 * Times AT are seconds from the controller's start on the virtual clocks; the plant starts
 * --plant-start seconds after it (0.2 s, as tools/run_stack.py starts the processes), and the
 * controller's releases lie --phase-us after the plant's. Each node's telemetry
 * goes to DIR/<node>.lcmlog (a restarted node's to DIR/<node>.<n>.lcmlog) through LCM's file
 * provider, every record kept; every frame on the wire to DIR/bus.log in candump's log format,
 * in the order of its time on the senders' clocks (what tools/replay reads), and the
 * configuration to DIR/config.ini; the last line on stdout is a JSON summary.
 *
 * Scheduling: each node's cycle runs whole, at its wake-up; the node that wakes first runs next
 * (the plant first on a tie). A frame carries its sender's time and reaches the other node only
 * once that node's clock has passed it, so causality holds though the cycles run one by one.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "ctl_config.h"
#include "ctl_node.h"
#include "plant_node.h"
#include "ufm/can_fault.h"
#include "ufm/can_mem.h"
#include "ufm/clock.h"
#include "ufm/telemetry.h"

#define T0_NS 1000000000LL /* the virtual clocks start at 1 s: 0 means "never" to the watchdogs */
#define MAX_EVENTS 16

enum { CTL = 0, PLANT = 1, N_NODES = 2 };
static const char *const node_name[N_NODES] = {"controller", "plant"};

typedef struct {
    int node;          /* CTL, PLANT, or N_NODES for both */
    double at, len;    /* [s] */
    double restart;    /* kill: [s], < 0 none */
} timed_t;

typedef struct {
    const char *config, *out;
    int model, law;
    double duration, ctl_duration;
    int max_misses;
    double phase_us;
    double plant_start;  /* [s] after the controller, as tools/run_stack.py starts them */
    const char *faults[2]; /* fault parameters on each node's receive (ufm/can_fault.h), or NULL */
    ufm_ctl_node_opts_t ctl;
    ufm_plant_node_opts_t plant;
    timed_t preempt[MAX_EVENTS], outage[MAX_EVENTS], kill[MAX_EVENTS];
    int n_preempt, n_outage, n_kill;
} opts_t;

typedef struct {
    ufm_vclock_t vc;
    ufm_can_bus_t *bus;
    ufm_tel_t *tel;
    ufm_ctl_node_t *ctl;
    ufm_plant_node_t *plant;
    int alive, done, incarnation;
    long long cycles;
} slot_t;

static void usage(FILE *to)
{
    fprintf(to, "usage: vstack --config FILE --out DIR [--model amm|bullet] [--law NAME] [--duration S]\n"
                "              [--controller-duration S] [--max-misses N] [--phase-us U] [--plant-start S]\n"
                "              [--inject-stall C:P[:N]] [--plant-stall S:P[:N[:E]]]\n"
                "              [--preempt controller|plant|both:AT:MS]... [--outage AT:S]...\n"
                "              [--kill controller|plant:AT[:RESTART]]...\n"
                "              [--controller-faults K=V,...] [--plant-faults K=V,...]\n");
}

static int parse_node(const char *s, size_t n, int both_ok)
{
    if (n == 10 && strncmp(s, "controller", n) == 0)
        return CTL;
    if (n == 5 && strncmp(s, "plant", n) == 0)
        return PLANT;
    if (both_ok && n == 4 && strncmp(s, "both", n) == 0)
        return N_NODES;
    return -1;
}

/* "NODE:A:B[:C]" or "A:B" into t; -1 with a message. */
static int parse_timed(const char *flag, const char *arg, int with_node, int both_ok, timed_t *t)
{
    const char *rest = arg;
    t->node = N_NODES;
    t->restart = -1.0;
    if (with_node) {
        const char *colon = strchr(arg, ':');
        t->node = colon ? parse_node(arg, (size_t)(colon - arg), both_ok) : -1;
        if (t->node < 0) {
            fprintf(stderr, "vstack: %s '%s': name the node (controller, plant%s) first\n", flag, arg,
                    both_ok ? " or both" : "");
            return -1;
        }
        rest = colon + 1;
    }
    char tail = 0;
    int n = sscanf(rest, "%lf:%lf%c", &t->at, &t->len, &tail);
    const int kill = strcmp(flag, "--kill") == 0;
    if (kill) {
        n = sscanf(rest, "%lf%c%lf%c", &t->at, &tail, &t->restart, &tail);
        if (n == 1 || (n == 3 && t->restart > t->at))
            return t->at >= 0 ? 0 : -1;
        fprintf(stderr, "vstack: --kill needs NODE:AT[:RESTART] with RESTART > AT, got '%s'\n", arg);
        return -1;
    }
    if (n != 2 || !(t->at >= 0) || !(t->len > 0) || !isfinite(t->at) || !isfinite(t->len)) {
        fprintf(stderr, "vstack: %s needs %sAT:LENGTH with AT >= 0 and LENGTH > 0, got '%s'\n", flag,
                with_node ? "NODE:" : "", arg);
        return -1;
    }
    return 0;
}

static int parse_positive(const char *flag, const char *arg, double *v)
{
    char *end = NULL;
    *v = strtod(arg, &end);
    if (!*arg || *end || !(*v > 0) || !isfinite(*v)) {
        fprintf(stderr, "vstack: %s needs a number > 0, got '%s'\n", flag, arg);
        return -1;
    }
    return 0;
}

static int parse_cli(int argc, char **argv, opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->model = o->law = -1;
    o->max_misses = 10;
    o->phase_us = 300.0;
    o->plant_start = 0.2;
    ufm_ctl_node_opts_default(&o->ctl);
    ufm_plant_node_opts_default(&o->plant);
    static const struct option opts[] = {
        {"config", required_argument, 0, 'c'},      {"out", required_argument, 0, 'o'},
        {"model", required_argument, 0, 'M'},       {"law", required_argument, 0, 'w'},
        {"duration", required_argument, 0, 'd'},    {"controller-duration", required_argument, 0, 'D'},
        {"max-misses", required_argument, 0, 'm'},  {"phase-us", required_argument, 0, 'p'},
        {"inject-stall", required_argument, 0, 's'}, {"plant-stall", required_argument, 0, 'S'},
        {"preempt", required_argument, 0, 'P'},     {"outage", required_argument, 0, 'O'},
        {"kill", required_argument, 0, 'k'},        {"plant-start", required_argument, 0, 'T'},
        {"controller-faults", required_argument, 0, 'F'}, {"plant-faults", required_argument, 0, 'G'},
        {"help", no_argument, 0, 'h'},
        {0, 0, 0, 0}};
    for (int c; (c = getopt_long(argc, argv, "h", opts, NULL)) != -1;) {
        char tail = 0;
        switch (c) {
        case 'c': o->config = optarg; break;
        case 'o': o->out = optarg; break;
        case 'M':
            if (ufm_plant_model_parse(optarg, &o->model) != 0) {
                fprintf(stderr, "vstack: --model '%s': use bullet or amm\n", optarg);
                return 2;
            }
            break;
        case 'w':
            if ((o->law = ufm_ctl_law_parse(optarg)) < 0) {
                fprintf(stderr, "vstack: --law '%s': use ANFSMC, NFTSMC, IFTSMC, NFSMC or CTPD\n", optarg);
                return 2;
            }
            break;
        case 'd':
            if (parse_positive("--duration", optarg, &o->duration))
                return 2;
            break;
        case 'D':
            if (parse_positive("--controller-duration", optarg, &o->ctl_duration))
                return 2;
            break;
        case 'm':
            o->max_misses = atoi(optarg);
            if (o->max_misses < 1) {
                fprintf(stderr, "vstack: --max-misses needs a positive integer\n");
                return 2;
            }
            break;
        case 'p':
            if (sscanf(optarg, "%lf%c", &o->phase_us, &tail) != 1 || !(o->phase_us >= 0)) {
                fprintf(stderr, "vstack: --phase-us needs microseconds >= 0\n");
                return 2;
            }
            break;
        case 'F': o->faults[CTL] = optarg; break;
        case 'G': o->faults[PLANT] = optarg; break;
        case 'T':
            if (sscanf(optarg, "%lf%c", &o->plant_start, &tail) != 1 || !(o->plant_start >= 0)) {
                fprintf(stderr, "vstack: --plant-start needs seconds >= 0\n");
                return 2;
            }
            break;
        case 's':
            o->ctl.stall_count = 1;
            if (sscanf(optarg, "%ld:%lf:%ld%c", &o->ctl.stall_cycle, &o->ctl.stall_periods, &o->ctl.stall_count,
                       &tail) < 2 || o->ctl.stall_cycle < 0 || !(o->ctl.stall_periods > 0) || o->ctl.stall_count < 1) {
                fprintf(stderr, "vstack: --inject-stall needs CYCLE:PERIODS[:COUNT], got '%s'\n", optarg);
                return 2;
            }
            break;
        case 'S': {
            const int n = sscanf(optarg, "%lld:%lf:%lld:%lld%c", &o->plant.stall_step, &o->plant.stall_periods,
                                 &o->plant.stall_count, &o->plant.stall_every, &tail);
            if (n < 2 || n > 4 || o->plant.stall_step < 0 || !(o->plant.stall_periods > 0) ||
                o->plant.stall_count < 1 || o->plant.stall_every < 1) {
                fprintf(stderr, "vstack: --plant-stall needs STEP:PERIODS[:COUNT[:EVERY]], got '%s'\n", optarg);
                return 2;
            }
            break;
        }
        case 'P':
        case 'O':
        case 'k': {
            int *n = c == 'P' ? &o->n_preempt : c == 'O' ? &o->n_outage : &o->n_kill;
            timed_t *t = c == 'P' ? o->preempt : c == 'O' ? o->outage : o->kill;
            const char *flag = c == 'P' ? "--preempt" : c == 'O' ? "--outage" : "--kill";
            if (*n >= MAX_EVENTS) {
                fprintf(stderr, "vstack: at most %d of %s\n", MAX_EVENTS, flag);
                return 2;
            }
            if (parse_timed(flag, optarg, c != 'O', c == 'P', &t[*n]))
                return 2;
            if (c == 'P')
                t[*n].len *= 1e-3;
            ++*n;
            break;
        }
        case 'h': usage(stdout); return 1;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc) {
        fprintf(stderr, "vstack: unexpected argument '%s'\n", argv[optind]);
        return 2;
    }
    if (!o->config || !o->out) {
        fprintf(stderr, "vstack: --config FILE and --out DIR are required\n");
        usage(stderr);
        return 2;
    }
    o->ctl.max_misses = o->max_misses;
    o->ctl.duration = o->ctl_duration > 0 ? o->ctl_duration : o->duration > 0 ? o->duration : -1.0;
    o->plant.duration = o->duration > 0 ? o->duration : -1.0;
    return 0;
}

static int64_t ns_of(double s) { return T0_NS + (int64_t)llround(s * 1e9); }

typedef struct {
    const opts_t *o;
    ufm_ctl_config_t ctl_cfg;
    ufm_plant_config_t plant_cfg;
    ufm_plant_process_t plant_proc;
    ufm_can_mem_t *wire;
    slot_t slot[N_NODES];
    int64_t period_ns;
    ufm_vclock_t rec_vc;   /* the recorder's clock: behind every node's next wake-up */
    ufm_can_bus_t *rec;    /* a handle on the wire that only listens */
    FILE *bus_log;
} vstack_t;

/* Start node i (again) at its clock's present time: bus handle, telemetry file, node. */
static int start_node(vstack_t *s, int i, char *err, size_t len)
{
    slot_t *sl = &s->slot[i];
    /* No id filter, as the processes: the mailbox counts every frame that is not the node's. */
    if (ufm_can_bus_open_mem(s->wire, &sl->vc.base, "mem0", NULL, 0, &sl->bus, err, len) != UFM_BUS_OK)
        return -1;
    if (s->o->faults[i] && ufm_can_bus_wrap_fault(s->o->faults[i], &sl->vc.base, &sl->bus, err, len) != UFM_BUS_OK)
        return -1;
    char url[4200];
    if (sl->incarnation == 0)
        snprintf(url, sizeof url, "file://%s/%s.lcmlog?mode=w", s->o->out, node_name[i]);
    else
        snprintf(url, sizeof url, "file://%s/%s.%d.lcmlog?mode=w", s->o->out, node_name[i], sl->incarnation);
    const int slots = i == CTL ? s->ctl_cfg.proc.telemetry_slots : s->plant_proc.telemetry_slots;
    sl->tel = ufm_tel_start(node_name[i], url, (size_t)slots, err, len);
    if (!sl->tel)
        return -1;
    ufm_tel_wait_when_full(sl->tel, 1);
    const int64_t now = ufm_clock_now(&sl->vc.base);
    if (i == CTL) {
        sl->ctl = ufm_ctl_node_create(&s->ctl_cfg, &s->o->ctl, sl->bus, sl->tel, &sl->vc.base, err, len);
        if (!sl->ctl)
            return -1;
        ufm_ctl_node_start(sl->ctl, now + s->period_ns + (int64_t)llround(s->o->phase_us * 1e3));
    } else {
        sl->plant = ufm_plant_node_create(&s->plant_cfg, &s->plant_proc, &s->o->plant, sl->bus, sl->tel,
                                          &sl->vc.base, err, len);
        if (!sl->plant)
            return -1;
        ufm_plant_node_start(sl->plant, now + s->period_ns);
    }
    sl->alive = 1;
    sl->incarnation++;
    return 0;
}

/* Node i ends: finished (its last frames and events), or killed (nothing more). */
static void stop_node(vstack_t *s, int i, int killed, int failed)
{
    slot_t *sl = &s->slot[i];
    if (!sl->alive)
        return;
    if (i == CTL) {
        if (!killed)
            ufm_ctl_node_finish(sl->ctl, 0);
        ufm_ctl_node_destroy(sl->ctl);
        sl->ctl = NULL;
    } else {
        if (!killed)
            ufm_plant_node_finish(sl->plant, failed);
        ufm_plant_node_destroy(sl->plant);
        sl->plant = NULL;
    }
    ufm_tel_stop(sl->tel);
    sl->tel = NULL;
    ufm_can_bus_close(sl->bus);
    sl->bus = NULL;
    sl->alive = 0;
}

static int64_t next_wake(const slot_t *sl, int i)
{
    const int64_t rel = i == CTL ? ufm_ctl_node_next_release(sl->ctl) : ufm_plant_node_next_release(sl->plant);
    return ufm_vclock_wake(&sl->vc, rel);
}

/* The kill or restart of node i due at or before t, if any: its time, or INT64_MAX. */
static int64_t next_kill(const vstack_t *s, int i, int *restart, int *k_out)
{
    int64_t best = INT64_MAX;
    if (s->slot[i].incarnation == 0 && !s->slot[i].done) { /* the first start */
        *restart = 1;
        *k_out = -1;
        return i == PLANT ? ns_of(s->o->plant_start) : T0_NS;
    }
    for (int k = 0; k < s->o->n_kill; ++k) {
        const timed_t *t = &s->o->kill[k];
        if (t->node != i)
            continue;
        const int64_t at = ns_of(t->at), re = t->restart >= 0 ? ns_of(t->restart) : INT64_MAX;
        if (s->slot[i].alive && at >= s->slot[i].vc.now_ns && at < best) {
            best = at;
            *restart = 0;
            *k_out = k;
        } else if (!s->slot[i].alive && !s->slot[i].done && re < best && re >= s->slot[i].vc.now_ns) {
            best = re;
            *restart = 1;
            *k_out = k;
        }
    }
    return best;
}

/* The frames sent before @p upto [ns] into the bus log. A node's cycle runs whole at its
 * wake-up, so a frame stamped before the earliest next wake-up is final: nothing sent later can
 * come before it. */
static void record_until(vstack_t *s, int64_t upto)
{
    if (upto > s->rec_vc.now_ns)
        s->rec_vc.now_ns = upto - 1;
    ufm_can_frame_t f;
    char line[96];
    while (ufm_can_bus_recv(s->rec, &f, 0) == UFM_BUS_OK)
        if (ufm_can_log_format(&f, "mem0", line, sizeof line) > 0)
            fprintf(s->bus_log, "%s\n", line);
}

static int run(vstack_t *s, char *err, size_t len)
{
    const opts_t *o = s->o;
    for (int k = 0; k < o->n_outage; ++k)
        if (ufm_can_mem_outage(s->wire, ns_of(o->outage[k].at), ns_of(o->outage[k].at + o->outage[k].len)) != 0) {
            snprintf(err, len, "--outage %g:%g overlaps another", o->outage[k].at, o->outage[k].len);
            return -1;
        }
    for (int i = 0; i < N_NODES; ++i) {
        ufm_vclock_init(&s->slot[i].vc, T0_NS);
        for (int k = 0; k < o->n_preempt; ++k)
            if ((o->preempt[k].node == i || o->preempt[k].node == N_NODES) &&
                ufm_vclock_preempt(&s->slot[i].vc, ns_of(o->preempt[k].at), (int64_t)llround(o->preempt[k].len * 1e9))) {
                snprintf(err, len, "--preempt at %g s overlaps another of the %s (or more than %d)", o->preempt[k].at,
                         node_name[i], UFM_VCLOCK_MAX_PREEMPT);
                return -1;
            }
    }
    /* However the nodes fare, the run ends a second of virtual time after the plant's duration. */
    const double plant_s = o->plant.duration > 0 ? o->plant.duration : s->plant_cfg.scenario.duration;
    const int64_t t_end = ns_of(o->plant_start + plant_s + 1.0);
    volatile sig_atomic_t stop = 0;
    for (;;) {
        int who = -1;
        int64_t when = INT64_MAX;
        for (int i = PLANT; i >= CTL; --i) /* the plant first on a tie */
            if (s->slot[i].alive && next_wake(&s->slot[i], i) < when) {
                when = next_wake(&s->slot[i], i);
                who = i;
            }
        /* A kill or restart due before the next wake-up happens first. */
        for (int i = 0; i < N_NODES; ++i) {
            int restart = 0, k = -1;
            const int64_t at = next_kill(s, i, &restart, &k);
            if (at <= when && at < t_end) {
                s->slot[i].vc.now_ns = at;
                if (restart) {
                    if (start_node(s, i, err, len))
                        return -1;
                } else {
                    stop_node(s, i, 1, 0);
                    if (k >= 0 && o->kill[k].restart < 0)
                        s->slot[i].done = 1;
                }
                who = -2;
                break;
            }
        }
        if (who == -2)
            continue;
        if (who < 0 && (s->slot[CTL].incarnation == 0 || s->slot[PLANT].incarnation == 0))
            continue;
        record_until(s, when);
        if (who < 0 || when >= t_end)
            break;
        slot_t *sl = &s->slot[who];
        sl->cycles++;
        if (who == CTL) {
            if (ufm_ctl_node_cycle(sl->ctl, &stop) != UFM_NODE_GO) {
                stop_node(s, CTL, 0, 0);
                sl->done = 1;
            }
        } else {
            const ufm_node_status_t st = ufm_plant_node_cycle(sl->plant, &stop);
            if (st != UFM_NODE_GO) {
                stop_node(s, PLANT, 0, st == UFM_NODE_ERROR || st == UFM_NODE_LOST);
                sl->done = 1;
            }
        }
    }
    for (int i = 0; i < N_NODES; ++i)
        stop_node(s, i, 0, 0);
    record_until(s, INT64_MAX);
    return 0;
}

/* DIR/config.ini (a copy of --config) and DIR/bus.log, opened: a run folder as tools/run leaves. */
static int open_records(vstack_t *s, char *err, size_t len)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/config.ini", s->o->out);
    FILE *in = fopen(s->o->config, "r"), *out = in ? fopen(path, "w") : NULL;
    int ok = in && out;
    char buf[8192];
    for (size_t n; ok && (n = fread(buf, 1, sizeof buf, in)) > 0;)
        ok = fwrite(buf, 1, n, out) == n;
    if (in)
        fclose(in);
    if (out && fclose(out) != 0)
        ok = 0;
    if (ok) {
        snprintf(path, sizeof path, "%s/bus.log", s->o->out);
        s->bus_log = fopen(path, "w");
    }
    if (!ok || !s->bus_log) {
        snprintf(err, len, "cannot write %.400s: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

static int close_records(vstack_t *s)
{
    const int r = s->bus_log ? fclose(s->bus_log) : 0;
    s->bus_log = NULL;
    return r;
}

int main(int argc, char **argv)
{
    static opts_t o;
    int r = parse_cli(argc, argv, &o);
    if (r)
        return r == 1 ? 0 : 2;
    static vstack_t s;
    s.o = &o;
    char err[512];
    if (ufm_ctl_config_load(o.config, &s.ctl_cfg, err, sizeof err) != UFM_CFG_OK ||
        ufm_plant_config_load(o.config, &s.plant_cfg, err, sizeof err) != UFM_CFG_OK ||
        ufm_plant_process_load(o.config, &s.plant_proc, err, sizeof err) != UFM_CFG_OK) {
        fprintf(stderr, "vstack: %s\n", err);
        return 2;
    }
    if (o.law >= 0) {
        s.ctl_cfg.ctl.law = o.law;
        if (ufm_ctl_params_validate(&s.ctl_cfg.ctl, err, sizeof err) != UFM_CTL_OK) {
            fprintf(stderr, "vstack: --law: %s\n", err);
            return 2;
        }
    }
    if (o.model >= 0)
        s.plant_cfg.plant.model = o.model;
    if (fabs(s.ctl_cfg.ctl.dt * s.plant_proc.rate_hz - 1.0) > 1e-9) {
        fprintf(stderr, "vstack: the controller's dt and the plant's rate_hz differ in %s\n", o.config);
        return 2;
    }
    s.period_ns = (int64_t)llround(s.ctl_cfg.ctl.dt * 1e9);
    if (mkdir(o.out, 0755) != 0 && errno != EEXIST) {
        fprintf(stderr, "vstack: cannot make %s: %s\n", o.out, strerror(errno));
        return 2;
    }
    static char out_abs[4096];
    if (!realpath(o.out, out_abs)) {
        fprintf(stderr, "vstack: %s: %s\n", o.out, strerror(errno));
        return 2;
    }
    o.out = out_abs; /* LCM's file provider takes an absolute path */
    if (open_records(&s, err, sizeof err) != 0) {
        fprintf(stderr, "vstack: %s\n", err);
        close_records(&s);
        return 2;
    }
    s.wire = ufm_can_mem_create(4096, err, sizeof err);
    ufm_vclock_init(&s.rec_vc, T0_NS);
    if (!s.wire || ufm_can_bus_open_mem(s.wire, &s.rec_vc.base, "mem0", NULL, 0, &s.rec, err, sizeof err) != UFM_BUS_OK ||
        run(&s, err, sizeof err) != 0) {
        fprintf(stderr, "vstack: %s\n", err);
        for (int i = 0; i < N_NODES; ++i)
            stop_node(&s, i, 1, 0);
        ufm_can_bus_close(s.rec);
        ufm_can_mem_destroy(s.wire);
        close_records(&s);
        return 1;
    }
    ufm_can_bus_close(s.rec);
    ufm_can_mem_destroy(s.wire);
    if (close_records(&s) != 0) {
        fprintf(stderr, "vstack: cannot write %s/bus.log: %s\n", o.out, strerror(errno));
        return 1;
    }
    printf("{\"vstack\": \"%s\", \"controller_cycles\": %lld, \"plant_cycles\": %lld, \"controller_starts\": %d, "
           "\"plant_starts\": %d}\n",
           o.out, s.slot[CTL].cycles, s.slot[PLANT].cycles, s.slot[CTL].incarnation, s.slot[PLANT].incarnation);
    return 0;
}
