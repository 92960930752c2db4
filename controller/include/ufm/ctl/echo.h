/* The loop's delays, from the plant's echo: which command acted before each sample.
 *
 * A sample reaches the controller 0-2 periods late and a command acts over a period some periods
 * after its step; the plant's joint frame names the command it applied over the period before
 * the sample (its 4-bit counter: the echo). This module keeps the bookkeeping of commands sent and
 * samples received and tells each step (ufm_ctl_delay_t) how old that command is, how far apart
 * the samples are and how many releases were skipped; the law's observer does the rest
 * (ufm_ctl_input_t.delay). Pure: fixed-size state, no clock, no I/O.
 *
 * Every cycle:  ufm_echo_cycle(e, skipped);
 *               a fresh joint sample: ufm_echo_frame (counters, the process) or ufm_echo_sample
 *               (indices, simulations that know them);
 *               the law (re)starts: ufm_echo_run(e);
 *               step with ufm_echo_delay(e); then ufm_echo_sent(e, counter) for the command.
 */
#ifndef UFM_CTL_ECHO_H
#define UFM_CTL_ECHO_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** An echo is taken as known for commands younger than this many steps (a plant holding a
 *  command 16 periods old is 4 periods from its command watchdog; 4-bit counters alias beyond). */
#define UFM_CTL_LAG_MAX 16

/** Periods a step makes up at most (bounds its execution time; the sensor timeout comes first):
 *  skipped releases and sample gaps beyond it are told as this. */
#define UFM_CTL_MAX_SKIP 64

/** ufm_echo_sample's @p acted when no command has reached the plant yet (zero torque). */
#define UFM_ECHO_NONE (-1LL)
/** ... when the echo names no command this node knows. */
#define UFM_ECHO_UNKNOWN (-2LL)

/** What one step is told about the loop's delays. */
typedef struct {
    int skipped;          /**< releases skipped before this step (the plant held the last command
                               over them) */
    int sample_gap;       /**< periods between this sample and the one before (0: not known) */
    int applied_lag;      /**< the command that acted over the period before this sample was sent
                               applied_lag steps before the last one (0: the last step's own);
                               -1: not known (no fresh sample, no echo, or too old) */
    long long echo_shift; /**< the sample's index minus that command's (any offset: only its
                               changes count; the commonest is the usual delay) */
} ufm_ctl_delay_t;

/** The bookkeeping (caller-owned, fixed size). */
typedef struct {
    int use_echo;              /**< 0: every echo unknown ([controller] torque_echo = 0) */
    long long n_sent;          /**< commands sent */
    long long sent_at[16];     /**< index of the last command sent with each counter (-1: none) */
    long long run_from;        /**< index of the first command of the law's run */
    int have_sample;
    long long sample;          /**< index of the newest sample */
    long long sample_cycle;    /**< the cycle it came in (ufm_echo_frame) */
    uint8_t sample_counter;    /**< its counter (ufm_echo_frame) */
    uint8_t last_echo;         /**< the echo counter of the newest frame ... */
    int echo_moves;            /**< ... and the fresh frames in a row in which it moved on */
    int skipped;               /**< this cycle: releases skipped before it */
    int fresh;                 /**< this cycle: a fresh sample came */
    int gap;                   /**< ... that many periods after the one before (0: not known) */
    long long acted;           /**< ... with the echo: index of the command, or UFM_ECHO_* */
} ufm_echo_t;

/** Start: nothing sent, nothing received. @p use_echo 0 makes every echo unknown. */
void ufm_echo_init(ufm_echo_t *e, int use_echo);

/** A cycle begins, @p skipped releases after the last one (0 in lockstep). */
void ufm_echo_cycle(ufm_echo_t *e, int skipped);

/** The law (re)starts: the next command sent is the first of its run. Commands before it (the
 *  safe state's zero torque) count as the one before the run's first. */
void ufm_echo_run(ufm_echo_t *e);

/** A torque command went out with rolling counter @p counter (low 4 bits). */
void ufm_echo_sent(ufm_echo_t *e, uint8_t counter);

/** A fresh joint sample in cycle @p cycle, with its rolling counter and the plant's echo (both
 *  4-bit). The gap to the sample before is the counters' difference taken modulo 16 as near the
 *  cycles since as it comes; one the cycles cannot explain (beyond @p slack periods of late
 *  frames bunching up) is a sender's fault and the cycles count instead. */
void ufm_echo_frame(ufm_echo_t *e, long long cycle, uint8_t counter, uint8_t applied, int slack);

/** A fresh sample by index (a simulation that counts samples and commands itself): @p acted is
 *  the index of the command that acted over the period before it, or UFM_ECHO_NONE/UNKNOWN. */
void ufm_echo_sample(ufm_echo_t *e, long long sample, long long acted);

/** What this cycle's step is told. */
ufm_ctl_delay_t ufm_echo_delay(const ufm_echo_t *e);

/** 1 when our commands reach the plant: its echo moved on with each of the last two fresh
 *  frames (a held echo says they do not; one command is sent every cycle). */
int ufm_echo_commands_arrive(const ufm_echo_t *e);

#ifdef __cplusplus
}
#endif
#endif
