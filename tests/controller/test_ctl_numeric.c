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
            /* and f is eq. (38)'s own branch there: the inner polynomial-exponential below sigma,
             * |e|^Gamma2 above (continuity and h = f' alone cannot tell the branches apart) */
            const double ax = fabs(xs[i]), side = xs[i] > 0 ? 1.0 : xs[i] < 0 ? -1.0 : 0.0;
            const double want = ax < sg ? side * (c.K_a * pow(ax, c.Gamma1) + c.K_b * pow(sg, ax) * ax)
                                        : side * pow(ax, c.Gamma2);
            ck_assert_double_eq_tol(ufm_fts_f(&c, xs[i]), want, 1e-12 * (1 + fabs(want)));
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
    {
        char m[256];
        p = p0; p.sta.K1_0 = 3.0;
        ck_assert_int_eq(ufm_ctl_params_validate(&p, m, sizeof m), UFM_CTL_E_PARAMS);
        ck_assert_str_eq(m, "controller parameter sta.K1_0 = 3 violates condition (67): must exceed "
                            "(mu + 4 kappa^2 + 2 kappa delta)^2 / (8 mu kappa) = 3.645");
        p = p0; p.sta.K_m = 0.5;
        ck_assert_int_eq(ufm_ctl_params_validate(&p, m, sizeof m), UFM_CTL_E_PARAMS);
        ck_assert_str_eq(m, "controller parameter sta.K_m = 0.5 violates condition (67): must exceed "
                            "(mu + 4 kappa^2 + 2 kappa delta)^2 / (8 mu kappa) = 3.645");
        p = p0; p.anfsmc.sigma = 0.37; /* above 1/e: the value, then the interval */
        ck_assert_int_eq(ufm_ctl_params_validate(&p, m, sizeof m), UFM_CTL_E_PARAMS);
        ck_assert_str_eq(m, "controller parameter anfsmc.sigma = 0.37 must lie in (0, 0.367879)");
        p = p0; p.sta.K1_0 = p0.sta.K_max + 1.0;
        char want[160];
        snprintf(want, sizeof want, "controller parameter sta.K1_0 = %g exceeds sta.K_max = %g", p.sta.K1_0, p.sta.K_max);
        ck_assert_int_eq(ufm_ctl_params_validate(&p, m, sizeof m), UFM_CTL_E_PARAMS);
        ck_assert_str_eq(m, want);
        /* taken: the message is empty; a buffer of length 0 is never written */
        strcpy(m, "x");
        ck_assert_int_eq(ufm_ctl_params_validate(&p0, m, sizeof m), UFM_CTL_OK);
        ck_assert_str_eq(m, "");
        strcpy(m, "x");
        ck_assert_int_eq(ufm_ctl_params_validate(&p0, m, 0), UFM_CTL_OK);
        ck_assert_str_eq(m, "x");
        ck_assert_int_eq(ufm_ctl_params_validate(&p, m, 0), UFM_CTL_E_PARAMS);
        ck_assert_str_eq(m, "x");
    }
    /* a cleared struct names the first missing field */
    ufm_ctl_params_clear(&p);
    char msg[256];
    ck_assert_int_eq(ufm_ctl_params_validate(&p, msg, sizeof msg), UFM_CTL_E_PARAMS);
    ck_assert_msg(strstr(msg, "law") && strstr(msg, "not set"), "%s", msg);
}
END_TEST

/* Every named parameter against its domain, for every law: each value outside it (a bound of an
 * open interval, a non-integer or out-of-range flag, a non-finite value, one joint's gain alone)
 * is refused with a message naming the parameter, unset (NaN / -1) as "not set"; a parameter the
 * law does not read may stay unset. The domains are those stated in ufm/ctl/params.h and
 * ufm_ctl_params_validate's comment. */
