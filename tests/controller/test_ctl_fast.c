/* The fast subsystem (eqs. 33, 50, 52, 54 with SPEC's zeta1 correction) and the composite torque
 * on a linear two-joint, two-mode flexible arm written here: constant 4x4 mass matrix (joint
 * block of the rigid arm at theta2 = 0.3 rad, modal coupling and modal masses of a plausible
 * clamped-free link with tip mass), modal stiffness K_q = diag(1.6e5, 6e6) N/m (eps = 2.5e-3, the
 * SPEC figure; free-joint mode frequencies 35.8 Hz and 175.6 Hz), structural damping 1 %, no gravity.
 * The slow law (ANFSMC) holds the joints at a fixed reference from an initial deflection
 * q(0) = (5e-4, 2e-5) m. Stated result (test_fast_damps_mode1): mode-1 action cuts the RMS of q1
 * over [0.2, 2] s at least 4x against the slow law alone, with the joints back within 5e-3 rad
 * after 1.5 s. Measured and printed, not asserted: acting on both modes at 1 kHz (worse: N_qtheta
 * is nearly singular here and mode 2 is at a third of Nyquist), and C4 = 1 against SPEC's 0.05
 * (the stiffness term of eq. (54) cancels the elastic force, so zeta1 returns to 0 only through
 * C4 sgn(s_f), at C4 / eps per second).
 * The damping form (test_damping_form_damps_mode1, Kd = 0.2): the same 4x cut, the joints within
 * 5e-3 rad, 200 N m, and its mode observer's rate within 10 % (RMS) of the truth's eta'.
 * This toy arm does not settle the SPEC section 5 question for the real plant; it exercises the
 * law and shows the trend. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixture.h"
#include "step.h" /* the private fast_mode.c, whose algebra test_fast_mode checks */
#include "ufm/ctl/hosm.h"
#include "ufm/ctl/numeric.h"
#include "ufm_check.h"

static double M4[4][4], N4[4][4];
static const double KQ[2] = {1.6e5, 6.0e6};
static const double Q0[2] = {5e-4, 2e-5}; /* initial deflection [m] */

static void inv4(double a[4][4], double out[4][4])
{
    double m[4][8];
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 8; ++j)
            m[i][j] = j < 4 ? a[i][j] : (j - 4 == i);
    for (int c = 0; c < 4; ++c) {
        int piv = c;
        for (int r = c + 1; r < 4; ++r)
            if (fabs(m[r][c]) > fabs(m[piv][c]))
                piv = r;
        for (int j = 0; j < 8; ++j) {
            const double t = m[c][j];
            m[c][j] = m[piv][j];
            m[piv][j] = t;
        }
        const double d = m[c][c];
        for (int j = 0; j < 8; ++j)
            m[c][j] /= d;
        for (int r = 0; r < 4; ++r)
            if (r != c) {
                const double f = m[r][c];
                for (int j = 0; j < 8; ++j)
                    m[r][j] -= f * m[c][j];
            }
    }
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            out[i][j] = m[i][j + 4];
}

static void build_model(ufm_slow_terms_t *st)
{
    const fx_arm_t arm = fx_arm_nominal();
    const double th[2] = {3.0, 0.3}, dth[2] = {0.0, 0.0};
    double M[2][2], cg[2];
    fx_arm_terms(&arm, th, dth, M, cg);
    const double Mthq[2][2] = {{3.0, 0.5}, {2.5, 0.4}}; /* M4 positive definite */
    const double Mqq[2] = {5.0, 5.0};
    memset(M4, 0, sizeof M4);
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
            M4[i][j] = M[i][j];
            M4[i][2 + j] = M4[2 + j][i] = Mthq[i][j];
        }
    M4[2][2] = Mqq[0];
    M4[3][3] = Mqq[1];
    inv4(M4, N4);
    memset(st, 0, sizeof *st);
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
            st->M_thth[i][j] = M4[i][j];
            st->M_thq[i][j] = M4[i][2 + j];
            st->M_qq[i][j] = M4[2 + i][2 + j];
            st->N_thth[i][j] = N4[i][j];
            st->N_thq[i][j] = N4[i][2 + j];
            st->N_qth[i][j] = N4[2 + i][j];
            st->N_qq[i][j] = N4[2 + i][2 + j];
        }
    st->K_q[0] = KQ[0];
    st->K_q[1] = KQ[1];
    st->eps = 1.0 / sqrt(KQ[0]);
}

/* y = (th1, th2, q1, q2, and rates) */
static void rhs(const double y[8], const double tau[2], double dy[8])
{
    const double om[2] = {sqrt(KQ[0] / 5.0), sqrt(KQ[1] / 5.0)};
    double f[4] = {tau[0], tau[1], -KQ[0] * y[2] - 2 * 0.01 * om[0] * 5.0 * y[6],
                   -KQ[1] * y[3] - 2 * 0.01 * om[1] * 5.0 * y[7]};
    for (int i = 0; i < 4; ++i) {
        dy[i] = y[4 + i];
        dy[4 + i] = 0.0;
        for (int j = 0; j < 4; ++j)
            dy[4 + i] += N4[i][j] * f[j];
    }
}

typedef struct {
    double q1_rms, th_max, th_max_late, tau_peak, z2_err_rms, z2_rms;
    int status;
    int fast_from;          /* first step after unsteady_to with a nonzero fast torque (-1: none) */
    int fast_in_unsteady;   /* steps in [unsteady_from, unsteady_to + 90) with a nonzero one */
    int fast_before;        /* steps in [200, unsteady_from) with a nonzero one */
} fast_run_t;

/* The loop of run_params: each command acts lag periods after it is computed (the echo says
 * so); over [unsteady_from, unsteady_to) the echo's shift alternates by one period. */
static struct {
    int lag, unsteady_from, unsteady_to;
} g_loop = {0, -1, -1};

static fast_run_t run_params(const ufm_ctl_params_t *pp);

/* The paper's form (eq. 54) with switching gain C4 and observer bound L. */
static fast_run_t run_L(int enabled, int n_modes, double C4, double L)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    p.fast.enabled = enabled;
    p.fast.form = UFM_FAST_PAPER;
    p.fast.n_modes = n_modes;
    p.fast.C4[0] = p.fast.C4[1] = C4;
    p.fast.L = L;
    return run_params(&p);
}

/* The damping form with gain Kd on mode 1 (and mode 2 with n_modes = 2). */
static fast_run_t run_damping(int n_modes, double Kd)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    p.fast.enabled = 1;
    p.fast.form = UFM_FAST_DAMPING;
    p.fast.n_modes = n_modes;
    p.fast.Kd[0] = p.fast.Kd[1] = Kd;
    return run_params(&p);
}

/* The left eigenvector of N_qq K~'s smaller eigenvalue by inverse iteration on its transpose
 * (independent of the library's closed form), unit length. */
