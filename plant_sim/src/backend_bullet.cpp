// The Bullet backend: the multibody truth chain (ufm_bullet_*, bullet_plant.cpp) stepped at
// [plant] dt_bullet; the brakes are joints prescribed at rate 0.
#include <cstdio>
#include <cstring>

#include "backend.hpp"
#include "ufm/plant/bullet_plant.h"

namespace {

struct bullet_backend {
    const ufm_plant_config_t *cfg;
    ufm_bullet_t *bullet;
    ufm_bullet_input_t in;
};

// The chain at theta0 on the carrier's pose at t = 0, optionally settled in its static deflection.
int build(bullet_backend *b, const double theta0[2], char *err, size_t err_len)
{
    const ufm_plant_config_t *c = b->cfg;
    ufm_bullet_options_t opt;
    ufm_bullet_default_options(&opt);
    opt.n_elements = c->plant.n_elements;
    opt.dt = c->plant.dt_bullet;
    opt.task_y_joint1 = c->scenario.task_y_joint1;
    for (int i = 0; i < 2; ++i) {
        opt.current[i] = c->truth.current[i];
        opt.current_amp[i] = c->truth.current_amp[i];
    }
    opt.current_freq = c->truth.current_freq;
    ufm_bullet_init_t init;
    std::memset(&init, 0, sizeof init);
    init.theta[0] = theta0[0];
    init.theta[1] = theta0[1];
    ufm_carrier_actual(&c->scenario.carrier, 0.0, &init.carrier);
    int st = ufm_bullet_create(&c->arm, &opt, &init, &b->bullet);
    if (st != UFM_BULLET_OK) {
        std::snprintf(err, err_len, "plant: Bullet model: %s", ufm_bullet_strerror(st));
        return -1;
    }
    if (c->plant.static_start && (st = ufm_bullet_set_static_deflection(b->bullet)) != UFM_BULLET_OK) {
        std::snprintf(err, err_len, "plant: Bullet static deflection: %s", ufm_bullet_strerror(st));
        return -1;
    }
    return 0;
}

void destroy(void *state)
{
    bullet_backend *b = static_cast<bullet_backend *>(state);
    ufm_bullet_destroy(b->bullet);
    delete b;
}

void *create(const ufm_plant_config_t *cfg, const double theta0[2], double *dt, char *err,
             size_t err_len)
{
    bullet_backend *b = ufm::plant::new_state<bullet_backend>(cfg, err, err_len);
    if (!b)
        return nullptr;
    if (build(b, theta0, err, err_len) != 0) {
        destroy(b);
        return nullptr;
    }
    *dt = cfg->plant.dt_bullet;
    return b;
}

void begin(void *state, const double tau[2], int brakes)
{
    bullet_backend *b = static_cast<bullet_backend *>(state);
    std::memset(&b->in, 0, sizeof b->in);
    b->in.tau[0] = tau[0];
    b->in.tau[1] = tau[1];
    b->in.prescribe[0] = b->in.prescribe[1] = brakes;  // rate 0: the brake
}

void tip_force(void *state, const double f[2])
{
    bullet_backend *b = static_cast<bullet_backend *>(state);
    b->in.f_tip[0] = f[0];
    b->in.f_tip[1] = f[1];
}

const char *step(void *state, double t, double dt)
{
    bullet_backend *b = static_cast<bullet_backend *>(state);
    // The input carries the carrier at the end of the step.
    ufm_carrier_actual(&b->cfg->scenario.carrier, t + dt, &b->in.carrier);
    int st = ufm_bullet_step(b->bullet, &b->in);
    return st == UFM_BULLET_OK ? nullptr : ufm_bullet_strerror(st);
}

void end(void *state, double, double tau_applied[2])
{
    bullet_backend *b = static_cast<bullet_backend *>(state);
    if (!b->in.prescribe[0])
        return;
    ufm_bullet_state_t bs;
    ufm_bullet_get_state(b->bullet, &bs);
    tau_applied[0] = bs.tau_joint[0];
    tau_applied[1] = bs.tau_joint[1];
}

void truth(const void *state, const ufm_carrier_t *, ufm_plant_truth_state_t *o)
{
    const bullet_backend *b = static_cast<const bullet_backend *>(state);
    ufm_bullet_state_t bs;
    ufm_bullet_get_state(b->bullet, &bs);
    for (int j = 0; j < 2; ++j) {
        o->theta[j] = bs.theta[j];
        o->dtheta[j] = bs.dtheta[j];
        o->q[j] = bs.q[j];
        o->dq[j] = bs.dq[j];
        o->ee_task[j] = bs.ee_task[j];
        o->ee_world[j] = bs.ee_inertial[j];
    }
    o->w_tip = bs.tip_deflection;
    for (int s = 0; s < 2; ++s) {
        double kappa = 0.0;
        ufm_bullet_curvature(b->bullet, b->cfg->sensors.strain_x[s], &kappa, &o->strain[s]);
    }
    o->energy = bs.energy_total;
}

void joint_rates(const void *state, double dtheta[2])
{
    ufm_bullet_joint_rates(static_cast<const bullet_backend *>(state)->bullet, dtheta);
}

const char *add_tip_mass(void *state, double dm)
{
    const int st = ufm_bullet_add_tip_mass(static_cast<bullet_backend *>(state)->bullet, dm);
    return st == UFM_BULLET_OK ? nullptr : ufm_bullet_strerror(st);
}

}  // namespace

namespace ufm {
namespace plant {

const backend_ops backend_bullet = {"Bullet", create,      destroy,    begin, tip_force, step,
                                    end,      truth,       joint_rates, add_tip_mass};

}  // namespace plant
}  // namespace ufm
