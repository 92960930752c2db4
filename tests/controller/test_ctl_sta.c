/* Adaptive super-twisting (eqs. 43-45) on the scalar plant sdot = u + d(t) at 1 kHz, with
 * d = 1 + 2 sin(2t) + 3 sin(10 t) (|d'| <= 34, unknown to the law: K2 at K1 = K_m is too
 * small for it, so K1 has to adapt). Stated bands: after 2 s, max |s| <= 0.2 and
 * mean |s| <= 0.05 (alpha_a = 0.02; K1 falls while |s| < alpha_a until s escapes, then grows back:
 * the paper's band alpha_m > alpha_a; measured max 0.12, mean 0.035). Under uniform measurement noise of +-0.01 (below alpha_a) K1 stays bounded
 * over 60 s (below 60, far from K_max = 200); with noise +-0.05 (above alpha_a) K1 climbs to
 * K_max, the failure SPEC warns of. */
#include <check.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fixture.h"
#include "step.h" /* ufm_step_adapt */
#include "ufm/ctl/sta.h"
#include "ufm_check.h"

typedef struct {
    double s_max_late, s_mean_late, K1_max, K1_end, K1_min_late, w_max;
} sta_run_t;

static sta_run_t run(const ufm_ctl_sta_params_t *p, double T, double noise)
{
    ufm_sta_t x = {p->K1_0, 0.0};
    double s = 1.0;
    const double dt = 1e-3;
    uint64_t seed = 777;
    sta_run_t r = {0, 0, 0, 0, 1e9, 0};
    long nl = 0;
    const long n = lround(T / dt);
    for (long k = 0; k < n; ++k) {
        const double t = k * dt;
        const double sm = s + noise * fx_uniform(&seed);
        const double u = ufm_sta_u(&x, sm);
        ufm_sta_update(p, &x, sm, dt, 0, 0);
        /* exact integral of u + d over the period (u held) */
        const double Id = dt + (cos(2.0 * t) - cos(2.0 * (t + dt))) +
                          0.3 * (cos(10.0 * t) - cos(10.0 * (t + dt)));
        s += u * dt + Id;
        if (t >= 2.0) {
            r.s_max_late = fmax(r.s_max_late, fabs(s));
            r.s_mean_late += fabs(s);
            ++nl;
            r.K1_min_late = fmin(r.K1_min_late, x.K1);
        }
        r.K1_max = fmax(r.K1_max, x.K1);
        r.w_max = fmax(r.w_max, fabs(x.w));
    }
    r.K1_end = x.K1;
    r.s_mean_late /= (double)nl;
    return r;
}

static ufm_ctl_sta_params_t gains(void)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    return p.sta;
}

START_TEST(test_settles)
{
    ufm_ctl_sta_params_t p = gains();
    for (int form = 0; form < 2; ++form) {
        p.K2_form = form;
        const sta_run_t r = run(&p, 20.0, 0.0);
        printf("STA (%s): max |s| on [2, 20] s = %.3e, mean %.3e, K1 max %.2f, K1 on [2, 20] >= %.2f, end %.2f,"
               " |w| max %.2f\n", form ? "K2 = 2 kappa K1" : "K2 = 2 kappa K1 + mu + 4 kappa^2",
               r.s_max_late, r.s_mean_late, r.K1_max, r.K1_min_late, r.K1_end, r.w_max);
        fflush(stdout);
        ck_assert_double_lt(r.s_max_late, 0.2);
        ck_assert_double_lt(r.s_mean_late, 0.05);
        /* K1 adapts: from K1_0 = 30 it falls while s stays in the band and is held above K_m
         * by the escapes (measured, both forms: at least 6.6 and 7.6 on [2, 20] s, 13.1 and
         * 13.5 at the end), never by the clamp at K_m = 4 */
        ck_assert_double_gt(r.K1_min_late, p.K_m + 1.0);
        ck_assert_double_lt(r.K1_end, 0.6 * p.K1_0);
        ck_assert_double_lt(r.K1_max, p.K_max);
    }
    ck_assert_double_eq_tol(ufm_sta_K2(&p, 10.0), 20.0, 1e-15); /* eq. (45) */
    p.K2_form = UFM_CTL_K2_PROOF;
    ck_assert_double_eq_tol(ufm_sta_K2(&p, 10.0), 25.0, 1e-15);
}
END_TEST

