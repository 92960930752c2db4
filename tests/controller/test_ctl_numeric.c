/* Numeric helpers, the fixed-time sliding function (eqs. 38-40) and parameter validation. */
#include <check.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fixture.h"
#include "ufm/ctl/numeric.h"
#include "ufm/ctl/surface.h"
#include "ufm_check.h"

START_TEST(test_sig)
{
    ck_assert(ufm_sgn(0.0) == 0.0 && ufm_sgn(-0.0) == 0.0);
    ck_assert(ufm_sgn(3.0) == 1.0 && ufm_sgn(-1e-300) == -1.0);
    const double xs[] = {-7.5, -1.0, -0.3, -1e-8, 0.0, 2e-9, 0.4, 1.0, 12.0};
    const double ps[] = {0.5, 1.0 / 3.0, 2.0 / 3.0, 1.5, 0.9, 2.0};
    for (size_t i = 0; i < sizeof xs / sizeof xs[0]; ++i) {
        const double x = xs[i];
        for (size_t j = 0; j < sizeof ps / sizeof ps[0]; ++j) {
            const double want = x == 0.0 ? 0.0 : copysign(pow(fabs(x), ps[j]), x);
            ck_assert_double_eq_tol(ufm_sig(x, ps[j]), want, 1e-14 * (1.0 + fabs(want)));
            ck_assert(isfinite(ufm_sig(x, ps[j])));
        }
        ck_assert_double_eq_tol(ufm_sig_half(x), copysign(sqrt(fabs(x)), x), 1e-15);
        ck_assert_double_eq_tol(ufm_sig_third(x), cbrt(x), 1e-15);
        const double c = cbrt(x);
        ck_assert_double_eq_tol(ufm_sig_two_thirds(x), c * fabs(c), 1e-15);
        ck_assert_double_eq_tol(ufm_abspow(x, 1.5), pow(fabs(x), 1.5), 1e-13 * (1 + fabs(x)));
    }
    ck_assert(ufm_sig(0.0, 0.5) == 0.0 && ufm_sig_third(0.0) == 0.0 && ufm_abspow(0.0, 0.2) == 0.0);
    /* odd symmetry */
    ck_assert(ufm_sig(-0.37, 0.8) == -ufm_sig(0.37, 0.8));
}
END_TEST

START_TEST(test_clamp_inv2)
{
    ck_assert(ufm_clamp(5.0, -1.0, 2.0) == 2.0 && ufm_clamp(-5.0, -1.0, 2.0) == -1.0);
    ck_assert(ufm_clamp(0.5, -1.0, 2.0) == 0.5 && ufm_clamp_sym(-9.0, 3.0) == -3.0);
    ck_assert(isnan(ufm_clamp(NAN, -1.0, 1.0))); /* a NaN is not hidden by a clamp */
    const double a[2][2] = {{4.0, 1.5}, {1.5, 2.0}};
    double ai[2][2], pr[2][2];
    ck_assert_int_eq(ufm_inv2(a, ai, 1e-12), 0);
    ufm_matmul2(a, ai, pr);
    ck_assert_double_eq_tol(pr[0][0], 1.0, 1e-15);
    ck_assert_double_eq_tol(pr[0][1], 0.0, 1e-15);
    ck_assert_double_eq_tol(pr[1][0], 0.0, 1e-15);
    ck_assert_double_eq_tol(pr[1][1], 1.0, 1e-15);
    const double s[2][2] = {{1.0, 2.0}, {2.0, 4.0 + 1e-14}};
    double keep[2][2] = {{7, 7}, {7, 7}};
    ck_assert_int_eq(ufm_inv2(s, keep, 1e-12), -1);
    ck_assert(keep[0][0] == 7.0); /* untouched on failure */
    const double nn[2][2] = {{NAN, 0.0}, {0.0, 1.0}};
    ck_assert_int_eq(ufm_inv2(nn, keep, 1e-12), -1);
}
END_TEST

