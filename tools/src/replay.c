/* ctl_replay: a recorded bus log through the controller node offline, cycle by cycle as the
 * controller saw it, each torque command it computes compared with the logged one, bit for bit.
 * tools/replay runs it on a run folder (docs/replay.md).
 *
 *   ctl_replay --config FILE --log BUS.LOG (--lockstep | --realtime) [--law NAME] [--out CSV]
 *              [--schedule-out FILE] [--schedule-in FILE] [--guard-us U] [--lcmlog FILE]
 *
 * The node is the controller process's own (ctl_node.h) on a virtual clock and an in-memory bus
 * (ufm/can_mem.h); a second node on its own bus tries the cycles whose input the log leaves open.
 *
 * Lockstep: a cycle is the frames up to the next command with a new counter (a repeated counter
 * answers a re-sent set, within the same cycle). Every input is known: every command is
 * determined.
 * Real time: command k is cycle c_k of the controller's release grid, c_k from the gaps between
 * commands (a CtrlStatus frame's cycle number checks it every 100 cycles). The frames logged
 * between commands k-1 and k reached the controller before it sent k; those logged before its
 * release (the run's earliest send phase on the grid, less --guard-us) were drained in cycle k.
 * A frame logged later may have come after the drain and be the next cycle's: the command is
 * undetermined, each split is tried on the second node, and the one that gives the logged command
 * is taken (or, if none does, all drained). An ambiguous gap (a skipped release or not) is tried
 * both ways the same way. --schedule-out writes the cycles and splits taken; --schedule-in
 * replays exactly those (another configuration on the same data).
 *
 * stdout: one JSON line; --out: one CSV row per logged command.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl_config.h"
#include "ctl_node.h"
#include "ufm/can_bus.h"
#include "ufm/can_mem.h"
#include "ufm/can_protocol.h"
#include "ufm/clock.h"
#include "ufm/telemetry.h"

#define MAX_TRIALS 64
#define MAX_SENT 16 /* frames one cycle may send: the command, a re-sent one, a status */
#define MAX_BACKTRACK 100000
/* The nodes: FINAL replays what the search found (its telemetry is the replay's), SEARCH and
 * TRIAL search, N_SNAP more keep the states the search may come back to. Each of the first
 * three has its own wire. */
enum { FINAL = 0, SEARCH = 1, TRIAL = 2, N_WIRES = 3, N_SNAP = 64, SNAP0 = 3, N_NODES = SNAP0 + N_SNAP };

typedef struct {
    ufm_can_frame_t f;
    int ctl;     /* sent by the controller: TorqueCmd or CtrlStatus */
    size_t line; /* its place in the file */
} rec_t;

typedef struct {
    rec_t *r;
    size_t n, cap;
    size_t unreadable, not_classic; /* lines that are no frame; error, remote, FD or extended frames */
} busl_t;

/* One logged command and what the replay made of it. */
typedef struct {
    size_t at;          /* its index in the log */
    long long cycle;    /* the controller's cycle */
    size_t lo, hi;      /* the frames logged since the command before: [lo, hi) */
    size_t split;       /* the first `split` controller-bound ones were drained in its cycle */
    int end;            /* the END command of the controller's finish */
    int determined, identical, sent;
    ufm_can_frame_t ours;
} cmd_t;

typedef struct {
    const char *config, *log, *law, *out, *sched_in, *sched_out, *lcmlog;
    int lockstep; /* 1, 0, or -1: not said */
    double guard_us;
} opts_t;

typedef struct {
    ufm_ctl_config_t cfg;
    ufm_ctl_node_opts_t nopt;
    ufm_vclock_t vc;
    ufm_can_mem_t *wire[N_WIRES];
    ufm_can_bus_t *peer[N_WIRES], *bus[N_WIRES];
    ufm_tel_t *tel[2];         /* FINAL's, and /dev/null for the others */
    ufm_ctl_node_t *node[N_NODES];
    int64_t period;
} rp_t;

static volatile sig_atomic_t no_stop;

static void usage(FILE *to)
{
    fprintf(to, "usage: ctl_replay --config FILE --log BUS.LOG (--lockstep | --realtime) [--law NAME]\n"
                "                  [--out CSV] [--schedule-out FILE] [--schedule-in FILE] [--guard-us U]\n"
                "                  [--lcmlog FILE]\n");
}

/* ---- the log ------------------------------------------------------------------------------ */

static int by_time(const void *a, const void *b)
{
    const rec_t *x = a, *y = b;
    if (x->f.t_ns != y->f.t_ns)
        return x->f.t_ns < y->f.t_ns ? -1 : 1;
    return x->line < y->line ? -1 : x->line > y->line;
}

