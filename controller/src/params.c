#include "ufm/ctl/params.h"

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "step.h"
#include "ufm/ctl/surface.h"

typedef enum { K_D1, K_D2, K_INT } kind_t;

typedef struct {
    const char *name;
    size_t off;
    kind_t kind;
} key_t_;

#define P(f) offsetof(ufm_ctl_params_t, f)
/* Read-only: the names a loader maps its keys onto. */
static const key_t_ k_keys[] = {
    {"law", P(law), K_INT},
    {"dt", P(dt), K_D1},
    {"tau_max", P(tau_max), K_D2},
    {"det_tol", P(det_tol), K_D1},
    {"ref.y_joint1", P(ref.y_joint1), K_D1},
    {"ref.cx", P(ref.cx), K_D1},
    {"ref.cy", P(ref.cy), K_D1},
    {"ref.radius", P(ref.radius), K_D1},
    {"ref.rate", P(ref.rate), K_D1},
    {"ref.phase", P(ref.phase), K_D1},
    {"ref.l1", P(ref.l1), K_D1},
    {"ref.l2", P(ref.l2), K_D1},
    {"ref.elbow", P(ref.elbow), K_D1},
    {"anfsmc.sigma", P(anfsmc.sigma), K_D1},
    {"anfsmc.Gamma3", P(anfsmc.Gamma3), K_D1},
    {"anfsmc.C1", P(anfsmc.C1), K_D2},
    {"anfsmc.C2", P(anfsmc.C2), K_D2},
    {"nftsmc.C5", P(nftsmc.C5), K_D2},
    {"nftsmc.C6", P(nftsmc.C6), K_D2},
    {"nftsmc.Gamma4", P(nftsmc.Gamma4), K_D1},
    {"nftsmc.Gamma5", P(nftsmc.Gamma5), K_D1},
    {"iftsmc.C7", P(iftsmc.C7), K_D2},
    {"iftsmc.C8", P(iftsmc.C8), K_D2},
    {"iftsmc.C9", P(iftsmc.C9), K_D2},
    {"iftsmc.Gamma6", P(iftsmc.Gamma6), K_D1},
    {"iftsmc.Gamma7", P(iftsmc.Gamma7), K_D1},
    {"iftsmc.I_max", P(iftsmc.I_max), K_D1},
    {"nfsmc.C10", P(nfsmc.C10), K_D2},
    {"nfsmc.C11", P(nfsmc.C11), K_D2},
    {"nfsmc.Gamma8", P(nfsmc.Gamma8), K_D1},
    {"nfsmc.Gamma9", P(nfsmc.Gamma9), K_D1},
    {"nfsmc.M_scaled", P(nfsmc.M_scaled), K_INT},
    {"ctpd.Kp", P(ctpd.Kp), K_D2},
    {"ctpd.Kd", P(ctpd.Kd), K_D2},
    {"sta.k1", P(sta.k1), K_D1},
    {"sta.gamma1", P(sta.gamma1), K_D1},
    {"sta.alpha_a", P(sta.alpha_a), K_D1},
    {"sta.beta_a", P(sta.beta_a), K_D1},
    {"sta.K_m", P(sta.K_m), K_D1},
    {"sta.K_max", P(sta.K_max), K_D1},
    {"sta.K1_0", P(sta.K1_0), K_D1},
    {"sta.kappa", P(sta.kappa), K_D1},
    {"sta.mu", P(sta.mu), K_D1},
    {"sta.delta", P(sta.delta), K_D1},
    {"sta.w_max", P(sta.w_max), K_D1},
    {"sta.K2_form", P(sta.K2_form), K_INT},
    {"obs.L", P(obs.L), K_D1},
    {"obs.k_acq", P(obs.k_acq), K_D1},
    {"obs.t_acq", P(obs.t_acq), K_D1},
    {"obs.x2_max", P(obs.x2_max), K_D1},
    {"obs.x3_max", P(obs.x3_max), K_D1},
    {"obs.e_from_x1_hat", P(obs.e_from_x1_hat), K_INT},
    {"fast.enabled", P(fast.enabled), K_INT},
    {"fast.laws", P(fast.laws), K_INT},
    {"fast.form", P(fast.form), K_INT},
    {"fast.n_modes", P(fast.n_modes), K_INT},
    {"fast.Kd", P(fast.Kd), K_D2},
    {"fast.Kp", P(fast.Kp), K_D2},
    {"fast.obs_pole", P(fast.obs_pole), K_D1},
    {"fast.C3", P(fast.C3), K_D2},
    {"fast.C4", P(fast.C4), K_D2},
    {"fast.L", P(fast.L), K_D1},
    {"fast.zeta2_max", P(fast.zeta2_max), K_D1},
    {"fast.zeta3_max", P(fast.zeta3_max), K_D1},
    {"fast.tau_max", P(fast.tau_max), K_D1},
};
#undef P
#define N_KEYS (sizeof k_keys / sizeof k_keys[0])

