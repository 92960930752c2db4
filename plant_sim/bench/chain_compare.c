#define _DEFAULT_SOURCE /* mkstemps */
#include "chain_compare.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define MJCF_BYTES 65536

double ufm_cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Elastic angles of a static tip load, curvature 3 delta (L - x) / L^3 at each spring for a tip
 * deflection delta of 1 mm: nearly all mode 1, the same start for both engines. */
static void tip_load_shape(int n, double dx, double L, double *angle)
{
    const double delta = 1e-3;
    for (int e = 0; e < n; ++e) angle[e] = 3.0 * delta * (L - (e + 0.5) * dx) * dx / (L * L * L);
}

/* Mean frequency of a signal's zero crossings (about its mean) [Hz]; 0 if fewer than three. */
static double crossing_freq(const double *w, long n, double dt)
{
    double mean = 0.0;
    for (long i = 0; i < n; ++i) mean += w[i] / (double)n;
    double t_first = -1.0, t_last = 0.0;
    long crossings = 0;
    for (long i = 1; i < n; ++i) {
        const double a = w[i - 1] - mean, b = w[i] - mean;
        if ((a < 0.0) == (b < 0.0)) continue;
        const double t = ((double)i - 1.0 + a / (a - b)) * dt;
        if (t_first < 0.0) t_first = t;
        t_last = t;
        ++crossings;
    }
    return crossings >= 3 ? (double)(crossings - 1) / (2.0 * (t_last - t_first)) : 0.0;
}

/* ---- ours ---- */

ufm_bullet_t *ufm_cmp_ours_create(const ufm_plant_config_t *c, const ufm_arm_params_t *p, double dt,
                                 const double theta0[2])
{
    ufm_bullet_options_t opt;
    ufm_bullet_default_options(&opt);
    opt.n_elements = c->plant.n_elements;
    opt.dt = dt;
    ufm_bullet_init_t init;
    memset(&init, 0, sizeof init);
    init.theta[0] = theta0[0];
    init.theta[1] = theta0[1];
    ufm_bullet_t *h = NULL;
    const int rc = ufm_bullet_create(p, &opt, &init, &h);
    if (rc != UFM_BULLET_OK) fprintf(stderr, "bench_plant_vs_mujoco: our plant: %s\n", ufm_bullet_strerror(rc));
    return h;
}

/* Real-time factor of the free swing (no torque) [-]; NAN on failure. */
double ufm_cmp_ours_rtf(const ufm_plant_config_t *c, const ufm_arm_params_t *p, double dt, double T,
                       const double theta0[2])
{
    ufm_bullet_t *h = ufm_cmp_ours_create(c, p, dt, theta0);
    if (!h) return NAN;
    ufm_bullet_input_t in;
    memset(&in, 0, sizeof in);
    const long n = lround(T / dt);
    const double t0 = ufm_cpu_s();
    long i = 0;
    while (i < n && ufm_bullet_step(h, &in) == UFM_BULLET_OK) ++i;
    const double cpu = ufm_cpu_s() - t0;
    ufm_bullet_destroy(h);
    return i == n ? T / cpu : NAN;
}

/* Power the dampers take out [W]: sum c_e rate_e^2. */
static double damper_power(const double *c, const double *rate, int n)
{
    double P = 0.0;
    for (int e = 0; e < n; ++e) P += c[e] * rate[e] * rate[e];
    return P;
}

/* Largest energy-balance error over the swing [J]: |E(t) + D(t) - E(0)|, D the work the dampers
 * took out (trapezoidal in the step's end rates). */
double ufm_cmp_ours_energy_drift(const ufm_plant_config_t *c, const ufm_arm_params_t *p, double dt,
                                double T, const double theta0[2])
{
    ufm_bullet_t *h = ufm_cmp_ours_create(c, p, dt, theta0);
    if (!h) return NAN;
    ufm_bullet_chain_t chain;
    ufm_bullet_get_chain(h, &chain);
    const int N = chain.n_bodies - 2;
    ufm_bullet_input_t in;
    memset(&in, 0, sizeof in);
    ufm_bullet_state_t st;
    ufm_bullet_get_state(h, &st);
    double rate[UFM_BULLET_MAX_ELEMENTS];
    ufm_bullet_get_elastic(h, NULL, rate, N);
    const double e0 = st.energy_total;
    double drift = 0.0, D = 0.0, P = damper_power(chain.damper, rate, N);
    for (long i = 0, n = lround(T / dt); i < n; ++i) {
        if (ufm_bullet_step(h, &in) != UFM_BULLET_OK) {
            drift = NAN;
            break;
        }
        ufm_bullet_get_state(h, &st);
        ufm_bullet_get_elastic(h, NULL, rate, N);
        const double P1 = damper_power(chain.damper, rate, N);
        D += 0.5 * dt * (P + P1);
        P = P1;
        drift = fmax(drift, fabs(st.energy_total + D - e0));
    }
    ufm_bullet_destroy(h);
    return drift;
}

/* First frequency of the clamped chain (joints 1, 2 braked, no gravity) [Hz]: the damped one,
 * which zeta1 = 0.01 lowers by 5e-5 of itself. */