START_TEST(test_Ka_Kb_spec)
{
    ufm_fts_consts_t c;
    ufm_fts_consts(0.2, &c);
    printf("sigma = 0.2: K_a = %.6f, K_b = %.6f (SPEC 0.5432, 1.6968)\n", c.K_a, c.K_b);
    ck_assert_double_eq_tol(c.K_a, 0.5432, 5e-5);
    ck_assert_double_eq_tol(c.K_b, 1.6968, 5e-5);
    ck_assert_double_eq_tol(c.Gamma2, 0.8, 1e-15);
    ck_assert_double_eq_tol(c.Gamma1, 1.8, 1e-15);
}
END_TEST

START_TEST(test_f_h_continuous)
{
    const double sigmas[] = {0.01, 0.05, 0.1, 0.2, 0.3, 0.36};
    for (size_t k = 0; k < sizeof sigmas / sizeof sigmas[0]; ++k) {
        ufm_fts_consts_t c;
        ufm_fts_consts(sigmas[k], &c);
        const double sg = sigmas[k];
        /* both sides of |x| = sigma, each branch evaluated by its own formula */
        for (int side = -1; side <= 1; side += 2) {
            const double x = side * sg;
            const double ax = fabs(x);
            const double f_in = side * (c.K_a * pow(ax, c.Gamma1) + c.K_b * pow(sg, ax) * ax);
            const double f_out = side * pow(ax, c.Gamma2);
            const double h_in = c.K_a * c.Gamma1 * pow(ax, c.Gamma1 - 1.0) +
                                c.K_b * (ax * log(sg) + 1.0) * pow(sg, ax);
            const double h_out = c.Gamma2 * pow(ax, c.Gamma2 - 1.0);
            ck_assert_double_eq_tol(f_in, f_out, 1e-9);
            ck_assert_double_eq_tol(h_in, h_out, 1e-9);
            /* the library's f, h just inside and just outside */
            const double d = 1e-12;
            ck_assert_double_eq_tol(ufm_fts_f(&c, x * (1 - d)), ufm_fts_f(&c, x * (1 + d)), 1e-9);
            ck_assert_double_eq_tol(ufm_fts_h(&c, x * (1 - d)), ufm_fts_h(&c, x * (1 + d)), 1e-9);
        }
        ck_assert(ufm_fts_h(&c, 0.0) == c.K_b);
        ck_assert(c.K_b > 0.0);
        ck_assert(ufm_fts_f(&c, 0.0) == 0.0);
        /* h is f': central differences in both branches and across the origin */
        const double xs[] = {-3.0 * sg, -0.5 * sg, -1e-3 * sg, 0.0, 0.3 * sg, 0.9 * sg, 1.7 * sg};
        for (size_t i = 0; i < sizeof xs / sizeof xs[0]; ++i) {
            const double hh = 1e-7 * sg;
            const double fd = (ufm_fts_f(&c, xs[i] + hh) - ufm_fts_f(&c, xs[i] - hh)) / (2 * hh);
            ck_assert_double_eq_tol(ufm_fts_h(&c, xs[i]), fd, 1e-5 * (1 + fabs(fd)));
        }
    }
}
END_TEST

START_TEST(test_terms_match)
{
    ufm_fts_consts_t c;
    ufm_fts_consts(0.1, &c);
    const double es[] = {-0.5, -0.1, -0.03, 0.0, 1e-9, 0.07, 0.1, 2.0};
    for (size_t i = 0; i < sizeof es / sizeof es[0]; ++i) {
        double f, h, s3, p3;
        ufm_fts_terms(&c, 1.5, es[i], &f, &h, &s3, &p3);
        ck_assert_double_eq_tol(s3, es[i] == 0 ? 0 : copysign(pow(fabs(es[i]), 1.5), es[i]), 1e-14);
        ck_assert_double_eq_tol(p3, pow(fabs(es[i]), 0.5), 1e-14);
    }
}
END_TEST

