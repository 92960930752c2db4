// One plant behind one C API: the configured backend (Bullet truth or AMM model, backend.hpp),
// driven by the scenario's actual carrier motion, with the sensor models. See ufm/plant/plant.h.
#include "ufm/plant/plant.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>

#include "backend.hpp"
#include "ufm/amm.h"
#include "ufm/arm_config.h"
#include "ufm/plant/bullet_plant.h"
#include "ufm/reference.h"

struct ufm_plant {
    ufm_plant_config_t cfg;
    ufm_sensor_state_t sensor_state;
    const ufm::plant::backend_ops *ops = nullptr;  // chosen once in create from cfg.plant.model
    void *model = nullptr;                          // the backend's state, owned
    double t = 0.0;
    double dt = 0.0;
    double tau_applied[2] = {0.0, 0.0};
    int brakes = 0;
    int failed = 0;
    long impulse_steps = 0;  // [disturbance] impulse_*: steps of the pulse applied so far
    int caught = 0;          // [truth] capture_mass has joined the tip
    ufm_amm_model_t qs;      // the AMM model, for the quasi-steady deflection of the truth
};

// w(l2) of the quasi-steady deflection q_bar (phi_i(l2) = 1): with the joints free under tau,
// eq. (33), K_q q_bar = -[N_qq^-1 N_qth (C_r - tau - F_th) + C_f - F_q]; braked, the joints do
// not accelerate and K_q q_bar = F_q - C_f. NaN if the model cannot be evaluated there.
static double quasi_static_tip(const ufm_plant_t *p, const ufm_plant_truth_state_t *o, const ufm_carrier_t *c)
{
    ufm_slow_terms_t st;
    if (ufm_slow_terms_fill(&p->qs, o->theta, o->dtheta, c, &st) != UFM_MODEL_OK)
        return NAN;
    double t2[2] = {0.0, 0.0};
    if (!o->brakes) {
        const double r[2] = {st.C_r[0] - o->tau_applied[0] - st.F_theta[0], st.C_r[1] - o->tau_applied[1] - st.F_theta[1]};
        const double t1[2] = {st.N_qth[0][0] * r[0] + st.N_qth[0][1] * r[1], st.N_qth[1][0] * r[0] + st.N_qth[1][1] * r[1]};
        const double det = st.N_qq[0][0] * st.N_qq[1][1] - st.N_qq[0][1] * st.N_qq[1][0];
        t2[0] = (st.N_qq[1][1] * t1[0] - st.N_qq[0][1] * t1[1]) / det;
        t2[1] = (-st.N_qq[1][0] * t1[0] + st.N_qq[0][0] * t1[1]) / det;
    }
    return -(t2[0] + st.C_f[0] - st.F_q[0]) / st.K_q[0] - (t2[1] + st.C_f[1] - st.F_q[1]) / st.K_q[1];
}

// Steps of the tip impulse's pulse: round(width / dt), at least one.
static long impulse_length(const ufm_plant_t *p)
{
    return std::max(1L, std::lround(p->cfg.scenario.impulse.width / p->dt));
}

// Whether the step from p->t is one of the pulse's: from the first step with t_imp < t + dt (a
// time exactly on a step boundary belongs to the step it starts), impulse_length of them.
static bool impulse_step(const ufm_plant_t *p)
{
    const ufm_tip_impulse_t &im = p->cfg.scenario.impulse;
    return im.t >= 0.0 && im.J > 0.0 && p->impulse_steps < impulse_length(p) && im.t < p->t + p->dt - 1e-12;
}

extern "C" int ufm_plant_model_parse(const char *s, int *model)
{
    if (std::strcmp(s, "bullet") == 0) {
        *model = UFM_PLANT_BULLET;
        return 0;
    }
    if (std::strcmp(s, "amm") == 0) {
        *model = UFM_PLANT_AMM;
        return 0;
    }
    return -1;
}

