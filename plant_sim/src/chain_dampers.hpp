// The element chain's damper design: modal analysis of link 2's clamped spring chain (Eigen),
// kept apart from the Bullet step so the step's translation unit carries no eigensolver.
#ifndef UFM_PLANT_CHAIN_DAMPERS_HPP
#define UFM_PLANT_CHAIN_DAMPERS_HPP

#include <vector>

namespace ufm {
namespace plant {

/// Link 2 as a chain of N equal springs of stiffness k [N m/rad] at pitch dx [m]; bodies
/// 2..nb-1 are the elements beyond the root (mass m, COM c and arc-length start s0 along the
/// link, inertia I about the COM), as in the truth model's body arrays.
struct ChainBodies {
    int N;
    double k, dx, L;
    const std::vector<double> *m, *c, *I, *s0;
};

/// Dampers c_j = k (beta + gamma x_j / L) meeting the target ratios zeta[0..1] of the clamped
/// chain's first two modes, and the frequencies [Hz] and exact damped ratios they achieve.
struct ChainDampers {
    double beta, gamma;
    double freq_hz[2], zeta[2];
};

ChainDampers design_dampers(const ChainBodies &b, const double zeta[2], std::vector<double> *cdamp);

}  // namespace plant
}  // namespace ufm
#endif