static int read_log(const char *path, busl_t *L)
{
    FILE *in = fopen(path, "r");
    if (!in) {
        fprintf(stderr, "ctl_replay: cannot read %s: %s\n", path, strerror(errno));
        return -1;
    }
    char line[512];
    ufm_can_frame_t f;
    while (fgets(line, sizeof line, in)) {
        const ufm_can_log_kind_t r = ufm_can_log_parse(line, &f);
        if (r == UFM_CAN_LOG_NONE) {
            L->unreadable += strspn(line, " \t\r\n") != strlen(line);
            continue;
        }
        if (r == UFM_CAN_LOG_OTHER) {
            L->not_classic++;
            continue;
        }
        if (L->n == L->cap) {
            L->cap = L->cap ? 2 * L->cap : 4096;
            rec_t *r2 = realloc(L->r, L->cap * sizeof *r2);
            if (!r2) {
                fclose(in);
                fprintf(stderr, "ctl_replay: out of memory\n");
                return -1;
            }
            L->r = r2;
        }
        L->r[L->n] = (rec_t){f, f.id == UFM_CAN_ID_TORQUE_CMD || f.id == UFM_CAN_ID_CTRL_STATUS, L->n};
        L->n++;
    }
    fclose(in);
    /* In the order of the stamps, the file's order among equal ones: a recorder on the loopback
     * bus may read two nodes' datagrams in another order than they were stamped (a sensor frame
     * the controller answered, read after the answer). */
    qsort(L->r, L->n, sizeof *L->r, by_time);
    return 0;
}

static int is_cmd(const rec_t *r) { return r->f.id == UFM_CAN_ID_TORQUE_CMD; }

static int cmd_of(const ufm_can_frame_t *f, ufm_msg_torque_t *m, uint8_t *ctr)
{
    return ufm_can_decode_torque(f, m, ctr) == UFM_CAN_OK;
}

static int same_frame(const ufm_can_frame_t *a, const ufm_can_frame_t *b)
{
    return a->id == b->id && a->dlc == b->dlc && memcmp(a->data, b->data, a->dlc) == 0;
}

/* ---- the node on its bus ------------------------------------------------------------------ */

static int rp_open(rp_t *rp, const opts_t *o, char *err, size_t len)
{
    for (int i = 0; i < N_WIRES; ++i) {
        rp->wire[i] = ufm_can_mem_create(4096, err, len);
        if (!rp->wire[i] ||
            ufm_can_bus_open_mem(rp->wire[i], &rp->vc.base, "replay", NULL, 0, &rp->peer[i], err, len) != UFM_BUS_OK ||
            ufm_can_bus_open_mem(rp->wire[i], &rp->vc.base, "replay", NULL, 0, &rp->bus[i], err, len) != UFM_BUS_OK)
            return -1;
    }
    for (int i = 0; i < 2; ++i) {
        char url[4200];
        snprintf(url, sizeof url, "file://%s?mode=w", i == 0 && o->lcmlog ? o->lcmlog : "/dev/null");
        rp->tel[i] = ufm_tel_start("controller", url, (size_t)rp->cfg.proc.telemetry_slots, err, len);
        if (!rp->tel[i])
            return -1;
        ufm_tel_wait_when_full(rp->tel[i], i == 0);
    }
    for (int i = 0; i < N_NODES; ++i) {
        rp->node[i] = ufm_ctl_node_create(&rp->cfg, &rp->nopt, rp->bus[i < N_WIRES ? i : TRIAL], rp->tel[i != FINAL],
                                          &rp->vc.base, err, len);
        if (!rp->node[i])
            return -1;
    }
    return 0;
}

static void rp_close(rp_t *rp)
{
    for (int i = 0; i < N_NODES; ++i)
        ufm_ctl_node_destroy(rp->node[i]);
    for (int i = 0; i < 2; ++i)
        ufm_tel_stop(rp->tel[i]);
    for (int i = 0; i < N_WIRES; ++i) {
        ufm_can_bus_close(rp->bus[i]);
        ufm_can_bus_close(rp->peer[i]);
        ufm_can_mem_destroy(rp->wire[i]);
    }
}

/* The controller-bound frames of L->r[lo, hi) into node i's bus, up to @p n of them. */
static void inject(rp_t *rp, int i, const busl_t *L, size_t lo, size_t hi, size_t n)
{
    for (size_t k = lo; k < hi && n > 0; ++k)
        if (!L->r[k].ctl) {
            ufm_can_frame_t f = L->r[k].f;
            ufm_can_bus_send(rp->peer[i], &f);
            --n;
        }
}

/* What node i sent since the last call. */
static int collect(rp_t *rp, int i, ufm_can_frame_t out[MAX_SENT])
{
    int n = 0;
    ufm_can_frame_t f;
    while (ufm_can_bus_recv(rp->peer[i], &f, 0) == UFM_BUS_OK)
        if (n < MAX_SENT)
            out[n++] = f;
    return n;
}

/* The first TorqueCmd among sent[], or NULL. */
static const ufm_can_frame_t *first_cmd(const ufm_can_frame_t *sent, int n)
{
    for (int k = 0; k < n; ++k)
        if (sent[k].id == UFM_CAN_ID_TORQUE_CMD)
            return &sent[k];
    return NULL;
}

/* ---- real time: the cycles and the splits ------------------------------------------------- */

static size_t count_ctl_bound(const busl_t *L, size_t lo, size_t hi)
{
    size_t n = 0;
    for (size_t k = lo; k < hi; ++k)
        n += !L->r[k].ctl;
    return n;
}

/* The release grid's phase [ns of the log's clock]: the earliest send on it, from the commands
 * a period after the one before and before the next (a cycle that neither overran nor followed
 * an overrun), each placed on the grid of the first command. */
