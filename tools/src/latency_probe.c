/* latency_probe: one SCHED_FIFO thread per CPU that does nothing but wake at a fixed rate, and
 * records every wake-up later than a threshold with its time. It tells a CPU that was not there
 * for anyone (hypervisor, interrupts, the kernel) from a loop of ours that was late on its own:
 * a loop pinned to CPU k that misses a deadline while the probe on CPU k, at a higher priority,
 * woke late by as much at the same moment, was held up by the machine. cyclictest measures the
 * same latencies but reports no times of the late ones.
 *
 *   latency_probe --out FILE [--cpus 0,1] [--period-us 1000] [--priority 90]
 *                 [--threshold-us 300] [--seconds S]
 *
 * Runs until SIGINT/SIGTERM or --seconds; then writes FILE as CSV (cpu, release_ns on
 * CLOCK_MONOTONIC, latency_ns, skipped releases) and one summary line per CPU on stdout. Its own
 * work is a few microseconds per period; at a priority above the loops it delays them by that. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "ufm/rt.h"

enum { MAX_CPUS = 64, MAX_LATE = 1 << 18 };

typedef struct {
    int64_t release_ns, latency_ns;
    int32_t skipped;
} late_t;

typedef struct {
    int cpu;
    int64_t period_ns, threshold_ns, end_ns;
    int priority;
    /* filled by the thread */
    int rt_ok;
    char warn[256];
    int64_t wakes, max_latency_ns, overflow;
    size_t n_late;
    late_t *late; /* MAX_LATE records, allocated before the thread starts */
} probe_t;

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

static void *run(void *arg)
{
    probe_t *p = arg;
    const ufm_rt_request_t req = {p->priority, p->cpu, 0};
    p->rt_ok = ufm_rt_setup(&req, p->warn, sizeof p->warn) == (UFM_RT_FIFO | UFM_RT_AFFINITY);
    if (!p->rt_ok)
        return NULL; /* a probe under the default scheduler would measure itself */
    ufm_period_t per;
    ufm_period_init(&per, ufm_clock_real(), p->period_ns, ufm_mono_ns() + p->period_ns);
    while (!stop && (p->end_ns == 0 || ufm_mono_ns() < p->end_ns)) {
        ufm_cycle_info_t ci;
        ufm_period_wait(&per, &ci);
        p->wakes++;
        const int64_t lat = ci.latency_ns + ci.skipped * p->period_ns;
        if (lat > p->max_latency_ns)
            p->max_latency_ns = lat;
        if (lat > p->threshold_ns) {
            if (p->n_late < MAX_LATE)
                p->late[p->n_late++] = (late_t){ci.deadline_ns - ci.skipped * p->period_ns, lat, ci.skipped};
            else
                p->overflow++;
        }
        ufm_period_end(&per, &ci);
    }
    return NULL;
}

static void usage(FILE *to)
{
    fprintf(to, "usage: latency_probe --out FILE [--cpus 0,1] [--period-us 1000] [--priority 90]\n"
                "                     [--threshold-us 300] [--seconds S]\n");
}

static int parse_long(const char *s, long lo, long hi, long *v)
{
    char *end;
    errno = 0;
    const long x = strtol(s, &end, 10);
    if (errno || end == s || *end || x < lo || x > hi)
        return -1;
    *v = x;
    return 0;
}

