// ufm_plant: the plant-simulator process. It owns the command line, the real clock, the CAN
// transport and telemetry; the node (plant_node.h) is what runs in each exchange period
// (1 / [timing] rate_hz): send the sensor frames of the current state -> get the torque command
// -> advance the model one period -> publish the truth on LCM.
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

#include "plant_node.h"

extern "C" {
#include "ufm/rt.h"
}

namespace {


void start(void *n, int64_t first) { ufm_plant_node_start(static_cast<ufm_plant_node_t *>(n), first); }
ufm_node_status_t cycle(void *n, volatile sig_atomic_t *stop)
{
    return ufm_plant_node_cycle(static_cast<ufm_plant_node_t *>(n), stop);
}
int failed(ufm_node_status_t st) { return st == UFM_NODE_ERROR || st == UFM_NODE_LOST; }
void finish(void *n, ufm_node_status_t last, int) { ufm_plant_node_finish(static_cast<ufm_plant_node_t *>(n), failed(last)); }

struct Cli {
    const char *config = nullptr;
    const char *can = nullptr;
    const char *lcm_url = nullptr;
    int model = -1;
    int no_rt = 0;
    int departures = 0;
    long long seed = -1;
    ufm_plant_node_opts_t node;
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
                 "  --departures     print how the plant departs from the controller's model ([truth]), or\n"
                 "                   \"none\", and exit\n"
                 "  --inject-stall S:P[:N[:E]]  test hook (real time): from step S on, N stalls (default 1)\n"
                 "                   of P periods, one every E steps (default 1), busy in the loop\n");
}

int parse_cli(int argc, char **argv, Cli *c)
{
    ufm_plant_node_opts_default(&c->node);
    static const struct option opts[] = {
        {"config", required_argument, nullptr, 'c'}, {"can", required_argument, nullptr, 'b'},
        {"model", required_argument, nullptr, 'm'},  {"lockstep", no_argument, nullptr, 'l'},
        {"duration", required_argument, nullptr, 'd'}, {"seed", required_argument, nullptr, 's'},
        {"lcm-url", required_argument, nullptr, 'u'}, {"no-rt", no_argument, nullptr, 'n'},
        {"inject-stall", required_argument, nullptr, 'S'}, {"departures", no_argument, nullptr, 'D'},
        {"help", no_argument, nullptr, 'h'},          {nullptr, 0, nullptr, 0}};
    for (int o; (o = getopt_long(argc, argv, "c:b:m:ld:s:u:nhS:D", opts, nullptr)) != -1;) {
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
        case 'l': c->node.lockstep = 1; break;
        case 'd':
            c->node.duration = std::strtod(optarg, &end);
            if (!*optarg || *end || !(c->node.duration > 0) || !std::isfinite(c->node.duration)) {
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
            const int n = std::sscanf(optarg, "%lld:%lf:%lld:%lld%c", &c->node.stall_step, &c->node.stall_periods,
                                      &c->node.stall_count, &c->node.stall_every, &tail);
            if (n < 2 || n > 4 || c->node.stall_step < 0 || !(c->node.stall_periods > 0) || !(c->node.stall_periods < 1000) ||
                c->node.stall_count < 1 || c->node.stall_every < 1) {
                std::fprintf(stderr, "ufm_plant: --inject-stall needs STEP:PERIODS[:COUNT[:EVERY]], got '%s'\n", optarg);
                return 2;
            }
            break;
        }
        case 'n': c->no_rt = 1; break;
        case 'D': c->departures = 1; break;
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

}  // namespace

int main(int argc, char **argv)
{
    static Cli cli;
    int r = parse_cli(argc, argv, &cli);
    if (r)
        return r == 1 ? 0 : 2;
    char err[512];
    static ufm_plant_config_t cfg;
    static ufm_plant_process_t proc;
    if (ufm_plant_config_load(cli.config, &cfg, err, sizeof err) != UFM_CFG_OK ||
        ufm_plant_process_load(cli.config, &proc, err, sizeof err) != UFM_CFG_OK) {
        std::fprintf(stderr, "ufm_plant: %s\n", err);
        return 2;
    }
    if (cli.departures) {
        std::printf("%s\n", cfg.truth.departures);
        return 0;
    }
    if (cli.model >= 0)
        cfg.plant.model = cli.model;
    if (cli.seed >= 0)
        cfg.sensors.seed = static_cast<uint64_t>(cli.seed);
    if (cfg.truth.n_departures)
        std::fprintf(stderr, "ufm_plant: departs from the controller's model ([truth]): %s\n", cfg.truth.departures);
    const char *spec = cli.can ? cli.can : proc.can;
    // No id filter: every frame on the bus reaches the mailbox, which counts what is not ours.
    ufm_can_bus_t *bus = nullptr;
    if (ufm_can_bus_open(spec, nullptr, 0, &bus, err, sizeof err) != UFM_BUS_OK) {
        std::fprintf(stderr, "ufm_plant: %s\n", err);
        return 1;
    }
    ufm_tel_t *tel = ufm_tel_start("plant", cli.lcm_url, static_cast<size_t>(proc.telemetry_slots), err, sizeof err);
    if (!tel) {
        std::fprintf(stderr, "ufm_plant: %s\n", err);
        ufm_can_bus_close(bus);
        return 1;
    }
    ufm_clock_t *clock = ufm_clock_real();
    ufm_plant_node_t *node = ufm_plant_node_create(&cfg, &proc, &cli.node, bus, tel, clock, err, sizeof err);
    if (!node) {
        std::fprintf(stderr, "ufm_plant: %s\n", err);
        ufm_tel_stop(tel);
        ufm_can_bus_close(bus);
        return 2;
    }
    const ufm_rt_request_t req = {proc.priority, proc.cpu, proc.lock_memory};
    char banner[256];
    std::snprintf(banner, sizeof banner, "%s model on %s, %s, %lld periods of %.3f ms", ufm_plant_node_model_name(node),
                  ufm_can_bus_name(bus), cli.node.lockstep ? "lockstep" : "real-time", ufm_plant_node_steps(node),
                  1e3 / proc.rate_hz);
    const ufm_node_proc_t np = {"ufm_plant", node, start, cycle, finish, std::llround(1e9 / proc.rate_hz),
                                cli.no_rt || cli.node.lockstep ? nullptr : &req, banner};
    const int rc = failed(ufm_node_proc_run(&np, clock));
    ufm_plant_node_destroy(node);
    ufm_tel_stop(tel);
    ufm_can_bus_close(bus);
    return rc;
}
