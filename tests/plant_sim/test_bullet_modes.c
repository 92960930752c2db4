/* Natural frequencies of link 2 in the Bullet model against the Euler-Bernoulli beam (SPEC
 * section 2 check figures), at 1e-4 s and at the configured step, and the structural damping the
 * dampers give. Joints 1, 2 are held (prescribed zero rate, i.e. clamped), link 2 starts in the
 * shape of one beam mode, and the frequency is the spectral peak of the tip deflection over 1 s.
 * Stated: within 1 % of the beam (issue #17), and in air within 0.1 % of what the trapezoidal
 * rule makes of the chain's own eigenfrequency f: 2 atan(pi f dt) / (2 pi dt), its only error
 * being the period's lengthening (no numerical damping, no other error of the scheme). The
 * references are the test's own: the beam's frequency equation solved here (beam_root), the
 * damping measured from the decay; a finer chain (N = 20) rings closer to the beam than N = 10. */
#include <check.h>
#include <stdlib.h>

#include "plant_test_util.h"
#include "ufm_check.h"

enum { kSamples = 10000 };

/* Elastic joint angles that put link 2 in beam mode i with tip amplitude amp: the rotation at
 * spring j is the curvature there times dx. */
static void mode_shape_angles(ufm_bullet_t *h, int i, double amp, double *ang, int n, double L)
{
    const double dx = L / n, hh = 1e-3;
    for (int j = 0; j < n; ++j) {
        const double x = (j + 0.5) * dx;
        const double c = (ufm_bullet_mode_shape(h, i, x + hh) - 2.0 * ufm_bullet_mode_shape(h, i, x) +
                          ufm_bullet_mode_shape(h, i, x - hh)) / (hh * hh);
        ang[j] = amp * c * dx;
    }
}

/* Runs n steps with the joints held and returns the history of the tip deflection (mode < 0)
 * or of the modal coordinate q[mode] in w. */
static void run_free(ufm_bullet_t *h, double *w, int n, int mode)
{
    ufm_bullet_input_t in = {{0, 0}, {1, 1}, {0, 0}, pt_carrier_rest(), {0, 0}};
    ufm_bullet_state_t st;
    for (int k = 0; k < n; ++k) {
        ck_assert_int_eq(ufm_bullet_step(h, &in), UFM_BULLET_OK);
        ufm_bullet_get_state(h, &st);
        w[k] = mode < 0 ? st.tip_deflection : st.q[mode];
    }
}

/* The steps the frequencies are checked at: the reference 1e-4 s and the plant's configured one. */
static int test_steps(double dt[2])
{
    dt[0] = 1e-4;
    dt[1] = pt_configured_dt();
    ck_assert_msg(dt[1] > 0.0, "no [plant] dt_bullet from %s", UFM_CONFIG_FILE);
    return dt[1] == dt[0] ? 1 : 2;
}

/* A plant with the joints held at step dt, link 2 in beam mode i (tip amplitude amp) about its
 * start (the static sag when sag is set), run free for 1 s: the spectral peak of the tip
 * deflection (modal < 0) or of q[modal] [Hz]. */
static double free_freq_n(const ufm_arm_params_t *p, double dt, int n_el, int i, double amp, int sag, int modal,
                          ufm_bullet_info_t *info)
{
    ufm_bullet_options_t o;
    ufm_bullet_default_options(&o);
    o.dt = dt;
    if (n_el > 0)
        o.n_elements = n_el;
    ufm_bullet_t *h = pt_make(p, &o, 0.0, 0.0, pt_carrier_rest());
    ck_assert_ptr_nonnull(h);
    ufm_bullet_get_info(h, info);
    double ang[UFM_BULLET_MAX_ELEMENTS], ang0[UFM_BULLET_MAX_ELEMENTS] = {0};
    if (sag) {
        ck_assert_int_eq(ufm_bullet_set_static_deflection(h), UFM_BULLET_OK);
        ufm_bullet_get_elastic(h, ang0, NULL, UFM_BULLET_MAX_ELEMENTS);
    }
    mode_shape_angles(h, i, amp, ang, info->n_elements, p->l2);
    for (int j = 0; j < info->n_elements; ++j) ang[j] += ang0[j];
    ck_assert_int_eq(ufm_bullet_set_elastic(h, ang, NULL, info->n_elements), UFM_BULLET_OK);
    const int n = (int)lround(1.0 / dt);
    double *w = malloc(sizeof(double) * (size_t)n);
    ck_assert_ptr_nonnull(w);
    run_free(h, w, n, modal);
    const double f = pt_peak_freq(w, n, dt, 5.0, 500.0);
    free(w);
    ufm_bullet_destroy(h);
    return f;
}

