/* Helpers shared by the model tests. */
#ifndef UFM_MODEL_TEST_UTIL_H
#define UFM_MODEL_TEST_UTIL_H
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../fixtures/spec_params.h"
#include "ufm/amm.h"

static const double UT_PI = 3.14159265358979323846;

static inline void ut_init(const ufm_arm_params_t *p, ufm_amm_model_t *md)
{
    ufm_model_status_t st = ufm_amm_init(p, md);
    ck_assert_msg(st == UFM_MODEL_OK, "ufm_amm_init: %s", ufm_model_strerror(st));
}

static inline ufm_carrier_t ut_carrier_still(double x0, double y0, double alpha)
{
    ufm_carrier_t c;
    memset(&c, 0, sizeof c);
    c.x0 = x0;
    c.y0 = y0;
    c.alpha = alpha;
    return c;
}

/* Generalized eigenvalues of the 2x2 pencil (K, M), ascending: det(K - lambda M) = 0. */
static inline void ut_eig2(const double K[2][2], const double M[2][2], double lam[2])
{
    const double a = M[0][0] * M[1][1] - M[0][1] * M[1][0];
    const double b = -(K[0][0] * M[1][1] + K[1][1] * M[0][0] - K[0][1] * M[1][0] - K[1][0] * M[0][1]);
    const double c = K[0][0] * K[1][1] - K[0][1] * K[1][0];
    const double disc = sqrt(b * b - 4.0 * a * c);
    const double r1 = (-b - copysign(disc, b)) / (2.0 * a);
    const double r2 = c / (a * r1);
    lam[0] = r1 < r2 ? r1 : r2;
    lam[1] = r1 < r2 ? r2 : r1;
}

static inline double ut_rel(double a, double b) { return fabs(a - b) / fmax(fabs(b), 1e-300); }

/* A deterministic pseudo-random number in [lo, hi) (xorshift64). */
static inline double ut_rand(unsigned long long *s, double lo, double hi)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return lo + (hi - lo) * (double)(*s >> 11) / 9007199254740992.0;
}
#endif