typedef enum { D_OPEN, D_FINITE, D_NONNEG, D_GT1, D_GE1, D_INT, D_ELBOW, D_POS2, D_NONNEG2 } dom_t;
static const struct {
    const char *key;
    dom_t dom;
    double lo, hi;
    const char *user; /* "" every law; a law's section; "sta" the STA laws; "fast*" the fast law */
} domains[] = {
    {"law", D_INT, 0, UFM_CTL_N_LAWS - 1, ""}, {"dt", D_OPEN, 0, 1, ""}, {"tau_max", D_POS2, 0, 0, ""},
    {"det_tol", D_OPEN, 0, 1e-3, ""}, {"ref.y_joint1", D_FINITE, 0, 0, ""}, {"ref.cx", D_FINITE, 0, 0, ""},
    {"ref.cy", D_FINITE, 0, 0, ""}, {"ref.radius", D_OPEN, 0, INFINITY, ""}, {"ref.rate", D_FINITE, 0, 0, ""},
    {"ref.phase", D_FINITE, 0, 0, ""}, {"ref.l1", D_OPEN, 0, INFINITY, ""}, {"ref.l2", D_OPEN, 0, INFINITY, ""},
    {"ref.elbow", D_ELBOW, 0, 0, ""},
    {"anfsmc.sigma", D_OPEN, 0, 0.36787944117144233, "anfsmc"}, {"anfsmc.Gamma3", D_GT1, 0, 0, "anfsmc"},
    {"anfsmc.C1", D_POS2, 0, 0, "anfsmc"}, {"anfsmc.C2", D_POS2, 0, 0, "anfsmc"},
    {"nftsmc.C5", D_POS2, 0, 0, "nftsmc"}, {"nftsmc.C6", D_POS2, 0, 0, "nftsmc"},
    {"nftsmc.Gamma4", D_OPEN, -1 /* Gamma5 */, INFINITY, "nftsmc"}, {"nftsmc.Gamma5", D_OPEN, 1, 2, "nftsmc"},
    {"iftsmc.C7", D_POS2, 0, 0, "iftsmc"}, {"iftsmc.C8", D_POS2, 0, 0, "iftsmc"}, {"iftsmc.C9", D_POS2, 0, 0, "iftsmc"},
    {"iftsmc.Gamma6", D_OPEN, 1, INFINITY, "iftsmc"}, {"iftsmc.Gamma7", D_OPEN, 0, 1, "iftsmc"},
    {"iftsmc.I_max", D_OPEN, 0, INFINITY, "iftsmc"},
    {"nfsmc.C10", D_POS2, 0, 0, "nfsmc"}, {"nfsmc.C11", D_POS2, 0, 0, "nfsmc"},
    {"nfsmc.Gamma8", D_OPEN, 1, INFINITY, "nfsmc"}, {"nfsmc.Gamma9", D_OPEN, 0, 1, "nfsmc"},
    {"nfsmc.M_scaled", D_INT, 0, 1, "nfsmc"},
    {"ctpd.Kp", D_POS2, 0, 0, "ctpd"}, {"ctpd.Kd", D_POS2, 0, 0, "ctpd"},
    {"sta.k1", D_OPEN, 0, INFINITY, "sta"}, {"sta.gamma1", D_OPEN, 0, INFINITY, "sta"},
    {"sta.alpha_a", D_OPEN, 0, INFINITY, "sta"}, {"sta.beta_a", D_OPEN, 0, INFINITY, "sta"},
    {"sta.K_m", D_OPEN, 0, INFINITY, "sta"}, {"sta.K_max", D_OPEN, -1 /* K_m */, INFINITY, "sta"},
    {"sta.K1_0", D_OPEN, 0, INFINITY, "sta"}, {"sta.kappa", D_OPEN, 0, INFINITY, "sta"},
    {"sta.mu", D_OPEN, 0, INFINITY, "sta"}, {"sta.delta", D_NONNEG, 0, 0, "sta"},
    {"sta.w_max", D_OPEN, 0, INFINITY, "sta"}, {"sta.K2_form", D_INT, 0, 1, "sta"},
    {"obs.L", D_OPEN, 0, INFINITY, ""}, {"obs.k_acq", D_GE1, 0, 0, ""}, {"obs.t_acq", D_NONNEG, 0, 0, ""},
    {"obs.x2_max", D_OPEN, 0, INFINITY, ""}, {"obs.x3_max", D_OPEN, 0, INFINITY, ""},
    {"obs.e_from_x1_hat", D_INT, 0, 1, ""},
    {"fast.enabled", D_INT, 0, 1, ""}, {"fast.laws", D_INT, 0, (1 << UFM_CTL_N_LAWS) - 1, ""},
    {"fast.form", D_INT, 0, 1, "fast"}, {"fast.n_modes", D_INT, 1, 2, "fast"},
    {"fast.Kd", D_POS2, 0, 0, "fast damping"}, {"fast.Kp", D_NONNEG2, 0, 0, "fast damping"},
    {"fast.obs_pole", D_OPEN, 0, 1, "fast damping"}, {"fast.C3", D_POS2, 0, 0, "fast paper"},
    {"fast.C4", D_POS2, 0, 0, "fast paper"}, {"fast.L", D_OPEN, 0, INFINITY, "fast"},
    {"fast.zeta2_max", D_OPEN, 0, INFINITY, "fast"}, {"fast.zeta3_max", D_OPEN, 0, INFINITY, "fast"},
    {"fast.tau_max", D_OPEN, 0, INFINITY, "fast"},
};