static double free_freq(const ufm_arm_params_t *p, double dt, int i, double amp, int sag, int modal,
                        ufm_bullet_info_t *info)
{
    return free_freq_n(p, dt, 0, i, amp, sag, modal, info);
}

static double beam_root(double mu, int n);

/* Mode i of the clamped-free beam with the arm's tip mass, from the frequency equation solved
 * here (beam_root), in air [Hz]. */
static double beam_freq(const ufm_arm_params_t *p, int i)
{
    const double bl = beam_root(p->m_tip / (p->rho2 * p->l2), i + 1);
    return bl * bl * sqrt(p->EI / (p->rho2 * pow(p->l2, 4))) / (2 * PT_PI);
}

static void check_freqs(double m_tip, const double f_spec[2])
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    p.m_tip = m_tip;
    p.zeta[0] = p.zeta[1] = 0.0;
    double dts[2];
    const int nd = test_steps(dts);
    for (int s = 0; s < nd; ++s)
        for (int i = 0; i < 2; ++i) {
            ufm_bullet_info_t info;
            const double dt = dts[s], f = free_freq(&p, dt, i, 1e-3, 0, -1, &info);
            const double fb = beam_freq(&p, i), fc = info.chain_freq[i];
            const double f_trap = atan(PT_PI * fc * dt) / (PT_PI * dt);
            printf("m_tip = %.1f kg, mode %d, dt %.1e s: Bullet %.2f Hz; beam %.2f Hz (SPEC %.1f), "
                   "error %+.2f %%; chain eigenvalue %.2f Hz, by the trapezoidal rule %.2f Hz (%+.3f %%)\n",
                   m_tip, i + 1, dt, f, fb, f_spec[i], 100.0 * (f - fb) / fb, fc, f_trap,
                   100.0 * (f - f_trap) / f_trap);
            ck_assert_double_lt(fabs(fb - f_spec[i]) / f_spec[i], 0.002);
            ck_assert_double_lt(fabs(info.beam_freq[i] - fb) / fb, 1e-6); /* what the plant reports */
            ck_assert_double_lt(fabs(f - fb) / fb, 0.01);
            ck_assert_double_lt(fabs(f - f_trap) / f_trap, 0.001);
        }
}

START_TEST(freq_in_air_tip_2kg)
{
    const double f[2] = {28.5, 193.6};
    check_freqs(2.0, f);
}
END_TEST

START_TEST(freq_in_air_no_tip)
{
    const double f[2] = {36.7, 229.9};
    check_freqs(0.0, f);
}
END_TEST

/* Frequency equation of the clamped-free beam with tip mass (SPEC section 3), solved here
 * independently of the plant: the n-th root beta L by bisection between 0.1 and 12. */
static double beam_root(double mu, int n)
{
    int found = 0;
    double a = 0.1;
    double fa = 1.0 / cosh(a) + cos(a) + mu * a * (cos(a) * tanh(a) - sin(a));
    for (double b = a + 0.01; b < 12.0; b += 0.01) {
        const double fb = 1.0 / cosh(b) + cos(b) + mu * b * (cos(b) * tanh(b) - sin(b));
        if ((fa < 0) != (fb < 0) && ++found == n) {
            double lo = b - 0.01, hi = b;
            for (int it = 0; it < 100; ++it) {
                const double m = 0.5 * (lo + hi);
                const double fm = 1.0 / cosh(m) + cos(m) + mu * m * (cos(m) * tanh(m) - sin(m));
                if ((fm < 0) == (fa < 0))
                    lo = m;
                else
                    hi = m;
            }
            return 0.5 * (lo + hi);
        }
        fa = fb;
    }
    return NAN;
}

/* Submerged: the added mass rho_f C_M A_d per metre moves with link 2 (the tip mass is not
 * wetted), so the beam's frequencies are those of density rho2 + rho_f C_M A_d with the same tip
 * mass. Small amplitude, so the quadratic drag hardly matters. */
START_TEST(freq_in_water_tip_2kg)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.zeta[0] = p.zeta[1] = 0.0;
    const double rho = p.rho2 + p.rho_f * p.C_M * p.A_d;
    double dts[2];
    const int nd = test_steps(dts);
    for (int s = 0; s < nd; ++s)
        for (int i = 0; i < 2; ++i) {
            const double bl = beam_root(p.m_tip / (rho * p.l2), i + 1);
            const double f_wet = bl * bl * sqrt(p.EI / (rho * pow(p.l2, 4))) / (2 * PT_PI);
            ufm_bullet_info_t info;
            const double f = free_freq(&p, dts[s], i, 1e-4, 1, i, &info);
            const double err = (f - f_wet) / f_wet;
            printf("in water, m_tip 2 kg, mode %d, dt %.1e s: Bullet %.2f Hz, wet beam %.2f Hz, error "
                   "%+.2f %%; in air %.2f Hz, so the water lowers it by %.1f %%\n",
                   i + 1, dts[s], f, f_wet, 100 * err, info.beam_freq[i], 100 * (1 - f / info.beam_freq[i]));
            ck_assert_double_lt(fabs(err), 0.01);
        }
}
END_TEST

