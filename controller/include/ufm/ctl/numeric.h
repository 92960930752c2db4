/* Numeric guards of the control laws (SPEC section 5, "Numeric guards").
 *
 * sig^p(x) = |x|^p sgn(x) with sgn(0) = 0. pow() of a negative base is never taken: the magnitude
 * goes through exp(p log|x|) with the logarithm's argument guarded at 0, and the result is chosen
 * afterwards. The guarded argument keeps the cost of a call independent of the value (the same
 * libm calls run for x = 0), which is what keeps the step's instruction count flat.
 * Everything here is static inline: these sit on the 1 kHz path and must not cost a call.
 */
#ifndef UFM_CTL_NUMERIC_H
#define UFM_CTL_NUMERIC_H

#include <math.h>

#ifdef __cplusplus
extern "C" {
#endif

/** sgn(x) in {-1, 0, 1}; sgn(0) = 0 (and sgn(NaN) = 0: non-finite values are caught elsewhere). */
static inline double ufm_sgn(double x)
{
    return (double)((x > 0.0) - (x < 0.0));
}

/** |x|^p for p > 0, with 0^p = 0; never pow() (exp/log of a guarded positive argument). */
static inline double ufm_abspow(double x, double p)
{
    const double ax = fabs(x);
    const double ag = ax > 0.0 ? ax : 1.0; /* log(0) = -inf is avoided, not relied upon */
    const double r = exp(p * log(ag));
    return ax > 0.0 ? r : 0.0;
}

/** sig^p(x) = |x|^p sgn(x), p > 0. */
static inline double ufm_sig(double x, double p)
{
    return copysign(ufm_abspow(x, p), x);
}

/** sig^(1/2)(x) = copysign(sqrt|x|, x); sig^(1/2)(0) = 0. */
static inline double ufm_sig_half(double x)
{
    return copysign(sqrt(fabs(x)), x);
}

/** sig^(1/3)(x) = cbrt(x) (odd, real for negative x). */
static inline double ufm_sig_third(double x)
{
    const double g = x != 0.0 ? x : 1.0; /* same libm path for 0 as for any other value */
    const double c = cbrt(g);
    return x != 0.0 ? c : 0.0;
}

/** sig^(2/3)(x) = c |c| with c = cbrt(x). */
static inline double ufm_sig_two_thirds(double x)
{
    const double c = ufm_sig_third(x);
    return c * fabs(c);
}

/** Clamp x to [lo, hi] (lo <= hi). A NaN x stays NaN so that the finite checks still see it. */
static inline double ufm_clamp(double x, double lo, double hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/** Clamp x to [-m, m], m >= 0. */
static inline double ufm_clamp_sym(double x, double m)
{
    return ufm_clamp(x, -m, m);
}

/**
 * Closed-form inverse of the 2x2 matrix a (row-major) into inv.
 * Returns 0 on success, -1 if |det| <= rel_tol * (max |a_ij|)^2 (singular to working accuracy)
 * or non-finite; inv is then left untouched.
 */
static inline int ufm_inv2(const double a[2][2], double inv[2][2], double rel_tol)
{
    const double det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    const double m = fmax(fmax(fabs(a[0][0]), fabs(a[0][1])), fmax(fabs(a[1][0]), fabs(a[1][1])));
    if (!(fabs(det) > rel_tol * m * m) || !isfinite(det))
        return -1;
    const double id = 1.0 / det;
    inv[0][0] = a[1][1] * id;
    inv[0][1] = -a[0][1] * id;
    inv[1][0] = -a[1][0] * id;
    inv[1][1] = a[0][0] * id;
    return 0;
}

/** y = a x for a 2x2 row-major matrix. */
static inline void ufm_mul2(const double a[2][2], const double x[2], double y[2])
{
    const double y0 = a[0][0] * x[0] + a[0][1] * x[1];
    const double y1 = a[1][0] * x[0] + a[1][1] * x[1];
    y[0] = y0;
    y[1] = y1;
}

/** c = a b for 2x2 row-major matrices (c may alias neither a nor b). */
static inline void ufm_matmul2(const double a[2][2], const double b[2][2], double c[2][2])
{
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j];
}

#ifdef __cplusplus
}
#endif
#endif
