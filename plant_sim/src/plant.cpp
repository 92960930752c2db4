// One plant behind one C API: the Bullet truth model or the AMM model, driven by the scenario's
// actual carrier motion, with the sensor models. See ufm/plant/plant.h.
#include "ufm/plant/plant.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>

extern "C" {
#include "ufm/amm.h"
#include "ufm/reference.h"
#include "ufm/arm_config.h"
#include "ufm/plant/bullet_plant.h"
}

namespace {

int carrier_actual_cb(const void *ctx, double t, ufm_carrier_t *out)
{
    ufm_carrier_actual(static_cast<const ufm_carrier_motion_t *>(ctx), t, out);
    return 0;
}

}  // namespace

struct ufm_plant {
    ufm_plant_config_t cfg;
    ufm_sensor_state_t sensor_state;
    ufm_amm_model_t amm;      // mode shapes are needed by both models (strain, projection)
    ufm_amm_state_t amm_state;
    ufm_bullet_t *bullet = nullptr;
    double t = 0.0;
    double dt = 0.0;
    double tau_applied[2] = {0.0, 0.0};
    int brakes = 0;
    double q_prev[2] = {0.0, 0.0};
    double dq_est[2] = {0.0, 0.0};  // Bullet: modal rates by differencing over one advance
    int failed = 0;
    // phi_i''(x_s) at the gauge stations: strain = (D/2) sum_i phi_i''(x_s) q_i.
    double d2phi_s[2][UFM_N_MODES];
};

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
    ufm_cfg_status_t st = ufm_arm_params_load(path, &c->arm, err, err_len);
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
    ufm_ref_t r0;
    ufm_reference(&rp, 0.0, &r0);
    theta0[0] = r0.theta[0] + s.theta0_offset[0];
    theta0[1] = r0.theta[1] + s.theta0_offset[1];
    return 0;
}

static void strain_of_q(const ufm_plant *p, const double q[UFM_N_MODES], double out[2])
{
    for (int s = 0; s < 2; ++s) {
        double k = 0.0;
        for (int i = 0; i < UFM_N_MODES; ++i)
            k += p->d2phi_s[s][i] * q[i];
        out[s] = 0.5 * p->cfg.arm.D * k;
    }
}

static void strain_bullet(const ufm_plant *p, double out[2])
{
    for (int s = 0; s < 2; ++s) {
        double kappa = 0.0;
        ufm_bullet_curvature(p->bullet, p->cfg.sensors.strain_x[s], &kappa, &out[s]);
    }
}

// AMM: the static modal deflection at the current pose, joints held, carrier unaccelerated:
// the modal rows of eq. (19) with qdd = 0, solved by a fixed-point iteration on K q.
static void amm_static_q(ufm_plant *p)
{
    ufm_carrier_t c;
    ufm_carrier_actual(&p->cfg.scenario.carrier, p->t, &c);
    c.ddx0 = c.ddy0 = c.ddalpha = 0.0;
    for (int it = 0; it < 20; ++it) {
        double x[UFM_NDOF] = {p->amm_state.theta[0], p->amm_state.theta[1], p->amm_state.q[0],
                              p->amm_state.q[1]};
        double v[UFM_NDOF] = {0, 0, 0, 0};
        ufm_amm_terms_t terms;
        if (ufm_amm_eval(&p->amm, x, v, &c, &terms) != UFM_MODEL_OK)
            return;
        double step = 0.0;
        for (int i = 0; i < UFM_N_MODES; ++i) {
            double r = terms.hydro.Q[2 + i] - terms.h[2 + i];
            double dq = r / p->amm.modes.K[i][i];
            p->amm_state.q[i] += dq;
            step += std::fabs(dq);
        }
        if (step < 1e-15)
            break;
    }
}

extern "C" ufm_plant_t *ufm_plant_create(const ufm_plant_config_t *c, const double theta0[2],
                                         char *err, size_t err_len)
{
    ufm_plant *p = new (std::nothrow) ufm_plant();
    if (!p) {
        std::snprintf(err, err_len, "plant: out of memory");
        return nullptr;
    }
    p->cfg = *c;
    ufm_sensors_init(&c->sensors, &p->sensor_state);
    ufm_model_status_t ms = ufm_amm_init(&c->arm, &p->amm);
    if (ms != UFM_MODEL_OK) {
        std::snprintf(err, err_len, "plant: AMM model: %s", ufm_model_strerror(ms));
        delete p;
        return nullptr;
    }
    for (int s = 0; s < 2; ++s)
        for (int i = 0; i < UFM_N_MODES; ++i) {
            double sh[3];
            ufm_mode_shape(&p->amm.modes, i, c->sensors.strain_x[s], sh);
            p->d2phi_s[s][i] = sh[2];
        }
    std::memset(&p->amm_state, 0, sizeof p->amm_state);
    p->amm_state.theta[0] = theta0[0];
    p->amm_state.theta[1] = theta0[1];
    if (c->plant.model == UFM_PLANT_AMM) {
        p->dt = c->plant.dt_amm;
        if (c->plant.static_start)
            amm_static_q(p);
    } else {
        p->dt = c->plant.dt_bullet;
        ufm_bullet_options_t opt;
        ufm_bullet_default_options(&opt);
        opt.n_elements = c->plant.n_elements;
        opt.dt = c->plant.dt_bullet;
        opt.task_y_joint1 = c->scenario.task_y_joint1;
        ufm_bullet_init_t init;
        std::memset(&init, 0, sizeof init);
        init.theta[0] = theta0[0];
        init.theta[1] = theta0[1];
        ufm_carrier_actual(&c->scenario.carrier, 0.0, &init.carrier);
        int st = ufm_bullet_create(&c->arm, &opt, &init, &p->bullet);
        if (st != UFM_BULLET_OK) {
            std::snprintf(err, err_len, "plant: Bullet model: %s", ufm_bullet_strerror(st));
            delete p;
            return nullptr;
        }
        if (c->plant.static_start && (st = ufm_bullet_set_static_deflection(p->bullet)) != UFM_BULLET_OK) {
            std::snprintf(err, err_len, "plant: Bullet static deflection: %s", ufm_bullet_strerror(st));
            ufm_bullet_destroy(p->bullet);
            delete p;
            return nullptr;
        }
        ufm_bullet_state_t bs;
        ufm_bullet_get_state(p->bullet, &bs);
        p->q_prev[0] = bs.q[0];
        p->q_prev[1] = bs.q[1];
    }
    return p;
}