int main(int argc, char **argv)
{
    const char *out = NULL, *cpus = NULL;
    long period_us = 1000, priority = 90, threshold_us = 300, seconds = 0;
    static const struct option opts[] = {
        {"out", required_argument, 0, 'o'},          {"cpus", required_argument, 0, 'c'},
        {"period-us", required_argument, 0, 'p'},    {"priority", required_argument, 0, 'r'},
        {"threshold-us", required_argument, 0, 't'}, {"seconds", required_argument, 0, 's'},
        {"help", no_argument, 0, 'h'},               {0, 0, 0, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        int bad = 0;
        switch (c) {
        case 'o': out = optarg; break;
        case 'c': cpus = optarg; break;
        case 'p': bad = parse_long(optarg, 100, 1000000, &period_us); break;
        case 'r': bad = parse_long(optarg, 1, 99, &priority); break;
        case 't': bad = parse_long(optarg, 1, 10000000, &threshold_us); break;
        case 's': bad = parse_long(optarg, 1, 30L * 24 * 3600, &seconds); break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
        if (bad) {
            const char *name = "?";
            for (const struct option *o = opts; o->name; ++o)
                if (o->val == c)
                    name = o->name;
            fprintf(stderr, "latency_probe: bad value for --%s: '%s'\n", name, optarg);
            usage(stderr);
            return 2;
        }
    }
    if (!out || optind != argc) {
        usage(stderr);
        return 2;
    }
    int cpu[MAX_CPUS], n = 0;
    if (cpus) {
        char *dup = strdup(cpus), *save = NULL;
        for (char *tok = strtok_r(dup, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
            long v;
            if (n == MAX_CPUS || parse_long(tok, 0, CPU_SETSIZE - 1, &v) != 0) {
                fprintf(stderr, "latency_probe: bad CPU list '%s'\n", cpus);
                free(dup);
                return 2;
            }
            cpu[n++] = (int)v;
        }
        free(dup);
    } else {
        const long online = sysconf(_SC_NPROCESSORS_ONLN);
        for (long i = 0; i < online && n < MAX_CPUS; ++i)
            cpu[n++] = (int)i;
    }
    if (n == 0) {
        fprintf(stderr, "latency_probe: no CPU to probe\n");
        return 2;
    }
    FILE *f = fopen(out, "w");
    if (!f) {
        fprintf(stderr, "latency_probe: cannot write %s: %s\n", out, strerror(errno));
        return 1;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    static probe_t probes[MAX_CPUS];
    pthread_t th[MAX_CPUS];
    const int64_t end_ns = seconds ? ufm_mono_ns() + seconds * 1000000000LL : 0;
    for (int i = 0; i < n; ++i) {
        probes[i] = (probe_t){.cpu = cpu[i], .period_ns = period_us * 1000, .threshold_ns = threshold_us * 1000,
                              .end_ns = end_ns, .priority = (int)priority};
        probes[i].late = calloc(MAX_LATE, sizeof(late_t));
        if (!probes[i].late) {
            fprintf(stderr, "latency_probe: out of memory\n");
            return 1;
        }
    }
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
        fprintf(stderr, "latency_probe: warning: mlockall failed (%s): page faults may show as latency\n",
                strerror(errno));
    for (int i = 0; i < n; ++i)
        if (pthread_create(&th[i], NULL, run, &probes[i]) != 0) {
            fprintf(stderr, "latency_probe: cannot start the thread for CPU %d\n", cpu[i]);
            stop = 1;
            n = i;
            break;
        }
    int rc = 0;
    for (int i = 0; i < n; ++i)
        pthread_join(th[i], NULL);
    fprintf(f, "cpu,release_ns,latency_ns,skipped\n");
    for (int i = 0; i < n; ++i) {
        const probe_t *p = &probes[i];
        if (!p->rt_ok) {
            fprintf(stderr, "latency_probe: CPU %d: %s", p->cpu, p->warn[0] ? p->warn : "real-time set-up failed\n");
            rc = 1;
            continue;
        }
        for (size_t k = 0; k < p->n_late; ++k)
            fprintf(f, "%d,%lld,%lld,%d\n", p->cpu, (long long)p->late[k].release_ns,
                    (long long)p->late[k].latency_ns, p->late[k].skipped);
        printf("cpu %d: %lld wake-ups, %zu later than %ld us, worst %.1f us%s\n", p->cpu, (long long)p->wakes,
               p->n_late, threshold_us, p->max_latency_ns * 1e-3, p->overflow ? " (records full: some not kept)" : "");
    }
    if (fclose(f) != 0) {
        fprintf(stderr, "latency_probe: writing %s: %s\n", out, strerror(errno));
        rc = 1;
    }
    for (int i = 0; i < n; ++i)
        free(probes[i].late);
    return rc;
}
