/* Clamped-free beam modes with a tip point mass (SPEC section 3). */
#include "ufm/modes.h"

#include <math.h>
#include <stddef.h>

#define SCAN_PER_PI 64      /* bracketing grid: 64 points per pi (roots are about pi apart) */
#define NEWTON_MAX 100
#define GL_ORDER 16         /* Gauss-Legendre points per panel */
#define GL_PANELS 4         /* exact to rounding for these entire functions (checked in tests) */

double ufm_modes_freq_eq(double z, double mu, double *dG)
{
    const double c = cos(z), s = sin(z), th = tanh(z), sech = 1.0 / cosh(z);
    const double G = sech + c + mu * z * (c * th - s);
    if (dG) {
        *dG = -sech * th - s + mu * (c * th - s)
              + mu * z * (-s * th + c * sech * sech - c);
    }
    return G;
}

/* Root of G in [a, b] with G(a) G(b) < 0: Newton, falling back to bisection when a step leaves
 * the bracket, so that convergence is guaranteed and the loop is bounded. */
static double refine_root(double a, double b, double mu)
{
    double ga = ufm_modes_freq_eq(a, mu, NULL);
    double z = 0.5 * (a + b);
    for (int it = 0; it < NEWTON_MAX; ++it) {
        double dg;
        const double gz = ufm_modes_freq_eq(z, mu, &dg);
        if (gz == 0.0) return z;
        if ((gz < 0.0) == (ga < 0.0)) { a = z; ga = gz; } else { b = z; }
        double zn = (dg != 0.0) ? z - gz / dg : 0.5 * (a + b);
        if (!(zn > a && zn < b)) zn = 0.5 * (a + b);
        if (fabs(zn - z) <= 1e-15 * fabs(z)) return zn;
        z = zn;
    }
    return z;
}

/* Gauss-Legendre nodes and weights on [-1, 1] by Newton on P_n (bounded iterations). */
static void gauss_legendre(double x[GL_ORDER], double w[GL_ORDER])
{
    const double pi = 3.14159265358979323846;
    const int n = GL_ORDER;
    for (int i = 0; i < n; ++i) {
        double z = cos(pi * (i + 0.75) / (n + 0.5));
        double dp = 1.0;
        for (int it = 0; it < NEWTON_MAX; ++it) {
            double p0 = 1.0, p1 = z;
            for (int k = 2; k <= n; ++k) {
                const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (z * p1 - p0) / (z * z - 1.0);
            const double dz = p1 / dp;
            z -= dz;
            if (fabs(dz) < 1e-16) break;
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
}

static void raw_shape(const ufm_modes_t *md, int i, double x, double out[3])
{
    const double b = md->beta[i], bx = b * x, s = md->sigma[i];
    const double ch = cosh(bx), sh = sinh(bx), c = cos(bx), sn = sin(bx);
    out[0] = ch - c - s * (sh - sn);
    out[1] = b * (sh + sn - s * (ch - c));
    out[2] = b * b * (ch + c - s * (sh + sn));
}

void ufm_mode_shape(const ufm_modes_t *md, int i, double x, double out[3])
{
    raw_shape(md, i, x, out);
    out[0] *= md->scale[i];
    out[1] *= md->scale[i];
    out[2] *= md->scale[i];
}

ufm_model_status_t ufm_modes_init(const ufm_arm_params_t *p, ufm_modes_t *md)
{
    const double pi = 3.14159265358979323846;
    if (!p || !md) return UFM_MODEL_EINVAL;
    if (!(p->l2 > 0.0) || !(p->rho2 > 0.0) || !(p->EI > 0.0) || !(p->m_tip >= 0.0)
        || !isfinite(p->l2) || !isfinite(p->rho2) || !isfinite(p->EI) || !isfinite(p->m_tip))
        return UFM_MODEL_EINVAL;
    const double L = p->l2;
    md->L = L;
    md->mu = p->m_tip / (p->rho2 * L);

    /* Bracket the first UFM_N_MODES sign changes of G on a fixed grid (G(0) = 2 > 0). */
    const double h = pi / SCAN_PER_PI;
    int found = 0;
    double za = 1e-9, ga = ufm_modes_freq_eq(za, md->mu, NULL);
    for (int k = 1; k <= SCAN_PER_PI * (UFM_N_MODES + 2) && found < UFM_N_MODES; ++k) {
        const double zb = k * h;
        const double gb = ufm_modes_freq_eq(zb, md->mu, NULL);
        if ((ga < 0.0) != (gb < 0.0)) {
            md->betaL[found++] = refine_root(za, zb, md->mu);
        }
        za = zb;
        ga = gb;
    }
    if (found < UFM_N_MODES) return UFM_MODEL_ENOROOT;

    for (int i = 0; i < UFM_N_MODES; ++i) {
        const double z = md->betaL[i];
        md->beta[i] = z / L;
        md->sigma[i] = (cosh(z) + cos(z)) / (sinh(z) + sin(z));
        md->scale[i] = 1.0;
        double r[3];
        raw_shape(md, i, L, r);
        if (!(fabs(r[0]) > 0.0)) return UFM_MODEL_ENOROOT;
        md->scale[i] = 1.0 / r[0];
        md->omega_air[i] = z * z / (L * L) * sqrt(p->EI / p->rho2);
    }

    /* Modal integrals by composite Gauss-Legendre. */
    double gx[GL_ORDER], gw[GL_ORDER];
    gauss_legendre(gx, gw);
    for (int i = 0; i < UFM_N_MODES; ++i) {
        md->Iphi[i] = 0.0;
        md->Ixphi[i] = 0.0;
        for (int j = 0; j < UFM_N_MODES; ++j) { md->Ipp[i][j] = 0.0; md->Idd[i][j] = 0.0; }
    }
    const double hp = L / GL_PANELS;
    for (int pnl = 0; pnl < GL_PANELS; ++pnl) {
        for (int k = 0; k < GL_ORDER; ++k) {
            const double x = hp * (pnl + 0.5 * (gx[k] + 1.0));
            const double wk = 0.5 * hp * gw[k];
            double f[UFM_N_MODES][3];
            for (int i = 0; i < UFM_N_MODES; ++i) ufm_mode_shape(md, i, x, f[i]);
            for (int i = 0; i < UFM_N_MODES; ++i) {
                md->Iphi[i] += wk * f[i][0];
                md->Ixphi[i] += wk * x * f[i][0];
                for (int j = 0; j < UFM_N_MODES; ++j) {
                    md->Ipp[i][j] += wk * f[i][0] * f[j][0];
                    md->Idd[i][j] += wk * f[i][2] * f[j][2];
                }
            }
        }
    }
    for (int i = 0; i < UFM_N_MODES; ++i) {
        double f[3];
        ufm_mode_shape(md, i, L, f);
        md->phiL[i] = f[0];
    }
    for (int i = 0; i < UFM_N_MODES; ++i)
        for (int j = 0; j < UFM_N_MODES; ++j) {
            md->Mq[i][j] = p->rho2 * md->Ipp[i][j] + p->m_tip * md->phiL[i] * md->phiL[j];
            md->K[i][j] = p->EI * md->Idd[i][j];
        }
    return UFM_MODEL_OK;
}