extern "C" ufm_cfg_status_t ufm_plant_config_load(const char *path, ufm_plant_config_t *c,
                                                  char *err, size_t err_len)
{
    std::memset(c, 0, sizeof *c);
    ufm_cfg_status_t st = ufm_arm_params_load(path, &c->nominal_arm, err, err_len);
    if (st != UFM_CFG_OK)
        return st;
    st = ufm_truth_load(path, &c->nominal_arm, &c->arm, &c->truth, err, err_len);
    if (st != UFM_CFG_OK)
        return st;
    st = ufm_scenario_load(path, &c->scenario, err, err_len);
    if (st != UFM_CFG_OK)
        return st;
    ufm_sensor_params_t *s = &c->sensors;
    ufm_plant_options_t *o = &c->plant;
    char model[UFM_CFG_STRLEN] = "";
    double seed = 0.0;
    const ufm_cfg_key_t keys[] = {
        {"sensors", "encoder_noise", UFM_CFG_DOUBLE, &s->encoder_noise, 0.0, 1.0},
        {"sensors", "encoder_resolution", UFM_CFG_DOUBLE, &s->encoder_resolution, 0.0, 0.1},
        {"gauges", "x1", UFM_CFG_DOUBLE, &s->strain_x[0], 0.0, 100.0},
        {"gauges", "x2", UFM_CFG_DOUBLE, &s->strain_x[1], 0.0, 100.0},
        {"sensors", "strain_noise", UFM_CFG_DOUBLE, &s->strain_noise, 0.0, 1e-2},
        {"sensors", "strain_resolution", UFM_CFG_DOUBLE, &s->strain_resolution, 0.0, 1e-3},
        {"sensors", "nav_pos_noise", UFM_CFG_DOUBLE, &s->nav_pos_noise, 0.0, 100.0},
        {"sensors", "nav_angle_noise", UFM_CFG_DOUBLE, &s->nav_angle_noise, 0.0, 1.0},
        {"sensors", "seed", UFM_CFG_DOUBLE, &seed, 0.0, 9007199254740992.0},
        {"plant", "model", UFM_CFG_STRING, model, 0, 0},
        {"plant", "dt_bullet", UFM_CFG_DOUBLE, &o->dt_bullet, 1e-6, 1e-2},
        {"plant", "dt_amm", UFM_CFG_DOUBLE, &o->dt_amm, 1e-6, 1e-2},
        {"plant", "n_elements", UFM_CFG_INT, &o->n_elements, 2, UFM_BULLET_MAX_ELEMENTS},
        {"plant", "static_start", UFM_CFG_BOOL, &o->static_start, 0, 1},
        {"ref", "elbow", UFM_CFG_DOUBLE, &c->elbow, -1.0, 1.0},
    };
    st = ufm_cfg_load(path, keys, sizeof keys / sizeof *keys, err, err_len);
    if (st != UFM_CFG_OK)
        return st;
    if (seed != std::floor(seed)) {
        std::snprintf(err, err_len, "%s: [sensors] seed must be a whole number", path);
        return UFM_CFG_E_VALUE;
    }
    s->seed = static_cast<uint64_t>(seed);
    s->encoder_bias[0] = c->truth.encoder_bias[0];
    s->encoder_bias[1] = c->truth.encoder_bias[1];
    if (c->truth.capture_mass > 0.0 && !(c->scenario.impulse.t >= 0.0)) {
        std::snprintf(err, err_len, "%s: [truth] capture_mass = %g needs the catch's time, [disturbance] impulse_t >= 0",
                      path, c->truth.capture_mass);
        return UFM_CFG_E_VALUE;
    }
    if (ufm_plant_model_parse(model, &o->model) != 0) {
        std::snprintf(err, err_len, "%s: [plant] model = '%s': use bullet or amm", path, model);
        return UFM_CFG_E_VALUE;
    }
    for (int j = 0; j < 2; ++j) {
        if (s->strain_x[j] > c->arm.l2) {
            std::snprintf(err, err_len, "%s: [gauges] x%d = %g lies beyond link 2 (l2 = %g)",
                          path, j + 1, s->strain_x[j], c->arm.l2);
            return UFM_CFG_E_RANGE;
        }
    }
    return UFM_CFG_OK;
}

extern "C" int ufm_plant_initial_pose(const ufm_plant_config_t *c, double theta0[2], char *err,
                                      size_t err_len)
{
    const ufm_scenario_t &s = c->scenario;
    ufm_ref_params_t rp = {s.task_y_joint1, s.circle_x, s.circle_y, s.circle_r, s.circle_rate,
                               s.circle_phase, c->arm.l1, c->arm.l2, c->elbow};
    if (ufm_ref_check(&rp) != UFM_REF_OK) {
        std::snprintf(err, err_len, "the reference circle of [scenario] is not reachable by the arm");
        return -1;
    }
    ufm_ref_start(&rp, s.theta0_offset, theta0);
    return 0;
}

// The backend of each ufm_plant_model_t, indexed by its value.
static const ufm::plant::backend_ops *backend_of(int model)
{
    static_assert(UFM_PLANT_BULLET == 0 && UFM_PLANT_AMM == 1, "backends[] is indexed by model");
    static const ufm::plant::backend_ops *const backends[] = {&ufm::plant::backend_bullet,
                                                              &ufm::plant::backend_amm};
    if (model < 0 || model >= static_cast<int>(sizeof backends / sizeof *backends))
        return nullptr;
    return backends[model];
}

extern "C" ufm_plant_t *ufm_plant_create(const ufm_plant_config_t *c, const double theta0[2],
                                         char *err, size_t err_len)
{
    const ufm::plant::backend_ops *ops = backend_of(c->plant.model);
    if (!ops) {
        std::snprintf(err, err_len, "plant: unknown model %d", c->plant.model);
        return nullptr;
    }
    ufm_plant *p = new (std::nothrow) ufm_plant();
    if (!p) {
        std::snprintf(err, err_len, "plant: out of memory");
        return nullptr;
    }
    p->cfg = *c;
    ufm_sensors_init(&c->sensors, &p->sensor_state);
    if (ufm_amm_init(&p->cfg.arm, &p->qs) != UFM_MODEL_OK) {
        std::snprintf(err, err_len, "plant: the AMM model of [arm] is not valid");
        delete p;
        return nullptr;
    }
    p->ops = ops;
    p->model = ops->create(&p->cfg, theta0, &p->dt, err, err_len);
    if (!p->model) {
        delete p;
        return nullptr;
    }
    return p;
}