/* Structural damping: free decay of the modal coordinate q_i (the plant's projection onto beam
 * mode i) after exciting mode i, in air; a least-squares line through the logarithms of its
 * peaks gives zeta_i, against zeta = (0.01, 0.10). */
START_TEST(structural_damping)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    double *w = malloc(sizeof(double) * kSamples);
    ck_assert_ptr_nonnull(w);
    for (int i = 0; i < 2; ++i) {
        ufm_bullet_t *h = pt_make(&p, NULL, 0.0, 0.0, pt_carrier_rest());
        ck_assert_ptr_nonnull(h);
        ufm_bullet_info_t info;
        ufm_bullet_get_info(h, &info);
        /* Start from the static sag plus the mode, so the decay is about the sag. */
        ck_assert_int_eq(ufm_bullet_set_static_deflection(h), UFM_BULLET_OK);
        double ang[UFM_BULLET_MAX_ELEMENTS], ang0[UFM_BULLET_MAX_ELEMENTS];
        ufm_bullet_get_elastic(h, ang0, NULL, UFM_BULLET_MAX_ELEMENTS);
        ufm_bullet_state_t st;
        ufm_bullet_get_state(h, &st);
        const double w_static = st.q[i];
        mode_shape_angles(h, i, 1e-3, ang, info.n_elements, p.l2);
        for (int j = 0; j < info.n_elements; ++j) ang[j] += ang0[j];
        ufm_bullet_set_elastic(h, ang, NULL, info.n_elements);
        const int n = i == 0 ? kSamples : 500;
        run_free(h, w, n, i);
        /* Peaks of |q - q_static|, then a least-squares line through their logarithms. */
        double sx = 0, sy = 0, sxx = 0, sxy = 0;
        int np = 0;
        for (int k = 1; k + 1 < n; ++k) {
            const double a = fabs(w[k - 1] - w_static), b = fabs(w[k] - w_static),
                         c = fabs(w[k + 1] - w_static);
            if (b > a && b >= c && b > 1e-7) {
                const double t = k * 1e-4, y = log(b);
                sx += t;
                sy += y;
                sxx += t * t;
                sxy += t * y;
                ++np;
            }
        }
        const double slope = (np * sxy - sx * sy) / (np * sxx - sx * sx);
        const double wn = 2.0 * PT_PI * info.chain_freq[i];
        const double zeta = -slope / wn;
        printf("damping mode %d: measured zeta %.4f from %d peaks, target %.3f, design "
               "eigenvalue %.4f (dampers c_j = k (%.3g + %.3g x_j/l2) s)\n",
               i + 1, zeta, np, p.zeta[i], info.chain_zeta[i], info.damper_beta,
               info.damper_gamma);
        /* measured from the decay, not the design eigenvalue the plant reports (printed):
         * within 0.3 % for both modes */
        ck_assert_double_lt(fabs(zeta - p.zeta[i]) / p.zeta[i], 0.03);
        ufm_bullet_destroy(h);
    }
    free(w);
}
END_TEST

/* A finer chain converges to the beam: with N = 20 elements the first two frequencies of the free
 * ring (measured, as above) are closer to the beam's (beam_root) than with N = 10. */
START_TEST(finer_chain_converges)
{
    ufm_arm_params_t p = ufm_spec_arm_params();
    p.water = 0;
    p.zeta[0] = p.zeta[1] = 0.0;
    for (int i = 0; i < 2; ++i) {
        ufm_bullet_info_t info;
        const double fb = beam_freq(&p, i), f10 = free_freq_n(&p, 1e-4, 10, i, 1e-3, 0, -1, &info),
                     f20 = free_freq_n(&p, 1e-4, 20, i, 1e-3, 0, -1, &info);
        printf("mode %d: N = 10 %.3f Hz, N = 20 %.3f Hz, beam %.3f Hz\n", i + 1, f10, f20, fb);
        ck_assert_double_lt(fabs(f20 - fb), fabs(f10 - fb));
    }
}
END_TEST

int main(void)
{
    Suite *s = suite_create("bullet_modes");
    TCase *tc = tcase_create("core");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, freq_in_air_tip_2kg);
    tcase_add_test(tc, freq_in_air_no_tip);
    tcase_add_test(tc, freq_in_water_tip_2kg);
    tcase_add_test(tc, structural_damping);
    tcase_add_test(tc, finer_chain_converges);
    suite_add_tcase(s, tc);
    return ufm_check_run(s, CK_VERBOSE, CK_FORK_GETENV);
}