double ufm_cmp_ours_f1(const ufm_plant_config_t *c, const ufm_arm_params_t *arm, double dt)
{
    ufm_arm_params_t p = *arm;
    p.g = 0.0;
    const double zero[2] = {0.0, 0.0};
    ufm_bullet_t *h = ufm_cmp_ours_create(c, &p, dt, zero);
    if (!h) return NAN;
    ufm_bullet_info_t info;
    ufm_bullet_get_info(h, &info);
    double angle[UFM_BULLET_MAX_ELEMENTS];
    tip_load_shape(info.n_elements, info.dx, p.l2, angle);
    ufm_bullet_set_elastic(h, angle, NULL, info.n_elements);
    ufm_bullet_input_t in;
    memset(&in, 0, sizeof in);
    in.prescribe[0] = in.prescribe[1] = 1;
    const long n = lround(1.0 / dt);
    double *w = malloc((size_t)n * sizeof *w), f1 = NAN;
    long i = 0;
    ufm_bullet_state_t st;
    for (; w && i < n && ufm_bullet_step(h, &in) == UFM_BULLET_OK; ++i) {
        ufm_bullet_get_state(h, &st);
        w[i] = st.tip_deflection;
    }
    if (w && i == n) f1 = crossing_freq(w, n, dt);
    free(w);
    ufm_bullet_destroy(h);
    return f1;
}

/* ---- MuJoCo ---- */

/* MuJoCo's warnings (an unstable run) to stderr: by default it appends them to MUJOCO_LOG.TXT in
 * whatever directory the program runs in. */
static void print_mj_warning(const char *msg)
{
    fprintf(stderr, "chain_compare: MuJoCo: %s\n", msg);
}

mjModel *ufm_cmp_mj_model(const ufm_bullet_chain_t *chain, const ufm_mjcf_options_t *o)
{
    mju_user_warning = print_mj_warning;
    char *xml = malloc(MJCF_BYTES), path[] = "/tmp/ufm_chain_XXXXXX.xml";
    const int fd = xml && ufm_mjcf_chain(chain, o, xml, MJCF_BYTES) >= 0 ? mkstemps(path, 4) : -1;
    FILE *fp = fd >= 0 ? fdopen(fd, "w") : NULL;
    const int written = fp && fputs(xml, fp) >= 0;
    if (fp) fclose(fp);
    free(xml);
    if (!written) {
        fprintf(stderr, "chain_compare: could not write the MJCF model\n");
        if (fd >= 0) unlink(path);
        return NULL;
    }
    char err[1000] = "";
    mjModel *m = mj_loadXML(path, NULL, err, sizeof err);
    unlink(path);
    if (!m) fprintf(stderr, "bench_plant_vs_mujoco: MuJoCo: %s\n", err);
    return m;
}

/* The swing's real-time factor, without MuJoCo's energy computation (ours has none per step). */
double ufm_cmp_mujoco_rtf(const ufm_bullet_chain_t *chain, const ufm_mjcf_options_t *o, double T,
                         const double theta0[2])
{
    mjModel *m = ufm_cmp_mj_model(chain, o);
    if (!m) return NAN;
    m->opt.enableflags &= ~mjENBL_ENERGY;
    mjData *d = mj_makeData(m);
    d->qpos[0] = theta0[0];
    d->qpos[1] = theta0[1];
    const long n = lround(T / o->dt);
    const double t0 = ufm_cpu_s();
    for (long i = 0; i < n; ++i) mj_step(m, d);
    const double cpu = ufm_cpu_s() - t0;
    mj_deleteData(d);
    mj_deleteModel(m);
    return T / cpu;
}

double ufm_cmp_mujoco_energy_drift(const ufm_bullet_chain_t *chain, const ufm_mjcf_options_t *o,
                                  double T, const double theta0[2])
{
    mjModel *m = ufm_cmp_mj_model(chain, o);
    if (!m) return NAN;
    mjData *d = mj_makeData(m);
    d->qpos[0] = theta0[0];
    d->qpos[1] = theta0[1];
    mj_forward(m, d);
    const int N = chain->n_bodies - 2;
    const double e0 = d->energy[0] + d->energy[1];
    double drift = 0.0, D = 0.0, P = damper_power(chain->damper, d->qvel + 2, N);
    for (long i = 0, n = lround(T / o->dt); i < n; ++i) {
        mj_step(m, d);
        mj_forward(m, d); /* the energy of the state the step ended in */
        const double P1 = damper_power(chain->damper, d->qvel + 2, N);
        D += 0.5 * o->dt * (P + P1);
        P = P1;
        drift = fmax(drift, fabs(d->energy[0] + d->energy[1] + D - e0));
    }
    mj_deleteData(d);
    mj_deleteModel(m);
    return drift;
}

double ufm_cmp_mujoco_f1(const ufm_bullet_chain_t *chain, const ufm_mjcf_options_t *opt)
{
    ufm_mjcf_options_t o = *opt;
    o.clamped = 1;
    o.g = 0.0;
    mjModel *m = ufm_cmp_mj_model(chain, &o);
    if (!m) return NAN;
    mjData *d = mj_makeData(m);
    const int N = chain->n_bodies - 2, tip = mj_name2id(m, mjOBJ_BODY, "tip");
    double L = 0.0;
    for (int b = 1; b < chain->n_bodies; ++b) L += chain->length[b];
    tip_load_shape(N, L / N, L, d->qpos);
    const double len = chain->length[chain->n_bodies - 1];
    const long n = lround(1.0 / o.dt);
    double *w = malloc((size_t)n * sizeof *w), f1 = NAN;
    for (long i = 0; w && i < n; ++i) {
        mj_step(m, d);
        mj_kinematics(m, d);
        /* The tip point (the tip body's far end) against the root tangent y = l0. */
        w[i] = d->xpos[3 * tip + 1] + d->xmat[9 * tip + 3] * len - chain->l0;
    }
    if (w) f1 = crossing_freq(w, n, o.dt);
    free(w);
    mj_deleteData(d);
    mj_deleteModel(m);
    return f1;
}