static int64_t grid_phase(const busl_t *L, const cmd_t *c, size_t n, int64_t period)
{
    const int64_t t0 = L->r[c[0].at].f.t_ns;
    int64_t lowest = 0;
    for (size_t k = 1; k + 1 < n; ++k) {
        const int64_t t = L->r[c[k].at].f.t_ns;
        const int64_t before = t - L->r[c[k - 1].at].f.t_ns, after = L->r[c[k + 1].at].f.t_ns - t;
        if (llabs(before - period) > period / 4 || llabs(after - period) > period / 4)
            continue;
        const int64_t d = t - t0, x = d - (int64_t)llround((double)d / (double)period) * period;
        if (x < lowest)
            lowest = x;
    }
    return t0 + lowest - 1000; /* a microsecond before: the log's resolution */
}

/* The cycle a CtrlStatus frame after command k names (every 100 cycles), or -1. */
static long long status_cycle(const busl_t *L, const cmd_t *c, size_t n, size_t k)
{
    const size_t end = k + 1 < n ? c[k + 1].at : L->n;
    for (size_t j = c[k].at + 1; j < end; ++j) {
        ufm_msg_ctrl_status_t st;
        uint8_t ctr;
        if (L->r[j].f.id == UFM_CAN_ID_CTRL_STATUS && ufm_can_decode_ctrl_status(&L->r[j].f, &st, &ctr) == UFM_CAN_OK)
            return st.cycle;
    }
    return -1;
}

/* Of the controller-bound frames [lo, hi), the leading ones logged before @p release less
 * @p guard: surely drained in that release's cycle. */
static size_t surely_drained(const busl_t *L, size_t lo, size_t hi, int64_t release, int64_t guard)
{
    size_t n = 0;
    for (size_t j = lo; j < hi; ++j) {
        if (L->r[j].ctl)
            continue;
        if (L->r[j].f.t_ns >= release - guard)
            break;
        n++;
    }
    return n;
}

/* Node i's clock to command k's wake-up: its release, or just past it after skipped releases
 * (the skip policy resumes at the latest past release: ufm_period_wait). */
static void to_release(rp_t *rp, long long prev_cycle, long long cycle, int64_t phi)
{
    const int64_t release = phi + cycle * rp->period;
    if (cycle > prev_cycle + 1)
        rp->vc.now_ns = release + 1;
    else if (rp->vc.now_ns < release - rp->period)
        rp->vc.now_ns = release - rp->period;
}

/* Where a real-time replay is: what the next cycle starts from besides its node. */
typedef struct {
    size_t k;                      /* the next command */
    size_t carried_lo, carried_hi; /* the frames the cycle before left for this one */
    long long last_cycle;          /* the cycle run last (-1: none yet) */
    size_t unlogged;               /* cycles run whose command is not on the log */
    size_t used;                   /* the frames before this in command k's window went to such
                                      cycles (0: none did) */
    ufm_vclock_t vc;
} rt_pos_t;

/* Where command k's window starts once the cycles before it used some of it. */
static size_t window_lo(const cmd_t *c, const rt_pos_t *pos) { return pos->used > c->lo ? pos->used : c->lo; }

typedef struct {
    const busl_t *L;
    cmd_t *c;
    size_t n;
    int64_t phi, guard, period;
    size_t *lost_at; /* the first command the search could not explain (SIZE_MAX: none) */
} rt_plan_t;

/* A cycle whose command more than one input gives: where the search can come back to. */
typedef struct {
    rt_pos_t pos;
    int snap; /* the node's state then: rp->node[SNAP0 + snap] */
    int n_alt, next_alt;
    size_t split[MAX_TRIALS];
    long long cyc[MAX_TRIALS];
} branch_t;

/* Frames node i left on its bus (a drain takes UFM_CAN_DRAIN_MAX at most: after a long stall the
 * controller's next cycle has them), taken off it: their count. They are the last ones put
 * there, and go again to the next cycle. */
static size_t leftovers(rp_t *rp, int i)
{
    size_t n = 0;
    ufm_can_frame_t f;
    while (ufm_can_bus_recv(rp->bus[i], &f, 0) == UFM_BUS_OK)
        n++;
    return n;
}

/* The log index at which the last @p m controller-bound frames before @p end begin. */
static size_t back_by(const busl_t *L, size_t end, size_t m)
{
    size_t j = end;
    while (m > 0 && j > 0)
        if (!L->r[--j].ctl)
            --m;
    return j;
}

/* Node i with the split and cycle given for command pos->k: its command into *ours (1 if it
 * sent one); pos moves past it. */
