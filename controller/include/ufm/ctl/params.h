/* Parameters of the control library: one struct, filled from explicit values (no defaults in code),
 * checked once by ufm_ctl_params_validate(), the single gate. Per-joint gains are the diagonals of
 * the paper's diagonal gain matrices (C1 = diag(C1[0], C1[1]) etc.).
 *
 * Filling: ufm_ctl_params_clear() marks every field unset (NaN / -1), ufm_ctl_params_set() assigns
 * one by name (the names are those of ufm_ctl_params_key(), e.g. "anfsmc.sigma", "anfsmc.C1"),
 * and validation rejects any field still unset, naming it. The configuration loader maps its keys
 * onto these names; tests fill the struct directly.
 */
#ifndef UFM_CTL_PARAMS_H
#define UFM_CTL_PARAMS_H

#include <stddef.h>

#include "ufm/reference.h"
#include "ufm/ctl/sta.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The slow-subsystem law. */
typedef enum {
    UFM_CTL_ANFSMC = 0, /**< eqs. (41)-(48), the paper's law */
    UFM_CTL_NFTSMC = 1, /**< eqs. (81)-(83) */
    UFM_CTL_IFTSMC = 2, /**< eqs. (84)-(86) */
    UFM_CTL_NFSMC = 3,  /**< eq. (89) with the equivalent law of eq. (48) */
    UFM_CTL_CTPD = 4,   /**< not the paper's: computed-torque PD on the same model and observer, the
                             practitioner's baseline */
    UFM_CTL_N_LAWS
} ufm_ctl_law_t;

/** ANFSMC surface, eqs. (38)-(42). e in [rad]. */
typedef struct {
    double sigma;   /**< (0, 1/e) [rad] */
    double Gamma3;  /**< > 1 */
    double C1[2];   /**< [1/s] */
    double C2[2];   /**< [rad^(1 - Gamma3)/s] */
} ufm_ctl_anfsmc_params_t;

/** NFTSMC, eqs. (81)-(83): s = e + C5 sig^Gamma4(e) + C6 sig^Gamma5(edot). */
typedef struct {
    double C5[2];  /**< > 0 */
    double C6[2];  /**< > 0 */
    double Gamma4; /**< > Gamma5 */
    double Gamma5; /**< in (1, 2), p1/p2 with odd p1, p2 in the paper (5/3) */
} ufm_ctl_nftsmc_params_t;

/** IFTSMC, eqs. (84)-(86): z = edot + C9 e, s = z + C7 int sig^Gamma6(z) + C8 int sig^Gamma7(z). */
typedef struct {
    double C7[2], C8[2], C9[2]; /**< > 0 */
    double Gamma6;              /**< > 1 */
    double Gamma7;              /**< in (0, 1) */
    double I_max;               /**< clamp of both integrals [rad/s * s] */
} ufm_ctl_iftsmc_params_t;

/** NFSMC, eq. (89): tau0 = -C10 sig^Gamma8(s) - C11 sig^Gamma9(s) on the ANFSMC surface. */
typedef struct {
    double C10[2], C11[2]; /**< > 0; [N m] or, if M_scaled, [rad/s^2] */
    double Gamma8;         /**< > 1 */
    double Gamma9;         /**< in (0, 1) */
    int M_scaled;          /**< 1: tau0 = M_thth (..) like tau_re of eq. (48); 0: as eq. (89) writes */
} ufm_ctl_nfsmc_params_t;

/** CTPD, the baseline: the commanded acceleration thetadd_d - Kd edot - Kp e - x3_hat through the
 *  model of eq. (48), as the sliding-mode laws' equivalent part is; s = edot + (Kp / Kd) e is
 *  reported only. */
typedef struct {
    double Kp[2]; /**< > 0 [1/s^2] */
    double Kd[2]; /**< > 0 [1/s] */
} ufm_ctl_ctpd_params_t;

/** Slow HOSM observer, eq. (46). */
typedef struct {
    double L;      /**< bound on the lumped disturbance rate [rad/s^3] */
    double k_acq;  /**< acquisition: the gain is k_acq L (>= 1) when the observer is primed and falls
                        linearly to L over t_acq, while the reaching phase moves the disturbance
                        fastest [-] */
    double t_acq;  /**< [s]; 0: L throughout */
    double x2_max; /**< clamp of x2_hat [rad/s] */
    double x3_max; /**< clamp of x3_hat [rad/s^2] */
    int e_from_x1_hat; /**< 1: e = x1_hat - x1d (filtered); 0: e = measured theta - x1d (paper) */
} ufm_ctl_obs_params_t;

/** Forms of the fast law (ufm_ctl_fast_params_t.form). */
typedef enum {
    UFM_FAST_DAMPING = 0, /**< v = -Kd eta' - Kp (eta - eta_bar) on the boundary layer's first mode */
    UFM_FAST_PAPER = 1    /**< eq. (54): v = N_qq K~ zeta1 - C3 zeta2_hat - C4 sgn(s_f) */
} ufm_fast_form_t;

