/* Guards of the step: no heap use (link-time wrapping of malloc/calloc/realloc/free, counted
 * only while ufm_ctl_step runs), saturation with anti-windup and recovery, non-finite inputs and
 * model terms give a status and zero torque and leave the state untouched. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixture.h"
#include "ufm_check.h"

/* ---- heap-call counting via -Wl,--wrap=... (see CMakeLists.txt) ---- */
void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t m);
void *__real_realloc(void *p, size_t n);
void __real_free(void *p);
void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t n, size_t m);
void *__wrap_realloc(void *p, size_t n);
void __wrap_free(void *p);

static int g_counting;
static long g_heap_calls;

void *__wrap_malloc(size_t n) { g_heap_calls += g_counting; return __real_malloc(n); }
void *__wrap_calloc(size_t n, size_t m) { g_heap_calls += g_counting; return __real_calloc(n, m); }
void *__wrap_realloc(void *p, size_t n) { g_heap_calls += g_counting; return __real_realloc(p, n); }
void __wrap_free(void *p) { g_heap_calls += g_counting; __real_free(p); }

static const double PI = 3.14159265358979323846;


START_TEST(test_no_heap_in_step)
{
    g_counting = 1;
    g_heap_calls = 0;
    fx_heap_probe(); /* in another translation unit, so the pair cannot be elided */
    g_counting = 0;
    ck_assert_int_eq(g_heap_calls, 2); /* the wrapping works */

    for (int law = 0; law < UFM_CTL_N_LAWS; ++law) {
        for (int fast = 0; fast < 2; ++fast) {
            ufm_ctl_params_t p;
            fx_params(&p, law);
            p.fast.enabled = fast;
            p.fast.n_modes = 2;
            ufm_ctl_state_t x;
            ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
            const fx_arm_t arm = fx_arm_nominal();
            long calls = 0;
            for (int k = 0; k < 3000; ++k) {
                ufm_ctl_input_t in = {.t = k * 1e-3};
                in.theta[0] = PI + 0.2 * sin(k * 1e-3) + (k % 7 == 0 ? 0.0 : 1e-3 * (k % 5 - 2));
                in.theta[1] = 0.3 * cos(2e-3 * k);
                in.q[0] = 1e-4 * sin(0.1 * k);
                in.q[1] = 1e-6 * cos(0.3 * k);
                const double dth[2] = {0.1, -0.2};
                ufm_slow_terms_t st;
                fx_slow_terms(&arm, in.theta, dth, &st);
                in.slow = &st;
                ufm_ctl_output_t out;
                g_counting = 1;
                g_heap_calls = 0;
                const ufm_ctl_status_t s = ufm_ctl_step(&p, &x, &in, &out);
                g_counting = 0;
                calls += g_heap_calls;
                ck_assert_int_eq(s, UFM_CTL_OK);
            }
            ck_assert_msg(calls == 0, "%s (fast %d): %ld heap calls in steps",
                          ufm_ctl_law_name(law), fast, calls);
        }
    }
}
END_TEST

START_TEST(test_antiwindup_recovers)
{
    /* 250 N m cannot hold the arm against gravity (about 280 N m at joint 1): the arm sags for
     * 1.5 s, the adaptive STA must not wind up, and once the limit is lifted to 1500 N m the arm
     * must be back on the circle within 2.5 s. */
    const int laws[] = {UFM_CTL_ANFSMC, UFM_CTL_NFTSMC, UFM_CTL_IFTSMC};
    for (size_t i = 0; i < 3; ++i) {
        ufm_ctl_params_t p;
        fx_params(&p, laws[i]);
        fx_opts_t o = {.T = 2.0 * PI, .noise = 0.006, .seed = 99, .dist_amp = 5.0,
                       .mass_err = 0.05, .tau_limit_early = 250.0, .t_switch = 1.5,
                       .late_from = 4.0};
        const fx_run_t r = fx_run(&p, &o);
        printf("anti-windup %-7s: limit 250 N m for 1.5 s: max |e| %.3f rad, K1 max %.2f "
               "(K1_0 %.0f), |w| max %.2f; then 1500 N m: max |e| on [4, 2 pi] = (%.5f, %.5f) rad,"
               " K1 max %.2f, last saturated step at %.3f s\n",
               ufm_ctl_law_name(laws[i]), r.e_max_early, r.K1_max_early, p.sta.K1_0,
               r.w_max_early, r.max_late[0], r.max_late[1], r.K1_max, r.t_last_sat);
        fflush(stdout);
        ck_assert_int_eq(r.status, 0);
        ck_assert_double_gt(r.e_max_early, 0.1);        /* it really was saturated */
        ck_assert_double_le(r.K1_max_early, p.sta.K1_0); /* K1 did not grow while saturated */
        ck_assert_double_lt(r.w_max_early, 5.0);
        ck_assert_double_lt(fmax(r.max_late[0], r.max_late[1]), 0.02);
    }
}
END_TEST