static int key_used(const char *user, const ufm_ctl_params_t *p)
{
    static const char *const section[UFM_CTL_N_LAWS] = {"anfsmc", "nftsmc", "iftsmc", "nfsmc", "ctpd"};
    if (!*user)
        return 1;
    if (strcmp(user, "anfsmc") == 0)
        return p->law == UFM_CTL_ANFSMC || p->law == UFM_CTL_NFSMC; /* NFSMC slides on ANFSMC's surface */
    if (strcmp(user, "sta") == 0)
        return p->law == UFM_CTL_ANFSMC || p->law == UFM_CTL_NFTSMC || p->law == UFM_CTL_IFTSMC;
    if (strncmp(user, "fast", 4) == 0) {
        if (!(p->fast.enabled == 1 && p->fast.laws != 0))
            return 0;
        if (strcmp(user, "fast damping") == 0)
            return p->fast.form == UFM_FAST_DAMPING;
        if (strcmp(user, "fast paper") == 0)
            return p->fast.form == UFM_FAST_PAPER;
        return 1;
    }
    return strcmp(user, section[p->law]) == 0;
}

static void set_key(ufm_ctl_params_t *p, const char *key, double a, double b, int n)
{
    const double v[2] = {a, b};
    ck_assert_int_eq(ufm_ctl_params_set(p, key, v, n), UFM_CTL_OK);
}

static void expect_named(const ufm_ctl_params_t *p, const char *key, const char *what, double v)
{
    char msg[256] = "";
    ck_assert_msg(ufm_ctl_params_validate(p, msg, sizeof msg) == UFM_CTL_E_PARAMS, "law %d: %s = %g (%s) taken",
                  p->law, key, v, what);
    char want[64];
    snprintf(want, sizeof want, "controller parameter %s", key);
    ck_assert_msg(strstr(msg, want) != NULL, "law %d: %s = %g (%s): '%s' does not name it", p->law, key, v, what, msg);
    if (isnan(v) || v == -1.0)
        ck_assert_msg(strstr(msg, "is not set") != NULL || strstr(msg, "must") != NULL, "%s", msg);
    /* and without a message buffer the refusal stands, nothing written */
    ck_assert_int_eq(ufm_ctl_params_validate(p, NULL, 64), UFM_CTL_E_PARAMS);
}