static void low_left_eigenvector(const ufm_slow_terms_t *st, double l[2])
{
    const double e2 = st->eps * st->eps;
    double a[2][2], ainv[2][2];
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
            a[j][i] = st->N_qq[i][j] * e2 * st->K_q[j]; /* the transpose */
    ck_assert_int_eq(ufm_inv2(a, ainv, 1e-12), 0);
    l[0] = 1.0;
    l[1] = 0.3;
    for (int k = 0; k < 200; ++k) {
        double y[2];
        ufm_mul2(ainv, l, y);
        const double n = hypot(y[0], y[1]);
        l[0] = y[0] / n;
        l[1] = y[1] / n;
    }
}

static fast_run_t run_params(const ufm_ctl_params_t *pp)
{
    ufm_ctl_params_t p = *pp;
    const int enabled = p.fast.enabled, n_modes = p.fast.n_modes;
    const double C4 = p.fast.C4[0];
    char msg[256];
    ck_assert_msg(ufm_ctl_params_validate(&p, msg, sizeof msg) == UFM_CTL_OK, "%s", msg);
    ufm_ctl_state_t x;
    ufm_ctl_init(&p, &x);
    ufm_slow_terms_t st;
    build_model(&st);
    /* the observed rate: the paper form's zeta2 of mode 1, the damping form's eta' */
    double l[2] = {1.0, 0.0};
    if (p.fast.form == UFM_FAST_DAMPING)
        low_left_eigenvector(&st, l);
    double z2_err_other = 0.0; /* against the opposite sign (an eigenvector's sign is free) */
    const ufm_ref_t ref = {{3.0, 0.3}, {0.0, 0.0}, {0.0, 0.0}};
    double y[8] = {3.0, 0.3, Q0[0], Q0[1], 0, 0, 0, 0};
    const int sub = 100;
    const double h = p.dt / sub, eps = st.eps;
    fast_run_t r = {0, 0, 0, 0, 0, 0, 0, -1, 0, 0};
    int nw = 0, nz = 0;
    double tau_acting[2] = {0.0, 0.0}, tau_sent[2] = {0.0, 0.0}; /* lag 1: the command before */
    for (int k = 0; k < 2000; ++k) {
        const double t = k * p.dt;
        ufm_ctl_input_t in = {.t = t, .slow = &st, .ref = &ref};
        in.delay.applied_lag = g_loop.lag;
        in.delay.echo_shift = 1 + g_loop.lag + (k >= g_loop.unsteady_from && k < g_loop.unsteady_to ? (k & 1) : 0);
        in.theta[0] = y[0];
        in.theta[1] = y[1];
        in.q[0] = y[2];
        in.q[1] = y[3];
        ufm_ctl_output_t out;
        const ufm_ctl_status_t s = ufm_ctl_step(&p, &x, &in, &out);
        if (s != UFM_CTL_OK) {
            r.status = (int)s;
            return r;
        }
        if (getenv("FAST_TRACE") && enabled == 1 && n_modes == 1 && k % 20 == 0 && C4 < 0.1)
            printf("t %.3f th_err %.4f %.4f q %.2e %.2e zeta1 %.2f %.2f xi_bar %.2f %.2f "
                   "z2hat %.2f z2 %.2f sf %.2f tau_s %.1f %.1f tau_f %.1f %.1f\n", t,
                   y[0] - ref.theta[0], y[1] - ref.theta[1], y[2], y[3], out.zeta1[0],
                   out.zeta1[1], out.xi_bar[0], out.xi_bar[1], out.zeta2_hat[0], y[6] / eps,
                   out.s_f[0], out.tau_slow[0], out.tau_slow[1], out.tau_fast[0],
                   out.tau_fast[1]);
        if (t >= 0.2) {
            r.q1_rms += y[2] * y[2];
            ++nw;
        }
        const int fast = out.tau_fast[0] != 0.0 || out.tau_fast[1] != 0.0;
        if (fast && k >= 200 && k < g_loop.unsteady_from)
            r.fast_before++;
        if (fast && k > g_loop.unsteady_from && k < g_loop.unsteady_to + 90)
            r.fast_in_unsteady++;
        if (fast && g_loop.unsteady_to >= 0 && k >= g_loop.unsteady_to && r.fast_from < 0)
            r.fast_from = k;
        const double *acting = out.tau;
        if (g_loop.lag == 1) {
            tau_acting[0] = tau_sent[0];
            tau_acting[1] = tau_sent[1];
            tau_sent[0] = out.tau[0];
            tau_sent[1] = out.tau[1];
            acting = tau_acting;
        }
        if (enabled && t >= 0.1) {
            /* zeta2 = eps xidot = qdot / eps (xi_bar quasi-constant here); eta' = l . qdot / eps */
            const double z2 = (l[0] * y[6] + l[1] * y[7]) / eps;
            const double d = out.zeta2_hat[0] - z2, d_other = out.zeta2_hat[0] + z2;
            r.z2_err_rms += d * d;
            z2_err_other += d_other * d_other;
            r.z2_rms += z2 * z2;
            ++nz;
        }
        for (int i = 0; i < 2; ++i) {
            r.th_max = fmax(r.th_max, fabs(y[i] - ref.theta[i]));
            if (t >= 1.5)
                r.th_max_late = fmax(r.th_max_late, fabs(y[i] - ref.theta[i]));
            r.tau_peak = fmax(r.tau_peak, fabs(out.tau[i]));
        }
        for (int j = 0; j < sub; ++j) {
            double k1[8], k2[8], k3[8], k4[8], yt[8];
            rhs(y, acting, k1);
            for (int m = 0; m < 8; ++m) yt[m] = y[m] + 0.5 * h * k1[m];
            rhs(yt, acting, k2);
            for (int m = 0; m < 8; ++m) yt[m] = y[m] + 0.5 * h * k2[m];
            rhs(yt, acting, k3);
            for (int m = 0; m < 8; ++m) yt[m] = y[m] + h * k3[m];
            rhs(yt, acting, k4);
            for (int m = 0; m < 8; ++m) y[m] += h / 6.0 * (k1[m] + 2 * k2[m] + 2 * k3[m] + k4[m]);
        }
        if (!isfinite(y[2]) || fabs(y[2]) > 1.0) {
            r.status = -1;
            return r;
        }
    }
    r.q1_rms = sqrt(r.q1_rms / nw);
    r.z2_err_rms = nz ? sqrt(fmin(r.z2_err_rms, z2_err_other) / nz) : 0.0;
    r.z2_rms = nz ? sqrt(r.z2_rms / nz) : 0.0;
    return r;
}

static fast_run_t run(int enabled, int n_modes, double C4)
{
    return run_L(enabled, n_modes, C4, 1.0);
}

