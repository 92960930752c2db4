/* slow_terms: the controller's model terms (model/include/ufm/slow_terms.h) at a pose, and the
 * boundary layer's modes: the eigenvalues of N_qq K~ (K~ = eps^2 K_q) are the fast subsystem's
 * squared frequencies in fast time t/eps, its modes with the joints free under the frozen torque;
 * beside them the modes with the joints clamped (M_qq^-1 K_q).
 *
 *   slow_terms --config FILE [--theta TH1,TH2]      (default: the plant's start in the scenario)
 *
 * Prints one JSON object. */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ufm/amm.h"
#include "ufm/arm_config.h"
#include "ufm/config.h"
#include "ufm/reference.h"
#include "ufm/scenario.h"

/* Square roots of the eigenvalues of a 2x2 matrix with a real, positive spectrum (a product of
 * two symmetric positive definite ones), ascending. */
static void sqrt_eig2(const double a[2][2], double out[2])
{
    const double tr = a[0][0] + a[1][1], det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    const double disc = sqrt(fmax(0.0, 0.25 * tr * tr - det));
    out[0] = sqrt(0.5 * tr - disc);
    out[1] = sqrt(0.5 * tr + disc);
}

static void print_2x2(const char *name, const double m[2][2], const char *sep)
{
    printf("  \"%s\": [[%.6g, %.6g], [%.6g, %.6g]]%s\n", name, m[0][0], m[0][1], m[1][0], m[1][1], sep);
}

/* The plant's start: the reference at t = 0 plus [scenario]'s initial offsets (as the plant). */
static int start_pose(const char *config, const ufm_arm_params_t *ap, double th[2], char *err, size_t n)
{
    static ufm_scenario_t s;
    double elbow = 1.0;
    const ufm_cfg_key_t keys[] = {{"ref", "elbow", UFM_CFG_DOUBLE, &elbow, -1.0, 1.0}};
    if (ufm_scenario_load(config, &s, err, n) != UFM_CFG_OK || ufm_cfg_load(config, keys, 1, err, n) != UFM_CFG_OK)
        return -1;
    const ufm_ref_params_t rp = {s.task_y_joint1, s.circle_x, s.circle_y, s.circle_r, s.circle_rate,
                                 s.circle_phase, ap->l1, ap->l2, elbow};
    if (ufm_ref_check(&rp) != UFM_REF_OK) {
        snprintf(err, n, "%s: the reference circle is not reachable by the arm", config);
        return -1;
    }
    ufm_ref_start(&rp, s.theta0_offset, th);
    return 0;
}

int main(int argc, char **argv)
{
    const char *config = NULL;
    double th[2] = {NAN, NAN};
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--config") == 0 && i + 1 < argc) {
            config = argv[++i];
        } else if (strcmp(argv[i], "--theta") == 0 && i + 1 < argc) {
            if (sscanf(argv[++i], "%lf,%lf", &th[0], &th[1]) != 2 || !isfinite(th[0]) || !isfinite(th[1])) {
                fprintf(stderr, "slow_terms: --theta wants two numbers, TH1,TH2 [rad]\n");
                return 2;
            }
        } else {
            fprintf(stderr, "usage: slow_terms --config FILE [--theta TH1,TH2]\n");
            return 2;
        }
    }
    if (!config) {
        fprintf(stderr, "usage: slow_terms --config FILE [--theta TH1,TH2]\n");
        return 2;
    }
    static ufm_arm_params_t ap;
    static ufm_amm_model_t model;
    char err[512];
    if (ufm_arm_params_load(config, &ap, err, sizeof err) != UFM_CFG_OK) {
        fprintf(stderr, "slow_terms: %s\n", err);
        return 2;
    }
    if (isnan(th[0]) && start_pose(config, &ap, th, err, sizeof err) != 0) {
        fprintf(stderr, "slow_terms: %s\n", err);
        return 2;
    }
    ufm_carrier_t c;
    memset(&c, 0, sizeof c);
    const double dth[2] = {0.0, 0.0};
    ufm_slow_terms_t st;
    if (ufm_amm_init(&ap, &model) != UFM_MODEL_OK || ufm_slow_terms_fill(&model, th, dth, &c, &st) != UFM_MODEL_OK) {
        fprintf(stderr, "slow_terms: the model could not be evaluated at theta = (%g, %g)\n", th[0], th[1]);
        return 1;
    }
    const double e2 = st.eps * st.eps;
    /* free: the boundary layer, N_qq K~; clamped: the joints held, M_qq^-1 K_q */
    double nk[2][2], mk[2][2], w_free[2], w_clamped[2];
    const double det_m = st.M_qq[0][0] * st.M_qq[1][1] - st.M_qq[0][1] * st.M_qq[1][0];
    const double m_inv[2][2] = {{st.M_qq[1][1] / det_m, -st.M_qq[0][1] / det_m},
                                {-st.M_qq[1][0] / det_m, st.M_qq[0][0] / det_m}};
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
            nk[i][j] = st.N_qq[i][j] * e2 * st.K_q[j];
            mk[i][j] = m_inv[i][j] * st.K_q[j];
        }
    sqrt_eig2(nk, w_free);
    sqrt_eig2(mk, w_clamped);
    printf("{\n  \"theta\": [%.6g, %.6g],\n  \"eps\": %.6g,\n  \"K_q\": [%.6g, %.6g],\n", th[0], th[1], st.eps,
           st.K_q[0], st.K_q[1]);
    print_2x2("M_qq", st.M_qq, ",");
    print_2x2("N_qq", st.N_qq, ",");
    print_2x2("N_qth", st.N_qth, ",");
    print_2x2("N_qq_Ktilde", nk, ",");
    printf("  \"boundary_layer_omega_fast\": [%.6g, %.6g],\n", w_free[0], w_free[1]);
    printf("  \"boundary_layer_hz\": [%.6g, %.6g],\n", w_free[0] / st.eps / (2 * M_PI), w_free[1] / st.eps / (2 * M_PI));
    printf("  \"clamped_hz\": [%.6g, %.6g]\n}\n", w_clamped[0] / (2 * M_PI), w_clamped[1] / (2 * M_PI));
    return 0;
}