static void one_step_inputs(ufm_ctl_input_t *in, ufm_slow_terms_t *st)
{
    const fx_arm_t arm = fx_arm_nominal();
    memset(in, 0, sizeof *in);
    in->t = 0.1;
    in->theta[0] = PI + 0.1;
    in->theta[1] = 0.2;
    const double dth[2] = {0.0, 0.0};
    fx_slow_terms(&arm, in->theta, dth, st);
    in->slow = st;
}

/* Law @p law with the fast law on, ten steps into the one-step inputs. */
static void ten_steps(int law, ufm_ctl_params_t *p, ufm_ctl_state_t *x, ufm_ctl_input_t *in, ufm_slow_terms_t *st,
                      ufm_ctl_output_t *out)
{
    fx_params(p, law);
    p->fast.enabled = 1;
    ufm_ctl_init(p, x);
    one_step_inputs(in, st);
    for (int k = 0; k < 10; ++k)
        ck_assert_int_eq(ufm_ctl_step(p, x, in, out), UFM_CTL_OK);
}

START_TEST(test_nonfinite)
{
    ufm_ctl_params_t p;
    ufm_ctl_state_t x, before;
    ufm_ctl_input_t in;
    ufm_slow_terms_t st;
    ufm_ctl_output_t out;
    ten_steps(UFM_CTL_ANFSMC, &p, &x, &in, &st, &out);
    ck_assert(out.tau[0] != 0.0);

    struct {
        const char *what;
        ufm_ctl_status_t want;
    } cases[] = {{"theta NaN", UFM_CTL_E_INPUT}, {"q inf", UFM_CTL_E_INPUT},
                 {"t NaN", UFM_CTL_E_INPUT},     {"M NaN", UFM_CTL_E_SLOW_TERMS},
                 {"C_r inf", UFM_CTL_E_SLOW_TERMS}, {"eps 0", UFM_CTL_E_SLOW_TERMS},
                 {"M singular", UFM_CTL_E_SINGULAR}, {"N_qq singular", UFM_CTL_E_SINGULAR},
                 {"huge C_r", UFM_CTL_E_NONFINITE}, {"skipped -1", UFM_CTL_E_INPUT},
                 {"sample_gap -1", UFM_CTL_E_INPUT}, {"K_q2 0", UFM_CTL_E_SLOW_TERMS},
                 {"K_q2 -1", UFM_CTL_E_SLOW_TERMS}, {"K_q1 0", UFM_CTL_E_SLOW_TERMS},
                 {"no slow terms", UFM_CTL_E_NULL}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        one_step_inputs(&in, &st);
        ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK); /* out full of a step's values */
        one_step_inputs(&in, &st);
        switch (c) {
        case 0: in.theta[1] = NAN; break;
        case 1: in.q[0] = INFINITY; break;
        case 2: in.t = NAN; break;
        case 3: st.M_thth[1][0] = NAN; break;
        case 4: st.C_r[0] = -INFINITY; break;
        case 5: st.eps = 0.0; break;
        case 6: st.M_thth[0][0] = st.M_thth[0][1] = st.M_thth[1][0] = st.M_thth[1][1] = 1.0; break;
        case 7: memset(st.N_qq, 0, sizeof st.N_qq); break;
        case 8: st.C_r[0] = 1e308; st.F_theta[0] = -1e308; break; /* C_r - F_theta = inf */
        case 9: in.delay.skipped = -1; break;
        case 10: in.delay.sample_gap = -1; break;
        case 11: st.K_q[1] = 0.0; break;
        case 12: st.K_q[1] = -1.0; break;
        case 13: st.K_q[0] = 0.0; break;
        case 14: in.slow = NULL; break;
        }
        before = x;
        const ufm_ctl_status_t s = ufm_ctl_step(&p, &x, &in, &out);
        ck_assert_msg(s == cases[c].want, "%s: got %d (%s), want %d", cases[c].what, s,
                      ufm_ctl_strerror(s), cases[c].want);
        ck_assert_int_eq(out.status, s);
        ck_assert(out.tau[0] == 0.0 && out.tau[1] == 0.0);
        ufm_ctl_output_t zero;
        memset(&zero, 0, sizeof zero);
        zero.status = (int)s;
        ck_assert_msg(memcmp(&out, &zero, sizeof out) == 0, "%s: out holds more than its status", cases[c].what);
        ck_assert_msg(memcmp(&before, &x, sizeof x) == 0, "%s: state changed", cases[c].what);
    }
    /* a stiffness that is positive, however small, is a model like any other */
    one_step_inputs(&in, &st);
    st.K_q[1] = 0.5;
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    /* every status has its own text */
    for (int a = 0; a < UFM_CTL_N_STATUS; ++a) {
        ck_assert_str_ne(ufm_ctl_strerror((ufm_ctl_status_t)a), "unknown status");
        ck_assert_uint_gt(strlen(ufm_ctl_strerror((ufm_ctl_status_t)a)), 0);
        for (int b = 0; b < a; ++b)
            ck_assert_str_ne(ufm_ctl_strerror((ufm_ctl_status_t)a), ufm_ctl_strerror((ufm_ctl_status_t)b));
    }
    ck_assert_str_eq(ufm_ctl_strerror(UFM_CTL_N_STATUS), "unknown status");
    /* and the controller carries on once the inputs are sane again */
    one_step_inputs(&in, &st);
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    ck_assert(isfinite(out.tau[0]) && isfinite(out.tau[1]));

    ufm_ctl_state_t fresh;
    memset(&fresh, 0, sizeof fresh);
    ck_assert_int_eq(ufm_ctl_step(&p, &fresh, &in, &out), UFM_CTL_E_NOT_INIT);
    ck_assert_int_eq(ufm_ctl_step(&p, &x, NULL, &out), UFM_CTL_E_NULL);
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, NULL), UFM_CTL_E_NULL);
}
END_TEST

