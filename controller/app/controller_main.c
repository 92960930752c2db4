/* ufm_controller: the fixed-rate controller process. It owns the command line, the real clock,
 * the CAN transport and telemetry; the node (ctl_node.h) is what runs in each cycle, and the
 * control law under it is the pure library under controller/src.
 *
 * Two ways to pace it:
 *   real-time (default): absolute CLOCK_MONOTONIC deadlines at rate_hz, latest sensor values,
 *     SCHED_FIFO / affinity / mlockall when permitted (a warning when not);
 *   --lockstep: one cycle per sensor set from the plant (joint and strain frames with the same
 *     rolling counter), the torque answered with that counter: deterministic, as fast as the
 *     machine allows.
 */
#define _GNU_SOURCE
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl_config.h"
#include "ctl_node.h"
#include "ufm/can_bus.h"
#include "ufm/node.h"
#include "ufm/rt.h"
#include "ufm/telemetry.h"

typedef struct {
    const char *config;
    const char *can;        /* overrides [controller] can */
    const char *lcm_url;
    int law;                /* -1: from the configuration */
    int no_rt;              /* 1: do not ask for SCHED_FIFO / affinity / mlockall */
    ufm_ctl_node_opts_t node;
} cli_t;

static void usage(FILE *to)
{
    fprintf(to,
            "usage: ufm_controller --config FILE [options]\n"
            "  --can SPEC          socketcan:<ifname> | loopback[:<group>:<port>] (default: [controller] can)\n"
            "  --lockstep          one cycle per sensor set from the plant (deterministic)\n"
            "  --law NAME          ANFSMC | NFTSMC | IFTSMC | NFSMC | CTPD (default: [ctl] law)\n"
            "  --duration S        stop when the mission time (the plant's) reaches S seconds\n"
            "                      (default: [scenario] duration)\n"
            "  --lcm-url URL       LCM provider for telemetry (default: $LCM_DEFAULT_URL or LCM's)\n"
            "  --no-rt             do not ask for SCHED_FIFO, affinity or mlockall (lockstep never does)\n"
            "  --max-misses N      consecutive deadline misses that force the safe state (default 10)\n"
            "  --inject-stall C:P[:N]  test hook: from cycle C on, stall N cycles (default 1) for P\n"
            "                      periods each, busy inside the control path\n");
}

