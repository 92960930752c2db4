/* Real-time factor of the AMM plant model on one core, for the paper's scenario-like motion:
 * water on, carrier X = -0.1 t, Y = 0.01 t, alpha = 0.02 t, joint torques from a PD law that
 * swings the arm about the configuration along -X, computed at 1 kHz and held in between (as the
 * controller's torque frames are). Prints one JSON line (tools/bench).
 * Usage: bench_amm_rtf [dt_s] */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "spec_params.h"
#include "ufm/amm.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    const double pi = 3.14159265358979323846;
    const double dt = argc > 1 ? atof(argv[1]) : 5e-4;   /* the step that meets 0.1 % energy and 200x */
    if (!(dt > 0.0)) {
        fprintf(stderr, "bench_amm_rtf: bad dt\n");
        return 2;
    }
    const ufm_arm_params_t p = ufm_spec_arm_params();
    static ufm_amm_model_t md;
    ufm_model_status_t st = ufm_amm_init(&p, &md);
    if (st != UFM_MODEL_OK) {
        fprintf(stderr, "bench_amm_rtf: %s\n", ufm_model_strerror(st));
        return 1;
    }
    const ufm_carrier_quad_t car = {{0, 0, 0}, {-0.1, 0.01, 0.02}, {0, 0, 0}};
    const ufm_carrier_src_t src = {ufm_carrier_quad_eval, &car};
    const double T_end = 2.0 * pi;
    const int n = (int)lround(T_end / dt);
    double best = 1e30, checksum = 0.0;
    for (int rep = 0; rep < 5; ++rep) {
        ufm_amm_state_t s;
        memset(&s, 0, sizeof s);
        s.theta[0] = pi + pi / 12;
        s.theta[1] = pi / 12;
        ufm_amm_input_t u;
        memset(&u, 0, sizeof u);
        double t_ctrl = -1.0;
        const double t0 = now_s();
        for (int k = 0; k < n; ++k) {
            if (s.t >= t_ctrl + 1e-3 - 1e-12) {
                t_ctrl = s.t;
                const double th_d[2] = {pi + 0.3 * sin(2.0 * s.t), 0.5 * sin(3.0 * s.t)};
                for (int j = 0; j < 2; ++j)
                    u.tau[j] = 400.0 * (th_d[j] - s.theta[j]) - 30.0 * s.dtheta[j];
            }
            st = ufm_amm_step(&md, &s, &u, &src, dt);
            if (st != UFM_MODEL_OK) {
                fprintf(stderr, "bench_amm_rtf: step %d: %s\n", k, ufm_model_strerror(st));
                return 1;
            }
        }
        const double wall = now_s() - t0;
        if (wall < best) best = wall;
        checksum = s.theta[0] + s.theta[1] + s.q[0] + s.q[1];
    }
    if (!isfinite(checksum)) return 1;
    printf("{\"bench\": \"plant_rtf\", \"model\": \"amm\", \"rtf\": %.1f, \"dt\": %g}\n",
           (double)n * dt / best, dt);
    return 0;
}