const char *ufm_ctl_strerror(ufm_ctl_status_t st)
{
    switch (st) {
    case UFM_CTL_OK: return "ok";
    case UFM_CTL_E_NULL: return "NULL pointer argument";
    case UFM_CTL_E_PARAMS: return "invalid controller parameters";
    case UFM_CTL_E_UNKNOWN_KEY: return "unknown controller parameter";
    case UFM_CTL_E_ARITY: return "wrong number of values for a controller parameter";
    case UFM_CTL_E_INPUT: return "non-finite measurement or time, or a negative delay count";
    case UFM_CTL_E_SLOW_TERMS: return "non-finite or invalid model terms (slow_terms)";
    case UFM_CTL_E_SINGULAR: return "singular model matrix (M_thth, N_qq or N_qtheta)";
    case UFM_CTL_E_NONFINITE: return "non-finite torque or controller state";
    case UFM_CTL_E_NOT_INIT: return "controller state not initialised";
    case UFM_CTL_N_STATUS: break;
    }
    return "unknown status";
}

void ufm_ctl_params_clear(ufm_ctl_params_t *p)
{
    memset(p, 0, sizeof *p);
    for (size_t i = 0; i < N_KEYS; ++i) {
        char *base = (char *)p + k_keys[i].off;
        if (k_keys[i].kind == K_INT) {
            *(int *)(void *)base = -1;
        } else {
            double *d = (double *)(void *)base;
            d[0] = NAN;
            if (k_keys[i].kind == K_D2)
                d[1] = NAN;
        }
    }
}

ufm_ctl_status_t ufm_ctl_params_set(ufm_ctl_params_t *p, const char *key, const double *values,
                                    int n)
{
    if (!p || !key || !values)
        return UFM_CTL_E_NULL;
    for (size_t i = 0; i < N_KEYS; ++i) {
        if (strcmp(k_keys[i].name, key) != 0)
            continue;
        char *base = (char *)p + k_keys[i].off;
        switch (k_keys[i].kind) {
        case K_INT:
            if (n != 1)
                return UFM_CTL_E_ARITY;
            /* a non-integral value becomes an invalid flag, which validation names */
            *(int *)(void *)base = (values[0] == floor(values[0]) && fabs(values[0]) < 1e6)
                                       ? (int)values[0] : -1000000;
            return UFM_CTL_OK;
        case K_D1:
            if (n != 1)
                return UFM_CTL_E_ARITY;
            *(double *)(void *)base = values[0];
            return UFM_CTL_OK;
        case K_D2:
            if (n != 2)
                return UFM_CTL_E_ARITY;
            ((double *)(void *)base)[0] = values[0];
            ((double *)(void *)base)[1] = values[1];
            return UFM_CTL_OK;
        }
    }
    return UFM_CTL_E_UNKNOWN_KEY;
}

const char *ufm_ctl_params_key(size_t i, int *n_values)
{
    if (i >= N_KEYS)
        return NULL;
    if (n_values)
        *n_values = k_keys[i].kind == K_D2 ? 2 : 1;
    return k_keys[i].name;
}

size_t ufm_ctl_params_count(void)
{
    return N_KEYS;
}

double ufm_ctl_K1_bound67(const ufm_ctl_sta_params_t *s)
{
    const double a = s->mu + 4.0 * s->kappa * s->kappa + 2.0 * s->kappa * s->delta;
    return a * a / (8.0 * s->mu * s->kappa); /* eq. (67) */
}

/* Validation helpers: each returns nonzero (and writes the message) on failure. */
typedef struct {
    char *msg;
    size_t len;
} sink_t;

