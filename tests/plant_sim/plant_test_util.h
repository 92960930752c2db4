/* Helpers shared by the Bullet plant tests: a plant on the SPEC arm, stepping with a carrier at
 * rest or on a prescribed path, and the spectral peak of a sampled signal. */
#ifndef UFM_TEST_PLANT_TEST_UTIL_H
#define UFM_TEST_PLANT_TEST_UTIL_H

#include <check.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "spec_params.h"
#include "ufm/plant/bullet_plant.h"
#ifdef UFM_CONFIG_FILE
#include "ufm/plant/plant.h"
#endif

#define PT_PI 3.14159265358979323846

/** Carrier at rest at the origin. */
static inline ufm_carrier_t pt_carrier_rest(void)
{
    ufm_carrier_t c = {0};
    return c;
}

/** A plant with the default options (N = 10, dt = 1e-4, implicit springs) on params p. */
static inline ufm_bullet_t *pt_make(const ufm_arm_params_t *p, const ufm_bullet_options_t *opt,
                                    double th1, double th2, ufm_carrier_t c0)
{
    ufm_bullet_options_t o;
    if (opt) {
        o = *opt;
    } else {
        ufm_bullet_default_options(&o);
    }
    ufm_bullet_init_t init = {{th1, th2}, {0.0, 0.0}, c0};
    ufm_bullet_t *h = NULL;
    const int rc = ufm_bullet_create(p, &o, &init, &h);
    if (rc != UFM_BULLET_OK) fprintf(stderr, "create: %s\n", ufm_bullet_strerror(rc));
    return h;
}

#ifdef UFM_CONFIG_FILE
/** The truth plant's step as configured ([plant] dt_bullet of config/ufm.ini) [s]; 0 if the
    file does not load (the caller's assertion then says so). */
static inline double pt_configured_dt(void)
{
    static ufm_plant_config_t pc;
    char err[512];
    if (ufm_plant_config_load(UFM_CONFIG_FILE, &pc, err, sizeof err) != UFM_CFG_OK) {
        fprintf(stderr, "%s: %s\n", UFM_CONFIG_FILE, err);
        return 0.0;
    }
    return pc.plant.dt_bullet;
}

/** config/ufm.ini's plant as model @p model, in water or not (@p water), the carrier still (no
    motion, no disturbance): a test's setting for one effect alone. */
static inline void pt_config_still(ufm_plant_config_t *pc, int model, int water)
{
    char err[512];
    ck_assert_msg(ufm_plant_config_load(UFM_CONFIG_FILE, pc, err, sizeof err) == UFM_CFG_OK, "%s", err);
    pc->plant.model = model;
    pc->arm.water = water;
    memset(pc->scenario.carrier.rate, 0, sizeof pc->scenario.carrier.rate);
    memset(pc->scenario.carrier.dist_amp, 0, sizeof pc->scenario.carrier.dist_amp);
}
#endif

/** Magnitude of the Hann-windowed DFT of x[0..n) (sample step dt) at frequency f. */
static inline double pt_dft_mag(const double *x, int n, double dt, double f)
{
    double re = 0.0, im = 0.0;
    for (int i = 0; i < n; ++i) {
        const double w = 0.5 - 0.5 * cos(2.0 * PT_PI * i / (n - 1));
        const double ph = 2.0 * PT_PI * f * i * dt;
        re += w * x[i] * cos(ph);
        im -= w * x[i] * sin(ph);
    }
    return sqrt(re * re + im * im);
}

/** Frequency of the largest spectral peak in [f_lo, f_hi] of x (mean removed in place): a
    0.5 Hz grid, then golden-section refinement of the windowed DFT magnitude [Hz]. */
static inline double pt_peak_freq(double *x, int n, double dt, double f_lo, double f_hi)
{
    double mean = 0.0;
    for (int i = 0; i < n; ++i) mean += x[i];
    mean /= n;
    for (int i = 0; i < n; ++i) x[i] -= mean;
    double best_f = f_lo, best = -1.0;
    for (double f = f_lo; f <= f_hi; f += 0.5) {
        const double m = pt_dft_mag(x, n, dt, f);
        if (m > best) {
            best = m;
            best_f = f;
        }
    }
    double a = best_f - 0.5, b = best_f + 0.5;
    const double gr = 0.5 * (sqrt(5.0) - 1.0);
    double c = b - gr * (b - a), d = a + gr * (b - a);
    double fc = pt_dft_mag(x, n, dt, c), fd = pt_dft_mag(x, n, dt, d);
    for (int it = 0; it < 60; ++it) {
        if (fc > fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - gr * (b - a);
            fc = pt_dft_mag(x, n, dt, c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + gr * (b - a);
            fd = pt_dft_mag(x, n, dt, d);
        }
    }
    return 0.5 * (a + b);
}

/** Smooth step 0 -> 1 over [0, T] (half cosine), its first and second derivatives, so that
    prescribed motions start without exciting link 2's modes. */
static inline void pt_ramp(double t, double T, double *s, double *ds, double *dds)
{
    if (t >= T) {
        *s = 1.0;
        *ds = 0.0;
        *dds = 0.0;
        return;
    }
    *s = 0.5 - 0.5 * cos(PT_PI * t / T);
    *ds = 0.5 * PT_PI / T * sin(PT_PI * t / T);
    *dds = 0.5 * (PT_PI / T) * (PT_PI / T) * cos(PT_PI * t / T);
}

#endif