/* A NaN anywhere in the state the guard covers (each observer's three estimates, both fast
 * observers', K1, w and the IFTSMC integrals, each joint) never comes out of a step that says OK:
 * either the step refuses (E_NONFINITE, zero torque, the state as it was) or the field was
 * overwritten. In the damping form the second fast observer is not used, so only the guard can
 * find it. And a reference with any part non-finite is an input error. */
static int state_finite(const ufm_ctl_state_t *x)
{
    int ok = 1;
    for (int i = 0; i < 2; ++i) {
        const double v[] = {x->obs[i].z0, x->obs[i].z1, x->obs[i].z2, x->fobs[i].z0, x->fobs[i].z1, x->fobs[i].z2,
                            x->sta[i].K1, x->sta[i].w, x->I6[i], x->I7[i]};
        for (size_t k = 0; k < sizeof v / sizeof *v; ++k)
            ok &= isfinite(v[k]) != 0;
    }
    return ok;
}

static double *state_field(ufm_ctl_state_t *x, int f, int i)
{
    switch (f) {
    case 0: return &x->obs[i].z0;
    case 1: return &x->obs[i].z1;
    case 2: return &x->obs[i].z2;
    case 3: return &x->fobs[i].z0;
    case 4: return &x->fobs[i].z1;
    case 5: return &x->fobs[i].z2;
    case 6: return &x->sta[i].K1;
    case 7: return &x->sta[i].w;
    case 8: return &x->I6[i];
    default: return &x->I7[i];
    }
}

