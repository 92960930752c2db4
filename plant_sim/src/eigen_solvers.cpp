#include "eigen_solvers.hpp"

#include <Eigen/Dense>

namespace ufm {
namespace plant {

void generalized_modes(const Eigen::MatrixXd &K, const Eigen::MatrixXd &M, Eigen::VectorXd *w2,
                       Eigen::MatrixXd *V)
{
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> ges(K, M);
    *w2 = ges.eigenvalues();
    *V = ges.eigenvectors();
}

Eigen::VectorXcd damped_eigenvalues(const Eigen::MatrixXd &M, const Eigen::MatrixXd &K,
                                    const Eigen::MatrixXd &C)
{
    const int N = static_cast<int>(M.rows());
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(2 * N, 2 * N);
    const Eigen::MatrixXd Minv = M.inverse();
    S.topRightCorner(N, N) = Eigen::MatrixXd::Identity(N, N);
    S.bottomLeftCorner(N, N) = -Minv * K;
    S.bottomRightCorner(N, N) = -Minv * C;
    Eigen::EigenSolver<Eigen::MatrixXd> es(S, false);
    return es.eigenvalues();
}

}  // namespace plant
}  // namespace ufm
