/* The Bullet truth chain as a MuJoCo model (MJCF text), for benchmarks and tests only (the plant
 * stays Bullet): the same bodies, hinge joints, spring constants and dampers as built
 * (ufm_bullet_get_chain), gravity along -Y, the carrier at rest with its axis at the origin and
 * alpha = 0, so joint 1 is fixed at (0, l0). No water. */
#ifndef UFM_PLANT_BENCH_MJCF_CHAIN_H
#define UFM_PLANT_BENCH_MJCF_CHAIN_H

#include <stddef.h>

#include "ufm/plant/bullet_plant.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double dt;               /**< MuJoCo's timestep [s] */
    double g;                /**< gravity [m/s^2] along -Y */
    int clamped;             /**< 1: joints 1 and 2 welded (the clamped chain of the mode tests) */
    int dampers;             /**< 1: the chain's dampers, 0: none (a conservative chain) */
    const char *integrator;  /**< MuJoCo's name: "implicitfast", "Euler", "RK4", "implicit" */
} ufm_mjcf_options_t;

/** Writes the model into buf (NUL-terminated). Returns its length, or -1 if it does not fit. The
 *  joints are named j1, j2 (absent when clamped) and s0..s{N-1} (the springs, root to tip), the
 *  tip body "tip". */
int ufm_mjcf_chain(const ufm_bullet_chain_t *c, const ufm_mjcf_options_t *o, char *buf, size_t n);

#ifdef __cplusplus
}
#endif
#endif