START_TEST(test_noise_bounded)
{
    const ufm_ctl_sta_params_t p = gains();
    const sta_run_t r = run(&p, 60.0, 0.01);
    printf("STA, noise +-0.01: max |s| on [2, 60] s = %.3e, mean %.3e, K1 max %.2f, end %.2f\n",
           r.s_max_late, r.s_mean_late, r.K1_max, r.K1_end);
    ck_assert_double_lt(r.K1_max, 60.0);
    ck_assert_double_lt(r.s_max_late, 0.2);
    const sta_run_t bad = run(&p, 60.0, 0.05);
    printf("STA, noise +-0.05 (> alpha_a): K1 max %.2f, end %.2f (K_max %.0f)\n", bad.K1_max,
           bad.K1_end, p.K_max);
    fflush(stdout);
    ck_assert_double_ge(bad.K1_max, p.K_max); /* alpha_a below the noise: K1 runs away */
    ck_assert_double_gt(bad.K1_end, 0.9 * p.K_max);
}
END_TEST

START_TEST(test_clamps_and_freeze)
{
    ufm_ctl_sta_params_t p = gains();
    ufm_sta_t x = {p.K1_0, 0.0};
    for (int k = 0; k < 100000; ++k)
        ufm_sta_update(&p, &x, 5.0, 1e-3, 0, 0);
    ck_assert(x.K1 == p.K_max && x.w == -p.w_max);
    /* frozen: no growth of K1, no negative increment of w */
    ufm_sta_t y = {10.0, 1.0};
    ufm_sta_update(&p, &y, 5.0, 1e-3, -1, 1);
    ck_assert(y.K1 == 10.0 && y.w == 1.0);
    ufm_sta_update(&p, &y, 0.0, 1e-3, -1, 1); /* |s| < alpha_a: K1 may still fall */
    ck_assert(y.K1 < 10.0);
    /* K1 below K_m rises at beta_a */
    ufm_sta_t z = {p.K_m, 0.0};
    ufm_sta_update(&p, &z, 0.0, 1e-3, 0, 0);
    ck_assert_double_eq_tol(z.K1, p.K_m + p.beta_a * 1e-3, 1e-15);
}
END_TEST

/* eqs. (43)-(45) one step at a time, with kappa, mu and gamma1 / 2 away from 1 so that each term
 * shows: w moves by -K2 sgn(s) dt / 2, K1 by k1 sqrt(gamma1 / 2) dt up outside the band
 * |s| > alpha_a and as much down inside it. */
