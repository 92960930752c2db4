/* What both nodes share (node.h). */
#include "ufm/node.h"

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