static int rt_cycle(rp_t *rp, int i, const rt_plan_t *pl, rt_pos_t *pos, size_t split, long long cycle, ufm_can_frame_t *ours)
{
    const cmd_t *c = &pl->c[pos->k];
    const size_t lo = window_lo(c, pos);
    rp->vc = pos->vc;
    to_release(rp, pos->last_cycle, cycle, pl->phi);
    inject(rp, i, pl->L, pos->carried_lo, pos->carried_hi, SIZE_MAX);
    inject(rp, i, pl->L, lo, c->hi, split);
    ufm_ctl_node_work_until(rp->node[i], pl->L->r[c->at].f.t_ns);
    ufm_ctl_node_cycle(rp->node[i], &no_stop);
    ufm_can_frame_t sent[MAX_SENT];
    const ufm_can_frame_t *cmd = first_cmd(sent, collect(rp, i, sent));
    if (cmd)
        *ours = *cmd;
    pos->vc = rp->vc;
    pos->last_cycle = cycle;
    pos->carried_lo = lo;
    pos->carried_hi = c->hi;
    pos->used = 0;
    for (size_t left = split; pos->carried_lo < pos->carried_hi && (left > 0 || pl->L->r[pos->carried_lo].ctl); ++pos->carried_lo)
        if (!pl->L->r[pos->carried_lo].ctl)
            --left;
    pos->carried_lo = back_by(pl->L, pos->carried_lo, leftovers(rp, i));
    pos->k++;
    return cmd != NULL;
}

/* Commands not on the log before command pos->k: the rolling counter's skip. A gap with the bus
 * silent throughout (down: every frame refused) may hide 16 more per wrap of the counter: the
 * count nearest the gap. A gap with the plant's frames in it is the controller not sending (an
 * overrun): only the counter's skip. */
static int unlogged_before(const rt_plan_t *pl, const rt_pos_t *pos)
{
    ufm_msg_torque_t m;
    uint8_t was, now;
    if (pos->k == 0 || !cmd_of(&pl->L->r[pl->c[pos->k - 1].at].f, &m, &was) || !cmd_of(&pl->L->r[pl->c[pos->k].at].f, &m, &now))
        return 0;
    const int skip = (now - was - 1) & 15;
    const int64_t t0 = pl->L->r[pl->c[pos->k - 1].at].f.t_ns, t1 = pl->L->r[pl->c[pos->k].at].f.t_ns;
    for (size_t j = pl->c[pos->k].lo; j < pl->c[pos->k].hi; ++j)
        if (pl->L->r[j].f.t_ns > t0 + pl->period && pl->L->r[j].f.t_ns < t1 - pl->period)
            return skip;
    const double gap = (double)(t1 - t0) / (double)pl->period;
    return skip + 16 * (int)fmax(0.0, nearbyint((gap - 1.0 - skip) / 16.0));
}

/* Cycles that ran but whose command is not on the log (the bus refused it while down, or the
 * recorder missed it), at the releases after the last cycle, each with the frames logged before
 * its release. Not compared. */
static void unlogged_cycles(rp_t *rp, int i, const rt_plan_t *pl, rt_pos_t *pos)
{
    const cmd_t *c = &pl->c[pos->k];
    size_t from = c->lo;
    for (int u = unlogged_before(pl, pos); u > 0; --u) {
        const long long cycle = pos->last_cycle + 1;
        const int64_t release = pl->phi + cycle * pl->period;
        rp->vc = pos->vc;
        to_release(rp, pos->last_cycle, cycle, pl->phi);
        inject(rp, i, pl->L, pos->carried_lo, pos->carried_hi, SIZE_MAX);
        size_t j = from;
        for (; j < c->hi && pl->L->r[j].f.t_ns < release; ++j)
            inject(rp, i, pl->L, j, j + 1, 1);
        pos->carried_hi = pos->used = from = j;
        ufm_ctl_node_cycle(rp->node[i], &no_stop);
        pos->carried_lo = back_by(pl->L, j, leftovers(rp, i));
        ufm_can_frame_t sent[MAX_SENT];
        collect(rp, i, sent);
        pos->vc = rp->vc;
        pos->last_cycle = cycle;
        pos->unlogged++;
    }
}

/* The cycles and splits command k may have come from, most likely first. Its cycle: the one
 * after the last, unless it was sent more than a period after that one's release - then it may
 * have woken at any release up to its send (the skip policy resumes at the latest past one), or
 * run late, or overrun - no skip first; a CtrlStatus frame after it says which. Its split (of
 * the frames logged since the last cycle's window was used up): at least those logged before
 * the release less the guard; the one its wake-up gives first. */
static int alternatives(const rt_plan_t *pl, const rt_pos_t *pos, size_t split_out[MAX_TRIALS], long long cyc_out[MAX_TRIALS])
{
    const cmd_t *c = &pl->c[pos->k];
    const int64_t t = pl->L->r[c->at].f.t_ns;
    const long long next = pos->last_cycle + 1;
    long long latest = (long long)((t - pl->phi) / pl->period), first = next;
    if (pos->vc.now_ns - (pl->phi + next * pl->period) > pl->period)
        first = (long long)((pos->vc.now_ns - pl->phi) / pl->period);
    if (latest < first)
        latest = first;
    const long long named = status_cycle(pl->L, pl->c, pl->n, pos->k);
    const long long lo = named >= 0 ? named : first, hi = named >= 0 ? named : latest;
    const size_t w = window_lo(c, pos), all = count_ctl_bound(pl->L, w, c->hi);
    const int64_t prev_end = pos->k ? pl->L->r[pl->c[pos->k - 1].at].f.t_ns : INT64_MIN;
    int n = 0;
    for (long long cyc = lo; cyc <= hi; ++cyc) {
        const int64_t release = pl->phi + cyc * pl->period;
        const size_t least = surely_drained(pl->L, w, c->hi, release, pl->guard);
        /* most likely: drained are those logged before the wake-up - the release, or the end of
         * the cycle before if that came later; then the splits nearer it */
        const size_t likely = surely_drained(pl->L, w, c->hi, release > prev_end ? release : prev_end, 0);
        for (size_t d = 0; d <= all && n < MAX_TRIALS; ++d) {
            if (likely + d <= all && likely + d >= least) {
                split_out[n] = likely + d;
                cyc_out[n++] = cyc;
            }
            if (d > 0 && likely >= d && likely - d >= least && n < MAX_TRIALS) {
                split_out[n] = likely - d;
                cyc_out[n++] = cyc;
            }
        }
    }
    return n;
}

