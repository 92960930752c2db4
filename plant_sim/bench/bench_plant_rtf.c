/* Real-time factor of the Bullet truth model on scenario-like motion: the paper's carrier motion
 * (X = -0.1 t, Y = 0.01 t, alpha = 0.02 t), water on, joint torques swinging the arm (a PD law on
 * a sinusoidal reference about the arm's pointing-along--X pose, updated at the controller's
 * 1 kHz), one core, the step the validation tests use (1e-4 s). Prints one JSON line; rtf is
 * simulated time over the CPU time of the stepping loop. */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <time.h>

#include "spec_params.h"
#include "ufm/plant/bullet_plant.h"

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

int main(void)
{
    const double pi = 3.14159265358979323846;
    ufm_arm_params_t p = ufm_spec_arm_params(); /* the arm of SPEC section 2 */

    ufm_bullet_options_t opt;
    ufm_bullet_default_options(&opt);
    ufm_bullet_init_t init = {{pi + pi / 12.0, pi / 12.0}, {0.0, 0.0}, carrier_at(0.0)};
    ufm_bullet_t *h = NULL;
    int rc = ufm_bullet_create(&p, &opt, &init, &h);
    if (rc != UFM_BULLET_OK) {
        fprintf(stderr, "bench_plant_rtf: create: %s\n", ufm_bullet_strerror(rc));
        return 1;
    }
    const double T = 2.0 * pi;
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