START_TEST(test_every_key_domain)
{
    ck_assert_uint_eq(sizeof domains / sizeof *domains, ufm_ctl_params_count());
    for (size_t i = 0; i < sizeof domains / sizeof *domains; ++i)
        ck_assert_str_eq(domains[i].key, ufm_ctl_params_key(i, NULL));
    int refused = 0, free_keys = 0;
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law)
        for (int form = -1; form <= UFM_FAST_PAPER; ++form) {
            ufm_ctl_params_t p0;
            fx_params(&p0, law);
            if (form >= 0) {
                p0.fast.enabled = 1;
                p0.fast.form = form;
                p0.fast.C3[0] = p0.fast.C3[1] = 1.0;
                p0.fast.C4[0] = p0.fast.C4[1] = 0.5;
            }
            char msg[256];
            ck_assert_msg(ufm_ctl_params_validate(&p0, msg, sizeof msg) == UFM_CTL_OK, "law %d form %d: %s", law, form, msg);
            for (size_t i = 0; i < sizeof domains / sizeof *domains; ++i) {
                const char *key = domains[i].key;
                int n = 0;
                ufm_ctl_params_key(i, &n);
                ufm_ctl_params_t p = p0;
                if (!key_used(domains[i].user, &p0)) {
                    set_key(&p, key, domains[i].dom == D_INT ? -1 : NAN, NAN, n); /* unset */
                    ck_assert_msg(ufm_ctl_params_validate(&p, msg, sizeof msg) == UFM_CTL_OK,
                                  "law %d form %d: %s unset refused though unused: %s", law, form, key, msg);
                    free_keys++;
                    continue;
                }
                double lo = domains[i].lo;
                if (strcmp(key, "nftsmc.Gamma4") == 0)
                    lo = p0.nftsmc.Gamma5;
                if (strcmp(key, "sta.K_max") == 0)
                    lo = p0.sta.K_m;
                const double hi = domains[i].hi;
                double bad[6];
                int nb = 0;
                switch (domains[i].dom) {
                case D_OPEN:
                    if (!isinf(lo) && lo >= 0.0) { /* the open bound itself: said as the interval */
                        p = p0;
                        set_key(&p, key, lo, lo, n);
                        ck_assert_int_eq(ufm_ctl_params_validate(&p, msg, sizeof msg), UFM_CTL_E_PARAMS);
                        char iv[96];
                        snprintf(iv, sizeof iv, "controller parameter %s = %g must lie in (%g, ", key, lo, lo);
                        ck_assert_msg(strstr(msg, iv) == msg, "law %d: '%s', want '%s...'", law, msg, iv);
                    }
                    bad[nb++] = lo;
                    bad[nb++] = isinf(hi) ? -INFINITY : hi;
                    bad[nb++] = INFINITY;
                    bad[nb++] = NAN;
                    if (!isinf(hi))
                        bad[nb++] = hi + 1.0;
                    break;
                case D_FINITE: bad[nb++] = NAN; bad[nb++] = INFINITY; bad[nb++] = -INFINITY; break;
                case D_NONNEG: bad[nb++] = -1e-9; bad[nb++] = NAN; bad[nb++] = INFINITY; break;
                case D_GT1: bad[nb++] = 1.0; bad[nb++] = 0.5; bad[nb++] = NAN; bad[nb++] = INFINITY; break;
                case D_GE1: bad[nb++] = 0.999; bad[nb++] = NAN; bad[nb++] = INFINITY; break;
                case D_INT: bad[nb++] = lo - 1; bad[nb++] = hi + 1; bad[nb++] = 0.5 + lo; bad[nb++] = 1e7; break;
                case D_ELBOW:
                    for (int e = -1; e <= 1; e += 2) { /* either elbow is taken */
                        p = p0;
                        set_key(&p, key, e, 0, 1);
                        ck_assert_msg(ufm_ctl_params_validate(&p, msg, sizeof msg) == UFM_CTL_OK, "elbow %d: %s", e, msg);
                    }
                    bad[nb++] = 0.0; bad[nb++] = 0.5; bad[nb++] = -1.5; bad[nb++] = NAN;
                    break;
                case D_POS2: bad[nb++] = 0.0; bad[nb++] = -1.0; bad[nb++] = NAN; bad[nb++] = INFINITY; break;
                case D_NONNEG2: bad[nb++] = -1e-9; bad[nb++] = NAN; bad[nb++] = INFINITY; break;
                }
                for (int b = 0; b < nb; ++b) {
                    if (n == 2) {
                        for (int j = 0; j < 2; ++j) { /* each joint's gain on its own */
                            p = p0;
                            set_key(&p, key, j == 0 ? bad[b] : 1.0, j == 1 ? bad[b] : 1.0, 2);
                            expect_named(&p, key, "one joint", bad[b]);
                            refused++;
                        }
                    } else {
                        p = p0;
                        set_key(&p, key, bad[b], 0, 1);
                        expect_named(&p, key, "out of its domain", bad[b]);
                        refused++;
                    }
                }
            }
        }
    printf("validation: %d values refused by name, %d unused keys left unset\n", refused, free_keys);
}
END_TEST

