/* Cost of one ufm_ctl_step per law, with the fast part on (both modes: the longest path).
 * Prints one JSON line per law:
 *   {"bench": "controller_step", "law": "ANFSMC", "ns_median": .., "ns_p99": .., "ns_max": ..,
 *    "instr_min": .., "instr_max": .., ...}
 * Timing: 1e6 steps, each timed with CLOCK_MONOTONIC, inputs cycling through scenario-like
 * classes (e = 0 exactly, |e| < sigma and |e| > sigma of both signs, sign flips every step,
 * encoder-noise-sized jitter) over 64 precomputed model-term sets of the rigid arm, with the
 * plant's echo of real time (every command acting one period after its step).
 * Instructions: the program re-runs itself under valgrind --tool=callgrind with collection
 * limited to ufm_ctl_step (--toggle-collect) and a stats dump after every step, so each of the
 * 120 counted steps (all classes, after 500 warm-up steps) gives its own exact count; min/max
 * over them. Without valgrind the instr fields are null. Targets: median <= 3 us,
 * <= 10,000 instructions, instr_max/instr_min <= 1.1. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#if defined(__has_include)
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define HAVE_CALLGRIND 1
#endif
#endif
#ifndef HAVE_CALLGRIND /* no headers: no client requests, the instr fields come out null */
#define CALLGRIND_ZERO_STATS
#define CALLGRIND_DUMP_STATS
#endif

#include "ufm/ctl/ctl.h"

static const double PI = 3.14159265358979323846;

/* SPEC section 5 starting gains (K_m, delta raised for condition (67)), fast part on. */
static void bench_params(ufm_ctl_params_t *p, int law)
{
    ufm_ctl_params_clear(p);
    p->law = law;
    p->dt = 1e-3;
    p->tau_max[0] = p->tau_max[1] = 1500.0;
    p->det_tol = 1e-12;
    p->ref = (ufm_ref_params_t){0.6, -1.775, 0.6, 0.2, 2.0, PI, 0.975, 1.0, 1.0};
    p->anfsmc = (ufm_ctl_anfsmc_params_t){0.1, 1.5, {20, 20}, {10, 10}};
    p->nftsmc = (ufm_ctl_nftsmc_params_t){{5, 5}, {0.1, 0.1}, 2.0, 5.0 / 3.0};
    p->iftsmc = (ufm_ctl_iftsmc_params_t){{5, 5}, {5, 5}, {10, 10}, 1.5, 0.5, 10.0};
    p->nfsmc = (ufm_ctl_nfsmc_params_t){{10, 10}, {30, 30}, 1.5, 0.5, 1};
    p->sta = (ufm_ctl_sta_params_t){20.0, 2.0, 0.02, 1.0, 4.0, 200.0, 30.0, 1.0, 1.0, 0.2,
                                    500.0, UFM_CTL_K2_PROOF};
    p->obs = (ufm_ctl_obs_params_t){.L = 10.0, .k_acq = 1.0, .t_acq = 0.0, .x2_max = 100.0, .x3_max = 1e4,
                                    .e_from_x1_hat = 1};
    p->fast = (ufm_ctl_fast_params_t){.enabled = 1, .laws = (1 << UFM_CTL_N_LAWS) - 1, .form = UFM_FAST_DAMPING, .n_modes = 2, .Kd = {0.2, 0.2},
                                      .Kp = {0.0, 0.0}, .obs_pole = 0.7, .C3 = {1, 1}, .C4 = {0.05, 0.05}, .L = 1.0,
                                      .zeta2_max = 1e6, .zeta3_max = 1e6, .tau_max = 200.0};
}