/* Each bad value must be rejected with a message naming the parameter. */
static void expect_reject(const ufm_ctl_params_t *p, const char *name)
{
    char msg[256];
    ck_assert_int_eq(ufm_ctl_params_validate(p, msg, sizeof msg), UFM_CTL_E_PARAMS);
    ck_assert_msg(strstr(msg, name) != NULL, "message '%s' does not name %s", msg, name);
}

START_TEST(test_validation)
{
    ufm_ctl_params_t p0, p;
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law) {
        fx_params(&p0, law);
        char msg[256];
        ck_assert_msg(ufm_ctl_params_validate(&p0, msg, sizeof msg) == UFM_CTL_OK, "%s", msg);
    }
    fx_params(&p0, UFM_CTL_ANFSMC);
    p = p0; p.anfsmc.sigma = 0.0; expect_reject(&p, "anfsmc.sigma");
    p = p0; p.anfsmc.sigma = 0.37; expect_reject(&p, "anfsmc.sigma"); /* > 1/e */
    p = p0; p.anfsmc.sigma = -0.1; expect_reject(&p, "anfsmc.sigma");
    p = p0; p.anfsmc.Gamma3 = 1.0; expect_reject(&p, "anfsmc.Gamma3");
    p = p0; p.anfsmc.C1[1] = 0.0; expect_reject(&p, "anfsmc.C1");
    p = p0; p.dt = 0.0; expect_reject(&p, "dt");
    p = p0; p.dt = -1e-3; expect_reject(&p, "dt");
    p = p0; p.tau_max[0] = -1; expect_reject(&p, "tau_max");
    p = p0; p.obs.L = 0.0; expect_reject(&p, "obs.L");
    p = p0; p.obs.k_acq = 0.9; expect_reject(&p, "obs.k_acq");   /* the acquisition gain is >= L */
    p = p0; p.obs.k_acq = NAN; expect_reject(&p, "obs.k_acq");
    p = p0; p.obs.k_acq = INFINITY; expect_reject(&p, "obs.k_acq");
    p = p0; p.obs.t_acq = -0.1; expect_reject(&p, "obs.t_acq");
    p = p0; p.sta.delta = -0.1; expect_reject(&p, "sta.delta");
    p = p0; p.sta.K_m = 0.5; expect_reject(&p, "sta.K_m");      /* SPEC's K_m violates (67) */
    p = p0; p.sta.K1_0 = 3.0; expect_reject(&p, "sta.K1_0");    /* below the (67) bound */
    p = p0; p.sta.K_max = 3.0; expect_reject(&p, "sta.K_max");  /* below K_m */
    p = p0; p.sta.alpha_a = NAN; expect_reject(&p, "sta.alpha_a");
    p = p0; p.sta.K2_form = 2; expect_reject(&p, "sta.K2_form");
    p = p0; p.law = 7; expect_reject(&p, "law");
    p = p0; p.ref.radius = 0.3; expect_reject(&p, "ref");        /* beyond l1 + l2 */
    p = p0; p.ref.elbow = 0.0; expect_reject(&p, "ref.elbow");
    p = p0; p.fast.enabled = 1; p.fast.n_modes = 3; expect_reject(&p, "fast.n_modes");
    p = p0; p.law = UFM_CTL_NFTSMC; p.nftsmc.Gamma5 = 2.5; expect_reject(&p, "nftsmc.Gamma5");
    p = p0; p.law = UFM_CTL_NFTSMC; p.nftsmc.Gamma4 = 1.5; expect_reject(&p, "nftsmc.Gamma4");
    p = p0; p.law = UFM_CTL_IFTSMC; p.iftsmc.Gamma7 = 1.0; expect_reject(&p, "iftsmc.Gamma7");
    p = p0; p.law = UFM_CTL_NFSMC; p.nfsmc.Gamma9 = 0.0; expect_reject(&p, "nfsmc.Gamma9");
    /* the bound of (67) itself: (mu + 4 kappa^2 + 2 kappa delta)^2 / (8 mu kappa) */
    ck_assert_double_eq_tol(ufm_ctl_K1_bound67(&p0.sta), 5.4 * 5.4 / 8.0, 1e-12);
    /* a cleared struct names the first missing field */
    ufm_ctl_params_clear(&p);
    char msg[256];
    ck_assert_int_eq(ufm_ctl_params_validate(&p, msg, sizeof msg), UFM_CTL_E_PARAMS);
    ck_assert_msg(strstr(msg, "law") && strstr(msg, "not set"), "%s", msg);
}
END_TEST

