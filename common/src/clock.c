#define _GNU_SOURCE
#include "ufm/clock.h"

#include <errno.h>
#include <string.h>
#include <time.h>

static int64_t read_clock(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int64_t real_now(ufm_clock_t *c)
{
    (void)c;
    return read_clock(CLOCK_MONOTONIC);
}

static int64_t real_cpu(ufm_clock_t *c)
{
    (void)c;
    return read_clock(CLOCK_THREAD_CPUTIME_ID);
}

static void real_sleep_until(ufm_clock_t *c, int64_t t_ns)
{
    (void)c;
    struct timespec ts = {.tv_sec = (time_t)(t_ns / 1000000000), .tv_nsec = (long)(t_ns % 1000000000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}

static void real_busy(ufm_clock_t *c, int64_t ns)
{
    const int64_t until = real_now(c) + ns;
    while (real_now(c) < until) {
    }
}

static const ufm_clock_ops_t real_ops = {real_now, real_cpu, real_sleep_until, real_busy};
static ufm_clock_t real_clock = {&real_ops}; /* stateless: one for the whole process */

ufm_clock_t *ufm_clock_real(void) { return &real_clock; }

/* --- virtual ------------------------------------------------------------------------------ */

static ufm_vclock_t *vc_of(ufm_clock_t *c) { return (ufm_vclock_t *)c; }

static int64_t v_now(ufm_clock_t *c) { return vc_of(c)->now_ns; }

static int64_t v_cpu(ufm_clock_t *c) { return vc_of(c)->cpu_ns; }

/* The end of a preemption covering t (at <= t < at + len), or t. */
static int64_t after_preempt(const ufm_vclock_t *vc, int64_t t)
{
    for (int i = 0; i < vc->n_preempt; ++i)
        if (vc->preempt_at[i] <= t && t < vc->preempt_at[i] + vc->preempt_len[i])
            return vc->preempt_at[i] + vc->preempt_len[i];
    return t;
}

static void v_sleep_until(ufm_clock_t *c, int64_t t_ns)
{
    ufm_vclock_t *vc = vc_of(c);
    if (t_ns > vc->now_ns)
        vc->now_ns = t_ns;
    vc->now_ns = after_preempt(vc, vc->now_ns); /* woken late: the host had the CPU */
}

/* Work of ns CPU time from now: every preemption that begins before it is done delays it. */
static void v_busy(ufm_clock_t *c, int64_t ns)
{
    ufm_vclock_t *vc = vc_of(c);
    int64_t t = after_preempt(vc, vc->now_ns);
    int64_t left = ns;
    for (int i = 0; i < vc->n_preempt && left > 0; ++i) {
        const int64_t at = vc->preempt_at[i];
        if (at < t)
            continue;
        if (at >= t + left)
            break;
        left -= at - t;
        t = at + vc->preempt_len[i];
    }
    vc->now_ns = t + left;
    vc->cpu_ns += ns;
}

static const ufm_clock_ops_t virtual_ops = {v_now, v_cpu, v_sleep_until, v_busy};

void ufm_vclock_init(ufm_vclock_t *vc, int64_t t0_ns)
{
    memset(vc, 0, sizeof *vc);
    vc->base.ops = &virtual_ops;
    vc->now_ns = t0_ns;
}

int ufm_vclock_preempt(ufm_vclock_t *vc, int64_t at_ns, int64_t len_ns)
{
    if (vc->n_preempt >= UFM_VCLOCK_MAX_PREEMPT || len_ns <= 0)
        return -1;
    int k = 0;
    while (k < vc->n_preempt && vc->preempt_at[k] < at_ns)
        ++k;
    if ((k > 0 && vc->preempt_at[k - 1] + vc->preempt_len[k - 1] > at_ns) ||
        (k < vc->n_preempt && at_ns + len_ns > vc->preempt_at[k]))
        return -1;
    for (int i = vc->n_preempt; i > k; --i) {
        vc->preempt_at[i] = vc->preempt_at[i - 1];
        vc->preempt_len[i] = vc->preempt_len[i - 1];
    }
    vc->preempt_at[k] = at_ns;
    vc->preempt_len[k] = len_ns;
    vc->n_preempt++;
    return 0;
}

int64_t ufm_vclock_wake(const ufm_vclock_t *vc, int64_t t_ns)
{
    return after_preempt(vc, t_ns > vc->now_ns ? t_ns : vc->now_ns);
}