/* Rigid-arm model terms (as in the tests) with fast blocks of the right shape. */
static void slow_terms(double th1, double th2, double w1, double w2, ufm_slow_terms_t *st)
{
    memset(st, 0, sizeof *st);
    const double l1 = 0.975, l2 = 1.0, m1 = 13.507 * 0.975, m2 = 12.363, mt = 2.0, g = 9.81;
    const double a1 = m1 * l1 * l1 / 3 + (m2 + mt) * l1 * l1 + 0.01;
    const double a2 = m2 * l2 * l2 / 3 + mt * l2 * l2 + 0.01;
    const double a3 = l1 * (0.5 * m2 * l2 + mt * l2);
    const double c2 = cos(th2), s2 = sin(th2);
    st->M_thth[0][0] = a1 + a2 + 2 * a3 * c2;
    st->M_thth[0][1] = st->M_thth[1][0] = a2 + a3 * c2;
    st->M_thth[1][1] = a2;
    st->C_r[0] = -a3 * s2 * (2 * w1 * w2 + w2 * w2) +
                 g * ((0.5 * m1 + m2 + mt) * l1 * cos(th1) + (0.5 * m2 + mt) * l2 * cos(th1 + th2));
    st->C_r[1] = a3 * s2 * w1 * w1 + g * (0.5 * m2 + mt) * l2 * cos(th1 + th2);
    st->N_qq[0][0] = 0.317; st->N_qq[0][1] = st->N_qq[1][0] = 0.018; st->N_qq[1][1] = 0.203;
    st->N_qth[0][0] = 0.0998; st->N_qth[0][1] = -0.354;
    st->N_qth[1][0] = 0.0154; st->N_qth[1][1] = -0.0552;
    st->K_q[0] = 1.6e5;
    st->K_q[1] = 6.0e6;
    st->eps = 1.0 / sqrt(1.6e5);
    st->F_theta[0] = -0.3 * w1;
    st->F_theta[1] = -0.2 * w2;
}

enum { N_TERMS = 64, N_CLASSES = 12 };

/* Joint-error offset for step k: the classes cycle so every branch is visited. */
static double e_offset(long k, int joint, double sigma)
{
    const int c = (int)(k % N_CLASSES);
    const double sg = (k / N_CLASSES) % 2 ? 1.0 : -1.0; /* sign flip every cycle */
    const double jit = 1e-3 * (double)((k * 2654435761u) % 1000) / 1000.0;
    switch (c) {
    case 0: return 0.0;                                   /* e = 0 exactly */
    case 1: return sg * 0.3 * sigma;                      /* inside sigma */
    case 2: return -sg * 0.9 * sigma;
    case 3: return sg * 3.0 * sigma;                      /* outside sigma */
    case 4: return -sg * 1.0 * sigma;                     /* on the switch */
    case 5: return (joint ? -1 : 1) * jit;                /* noise-sized */
    case 6: return sg * 1e-9;
    case 7: return (k % 2 ? 1 : -1) * 0.006;              /* flips every step */
    case 8: return sg * 0.26;                             /* the initial offset */
    case 9: return -sg * 1.2;
    case 10: return 0.0;
    default: return sg * 0.5 * sigma + jit;
    }
}

typedef struct {
    ufm_ctl_params_t p;
    ufm_ctl_state_t x;
    ufm_slow_terms_t st[N_TERMS];
} rig_t;

static void rig_init(rig_t *r, int law)
{
    bench_params(&r->p, law);
    char msg[256];
    if (ufm_ctl_params_validate(&r->p, msg, sizeof msg) != UFM_CTL_OK) {
        fprintf(stderr, "bench: %s\n", msg);
        exit(2);
    }
    ufm_ctl_init(&r->p, &r->x);
    for (int i = 0; i < N_TERMS; ++i)
        slow_terms(PI + 0.3 * sin(i), 0.4 * cos(0.7 * i), 0.5 * sin(0.3 * i), -0.4 * cos(i), &r->st[i]);
}

static void make_input(rig_t *r, long k, ufm_ctl_input_t *in)
{
    const double t = fmod(k * 1e-3, 2.0 * PI);
    ufm_ref_t ref;
    ufm_reference(&r->p.ref, t, &ref);
    *in = (ufm_ctl_input_t){0};
    in->t = t;
    /* every sample fresh, the plant one period behind as in real time: the law's estimate is
     * predicted over one period. Each period a sample comes late adds one model step (two
     * hosm_predict calls), at most UFM_CTL_MAX_SKIP of them. */
    in->delay.sample_gap = 1;
    in->delay.applied_lag = 1;
    in->delay.echo_shift = 2;
    in->theta[0] = ref.theta[0] + e_offset(k, 0, r->p.anfsmc.sigma);
    in->theta[1] = ref.theta[1] + e_offset(k + 5, 1, r->p.anfsmc.sigma);
    in->q[0] = 2e-4 * sin(0.17 * k);
    in->q[1] = 5e-6 * cos(1.3 * k);
    in->slow = &r->st[k % N_TERMS];
    in->ref = NULL;
}

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int cmp_i32(const void *a, const void *b)
{
    const int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
    return (x > y) - (x < y);
}

