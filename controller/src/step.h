/* The stages of one ufm_ctl_step (ctl.c), private to the library, and what they hand each other.
 * Each stage reads the parameters, the step's input and what the stages before it computed, and
 * writes its own part of ufm_step_t and of the step's copy of the state (committed last). */
#ifndef UFM_CTL_STEP_H
#define UFM_CTL_STEP_H

#include "ufm/ctl/ctl.h"

/* The boundary layer's first mode (fast_mode.c): eta = l . zeta obeys
 * eta'' = -lambda (eta - l . xi_bar) + row . tau_f + d in fast time. */
typedef struct {
    double lambda;   /* smaller eigenvalue of N_qq K~ [1/t_eps^2] */
    double l[2];     /* its left eigenvector, unit length */
    double row[2];   /* l N_qth: eta'' per N m at each joint */
    double Ad[3][3]; /* (eta, eta', d) over one period */
    double bf[3];    /* their response to a forcing held over it */
    double K[3];     /* the observer's gain, filter form */
} ufm_fast_mode_t;

/* Echoes in a row with a window of one shift before the damping form acts again after one that
 * differed or a skip: at its 125-140 Hz mode one period of unknown delay is 45-50 degrees of
 * phase, which turns damping into excitation (docs/fast-subsystem.md); while the delay varies
 * it leaves the mode to its structural damping. Without echoes the assumed delay stands. */
#define UFM_CTL_STEADY_MIN 32

typedef struct {
    /* inputs (guard.c) */
    const ufm_slow_terms_t *st;
    double Minv[2][2];         /* M_thth^-1 */
    ufm_ref_t ref;             /* the reference the law tracks */
    ufm_hosm_gains_t g;        /* slow observer gains and limits (eq. 46) */
    ufm_hosm_limits_t lim;
    double u_none[2];          /* model acceleration under zero torque: before the first command */
    /* the loop's delays (predictor.c) */
    int predicts;              /* ufm_ctl_predicts of this step */
    int periods;               /* periods since the last step: 1 + skipped releases */
    int held_j;                /* periods the echo's command acted beyond its usual one */
    int gap;                   /* periods the slow observer ran to this step's sample (observer.c) */
    /* the estimate for the law (predictor.c) */
    int horizon;               /* periods predicted ahead of the newest sample */
    ufm_hosm_t pr[2];          /* the slow observer predicted over them */
    double x1h[2], x2h[2], x3h[2];
    double e[2], ed[2];        /* tracking error and its rate as the law sees them */
    /* slow law (laws.c) */
    double s[2];               /* the law's sliding variable */
    double a[2];               /* commanded joint acceleration */
    double tau0[2];            /* torque added outside M (NFSMC unscaled) */
    double zi[2];              /* IFTSMC's z (eq. 84) */
    double tau_slow[2];
    /* fast law (fast.c) */
    double tau_f[2], zeta1[2], xi_bar[2], sf[2];
    double NK[2][2];           /* N_qq K~ */
    double zh[3][2];           /* fast observer estimates before their update */
    ufm_fast_mode_t fm;        /* damping form: the mode it acts on */
    double eta_bar;            /* damping form: l . xi_bar */
    double f_mode;             /* damping form: this step's forcing of the mode, for f_hist */
    /* guard (guard.c) */
    double tau_cmd[2], tau[2], dsat[2];
    int any_sat;
    /* the slow observer's prior for the next step (observer.c) */
    double u[2];               /* model acceleration of the applied torque */
    double x2n[2];
} ufm_step_t;

/* guard.c */
ufm_ctl_status_t ufm_step_inputs(const ufm_ctl_params_t *p, const ufm_ctl_state_t *x, const ufm_ctl_input_t *in,
                                 ufm_step_t *w);
void ufm_step_saturate(const ufm_ctl_params_t *p, ufm_step_t *w, ufm_ctl_output_t *out);
int ufm_step_finite(const ufm_step_t *w, const ufm_ctl_state_t *n);

/* observer.c */
double ufm_obs_L(const ufm_ctl_obs_params_t *o, double age);
void ufm_model_accel(const double Minv[2][2], const ufm_slow_terms_t *st, const double tau[2], double u[2]);
int ufm_hist_slot(const ufm_ctl_state_t *x, int age);
const double *ufm_u_of_age(const ufm_ctl_state_t *x, int age, const double u_none[2]);
int ufm_age_before_sample(const ufm_ctl_state_t *n, const ufm_step_t *w, int r);
void ufm_obs_period(const ufm_hosm_gains_t *g, const ufm_hosm_limits_t *lim, ufm_hosm_t z[2], double dt,
                    const double *f, const double u[2]);
void ufm_step_correct(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in, ufm_step_t *w);
void ufm_step_advance(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, ufm_step_t *w);

/* predictor.c */
void ufm_step_delays(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in, ufm_step_t *w);
void ufm_step_predict(const ufm_ctl_params_t *p, const ufm_ctl_state_t *n, const ufm_ctl_input_t *in,
                      ufm_step_t *w);

/* laws.c */
void ufm_step_slow(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, ufm_step_t *w);
void ufm_step_adapt(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in, ufm_step_t *w,
                    ufm_ctl_output_t *out);
int ufm_law_uses_sta(int law);

/* fast.c */
ufm_ctl_status_t ufm_step_fast(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in,
                               ufm_step_t *w);
void ufm_step_fast_observe(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in,
                           ufm_step_t *w);

/* fast_mode.c: the mode of N_qq K~ (@p NK) with the smaller eigenvalue, its discretisation over
 * @p h (fast time) and observer gain for poles at @p pole (0.97, 0.94 of it); -1 if NK has no
 * real positive spectrum. */
int ufm_fast_mode(const double NK[2][2], const double Nqth[2][2], double h, double pole, ufm_fast_mode_t *m);
/* x = (eta, eta', d) one period on under the forcing @p f = lambda eta_bar + row . tau_f. */
void ufm_fast_mode_predict(const ufm_fast_mode_t *m, double x[3], double f);

#endif