START_TEST(test_fast_damps_mode1)
{
    const fast_run_t off = run(0, 1, 0.05), on1 = run(1, 1, 0.05), on2 = run(1, 2, 0.05);
    const fast_run_t on1c = run(1, 1, 1.0);
    printf("fast subsystem (C3 = 1, C4 = 0.05): RMS q1 on [0.2, 2] s: slow only %.3e m, fast "
           "mode 1 %.3e m (%.2fx), fast both modes %.3e m (%.1fx, status %d)\n",
           off.q1_rms, on1.q1_rms, on1.q1_rms / off.q1_rms, on2.q1_rms, on2.q1_rms / off.q1_rms,
           on2.status);
    printf("fast subsystem: max |theta err| slow only / mode 1 / both: %.2e / %.2e / %.2e rad "
           "(on [1.5, 2] s: %.2e / %.2e / %.2e); peak tau %.0f / %.0f / %.0f N m; RMS zeta2_hat "
           "error (mode 1) %.3f against RMS zeta2 %.3f\n",
           off.th_max, on1.th_max, on2.th_max, off.th_max_late, on1.th_max_late,
           on2.th_max_late, off.tau_peak, on1.tau_peak, on2.tau_peak, on1.z2_err_rms,
           on1.z2_rms);
    printf("fast subsystem, mode 1 with C4 = 1: RMS q1 %.3e m (%.2fx), max |theta err| %.2e rad "
           "(on [1.5, 2] s %.2e), peak tau %.0f N m\n",
           on1c.q1_rms, on1c.q1_rms / off.q1_rms, on1c.th_max, on1c.th_max_late, on1c.tau_peak);
    /* the fast observer's L at tau_eps = dt/eps = 0.4: printed, not asserted */
    const double Ls[] = {0.1, 10.0, 100.0};
    for (int i = 0; i < 3; ++i) {
        const fast_run_t rl = run_L(1, 1, 0.05, Ls[i]);
        printf("fast subsystem, mode 1, fast.L = %g (test default 1): RMS q1 %.3e m (%.2fx), "
               "max |theta err| on [1.5, 2] s %.2e rad, peak tau %.0f N m, status %d\n",
               Ls[i], rl.q1_rms, rl.q1_rms / off.q1_rms, rl.th_max_late, rl.tau_peak, rl.status);
    }
    fflush(stdout);
    ck_assert_int_eq(off.status, 0);
    ck_assert_int_eq(on1.status, 0);
    ck_assert_int_eq(on1c.status, 0);
    /* stated: mode-1 action at SPEC's gains cuts the vibration at least 4x, the joints are back
     * within 5e-3 rad after 1.5 s, and the peak torque stays below 200 N m */
    ck_assert_double_lt(on1.q1_rms, 0.25 * off.q1_rms);
    ck_assert_double_lt(on1.th_max_late, 5e-3);
    ck_assert_double_lt(on1.tau_peak, 200.0);
}
END_TEST

START_TEST(test_damping_form_damps_mode1)
{
    const fast_run_t off = run(0, 1, 0.05);
    const double Kds[] = {0.05, 0.1, 0.2, 0.4, 0.8};
    fast_run_t r[5];
    for (int i = 0; i < 5; ++i) {
        r[i] = run_damping(1, Kds[i]);
        printf("fast subsystem, damping form, mode 1, Kd = %.2f: RMS q1 %.3e m (%.2fx slow only), max |theta "
               "err| on [1.5, 2] s %.2e rad, peak tau %.0f N m, RMS zeta2_hat error %.3f of %.3f, status %d\n",
               Kds[i], r[i].q1_rms, r[i].q1_rms / off.q1_rms, r[i].th_max_late, r[i].tau_peak, r[i].z2_err_rms,
               r[i].z2_rms, r[i].status);
    }
    const fast_run_t both = run_damping(2, 0.2);
    printf("fast subsystem, damping form, both modes, Kd = 0.2: RMS q1 %.3e m (%.2fx), status %d\n", both.q1_rms,
           both.q1_rms / off.q1_rms, both.status);
    fflush(stdout);
    ck_assert_int_eq(r[2].status, 0);
    /* the mode's observer: its rate within 10 % (RMS) of the truth's eta' = l . qdot / eps */
    ck_assert_double_lt(r[2].z2_err_rms, 0.10 * r[2].z2_rms);
    ck_assert_double_lt(r[2].q1_rms, 0.25 * off.q1_rms);
    ck_assert_double_lt(r[2].th_max_late, 5e-3);
    ck_assert_double_lt(r[2].tau_peak, 200.0);
}
END_TEST

/* A period of delay between command and plant, told by the echo: the mode's observer runs at
 * the sample's time and predicts over the delay (fast.c), so the damping form still damps the
 * mode and still estimates its rate. */
START_TEST(test_damping_form_through_a_delay)
{
    const fast_run_t off = run(0, 1, 0.05);
    g_loop.lag = 1;
    const fast_run_t off1 = run(0, 1, 0.05), on1 = run_damping(1, 0.2);
    g_loop.lag = 0;
    printf("fast subsystem, damping form, Kd = 0.2, one period of delay: RMS q1 %.3e m (%.2fx slow only at that delay, "
           "%.3e m), RMS zeta2_hat error %.3f of %.3f, max |theta err| on [1.5, 2] s %.2e rad, status %d\n",
           on1.q1_rms, on1.q1_rms / off1.q1_rms, off1.q1_rms, on1.z2_err_rms, on1.z2_rms, on1.th_max_late, on1.status);
    fflush(stdout);
    ck_assert_int_eq(off.status, 0);
    ck_assert_int_eq(on1.status, 0);
    ck_assert_double_lt(on1.q1_rms, 0.25 * off1.q1_rms);
    ck_assert_double_lt(on1.z2_err_rms, 0.10 * on1.z2_rms);
    ck_assert_double_lt(on1.th_max_late, 5e-3);
}
END_TEST

/* While the echo's shift varies the delay is not known to a period, and the damping form gives
 * no torque: from the first echo that differs (step 601: the odd steps differ) to the
 * UFM_CTL_STEADY_MIN'th (32nd) echo after the last one (699) has left the 64-echo window,
 * 699 + 64 + 31 = 794; then it acts again. */
START_TEST(test_damping_form_waits_for_a_steady_delay)
{
    g_loop.unsteady_from = 600;
    g_loop.unsteady_to = 700;
    const fast_run_t r = run_damping(1, 0.2);
    g_loop.unsteady_from = g_loop.unsteady_to = -1;
    printf("fast subsystem, damping form, the echo's shift varying over steps 600-699: fast torque at %d steps of "
           "200-599, %d of 601-789, again from step %d (expected 794)\n",
           r.fast_before, r.fast_in_unsteady, r.fast_from);
    fflush(stdout);
    ck_assert_int_eq(r.status, 0);
    ck_assert_int_eq(r.fast_before, 400);
    ck_assert_int_eq(r.fast_in_unsteady, 0);
    ck_assert_int_eq(r.fast_from, 794);
}
END_TEST

