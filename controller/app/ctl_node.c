/* The controller node (ctl_node.h): the wiring of one cycle - frames in, the supervisor
 * (ufm/ctl/supervisor.h), the plant's echo (ufm/ctl/echo.h) and the per-cycle computation
 * (ufm/ctl/core.h), the torque frame out, telemetry to the ring. */
#define _GNU_SOURCE
#include "ctl_node.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ufm/amm.h"
#include "ufm/can_mailbox.h"
#include "ufm/can_watch.h"
#include "ufm/ctl/core.h"
#include "ufm/ctl/echo.h"
#include "ufm/ctl/supervisor.h"
#include "ufm/node.h"
#include "ufm/rt.h"

/* Periods by which late joint frames can bunch up: a sample's counter may run this far ahead of
 * the cycles since the one before (the receiver's window for late frames). */
#define UFM_SAMPLE_GAP_SLACK UFM_CAN_SEQ_LATE_WINDOW

struct ufm_ctl_node {
    ufm_ctl_node_opts_t opt;
    ufm_clock_t *clock;       /* the loop's time: real in the process, virtual in tests */
    ufm_period_t per;         /* the real-time schedule on it */
    long long cycle;          /* index of the next cycle */
    int64_t period;           /* [ns] */
    ufm_ctl_config_t cfg;
    ufm_ctl_core_t core;      /* the per-cycle computation, shared with tools/closedloop */
    ufm_can_bus_t *bus;
    ufm_can_mailbox_t mb;
    ufm_tel_t *tel;
    ufm_sup_t sup;            /* modes, safe state, recovery */
    int64_t seen_ns[UFM_MSG_COUNT]; /* the watchdog's clock: ufm_can_mailbox_drain */
    int have_clock;           /* a PlantStatus has given the mission clock */
    double clock_t0;          /* its sim_time [s] ... */
    long long clock_cycle0;   /* ... received in this cycle */
    uint8_t tx_counter, status_counter;
    int64_t t0_ns;            /* monotonic time of cycle 0 */
    int64_t events[32];
    ufm_can_watch_t watch;    /* frame and bus faults -> events with counts */
    double t_run;             /* mission time of the current cycle [s]: the plant's sim_time from
                                 its last status frame plus the cycles since, dt each. The
                                 reference and the carrier model run on it, so they follow the
                                 plant (the world) through skipped releases, the safe state and
                                 a restart of either process */
    ufm_can_frame_t last_torque; /* for lockstep re-sends */
    long stalls_done;            /* test hook bookkeeping */
    unsigned stale;              /* UFM_CTL_CORE_*_STALE of the last computed cycle */
    int have_last_torque;
    ufm_echo_t echo;             /* commands sent, samples received: the loop's delays */
    int64_t work_until;          /* replay hook: the next cycle's work ends then (0: off) */
};

typedef struct ufm_ctl_node proc_t;

/* Header time of telemetry: the clock in real time; in lockstep the simulated time, so that a
 * rerun with the same seed publishes bit-identical messages. */
static int64_t stamp(const proc_t *p)
{
    return p->opt.lockstep ? llround(p->t_run * 1e9) : ufm_clock_now(p->clock);
}

static void event(proc_t *p, int8_t sev, int32_t code, double value, const char *text)
{
    int64_t n = ++p->events[code & 31];
    /* Printed by the telemetry thread, never here: the control path does no blocking I/O. */
    ufm_tel_event(p->tel, stamp(p), p->t_run, sev, code, n, value, text);
}

static void send_torque(proc_t *p, const double tau[2], uint8_t mode, uint8_t counter)
{
    p->have_last_torque = 1;
    ufm_msg_torque_t m = {{tau[0], tau[1]}, mode};
    ufm_can_frame_t f;
    ufm_can_status_t st = ufm_can_encode_torque(&m, counter, &f);
    if (st != UFM_CAN_OK && st != UFM_CAN_CLAMPED) {
        /* Only a non-finite torque gets here; the law's guard should have caught it. */
        const double zero[2] = {0.0, 0.0};
        m = (ufm_msg_torque_t){{zero[0], zero[1]}, UFM_TORQUE_MODE_SAFE};
        ufm_can_encode_torque(&m, counter, &f);
    }
    p->last_torque = f;
    ufm_echo_sent(&p->echo, counter);
    ufm_can_bus_send(p->bus, &f);
}

