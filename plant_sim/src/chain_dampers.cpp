// Clamped chain (joints 1, 2 held, straight, in air): modes of K = k I against the exact mass
// matrix of the element chain; then the dampers c_j = k (beta + gamma x_j / L). Stiffness-
// proportional damping alone gives zeta2/zeta1 = omega2/omega1 (6.8 with the 2 kg tip); the
// second term puts more damping towards the tip, where mode 2 strains more than mode 1, so both
// targets are met with dampers that are all >= 0. The achieved ratios are those of the exact
// damped eigenvalues.
#include "chain_dampers.hpp"
#include "eigen_solvers.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace ufm {
namespace plant {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Mass matrix of the clamped chain in the spring angles: body b beyond spring e moves with it.
Eigen::MatrixXd chain_mass(const ChainBodies &b)
{
    const int N = b.N, nb = static_cast<int>(b.m->size());
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(N, N);
    for (int e = 0; e < N; ++e)
        for (int f = 0; f < N; ++f) {
            const double xe = (e + 0.5) * b.dx, xf = (f + 0.5) * b.dx;
            double s = 0.0;
            for (int j = std::max(e, f) + 2; j < nb; ++j) {
                const double X = (*b.s0)[j] + (*b.c)[j];
                s += (*b.I)[j] + (*b.m)[j] * (X - xe) * (X - xf);
            }
            M(e, f) = s;
        }
    return M;
}

// Two lowest damped modes of [0 I; -M^-1 K, -M^-1 C]: natural frequencies [rad/s] and ratios.
void damped_modes(const Eigen::MatrixXd &M, const Eigen::MatrixXd &K, const Eigen::MatrixXd &C,
                  double zeta_out[2])
{
    const Eigen::VectorXcd lam = damped_eigenvalues(M, K, C);
    double best[2] = {1e300, 1e300}, zb[2] = {0, 0};
    for (int i = 0; i < lam.size(); ++i) {
        if (lam(i).imag() <= 0.0) continue;
        const double wn = std::abs(lam(i)), zz = -lam(i).real() / wn;
        if (wn < best[0]) {
            best[1] = best[0];
            zb[1] = zb[0];
            best[0] = wn;
            zb[0] = zz;
        } else if (wn < best[1]) {
            best[1] = wn;
            zb[1] = zz;
        }
    }
    zeta_out[0] = zb[0];
    zeta_out[1] = zb[1];
}

}  // namespace

ChainDampers design_dampers(const ChainBodies &b, const double zeta[2], std::vector<double> *cdamp)
{
    const int N = b.N;
    const double L = b.L;
    const Eigen::MatrixXd M = chain_mass(b);
    const Eigen::MatrixXd K = b.k * Eigen::MatrixXd::Identity(N, N);
    // The hub inertia of joint 2 sits on the held root: it does not enter the clamped chain.
    Eigen::VectorXd w2;
    Eigen::MatrixXd V;
    generalized_modes(K, M, &w2, &V);
    double w[2], Acoef[2], Bcoef[2];
    for (int i = 0; i < 2; ++i) {
        w[i] = std::sqrt(w2(i));
        Acoef[i] = 0.0;
        Bcoef[i] = 0.0;
        for (int e = 0; e < N; ++e) {
            const double v2 = V(e, i) * V(e, i);
            Acoef[i] += b.k * v2;
            Bcoef[i] += b.k * ((e + 0.5) * b.dx / L) * v2;
        }
    }
    const double z1 = zeta[0], z2 = zeta[1];
    double beta = 0.0, gamma = 0.0;
    if (z1 > 0.0 || z2 > 0.0) {
        const double det = Acoef[0] * Bcoef[1] - Acoef[1] * Bcoef[0];
        beta = (2 * w[0] * z1 * Bcoef[1] - 2 * w[1] * z2 * Bcoef[0]) / det;
        gamma = (Acoef[0] * 2 * w[1] * z2 - Acoef[1] * 2 * w[0] * z1) / det;
        if (gamma < 0.0) {  // target ratio below omega2/omega1: match mode 1 only
            gamma = 0.0;
            beta = 2 * w[0] * z1 / Acoef[0];
        } else if (beta < 0.0) {
            beta = 0.0;
            gamma = 2 * w[0] * z1 / Bcoef[0];
        }
    }
    ChainDampers d{};
    d.beta = beta;
    d.gamma = gamma;
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(N, N);
    for (int e = 0; e < N; ++e) {
        (*cdamp)[e] = b.k * (beta + gamma * (e + 0.5) * b.dx / L);
        C(e, e) = (*cdamp)[e];
    }
    damped_modes(M, K, C, d.zeta);
    for (int i = 0; i < 2; ++i) d.freq_hz[i] = w[i] / (2 * kPi);
    return d;
}

}  // namespace plant
}  // namespace ufm
