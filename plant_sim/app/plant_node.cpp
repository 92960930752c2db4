// The plant node (plant_node.h): sensor frames out, the torque command in, the command watchdog
// and brakes, the model advanced one exchange period, the truth published. Physics
// (ufm/plant/plant.h) apart from transport and time, which are the caller's.
// Modes:
//   real-time: paced by the node's clock, the latest torque command is held; a torque watchdog
//     puts the brakes on when commands stop for torque_timeout, and releases them when commands
//     in mode RUN return.
//   lockstep: the plant advances one period per torque command whose counter answers the sensor
//     set just sent: deterministic, bit-identical logs for the same seed.
// Safe state: brakes on (joints held relative to the carrier), also on a command with mode SAFE
// or HOLD.
#include "plant_node.h"

#include <algorithm>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <new>

extern "C" {
#include "ufm/can_mailbox.h"
#include "ufm/can_watch.h"
#include "ufm/rt.h"
}

extern "C" ufm_cfg_status_t ufm_plant_process_load(const char *path, ufm_plant_process_t *p, char *err, size_t len)
{
    const ufm_cfg_key_t keys[] = {
        {"timing", "rate_hz", UFM_CFG_DOUBLE, &p->rate_hz, 10.0, 100000.0},
        {"plant_process", "can", UFM_CFG_STRING, p->can, 0, 0},
        {"plant_process", "cpu", UFM_CFG_INT, &p->cpu, -1, 1023},
        {"plant_process", "priority", UFM_CFG_INT, &p->priority, 0, 99},
        {"plant_process", "lock_memory", UFM_CFG_BOOL, &p->lock_memory, 0, 1},
        {"plant_process", "torque_timeout", UFM_CFG_DOUBLE, &p->torque_timeout, 1e-4, 10.0},
        {"plant_process", "telemetry_slots", UFM_CFG_INT, &p->telemetry_slots, 2, 1 << 22},
        {"plant_process", "lockstep_max_rtf", UFM_CFG_DOUBLE, &p->lockstep_max_rtf, 0.0, 1e6},
    };
    ufm_cfg_status_t st = ufm_cfg_load(path, keys, sizeof keys / sizeof *keys, err, len);
    if (st == UFM_CFG_OK && (p->telemetry_slots & (p->telemetry_slots - 1)) != 0) {
        std::snprintf(err, len, "%s: [plant_process] telemetry_slots = %d is not a power of two", path,
                      p->telemetry_slots);
        return UFM_CFG_E_VALUE;
    }
    return st;
}

struct ufm_plant_node {
    ufm_plant_node_opts_t opt;
    ufm_plant_process_t proc;
    ufm_plant_config_t cfg;
    ufm_clock_t *clock = nullptr;  // the loop's time: real in the process, virtual in tests
    ufm_period_t per;              // the real-time schedule on it
    double dt = 0.0;               // [s] exchange period
    long long n_steps = 0;
    int64_t t_start = 0;           // lockstep pacing: wall time of step 0
    int watchdog = 1;              // real time: no command within torque_timeout (none yet: brakes)
    long long stalls_done = 0, next_stall = -1;  // the stall test hook
    ufm_plant_t *plant = nullptr;
    ufm_can_bus_t *bus = nullptr;
    ufm_tel_t *tel = nullptr;
    ufm_can_mailbox_t mb;
    long long step = 0;
    uint8_t nav_counter = 0, status_counter = 0;
    int brakes = 0;
    int64_t events[32] = {0};
    ufm_can_watch_t watch;  // frame and bus faults -> events with counts
    int64_t seen_ns[UFM_MSG_COUNT] = {0};  // the watchdog's clock: ufm_can_mailbox_drain
    ufm_can_frame_t set[6];  // the sensor frames of the current period, for lockstep re-sends
    int n_set = 0;
    long long sets = 0;          // sensor sets sent
    uint8_t set_counter = 0;     // the rolling counter of the current set
    long long next_status = 0;   // first step of the next status frame (every 100 periods) ...
    int brakes_told = -1;        // ... or sooner: in the 3 periods after the brakes changed
    int status_repeats = 0;      //     (3: one lost frame must not hide the change for 100 ms)
    long long next_nav = 0;      // ... and of the next navigation frames (every 10)
};