/* The values of key in p, found by name: set two markers by name into zeroed structs, the first
 * byte where they differ is the field (a double, or an int flag). */
static int key_values(const ufm_ctl_params_t *p, const char *key, int nv, double v[2])
{
    ufm_ctl_params_t a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    const double m1[2] = {1.0, 1.0}, m2[2] = {2.0, 2.0};
    ck_assert_int_eq(ufm_ctl_params_set(&a, key, m1, nv), UFM_CTL_OK);
    ck_assert_int_eq(ufm_ctl_params_set(&b, key, m2, nv), UFM_CTL_OK);
    const unsigned char *pa = (const unsigned char *)&a, *pb = (const unsigned char *)&b;
    size_t off = 0;
    while (off < sizeof a && pa[off] == pb[off])
        ++off;
    ck_assert_uint_lt(off, sizeof a);
    off &= ~(size_t)3; /* start of the int or double that differs */
    v[0] = v[1] = 0.0;
    if (memcmp(pa + (off & ~(size_t)7), &m1[0], sizeof(double)) == 0) {
        memcpy(v, (const char *)p + (off & ~(size_t)7), (size_t)nv * sizeof(double));
        return 0;
    }
    int iv;
    memcpy(&iv, (const char *)p + off, sizeof iv);
    v[0] = iv;
    return 1;
}

/* A cleared struct leaves every key unset: filled by name with all keys but one, validation
 * names that one as not set (where the law reads it). Arity is checked for every kind. */
START_TEST(test_clear_unsets_every_key)
{
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law) {
        ufm_ctl_params_t want;
        fx_params(&want, law);
        want.fast.enabled = 1;
        const size_t n = ufm_ctl_params_count();
        for (size_t skip = 0; skip < n; ++skip) {
            ufm_ctl_params_t p;
            ufm_ctl_params_clear(&p);
            int nv_skip = 0;
            const char *key_skip = ufm_ctl_params_key(skip, &nv_skip);
            for (size_t i = 0; i < n; ++i) {
                int nv = 0;
                const char *key = ufm_ctl_params_key(i, &nv);
                double v[2];
                key_values(&want, key, nv, v);
                if (i != skip)
                    ck_assert_int_eq(ufm_ctl_params_set(&p, key, v, nv), UFM_CTL_OK);
            }
            char msg[256] = "";
            const ufm_ctl_status_t st = ufm_ctl_params_validate(&p, msg, sizeof msg);
            if (st == UFM_CTL_OK)
                continue; /* a key this law does not read (test_every_key_domain says which) */
            char name[64];
            snprintf(name, sizeof name, "controller parameter %s", key_skip);
            ck_assert_msg(strstr(msg, name) && strstr(msg, "not set"), "law %d, %s left out: '%s'", law, key_skip, msg);
        }
        /* arity: 1 for flags and scalars, 2 for per-joint gains, nothing else */
        for (size_t i = 0; i < n; ++i) {
            int nv = 0;
            const char *key = ufm_ctl_params_key(i, &nv);
            const double v[3] = {1.0, 1.0, 1.0};
            ufm_ctl_params_t p = want;
            for (int k = 0; k <= 3; ++k)
                ck_assert_int_eq(ufm_ctl_params_set(&p, key, v, k), k == nv ? UFM_CTL_OK : UFM_CTL_E_ARITY);
        }
    }
    /* cleared: every value of every key unset, each element of a per-joint gain too */
    ufm_ctl_params_t c;
    ufm_ctl_params_clear(&c);
    for (size_t i = 0; i < ufm_ctl_params_count(); ++i) {
        int nv = 0;
        const char *key = ufm_ctl_params_key(i, &nv);
        double v[2];
        if (key_values(&c, key, nv, v))
            ck_assert_msg(v[0] == -1.0, "%s cleared: %g", key, v[0]);
        else
            for (int k = 0; k < nv; ++k)
                ck_assert_msg(isnan(v[k]), "%s[%d] cleared: %g", key, k, v[k]);
    }
    /* a flag beyond an int's range becomes the invalid flag, named */
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    const double huge = 1e12;
    ck_assert_int_eq(ufm_ctl_params_set(&p, "law", &huge, 1), UFM_CTL_OK);
    ck_assert_int_eq(p.law, -1000000);
    const double null_args[1] = {0};
    ck_assert_int_eq(ufm_ctl_params_set(NULL, "law", null_args, 1), UFM_CTL_E_NULL);
    ck_assert_int_eq(ufm_ctl_params_set(&p, NULL, null_args, 1), UFM_CTL_E_NULL);
    ck_assert_int_eq(ufm_ctl_params_set(&p, "law", NULL, 1), UFM_CTL_E_NULL);
    char msg[64];
    ck_assert_int_eq(ufm_ctl_params_validate(NULL, msg, sizeof msg), UFM_CTL_E_NULL);
    ck_assert_str_eq(msg, "controller parameters: NULL");
}
END_TEST