extern "C" void ufm_plant_destroy(ufm_plant_t *p)
{
    if (!p)
        return;
    ufm_bullet_destroy(p->bullet);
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
    p->brakes = brakes ? 1 : 0;
    p->tau_applied[0] = brakes ? 0.0 : tau[0];
    p->tau_applied[1] = brakes ? 0.0 : tau[1];
    if (p->cfg.plant.model == UFM_PLANT_AMM) {
        ufm_amm_input_t u;
        std::memset(&u, 0, sizeof u);
        u.tau[0] = p->tau_applied[0];
        u.tau[1] = p->tau_applied[1];
        if (brakes) {
            // A brake stops the joint relative to the carrier and holds it there.
            for (int j = 0; j < 2; ++j) {
                u.lock[j] = 1;
                p->amm_state.dtheta[j] = 0.0;
            }
        }
        ufm_carrier_src_t src = {carrier_actual_cb, &p->cfg.scenario.carrier};
        for (long k = 0; k < n; ++k) {
            p->amm_state.t = p->t;
            ufm_model_status_t st = ufm_amm_step(&p->amm, &p->amm_state, &u, &src, p->dt);
            if (st != UFM_MODEL_OK) {
                p->failed = 1;
                std::snprintf(err, err_len, "plant: AMM step at t = %.6f s: %s", p->t,
                              ufm_model_strerror(st));
                return -1;
            }
            p->t += p->dt;
        }
        return 0;
    }
    ufm_bullet_input_t in;
    std::memset(&in, 0, sizeof in);
    in.tau[0] = p->tau_applied[0];
    in.tau[1] = p->tau_applied[1];
    in.prescribe[0] = in.prescribe[1] = p->brakes;  // rate 0: the brake
    for (long k = 0; k < n; ++k) {
        ufm_carrier_actual(&p->cfg.scenario.carrier, p->t + p->dt, &in.carrier);
        int st = ufm_bullet_step(p->bullet, &in);
        if (st != UFM_BULLET_OK) {
            p->failed = 1;
            std::snprintf(err, err_len, "plant: Bullet step at t = %.6f s: %s", p->t, ufm_bullet_strerror(st));
            return -1;
        }
        p->t += p->dt;
    }
    ufm_bullet_state_t bs;
    ufm_bullet_get_state(p->bullet, &bs);
    if (p->brakes) {
        p->tau_applied[0] = bs.tau_joint[0];
        p->tau_applied[1] = bs.tau_joint[1];
    }
    const double span = n * p->dt;
    for (int i = 0; i < 2; ++i) {
        p->dq_est[i] = span > 0.0 ? (bs.q[i] - p->q_prev[i]) / span : 0.0;
        p->q_prev[i] = bs.q[i];
    }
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
    if (p->cfg.plant.model == UFM_PLANT_AMM) {
        const ufm_amm_state_t &s = p->amm_state;
        for (int j = 0; j < 2; ++j) {
            o->theta[j] = s.theta[j];
            o->dtheta[j] = s.dtheta[j];
            o->q[j] = s.q[j];
            o->dq[j] = s.dq[j];
        }
        ufm_tip_t tip;
        ufm_amm_tip(&p->amm, &s, &c, p->cfg.scenario.task_y_joint1, &tip);
        o->w_tip = tip.w_tip;
        o->ee_task[0] = tip.p_task[0];
        o->ee_task[1] = tip.p_task[1];
        o->ee_world[0] = tip.p[0];
        o->ee_world[1] = tip.p[1];
        strain_of_q(p, s.q, o->strain);
        double T = 0.0, U = 0.0;
        ufm_amm_energy(&p->amm, &s, &c, &T, &U);
        o->energy = T + U;
        return;
    }
    ufm_bullet_state_t bs;
    ufm_bullet_get_state(p->bullet, &bs);
    for (int j = 0; j < 2; ++j) {
        o->theta[j] = bs.theta[j];
        o->dtheta[j] = bs.dtheta[j];
        o->q[j] = bs.q[j];
        o->dq[j] = p->dq_est[j];
        o->ee_task[j] = bs.ee_task[j];
        o->ee_world[j] = bs.ee_inertial[j];
    }
    o->w_tip = bs.tip_deflection;
    strain_bullet(p, o->strain);
    o->energy = bs.energy_total;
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