/* A place where more than one alternative gave the logged command: kept, the oldest dropped
 * when the stack is full. */
static void push_branch(rp_t *rp, branch_t *stack, int *depth, const branch_t *b, const int *match, int n_match)
{
    if (*depth == N_SNAP) {
        memmove(stack, stack + 1, (N_SNAP - 1) * sizeof *stack);
        (*depth)--;
    }
    const int snap = *depth ? (stack[*depth - 1].snap + 1) % N_SNAP : 0;
    ufm_ctl_node_copy(rp->node[SNAP0 + snap], rp->node[SEARCH]);
    branch_t *top = &stack[(*depth)++];
    *top = (branch_t){.pos = b->pos, .snap = snap, .n_alt = n_match - 1, .next_alt = 0};
    for (int m = 1; m < n_match; ++m) {
        top->split[m - 1] = b->split[match[m]];
        top->cyc[m - 1] = b->cyc[match[m]];
    }
}

/* Back to the last kept place, with its next alternative run. */
static void pop_branch(rp_t *rp, const rt_plan_t *pl, branch_t *stack, int *depth, rt_pos_t *pos)
{
    branch_t *top = &stack[*depth - 1];
    const int a = top->next_alt++;
    ufm_ctl_node_copy(rp->node[SEARCH], rp->node[SNAP0 + top->snap]);
    *pos = top->pos;
    if (top->next_alt >= top->n_alt)
        (*depth)--;
    cmd_t *c = &pl->c[pos->k];
    c->split = top->split[a];
    c->cycle = top->cyc[a];
    ufm_can_frame_t f;
    rt_cycle(rp, SEARCH, pl, pos, c->split, c->cycle, &f);
}

/* The search: each command's cycle and split, such that the node gives the logged commands. An
 * open command's alternatives are each tried on node TRIAL from node SEARCH's state; the first
 * that gives the logged command is taken, and if another does too the place is kept, so that a
 * later command that no alternative gives sends the search back to the last such place and its
 * next alternative (at most MAX_BACKTRACK times in all). */
static int search_rt(rp_t *rp, const rt_plan_t *pl, rt_pos_t pos)
{
    static branch_t stack[N_SNAP];
    int depth = 0, backtracks = 0;
    while (pos.k < pl->n) {
        cmd_t *c = &pl->c[pos.k];
        if (c->end) {
            pos.k++;
            continue;
        }
        unlogged_cycles(rp, SEARCH, pl, &pos);
        branch_t b = {.pos = pos};
        b.n_alt = alternatives(pl, &pos, b.split, b.cyc);
        c->determined = b.n_alt == 1;
        int match[MAX_TRIALS], n_match = 0;
        for (int a = 0; a < b.n_alt; ++a) {
            ufm_ctl_node_copy(rp->node[TRIAL], rp->node[SEARCH]);
            rt_pos_t p2 = pos;
            ufm_can_frame_t f;
            if (rt_cycle(rp, TRIAL, pl, &p2, b.split[a], b.cyc[a], &f) && same_frame(&f, &pl->L->r[c->at].f))
                match[n_match++] = a;
        }
        if (n_match == 0 && depth > 0 && backtracks < MAX_BACKTRACK) {
            backtracks++;
            pop_branch(rp, pl, stack, &depth, &pos);
            continue;
        }
        if (n_match > 1)
            push_branch(rp, stack, &depth, &b, match, n_match);
        if (n_match == 0 && pl->lost_at[0] == SIZE_MAX)
            pl->lost_at[0] = pos.k; /* no input explains it, and no place left to go back to */
        const int pick = n_match ? match[0] : 0;
        c->split = b.split[pick];
        c->cycle = b.cyc[pick];
        ufm_can_frame_t f;
        rt_cycle(rp, SEARCH, pl, &pos, c->split, c->cycle, &f);
    }
    return backtracks;
}