namespace {

using Plant = ufm_plant_node;

// Header time of telemetry: the clock in real time; in lockstep the simulated time, so that a
// rerun with the same seed publishes bit-identical messages.
int64_t stamp(const Plant *p)
{
    if (!p->opt.lockstep)
        return ufm_clock_now(p->clock);
    ufm_plant_truth_state_t tr;
    ufm_plant_truth(p->plant, &tr);
    return std::llround(tr.t * 1e9);
}

void event(Plant *p, int8_t sev, int32_t code, const char *text)
{
    ufm_plant_truth_state_t tr;
    ufm_plant_truth(p->plant, &tr);
    ufm_tel_event(p->tel, stamp(p), tr.t, sev, code, ++p->events[code & 31], 0.0, text);
}

void send(Plant *p, const ufm_can_frame_t *f) { ufm_can_bus_send(p->bus, f); }

// Every faulty frame the node saw since the last report of its kind, as events with counts.
void report_faults(Plant *p)
{
    const ufm_can_bus_stats_t bs = ufm_can_bus_stats(p->bus);
    ufm_plant_truth_state_t tr;
    ufm_plant_truth(p->plant, &tr);
    ufm_tel_report_faults(p->tel, &p->watch, &p->mb, &bs, stamp(p), tr.t);
}

// The frames of the current set again, as they were (lockstep re-sends): sensing again would draw
// new sensor errors, and a lossy bus would then change the run.
void resend_sensors(Plant *p)
{
    for (int i = 0; i < p->n_set; ++i)
        send(p, &p->set[i]);
}

// The sensor frames of step k: joints and strain every period, navigation every 10, status every
// 100 and in the 3 periods after the brakes changed (the controller must know when the arm is
// held: its observers predict motion under the torque it sends). The status goes first: its
// sim_time is the mission clock the controller's reference and carrier model run on, and the
// set it belongs to must find it there. A set owed for a period made up after a stall (late)
// holds the samples only: its status would set the controller's mission clock that many periods
// back, and navigation goes on its own schedule.
void send_sensors(Plant *p, bool owed = false)
{
    p->n_set = 0;
    ufm_plant_sensed_t s;
    ufm_plant_sense(p->plant, &s);
    // One counter value per set: every period sends one (those made up after a stall too, late),
    // so the counter counts periods without a jump the receiver would take for lost (or, 13-15
    // of them, late) frames.
    const uint8_t c = static_cast<uint8_t>(p->sets++ & 0x0F);
    p->set_counter = c;
    ufm_can_frame_t f;
    if (p->brakes != p->brakes_told) {
        p->brakes_told = p->brakes;
        p->status_repeats = 3;
    }
    if (!owed && (p->step >= p->next_status || p->status_repeats > 0)) {
        if (p->step >= p->next_status)
            p->next_status = (p->step / 100 + 1) * 100;
        if (p->status_repeats > 0)
            p->status_repeats--;
        ufm_plant_truth_state_t tr;
        ufm_plant_truth(p->plant, &tr);
        ufm_msg_plant_status_t ps = {static_cast<uint8_t>(p->brakes ? UFM_NODE_SAFE : UFM_NODE_RUN),
                                     static_cast<uint8_t>(p->opt.lockstep), 0, tr.t};
        ufm_can_encode_plant_status(&ps, p->status_counter++, &f);
        p->set[p->n_set++] = f;
    }
    // The drive's echo: the command the arm moved under since the last sample (the mailbox takes
    // the next one only after this set is out, in both modes).
    ufm_msg_joints_t j = {{s.theta[0], s.theta[1]}, p->mb.counter[UFM_MSG_TORQUE]};
    ufm_can_encode_joints(&j, c, &f);
    p->set[p->n_set++] = f;
    ufm_msg_strain_t st = {{s.strain[0], s.strain[1]}, 3};
    ufm_can_encode_strain(&st, c, &f);
    p->set[p->n_set++] = f;
    if (!owed && p->step >= p->next_nav) {
        p->next_nav = (p->step / 10 + 1) * 10;
        ufm_msg_carrier_pose_t pose = {s.pose[0], s.pose[1], s.pose[2], 1};
        ufm_can_encode_carrier_pose(&pose, p->nav_counter, &f);
        p->set[p->n_set++] = f;
        ufm_msg_carrier_rate_t rate = {s.rate[0], s.rate[1], s.rate[2], 1};
        ufm_can_encode_carrier_rate(&rate, p->nav_counter++, &f);
        p->set[p->n_set++] = f;
    }
    resend_sensors(p);
}

void publish_truth(Plant *p, int64_t t_mono)
{
    ufm_plant_truth_state_t tr;
    ufm_plant_truth(p->plant, &tr);
    ufm_plant_truth_t m;
    std::memset(&m, 0, sizeof m);
    m.header.t_mono_ns = t_mono;
    m.header.t_sim = tr.t;
    m.model = static_cast<int8_t>(p->cfg.plant.model == UFM_PLANT_BULLET ? UFM_PLANT_TRUTH_T_MODEL_BULLET
                                                                         : UFM_PLANT_TRUTH_T_MODEL_AMM);
    m.mode = static_cast<int8_t>(p->brakes ? UFM_PLANT_TRUTH_T_MODE_SAFE : UFM_PLANT_TRUTH_T_MODE_RUN);
    for (int j = 0; j < 2; ++j) {
        m.theta[j] = tr.theta[j];
        m.dtheta[j] = tr.dtheta[j];
        m.q[j] = tr.q[j];
        m.dq[j] = tr.dq[j];
        m.ee_task[j] = tr.ee_task[j];
        m.ee_world[j] = tr.ee_world[j];
        m.tau_applied[j] = tr.tau_applied[j];
        m.strain[j] = tr.strain[j];
    }
    for (int i = 0; i < 3; ++i) {
        m.carrier[i] = tr.carrier[i];
        m.carrier_rate[i] = tr.carrier_rate[i];
    }
    m.w_tip = tr.w_tip;
    m.w_qs = tr.w_qs;
    m.energy = tr.energy;
    ufm_tel_plant_truth(p->tel, &m);
}

void publish_bus(Plant *p, int64_t t_mono)
{
    ufm_can_bus_stats_t bs = ufm_can_bus_stats(p->bus);
    ufm_plant_truth_state_t tr;
    ufm_plant_truth(p->plant, &tr);
    ufm_tel_can_stats(p->tel, t_mono, tr.t, ufm_can_bus_name(p->bus), &bs, &p->mb);
}

// Brakes follow the command's mode; a missing command is handled by the callers' watchdogs.
// The controller's END (its run is over) is no fault: said at INFO.
void apply_mode(Plant *p)
{
    const int want = p->mb.torque.mode != UFM_TORQUE_MODE_RUN;
    if (want == p->brakes)
        return;
    p->brakes = want;
    if (!want)
        event(p, UFM_EVENT_T_SEV_INFO, UFM_EVENT_T_EV_SAFE_LEFT, "controller running: brakes off");
    else if (p->mb.torque.mode == UFM_TORQUE_MODE_END)
        event(p, UFM_EVENT_T_SEV_INFO, UFM_EVENT_T_EV_SAFE_ENTERED, "controller ended its run: brakes on");
    else
        event(p, UFM_EVENT_T_SEV_WARN, UFM_EVENT_T_EV_SAFE_ENTERED, "controller asks for the safe state: brakes on");
}

int advance(Plant *p, double dt)
{
    char err[256];
    if (ufm_plant_advance(p->plant, p->mb.torque.tau, p->brakes, dt, err, sizeof err) != 0) {
        event(p, UFM_EVENT_T_SEV_ERROR, UFM_EVENT_T_EV_NONFINITE, err);
        return -1;
    }
    return 0;
}


// Lockstep: one period per torque command that answers the set just sent. Lockstep is as fast
// as the whole chain allows, and the logger is part of the chain: a bare lcm-logger drops
// messages at 2-4x real time on two busy cores (its LCM subscription queue holds 30), so the
// exchange can be paced to [plant_process] lockstep_max_rtf times real time (0: unpaced). Its
// give-up is wall time (lockstep is paced by the peer, not a clock): UFM_LOCKSTEP_GIVE_UP_S for
// a command, UFM_LOCKSTEP_START_S for the first (the controller's process may be slow to start).
ufm_node_status_t lockstep_step(Plant *p, volatile sig_atomic_t *stop)
{
    const double pace = p->proc.lockstep_max_rtf > 0 ? p->dt / p->proc.lockstep_max_rtf : 0.0;
    if (pace > 0) {
        const int64_t at = p->t_start + std::llround(1e9 * pace * static_cast<double>(p->step));
        struct timespec ts = {static_cast<time_t>(at / 1000000000), static_cast<long>(at % 1000000000)};
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
        }
    }
    send_sensors(p);
    const uint8_t want = p->set_counter;
    const bool first = p->mb.t_ns[UFM_MSG_TORQUE] == 0;
    const int64_t deadline = ufm_mono_ns() + (first ? UFM_LOCKSTEP_START_S : UFM_LOCKSTEP_GIVE_UP_S) * 1000000000LL;
    int64_t resend = ufm_mono_ns() + 100000000LL;
    int got = 0;
    while (!got && !*stop && ufm_mono_ns() < deadline) {
        // One frame at a time: a later frame (the controller's final SAFE, say) must not
        // overwrite the answer before it is used.
        ufm_can_frame_t f;
        if (ufm_can_bus_recv(p->bus, &f, 10000000) == UFM_BUS_OK)
            got = ufm_can_mailbox_put(&p->mb, &f) == UFM_MSG_TORQUE && p->mb.counter[UFM_MSG_TORQUE] == want;
        if (!got && ufm_mono_ns() > resend) {
            // The set (or its answer) was lost, or the controller started after us: say it
            // again, the same frames.
            resend_sensors(p);
            resend = ufm_mono_ns() + 100000000LL;
        }
    }
    if (!got) {
        if (!*stop)
            event(p, UFM_EVENT_T_SEV_ERROR, UFM_EVENT_T_EV_COMMAND_TIMEOUT,
                  first ? "lockstep: no torque command within 30 s of the start; brakes on, stopping"
                        : "lockstep: no torque command for 2 s; brakes on, stopping");
        p->brakes = 1;
        return UFM_NODE_LOST;
    }
    apply_mode(p);
    report_faults(p);
    if (advance(p, p->dt) != 0)
        return UFM_NODE_ERROR;
    publish_truth(p, stamp(p));
    if (p->step % 1000 == 0)
        publish_bus(p, stamp(p));
    return UFM_NODE_GO;
}