/* The supervisor's events of the last call, as telemetry events (LCM codes). */
static void flush_sup(proc_t *p)
{
    static const int32_t code[] = {
        [UFM_SUP_EV_STARTED] = UFM_EVENT_T_EV_STARTED,
        [UFM_SUP_EV_SAFE_ENTERED] = UFM_EVENT_T_EV_SAFE_ENTERED,
        [UFM_SUP_EV_SAFE_LEFT] = UFM_EVENT_T_EV_SAFE_LEFT,
        [UFM_SUP_EV_DEADLINE_MISS] = UFM_EVENT_T_EV_DEADLINE_MISS,
        [UFM_SUP_EV_SENSOR_TIMEOUT] = UFM_EVENT_T_EV_SENSOR_TIMEOUT,
        [UFM_SUP_EV_LAW_ERROR] = UFM_EVENT_T_EV_NONFINITE,
        [UFM_SUP_EV_ESTIMATE] = UFM_EVENT_T_EV_ESTIMATE,
        [UFM_SUP_EV_PLANT_BRAKED] = UFM_EVENT_T_EV_PLANT_BRAKED,
    };
    for (int i = 0; i < p->sup.n_events; ++i) {
        const ufm_sup_event_t *e = &p->sup.ev[i];
        event(p, (int8_t)e->severity, code[e->code], e->value, e->text);
    }
    p->sup.n_events = 0;
}

static void publish_state(proc_t *p, const double tau_sent[2], int64_t t_mono)
{
    ufm_ctrl_state_t m;
    memset(&m, 0, sizeof m);
    m.header.t_mono_ns = t_mono;
    m.header.t_sim = p->t_run;
    m.law = (int8_t)p->cfg.ctl.law;
    m.mode = (int8_t)p->sup.mode;
    m.fast_enabled = (int8_t)ufm_ctl_fast_on(&p->cfg.ctl);
    m.sensors_stale = (int8_t)(p->sup.mode == UFM_SUP_RUN ? p->stale : 0);
    m.cmd_lag = (int8_t)(p->sup.mode == UFM_SUP_RUN ? p->core.out.lag : -1);
    const ufm_ctl_output_t *o = &p->core.out;
    for (int j = 0; j < 2; ++j) {
        m.saturated |= (int8_t)(o->sat[j] ? 1 << j : 0);
        m.theta_ref[j] = o->ref.theta[j];
        m.dtheta_ref[j] = o->ref.dtheta[j];
        m.ddtheta_ref[j] = o->ref.ddtheta[j];
        m.theta_meas[j] = p->mb.joints.theta[j];
        m.e[j] = o->e[j];
        m.de[j] = o->edot[j];
        m.s[j] = o->s[j];
        m.K1[j] = o->K1[j];
        m.K2[j] = o->K2[j];
        m.w[j] = o->w[j];
        m.x1_hat[j] = o->x1_hat[j];
        m.x2_hat[j] = o->x2_hat[j];
        m.x3_hat[j] = o->x3_hat[j];
        m.s_f[j] = o->s_f[j];
        m.zeta_hat[j][0] = o->zeta1_hat[j];
        m.zeta_hat[j][1] = o->zeta2_hat[j];
        m.zeta_hat[j][2] = o->zeta3_hat[j];
        m.tau_slow[j] = o->tau_slow[j];
        m.tau_fast[j] = o->tau_fast[j];
        m.tau_cmd[j] = tau_sent[j];
    }
    ufm_ctl_core_q(&p->core, p->mb.strain.strain, m.q_meas);
    ufm_fk(p->cfg.ctl.ref.y_joint1, p->cfg.arm.l1, p->cfg.arm.l2, o->ref.theta, m.ee_ref);
    ufm_tel_ctrl_state(p->tel, &m);
}

static void publish_bus_stats(proc_t *p, int64_t t_mono)
{
    ufm_can_bus_stats_t bs = ufm_can_bus_stats(p->bus);
    ufm_tel_can_stats(p->tel, t_mono, p->t_run, ufm_can_bus_name(p->bus), &bs, &p->mb);
}