START_TEST(test_params_by_name)
{
    /* filling every key by name reproduces the directly filled struct */
    ufm_ctl_params_t want, p;
    fx_params(&want, UFM_CTL_ANFSMC);
    ufm_ctl_params_clear(&p);
    const size_t n = ufm_ctl_params_count();
    ck_assert_uint_gt(n, 40);
    for (size_t i = 0; i < n; ++i) {
        int nv = 0;
        const char *key = ufm_ctl_params_key(i, &nv);
        ck_assert_ptr_nonnull(key);
        /* locate the key's field (set two markers, compare memory), copy want's value from
         * there and set it by name: the round trip must rebuild `want` exactly */
        double v[2] = {0, 0};
        ufm_ctl_params_t a, b;
        memset(&a, 0, sizeof a);
        memset(&b, 0, sizeof b);
        double m1[2] = {1.0, 1.0}, m2[2] = {2.0, 2.0};
        ck_assert_int_eq(ufm_ctl_params_set(&a, key, m1, nv), UFM_CTL_OK);
        ck_assert_int_eq(ufm_ctl_params_set(&b, key, m2, nv), UFM_CTL_OK);
        const unsigned char *pa = (const unsigned char *)&a, *pb = (const unsigned char *)&b;
        size_t off = 0;
        while (off < sizeof a && pa[off] == pb[off])
            ++off;
        ck_assert_uint_lt(off, sizeof a);
        off &= ~(size_t)3; /* start of the int or double that differs */
        if (memcmp(pa + (off & ~(size_t)7), &m1[0], sizeof(double)) == 0) {
            memcpy(v, (const char *)&want + (off & ~(size_t)7), nv * sizeof(double));
        } else {
            int iv;
            memcpy(&iv, (const char *)&want + off, sizeof iv);
            v[0] = iv;
        }
        ck_assert_int_eq(ufm_ctl_params_set(&p, key, v, nv), UFM_CTL_OK);
    }
    ck_assert_ptr_null(ufm_ctl_params_key(n, NULL));
    ck_assert_int_eq(memcmp(&p, &want, sizeof p), 0);
    double one = 1.0;
    ck_assert_int_eq(ufm_ctl_params_set(&p, "anfsmc.sigmaa", &one, 1), UFM_CTL_E_UNKNOWN_KEY);
    ck_assert_int_eq(ufm_ctl_params_set(&p, "anfsmc.C1", &one, 1), UFM_CTL_E_ARITY);
    double half = 0.5;
    ck_assert_int_eq(ufm_ctl_params_set(&p, "law", &half, 1), UFM_CTL_OK);
    char msg[256];
    ck_assert_int_eq(ufm_ctl_params_validate(&p, msg, sizeof msg), UFM_CTL_E_PARAMS);
    ck_assert_msg(strstr(msg, "law"), "%s", msg);
    for (int s = 0; s <= UFM_CTL_N_STATUS; ++s)
        ck_assert_ptr_nonnull(ufm_ctl_strerror((ufm_ctl_status_t)s));
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("ctl_numeric");
    TCase *tc = tcase_create("numeric");
    tcase_add_test(tc, test_sig);
    tcase_add_test(tc, test_clamp_inv2);
    tcase_add_test(tc, test_Ka_Kb_spec);
    tcase_add_test(tc, test_f_h_continuous);
    tcase_add_test(tc, test_terms_match);
    tcase_add_test(tc, test_validation);
    tcase_add_test(tc, test_params_by_name);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ufm_check_run(suite(), CK_NORMAL, CK_FORK_GETENV);
}