/* The reference geometry's refusals, each with its reason; the laws' names; init's refusals. */
START_TEST(test_reference_reasons_and_names)
{
    static const struct { double cx, radius; const char *reason; } cases[] = {
        {0.0, 0.21, "part of the circle lies beyond l1 + l2 from joint 1"},
        {0.0, 0.2 - 1e-6, "the circle nearly touches the workspace boundary"},
        {-0.05, 0.04, "the circle enters the inner dead zone |l1 - l2|"},
        {-0.3, 0.5, "the circle encloses joint 1"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; ++i) {
        ufm_ctl_params_t p;
        fx_params(&p, UFM_CTL_ANFSMC);
        if (cases[i].cx != 0.0)
            p.ref.cx = cases[i].cx;
        p.ref.radius = cases[i].radius;
        char msg[256] = "", want[160];
        ck_assert_int_eq(ufm_ctl_params_validate(&p, msg, sizeof msg), UFM_CTL_E_PARAMS);
        snprintf(want, sizeof want, "controller parameters ref.*: %s", cases[i].reason);
        ck_assert_msg(strcmp(msg, want) == 0, "case %zu: '%s'", i, msg);
        ufm_ctl_state_t x;
        ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_E_PARAMS);
    }
    static const char *const names[UFM_CTL_N_LAWS] = {"ANFSMC", "NFTSMC", "IFTSMC", "NFSMC", "CTPD"};
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law)
        ck_assert_str_eq(ufm_ctl_law_name(law), names[law]);
    ck_assert_str_eq(ufm_ctl_law_name(UFM_CTL_N_LAWS), "?");
    ck_assert_str_eq(ufm_ctl_law_name(-1), "?");
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    ufm_ctl_state_t x;
    ck_assert_int_eq(ufm_ctl_init(NULL, &x), UFM_CTL_E_NULL);
    ck_assert_int_eq(ufm_ctl_init(&p, NULL), UFM_CTL_E_NULL);
    ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
    ck_assert(x.initialised);
    ck_assert_double_eq(x.sta[0].K1, p.sta.K1_0);
    fx_params(&p, UFM_CTL_CTPD);
    ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
    ck_assert_double_eq(x.sta[1].K1, 0.0); /* no adaptive gain: none shown */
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
        /* want's value of the key, set by name: the round trip must rebuild `want` exactly */
        double v[2];
        key_values(&want, key, nv, v);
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
    tcase_add_test(tc, test_every_key_domain);
    tcase_add_test(tc, test_clear_unsets_every_key);
    tcase_add_test(tc, test_reference_reasons_and_names);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ufm_check_run(suite(), CK_NORMAL, CK_FORK_GETENV);
}