// The stall test hook: busy in the loop, as an overrun would be. Returns the stall [ns].
int32_t stall_hook(Plant *p)
{
    if (p->next_stall < 0 || p->step < p->next_stall || p->stalls_done >= p->opt.stall_count)
        return 0;
    const int32_t ns = static_cast<int32_t>(std::llround(p->opt.stall_periods * static_cast<double>(p->per.period_ns)));
    ufm_clock_busy(p->clock, ns);
    ++p->stalls_done;
    p->next_stall = p->step + p->opt.stall_every;  // the next wait reports the releases it took
    return ns;
}

// Releases this loop skipped (a stall of this process or of the machine) passed for the arm too:
// a real plant does not stop. They are made up first, under the torque and brakes held, so that
// the physics and the mission clock stay with the wall clock, and each sends the sensor set it
// owes, late: the controller counts periods by the joint frames' counter (its observer follows
// the samples' time). Bounded: kMaxCatchUp.
int catch_up(Plant *p, const ufm_cycle_info_t &ci)
{
    constexpr int kMaxCatchUp = 64;
    for (int k = 0; k < std::min(ci.skipped, kMaxCatchUp) && p->step + 1 < p->n_steps; ++k) {
        send_sensors(p, true);
        if (advance(p, p->dt) != 0)
            return -1;
        publish_truth(p, ci.deadline_ns - (ci.skipped - k) * p->per.period_ns);
        ++p->step;
    }
    return 0;
}

