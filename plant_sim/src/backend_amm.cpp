// The AMM backend: the assumed-modes model of eq. (19) (model/, ufm_amm_*) integrated at
// [plant] dt_amm, with the strain at the gauges from the modal curvatures.
#include <cmath>
#include <cstdio>
#include <cstring>

#include "backend.hpp"
#include "ufm/amm.h"

namespace {

struct amm_backend {
    const ufm_plant_config_t *cfg;
    ufm_amm_model_t amm;
    ufm_amm_state_t state;
    ufm_amm_input_t u;
    ufm_carrier_src_t src;  // the scenario's actual carrier motion
    // phi_i''(x_s) at the gauge stations: strain = (D/2) sum_i phi_i''(x_s) q_i.
    double d2phi_s[2][UFM_N_MODES];
};

int carrier_actual_cb(const void *ctx, double t, ufm_carrier_t *out)
{
    ufm_carrier_actual(static_cast<const ufm_carrier_motion_t *>(ctx), t, out);
    return 0;
}

void strain_of_q(const amm_backend *b, const double q[UFM_N_MODES], double out[2])
{
    for (int s = 0; s < 2; ++s) {
        double k = 0.0;
        for (int i = 0; i < UFM_N_MODES; ++i)
            k += b->d2phi_s[s][i] * q[i];
        out[s] = 0.5 * b->cfg->arm.D * k;
    }
}

// The static modal deflection at the start pose (t = 0), joints held, carrier unaccelerated:
// the modal rows of eq. (19) with qdd = 0, solved by a fixed-point iteration on K q.
void static_q(amm_backend *b)
{
    ufm_carrier_t c;
    ufm_carrier_actual(&b->cfg->scenario.carrier, 0.0, &c);
    c.ddx0 = c.ddy0 = c.ddalpha = 0.0;
    for (int it = 0; it < 20; ++it) {
        double x[UFM_NDOF] = {b->state.theta[0], b->state.theta[1], b->state.q[0], b->state.q[1]};
        double v[UFM_NDOF] = {0, 0, 0, 0};
        ufm_amm_terms_t terms;
        if (ufm_amm_eval(&b->amm, x, v, &c, &terms) != UFM_MODEL_OK)
            return;
        double step = 0.0;
        for (int i = 0; i < UFM_N_MODES; ++i) {
            double r = terms.hydro.Q[2 + i] - terms.h[2 + i];
            double dq = r / b->amm.modes.K[i][i];
            b->state.q[i] += dq;
            step += std::fabs(dq);
        }
        if (step < 1e-15)
            break;
    }
}

void *create(const ufm_plant_config_t *cfg, const double theta0[2], double *dt, char *err,
             size_t err_len)
{
    // The AMM model's hydrodynamics (model/) take still water, and its mode shapes are the tip
    // mass's: a current or a catch needs the Bullet plant.
    if (ufm_truth_has_current(&cfg->truth) || cfg->truth.capture_mass > 0.0) {
        std::snprintf(err, err_len, "plant: the AMM model has no water current and no catch: [truth] current_* "
                                    "and capture_mass need [plant] model = bullet");
        return nullptr;
    }
    amm_backend *b = ufm::plant::new_state<amm_backend>(cfg, err, err_len);
    if (!b)
        return nullptr;
    ufm_model_status_t ms = ufm_amm_init(&cfg->arm, &b->amm);
    if (ms != UFM_MODEL_OK) {
        std::snprintf(err, err_len, "plant: AMM model: %s", ufm_model_strerror(ms));
        delete b;
        return nullptr;
    }
    for (int s = 0; s < 2; ++s)
        for (int i = 0; i < UFM_N_MODES; ++i) {
            double sh[3];
            ufm_mode_shape(&b->amm.modes, i, cfg->sensors.strain_x[s], sh);
            b->d2phi_s[s][i] = sh[2];
        }
    b->state.theta[0] = theta0[0];
    b->state.theta[1] = theta0[1];
    b->src = {carrier_actual_cb, &cfg->scenario.carrier};
    *dt = cfg->plant.dt_amm;
    if (cfg->plant.static_start)
        static_q(b);
    return b;
}

void destroy(void *state)
{
    delete static_cast<amm_backend *>(state);
}

void begin(void *state, const double tau[2], int brakes)
{
    amm_backend *b = static_cast<amm_backend *>(state);
    std::memset(&b->u, 0, sizeof b->u);
    b->u.tau[0] = tau[0];
    b->u.tau[1] = tau[1];
    if (brakes) {
        // A brake stops the joint relative to the carrier and holds it there.
        for (int j = 0; j < 2; ++j) {
            b->u.lock[j] = 1;
            b->state.dtheta[j] = 0.0;
        }
    }
}

void tip_force(void *state, const double f[2])
{
    amm_backend *b = static_cast<amm_backend *>(state);
    b->u.f_tip[0] = f[0];
    b->u.f_tip[1] = f[1];
}

const char *step(void *state, double t, double dt)
{
    amm_backend *b = static_cast<amm_backend *>(state);
    b->state.t = t;
    ufm_model_status_t st = ufm_amm_step(&b->amm, &b->state, &b->u, &b->src, dt);
    return st == UFM_MODEL_OK ? nullptr : ufm_model_strerror(st);
}

// Nothing to settle: the state carries dq, and the lock's reaction torque is not computed, so
// tau_applied stays the input (0 under the brakes).
void end(void *, double, double[2]) {}

void truth(const void *state, const ufm_carrier_t *c, ufm_plant_truth_state_t *o)
{
    const amm_backend *b = static_cast<const amm_backend *>(state);
    const ufm_amm_state_t &s = b->state;
    for (int j = 0; j < 2; ++j) {
        o->theta[j] = s.theta[j];
        o->dtheta[j] = s.dtheta[j];
        o->q[j] = s.q[j];
        o->dq[j] = s.dq[j];
    }
    ufm_tip_t tip;
    ufm_amm_tip(&b->amm, &s, c, b->cfg->scenario.task_y_joint1, &tip);
    o->w_tip = tip.w_tip;
    o->ee_task[0] = tip.p_task[0];
    o->ee_task[1] = tip.p_task[1];
    o->ee_world[0] = tip.p[0];
    o->ee_world[1] = tip.p[1];
    strain_of_q(b, s.q, o->strain);
    double T = 0.0, U = 0.0;
    ufm_amm_energy(&b->amm, &s, c, &T, &U);
    o->energy = T + U;
}

void joint_rates(const void *state, double dtheta[2])
{
    const amm_backend *b = static_cast<const amm_backend *>(state);
    dtheta[0] = b->state.dtheta[0];
    dtheta[1] = b->state.dtheta[1];
}

const char *add_tip_mass(void *, double) { return "the AMM model cannot change its tip mass"; }

}  // namespace

namespace ufm {
namespace plant {

const backend_ops backend_amm = {"AMM", create, destroy, begin, tip_force, step, end, truth, joint_rates, add_tip_mass};

}  // namespace plant
}  // namespace ufm