/** Fast subsystem, eqs. (33), (50)-(54). */
typedef struct {
    int enabled;   /**< 0: tau_fast = 0 for every law (slow law only) */
    int laws;      /**< the laws that add it to their slow torque: bit l for ufm_ctl_law_t l */
    int form;      /**< ufm_fast_form_t */
    int n_modes;   /**< 1: act on mode 1 only (minimum-norm torque), 2: both modes */
    double Kd[2];  /**< damping form: gain on the first boundary-layer mode's rate eta' [1/t_eps]
                        ([0]; [1] unused): zeta_add = Kd / (2 sqrt(lambda)) */
    double Kp[2];  /**< damping form: gain on eta - eta_bar, added stiffness [1/t_eps^2] ([0]) */
    double obs_pole; /**< damping form: the mode observer's poles r, 0.97 r, 0.94 r per period */
    double C3[2];  /**< paper form: surface gain, fast time [1/t_eps] */
    double C4[2];  /**< paper form: switching gain [1/t_eps^2 in zeta units] */
    double L;      /**< fast observer disturbance-rate bound [zeta units / t_eps^3] */
    double zeta2_max; /**< clamp of zeta2_hat */
    double zeta3_max; /**< clamp of zeta3_hat */
    double tau_max;   /**< clamp of |tau_fast| per joint [N m] */
} ufm_ctl_fast_params_t;

/** Everything the library needs. */
typedef struct {
    int law;                       /**< ufm_ctl_law_t */
    double dt;                     /**< control period [s], > 0 */
    double tau_max[2];             /**< actuator limit per joint [N m] */
    double det_tol;                /**< relative determinant guard of the 2x2 inverses [-] */
    ufm_ref_params_t ref;      /**< reference circle (eq. 80) */
    ufm_ctl_anfsmc_params_t anfsmc;
    ufm_ctl_nftsmc_params_t nftsmc;
    ufm_ctl_iftsmc_params_t iftsmc;
    ufm_ctl_nfsmc_params_t nfsmc;
    ufm_ctl_ctpd_params_t ctpd;
    ufm_ctl_sta_params_t sta;      /**< shared by ANFSMC, NFTSMC, IFTSMC */
    ufm_ctl_obs_params_t obs;
    ufm_ctl_fast_params_t fast;
} ufm_ctl_params_t;

/** Status of every library call. */
typedef enum {
    UFM_CTL_OK = 0,
    UFM_CTL_E_NULL,          /**< a required pointer is NULL */
    UFM_CTL_E_PARAMS,        /**< parameters fail validation */
    UFM_CTL_E_UNKNOWN_KEY,   /**< ufm_ctl_params_set: no such parameter */
    UFM_CTL_E_ARITY,         /**< ufm_ctl_params_set: wrong number of values */
    UFM_CTL_E_INPUT,         /**< a non-finite measurement or time, or a negative count in delay */
    UFM_CTL_E_SLOW_TERMS,    /**< non-finite model terms, or eps <= 0 / K_q <= 0 */
    UFM_CTL_E_SINGULAR,      /**< M_thth, N_qq or N_qtheta singular to working accuracy */
    UFM_CTL_E_NONFINITE,     /**< the law produced a non-finite torque or state */
    UFM_CTL_E_NOT_INIT,      /**< step before init */
    UFM_CTL_N_STATUS
} ufm_ctl_status_t;

/** Short English text for a status code (never NULL). */
const char *ufm_ctl_strerror(ufm_ctl_status_t st);

/** Mark every field of p unset (doubles NaN, ints -1) so validation names what was not given. */
void ufm_ctl_params_clear(ufm_ctl_params_t *p);

/**
 * Set parameter `key` from n values (n = 1 for scalars and flags, 2 for per-joint gains).
 * Flags and enums take integral values (law: 0..3 as ufm_ctl_law_t). Returns UFM_CTL_OK,
 * UFM_CTL_E_UNKNOWN_KEY or UFM_CTL_E_ARITY (value not checked here: validation is the gate).
 */
ufm_ctl_status_t ufm_ctl_params_set(ufm_ctl_params_t *p, const char *key, const double *values,
                                    int n);

/**
 * Name and arity of the i-th parameter (0 <= i < ufm_ctl_params_count()), NULL past the end:
 * lets a loader enumerate and require every key.
 */
const char *ufm_ctl_params_key(size_t i, int *n_values);

/** Number of named parameters. */
size_t ufm_ctl_params_count(void);

/**
 * The single gate: UFM_CTL_OK, or UFM_CTL_E_PARAMS with a one-line message naming the parameter
 * written to msg (if non-NULL, msg_len > 0). Checks every field the selected law and the shared
 * parts use, including sigma in (0, 1/e), Gamma3 > 1, the reference geometry and condition (67)
 * on K1_0 and K_m (for the laws that use the adaptive STA).
 */
ufm_ctl_status_t ufm_ctl_params_validate(const ufm_ctl_params_t *p, char *msg, size_t msg_len);

/** Right-hand side of condition (67): (mu + 4 kappa^2 + 2 kappa delta)^2 / (8 mu kappa). */
double ufm_ctl_K1_bound67(const ufm_ctl_sta_params_t *sta);

#ifdef __cplusplus
}
#endif
#endif