START_TEST(test_nan_in_state_never_passes)
{
    int refused = 0;
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law)
        for (int f = 0; f < 10; ++f)
            for (int i = 0; i < 2; ++i) {
                ufm_ctl_params_t p;
                ufm_ctl_state_t x;
                ufm_ctl_input_t in;
                ufm_slow_terms_t st;
                ufm_ctl_output_t out;
                ten_steps(law, &p, &x, &in, &st, &out);
                *state_field(&x, f, i) = NAN;
                const ufm_ctl_state_t before = x;
                const ufm_ctl_status_t s = ufm_ctl_step(&p, &x, &in, &out);
                if (s == UFM_CTL_OK) {
                    ck_assert_msg(state_finite(&x), "law %d, field %d of joint %d: NaN passed a step", law, f, i);
                    ck_assert(isfinite(out.tau[0]) && isfinite(out.tau[1]));
                } else {
                    ck_assert_int_eq(s, UFM_CTL_E_NONFINITE);
                    ck_assert(out.tau[0] == 0.0 && out.tau[1] == 0.0);
                    ck_assert(memcmp(&before, &x, sizeof x) == 0);
                    refused++;
                }
            }
    ck_assert_int_gt(refused, 50);
    /* the reference */
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    ufm_ctl_state_t x;
    ufm_ctl_init(&p, &x);
    ufm_ctl_input_t in;
    ufm_slow_terms_t st;
    ufm_ctl_output_t out;
    for (int part = 0; part < 6; ++part) {
        one_step_inputs(&in, &st);
        ufm_ref_t ref = {{PI, 0.2}, {0.1, -0.1}, {0.0, 0.0}};
        double *v = part < 2 ? &ref.theta[part] : part < 4 ? &ref.dtheta[part - 2] : &ref.ddtheta[part - 4];
        *v = part % 2 ? INFINITY : NAN;
        in.ref = &ref;
        ck_assert_msg(ufm_ctl_step(&p, &x, &in, &out) == UFM_CTL_E_INPUT, "reference part %d", part);
    }
}
END_TEST

START_TEST(test_saturation_flags)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    p.tau_max[0] = p.tau_max[1] = 10.0;
    ufm_ctl_state_t x;
    ufm_ctl_init(&p, &x);
    ufm_ctl_input_t in;
    ufm_slow_terms_t st;
    ufm_ctl_output_t out;
    one_step_inputs(&in, &st);
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    for (int i = 0; i < 2; ++i) {
        ck_assert(fabs(out.tau[i]) <= 10.0);
        ck_assert_int_eq(out.sat[i], fabs(out.tau_cmd[i]) > 10.0);
        ck_assert_double_eq_tol(out.tau_cmd[i], out.tau_slow[i] + out.tau_fast[i], 1e-9);
    }
    ck_assert(out.sat[0]); /* gravity alone needs far more than 10 N m */
    ck_assert(out.aw_K1[0] && out.aw_K1[1]);
    ck_assert(out.K1[0] <= p.sta.K1_0); /* frozen while saturated */
    /* K2 follows the configured rule */
    ck_assert_double_eq_tol(out.K2[0], 2.0 * p.sta.kappa * out.K1[0] + p.sta.mu +
                            4.0 * p.sta.kappa * p.sta.kappa, 1e-12);
    p.sta.K2_form = UFM_CTL_K2_PAPER;
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    ck_assert_double_eq_tol(out.K2[1], 2.0 * p.sta.kappa * out.K1[1], 1e-12);
}
END_TEST

START_TEST(test_init_gates)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    p.anfsmc.sigma = 0.5; /* > 1/e */
    ufm_ctl_state_t x;
    ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_E_PARAMS);
    ck_assert_int_eq(x.initialised, 0);
    ufm_ctl_input_t in;
    ufm_slow_terms_t st;
    ufm_ctl_output_t out;
    one_step_inputs(&in, &st);
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_E_NOT_INIT);
    ck_assert(out.tau[0] == 0.0 && out.tau[1] == 0.0);
    ck_assert_int_eq(ufm_ctl_init(NULL, &x), UFM_CTL_E_NULL);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("ctl_guards");
    TCase *tc = tcase_create("guards");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, test_no_heap_in_step);
    tcase_add_test(tc, test_antiwindup_recovers);
    tcase_add_test(tc, test_nonfinite);
    tcase_add_test(tc, test_nan_in_state_never_passes);
    tcase_add_test(tc, test_saturation_flags);
    tcase_add_test(tc, test_init_gates);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ufm_check_run(suite(), CK_NORMAL, CK_NOFORK); /* the heap counters live in this process */
}
