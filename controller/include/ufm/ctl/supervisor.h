/* The controller's supervisor: its modes (INIT, RUN, SAFE), when it enters the safe state and
 * when it leaves it. Safe state: zero torque in mode SAFE, on which the plant brakes. It is
 * entered when the joint frames stop for sensor_timeout, when a stall of the loop outlasted it,
 * on max_misses deadline misses in a row, when the law reports an error, when the observer runs
 * away from the encoders (innovation watch), and when the plant braked by itself after it had
 * let go; it is left after recover_frames good sensor sets in a row once our commands reach
 * the plant again, the law restarted. Pure: the caller feeds what the cycle saw and reports the
 * events it queues. */
#ifndef UFM_CTL_SUPERVISOR_H
#define UFM_CTL_SUPERVISOR_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double dt;              /**< control period [s] */
    double sensor_timeout;  /**< [s] */
    int recover_frames;     /**< good sensor sets in a row that end the safe state */
    double innovation_max;  /**< |theta - x1_hat| beyond this [rad] ... */
    int innovation_cycles;  /**< ... for this many fresh cycles in a row: estimate diverged */
    int max_misses;         /**< deadline misses in a row that force the safe state */
    int lockstep;           /**< 1: a cycle without its sensor set is stale, whatever the time */
} ufm_sup_params_t;

typedef enum { UFM_SUP_INIT = 0, UFM_SUP_RUN = 1, UFM_SUP_SAFE = 2 } ufm_sup_mode_t;

/** What an event says; the node maps these to its telemetry codes. */
typedef enum {
    UFM_SUP_EV_STARTED,        /**< first sensor frames: running */
    UFM_SUP_EV_SAFE_ENTERED,
    UFM_SUP_EV_SAFE_LEFT,
    UFM_SUP_EV_DEADLINE_MISS,  /**< a miss, repeated misses, or a stall beyond sensor_timeout */
    UFM_SUP_EV_SENSOR_TIMEOUT,
    UFM_SUP_EV_LAW_ERROR,      /**< the law's step failed (a non-finite value never reaches the bus) */
    UFM_SUP_EV_ESTIMATE,       /**< the observer diverged from the encoders */
    UFM_SUP_EV_PLANT_BRAKED    /**< the plant put its brakes on by itself */
} ufm_sup_event_code_t;

typedef enum { UFM_SUP_INFO = 0, UFM_SUP_WARN = 1, UFM_SUP_ERROR = 2 } ufm_sup_severity_t;

typedef struct {
    ufm_sup_event_code_t code;
    ufm_sup_severity_t severity;
    double value;           /**< a figure that goes with it (exec time [ns] of a miss), else 0 */
    char text[128];
} ufm_sup_event_t;

/** What one cycle's frames say. */
typedef struct {
    int fresh_set;          /**< the cycle's joint sample (lockstep: its whole sensor set) came */
    int skipped;            /**< releases this loop missed before the cycle (real time) */
    int64_t joints_age_ns;  /**< since the last joint frame (INT64_MAX: none yet) */
    int have_strain;        /**< a gauge frame has come */
    int have_clock;         /**< a plant status has given the mission clock */
    int commands_arrive;    /**< the plant's echo moves on with our commands (ufm_echo_commands_arrive) */
} ufm_sup_frames_t;

#define UFM_SUP_MAX_EVENTS 4

typedef struct {
    ufm_sup_params_t prm;
    ufm_sup_mode_t mode;
    int good_frames;        /**< good sensor sets in a row while SAFE */
    int innovation_run;     /**< fresh cycles in a row with |theta - x1_hat| > innovation_max */
    int plant_released;     /**< the plant has said "brakes off" since we last went safe */
    int consecutive_misses;
    int restart;            /**< set by the call that left the safe state: restart the law */
    int n_events;           /**< events queued since the caller last took them (ev[0..n-1]) */
    ufm_sup_event_t ev[UFM_SUP_MAX_EVENTS];
} ufm_sup_t;

void ufm_sup_init(ufm_sup_t *s, const ufm_sup_params_t *prm);

/** The frames of a cycle are in: the sensor watchdog and the mode machine. */
void ufm_sup_frames(ufm_sup_t *s, const ufm_sup_frames_t *f);

/** A fresh plant status: @p braked 1 when it says its brakes are on. */
void ufm_sup_plant_status(ufm_sup_t *s, int braked);

/** The law's step failed with @p why. */
void ufm_sup_law_error(ufm_sup_t *s, const char *why);

/** A fresh sample @p innovation [rad] from the observer's prior for its time. Returns 1 when it
 *  made the estimate diverged (the safe state entered). */
int ufm_sup_innovation(ufm_sup_t *s, double innovation);

/** The cycle's deadline: @p miss 0 none, 1 a late wake-up, 2 our execution. */
void ufm_sup_deadline(ufm_sup_t *s, int miss, long long cycle, int64_t exec_ns);

/** 1 while the plant's brakes hold the joints as far as we know (ufm_ctl_input_t.held). */
static inline int ufm_sup_held(const ufm_sup_t *s) { return !s->plant_released; }

#ifdef __cplusplus
}
#endif
#endif
