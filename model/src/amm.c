/* The AMM model, eq. (19): evaluation, accelerations, integrator, energy, end effector. */
#include "ufm/amm.h"

#include <math.h>
#include <string.h>

static int finite_pos(double v) { return isfinite(v) && v > 0.0; }
static int finite_nonneg(double v) { return isfinite(v) && v >= 0.0; }

static void pack(const ufm_amm_state_t *s, double x[UFM_NDOF], double v[UFM_NDOF])
{
    x[0] = s->theta[0];
    x[1] = s->theta[1];
    v[0] = s->dtheta[0];
    v[1] = s->dtheta[1];
    for (int i = 0; i < UFM_N_MODES; ++i) {
        x[2 + i] = s->q[i];
        v[2 + i] = s->dq[i];
    }
}

static void unpack(const double x[UFM_NDOF], const double v[UFM_NDOF], ufm_amm_state_t *s)
{
    s->theta[0] = x[0];
    s->theta[1] = x[1];
    s->dtheta[0] = v[0];
    s->dtheta[1] = v[1];
    for (int i = 0; i < UFM_N_MODES; ++i) {
        s->q[i] = x[2 + i];
        s->dq[i] = v[2 + i];
    }
}

ufm_model_status_t ufm_amm_init(const ufm_arm_params_t *p, ufm_amm_model_t *md)
{
    if (!p || !md) return UFM_MODEL_EINVAL;
    if (!finite_nonneg(p->l0) || !finite_pos(p->l1) || !finite_pos(p->l2)
        || !finite_pos(p->rho1) || !finite_pos(p->rho2) || !finite_pos(p->EI)
        || !finite_nonneg(p->m_tip) || !finite_nonneg(p->g)
        || !finite_nonneg(p->J_hub[0]) || !finite_nonneg(p->J_hub[1]))
        return UFM_MODEL_EINVAL;
    for (int i = 0; i < UFM_N_MODES; ++i)
        if (!finite_nonneg(p->zeta[i])) return UFM_MODEL_EINVAL;
    if (p->water) {
        if (p->n_units < 1 || p->n_units > UFM_MAX_UNITS || !finite_nonneg(p->rho_f)
            || !finite_nonneg(p->C_D) || !finite_nonneg(p->C_M) || !finite_nonneg(p->D)
            || !finite_nonneg(p->A_d))
            return UFM_MODEL_EINVAL;
    }
    memset(md, 0, sizeof *md);
    md->p = *p;
    ufm_model_status_t st = ufm_modes_init(p, &md->modes);
    if (st != UFM_MODEL_OK) return st;
    const ufm_modes_t *mo = &md->modes;

    ufm_gen_const_t *k = &md->k;
    k->l0 = p->l0;
    k->l1 = p->l1;
    k->l2 = p->l2;
    k->rho1 = p->rho1;
    k->rho2 = p->rho2;
    k->m = p->m_tip;
    k->g = p->g;
    k->J1 = p->J_hub[0];
    k->J2 = p->J_hub[1];
    for (int i = 0; i < UFM_N_MODES; ++i) {
        k->Iphi[i] = mo->Iphi[i];
        k->Ixphi[i] = mo->Ixphi[i];
        k->phiL[i] = mo->phiL[i];
        for (int j = 0; j < UFM_N_MODES; ++j) {
            k->Ipp[i][j] = mo->Ipp[i][j];
            k->K[i][j] = mo->K[i][j];
        }
        /* modal damping on the clamped in-air mode: D_ii = 2 zeta_i omega_i M_ii */
        md->D[i] = 2.0 * p->zeta[i] * sqrt(mo->K[i][i] * mo->Mq[i][i]);
    }

    const int n = (p->n_units >= 1 && p->n_units <= UFM_MAX_UNITS) ? p->n_units : 1;
    md->dx[0] = p->l1 / n;
    md->dx[1] = p->l2 / n;
    for (int u = 0; u < n; ++u) {
        md->xu[0][u] = (u + 0.5) * md->dx[0];
        md->xu[1][u] = (u + 0.5) * md->dx[1];
        for (int i = 0; i < UFM_N_MODES; ++i) {
            double f[3];
            ufm_mode_shape(mo, i, md->xu[1][u], f);
            md->phi_u[u][i] = f[0];
            md->dphi_u[u][i] = f[1];
        }
    }
    return UFM_MODEL_OK;
}

