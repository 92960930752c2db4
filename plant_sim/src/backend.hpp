// The physics behind ufm_plant_t: one table of operations per model, chosen once in
// ufm_plant_create from [plant] model. The plant keeps what is common (time, the applied input,
// the carrier, the sensors); a backend keeps its model's state, allocated in create only.
// Call order: create; per advance begin, step n times (tip_force between them), end; truth at
// any time; destroy.
#ifndef UFM_PLANT_BACKEND_HPP
#define UFM_PLANT_BACKEND_HPP

#include <stddef.h>

#include <cstdio>
#include <new>

#include "ufm/plant/plant.h"

namespace ufm {
namespace plant {

struct backend_ops {
    /// The model's name in error messages ("plant: <name> step at ...").
    const char *name;
    /// Builds the model at @p theta0, at rest relative to the carrier at t = 0, and writes its
    /// fixed step to @p dt. @p cfg must outlive the state. nullptr with the reason in @p err.
    void *(*create)(const ufm_plant_config_t *cfg, const double theta0[2], double *dt, char *err,
                    size_t err_len);
    void (*destroy)(void *state);
    /// Holds @p tau [N m] (0 under the brakes) and @p brakes (0/1) for the steps that follow.
    void (*begin)(void *state, const double tau[2], int brakes);
    /// The force @p f [N] (inertial frame) at the tip for the steps that follow, until set again
    /// (begin clears it).
    void (*tip_force)(void *state, const double f[2]);
    /// One fixed step @p dt from time @p t: nullptr, or why the model failed.
    const char *(*step)(void *state, double t, double dt);
    /// After the steps of one advance, @p span = n dt [s]; under the brakes it may replace
    /// @p tau_applied by the torque the brakes exerted.
    void (*end)(void *state, double span, double tau_applied[2]);
    /// The model's part of @p out (joints, modes, tip, end effector, strain, energy);
    /// @p c is the carrier at the current time.
    void (*truth)(const void *state, const ufm_carrier_t *c, ufm_plant_truth_state_t *out);
    /// The joint rates now [rad/s], for the joint friction of [truth] (step by step).
    void (*joint_rates)(const void *state, double dtheta[2]);
    /// Adds @p dm [kg] to the tip mass, moving with the tip ([truth] capture_mass): nullptr, or
    /// why not. create refuses a configuration it cannot run, so this is not the first word.
    const char *(*add_tip_mass)(void *state, double dm);
};

/// A backend's state for create: zero-initialised, bound to @p cfg; nullptr with the reason in
/// @p err when out of memory.
template <class State>
State *new_state(const ufm_plant_config_t *cfg, char *err, size_t err_len)
{
    State *s = new (std::nothrow) State();
    if (!s) {
        std::snprintf(err, err_len, "plant: out of memory");
        return nullptr;
    }
    s->cfg = cfg;
    return s;
}

extern const backend_ops backend_bullet;
extern const backend_ops backend_amm;

}  // namespace plant
}  // namespace ufm
#endif