// The command watchdog: no torque command within torque_timeout puts the brakes on; commands
// back, the brakes follow their mode again. After the controller's END silence is expected.
void command_watchdog(Plant *p)
{
    const int64_t timeout = std::llround(p->proc.torque_timeout * 1e9);
    const int64_t age = p->seen_ns[UFM_MSG_TORQUE] ? ufm_clock_now(p->clock) - p->seen_ns[UFM_MSG_TORQUE] : INT64_MAX;
    if (age <= timeout || (p->seen_ns[UFM_MSG_TORQUE] && p->mb.torque.mode == UFM_TORQUE_MODE_END)) {
        p->watchdog = 0;
        apply_mode(p);
        return;
    }
    if (p->watchdog)
        return;
    p->watchdog = 1;
    event(p, UFM_EVENT_T_SEV_ERROR, UFM_EVENT_T_EV_COMMAND_TIMEOUT, "no torque command within torque_timeout: brakes on");
    if (!p->brakes)
        event(p, UFM_EVENT_T_SEV_WARN, UFM_EVENT_T_EV_SAFE_ENTERED, "command timeout: brakes on");
    p->brakes = 1;
}

ufm_node_status_t realtime_step(Plant *p)
{
    ufm_cycle_info_t ci;
    ufm_period_wait(&p->per, &ci);
    const int32_t injected_ns = stall_hook(p);
    if (catch_up(p, ci) != 0)
        return UFM_NODE_ERROR;
    send_sensors(p);
    ufm_can_mailbox_drain(&p->mb, p->bus, p->clock, 0, p->seen_ns);
    command_watchdog(p);
    report_faults(p);
    if (advance(p, p->dt) != 0)
        return UFM_NODE_ERROR;
    ufm_period_end(&p->per, &ci);
    publish_truth(p, ci.deadline_ns);
    ufm_node_publish_timing(p->tel, &p->per, &ci, 0.0, injected_ns);
    if (p->step % 1000 == 0)
        publish_bus(p, ci.deadline_ns);
    return UFM_NODE_GO;
}

}  // namespace