ufm_model_status_t ufm_amm_eval(const ufm_amm_model_t *md, const double x[UFM_NDOF],
                                const double v[UFM_NDOF], const ufm_carrier_t *c,
                                ufm_amm_terms_t *tm)
{
    if (!md || !x || !v || !c || !tm) return UFM_MODEL_EINVAL;
    double Mf[UFM_NDOF * UFM_NDOF];
    ufm_gen_mass(&md->k, x, Mf);            /* eq. (19), A1-A10 */
    ufm_gen_bias(&md->k, x, v, c, tm->h);   /* eq. (19), A11-A16 */
    ufm_model_status_t st = ufm_hydro_eval(md, x, v, c, &tm->hydro);
    if (st != UFM_MODEL_OK) return st;
    for (int i = 0; i < UFM_NDOF; ++i) {
        tm->Dv[i] = (i >= 2) ? md->D[i - 2] * v[i] : 0.0;
        for (int j = 0; j < UFM_NDOF; ++j) {
            tm->M[i][j] = Mf[i * UFM_NDOF + j];
            tm->M_tot[i][j] = tm->M[i][j] + tm->hydro.M_added[i][j];
        }
    }
    return UFM_MODEL_OK;
}

ufm_model_status_t ufm_spd_solve(int n, const double A[UFM_NDOF][UFM_NDOF], const double *b,
                                 double *x)
{
    if (n < 1 || n > UFM_NDOF || !A || !b || !x) return UFM_MODEL_EINVAL;
    double L[UFM_NDOF][UFM_NDOF] = {{0}};
    for (int j = 0; j < n; ++j) {
        double d = A[j][j];
        for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
        if (!(d > 0.0) || !isfinite(d)) return UFM_MODEL_ESINGULAR;
        L[j][j] = sqrt(d);
        for (int i = j + 1; i < n; ++i) {
            double s = A[i][j];
            for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
            L[i][j] = s / L[j][j];
        }
    }
    double y[UFM_NDOF];
    for (int i = 0; i < n; ++i) {
        double s = b[i];
        for (int k = 0; k < i; ++k) s -= L[i][k] * y[k];
        y[i] = s / L[i][i];
    }
    for (int i = n - 1; i >= 0; --i) {
        double s = y[i];
        for (int k = i + 1; k < n; ++k) s -= L[k][i] * x[k];
        x[i] = s / L[i][i];
    }
    return UFM_MODEL_OK;
}

/* Solves A a = b with the locked joints' rows and columns replaced by the identity (a_j = 0). */
static ufm_model_status_t solve_locked(const double A[UFM_NDOF][UFM_NDOF], const double b[UFM_NDOF],
                                       const int lock[2], double a[UFM_NDOF])
{
    double Al[UFM_NDOF][UFM_NDOF], bl[UFM_NDOF];
    for (int i = 0; i < UFM_NDOF; ++i) {
        const int li = (i < 2) && lock[i];
        bl[i] = li ? 0.0 : b[i];
        for (int j = 0; j < UFM_NDOF; ++j) {
            const int lj = (j < 2) && lock[j];
            Al[i][j] = (li || lj) ? (i == j ? 1.0 : 0.0) : A[i][j];
        }
    }
    return ufm_spd_solve(UFM_NDOF, (const double (*)[UFM_NDOF])Al, bl, a);
}

/* J_tip^T f: the tip's inertial velocity is affine in the generalized velocities, so column i of
 * J_tip is the tip velocity for v = e_i less that for v = 0 (the carrier's part). */
static void tip_force(const ufm_amm_model_t *md, const double x[UFM_NDOF], const ufm_carrier_t *c,
                      const double f[2], double Q[UFM_NDOF])
{
    memset(Q, 0, UFM_NDOF * sizeof *Q);
    if (f[0] == 0.0 && f[1] == 0.0) return;
    double v[UFM_NDOF] = {0}, p[2], pt[2], ptd[2], v0[2], vi[2];
    ufm_gen_tip(&md->k, x, v, c, 0.0, p, v0, pt, ptd);
    for (int i = 0; i < UFM_NDOF; ++i) {
        v[i] = 1.0;
        ufm_gen_tip(&md->k, x, v, c, 0.0, p, vi, pt, ptd);
        v[i] = 0.0;
        Q[i] = (vi[0] - v0[0]) * f[0] + (vi[1] - v0[1]) * f[1];
    }
}

void ufm_amm_tip_force(const ufm_amm_model_t *md, const ufm_amm_state_t *s, const ufm_carrier_t *c,
                       const double f[2], double Q[UFM_NDOF])
{
    double x[UFM_NDOF], v[UFM_NDOF];
    pack(s, x, v);
    tip_force(md, x, c, f, Q);
}