START_TEST(test_one_step)
{
    ufm_ctl_sta_params_t p = gains();
    p.kappa = 1.7;
    p.mu = 0.3;
    p.gamma1 = 3.0;
    const double dt = 1e-3, rate = p.k1 * sqrt(0.5 * p.gamma1) * dt;
    p.K2_form = UFM_CTL_K2_PAPER;
    ck_assert_double_eq_tol(ufm_sta_K2(&p, 10.0), 2.0 * 1.7 * 10.0, 1e-12); /* eq. (45) */
    p.K2_form = UFM_CTL_K2_PROOF;
    const double K2 = 2.0 * 1.7 * 10.0 + 0.3 + 4.0 * 1.7 * 1.7;
    ck_assert_double_eq_tol(ufm_sta_K2(&p, 10.0), K2, 1e-12);
    ufm_sta_t x = {10.0, 0.0};
    ck_assert_double_eq_tol(ufm_sta_u(&x, 0.25), -10.0 * 0.5, 1e-12); /* eq. (43): -K1 |s|^1/2 sgn s + w */
    ufm_sta_update(&p, &x, 0.5, dt, 0, 0);
    ck_assert_double_eq_tol(x.w, -0.5 * K2 * dt, 1e-12);
    ck_assert_double_eq_tol(x.K1, 10.0 + rate, 1e-12);
    ufm_sta_t y = {10.0, 0.0};
    ufm_sta_update(&p, &y, -0.01, dt, 0, 0); /* inside the band, s < 0 */
    ck_assert_double_eq_tol(y.w, 0.5 * K2 * dt, 1e-12);
    ck_assert_double_eq_tol(y.K1, 10.0 - rate, 1e-12);
    /* a frozen w keeps only the increments away from the frozen side */
    ufm_sta_t f = {10.0, 0.0};
    ufm_sta_update(&p, &f, -0.5, dt, 1, 0); /* dw > 0 while frozen upwards */
    ck_assert(f.w == 0.0);
    ufm_sta_update(&p, &f, 0.5, dt, 1, 0); /* dw < 0 passes */
    ck_assert_double_lt(f.w, 0.0);
    ufm_sta_t g = {10.0, 0.0};
    ufm_sta_update(&p, &g, 0.5, dt, -1, 0);
    ck_assert(g.w == 0.0);
    ufm_sta_update(&p, &g, -0.5, dt, -1, 0);
    ck_assert_double_gt(g.w, 0.0);
}
END_TEST

/* IFTSMC's integrals of eq. (84) through ufm_ctl_step: both joints integrate while the arm is
 * off the reference, within +-I_max; nothing integrates while the brakes hold the arm or a
 * joint saturates; the other laws keep them at zero. And for every law: K1 and w stand still
 * while the brakes hold, and |w| does not grow while a joint saturates, but by crossing zero (the anti-windup). */
/* Conditional integration (laws.c): w_i is held where its increment would push a saturated
 * joint further out - tau_j moves by M_ji dw_i, dw_i along dir = -sgn(s_i) - or, while any joint
 * saturates, where it would grow |w_i|. Every saturation pattern, both signs of s and w, on mass
 * matrices with entries below 1 (the arm's are above: a threshold of 1 would pass there) and
 * with a negative coupling. */
START_TEST(test_antiwindup_block)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    static const double Ms[2][2][2] = {{{0.5, 0.2}, {0.2, 0.4}}, {{0.5, -0.2}, {-0.2, 0.4}}};
    int blocked = 0, free_ = 0;
    for (int m = 0; m < 2; ++m)
        for (int d0 = -1; d0 <= 1; ++d0)
            for (int d1 = -1; d1 <= 1; ++d1)
                for (int sg = 0; sg < 4; ++sg)
                    for (int wg = 0; wg < 4; ++wg) {
                        ufm_slow_terms_t st;
                        memset(&st, 0, sizeof st);
                        memcpy(st.M_thth, Ms[m], sizeof st.M_thth);
                        ufm_step_t w;
                        memset(&w, 0, sizeof w);
                        w.st = &st;
                        w.dsat[0] = d0;
                        w.dsat[1] = d1;
                        w.any_sat = d0 != 0 || d1 != 0;
                        ufm_ctl_state_t n;
                        ck_assert_int_eq(ufm_ctl_init(&p, &n), UFM_CTL_OK);
                        for (int i = 0; i < 2; ++i) {
                            w.s[i] = (sg >> i) & 1 ? 0.1 : -0.1;
                            n.sta[i].w = (wg >> i) & 1 ? 0.3 : -0.3;
                        }
                        ufm_ctl_input_t in;
                        memset(&in, 0, sizeof in);
                        ufm_ctl_output_t out;
                        memset(&out, 0, sizeof out);
                        ufm_step_adapt(&p, &n, &in, &w, &out);
                        for (int i = 0; i < 2; ++i) {
                            const double dir = w.s[i] > 0 ? -1.0 : 1.0, wi = (wg >> i) & 1 ? 0.3 : -0.3;
                            int want = w.any_sat && dir * wi >= 0.0;
                            for (int j = 0; j < 2; ++j)
                                want |= w.dsat[j] * Ms[m][j][i] * dir > 0.0;
                            ck_assert_msg(out.aw_w[i] == want, "M %d, dsat (%d, %d), s%d %g, w %g: aw_w %d, want %d", m, d0, d1,
                                          i + 1, w.s[i], wi, out.aw_w[i], want);
                            blocked += want;
                            free_ += !want;
                        }
                    }
    ck_assert_int_gt(blocked, 50);
    ck_assert_int_gt(free_, 50);
}
END_TEST

