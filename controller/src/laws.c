/* The slow laws, one pure function each behind a table: the tracking error in, the sliding
 * variable and the commanded joint acceleration out (a = a_eq + a_re); the torque follows from
 * the model, eq. (48). ANFSMC, NFTSMC and IFTSMC reach with the adaptive super-twisting term
 * (eqs. 43-45); NFSMC with its own power-rate term (eq. 89); CTPD, the baseline, with none. */
#include "step.h"
#include "ufm/ctl/numeric.h"
#include "ufm/ctl/surface.h"

/* eq. (41) and eq. (48) with the corrected sdot of eq. (42): Gamma3 C2 |e|^(Gamma3-1) edot */
static void fts_surface(const ufm_ctl_params_t *p, ufm_step_t *w)
{
    ufm_fts_consts_t c;
    ufm_fts_consts(p->anfsmc.sigma, &c);
    const double G3 = p->anfsmc.Gamma3;
    for (int i = 0; i < 2; ++i) {
        double f, h, sg3, pg3;
        ufm_fts_terms(&c, G3, w->e[i], &f, &h, &sg3, &pg3);
        const double C1 = p->anfsmc.C1[i], C2 = p->anfsmc.C2[i];
        w->s[i] = w->ed[i] + C1 * f + C2 * sg3;
        w->a[i] = w->ref.ddtheta[i] - C1 * h * w->ed[i] - G3 * C2 * pg3 * w->ed[i] - w->x3h[i];
    }
}

static void anfsmc(const ufm_ctl_params_t *p, const ufm_ctl_state_t *n, ufm_step_t *w)
{
    (void)n;
    fts_surface(p, w);
}

/* eq. (89): the power-rate reaching term on the same surface, scaled by M or added as torque */
static void nfsmc(const ufm_ctl_params_t *p, const ufm_ctl_state_t *n, ufm_step_t *w)
{
    (void)n;
    fts_surface(p, w);
    for (int i = 0; i < 2; ++i) {
        const double r = -p->nfsmc.C10[i] * ufm_sig(w->s[i], p->nfsmc.Gamma8) -
                         p->nfsmc.C11[i] * ufm_sig(w->s[i], p->nfsmc.Gamma9);
        if (p->nfsmc.M_scaled)
            w->a[i] += r;
        else
            w->tau0[i] = r;
    }
}

/* eq. (81), read with sig^Gamma5(edot); eq. (83): the edd that makes sdot of eq. (82) zero,
 * edd = -(Gamma5 C6)^-1 (1 + Gamma4 C5 |e|^(Gamma4-1)) sig^(2-Gamma5)(edot) */
static void nftsmc(const ufm_ctl_params_t *p, const ufm_ctl_state_t *n, ufm_step_t *w)
{
    (void)n;
    const double G4 = p->nftsmc.Gamma4, G5 = p->nftsmc.Gamma5;
    for (int i = 0; i < 2; ++i) {
        const double C5 = p->nftsmc.C5[i], C6 = p->nftsmc.C6[i], e = w->e[i], ed = w->ed[i];
        w->s[i] = e + C5 * ufm_sig(e, G4) + C6 * ufm_sig(ed, G5);
        w->a[i] = w->ref.ddtheta[i] + (-1.0 - G4 * C5 * ufm_abspow(e, G4 - 1.0)) / (G5 * C6) * ufm_sig(ed, 2.0 - G5) -
                  w->x3h[i];
    }
}

/* eq. (84); eq. (86) as derived from eq. (85): sdot = edd + C9 edot + C7 sig^G6(z) + C8 sig^G7(z) */
static void iftsmc(const ufm_ctl_params_t *p, const ufm_ctl_state_t *n, ufm_step_t *w)
{
    const double G6 = p->iftsmc.Gamma6, G7 = p->iftsmc.Gamma7;
    for (int i = 0; i < 2; ++i) {
        const double C7 = p->iftsmc.C7[i], C8 = p->iftsmc.C8[i], C9 = p->iftsmc.C9[i];
        w->zi[i] = w->ed[i] + C9 * w->e[i];
        w->s[i] = w->zi[i] + C7 * n->I6[i] + C8 * n->I7[i];
        w->a[i] = w->ref.ddtheta[i] - C9 * w->ed[i] - C7 * ufm_sig(w->zi[i], G6) - C8 * ufm_sig(w->zi[i], G7) -
                  w->x3h[i];
    }
}