ufm_model_status_t ufm_amm_accel(const ufm_amm_model_t *md, const ufm_amm_state_t *s,
                                 const ufm_amm_input_t *u, const ufm_carrier_t *c,
                                 double a[UFM_NDOF], double reaction[2])
{
    if (!md || !s || !u || !c || !a) return UFM_MODEL_EINVAL;
    double x[UFM_NDOF], v[UFM_NDOF], f[UFM_NDOF], q_tip[UFM_NDOF];
    pack(s, x, v);
    ufm_amm_terms_t tm;
    ufm_model_status_t st = ufm_amm_eval(md, x, v, c, &tm);
    if (st != UFM_MODEL_OK) return st;
    tip_force(md, x, c, u->f_tip, q_tip);
    for (int i = 0; i < UFM_NDOF; ++i)
        f[i] = (i < 2 ? u->tau[i] : 0.0) + q_tip[i] + tm.hydro.Q[i] - tm.h[i] - tm.Dv[i];
    st = solve_locked((const double (*)[UFM_NDOF])tm.M_tot, f, u->lock, a);
    if (st != UFM_MODEL_OK) return st;
    if (reaction) {
        for (int j = 0; j < 2; ++j) {
            double r = -f[j];
            for (int i = 0; i < UFM_NDOF; ++i) r += tm.M_tot[j][i] * a[i];
            reaction[j] = u->lock[j] ? r : 0.0;
        }
    }
    for (int i = 0; i < UFM_NDOF; ++i)
        if (!isfinite(a[i])) return UFM_MODEL_ENONFINITE;
    return UFM_MODEL_OK;
}

/* Structural terms at (x, v, c); the hydrodynamic terms are evaluated too unless hy_reuse is
 * given, in which case they are copied from it. */
static ufm_model_status_t eval_terms(const ufm_amm_model_t *md, const double x[UFM_NDOF],
                                     const double v[UFM_NDOF], const ufm_carrier_t *c,
                                     const ufm_hydro_t *hy_reuse, ufm_amm_terms_t *tm)
{
    if (!hy_reuse) return ufm_amm_eval(md, x, v, c, tm);
    double Mf[UFM_NDOF * UFM_NDOF];
    ufm_gen_mass(&md->k, x, Mf);
    ufm_gen_bias(&md->k, x, v, c, tm->h);
    tm->hydro = *hy_reuse;
    for (int i = 0; i < UFM_NDOF; ++i) {
        tm->Dv[i] = (i >= 2) ? md->D[i - 2] * v[i] : 0.0;
        for (int j = 0; j < UFM_NDOF; ++j) {
            tm->M[i][j] = Mf[i * UFM_NDOF + j];
            tm->M_tot[i][j] = tm->M[i][j] + tm->hydro.M_added[i][j];
        }
    }
    return UFM_MODEL_OK;
}

/* One implicit-midpoint velocity increment from (x0, v0) with the non-stiff terms tm evaluated
 * at xe: (M + dt/2 D + dt^2/4 K) dv = dt (r - K x0 - D v0 - dt/2 K v0), where
 * r = [tau; 0] + Q - (h - K q) collects everything but the modal stiffness and damping. For a
 * linear oscillator this is the trapezoidal rule, which conserves its energy exactly. */
static ufm_model_status_t stage(const ufm_amm_model_t *md, const ufm_amm_terms_t *tm,
                                const double x0[UFM_NDOF], const double v0[UFM_NDOF],
                                const double xe[UFM_NDOF], const ufm_amm_input_t *u,
                                const double q_tip[UFM_NDOF], double dt, double dv[UFM_NDOF])
{
    const double (*K)[UFM_N_MODES] = md->k.K;
    double A[UFM_NDOF][UFM_NDOF], b[UFM_NDOF];
    for (int i = 0; i < UFM_NDOF; ++i) {
        double r = (i < 2 ? u->tau[i] : 0.0) + q_tip[i] + tm->hydro.Q[i] - tm->h[i];
        if (i >= 2) {
            const int m = i - 2;
            double kx = 0.0, kxe = 0.0, kv = 0.0;
            for (int j = 0; j < UFM_N_MODES; ++j) {
                kx += K[m][j] * x0[2 + j];
                kxe += K[m][j] * xe[2 + j];
                kv += K[m][j] * v0[2 + j];
            }
            r += kxe - kx - md->D[m] * v0[i] - 0.5 * dt * kv;
        }
        b[i] = dt * r;
        for (int j = 0; j < UFM_NDOF; ++j) {
            A[i][j] = tm->M_tot[i][j];
            if (i >= 2 && j >= 2) A[i][j] += 0.25 * dt * dt * K[i - 2][j - 2];
        }
        if (i >= 2) A[i][i] += 0.5 * dt * md->D[i - 2];
    }
    return solve_locked((const double (*)[UFM_NDOF])A, b, u->lock, dv);
}