static int fail(sink_t *k, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int fail(sink_t *k, const char *fmt, ...)
{
    if (k->msg && k->len > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(k->msg, k->len, fmt, ap);
        va_end(ap);
    }
    return 1;
}

/* lo < v < hi (open bounds; use +-INFINITY for none) and finite */
static int chk_open(sink_t *k, const char *name, double v, double lo, double hi)
{
    if (isnan(v))
        return fail(k, "controller parameter %s is not set", name);
    if (!isfinite(v) || !(v > lo) || !(v < hi))
        return fail(k, "controller parameter %s = %g must lie in (%g, %g)", name, v, lo, hi);
    return 0;
}

static int chk_pos2(sink_t *k, const char *name, const double v[2])
{
    for (int i = 0; i < 2; ++i) {
        if (isnan(v[i]))
            return fail(k, "controller parameter %s[%d] is not set", name, i);
        if (!isfinite(v[i]) || !(v[i] > 0.0))
            return fail(k, "controller parameter %s[%d] = %g must be finite and > 0", name, i,
                        v[i]);
    }
    return 0;
}

static int chk_nonneg2(sink_t *k, const char *name, const double v[2])
{
    for (int i = 0; i < 2; ++i) {
        if (isnan(v[i]))
            return fail(k, "controller parameter %s[%d] is not set", name, i);
        if (!isfinite(v[i]) || !(v[i] >= 0.0))
            return fail(k, "controller parameter %s[%d] = %g must be finite and >= 0", name, i, v[i]);
    }
    return 0;
}

static int chk_nonneg(sink_t *k, const char *name, double v)
{
    if (isnan(v))
        return fail(k, "controller parameter %s is not set", name);
    if (!isfinite(v) || !(v >= 0.0))
        return fail(k, "controller parameter %s = %g must be finite and >= 0", name, v);
    return 0;
}

static int chk_int(sink_t *k, const char *name, int v, int lo, int hi)
{
    if (v == -1 && lo > -1)
        return fail(k, "controller parameter %s is not set", name);
    if (v < lo || v > hi)
        return fail(k, "controller parameter %s = %d must be an integer in [%d, %d]", name, v, lo,
                    hi);
    return 0;
}

static const char *ref_reason(ufm_ref_status_t r)
{
    switch (r) {
    case UFM_REF_OK: return "ok";
    case UFM_REF_BAD_VALUE: return "a value is non-finite, non-positive, or elbow is not +-1";
    case UFM_REF_UNREACHABLE: return "part of the circle lies beyond l1 + l2 from joint 1";
    case UFM_REF_INNER: return "the circle enters the inner dead zone |l1 - l2|";
    case UFM_REF_ENCLOSES: return "the circle encloses joint 1";
    case UFM_REF_NEAR_TOUCH: return "the circle nearly touches the workspace boundary";
    }
    return "?";
}

/* Each section's checks in order; 1 after the first failure (said into k), else 0. */
#define CHK(x) do { if (x) return 1; } while (0)

static int check_top(sink_t *k, const ufm_ctl_params_t *p)
{
    CHK(chk_int(k, "law", p->law, 0, UFM_CTL_N_LAWS - 1));
    CHK(chk_open(k, "dt", p->dt, 0.0, 1.0));
    CHK(chk_pos2(k, "tau_max", p->tau_max));
    CHK(chk_open(k, "det_tol", p->det_tol, 0.0, 1e-3));
    return 0;
}

static int check_ref(sink_t *k, const ufm_ref_params_t *r)
{
    const double inf = INFINITY;
    CHK(chk_open(k, "ref.y_joint1", r->y_joint1, -inf, inf));
    CHK(chk_open(k, "ref.cx", r->cx, -inf, inf));
    CHK(chk_open(k, "ref.cy", r->cy, -inf, inf));
    CHK(chk_open(k, "ref.radius", r->radius, 0.0, inf));
    CHK(chk_open(k, "ref.rate", r->rate, -inf, inf));
    CHK(chk_open(k, "ref.phase", r->phase, -inf, inf));
    CHK(chk_open(k, "ref.l1", r->l1, 0.0, inf));
    CHK(chk_open(k, "ref.l2", r->l2, 0.0, inf));
    if (isnan(r->elbow))
        return fail(k, "controller parameter ref.elbow is not set"), 1;
    if (!(r->elbow == 1.0 || r->elbow == -1.0))
        return fail(k, "controller parameter ref.elbow = %g must be +1 or -1", r->elbow), 1;
    const ufm_ref_status_t rs = ufm_ref_check(r);
    if (rs != UFM_REF_OK)
        return fail(k, "controller parameters ref.*: %s", ref_reason(rs)), 1;
    return 0;
}

/* The law's own gains; the surface of ANFSMC also serves NFSMC. */
static int check_law(sink_t *k, const ufm_ctl_params_t *p)
{
    const double inf = INFINITY;
    if (p->law == UFM_CTL_ANFSMC || p->law == UFM_CTL_NFSMC) {
        CHK(chk_open(k, "anfsmc.sigma", p->anfsmc.sigma, 0.0, exp(-1.0)));
        if (isnan(p->anfsmc.Gamma3))
            return fail(k, "controller parameter anfsmc.Gamma3 is not set"), 1;
        if (!(p->anfsmc.Gamma3 > 1.0) || !isfinite(p->anfsmc.Gamma3))
            return fail(k, "controller parameter anfsmc.Gamma3 = %g must be > 1", p->anfsmc.Gamma3), 1;
        CHK(chk_pos2(k, "anfsmc.C1", p->anfsmc.C1));
        CHK(chk_pos2(k, "anfsmc.C2", p->anfsmc.C2));
    }
    if (p->law == UFM_CTL_NFTSMC) {
        CHK(chk_pos2(k, "nftsmc.C5", p->nftsmc.C5));
        CHK(chk_pos2(k, "nftsmc.C6", p->nftsmc.C6));
        CHK(chk_open(k, "nftsmc.Gamma5", p->nftsmc.Gamma5, 1.0, 2.0));
        CHK(chk_open(k, "nftsmc.Gamma4", p->nftsmc.Gamma4, p->nftsmc.Gamma5, inf));
    }
    if (p->law == UFM_CTL_IFTSMC) {
        CHK(chk_pos2(k, "iftsmc.C7", p->iftsmc.C7));
        CHK(chk_pos2(k, "iftsmc.C8", p->iftsmc.C8));
        CHK(chk_pos2(k, "iftsmc.C9", p->iftsmc.C9));
        CHK(chk_open(k, "iftsmc.Gamma6", p->iftsmc.Gamma6, 1.0, inf));
        CHK(chk_open(k, "iftsmc.Gamma7", p->iftsmc.Gamma7, 0.0, 1.0));
        CHK(chk_open(k, "iftsmc.I_max", p->iftsmc.I_max, 0.0, inf));
    }
    if (p->law == UFM_CTL_NFSMC) {
        CHK(chk_pos2(k, "nfsmc.C10", p->nfsmc.C10));
        CHK(chk_pos2(k, "nfsmc.C11", p->nfsmc.C11));
        CHK(chk_open(k, "nfsmc.Gamma8", p->nfsmc.Gamma8, 1.0, inf));
        CHK(chk_open(k, "nfsmc.Gamma9", p->nfsmc.Gamma9, 0.0, 1.0));
        CHK(chk_int(k, "nfsmc.M_scaled", p->nfsmc.M_scaled, 0, 1));
    }
    if (p->law == UFM_CTL_CTPD) {
        CHK(chk_pos2(k, "ctpd.Kp", p->ctpd.Kp));
        CHK(chk_pos2(k, "ctpd.Kd", p->ctpd.Kd));
    }
    return 0;
}

/* The adaptive super-twisting gains, with condition (67) on K1_0 and K_m. */
static int check_sta(sink_t *k, const ufm_ctl_sta_params_t *s)
{
    const double inf = INFINITY;
    CHK(chk_open(k, "sta.k1", s->k1, 0.0, inf));
    CHK(chk_open(k, "sta.gamma1", s->gamma1, 0.0, inf));
    CHK(chk_open(k, "sta.alpha_a", s->alpha_a, 0.0, inf));
    CHK(chk_open(k, "sta.beta_a", s->beta_a, 0.0, inf));
    CHK(chk_open(k, "sta.kappa", s->kappa, 0.0, inf));
    CHK(chk_open(k, "sta.mu", s->mu, 0.0, inf));
    CHK(chk_nonneg(k, "sta.delta", s->delta));
    CHK(chk_int(k, "sta.K2_form", s->K2_form, 0, 1));
    CHK(chk_open(k, "sta.w_max", s->w_max, 0.0, inf));
    CHK(chk_open(k, "sta.K_m", s->K_m, 0.0, inf));
    CHK(chk_open(k, "sta.K_max", s->K_max, s->K_m, inf));
    CHK(chk_open(k, "sta.K1_0", s->K1_0, 0.0, inf));
    if (s->K1_0 > s->K_max)
        return fail(k, "controller parameter sta.K1_0 = %g exceeds sta.K_max = %g", s->K1_0, s->K_max), 1;
    const double b67 = ufm_ctl_K1_bound67(s);
    if (!(s->K1_0 > b67))
        return fail(k, "controller parameter sta.K1_0 = %g violates condition (67): must "
                    "exceed (mu + 4 kappa^2 + 2 kappa delta)^2 / (8 mu kappa) = %g", s->K1_0, b67), 1;
    if (!(s->K_m > b67))
        return fail(k, "controller parameter sta.K_m = %g violates condition (67): must "
                    "exceed (mu + 4 kappa^2 + 2 kappa delta)^2 / (8 mu kappa) = %g", s->K_m, b67), 1;
    return 0;
}

static int check_observers(sink_t *k, const ufm_ctl_params_t *p)
{
    const double inf = INFINITY;
    CHK(chk_open(k, "obs.L", p->obs.L, 0.0, inf));
    if (isnan(p->obs.k_acq))
        return fail(k, "controller parameter obs.k_acq is not set"), 1;
    if (!(p->obs.k_acq >= 1.0) || !isfinite(p->obs.k_acq))
        return fail(k, "controller parameter obs.k_acq = %g must be finite and >= 1", p->obs.k_acq), 1;
    CHK(chk_nonneg(k, "obs.t_acq", p->obs.t_acq));
    CHK(chk_open(k, "obs.x2_max", p->obs.x2_max, 0.0, inf));
    CHK(chk_open(k, "obs.x3_max", p->obs.x3_max, 0.0, inf));
    CHK(chk_int(k, "obs.e_from_x1_hat", p->obs.e_from_x1_hat, 0, 1));
    return 0;
}

/* The fast law's keys, those of its form only (the other form's may be absent). */
static int check_fast(sink_t *k, const ufm_ctl_fast_params_t *f)
{
    const double inf = INFINITY;
    CHK(chk_int(k, "fast.enabled", f->enabled, 0, 1));
    CHK(chk_int(k, "fast.laws", f->laws, 0, (1 << UFM_CTL_N_LAWS) - 1));
    if (!f->enabled || f->laws == 0)
        return 0;
    CHK(chk_int(k, "fast.form", f->form, UFM_FAST_DAMPING, UFM_FAST_PAPER));
    CHK(chk_int(k, "fast.n_modes", f->n_modes, 1, 2));
    if (f->form == UFM_FAST_DAMPING) {
        CHK(chk_pos2(k, "fast.Kd", f->Kd));
        CHK(chk_nonneg2(k, "fast.Kp", f->Kp));
        CHK(chk_open(k, "fast.obs_pole", f->obs_pole, 0.0, 1.0));
    } else {
        CHK(chk_pos2(k, "fast.C3", f->C3));
        CHK(chk_pos2(k, "fast.C4", f->C4));
    }
    CHK(chk_open(k, "fast.L", f->L, 0.0, inf));
    CHK(chk_open(k, "fast.zeta2_max", f->zeta2_max, 0.0, inf));
    CHK(chk_open(k, "fast.zeta3_max", f->zeta3_max, 0.0, inf));
    CHK(chk_open(k, "fast.tau_max", f->tau_max, 0.0, inf));
    return 0;
}
#undef CHK

ufm_ctl_status_t ufm_ctl_params_validate(const ufm_ctl_params_t *p, char *msg, size_t msg_len)
{
    sink_t k = {msg, msg_len};
    if (msg && msg_len)
        msg[0] = '\0';
    if (!p)
        return fail(&k, "controller parameters: NULL"), UFM_CTL_E_NULL;
    if (check_top(&k, p) || check_ref(&k, &p->ref) || check_law(&k, p) ||
        (ufm_law_uses_sta(p->law) && check_sta(&k, &p->sta)) || check_observers(&k, p) ||
        check_fast(&k, &p->fast))
        return UFM_CTL_E_PARAMS;
    return UFM_CTL_OK;
}