/* The baseline, not the paper's: computed torque with PD on the same observer's estimate. */
static void ctpd(const ufm_ctl_params_t *p, const ufm_ctl_state_t *n, ufm_step_t *w)
{
    (void)n;
    for (int i = 0; i < 2; ++i) {
        const double Kp = p->ctpd.Kp[i], Kd = p->ctpd.Kd[i];
        w->s[i] = w->ed[i] + Kp / Kd * w->e[i];
        w->a[i] = w->ref.ddtheta[i] - Kd * w->ed[i] - Kp * w->e[i] - w->x3h[i];
    }
}

typedef void (*slow_law_fn)(const ufm_ctl_params_t *p, const ufm_ctl_state_t *n, ufm_step_t *w);

static const struct {
    slow_law_fn surface;
    int uses_sta; /* reaches with the adaptive super-twisting term */
} laws[] = {
    [UFM_CTL_ANFSMC] = {anfsmc, 1},
    [UFM_CTL_NFTSMC] = {nftsmc, 1},
    [UFM_CTL_IFTSMC] = {iftsmc, 1},
    [UFM_CTL_NFSMC] = {nfsmc, 0},
    [UFM_CTL_CTPD] = {ctpd, 0},
};

/* A law out of range runs as IFTSMC (validation refuses it first). */
static int law_index(int law) { return law >= 0 && law < UFM_CTL_N_LAWS ? law : UFM_CTL_IFTSMC; }

int ufm_law_uses_sta(int law) { return laws[law_index(law)].uses_sta; }

void ufm_step_slow(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, ufm_step_t *w)
{
    const int k = law_index(p->law);
    for (int i = 0; i < 2; ++i)
        w->tau0[i] = w->zi[i] = 0.0;
    laws[k].surface(p, n, w);
    if (laws[k].uses_sta)
        for (int i = 0; i < 2; ++i)
            w->a[i] += ufm_sta_u(&n->sta[i], w->s[i]); /* tau_re of eq. (48) */
    ufm_mul2(w->st->M_thth, w->a, w->tau_slow);
    for (int i = 0; i < 2; ++i)
        w->tau_slow[i] += w->st->C_r[i] - w->st->F_theta[i] + w->tau0[i]; /* eq. (48) */
}

/* The laws' state after the guard. Conditional integration (the windup at the torque limit): w_i
 * moves tau_j by M_ji dw_i, so an increment that pushes a saturated joint further out is blocked;
 * while any joint saturates the commanded accelerations are not realised, so |w| may only
 * shrink. Nothing integrates while the brakes hold the arm. */
void ufm_step_adapt(const ufm_ctl_params_t *p, ufm_ctl_state_t *n, const ufm_ctl_input_t *in, ufm_step_t *w,
                    ufm_ctl_output_t *out)
{
    if (ufm_law_uses_sta(p->law) && !in->held)
        for (int i = 0; i < 2; ++i) {
            const double dir = -ufm_sgn(w->s[i]);
            int block = w->any_sat && dir * n->sta[i].w >= 0.0;
            for (int j = 0; j < 2; ++j)
                block |= w->dsat[j] * w->st->M_thth[j][i] * dir > 0.0;
            out->aw_w[i] = block;
            out->aw_K1[i] = w->any_sat;
            ufm_sta_update(&p->sta, &n->sta[i], w->s[i], p->dt, block ? (int)dir : 0, w->any_sat);
        }
    if (p->law == UFM_CTL_IFTSMC)
        for (int i = 0; i < 2; ++i)
            if (!w->any_sat && !in->held) {
                n->I6[i] = ufm_clamp_sym(n->I6[i] + p->dt * ufm_sig(w->zi[i], p->iftsmc.Gamma6), p->iftsmc.I_max);
                n->I7[i] = ufm_clamp_sym(n->I7[i] + p->dt * ufm_sig(w->zi[i], p->iftsmc.Gamma7), p->iftsmc.I_max);
            }
}