static ufm_model_status_t carrier_at(const ufm_carrier_src_t *src, double t, ufm_carrier_t *c)
{
    if (!src->fn || src->fn(src->ctx, t, c) != 0) return UFM_MODEL_ECARRIER;
    return UFM_MODEL_OK;
}

static int hydro_finite(const ufm_hydro_t *hy)
{
    const double *d = (const double *)hy;
    double acc = 0.0;
    for (size_t i = 0; i < sizeof *hy / sizeof(double); ++i) acc += d[i] * 0.0;
    return acc == 0.0;   /* NaN or inf anywhere makes the sum NaN */
}

/* Midpoint estimate from an increment: x1 = x0 + dt/2 (v0 + v1), xm = (x0 + x1)/2. */
static void midpoint(const double x0[UFM_NDOF], const double v0[UFM_NDOF],
                     const double dv[UFM_NDOF], double dt, double xm[UFM_NDOF],
                     double vm[UFM_NDOF])
{
    for (int i = 0; i < UFM_NDOF; ++i) {
        vm[i] = v0[i] + 0.5 * dv[i];
        xm[i] = x0[i] + 0.5 * dt * vm[i];
    }
}

/* The step is the implicit midpoint rule on all of eq. (19), with the linear modal stiffness and
 * damping exactly implicit and the rest solved by fixed-point iteration from an explicit
 * predictor: three evaluations of M and h (predictor + two corrector sweeps; one sweep leaves
 * the O(dt^3) asymmetry that made the energy drift 0.56 % in 5 s at 2.5e-4 s, two give 0.02 %),
 * and one of the water terms (they cost three times M and h): the predictor uses the previous
 * step's, which test_model_energy shows keeps the step second order with water on; without any
 * water in the predictor the order drops to one. */
ufm_model_status_t ufm_amm_step(const ufm_amm_model_t *md, ufm_amm_state_t *s,
                                const ufm_amm_input_t *u, const ufm_carrier_src_t *src,
                                double dt)
{
    if (!md || !s || !u || !src || !(dt > 0.0) || !isfinite(dt)) return UFM_MODEL_EINVAL;
    double x0[UFM_NDOF], v0[UFM_NDOF], dv[UFM_NDOF], xm[UFM_NDOF], vm[UFM_NDOF];
    pack(s, x0, v0);
    for (int i = 0; i < UFM_NDOF; ++i)
        if (!isfinite(x0[i]) || !isfinite(v0[i])) return UFM_MODEL_ENONFINITE;
    if (!isfinite(u->tau[0]) || !isfinite(u->tau[1]) || !isfinite(u->f_tip[0]) || !isfinite(u->f_tip[1]) ||
        !isfinite(s->t))
        return UFM_MODEL_ENONFINITE;
    ufm_carrier_t c0, cm;
    ufm_amm_terms_t tp, tc;
    double q_tip[UFM_NDOF];

    ufm_model_status_t st = carrier_at(src, s->t, &c0);
    if (st == UFM_MODEL_OK) st = carrier_at(src, s->t + 0.5 * dt, &cm);
    if (st == UFM_MODEL_OK) tip_force(md, x0, &c0, u->f_tip, q_tip);
    /* predictor: the structure at the start of the step, the water terms of the previous step's
     * midpoint (O(dt) old, so the midpoint guess is O(dt^2) off); garbage there (a state that was
     * not zeroed) must not poison the step, zeros only cost accuracy in this one step */
    ufm_hydro_t guess = s->water_prev;
    if (!hydro_finite(&guess)) memset(&guess, 0, sizeof guess);
    if (st == UFM_MODEL_OK) st = eval_terms(md, x0, v0, &c0, &guess, &tp);
    if (st == UFM_MODEL_OK) st = stage(md, &tp, x0, v0, x0, u, q_tip, dt, dv);
    if (st != UFM_MODEL_OK) return st;
    midpoint(x0, v0, dv, dt, xm, vm);
    /* corrector sweep 1: everything at the predicted midpoint (the one water evaluation) */
    st = eval_terms(md, xm, vm, &cm, NULL, &tc);
    if (st == UFM_MODEL_OK) st = stage(md, &tc, x0, v0, xm, u, q_tip, dt, dv);
    if (st != UFM_MODEL_OK) return st;
    midpoint(x0, v0, dv, dt, xm, vm);
    /* corrector sweep 2: the structure at the corrected midpoint, the water from sweep 1 (O(dt^2)
     * off, which keeps the step second order) */
    tp.hydro = tc.hydro;
    st = eval_terms(md, xm, vm, &cm, &tp.hydro, &tc);
    if (st == UFM_MODEL_OK) st = stage(md, &tc, x0, v0, xm, u, q_tip, dt, dv);
    if (st != UFM_MODEL_OK) return st;
    double x1[UFM_NDOF], v1[UFM_NDOF];
    for (int i = 0; i < UFM_NDOF; ++i) {
        v1[i] = v0[i] + dv[i];
        x1[i] = x0[i] + 0.5 * dt * (v0[i] + v1[i]);
        if (!isfinite(v1[i]) || !isfinite(x1[i])) return UFM_MODEL_ENONFINITE;
    }
    unpack(x1, v1, s);
    s->water_prev = tp.hydro;
    s->t += dt;
    return UFM_MODEL_OK;
}