/* The replay the search found, on node FINAL (whose telemetry is kept): every command compared. */
static size_t final_rt(rp_t *rp, const rt_plan_t *pl, rt_pos_t pos)
{
    while (pos.k < pl->n) {
        cmd_t *c = &pl->c[pos.k];
        if (c->end) {
            ufm_ctl_node_finish(rp->node[FINAL], 0);
            ufm_can_frame_t sent[MAX_SENT];
            const ufm_can_frame_t *f = first_cmd(sent, collect(rp, FINAL, sent));
            c->sent = f != NULL;
            if (f)
                c->ours = *f;
            c->identical = f && same_frame(f, &pl->L->r[c->at].f);
            c->determined = 1;
            c->cycle = pos.last_cycle;
            pos.k++;
            continue;
        }
        unlogged_cycles(rp, FINAL, pl, &pos);
        c->sent = rt_cycle(rp, FINAL, pl, &pos, c->split, c->cycle, &c->ours);
        c->identical = c->sent && same_frame(&c->ours, &pl->L->r[c->at].f);
        /* from where the search lost the controller's state on, no input is determined */
        if (pos.k - 1 >= *pl->lost_at)
            c->determined = 0;
    }
    return pos.unlogged;
}

/* ---- the two replays ---------------------------------------------------------------------- */

static int read_schedule(const char *path, cmd_t *c, size_t n)
{
    FILE *in = fopen(path, "r");
    if (!in) {
        fprintf(stderr, "ctl_replay: cannot read %s: %s\n", path, strerror(errno));
        return -1;
    }
    size_t k = 0, got = 0;
    long long cycle;
    size_t split;
    int det;
    while (fscanf(in, "%zu %lld %zu %d", &k, &cycle, &split, &det) == 4) {
        if (k >= n) {
            fclose(in);
            fprintf(stderr, "ctl_replay: %s: command %zu is not on this log (%zu commands)\n", path, k, n);
            return -1;
        }
        c[k].cycle = cycle;
        c[k].split = split;
        c[k].determined = det;
        got++;
    }
    fclose(in);
    if (got != n) {
        fprintf(stderr, "ctl_replay: %s has %zu commands, the log %zu\n", path, got, n);
        return -1;
    }
    return 0;
}

static size_t replay_realtime(rp_t *rp, const opts_t *o, const busl_t *L, cmd_t *c, size_t n, int from_schedule,
                              int *backtracks, size_t *lost_at)
{
    const int64_t phi = grid_phase(L, c, n, rp->period);
    for (size_t k = 0; k < n; ++k) {
        c[k].lo = k ? c[k - 1].at + 1 : 0;
        c[k].hi = c[k].at;
        ufm_msg_torque_t m;
        uint8_t ctr;
        c[k].end = cmd_of(&L->r[c[k].at].f, &m, &ctr) && m.mode == UFM_TORQUE_MODE_END;
    }
    for (int i = 0; i < N_NODES; ++i)
        ufm_ctl_node_start(rp->node[i], phi);
    *lost_at = SIZE_MAX;
    const rt_plan_t pl = {L, c, n, phi, (int64_t)llround(o->guard_us * 1e3), rp->period, lost_at};
    rt_pos_t start = {.last_cycle = -1};
    ufm_vclock_init(&start.vc, phi - rp->period);
    if (!from_schedule)
        *backtracks = search_rt(rp, &pl, start);
    return final_rt(rp, &pl, start);
}

/* A lockstep cycle's input is complete when it holds joints and strain with one counter. */
static int has_set(const busl_t *L, size_t lo, size_t hi)
{
    for (size_t a = lo; a < hi; ++a) {
        ufm_msg_joints_t j;
        uint8_t cj;
        if (ufm_can_decode_joints(&L->r[a].f, &j, &cj) != UFM_CAN_OK)
            continue;
        for (size_t b = lo; b < hi; ++b) {
            ufm_msg_strain_t st;
            uint8_t cs;
            if (ufm_can_decode_strain(&L->r[b].f, &st, &cs) == UFM_CAN_OK && cs == cj)
                return 1;
        }
    }
    return 0;
}

/* Lockstep: the frames up to each command with a new counter, then the node's cycle; its commands
 * against the log's commands of that stretch in order. Returns the commands replayed. */
static size_t replay_lockstep(rp_t *rp, const busl_t *L, cmd_t *c, size_t n)
{
    ufm_vclock_init(&rp->vc, L->n ? L->r[0].f.t_ns : 1000000000LL);
    ufm_ctl_node_start(rp->node[0], rp->vc.now_ns);
    for (size_t q = 0; q < n; ++q)
        c[q].determined = 1; /* a lockstep log says every input; what is not replayed is said apart */
    size_t k = 0, lo = 0;
    int have_ctr = 0;
    uint8_t last_ctr = 0;
    while (k < n) {
        /* the stretch: commands k..k2-1 repeat the one before; k2 is the cycle's new command */
        size_t k2 = k;
        ufm_msg_torque_t m;
        uint8_t ctr = 0;
        int end = 0;
        for (; k2 < n; ++k2) {
            if (!cmd_of(&L->r[c[k2].at].f, &m, &ctr) || !have_ctr || ctr != last_ctr || m.mode == UFM_TORQUE_MODE_END) {
                end = m.mode == UFM_TORQUE_MODE_END;
                break;
            }
        }
        if (k2 == n)
            break;
        const size_t hi = c[k2].at;
        if (rp->vc.now_ns < L->r[hi].f.t_ns)
            rp->vc.now_ns = L->r[hi].f.t_ns;
        if (end) {
            ufm_ctl_node_finish(rp->node[0], 0);
        } else {
            if (!has_set(L, lo, hi)) {
                fprintf(stderr, "ctl_replay: command %zu (log line %zu) answers no sensor set the log has before it: "
                                "replayed up to there\n", k2, L->r[hi].line + 1);
                break;
            }
            inject(rp, 0, L, lo, hi, SIZE_MAX);
            ufm_ctl_node_cycle(rp->node[0], &no_stop);
        }
        ufm_can_frame_t sent[MAX_SENT];
        const int ns = collect(rp, 0, sent);
        size_t j = k;
        for (int a = 0; a < ns && j <= k2; ++a)
            if (sent[a].id == UFM_CAN_ID_TORQUE_CMD) {
                c[j].sent = 1;
                c[j].ours = sent[a];
                c[j].identical = same_frame(&sent[a], &L->r[c[j].at].f);
                ++j;
            }
        for (size_t q = k; q <= k2; ++q)
            c[q].cycle = (long long)q;
        have_ctr = 1;
        last_ctr = ctr;
        lo = hi + 1;
        k = k2 + 1;
        if (end)
            break;
    }
    return k;
}

