/* Our Bullet truth chain against MuJoCo on the same chain (mjcf_chain.c), in one process on one
 * core: link 1 rigid, link 2 as the configured elements with their springs and dampers, the tip
 * mass and hubs, gravity, joint 1 fixed in space, no water. For each step dt it prints one JSON
 * line: the real-time factors of a free swing from the scenario's start pose (the stepping loop's
 * CPU time; MuJoCo without its energy computation), their ratio, each engine's largest error in
 * the energy balance over the same swing (energy plus the dampers' work: MuJoCo's explicit springs
 * need the dampers to be stable), and each engine's first clamped frequency beside beam theory;
 * then our plant with the water on at the configured step.
 *   bench_plant_vs_mujoco [--config FILE] [--dt S]... [--integrator NAME] [--seconds S] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "chain_compare.h"

#define MAX_DTS 8

/* A number in (0, max] from a flag's value, or -1 with a message. */
static int positive(const char *flag, const char *text, double max, double *out)
{
    char *end = NULL;
    const double v = strtod(text, &end);
    if (end == text || *end != '\0' || !(v > 0.0 && v <= max)) {
        fprintf(stderr, "bench_plant_vs_mujoco: %s wants a number in (0, %g], not '%s'\n", flag, max, text);
        return -1;
    }
    *out = v;
    return 0;
}

int main(int argc, char **argv)
{
    const char *config = UFM_DEFAULT_CONFIG, *integrator = "implicitfast";
    double dts[MAX_DTS] = {0}, T = 5.0;
    int n_dt = 0;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--config") && i + 1 < argc) {
            config = argv[++i];
        } else if (!strcmp(argv[i], "--dt") && i + 1 < argc && n_dt < MAX_DTS) {
            if (positive("--dt", argv[++i], 1e-2, &dts[n_dt++]) != 0) return 2;
        } else if (!strcmp(argv[i], "--integrator") && i + 1 < argc) {
            integrator = argv[++i];
        } else if (!strcmp(argv[i], "--seconds") && i + 1 < argc) {
            if (positive("--seconds", argv[++i], 3600.0, &T) != 0) return 2;
        } else {
            fprintf(stderr, "usage: bench_plant_vs_mujoco [--config FILE] [--dt S]... [--integrator NAME] [--seconds S]\n");
            return 2;
        }
    }
    if (n_dt == 0) {
        dts[n_dt++] = 1e-4;
        dts[n_dt++] = 2e-4;
    }
    static ufm_plant_config_t c;
    char err[256];
    if (ufm_plant_config_load(config, &c, err, sizeof err) != UFM_CFG_OK) {
        fprintf(stderr, "bench_plant_vs_mujoco: %s\n", err);
        return 2;
    }
    double theta0[2];
    if (ufm_plant_initial_pose(&c, theta0, err, sizeof err) != 0) {
        fprintf(stderr, "bench_plant_vs_mujoco: %s\n", err);
        return 2;
    }
    ufm_arm_params_t dry = c.arm;
    dry.water = 0;
    ufm_bullet_t *h = ufm_cmp_ours_create(&c, &dry, dts[0], theta0);
    if (!h) return 1;
    ufm_bullet_chain_t chain;
    ufm_bullet_info_t info;
    ufm_bullet_get_chain(h, &chain);
    ufm_bullet_get_info(h, &info);
    ufm_bullet_destroy(h);
    const ufm_mjcf_options_t probe = {dts[0], c.arm.g, 0, 1, integrator};
    mjModel *m = ufm_cmp_mj_model(&chain, &probe); /* a bad --integrator stops here, said once */
    if (!m) return 2;
    mj_deleteModel(m);
    for (int k = 0; k < n_dt; ++k) {
        const double dt = dts[k];
        const ufm_mjcf_options_t o = {dt, c.arm.g, 0, 1, integrator};
        const double ours_r = ufm_cmp_ours_rtf(&c, &dry, dt, T, theta0), mj_r = ufm_cmp_mujoco_rtf(&chain, &o, T, theta0);
        printf("{\"bench\": \"plant_vs_mujoco\", \"water\": 0, \"dt\": %g, \"integrator\": \"%s\", "
               "\"ours_rtf\": %.3f, \"mujoco_rtf\": %.3f, \"ratio\": %.3f, \"ours_energy_drift\": %.3g, "
               "\"mujoco_energy_drift\": %.3g, \"f1_ours\": %.4f, \"f1_mujoco\": %.4f, \"f1_beam\": %.4f, "
               "\"n_elements\": %d}\n",
               dt, integrator, ours_r, mj_r, ours_r / mj_r, ufm_cmp_ours_energy_drift(&c, &dry, dt, T, theta0),
               ufm_cmp_mujoco_energy_drift(&chain, &o, T, theta0), ufm_cmp_ours_f1(&c, &dry, dt), ufm_cmp_mujoco_f1(&chain, &o),
               info.beam_freq[0], info.n_elements);
        fflush(stdout);
    }
    printf("{\"bench\": \"plant_vs_mujoco\", \"water\": 1, \"dt\": %g, \"ours_rtf\": %.3f, \"n_elements\": %d}\n",
           c.plant.dt_bullet, ufm_cmp_ours_rtf(&c, &c.arm, c.plant.dt_bullet, T, theta0), info.n_elements);
    return 0;
}