ufm_model_status_t ufm_amm_energy(const ufm_amm_model_t *md, const ufm_amm_state_t *s,
                                  const ufm_carrier_t *c, double *T, double *U)
{
    if (!md || !s || !c || !T || !U) return UFM_MODEL_EINVAL;
    double x[UFM_NDOF], v[UFM_NDOF];
    pack(s, x, v);
    ufm_gen_energy(&md->k, x, v, c, T, U);
    return UFM_MODEL_OK;
}

ufm_model_status_t ufm_amm_tip(const ufm_amm_model_t *md, const ufm_amm_state_t *s,
                               const ufm_carrier_t *c, double task_y_joint1, ufm_tip_t *tip)
{
    if (!md || !s || !c || !tip) return UFM_MODEL_EINVAL;
    double x[UFM_NDOF], v[UFM_NDOF];
    pack(s, x, v);
    ufm_gen_tip(&md->k, x, v, c, task_y_joint1, tip->p, tip->v, tip->p_task, tip->v_task);
    tip->w_tip = 0.0;
    for (int i = 0; i < UFM_N_MODES; ++i) tip->w_tip += md->k.phiL[i] * s->q[i];
    return UFM_MODEL_OK;
}

ufm_model_status_t ufm_slow_terms_fill(const ufm_amm_model_t *md, const double theta[2],
                                       const double dtheta[2], const ufm_carrier_t *c,
                                       ufm_slow_terms_t *out)
{
    if (!md || !theta || !dtheta || !c || !out) return UFM_MODEL_EINVAL;
    /* the slow subsystem at eps = 0: q = 0, qd = 0 (eqs. 32-33) */
    const double x[UFM_NDOF] = {theta[0], theta[1], 0.0, 0.0};
    const double v[UFM_NDOF] = {dtheta[0], dtheta[1], 0.0, 0.0};
    ufm_amm_terms_t tm;
    ufm_model_status_t st = ufm_amm_eval(md, x, v, c, &tm);
    if (st != UFM_MODEL_OK) return st;
    /* N = M^-1 column by column (eq. 33) */
    double N[UFM_NDOF][UFM_NDOF];
    for (int j = 0; j < UFM_NDOF; ++j) {
        double e[UFM_NDOF] = {0}, col[UFM_NDOF];
        e[j] = 1.0;
        st = ufm_spd_solve(UFM_NDOF, (const double (*)[UFM_NDOF])tm.M_tot, e, col);
        if (st != UFM_MODEL_OK) return st;
        for (int i = 0; i < UFM_NDOF; ++i) N[i][j] = col[i];
    }
    for (int i = 0; i < 2; ++i) {
        for (int j = 0; j < 2; ++j) {
            out->M_thth[i][j] = tm.M_tot[i][j];
            out->M_thq[i][j] = tm.M_tot[i][2 + j];
            out->M_qq[i][j] = tm.M_tot[2 + i][2 + j];
            out->N_thth[i][j] = N[i][j];
            out->N_thq[i][j] = N[i][2 + j];
            out->N_qth[i][j] = N[2 + i][j];
            out->N_qq[i][j] = N[2 + i][2 + j];
        }
        out->C_r[i] = tm.h[i];
        out->C_f[i] = tm.h[2 + i];   /* K_q q = 0 at q = 0 */
        out->F_theta[i] = tm.hydro.Q[i];
        out->F_q[i] = tm.hydro.Q[2 + i];
        out->K_q[i] = md->k.K[i][i];
    }
    const double kmin = out->K_q[0] < out->K_q[1] ? out->K_q[0] : out->K_q[1];
    if (!(kmin > 0.0)) return UFM_MODEL_ESINGULAR;
    out->eps = 1.0 / sqrt(kmin);   /* eps^2 = 1 / min K_q (section 3.1) */
    return UFM_MODEL_OK;
}
