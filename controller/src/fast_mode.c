/* The boundary layer's first mode for the damping form of the fast law (fast.c): in fast time
 * the flexible coordinates obey zeta'' = -N_qq K~ (zeta - xi_bar) + N_qth tau_f, and N_qq K~
 * couples them strongly (docs/fast-subsystem.md), so the law works in its eigenvector
 * coordinates. eta = l . zeta with l the left eigenvector of its smaller eigenvalue lambda obeys
 * eta'' = -lambda (eta - l . xi_bar) + (l N_qth) tau_f + d, d what the model lacks; the observer
 * of (eta, eta', d) is the exact discretisation of that oscillator over one period with a gain
 * placing its three poles at r, 0.97 r and 0.94 r. No allocation, no state: a function of the
 * step's model terms. */
#include <math.h>

#include "step.h"

/* 3x3 product c = a b. */
static void mul3(const double a[3][3], const double b[3][3], double c[3][3])
{
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
}

/* x = a^-1 y by Cramer's rule; -1 if a is singular. */
static int solve3(const double a[3][3], const double y[3], double x[3])
{
    const double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                       a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                       a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    if (!(fabs(det) > 1e-300))
        return -1;
    for (int k = 0; k < 3; ++k) {
        double m[3][3];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                m[i][j] = j == k ? y[i] : a[i][j];
        x[k] = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])) / det;
    }
    return 0;
}

/* The smaller eigenvalue of a = [[p, b], [c, s]] (real spectrum) and its left eigenvector
 * (c, lambda - p) or (lambda - s, b), the better conditioned one, scaled to unit length with
 * l[1] > 0 (l[0] > 0 if l[1] = 0): the same sign from step to step, for the observer's state is
 * in that coordinate. */
static int low_mode(const double a[2][2], double *lambda, double l[2])
{
    const double tr = a[0][0] + a[1][1], det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    const double disc = 0.25 * tr * tr - det;
    if (!(disc >= 0.0))
        return -1;
    *lambda = 0.5 * tr - sqrt(disc);
    double u[2] = {a[1][0], *lambda - a[0][0]}, v[2] = {*lambda - a[1][1], a[0][1]};
    const double nu = hypot(u[0], u[1]), nv = hypot(v[0], v[1]);
    const double *best = nu >= nv ? u : v;
    const double n = nu >= nv ? nu : nv;
    if (!(*lambda > 0.0) || !(n > 0.0))
        return -1;
    const double sign = (best[1] > 0.0 || (best[1] == 0.0 && best[0] > 0.0)) ? 1.0 : -1.0;
    l[0] = sign * best[0] / n;
    l[1] = sign * best[1] / n;
    return 0;
}

/* Ad and the forcing column of (eta, eta', d) over h: eta'' = -lambda eta + f, f = lambda
 * eta_bar + u + d held over the step. */
static void discretise(double lambda, double h, double Ad[3][3], double bf[3])
{
    const double om = sqrt(lambda), c = cos(om * h), s = sin(om * h);
    bf[0] = (1.0 - c) / lambda;
    bf[1] = s / om;
    bf[2] = 0.0;
    const double A[3][3] = {{c, s / om, bf[0]}, {-om * s, c, bf[1]}, {0.0, 0.0, 1.0}};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            Ad[i][j] = A[i][j];
}

/* The filter-form gain K (x += K (y - eta), then x = Ad x): Ackermann's formula on the dual,
 * L = phi(Ad) O^-1 e3 with O = [C; C Ad; C Ad^2], C = (1, 0, 0), and K = Ad^-1 L. */
static int gain(const double Ad[3][3], double pole, double K[3])
{
    const double p[3] = {pole, 0.97 * pole, 0.94 * pole};
    const double a2 = -(p[0] + p[1] + p[2]), a1 = p[0] * p[1] + p[1] * p[2] + p[0] * p[2], a0 = -p[0] * p[1] * p[2];
    double A2[3][3], A3[3][3], phi[3][3], O[3][3], e[3] = {0.0, 0.0, 1.0}, q[3], L[3];
    mul3(Ad, Ad, A2);
    mul3(A2, Ad, A3);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            phi[i][j] = A3[i][j] + a2 * A2[i][j] + a1 * Ad[i][j] + a0 * (i == j);
    for (int j = 0; j < 3; ++j) {
        O[0][j] = j == 0;
        O[1][j] = Ad[0][j];
        O[2][j] = A2[0][j];
    }
    /* L = phi O^-1 e3: q = O^-1 e3, L = phi q */
    if (solve3(O, e, q) != 0)
        return -1;
    for (int i = 0; i < 3; ++i)
        L[i] = phi[i][0] * q[0] + phi[i][1] * q[1] + phi[i][2] * q[2];
    return solve3(Ad, L, K);
}

int ufm_fast_mode(const double NK[2][2], const double Nqth[2][2], double h, double pole, ufm_fast_mode_t *m)
{
    if (low_mode(NK, &m->lambda, m->l) != 0)
        return -1;
    m->row[0] = m->l[0] * Nqth[0][0] + m->l[1] * Nqth[1][0];
    m->row[1] = m->l[0] * Nqth[0][1] + m->l[1] * Nqth[1][1];
    discretise(m->lambda, h, m->Ad, m->bf);
    return gain(m->Ad, pole, m->K);
}

void ufm_fast_mode_predict(const ufm_fast_mode_t *m, double x[3], double f)
{
    const double y[3] = {x[0], x[1], x[2]};
    for (int i = 0; i < 3; ++i)
        x[i] = m->Ad[i][0] * y[0] + m->Ad[i][1] * y[1] + m->Ad[i][2] * y[2] + m->bf[i] * f;
}