START_TEST(test_iftsmc_integrals)
{
    const fx_arm_t arm = fx_arm_nominal();
    const double th[2] = {3.2, 0.35}, zero[2] = {0.0, 0.0};
    ufm_slow_terms_t st;
    fx_slow_terms(&arm, th, zero, &st);
    const ufm_ref_t ref = {{3.0, 0.3}, {0.0, 0.0}, {0.0, 0.0}};
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law) {
        ufm_ctl_params_t p;
        fx_params(&p, law);
        p.iftsmc.I_max = 0.002;
        ufm_ctl_state_t x;
        ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
        ufm_ctl_output_t out;
        double last[2] = {0.0, 0.0};
        int moved[2] = {0, 0}, at_max = 0, saturated = 0;
        for (int k = 0; k < 3000; ++k) {
            const int held = k >= 1000 && k < 1100;
            ufm_ctl_input_t in = {.t = k * p.dt, .theta = {th[0], th[1]}, .slow = &st, .ref = &ref, .held = held,
                                  .delay.sample_gap = 1, .delay.applied_lag = -1};
            p.tau_max[0] = p.tau_max[1] = k >= 1500 && k < 2000 ? 5.0 : 1500.0; /* a while saturated */
            const ufm_ctl_state_t before = x;
            ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
            for (int i = 0; i < 2; ++i) {
                if (held) /* nothing integrates against a braked arm: K1 and w neither */
                    ck_assert(x.sta[i].K1 == before.sta[i].K1 && x.sta[i].w == before.sta[i].w);
                /* while a joint saturates |w| may only shrink (or cross zero within one step) */
                if ((out.sat[0] || out.sat[1]) && fabs(x.sta[i].w) > fabs(before.sta[i].w))
                    ck_assert_msg(x.sta[i].w * before.sta[i].w < 0.0, "law %d step %d: |w%d| grew while saturated", law,
                                  k, i + 1);
                ck_assert(fabs(x.I6[i]) <= p.iftsmc.I_max && fabs(x.I7[i]) <= p.iftsmc.I_max);
                if (law != UFM_CTL_IFTSMC)
                    ck_assert(x.I6[i] == 0.0 && x.I7[i] == 0.0);
                if (held || out.sat[0] || out.sat[1])
                    ck_assert_msg(x.I6[i] == last[i], "law %d step %d: integrated while %s", law, k,
                                  held ? "held" : "saturated");
                moved[i] += x.I6[i] != last[i];
                saturated += out.sat[i];
                at_max += fabs(x.I7[i]) == p.iftsmc.I_max;
                last[i] = x.I6[i];
            }
        }
        ck_assert_int_gt(saturated, 10);
        if (law == UFM_CTL_IFTSMC) {
            ck_assert_int_gt(moved[0], 100);
            ck_assert_int_gt(moved[1], 100);
            ck_assert_int_gt(at_max, 0);
        }
    }
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("ctl_sta");
    TCase *tc = tcase_create("sta");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_settles);
    tcase_add_test(tc, test_noise_bounded);
    tcase_add_test(tc, test_clamps_and_freeze);
    tcase_add_test(tc, test_one_step);
    tcase_add_test(tc, test_iftsmc_integrals);
    tcase_add_test(tc, test_antiwindup_block);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ufm_check_run(suite(), CK_NORMAL, CK_FORK_GETENV);
}
