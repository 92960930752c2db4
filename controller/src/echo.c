/* The loop's delays from the plant's echo (echo.h). */
#include "ufm/ctl/echo.h"

#include <stdlib.h>
#include <string.h>

void ufm_echo_init(ufm_echo_t *e, int use_echo)
{
    memset(e, 0, sizeof *e);
    e->use_echo = use_echo;
    for (int i = 0; i < 16; ++i)
        e->sent_at[i] = -1;
    e->acted = UFM_ECHO_UNKNOWN;
}

void ufm_echo_cycle(ufm_echo_t *e, int skipped)
{
    e->skipped = skipped > 0 ? skipped : 0;
    e->fresh = 0;
    e->gap = 0;
    e->acted = UFM_ECHO_UNKNOWN;
}

void ufm_echo_run(ufm_echo_t *e) { e->run_from = e->n_sent; }

void ufm_echo_sent(ufm_echo_t *e, uint8_t counter) { e->sent_at[counter & 0x0F] = e->n_sent++; }

void ufm_echo_frame(ufm_echo_t *e, long long cycle, uint8_t counter, uint8_t applied, int slack)
{
    long long gap = 1; /* the first sample: no counter before it */
    if (e->have_sample) {
        const long long since = cycle - e->sample_cycle;
        gap = (counter - e->sample_counter) & 0x0F;
        while (gap + 8 < since)
            gap += 16;
        if (gap == 0 || llabs(gap - since) > slack)
            gap = since < 1 ? 1 : since;
    }
    if (gap > UFM_CTL_MAX_SKIP)
        gap = UFM_CTL_MAX_SKIP;
    e->fresh = 1;
    e->gap = (int)gap;
    e->sample += gap;
    e->have_sample = 1;
    e->sample_cycle = cycle;
    e->sample_counter = counter;
    e->echo_moves = applied != e->last_echo ? e->echo_moves + 1 : 0;
    e->last_echo = applied;
    const long long at = e->sent_at[applied & 0x0F];
    e->acted = at < 0 ? UFM_ECHO_UNKNOWN : at;
}

void ufm_echo_sample(ufm_echo_t *e, long long sample, long long acted)
{
    e->fresh = 1;
    e->gap = e->have_sample ? (int)(sample - e->sample) : 0;
    e->sample = sample;
    e->have_sample = 1;
    e->acted = acted;
}

ufm_ctl_delay_t ufm_echo_delay(const ufm_echo_t *e)
{
    ufm_ctl_delay_t d = {e->skipped, e->fresh && e->gap > 0 ? e->gap : 0, -1, 0};
    if (!e->fresh || !e->use_echo || e->acted == UFM_ECHO_UNKNOWN || e->n_sent - 1 - e->acted >= UFM_CTL_LAG_MAX)
        return d;
    /* A command from before the run (or none yet): the one before the run's first, as far as
     * the law can tell - it applied none of the law's commands. */
    const long long at = e->acted < e->run_from ? e->run_from - 1 : e->acted;
    d.applied_lag = (int)(e->n_sent - 1 - at);
    d.echo_shift = e->sample - at;
    return d;
}

int ufm_echo_commands_arrive(const ufm_echo_t *e) { return e->echo_moves >= 2; }