/* One control computation on the latest sensor values; returns the torque to send. A sensor
 * whose frame did not come this cycle (lost, or late in real time) is marked stale: the
 * observers predict through it rather than correct towards an old value. */
static void control(proc_t *p, double tau[2], uint8_t *mode)
{
    tau[0] = tau[1] = 0.0;
    *mode = UFM_TORQUE_MODE_SAFE;
    if (p->sup.mode != UFM_SUP_RUN)
        return;
    unsigned stale = ((p->mb.fresh & UFM_MSG_BIT(UFM_MSG_JOINTS)) ? 0u : UFM_CTL_CORE_THETA_STALE) |
                     ((p->mb.fresh & UFM_MSG_BIT(UFM_MSG_STRAIN)) ? 0u : UFM_CTL_CORE_Q_STALE);
    if (!p->cfg.proc.predict_stale)
        stale = 0;
    p->stale = stale;
    /* Until the plant says "brakes off" (its status, sent when they change) the arm is held. */
    const unsigned held = ufm_sup_held(&p->sup) ? UFM_CTL_CORE_HELD : 0u;
    if (p->core.n_steps == 0)
        ufm_echo_run(&p->echo); /* this cycle's command is the run's first */
    const ufm_ctl_delay_t delay = ufm_echo_delay(&p->echo);
    ufm_ctl_status_t st =
        ufm_ctl_core_step(&p->core, p->t_run, p->mb.joints.theta, p->mb.strain.strain, stale | held, &delay, tau);
    if (st != UFM_CTL_OK) {
        ufm_sup_law_error(&p->sup, ufm_ctl_strerror(st));
        flush_sup(p);
        tau[0] = tau[1] = 0.0;
        return;
    }
    /* Innovation: the fresh measurement against the observer's prior for its time. */
    if (!(stale & UFM_CTL_CORE_THETA_STALE)) {
        const ufm_ctl_output_t *o = &p->core.out;
        const double d = fmax(fabs(p->mb.joints.theta[0] - o->x1_hat_s[0]), fabs(p->mb.joints.theta[1] - o->x1_hat_s[1]));
        const int diverged = ufm_sup_innovation(&p->sup, d);
        flush_sup(p);
        if (diverged) {
            tau[0] = tau[1] = 0.0;
            return;
        }
    }
    *mode = UFM_TORQUE_MODE_RUN;
}

/* The mission clock: the plant's time, from its status frames (every 100 periods; CRC'd), advanced
 * by dt per cycle in between. A status is always adopted: small differences are the two loops'
 * skipped releases; one that differs by more than a status interval means the plant's time jumped
 * - a restarted plant starts again at 0 - and is said. */
static void mission_clock(proc_t *p, long long cycle)
{
    const double dt = p->cfg.ctl.dt;
    double was = 0.0;
    int jumped = 0;
    if (p->mb.fresh & UFM_MSG_BIT(UFM_MSG_PLANT_STATUS)) {
        const double t = p->mb.plant_status.sim_time;
        was = (double)(cycle - p->clock_cycle0) * dt + p->clock_t0;
        jumped = p->have_clock && fabs(t - was) > 100.0 * dt;
        p->have_clock = 1;
        p->clock_t0 = t;
        p->clock_cycle0 = cycle;
    }
    p->t_run = p->have_clock ? p->clock_t0 + (double)(cycle - p->clock_cycle0) * dt : 0.0;
    if (jumped) {
        char why[128];
        snprintf(why, sizeof why, "plant time jumped from %.3f to %.3f s%s", was, p->t_run,
                 p->t_run < was ? ": plant restarted" : "");
        event(p, UFM_EVENT_T_SEV_WARN, UFM_EVENT_T_EV_PEER_BACK, p->t_run - was, why);
    }
}

/* The plant's status frame, sent when its brakes change and every 100 periods. */
static void watch_plant(proc_t *p)
{
    if (!(p->mb.fresh & UFM_MSG_BIT(UFM_MSG_PLANT_STATUS)))
        return;
    ufm_sup_plant_status(&p->sup, p->mb.plant_status.state != UFM_NODE_RUN);
    flush_sup(p);
}