/* Child mode under callgrind: warm up, then one dump per counted step. */
static int instr_child(int law)
{
    static rig_t r;
    rig_init(&r, law);
    ufm_ctl_output_t out;
    for (long k = 0; k < 500; ++k) {
        ufm_ctl_input_t in;
        make_input(&r, k, &in);
        ufm_ctl_step(&r.p, &r.x, &in, &out);
    }
    for (long k = 500; k < 620; ++k) {
        ufm_ctl_input_t in;
        make_input(&r, k, &in);
        CALLGRIND_ZERO_STATS;
        ufm_ctl_step(&r.p, &r.x, &in, &out);
        CALLGRIND_DUMP_STATS;
    }
    return 0;
}

/* Runs the child under callgrind and reads the "summary:" line (the dump's total Ir) of every
 * dump. */
static int instr_counts(const char *self, int law, long *imin, long *imax)
{
    char dir[] = "/tmp/ufm_bench_cg_XXXXXX";
    if (!mkdtemp(dir))
        return -1;
    char cmd[1024];
    snprintf(cmd, sizeof cmd,
             "valgrind --tool=callgrind --callgrind-out-file=%s/cg.out --collect-atstart=no "
             "--toggle-collect=ufm_ctl_step %s --instr %d >/dev/null 2>&1",
             dir, self, law);
    const int rc = system(cmd);
    int n = 0;
    *imin = -1;
    *imax = -1;
    DIR *d = opendir(dir);
    if (d) {
        struct dirent *de;
        while ((de = readdir(d))) {
            if (strncmp(de->d_name, "cg.out", 6) != 0)
                continue;
            char path[512], line[512];
            snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
            FILE *f = fopen(path, "r");
            long v = -1;
            while (f && fgets(line, sizeof line, f))
                if (!strncmp(line, "summary:", 8)) /* not "totals:", which is larger in 3.19 */
                    v = strtol(line + 8, NULL, 10);
            if (f)
                fclose(f);
            if (!getenv("UFM_BENCH_KEEP"))
                remove(path);
            if (getenv("UFM_BENCH_DEBUG"))
                fprintf(stderr, "%s: %ld\n", de->d_name, v);
            if (v > 0) { /* the final dump at exit holds no step and reads 0 */
                if (*imin < 0 || v < *imin) *imin = v;
                if (v > *imax) *imax = v;
                ++n;
            }
        }
        closedir(d);
    }
    if (!getenv("UFM_BENCH_KEEP"))
        rmdir(dir);
    return rc == 0 && n >= 100 ? n : -1;
}

int main(int argc, char **argv)
{
    if (argc == 3 && !strcmp(argv[1], "--instr"))
        return instr_child(atoi(argv[2]));
    enum { N = 1000000 };
    int32_t *ns = malloc(sizeof(int32_t) * N);
    if (!ns)
        return 2;
    int status = 0;
    for (int law = 0; law < UFM_CTL_N_LAWS; ++law) {
        static rig_t r;
        rig_init(&r, law);
        ufm_ctl_output_t out;
        volatile double sink = 0.0;
        long bad = 0;
        for (long k = 0; k < N; ++k) {
            ufm_ctl_input_t in;
            make_input(&r, k, &in);
            const int64_t t0 = now_ns();
            const ufm_ctl_status_t s = ufm_ctl_step(&r.p, &r.x, &in, &out);
            const int64_t t1 = now_ns();
            ns[k] = (int32_t)(t1 - t0);
            sink += out.tau[0];
            bad += s != UFM_CTL_OK;
        }
        qsort(ns, N, sizeof ns[0], cmp_i32);
        long imin = -1, imax = -1;
        const int nsteps = instr_counts(argv[0], law, &imin, &imax);
        char instr[160];
        if (nsteps > 0)
            snprintf(instr, sizeof instr, "\"instr_min\": %ld, \"instr_max\": %ld, "
                     "\"instr_ratio\": %.3f, \"instr_steps\": %d", imin, imax,
                     (double)imax / (double)imin, nsteps);
        else
            snprintf(instr, sizeof instr, "\"instr_min\": null, \"instr_max\": null");
        printf("{\"bench\": \"controller_step\", \"law\": \"%s\", \"fast\": %s, \"steps\": %d, "
               "\"ns_median\": %d, \"ns_p99\": %d, \"ns_max\": %d, %s, \"errors\": %ld}\n",
               ufm_ctl_law_name(law), ufm_ctl_fast_on(&r.p) ? "true" : "false", N, ns[N / 2], ns[(long)(N * 0.99)], ns[N - 1], instr, bad);
        fflush(stdout);
        status |= bad != 0;
    }
    free(ns);
    return status;
}
