#define _GNU_SOURCE
#include "ufm/rt.h"

#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

int64_t ufm_mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

int64_t ufm_real_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void append(char *buf, size_t len, const char *what, int err, const char *consequence)
{
    if (!buf || !len)
        return;
    size_t used = strlen(buf);
    if (used + 1 >= len)
        return;
    snprintf(buf + used, len - used, "warning: %s failed (%s): %s\n", what, strerror(err), consequence);
}

/* Touch a stack region now so that page faults happen at set-up, not in the first cycles. */
static void prefault_stack(void)
{
    volatile unsigned char stack[256 * 1024];
    for (size_t i = 0; i < sizeof stack; i += 4096)
        stack[i] = 0;
}

int ufm_rt_setup(const ufm_rt_request_t *req, char *warn, size_t warn_len)
{
    int got = 0;
    if (warn && warn_len)
        warn[0] = '\0';
    if (req->lock_memory) {
        if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
            got |= UFM_RT_MLOCK;
            prefault_stack();
        } else {
            append(warn, warn_len, "mlockall", errno, "page faults may delay cycles");
        }
    }
    if (req->cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(req->cpu, &set);
        int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
        if (e == 0)
            got |= UFM_RT_AFFINITY;
        else
            append(warn, warn_len, "CPU affinity", e, "the thread may migrate");
    }
    if (req->fifo_priority > 0) {
        struct sched_param sp = {.sched_priority = req->fifo_priority};
        int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
        if (e == 0)
            got |= UFM_RT_FIFO;
        else
            append(warn, warn_len, "SCHED_FIFO", e,
                   "running under the default scheduler, expect larger wake-up latencies (run as "
                   "root or grant CAP_SYS_NICE)");
    }
    return got;
}

void ufm_period_init(ufm_period_t *p, ufm_clock_t *clock, int64_t period_ns, int64_t start_ns)
{
    memset(p, 0, sizeof *p);
    p->clock = clock;
    p->period_ns = period_ns;
    p->start_ns = start_ns;
    p->cycle = -1;
}

void ufm_period_wait(ufm_period_t *p, ufm_cycle_info_t *info)
{
    int64_t next = p->cycle + 1;
    int64_t release = p->start_ns + next * p->period_ns;
    int64_t now = ufm_clock_now(p->clock);
    int32_t skipped = 0;
    if (now - release > p->period_ns) {
        /* Too late for `next` and at least one more release: resume at the latest past one. */
        int64_t latest = (now - p->start_ns) / p->period_ns;
        skipped = (int32_t)(latest - next);
        next = latest;
        release = p->start_ns + next * p->period_ns;
    }
    ufm_clock_sleep_until(p->clock, release);
    p->wake_ns = ufm_clock_now(p->clock);
    p->wake_cpu_ns = ufm_clock_cpu(p->clock);
    p->cycle = next;
    p->skipped_total += skipped;
    info->cycle = next;
    info->deadline_ns = release;
    info->latency_ns = p->wake_ns - release;
    info->skipped = skipped;
    info->exec_ns = 0;
    info->exec_cpu_ns = 0;
    info->miss = UFM_MISS_NONE;
}

void ufm_period_end(ufm_period_t *p, ufm_cycle_info_t *info)
{
    int64_t end = ufm_clock_now(p->clock);
    info->exec_ns = end - p->wake_ns;
    info->exec_cpu_ns = ufm_clock_cpu(p->clock) - p->wake_cpu_ns;
    if (end > info->deadline_ns + p->period_ns) {
        if (info->exec_cpu_ns > p->period_ns) {
            info->miss = UFM_MISS_EXEC;
            p->misses_exec++;
        } else {
            info->miss = UFM_MISS_WAKEUP;
            p->misses_wakeup++;
        }
    }
}