static int parse_cli(int argc, char **argv, cli_t *c)
{
    memset(c, 0, sizeof *c);
    c->law = -1;
    ufm_ctl_node_opts_default(&c->node);
    static const struct option opts[] = {
        {"config", required_argument, 0, 'c'}, {"can", required_argument, 0, 'b'},
        {"lockstep", no_argument, 0, 'l'},     {"law", required_argument, 0, 'w'},
        {"duration", required_argument, 0, 'd'}, {"lcm-url", required_argument, 0, 'u'},
        {"no-rt", no_argument, 0, 'n'},        {"inject-stall", required_argument, 0, 's'},
        {"max-misses", required_argument, 0, 'm'}, {"help", no_argument, 0, 'h'}, {0, 0, 0, 0}};
    for (int o; (o = getopt_long(argc, argv, "c:b:lw:d:u:ns:m:h", opts, NULL)) != -1;) {
        char *end = NULL;
        switch (o) {
        case 'c': c->config = optarg; break;
        case 'b': c->can = optarg; break;
        case 'l': c->node.lockstep = 1; break;
        case 'w':
            if ((c->law = ufm_ctl_law_parse(optarg)) < 0) {
                fprintf(stderr, "ufm_controller: --law '%s': use ANFSMC, NFTSMC, IFTSMC, NFSMC or CTPD\n", optarg);
                return 2;
            }
            break;
        case 'd':
            c->node.duration = strtod(optarg, &end);
            if (!*optarg || *end || !(c->node.duration > 0) || !isfinite(c->node.duration)) {
                fprintf(stderr, "ufm_controller: --duration needs seconds > 0, got '%s'\n", optarg);
                return 2;
            }
            break;
        case 'u': c->lcm_url = optarg; break;
        case 'n': c->no_rt = 1; break;
        case 's':
            c->node.stall_count = 1;
            if (sscanf(optarg, "%ld:%lf:%ld", &c->node.stall_cycle, &c->node.stall_periods, &c->node.stall_count) < 2 ||
                c->node.stall_cycle < 0 || !(c->node.stall_periods > 0) || c->node.stall_count < 1) {
                fprintf(stderr, "ufm_controller: --inject-stall needs CYCLE:PERIODS[:COUNT], got '%s'\n", optarg);
                return 2;
            }
            break;
        case 'm':
            c->node.max_misses = (int)strtol(optarg, &end, 10);
            if (!*optarg || *end || c->node.max_misses < 1) {
                fprintf(stderr, "ufm_controller: --max-misses needs a positive integer\n");
                return 2;
            }
            break;
        case 'h': usage(stdout); return 1;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc) {
        fprintf(stderr, "ufm_controller: unexpected argument '%s'\n", argv[optind]);
        usage(stderr);
        return 2;
    }
    if (!c->config) {
        fprintf(stderr, "ufm_controller: --config FILE is required\n");
        usage(stderr);
        return 2;
    }
    return 0;
}

static void start(void *n, int64_t first) { ufm_ctl_node_start(n, first); }
static ufm_node_status_t cycle(void *n, volatile sig_atomic_t *stop) { return ufm_ctl_node_cycle(n, stop); }
static void finish(void *n, ufm_node_status_t last, int by_signal)
{
    (void)last;
    ufm_ctl_node_finish(n, by_signal);
}

int main(int argc, char **argv)
{
    static cli_t cli;
    int r = parse_cli(argc, argv, &cli);
    if (r)
        return r == 1 ? 0 : 2;
    char err[512];
    static ufm_ctl_config_t cfg; /* large; static keeps it off the stack */
    if (ufm_ctl_config_load(cli.config, &cfg, err, sizeof err) != UFM_CFG_OK) {
        fprintf(stderr, "ufm_controller: %s\n", err);
        return 2;
    }
    if (cli.law >= 0) {
        cfg.ctl.law = cli.law;
        char msg[256];
        if (ufm_ctl_params_validate(&cfg.ctl, msg, sizeof msg) != UFM_CTL_OK) {
            fprintf(stderr, "ufm_controller: --law %s: %s\n", ufm_ctl_law_name(cli.law), msg);
            return 2;
        }
    }
    const char *spec = cli.can ? cli.can : cfg.proc.can;
    /* No id filter: every frame on the bus reaches the mailbox, which counts what is not ours. */
    ufm_can_bus_t *bus = NULL;
    if (ufm_can_bus_open(spec, NULL, 0, &bus, err, sizeof err) != UFM_BUS_OK) {
        fprintf(stderr, "ufm_controller: %s\n", err);
        return 1;
    }
    ufm_tel_t *tel = ufm_tel_start("controller", cli.lcm_url, (size_t)cfg.proc.telemetry_slots, err, sizeof err);
    if (!tel) {
        fprintf(stderr, "ufm_controller: %s\n", err);
        ufm_can_bus_close(bus);
        return 1;
    }
    ufm_clock_t *clock = ufm_clock_real();
    ufm_ctl_node_t *node = ufm_ctl_node_create(&cfg, &cli.node, bus, tel, clock, err, sizeof err);
    if (!node) {
        fprintf(stderr, "ufm_controller: %s\n", err);
        ufm_tel_stop(tel);
        ufm_can_bus_close(bus);
        return 2;
    }
    const ufm_rt_request_t req = {cfg.proc.priority, cfg.proc.cpu, cfg.proc.lock_memory};
    char banner[256];
    snprintf(banner, sizeof banner, "%s on %s, %s, %.0f Hz", ufm_ctl_law_name(cfg.ctl.law), ufm_can_bus_name(bus),
             cli.node.lockstep ? "lockstep" : "real-time", cfg.proc.rate_hz);
    /* Lockstep is paced by the plant, not a clock: real-time scheduling buys it nothing (as the plant). */
    const ufm_node_proc_t np = {"ufm_controller", node, start, cycle, finish, (int64_t)llround(1e9 * cfg.ctl.dt),
                                cli.no_rt || cli.node.lockstep ? NULL : &req, banner};
    ufm_node_proc_run(&np, clock);
    ufm_ctl_node_destroy(node);
    ufm_tel_stop(tel);
    ufm_can_bus_close(bus);
    return 0;
}
