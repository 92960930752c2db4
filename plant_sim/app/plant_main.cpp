// ufm_plant: the plant-simulator process. Physics (ufm/plant/plant.h) apart from transport: this
// file owns time, CAN and telemetry. Per exchange period (1 / [timing] rate_hz):
//   send the sensor frames of the current state -> get the torque command -> advance the model one
//   period -> publish the truth on LCM.
// Modes:
//   real-time (default): paced by CLOCK_MONOTONIC, the latest torque command is held; a torque
//     watchdog puts the brakes on when commands stop for torque_timeout, and releases them when
//     commands in mode RUN return.
//   --lockstep: the plant advances one period per torque command whose counter answers the
//     sensor set just sent: deterministic, bit-identical logs for the same seed, as fast as the
//     machine allows.
// Safe state: brakes on (joints held relative to the carrier), also on a command with mode SAFE
// or HOLD.
#include <getopt.h>

#include <algorithm>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

extern "C" {
#include "ufm/can_bus.h"
#include "ufm/can_mailbox.h"
#include "ufm/can_watch.h"
#include "ufm/plant/plant.h"
#include "ufm/rt.h"
#include "ufm/telemetry.h"
}

namespace {

volatile std::sig_atomic_t g_stop = 0;

void on_signal(int) { g_stop = 1; }

struct Cli {
    const char *config = nullptr;
    const char *can = nullptr;
    const char *lcm_url = nullptr;
    int model = -1;
    int lockstep = 0;
    double duration = -1.0;
    int no_rt = 0;
    long long seed = -1;
    long long stall_step = -1;  // test hook: from this step on ...
    double stall_periods = 0;   // ... stall this many periods (busy, in the loop) ...
    long long stall_count = 1;  // ... this many times ...
    long long stall_every = 1;  // ... one every this many steps
};

struct Process {
    double rate_hz = 0.0;
    char can[UFM_CFG_STRLEN] = "";
    int cpu = -1, priority = 0, lock_memory = 0;
    double torque_timeout = 0.0;
    int telemetry_slots = 0;
    double lockstep_max_rtf = 0.0;
};

void usage(std::FILE *to)
{
    std::fprintf(to,
                 "usage: ufm_plant --config FILE [options]\n"
                 "  --can SPEC       socketcan:<ifname> | loopback[:<group>:<port>] (default: [plant_process] can)\n"
                 "  --model NAME     bullet | amm (default: [plant] model)\n"
                 "  --lockstep       advance one period per torque command (deterministic)\n"
                 "  --duration S     simulated seconds to run (default: [scenario] duration)\n"
                 "  --seed N         sensor error seed (default: [sensors] seed)\n"
                 "  --lcm-url URL    LCM provider for telemetry\n"
                 "  --no-rt          do not ask for SCHED_FIFO, affinity or mlockall\n"
                 "  --inject-stall S:P[:N[:E]]  test hook (real time): from step S on, N stalls (default 1)\n"
                 "                   of P periods, one every E steps (default 1), busy in the loop\n");
}

int parse_cli(int argc, char **argv, Cli *c)
{
    static const struct option opts[] = {
        {"config", required_argument, nullptr, 'c'}, {"can", required_argument, nullptr, 'b'},
        {"model", required_argument, nullptr, 'm'},  {"lockstep", no_argument, nullptr, 'l'},
        {"duration", required_argument, nullptr, 'd'}, {"seed", required_argument, nullptr, 's'},
        {"lcm-url", required_argument, nullptr, 'u'}, {"no-rt", no_argument, nullptr, 'n'},
        {"inject-stall", required_argument, nullptr, 'S'},
        {"help", no_argument, nullptr, 'h'},          {nullptr, 0, nullptr, 0}};
    for (int o; (o = getopt_long(argc, argv, "c:b:m:ld:s:u:nhS:", opts, nullptr)) != -1;) {
        char *end = nullptr;
        switch (o) {
        case 'c': c->config = optarg; break;
        case 'b': c->can = optarg; break;
        case 'm':
            if (ufm_plant_model_parse(optarg, &c->model) != 0) {
                std::fprintf(stderr, "ufm_plant: --model '%s': use bullet or amm\n", optarg);
                return 2;
            }
            break;
        case 'l': c->lockstep = 1; break;
        case 'd':
            c->duration = std::strtod(optarg, &end);
            if (!*optarg || *end || !(c->duration > 0) || !std::isfinite(c->duration)) {
                std::fprintf(stderr, "ufm_plant: --duration needs seconds > 0, got '%s'\n", optarg);
                return 2;
            }
            break;
        case 's':
            c->seed = std::strtoll(optarg, &end, 10);
            if (!*optarg || *end || c->seed < 0) {
                std::fprintf(stderr, "ufm_plant: --seed needs a non-negative integer\n");
                return 2;
            }
            break;
        case 'u': c->lcm_url = optarg; break;
        case 'S': {
            char tail = 0;
            const int n = std::sscanf(optarg, "%lld:%lf:%lld:%lld%c", &c->stall_step, &c->stall_periods,
                                      &c->stall_count, &c->stall_every, &tail);
            if (n < 2 || n > 4 || c->stall_step < 0 || !(c->stall_periods > 0) || !(c->stall_periods < 1000) ||
                c->stall_count < 1 || c->stall_every < 1) {
                std::fprintf(stderr, "ufm_plant: --inject-stall needs STEP:PERIODS[:COUNT[:EVERY]], got '%s'\n", optarg);
                return 2;
            }
            break;
        }
        case 'n': c->no_rt = 1; break;
        case 'h': usage(stdout); return 1;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc) {
        std::fprintf(stderr, "ufm_plant: unexpected argument '%s'\n", argv[optind]);
        return 2;
    }
    if (!c->config) {
        std::fprintf(stderr, "ufm_plant: --config FILE is required\n");
        usage(stderr);
        return 2;
    }
    return 0;
}

ufm_cfg_status_t load_process(const char *path, Process *p, char *err, size_t len)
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

struct Plant {
    Cli cli;
    Process proc;
    ufm_plant_config_t cfg;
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

// Header time of telemetry: the clock in real time; in lockstep the simulated time, so that a
// rerun with the same seed publishes bit-identical messages.
int64_t stamp(const Plant *p)
{
    if (!p->cli.lockstep)
        return ufm_mono_ns();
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
// back (measured: 5 ms behind the plant after a stall of 5 periods), and navigation goes on its
// own schedule.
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
                                     static_cast<uint8_t>(p->cli.lockstep), 0, tr.t};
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
void apply_mode(Plant *p)
{
    const int want = p->mb.torque.mode != UFM_TORQUE_MODE_RUN;
    if (want != p->brakes) {
        p->brakes = want;
        event(p, want ? UFM_EVENT_T_SEV_WARN : UFM_EVENT_T_SEV_INFO,
              want ? UFM_EVENT_T_EV_SAFE_ENTERED : UFM_EVENT_T_EV_SAFE_LEFT,
              want ? "controller asks for the safe state: brakes on" : "controller running: brakes off");
    }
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

int run_lockstep(Plant *p, double dt, long long n_steps)
{
    // Lockstep is as fast as the whole chain allows, and the logger is part of the chain: a bare
    // lcm-logger drops messages at 2-4x real time on two busy cores (its LCM subscription queue
    // holds 30), so the exchange can be paced to [plant_process] lockstep_max_rtf times real
    // time. 0: unpaced (tools/run_stack.py runs lcm-logger with a deep queue).
    const double pace = p->proc.lockstep_max_rtf > 0 ? dt / p->proc.lockstep_max_rtf : 0.0;
    const int64_t t_start = ufm_mono_ns();
    for (p->step = 0; p->step < n_steps && !g_stop; ++p->step) {
        if (pace > 0) {
            const int64_t at = t_start + std::llround(1e9 * pace * p->step);
            struct timespec ts = {static_cast<time_t>(at / 1000000000), static_cast<long>(at % 1000000000)};
            while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
            }
        }
        send_sensors(p);
        const uint8_t want = p->set_counter;
        const int64_t deadline = ufm_mono_ns() + 2000000000LL;
        int64_t resend = ufm_mono_ns() + 100000000LL;
        int got = 0;
        while (!got && !g_stop && ufm_mono_ns() < deadline) {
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
            if (!g_stop)
                event(p, UFM_EVENT_T_SEV_ERROR, UFM_EVENT_T_EV_COMMAND_TIMEOUT,
                      "lockstep: no torque command for 2 s; brakes on, stopping");
            p->brakes = 1;
            return 1;
        }
        apply_mode(p);
        report_faults(p);
        if (advance(p, dt) != 0)
            return 1;
        publish_truth(p, stamp(p));
        if (p->step % 1000 == 0)
            publish_bus(p, stamp(p));
    }
    return 0;
}

int run_realtime(Plant *p, double dt, long long n_steps)
{
    const int64_t period = std::llround(dt * 1e9);
    ufm_period_t per;
    ufm_period_init(&per, period, ufm_mono_ns() + period);
    const int64_t timeout = std::llround(p->proc.torque_timeout * 1e9);
    int watchdog = 1;  // no command yet: brakes until the first one
    p->brakes = 1;
    long long stalls_done = 0, next_stall = p->cli.stall_step;
    for (p->step = 0; p->step < n_steps && !g_stop; ++p->step) {
        ufm_cycle_info_t ci;
        ufm_period_wait(&per, &ci);
        int32_t injected_ns = 0;
        if (next_stall >= 0 && p->step >= next_stall && stalls_done < p->cli.stall_count) {
            injected_ns = static_cast<int32_t>(std::llround(p->cli.stall_periods * static_cast<double>(period)));
            ufm_busy_wait_ns(injected_ns);
            ++stalls_done;
            next_stall = p->step + p->cli.stall_every;  // the next wait reports the releases it took
        }
        // Releases this loop skipped (a stall of this process or of the machine) passed for the
        // arm too: a real plant does not stop. They are made up first, under the torque and
        // brakes held, so that the physics and the mission clock stay with the wall clock, and
        // each sends the sensor set it owes, late: the controller counts periods by the joint
        // frames' counter (its observer follows the samples' time; one set for all of them had
        // it K periods behind the arm after a stall of K, the law's prediction short by as
        // many). Bounded: kMaxCatchUp.
        constexpr int kMaxCatchUp = 64;
        for (int k = 0; k < std::min(ci.skipped, kMaxCatchUp) && p->step + 1 < n_steps; ++k) {
            send_sensors(p, true);
            if (advance(p, dt) != 0)
                return 1;
            publish_truth(p, ci.deadline_ns - (ci.skipped - k) * period);
            ++p->step;
        }
        send_sensors(p);
        ufm_can_mailbox_drain(&p->mb, p->bus, 0, p->seen_ns);
        const int64_t age = p->seen_ns[UFM_MSG_TORQUE] ? ufm_mono_ns() - p->seen_ns[UFM_MSG_TORQUE] : INT64_MAX;
        if (age > timeout) {
            if (!watchdog) {
                watchdog = 1;
                event(p, UFM_EVENT_T_SEV_ERROR, UFM_EVENT_T_EV_COMMAND_TIMEOUT,
                      "no torque command within torque_timeout: brakes on");
                if (!p->brakes)
                    event(p, UFM_EVENT_T_SEV_WARN, UFM_EVENT_T_EV_SAFE_ENTERED, "command timeout: brakes on");
                p->brakes = 1;
            }
        } else {
            watchdog = 0;
            apply_mode(p);
        }
        report_faults(p);
        if (advance(p, dt) != 0)
            return 1;
        ufm_period_end(&per, &ci);
        publish_truth(p, ci.deadline_ns);
        ufm_loop_timing_t lt;
        std::memset(&lt, 0, sizeof lt);
        lt.header.t_mono_ns = ci.deadline_ns;
        lt.cycle = ci.cycle;
        lt.period_ns = static_cast<int32_t>(period);
        lt.wakeup_latency_ns = static_cast<int32_t>(ci.latency_ns);
        lt.exec_ns = static_cast<int32_t>(ci.exec_ns);
        lt.skipped = ci.skipped;
        lt.miss_cause = static_cast<int8_t>(ci.miss);
        lt.injected_stall_ns = injected_ns;
        lt.misses_wakeup = per.misses_wakeup;
        lt.misses_exec = per.misses_exec;
        ufm_tel_timing(p->tel, &lt);
        if (p->step % 1000 == 0)
            publish_bus(p, ci.deadline_ns);
    }
    return 0;
}

}  // namespace

int main(int argc, char **argv)
{
    static Plant p;
    int r = parse_cli(argc, argv, &p.cli);
    if (r)
        return r == 1 ? 0 : 2;
    char err[512];
    if (ufm_plant_config_load(p.cli.config, &p.cfg, err, sizeof err) != UFM_CFG_OK ||
        load_process(p.cli.config, &p.proc, err, sizeof err) != UFM_CFG_OK) {
        std::fprintf(stderr, "ufm_plant: %s\n", err);
        return 2;
    }
    if (p.cli.model >= 0)
        p.cfg.plant.model = p.cli.model;
    if (p.cli.seed >= 0)
        p.cfg.sensors.seed = static_cast<uint64_t>(p.cli.seed);

    double theta0[2];
    if (ufm_plant_initial_pose(&p.cfg, theta0, err, sizeof err) != 0) {
        std::fprintf(stderr, "ufm_plant: %s\n", err);
        return 2;
    }
    p.plant = ufm_plant_create(&p.cfg, theta0, err, sizeof err);
    if (!p.plant) {
        std::fprintf(stderr, "ufm_plant: %s\n", err);
        return 2;
    }
    const char *spec = p.cli.can ? p.cli.can : p.proc.can;
    const uint32_t ids[] = {UFM_CAN_ID_TORQUE_CMD, UFM_CAN_ID_CTRL_STATUS};
    if (ufm_can_bus_open(spec, ids, 2, &p.bus, err, sizeof err) != UFM_BUS_OK) {
        std::fprintf(stderr, "ufm_plant: %s\n", err);
        ufm_plant_destroy(p.plant);
        return 1;
    }
    ufm_can_mailbox_init(&p.mb, UFM_MSG_BIT(UFM_MSG_TORQUE) | UFM_MSG_BIT(UFM_MSG_CTRL_STATUS));
    p.mb.torque.mode = UFM_TORQUE_MODE_SAFE;
    p.tel = ufm_tel_start("plant", p.cli.lcm_url, static_cast<size_t>(p.proc.telemetry_slots), err, sizeof err);
    if (!p.tel) {
        std::fprintf(stderr, "ufm_plant: %s\n", err);
        ufm_can_bus_close(p.bus);
        ufm_plant_destroy(p.plant);
        return 1;
    }
    struct sigaction sa;
    std::memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    if (!p.cli.no_rt && !p.cli.lockstep) {
        ufm_rt_request_t req = {p.proc.priority, p.proc.cpu, p.proc.lock_memory};
        char warn[512];
        ufm_rt_setup(&req, warn, sizeof warn);
        if (warn[0])
            std::fprintf(stderr, "ufm_plant: %s", warn);
    }
    const double dt = 1.0 / p.proc.rate_hz;
    const double duration = p.cli.duration > 0 ? p.cli.duration : p.cfg.scenario.duration;
    const long long n_steps = std::llround(std::floor(duration / dt + 0.5));
    std::fprintf(stderr, "ufm_plant: %s model on %s, %s, %lld periods of %.3f ms\n",
                 p.cfg.plant.model == UFM_PLANT_BULLET ? "Bullet" : "AMM", ufm_can_bus_name(p.bus),
                 p.cli.lockstep ? "lockstep" : "real-time", n_steps, dt * 1e3);
    ufm_can_watch_init(&p.watch, 100000000);  // at most 10 reports of a kind a second
    event(&p, UFM_EVENT_T_SEV_INFO, UFM_EVENT_T_EV_STARTED, "plant started");
    publish_truth(&p, stamp(&p));
    int rc = p.cli.lockstep ? run_lockstep(&p, dt, n_steps) : run_realtime(&p, dt, n_steps);
    p.watch.min_interval_ns = 0;  // the last counts, whatever the time since the previous ones
    report_faults(&p);
    event(&p, UFM_EVENT_T_SEV_INFO, UFM_EVENT_T_EV_STOPPED, rc ? "plant stopped early" : "plant finished");
    publish_bus(&p, stamp(&p));
    ufm_tel_stop(p.tel);
    ufm_can_bus_close(p.bus);
    ufm_plant_destroy(p.plant);
    return rc;
}
