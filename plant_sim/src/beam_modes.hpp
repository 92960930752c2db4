// Clamped-free Euler-Bernoulli beam with a tip point mass (SPEC section 3): the roots of the
// frequency equation and the mode shapes, normalised phi_i(L) = 1. Kept inside plant_sim so the
// truth model does not depend on the AMM model library it is meant to check.
#ifndef UFM_PLANT_BEAM_MODES_HPP
#define UFM_PLANT_BEAM_MODES_HPP

namespace ufm {
namespace plant {

/// First n roots beta_i L of 1 + cos bL cosh bL + mu bL (cos bL sinh bL - sin bL cosh bL) = 0,
/// mu = m_tip / (rho L). Returns the number found (n unless mu is absurd).
int beam_roots(double mu, int n, double *bl);

/// Mode shape with root bl at xi = x/L in [0, 1], normalised to 1 at xi = 1 [-].
double beam_phi(double bl, double xi);

/// Natural frequency for root bl [Hz]: (bl)^2 sqrt(EI / (rho L^4)) / (2 pi).
double beam_freq_hz(double bl, double EI, double rho, double L);

}  // namespace plant
}  // namespace ufm
#endif
