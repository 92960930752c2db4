// The chain's two eigenproblems, behind plain functions: Eigen's solvers are most of the plant's
// compile time, so they are instantiated in this one unit (eigen_solvers.cpp) and nowhere else.
#ifndef UFM_PLANT_EIGEN_SOLVERS_HPP
#define UFM_PLANT_EIGEN_SOLVERS_HPP

#include <Eigen/Core>

namespace ufm {
namespace plant {

/// K v = w2 M v, K symmetric, M symmetric positive definite: w2 ascending, V^T M V = I.
void generalized_modes(const Eigen::MatrixXd &K, const Eigen::MatrixXd &M, Eigen::VectorXd *w2,
                       Eigen::MatrixXd *V);

/// Eigenvalues of [0 I; -M^-1 K, -M^-1 C]: the damped modes of M x'' + C x' + K x = 0.
Eigen::VectorXcd damped_eigenvalues(const Eigen::MatrixXd &M, const Eigen::MatrixXd &K,
                                    const Eigen::MatrixXd &C);

}  // namespace plant
}  // namespace ufm
#endif
