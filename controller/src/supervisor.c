/* The controller's supervisor (supervisor.h). */
#include "ufm/ctl/supervisor.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

void ufm_sup_init(ufm_sup_t *s, const ufm_sup_params_t *prm)
{
    memset(s, 0, sizeof *s);
    s->prm = *prm;
    s->mode = UFM_SUP_INIT;
}

static void say(ufm_sup_t *s, ufm_sup_severity_t sev, ufm_sup_event_code_t code, double value, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
static void say(ufm_sup_t *s, ufm_sup_severity_t sev, ufm_sup_event_code_t code, double value, const char *fmt, ...)
{
    if (s->n_events >= UFM_SUP_MAX_EVENTS)
        return; /* at most three per call; the caller takes them after each */
    ufm_sup_event_t *e = &s->ev[s->n_events++];
    e->code = code;
    e->severity = sev;
    e->value = value;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->text, sizeof e->text, fmt, ap);
    va_end(ap);
}

static void enter_safe(ufm_sup_t *s, ufm_sup_event_code_t code, const char *why)
{
    if (s->mode == UFM_SUP_SAFE)
        return;
    s->mode = UFM_SUP_SAFE;
    s->good_frames = 0;
    s->plant_released = 0; /* it brakes now; its next "brakes off" follows our recovery */
    say(s, UFM_SUP_ERROR, code, 0.0, "%s", why);
    say(s, UFM_SUP_WARN, UFM_SUP_EV_SAFE_ENTERED, 0.0, "safe state: zero torque, plant brakes");
}

/* Away longer than the sensor watchdog allows - the machine stalled this process: the plant's
 * command watchdog (same span) has braked meanwhile, so predicting through the gap under the held
 * torque would follow an arm that did not move. Safe state; the recovery re-primes. */
static void run(ufm_sup_t *s, const ufm_sup_frames_t *f, int stale)
{
    const double away = (double)(f->skipped + 1) * s->prm.dt;
    char why[128];
    if (away > s->prm.sensor_timeout) {
        snprintf(why, sizeof why, "control loop stalled: %d releases skipped (%.1f ms), beyond sensor_timeout",
                 f->skipped, away * 1e3);
        enter_safe(s, UFM_SUP_EV_DEADLINE_MISS, why);
    } else if (stale) {
        snprintf(why, sizeof why, "no joint frame for %.1f ms: sensor timeout", (double)f->joints_age_ns * 1e-6);
        enter_safe(s, UFM_SUP_EV_SENSOR_TIMEOUT, why);
    }
}

/* Recovery once our commands reach the plant again: recovering while they were still lost had
 * the law and the observer run against a braked arm. */
static void safe(ufm_sup_t *s, const ufm_sup_frames_t *f, int stale)
{
    s->good_frames = (!stale && f->fresh_set) ? s->good_frames + 1 : 0;
    if (s->good_frames >= s->prm.recover_frames && f->commands_arrive) {
        s->restart = 1; /* observers re-primed from the next measurement */
        s->mode = UFM_SUP_RUN;
        say(s, UFM_SUP_INFO, UFM_SUP_EV_SAFE_LEFT, 0.0, "sensors back: running again");
    }
}

void ufm_sup_frames(ufm_sup_t *s, const ufm_sup_frames_t *f)
{
    s->restart = 0;
    const int stale = s->prm.lockstep ? !f->fresh_set : f->joints_age_ns > (int64_t)(s->prm.sensor_timeout * 1e9);
    switch (s->mode) {
    case UFM_SUP_INIT:
        if (!stale && f->have_strain && f->have_clock) {
            s->mode = UFM_SUP_RUN;
            say(s, UFM_SUP_INFO, UFM_SUP_EV_STARTED, 0.0, "first sensor frames: running");
        }
        break;
    case UFM_SUP_RUN: run(s, f, stale); break;
    case UFM_SUP_SAFE: safe(s, f, stale); break;
    }
}

/* Having said "brakes off" while we run, a "brakes on" means its command watchdog held the arm
 * while our observers predicted motion under our torque: the estimate no longer applies. The
 * statuses from before our first command reached it say "brakes on" too; they do not count. */
void ufm_sup_plant_status(ufm_sup_t *s, int braked)
{
    if (s->mode != UFM_SUP_RUN)
        return;
    if (braked && s->plant_released)
        enter_safe(s, UFM_SUP_EV_PLANT_BRAKED, "the plant put its brakes on by itself (command watchdog)");
    else
        s->plant_released = !braked;
}

void ufm_sup_law_error(ufm_sup_t *s, const char *why)
{
    char text[128];
    snprintf(text, sizeof text, "control law: %s", why);
    enter_safe(s, UFM_SUP_EV_LAW_ERROR, text);
}

/* The law tracks x1_hat: an observer that runs away from the encoders (a model that does not fit
 * the plant) can look converged to the law while the arm is not. */
int ufm_sup_innovation(ufm_sup_t *s, double innovation)
{
    s->innovation_run = innovation > s->prm.innovation_max ? s->innovation_run + 1 : 0;
    if (s->innovation_run < s->prm.innovation_cycles)
        return 0;
    char why[128];
    snprintf(why, sizeof why, "observer %.3f rad from the encoders for %d cycles (bound %.3f): estimate diverged",
             innovation, s->innovation_run, s->prm.innovation_max);
    s->innovation_run = 0;
    enter_safe(s, UFM_SUP_EV_ESTIMATE, why);
    return 1;
}

void ufm_sup_deadline(ufm_sup_t *s, int miss, long long cycle, int64_t exec_ns)
{
    if (miss == 0) {
        s->consecutive_misses = 0;
        return;
    }
    say(s, UFM_SUP_WARN, UFM_SUP_EV_DEADLINE_MISS, (double)exec_ns, "deadline miss at cycle %lld (%s, exec %.3f ms)",
        cycle, miss == 2 ? "execution" : "late wake-up", (double)exec_ns * 1e-6);
    if (++s->consecutive_misses >= s->prm.max_misses)
        enter_safe(s, UFM_SUP_EV_DEADLINE_MISS, "repeated deadline misses");
}
