/* can_record: writes every frame seen on a UFM-HIL transport in candump's log format, so that
 * can-utils (canplayer, log2asc) and `python -m cantools decode protocol/ufm.dbc` read it, on a
 * loopback bus as on SocketCAN. Runs until SIGINT/SIGTERM, --count frames or --duration seconds.
 *
 *   can_record --can loopback --out bus.log [--iface-name vcan0] [--count N] [--duration S]
 */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ufm/can_bus.h"

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

static void usage(FILE *to)
{
    fprintf(to, "usage: can_record --can SPEC --out FILE [--iface-name NAME] [--count N] [--duration S]\n"
                "  SPEC: socketcan:<ifname> | loopback[:<group>:<port>]\n");
}

int main(int argc, char **argv)
{
    const char *spec = NULL, *out = NULL, *iface = NULL;
    long long count = -1;
    double duration = -1.0;
    static const struct option opts[] = {
        {"can", required_argument, 0, 'c'},   {"out", required_argument, 0, 'o'},
        {"iface-name", required_argument, 0, 'i'}, {"count", required_argument, 0, 'n'},
        {"duration", required_argument, 0, 'd'}, {"help", no_argument, 0, 'h'}, {0, 0, 0, 0}};
    for (int c; (c = getopt_long(argc, argv, "c:o:i:n:d:h", opts, NULL)) != -1;) {
        char *end = NULL;
        switch (c) {
        case 'c': spec = optarg; break;
        case 'o': out = optarg; break;
        case 'i': iface = optarg; break;
        case 'n':
            count = strtoll(optarg, &end, 10);
            if (!*optarg || *end || count < 1) { fprintf(stderr, "can_record: --count needs a positive integer\n"); return 2; }
            break;
        case 'd':
            duration = strtod(optarg, &end);
            if (!*optarg || *end || !(duration > 0)) { fprintf(stderr, "can_record: --duration needs seconds > 0\n"); return 2; }
            break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (!spec || !out || optind != argc) {
        usage(stderr);
        return 2;
    }
    char err[256];
    ufm_can_bus_t *bus = NULL;
    if (ufm_can_bus_open(spec, NULL, 0, &bus, err, sizeof err) != UFM_BUS_OK) {
        fprintf(stderr, "can_record: %s\n", err);
        return 1;
    }
    FILE *f = strcmp(out, "-") == 0 ? stdout : fopen(out, "w");
    if (!f) {
        fprintf(stderr, "can_record: cannot write %s: %s\n", out, strerror(errno));
        ufm_can_bus_close(bus);
        return 1;
    }
    struct sigaction sa = {.sa_handler = on_signal};
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    if (!iface)
        iface = ufm_can_bus_name(bus);
    struct timespec t0, t;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    long long n = 0;
    while (!stop && (count < 0 || n < count)) {
        if (duration > 0) {
            clock_gettime(CLOCK_MONOTONIC, &t);
            if ((double)(t.tv_sec - t0.tv_sec) + 1e-9 * (double)(t.tv_nsec - t0.tv_nsec) >= duration)
                break;
        }
        ufm_can_frame_t fr;
        ufm_bus_status_t st = ufm_can_bus_recv(bus, &fr, 100000000);
        if (st == UFM_BUS_TIMEOUT)
            continue;
        if (st == UFM_BUS_E_DOWN) {
            /* An outage is part of what a recording should show, not its end: the same socket
             * receives again once the interface is up. */
            fprintf(stderr, "can_record: %s went down; recording on\n", iface);
            continue;
        }
        if (st != UFM_BUS_OK) {
            if (errno == EINTR)
                continue;
            fprintf(stderr, "can_record: receive failed: %s\n", strerror(errno));
            break;
        }
        char line[64];
        if (ufm_can_log_format(&fr, iface, line, sizeof line) > 0)
            fprintf(f, "%s\n", line);
        ++n;
    }
    ufm_can_bus_stats_t s = ufm_can_bus_stats(bus);
    fprintf(stderr, "can_record: %lld frames, %llu dropped by the kernel, %llu malformed\n", n,
            (unsigned long long)s.rx_dropped, (unsigned long long)s.rx_malformed);
    if (f != stdout)
        fclose(f);
    ufm_can_bus_close(bus);
    return 0;
}