/* fast_mode.c on the test arm's N_qq K~: l is a unit left eigenvector of the smaller eigenvalue
 * with l[1] > 0; the observer's error dynamics Ad (I - K C) have exactly the requested poles; Ad
 * and bf propagate the oscillator as a fine Runge-Kutta integration does. */
START_TEST(test_fast_mode)
{
    ufm_slow_terms_t st;
    build_model(&st);
    const double e2 = st.eps * st.eps, h = 1e-3 / st.eps, r = 0.7;
    double NK[2][2];
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
            NK[i][j] = st.N_qq[i][j] * e2 * st.K_q[j];
    ufm_fast_mode_t m;
    ck_assert_int_eq(ufm_fast_mode(NK, st.N_qth, h, r, &m), 0);
    const double tr = NK[0][0] + NK[1][1], det = NK[0][0] * NK[1][1] - NK[0][1] * NK[1][0];
    ck_assert_double_eq_tol(m.lambda, 0.5 * tr - sqrt(0.25 * tr * tr - det), 1e-12 * tr);
    for (int j = 0; j < 2; ++j)
        ck_assert_double_eq_tol(m.l[0] * NK[0][j] + m.l[1] * NK[1][j], m.lambda * m.l[j], 1e-10 * tr);
    ck_assert_double_eq_tol(hypot(m.l[0], m.l[1]), 1.0, 1e-14);
    ck_assert_double_gt(m.l[1], 0.0);
    /* E = Ad (I - K C), C = (1, 0, 0): its characteristic polynomial's coefficients */
    double E[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            E[i][j] = m.Ad[i][j];
    for (int i = 0; i < 3; ++i) {
        double s = 0.0;
        for (int k = 0; k < 3; ++k)
            s += m.Ad[i][k] * m.K[k];
        E[i][0] = m.Ad[i][0] - s; /* column 0 of Ad (I - K C) */
    }
    const double p[3] = {r, 0.97 * r, 0.94 * r};
    const double c2 = p[0] + p[1] + p[2], c1 = p[0] * p[1] + p[1] * p[2] + p[0] * p[2], c0 = p[0] * p[1] * p[2];
    const double trE = E[0][0] + E[1][1] + E[2][2];
    const double m2 = (E[0][0] * E[1][1] - E[0][1] * E[1][0]) + (E[0][0] * E[2][2] - E[0][2] * E[2][0]) +
                      (E[1][1] * E[2][2] - E[1][2] * E[2][1]);
    const double dE = E[0][0] * (E[1][1] * E[2][2] - E[1][2] * E[2][1]) - E[0][1] * (E[1][0] * E[2][2] - E[1][2] * E[2][0]) +
                      E[0][2] * (E[1][0] * E[2][1] - E[1][1] * E[2][0]);
    ck_assert_double_eq_tol(trE, c2, 1e-9);
    ck_assert_double_eq_tol(m2, c1, 1e-9);
    ck_assert_double_eq_tol(dE, c0, 1e-9);
    /* one period of eta'' = -lambda eta + f + d from (1, 0.5, 0.3), f = 0.2: RK4 at h / 2000 */
    double x[3] = {1.0, 0.5, 0.3}, y[2] = {1.0, 0.5};
    ufm_fast_mode_predict(&m, x, 0.2);
    const int n = 2000;
    for (int k = 0; k < n; ++k) {
        const double dt = h / n;
        double k1[2], k2[2], k3[2], k4[2], yt[2];
#define RHS(v, out) ((out)[0] = (v)[1], (out)[1] = -m.lambda * (v)[0] + 0.2 + 0.3)
        RHS(y, k1);
        yt[0] = y[0] + 0.5 * dt * k1[0]; yt[1] = y[1] + 0.5 * dt * k1[1];
        RHS(yt, k2);
        yt[0] = y[0] + 0.5 * dt * k2[0]; yt[1] = y[1] + 0.5 * dt * k2[1];
        RHS(yt, k3);
        yt[0] = y[0] + dt * k3[0]; yt[1] = y[1] + dt * k3[1];
        RHS(yt, k4);
#undef RHS
        for (int i = 0; i < 2; ++i)
            y[i] += dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
    ck_assert_double_eq_tol(x[0], y[0], 1e-10);
    ck_assert_double_eq_tol(x[1], y[1], 1e-10);
    ck_assert_double_eq_tol(x[2], 0.3, 1e-15);
    /* Other matrices: each candidate eigenvector the better conditioned one in turn, diagonal
     * ones (where one candidate vanishes, and l[1] = 0 needs l[0] > 0), and ones that have no
     * positive smaller eigenvalue or a complex spectrum: refused. */
    static const struct { double a[2][2]; int ok; double l0, l1; } cases[] = {
        {{{4.0, 1.0}, {3.0, 2.0}}, 1, 0, 0},   /* lambda 1: (c, lambda - p) = (3, -3), (lambda - s, b) = (-1, 1) */
        {{{2.0, 3.0}, {1.0, 4.0}}, 1, 0, 0},   /* lambda 1: (1, -1), (-3, 3) */
        {{{1.0, 0.0}, {0.0, 5.0}}, 1, 1.0, 0.0},
        {{{5.0, 0.0}, {0.0, 1.0}}, 1, 0.0, 1.0},
        {{{1.0, 2.0}, {-3.0, 1.0}}, 0, 0, 0},  /* complex */
        {{{-1.0, 0.0}, {0.0, 2.0}}, 0, 0, 0},  /* lambda < 0 */
        {{{0.0, 0.0}, {0.0, 0.0}}, 0, 0, 0},
        {{{3.0, 0.0}, {0.0, 3.0}}, 0, 0, 0},   /* a double eigenvalue: both candidates vanish */
    };
    for (size_t c = 0; c < sizeof cases / sizeof *cases; ++c) {
        ufm_fast_mode_t mm;
        const int rc = ufm_fast_mode(cases[c].a, st.N_qth, h, r, &mm);
        ck_assert_msg((rc == 0) == cases[c].ok, "case %zu: %d", c, rc);
        if (!cases[c].ok)
            continue;
        const double (*a)[2] = cases[c].a;
        for (int j = 0; j < 2; ++j)
            ck_assert_double_eq_tol(mm.l[0] * a[0][j] + mm.l[1] * a[1][j], mm.lambda * mm.l[j], 1e-12);
        ck_assert_double_eq_tol(hypot(mm.l[0], mm.l[1]), 1.0, 1e-14);
        ck_assert(mm.l[1] > 0.0 || (mm.l[1] == 0.0 && mm.l[0] > 0.0));
        if (cases[c].l0 != 0.0 || cases[c].l1 != 0.0) {
            ck_assert_double_eq(mm.l[0], cases[c].l0);
            ck_assert_double_eq(mm.l[1], cases[c].l1);
        }
        /* row = l N_qth */
        for (int j = 0; j < 2; ++j)
            ck_assert_double_eq_tol(mm.row[j], mm.l[0] * st.N_qth[0][j] + mm.l[1] * st.N_qth[1][j], 1e-12);
    }
}
END_TEST

START_TEST(test_xi_bar_static)
{
    /* eq. (33) against the static deflection of the full model under a torque: K_q q = -(M^-1
     * blocks)...; here directly: with qdd = 0 and thdd free, N_qth tau - N_qq K_q q = 0. */
    ufm_slow_terms_t st;
    build_model(&st);
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    p.fast.enabled = 1;
    ufm_ctl_state_t x;
    ufm_ctl_init(&p, &x);
    const ufm_ref_t ref = {{3.0, 0.3}, {0.0, 0.0}, {0.0, 0.0}};
    ufm_ctl_input_t in = {.t = 0.0, .slow = &st, .ref = &ref};
    in.theta[0] = 3.05;
    in.theta[1] = 0.25;
    ufm_ctl_output_t out;
    ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
    /* q_bar = eps^2 xi_bar must satisfy N_qth tau_slow = N_qq K_q q_bar */
    const double eps2 = st.eps * st.eps;
    const double qb[2] = {eps2 * out.xi_bar[0], eps2 * out.xi_bar[1]};
    double lhs[2], kq[2] = {KQ[0] * qb[0], KQ[1] * qb[1]}, rhs2[2];
    ufm_mul2(st.N_qth, out.tau_slow, lhs);
    ufm_mul2(st.N_qq, kq, rhs2);
    for (int i = 0; i < 2; ++i)
        ck_assert_double_eq_tol(lhs[i], rhs2[i], 1e-9 * (1 + fabs(lhs[i])));
    ck_assert(fabs(out.xi_bar[0]) > 0.0);
    /* zeta1 = q / eps^2 - xi_bar with q = 0 */
    ck_assert_double_eq_tol(out.zeta1[0], -out.xi_bar[0], 1e-12);
}
END_TEST

/* Every step's fast quantities satisfy their equations, for both forms, with every term of eq.
 * (33) present (C_r, F_theta, C_f, F_q nonzero), gauges that move, and a fast torque limit that
 * binds now and then:
 *   eq. (33) xi_bar = -K~^-1 [N_qq^-1 N_qth (C_r - tau_slow - F_th) + C_f - F_q]
 *   eq. (34) zeta1 = q / eps^2 - xi_bar (the paper's form with a held sample: its observer's)
 *   paper, eq. (50)/(54): s_f = zeta2_hat + C3 zeta1, v = N_qq K~ zeta1 - C3 zeta2_hat - C4 sgn(s_f),
 *     tau_f = N_qth^-1 v (two modes) or the minimum-norm torque with (N_qth tau_f)_1 = v_1 (one)
 *   damping: v = -Kd eta'_mean - Kp (eta - l . xi_bar), tau_f the minimum-norm torque with
 *     row . tau_f = v (l, row of ufm_fast_mode), eta'_mean = s_f[0], eta = zeta1_hat[0]
 *   tau_f clamped to +-fast.tau_max, tau = tau_slow + tau_f clamped to +-tau_max. */
static double clamp_sym(double v, double m) { return v > m ? m : v < -m ? -m : v; }

static void check_fast_equations(int form, int n_modes, double tau_f_max)
{
    ufm_slow_terms_t st;
    build_model(&st);
    st.C_r[0] = 3.0; st.C_r[1] = -2.0;
    st.F_theta[0] = 0.5; st.F_theta[1] = -0.7;
    st.C_f[0] = 40.0; st.C_f[1] = -25.0;
    st.F_q[0] = 6.0; st.F_q[1] = 9.0;
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    p.fast.enabled = 1;
    p.fast.form = form;
    p.fast.n_modes = n_modes;
    p.fast.Kd[0] = 0.3; p.fast.Kd[1] = 0.2;
    p.fast.Kp[0] = 0.05; p.fast.Kp[1] = 0.0;
    p.fast.C3[0] = 0.8; p.fast.C3[1] = 0.6;
    p.fast.C4[0] = 0.07; p.fast.C4[1] = 0.04;
    p.fast.tau_max = tau_f_max; /* binds at about a third to a half of the steps */
    char msg[256];
    ck_assert_msg(ufm_ctl_params_validate(&p, msg, sizeof msg) == UFM_CTL_OK, "%s", msg);
    ufm_ctl_state_t x;
    ufm_ctl_init(&p, &x);
    const ufm_ref_t ref = {{3.0, 0.3}, {0.0, 0.0}, {0.0, 0.0}};
    const double eps2 = st.eps * st.eps, Kt[2] = {eps2 * st.K_q[0], eps2 * st.K_q[1]};
    double Nqq_inv[2][2], Nqth_inv[2][2];
    ck_assert_int_eq(ufm_inv2(st.N_qth, Nqth_inv, 1e-12), 0);
    const double Nqq00 = st.N_qq[0][0];
    int clamped = 0, nonzero = 0, both = 0, horizons = 0, ds = 0, gaps2 = 0;
    double prev_q[2] = {0.0, 0.0}; /* the last sample's gauges, and whether they were fresh */
    int prev_fresh = 0;
    for (int k = 0; k < 400; ++k) {
        /* the model moves from step to step (as the arm does): the mode's shape l with it */
        st.N_qq[0][0] = Nqq00 * (1.0 + 0.02 * sin(0.3 * k));
        ck_assert_int_eq(ufm_inv2(st.N_qq, Nqq_inv, 1e-12), 0);
        ufm_ctl_input_t in = {.t = k * p.dt, .slow = &st, .ref = &ref};
        in.theta[0] = 3.0 + 0.02 * sin(0.05 * k);
        in.theta[1] = 0.3 - 0.01 * cos(0.04 * k);
        in.q[0] = 4e-4 * sin(0.9 * k) + 1e-4;
        in.q[1] = 2e-5 * cos(1.7 * k);
        in.q_stale = k % 7 == 3; /* a held gauge sample now and then */
        if (form == UFM_FAST_DAMPING) /* a steady delay: the command acts 2 periods on (horizon > 0); */
            in.delay = (ufm_ctl_delay_t){0, k % 11 == 5 ? 2 : 1, 2, 1000}; /* now and then a sample lost */
        ufm_ctl_output_t out;
        const ufm_ctl_state_t before = x;
        ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
        if (form == UFM_FAST_PAPER && k == 0) /* eq. (52) starts at (zeta1, 0, 0) */
            for (int i = 0; i < 2; ++i)
                ck_assert(out.zeta1_hat[i] == out.zeta1[i] && out.zeta2_hat[i] == 0.0 && out.zeta3_hat[i] == 0.0);
        if (form == UFM_FAST_DAMPING) /* one mode: the second's estimates are not made */
            ck_assert(out.zeta1_hat[1] == 0.0 && out.zeta2_hat[1] == 0.0 && out.zeta3_hat[1] == 0.0);
        if (form == UFM_FAST_PAPER && k > 0) {
            for (int i = 0; i < 2; ++i) /* the estimates the law used: the observer's before the step */
                ck_assert(out.zeta1_hat[i] == before.fobs[i].z0 && out.zeta2_hat[i] == before.fobs[i].z1 &&
                          out.zeta3_hat[i] == before.fobs[i].z2);
            /* eq. (52) for both modes: one step of the HOSM observer from there, in fast time,
             * under -N_qq K~ zeta1 + N_qth tau_f (tau_f as applied); a held sample: predicted */
            double NK[2][2], nkz[2], nt[2];
            for (int i = 0; i < 2; ++i)
                for (int j = 0; j < 2; ++j)
                    NK[i][j] = st.N_qq[i][j] * Kt[j];
            const double tf_app[2] = {out.tau[0] - out.tau_slow[0], out.tau[1] - out.tau_slow[1]};
            ufm_mul2(NK, out.zeta1, nkz);
            ufm_mul2(st.N_qth, tf_app, nt);
            ufm_hosm_gains_t gf;
            ufm_hosm_gains(p.fast.L, &gf);
            const ufm_hosm_limits_t limf = {p.fast.zeta2_max, p.fast.zeta3_max};
            for (int i = 0; i < 2; ++i) {
                ufm_hosm_t z = before.fobs[i];
                if (in.q_stale)
                    ufm_hosm_predict(&limf, &z, p.dt / st.eps, -nkz[i] + nt[i]);
                else
                    ufm_hosm_step(&gf, &limf, &z, p.dt / st.eps, out.zeta1[i], -nkz[i] + nt[i]);
                ck_assert_msg(z.z0 == x.fobs[i].z0 && z.z1 == x.fobs[i].z1 && z.z2 == x.fobs[i].z2,
                              "step %d: mode %d's observer is not eq. (52)'s step", k, i + 1);
            }
        }
        const double r[2] = {st.C_r[0] - out.tau_slow[0] - st.F_theta[0], st.C_r[1] - out.tau_slow[1] - st.F_theta[1]};
        double t1[2], t2[2];
        ufm_mul2(st.N_qth, r, t1);
        ufm_mul2(Nqq_inv, t1, t2);
        for (int i = 0; i < 2; ++i) {
            const double xb = -(t2[i] + st.C_f[i] - st.F_q[i]) / Kt[i];
            ck_assert_msg(fabs(out.xi_bar[i] - xb) <= 1e-12 * (1 + fabs(xb)), "form %d step %d: xi_bar%d %.15g, eq. (33) %.15g",
                          form, k, i + 1, out.xi_bar[i], xb);
            /* the paper's form with a held sample: its observer's prediction (eq. 34's note) */
            const double z1 = form == UFM_FAST_PAPER && in.q_stale && k > 0 ? out.zeta1_hat[i] : in.q[i] / eps2 - xb;
            ck_assert_msg(fabs(out.zeta1[i] - z1) <= 1e-9 * (1 + fabs(z1)), "form %d step %d: zeta1%d", form, k, i + 1);
        }
        double tf[2];
        if (form == UFM_FAST_PAPER) {
            double NK[2][2], nkz[2], v[2];
            for (int i = 0; i < 2; ++i)
                for (int j = 0; j < 2; ++j)
                    NK[i][j] = st.N_qq[i][j] * Kt[j];
            ufm_mul2(NK, out.zeta1, nkz);
            for (int i = 0; i < 2; ++i) {
                const double sf = out.zeta2_hat[i] + p.fast.C3[i] * out.zeta1[i];
                ck_assert_msg(fabs(out.s_f[i] - sf) <= 1e-9 * (1 + fabs(sf)), "step %d: s_f%d", k, i + 1);
                v[i] = nkz[i] - p.fast.C3[i] * out.zeta2_hat[i] - p.fast.C4[i] * (sf > 0 ? 1.0 : sf < 0 ? -1.0 : 0.0);
            }
            if (n_modes == 2)
                ufm_mul2(Nqth_inv, v, tf);
            else {
                const double *row = st.N_qth[0], nn = row[0] * row[0] + row[1] * row[1];
                tf[0] = row[0] * v[0] / nn;
                tf[1] = row[1] * v[0] / nn;
            }
        } else {
            double NK[2][2];
            for (int i = 0; i < 2; ++i)
                for (int j = 0; j < 2; ++j)
                    NK[i][j] = st.N_qq[i][j] * Kt[j];
            ufm_fast_mode_t m;
            ck_assert_int_eq(ufm_fast_mode(NK, st.N_qth, p.dt / st.eps, p.fast.obs_pole, &m), 0);
            const double eta_bar = m.l[0] * out.xi_bar[0] + m.l[1] * out.xi_bar[1], f_none = m.lambda * eta_bar;
            /* from the estimate at the sample's time over the step's horizon, period r under the
             * forcing of the command of age horizon - 1 - r (older than any step: this step's
             * quasi-steady one); eta'_mean over the period after */
            if (k == 0) /* seeded by the first gauges: eta = l . q / eps^2 at rest */
                ck_assert(fabs(out.zeta1_hat[0] - (m.l[0] * in.q[0] + m.l[1] * in.q[1]) / eps2) <=
                              1e-12 * fabs(out.zeta1_hat[0]) &&
                          out.zeta2_hat[0] == 0.0 && out.zeta3_hat[0] == 0.0);
            if (k > 0) {
                /* the mode's observer, over the periods since the last sample: from its estimate
                 * there, corrected once by that sample's gauges (if fresh), each period predicted
                 * under the command that acted over it (the echo's, age lag, over the last; one
                 * step older for each period before: a steady delay); stored with its rate and d
                 * clamped; then corrected by this sample's gauges, it is the estimate at this
                 * sample's time */
                double xo[3] = {before.fobs[0].z0, before.fobs[0].z1, before.fobs[0].z2};
                if (prev_fresh) {
                    const double innov = (m.l[0] * prev_q[0] + m.l[1] * prev_q[1]) / eps2 - xo[0];
                    for (int c = 0; c < 3; ++c)
                        xo[c] += m.K[c] * innov;
                }
                for (int back = in.delay.sample_gap - 1; back >= 0; --back) {
                    const int slot = ufm_hist_slot(&before, out.lag + back);
                    ufm_fast_mode_predict(&m, xo, slot >= 0 ? before.f_hist[slot] : f_none);
                }
                gaps2 += in.delay.sample_gap == 2;
                xo[1] = clamp_sym(xo[1], p.fast.zeta2_max);
                xo[2] = clamp_sym(xo[2], p.fast.zeta3_max);
                ck_assert_msg(fabs(x.fobs[0].z0 - xo[0]) <= 1e-9 * (1 + fabs(xo[0])) &&
                              fabs(x.fobs[0].z1 - xo[1]) <= 1e-9 * (1 + fabs(xo[1])) &&
                              fabs(x.fobs[0].z2 - xo[2]) <= 1e-9 * (1 + fabs(xo[2])),
                              "step %d: the mode's observer (%.12g, %.12g, %.12g), want (%.12g, %.12g, %.12g)", k, x.fobs[0].z0,
                              x.fobs[0].z1, x.fobs[0].z2, xo[0], xo[1], xo[2]);
                if (!in.q_stale) {
                    const double innov = (m.l[0] * in.q[0] + m.l[1] * in.q[1]) / eps2 - xo[0];
                    for (int c = 0; c < 3; ++c)
                        xo[c] += m.K[c] * innov;
                }
                ck_assert(fabs(out.zeta1_hat[0] - xo[0]) <= 1e-9 * (1 + fabs(xo[0])) &&
                          fabs(out.zeta3_hat[0] - xo[2]) <= 1e-9 * (1 + fabs(xo[2])));
                ds += fabs(xo[2]) > 1e-9 * (1 + fabs(xo[0]));
            }
            prev_q[0] = in.q[0];
            prev_q[1] = in.q[1];
            prev_fresh = !in.q_stale;
            double xp[3] = {out.zeta1_hat[0], out.zeta2_hat[0], out.zeta3_hat[0]};
            for (int h = 0; h < out.horizon; ++h) {
                const int slot = ufm_hist_slot(&before, out.horizon - 1 - h);
                ufm_fast_mode_predict(&m, xp, slot >= 0 ? before.f_hist[slot] : f_none);
            }
            double x1[3] = {xp[0], xp[1], xp[2]};
            ufm_fast_mode_predict(&m, x1, f_none);
            const double sf = (x1[0] - xp[0]) / (p.dt / st.eps);
            ck_assert_msg(fabs(out.s_f[0] - sf) <= 1e-9 * (1 + fabs(sf)), "step %d: eta'_mean %.12g, want %.12g", k, out.s_f[0], sf);
            horizons += out.horizon;
            const double v = -p.fast.Kd[0] * sf - p.fast.Kp[0] * (xp[0] - eta_bar);
            const double nn = m.row[0] * m.row[0] + m.row[1] * m.row[1];
            tf[0] = m.row[0] * v / nn;
            tf[1] = m.row[1] * v / nn;
        }
        for (int i = 0; i < 2; ++i) {
            const double want = clamp_sym(tf[i], p.fast.tau_max);
            ck_assert_msg(fabs(out.tau_fast[i] - want) <= 1e-9 * (1 + fabs(want)), "form %d modes %d step %d: tau_f%d %.12g, want %.12g",
                          form, n_modes, k, i + 1, out.tau_fast[i], want);
            clamped += fabs(tf[i]) > p.fast.tau_max;
            nonzero += out.tau_fast[i] != 0.0;
            const double tau = clamp_sym(out.tau_slow[i] + out.tau_fast[i], p.tau_max[i]);
            ck_assert_msg(fabs(out.tau[i] - tau) <= 1e-9 * (1 + fabs(tau)), "step %d: tau%d", k, i + 1);
        }
        both += out.tau_fast[0] != 0.0 && out.tau_fast[1] != 0.0;
    }
    printf("fast equations, form %d, %d mode(s): tau_f clamped %d times, nonzero %d, both joints %d\n", form, n_modes,
           clamped, nonzero, both);
    ck_assert_int_gt(clamped, 5);
    ck_assert_int_lt(clamped, nonzero);
    ck_assert_int_gt(both, 300);
    if (form == UFM_FAST_DAMPING) {
        ck_assert_int_gt(horizons, 2 * 300); /* predicted over 2 periods or more, once warm */
        ck_assert_int_gt(ds, 300);           /* and the model's lack d estimated */
        ck_assert_int_gt(gaps2, 30);         /* over two periods now and then */
    }
}

START_TEST(test_fast_equations_paper_one) { check_fast_equations(UFM_FAST_PAPER, 1, 100.0); }
END_TEST
/* two modes through N_qth^-1, nearly singular on this arm: torques of 1e7 N m (run_L's note) */
START_TEST(test_fast_equations_paper_two) { check_fast_equations(UFM_FAST_PAPER, 2, 1e7); }
END_TEST
START_TEST(test_fast_equations_damping) { check_fast_equations(UFM_FAST_DAMPING, 1, 30.0); }
END_TEST

/* The status of a first step of ANFSMC with one mode of the fast law in @p form on @p st
 * (det_tol as given, or the fixture's where it is 0). */
static ufm_ctl_status_t first_fast_step(const ufm_slow_terms_t *st, int form, double det_tol)
{
    ufm_ctl_params_t p;
    fx_params(&p, UFM_CTL_ANFSMC);
    if (det_tol > 0.0)
        p.det_tol = det_tol;
    p.fast.enabled = 1;
    p.fast.form = form;
    p.fast.n_modes = 1;
    ufm_ctl_state_t x;
    ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
    const ufm_ref_t ref = {{3.0, 0.3}, {0.0, 0.0}, {0.0, 0.0}};
    ufm_ctl_input_t in = {.t = 0.0, .slow = st, .ref = &ref, .theta = {3.01, 0.29}, .q = {3e-4, 1e-5}};
    ufm_ctl_output_t out;
    return ufm_ctl_step(&p, &x, &in, &out);
}

/* The one-mode torque is refused where its row vanishes against its matrix: |row|^2 <=
 * det_tol max|N_qth|^2 (the paper's form: row = N_qth's first); here row = (s, 0) in
 * N_qth = [[s, 0], [0, 10]], s from 1e-8 to 1, 20 a decade, across the edge. */
START_TEST(test_fast_row_vanishes)
{
    int refused = 0, taken = 0;
    for (int k = 0; k <= 160; ++k) {
        const double sc = pow(10.0, -8.0 + k / 20.0);
        ufm_slow_terms_t st;
        build_model(&st);
        st.N_qth[0][0] = sc;
        st.N_qth[0][1] = st.N_qth[1][0] = 0.0;
        st.N_qth[1][1] = 10.0;
        ufm_ctl_params_t p;
        fx_params(&p, UFM_CTL_ANFSMC);
        const int want_ok = sc * sc > p.det_tol * 100.0;
        const ufm_ctl_status_t got = first_fast_step(&st, UFM_FAST_PAPER, 0.0);
        ck_assert_msg(got == (want_ok ? UFM_CTL_OK : UFM_CTL_E_SINGULAR), "row (%g, 0): %s", sc, ufm_ctl_strerror(got));
        refused += !want_ok;
        taken += want_ok;
    }
    ck_assert_int_gt(refused, 10);
    ck_assert_int_gt(taken, 10);
    /* at the edge itself, in powers of two (exact): |row|^2 = 2^-24 = det_tol 8^2 is refused,
     * one ulp-ish above it is taken */
    for (int above = 0; above <= 1; ++above) {
        ufm_slow_terms_t st;
        build_model(&st);
        st.N_qth[0][0] = ldexp(1.0, -12) * (above ? 1.0 + ldexp(1.0, -20) : 1.0);
        st.N_qth[0][1] = st.N_qth[1][0] = 0.0;
        st.N_qth[1][1] = 8.0;
        ck_assert_int_eq(first_fast_step(&st, UFM_FAST_PAPER, ldexp(1.0, -30)), above ? UFM_CTL_OK : UFM_CTL_E_SINGULAR);
    }
}
END_TEST

/* ufm_fast_mode's eigenvector sign: l[1] > 0, or l[0] > 0 where l[1] = 0. Here NK is lower
 * triangular with its smaller eigenvalue first (lambda = 1, left eigenvector (c, 0)/|c|). */
START_TEST(test_fast_mode_sign_on_an_axis)
{
    const double Nqth[2][2] = {{1.0, 0.0}, {0.0, 1.0}};
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        const double NK[2][2] = {{1.0, 0.0}, {5.0 * sgn, 3.0}};
        ufm_fast_mode_t m;
        ck_assert_int_eq(ufm_fast_mode(NK, Nqth, 0.01, 0.7, &m), 0);
        ck_assert(m.lambda == 1.0);
        ck_assert_msg(m.l[0] == 1.0 && m.l[1] == 0.0, "c = %d: l = (%g, %g), want (1, 0)", 5 * sgn, m.l[0], m.l[1]);
    }
    /* c small (1/16), however small: still l[0] > 0 (exact in binary: lambda = 1) */
    const double NKs[2][2] = {{1.0, 0.0}, {0.0625, 1.03125}};
    ufm_fast_mode_t m;
    ck_assert_int_eq(ufm_fast_mode(NKs, Nqth, 0.01, 0.7, &m), 0);
    ck_assert(m.lambda == 1.0);
    ck_assert_msg(m.l[0] == 1.0 && m.l[1] == 0.0, "c = 1/16: l = (%g, %g), want (1, 0)", m.l[0], m.l[1]);
}
END_TEST

/* The damping form's row is l . N_qth, refused against N_qth's largest entry wherever that
 * stands: with l = (0, 1) the row is N_qth's second, and N_qth[0][0] is the scale. */
START_TEST(test_damping_row_against_the_largest_entry)
{
    for (int small = 0; small <= 1; ++small) {
        ufm_slow_terms_t st;
        build_model(&st);
        const double e2 = st.eps * st.eps;
        memset(st.N_qq, 0, sizeof st.N_qq);
        st.N_qq[0][0] = st.N_qq[1][1] = 1.0;
        st.K_q[0] = 2.0 / e2; /* NK = diag(2, 1): lambda = 1, l = (0, 1) */
        st.K_q[1] = 1.0 / e2;
        memset(st.N_qth, 0, sizeof st.N_qth);
        st.N_qth[0][0] = 10.0;
        st.N_qth[1][1] = small ? 1e-8 : 1.0;
        ck_assert_int_eq(first_fast_step(&st, UFM_FAST_DAMPING, 0.0), small ? UFM_CTL_E_SINGULAR : UFM_CTL_OK);
    }
}
END_TEST

/* The fast law runs for the laws whose bit [fast] laws sets, and only for them. */
START_TEST(test_fast_for_the_laws_it_names)
{
    ufm_slow_terms_t st;
    build_model(&st);
    const ufm_ref_t ref = {{3.0, 0.3}, {0.0, 0.0}, {0.0, 0.0}};
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law)
        for (int mask = 0; mask < 4; ++mask) {
            ufm_ctl_params_t p;
            fx_params(&p, law);
            p.fast.enabled = 1;
            p.fast.form = mask / 2 ? UFM_FAST_PAPER : UFM_FAST_DAMPING;
            p.fast.C3[0] = p.fast.C3[1] = 1.0;
            p.fast.C4[0] = p.fast.C4[1] = 0.5;
            p.fast.laws = mask % 2 ? (1 << law) : ((1 << UFM_CTL_N_LAWS) - 1) & ~(1 << law);
            if (mask % 2 == 0) /* saturated: the applied torque differs from the slow law's */
                p.tau_max[0] = p.tau_max[1] = 0.5;
            ufm_ctl_state_t x;
            ck_assert_int_eq(ufm_ctl_init(&p, &x), UFM_CTL_OK);
            ufm_ctl_input_t in = {.t = 0.0, .slow = &st, .ref = &ref, .theta = {3.01, 0.29}, .q = {3e-4, 1e-5}};
            ufm_ctl_output_t out;
            int nonzero = 0;
            for (int k = 0; k < 20; ++k) {
                in.t = k * p.dt;
                ck_assert_int_eq(ufm_ctl_step(&p, &x, &in, &out), UFM_CTL_OK);
                nonzero += out.tau_fast[0] != 0.0 || out.tau_fast[1] != 0.0;
                if (mask % 2 == 0) { /* no fast law: none of its quantities, its observers at rest */
                    for (int i = 0; i < 2; ++i)
                        ck_assert(out.tau_fast[i] == 0.0 && out.zeta1[i] == 0.0 && out.xi_bar[i] == 0.0 &&
                                  out.s_f[i] == 0.0 && out.zeta1_hat[i] == 0.0 && out.zeta2_hat[i] == 0.0 &&
                                  out.zeta3_hat[i] == 0.0 && x.fobs[i].z0 == 0.0 && x.fobs[i].z1 == 0.0 &&
                                  x.fobs[i].z2 == 0.0);
                    for (int h = 0; h < UFM_CTL_HIST; ++h)
                        ck_assert(x.f_hist[h] == 0.0);
                }
            }
            ck_assert_msg(mask % 2 ? nonzero > 0 : nonzero == 0, "law %d form %d, its bit %s: %d steps with a fast torque", law,
                          p.fast.form, mask % 2 ? "set" : "clear", nonzero);
        }
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("ctl_fast");
    TCase *tc = tcase_create("fast");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, test_fast_damps_mode1);
    tcase_add_test(tc, test_fast_row_vanishes);
    tcase_add_test(tc, test_fast_mode_sign_on_an_axis);
    tcase_add_test(tc, test_damping_row_against_the_largest_entry);
    tcase_add_test(tc, test_damping_form_damps_mode1);
    tcase_add_test(tc, test_damping_form_through_a_delay);
    tcase_add_test(tc, test_damping_form_waits_for_a_steady_delay);
    tcase_add_test(tc, test_fast_mode);
    tcase_add_test(tc, test_xi_bar_static);
    tcase_add_test(tc, test_fast_equations_paper_one);
    tcase_add_test(tc, test_fast_equations_paper_two);
    tcase_add_test(tc, test_fast_equations_damping);
    tcase_add_test(tc, test_fast_for_the_laws_it_names);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return ufm_check_run(suite(), CK_NORMAL, CK_FORK_GETENV);
}
