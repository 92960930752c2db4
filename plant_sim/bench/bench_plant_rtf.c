/* Real-time factor of the Bullet truth model on scenario-like motion: the paper's carrier motion
 * (X = -0.1 t, Y = 0.01 t, alpha = 0.02 t), water on, joint torques swinging the arm (a PD law on
 * a sinusoidal reference about the arm's pointing-along--X pose, updated at the controller's
 * 1 kHz), one core, the plant as configured ([arm], [water], [plant] n_elements and dt_bullet).
 * Prints one JSON line; rtf is simulated time over the CPU time of the stepping loop.
 *   bench_plant_rtf [--config FILE] [--dt S] [--seconds T]   (T: simulated, default 2 pi) */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ufm/plant/bullet_plant.h"
#include "ufm/plant/plant.h"

/* CPU time of this (single-threaded) process: what one core delivers, unaffected by other load
 * on the shared machine (wall time there measures the scheduler, not the model). */
static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static ufm_carrier_t carrier_at(double t)
{
    ufm_carrier_t c = {0};
    c.x0 = -0.1 * t;
    c.y0 = 0.01 * t;
    c.alpha = 0.02 * t;
    c.dx0 = -0.1;
    c.dy0 = 0.01;
    c.dalpha = 0.02;
    return c;
}

int main(int argc, char **argv)
{
    const double pi = 3.14159265358979323846;
    const char *config = UFM_DEFAULT_CONFIG;
    double dt = 0.0, T = 2.0 * pi;
    for (int i = 1; i < argc; ++i) {
        char *end = NULL;
        if (!strcmp(argv[i], "--config") && i + 1 < argc) {
            config = argv[++i];
        } else if (!strcmp(argv[i], "--dt") && i + 1 < argc && (dt = strtod(argv[++i], &end)) > 0.0 && dt <= 1e-2 &&
                   *end == '\0') {
        } else if (!strcmp(argv[i], "--seconds") && i + 1 < argc && (T = strtod(argv[++i], &end)) > 0.0 && T <= 3600.0 &&
                   *end == '\0') {
        } else {
            fprintf(stderr, "usage: bench_plant_rtf [--config FILE] [--dt S] [--seconds T]\n"
                            "  S: the step, 0 < S <= 0.01 (default: [plant] dt_bullet); T: simulated, 0 < T <= 3600 (default 2 pi)\n");
            return 2;
        }
    }
    static ufm_plant_config_t c;
    char err[512];
    if (ufm_plant_config_load(config, &c, err, sizeof err) != UFM_CFG_OK) {
        fprintf(stderr, "bench_plant_rtf: %s\n", err);
        return 2;
    }
    const ufm_arm_params_t p = c.arm;
    ufm_bullet_options_t opt;
    ufm_bullet_default_options(&opt);
    opt.n_elements = c.plant.n_elements;
    opt.dt = dt > 0.0 ? dt : c.plant.dt_bullet;
    opt.task_y_joint1 = c.scenario.task_y_joint1;
    ufm_bullet_init_t init = {{pi + pi / 12.0, pi / 12.0}, {0.0, 0.0}, carrier_at(0.0)};
    ufm_bullet_t *h = NULL;
    int rc = ufm_bullet_create(&p, &opt, &init, &h);
    if (rc != UFM_BULLET_OK) {
        fprintf(stderr, "bench_plant_rtf: create: %s\n", ufm_bullet_strerror(rc));
        return 1;
    }
    const long n = (long)(T / opt.dt);
    ufm_bullet_state_t st;
    ufm_bullet_input_t in = {{0.0, 0.0}, {0, 0}, {0.0, 0.0}, carrier_at(0.0), {0, 0}};
    const double t0 = now_s();
    const long per_ms = lround(1e-3 / opt.dt);
    for (long i = 0; i < n; ++i) {
        if (i % per_ms == 0) { /* the controller's 1 kHz: read the state, new torques */
            ufm_bullet_get_state(h, &st);
            const double t = st.t;
            const double r1 = pi + 0.3 * sin(2.0 * t), r2 = 0.4 * sin(3.0 * t);
            in.tau[0] = 800.0 * (r1 - st.theta[0]) - 80.0 * st.dtheta[0];
            in.tau[1] = 400.0 * (r2 - st.theta[1]) - 40.0 * st.dtheta[1];
        }
        in.carrier = carrier_at((double)(i + 1) * opt.dt);
        rc = ufm_bullet_step(h, &in);
        if (rc != UFM_BULLET_OK) {
            fprintf(stderr, "bench_plant_rtf: step %ld: %s\n", i, ufm_bullet_strerror(rc));
            ufm_bullet_destroy(h);
            return 1;
        }
    }
    const double wall = now_s() - t0;
    printf("{\"bench\": \"plant_rtf\", \"model\": \"bullet\", \"rtf\": %.3f, \"dt\": %g, "
           "\"n_elements\": %d}\n",
           (double)n * opt.dt / wall, opt.dt, opt.n_elements);
    ufm_bullet_destroy(h);
    return 0;
}