/* The frames of a cycle are in: the sensor watchdog and the mode machine. skipped: releases this
 * loop missed before this cycle (real time). */
static void supervise(proc_t *p, int fresh_set, int skipped, int64_t now)
{
    const ufm_sup_frames_t f = {
        .fresh_set = fresh_set,
        .skipped = skipped,
        .joints_age_ns = p->seen_ns[UFM_MSG_JOINTS] ? now - p->seen_ns[UFM_MSG_JOINTS] : INT64_MAX,
        .have_strain = p->mb.t_ns[UFM_MSG_STRAIN] != 0,
        .have_clock = p->have_clock,
        .commands_arrive = ufm_echo_commands_arrive(&p->echo),
    };
    ufm_sup_frames(&p->sup, &f);
    if (p->sup.restart)
        ufm_ctl_core_restart(&p->core);
    flush_sup(p);
}

/* Every faulty frame the node saw since the last report of its kind, as events with counts. */
static void report_faults(proc_t *p)
{
    const ufm_can_bus_stats_t bs = ufm_can_bus_stats(p->bus);
    ufm_tel_report_faults(p->tel, &p->watch, &p->mb, &bs, stamp(p), p->t_run);
}

static void heartbeat(proc_t *p, long long cycle)
{
    if (cycle % 100 != 0)
        return;
    ufm_msg_ctrl_status_t s = {(uint8_t)(p->sup.mode == UFM_SUP_SAFE ? UFM_NODE_SAFE : p->sup.mode == UFM_SUP_RUN ? UFM_NODE_RUN : UFM_NODE_INIT),
                               (uint8_t)p->cfg.ctl.law, 0, 0, (uint32_t)cycle};
    ufm_can_frame_t f;
    ufm_can_encode_ctrl_status(&s, p->status_counter++, &f);
    ufm_can_bus_send(p->bus, &f);
}

/* Lockstep: wait for the plant's next sensor set (joints and strain with one counter), answering
 * a repeated set again. Its give-up is wall time (lockstep is paced by the peer, not a clock):
 * UFM_LOCKSTEP_GIVE_UP_S between sets, UFM_LOCKSTEP_START_S for the first, which waits for the
 * plant's process to start (seconds on a loaded machine or in an emulated VM).
 * Returns 1 with a set, 0 without. */
static int wait_sensor_set(proc_t *p, volatile sig_atomic_t *stop)
{
    p->mb.fresh = 0;
    const int64_t wait_s = p->echo.have_sample ? UFM_LOCKSTEP_GIVE_UP_S : UFM_LOCKSTEP_START_S;
    const int64_t deadline = ufm_mono_ns() + wait_s * 1000000000LL;
    uint64_t repeats = p->mb.resent[UFM_MSG_JOINTS];
    while (!*stop && ufm_mono_ns() < deadline) {
        ufm_can_mailbox_drain(&p->mb, p->bus, p->clock, 50000000, p->seen_ns);
        if (p->mb.resent[UFM_MSG_JOINTS] != repeats && p->have_last_torque) {
            /* The plant says the last set again: our answer was lost. Answer again. */
            repeats = p->mb.resent[UFM_MSG_JOINTS];
            ufm_can_bus_send(p->bus, &p->last_torque);
        }
        if ((p->mb.fresh & UFM_MSG_BIT(UFM_MSG_JOINTS)) && (p->mb.fresh & UFM_MSG_BIT(UFM_MSG_STRAIN)) &&
            p->mb.counter[UFM_MSG_JOINTS] == p->mb.counter[UFM_MSG_STRAIN])
            return 1;
    }
    return 0;
}

/* A fresh joint sample for the echo module: its counter and the command the plant says it
 * applied over the period before it. */
static void count_sample(proc_t *p, long long cycle)
{
    if (p->mb.fresh & UFM_MSG_BIT(UFM_MSG_JOINTS))
        ufm_echo_frame(&p->echo, cycle, p->mb.counter[UFM_MSG_JOINTS], p->mb.joints.applied, UFM_SAMPLE_GAP_SLACK);
}

