/* What both nodes share (node.h). */
#include "ufm/node.h"

#include <signal.h>
#include <stdio.h>
#include <string.h>

void ufm_node_publish_timing(ufm_tel_t *tel, const ufm_period_t *per, const ufm_cycle_info_t *ci, double t_sim,
                             int32_t injected_ns)
{
    ufm_loop_timing_t lt;
    memset(&lt, 0, sizeof lt);
    lt.header.t_mono_ns = ci->deadline_ns;
    lt.header.t_sim = t_sim;
    lt.cycle = ci->cycle;
    lt.period_ns = (int32_t)per->period_ns;
    lt.wakeup_latency_ns = (int32_t)ci->latency_ns;
    lt.exec_ns = (int32_t)ci->exec_ns;
    lt.skipped = ci->skipped;
    lt.miss_cause = (int8_t)ci->miss;
    lt.misses_wakeup = per->misses_wakeup;
    lt.misses_exec = per->misses_exec;
    lt.injected_stall_ns = injected_ns;
    ufm_tel_timing(tel, &lt);
}

static volatile sig_atomic_t g_stop;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

ufm_node_status_t ufm_node_proc_run(const ufm_node_proc_t *np, ufm_clock_t *clock)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    if (np->rt) {
        char warn[512];
        ufm_rt_setup(np->rt, warn, sizeof warn);
        if (warn[0])
            fprintf(stderr, "%s: %s", np->prog, warn);
    }
    if (np->banner)
        fprintf(stderr, "%s: %s\n", np->prog, np->banner);
    np->start(np->node, ufm_clock_now(clock) + np->period_ns);
    ufm_node_status_t st = UFM_NODE_GO;
    while (!g_stop && st == UFM_NODE_GO)
        st = np->cycle(np->node, &g_stop);
    np->finish(np->node, st, g_stop != 0);
    return st;
}