/* ---- output ------------------------------------------------------------------------------- */

static void write_csv(FILE *f, const busl_t *L, const cmd_t *c, size_t n)
{
    fprintf(f, "k,cycle,t_log,counter,tau1_log,tau2_log,mode_log,tau1,tau2,mode,identical,determined\n");
    for (size_t k = 0; k < n; ++k) {
        ufm_msg_torque_t a = {{NAN, NAN}, 255}, b = {{NAN, NAN}, 255};
        uint8_t ca = 0, cb = 0;
        cmd_of(&L->r[c[k].at].f, &a, &ca);
        if (c[k].sent)
            cmd_of(&c[k].ours, &b, &cb);
        fprintf(f, "%zu,%lld,%.6f,%u,%.17g,%.17g,%d,%.17g,%.17g,%d,%d,%d\n", k, c[k].cycle,
                (double)L->r[c[k].at].f.t_ns * 1e-9, ca, a.tau[0], a.tau[1], a.mode, b.tau[0], b.tau[1],
                c[k].sent ? b.mode : -1, c[k].identical, c[k].determined);
    }
}

static int write_schedule(const char *path, const cmd_t *c, size_t n)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "ctl_replay: cannot write %s: %s\n", path, strerror(errno));
        return -1;
    }
    for (size_t k = 0; k < n; ++k)
        fprintf(f, "%zu %lld %zu %d\n", k, c[k].cycle, c[k].split, c[k].determined);
    return fclose(f);
}

static void print_summary(const opts_t *o, const rp_t *rp, const busl_t *L, const cmd_t *c, size_t n, size_t done,
                          size_t unlogged, int backtracks, size_t lost_at)
{
    size_t same = 0, open = 0, open_same = 0, differ = 0;
    for (size_t k = 0; k < n; ++k) {
        same += (size_t)c[k].identical;
        open += (size_t)!c[k].determined;
        open_same += (size_t)(!c[k].determined && c[k].identical);
        differ += (size_t)(c[k].determined && !c[k].identical);
    }
    printf("{\"replay\": \"%s\", \"mode\": \"%s\", \"law\": \"%s\", \"commands\": %zu, \"identical\": %zu, "
           "\"undetermined\": %zu, \"undetermined_identical\": %zu, \"determined_differ\": %zu, "
           "\"replayed\": %zu, \"frames\": %zu, \"unreadable_lines\": %zu, \"not_classic\": %zu",
           o->log, o->lockstep ? "lockstep" : "realtime", ufm_ctl_law_name(rp->cfg.ctl.law), n, same, open, open_same,
           differ, done, L->n, L->unreadable, L->not_classic);
    if (!o->lockstep)
        printf(", \"unlogged\": %zu, \"backtracks\": %d, \"lost_at\": %lld, \"guard_us\": %g", unlogged, backtracks,
               lost_at == SIZE_MAX ? -1LL : (long long)lost_at, o->guard_us);
    printf("}\n");
}