extern "C" {

void ufm_plant_node_opts_default(ufm_plant_node_opts_t *o)
{
    std::memset(o, 0, sizeof *o);
    o->duration = -1.0;
    o->stall_step = -1;
    o->stall_count = 1;
    o->stall_every = 1;
}

ufm_plant_node_t *ufm_plant_node_create(const ufm_plant_config_t *cfg, const ufm_plant_process_t *proc,
                                        const ufm_plant_node_opts_t *o, ufm_can_bus_t *bus,
                                        ufm_tel_t *tel, ufm_clock_t *clock, char *err, size_t err_len)
{
    double theta0[2];
    if (ufm_plant_initial_pose(cfg, theta0, err, err_len) != 0)
        return nullptr;
    Plant *p = new (std::nothrow) Plant();
    if (!p) {
        std::snprintf(err, err_len, "plant node: out of memory");
        return nullptr;
    }
    p->opt = *o;
    p->proc = *proc;
    p->cfg = *cfg;
    p->plant = ufm_plant_create(&p->cfg, theta0, err, err_len);
    if (!p->plant) {
        delete p;
        return nullptr;
    }
    p->bus = bus;
    p->tel = tel;
    p->clock = clock;
    p->dt = 1.0 / p->proc.rate_hz;
    const double duration = p->opt.duration > 0 ? p->opt.duration : p->cfg.scenario.duration;
    p->n_steps = std::llround(std::floor(duration / p->dt + 0.5));
    const uint32_t accept = UFM_MSG_BIT(UFM_MSG_TORQUE) | UFM_MSG_BIT(UFM_MSG_CTRL_STATUS);
    ufm_can_mailbox_init(&p->mb, accept, p->opt.lockstep ? accept : 0);  // lockstep: answers said again
    p->mb.torque.mode = UFM_TORQUE_MODE_SAFE;
    ufm_can_watch_init(&p->watch, 100000000);  // at most 10 reports of a kind a second
    const int64_t period = std::llround(p->dt * 1e9);
    ufm_period_init(&p->per, clock, period, ufm_clock_now(clock) + period);
    return p;
}

const char *ufm_plant_node_model_name(const ufm_plant_node_t *p)
{
    return p->cfg.plant.model == UFM_PLANT_BULLET ? "Bullet" : "AMM";
}

long long ufm_plant_node_steps(const ufm_plant_node_t *p) { return p->n_steps; }

void ufm_plant_node_start(ufm_plant_node_t *p, int64_t start_ns)
{
    event(p, UFM_EVENT_T_SEV_INFO, UFM_EVENT_T_EV_STARTED, "plant started");
    publish_truth(p, stamp(p));
    ufm_period_init(&p->per, p->clock, p->per.period_ns, start_ns);
    p->t_start = ufm_mono_ns();
    p->step = 0;
    p->watchdog = 1;
    p->brakes = p->opt.lockstep ? p->brakes : 1;  // real time: brakes until the first command
    p->next_stall = p->opt.stall_step;
}

int64_t ufm_plant_node_next_release(const ufm_plant_node_t *p)
{
    return p->per.start_ns + (p->per.cycle + 1) * p->per.period_ns;
}

ufm_node_status_t ufm_plant_node_cycle(ufm_plant_node_t *p, volatile sig_atomic_t *stop)
{
    if (p->step >= p->n_steps)
        return UFM_NODE_DONE;
    const ufm_node_status_t st = p->opt.lockstep ? lockstep_step(p, stop) : realtime_step(p);
    if (st != UFM_NODE_GO)
        return st;
    ++p->step;
    return p->step >= p->n_steps ? UFM_NODE_DONE : UFM_NODE_GO;
}

void ufm_plant_node_finish(ufm_plant_node_t *p, int failed)
{
    p->watch.min_interval_ns = 0;  // the last counts, whatever the time since the previous ones
    report_faults(p);
    event(p, UFM_EVENT_T_SEV_INFO, UFM_EVENT_T_EV_STOPPED, failed ? "plant stopped early" : "plant finished");
    publish_bus(p, stamp(p));
}

void ufm_plant_node_destroy(ufm_plant_node_t *p)
{
    if (!p)
        return;
    ufm_plant_destroy(p->plant);
    delete p;
}

}  // extern "C"