/* The stall test hook: busy inside the control path, as an overrun would be. Counted in stalls,
 * not cycle numbers: the skip policy jumps over cycle indices. Returns the stall [ns]. */
static int32_t stall_hook(proc_t *p, long long cycle)
{
    if (p->opt.stall_cycle < 0 || cycle < p->opt.stall_cycle || p->stalls_done >= p->opt.stall_count)
        return 0;
    const int32_t ns = (int32_t)llround(p->opt.stall_periods * p->cfg.ctl.dt * 1e9);
    ufm_clock_busy(p->clock, ns);
    p->stalls_done++;
    return ns;
}

/* The deadline policy after the cycle's work (real time): a miss is an event; max_misses in a
 * row force the safe state. */
static void deadline(proc_t *p, ufm_cycle_info_t *ci)
{
    ufm_period_end(&p->per, ci);
    ufm_sup_deadline(&p->sup, ci->miss == UFM_MISS_NONE ? 0 : ci->miss == UFM_MISS_EXEC ? 2 : 1, (long long)ci->cycle,
                     ci->exec_ns);
    flush_sup(p);
}

void ufm_ctl_node_opts_default(ufm_ctl_node_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->stall_cycle = -1;
    o->duration = -1.0;
    o->max_misses = 10;
}

ufm_ctl_node_t *ufm_ctl_node_create(const ufm_ctl_config_t *cfg, const ufm_ctl_node_opts_t *o,
                                    ufm_can_bus_t *bus, ufm_tel_t *tel, ufm_clock_t *clock,
                                    char *err, size_t err_len)
{
    proc_t *p = calloc(1, sizeof *p);
    if (!p) {
        snprintf(err, err_len, "controller node: out of memory");
        return NULL;
    }
    p->opt = *o;
    p->cfg = *cfg;
    p->bus = bus;
    p->tel = tel;
    p->clock = clock;
    ufm_ctl_core_cfg_t cc;
    ufm_ctl_core_cfg_of(&p->cfg, &cc);
    if (ufm_ctl_core_init(&p->core, &cc, err, err_len) != 0) {
        free(p);
        return NULL;
    }
    ufm_echo_init(&p->echo, p->cfg.proc.torque_echo);
    const ufm_sup_params_t sp = {p->cfg.ctl.dt,           p->cfg.proc.sensor_timeout, p->cfg.proc.recover_frames,
                                 p->cfg.proc.innovation_max, p->cfg.proc.innovation_cycles, o->max_misses,
                                 o->lockstep};
    ufm_sup_init(&p->sup, &sp);
    const uint32_t accept = UFM_MSG_BIT(UFM_MSG_JOINTS) | UFM_MSG_BIT(UFM_MSG_STRAIN) |
                            UFM_MSG_BIT(UFM_MSG_CARRIER_POSE) | UFM_MSG_BIT(UFM_MSG_CARRIER_RATE) |
                            UFM_MSG_BIT(UFM_MSG_PLANT_STATUS);
    ufm_can_mailbox_init(&p->mb, accept, o->lockstep ? accept : 0); /* lockstep: the plant re-sends its set */
    ufm_can_watch_init(&p->watch, 100000000); /* at most 10 reports of a kind a second */
    p->period = (int64_t)llround(1e9 * p->cfg.ctl.dt);
    return p;
}

void ufm_ctl_node_start(ufm_ctl_node_t *p, int64_t start_ns)
{
    ufm_period_init(&p->per, p->clock, p->period, start_ns);
    p->t0_ns = start_ns;
}

int64_t ufm_ctl_node_next_release(const ufm_ctl_node_t *p)
{
    return p->per.start_ns + (p->per.cycle + 1) * p->per.period_ns;
}