extern "C" void ufm_plant_destroy(ufm_plant_t *p)
{
    if (!p)
        return;
    p->ops->destroy(p->model);
    delete p;
}

extern "C" int ufm_plant_advance(ufm_plant_t *p, const double tau[2], int brakes, double duration,
                                 char *err, size_t err_len)
{
    if (p->failed) {
        std::snprintf(err, err_len, "plant: the model failed earlier and is stopped");
        return -1;
    }
    if ((!brakes && (!std::isfinite(tau[0]) || !std::isfinite(tau[1]))) || !(duration >= 0.0)) {
        std::snprintf(err, err_len, "plant: non-finite torque or negative duration refused");
        return -1;
    }
    const long n = std::lround(duration / p->dt);
    const ufm_truth_t &tr = p->cfg.truth;
    p->brakes = brakes ? 1 : 0;
    // The actuators deliver (1 + torque_error) of the command ([truth]).
    for (int j = 0; j < 2; ++j)
        p->tau_applied[j] = brakes ? 0.0 : tau[j] * (1.0 + tr.torque_error[j]);
    p->ops->begin(p->model, p->tau_applied, p->brakes);
    const bool friction = !brakes && ufm_truth_has_friction(&tr);
    for (long k = 0; k < n; ++k) {
        if (friction) {  // joint friction at the step's start rates, step by step
            double w[2], t_joint[2];
            p->ops->joint_rates(p->model, w);
            for (int j = 0; j < 2; ++j)
                t_joint[j] = p->tau_applied[j] + ufm_truth_friction(&tr, j, w[j]);
            p->ops->begin(p->model, t_joint, 0);
        }
        // The catch joins in the step that holds impulse_t, with the kick or without one.
        const double t_catch = p->cfg.scenario.impulse.t;
        if (!p->caught && tr.capture_mass > 0.0 && t_catch >= 0.0 && t_catch < p->t + p->dt - 1e-12) {
            p->caught = 1;
            const char *why = p->ops->add_tip_mass(p->model, tr.capture_mass);
            if (why) {
                p->failed = 1;
                std::snprintf(err, err_len, "plant: %s catch at t = %.6f s: %s", p->ops->name, p->t, why);
                return -1;
            }
        }
        const bool kick = impulse_step(p);
        if (kick) {
            // J over the pulse's steps: the force J / (n dt), in the impulse's direction.
            const ufm_tip_impulse_t &im = p->cfg.scenario.impulse;
            const double F = im.J / (static_cast<double>(impulse_length(p)) * p->dt);
            const double f[2] = {F * std::cos(im.angle), F * std::sin(im.angle)};
            p->ops->tip_force(p->model, f);
        }
        const char *why = p->ops->step(p->model, p->t, p->dt);
        if (kick) {
            const double none[2] = {0.0, 0.0};
            p->ops->tip_force(p->model, none);
            ++p->impulse_steps;
        }
        if (why) {
            p->failed = 1;
            std::snprintf(err, err_len, "plant: %s step at t = %.6f s: %s", p->ops->name, p->t, why);
            return -1;
        }
        p->t += p->dt;
    }
    p->ops->end(p->model, n * p->dt, p->tau_applied);
    return 0;
}

extern "C" void ufm_plant_truth(const ufm_plant_t *p, ufm_plant_truth_state_t *o)
{
    std::memset(o, 0, sizeof *o);
    o->t = p->t;
    ufm_carrier_t c;
    ufm_carrier_actual(&p->cfg.scenario.carrier, p->t, &c);
    o->carrier[0] = c.x0;
    o->carrier[1] = c.y0;
    o->carrier[2] = c.alpha;
    o->carrier_rate[0] = c.dx0;
    o->carrier_rate[1] = c.dy0;
    o->carrier_rate[2] = c.dalpha;
    o->tau_applied[0] = p->tau_applied[0];
    o->tau_applied[1] = p->tau_applied[1];
    o->brakes = p->brakes;
    p->ops->truth(p->model, &c, o);
    o->w_qs = quasi_static_tip(p, o, &c);
}

extern "C" void ufm_plant_sense(ufm_plant_t *p, ufm_plant_sensed_t *out)
{
    ufm_plant_truth_state_t tr;
    ufm_plant_truth(p, &tr);
    ufm_sensors_encoders(&p->cfg.sensors, &p->sensor_state, tr.theta, out->theta);
    ufm_sensors_strain(&p->cfg.sensors, &p->sensor_state, tr.strain, out->strain);
    ufm_sensors_nav(&p->cfg.sensors, &p->sensor_state, tr.carrier, out->pose);
    for (int i = 0; i < 3; ++i)
        out->rate[i] = tr.carrier_rate[i];
}