static int parse_cli(int argc, char **argv, opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->lockstep = -1;
    o->guard_us = 100.0;
    static const struct option opts[] = {
        {"config", required_argument, 0, 'c'},       {"log", required_argument, 0, 'l'},
        {"lockstep", no_argument, 0, 'L'},           {"realtime", no_argument, 0, 'R'},
        {"law", required_argument, 0, 'w'},          {"out", required_argument, 0, 'o'},
        {"schedule-in", required_argument, 0, 'i'},  {"schedule-out", required_argument, 0, 's'},
        {"guard-us", required_argument, 0, 'g'},     {"lcmlog", required_argument, 0, 'm'},
        {"help", no_argument, 0, 'h'},               {0, 0, 0, 0}};
    for (int c; (c = getopt_long(argc, argv, "c:l:LRw:o:i:s:g:m:h", opts, NULL)) != -1;) {
        char *end = NULL;
        switch (c) {
        case 'c': o->config = optarg; break;
        case 'l': o->log = optarg; break;
        case 'L': o->lockstep = 1; break;
        case 'R': o->lockstep = 0; break;
        case 'w': o->law = optarg; break;
        case 'o': o->out = optarg; break;
        case 'i': o->sched_in = optarg; break;
        case 's': o->sched_out = optarg; break;
        case 'm': o->lcmlog = optarg; break;
        case 'g':
            o->guard_us = strtod(optarg, &end);
            if (!*optarg || *end || !(o->guard_us >= 0) || !isfinite(o->guard_us)) {
                fprintf(stderr, "ctl_replay: --guard-us needs microseconds >= 0, got '%s'\n", optarg);
                return 2;
            }
            break;
        case 'h': usage(stdout); return 1;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc || !o->config || !o->log || o->lockstep < 0) {
        fprintf(stderr, "ctl_replay: %s\n", optind != argc ? "unexpected argument" : !o->config ? "--config FILE is required"
                                            : !o->log ? "--log BUS.LOG is required" : "say --lockstep or --realtime");
        usage(stderr);
        return 2;
    }
    if (o->lockstep && o->sched_in) {
        fprintf(stderr, "ctl_replay: --schedule-in is for a real-time log (a lockstep log has one way)\n");
        return 2;
    }
    return 0;
}

/* The law: --law, else the one the log's first CtrlStatus frame names, else the configuration's. */
static int pick_law(const opts_t *o, const busl_t *L, ufm_ctl_config_t *cfg)
{
    int law = -1;
    if (o->law && (law = ufm_ctl_law_parse(o->law)) < 0) {
        fprintf(stderr, "ctl_replay: --law '%s': use ANFSMC, NFTSMC, IFTSMC, NFSMC or CTPD\n", o->law);
        return -1;
    }
    for (size_t k = 0; law < 0 && k < L->n; ++k) {
        ufm_msg_ctrl_status_t s;
        uint8_t ctr;
        if (ufm_can_decode_ctrl_status(&L->r[k].f, &s, &ctr) == UFM_CAN_OK)
            law = s.law;
    }
    if (law < 0)
        return 0;
    cfg->ctl.law = law;
    char msg[256];
    if (ufm_ctl_params_validate(&cfg->ctl, msg, sizeof msg) != UFM_CTL_OK) {
        fprintf(stderr, "ctl_replay: law %s: %s\n", ufm_ctl_law_name(law), msg);
        return -1;
    }
    return 0;
}

static cmd_t *list_commands(const busl_t *L, size_t *n)
{
    *n = 0;
    for (size_t k = 0; k < L->n; ++k)
        *n += (size_t)is_cmd(&L->r[k]);
    cmd_t *c = calloc(*n ? *n : 1, sizeof *c);
    if (!c)
        return NULL;
    size_t j = 0;
    for (size_t k = 0; k < L->n; ++k)
        if (is_cmd(&L->r[k]))
            c[j++].at = k;
    return c;
}

int main(int argc, char **argv)
{
    static opts_t o;
    int r = parse_cli(argc, argv, &o);
    if (r)
        return r == 1 ? 0 : 2;
    static rp_t rp;
    char err[512];
    if (ufm_ctl_config_load(o.config, &rp.cfg, err, sizeof err) != UFM_CFG_OK) {
        fprintf(stderr, "ctl_replay: %s\n", err);
        return 2;
    }
    busl_t L = {0};
    size_t n = 0;
    cmd_t *c = NULL;
    if (read_log(o.log, &L) != 0 || pick_law(&o, &L, &rp.cfg) != 0 || !(c = list_commands(&L, &n))) {
        free(L.r);
        return 2;
    }
    if (n == 0) {
        fprintf(stderr, "ctl_replay: %s has no TorqueCmd frame: no controller on that bus\n", o.log);
        free(L.r);
        free(c);
        return 2;
    }
    ufm_ctl_node_opts_default(&rp.nopt);
    rp.nopt.lockstep = o.lockstep;
    rp.period = (int64_t)llround(1e9 * rp.cfg.ctl.dt);
    ufm_vclock_init(&rp.vc, 1000000000LL);
    int rc = 0;
    if (rp_open(&rp, &o, err, sizeof err) != 0) {
        fprintf(stderr, "ctl_replay: %s\n", err);
        rc = 2;
    } else if (o.sched_in && read_schedule(o.sched_in, c, n) != 0) {
        rc = 2;
    } else {
        size_t done = n, unlogged = 0;
        int backtracks = 0;
        size_t lost_at = SIZE_MAX;
        if (o.lockstep)
            done = replay_lockstep(&rp, &L, c, n);
        else
            unlogged = replay_realtime(&rp, &o, &L, c, n, o.sched_in != NULL, &backtracks, &lost_at);
        FILE *f = o.out ? fopen(o.out, "w") : NULL;
        if (o.out && !f) {
            fprintf(stderr, "ctl_replay: cannot write %s: %s\n", o.out, strerror(errno));
            rc = 2;
        } else if (f) {
            write_csv(f, &L, c, n);
            fclose(f);
        }
        if (o.sched_out && write_schedule(o.sched_out, c, n) != 0)
            rc = 2;
        print_summary(&o, &rp, &L, c, n, done, unlogged, backtracks, lost_at);
    }
    rp_close(&rp);
    free(L.r);
    free(c);
    return rc;
}