ufm_node_status_t ufm_ctl_node_cycle(ufm_ctl_node_t *p, volatile sig_atomic_t *stop)
{
    ufm_cycle_info_t ci = {0};
    int fresh_set;
    uint8_t counter;
    long long cycle = p->cycle;
    if (p->opt.lockstep) {
        if (!wait_sensor_set(p, stop)) {
            if (!*stop)
                event(p, UFM_EVENT_T_SEV_ERROR, UFM_EVENT_T_EV_PEER_LOST, p->echo.have_sample ? UFM_LOCKSTEP_GIVE_UP_S : UFM_LOCKSTEP_START_S,
                      p->echo.have_sample ? "lockstep: no sensor set from the plant for 2 s; stopping"
                                     : "lockstep: no sensor set from the plant within 30 s of the start; stopping");
            return UFM_NODE_LOST;
        }
        fresh_set = 1;
        ci.cycle = cycle;
        ci.deadline_ns = ufm_mono_ns();
        p->per.wake_ns = ci.deadline_ns;
        counter = p->mb.counter[UFM_MSG_JOINTS];
    } else {
        ufm_period_wait(&p->per, &ci);
        cycle = ci.cycle;
        p->mb.fresh = 0;
        ufm_can_mailbox_drain(&p->mb, p->bus, p->clock, 0, p->seen_ns);
        fresh_set = (p->mb.fresh & UFM_MSG_BIT(UFM_MSG_JOINTS)) != 0;
        counter = p->tx_counter++;
    }
    ufm_echo_cycle(&p->echo, p->opt.lockstep ? 0 : ci.skipped);
    count_sample(p, cycle);
    mission_clock(p, cycle);
    supervise(p, fresh_set, p->opt.lockstep ? 0 : ci.skipped, ufm_clock_now(p->clock));
    watch_plant(p);
    report_faults(p);
    const int32_t injected_ns = stall_hook(p, cycle);
    if (p->work_until > ufm_clock_now(p->clock))
        ufm_clock_busy(p->clock, p->work_until - ufm_clock_now(p->clock));
    p->work_until = 0;
    double tau[2];
    uint8_t mode;
    control(p, tau, &mode);
    send_torque(p, tau, mode, counter);
    heartbeat(p, cycle);
    if (p->opt.lockstep) {
        ci.exec_ns = ufm_mono_ns() - p->per.wake_ns;
    } else {
        deadline(p, &ci);
        ufm_node_publish_timing(p->tel, &p->per, &ci, p->t_run, injected_ns); /* wall-clock: real time only */
    }
    publish_state(p, tau, p->opt.lockstep ? stamp(p) : ci.deadline_ns);
    if (cycle % 1000 == 0)
        publish_bus_stats(p, stamp(p));
    p->cycle = cycle + 1;
    /* The periods up to the end of this one have been answered: the plant's duration is covered. */
    const double duration = p->opt.duration > 0 ? p->opt.duration : p->cfg.scenario.duration;
    return p->have_clock && p->t_run + 1.5 * p->cfg.ctl.dt >= duration ? UFM_NODE_DONE : UFM_NODE_GO;
}

void ufm_ctl_node_finish(ufm_ctl_node_t *p, int by_signal)
{
    const double zero[2] = {0.0, 0.0};
    /* END: brakes on, and the silence after it is no fault. A new counter, so that the plant
     * takes it as the command it is and not as a repeat. */
    send_torque(p, zero, UFM_TORQUE_MODE_END,
                p->opt.lockstep ? (uint8_t)(p->mb.counter[UFM_MSG_JOINTS] + 1) : p->tx_counter++);
    p->watch.min_interval_ns = 0; /* the last counts, whatever the time since the previous ones */
    report_faults(p);
    event(p, UFM_EVENT_T_SEV_INFO, UFM_EVENT_T_EV_STOPPED, p->t_run,
          by_signal ? "controller stopped by a signal" : "controller finished");
    publish_bus_stats(p, stamp(p));
}

void ufm_ctl_node_destroy(ufm_ctl_node_t *p) { free(p); }

void ufm_ctl_node_work_until(ufm_ctl_node_t *p, int64_t t_ns) { p->work_until = t_ns; }

void ufm_ctl_node_copy(ufm_ctl_node_t *dst, const ufm_ctl_node_t *src)
{
    ufm_can_bus_t *bus = dst->bus;
    ufm_tel_t *tel = dst->tel;
    ufm_clock_t *clock = dst->clock;
    *dst = *src;
    dst->bus = bus;
    dst->tel = tel;
    dst->clock = clock;
    dst->per.clock = clock;
}
